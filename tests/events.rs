//! Event-location accuracy through the built host: apogees located where a velocity component
//! crosses 0 downwards (`{"variable": "motion.velocity_eci", "index": i, "crosses": 0.0,
//! "direction": "down"}`), against closed forms computed here:
//!
//! * `events_radial_kepler.json`: a drag-free vertical shot from a non-rotating
//!   `spherical_earth`, against the apogee time of the rectilinear (e = 1) Kepler ellipse;
//! * `events_linear_drag_apogee.json`: a vertical shot in uniform gravity (`flat_earth`) with
//!   `linear_drag`, dv/dt = -g - k v, against t = ln(1 + k v0/g)/k;
//! * `events_uniform_gravity_apogee.json`: the same without drag, against t = v0/g.
//!
//! Each fixture has the absolute tolerances 1e-9 m and 1e-12 m/s, far below rtol |y| over
//! the flight, so that the relative tolerance governs (the velocity's only at the apogee
//! itself). The fixtures state rtol 1e-11; each flight is flown again at rtol 1e-8 and its
//! errors are printed (`cargo test -p rts-tests --test events -- --nocapture`), bounded only
//! by a loose sanity check. The states the summary records at the event are checked too.
#![allow(clippy::unwrap_used)]

use rts_tests::fly_model;
use rts_tests::load_fixture as load;
use serde_json::Value;

/// The relative tolerance the fixtures state, and the looser one flown for the report.
const RTOL_TIGHT: f64 = 1e-11;
const RTOL_LOOSE: f64 = 1e-8;

/// What summary.json records of the apogee event.
struct Apogee {
    time: f64,
    position: Vec<f64>,
    velocity: Vec<f64>,
    steps: u64,
    /// Model-graph evaluations of the flight.
    evaluations: u64,
}

/// Both ways of landing on the event (`integrator.event_landing`): integrating again to it,
/// or the dense output the crossing was located on. The event time is located on the dense
/// output either way; the bounds below hold for the state at the event of both.
const LANDINGS: [&str; 2] = ["step", "dense_output"];

/// Fly `model` with its integrator's rtol set to `rtol` and `event_landing` set to `landing`
/// through the built host in a fresh folder; return the single event `phase:apogee` of its
/// single body.
fn fly(model: &Value, rtol: f64, landing: &str, label: &str) -> Apogee {
    let mut model = model.clone();
    model["integrator"]["rtol"] = rtol.into();
    model["integrator"]["event_landing"] = landing.into();
    let summary = fly_model(&model, &format!("{label}-{landing}"), 0).summary();
    assert_eq!(
        summary["provenance"]["integrator"]["event_landing"],
        landing
    );
    let body = &summary["bodies"][0];
    let events = body["events"].as_array().unwrap();
    assert_eq!(events.len(), 1, "one event: {events:?}");
    let record = &events[0];
    assert_eq!(record["name"], "phase:apogee", "{record}");
    let time = record["time"].as_f64().unwrap();
    assert_eq!(body["final_time"].as_f64(), Some(time), "{body}");
    let state = |name: &str| -> Vec<f64> {
        record["states"][name]
            .as_array()
            .unwrap_or_else(|| panic!("no state {name} in {record}"))
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    Apogee {
        time,
        position: state("motion.position_eci"),
        velocity: state("motion.velocity_eci"),
        steps: body["stats"]["steps"].as_u64().unwrap(),
        evaluations: body["evaluations"].as_u64().unwrap(),
    }
}

/// Landing on the dense output saves the step again to the crossing: in a flight that ends
/// at its one event, both landings integrate the same steps up to the crossing, and the
/// step landing then integrates to it once more (a DOPRI5 step, six evaluations).
#[test]
fn dense_output_landing_saves_the_step_to_the_crossing() {
    let model = load("events_radial_kepler.json");
    for rtol in [RTOL_TIGHT, RTOL_LOOSE] {
        let step = fly(&model, rtol, "step", "kepler-evaluations");
        let dense = fly(&model, rtol, "dense_output", "kepler-evaluations");
        eprintln!(
            "rtol {rtol:e}: evaluations {} (step landing), {} (dense output)",
            step.evaluations, dense.evaluations
        );
        assert!(
            dense.evaluations < step.evaluations,
            "rtol {rtol:e}: dense output {} evaluations, step {}",
            dense.evaluations,
            step.evaluations
        );
    }
}

/// (rtol, folder label, landing) of every flight of a test: both tolerances, both landings.
fn flights(name: &str) -> Vec<(f64, String, &'static str)> {
    let mut out = Vec::new();
    for landing in LANDINGS {
        for (rtol, tightness) in [(RTOL_TIGHT, "tight"), (RTOL_LOOSE, "loose")] {
            out.push((rtol, format!("{name}-{tightness}"), landing));
        }
    }
    out
}

fn number(v: &Value, what: &str) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("no number {what}"))
}

/// Element `i` of the 3-vector `value` of a testkit constant model `instance`.
fn constant(model: &Value, instance: &str, i: usize) -> f64 {
    number(
        &model["models"][instance]["params"]["value"][i],
        &format!("{instance}.params.value[{i}]"),
    )
}

/// The components of a 3-vector other than `axis`, which the vertical shots must leave at 0.
fn off_axis(v: &[f64], axis: usize) -> f64 {
    (0..3)
        .filter(|&i| i != axis)
        .map(|i| v[i].abs())
        .fold(0.0, f64::max)
}

/// Composite Simpson rule with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    assert_eq!(n % 2, 0, "Simpson needs an even number of intervals");
    let h = (b - a) / n as f64;
    let inner: f64 = (1..n)
        .map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    h / 3.0 * (f(a) + inner + f(b))
}

/// (a) Radial Kepler. A radial shot from r0 at v0 with GM = mu keeps the energy
/// v^2/2 - mu/r = -mu/r_max, so it stops at r_max = 1/(1/r0 - v0^2/(2 mu)) (the apoapsis of
/// the degenerate ellipse, twice its semi-major axis 1/(2/r0 - v0^2/mu)), after
///
///   t = integral_r0^r_max dr / sqrt(2 mu (1/r - 1/r_max)).
///
/// With r = r_max x and x = sin^2(theta) the integrand is sqrt(r_max^3/(2 mu)) 2 sin^2(theta)
/// d(theta), whose integral from theta0 = asin(sqrt(x0)) to pi/2 gives
///
///   t = sqrt(r_max^3/(2 mu)) [sqrt(x0 (1 - x0)) + arccos(sqrt(x0))],  x0 = r0/r_max.
///
/// Checked independently by quadrature of the same integral after the other substitution
/// r = r_max - u^2, which removes the inverse-square-root singularity at r_max:
/// dt = sqrt(2 r_max (r_max - u^2)/mu) du for u from 0 to sqrt(r_max - r0).
#[test]
fn apogee_of_a_radial_kepler_shot_is_located_to_1e_9_s() {
    let model = load("events_radial_kepler.json");
    let earth = &model["earth"];
    let mu = number(&earth["gm"], "earth.gm");
    let a = number(&earth["semi_major_axis"], "earth.semi_major_axis");
    assert_eq!(earth["flattening"].as_f64(), Some(0.0));
    assert_eq!(earth["rotation_rate"].as_f64(), Some(0.0));
    assert_eq!(model["models"]["earth"]["kind"], "spherical_earth");
    let r0 = constant(&model, "launch_position", 0);
    let v0 = constant(&model, "launch_velocity", 0);
    // The shot starts on the surface, radially, along ECI x (= ECEF x at t = 0).
    assert_eq!(r0, a);
    for i in 1..3 {
        assert_eq!(constant(&model, "launch_position", i), 0.0);
        assert_eq!(constant(&model, "launch_velocity", i), 0.0);
    }

    let r_max = 1.0 / (1.0 / r0 - v0 * v0 / (2.0 * mu));
    let x0 = r0 / r_max;
    let t_ref = (r_max.powi(3) / (2.0 * mu)).sqrt() * ((x0 * (1.0 - x0)).sqrt() + x0.sqrt().acos());
    let dt_du = |u: f64| (2.0 * r_max * (r_max - u * u) / mu).sqrt();
    let u_max = (r_max - r0).sqrt();
    let (q1, q2) = (
        simpson(dt_du, 0.0, u_max, 1000),
        simpson(dt_du, 0.0, u_max, 2000),
    );
    eprintln!(
        "radial Kepler: r0 = {r0} m, v0 = {v0} m/s, r_max = {r_max} m; apogee time {t_ref} s \
         (closed form), Simpson 1000/2000 intervals {q1} s / {q2} s ({:e} / {:e} s from it)",
        q1 - t_ref,
        q2 - t_ref
    );
    // The integrand is analytic and varies by 4% over the interval. Simpson's error falls as
    // h^4 (measured 2.2e-11 s at 200 intervals, 1.3e-12 s at 400): ~4e-14 s at 1000 and
    // ~2e-15 s at 2000, below the rounding of the sums (measured up to 6e-13 s, 2e-15 relative).
    // 1e-13 relative (3.4e-11 s) between the quadratures and the closed form is 30 times
    // finer than the 1e-9 s asked of the host, and catches any slip in the algebra.
    assert!((q1 - q2).abs() < 1e-13 * t_ref, "{q1} vs {q2}");
    assert!((q2 - t_ref).abs() < 1e-13 * t_ref, "{q2} vs {t_ref}");
    // Sanity: more than the uniform-gravity time v0/g0 (gravity weakens with height), less
    // than v0/g_max at r_max.
    assert!(t_ref > v0 * r0 * r0 / mu && t_ref < v0 * r_max * r_max / mu);

    // Gravitation at the apogee: the velocity's rate of change there.
    let g_apogee = mu / (r_max * r_max);
    for (rtol, label, landing) in flights("kepler") {
        let e = fly(&model, rtol, landing, &label);
        let dt = e.time - t_ref;
        let dr = e.position[0] - r_max;
        eprintln!(
            "radial Kepler, rtol {rtol:e}, landing {landing}: apogee at {} s ({} steps), error {dt:e} s; \
             state there: r {} m ({dr:e} m from r_max), v {:?} m/s ({:e} s of flight at the \
             apogee's gravitation)",
            e.time,
            e.steps,
            e.position[0],
            e.velocity,
            e.velocity[0] / g_apogee
        );
        // The ECI y and z components stay exactly 0: the gravitation of a point on the x
        // axis has none, the identity attitude rotates nothing into them and there is no
        // other force. 1e-12 v0 still tolerates rounding of a rotation.
        assert!(off_axis(&e.velocity, 0) <= 1e-12 * v0, "{:?}", e.velocity);
        assert!(off_axis(&e.position, 0) <= 1e-12 * r0, "{:?}", e.position);
        if rtol == RTOL_TIGHT {
            // The requirement: within 1e-9 s at rtol 1e-11 (measured ~3.5e-10 s).
            assert!(
                dt.abs() < 1e-9,
                "apogee {dt:e} s from the radial-Kepler time"
            );
            // The state logged is the integrated solution at the located time, whose own
            // zero of v differs from the located time only by the dense output's error in
            // the last step (no global error): 1e-10 s of flight, a tenth of the time
            // requirement (measured ~9e-12 s).
            assert!(
                e.velocity[0].abs() < g_apogee * 1e-10,
                "velocity at the apogee {:e} m/s",
                e.velocity[0]
            );
            // The apogee radius is set by the energy, which the integration keeps to its
            // relative tolerance: rtol r_max = 7e-5 m (measured ~4e-6 m, 6e-13 relative).
            assert!(dr.abs() < RTOL_TIGHT * r_max, "apogee radius {dr:e} m");
        } else {
            // Report only (measured ~7e-8 s, 2.4e-3 m); the sanity bounds are 100 times the
            // relative tolerance of the flight time and of the radius.
            assert!(
                dt.abs() < 100.0 * rtol * t_ref,
                "apogee {dt:e} s at rtol {rtol:e}"
            );
            assert!(dr.abs() < 100.0 * rtol * r_max, "apogee radius {dr:e} m");
        }
    }
}

/// (b) Linear drag. dv/dt = -g - k v from v0 up gives v(t) = (v0 + g/k) e^(-k t) - g/k and
/// z(t) = ((v0 + g/k)(1 - e^(-k t)) - g t)/k, so v = 0 at e^(-k t) = g/(g + k v0):
/// t = ln(1 + k v0/g)/k, at the height z = (v0 - g t)/k.
#[test]
fn apogee_of_a_shot_with_linear_drag_is_located_to_1e_9_s() {
    let model = load("events_linear_drag_apogee.json");
    assert_eq!(model["models"]["earth"]["kind"], "flat_earth");
    assert_eq!(model["models"]["drag"]["kind"], "linear_drag");
    let g = number(&model["models"]["earth"]["params"]["gravity"], "gravity");
    let k = number(&model["models"]["drag"]["params"]["k"], "drag.params.k");
    let v0 = constant(&model, "launch_velocity", 2);
    for i in 0..3 {
        assert_eq!(constant(&model, "launch_position", i), 0.0);
    }
    assert_eq!(constant(&model, "launch_velocity", 0), 0.0);
    assert_eq!(constant(&model, "launch_velocity", 1), 0.0);

    // ln(1 + x) without the rounding of 1 + x.
    let t_ref = (k * v0 / g).ln_1p() / k;
    let z_ref = (v0 - g * t_ref) / k;
    // The closed forms of v(t) and z(t) at t_ref, as a check of the algebra: v vanishes to
    // rounding (of terms ~ v0 + g/k), z agrees to rounding of its terms.
    let v_at = |t: f64| (v0 + g / k) * (-k * t).exp() - g / k;
    let z_at = |t: f64| (-(v0 + g / k) * (-k * t).exp_m1() - g * t) / k;
    eprintln!(
        "linear drag: g = {g} m/s^2, k = {k} 1/s, v0 = {v0} m/s; apogee at {t_ref} s, height \
         {z_ref} m; v(t) there {:e} m/s, z(t) there {:e} m from (v0 - g t)/k",
        v_at(t_ref),
        z_at(t_ref) - z_ref
    );
    assert!(v_at(t_ref).abs() < 1e-13 * (v0 + g / k));
    assert!((z_at(t_ref) - z_ref).abs() < 1e-13 * z_ref);

    for (rtol, label, landing) in flights("drag") {
        let e = fly(&model, rtol, landing, &label);
        let dt = e.time - t_ref;
        let dz = e.position[2] - z_ref;
        eprintln!(
            "linear drag, rtol {rtol:e}, landing {landing}: apogee at {} s ({} steps), error {dt:e} s; state \
             there: z {} m ({dz:e} m from the closed form), v {:?} m/s ({:e} s of flight at g)",
            e.time,
            e.steps,
            e.position[2],
            e.velocity,
            e.velocity[2] / g
        );
        // body x = flat z: no horizontal motion beyond rounding of the attitude.
        assert!(off_axis(&e.velocity, 2) <= 1e-12 * v0, "{:?}", e.velocity);
        assert!(
            off_axis(&e.position, 2) <= 1e-12 * z_ref,
            "{:?}",
            e.position
        );
        if rtol == RTOL_TIGHT {
            // The requirement: within 1e-9 s at rtol 1e-11 (measured ~2e-11 s).
            assert!(dt.abs() < 1e-9, "apogee {dt:e} s from ln(1 + k v0/g)/k");
            // At the apogee dv/dt = -g: the logged velocity is g times the offset between the
            // located time and the integrated solution's own zero, the dense output's error
            // in the last step: 1e-10 s as in (a) (measured ~3e-13 s).
            assert!(
                e.velocity[2].abs() < g * 1e-10,
                "velocity at the apogee {:e} m/s",
                e.velocity[2]
            );
            // The height to the relative tolerance (measured ~1.3e-12 relative).
            assert!(dz.abs() < RTOL_TIGHT * z_ref, "apogee height {dz:e} m");
        } else {
            // Report only (measured ~1.7e-8 s, 2e-6 m); the sanity bounds are 100 times the
            // relative tolerance of the flight time and of the height.
            assert!(
                dt.abs() < 100.0 * rtol * t_ref,
                "apogee {dt:e} s at rtol {rtol:e}"
            );
            assert!(dz.abs() < 100.0 * rtol * z_ref, "apogee height {dz:e} m");
        }
    }
}

/// (c) Uniform gravity without drag: v = v0 - g t vanishes at t = v0/g, at the height
/// v0^2/(2 g). The motion is quadratic in t: every dopri5 step reproduces it exactly (its
/// 5th-order solution and its 4th-degree continuous extension are exact for polynomials of
/// degree <= 4, up to rounding), so the event function on the dense output is the exact
/// line v0 - g t up to rounding (~eps v0 = 1e-14 m/s, i.e. ~1e-15 s), and the located time
/// is the root finder's: it stops on a bracket of 4 eps max(t, 1) = 4.5e-15 s at t ~ 5 s.
/// The 1e-12 s of the issue leaves a margin of 100 over both, at either tolerance.
#[test]
fn apogee_in_uniform_gravity_is_located_to_1e_12_s() {
    let model = load("events_uniform_gravity_apogee.json");
    assert_eq!(model["models"]["earth"]["kind"], "flat_earth");
    assert!(model["models"].get("drag").is_none());
    let g = number(&model["models"]["earth"]["params"]["gravity"], "gravity");
    let v0 = constant(&model, "launch_velocity", 2);
    let t_ref = v0 / g;
    let z_ref = v0 * v0 / (2.0 * g);
    eprintln!("uniform gravity: g = {g} m/s^2, v0 = {v0} m/s; apogee at {t_ref} s, {z_ref} m");
    for (rtol, label, landing) in flights("vacuum") {
        let e = fly(&model, rtol, landing, &label);
        let dt = e.time - t_ref;
        let dz = e.position[2] - z_ref;
        eprintln!(
            "uniform gravity, rtol {rtol:e}, landing {landing}: apogee at {} s ({} steps), error {dt:e} s; state \
             there: z {} m ({dz:e} m), v {:?} m/s",
            e.time, e.steps, e.position[2], e.velocity
        );
        assert!(
            dt.abs() < 1e-12,
            "apogee {dt:e} s from v0/g at rtol {rtol:e}"
        );
        // The state is exact up to rounding too: v = -g dt (1e-11 m/s for 1e-12 s) and z
        // to 1e-12 relative (rounding of a few steps; measured ~1e-16).
        assert!(
            e.velocity[2].abs() < g * 1e-12,
            "velocity at the apogee {:e} m/s",
            e.velocity[2]
        );
        assert!(dz.abs() < 1e-12 * z_ref, "apogee height {dz:e} m");
        assert!(off_axis(&e.velocity, 2) <= 1e-12 * v0, "{:?}", e.velocity);
        assert!(
            off_axis(&e.position, 2) <= 1e-12 * z_ref,
            "{:?}",
            e.position
        );
    }
}
