//! Closed-form flight tests through the built host, over the test-only `flat_earth` (uniform
//! gravity, non-rotating: its frame is the inertial frame of `six_dof_quaternion`) and with the
//! test-only `linear_drag`:
//!
//! * `tsiolkovsky.json`: a constant-thrust burn in vacuum without gravity; the speed at the
//!   motor's burnout event against delta-v = g0 Isp ln(m0/m1);
//! * `linear_drag_ascent.json`: a vertical ascent with constant thrust, constant mass, linear
//!   drag and uniform gravity against v(t) = (T/m - g)/k (1 - e^(-k t)) and its integral;
//! * `spin_up.json`: a constant roll couple on a constant roll inertia against p = L t / I_x;
//! * `boost_us76_ascent.json`: a variable-mass vertical boost with the thrust altitude
//!   correction (us76 pressure at the flat-Earth altitude) and quadratic drag, against an
//!   independent RK4 integration written here, and the delivered thrust against
//!   F_ref + (p_ref - p) A_e at every output row;
//! * and that `flat_earth` refuses a rotating Earth.
//!
//! Each fixture states its integrator (dopri5, rtol 1e-12, absolute tolerances 1e-9 m,
//! 1e-11 m/s, 1e-13 for the quaternion and rates): the closed forms are checked to tolerances
//! that this integration meets with a margin of 10 or more (measured values are printed with
//! `--nocapture`). The phases end at the comparison times (a time condition stops a step
//! exactly there, and summary.json records every state at each phase end).
#![allow(clippy::unwrap_used)]

use rts_tests::col as column;
use rts_tests::{event_state as state, load_fixture as load, phase_event as event};
use rts_tests::{
    expect_exit, fixture, fly_model, plugin_dir, plugin_library, read_summary, run_rts,
};
use rts_tests::{Table, TempDir};
use serde_json::Value;

/// The default `g0` of `fixed_motor` (standard gravity), m/s^2.
const G0: f64 = 9.80665;

/// Run the built host on `model` in a fresh folder; return the folder (kept alive while the
/// caller reads it), the summary and the CSV time history of the body.
fn run(model: &Value, label: &str) -> (TempDir, Value, Table) {
    let flown = fly_model(model, label, 0);
    let (summary, table) = (flown.summary(), flown.table("vehicle"));
    (flown.dir, summary, table)
}

fn time(record: &Value) -> f64 {
    record["time"].as_f64().unwrap()
}

fn param(model: &Value, instance: &str, key: &str) -> f64 {
    model["models"][instance]["params"][key]
        .as_f64()
        .unwrap_or_else(|| panic!("no number {instance}.params.{key}"))
}

fn rel(got: f64, expected: f64) -> f64 {
    (got - expected).abs() / expected.abs()
}

/// Tsiolkovsky: a constant thrust T with the flow mdot = T / (g0 Isp) from rest in vacuum
/// without gravity gives, at burnout, v = g0 Isp ln(m0/m1) and the distance
/// z = g0 Isp t_b - (g0 Isp m1 / mdot) ln(m0/m1), with m1 = m0 - mdot t_b.
#[test]
fn tsiolkovsky_delta_v_in_vacuum_without_gravity() {
    let model = load("tsiolkovsky.json");
    let (_dir, summary, _) = run(&model, "tsiolkovsky");
    let motor = &model["models"]["booster"]["params"];
    let thrust = motor["thrust"]["thrust"][0].as_f64().unwrap();
    let t_burn = motor["thrust"]["time"][1].as_f64().unwrap();
    let isp = param(&model, "booster", "isp_vacuum");
    let mp0 = param(&model, "booster", "propellant_mass");
    let dry = model["models"]["mass"]["params"]["components"][0]["mass"]
        .as_f64()
        .unwrap();
    assert_eq!(param(&model, "earth", "gravity"), 0.0);
    let c = G0 * isp;
    let mdot = thrust / c;
    let m0 = dry + mp0;
    let m1 = m0 - mdot * t_burn;
    let dv = c * (m0 / m1).ln();
    let z = c * t_burn - c * m1 / mdot * (m0 / m1).ln();

    let burnout = event(&summary, "burn");
    let t = time(burnout);
    let v = state(burnout, "motion.velocity_eci");
    let r = state(burnout, "motion.position_eci");
    let mp1 = state(burnout, "booster.propellant_mass")[0];
    let dv_err = rel(v[2], dv);
    let z_err = rel(r[2], z);
    let mp_err = rel(mp1, m1 - dry);
    eprintln!(
        "tsiolkovsky: burnout at t = {t} s (table end {t_burn} s); delta-v {} m/s vs \
         g0 Isp ln(m0/m1) = {dv} m/s: {dv_err:e} relative; distance {} m vs {z} m: {z_err:e}; \
         propellant left {mp1} kg vs {}: {mp_err:e}; horizontal velocity {:?} m/s",
        v[2],
        r[2],
        m1 - dry,
        &v[0..2]
    );
    // The burnout indicator is linear in t: located on the dense output to the host's time
    // tolerance.
    assert!((t - t_burn).abs() < 1e-9, "burnout at {t} s");
    // The requirement: delta-v to 1e-6 relative (measured ~6e-15: the host lands on
    // the event with steps that end there, so rtol 1e-12 sets the error).
    assert!(dv_err < 1e-6, "delta-v {dv_err:e}");
    // The distance and the propellant at the event (measured ~3e-14 and ~4e-15): rtol 1e-12
    // with a factor-10 margin for the accumulation over the steps, 1e-11.
    assert!(z_err < 1e-11, "distance {z_err:e}");
    assert!(mp_err < 1e-11, "propellant {mp_err:e}");
    // The thrust is along body x = flat z: the horizontal components are rounding of the
    // attitude quaternion (|q0^2 - qv.qv| ~ 1e-16) times the speed.
    assert!(v[0].abs().max(v[1].abs()) < 1e-12 * dv, "{v:?}");
}

/// A flat Earth does not rotate: a flight model with a rotation rate is refused before t = 0
/// (exit code 6, the run error of a model's initialise), naming the constant.
#[test]
fn flat_earth_refuses_a_rotating_earth() {
    let mut model = load("tsiolkovsky.json");
    model["earth"]["rotation_rate"] = 7.292115e-5.into();
    let dir = TempDir::new("flat-rotating");
    let path = dir.path().join("flight.json");
    std::fs::write(&path, serde_json::to_string_pretty(&model).unwrap()).unwrap();
    let out_dir = dir.path().join("out");
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "run".as_ref(),
        path.as_os_str(),
        "-o".as_ref(),
        out_dir.as_os_str(),
    ]);
    let error = expect_exit(&out, 6);
    assert!(
        error.contains("`earth`") && error.contains("earth_rotation_rate"),
        "{error}"
    );
}

/// Vertical ascent with constant thrust T, mass m, gravity g and the linear drag -k m v from
/// rest: v(t) = a/k (1 - e^(-k t)) and z(t) = a/k (t - (1 - e^(-k t))/k), a = T/m - g.
#[test]
fn linear_drag_ascent_matches_the_closed_form() {
    let model = load("linear_drag_ascent.json");
    let (_dir, summary, table) = run(&model, "linear-drag");
    let thrust = model["models"]["thrust"]["params"]["force_body"][0]
        .as_f64()
        .unwrap();
    let m = param(&model, "mass", "mass");
    let g = param(&model, "earth", "gravity");
    let k = param(&model, "drag", "k");
    let a = thrust / m - g;
    // -expm1(-k t) = 1 - e^(-k t) without cancellation; k t + expm1(-k t) ~ (k t)^2 / 2 loses
    // at most one digit for k t >= 0.2.
    let v_exact = |t: f64| -a / k * (-k * t).exp_m1();
    let z_exact = |t: f64| a / (k * k) * (k * t + (-k * t).exp_m1());

    let mut worst: f64 = 0.0;
    for (phase, t_end) in [
        ("t1", 1.0),
        ("t2", 2.0),
        ("t5", 5.0),
        ("t10", 10.0),
        ("t20", 20.0),
    ] {
        let record = event(&summary, phase);
        let t = time(record);
        assert_eq!(t, t_end, "phase {phase} ends at its time");
        let v = state(record, "motion.velocity_eci");
        let r = state(record, "motion.position_eci");
        let (ev, ez) = (rel(v[2], v_exact(t)), rel(r[2], z_exact(t)));
        eprintln!(
            "linear drag, t = {t} s: v {} m/s (exact {}) {ev:e}; z {} m (exact {}) {ez:e}",
            v[2],
            v_exact(t),
            r[2],
            z_exact(t)
        );
        worst = worst.max(ev).max(ez);
        // body x = flat z: no horizontal motion beyond rounding
        assert!(v[0].abs().max(v[1].abs()) < 1e-12 * v[2], "{v:?}");
        assert!(r[0].abs().max(r[1].abs()) < 1e-12 * r[2], "{r:?}");
    }
    // Exact solution: 1e-8 relative at every phase end (measured ~1e-12).
    assert!(worst < 1e-8, "worst relative error {worst:e}");

    // The CSV rows between the phase ends come from the dense output (a 4th-order
    // interpolant of the 5th-order steps): 1e-8 too, at every row after the first second
    // (before it v and z are small and the absolute tolerances dominate: 1e-7 there).
    let (ct, cv, cz) = (
        column(&table, "sim.time"),
        column(&table, "motion.velocity_eci[2]"),
        column(&table, "motion.position_eci[2]"),
    );
    let mut worst_row: f64 = 0.0;
    for row in &table.rows {
        let t = row[ct];
        if t == 0.0 {
            assert_eq!((row[cv], row[cz]), (0.0, 0.0));
            continue;
        }
        let e = rel(row[cv], v_exact(t)).max(rel(row[cz], z_exact(t)));
        let tol = if t < 1.0 { 1e-7 } else { 1e-8 };
        assert!(e < tol, "row t = {t} s: {e:e}");
        worst_row = worst_row.max(e);
    }
    eprintln!(
        "linear drag: {} CSV rows, worst relative error {worst_row:e}",
        table.rows.len()
    );
}

/// Spin-up: a constant roll couple L on the principal roll inertia I_x from rest gives
/// p(t) = L t / I_x and the roll angle phi(t) = L t^2 / (2 I_x) while the motors burn; after
/// burnout (motors disabled) p is constant and phi grows linearly.
#[test]
fn spin_up_gives_the_analytic_roll_rate() {
    let model = load("spin_up.json");
    let (_dir, summary, _) = run(&model, "spin-up");
    let torque = &model["models"]["spin"]["params"]["torque"];
    let l = torque["torque"][0].as_f64().unwrap();
    let t_burn = torque["time"][1].as_f64().unwrap();
    let ix = model["models"]["mass"]["params"]["inertia_diag"][0]
        .as_f64()
        .unwrap();
    let p_exact = |t: f64| l * t.min(t_burn) / ix;
    let phi_exact = |t: f64| {
        let tb = t.min(t_burn);
        l * tb * tb / (2.0 * ix) + p_exact(t_burn) * (t - tb)
    };
    // The launch attitude C_B0 (body x up): C_BI(t) = R1(phi) C_B0, so the roll angle is that
    // of C_BI C_B0^T.
    let c0: Vec<f64> = model["models"]["launch_attitude"]["params"]["value"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (phase, t_end) in [("t1", 1.0), ("t2_5", 2.5), ("spin", 4.0), ("coast", 6.0)] {
        let record = event(&summary, phase);
        let t = time(record);
        assert!((t - t_end).abs() < 1e-9, "{phase} ends at {t} s");
        let w = state(record, "motion.rate_inertial_body");
        let e_p = rel(w[0], p_exact(t));
        let q = state(record, "motion.quaternion_body_from_eci");
        let mut x = state(record, "motion.position_eci");
        x.extend(state(record, "motion.velocity_eci"));
        x.extend(&q);
        x.extend(&w);
        let s = rts_dynamics::quaternion_eom::QuaternionState::from_slice(&x).unwrap();
        let c = s.dcm_body_from_eci();
        // M = C_BI C_B0^T = R1(phi): M[1][1] = cos phi, M[1][2] = sin phi
        let m = |i: usize, j: usize| (0..3).map(|k| c[(i, k)] * c0[3 * j + k]).sum::<f64>();
        let phi = m(1, 2).atan2(m(1, 1));
        let d_phi = (phi - phi_exact(t)).sin().asin();
        let off_axis = m(0, 0) - 1.0;
        eprintln!(
            "spin-up, t = {t} s: p {} rad/s (L t / I_x = {}) {e_p:e} relative; q, r {:?}; roll \
             angle error {d_phi:e} rad of {} rad; M[0][0] - 1 = {off_axis:e}",
            w[0],
            p_exact(t),
            &w[1..3],
            phi_exact(t)
        );
        // p is linear (then constant) in t: exact up to rounding, also at the burnout event,
        // which the host lands on with steps ending there (measured ~2e-15). The issue's
        // requirement is 1e-9; 1e-12 keeps a margin over rounding and still catches an event
        // state taken from a step straddling the torque's end (that gave ~4e-11).
        assert!(e_p < 1e-12, "p {e_p:e}");
        // Euler's equations about a principal axis: no rate appears about the others.
        assert!(w[1].abs().max(w[2].abs()) < 1e-15, "{w:?}");
        // The angle comes from the integrated quaternion (atol 1e-13, rtol 1e-12, up to 40
        // rad of roll; measured ~1e-13 rad, 8e-10 rad at 6 s from the rate error at burnout
        // times the 2 s coast): 1e-9 relative of phi.
        assert!(d_phi.abs() < 1e-9 * phi_exact(t), "roll angle {d_phi:e}");
        assert!(
            off_axis.abs() < 1e-12,
            "the body x axis moved: {off_axis:e}"
        );
    }
}

/// The boost of `boost_us76_ascent.json` as an independent ODE in (z, v), integrated with
/// classical RK4. The propellant is linear in time (constant flow until the table end), so it
/// is evaluated in closed form at each stage time instead of integrated: a constant
/// increment added 10^5 times would accumulate a biased rounding of ~1e-11.
struct Boost {
    f_ref: f64,
    p_ref: f64,
    exit_area: f64,
    mdot: f64,
    mp0: f64,
    t_burn: f64,
    dry: f64,
    g: f64,
    cd_s: f64,
}

impl Boost {
    fn pressure_density(z: f64) -> (f64, f64) {
        let s = rts_environment::us76::us76(z).unwrap();
        (s.pressure_pa, s.density_kg_m3)
    }

    /// Propellant left at time t, kg.
    fn propellant(&self, t: f64) -> f64 {
        self.mp0 - self.mdot * t.min(self.t_burn)
    }

    /// dz/dt and dv/dt at time t: thrust max(0, F_ref + p_ref A_e - p(z) A_e) while burning,
    /// drag rho v |v| S cd / 2, uniform gravity.
    fn rate(&self, t: f64, y: [f64; 2], burning: bool) -> [f64; 2] {
        let [z, v] = y;
        let (p, rho) = Self::pressure_density(z);
        let f = if burning {
            (self.f_ref + self.p_ref * self.exit_area - p * self.exit_area).max(0.0)
        } else {
            0.0
        };
        let drag = 0.5 * rho * v * v.abs() * self.cd_s;
        [v, (f - drag) / (self.dry + self.propellant(t)) - self.g]
    }

    /// `n` RK4 steps from (t0, y0) to t1.
    fn rk4(&self, t0: f64, y0: [f64; 2], t1: f64, n: usize, burning: bool) -> [f64; 2] {
        let h = (t1 - t0) / n as f64;
        let add = |y: [f64; 2], k: [f64; 2], s: f64| [y[0] + s * k[0], y[1] + s * k[1]];
        let mut y = y0;
        for i in 0..n {
            let t = t0 + i as f64 * h;
            let k1 = self.rate(t, y, burning);
            let k2 = self.rate(t + h / 2.0, add(y, k1, h / 2.0), burning);
            let k3 = self.rate(t + h / 2.0, add(y, k2, h / 2.0), burning);
            let k4 = self.rate(t + h, add(y, k3, h), burning);
            y = [0, 1].map(|j| y[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]));
        }
        y
    }
}

/// Variable-mass vertical boost through the US 1976 atmosphere with the thrust altitude
/// correction and quadratic drag, against the RK4 integration of the same ODE (with the same
/// us76 functions); and the delivered thrust at every output row against
/// F_ref + (p_ref - p) A_e with the pressure the host's atmosphere model gave.
#[test]
fn boost_through_us76_matches_an_independent_rk4_integration() {
    let model = load("boost_us76_ascent.json");
    let (_dir, summary, table) = run(&model, "boost-us76");
    let motor = &model["models"]["booster"]["params"];
    let f_ref = motor["thrust"]["thrust"][0].as_f64().unwrap();
    let t_burn = motor["thrust"]["time"][1].as_f64().unwrap();
    let exit_area = param(&model, "booster", "exit_area");
    let isp = param(&model, "booster", "isp_vacuum");
    let mp0 = param(&model, "booster", "propellant_mass");
    assert_eq!(motor["reference"], "sea_level");
    // fixed_motor's default reference pressure (a sea-level test stand)
    let p_ref = 101_325.0;
    let boost = Boost {
        f_ref,
        p_ref,
        exit_area,
        mdot: (f_ref + p_ref * exit_area) / (G0 * isp),
        mp0,
        t_burn,
        dry: model["models"]["mass"]["params"]["components"][0]["mass"]
            .as_f64()
            .unwrap(),
        g: param(&model, "earth", "gravity"),
        cd_s: param(&model, "aero", "cd") * param(&model, "aero", "reference_area"),
    };
    let t_end = model["phases"][4]["until"]["time"].as_f64().unwrap();

    // The reference: RK4 from phase end to phase end with h = 1.25e-4 s (16000 steps per
    // 2 s), and again with half the step: their difference (printed; ~16/15 of the error of
    // the coarser one) shows it converged far below the tolerances used.
    let segments = [
        ("t2", 2.0, true),
        ("t4", 4.0, true),
        ("t6", 6.0, true),
        ("boost", t_burn, true),
        ("coast", t_end, false),
    ];
    let reference = |steps_per_second: usize| {
        let mut y = [0.0, 0.0];
        let mut t0 = 0.0;
        let mut out = Vec::new();
        for (_, t1, burning) in segments {
            let n = ((t1 - t0) * steps_per_second as f64).round() as usize;
            y = boost.rk4(t0, y, t1, n, burning);
            out.push([y[0], y[1], boost.propellant(t1)]);
            t0 = t1;
        }
        out
    };
    let coarse = reference(8_000);
    let fine = reference(16_000);
    let mut ref_change: f64 = 0.0;
    for (a, b) in coarse.iter().zip(&fine) {
        for i in 0..3 {
            ref_change = ref_change.max(rel(a[i], b[i]));
        }
    }
    eprintln!("RK4 reference: halving the step changes it by {ref_change:e} (relative)");
    assert!(
        ref_change < 1e-12,
        "RK4 reference not converged: {ref_change:e}"
    );

    let burnout = time(event(&summary, "boost"));
    assert!((burnout - t_burn).abs() < 1e-9, "burnout at {burnout} s");
    for ((phase, t_phase, burning), expected) in segments.iter().zip(&fine) {
        let record = event(&summary, phase);
        let t = time(record);
        assert!((t - t_phase).abs() < 1e-9, "{phase} ends at {t} s");
        let z = state(record, "motion.position_eci")[2];
        let v = state(record, "motion.velocity_eci")[2];
        let mp = state(record, "booster.propellant_mass")[0];
        let errors = [
            rel(z, expected[0]),
            rel(v, expected[1]),
            rel(mp, expected[2]),
        ];
        let worst = errors.iter().fold(0.0_f64, |w, e| w.max(*e));
        eprintln!(
            "us76 boost, end of {phase} at t = {t} s: z {z} m, v {v} m/s, propellant {mp} kg; \
             RK4 {expected:?}; relative differences (z, v, m_p) {errors:?}"
        );
        // Up to and including the burnout event (where the host lands with steps ending
        // there) the two integrations differ by their errors, dopri5 at rtol 1e-12 (measured
        // ~3e-13): 1e-10. In the coast, 1e-8: it starts at exactly the table end, where the
        // motor still gives its last point (zero only after it), so the first stage of the
        // restarted integrator sees the full thrust and flow over a fraction of its first step
        // (measured ~3e-10 of the propellant at 12 s).
        let tol = if *burning || *phase == "boost" {
            1e-10
        } else {
            1e-8
        };
        assert!(worst < tol, "{phase}: host vs RK4 {worst:e}");
    }

    // Thrust altitude correction at every row of the burn (rows at and after the burnout
    // event have no thrust): the motor's thrust is F_ref + (p_ref - p) A_e with the us76
    // pressure of the flat-Earth altitude. The same operations on nearly the same values:
    // 1e-12 relative.
    let (ct, cf, cp, cz) = (
        column(&table, "sim.time"),
        column(&table, "booster.thrust"),
        column(&table, "atm.pressure"),
        column(&table, "motion.position_ecef[2]"),
    );
    let mut rows = 0;
    let mut worst_thrust: f64 = 0.0;
    for row in &table.rows {
        let (t, f, p, z) = (row[ct], row[cf], row[cp], row[cz]);
        let (p_model, _) = Boost::pressure_density(z);
        assert!(
            rel(p, p_model) < 1e-14,
            "t = {t} s: pressure {p} vs us76({z}) {p_model}"
        );
        if t < t_burn - 1e-9 {
            let expected = f_ref + (p_ref - p) * exit_area;
            worst_thrust = worst_thrust.max(rel(f, expected));
            rows += 1;
        } else if t > t_burn + 1e-9 {
            assert_eq!(f, 0.0, "t = {t} s: thrust after burnout");
        }
    }
    let first = &table.rows[0];
    eprintln!(
        "thrust altitude correction: {rows} rows, worst {worst_thrust:e}; thrust {} N on the \
         pad (p = {} Pa), {} N at the last boost row",
        first[cf],
        first[cp],
        table.rows.iter().rfind(|r| r[ct] < t_burn - 1e-9).unwrap()[cf]
    );
    assert!(
        rows >= 10 && worst_thrust < 1e-12,
        "{rows} rows, {worst_thrust:e}"
    );
    // On the pad the ambient pressure is the reference: the curve's own thrust.
    assert!(rel(first[cf], f_ref) < 1e-12, "pad thrust {}", first[cf]);
}

/// A thrust curve read from a RASP file named relative to the flight-model file: the host
/// passes the file's folder to the plugin, which resolves `motors/t8.eng` against it. The
/// curve burns out 1.7 s after ignition with the propellant used up (flow proportional to
/// thrust; the state's tolerance, 1e-12 kg, bounds what is left).
#[test]
fn motor_curve_is_read_from_an_eng_file_beside_the_flight_model() {
    plugin_library("propulsion");
    let out_dir = TempDir::new("eng-file");
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "run".as_ref(),
        fixture("eng_file_motor.json").as_os_str(),
        "-o".as_ref(),
        out_dir.path().as_os_str(),
    ]);
    expect_exit(&out, 0);
    let summary = read_summary(out_dir.path());
    let burn = event(&summary, "burn");
    assert!(
        (time(burn) - 1.7).abs() < 1e-9,
        "burnout at {} s",
        time(burn)
    );
    let left = state(burn, "booster.propellant_mass")[0];
    assert!(left.abs() < 1e-9, "propellant left {left} kg");
}
