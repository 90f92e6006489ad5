//! Closed-loop tests: the `pid_attitude` instance drives the real `gimballed_motor` instance
//! (library `propulsion`) through their Instance APIs, chained by hand, on a rigid body
//! turning about one body axis (I theta'' = M), integrated here with classical RK4.
//!
//! Plant: thrust T = 1000 N, gimbal l = 2 m aft of the CM (thrust station 3 m, CM station
//! 1 m), I = 100 kg*m^2 about y (pitch) and z (yaw): the motor's moment is
//! M = 2 T sin(u) (pitch: -T l sin(delta_p) with delta_p = -u_pitch; yaw likewise), so the
//! linear plant gain is a = T l / I = 20 s^-2 per rad of u. Roll: the `roll_command` (N*m) is
//! applied directly to I_x = 10 kg*m^2, a = 0.1 per N*m.
//!
//! The attitude about axis k is C_BF = R_k(theta) (F: NED with C_NE = 1, Earth rate 0), so the
//! controller's rotation-vector error is exactly theta_ref - theta about k; the only
//! nonlinearity is sin(u) in the motor, |sin(u) - u| / |u| <= u^2 / 6 = 2.5e-4 for
//! |u| <= 2 deg, which bounds the departure from the linear analytic responses at ~1e-4 of
//! the step (less: the command is that large only briefly). RK4 with h = 1 ms
//! (omega_n h = 4e-3) adds ~1e-10. The tolerance, 1e-3 of the step as the requirement asks,
//! holds with a margin of ~100 (measured values at each test).

use nalgebra::{Complex, Matrix3};
use rts_dynamics::attitude::{r1, r2, r3};
use rts_plugin_api::instance::{Instance, StaticInstance};
use rts_plugin_api::testing::create;
use rts_plugin_api::Buffers;
use serde_json::{json, Value};

use crate::pid_attitude::tests::{
    controller, eval, initialise, inputs, sample, N_CONTROL, N_IN, N_OUT,
};

const THRUST: f64 = 1000.0;
const ARM: f64 = 2.0;
const I_PITCH_YAW: f64 = 100.0;
const I_ROLL: f64 = 10.0;
/// Gimballed-motor outputs: 19 core values (the last the breakpoint), then `deflection` (2).
const MOTOR_OUT: usize = 21;
const MOMENT: usize = 3;

/// One axis of the loop: controller, motor, inertia.
struct Loop {
    ctrl: StaticInstance,
    motor: StaticInstance,
    /// 0 roll, 1 pitch, 2 yaw.
    axis: usize,
    inertia: f64,
}

/// [yaw, pitch, roll] in deg with `deg` on the axis.
fn reference(axis: usize, deg: f64) -> Value {
    let mut a = [0.0; 3];
    a[2 - axis] = deg;
    json!({"time": [0.0], "euler321_deg": [a]})
}

impl Loop {
    fn new(axis: usize, mut params: Value) -> Loop {
        params["frame"] = json!("ned");
        let mut ctrl = controller(params);
        initialise(
            &mut ctrl,
            &inputs(
                0.0,
                0.0,
                &Matrix3::identity(),
                &Matrix3::identity(),
                [0.0; 3],
            ),
        );
        let mut motor = create(
            &rts_propulsion::LIBRARY,
            "gimballed_motor",
            json!({"thrust": {"time": [0.0, 100.0], "thrust": [THRUST, THRUST]},
                   "propellant_mass": 100.0, "thrust_station": 3.0,
                   "deflection_limit_deg": 5.0}),
        )
        .unwrap();
        motor
            .initialise(Buffers {
                time: 0.0,
                stage: 0,
                inputs: &[0.0, 1.0, 0.0, 0.0, 0.0],
                states: &mut [100.0],
                outputs: &mut [0.0; MOTOR_OUT],
                derivatives: &mut [0.0],
            })
            .unwrap();
        let inertia = if axis == 0 { I_ROLL } else { I_PITCH_YAW };
        Loop {
            ctrl,
            motor,
            axis,
            inertia,
        }
    }

    fn inputs(&self, t: f64, theta: f64, rate: f64) -> [f64; N_IN] {
        let c_bf = match self.axis {
            0 => r1(theta),
            1 => r2(theta),
            _ => r3(theta),
        };
        let mut w = [0.0; 3];
        w[self.axis] = rate;
        inputs(t, 0.0, &c_bf, &Matrix3::identity(), w)
    }

    /// The moment about the loop's axis from the controller's outputs, N*m.
    fn moment(&self, t: f64, out: &[f64; N_OUT]) -> f64 {
        if self.axis == 0 {
            return out[2];
        }
        let mut m = [f64::NAN; MOTOR_OUT];
        self.motor
            .derivatives(Buffers {
                time: t,
                stage: 0,
                inputs: &[0.0, 1.0, t, out[0], out[1]],
                states: &mut [100.0],
                outputs: &mut m,
                derivatives: &mut [0.0],
            })
            .unwrap();
        m[MOMENT + self.axis]
    }

    /// d/dt of x = [theta, rate, I_roll, I_pitch, I_yaw] (continuous controller), and the
    /// controller outputs.
    fn rhs(&self, t: f64, x: &[f64; 5]) -> ([f64; 5], [f64; N_OUT]) {
        let (out, di) = eval(&self.ctrl, &self.inputs(t, x[0], x[1]), [x[2], x[3], x[4]]);
        let m = self.moment(t, &out);
        ([x[1], m / self.inertia, di[0], di[1], di[2]], out)
    }

    /// d/dt of [theta, rate] with the discrete controller's held outputs.
    fn rhs_held(&self, t: f64, x: &[f64; 5]) -> ([f64; 5], [f64; N_OUT]) {
        let (out, _) = eval(&self.ctrl, &self.inputs(t, x[0], x[1]), [0.0; 3]);
        let m = self.moment(t, &out);
        ([x[1], m / self.inertia, 0.0, 0.0, 0.0], out)
    }
}

/// One classical RK4 step of `f` from (t, x) with step h; also the outputs at the start.
fn rk4(
    f: impl Fn(f64, &[f64; 5]) -> ([f64; 5], [f64; N_OUT]),
    t: f64,
    x: &[f64; 5],
    h: f64,
) -> ([f64; 5], [f64; N_OUT]) {
    let add = |a: &[f64; 5], k: &[f64; 5], s: f64| {
        let mut r = *a;
        for i in 0..5 {
            r[i] += s * k[i];
        }
        r
    };
    let (k1, out) = f(t, x);
    let (k2, _) = f(t + h / 2.0, &add(x, &k1, h / 2.0));
    let (k3, _) = f(t + h / 2.0, &add(x, &k2, h / 2.0));
    let (k4, _) = f(t + h, &add(x, &k3, h));
    let mut r = *x;
    for i in 0..5 {
        r[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    (r, out)
}

/// Unit step response of theta'' + 2 zeta wn theta' + wn^2 theta = wn^2 theta_ref (zeta < 1).
fn second_order(t: f64, wn: f64, zeta: f64) -> f64 {
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let s = zeta / (1.0 - zeta * zeta).sqrt();
    1.0 - (-zeta * wn * t).exp() * ((wd * t).cos() + s * (wd * t).sin())
}

/// Simulate the continuous loop for `t_end` s from rest; the worst |theta - want(t)| over the
/// run and the largest |deflection command| (rad; roll: |roll_command| in N*m).
fn run_continuous(l: &Loop, t_end: f64, want: impl Fn(f64) -> f64) -> (f64, f64) {
    let h = 1e-3;
    let n = (t_end / h).round() as usize;
    let mut x = [0.0; 5];
    let mut worst = 0.0_f64;
    let mut max_u = 0.0_f64;
    for k in 0..n {
        let t = k as f64 * h;
        let (next, out) = rk4(|t, x| l.rhs(t, x), t, &x, h);
        max_u = max_u.max(out[0].abs()).max(out[1].abs());
        if l.axis == 0 {
            max_u = max_u.max(out[2].abs());
        }
        x = next;
        worst = worst.max((x[0] - want(t + h)).abs());
    }
    (worst, max_u)
}

/// PD loop (no integral, no actuator lag, no saturation) on each axis against the analytic
/// second-order response: wn = 4 rad/s, zeta = 0.7 from kp = wn^2 / a, kd = 2 zeta wn / a;
/// step 1 deg (-1 deg in yaw), deflection at most 2 deg. Tolerance 1e-3 of the step (module
/// documentation); measured 3.0e-6 (pitch, yaw: the sin(u) of the motor; largest command
/// 0.80 deg) and 1.5e-12 (roll, linear: RK4 only).
#[test]
fn pd_loop_matches_the_second_order_response() {
    let (wn, zeta) = (4.0_f64, 0.7_f64);
    for (axis, step_deg) in [(1usize, 1.0_f64), (2, -1.0), (0, 1.0)] {
        let a = if axis == 0 {
            1.0 / I_ROLL
        } else {
            THRUST * ARM / I_PITCH_YAW
        };
        let (kp, kd) = (wn * wn / a, 2.0 * zeta * wn / a);
        let mut gains_p = [0.0; 3];
        let mut gains_d = [0.0; 3];
        gains_p[axis] = kp;
        gains_d[axis] = kd;
        let l = Loop::new(
            axis,
            json!({"reference": reference(axis, step_deg), "kp": gains_p, "kd": gains_d}),
        );
        let step = step_deg.to_radians();
        let (worst, max_u) = run_continuous(&l, 4.0, |t| step * second_order(t, wn, zeta));
        let rel = worst / step.abs();
        eprintln!(
            "PD axis {axis}: worst |theta - analytic| = {rel:e} of the step, max |u| = {max_u}"
        );
        assert!(rel < 1e-3, "axis {axis}: {rel:e}");
        if axis != 0 {
            assert!(
                max_u <= 2f64.to_radians(),
                "deflection {} deg",
                max_u.to_degrees()
            );
        }
    }
}

/// Unit step response of the PID loop from the roots s_i of its characteristic polynomial
/// D(s) = s^3 + a kd s^2 + a kp s + a ki (found as the eigenvalues of the companion matrix):
/// Theta / Theta_ref = a (kp s + ki) / D(s), so theta(t) / theta_ref =
/// 1 + sum_i N(s_i) exp(s_i t) / (s_i D'(s_i)) with N(s) = a (kp s + ki).
fn third_order(a: f64, kp: f64, ki: f64, kd: f64) -> impl Fn(f64) -> f64 {
    let (c2, c1, c0) = (a * kd, a * kp, a * ki);
    let companion = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -c0, -c1, -c2);
    let roots = companion.complex_eigenvalues();
    let residues: Vec<(Complex<f64>, Complex<f64>)> = roots
        .iter()
        .map(|&s| {
            let n = s * c1 + c0;
            let dd = s * s * 3.0 + s * (2.0 * c2) + c1;
            (s, n / (s * dd))
        })
        .collect();
    move |t| {
        let mut y = 1.0;
        for (s, r) in &residues {
            y += (r * (s * t).exp()).re;
        }
        y
    }
}

/// PID loop (continuous integral state, no lag, no saturation) against the analytic
/// third-order response. Gains placing the poles at -2 and -zeta wn +- i wd (wn = 4, zeta 0.6):
/// a kd = 2 + 2 zeta wn, a kp = wn^2 + 4 zeta wn, a ki = 2 wn^2. Step 1 deg (-1 deg in yaw),
/// deflection at most 2 deg. Tolerance 1e-3 of the step (module documentation); measured
/// 9.5e-6 (pitch, yaw; largest command 1.28 deg) and 2.7e-12 (roll).
#[test]
fn pid_loop_matches_the_third_order_response() {
    let (wn, zeta, p) = (4.0_f64, 0.6_f64, 2.0_f64);
    for (axis, step_deg) in [(1usize, 1.0_f64), (2, -1.0), (0, 1.0)] {
        let a = if axis == 0 {
            1.0 / I_ROLL
        } else {
            THRUST * ARM / I_PITCH_YAW
        };
        let kd = (p + 2.0 * zeta * wn) / a;
        let kp = (wn * wn + 2.0 * zeta * wn * p) / a;
        let ki = p * wn * wn / a;
        // the companion-matrix roots are the designed poles (1e-12: eigenvalue rounding)
        let c = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -a * ki, -a * kp, -a * kd);
        let roots = c.complex_eigenvalues();
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let designed = [
            Complex::new(-p, 0.0),
            Complex::new(-zeta * wn, wd),
            Complex::new(-zeta * wn, -wd),
        ];
        for d in designed {
            assert!(
                roots.iter().any(|r| (r - d).norm() < 1e-12),
                "{roots} vs {d}"
            );
        }
        let mut g = [[0.0; 3]; 3];
        g[0][axis] = kp;
        g[1][axis] = ki;
        g[2][axis] = kd;
        let l = Loop::new(
            axis,
            json!({"reference": reference(axis, step_deg), "kp": g[0], "ki": g[1], "kd": g[2]}),
        );
        let step = step_deg.to_radians();
        let response = third_order(a, kp, ki, kd);
        // theta(0) = 0: the residues sum to -1 (1e-12: residues of order 1 from roots with
        // eigenvalue rounding; measured 2.3e-14)
        assert!(response(0.0).abs() < 1e-12, "{}", response(0.0));
        let (worst, max_u) = run_continuous(&l, 6.0, |t| step * response(t));
        let rel = worst / step.abs();
        eprintln!(
            "PID axis {axis}: worst |theta - analytic| = {rel:e} of the step, max |u| = {max_u}"
        );
        assert!(rel < 1e-3, "axis {axis}: {rel:e}");
        if axis != 0 {
            assert!(
                max_u <= 2f64.to_radians(),
                "deflection {} deg",
                max_u.to_degrees()
            );
        }
        // The integral removes nothing here (no disturbance) but the response overshoots,
        // as the zero at -ki/kp makes it: a check that the integral is live.
        let peak = (0..6000)
            .map(|k| response(k as f64 * 1e-3))
            .fold(0.0_f64, f64::max);
        assert!(peak > 1.05, "{peak}");
    }
}

/// Discrete PID (sample period 10 ms, outputs held between samples) on the pitch axis against
/// the exact zero-order-hold recursion of the linear plant theta'' = a u:
///
/// ```text
/// u_k = kp e_k + ki I_k - kd q_k,   I_(k+1) = I_k + T e_k,
/// theta_(k+1) = theta_k + T q_k + a u_k T^2 / 2,   q_(k+1) = q_k + a T u_k
/// ```
///
/// The commands seen by the motor between samples are checked to be the held ones. Tolerance
/// 1e-3 of the step (the sin(u) of the motor as above, ~1e-4); measured 1.0e-5.
#[test]
fn discrete_pid_matches_the_zero_order_hold_recursion() {
    let (wn, zeta, p) = (4.0_f64, 0.6_f64, 2.0_f64);
    let a = THRUST * ARM / I_PITCH_YAW;
    let kd = (p + 2.0 * zeta * wn) / a;
    let kp = (wn * wn + 2.0 * zeta * wn * p) / a;
    let ki = p * wn * wn / a;
    let period = 0.01;
    let mut l = Loop::new(
        1,
        json!({"reference": reference(1, 1.0), "kp": [0.0, kp, 0.0], "ki": [0.0, ki, 0.0],
               "kd": [0.0, kd, 0.0], "sample_period": period}),
    );
    let step = 1f64.to_radians();
    let sub = 10;
    let h = period / sub as f64;
    let mut x = [0.0; 5];
    // the recursion
    let (mut th, mut q, mut int) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut worst = 0.0_f64;
    let mut max_u = 0.0_f64;
    for k in 0..600 {
        let t = k as f64 * period;
        let at = l.inputs(t, x[0], x[1]);
        let held = sample(&mut l.ctrl, &at);
        let e = step - th;
        let u = kp * e + ki * int - kd * q;
        // the instance computed the same u from the same (nearly) state
        assert!(
            (-held[0] - u).abs() < 1e-3 * step,
            "k {k}: {} vs {u}",
            -held[0]
        );
        max_u = max_u.max(u.abs());
        for j in 0..sub {
            let (next, out) = rk4(|t, x| l.rhs_held(t, x), t + j as f64 * h, &x, h);
            assert_eq!(
                out[..N_CONTROL],
                held[..N_CONTROL],
                "held between samples at k {k}, sub-step {j}"
            );
            x = next;
        }
        int += period * e;
        th += period * q + a * u * period * period / 2.0;
        q += a * period * u;
        worst = worst.max((x[0] - th).abs());
    }
    let rel = worst / step;
    eprintln!(
        "discrete PID: worst |theta - ZOH recursion| = {rel:e} of the step, max |u| = {max_u}"
    );
    assert!(rel < 1e-3, "{rel:e}");
    assert!(max_u <= 2f64.to_radians());
    // settled at the reference within 1e-3 after 6 s (the slowest pole e^(-2 * 6) = 6e-6)
    assert!((x[0] - step).abs() < 1e-3 * step, "{}", x[0] / step);
}
