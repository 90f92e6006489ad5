//! The launch epoch (flight-model field `epoch`, issue 5) through the built host:
//!
//! * `epoch_pad.json`: a vehicle held at rest on a pad (45 N 30 E, 100 m) for an hour. With
//!   the epoch 2026-12-14T12:00:00Z the host publishes `sim.earth_rotation_angle` = theta0 =
//!   262.83 deg (IERS 2010 eq. 5.15 with UT1 = UTC, checked against an exact decimal
//!   evaluation) and the ECI position is `R3(-(theta0 + Omega t)) r_ECEF` (at t = 0:
//!   `R3(-theta0) r_ECEF`); without it ECI = ECEF at t = 0. The ECEF position and the geodetic
//!   outputs are bit-for-bit those of the flight without an epoch (the pad's ECEF outputs do
//!   not depend on the angle).
//! * `epoch_orbit.json`: an eccentric (e = 0.0125) low orbit at i = 51.6 deg flown by
//!   `six_dof_quaternion` (state in ECI) over the J2 Earth with fixed-step RK4. The epoch
//!   turns the ECI frame about Z by theta0: the RAAN of `orbital_elements` is larger by
//!   exactly theta0 (mod 2 pi) and a, e, i, the argument of perigee and the true anomaly, the
//!   ECEF trajectory and the geodetic outputs are those of the flight without an epoch to
//!   rounding.
//! * a bad epoch is a one-line flight-model error (exit code 3) naming the file and the field;
//!   `earth_rotation_angle_deg` overrides the computed angle; the summary's provenance records
//!   the epoch (null without one).
#![allow(clippy::unwrap_used)]

use std::f64::consts::TAU;

use rts_tests::load_fixture as load;
use rts_tests::{expect_exit, fly_model, plugin_dir, plugin_library, run_rts, Table, TempDir};
use serde_json::Value;

/// theta0 of 2026-12-14T12:00:00 UT1 (Tu = 9844 days), rad: 2 pi frac(0.7790572732640 +
/// 1.00273781191135448 Tu) evaluated in 40-digit decimal arithmetic (0.73007772863750112 turn).
const THETA0_2026_12_14: f64 = 4.587_213_657_674_192;

/// WGS-84 rotation rate of the fixtures, rad/s.
const OMEGA: f64 = 7.292_115e-5;

/// Run the built host on `model` in a fresh folder; the folder (kept alive while the caller
/// reads it), the summary and the CSV time history.
fn run(model: &Value, label: &str) -> (TempDir, Value, Table) {
    let flown = fly_model(model, label, 0);
    let (summary, table) = (flown.summary(), flown.table("vehicle"));
    (flown.dir, summary, table)
}

/// The fixture flown as written and without its `epoch`.
fn with_and_without_epoch(name: &str) -> ((TempDir, Value, Table), (TempDir, Value, Table)) {
    let with = load(name);
    let mut without = with.clone();
    assert!(without.as_object_mut().unwrap().remove("epoch").is_some());
    (run(&with, "epoch"), run(&without, "no-epoch"))
}

/// Column `name` of `t` (panics naming it when absent).
fn col(t: &Table, name: &str) -> Vec<f64> {
    let k = t
        .column(name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", t.headers));
    t.rows.iter().map(|r| r[k]).collect()
}

/// Row `row` of the vector `prefix[0..3] [unit]`.
fn vec3(t: &Table, prefix: &str, unit: &str, row: usize) -> [f64; 3] {
    let k = |i: usize| t.column(&format!("{prefix}[{i}] [{unit}]")).unwrap();
    [t.rows[row][k(0)], t.rows[row][k(1)], t.rows[row][k(2)]]
}

/// `R3(-angle) x`: the ECI components of the ECEF vector x when ECEF is at `angle` from ECI.
fn eci_of_ecef(x: [f64; 3], angle: f64) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    [c * x[0] - s * x[1], s * x[0] + c * x[1], x[2]]
}

fn norm(x: [f64; 3]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    norm([a[0] - b[0], a[1] - b[1], a[2] - b[2]])
}

#[test]
fn a_vehicle_at_rest_on_the_pad_is_at_r3_of_minus_theta0_in_eci() {
    let ((_d1, summary, epoch), (_d0, summary0, plain)) = with_and_without_epoch("epoch_pad.json");

    // the host variable and the provenance
    let angle = col(&epoch, "sim.earth_rotation_angle [rad]");
    let theta0 = angle[0];
    assert!(angle.iter().all(|a| *a == theta0));
    // f64 evaluation of eq. 5.15 at Tu = 9844 days: 0.0027 Tu = 27 turns, a few ulps of 27
    // (4e-15 turn, 3e-14 rad); 1e-13 rad bounds it.
    let err = (theta0 - THETA0_2026_12_14).abs();
    eprintln!(
        "theta0 = {theta0} rad ({} deg), {err:e} rad from exact",
        theta0.to_degrees()
    );
    assert!(err < 1e-13, "{theta0} {err:e}");
    assert!(col(&plain, "sim.earth_rotation_angle [rad]")
        .iter()
        .all(|a| a.to_bits() == 0.0f64.to_bits()));
    let p = &summary["provenance"]["epoch"];
    assert_eq!(p["utc"], "2026-12-14T12:00:00Z", "{p}");
    assert_eq!(p["earth_rotation_angle"].as_f64().unwrap(), theta0);
    assert!(summary0["provenance"]["epoch"].is_null());

    let times = col(&epoch, "sim.time [s]");
    assert_eq!(times, col(&plain, "sim.time [s]"));
    assert!(times.len() >= 7 && times[0] == 0.0);
    let mut worst = 0.0f64;
    for (row, t) in times.iter().enumerate() {
        let r = vec3(&epoch, "pad.position_ecef", "m", row);
        // Earth-fixed: the ECEF outputs and the geodetic ones are those without an epoch,
        // bit for bit
        assert_eq!(r, vec3(&plain, "pad.position_ecef", "m", row));
        let omega_x_r = [-OMEGA * r[1], OMEGA * r[0], 0.0];
        // ECI = R3(-(theta0 + Omega t)) r_ECEF, and without the epoch R3(-Omega t) r_ECEF
        // (= r_ECEF at t = 0, exactly); the same product rounded in another order differs by
        // a few ulps of the 4.5e6 m components: 1e-8 m, 1e-14 m/s for the 300 m/s velocity.
        for (table, theta) in [(&epoch, theta0), (&plain, 0.0)] {
            let angle = OMEGA * t + theta;
            let r_eci = vec3(table, "pad.position_eci", "m", row);
            let d = distance(r_eci, eci_of_ecef(r, angle));
            worst = worst.max(d);
            assert!(d < 1e-8, "t = {t}: {d:e} m");
            let v_eci = vec3(table, "pad.velocity_eci", "m/s", row);
            let d = distance(v_eci, eci_of_ecef(omega_x_r, angle));
            assert!(d < 1e-11, "t = {t}: {d:e} m/s");
        }
        if row == 0 {
            assert_eq!(vec3(&plain, "pad.position_eci", "m", 0), r);
            let r_eci = vec3(&epoch, "pad.position_eci", "m", 0);
            // the ECI longitude of the pad at t = 0 is its longitude plus theta0
            let lon_eci = r_eci[1].atan2(r_eci[0]);
            let expected = (30f64.to_radians() + theta0 + std::f64::consts::PI).rem_euclid(TAU)
                - std::f64::consts::PI;
            assert!((lon_eci - expected).abs() < 1e-14, "{lon_eci} {expected}");
        }
    }
    eprintln!("pad: ECI position within {worst:e} m of R3(-(theta0 + Omega t)) r_ECEF");
    for name in [
        "earth.geodetic_latitude [rad]",
        "earth.longitude [rad]",
        "earth.geodetic_altitude [m]",
    ] {
        assert_eq!(col(&epoch, name), col(&plain, name), "{name}");
    }
}

#[test]
fn an_epoch_shifts_the_raan_by_theta0_and_nothing_else() {
    let ((_d1, _, epoch), (_d0, _, plain)) = with_and_without_epoch("epoch_orbit.json");
    let theta0 = col(&epoch, "sim.earth_rotation_angle [rad]")[0];
    assert!((theta0 - THETA0_2026_12_14).abs() < 1e-13);
    let times = col(&epoch, "sim.time [s]");
    assert_eq!(times, col(&plain, "sim.time [s]"));
    assert_eq!(times.last().copied(), Some(3000.0));

    // t = 0: the initial ECI state is the no-epoch one turned by R3(-theta0)
    for (port, unit) in [("motion.position_eci", "m"), ("motion.velocity_eci", "m/s")] {
        let a = vec3(&epoch, port, unit, 0);
        let b = eci_of_ecef(vec3(&plain, port, unit, 0), theta0);
        assert!(distance(a, b) < 1e-14 * norm(b), "{port}: {a:?} {b:?}");
    }

    // Both runs take the same 3000 RK4 steps of the same dynamics in frames turned about Z
    // (J2 is symmetric about Z): they differ by rounding only. A rounding of one ulp (2.2e-16
    // relative) per step accumulating linearly over 3000 steps is 7e-13: 1e-12 relative bounds
    // the state and everything computed from it (positions, a, e, i, the RAAN shift, the
    // geodetic angles in rad, the altitude as 1e-12 of the 6.9e6 m radius, 7e-6 m). The
    // argument of perigee and the true anomaly are the direction of the eccentricity vector,
    // of length e = 0.0125: an error 1e-12 of the vector turns them by 1e-12 / e = 8e-11 rad,
    // bounded by 1e-10. Measured: 7e-15 relative, 5e-13 rad (printed with --nocapture).
    let wrap = |x: f64| (x + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
    let checks: [(&str, f64, bool); 11] = [
        ("elements.semi_major_axis [m]", 1e-12 * 6.9e6, false),
        ("elements.eccentricity [1]", 1e-12, false),
        ("elements.inclination [rad]", 1e-12, false),
        ("elements.argument_of_perigee [rad]", 1e-10, true),
        ("elements.true_anomaly [rad]", 1e-10, true),
        ("elements.apogee_altitude [m]", 1e-12 * 6.9e6, false),
        ("elements.perigee_altitude [m]", 1e-12 * 6.9e6, false),
        ("earth.geodetic_latitude [rad]", 1e-12, false),
        ("earth.longitude [rad]", 1e-12, true),
        ("earth.geodetic_altitude [m]", 1e-12 * 6.9e6, false),
        ("out.altitude_m [m]", 1e-12 * 6.9e6, false),
    ];
    for (name, tolerance, angle) in checks {
        let (a, b) = (col(&epoch, name), col(&plain, name));
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| {
                if angle {
                    wrap(x - y).abs()
                } else {
                    (x - y).abs()
                }
            })
            .fold(0.0f64, f64::max);
        eprintln!("{name}: worst difference {worst:e} (tolerance {tolerance:e})");
        assert!(worst < tolerance, "{name}: {worst:e}");
    }
    // RAAN: larger by exactly theta0, mod 2 pi
    let (a, b) = (
        col(&epoch, "elements.raan [rad]"),
        col(&plain, "elements.raan [rad]"),
    );
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| wrap(x - y - theta0).abs())
        .fold(0.0f64, f64::max);
    eprintln!("RAAN - RAAN without epoch - theta0: worst {worst:e} rad");
    assert!(worst < 1e-12, "{worst:e}");
    // the orbit is not equatorial: the RAAN is well defined
    assert!(col(&plain, "elements.inclination [rad]")[0] > 0.5);

    // ECEF trajectory, Earth-relative velocity, attitude relative to ECEF
    let mut worst = 0.0f64;
    for (row, t) in times.iter().enumerate() {
        for (port, unit) in [
            ("motion.position_ecef", "m"),
            ("motion.velocity_rel_ecef", "m/s"),
        ] {
            let (a, b) = (vec3(&epoch, port, unit, row), vec3(&plain, port, unit, row));
            let d = distance(a, b) / norm(b);
            worst = worst.max(d);
            assert!(d < 1e-12, "{port} at t = {t}: {d:e}");
        }
        // ECI: the no-epoch state turned by R3(-theta0) (theta0 + Omega t against Omega t)
        let a = vec3(&epoch, "motion.position_eci", "m", row);
        let b = eci_of_ecef(vec3(&plain, "motion.position_eci", "m", row), theta0);
        assert!(distance(a, b) < 1e-12 * norm(b));
    }
    for k in 0..9 {
        let name = format!("motion.dcm_body_from_ecef[{k}] [1]");
        let worst = col(&epoch, &name)
            .iter()
            .zip(col(&plain, &name))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-12, "{name}: {worst:e}");
    }
    eprintln!("ECEF position and velocity: worst relative difference {worst:e}");
}

#[test]
fn the_override_sets_the_angle_and_a_bad_epoch_is_one_line() {
    plugin_library("dynamics");
    let mut model = load("epoch_pad.json");
    model["epoch"]["earth_rotation_angle_deg"] = Value::from(90.0);
    model["phases"][0]["until"]["time"] = Value::from(600.0);
    let (_d, summary, table) = run(&model, "epoch-override");
    let angle = col(&table, "sim.earth_rotation_angle [rad]")[0];
    assert_eq!(angle, std::f64::consts::FRAC_PI_2);
    let p = &summary["provenance"]["epoch"];
    assert_eq!(p["source"], "earth_rotation_angle_deg", "{p}");
    assert_eq!(p["earth_rotation_angle_deg"].as_f64().unwrap(), 90.0);

    for (epoch, field) in [
        (
            serde_json::json!({"utc": "2026-12-32T12:00:00Z"}),
            "epoch.utc",
        ),
        (serde_json::json!({"utc": "14/12/2026 12:00"}), "epoch.utc"),
        (
            serde_json::json!({"utc": "2026-12-14T12:00:00Z", "earth_rotation_angle_deg": "x"}),
            "epoch.earth_rotation_angle_deg",
        ),
    ] {
        let mut model = load("epoch_pad.json");
        model["epoch"] = epoch;
        let dir = TempDir::new("epoch-bad");
        let path = dir.path().join("bad_epoch.json");
        std::fs::write(&path, serde_json::to_string_pretty(&model).unwrap()).unwrap();
        let out = run_rts([
            "--plugin-dir".as_ref(),
            plugin_dir().as_os_str(),
            "validate".as_ref(),
            path.as_os_str(),
        ]);
        let line = expect_exit(&out, 3);
        assert!(line.contains("bad_epoch.json"), "{line}");
        assert!(line.contains(field), "{line}");
        eprintln!("{line}");
    }
}
