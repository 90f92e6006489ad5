//! Model kind `pid_attitude`: PID attitude control of roll, pitch and yaw following a reference
//! attitude programme, producing the deflection commands of a gimballed motor and a roll-moment
//! command.
//!
//! # Reference frame (`frame`)
//! The reference attitude is a table of 3-2-1 Euler angles [yaw, pitch, roll] (deg) against
//! the time tau since the controller was **first enabled** (its `initialise` records the host
//! time t0; disabling and re-enabling does not restart it), relative to a frame F:
//! * `"ned"`: the local geodetic NED frame at the vehicle, moving with it (input
//!   `dcm_ned_from_ecef`, `C_FE = C_NE(t)`);
//! * `"launch_inertial"`: an inertial frame L fixed at the launch point and time, as launch
//!   pitch programmes are written: the NED frame of the vehicle's position at t0 (read from
//!   `dcm_ned_from_ecef` in `initialise`), frozen in inertial space. The Earth then turns under
//!   it: `C_LE(t) = C_NE(t0) R3(-omega_e (t - t0))` (omega_e from `earth_rotation_rate`).
//!   Only the Earth's rotation since t0 enters, never the ECI axes, so the launch epoch (the
//!   Earth rotation angle theta0 at t = 0, `sim.earth_rotation_angle`) does not change this
//!   frame nor the controller: the model reads no `earth_rotation_angle`.
//!
//! The reference attitude is `C_RF = R1(roll) R2(pitch) R3(yaw)`, interpolated linearly in
//! the angles ([`crate::reference`]); the actual one is `C_BF = C_BE C_FE^T` (input
//! `dcm_body_from_ecef`).
//!
//! # Error
//! The attitude error is **not** a difference of Euler angles: it is the rotation vector
//! (unit axis times angle, rad) of `C_RB = C_RF C_BF^T`, the rotation that takes the actual
//! body frame B to the reference frame R, in body axes ([`crate::rotation::rotation_vector`]):
//!
//! ```text
//! C_RB = cos(a) 1 - sin(a) [k x] + (1 - cos(a)) k k^T,    e = a k = [e_roll, e_pitch, e_yaw]
//! ```
//!
//! To first order e = -vee(C_RB), the body-axis small-angle vector. A positive pitch error
//! (e_pitch > 0) means the reference is nose-up of the body about body +y; positive yaw: nose
//! right about +z; positive roll: right wing down about +x.
//!
//! The rate error is `omega_ref - omega`, body axes, where `omega` is the body rate relative to
//! F: `rate_inertial_body` for `launch_inertial`; for `ned`, `rate_inertial_body - C_BE
//! (0, 0, omega_e)` (the Earth's rate), **neglecting the transport rate** of the NED frame over
//! the Earth (|v| / R: 1.6e-4 rad/s at 1 km/s, a bias of kd times that in the damping term).
//! `omega_ref = C_RB^T omega_R`, with omega_R the angular velocity of the reference frame
//! relative to F from the table's angle rates (3-2-1 kinematics,
//! [`crate::rotation::euler321_body_rate`]; piecewise constant: the rate term jumps at the
//! table's points, which an adaptive integrator meets with a rejected step).
//!
//! # Law
//! Per axis i in [roll, pitch, yaw], with gains `kp`, `ki`, `kd` and the integral I of e:
//!
//! ```text
//! v_i = kp_i e_i + ki_i I_i + kd_i (omega_ref - omega)_i,     u_i = clamp(v_i, +-output_limit_i)
//! ```
//!
//! **Anti-windup** (conditional integration, i.e. the integral is clamped): the integral of
//! axis i does not change while the output is saturated (|v_i| > limit_i) and the error would
//! drive it further into saturation (v_i ki_i e_i > 0); it integrates again as soon as the error
//! turns or the output leaves the limit.
//!
//! Outputs: `deflection_command = [-u_pitch, -u_yaw]` (rad) and `roll_command = u_roll`
//! (N*m). The minus signs follow the `gimballed_motor` convention (a positive pitch deflection
//! tilts the thrust to body -z, which with the gimbal aft of the CM pitches the nose **down**):
//! a positive pitch error commands a negative pitch deflection, hence a nose-up moment
//! T l sin(u_pitch); a positive yaw error commands a negative yaw deflection, a nose-right
//! moment. The pitch and yaw gains are therefore in rad of deflection per rad of error (kp,
//! 1), per rad*s (ki, 1/s) and per rad/s (kd, s); the roll gains give a roll moment about body
//! +x: N*m/rad, N*m/(rad*s), N*m*s/rad. No roll actuator is modelled: `roll_command` is for a
//! roll-control model (or a test) to apply.
//!
//! # Continuous or discrete
//! * Without `sample_period`: continuous; I is the state `error_integral` (3, rad*s, body,
//!   initial 0) with dI/dt = e (or 0 under anti-windup), the outputs are computed at every
//!   evaluation.
//! * With `sample_period` T: a discrete model. At each sample time t_k (the host calls
//!   `discrete_update` at start + k T) it computes `u_k` from `e_k`, the rate error and `I_k`,
//!   holds the outputs until the next sample, and integrates with the period (left rectangle):
//!   `I_(k+1) = I_k + T e_k` (unchanged under anti-windup). I_0 = 0. No continuous state.
//!   `attitude_error` is then the error at the last sample.
//!
//! # Stages
//! One stage (0): it reads `dcm_body_from_ecef` and `rate_inertial_body` (dynamics stage 0),
//! `dcm_ned_from_ecef` (Earth model, stage 0), `time` and `earth_rotation_rate` (host); a
//! gimballed motor reads `deflection_command` in its stage 0.

use nalgebra::{Matrix3, Vector3};
use rts_dynamics::attitude::dcm_321;
use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc, State,
};
use serde::Deserialize;

use crate::reference::AttitudeTable;
use crate::rotation::{euler321_body_rate, launch_from_ecef, rotation_vector};

const KIND: &str = "pid_attitude";

/// Default absolute tolerance of the state `error_integral`, rad*s.
pub const INTEGRAL_ATOL: f64 = 1e-9;

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "frame",
        unit: "1",
        doc: "frame of the reference attitude, required: \"ned\" (local geodetic NED at the \
              vehicle) or \"launch_inertial\" (the NED frame of the position at the time the \
              controller is first enabled, frozen in inertial space)",
    },
    ParamDoc {
        name: "reference",
        unit: "s, deg",
        doc: "reference attitude programme {\"time\": [...], \"euler321_deg\": [[yaw, pitch, \
              roll], ...]}: time since the controller was first enabled (s, strictly \
              increasing, one point or more), 3-2-1 angles of the reference relative to frame \
              (deg), interpolated linearly, held before the first and after the last point; \
              required",
    },
    ParamDoc {
        name: "kp",
        unit: "N*m/rad, 1, 1",
        doc: "proportional gains [roll, pitch, yaw] >= 0: roll moment per rad of roll error; \
              rad of deflection per rad of pitch and yaw error; required",
    },
    ParamDoc {
        name: "ki",
        unit: "N*m/(rad*s), 1/s, 1/s",
        doc: "integral gains [roll, pitch, yaw] >= 0 on the error integral (rad*s) (default \
              [0, 0, 0])",
    },
    ParamDoc {
        name: "kd",
        unit: "N*m*s/rad, s, s",
        doc: "rate gains [roll, pitch, yaw] >= 0 on omega_ref - omega (rad/s, body) (default \
              [0, 0, 0])",
    },
    ParamDoc {
        name: "output_limit",
        unit: "N*m, rad, rad",
        doc: "limits [roll, pitch, yaw] > 0 of the control signals u (|roll_command| in N*m; \
              |pitch| and |yaw deflection command| in rad), with anti-windup of the integral \
              (default none: unlimited)",
    },
    ParamDoc {
        name: "sample_period",
        unit: "s",
        doc: "sample period T > 0 of a discrete controller (outputs held between samples, \
              integral I_(k+1) = I_k + T e_k); default none: continuous, integral as the state \
              error_integral",
    },
];

/// The kind `pid_attitude`.
pub const PID_ATTITUDE: KindInfo = KindInfo {
    name: KIND,
    doc: "PID attitude control of roll, pitch and yaw, continuous (integral as the state \
          error_integral, rad*s) or discrete (sample_period, outputs held). Follows a 3-2-1 \
          reference attitude table vs time since first enabled in frame \"ned\" (local) or \
          \"launch_inertial\" (the initial NED frame frozen in inertial space). The error is \
          the rotation vector of C_ref,B = C_ref,F C_B,F^T (body axes, rad), not Euler-angle \
          differences; u = kp e + ki int(e) + kd (omega_ref - omega), per-axis output limits \
          with conditional-integration anti-windup. Outputs deflection_command [-u_pitch, \
          -u_yaw] (rad, for gimballed_motor: a positive pitch error gives a nose-up moment), \
          roll_command u_roll (N*m about body +x) and attitude_error (rad, body).",
    params: PARAMS,
    example_params: r#"{"frame": "launch_inertial",
        "reference": {"time": [0, 5, 20], "euler321_deg": [[90, 90, 0], [90, 90, 0], [90, 60, 0]]},
        "kp": [0.5, 1.0, 1.0], "ki": [0.0, 0.2, 0.2], "kd": [0.1, 0.3, 0.3],
        "output_limit": [5.0, 0.087, 0.087]}"#,
    create: PidAttitude::create,
};

/// The frame of the reference attitude.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// Local geodetic NED at the vehicle.
    Ned,
    /// The NED frame at the first enable, frozen in inertial space.
    LaunchInertial,
}

/// Continuous or discrete operation.
enum Mode {
    /// The integral is this state.
    Continuous { integral: State },
    /// Held outputs and the integral, updated at the samples.
    Discrete {
        period: f64,
        /// I_k, rad*s.
        integral: [f64; 3],
        /// The control signals u (after the limits) of the last sample.
        held_u: [f64; 3],
        /// The error of the last sample, rad.
        held_e: [f64; 3],
    },
}

/// An instance of kind `pid_attitude`.
pub struct PidAttitude {
    frame: Frame,
    reference: AttitudeTable,
    kp: [f64; 3],
    ki: [f64; 3],
    kd: [f64; 3],
    limit: [f64; 3],
    mode: Mode,
    /// Host time of the first enable, s.
    start: Option<f64>,
    /// C_NE at the first enable (the launch frame from ECEF at t0).
    c_ne0: Matrix3<f64>,
    // inputs
    time: Input,
    earth_rate: Input,
    c_be_in: Input,
    c_ne_in: Input,
    rate_in: Input,
    // outputs
    deflection_out: Output,
    roll_out: Output,
    error_out: Output,
    /// Breakpoint: host time of the next reference point, s.
    next_point_out: Output,
}

/// Error and rate error at one evaluation.
#[derive(Clone, Copy, Debug)]
struct Sensed {
    /// Attitude error e (rotation vector taking B to R), body, rad.
    e: [f64; 3],
    /// omega_ref - omega, body, rad/s.
    rate_error: [f64; 3],
}

/// The input values the error needs.
struct Readings {
    t: f64,
    omega_e: f64,
    c_be: [f64; 9],
    c_ne: [f64; 9],
    w: [f64; 3],
}

fn gains(p: &Params<'_>, name: &str, default: Option<[f64; 3]>) -> Result<[f64; 3], ModelError> {
    let g: [f64; 3] = match (p.optional(name)?, default) {
        (Some(g), _) => g,
        (None, Some(d)) => d,
        (None, None) => {
            return Err(ModelError::parameter(format!(
                "missing required parameter `{name}` ([roll, pitch, yaw] gains)"
            )))
        }
    };
    for (axis, v) in ["roll", "pitch", "yaw"].iter().zip(g) {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ModelError::parameter(format!(
                "parameter `{name}` ({axis}) must be a finite number >= 0, got {v} (the sign \
                 conventions make every gain of a stable loop non-negative)"
            )));
        }
    }
    Ok(g)
}

/// The control signals u (after the limits) and, per axis, whether the integral must hold
/// (anti-windup), for the error `e`, the rate error `r` and the integral `i`.
fn control_law(
    kp: &[f64; 3],
    ki: &[f64; 3],
    kd: &[f64; 3],
    limit: &[f64; 3],
    s: &Sensed,
    i: &[f64; 3],
) -> ([f64; 3], [bool; 3]) {
    let mut u = [0.0; 3];
    let mut hold = [false; 3];
    for k in 0..3 {
        let v = kp[k] * s.e[k] + ki[k] * i[k] + kd[k] * s.rate_error[k];
        hold[k] = v.abs() > limit[k] && v * ki[k] * s.e[k] > 0.0;
        u[k] = v.clamp(-limit[k], limit[k]);
    }
    (u, hold)
}

impl PidAttitude {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, KIND, PARAMS)?;
        let frame: Frame = p.required("frame")?;
        let reference_value: serde_json::Value = p.required("reference")?;
        let reference = AttitudeTable::from_param("reference", &reference_value)?;
        let kp = gains(&p, "kp", None)?;
        let ki = gains(&p, "ki", Some([0.0; 3]))?;
        let kd = gains(&p, "kd", Some([0.0; 3]))?;
        let limit = match p.optional::<[f64; 3]>("output_limit")? {
            Some(l) => {
                for (axis, v) in ["roll", "pitch", "yaw"].iter().zip(l) {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(ModelError::parameter(format!(
                            "parameter `output_limit` ({axis}) must be a finite number > 0, \
                             got {v}"
                        )));
                    }
                }
                l
            }
            None => [f64::INFINITY; 3],
        };
        let period: Option<f64> = p.optional("sample_period")?;
        if let Some(t) = period {
            if !(t.is_finite() && t > 0.0) {
                return Err(ModelError::parameter(format!(
                    "parameter `sample_period` must be a finite number > 0 s, got {t}"
                )));
            }
        }

        // --- ports
        let time = d
            .port(
                "time",
                1,
                "s",
                "none",
                "simulation time (host sim.time), s; the reference table runs on the time \
                 since the controller was first enabled",
            )
            .input();
        let earth_rate = d
            .port(
                "earth_rotation_rate",
                1,
                "rad/s",
                "none",
                "Earth rotation rate about ECEF z (host), rad/s: turns the Earth under the \
                 launch frame, and is the NED frame's rate removed from the body rate for frame \
                 ned",
            )
            .input();
        let c_be_in = d
            .port(
                "dcm_body_from_ecef",
                9,
                "1",
                "body<-ecef",
                "actual attitude C_BE, row-major, v_body = C v_ecef",
            )
            .input();
        let c_ne_in = d
            .port(
                "dcm_ned_from_ecef",
                9,
                "1",
                "ned<-ecef",
                "geodetic NED at the vehicle C_NE, row-major: the reference frame for frame ned \
                 (every evaluation); for launch_inertial read once, in initialise (the launch \
                 frame)",
            )
            .input();
        let rate_in = d
            .port(
                "rate_inertial_body",
                3,
                "rad/s",
                "body",
                "body angular velocity relative to inertial space, body axes, rad/s",
            )
            .input();
        let mode = match period {
            None => Mode::Continuous {
                integral: d
                    .port(
                        "error_integral",
                        3,
                        "rad*s",
                        "body",
                        "integral of the attitude error [roll, pitch, yaw], body axes, rad*s \
                         (held under anti-windup)",
                    )
                    .state(&[0.0; 3], INTEGRAL_ATOL),
            },
            Some(period) => {
                d.sample_period(period);
                Mode::Discrete {
                    period,
                    integral: [0.0; 3],
                    held_u: [0.0; 3],
                    held_e: [0.0; 3],
                }
            }
        };
        let deflection_out = d
            .port(
                "deflection_command",
                2,
                "rad",
                "body",
                "gimbal deflection command [pitch, yaw] = [-u_pitch, -u_yaw], rad \
                 (gimballed_motor convention: positive pitch tilts the thrust to -z)",
            )
            .output();
        let roll_out = d
            .port(
                "roll_command",
                1,
                "N*m",
                "none",
                "roll control moment demand u_roll about body +x, N*m (no roll actuator is \
                 modelled)",
            )
            .output();
        let error_out = d
            .port(
                "attitude_error",
                3,
                "rad",
                "body",
                "attitude error e [roll, pitch, yaw]: rotation vector taking the body frame \
                 to the reference, body axes, rad (discrete: at the last sample)",
            )
            .output();

        let next_point_out = d
            .port(
                "next_reference_point",
                1,
                "s",
                "none",
                "host time of the next point of the reference programme (its rates jump \
                 there), s; +inf after the last: a breakpoint, the integrator ends steps there",
            )
            .breakpoint();

        Ok(Box::new(PidAttitude {
            frame,
            reference,
            kp,
            ki,
            kd,
            limit,
            mode,
            start: None,
            c_ne0: Matrix3::identity(),
            time,
            earth_rate,
            c_be_in,
            c_ne_in,
            rate_in,
            deflection_out,
            roll_out,
            error_out,
            next_point_out,
        }))
    }

    /// Host time of the next reference point after host time `t` (s; `+inf` after the last
    /// or before initialise).
    fn next_point(&self, t: f64) -> f64 {
        self.start
            .map_or(f64::INFINITY, |t0| self.reference.next_point(t0, t))
    }

    fn not_initialised() -> ModelError {
        ModelError::model(format!(
            "{KIND}: evaluated before initialise (the start time of the reference is unknown)"
        ))
    }

    /// Attitude and rate errors (allocation-free on success).
    fn sense(&self, r: &Readings) -> Result<Sensed, ModelError> {
        let t0 = self.start.ok_or_else(Self::not_initialised)?;
        let tau = r.t - t0;
        let c_be = Matrix3::from_row_slice(&r.c_be);
        let c_fe = match self.frame {
            Frame::Ned => Matrix3::from_row_slice(&r.c_ne),
            Frame::LaunchInertial => launch_from_ecef(&self.c_ne0, r.omega_e, tau),
        };
        let c_bf = c_be * c_fe.transpose();
        let refs = self.reference.eval(tau);
        let [yaw, pitch, roll] = refs.angles;
        let c_rb = dcm_321(yaw, pitch, roll) * c_bf.transpose();
        let e = rotation_vector(&c_rb);
        let w_ref = c_rb.transpose() * euler321_body_rate(refs.angles, refs.rates);
        let mut w = Vector3::from(r.w);
        if self.frame == Frame::Ned {
            w -= c_be * Vector3::new(0.0, 0.0, r.omega_e);
        }
        let rate_error = w_ref - w;
        let s = Sensed {
            e: [e.x, e.y, e.z],
            rate_error: [rate_error.x, rate_error.y, rate_error.z],
        };
        if !(s.e.iter().chain(&s.rate_error).all(|v| v.is_finite())) {
            return Err(ModelError::domain(
                "pid_attitude: non-finite attitude error (check dcm_body_from_ecef, \
                 dcm_ned_from_ecef, rate_inertial_body and time)",
            ));
        }
        Ok(s)
    }

    fn write(&self, set: &mut impl FnMut(Output, &[f64]), u: &[f64; 3], e: &[f64; 3]) {
        set(self.deflection_out, &[-u[1], -u[2]]);
        set(self.roll_out, &[u[0]]);
        set(self.error_out, e);
    }
}

macro_rules! readings {
    ($self:ident, $io:ident) => {
        Readings {
            t: $io.scalar($self.time),
            omega_e: $io.scalar($self.earth_rate),
            c_be: $io.matrix3($self.c_be_in),
            c_ne: $io.matrix3($self.c_ne_in),
            w: $io.vector3($self.rate_in),
        }
    };
}

impl Model for PidAttitude {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        self.start = Some(io.scalar(self.time));
        if self.frame == Frame::LaunchInertial {
            let c = io.matrix3(self.c_ne_in);
            if !c.iter().all(|v| v.is_finite()) {
                return Err(ModelError::model(
                    "pid_attitude: input `dcm_ned_from_ecef` is not finite at the first enable \
                     (the launch frame cannot be built)",
                ));
            }
            self.c_ne0 = Matrix3::from_row_slice(&c);
        }
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        if !io.trial() {
            io.set_scalar(self.next_point_out, self.next_point(io.scalar(self.time)));
        }
        match self.mode {
            Mode::Continuous { integral } => {
                let s = self.sense(&readings!(self, io))?;
                let st = io.state(integral);
                let i = [st[0], st[1], st[2]];
                let (u, hold) = control_law(&self.kp, &self.ki, &self.kd, &self.limit, &s, &i);
                let mut di = [0.0; 3];
                for k in 0..3 {
                    if !hold[k] {
                        di[k] = s.e[k];
                    }
                }
                io.set_derivative(integral, &di);
                self.write(&mut |h, v| io.set(h, v), &u, &s.e);
            }
            Mode::Discrete { held_u, held_e, .. } => {
                self.write(&mut |h, v| io.set(h, v), &held_u, &held_e);
            }
        }
        Ok(())
    }

    fn discrete_update(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        let s = self.sense(&readings!(self, io))?;
        let Mode::Discrete {
            period,
            integral,
            held_u,
            held_e,
        } = &mut self.mode
        else {
            return Ok(());
        };
        let (u, hold) = control_law(&self.kp, &self.ki, &self.kd, &self.limit, &s, integral);
        for k in 0..3 {
            if !hold[k] {
                integral[k] += *period * s.e[k];
            }
        }
        *held_u = u;
        *held_e = s.e;
        let (u, e) = (*held_u, *held_e);
        self.write(&mut |h, v| io.set(h, v), &u, &e);
        let next_point = self.next_point(io.scalar(self.time));
        io.set_scalar(self.next_point_out, next_point);
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_dynamics::attitude::{r1, r2, r3};
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::testing::{create, port_signature};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::{json, Value};

    /// Input layout: time 0, earth_rotation_rate 1, dcm_body_from_ecef 2..11,
    /// dcm_ned_from_ecef 11..20, rate_inertial_body 20..23. Outputs: deflection_command 0..2,
    /// roll_command 2, attitude_error 3..6.
    pub(crate) const N_IN: usize = 23;
    pub(crate) const N_OUT: usize = 7;
    /// The control outputs (deflection, roll, error) before the breakpoint output.
    pub(crate) const N_CONTROL: usize = 6;

    pub(crate) fn inputs(
        t: f64,
        omega_e: f64,
        c_be: &Matrix3<f64>,
        c_ne: &Matrix3<f64>,
        w: [f64; 3],
    ) -> [f64; N_IN] {
        let mut x = [0.0; N_IN];
        x[0] = t;
        x[1] = omega_e;
        for i in 0..3 {
            for j in 0..3 {
                x[2 + 3 * i + j] = c_be[(i, j)];
                x[11 + 3 * i + j] = c_ne[(i, j)];
            }
        }
        x[20..23].copy_from_slice(&w);
        x
    }

    pub(crate) fn controller(params: Value) -> StaticInstance {
        create(&LIBRARY, KIND, params).unwrap()
    }

    /// Outputs and integral derivative (continuous) at the given inputs and integral.
    pub(crate) fn eval(
        inst: &StaticInstance,
        x: &[f64; N_IN],
        integral: [f64; 3],
    ) -> ([f64; N_OUT], [f64; 3]) {
        let n_states = inst
            .declaration()
            .len_of(&rts_plugin_api::decl::STATE_ROLES);
        let mut s = integral;
        let mut out = [f64::NAN; N_OUT];
        let mut d = [f64::NAN; 3];
        inst.derivatives(Buffers {
            time: x[0],
            stage: 0,
            inputs: x,
            states: &mut s[..n_states],
            outputs: &mut out,
            derivatives: &mut d[..n_states],
        })
        .unwrap();
        (out, d)
    }

    pub(crate) fn initialise(inst: &mut StaticInstance, x: &[f64; N_IN]) {
        let n_states = inst
            .declaration()
            .len_of(&rts_plugin_api::decl::STATE_ROLES);
        let mut s = [0.0; 3];
        inst.initialise(Buffers {
            time: x[0],
            stage: 0,
            inputs: x,
            states: &mut s[..n_states],
            outputs: &mut [0.0; N_OUT],
            derivatives: &mut [0.0; 3][..n_states],
        })
        .unwrap();
    }

    pub(crate) fn sample(inst: &mut StaticInstance, x: &[f64; N_IN]) -> [f64; N_OUT] {
        let mut out = [f64::NAN; N_OUT];
        inst.discrete_update(Buffers {
            time: x[0],
            stage: 0,
            inputs: x,
            states: &mut [],
            outputs: &mut out,
            derivatives: &mut [],
        })
        .unwrap();
        out
    }

    fn constant_reference(yaw: f64, pitch: f64, roll: f64) -> Value {
        json!({"time": [0.0], "euler321_deg": [[yaw, pitch, roll]]})
    }

    fn id() -> Matrix3<f64> {
        Matrix3::identity()
    }

    #[test]
    fn ports() {
        use PortRole::*;
        let s = |n: &str, r, k, u: &str, f: &str| {
            (n.to_string(), r, k, u.to_string(), f.to_string(), 0)
        };
        let inputs = vec![
            s("time", Input, 1, "s", "none"),
            s("earth_rotation_rate", Input, 1, "rad/s", "none"),
            s("dcm_body_from_ecef", Input, 9, "1", "body<-ecef"),
            s("dcm_ned_from_ecef", Input, 9, "1", "ned<-ecef"),
            s("rate_inertial_body", Input, 3, "rad/s", "body"),
        ];
        let outputs = vec![
            s("deflection_command", Output, 2, "rad", "body"),
            s("roll_command", Output, 1, "N*m", "none"),
            s("attitude_error", Output, 3, "rad", "body"),
            s("next_reference_point", Breakpoint, 1, "s", "none"),
        ];
        let p = json!({"frame": "ned", "reference": constant_reference(0.0, 0.0, 0.0),
                       "kp": [1.0, 1.0, 1.0]});
        let c = controller(p.clone());
        let mut want = inputs.clone();
        want.push(s("error_integral", State, 3, "rad*s", "body"));
        want.extend(outputs.clone());
        assert_eq!(port_signature(&c), want);
        assert_eq!(c.declaration().sample_period, None);
        assert_eq!(c.declaration().ports[5].initial, vec![0.0; 3]);

        let mut pd = p;
        pd["sample_period"] = json!(0.02);
        let d = controller(pd);
        let mut want = inputs;
        want.extend(outputs);
        assert_eq!(port_signature(&d), want);
        assert_eq!(d.declaration().sample_period, Some(0.02));
    }

    /// Errors and the control law at hand-checked attitudes; signs of every axis.
    #[test]
    fn error_vector_and_law_signs() {
        let mut c = controller(json!({"frame": "ned",
            "reference": constant_reference(0.0, 0.0, 0.0),
            "kp": [10.0, 2.0, 3.0], "kd": [1.0, 0.5, 0.25]}));
        let x0 = inputs(0.0, 0.0, &id(), &id(), [0.0; 3]);
        initialise(&mut c, &x0);
        // Body pitched up by 0.01 rad (C_BF = R2(0.01)), reference level: e = (0, -0.01, 0),
        // nose-down correction: u_pitch = -0.02, deflection_command[0] = +0.02 rad (a positive
        // pitch deflection pitches the nose down).
        let (o, d) = eval(&c, &inputs(1.0, 0.0, &r2(0.01), &id(), [0.0; 3]), [0.0; 3]);
        // 1e-15: the rotation vector of a single-axis rotation is exact to rounding.
        assert!((o[3] - 0.0).abs() < 1e-18 && (o[4] + 0.01).abs() < 1e-15 && o[5].abs() < 1e-18);
        assert!((o[0] - 0.02).abs() < 1e-15 && o[1].abs() < 1e-18, "{o:?}");
        assert_eq!(d, [o[3], o[4], o[5]]); // dI/dt = e
                                           // Body yawed right (R3(0.02)): e_yaw = -0.02, u_yaw = -0.06, command[1] = +0.06
                                           // (positive yaw deflection: nose-left moment).
        let (o, _) = eval(&c, &inputs(1.0, 0.0, &r3(0.02), &id(), [0.0; 3]), [0.0; 3]);
        assert!(
            (o[5] + 0.02).abs() < 1e-15 && (o[1] - 0.06).abs() < 1e-15,
            "{o:?}"
        );
        // Body rolled right (R1(0.03)): e_roll = -0.03, roll_command = 10 * -0.03 N*m.
        let (o, _) = eval(&c, &inputs(1.0, 0.0, &r1(0.03), &id(), [0.0; 3]), [0.0; 3]);
        assert!((o[2] + 0.3).abs() < 1e-14, "{o:?}");
        // Rate damping: pitching up at 0.1 rad/s at zero error: u_pitch = -0.5 * 0.1.
        let (o, _) = eval(
            &c,
            &inputs(1.0, 0.0, &id(), &id(), [0.2, 0.1, -0.4]),
            [0.0; 3],
        );
        assert!((o[0] - 0.05).abs() < 1e-15, "{o:?}");
        assert!((o[1] - 0.25 * -0.4).abs() < 1e-15, "{o:?}");
        assert!((o[2] + 0.2).abs() < 1e-15, "{o:?}");
        // Not a difference of Euler angles: a reference of yaw 90, pitch 10 and a body at yaw
        // 90, pitch 0: the error is 10 deg about body +y (the pitch axis of the yawed body).
        let mut c = controller(json!({"frame": "ned",
            "reference": constant_reference(90.0, 10.0, 0.0), "kp": [1.0, 1.0, 1.0]}));
        initialise(&mut c, &x0);
        let body = dcm_321(90f64.to_radians(), 0.0, 0.0);
        let (o, _) = eval(&c, &inputs(1.0, 0.0, &body, &id(), [0.0; 3]), [0.0; 3]);
        assert!(
            (o[4] - 10f64.to_radians()).abs() < 1e-15 && o[3].abs() < 1e-15 && o[5].abs() < 1e-15,
            "{o:?}"
        );
        // Near the 3-2-1 singularity (pitch 89.9 vs 90.1 deg) Euler differences mislead
        // (yaw and roll swap freely); the rotation vector is 0.2 deg about +y.
        let mut c = controller(json!({"frame": "ned",
            "reference": constant_reference(30.0, 89.9, 10.0), "kp": [1.0, 1.0, 1.0]}));
        initialise(&mut c, &x0);
        let r = dcm_321(30f64.to_radians(), 89.9f64.to_radians(), 10f64.to_radians());
        let body = r2(-0.2f64.to_radians()) * r; // body 0.2 deg beyond the reference
        let (o, _) = eval(&c, &inputs(1.0, 0.0, &body, &id(), [0.0; 3]), [0.0; 3]);
        assert!((o[4] - 0.2f64.to_radians()).abs() < 1e-15, "{o:?}");
        assert!(o[3].abs() < 1e-15 && o[5].abs() < 1e-15, "{o:?}");
    }

    /// Frame ned: the reference is relative to C_NE; the Earth's rate is not a rate error.
    /// Frame launch_inertial: the NED frame at the first enable frozen in inertial space, so
    /// a vehicle at rest on the rotating Earth drifts from it by omega_e tau about the Earth's
    /// axis (-omega_e tau (cos lat, 0, -sin lat) in NED axes) and its inertial rate is a rate
    /// error.
    #[test]
    fn reference_frames() {
        let w_e = 7.292115e-5;
        let lat = 35f64.to_radians();
        let lon = -80f64.to_radians();
        // C_NE = R2(-lat - 90 deg) R3(lon) (geodetic NED from ECEF)
        let c_ne = r2(-lat - std::f64::consts::FRAC_PI_2) * r3(lon);
        let c_be = c_ne; // body = NED, at rest on the Earth
        let w_body = c_be * Vector3::new(0.0, 0.0, w_e);
        let w = [w_body.x, w_body.y, w_body.z];
        let base = json!({"reference": constant_reference(0.0, 0.0, 0.0),
                          "kp": [1.0, 1.0, 1.0], "kd": [1.0, 1.0, 1.0]});
        let mut ned = base.clone();
        ned["frame"] = json!("ned");
        let mut n = controller(ned);
        let t0 = 20.0;
        initialise(&mut n, &inputs(t0, w_e, &c_be, &c_ne, w));
        let (o, _) = eval(&n, &inputs(t0 + 1000.0, w_e, &c_be, &c_ne, w), [0.0; 3]);
        // error zero and rate error |w - C_BE w_e z| = 0 to rounding (1e-20 of 7e-5).
        assert!(o[..N_CONTROL].iter().all(|v| v.abs() < 1e-19), "{o:?}");

        let mut li = base;
        li["frame"] = json!("launch_inertial");
        let mut l = controller(li);
        initialise(&mut l, &inputs(t0, w_e, &c_be, &c_ne, w));
        // At the first enable: no error; rate error = -w (the body turns with the Earth).
        let (o, _) = eval(&l, &inputs(t0, w_e, &c_be, &c_ne, w), [0.0; 3]);
        assert!(o[3..6].iter().all(|v| v.abs() < 1e-18), "{o:?}");
        // u_pitch = kd * (-w_y); command = -u_pitch = w_y
        assert!(
            (o[0] - w[1]).abs() < 1e-20 && (o[2] + w[0]).abs() < 1e-20,
            "{o:?}"
        );
        // 1000 s later: the body has turned by +w_e tau about the Earth's axis relative to L;
        // the rotation back is e = -w_e tau (cos lat, 0, -sin lat) (NED = body axes at t0;
        // about the axis they coincide). Exact rotation vector: 1e-15 of 0.073 rad.
        let tau = 1000.0;
        let (o, _) = eval(&l, &inputs(t0 + tau, w_e, &c_be, &c_ne, w), [0.0; 3]);
        let want = [-w_e * tau * lat.cos(), 0.0, w_e * tau * lat.sin()];
        for k in 0..3 {
            assert!(
                (o[3 + k] - want[k]).abs() < 1e-15,
                "{:?} vs {want:?}",
                &o[3..6]
            );
        }
    }

    /// The reference rate feeds the rate term: body on a pitch ramp of -1 deg/s (a pitch-over)
    /// with the body following it exactly has zero error and zero rate error; a body that does
    /// not turn has a rate error of -1 deg/s about +y.
    #[test]
    fn reference_rate_feedforward() {
        let mut c = controller(json!({"frame": "launch_inertial",
            "reference": {"time": [0.0, 10.0, 20.0],
                          "euler321_deg": [[90.0, 90.0, 0.0], [90.0, 80.0, 0.0], [90.0, 80.0, 0.0]]},
            "kp": [0.0, 0.0, 0.0], "kd": [1.0, 1.0, 1.0]}));
        initialise(&mut c, &inputs(0.0, 0.0, &id(), &id(), [0.0; 3]));
        let at5 = dcm_321(90f64.to_radians(), 85f64.to_radians(), 0.0);
        let q = -1f64.to_radians();
        let (o, _) = eval(&c, &inputs(5.0, 0.0, &at5, &id(), [0.0, q, 0.0]), [0.0; 3]);
        // 1e-15: DCM products of unit-size elements and a rate of 0.017 rad/s
        assert!(o[..N_CONTROL].iter().all(|v| v.abs() < 1e-15), "{o:?}");
        // the breakpoint: the next reference point after t = 5 s, started at 0
        assert_eq!(o[N_CONTROL], 10.0);
        let (o, _) = eval(&c, &inputs(5.0, 0.0, &at5, &id(), [0.0; 3]), [0.0; 3]);
        // u_pitch = kd (q_ref - 0) = q_ref = q; command = -u_pitch
        assert!((o[0] + q).abs() < 1e-15, "{o:?}");
        // After the last point the reference holds: no feedforward.
        let at25 = dcm_321(90f64.to_radians(), 80f64.to_radians(), 0.0);
        let (o, _) = eval(&c, &inputs(25.0, 0.0, &at25, &id(), [0.0; 3]), [0.0; 3]);
        assert!(o[..N_CONTROL].iter().all(|v| v.abs() < 1e-15), "{o:?}");
        assert_eq!(o[N_CONTROL], f64::INFINITY);
    }

    /// Output limits clamp u; the integral holds while the output is saturated and the error
    /// pushes it further, and integrates when the error turns.
    #[test]
    fn output_limit_and_anti_windup() {
        let lim = 0.5f64.to_radians();
        let mut c = controller(json!({"frame": "ned",
            "reference": constant_reference(0.0, 5.0, 0.0),
            "kp": [1.0, 1.0, 1.0], "ki": [1.0, 1.0, 1.0],
            "output_limit": [2.0, lim, lim]}));
        initialise(&mut c, &inputs(0.0, 0.0, &id(), &id(), [0.0; 3]));
        let e5 = 5f64.to_radians();
        let (o, d) = eval(&c, &inputs(1.0, 0.0, &id(), &id(), [0.0; 3]), [0.0; 3]);
        assert_eq!(o[0], -lim, "{o:?}"); // u_pitch = +lim
        assert_eq!(d[1], 0.0, "pitch integral must hold while saturated");
        assert_eq!((d[0], d[2]), (0.0, 0.0)); // no roll or yaw error
                                              // Body beyond the reference (pitch 6 deg): the error turns negative; the saturated
                                              // output (positive integral) is unwound: the integral integrates again.
        let body = r2(6f64.to_radians());
        let (o, d) = eval(
            &c,
            &inputs(1.0, 0.0, &body, &id(), [0.0; 3]),
            [0.1, 0.1, 0.0],
        );
        // v = -1 deg + 0.1 > lim: saturated, but e < 0 -> integrate.
        assert_eq!(o[0], -lim);
        assert!((d[1] + 1f64.to_radians()).abs() < 1e-15, "{d:?}");
        // Unsaturated: integrates.
        let near = r2((5.0f64 - 0.1).to_radians());
        let (o, d) = eval(&c, &inputs(1.0, 0.0, &near, &id(), [0.0; 3]), [0.0; 3]);
        assert!((d[1] - 0.1f64.to_radians()).abs() < 1e-15 && o[0].abs() < lim);
        // Roll limit 2 N*m: error 5 deg about x -> v = 0.087 N*m, below the limit.
        let _ = e5;
        // Discrete: the same rule on the sampled integral.
        let mut dc = controller(json!({"frame": "ned",
            "reference": constant_reference(0.0, 5.0, 0.0),
            "kp": [1.0, 1.0, 1.0], "ki": [1.0, 1.0, 1.0],
            "output_limit": [2.0, lim, lim], "sample_period": 0.1}));
        initialise(&mut dc, &inputs(0.0, 0.0, &id(), &id(), [0.0; 3]));
        for k in 0..5 {
            let o = sample(
                &mut dc,
                &inputs(0.1 * k as f64, 0.0, &id(), &id(), [0.0; 3]),
            );
            assert_eq!(o[0], -lim);
        }
        // after 5 saturated samples the integral is still 0: at 4.9 deg (e = 0.1 deg) the
        // output is kp e exactly (unsaturated), not kp e + ki * 5 T e5.
        let o = sample(&mut dc, &inputs(0.5, 0.0, &near, &id(), [0.0; 3]));
        assert!((o[0] + 0.1f64.to_radians()).abs() < 1e-15, "{o:?}");
    }

    /// Discrete mode: outputs computed at the samples and held in between (derivatives
    /// writes the held values whatever the inputs); the integral grows by T e_k per sample.
    #[test]
    fn discrete_mode_holds_between_samples() {
        let mut c = controller(json!({"frame": "ned",
            "reference": constant_reference(0.0, 1.0, 0.0),
            "kp": [1.0, 2.0, 1.0], "ki": [0.0, 10.0, 0.0], "sample_period": 0.05}));
        initialise(&mut c, &inputs(0.0, 0.0, &id(), &id(), [0.0; 3]));
        let e = 1f64.to_radians();
        // before the first sample: zero (the initial held value)
        let (o, _) = eval(&c, &inputs(0.0, 0.0, &id(), &id(), [0.0; 3]), [0.0; 3]);
        assert_eq!(o[..N_CONTROL], [0.0; N_CONTROL]);
        // one reference point, at the start: no breakpoint after it
        assert_eq!(o[N_CONTROL], f64::INFINITY);
        // sample 0: u = kp e + ki I_0 = 2 e (I_0 = 0); then I_1 = T e
        let o0 = sample(&mut c, &inputs(0.0, 0.0, &id(), &id(), [0.0; 3]));
        assert!((o0[0] + 2.0 * e).abs() < 1e-16, "{o0:?}");
        // between samples, with a different attitude and rate: the held outputs
        for t in [0.01, 0.025, 0.049] {
            let (o, _) = eval(
                &c,
                &inputs(t, 0.0, &r2(0.3), &id(), [0.1, 0.2, 0.3]),
                [0.0; 3],
            );
            assert_eq!(o, o0, "t = {t}");
        }
        // sample 1 (same error): u = 2 e + 10 * 0.05 e = 2.5 e
        let o1 = sample(&mut c, &inputs(0.05, 0.0, &id(), &id(), [0.0; 3]));
        assert!((o1[0] + 2.5 * e).abs() < 1e-16, "{o1:?}");
        let (o, _) = eval(&c, &inputs(0.07, 0.0, &id(), &id(), [0.0; 3]), [0.0; 3]);
        assert_eq!(o, o1);
        // sample 2: 2 e + 10 * 0.1 e = 3 e
        let o2 = sample(&mut c, &inputs(0.1, 0.0, &id(), &id(), [0.0; 3]));
        assert!((o2[0] + 3.0 * e).abs() < 1e-16, "{o2:?}");
    }

    #[test]
    fn parameter_errors() {
        let base = || {
            json!({"frame": "ned", "reference": constant_reference(0.0, 0.0, 0.0),
                   "kp": [1.0, 1.0, 1.0]})
        };
        let err = |edit: &dyn Fn(&mut Value), needle: &str| {
            let mut p = base();
            edit(&mut p);
            let e = create(&LIBRARY, KIND, p.clone()).err().unwrap();
            assert_eq!(e.kind, ErrorKind::Parameter, "{p}");
            assert!(e.message.contains(needle), "{p}: {}", e.message);
        };
        err(&|p| p["frame"] = json!("eci"), "`frame`");
        err(
            &|p| {
                p.as_object_mut().unwrap().remove("frame");
            },
            "`frame`",
        );
        err(
            &|p| {
                p.as_object_mut().unwrap().remove("kp");
            },
            "`kp`",
        );
        err(&|p| p["kd"] = json!([1.0, -1.0, 0.0]), "`kd` (pitch)");
        err(&|p| p["ki"] = json!([1.0, 1.0]), "`ki`");
        err(
            &|p| p["output_limit"] = json!([1.0, 0.0, 1.0]),
            "`output_limit` (pitch)",
        );
        err(&|p| p["sample_period"] = json!(0.0), "`sample_period`");
        err(&|p| p["reference"] = json!({"time": [0.0]}), "euler321_deg");
        err(&|p| p["gain"] = json!(1.0), "unknown parameter `gain`");
    }

    /// Before initialise the start time is unknown: an error, not a silent t0 = 0.
    #[test]
    fn derivatives_before_initialise_fail() {
        let c = controller(
            json!({"frame": "ned", "reference": constant_reference(0.0, 0.0, 0.0),
                                  "kp": [1.0, 1.0, 1.0]}),
        );
        let x = inputs(0.0, 0.0, &id(), &id(), [0.0; 3]);
        let e = c
            .derivatives(Buffers {
                time: 0.0,
                stage: 0,
                inputs: &x,
                states: &mut [0.0; 3],
                outputs: &mut [0.0; N_OUT],
                derivatives: &mut [0.0; 3],
            })
            .unwrap_err();
        assert_eq!(e.kind, ErrorKind::Model);
        // A non-finite attitude is a domain error.
        let mut c = c;
        initialise(&mut c, &x);
        let mut bad = x;
        bad[2] = f64::NAN;
        let e = c
            .derivatives(Buffers {
                time: 0.0,
                stage: 0,
                inputs: &bad,
                states: &mut [0.0; 3],
                outputs: &mut [0.0; N_OUT],
                derivatives: &mut [0.0; 3],
            })
            .unwrap_err();
        assert_eq!(e.kind, ErrorKind::Domain);
    }
}
