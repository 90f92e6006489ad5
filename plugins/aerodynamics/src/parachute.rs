//! Recovery parachute (kind `parachute`): a drag at the payload's centre of mass with a drag
//! area that inflates from the deployment time, for drogue and main parachutes of sounding-
//! rocket payloads.
//!
//! # Deployment
//! The deployment trigger is the host's phase mechanism: a flight model enables the parachute
//! instance in the phases after the trigger, e.g. a phase ending on
//! `{"after": "phase:coast", "delay": 2.0}` (apogee, detected by a vertical-velocity crossing,
//! plus a delay), on an altitude crossing (`{"variable": "out.altitude_m", "crosses": 3000,
//! "direction": "down"}`) or a Mach crossing (`air.mach`). A drogue and a main are two
//! instances; the drogue is left out of the phases after the main opens (or kept in, if it
//! stays attached: the contributions add). The model's `initialise`, which the host calls once,
//! when the instance is first enabled, records the deployment time t_d from the input `time`
//! (the host's `sim.time`, to which an input named `time` connects by default); disabling and
//! re-enabling the instance does not restart the inflation.
//!
//! # Inflation law
//! With tau = t - t_d the time since deployment, t_inf = `inflation_time`, f_0 =
//! `initial_drag_area_fraction` and n = `inflation_exponent`, the drag area is
//!
//! ```text
//! CdS(tau) = CdS_full * (f_0 + (1 - f_0) (tau / t_inf)^n)    0 <= tau < t_inf
//! CdS(tau) = CdS_full                                         tau >= t_inf (or t_inf = 0)
//! ```
//!
//! the power law of the drag area against time used in parachute inflation analysis (Knacke,
//! *Parachute Recovery Systems Design Manual*, NWC TP 6575, 1991, ch. 5: n = 1 linear, the
//! default; n = 2 or more for canopies whose area grows slowly at first, up to n = 6 for solid
//! flat canopies at low speed). The area is continuous at t_inf (it reaches CdS_full there);
//! its rate is not (for n >= 1), so the event `inflated` (s, down) = t_inf - tau lets a flight
//! model end a phase at full inflation and restart the integrator there. The law is in time,
//! not in the distance travelled: the inflation time is a parameter, not predicted from the
//! canopy's fill distance.
//!
//! # Force
//! With v_a the velocity of the centre of mass relative to the air in body axes (input
//! `velocity_air_body`, from `air_data`, so a wind carries the payload along) and rho the air
//! density (input `density`):
//!
//! ```text
//! force_body = -q CdS(tau) v_a / |v_a| = -1/2 rho CdS(tau) |v_a| v_a,     q = 1/2 rho |v_a|^2
//! ```
//!
//! The second form is evaluated: it is exactly zero at zero airspeed (no 0/0), and smooth
//! there. The force acts at the centre of mass (no moment): the payload and its canopy are a
//! point mass as far as the parachute is concerned. The riser attachment point, canopy
//! oscillation, added (apparent) mass, opening-shock overshoot of the drag above its steady
//! value and the canopy's own mass are not modelled. In a steady vertical descent the drag
//! balances the weight at the terminal speed v_t = sqrt(2 m g / (rho CdS)).
//!
//! # Outputs
//! `drag_area` (m^2, the current CdS(tau)) and `drag_force` (N, the magnitude
//! 1/2 rho CdS |v_a|^2) for telemetry, and the event `inflated`.

use rts_plugin_api::finite::non_negative_finite;
use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Direction, Input, Io, IoMut, KindInfo, Model, ModelError, Output,
    ParamDoc,
};

const KIND: &str = "parachute";

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "drag_area",
        unit: "m^2",
        doc: "drag area C_D S of the fully open canopy (drag coefficient times its reference \
              area), finite, > 0 (required)",
    },
    ParamDoc {
        name: "inflation_time",
        unit: "s",
        doc: "time t_inf from deployment (first enabled) to full inflation, finite, >= 0; 0 \
              opens the canopy at once (required)",
    },
    ParamDoc {
        name: "initial_drag_area_fraction",
        unit: "1",
        doc: "drag area at deployment as a fraction f_0 of drag_area, in [0, 1] (default 0)",
    },
    ParamDoc {
        name: "inflation_exponent",
        unit: "1",
        doc: "exponent n of the inflation law CdS = drag_area (f_0 + (1 - f_0) (tau/t_inf)^n), \
              finite, > 0 (default 1: linear in time)",
    },
];

/// The kind `parachute`.
pub const PARACHUTE: KindInfo = KindInfo {
    name: KIND,
    doc: "Recovery parachute at the centre of mass, deployed when first enabled (the phase \
          after the trigger): drag area CdS(tau) = drag_area (f_0 + (1 - f_0) (tau/t_inf)^n) \
          for tau < t_inf, drag_area after (tau = time since deployment), contribution \
          force_body = -1/2 rho CdS |v_a| v_a (N, body axes; zero at zero airspeed, no \
          moment) from velocity_air_body and density. Outputs drag_area (m^2), drag_force \
          (N) and the event inflated = t_inf - tau (s, down).",
    params: PARAMS,
    example_params: r#"{"drag_area": 8.0, "inflation_time": 1.5,
        "initial_drag_area_fraction": 0.05, "inflation_exponent": 2.0}"#,
    create: Parachute::create,
};

/// The inflation law of a parachute (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inflation {
    /// Drag area of the fully open canopy, m^2.
    pub drag_area: f64,
    /// Time from deployment to full inflation, s.
    pub inflation_time: f64,
    /// Drag area at deployment as a fraction of `drag_area`.
    pub initial_fraction: f64,
    /// Exponent of the power law.
    pub exponent: f64,
}

impl Inflation {
    /// The drag area (m^2) at `tau` s after deployment (`tau >= 0`).
    pub fn drag_area(&self, tau: f64) -> f64 {
        if tau >= self.inflation_time {
            return self.drag_area;
        }
        let f0 = self.initial_fraction;
        let x = (tau / self.inflation_time).powf(self.exponent);
        self.drag_area * (f0 + (1.0 - f0) * x)
    }
}

/// The parachute drag `-1/2 rho CdS |v| v` (N) and its magnitude, for the air-relative
/// velocity `v` (m/s), density `rho` (kg/m^3) and drag area `cds` (m^2).
pub fn drag(v: [f64; 3], rho: f64, cds: f64) -> ([f64; 3], f64) {
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let c = -0.5 * rho * cds * speed;
    ([c * v[0], c * v[1], c * v[2]], -c * speed)
}

/// An instance of kind `parachute`.
pub struct Parachute {
    inflation: Inflation,
    deployed_at: Option<f64>,
    time: Input,
    velocity: Input,
    density: Input,
    force: Output,
    drag_area: Output,
    drag_force: Output,
    inflated: Output,
}

fn finite_param(p: &Params<'_>, name: &str, value: Option<f64>) -> Result<f64, ModelError> {
    let v = match value {
        Some(v) => v,
        None => p.required(name)?,
    };
    if !v.is_finite() {
        return Err(ModelError::parameter(format!(
            "parameter `{name}` must be finite, got {v}"
        )));
    }
    Ok(v)
}

impl Parachute {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, KIND, PARAMS)?;
        let drag_area = finite_param(&p, "drag_area", None)?;
        if drag_area <= 0.0 {
            return Err(ModelError::parameter(format!(
                "parameter `drag_area` must be > 0 m^2, got {drag_area}"
            )));
        }
        let inflation_time = finite_param(&p, "inflation_time", None)?;
        if inflation_time < 0.0 {
            return Err(ModelError::parameter(format!(
                "parameter `inflation_time` must be >= 0 s, got {inflation_time}"
            )));
        }
        let f0 = p.optional::<f64>("initial_drag_area_fraction")?;
        let initial_fraction = finite_param(&p, "initial_drag_area_fraction", f0.or(Some(0.0)))?;
        if !(0.0..=1.0).contains(&initial_fraction) {
            return Err(ModelError::parameter(format!(
                "parameter `initial_drag_area_fraction` must be in [0, 1], got {initial_fraction}"
            )));
        }
        let n = p.optional::<f64>("inflation_exponent")?;
        let exponent = finite_param(&p, "inflation_exponent", n.or(Some(1.0)))?;
        if exponent <= 0.0 {
            return Err(ModelError::parameter(format!(
                "parameter `inflation_exponent` must be > 0, got {exponent}"
            )));
        }
        let time = d
            .port(
                "time",
                1,
                "s",
                "none",
                "simulation time (host sim.time), s; its value when the instance is first \
                 enabled is the deployment time",
            )
            .input();
        let velocity = d
            .port(
                "velocity_air_body",
                3,
                "m/s",
                "body",
                "velocity of the centre of mass relative to the air, body axes, m/s",
            )
            .input();
        let density = d.input("density", "kg/m^3", "air density rho, kg/m^3");
        let force = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "parachute drag -1/2 rho CdS |v_a| v_a at the centre of mass, body axes, N",
            )
            .contribution();
        let drag_area_out = d.output(
            "drag_area",
            "m^2",
            "current drag area CdS of the inflating canopy, m^2",
        );
        let drag_force = d.output(
            "drag_force",
            "N",
            "magnitude of the parachute drag 1/2 rho CdS |v_a|^2, N",
        );
        let inflated = d
            .port(
                "inflated",
                1,
                "s",
                "none",
                "time left to full inflation t_inf - (time since deployment), s: fires (down) \
                 at full inflation",
            )
            .event(Direction::Down);
        Ok(Box::new(Parachute {
            inflation: Inflation {
                drag_area,
                inflation_time,
                initial_fraction,
                exponent,
            },
            deployed_at: None,
            time,
            velocity,
            density,
            force,
            drag_area: drag_area_out,
            drag_force,
            inflated,
        }))
    }
}

impl Model for Parachute {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        let t = io.scalar(self.time);
        if !t.is_finite() {
            return Err(ModelError::domain(format!(
                "parachute: the deployment time (input `time`) is not finite: {t}"
            )));
        }
        self.deployed_at = Some(t);
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let Some(t_d) = self.deployed_at else {
            return Err(ModelError::model(
                "parachute: derivatives called before initialise (the deployment time is unknown)",
            ));
        };
        let tau = io.scalar(self.time) - t_d;
        if tau.is_nan() || tau < 0.0 {
            return Err(ModelError::domain(format!(
                "parachute: evaluated {} s before its deployment",
                -tau
            )));
        }
        let v = io.vector3(self.velocity);
        if !v.iter().all(|x| x.is_finite()) {
            return Err(ModelError::domain(
                "parachute: velocity_air_body is not finite",
            ));
        }
        let rho = io.scalar(self.density);
        if !(non_negative_finite(rho)) {
            return Err(ModelError::domain(
                "parachute: density is negative or not finite",
            ));
        }
        let cds = self.inflation.drag_area(tau);
        let (force, magnitude) = drag(v, rho, cds);
        io.set(self.force, &force);
        io.set_scalar(self.drag_area, cds);
        io.set_scalar(self.drag_force, magnitude);
        io.set_scalar(self.inflated, self.inflation.inflation_time - tau);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::testing::{create, port_table};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::{json, Value};

    /// Output layout: force_body 0..3, drag_area 3, drag_force 4, inflated 5. Inputs: time,
    /// velocity_air_body (3), density.
    const N_OUT: usize = 6;

    fn chute(params: Value, t_deploy: f64) -> StaticInstance {
        let mut inst = create(&LIBRARY, KIND, params).unwrap();
        inst.initialise(Buffers {
            time: t_deploy,
            stage: 0,
            inputs: &[t_deploy, 0.0, 0.0, 0.0, 1.225],
            states: &mut [],
            outputs: &mut [0.0; N_OUT],
            derivatives: &mut [],
        })
        .unwrap();
        inst
    }

    fn eval(
        inst: &StaticInstance,
        t: f64,
        v: [f64; 3],
        rho: f64,
    ) -> Result<[f64; N_OUT], ModelError> {
        let mut out = [f64::NAN; N_OUT];
        inst.derivatives(Buffers {
            time: t,
            stage: 0,
            inputs: &[t, v[0], v[1], v[2], rho],
            states: &mut [],
            outputs: &mut out,
            derivatives: &mut [],
        })?;
        Ok(out)
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = chute(json!({"drag_area": 5.0, "inflation_time": 0.0}), 0.0);
        rts_plugin_api::testing::assert_documented(&inst);
        use PortRole::{Contribution as C, Event as E, Input as I, Output as O};
        assert_eq!(
            port_table(&inst),
            vec![
                ("time", I, 1, "s", "none", 0),
                ("velocity_air_body", I, 3, "m/s", "body", 0),
                ("density", I, 1, "kg/m^3", "none", 0),
                ("force_body", C, 3, "N", "body", 0),
                ("drag_area", O, 1, "m^2", "none", 0),
                ("drag_force", O, 1, "N", "none", 0),
                ("inflated", E, 1, "s", "none", 0),
            ]
        );
        rts_plugin_api::testing::check_examples(&LIBRARY).unwrap();
    }

    /// At the terminal speed v_t = sqrt(2 m g / (rho CdS)) the drag balances the weight: the
    /// force is -m g along the air-relative velocity, whatever its direction in body axes.
    /// Tolerance 1e-14 relative: v_t^2 rounds twice (sqrt, then the square |v| v) and the
    /// products add a few ulps (2.2e-16 each): well under 50 ulps.
    #[test]
    fn terminal_speed_is_the_fixed_point_of_the_descent() {
        let (m, g, rho, cds): (f64, f64, f64, f64) = (42.0, 9.80665, 0.9, 7.3);
        let v_t = (2.0 * m * g / (rho * cds)).sqrt();
        let inst = chute(json!({"drag_area": cds, "inflation_time": 0.0}), 3.0);
        for dir in [[-1.0, 0.0, 0.0], [0.0, 0.6, -0.8], [0.48, -0.6, 0.64]] {
            let v = dir.map(|c: f64| c * v_t);
            let out = eval(&inst, 10.0, v, rho).unwrap();
            for i in 0..3 {
                let want = -m * g * dir[i];
                assert!(
                    (out[i] - want).abs() <= 1e-14 * m * g,
                    "{dir:?}[{i}]: {} vs {want}",
                    out[i]
                );
            }
            assert!((out[4] - m * g).abs() <= 1e-14 * m * g, "{}", out[4]);
            assert_eq!(out[3], cds);
        }
        // Below v_t the drag is less than the weight, above it more: a stable fixed point.
        let slow = eval(&inst, 10.0, [-0.9 * v_t, 0.0, 0.0], rho).unwrap();
        let fast = eval(&inst, 10.0, [-1.1 * v_t, 0.0, 0.0], rho).unwrap();
        assert!(slow[0] < m * g && fast[0] > m * g);
        // The drag is quadratic: 0.81 and 1.21 of the weight (to rounding)
        assert!((slow[0] / (m * g) - 0.81).abs() < 1e-14);
        assert!((fast[0] / (m * g) - 1.21).abs() < 1e-14);
    }

    /// The power law at chosen times after a deployment at t_d = 100 s. Tolerance 1e-14 m^2:
    /// tau = t - 100 is exact for these binary fractions, and the law is a few roundings of
    /// values of order 10 (ulp 1.8e-15).
    #[test]
    fn inflation_law_values() {
        let quad = chute(
            json!({"drag_area": 10.0, "inflation_time": 2.0,
                   "initial_drag_area_fraction": 0.1, "inflation_exponent": 2.0}),
            100.0,
        );
        let v = [-20.0, 0.0, 0.0];
        for (t, want) in [
            (100.0, 1.0),                       // f_0 CdS
            (100.5, 10.0 * (0.1 + 0.9 / 16.0)), // (1/4)^2
            (101.0, 10.0 * (0.1 + 0.9 / 4.0)),  // (1/2)^2
            (101.5, 10.0 * (0.1 + 0.9 * 9.0 / 16.0)),
            (102.0, 10.0), // full at t_inf
            (150.0, 10.0), // and after
        ] {
            let out = eval(&quad, t, v, 1.2).unwrap();
            assert!(
                (out[3] - want).abs() < 1e-14,
                "t = {t}: {} vs {want}",
                out[3]
            );
            // the drag follows the area: 1/2 rho CdS V^2
            let f = 0.5 * 1.2 * out[3] * 400.0;
            assert!((out[4] - f).abs() < 1e-12 * f, "t = {t}");
            assert!((out[0] - f).abs() < 1e-12 * f, "t = {t}");
            assert!((out[5] - (2.0 - (t - 100.0))).abs() < 1e-14, "t = {t}");
        }
        // Defaults: f_0 = 0, n = 1 (linear from zero)
        let lin = chute(json!({"drag_area": 4.0, "inflation_time": 4.0}), 100.0);
        for (t, want) in [(100.0, 0.0), (101.0, 1.0), (103.0, 3.0), (104.0, 4.0)] {
            let out = eval(&lin, t, v, 1.2).unwrap();
            assert!((out[3] - want).abs() < 1e-14, "t = {t}: {}", out[3]);
        }
        // inflation_time 0: fully open at deployment
        let now = chute(json!({"drag_area": 4.0, "inflation_time": 0.0}), 100.0);
        assert_eq!(eval(&now, 100.0, v, 1.2).unwrap()[3], 4.0);
    }

    /// Zero airspeed gives exactly zero force (no 0/0 from v / |v|), and a still payload in
    /// vacuum too; a tiny airspeed gives a tiny finite force.
    #[test]
    fn zero_airspeed_is_safe() {
        let inst = chute(json!({"drag_area": 5.0, "inflation_time": 1.0}), 0.0);
        for t in [0.0, 0.5, 2.0] {
            let out = eval(&inst, t, [0.0; 3], 1.225).unwrap();
            assert_eq!(&out[0..3], &[0.0; 3]);
            assert_eq!(out[4], 0.0);
            assert!(out.iter().all(|x| x.is_finite()));
        }
        let out = eval(&inst, 2.0, [1e-200, 0.0, 0.0], 1.225).unwrap();
        assert!(out.iter().all(|x| x.is_finite()) && out[0] <= 0.0);
        let out = eval(&inst, 2.0, [30.0, 0.0, 0.0], 0.0).unwrap();
        assert_eq!(&out[0..3], &[0.0; 3]);
    }

    #[test]
    fn parameter_errors_name_the_parameter() {
        for (params, word) in [
            (json!({"inflation_time": 1.0}), "`drag_area`"),
            (
                json!({"drag_area": 0.0, "inflation_time": 1.0}),
                "`drag_area`",
            ),
            (
                json!({"drag_area": -2.0, "inflation_time": 1.0}),
                "`drag_area`",
            ),
            (
                json!({"drag_area": "big", "inflation_time": 1.0}),
                "`drag_area`",
            ),
            (json!({"drag_area": 2.0}), "`inflation_time`"),
            (
                json!({"drag_area": 2.0, "inflation_time": -0.1}),
                "`inflation_time`",
            ),
            (
                json!({"drag_area": 2.0, "inflation_time": 1.0, "initial_drag_area_fraction": 1.5}),
                "`initial_drag_area_fraction`",
            ),
            (
                json!({"drag_area": 2.0, "inflation_time": 1.0, "initial_drag_area_fraction": -0.1}),
                "`initial_drag_area_fraction`",
            ),
            (
                json!({"drag_area": 2.0, "inflation_time": 1.0, "inflation_exponent": 0.0}),
                "`inflation_exponent`",
            ),
            (
                json!({"drag_area": 2.0, "inflation_time": 1.0, "reefing": 0.3}),
                "`reefing`",
            ),
        ] {
            let e = create(&LIBRARY, KIND, params.clone()).err().unwrap();
            assert_eq!(e.kind, ErrorKind::Parameter, "{params}");
            assert!(e.message.contains(word), "{params}: {e}");
            assert!(!e.message.contains('\n'), "{e}");
        }
    }

    #[test]
    fn bad_inputs_and_calls_are_errors() {
        let inst = chute(json!({"drag_area": 5.0, "inflation_time": 1.0}), 10.0);
        assert_eq!(
            eval(&inst, 9.0, [1.0, 0.0, 0.0], 1.0).unwrap_err().kind,
            ErrorKind::Domain
        );
        assert_eq!(
            eval(&inst, 11.0, [f64::NAN, 0.0, 0.0], 1.0)
                .unwrap_err()
                .kind,
            ErrorKind::Domain
        );
        assert_eq!(
            eval(&inst, 11.0, [1.0, 0.0, 0.0], -1.0).unwrap_err().kind,
            ErrorKind::Domain
        );
        let fresh = create(
            &LIBRARY,
            KIND,
            json!({"drag_area": 5.0, "inflation_time": 1.0}),
        )
        .unwrap();
        assert_eq!(
            eval(&fresh, 0.0, [1.0, 0.0, 0.0], 1.0).unwrap_err().kind,
            ErrorKind::Model
        );
    }
}
