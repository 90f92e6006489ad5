//! Launch phases through the built host: the rail launcher's exit speed against the energy
//! solution, the hand-over from the rail (and the pad) to free flight through
//! `six_dof_euler231`'s initial inputs, and the pad's lift-off event with and without the
//! centrifugal term (fixtures `rail_exit.json`, `pad_liftoff.json`; the tests vary their
//! parameters and write the variants into a temporary folder).
//!
//! Why summary.json and not the CSV for continuity: the host writes one CSV row per time, so
//! at the exit time there is only the last row of the rail phase (the free-flight model's
//! columns still hold its uninitialised zeros there). The rail fixture therefore has a phase
//! `handover` that ends at once (its condition `sim.time >= 0` holds at entry), whose event
//! record holds the free-flight states just after they were taken over, at the exit time.
#![allow(clippy::unwrap_used)]

use rts_dynamics::euler231_eom::{self, Euler231State, STATE_LEN};
use rts_tests::{event_state as values, load_fixture as load, phase_event as event};
use rts_tests::{fly_model, TempDir};
use serde_json::Value;

type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: &V3) -> f64 {
    dot(a, a).sqrt()
}

fn sub(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// `C^T v`.
fn transpose_times(c: &M3, v: &V3) -> V3 {
    [0, 1, 2].map(|j| (0..3).map(|i| c[i][j] * v[i]).sum())
}

/// C_NE: rows north, east, down in ECEF at geodetic latitude `lat`, longitude `lon` (rad).
fn ned_from_ecef(lat: f64, lon: f64) -> M3 {
    let (sl, cl) = lat.sin_cos();
    let (so, co) = lon.sin_cos();
    [
        [-sl * co, -sl * so, cl],
        [-so, co, 0.0],
        [-cl * co, -cl * so, -sl],
    ]
}

/// C_BN of 3-2-1 yaw, pitch, roll (rad).
fn dcm_321(yaw: f64, pitch: f64, roll: f64) -> M3 {
    let (sy, cy) = yaw.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sr, cr) = roll.sin_cos();
    let r3 = [[cy, sy, 0.0], [-sy, cy, 0.0], [0.0, 0.0, 1.0]];
    let r2 = [[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]];
    let r1 = [[1.0, 0.0, 0.0], [0.0, cr, sr], [0.0, -sr, cr]];
    mul(&r1, &mul(&r2, &r3))
}

/// Write `model` into a fresh folder, run the built host on it, return the folder (kept
/// alive) and the summary.
fn run(model: &Value, label: &str) -> (TempDir, Value) {
    let flown = fly_model(model, label, 0);
    let summary = flown.summary();
    (flown.dir, summary)
}

fn scalar(record: &Value, state: &str) -> f64 {
    values(record, state)[0]
}

/// The six_dof_euler231 states of instance `motion` in an event record.
fn motion_state(record: &Value) -> Euler231State {
    let mut x = Vec::with_capacity(STATE_LEN);
    for name in [
        "velocity_rel_body",
        "geocentric_radius",
        "geocentric_longitude",
        "geocentric_latitude",
        "rate_inertial_body",
        "euler231",
    ] {
        x.extend(values(record, &format!("motion.{name}")));
    }
    Euler231State::from_slice(&x).unwrap()
}

fn position(s: &Euler231State) -> V3 {
    let r = euler231_eom::position_ecef(s.radius, s.longitude, s.latitude);
    [r.x, r.y, r.z]
}

fn velocity(s: &Euler231State) -> V3 {
    let v = euler231_eom::velocity_rel_ecef(s);
    [v.x, v.y, v.z]
}

fn param(model: &Value, instance: &str, key: &str) -> f64 {
    model["models"][instance]["params"][key].as_f64().unwrap()
}

/// 1/a - 1/b without the cancellation of the two reciprocals: (b - a) / (a b).
fn reciprocal_difference(a: f64, b: f64) -> f64 {
    (b - a) / (a * b)
}

/// Rail exit at elevation `el_deg` over the non-rotating sphere, then free flight: (a) the exit
/// speed against the energy solution, (b) the hand-over continuity, and the energy integral
/// of the free flight at its end.
fn rail_exit_and_hand_over(el_deg: f64) {
    let mut model = load("rail_exit.json");
    model["models"]["rail"]["params"]["elevation_deg"] = el_deg.into();
    let (_dir, summary) = run(&model, &format!("rail-{el_deg}"));

    let gm = model["earth"]["gm"].as_f64().unwrap();
    let a = model["earth"]["semi_major_axis"].as_f64().unwrap();
    let lat = param(&model, "rail", "geodetic_latitude_deg").to_radians();
    let lon = param(&model, "rail", "longitude_deg").to_radians();
    let h = param(&model, "rail", "geodetic_altitude");
    let az = param(&model, "rail", "azimuth_deg").to_radians();
    let el = el_deg.to_radians();
    let l = param(&model, "rail", "exit_distance");
    let thrust = model["models"]["thrust"]["params"]["force_body"][0]
        .as_f64()
        .unwrap();
    let m = param(&model, "mass", "mass");

    // the rail: start r0 = R0 u, direction s (geodetic = geocentric on the sphere)
    let r0_len = a + h;
    let u = [lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()];
    let r0 = u.map(|x| r0_len * x);
    let c_ne = ned_from_ecef(lat, lon);
    let s = transpose_times(
        &c_ne,
        &[el.cos() * az.cos(), el.cos() * az.sin(), -el.sin()],
    );
    let c_be_rail = mul(&dcm_321(az, el, 0.0), &c_ne);

    // (a) exit speed: v^2 = 2 (T/m) L - 2 GM (1/R0 - 1/|R0 u + L s|), |R0 u + L s|^2 =
    // R0^2 + 2 R0 L sin(el) + L^2 (u.s = sin el)
    let exit = event(&summary, "rail");
    let t_exit = exit["time"].as_f64().unwrap();
    let d = scalar(exit, "rail.rail_distance");
    let v = scalar(exit, "rail.rail_speed");
    let r1 = (r0_len * r0_len + 2.0 * r0_len * l * el.sin() + l * l).sqrt();
    let v_exact = (2.0 * thrust / m * l - 2.0 * gm * reciprocal_difference(r0_len, r1)).sqrt();
    let v_err = (v - v_exact).abs() / v_exact;
    eprintln!(
        "rail {el_deg} deg: exit at t = {t_exit} s, distance {d} m (L = {l} m), speed {v} m/s, \
         energy solution {v_exact} m/s: relative error {v_err:e}"
    );
    // the event is located to ~1e-15 s, so the distance is L to a few ulps
    assert!(
        (d - l).abs() < 1e-9 * l,
        "distance at exit {d} m, L = {l} m"
    );
    assert!(v_err < 1e-8, "exit speed {v} vs {v_exact}: {v_err:e}");

    // (b) the hand-over: six_dof_euler231's states right after it took the state over
    let taken = event(&summary, "handover");
    assert_eq!(taken["time"].as_f64().unwrap(), t_exit);
    let state = motion_state(taken);
    let r_rail = [0, 1, 2].map(|k| r0[k] + d * s[k]);
    let v_rail = s.map(|x| v * x);
    let r_err = norm(&sub(&position(&state), &r_rail)) / norm(&r_rail);
    let v_err = norm(&sub(&velocity(&state), &v_rail)) / v;
    let c = euler231_eom::dcm_body_from_ecef(&state);
    let mut c_err = 0.0_f64;
    for (i, row) in c_be_rail.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            c_err = c_err.max((c[(i, j)] - x).abs());
        }
    }
    let w = state.omega_body;
    eprintln!(
        "hand-over at {t_exit} s: position {r_err:e}, velocity {v_err:e} (relative), attitude \
         {c_err:e}, inertial rate {w:?} rad/s (the Earth rate: zero)"
    );
    assert!(
        r_err < 1e-9 && v_err < 1e-9 && c_err < 1e-9,
        "{r_err:e} {v_err:e} {c_err:e}"
    );
    assert!(w.x == 0.0 && w.y == 0.0 && w.z == 0.0, "{w:?}");

    // free flight: no moment and zero rate keep the attitude, so the thrust keeps the
    // direction s and v^2/2 - GM/r - (T/m) s.r keeps its value at the start of the rail
    let end = event(&summary, "flight");
    let state = motion_state(end);
    let r = position(&state);
    let v2 = state.v_rel_body.norm_squared();
    let expected = 2.0 * thrust / m * dot(&s, &sub(&r, &r0))
        - 2.0 * gm * reciprocal_difference(r0_len, norm(&r));
    let e_err = (v2 - expected).abs() / expected;
    eprintln!(
        "flight to t = {} s: speed {} m/s, energy integral {e_err:e} (relative, of v^2)",
        end["time"],
        v2.sqrt()
    );
    assert!(e_err < 1e-8, "{e_err:e}");
}

#[test]
fn rail_exit_at_85_deg_matches_energy_and_hands_over_continuously() {
    rail_exit_and_hand_over(85.0);
}

#[test]
fn rail_exit_at_60_deg_matches_energy_and_hands_over_continuously() {
    rail_exit_and_hand_over(60.0);
}

/// The same hand-over to `six_dof_quaternion` (initial_state = inputs there too): the ECI
/// states right after the hand-over equal the rail's exit state (ECI = ECEF on the
/// non-rotating Earth), and the energy integral holds at the end of the flight.
#[test]
fn rail_exit_hands_over_to_six_dof_quaternion() {
    let mut model = load("rail_exit.json");
    model["models"]["motion"]["kind"] = "six_dof_quaternion".into();
    model["integrator"]["atol"] = serde_json::json!({
        "rail.rail_distance": 1e-12,
        "rail.rail_speed": 1e-12,
        "motion.position_eci": 1e-10,
        "motion.velocity_eci": 1e-11,
        "motion.quaternion_body_from_eci": 1e-13,
        "motion.rate_inertial_body": 1e-13
    });
    let (_dir, summary) = run(&model, "rail-quaternion");
    let gm = model["earth"]["gm"].as_f64().unwrap();
    let a = model["earth"]["semi_major_axis"].as_f64().unwrap();
    let lat = param(&model, "rail", "geodetic_latitude_deg").to_radians();
    let lon = param(&model, "rail", "longitude_deg").to_radians();
    let h = param(&model, "rail", "geodetic_altitude");
    let az = param(&model, "rail", "azimuth_deg").to_radians();
    let el = param(&model, "rail", "elevation_deg").to_radians();
    let thrust = model["models"]["thrust"]["params"]["force_body"][0]
        .as_f64()
        .unwrap();
    let m = param(&model, "mass", "mass");
    let r0_len = a + h;
    let r0 = [lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()].map(|x| r0_len * x);
    let c_ne = ned_from_ecef(lat, lon);
    let s = transpose_times(
        &c_ne,
        &[el.cos() * az.cos(), el.cos() * az.sin(), -el.sin()],
    );
    let c_be_rail = mul(&dcm_321(az, el, 0.0), &c_ne);

    let exit = event(&summary, "rail");
    let (d, v) = (
        scalar(exit, "rail.rail_distance"),
        scalar(exit, "rail.rail_speed"),
    );
    let taken = event(&summary, "handover");
    let as3 = |x: Vec<f64>| -> V3 { [x[0], x[1], x[2]] };
    let r = as3(values(taken, "motion.position_eci"));
    let vel = as3(values(taken, "motion.velocity_eci"));
    let mut x = values(taken, "motion.position_eci");
    for name in [
        "velocity_eci",
        "quaternion_body_from_eci",
        "rate_inertial_body",
    ] {
        x.extend(values(taken, &format!("motion.{name}")));
    }
    let q = rts_dynamics::quaternion_eom::QuaternionState::from_slice(&x).unwrap();
    let c = q.dcm_body_from_eci();
    let mut c_err = 0.0_f64;
    for (i, row) in c_be_rail.iter().enumerate() {
        for (j, y) in row.iter().enumerate() {
            c_err = c_err.max((c[(i, j)] - y).abs());
        }
    }
    let r_rail = [0, 1, 2].map(|k| r0[k] + d * s[k]);
    let r_err = norm(&sub(&r, &r_rail)) / norm(&r_rail);
    let v_err = norm(&sub(&vel, &s.map(|x| v * x))) / v;
    eprintln!(
        "hand-over to six_dof_quaternion: position {r_err:e}, velocity {v_err:e} (relative), \
         attitude {c_err:e}"
    );
    assert!(
        r_err < 1e-9 && v_err < 1e-9 && c_err < 1e-9,
        "{r_err:e} {v_err:e} {c_err:e}"
    );

    let end = event(&summary, "flight");
    let r = as3(values(end, "motion.position_eci"));
    let v2 = {
        let v = as3(values(end, "motion.velocity_eci"));
        dot(&v, &v)
    };
    let expected = 2.0 * thrust / m * dot(&s, &sub(&r, &r0))
        - 2.0 * gm * reciprocal_difference(r0_len, norm(&r));
    let e_err = (v2 - expected).abs() / expected;
    eprintln!("six_dof_quaternion flight: energy integral {e_err:e} (relative, of v^2)");
    assert!(e_err < 1e-8, "{e_err:e}");
}

/// Earth constants of a pad fixture: (GM, a, Omega).
fn earth(model: &Value) -> (f64, f64, f64) {
    let e = &model["earth"];
    (
        e["gm"].as_f64().unwrap(),
        e["semi_major_axis"].as_f64().unwrap(),
        e["rotation_rate"].as_f64().unwrap(),
    )
}

/// The fixture's pad phase with thrust T0 + Tdot t: lift-off at t* = (m g_eff - T0) / Tdot
/// (g_eff = GM/a^2 - Omega^2 a at the equator), 1 s for the fixture's numbers; without the
/// centrifugal term it would be 2 s.
#[test]
fn pad_liftoff_fires_when_thrust_first_exceeds_weight_including_centrifugal() {
    let model = load("pad_liftoff.json");
    let (gm, a, omega) = earth(&model);
    let m = param(&model, "mass", "mass");
    let t0 = model["models"]["thrust"]["params"]["force_body"][0]
        .as_f64()
        .unwrap();
    let rate = model["models"]["thrust"]["params"]["force_rate_body"][0]
        .as_f64()
        .unwrap();
    let (g, c) = (gm / (a * a), omega * omega * a);
    let t_star = (m * (g - c) - t0) / rate;
    let t_without_centrifugal = (m * g - t0) / rate;
    let (_dir, summary) = run(&model, "pad-ramp");
    let t = event(&summary, "pad")["time"].as_f64().unwrap();
    eprintln!(
        "pad ramp: lift-off at t = {t} s; T = m g_eff at {t_star} s (at {t_without_centrifugal} \
         s without the centrifugal term)"
    );
    // the indicator is linear in t: located to the host's time tolerance (1e-15 s); the
    // closed form loses 300 ulps to the cancellation m g - T0 ~ m Omega^2 a
    assert!((t - t_star).abs() < 1e-9, "{t} vs {t_star}");
    assert!((t_without_centrifugal - t_star - 1.0).abs() < 1e-9);

    // after lift-off the excess thrust grows as Tdot (t - t*): v_up = (Tdot/m) tau^2 / 2, plus
    // the first-order gain of the falling gravitation, (2 g / a) (Tdot/m) tau^4 / 24 (4e-9 m/s,
    // 2.5e-7 relative); Coriolis and the centrifugal gradient change it by < 1e-10 relative
    let end = event(&summary, "flight");
    let tau = end["time"].as_f64().unwrap() - t;
    let k = rate / m;
    let v_up_exact = k * tau * tau / 2.0 + 2.0 * g / a * k * tau.powi(4) / 24.0;
    let v = velocity(&motion_state(end));
    // up at 0 N 0 E is ECEF x
    let v_err = (v[0] - v_up_exact).abs() / v_up_exact;
    eprintln!(
        "pad ramp flight: v_up {} m/s after {tau} s (expected {v_up_exact}): {v_err:e} relative; \
         v_east {} m/s (Coriolis)",
        v[0], v[1]
    );
    assert!(v_err < 1e-7, "{v_err:e}");
}

/// Constant thrust already above the weight: lift-off at the start of the pad phase (the host
/// fires a condition that holds at entry). On the rotating Earth the thrust m (g - Omega^2 a /
/// 2) is below m g, so this fires at once only because g_eff includes the centrifugal term
/// (without it the event would never fire and the run would stop at max_steps).
#[test]
fn pad_liftoff_at_once_when_thrust_already_exceeds_weight() {
    let base = load("pad_liftoff.json");
    let (gm, a, omega) = earth(&base);
    let m = param(&base, "mass", "mass");
    let g = gm / (a * a);
    for (label, rotation_rate, thrust) in [
        ("non-rotating, T = 1.5 m g", 0.0, 1.5 * m * g),
        (
            "rotating, m (g - Omega^2 a) < T = m (g - Omega^2 a / 2) < m g",
            omega,
            m * (g - 0.5 * omega * omega * a),
        ),
    ] {
        let mut model = base.clone();
        model["earth"]["rotation_rate"] = rotation_rate.into();
        model["models"]["thrust"]["params"]["force_body"] = serde_json::json!([thrust, 0.0, 0.0]);
        model["models"]["thrust"]["params"]["force_rate_body"] = serde_json::json!([0.0, 0.0, 0.0]);
        model["phases"][1]["until"]["time"] = 1.0.into();
        let (_dir, summary) = run(&model, "pad-at-once");
        let t = event(&summary, "pad")["time"].as_f64().unwrap();
        // then free flight for 1 s from rest under the constant excess (T/m - g_eff), plus the
        // first-order gain of the falling gravitation (2 g / a) (T/m - g) tau^3 / 6
        let end = event(&summary, "flight");
        let tau = end["time"].as_f64().unwrap();
        let excess = thrust / m - g + rotation_rate * rotation_rate * a;
        let v_up_exact = excess * tau + 2.0 * g / a * excess * tau.powi(3) / 6.0;
        let v = velocity(&motion_state(end));
        let v_err = (v[0] - v_up_exact).abs() / v_up_exact;
        eprintln!(
            "pad, {label}: lift-off at t = {t} s; v_up after {tau} s {} m/s (expected \
             {v_up_exact}): {v_err:e} relative",
            v[0]
        );
        assert_eq!(t, 0.0, "{label}");
        // the next terms (second order in h/a, Coriolis) are below 1e-9 relative here
        assert!(v_err < 1e-7, "{label}: {v_err:e}");
    }
}
