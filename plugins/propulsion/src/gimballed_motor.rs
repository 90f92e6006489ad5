//! Model kind `gimballed_motor`: the motor of `fixed_motor` (thrust curve, altitude correction,
//! mass flow, propellant, burnout event, geometry: [`crate::motor::MotorCore`]) whose thrust axis
//! is deflected by a gimballed nozzle following pitch and yaw deflection commands.
//!
//! # Deflection and sign convention
//! The input `deflection_command` is [pitch, yaw] (rad). The nozzle deflection
//! [delta_p, delta_y] rotates the neutral thrust axis d_n (the `fixed_motor` axis:
//! `direction_body` rotated by `misalignment_deg`) exactly as a misalignment does: by delta_p
//! about body +y, then by delta_y about body +z, both right-handed (active):
//!
//! ```text
//! d = R_z(delta_y) R_y(delta_p) d_n
//!   = (cos dp cos dy, cos dp sin dy, -sin dp)        for d_n = x (the default)
//! ```
//!
//! So a **positive pitch deflection tilts the thrust towards body -z** and a **positive yaw
//! deflection towards body +y**. With the gimbal (thrust point) a distance l = x_T - x_cm aft
//! of the centre of mass, on the axis, the thrust T gives
//!
//! ```text
//! F = T (cos dp cos dy, cos dp sin dy, -sin dp)
//! M = r_T x F = (0, -T l sin dp, -T l cos dp sin dy)     r_T = (-l, 0, 0)
//! ```
//!
//! i.e. a positive deflection gives a **negative** (nose-down, nose-left) moment about that axis;
//! a controller asking for a positive pitching moment commands a negative pitch deflection
//! (`pid_attitude` of the control library does so). The pivot is the thrust point; the exhaust
//! tensor keeps the undeflected nozzle exit (the exit's lateral displacement, nozzle length times
//! the deflection, and the tilt of the exit disc are neglected: second order in the exhaust
//! damping).
//!
//! # Limits and actuator
//! Each axis's command is clamped to +-`deflection_limit_deg`. Then:
//! * **without** `time_constant`: the deflection is the clamped command (output `deflection`,
//!   2, rad), no lag and no rate limit (`rate_limit_deg_s` is refused: a rate limit needs the
//!   actuator state);
//! * **with** `time_constant` tau: the deflection is the state `deflection` (2, rad, initial 0),
//!   a first-order actuator per axis,
//!
//!   ```text
//!   d delta/dt = (delta_c - delta) / tau                          without a rate limit
//!   d delta/dt = R tanh((delta_c - delta) / (tau R))              with rate_limit_deg_s R
//!   ```
//!
//!   The tanh law is the smooth rate saturation: its slope at zero error is the first-order
//!   1/tau, and |d delta/dt| < R always. It differs from a clamped first-order law
//!   (min(R, |e|/tau)) only near the knee |e| ~ tau R (at |e| = tau R it gives 0.76 R instead of
//!   R): unlike the clamp it is infinitely differentiable, which the adaptive integrator needs.
//!   Its step response is closed-form: sinh((delta_c - delta)/(tau R)) decays as exp(-t/tau).
//!   Since the target is within the limits the state stays within them; the value used for the
//!   thrust is clamped to the limits as well (a guard for an overridden initial value).
//!
//! # Stages
//! One stage (0), as `fixed_motor`; `deflection_command` is read in stage 0 (the controller
//! writes it in its stage 0).

use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc, State,
};

use crate::common::positive;
use crate::motor::{misaligned_direction, motor_params, MotorCore};

const KIND: &str = "gimballed_motor";

/// Largest accepted deflection limit, deg.
pub const MAX_DEFLECTION_LIMIT_DEG: f64 = 45.0;
/// Default absolute tolerance of the state `deflection`, relative to the deflection limit.
pub const DEFLECTION_ATOL_REL: f64 = 1e-8;

const PARAMS: &[ParamDoc] = motor_params!(
    ParamDoc {
        name: "deflection_limit_deg",
        unit: "deg",
        doc: "limit of each nozzle deflection (pitch and yaw separately): the command is \
              clamped to +-limit; required, > 0 and <= 45",
    },
    ParamDoc {
        name: "time_constant",
        unit: "s",
        doc: "time constant tau > 0 of the first-order actuator (per axis): the deflection is \
              then the state `deflection` (rad, initial 0) with d delta/dt = (delta_c - delta) \
              / tau; default none: the deflection is the clamped command (no lag)",
    },
    ParamDoc {
        name: "rate_limit_deg_s",
        unit: "deg/s",
        doc: "deflection rate limit R > 0 of the actuator (per axis), as the smooth \
              saturation d delta/dt = R tanh((delta_c - delta) / (tau R)); only with \
              time_constant; default none (no rate limit)",
    },
);

/// The kind `gimballed_motor`.
pub const GIMBALLED_MOTOR: KindInfo = KindInfo {
    name: KIND,
    doc: "Gimballed motor: the fixed_motor (thrust curve vs time since ignition, altitude \
          correction, mass flow, state propellant_mass, contributions force_body, moment_body \
          about the current CM, exhaust_tensor, outputs mass_flow and thrust, event burnout) \
          with the thrust axis deflected by input deflection_command [pitch, yaw] (rad): pitch \
          about body +y then yaw about body +z, right-handed, so a positive pitch deflection \
          tilts the thrust towards -z (nose-down moment with the gimbal aft of the CM) and a \
          positive yaw deflection towards +y (nose-left moment). Each axis clamped to \
          +-deflection_limit_deg; optional first-order actuator (time_constant, state \
          deflection, rad) with a smooth (tanh) rate limit; otherwise output deflection (rad).",
    params: PARAMS,
    example_params: r#"{"thrust": {"time": [0, 0.1, 2.9, 3.0], "thrust": [0, 1000, 1000, 0]},
        "isp_vacuum": 230, "propellant_mass": 2.0, "thrust_station": 2.5,
        "deflection_limit_deg": 5.0, "time_constant": 0.05, "rate_limit_deg_s": 60.0}"#,
    create: GimballedMotor::create,
};

/// Where the deflection comes from.
enum Actuator {
    /// No lag: the deflection is the clamped command, written to this output.
    Direct(Output),
    /// First-order actuator: the deflection is this state.
    FirstOrder {
        deflection: State,
        /// 1 / tau, 1/s.
        inv_tau: f64,
        /// Rate limit R, rad/s (infinite: none).
        rate_limit: f64,
    },
}

/// An instance of kind `gimballed_motor`.
pub struct GimballedMotor {
    core: MotorCore,
    /// Deflection limit per axis, rad.
    limit: f64,
    actuator: Actuator,
    command: Input,
}

/// The actuator rate of one axis (rad/s) for the error `e` = clamped command - deflection
/// (rad): `e / tau` without a rate limit (`rate_limit` infinite), else
/// `R tanh(e / (tau R))`.
pub fn actuator_rate(e: f64, inv_tau: f64, rate_limit: f64) -> f64 {
    if rate_limit.is_finite() {
        rate_limit * (e * inv_tau / rate_limit).tanh()
    } else {
        e * inv_tau
    }
}

impl GimballedMotor {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, KIND, PARAMS)?;
        let limit_deg: f64 = p.required("deflection_limit_deg")?;
        if !(limit_deg.is_finite() && limit_deg > 0.0 && limit_deg <= MAX_DEFLECTION_LIMIT_DEG) {
            return Err(ModelError::parameter(format!(
                "parameter `deflection_limit_deg` must be > 0 and <= {MAX_DEFLECTION_LIMIT_DEG} \
                 deg, got {limit_deg}"
            )));
        }
        let limit = limit_deg.to_radians();
        let tau = match p.optional::<f64>("time_constant")? {
            Some(t) => Some(positive("time_constant", t, "s")?),
            None => None,
        };
        let rate = match p.optional::<f64>("rate_limit_deg_s")? {
            Some(r) => Some(positive("rate_limit_deg_s", r, "deg/s")?.to_radians()),
            None => None,
        };
        if rate.is_some() && tau.is_none() {
            return Err(ModelError::parameter(
                "parameter `rate_limit_deg_s` needs `time_constant`: the rate limit acts on the \
                 first-order actuator's state (give the actuator time constant, s)",
            ));
        }

        let core = MotorCore::create(ctx, &p, KIND, d)?;
        let command = d
            .port(
                "deflection_command",
                2,
                "rad",
                "body",
                "commanded nozzle deflection [pitch, yaw], rad: pitch about body +y (positive \
                 tilts the thrust towards -z), then yaw about body +z (positive towards +y)",
            )
            .input();
        let actuator = match tau {
            None => Actuator::Direct(
                d.port(
                    "deflection",
                    2,
                    "rad",
                    "body",
                    "nozzle deflection [pitch, yaw] applied, rad: the command clamped to \
                     +-deflection_limit_deg",
                )
                .output(),
            ),
            Some(tau) => Actuator::FirstOrder {
                deflection: d
                    .port(
                        "deflection",
                        2,
                        "rad",
                        "body",
                        "nozzle deflection [pitch, yaw], rad: first-order actuator state \
                         following the clamped command (smooth rate limit if given)",
                    )
                    .state(&[0.0, 0.0], DEFLECTION_ATOL_REL * limit),
                inv_tau: 1.0 / tau,
                rate_limit: rate.unwrap_or(f64::INFINITY),
            },
        };
        Ok(Box::new(GimballedMotor {
            core,
            limit,
            actuator,
            command,
        }))
    }

    /// The clamped command [pitch, yaw], rad.
    fn clamped_command(&self, io: &Io<'_>) -> Result<[f64; 2], ModelError> {
        let c = io.input(self.command);
        let (p, y) = (c[0], c[1]);
        if !(p.is_finite() && y.is_finite()) {
            return Err(ModelError::domain(format!(
                "{KIND}: input `deflection_command` must be finite, got [{p}, {y}] rad"
            )));
        }
        Ok([
            p.clamp(-self.limit, self.limit),
            y.clamp(-self.limit, self.limit),
        ])
    }
}

impl Model for GimballedMotor {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        // Ignition: the motor's clock starts now (first enabled).
        self.core.initialise(io);
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let op = self.core.evaluate(io)?;
        let cmd = self.clamped_command(io)?;
        let deflection = match self.actuator {
            Actuator::Direct(out) => {
                io.set(out, &cmd);
                cmd
            }
            Actuator::FirstOrder {
                deflection,
                inv_tau,
                rate_limit,
            } => {
                let s = io.state(deflection);
                let delta = [s[0], s[1]];
                let rate = [
                    actuator_rate(cmd[0] - delta[0], inv_tau, rate_limit),
                    actuator_rate(cmd[1] - delta[1], inv_tau, rate_limit),
                ];
                io.set_derivative(deflection, &rate);
                [
                    delta[0].clamp(-self.limit, self.limit),
                    delta[1].clamp(-self.limit, self.limit),
                ]
            }
        };
        let d = misaligned_direction(self.core.direction(), deflection[0], deflection[1]);
        self.core.write(io, &op, d);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::testing::{create, port_signature};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::{json, Value};

    /// Core output layout (as fixed_motor): force 0..3, moment 3..6, exhaust 6..15,
    /// mass_flow 15, thrust 16, burnout 17, next_breakpoint 18; then `deflection` 19..21
    /// without an actuator.
    /// Inputs: pressure, cm_station, time, deflection_command[2]. States: propellant_mass,
    /// then `deflection`[2] with an actuator.
    const N_CORE: usize = 19;
    const FORCE: usize = 0;
    const MOMENT: usize = 3;
    const THRUST: usize = 16;

    fn motor(params: Value) -> StaticInstance {
        create(&LIBRARY, KIND, params).unwrap()
    }

    fn constant_thrust() -> Value {
        json!({"time": [0.0, 10.0], "thrust": [1000.0, 1000.0]})
    }

    /// 1000 N vacuum thrust, gimbal 2 m aft of a CM at station 1 m.
    fn base(extra: Value) -> Value {
        let mut p = json!({"thrust": constant_thrust(), "propellant_mass": 100.0,
                           "thrust_station": 3.0, "deflection_limit_deg": 5.0});
        for (k, v) in extra.as_object().unwrap() {
            p[k] = v.clone();
        }
        p
    }

    fn n_states(inst: &StaticInstance) -> usize {
        inst.declaration()
            .len_of(&rts_plugin_api::decl::STATE_ROLES)
    }

    fn n_outputs(inst: &StaticInstance) -> usize {
        inst.declaration()
            .len_of(&rts_plugin_api::decl::OUTPUT_ROLES)
    }

    fn ignite(inst: &mut StaticInstance, t0: f64) {
        let mut states = vec![100.0; n_states(inst)];
        let mut out = vec![0.0; n_outputs(inst)];
        let mut der = vec![0.0; states.len()];
        inst.initialise(Buffers {
            time: t0,
            stage: 0,
            inputs: &[101_325.0, 1.0, t0, 0.0, 0.0],
            states: &mut states,
            outputs: &mut out,
            derivatives: &mut der,
        })
        .unwrap();
    }

    /// Outputs and state derivatives at time `t`, CM station 1 m, command `cmd`, states
    /// `states` (propellant first).
    fn eval(
        inst: &StaticInstance,
        t: f64,
        cmd: [f64; 2],
        states: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
        let mut s = states.to_vec();
        let mut out = vec![f64::NAN; n_outputs(inst)];
        let mut der = vec![f64::NAN; s.len()];
        inst.derivatives(Buffers {
            time: t,
            stage: 0,
            inputs: &[0.0, 1.0, t, cmd[0], cmd[1]],
            states: &mut s,
            outputs: &mut out,
            derivatives: &mut der,
        })?;
        Ok((out, der))
    }

    #[test]
    fn ports_extend_the_fixed_motor() {
        use PortRole::*;
        let s = |n: &str, r, k, u: &str, f: &str| {
            (n.to_string(), r, k, u.to_string(), f.to_string(), 0)
        };
        let core = vec![
            s("propellant_mass", State, 1, "kg", "none"),
            s("pressure", Input, 1, "Pa", "none"),
            s("cm_station", Input, 1, "m", "station"),
            s("time", Input, 1, "s", "none"),
            s("force_body", Contribution, 3, "N", "body"),
            s("moment_body", Contribution, 3, "N*m", "body"),
            s("exhaust_tensor", Contribution, 9, "kg*m^2/s", "body"),
            s("mass_flow", Output, 1, "kg/s", "none"),
            s("thrust", Output, 1, "N", "none"),
            s("burnout", Event, 1, "s", "none"),
            s("next_breakpoint", Breakpoint, 1, "s", "none"),
            s("deflection_command", Input, 2, "rad", "body"),
        ];
        let direct = motor(base(json!({})));
        let mut want = core.clone();
        want.push(s("deflection", Output, 2, "rad", "body"));
        assert_eq!(port_signature(&direct), want);
        let lag = motor(base(json!({"time_constant": 0.05})));
        let mut want = core;
        want.push(s("deflection", State, 2, "rad", "body"));
        assert_eq!(port_signature(&lag), want);
        let decl = lag.declaration();
        assert_eq!(decl.ports[12].initial, vec![0.0, 0.0]);
        // atol 1e-8 of the 5 deg limit (tolerance: rounding of the product).
        assert!((decl.ports[12].atol - 1e-8 * 5f64.to_radians()).abs() < 1e-22);
    }

    /// Side force and moment of a deflected nozzle against hand values. T = 1000 N, gimbal at
    /// station 3 m, CM at 1 m: r_T = (-2, 0, 0). Tolerance 1e-9 N and N*m on values of order
    /// 1e3 (a few roundings of 1e-13); the hand values carry 12 decimals.
    #[test]
    fn side_force_and_moment_against_hand_values() {
        let mut m = motor(base(json!({})));
        ignite(&mut m, 0.0);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;

        // Pitch +1 deg: F = 1000 (cos 1, 0, -sin 1) = (999.847695156391, 0, -17.452406437284);
        // M_y = -T l sin 1 = -2000 sin 1 deg = -34.904812874567 (nose down).
        let (o, _) = eval(&m, 1.0, [1f64.to_radians(), 0.0], &[100.0]).unwrap();
        assert!(close(o[FORCE], 999.847695156391), "{:?}", &o[..6]);
        assert_eq!(o[FORCE + 1], 0.0);
        assert!(close(o[FORCE + 2], -17.452406437284), "{:?}", &o[..6]);
        assert!(o[MOMENT].abs() < 1e-12 && o[MOMENT + 2].abs() < 1e-12);
        assert!(close(o[MOMENT + 1], -34.904812874567), "{:?}", &o[3..6]);
        assert_eq!(o[N_CORE..N_CORE + 2], [1f64.to_radians(), 0.0]);
        assert_eq!(o[THRUST], 1000.0);

        // Yaw +2 deg: F_y = 1000 sin 2 = 34.899496702501, M_z = -2000 sin 2 = -69.798993405002
        // (nose left).
        let (o, _) = eval(&m, 1.0, [0.0, 2f64.to_radians()], &[100.0]).unwrap();
        assert!(close(o[FORCE + 1], 34.899496702501), "{:?}", &o[..6]);
        assert!(close(o[FORCE], 999.390827019096));
        assert!(o[FORCE + 2].abs() < 1e-12 && o[MOMENT].abs() < 1e-12);
        assert!(o[MOMENT + 1].abs() < 1e-12);
        assert!(close(o[MOMENT + 2], -69.798993405002), "{:?}", &o[3..6]);

        // Both, pitch -1 deg and yaw -2 deg: d = (cos p cos y, cos p sin y, -sin p);
        // M = (0, -T l sin p, -T l cos p sin y) = (0, 34.904812874567, 69.788362680227).
        let (p, y) = ((-1f64).to_radians(), (-2f64).to_radians());
        let (o, _) = eval(&m, 1.0, [p, y], &[100.0]).unwrap();
        let f = [
            1000.0 * p.cos() * y.cos(),
            1000.0 * p.cos() * y.sin(),
            -1000.0 * p.sin(),
        ];
        for k in 0..3 {
            assert!(close(o[FORCE + k], f[k]), "{:?} vs {f:?}", &o[..3]);
        }
        assert!(o[MOMENT].abs() < 1e-12);
        assert!(close(o[MOMENT + 1], 34.904812874567));
        assert!(close(o[MOMENT + 2], 69.788362680227), "{:?}", &o[3..6]);
    }

    /// With zero deflection the gimballed motor is the fixed motor: all 18 core outputs and
    /// the propellant derivative bit-identical (same code path, same inputs); a deflection
    /// equal to a fixed motor's misalignment gives the same thrust axis.
    #[test]
    fn neutral_gimbal_is_the_fixed_motor() {
        let fixed_params = json!({"thrust": {"time": [0.0, 0.5, 2.5, 3.0],
                                             "thrust": [0.0, 2000.0, 2000.0, 0.0]},
                                  "reference": "sea_level", "exit_area": 0.01,
                                  "isp_vacuum": 250.0, "propellant_mass": 10.0,
                                  "thrust_station": 3.0, "exit_station": 3.2,
                                  "lateral_offset": [0.01, -0.02]});
        let mut g_params = fixed_params.clone();
        g_params["deflection_limit_deg"] = json!(5.0);
        let mut fixed = create(&LIBRARY, "fixed_motor", fixed_params.clone()).unwrap();
        let mut g = motor(g_params);
        let mut out = [0.0; N_CORE];
        fixed
            .initialise(Buffers {
                time: 0.0,
                stage: 0,
                inputs: &[0.0, 1.0, 0.0],
                states: &mut [10.0],
                outputs: &mut out,
                derivatives: &mut [0.0],
            })
            .unwrap();
        ignite(&mut g, 0.0);
        for t in [0.2, 1.0, 2.7, 3.5] {
            let mut fo = [f64::NAN; N_CORE];
            let mut fd = [f64::NAN];
            fixed
                .derivatives(Buffers {
                    time: t,
                    stage: 0,
                    inputs: &[0.0, 1.0, t],
                    states: &mut [9.0],
                    outputs: &mut fo,
                    derivatives: &mut fd,
                })
                .unwrap();
            let (go, gd) = eval(&g, t, [0.0, 0.0], &[9.0]).unwrap();
            assert_eq!(go[..N_CORE], fo[..], "t = {t}");
            assert_eq!(gd[0], fd[0]);
        }

        // Deflection [0.7, -0.4] deg == misalignment_deg [0.7, -0.4].
        let mut mis = fixed_params;
        mis["misalignment_deg"] = json!([0.7, -0.4]);
        let mut f2 = create(&LIBRARY, "fixed_motor", mis).unwrap();
        f2.initialise(Buffers {
            time: 0.0,
            stage: 0,
            inputs: &[0.0, 1.0, 0.0],
            states: &mut [10.0],
            outputs: &mut out,
            derivatives: &mut [0.0],
        })
        .unwrap();
        let mut fo = [f64::NAN; N_CORE];
        f2.derivatives(Buffers {
            time: 1.0,
            stage: 0,
            inputs: &[0.0, 1.0, 1.0],
            states: &mut [9.0],
            outputs: &mut fo,
            derivatives: &mut [0.0],
        })
        .unwrap();
        let cmd = [0.7f64.to_radians(), (-0.4f64).to_radians()];
        let (go, _) = eval(&g, 1.0, cmd, &[9.0]).unwrap();
        // Same formula; the degree conversion happens at different places: 1e-12 N.
        for k in 0..6 {
            assert!((go[k] - fo[k]).abs() < 1e-12, "{k}: {} vs {}", go[k], fo[k]);
        }
    }

    /// Commands beyond the limit are clamped per axis; the force is that of the limit.
    #[test]
    fn deflection_limit_clamps_each_axis() {
        let mut m = motor(base(json!({"deflection_limit_deg": 2.0})));
        ignite(&mut m, 0.0);
        let lim = 2f64.to_radians();
        let (o, _) = eval(&m, 1.0, [0.5, -3f64.to_radians()], &[100.0]).unwrap();
        assert_eq!(o[N_CORE..N_CORE + 2], [lim, -lim]);
        let (o2, _) = eval(&m, 1.0, [lim, -lim], &[100.0]).unwrap();
        assert_eq!(o[..6], o2[..6]);
        // Within the limit it passes through.
        let (o, _) = eval(&m, 1.0, [0.01, -0.02], &[100.0]).unwrap();
        assert_eq!(o[N_CORE..N_CORE + 2], [0.01, -0.02]);
        // A non-finite command is a domain error (the host rejects the trial step).
        let e = eval(&m, 1.0, [f64::NAN, 0.0], &[100.0]).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Domain);
        // With the actuator: the target is the clamped command, and the deflection used is
        // clamped too (a state overridden beyond the limit).
        let mut a = motor(base(
            json!({"deflection_limit_deg": 2.0, "time_constant": 0.1}),
        ));
        ignite(&mut a, 0.0);
        let (o, d) = eval(&a, 1.0, [1.0, 0.0], &[100.0, 0.0, 0.05]).unwrap();
        assert!((d[1] - lim / 0.1).abs() < 1e-15, "{d:?}");
        assert!((d[2] - (-0.05 / 0.1)).abs() < 1e-15, "{d:?}");
        let (o3, _) = eval(&m, 1.0, [0.0, lim], &[100.0]).unwrap();
        assert_eq!(o[..6], o3[..6]);
    }

    /// The rate law: first-order slope 1/tau for small errors, bounded by R for large ones.
    #[test]
    fn rate_limit_is_a_smooth_saturation() {
        let (tau, r) = (0.05, 20f64.to_radians());
        let mut m = motor(base(
            json!({"deflection_limit_deg": 15.0, "time_constant": tau,
                                       "rate_limit_deg_s": 20.0}),
        ));
        ignite(&mut m, 0.0);
        // Small error 1e-4 rad: e / tau = 2e-3 rad/s, tanh correction x^2/3 with
        // x = e / (tau R) = 5.73e-3: 1.1e-5 relative.
        let (_, d) = eval(&m, 1.0, [1e-4, -1e-4], &[100.0, 0.0, 0.0]).unwrap();
        assert!((d[1] - 2e-3).abs() < 2e-3 * 1.2e-5, "{}", d[1]);
        assert!((d[1] - 2e-3).abs() > 2e-3 * 0.9e-5, "{}", d[1]);
        assert_eq!(d[2], -d[1]);
        // Large error 10 deg: tanh(10) = 1 - 4.1e-9: the rate is R to 1e-8 relative, below R.
        let (_, d) = eval(&m, 1.0, [10f64.to_radians(), 0.0], &[100.0, 0.0, 0.0]).unwrap();
        assert!(d[1] < r && (d[1] - r).abs() < 1e-8 * r, "{} vs {r}", d[1]);
        // Never above R, at any error.
        for k in 0..=100 {
            let e = -0.3 + 0.006 * k as f64;
            let rate = actuator_rate(e, 1.0 / tau, r);
            assert!(rate.abs() <= r && rate * e >= 0.0, "{e}: {rate}");
        }
        // At the knee |e| = tau R: tanh(1) R = 0.7616 R (documented).
        assert!((actuator_rate(tau * r, 1.0 / tau, r) / r - 1f64.tanh()).abs() < 1e-15);
    }

    /// Classical RK4 on the instance's own derivative of the `deflection` state.
    fn simulate(inst: &StaticInstance, cmd: [f64; 2], h: f64, n: usize) -> Vec<[f64; 2]> {
        let mut x = [0.0, 0.0];
        let mut path = vec![x];
        let f = |x: [f64; 2]| {
            let (_, d) = eval(inst, 1.0, cmd, &[100.0, x[0], x[1]]).unwrap();
            [d[1], d[2]]
        };
        for _ in 0..n {
            let k1 = f(x);
            let k2 = f([x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]]);
            let k3 = f([x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]]);
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            path.push(x);
        }
        path
    }

    /// Step responses of the actuator state, integrated with RK4 through the instance, against
    /// the closed forms: first order delta_c (1 - exp(-t/tau)); rate-limited
    /// delta_c - tau R asinh(sinh(delta_c / (tau R)) exp(-t / tau)).
    #[test]
    fn actuator_step_responses_match_the_closed_forms() {
        let tau = 0.05;
        let mut m = motor(base(json!({"time_constant": tau})));
        ignite(&mut m, 0.0);
        let step = [1f64.to_radians(), -0.5f64.to_radians()];
        let h = tau / 100.0;
        let path = simulate(&m, step, h, 500);
        let mut worst = 0.0_f64;
        for (k, x) in path.iter().enumerate() {
            let t = k as f64 * h;
            for i in 0..2 {
                let want = step[i] * (1.0 - (-t / tau).exp());
                worst = worst.max((x[i] - want).abs() / step[i].abs());
            }
        }
        // RK4 global error ~ (h/tau)^4 / 120 * (t/tau) e^(-t/tau) ~ 3e-11 relative; measured
        // 3.1e-11. Bound 1e-10 of the step.
        eprintln!("first-order actuator: worst error {worst:e} of the step");
        assert!(worst < 1e-10, "first order: worst {worst:e}");
        // After 5 tau: within e^-5 = 0.67 % of the step.
        let last = path.last().unwrap();
        assert!(((last[0] - step[0]) / step[0] + (-5f64).exp()).abs() < 1e-10);

        // Rate limited: 10 deg step, R = 20 deg/s: tau R = 1 deg, slews at ~R for ~0.45 s.
        let r = 20f64.to_radians();
        let mut m = motor(base(
            json!({"deflection_limit_deg": 15.0, "time_constant": tau,
                                       "rate_limit_deg_s": 20.0}),
        ));
        ignite(&mut m, 0.0);
        let step = [10f64.to_radians(), -10f64.to_radians()];
        let n = 1000;
        let path = simulate(&m, step, h, n);
        let a = tau * r;
        let mut worst = 0.0_f64;
        let mut max_rate = 0.0_f64;
        for (k, x) in path.iter().enumerate() {
            let t = k as f64 * h;
            for i in 0..2 {
                let s = step[i].signum();
                let want =
                    step[i] - s * a * ((step[i].abs() / a).sinh() * (-t / tau).exp()).asinh();
                worst = worst.max((x[i] - want).abs() / step[i].abs());
            }
            if k > 0 {
                max_rate = max_rate.max((x[0] - path[k - 1][0]).abs() / h);
            }
        }
        // Same RK4 argument (the tanh law is smooth on the scale tau R = 1 deg >> h R);
        // measured 1.8e-12. Bound 1e-9 of the step.
        eprintln!("rate-limited actuator: worst error {worst:e} of the step, max rate {max_rate}");
        assert!(worst < 1e-9, "rate limited: worst {worst:e}");
        assert!(max_rate <= r, "{max_rate} > {r}");
        // Mid-slew at 0.2 s the slew has covered R t = 4 deg (closed form 10 - asinh(sinh(10)
        // e^-4) = 3.99999386 deg): the rate is R to 2e-6 while the error exceeds 6 tau R.
        let at = path[(0.2 / h).round() as usize][0].to_degrees();
        assert!((at - 3.99999386).abs() < 1e-7, "{at}");
    }

    #[test]
    fn parameter_errors() {
        let err = |p: Value, needle: &str| {
            let e = create(&LIBRARY, KIND, p.clone()).err().unwrap();
            assert_eq!(e.kind, ErrorKind::Parameter, "{p}");
            assert!(e.message.contains(needle), "{p}: {}", e.message);
        };
        let mut no_limit = base(json!({}));
        no_limit
            .as_object_mut()
            .unwrap()
            .remove("deflection_limit_deg");
        err(no_limit, "`deflection_limit_deg`");
        err(base(json!({"deflection_limit_deg": 0.0})), "<= 45");
        err(base(json!({"deflection_limit_deg": 60.0})), "<= 45");
        err(
            base(json!({"rate_limit_deg_s": 10.0})),
            "needs `time_constant`",
        );
        err(base(json!({"time_constant": -1.0})), "`time_constant`");
        err(
            base(json!({"time_constant": 0.1, "rate_limit_deg_s": 0.0})),
            "`rate_limit_deg_s`",
        );
        err(base(json!({"gimbal": 1})), "unknown parameter `gimbal`");
        // Core parameters are still checked.
        let mut no_station = base(json!({}));
        no_station.as_object_mut().unwrap().remove("thrust_station");
        err(no_station, "`thrust_station`");
    }
}
