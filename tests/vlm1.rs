//! The VLM-1 flight model (`flight-models/vlm1/vlm1.json`, issue 6) through the built host:
//! five bodies (the stack on the pad and in the S50-1 burn, the spent S50-1 to the ground, the
//! upper composite in the S50-2 burn, the spent S50-2 to the ground, the S44 + payload to
//! injection).
//!
//! The checks:
//! * it validates, and every body flies to completion; the separated bodies start at their
//!   parent's event;
//! * each separation conserves mass, the centre of mass and the linear momentum (ECI) of the
//!   parent (models.md, "Staging");
//! * the pitch follows the reference of each controlled stage: the deviation in the steady
//!   segments of the programme is below a stated bound, and the deviation right after each
//!   abrupt change of the reference (a corner of the piecewise-linear programme, the separation
//!   for stage 2) is measured and printed;
//! * the paper's 2-3-1 attitude (from the local vertical) of the two `six_dof_euler231` bodies
//!   stays clear of its singularity psi = +-90 deg;
//! * the key figures (burnout states, stage impact points, the injection orbit) are pinned as
//!   regression values from this code at the flight model's own integrator tolerance (rtol
//!   1e-8), to 1e-6 relative.
//!
//! Run with `cargo build --workspace && cargo test -p rts-tests --test vlm1 -- --nocapture` to
//! see the figures.
#![allow(clippy::unwrap_used)]

use rts_tests::{
    col, expect_exit, plugin_dir, row_at, run_rts, value, workspace_root, Bodies, Table, TempDir,
};
use serde_json::Value;
use std::path::PathBuf;
use std::sync::OnceLock;

/// Relative tolerance of the regression pins: the values come from this code at the model's
/// own tolerances (rtol 1e-8), and the host is deterministic, so a change of 1e-6 means the
/// physics, the models, the flight model or the integrator changed. They are not accuracy
/// claims: `rts run --convergence` (tolerances / 10) moves the semi-major axis by 7 m (1e-6)
/// and the S50-2 impact range by 0.13 m (7e-8), the same on every run.
const PIN_RTOL: f64 = 1e-6;

struct Flight {
    model: Value,
    bodies: Bodies,
    seconds: f64,
}

fn model_path() -> PathBuf {
    workspace_root().join("flight-models/vlm1/vlm1.json")
}

fn flight() -> &'static Flight {
    static FLIGHT: OnceLock<Flight> = OnceLock::new();
    FLIGHT.get_or_init(|| {
        let dir = TempDir::new("vlm1");
        let out_dir = dir.path().join("out");
        let start = std::time::Instant::now();
        let out = run_rts([
            "--plugin-dir".as_ref(),
            plugin_dir().as_os_str(),
            "run".as_ref(),
            model_path().as_os_str(),
            "-o".as_ref(),
            out_dir.as_os_str(),
        ]);
        let seconds = start.elapsed().as_secs_f64();
        expect_exit(&out, 0);
        let bodies = Bodies::read(&out_dir);
        let model = serde_json::from_str(&std::fs::read_to_string(model_path()).unwrap()).unwrap();
        println!("VLM-1 flight: {seconds:.2} s wall time (rts run, all five bodies)");
        Flight {
            model,
            bodies,
            seconds,
        }
    })
}

impl std::ops::Deref for Flight {
    type Target = Bodies;
    fn deref(&self) -> &Bodies {
        &self.bodies
    }
}

fn vec3(t: &Table, row: usize, name: &str) -> [f64; 3] {
    [0, 1, 2].map(|i| value(t, row, &format!("{name}[{i}]")))
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Speed relative to the Earth (m/s) and flight-path angle (deg) from the NED velocity.
fn speed_fpa(t: &Table, row: usize) -> (f64, f64) {
    let v = vec3(t, row, "out.velocity_ned_m_s");
    (norm(v), (-v[2]).atan2(v[0].hypot(v[1])).to_degrees())
}

fn pin(failures: &mut Vec<String>, name: &str, actual: f64, expected: f64) {
    println!("  pin {name:<38} {actual:>18.10e}");
    if actual.is_nan() || (actual - expected).abs() > PIN_RTOL * expected.abs() {
        failures.push(format!(
            "{name}: {actual:.12e}, pinned {expected:.12e} (relative change {:.2e})",
            (actual - expected) / expected
        ));
    }
}

#[test]
fn vlm1_validates() {
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "validate".as_ref(),
        model_path().as_os_str(),
    ]);
    expect_exit(&out, 0);
}

#[test]
fn vlm1_bodies_complete_and_separations_conserve_mass_and_momentum() {
    let f = flight();
    for b in f.summary["bodies"].as_array().unwrap() {
        assert_eq!(b["status"], "completed", "{b}");
    }
    let s1 = f.event("stack", "phase:s1_burn");
    let s23 = f.event("upper", "phase:coast");
    for (child, parent, t) in [
        ("s1_spent", "stack", s1),
        ("upper", "stack", s1),
        ("s2_spent", "upper", s23),
        ("orbiter", "upper", s23),
    ] {
        let start = f.body(child)["start_time"].as_f64().unwrap();
        assert_eq!(
            start, t,
            "{child} starts at {start}, {parent}'s event at {t}"
        );
    }
    for (parent, motor, children, t) in [
        ("stack", "s1", ["upper", "s1_spent"], s1),
        ("upper", "s2", ["orbiter", "s2_spent"], s23),
    ] {
        let p = f.table(parent);
        let rp = row_at(p, t);
        let mp = value(p, rp, "mass.mass");
        let xp = value(p, rp, "mass.cm_station");
        let vp = vec3(p, rp, "motion.velocity_eci");
        // The propellant state left at burnout: 0 up to the integration error of the burn
        // (rtol 1e-8 on 12 t over the 84 s curve: 1e-4 to 1e-3 kg). The spent stages carry
        // none, so mass, CM and momentum are conserved up to this residual.
        let residual = value(p, rp, &format!("{motor}.propellant_mass"));
        // Bound: 1e-7 of the 12 t load (ten times the relative tolerance).
        assert!(
            residual.abs() < 1.2e-3,
            "{parent}: {residual} kg left in {motor}"
        );
        let (mut m, mut mx, mut mv) = (0.0, 0.0, [0.0; 3]);
        for c in children {
            let tc = f.table(c);
            let mc = value(tc, 0, "mass.mass");
            let vc = vec3(tc, 0, "motion.velocity_eci");
            m += mc;
            mx += mc * value(tc, 0, "mass.cm_station");
            for i in 0..3 {
                mv[i] += mc * vc[i];
            }
        }
        let dp = norm([0, 1, 2].map(|i| mv[i] - mp * vp[i]));
        println!(
            "separation of {parent} at {t:.3} s: mass {mp:.6} -> {m:.6} kg (residual propellant \
             {residual:.3e} kg), CM station {xp:.6} -> {:.6} m, momentum change {dp:.3e} of \
             {:.6e} kg*m/s",
            mx / m,
            mp * norm(vp)
        );
        // The components are the same numbers in every body: the sums agree to round-off
        // (1e-12 relative) once the residual is taken out; the CM moves by at most the
        // residual's moment about it (arm < 20 m, the vehicle's length); the momentum changes
        // by the residual's momentum plus the round-off of the velocity transfer
        // v + C_IB (w x d) (1e-10 relative).
        // A residual below zero (the burn integrated a little past empty) is held at zero
        // by the mass model: it is not in the parent's mass.
        assert!(
            (m - (mp - residual.max(0.0))).abs() <= 1e-12 * mp,
            "mass {mp} -> {m} (residual {residual} kg)"
        );
        assert!(
            (mx / m - xp).abs() <= residual.abs() * 20.0 / m + 1e-12 * xp,
            "CM {xp} -> {}",
            mx / m
        );
        assert!(
            dp <= residual.abs() * norm(vp) * 1.001 + 1e-10 * mp * norm(vp),
            "momentum changes by {dp}"
        );
    }
}

/// The pitch reference of a controlled body: its programme's corner times (s since the
/// controller was first enabled) and the host time that clock starts at.
fn programme(f: &Flight, body: &str) -> Vec<f64> {
    f.model["bodies"][body]["models"]["ctrl"]["params"]["reference"]["time"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

#[test]
fn vlm1_pitch_follows_the_reference() {
    let f = flight();
    // The controllers' clocks start when they are first enabled: the stack's on the pad at
    // t = 0, the upper composite's at its separation.
    let cases = [
        ("stack", 0.0, f.event("stack", "phase:s1_burn")),
        (
            "upper",
            f.body("upper")["start_time"].as_f64().unwrap(),
            f.event("upper", "phase:s2_burn"),
        ),
    ];
    // After an abrupt change the loop settles in about 4/(zeta omega_n): 1.6 s (stage 1 at
    // lift-off) and 2 s (stage 2 at ignition) (README, "Controller gains"); 5 s is the window
    // in which the deviation after a corner is measured, and the steady segments start 5 s
    // after a corner.
    const SETTLE: f64 = 5.0;
    // The thrust tail-off (the last 6 s of each S50 curve: 0.92 to 0 of the mean thrust)
    // takes the control authority away: the steady segments end TAIL s before burnout.
    const TAIL: f64 = 6.0;
    // Bound on the steady pitch deviation: 1 deg, the usual order of an attitude-control
    // accuracy requirement in the atmospheric phase (a 1 deg thrust misdirection costs
    // 1 - cos 1 deg = 0.015 % of the stage's delta-v, but 1 deg of angle of attack at the 35 kPa
    // of max q is a lateral load of 2.5 kN on this vehicle). This flight's worst steady
    // deviations are 0.10 deg (stage 1) and 0.27 deg (stage 2, the tail of the separation
    // transient).
    const STEADY_BOUND_DEG: f64 = 1.0;
    // Bound on the deviation after an abrupt change: 10 deg. The aerodynamics is linear in
    // the angle of attack (linear_axisymmetric), valid to about 10 deg: beyond that the
    // flight's numbers would not mean anything.
    const TRANSIENT_BOUND_DEG: f64 = 10.0;
    for (body, clock0, burnout) in cases {
        let t = f.table(body);
        let kt = col(t, "sim.time");
        let ke = col(t, "ctrl.attitude_error[1]");
        let ky = col(t, "ctrl.attitude_error[2]");
        let max_in = |a: f64, b: f64, k: usize| -> Option<f64> {
            t.rows
                .iter()
                .filter(|r| r[kt] >= a && r[kt] <= b && r[kt] <= burnout)
                .map(|r| r[k].abs().to_degrees())
                .reduce(f64::max)
        };
        let corners = programme(f, body);
        println!("{body}: pitch deviation from the reference (deg), burnout at {burnout:.3} s");
        for &c in &corners {
            let a = clock0 + c;
            if a >= burnout {
                continue;
            }
            let dev = max_in(a, a + SETTLE, ke).unwrap();
            println!(
                "  after the corner at {c:5.1} s (t = {a:6.1} s): max |pitch deviation| \
                 {dev:.4} deg within {SETTLE} s"
            );
            assert!(dev < TRANSIENT_BOUND_DEG, "{body}: {dev} deg after {c} s");
        }
        let mut worst: f64 = 0.0;
        for w in corners.windows(2) {
            let a = clock0 + w[0] + SETTLE;
            let b = (clock0 + w[1]).min(burnout - TAIL);
            if let Some(dev) = max_in(a, b, ke) {
                println!(
                    "  steady segment {a:6.1} .. {b:6.1} s: max |pitch deviation| {dev:.4} deg"
                );
                worst = worst.max(dev);
            }
        }
        let yaw = max_in(clock0 + SETTLE, burnout - TAIL, ky).unwrap();
        let tail = max_in(burnout - TAIL, burnout, ke).unwrap();
        println!(
            "  worst steady pitch deviation {worst:.4} deg (bound {STEADY_BOUND_DEG}); yaw \
             {yaw:.4} deg; during the tail-off {tail:.4} deg"
        );
        assert!(
            worst < STEADY_BOUND_DEG,
            "{body}: steady deviation {worst} deg"
        );
        assert!(
            yaw < STEADY_BOUND_DEG,
            "{body}: steady yaw deviation {yaw} deg"
        );
    }
}

#[test]
fn vlm1_attitude_clear_of_the_231_singularity() {
    let f = flight();
    // psi, the middle 2-3-1 angle from the geocentric local vertical, is singular at +-90 deg
    // (body x horizontal pointing east or west). Bound: 60 deg, i.e. a margin of 30 deg, where
    // 1/cos(psi) (the gain of the singular kinematics) is 2.
    for body in ["stack", "upper"] {
        assert_eq!(
            f.model["bodies"][body]["models"]["motion"]["kind"],
            "six_dof_euler231"
        );
        let t = f.table(body);
        let k = col(t, "motion.euler231[1]");
        let worst = t
            .rows
            .iter()
            .map(|r| r[k].abs().to_degrees())
            .fold(0.0, f64::max);
        println!("{body}: max |psi| (2-3-1) {worst:.3} deg");
        assert!(worst < 60.0, "{body}: |psi| reaches {worst} deg");
    }
}

#[test]
fn vlm1_key_figures() {
    let f = flight();
    let mut failures = Vec::new();
    let fail = &mut failures;
    println!("VLM-1 key figures (run time {:.2} s)", f.seconds);

    // Burnout states: stack at the S50-1 burnout, upper composite at the S50-2 burnout, the
    // S44 composite at the S44 burnout (injection).
    let burnouts = [
        ("stack", "phase:s1_burn", S1_BURNOUT),
        ("upper", "phase:s2_burn", S2_BURNOUT),
        ("orbiter", "phase:s3_burn", S3_BURNOUT),
    ];
    for (body, event, pins) in burnouts {
        let te = f.event(body, event);
        let t = f.table(body);
        let r = row_at(t, te);
        let (v, fpa) = speed_fpa(t, r);
        let vi = norm(vec3(t, r, "motion.velocity_eci"));
        let got = [
            te,
            value(t, r, "out.altitude_m"),
            v,
            fpa,
            vi,
            value(t, r, "range.ground_range"),
            value(t, r, "out.latitude_deg"),
            value(t, r, "out.longitude_deg"),
            value(t, r, "mass.mass"),
        ];
        println!(
            "{body} burnout: t {:.3} s, altitude {:.3} km, speed {:.3} m/s (inertial {:.3}), \
             flight-path angle {:.4} deg, ground range {:.3} km, lat {:.5} deg, lon {:.5} deg, \
             mass {:.3} kg",
            got[0],
            got[1] / 1e3,
            got[2],
            got[4],
            got[3],
            got[5] / 1e3,
            got[6],
            got[7],
            got[8]
        );
        let names = [
            "time",
            "altitude",
            "speed",
            "fpa_deg",
            "speed_eci",
            "range",
            "lat",
            "lon",
            "mass",
        ];
        for k in 0..names.len() {
            pin(
                fail,
                &format!("{body}.burnout.{}", names[k]),
                got[k],
                pins[k],
            );
        }
    }

    // Impact points of the spent stages (phase `fall` ends at geodetic altitude 0, down).
    for (body, pins) in [("s1_spent", S1_IMPACT), ("s2_spent", S2_IMPACT)] {
        let t = f.table(body);
        let r = t.rows.len() - 1;
        let got = [
            value(t, r, "sim.time"),
            value(t, r, "out.latitude_deg"),
            value(t, r, "out.longitude_deg"),
            value(t, r, "range.ground_range"),
            value(t, r, "range.ground_azimuth").to_degrees(),
        ];
        assert!(value(t, r, "out.altitude_m").abs() < 1e-3);
        println!(
            "{body} impact: t {:.3} s, lat {:.5} deg, lon {:.5} deg, range {:.3} km, azimuth \
             {:.3} deg",
            got[0],
            got[1],
            got[2],
            got[3] / 1e3,
            got[4]
        );
        let names = ["time", "lat", "lon", "range", "azimuth_deg"];
        for k in 0..names.len() {
            pin(
                fail,
                &format!("{body}.impact.{}", names[k]),
                got[k],
                pins[k],
            );
        }
    }

    // The injection orbit: osculating elements 10 s after the S44 burnout.
    let t = f.table("orbiter");
    let r = t.rows.len() - 1;
    let names = [
        "semi_major_axis",
        "eccentricity",
        "inclination",
        "raan",
        "argument_of_perigee",
        "apogee_altitude",
        "perigee_altitude",
    ];
    let got = names.map(|n| value(t, r, &format!("orbit.{n}")));
    println!(
        "orbit at t {:.1} s: a {:.3} km, e {:.6}, i {:.4} deg, RAAN {:.4} deg, arg. perigee \
         {:.4} deg, apogee {:.3} km, perigee {:.3} km",
        value(t, r, "sim.time"),
        got[0] / 1e3,
        got[1],
        got[2].to_degrees(),
        got[3].to_degrees(),
        got[4].to_degrees(),
        got[5] / 1e3,
        got[6] / 1e3
    );
    for k in 0..names.len() {
        pin(fail, &format!("orbit.{}", names[k]), got[k], ORBIT[k]);
    }
    assert!(
        failures.is_empty(),
        "regression values changed:\n{}",
        failures.join("\n")
    );
}

// Regression values (this code, flight-models/vlm1/vlm1.json as written by derive.py).
// [time s, altitude m, speed m/s, flight-path angle deg, inertial speed m/s, ground range m,
//  latitude deg, longitude deg, mass kg]
const S1_BURNOUT: [f64; 9] = [
    8.4000000000e+01,
    2.0940798379e+04,
    6.4641139469e+02,
    5.2644617495e+01,
    9.3126144144e+02,
    1.0077360335e+04,
    -2.2461964721e+00,
    -4.4309292201e+01,
    1.5950000000e+04,
];
const S2_BURNOUT: [f64; 9] = [
    1.6800000000e+02,
    1.0179033945e+05,
    5.0253156191e+03,
    9.0479655937e+00,
    5.3365954831e+03,
    1.7981958717e+05,
    -1.0657807633e+00,
    -4.3334051160e+01,
    2.5500000000e+03,
];
const S3_BURNOUT: [f64; 9] = [
    2.4100000000e+02,
    1.3273513471e+05,
    7.9316410874e+03,
    1.6358206579e-01,
    8.2440846189e+03,
    6.1778980349e+05,
    1.9756275143e+00,
    -4.0813285984e+01,
    4.1500000000e+02,
];
// [time s, latitude deg, longitude deg, ground range m, azimuth deg]
const S1_IMPACT: [f64; 5] = [
    3.8642540108e+02,
    -2.1904750731e+00,
    -4.4263671359e+01,
    1.8059578874e+04,
    3.9391028333e+01,
];
const S2_IMPACT: [f64; 5] = [
    8.6319539701e+02,
    1.1666548816e+01,
    -3.2587017400e+01,
    2.0225684355e+06,
    3.9888965157e+01,
];
// [a m, e, i rad, RAAN rad, argument of perigee rad, apogee altitude m, perigee altitude m]
const ORBIT: [f64; 7] = [
    7.3168333948e+06,
    1.1018443152e-01,
    8.3067611196e-01,
    5.5571300527e+00,
    2.0579427153e-02,
    1.7448975229e+06,
    1.3249526665e+05,
];
