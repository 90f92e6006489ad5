//! NASA NESC 6-DOF atmospheric check-cases (NASA/TM-2015-218675) flown through the built host
//! and the plugin libraries, compared at every reference time with the reference the NESC
//! README (`shared/reference/nesc/README.md`, "Which reference to compare each case with")
//! names. Tolerances are those of the foundation issue; the README's measured spread between
//! the core simulations is well below each of them.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::path::PathBuf;

use rts_tests::{plugin_dir, run_rts, shared_dir, workspace_root, Table};

struct Case {
    /// Flight model under flight-models/nesc.
    model: &'static str,
    /// Reference folder under shared/reference/nesc.
    folder: &'static str,
    /// Case number in the file names.
    number: &'static str,
    /// SIM numbers whose mean is the reference.
    sims: &'static [&'static str],
    /// Geodetic altitude tolerance, ft.
    altitude_ft: f64,
    /// Tolerance of each NED velocity component, ft/s.
    velocity_ft_s: f64,
    /// Attitude tolerance (angle of the rotation between ours and the reference's), deg.
    attitude_deg: f64,
    /// Tolerance of each inertial body rate, deg/s (compared where given).
    rate_deg_s: Option<f64>,
}

const VELOCITY: [&str; 3] = [
    "feVelocity_ft_s_X",
    "feVelocity_ft_s_Y",
    "feVelocity_ft_s_Z",
];
const EULER: [&str; 3] = [
    "eulerAngle_deg_Yaw",
    "eulerAngle_deg_Pitch",
    "eulerAngle_deg_Roll",
];
const RATES: [&str; 3] = [
    "bodyAngularRateWrtEi_deg_s_Roll",
    "bodyAngularRateWrtEi_deg_s_Pitch",
    "bodyAngularRateWrtEi_deg_s_Yaw",
];

/// Reference time key: tenths of a second (the files carry float noise in their times).
fn key(t: f64) -> Option<i64> {
    let k = (t * 10.0).round();
    ((t * 10.0 - k).abs() < 1e-3).then_some(k as i64)
}

fn wrap180(a: f64) -> f64 {
    let r = (a + 180.0).rem_euclid(360.0) - 180.0;
    if r == -180.0 {
        180.0
    } else {
        r
    }
}

type Mat = [[f64; 3]; 3];

fn mul(a: &Mat, b: &Mat) -> Mat {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn transpose(a: &Mat) -> Mat {
    let mut t = [[0.0; 3]; 3];
    for (i, row) in a.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            t[j][i] = *v;
        }
    }
    t
}

/// C_BN of 3-2-1 yaw, pitch, roll in degrees.
fn dcm_321(yaw: f64, pitch: f64, roll: f64) -> Mat {
    let (sy, cy) = yaw.to_radians().sin_cos();
    let (sp, cp) = pitch.to_radians().sin_cos();
    let (sr, cr) = roll.to_radians().sin_cos();
    let r3 = [[cy, sy, 0.0], [-sy, cy, 0.0], [0.0, 0.0, 1.0]];
    let r2 = [[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]];
    let r1 = [[1.0, 0.0, 0.0], [0.0, cr, sr], [0.0, -sr, cr]];
    mul(&r1, &mul(&r2, &r3))
}

/// Principal angle of C_a C_b^T in degrees, accurate for tiny angles.
fn rotation_angle_deg(a: &Mat, b: &Mat) -> f64 {
    let m = mul(a, &transpose(b));
    let trace = m[0][0] + m[1][1] + m[2][2];
    let s = [m[1][2] - m[2][1], m[2][0] - m[0][2], m[0][1] - m[1][0]];
    let sin = 0.5 * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    sin.atan2(0.5 * (trace - 1.0)).to_degrees()
}

/// The reference: per time key, per column, the mean over the case's SIM files (Euler angles
/// averaged as differences from the first file, so a wrap at +-180 deg does not spoil it).
fn reference(case: &Case) -> BTreeMap<i64, BTreeMap<String, f64>> {
    let folder = shared_dir().join("reference/nesc").join(case.folder);
    let mut per_file: Vec<BTreeMap<i64, BTreeMap<String, f64>>> = Vec::new();
    for sim in case.sims {
        let path = folder.join(format!("Atmos_{}_sim_{sim}.csv", case.number));
        assert!(
            path.is_file(),
            "reference file {} is missing",
            path.display()
        );
        let table = Table::read(&path);
        let tcol = table.column("time").unwrap();
        let mut rows = BTreeMap::new();
        for r in &table.rows {
            if let Some(k) = key(r[tcol]) {
                let cols = table
                    .headers
                    .iter()
                    .zip(r)
                    .map(|(h, v)| (h.clone(), *v))
                    .collect();
                rows.insert(k, cols);
            }
        }
        per_file.push(rows);
    }
    let mut mean = BTreeMap::new();
    for (k, first) in &per_file[0] {
        let mut cols = BTreeMap::new();
        for (name, v0) in first {
            let values: Vec<f64> = per_file
                .iter()
                .filter_map(|f| f.get(k).and_then(|c| c.get(name)).copied())
                .collect();
            if values.len() != per_file.len() {
                continue;
            }
            let m = if EULER.contains(&name.as_str()) {
                v0 + values.iter().map(|v| wrap180(v - v0)).sum::<f64>() / values.len() as f64
            } else {
                values.iter().sum::<f64>() / values.len() as f64
            };
            cols.insert(name.clone(), m);
        }
        mean.insert(*k, cols);
    }
    mean
}

#[derive(Default, Debug)]
struct Worst {
    altitude_ft: (f64, f64),
    velocity_ft_s: (f64, f64),
    attitude_deg: (f64, f64),
    rate_deg_s: (f64, f64),
}

fn update(w: &mut (f64, f64), dev: f64, t: f64) {
    if dev.is_nan() || dev > w.0 {
        *w = (dev, t);
    }
}

fn fly(case: &Case) -> Table {
    let model = workspace_root().join("flight-models/nesc").join(case.model);
    let out: PathBuf =
        std::env::temp_dir().join(format!("rts-nesc-{}-{}", case.number, std::process::id()));
    let result = run_rts([
        "run".as_ref(),
        model.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
    ]);
    assert!(
        result.status.success(),
        "rts run {} failed: {}",
        model.display(),
        String::from_utf8_lossy(&result.stderr)
    );
    let table = Table::read(&out.join("vehicle.csv"));
    let _ = std::fs::remove_dir_all(&out);
    table
}

fn check(case: &Case) {
    let ours = fly(case);
    let reference = reference(case);
    let col = |name: &str| {
        ours.column(name)
            .unwrap_or_else(|| panic!("our CSV has no column {name}"))
    };
    let t_col = col("time");
    let mut worst = Worst::default();
    let mut compared = 0;
    for row in &ours.rows {
        let t = row[t_col];
        let Some(k) = key(t) else { continue };
        let Some(r) = reference.get(&k) else { continue };
        compared += 1;
        update(
            &mut worst.altitude_ft,
            (row[col("altitudeMsl_ft")] - r["altitudeMsl_ft"]).abs(),
            t,
        );
        for v in VELOCITY {
            update(&mut worst.velocity_ft_s, (row[col(v)] - r[v]).abs(), t);
        }
        let e = |src: &dyn Fn(&str) -> f64| dcm_321(src(EULER[0]), src(EULER[1]), src(EULER[2]));
        let c_ours = e(&|n| row[col(n)]);
        let c_ref = e(&|n| r[n]);
        update(
            &mut worst.attitude_deg,
            rotation_angle_deg(&c_ours, &c_ref),
            t,
        );
        if case.rate_deg_s.is_some() {
            for v in RATES {
                update(&mut worst.rate_deg_s, (row[col(v)] - r[v]).abs(), t);
            }
        }
    }
    // Every reference time from 0 to 30 s at 0.1 s must have been compared.
    assert_eq!(
        compared, 301,
        "case {}: compared {compared} of 301 reference times",
        case.number
    );
    println!(
        "NESC case {} vs mean of SIM {:?}: altitude {:.3e} ft (t = {:.1} s), NED velocity {:.3e} ft/s (t = {:.1}), attitude {:.3e} deg (t = {:.1}), body rates {:.3e} deg/s (t = {:.1})",
        case.number,
        case.sims,
        worst.altitude_ft.0,
        worst.altitude_ft.1,
        worst.velocity_ft_s.0,
        worst.velocity_ft_s.1,
        worst.attitude_deg.0,
        worst.attitude_deg.1,
        worst.rate_deg_s.0,
        worst.rate_deg_s.1
    );
    let mut failures = Vec::new();
    if worst.altitude_ft.0.is_nan() || worst.altitude_ft.0 > case.altitude_ft {
        failures.push(format!(
            "altitude {:e} ft > {:e}",
            worst.altitude_ft.0, case.altitude_ft
        ));
    }
    if worst.velocity_ft_s.0.is_nan() || worst.velocity_ft_s.0 > case.velocity_ft_s {
        failures.push(format!(
            "velocity {:e} ft/s > {:e}",
            worst.velocity_ft_s.0, case.velocity_ft_s
        ));
    }
    if worst.attitude_deg.0.is_nan() || worst.attitude_deg.0 > case.attitude_deg {
        failures.push(format!(
            "attitude {:e} deg > {:e}",
            worst.attitude_deg.0, case.attitude_deg
        ));
    }
    if let Some(tol) = case.rate_deg_s {
        if worst.rate_deg_s.0.is_nan() || worst.rate_deg_s.0 > tol {
            failures.push(format!(
                "body rates {:e} deg/s > {tol:e}",
                worst.rate_deg_s.0
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "NESC case {}: {}",
        case.number,
        failures.join("; ")
    );
}

#[test]
fn case_01_dropped_sphere() {
    check(&Case {
        model: "case01_dropped_sphere.json",
        folder: "Atmos_01_DroppedSphere",
        number: "01",
        sims: &["04", "05", "06"],
        altitude_ft: 1e-4,
        velocity_ft_s: 1e-6,
        attitude_deg: 1e-7,
        rate_deg_s: None,
    });
}

#[test]
fn case_02_tumbling_brick() {
    check(&Case {
        model: "case02_tumbling_brick.json",
        folder: "Atmos_02_TumblingBrickNoDamping",
        number: "02",
        sims: &["04"],
        altitude_ft: 1e-4,
        velocity_ft_s: 1e-6,
        attitude_deg: 1e-5,
        rate_deg_s: Some(1e-5),
    });
}

#[test]
fn case_04_sphere_round_nonrotating_earth() {
    check(&Case {
        model: "case04_sphere_round_nonrotating.json",
        folder: "Atmos_04_DroppedSphereRoundNonRotation",
        number: "04",
        sims: &["04", "06"],
        altitude_ft: 0.05,
        velocity_ft_s: 0.005,
        attitude_deg: 1e-6,
        rate_deg_s: None,
    });
}

#[test]
fn case_05_sphere_round_rotating_earth() {
    check(&Case {
        model: "case05_sphere_round_rotating.json",
        folder: "Atmos_05_DroppedSphereRoundRotation",
        number: "05",
        sims: &["04", "06"],
        altitude_ft: 0.05,
        velocity_ft_s: 0.005,
        attitude_deg: 1e-6,
        rate_deg_s: None,
    });
}

#[test]
fn case_06_sphere_ellipsoidal_earth() {
    check(&Case {
        model: "case06_sphere_ellipsoidal.json",
        folder: "Atmos_06_DroppedSphereEllipsoidalNoWind",
        number: "06",
        sims: &["04", "05", "06"],
        altitude_ft: 0.05,
        velocity_ft_s: 0.005,
        attitude_deg: 1e-6,
        rate_deg_s: None,
    });
}
