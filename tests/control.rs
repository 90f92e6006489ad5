//! Closed-loop flight through the built host: `pid_attitude` (library `control`) steering a
//! `gimballed_motor` (library `propulsion`) on `six_dof_quaternion`, a vertical launch and a
//! pitch-over programme in the inertial launch frame (fixture `gimbal_pitch_over.json`), with
//! the controller continuous and discrete.
//!
//! The checks:
//! * the pitch error against a single-axis simulation of the same loop written here (rigid
//!   body I theta'' = T l sin(delta), the actuator's tanh rate law, the PID law with the
//!   reference rate, RK4 with 1 ms steps whose reference segment is that of the step's start so
//!   that the programme's kinks at 2 s and 10 s fall on step boundaries);
//! * the uncontrolled roll: the vehicle starts at rest on the Earth, so it turns at the Earth's
//!   rate relative to the launch frame; with I_y = I_z and no roll moment its roll rate stays
//!   Omega sin(lat) and the roll error is -Omega sin(lat) t;
//! * the discrete controller's outputs are held between samples (the CSV rows halfway between
//!   samples repeat the sample's values);
//! * the final attitude relative to the local NED frame is the programme's 80 deg pitch, 90
//!   deg yaw, up to the launch frame's drift from the local one (Earth rotation and transport
//!   over 20 s: below 0.2 deg).
#![allow(clippy::unwrap_used)]

use rts_tests::load_fixture as load;
use rts_tests::{fly_model, read_summary, Table, TempDir};
use serde_json::Value;

const OMEGA: f64 = 7.292115e-5;

/// Run the built host on `model`; the folder (kept alive) and the body's CSV.
fn run(model: &Value, label: &str) -> (TempDir, Table) {
    let flown = fly_model(model, label, 0);
    let (dir, summary) = (flown.dir, read_summary(&flown.out));
    let body = &summary["bodies"][0];
    assert_eq!(body["status"], "completed", "{summary}");
    let csv = std::path::PathBuf::from(body["csv"].as_str().unwrap());
    let table = Table::read(&csv);
    (dir, table)
}

fn column(t: &Table, name: &str) -> Vec<f64> {
    let k = t
        .column(name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", t.headers));
    t.rows.iter().map(|r| r[k]).collect()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

/// The loop's constants, read from the fixture.
struct PitchLoop {
    a: f64,
    kp: f64,
    ki: f64,
    kd: f64,
    tau: f64,
    rate_limit: f64,
    limit: f64,
    /// Reference times (s) and pitch angles (rad).
    times: Vec<f64>,
    pitch: Vec<f64>,
    q0: f64,
}

impl PitchLoop {
    fn from_model(m: &Value) -> PitchLoop {
        let e = &m["models"]["engine"]["params"];
        let c = &m["models"]["ctrl"]["params"];
        let mass = &m["models"]["mass"]["params"];
        let thrust = num(&e["thrust"]["thrust"][0]);
        let arm = num(&e["thrust_station"]) - num(&mass["cm_station"]);
        let inertia = num(&mass["inertia_diag"][1]);
        let lat = num(&m["models"]["motion"]["params"]["geodetic_latitude_deg"]).to_radians();
        let r = &c["reference"];
        PitchLoop {
            a: thrust * arm / inertia,
            kp: num(&c["kp"][1]),
            ki: num(&c["ki"][1]),
            kd: num(&c["kd"][1]),
            tau: num(&e["time_constant"]),
            rate_limit: num(&e["rate_limit_deg_s"]).to_radians(),
            limit: num(&e["deflection_limit_deg"]).to_radians(),
            times: r["time"].as_array().unwrap().iter().map(num).collect(),
            pitch: r["euler321_deg"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| num(&p[1]).to_radians())
                .collect(),
            // yaw 90, pitch 90: body y points south; the Earth's rate in NED is
            // Omega (cos lat, 0, -sin lat).
            q0: -OMEGA * lat.cos(),
        }
    }

    /// Reference pitch and its rate at `t` on the segment that contains `seg` (held outside).
    fn reference(&self, seg: f64, t: f64) -> (f64, f64) {
        let n = self.times.len();
        if seg < self.times[0] {
            return (self.pitch[0], 0.0);
        }
        if seg >= self.times[n - 1] {
            return (self.pitch[n - 1], 0.0);
        }
        let i = self.times.partition_point(|&x| x <= seg) - 1;
        let slope = (self.pitch[i + 1] - self.pitch[i]) / (self.times[i + 1] - self.times[i]);
        (self.pitch[i] + slope * (t - self.times[i]), slope)
    }

    /// Pitch error every `row` s up to `t_end`, for the continuous controller (`period` None)
    /// or the discrete one; state [theta, q, integral, deflection].
    fn simulate(&self, t_end: f64, row: f64, period: Option<f64>) -> Vec<f64> {
        let h = 1e-3;
        let per_row = (row / h).round() as usize;
        let per_sample = period.map(|p| (p / h).round() as usize);
        let n = (t_end / h).round() as usize;
        let mut x = [self.pitch[0], self.q0, 0.0, 0.0];
        let mut held = (0.0, 0.0);
        let mut sampled_integral = 0.0;
        let mut errors = Vec::new();
        for k in 0..=n {
            let t0 = k as f64 * h;
            if let (Some(ps), Some(p)) = (per_sample, period) {
                if k % ps == 0 {
                    let (r, w) = self.reference(t0, t0);
                    let e = r - x[0];
                    let u = self.kp * e + self.ki * sampled_integral + self.kd * (w - x[1]);
                    held = (u.clamp(-self.limit, self.limit), e);
                    sampled_integral += p * e;
                }
            }
            let f = |t: f64, x: &[f64; 4]| -> ([f64; 4], f64) {
                let (r, w) = self.reference(t0, t);
                let e = r - x[0];
                let (u, e_out) = if period.is_some() {
                    held
                } else {
                    let u = self.kp * e + self.ki * x[2] + self.kd * (w - x[1]);
                    (u.clamp(-self.limit, self.limit), e)
                };
                let target = u.clamp(-self.limit, self.limit);
                let rate =
                    self.rate_limit * ((target - x[3]) / (self.tau * self.rate_limit)).tanh();
                ([x[1], self.a * x[3].sin(), e, rate], e_out)
            };
            let (k1, e) = f(t0, &x);
            if k % per_row == 0 {
                errors.push(e);
            }
            if k == n {
                break;
            }
            let add = |x: &[f64; 4], d: &[f64; 4], s: f64| {
                [
                    x[0] + s * d[0],
                    x[1] + s * d[1],
                    x[2] + s * d[2],
                    x[3] + s * d[3],
                ]
            };
            let (k2, _) = f(t0 + h / 2.0, &add(&x, &k1, h / 2.0));
            let (k3, _) = f(t0 + h / 2.0, &add(&x, &k2, h / 2.0));
            let (k4, _) = f(t0 + h, &add(&x, &k3, h));
            for i in 0..4 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        errors
    }
}

fn check_flight(model: &Value, label: &str, period: Option<f64>, pitch_tol: f64) -> Table {
    let (_dir, t) = run(model, label);
    let time = column(&t, "sim.time [s]");
    let row = num(&model["output"]["interval"]);
    let t_end = num(&model["phases"][0]["until"]["time"]);
    assert_eq!(time.len(), (t_end / row).round() as usize + 1);

    // pitch error against the single-axis loop
    let pl = PitchLoop::from_model(model);
    let want = pl.simulate(t_end, row, period);
    let got = column(&t, "ctrl.attitude_error[1] [rad]");
    let peak = got.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let dev = got
        .iter()
        .zip(&want)
        .fold(0.0_f64, |m, (g, w)| m.max((g - w).abs()));
    eprintln!(
        "{label}: pitch error peak {peak:e} rad, largest difference from the single-axis loop \
         {dev:e} rad"
    );
    assert!(peak > 3e-3 && peak < 5e-3, "{label}: peak {peak}");
    assert!(dev < pitch_tol, "{label}: {dev:e}");

    // uncontrolled roll drifts at Omega sin(lat) (1e-7 rad: the rotation vector's third-order
    // couplings and the integrator tolerances; measured 4.5e-9 rad)
    let lat = num(&model["models"]["motion"]["params"]["geodetic_latitude_deg"]).to_radians();
    let roll = column(&t, "ctrl.attitude_error[0] [rad]");
    let yaw = column(&t, "ctrl.attitude_error[2] [rad]");
    let mut roll_dev = 0.0_f64;
    for (k, tt) in time.iter().enumerate() {
        let held_t = match period {
            Some(p) => (tt / p + 1e-9).floor() * p,
            None => *tt,
        };
        roll_dev = roll_dev.max((roll[k] + OMEGA * lat.sin() * held_t).abs());
    }
    eprintln!("{label}: roll error vs -Omega sin(lat) t: {roll_dev:e} rad");
    assert!(roll_dev < 1e-7, "{label}: {roll_dev:e}");
    // the yaw loop only sees couplings: below 1e-5 rad
    assert!(yaw.iter().all(|v| v.abs() < 1e-5), "{label}");

    // deflection within the limit, final attitude relative to the local NED
    let limit = num(&model["models"]["engine"]["params"]["deflection_limit_deg"]).to_radians();
    for name in ["engine.deflection[0] [rad]", "engine.deflection[1] [rad]"] {
        assert!(column(&t, name).iter().all(|v| v.abs() <= limit));
    }
    let yaw_deg = *column(&t, "out.euler321_deg[0] [deg]").last().unwrap();
    let pitch_deg = *column(&t, "out.euler321_deg[1] [deg]").last().unwrap();
    eprintln!("{label}: final yaw {yaw_deg} deg, pitch {pitch_deg} deg (local NED)");
    assert!((yaw_deg - 90.0).abs() < 0.2 && (pitch_deg - 80.0).abs() < 0.2);
    t
}

/// Continuous controller. Tolerance 1e-7 rad on the pitch error (peak 3.6e-3 rad): the host's
/// integrator tolerances (rtol 1e-9) and the 3-D couplings the single-axis loop leaves out;
/// measured 3e-9 rad.
#[test]
fn pitch_over_with_the_continuous_controller() {
    let model = load("gimbal_pitch_over.json");
    check_flight(&model, "gimbal-continuous", None, 1e-7);
}

/// Discrete controller (20 ms): the same comparison with the sampled law (the programme's
/// kinks fall on samples); measured 1.1e-10 rad, tolerance 1e-8. The commands are held between
/// samples: the rows at half periods repeat the values of the sample before.
#[test]
fn pitch_over_with_the_discrete_controller() {
    let mut model = load("gimbal_pitch_over.json");
    let period = 0.02;
    model["models"]["ctrl"]["params"]["sample_period"] = period.into();
    // no continuous integral state in discrete mode
    model["integrator"]["atol"]
        .as_object_mut()
        .unwrap()
        .remove("ctrl.error_integral");
    let t = check_flight(&model, "gimbal-discrete", Some(period), 1e-8);
    let cmd = column(&t, "ctrl.deflection_command[0] [rad]");
    let time = column(&t, "sim.time [s]");
    let mut changed = 0;
    for k in 1..cmd.len() {
        let on_sample = ((time[k] / period).round() * period - time[k]).abs() < 1e-9;
        if on_sample {
            changed += usize::from(cmd[k] != cmd[k - 1]);
        } else {
            assert_eq!(cmd[k], cmd[k - 1], "not held at t = {}", time[k]);
        }
    }
    assert!(
        changed > 900,
        "{changed} of 1000 samples changed the command"
    );
}
