//! The NASA NESC 6-DOF atmospheric check-cases (NASA/TM-2015-218675): which flight model flies
//! each case, which reference it is compared with (`shared/reference/nesc/README.md`, "Which
//! reference to compare each case with"), the tolerances, and the comparison itself. Shared by
//! the `nesc` integration test (which asserts) and the `nesc-report` binary (which writes a
//! Markdown report with plots).
//!
//! Every reference time from 0 to 30 s on the 0.1 s grid is compared (the files carry float
//! noise in their times, so times are matched on tenths of a second). A reference made of
//! several SIM files is their mean, column by column (Euler angles averaged as differences from
//! the first file, so a wrap at +-180 deg does not spoil it), over the columns that every one
//! of those files has.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::{plugin_dir, run_rts, shared_dir, workspace_root, Table};

/// One reference row: column name to value.
pub type Row = BTreeMap<String, f64>;
/// A time history keyed by the time in tenths of a second.
pub type Series = BTreeMap<i64, Row>;

/// Reference time key: tenths of a second, or `None` off the 0.1 s grid (the 100 Hz rows of
/// the SIM 05 files).
pub fn key(t: f64) -> Option<i64> {
    let k = (t * 10.0).round();
    ((t * 10.0 - k).abs() < 1e-3).then_some(k as i64)
}

/// Number of reference times from 0 to 30 s at 0.1 s.
pub const REFERENCE_TIMES: usize = 301;
/// Last reference time key compared (30 s).
pub const LAST_KEY: i64 = 300;

/// `a` in (-180, 180] degrees.
pub fn wrap180(a: f64) -> f64 {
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
pub fn dcm_321(yaw: f64, pitch: f64, roll: f64) -> [[f64; 3]; 3] {
    let (sy, cy) = yaw.to_radians().sin_cos();
    let (sp, cp) = pitch.to_radians().sin_cos();
    let (sr, cr) = roll.to_radians().sin_cos();
    let r3 = [[cy, sy, 0.0], [-sy, cy, 0.0], [0.0, 0.0, 1.0]];
    let r2 = [[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]];
    let r1 = [[1.0, 0.0, 0.0], [0.0, cr, sr], [0.0, -sr, cr]];
    mul(&r1, &mul(&r2, &r3))
}

/// Principal angle of C_a C_b^T in degrees, accurate for tiny angles.
pub fn rotation_angle_deg(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    let m = mul(a, &transpose(b));
    let trace = m[0][0] + m[1][1] + m[2][2];
    let s = [m[1][2] - m[2][1], m[2][0] - m[0][2], m[0][1] - m[1][0]];
    let sin = 0.5 * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    sin.atan2(0.5 * (trace - 1.0)).to_degrees()
}

/// How a quantity's deviation from the reference is measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measure {
    /// `|ours - ref|`, the largest over the columns, in the columns' unit.
    Absolute,
    /// `|ours - ref| / |ref|` (0 when equal, infinite when only the reference is 0), the
    /// largest over the columns.
    Relative,
    /// `|ours - ref| / (|ref| + floor)`, the largest over the columns: a bar `tol` on it is
    /// `|dev| <= tol |ref| + tol floor` (relative plus absolute).
    RelativeWithFloor(f64),
    /// Principal angle (deg) of the rotation between our 3-2-1 attitude and the reference's.
    Rotation,
}

/// A compared quantity: one or more reference columns and how they are measured.
#[derive(Debug)]
pub struct Quantity {
    /// Name in tables.
    pub name: &'static str,
    /// Unit of the deviation as measured (`1` for relative ones).
    pub unit: &'static str,
    /// The reference CSV columns (the same names in our CSV).
    pub columns: &'static [&'static str],
    /// How a deviation is measured.
    pub measure: Measure,
}

/// The three Euler-angle columns, yaw, pitch, roll.
pub const EULER: [&str; 3] = [
    "eulerAngle_deg_Yaw",
    "eulerAngle_deg_Pitch",
    "eulerAngle_deg_Roll",
];

/// Geodetic altitude, ft.
pub static ALTITUDE: Quantity = Quantity {
    name: "altitude",
    unit: "ft",
    columns: &["altitudeMsl_ft"],
    measure: Measure::Absolute,
};
/// Each NED velocity component relative to the Earth, ft/s.
pub static VELOCITY: Quantity = Quantity {
    name: "NED velocity",
    unit: "ft/s",
    columns: &[
        "feVelocity_ft_s_X",
        "feVelocity_ft_s_Y",
        "feVelocity_ft_s_Z",
    ],
    measure: Measure::Absolute,
};
/// Attitude: angle of the rotation between ours and the reference's, deg.
pub static ATTITUDE: Quantity = Quantity {
    name: "attitude",
    unit: "deg",
    columns: &EULER,
    measure: Measure::Rotation,
};
/// Each inertial body rate, deg/s.
pub static RATES: Quantity = Quantity {
    name: "body rates",
    unit: "deg/s",
    columns: &[
        "bodyAngularRateWrtEi_deg_s_Roll",
        "bodyAngularRateWrtEi_deg_s_Pitch",
        "bodyAngularRateWrtEi_deg_s_Yaw",
    ],
    measure: Measure::Absolute,
};
/// Geodetic latitude, deg.
pub static LATITUDE: Quantity = Quantity {
    name: "latitude",
    unit: "deg",
    columns: &["latitude_deg"],
    measure: Measure::Absolute,
};
/// Longitude, deg.
pub static LONGITUDE: Quantity = Quantity {
    name: "longitude",
    unit: "deg",
    columns: &["longitude_deg"],
    measure: Measure::Absolute,
};
/// Static temperature, relative.
pub static TEMPERATURE: Quantity = Quantity {
    name: "temperature",
    unit: "rel",
    columns: &["ambientTemperature_dgR"],
    measure: Measure::Relative,
};
/// Static pressure, relative.
pub static PRESSURE: Quantity = Quantity {
    name: "pressure",
    unit: "rel",
    columns: &["ambientPressure_lbf_ft2"],
    measure: Measure::Relative,
};
/// Density, relative.
pub static DENSITY: Quantity = Quantity {
    name: "density",
    unit: "rel",
    columns: &["airDensity_slug_ft3"],
    measure: Measure::Relative,
};
/// Speed of sound, relative.
pub static SPEED_OF_SOUND: Quantity = Quantity {
    name: "speed of sound",
    unit: "rel",
    columns: &["speedOfSound_ft_s"],
    measure: Measure::Relative,
};
/// Mach number, relative.
pub static MACH: Quantity = Quantity {
    name: "Mach",
    unit: "rel",
    columns: &["mach"],
    measure: Measure::Relative,
};
/// Dynamic pressure, relative.
pub static DYNAMIC_PRESSURE: Quantity = Quantity {
    name: "dynamic pressure",
    unit: "rel",
    columns: &["dynamicPressure_lbf_ft2"],
    measure: Measure::Relative,
};
/// Each aerodynamic force component, relative to |ref| + 1 lbf.
pub static AERO_FORCE: Quantity = Quantity {
    name: "aero force",
    unit: "rel. to (ref + 1 lbf)",
    columns: &[
        "aero_bodyForce_lbf_X",
        "aero_bodyForce_lbf_Y",
        "aero_bodyForce_lbf_Z",
    ],
    measure: Measure::RelativeWithFloor(1.0),
};

/// What is done with a quantity's worst deviation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bar {
    /// A tolerance: the comparison fails above it.
    Assert(f64),
    /// A bar that is printed against, but not asserted.
    Report(f64),
    /// Printed only.
    None,
}

/// One quantity of a comparison and its bar.
#[derive(Debug)]
pub struct Check {
    /// The quantity.
    pub quantity: &'static Quantity,
    /// Its bar.
    pub bar: Bar,
}

/// A comparison of a flight with one reference (a SIM file or the mean of several).
#[derive(Debug)]
pub struct Comparison {
    /// SIM numbers whose mean is the reference.
    pub sims: &'static [&'static str],
    /// The quantities compared.
    pub checks: Vec<Check>,
    /// At t = 0, these quantities are compared with the mean of these SIMs instead (SIM 06
    /// writes 0 for Mach, dynamic pressure and the aerodynamic force at t = 0 of cases 7 and
    /// 8, where the air-relative speed is 20 and 70 ft/s).
    pub at_t0: Option<(&'static [&'static str], &'static [&'static Quantity])>,
    /// Why this reference (one line).
    pub note: &'static str,
}

impl Comparison {
    /// `SIM 04` or `mean of SIM 04, 06`.
    pub fn label(&self) -> String {
        if self.sims.len() == 1 {
            format!("SIM {}", self.sims[0])
        } else {
            format!("mean of SIM {}", self.sims.join(", "))
        }
    }
}

/// One NESC case as flown by one flight model.
#[derive(Debug)]
pub struct Case {
    /// Case name in tables (`1`, `1 (quaternion)`).
    pub id: &'static str,
    /// One line.
    pub title: &'static str,
    /// Flight model under flight-models/nesc.
    pub model: &'static str,
    /// Reference folder under shared/reference/nesc.
    pub folder: &'static str,
    /// Case number in the reference file names.
    pub number: &'static str,
    /// The comparisons; the first is the case's reference.
    pub comparisons: Vec<Comparison>,
}

impl Case {
    /// The flight model's file name without `.json`.
    pub fn stem(&self) -> &'static str {
        self.model.trim_end_matches(".json")
    }

    /// The flight model's path.
    pub fn model_path(&self) -> PathBuf {
        workspace_root().join("flight-models/nesc").join(self.model)
    }

    /// The reference folder.
    pub fn folder_path(&self) -> PathBuf {
        shared_dir().join("reference/nesc").join(self.folder)
    }

    /// The SIM numbers of every reference file of this case in the folder, in order.
    pub fn available_sims(&self) -> Vec<String> {
        (1..=9)
            .map(|i| format!("{i:02}"))
            .filter(|s| self.sim_path(s).is_file())
            .collect()
    }

    /// The file of SIM `sim`.
    pub fn sim_path(&self, sim: &str) -> PathBuf {
        self.folder_path()
            .join(format!("Atmos_{}_sim_{sim}.csv", self.number))
    }
}

const fn asserted(quantity: &'static Quantity, tol: f64) -> Check {
    Check {
        quantity,
        bar: Bar::Assert(tol),
    }
}

const fn report(quantity: &'static Quantity) -> Check {
    Check {
        quantity,
        bar: Bar::None,
    }
}

/// The trajectory checks (altitude, velocity, attitude, body rates if `rates` is given, else
/// reported).
fn trajectory(altitude: f64, velocity: f64, attitude: f64, rates: Option<f64>) -> Vec<Check> {
    vec![
        asserted(&ALTITUDE, altitude),
        asserted(&VELOCITY, velocity),
        asserted(&ATTITUDE, attitude),
        match rates {
            Some(tol) => asserted(&RATES, tol),
            None => report(&RATES),
        },
    ]
}

/// The other columns of cases 1-8: position, atmosphere, air data and aerodynamic force.
fn other_columns() -> Vec<Check> {
    vec![
        asserted(&LATITUDE, 2e-7),
        asserted(&LONGITUDE, 2e-7),
        asserted(&TEMPERATURE, 1e-5),
        asserted(&PRESSURE, 3e-5),
        asserted(&DENSITY, 3e-5),
        asserted(&SPEED_OF_SOUND, 1e-5),
        asserted(&MACH, 1e-5),
        asserted(&DYNAMIC_PRESSURE, 1e-4),
        asserted(&AERO_FORCE, 1e-4),
    ]
}

/// The other columns, reported only (cases 9 and 10).
fn other_columns_reported(except: &[&str]) -> Vec<Check> {
    other_columns()
        .into_iter()
        .filter(|c| !except.contains(&c.quantity.name))
        .map(|c| report(c.quantity))
        .collect()
}

fn with(mut a: Vec<Check>, b: Vec<Check>) -> Vec<Check> {
    a.extend(b);
    a
}

/// The quantities SIM 06 writes as 0 at t = 0 of cases 7 and 8.
static AIR_DATA_AT_T0: [&Quantity; 3] = [&MACH, &DYNAMIC_PRESSURE, &AERO_FORCE];

const CORE_MEAN: &str = "the core sims agree to 3e-6 ft (README)";

/// Every case, in order.
pub fn cases() -> Vec<Case> {
    let case_1 = || Comparison {
        sims: &["04", "05", "06"],
        checks: with(trajectory(1e-4, 1e-6, 1e-7, None), other_columns()),
        at_t0: None,
        note: CORE_MEAN,
    };
    let case_2 = || Comparison {
        sims: &["04"],
        checks: with(trajectory(1e-4, 1e-6, 1e-5, Some(1e-5)), other_columns()),
        at_t0: None,
        note:
            "SIMs 01 and 04 match a torque-free solution to 3e-9 deg; SIM 06 is off by 0.0104 deg",
    };
    let sphere = |sims: &'static [&'static str], note: &'static str| Comparison {
        sims,
        checks: with(trajectory(0.05, 0.005, 1e-6, None), other_columns()),
        at_t0: None,
        note,
    };
    let wind = || {
        Comparison {
        sims: &["04", "06"],
        checks: with(trajectory(0.05, 0.005, 1e-6, None), other_columns()),
        at_t0: Some((&["04"], &AIR_DATA_AT_T0)),
        note: "at t = 0 Mach, dynamic pressure and aero force against SIM 04 only (SIM 06 writes 0 there)",
    }
    };
    vec![
        Case {
            id: "1",
            title: "dragless sphere",
            model: "case01_dropped_sphere.json",
            folder: "Atmos_01_DroppedSphere",
            number: "01",
            comparisons: vec![case_1()],
        },
        Case {
            id: "1 (quaternion)",
            title: "dragless sphere, quaternion 6-DOF",
            model: "case01_dropped_sphere_quaternion.json",
            folder: "Atmos_01_DroppedSphere",
            number: "01",
            comparisons: vec![case_1()],
        },
        Case {
            id: "2",
            title: "tumbling brick, no damping",
            model: "case02_tumbling_brick.json",
            folder: "Atmos_02_TumblingBrickNoDamping",
            number: "02",
            comparisons: vec![case_2()],
        },
        Case {
            id: "2 (quaternion)",
            title: "tumbling brick, no damping, quaternion 6-DOF",
            model: "case02_tumbling_brick_quaternion.json",
            folder: "Atmos_02_TumblingBrickNoDamping",
            number: "02",
            comparisons: vec![case_2()],
        },
        Case {
            id: "3",
            title: "tumbling brick with damping",
            model: "case03_tumbling_brick_damping.json",
            folder: "Atmos_03_TumblingBrickDamping",
            number: "03",
            comparisons: vec![Comparison {
                sims: &["05", "06"],
                checks: with(trajectory(1e-4, 1e-6, 0.01, Some(0.005)), other_columns()),
                at_t0: None,
                note: "damping on air-relative rates (SIM 04 damps inertial rates, SIM 01 neither)",
            },
            Comparison {
                sims: &["05"],
                checks: vec![report(&ATTITUDE), report(&RATES)],
                at_t0: None,
                note: "reported only",
            },
            Comparison {
                sims: &["06"],
                checks: vec![report(&ATTITUDE), report(&RATES)],
                at_t0: None,
                note: "reported only: SIM 06 is also off by 0.0104 deg in case 2",
            },
            Comparison {
                sims: &["04"],
                checks: vec![report(&ATTITUDE), report(&RATES)],
                at_t0: None,
                note: "reported only: SIM 04 damps the inertial rates",
            }],
        },
        Case {
            id: "4",
            title: "sphere, round non-rotating Earth",
            model: "case04_sphere_round_nonrotating.json",
            folder: "Atmos_04_DroppedSphereRoundNonRotation",
            number: "04",
            comparisons: vec![sphere(&["04", "06"], "the core files present")],
        },
        Case {
            id: "5",
            title: "sphere, round rotating Earth",
            model: "case05_sphere_round_rotating.json",
            folder: "Atmos_05_DroppedSphereRoundRotation",
            number: "05",
            comparisons: vec![sphere(&["04", "06"], "the core files present")],
        },
        Case {
            id: "6",
            title: "sphere with drag, WGS-84, still air",
            model: "case06_sphere_ellipsoidal.json",
            folder: "Atmos_06_DroppedSphereEllipsoidalNoWind",
            number: "06",
            comparisons: vec![sphere(&["04", "05", "06"], "the core files present")],
        },
        Case {
            id: "7",
            title: "sphere in a steady wind",
            model: "case07_sphere_steady_wind.json",
            folder: "Atmos_07_DroppedSphereSteadyWind",
            number: "07",
            comparisons: vec![wind()],
        },
        Case {
            id: "8",
            title: "sphere in a wind shear",
            model: "case08_sphere_wind_shear.json",
            folder: "Atmos_08_DroppedSphere2DWindShear",
            number: "08",
            comparisons: vec![wind()],
        },
        Case {
            id: "9",
            title: "eastward cannonball (quaternion 6-DOF)",
            model: "case09_eastward_cannonball.json",
            folder: "Atmos_09_EastwardCannonball",
            number: "09",
            comparisons: vec![
                Comparison {
                    sims: &["04", "05"],
                    checks: with(
                        trajectory(0.05, 0.005, 1e-6, None),
                        other_columns_reported(&[]),
                    ),
                    at_t0: None,
                    note: "SIMs 04 and 05 agree to 0.0105 ft",
                },
                Comparison {
                    sims: &["06"],
                    checks: vec![
                        Check {
                            quantity: &ALTITUDE,
                            bar: Bar::Report(0.6),
                        },
                        Check {
                            quantity: &VELOCITY,
                            bar: Bar::Report(0.03),
                        },
                        report(&ATTITUDE),
                    ],
                    at_t0: None,
                    note: "reported only: SIM 06 carries a 0.023 ft/s speed offset from t = 0.1 s",
                },
            ],
        },
        Case {
            id: "10",
            title: "northward cannonball",
            model: "case10_northward_cannonball.json",
            folder: "Atmos_10_NorthwardCannonball",
            number: "10",
            comparisons: vec![Comparison {
                sims: &["04"],
                checks: with(
                    vec![
                        asserted(&ALTITUDE, 0.05),
                        asserted(&VELOCITY, 0.005),
                        asserted(&LATITUDE, 2e-7),
                        asserted(&ATTITUDE, 1e-6),
                        report(&RATES),
                    ],
                    other_columns_reported(&["latitude"]),
                ),
                at_t0: None,
                note: "the geodetic group (SIM 06's pitch differs by 4.2e-4 deg)",
            }],
        },
    ]
}

/// The case flown by flight model `model` (file name under flight-models/nesc).
pub fn case(model: &str) -> Case {
    cases()
        .into_iter()
        .find(|c| c.model == model)
        .unwrap_or_else(|| panic!("no NESC case is flown by {model}"))
}

/// Fly `case` through the built host into `out` (which must be distinct for flights running
/// at the same time) and read its CSV.
pub fn fly(case: &Case, out: &Path) -> Table {
    let model = case.model_path();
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
    Table::read(&out.join("vehicle.csv"))
}

/// A table's rows on the 0.1 s grid, keyed by tenths of a second.
pub fn series(table: &Table) -> Series {
    let tcol = table
        .column("time")
        .unwrap_or_else(|| panic!("the CSV has no `time` column"));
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
    rows
}

/// The reference file of SIM `sim` of `case`, on the 0.1 s grid.
pub fn reference_file(case: &Case, sim: &str) -> Series {
    let path = case.sim_path(sim);
    assert!(
        path.is_file(),
        "reference file {} is missing",
        path.display()
    );
    series(&Table::read(&path))
}

/// The mean of `files`, per time and column, over the times and columns all of them have.
pub fn mean(files: &[&Series]) -> Series {
    let mut out = BTreeMap::new();
    let Some(first) = files.first() else {
        return out;
    };
    for (k, row0) in first.iter() {
        let mut cols = BTreeMap::new();
        for (name, v0) in row0 {
            let values: Vec<f64> = files
                .iter()
                .filter_map(|f| f.get(k).and_then(|c| c.get(name)).copied())
                .collect();
            if values.len() != files.len() {
                continue;
            }
            let n = values.len() as f64;
            let m = if EULER.contains(&name.as_str()) {
                v0 + values.iter().map(|v| wrap180(v - v0)).sum::<f64>() / n
            } else {
                values.iter().sum::<f64>() / n
            };
            cols.insert(name.clone(), m);
        }
        if files.iter().all(|f| f.contains_key(k)) {
            out.insert(*k, cols);
        }
    }
    out
}

/// Largest of `values`, NaN if any is NaN.
fn worst_of(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0, |acc: f64, d| {
        if d.is_nan() || acc.is_nan() {
            f64::NAN
        } else {
            acc.max(d)
        }
    })
}

/// Deviation of `ours` from `reference` in `quantity`, `None` where either row lacks a column.
pub fn deviation(quantity: &Quantity, ours: &Row, reference: &Row) -> Option<f64> {
    let pairs: Option<Vec<(f64, f64)>> = quantity
        .columns
        .iter()
        .map(|c| Some((*ours.get(*c)?, *reference.get(*c)?)))
        .collect();
    let pairs = pairs?;
    Some(match quantity.measure {
        Measure::Absolute => worst_of(pairs.iter().map(|(o, r)| (o - r).abs())),
        Measure::Relative => worst_of(pairs.iter().map(|(o, r)| {
            let d = (o - r).abs();
            if d == 0.0 {
                0.0
            } else {
                d / r.abs()
            }
        })),
        Measure::RelativeWithFloor(floor) => {
            worst_of(pairs.iter().map(|(o, r)| (o - r).abs() / (r.abs() + floor)))
        }
        Measure::Rotation => {
            let c = |p: &[(f64, f64)], ours: bool| {
                let v: Vec<f64> = p.iter().map(|(o, r)| if ours { *o } else { *r }).collect();
                dcm_321(v[0], v[1], v[2])
            };
            rotation_angle_deg(&c(&pairs, true), &c(&pairs, false))
        }
    })
}

/// The result of one quantity of a comparison.
#[derive(Debug)]
pub struct QuantityResult {
    /// The quantity.
    pub quantity: &'static Quantity,
    /// Its bar.
    pub bar: Bar,
    /// Worst deviation (NaN if any was NaN; 0 if none was compared).
    pub worst: f64,
    /// Time of the worst deviation, s.
    pub time: f64,
    /// Number of reference times at which it was compared.
    pub compared: usize,
    /// (time, deviation) at every compared time.
    pub history: Vec<(f64, f64)>,
}

impl QuantityResult {
    /// `Some(true)` if within an asserted tolerance, `Some(false)` if not, `None` if not
    /// asserted.
    pub fn passed(&self) -> Option<bool> {
        match self.bar {
            Bar::Assert(tol) => {
                Some(self.compared > 0 && !self.worst.is_nan() && self.worst <= tol)
            }
            _ => None,
        }
    }

    /// `pass`, `FAIL`, `within (reported)`, `outside (reported)` or `reported`.
    pub fn verdict(&self) -> &'static str {
        let within = |tol: f64| self.compared > 0 && !self.worst.is_nan() && self.worst <= tol;
        match self.bar {
            Bar::Assert(tol) if within(tol) => "pass",
            Bar::Assert(_) => "FAIL",
            Bar::Report(bar) if within(bar) => "within (reported)",
            Bar::Report(_) => "outside (reported)",
            Bar::None => "reported",
        }
    }
}

/// The result of one comparison.
#[derive(Debug)]
pub struct ComparisonResult {
    /// `mean of SIM 04, 06`.
    pub label: String,
    /// Why this reference.
    pub note: &'static str,
    /// Reference times from 0 to 30 s present in the reference.
    pub reference_times: usize,
    /// Of those, the times also in our CSV (all compared).
    pub compared_times: usize,
    /// Per quantity.
    pub quantities: Vec<QuantityResult>,
}

/// The result of a case.
#[derive(Debug)]
pub struct CaseResult {
    /// Case name in tables.
    pub id: &'static str,
    /// One line.
    pub title: &'static str,
    /// Flight model stem.
    pub stem: &'static str,
    /// Per comparison.
    pub comparisons: Vec<ComparisonResult>,
}

impl CaseResult {
    /// Every failed tolerance and a wrong count of compared times, one line each.
    pub fn failures(&self) -> Vec<String> {
        let mut out = Vec::new();
        for c in &self.comparisons {
            if c.reference_times != REFERENCE_TIMES || c.compared_times != REFERENCE_TIMES {
                out.push(format!(
                    "case {} vs {}: compared {} of {} reference times ({} expected)",
                    self.id, c.label, c.compared_times, c.reference_times, REFERENCE_TIMES
                ));
            }
            for q in &c.quantities {
                if q.passed() == Some(false) {
                    let tol = match q.bar {
                        Bar::Assert(t) => t,
                        _ => f64::NAN,
                    };
                    out.push(format!(
                        "case {} vs {}: {} {:.3e} {} (t = {:.1} s, {} times compared) > {tol:e}",
                        self.id,
                        c.label,
                        q.quantity.name,
                        q.worst,
                        q.quantity.unit,
                        q.time,
                        q.compared
                    ));
                }
            }
        }
        out
    }
}

/// Compare our CSV of `case` with each of its references.
pub fn compare(case: &Case, ours: &Table) -> CaseResult {
    let ours = series(ours);
    let mut files: BTreeMap<&str, Series> = BTreeMap::new();
    for c in &case.comparisons {
        let t0 = c.at_t0.map(|(s, _)| s).unwrap_or(&[]);
        for sim in c.sims.iter().chain(t0) {
            files
                .entry(sim)
                .or_insert_with(|| reference_file(case, sim));
        }
    }
    let pick = |sims: &[&str]| -> Series {
        let chosen: Vec<&Series> = sims.iter().map(|s| &files[s]).collect();
        mean(&chosen)
    };
    let mut comparisons = Vec::new();
    for c in &case.comparisons {
        let reference = pick(c.sims);
        let t0 = c.at_t0.map(|(sims, qs)| (pick(sims), qs));
        let mut quantities: Vec<QuantityResult> = c
            .checks
            .iter()
            .map(|ch| QuantityResult {
                quantity: ch.quantity,
                bar: ch.bar,
                worst: 0.0,
                time: 0.0,
                compared: 0,
                history: Vec::new(),
            })
            .collect();
        let mut reference_times = 0;
        let mut compared_times = 0;
        for (k, r) in reference.range(0..=LAST_KEY) {
            reference_times += 1;
            let Some(o) = ours.get(k) else { continue };
            compared_times += 1;
            let t = *k as f64 / 10.0;
            for q in quantities.iter_mut() {
                let r = match &t0 {
                    Some((r0, qs)) if *k == 0 && qs.iter().any(|x| x.name == q.quantity.name) => {
                        match r0.get(k) {
                            Some(r0) => r0,
                            None => continue,
                        }
                    }
                    _ => r,
                };
                let Some(d) = deviation(q.quantity, o, r) else {
                    continue;
                };
                q.compared += 1;
                q.history.push((t, d));
                if (d.is_nan() && !q.worst.is_nan()) || d > q.worst {
                    q.worst = d;
                    q.time = t;
                }
            }
        }
        // A reported quantity the reference does not have is left out; an asserted one stays
        // (with 0 times compared it fails).
        quantities.retain(|q| q.compared > 0 || matches!(q.bar, Bar::Assert(_)));
        comparisons.push(ComparisonResult {
            label: c.label(),
            note: c.note,
            reference_times,
            compared_times,
            quantities,
        });
    }
    CaseResult {
        id: case.id,
        title: case.title,
        stem: case.stem(),
        comparisons,
    }
}

/// A bar as table text.
pub fn bar_text(bar: Bar) -> String {
    match bar {
        Bar::Assert(t) => format!("{t:.0e}"),
        Bar::Report(t) => format!("({t} reported)"),
        Bar::None => "-".to_string(),
    }
}

/// The Markdown table of the worst deviation per case, reference and quantity.
pub fn table(results: &[&CaseResult]) -> String {
    let mut s = String::from(
        "| case | reference | quantity | worst deviation | unit | at t (s) | tolerance | result |\n\
         | --- | --- | --- | ---: | --- | ---: | ---: | --- |\n",
    );
    for r in results {
        for c in &r.comparisons {
            for q in &c.quantities {
                s.push_str(&format!(
                    "| {} | {} | {} | {:.3e} | {} | {:.1} | {} | {} |\n",
                    r.id,
                    c.label,
                    q.quantity.name,
                    q.worst,
                    q.quantity.unit,
                    q.time,
                    bar_text(q.bar),
                    q.verdict()
                ));
            }
        }
    }
    s
}

/// One line per comparison: the reference times compared.
pub fn counts(result: &CaseResult) -> String {
    result
        .comparisons
        .iter()
        .map(|c| {
            format!(
                "case {} vs {}: {} of {} reference times from 0 to 30 s compared ({})\n",
                result.id, c.label, c.compared_times, c.reference_times, c.note
            )
        })
        .collect()
}
