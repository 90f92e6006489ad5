//! Model kind `fixed_motor`: a solid (or any fixed-nozzle) motor with a tabulated thrust curve,
//! altitude correction, its own propellant and its thrust, moment and exhaust contributions.
//!
//! # Thrust
//! The thrust curve F_ref(tau) (N, tau = time since the motor was first enabled, see
//! [`crate::common`]) is given as a table (`thrust`) or as RASP `.eng` text (`eng`, parsed by
//! [`crate::rasp`]). Its **reference condition** (`reference`) is `vacuum` or `sea_level` (a
//! test stand at `reference_pressure` p_ref, default 101325 Pa). With the nozzle exit area A_e
//! (`exit_area`) the vacuum thrust is
//!
//! ```text
//! F_vac = F_ref + p_ref A_e     (sea_level; F_vac = F_ref for vacuum)
//! ```
//!
//! applied **at every table point whose reference thrust is positive**; a point with zero
//! reference thrust is a point where the nozzle does not flow and keeps F_vac = 0 (so the
//! curve still starts and ends at zero instead of jumping by p_ref A_e). The thrust delivered at
//! the ambient pressure p (input `pressure`) is
//!
//! ```text
//! F = max(0, F_vac(tau) - p A_e)
//! ```
//!
//! **never below zero**: an over-expanded nozzle at the very start or end of the burn (or a
//! sea-level curve's first and last interval, where F_vac ramps from 0) gives zero thrust, not
//! suction. With `exit_area` 0 (the default) there is no altitude correction: F = F_ref and
//! `pressure` is not read (the input is still declared, as the port contract requires).
//!
//! # Mass flow
//! One of (all tabulated at the thrust table's points except the `mass_flow` table):
//! * `isp_vacuum` (s) with `g0` (m/s^2, default 9.80665): mdot = F_vac / (g0 Isp_vac);
//! * `mass_flow`: a table of mdot (kg/s) against tau;
//! * neither: **flow proportional to the vacuum thrust**, mdot = m_p0 F_vac / integral(F_vac),
//!   so that the initial propellant m_p0 is used up exactly at the end of the curve (the natural
//!   choice for RASP curves, whose header gives the propellant mass but no Isp).
//!
//! The flow does not depend on the ambient pressure. The state `propellant_mass` has
//! d m_p / dt = -mdot. **When the propellant is exhausted** (m_p <= 0) the thrust, the flow, the
//! moment and the exhaust tensor are zero. That is a discontinuity unless it coincides with the
//! end of the curve: the `burnout` event should end the phase first (see below), and the kind
//! refuses parameter sets that would exhaust the propellant before the event fires.
//!
//! # Burnout event
//! `burnout` (direction down) is, with `burnout: "time"` (default), the remaining burn time
//! t_end - tau in s, where t_end is the last time of the thrust table (or of the `mass_flow`
//! table if later): it crosses zero when both tables have ended. The tables must then not
//! consume more than the propellant (1e-9 relative allowance for rounding). With
//! `burnout: "propellant"` it is the remaining propellant m_p in kg, crossing zero at
//! exhaustion; the tables must then consume at least the propellant (else it would never fire).
//!
//! # Geometry
//! Stations are measured aft of the nose along body x (m). With the current centre of mass at
//! station x_cm (input `cm_station`) and `lateral_offset` [y, z]:
//!
//! ```text
//! r_T = (x_cm - x_T, y, z)     thrust point, x_T = thrust_station
//! r_e = (x_cm - x_e, y, z)     nozzle-exit centre, x_e = exit_station (default x_T)
//! ```
//!
//! The thrust acts along the unit vector d = R_z(yaw) R_y(pitch) d_0, with d_0 =
//! `direction_body` (default [1, 0, 0]: along body x, towards the nose) and [pitch, yaw] =
//! `misalignment_deg`: the thrust axis is rotated by `pitch` about body +y, then by `yaw` about
//! body +z, both right-handed (active). For d_0 = x: d = (cos p cos y, cos p sin y, -sin p), so
//! a positive pitch misalignment tilts the thrust towards -z and, with the thrust point aft of
//! the CM, gives a negative (nose-down) pitching moment; a positive yaw misalignment tilts it
//! towards +y and gives a negative yawing moment.
//!
//! Contributions: `force_body` = F d; `moment_body` = r_T x F d (about the current CM; no jet
//! damping: that is the `exhaust_tensor`, applied by the dynamics); `exhaust_tensor` =
//! mdot [(r_e.r_e) 1 - r_e r_e^T + J_e] with J_e = diag(R_e^2/2, R_e^2/4, R_e^2/4), the uniform
//! exit disc of radius R_e (`exit_radius`, default sqrt(A_e / pi)) with normal x.
//!
//! # Stages
//! One stage (0): it reads `pressure` and `cm_station` (stage-0 outputs of the atmosphere and
//! mass models) and `time`; the mass model reads `mass_flow` in its stage 1 and
//! `propellant_mass` (a state) through connections in the flight model.
//!
//! The implementation ([`MotorCore`]) is shared with `gimballed_motor`
//! ([`crate::gimballed_motor`]), which deflects this thrust axis.

use rts_plugin_api::params::Params;
use rts_plugin_api::{CreateContext, Declarer, Io, IoMut, KindInfo, Model, ModelError, ParamDoc};

pub use crate::motor::{
    exhaust_tensor, misaligned_direction, Burnout, Reference, BALANCE_RTOL, PROPELLANT_ATOL_REL,
    SEA_LEVEL_PRESSURE, STANDARD_GRAVITY,
};
use crate::motor::{motor_params, MotorCore};

const KIND: &str = "fixed_motor";

const PARAMS: &[ParamDoc] = motor_params!();

/// The kind `fixed_motor`.
pub const FIXED_MOTOR: KindInfo = KindInfo {
    name: KIND,
    doc: "Fixed-nozzle motor: thrust curve vs time since ignition (table or RASP .eng text) at \
          a vacuum or test-stand reference, altitude correction F = max(0, F_vac - p A_e) with \
          the ambient pressure, mass flow from the vacuum Isp, a table, or proportional to the \
          thrust; state propellant_mass (kg). Contributions in body axes about the current CM \
          (input cm_station): force_body F d (d the thrust axis with misalignment), \
          moment_body r_T x F d, exhaust_tensor mdot[(r_e.r_e)1 - r_e r_e^T + J_e]. Outputs \
          mass_flow (kg/s), thrust (N) and the event burnout (remaining burn time, s, or \
          remaining propellant, kg). Ignites when first enabled; thrust and flow are zero once \
          the propellant is exhausted.",
    params: PARAMS,
    example_params: r#"{"thrust": {"time": [0, 0.1, 2.9, 3.0], "thrust": [0, 1000, 1000, 0]},
        "reference": "sea_level", "exit_area": 0.005, "isp_vacuum": 230,
        "propellant_mass": 2.0, "thrust_station": 2.5, "exit_station": 2.6,
        "misalignment_deg": [0.1, 0.0]}"#,
    create: FixedMotor::create,
};

/// An instance of kind `fixed_motor`: the shared motor ([`MotorCore`]) with its fixed axis.
pub struct FixedMotor {
    core: MotorCore,
}

impl FixedMotor {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, KIND, PARAMS)?;
        let core = MotorCore::create(ctx, &p, KIND, d)?;
        Ok(Box::new(FixedMotor { core }))
    }
}

impl Model for FixedMotor {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        // Ignition: the motor's clock starts now (first enabled).
        self.core.initialise(io);
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let op = self.core.evaluate(io)?;
        self.core.write(io, &op, self.core.direction());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rasp::tests::SMALL_MOTOR;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::testing::{create, port_signature};
    use rts_plugin_api::{Buffers, Direction, ErrorKind};
    use serde_json::{json, Value};

    /// Output buffer layout: force 0..3, moment 3..6, exhaust 6..15, mass_flow 15, thrust 16,
    /// burnout 17, next_breakpoint 18. Inputs: pressure, cm_station, time.
    const N_OUT: usize = 19;
    const FORCE: usize = 0;
    const MOMENT: usize = 3;
    const EXHAUST: usize = 6;
    const MDOT: usize = 15;
    const THRUST: usize = 16;
    const BURNOUT: usize = 17;
    const BREAKPOINT: usize = 18;

    struct Eval {
        out: [f64; N_OUT],
        dm: f64,
    }

    fn motor(params: Value) -> StaticInstance {
        create(&LIBRARY, KIND, params).unwrap()
    }

    /// Ignite at `t0` (initialise) with the declared initial propellant.
    fn ignite(inst: &mut StaticInstance, t0: f64) -> f64 {
        let m0 = inst.declaration().ports[0].initial[0];
        let mut out = [0.0; N_OUT];
        inst.initialise(Buffers {
            time: t0,
            stage: 0,
            inputs: &[101_325.0, 0.0, t0],
            states: &mut [m0],
            outputs: &mut out,
            derivatives: &mut [0.0],
        })
        .unwrap();
        m0
    }

    fn eval(inst: &StaticInstance, t: f64, pressure: f64, cm: f64, m_p: f64) -> Eval {
        let mut out = [f64::NAN; N_OUT];
        let mut dm = [f64::NAN];
        inst.derivatives(Buffers {
            time: t,
            stage: 0,
            inputs: &[pressure, cm, t],
            states: &mut [m_p],
            outputs: &mut out,
            derivatives: &mut dm,
        })
        .unwrap();
        Eval { out, dm: dm[0] }
    }

    fn param_error(params: Value, needle: &str) {
        let e = create(&LIBRARY, KIND, params.clone()).err().unwrap();
        assert_eq!(e.kind, ErrorKind::Parameter, "{params}");
        assert!(e.message.contains(needle), "{params}: {}", e.message);
    }

    fn plateau() -> Value {
        json!({"time": [0.0, 0.5, 2.5, 3.0], "thrust": [0.0, 2000.0, 2000.0, 0.0]})
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = motor(json!({"thrust": plateau(), "propellant_mass": 10.0,
                                "thrust_station": 3.0}));
        use PortRole::*;
        let s = |n: &str, r, k, u: &str, f: &str| {
            (n.to_string(), r, k, u.to_string(), f.to_string(), 0)
        };
        assert_eq!(
            port_signature(&inst),
            vec![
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
            ]
        );
        let decl = inst.declaration();
        assert_eq!(decl.ports[0].initial, vec![10.0]);
        // atol = 1e-6 of the initial propellant (tolerance: the rounding of 1e-6 * 10).
        assert!((decl.ports[0].atol - 1e-5).abs() < 1e-18);
        assert_eq!(decl.ports[9].direction, Some(Direction::Down));
    }

    /// The breakpoint output: the next point of the curve in host time, strictly after the
    /// evaluation time (a step landing on a point moves on), +inf after the last.
    #[test]
    fn next_breakpoint_is_the_next_curve_point_in_host_time() {
        let mut m = motor(json!({"thrust": plateau(), "propellant_mass": 10.0,
                                 "thrust_station": 3.0}));
        let t0 = 7.3;
        let m0 = ignite(&mut m, t0);
        for (t, want) in [
            (t0, t0 + 0.5),
            (t0 + 0.2, t0 + 0.5),
            (t0 + 0.5, t0 + 2.5),
            (t0 + 2.5, t0 + 3.0),
            (t0 + 3.0, f64::INFINITY),
            (t0 + 40.0, f64::INFINITY),
        ] {
            assert_eq!(eval(&m, t, 0.0, 0.0, m0).out[BREAKPOINT], want, "t = {t}");
        }
    }

    /// F = F_vac - p A_e with F_vac = F_sl + p_ref A_e, against hand values. Tolerance 1e-9 N:
    /// a few operations on numbers of order 1e3 (rounding ~1e-13 N).
    #[test]
    fn altitude_correction_against_hand_values() {
        let mut m = motor(json!({
            "thrust": plateau(), "reference": "sea_level", "exit_area": 0.01,
            "propellant_mass": 10.0, "isp_vacuum": 250.0, "thrust_station": 3.0
        }));
        ignite(&mut m, 0.0);
        // F_vac = 2000 + 101325 * 0.01 = 3013.25 N on the plateau (t = 1 s).
        let cases = [
            (101_325.0, 2000.0), // at the test-stand pressure: the table itself
            (50_000.0, 2513.25), // 3013.25 - 500
            (0.0, 3013.25),      // vacuum
            (400_000.0, 0.0),    // 3013.25 - 4000 < 0: clamped, never negative
        ];
        for (p, want) in cases {
            let f = eval(&m, 1.0, p, 1.0, 10.0).out[THRUST];
            assert!(
                (f - want).abs() < 1e-9,
                "p = {p} Pa: F = {f} N, want {want}"
            );
        }
        // On the ramp at t = 0.25 s: F_vac = (2000 + 1013.25) / 2 = 1506.625 N (the t = 0 point
        // has zero reference thrust and keeps F_vac = 0); at 0.5 bar: 1506.625 - 500.
        let f = eval(&m, 0.25, 50_000.0, 1.0, 10.0).out[THRUST];
        assert!((f - 1006.625).abs() < 1e-9, "F = {f}");
        // Sea level on the ramp: 1506.625 - 1013.25 = 493.375 (below the stand's 1000 N there).
        let f = eval(&m, 0.25, 101_325.0, 1.0, 10.0).out[THRUST];
        assert!((f - 493.375).abs() < 1e-9, "F = {f}");

        // Vacuum reference: F_vac = the table; at 0.5 bar F = 2000 - 500.
        let mut v = motor(json!({
            "thrust": plateau(), "reference": "vacuum", "exit_area": 0.01,
            "propellant_mass": 10.0, "thrust_station": 3.0
        }));
        ignite(&mut v, 0.0);
        let f = eval(&v, 1.0, 50_000.0, 1.0, 10.0).out[THRUST];
        assert!((f - 1500.0).abs() < 1e-9, "F = {f}");
        // Custom reference pressure 90 kPa: F_vac = 2000 + 900, at 0: 2900.
        let mut c = motor(json!({
            "thrust": plateau(), "reference": "sea_level", "reference_pressure": 90_000.0,
            "exit_area": 0.01, "propellant_mass": 10.0, "thrust_station": 3.0
        }));
        ignite(&mut c, 0.0);
        let f = eval(&c, 1.0, 0.0, 1.0, 10.0).out[THRUST];
        assert!((f - 2900.0).abs() < 1e-9, "F = {f}");
        // No exit area: no correction at any pressure, pressure not read (NaN accepted).
        let mut n = motor(json!({"thrust": plateau(), "propellant_mass": 10.0,
                                 "thrust_station": 3.0}));
        ignite(&mut n, 0.0);
        assert_eq!(eval(&n, 1.0, f64::NAN, 1.0, 10.0).out[THRUST], 2000.0);
    }

    /// mdot = F_vac / (g0 Isp): the flow does not depend on the ambient pressure. Relative
    /// tolerance 1e-14: one division of the same operands in another order.
    #[test]
    fn mass_flow_from_vacuum_isp() {
        for (g0, extra) in [(9.80665, json!(null)), (9.81, json!(9.81))] {
            let mut params = json!({
                "thrust": plateau(), "reference": "sea_level", "exit_area": 0.01,
                "propellant_mass": 10.0, "isp_vacuum": 250.0, "thrust_station": 3.0
            });
            if !extra.is_null() {
                params["g0"] = extra;
            }
            let mut m = motor(params);
            ignite(&mut m, 0.0);
            let want = 3013.25 / (g0 * 250.0);
            for p in [0.0, 101_325.0] {
                let e = eval(&m, 1.0, p, 1.0, 10.0);
                let rel = (e.out[MDOT] - want).abs() / want;
                assert!(
                    rel < 1e-14,
                    "g0 {g0}, p {p}: mdot {} want {want}",
                    e.out[MDOT]
                );
                assert_eq!(e.dm, -e.out[MDOT]);
            }
        }
        // A mass-flow table is used as given (value at t = 1 s between 0.8 and 1.2 kg/s).
        let mut t = motor(json!({
            "thrust": plateau(), "propellant_mass": 5.0, "thrust_station": 3.0,
            "mass_flow": {"time": [0.0, 2.0, 3.0], "mass_flow": [0.8, 1.2, 0.0]}
        }));
        ignite(&mut t, 0.0);
        let e = eval(&t, 1.0, 0.0, 1.0, 5.0);
        assert!((e.out[MDOT] - 1.0).abs() < 1e-15, "{}", e.out[MDOT]);
    }

    /// Integrate d m_p/dt over the burn with a fixed-step midpoint loop and compare the
    /// propellant used with the integral of mdot by hand.
    #[test]
    fn integrated_consumption_equals_the_integral_of_the_flow() {
        // Isp flow: integral of F_vac = 3013.25 * (0.25 + 2 + 0.25) = 7533.125 N*s (vacuum
        // thrust ramps from 0 at 0 s to 3013.25 at 0.5 s, plateau to 2.5 s, ramp to 0 at 3 s);
        // consumption 7533.125 / (9.80665 * 250).
        let mut m = motor(json!({
            "thrust": plateau(), "reference": "sea_level", "exit_area": 0.01,
            "propellant_mass": 10.0, "isp_vacuum": 250.0, "thrust_station": 3.0
        }));
        let t0 = 7.0; // ignition at 7 s of flight: the clock is relative to the first enable
        let m0 = ignite(&mut m, t0);
        let want = 7533.125 / (9.80665 * 250.0);
        let used = m0 - integrate(&m, t0, t0 + 3.5, m0, 3500);
        // Midpoint steps of 1 ms whose ends fall on the table's kinks (0.5, 2.5, 3.0 s are
        // multiples of the step up to rounding of t0 + k h): the rule is exact for a flow
        // linear in t on each step, so only rounding (~1e-15 relative per step, 3500 steps)
        // and the step ends' rounding around the kinks remain: 3500 * 1e-16 ~ 4e-13, bound
        // 1e-12 relative (measured 2.2e-14).
        assert!(
            ((used - want) / want).abs() < 1e-12,
            "used {used} kg, want {want} kg"
        );
        assert!(used < 10.0);

        // Proportional flow of a RASP curve: the header's 0.011 kg is used up at the end
        // (1.7 s). Kinks at multiples of 10 ms; 1 ms steps: same argument, 1e-12 relative
        // (measured -1.8e-17 kg left of 0.011 kg).
        let mut r = motor(json!({"eng": SMALL_MOTOR, "thrust_station": 0.07}));
        let m0 = ignite(&mut r, 0.0);
        assert_eq!(m0, 0.011);
        let left = integrate(&r, 0.0, 1.7, m0, 1700);
        assert!(left.abs() < 1e-12 * m0, "left {left} kg of {m0}");
    }

    /// Midpoint quadrature of d m/dt = -mdot(t) in `n` steps from `t0` to `t1`. The flow
    /// depends on the state only through the exhaustion cut-off (m <= 0), so the derivative is
    /// evaluated at the step's mid-time with the state at its start: a predictor state would
    /// reach m = 0 at the mid-point of the last step of a curve that uses the propellant up
    /// exactly, and cut its flow.
    fn integrate(inst: &StaticInstance, t0: f64, t1: f64, mut m: f64, n: usize) -> f64 {
        let h = (t1 - t0) / n as f64;
        for k in 0..n {
            let t = t0 + k as f64 * h;
            m += h * eval(inst, t + h / 2.0, 0.0, 1.0, m).dm;
        }
        m
    }

    /// r_T x F about a CM at a given station, with misalignment and lateral offset, against
    /// hand expansions. Tolerance 1e-9 N*m on moments of order 1e2 (a few roundings of 1e-14).
    #[test]
    fn moment_about_the_cm_with_misalignment() {
        // CM at station 1.0 m, thrust point at 3.0 m: r_T = (-2, 0, 0). F = 1000 N (vacuum).
        let table = json!({"time": [0.0, 10.0], "thrust": [1000.0, 1000.0]});
        let mut m = motor(json!({"thrust": table, "propellant_mass": 100.0,
                                 "thrust_station": 3.0, "misalignment_deg": [1.0, 0.0]}));
        ignite(&mut m, 0.0);
        let e = eval(&m, 1.0, 0.0, 1.0, 100.0);
        let s1 = 1f64.to_radians().sin();
        let c1 = 1f64.to_radians().cos();
        // d = (cos 1 deg, 0, -sin 1 deg): F = 1000 d.
        let f = &e.out[FORCE..FORCE + 3];
        assert!((f[0] - 1000.0 * c1).abs() < 1e-9 && f[1] == 0.0);
        assert!((f[2] + 1000.0 * s1).abs() < 1e-9, "{f:?}");
        // M = r x F: M_y = r_z F_x - r_x F_z = -(-2)(-1000 sin 1 deg) = -2000 sin 1 deg
        // = -34.904812874567 N*m: nose down.
        let mo = &e.out[MOMENT..MOMENT + 3];
        assert!(mo[0].abs() < 1e-12 && mo[2].abs() < 1e-12, "{mo:?}");
        assert!((mo[1] + 2000.0 * s1).abs() < 1e-9, "{mo:?}");
        assert!((mo[1] + 34.904812874567).abs() < 1e-9, "{mo:?}");

        // Yaw 2 deg, lateral offset z = 0.05 m, CM at station 0.5, thrust point at 2.5:
        // r_T = (-2, 0, 0.05), d = (cos 2, sin 2, 0):
        // M = (r_y F_z - r_z F_y, r_z F_x - r_x F_z, r_x F_y - r_y F_x)
        //   = (-0.05 * 1000 sin 2, 0.05 * 1000 cos 2, -2 * 1000 sin 2).
        let mut y = motor(json!({"thrust": table, "propellant_mass": 100.0,
                                 "thrust_station": 2.5, "misalignment_deg": [0.0, 2.0],
                                 "lateral_offset": [0.0, 0.05]}));
        ignite(&mut y, 0.0);
        let e = eval(&y, 1.0, 0.0, 0.5, 100.0);
        let (s2, c2) = 2f64.to_radians().sin_cos();
        let want = [-50.0 * s2, 50.0 * c2, -2000.0 * s2];
        for (k, w) in want.iter().enumerate() {
            assert!((e.out[MOMENT + k] - w).abs() < 1e-9, "{:?}", &e.out[3..6]);
        }
        // Hand values of the same: (-1.744974835, 49.969541351, -69.798993405).
        assert!((e.out[MOMENT] + 1.744974835).abs() < 1e-8);
        assert!((e.out[MOMENT + 2] + 69.798993405).abs() < 1e-8);

        // A tilted direction_body with both angles: the documented rotation order
        // (pitch about y first, then yaw about z) against an explicit expansion.
        let d0 = [0.0, 0.6, 0.8];
        let (p, w) = (0.3f64.to_radians(), (-0.2f64).to_radians());
        let a = [p.sin() * 0.8, 0.6, p.cos() * 0.8];
        let want = [
            w.cos() * a[0] - w.sin() * a[1],
            w.sin() * a[0] + w.cos() * a[1],
            a[2],
        ];
        let got = misaligned_direction(d0, p, w);
        for k in 0..3 {
            assert!((got[k] - want[k]).abs() < 1e-15, "{got:?} vs {want:?}");
        }
    }

    /// Exhaust tensor mdot[(r.r)1 - r r^T + J_e] with r_e = (x_cm - x_e, y, z), against the
    /// hand-expanded matrix. Tolerance 1e-12 relative to mdot (products of short decimals).
    #[test]
    fn exhaust_tensor_formula() {
        // Constant 1000 N vacuum thrust, Isp 200 s: mdot = 1000 / (9.80665 * 200).
        let table = json!({"time": [0.0, 10.0], "thrust": [1000.0, 1000.0]});
        let mut m = motor(json!({"thrust": table, "propellant_mass": 100.0,
                                 "isp_vacuum": 200.0, "thrust_station": 3.0,
                                 "exit_station": 3.2, "exit_radius": 0.1,
                                 "lateral_offset": [0.03, -0.04]}));
        ignite(&mut m, 0.0);
        let e = eval(&m, 1.0, 0.0, 1.0, 100.0);
        let mdot = 1000.0 / (9.80665 * 200.0);
        assert!((e.out[MDOT] - mdot).abs() < 1e-15);
        // r_e = (-2.2, 0.03, -0.04); r.r = 4.8425; R^2/2 = 0.005, R^2/4 = 0.0025.
        let want = [
            0.0075, 0.066, -0.088, // xx = 4.8425 - 4.84 + 0.005; xy = -x y; xz = -x z
            0.066, 4.8441, 0.0012, // yy = 4.8425 - 0.0009 + 0.0025; yz = -y z
            -0.088, 0.0012, 4.8434, // zz = 4.8425 - 0.0016 + 0.0025
        ];
        for (k, w) in want.iter().enumerate() {
            let got = e.out[EXHAUST + k];
            assert!(
                (got - mdot * w).abs() < 1e-12 * mdot,
                "element {k}: {got} vs {}",
                mdot * w
            );
        }
        // Default exit radius from the exit area: A_e = pi * 0.2^2 -> R_e = 0.2, exit on the
        // axis at the thrust point 1 m aft of the CM: E = mdot diag(0.02, 1.01, 1.01).
        let mut a = motor(json!({"thrust": table, "propellant_mass": 100.0,
                                 "reference": "vacuum", "exit_area": std::f64::consts::PI * 0.04,
                                 "isp_vacuum": 200.0, "thrust_station": 2.0}));
        ignite(&mut a, 0.0);
        let e = eval(&a, 1.0, 0.0, 1.0, 100.0);
        let want = [0.02, 0.0, 0.0, 0.0, 1.01, 0.0, 0.0, 0.0, 1.01];
        for (k, w) in want.iter().enumerate() {
            assert!((e.out[EXHAUST + k] - mdot * w).abs() < 1e-12 * mdot, "{k}");
        }
    }

    /// Two motors burning at once: their contributions sum (the host adds them; here the test
    /// adds the two instances' outputs).
    #[test]
    fn two_motors_contributions_sum() {
        let table = json!({"time": [0.0, 10.0], "thrust": [1000.0, 1000.0]});
        let mut a = motor(json!({"thrust": table, "propellant_mass": 100.0,
                                 "isp_vacuum": 200.0, "thrust_station": 3.0}));
        let small = json!({"time": [0.0, 10.0], "thrust": [500.0, 500.0]});
        let mut b = motor(json!({"thrust": small, "propellant_mass": 50.0,
                                 "isp_vacuum": 250.0, "thrust_station": 2.5,
                                 "lateral_offset": [0.0, 0.1]}));
        ignite(&mut a, 0.0);
        ignite(&mut b, 2.0); // lit later: both on their plateau at t = 3 s
        let ea = eval(&a, 3.0, 0.0, 1.0, 100.0);
        let eb = eval(&b, 3.0, 0.0, 1.0, 50.0);
        let sum = |k: usize| ea.out[k] + eb.out[k];
        // Force (1500, 0, 0). Moments: A on the axis -> 0; B at r = (-1.5, 0, 0.1):
        // M_y = r_z F_x - r_x F_z = 0.1 * 500 = 50 N*m.
        assert_eq!(
            [sum(FORCE), sum(FORCE + 1), sum(FORCE + 2)],
            [1500.0, 0.0, 0.0]
        );
        assert_eq!([sum(MOMENT), sum(MOMENT + 2)], [0.0, 0.0]);
        assert!((sum(MOMENT + 1) - 50.0).abs() < 1e-12);
        // Flows: 1000/(g0 200) + 500/(g0 250); the yy exhaust element: a: mdot_a 4 (r.r = 4,
        // r_y = 0), b: mdot_b (2.25 + 0.01) (no exit radius: exit_area 0).
        let (ma, mb) = (1000.0 / (9.80665 * 200.0), 500.0 / (9.80665 * 250.0));
        assert!((sum(MDOT) - (ma + mb)).abs() < 1e-14);
        let yy = EXHAUST + 4;
        assert!(
            (sum(yy) - (ma * 4.0 + mb * 2.26)).abs() < 1e-12,
            "{}",
            sum(yy)
        );
    }

    /// The burnout indicator is the remaining burn time: zero at the table end (relative to the
    /// ignition time), positive before, negative after, where thrust and flow are zero.
    #[test]
    fn burnout_indicator_crosses_zero_at_the_table_end() {
        let mut m = motor(json!({"thrust": plateau(), "propellant_mass": 10.0,
                                 "isp_vacuum": 250.0, "thrust_station": 3.0}));
        ignite(&mut m, 5.0);
        let before = eval(&m, 7.99, 0.0, 1.0, 5.0);
        let at = eval(&m, 8.0, 0.0, 1.0, 5.0);
        let after = eval(&m, 8.01, 0.0, 1.0, 5.0);
        // 3 - 2.99 and 3 - 3.01 with rounding of 5 + 2.99 in the inputs: 1e-12.
        assert!(
            (before.out[BURNOUT] - 0.01).abs() < 1e-12,
            "{}",
            before.out[BURNOUT]
        );
        assert_eq!(at.out[BURNOUT], 0.0);
        assert!((after.out[BURNOUT] + 0.01).abs() < 1e-12);
        assert!(before.out[THRUST] > 0.0 && before.out[MDOT] > 0.0);
        assert_eq!(
            (at.out[THRUST], after.out[THRUST], after.out[MDOT]),
            (0.0, 0.0, 0.0)
        );
        assert_eq!(after.out[EXHAUST..EXHAUST + 9], [0.0; 9]);

        // A mass-flow table longer than the thrust table moves the end to its last time.
        let mut l = motor(json!({"thrust": plateau(), "propellant_mass": 10.0,
            "mass_flow": {"time": [0.0, 3.5], "mass_flow": [1.0, 1.0]}, "thrust_station": 3.0}));
        ignite(&mut l, 0.0);
        assert_eq!(eval(&l, 3.5, 0.0, 1.0, 5.0).out[BURNOUT], 0.0);
    }

    /// Exhausted propellant: thrust, flow, moment and exhaust zero; burnout on propellant.
    #[test]
    fn exhausted_propellant_stops_the_motor() {
        // 7533.125 N*s vacuum impulse at Isp 250 needs 3.0727 kg; 2 kg runs out early, which
        // only the propellant burnout accepts.
        let params = json!({"thrust": plateau(), "reference": "sea_level", "exit_area": 0.01,
                            "propellant_mass": 2.0, "isp_vacuum": 250.0, "thrust_station": 3.0});
        param_error(params.clone(), "run out before the burnout");
        let mut with = params.clone();
        with["burnout"] = json!("propellant");
        let mut m = motor(with);
        use PortRole::Event;
        let ev = &m.declaration().ports[9];
        assert_eq!((ev.role, ev.unit.as_str()), (Event, "kg"));
        ignite(&mut m, 0.0);
        let live = eval(&m, 1.0, 0.0, 1.0, 0.5);
        assert_eq!(live.out[BURNOUT], 0.5);
        assert!(live.out[THRUST] > 0.0);
        let dead = eval(&m, 1.0, 0.0, 1.0, 0.0);
        assert_eq!(dead.out[BURNOUT], 0.0);
        assert_eq!((dead.out[THRUST], dead.out[MDOT], dead.dm), (0.0, 0.0, 0.0));
        assert_eq!(dead.out[..15], [0.0; 15]);
        // And the propellant burnout with a residual is refused.
        let mut residual = params;
        residual["burnout"] = json!("propellant");
        residual["propellant_mass"] = json!(5.0);
        param_error(residual, "never fire");
    }

    #[test]
    fn rasp_curve_defaults_and_overrides() {
        let mut r = motor(json!({"eng": SMALL_MOTOR, "thrust_station": 0.07}));
        ignite(&mut r, 0.0);
        // At 0.18 s the curve's 14 N; proportional flow 0.011 * 14 / 9.2175 kg/s.
        let e = eval(&r, 0.18, 101_325.0, 0.03, 0.011);
        assert!((e.out[THRUST] - 14.0).abs() < 1e-12);
        assert!((e.out[MDOT] - 0.011 * 14.0 / 9.2175).abs() < 1e-15);
        assert!((e.out[BURNOUT] - (1.7 - 0.18)).abs() < 1e-15);
        // propellant_mass overrides the header.
        let o = motor(json!({"eng": SMALL_MOTOR, "thrust_station": 0.07,
                             "propellant_mass": 0.012}));
        assert_eq!(o.declaration().ports[0].initial, vec![0.012]);
        // Parse errors name the parameter and the line.
        param_error(
            json!({"eng": "M 10 20 0 0.1 0.2 X\n0.1 x\n", "thrust_station": 0.0}),
            "parameter `eng`: line 2",
        );
    }

    #[test]
    fn eng_file_is_read_relative_to_the_flight_model_folder() {
        let dir = std::env::temp_dir().join(format!("rts-eng-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("motors")).unwrap();
        std::fs::write(dir.join("motors/small.eng"), SMALL_MOTOR).unwrap();
        let params = json!({"eng_file": "motors/small.eng", "thrust_station": 0.07});
        let mut r =
            rts_plugin_api::testing::create_in(&LIBRARY, KIND, params.clone(), &dir).unwrap();
        ignite(&mut r, 0.0);
        // The same curve as the inline text: 14 N at 0.18 s, exactly.
        let e = eval(&r, 0.18, 101_325.0, 0.03, 0.011);
        assert_eq!(e.out[THRUST], 14.0);
        // Relative to another folder the file is missing, and the error names its path.
        let err = create(&LIBRARY, KIND, params).err().unwrap();
        assert!(
            err.message.contains("parameter `eng_file`: cannot read"),
            "{err}"
        );
        assert!(err.message.contains("small.eng"), "{err}");
        param_error(
            json!({"eng": SMALL_MOTOR, "eng_file": "x.eng", "thrust_station": 0.0}),
            "at most one of the parameters `eng` and `eng_file`",
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn parameter_errors() {
        let base = || json!({"thrust": plateau(), "propellant_mass": 10.0, "thrust_station": 3.0});
        let with = |k: &str, v: Value| {
            let mut p = base();
            p[k] = v;
            p
        };
        param_error(
            json!({"propellant_mass": 1.0, "thrust_station": 0.0}),
            "missing the thrust",
        );
        param_error(with("eng", json!(SMALL_MOTOR)), "exactly one");
        param_error(
            json!({"thrust": plateau(), "thrust_station": 0.0}),
            "`propellant_mass`",
        );
        param_error(
            json!({"thrust": plateau(), "propellant_mass": 1.0}),
            "`thrust_station`",
        );
        param_error(
            with("exit_area", json!(0.01)),
            "missing parameter `reference`",
        );
        param_error(
            with("reference_pressure", json!(9e4)),
            "only used with reference",
        );
        param_error(with("g0", json!(9.81)), "only used with `isp_vacuum`");
        param_error(with("isp_vacuum", json!(-1.0)), "`isp_vacuum`");
        param_error(with("propellant_mass", json!(0.0)), "`propellant_mass`");
        param_error(
            with("direction_body", json!([1.0, 1.0, 0.0])),
            "unit vector",
        );
        param_error(with("misalignment_deg", json!([50.0, 0.0])), "+-45");
        param_error(with("reference", json!("orbit")), "`reference`");
        param_error(with("nozzle", json!(1)), "unknown parameter `nozzle`");
        param_error(
            with("thrust", json!({"time": [0.5, 1.0], "thrust": [1.0, 0.0]})),
            "must start at 0",
        );
        param_error(
            with("thrust", json!({"time": [0.0, 1.0], "thrust": [1.0, -1.0]})),
            "negative",
        );
        param_error(
            with("thrust", json!({"time": [0.0, 1.0], "force": [1.0, 0.0]})),
            "unknown key `force`",
        );
        param_error(
            with("thrust", json!({"time": [0.0, 1.0], "thrust": [0.0, 0.0]})),
            "no positive thrust",
        );
        param_error(
            with(
                "mass_flow",
                json!({"time": [0.0, 1.0], "mass_flow": [1.0, "a"]}),
            ),
            "parameter `mass_flow.mass_flow`",
        );
        let mut both = base();
        both["isp_vacuum"] = json!(200.0);
        both["mass_flow"] = json!({"time": [0.0, 1.0], "mass_flow": [1.0, 0.0]});
        param_error(both, "at most one");
    }

    /// Before initialise the ignition time is unknown: an error, not a silent t_ign = 0.
    #[test]
    fn derivatives_before_initialise_fail() {
        let m = motor(json!({"thrust": plateau(), "propellant_mass": 10.0,
                             "thrust_station": 3.0}));
        let err = m
            .derivatives(Buffers {
                time: 0.0,
                stage: 0,
                inputs: &[0.0, 0.0, 0.0],
                states: &mut [10.0],
                outputs: &mut [0.0; N_OUT],
                derivatives: &mut [0.0],
            })
            .unwrap_err();
        assert_eq!(err.kind, ErrorKind::Model);
        // A time before ignition is a domain error.
        let mut m = m;
        ignite(&mut m, 1.0);
        let err = m
            .derivatives(Buffers {
                time: 0.5,
                stage: 0,
                inputs: &[0.0, 0.0, 0.5],
                states: &mut [10.0],
                outputs: &mut [0.0; N_OUT],
                derivatives: &mut [0.0],
            })
            .unwrap_err();
        assert_eq!(err.kind, ErrorKind::Domain);
    }
}
