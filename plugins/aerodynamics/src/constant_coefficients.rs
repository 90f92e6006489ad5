//! Constant aerodynamic coefficients (kind `constant_coefficients`): drag along minus the
//! air-relative velocity and linear rate damping, as the NESC sphere and brick check-cases
//! define them.
//!
//! With `v` the air-relative velocity in body axes, `V = |v|`, `qbar = rho V^2 / 2`:
//!
//! * drag `F = -qbar S cd v / V` (zero when `V` is exactly 0);
//! * damping `L = qbar S b clp (p b / 2V')`, `M = qbar S c cmq (q c / 2V')`,
//!   `N = qbar S b cnr (r b / 2V')`, with `(p, q, r)` the body rates relative to the air (which
//!   turns with the Earth) and `V' = max(V, min_airspeed)` (the NESC brick floors V at
//!   0.5 ft/s in the non-dimensional rates only), moments about the centre of mass;
//! * `mach = V / a`.

use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output, ParamDoc,
};

use rts_plugin_api::params::Params;

/// Default floor of the airspeed in the non-dimensional rates, m/s (0.5 ft/s, as NESC).
pub const DEFAULT_MIN_AIRSPEED: f64 = 0.1524;

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "reference_area",
        unit: "m^2",
        doc: "reference area S, > 0 (required)",
    },
    ParamDoc {
        name: "reference_span",
        unit: "m",
        doc: "lateral reference length b of the roll and yaw damping, > 0; required if any of \
              clp, cmq, cnr is non-zero, otherwise default 1",
    },
    ParamDoc {
        name: "reference_chord",
        unit: "m",
        doc: "longitudinal reference length c of the pitch damping, > 0; required if any of \
              clp, cmq, cnr is non-zero, otherwise default 1",
    },
    ParamDoc {
        name: "cd",
        unit: "1",
        doc: "drag coefficient, force along minus the air-relative velocity (required)",
    },
    ParamDoc {
        name: "clp",
        unit: "1/rad",
        doc: "roll damping derivative dCl/d(p b / 2V), body x axis (default 0)",
    },
    ParamDoc {
        name: "cmq",
        unit: "1/rad",
        doc: "pitch damping derivative dCm/d(q c / 2V), body y axis (default 0)",
    },
    ParamDoc {
        name: "cnr",
        unit: "1/rad",
        doc: "yaw damping derivative dCn/d(r b / 2V), body z axis (default 0)",
    },
    ParamDoc {
        name: "min_airspeed",
        unit: "m/s",
        doc: "floor of V in the non-dimensional rates p b / 2V, q c / 2V, r b / 2V (not in \
              qbar), > 0 (default 0.1524 = 0.5 ft/s)",
    },
];

/// The kind `constant_coefficients`.
pub const CONSTANT_COEFFICIENTS: KindInfo = KindInfo {
    name: "constant_coefficients",
    doc: "Constant aerodynamic coefficients about the centre of mass, body axes: drag \
          qbar S cd along minus the air-relative velocity, and rate damping moments \
          L = qbar S b clp (p b/2V), M = qbar S c cmq (q c/2V), N = qbar S b cnr (r b/2V) on \
          the body rates relative to the air, V floored at min_airspeed in the rate terms \
          only. Also outputs Mach number, dynamic pressure and airspeed. No wind: the \
          air-relative velocity is the Earth-relative one.",
    params: PARAMS,
    example_params: r#"{"reference_area": 0.018241469, "cd": 0.1}"#,
    create: ConstantCoefficients::create,
};

/// An instance of kind `constant_coefficients`.
pub struct ConstantCoefficients {
    velocity: Input,
    rate: Input,
    density: Input,
    speed_of_sound: Input,
    force: Output,
    moment: Output,
    mach: Output,
    dynamic_pressure: Output,
    airspeed: Output,
    area: f64,
    span: f64,
    chord: f64,
    cd: f64,
    clp: f64,
    cmq: f64,
    cnr: f64,
    min_airspeed: f64,
}

fn finite(name: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::parameter(format!(
            "parameter `{name}` must be finite, got {value}"
        )))
    }
}

fn positive(name: &str, unit: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::parameter(format!(
            "parameter `{name}` must be a positive finite number of {unit}, got {value}"
        )))
    }
}

impl ConstantCoefficients {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "constant_coefficients", PARAMS)?;
        let area = positive("reference_area", "m^2", p.required("reference_area")?)?;
        let cd = finite("cd", p.required("cd")?)?;
        let clp = finite("clp", p.optional("clp")?.unwrap_or(0.0))?;
        let cmq = finite("cmq", p.optional("cmq")?.unwrap_or(0.0))?;
        let cnr = finite("cnr", p.optional("cnr")?.unwrap_or(0.0))?;
        let damped = clp != 0.0 || cmq != 0.0 || cnr != 0.0;
        let length = |name: &str| -> Result<f64, ModelError> {
            match p.optional::<f64>(name)? {
                Some(v) => positive(name, "m", v),
                None if damped => Err(ModelError::parameter(format!(
                    "missing parameter `{name}`: it is required when a damping derivative \
                     (clp = {clp}, cmq = {cmq}, cnr = {cnr}) is non-zero"
                ))),
                None => Ok(1.0),
            }
        };
        let span = length("reference_span")?;
        let chord = length("reference_chord")?;
        let min_airspeed = positive(
            "min_airspeed",
            "m/s",
            p.optional("min_airspeed")?.unwrap_or(DEFAULT_MIN_AIRSPEED),
        )?;

        let velocity = d
            .port(
                "velocity_rel_body",
                3,
                "m/s",
                "body",
                "velocity of the centre of mass relative to the air (= relative to the Earth, \
                 no wind), body axes, m/s",
            )
            .input();
        let rate = d
            .port(
                "rate_rel_earth_body",
                3,
                "rad/s",
                "body",
                "angular velocity of the body relative to the Earth (= to the air, which turns \
                 with the Earth), body axes, rad/s",
            )
            .input();
        let density = d.input("density", "kg/m^3", "air density, kg/m^3");
        let speed_of_sound = d.input("speed_of_sound", "m/s", "speed of sound, m/s");
        let force = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "aerodynamic force (drag), body axes, N",
            )
            .contribution();
        let moment = d
            .port(
                "moment_body",
                3,
                "N*m",
                "body",
                "aerodynamic damping moment about the centre of mass, body axes, N*m",
            )
            .contribution();
        let mach = d.output("mach", "1", "Mach number V/a, dimensionless");
        let dynamic_pressure = d.output(
            "dynamic_pressure",
            "Pa",
            "dynamic pressure rho V^2 / 2 on the air-relative speed, Pa",
        );
        let airspeed = d.output("airspeed", "m/s", "speed relative to the air |v|, m/s");
        Ok(Box::new(ConstantCoefficients {
            velocity,
            rate,
            density,
            speed_of_sound,
            force,
            moment,
            mach,
            dynamic_pressure,
            airspeed,
            area,
            span,
            chord,
            cd,
            clp,
            cmq,
            cnr,
            min_airspeed,
        }))
    }
}

impl Model for ConstantCoefficients {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let v = io.vector3(self.velocity);
        let [p, q, r] = io.vector3(self.rate);
        let rho = io.scalar(self.density);
        let a = io.scalar(self.speed_of_sound);
        if !(rho.is_finite() && rho >= 0.0) {
            return Err(ModelError::domain(
                "density is negative or not finite: no aerodynamic forces",
            ));
        }
        if !(a.is_finite() && a > 0.0) {
            return Err(ModelError::domain(
                "speed_of_sound is not positive and finite: no Mach number",
            ));
        }
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if !(speed.is_finite() && p.is_finite() && q.is_finite() && r.is_finite()) {
            return Err(ModelError::domain(
                "velocity_rel_body or rate_rel_earth_body is not finite",
            ));
        }
        let qbar = 0.5 * rho * speed * speed;
        let qs = qbar * self.area;

        let drag = qs * self.cd;
        let force = if speed == 0.0 {
            [0.0; 3]
        } else {
            [
                -drag * (v[0] / speed),
                -drag * (v[1] / speed),
                -drag * (v[2] / speed),
            ]
        };

        let two_v = 2.0 * speed.max(self.min_airspeed);
        let (b, c) = (self.span, self.chord);
        let moment = [
            qs * b * self.clp * (p * b / two_v),
            qs * c * self.cmq * (q * c / two_v),
            qs * b * self.cnr * (r * b / two_v),
        ];

        io.set(self.force, &force);
        io.set(self.moment, &moment);
        io.set_scalar(self.mach, speed / a);
        io.set_scalar(self.dynamic_pressure, qbar);
        io.set_scalar(self.airspeed, speed);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind, Logger};
    use serde_json::json;
    use std::sync::Arc;

    const FT: f64 = 0.3048;
    // NESC sphere: S = 0.1963495 ft^2, CD = 0.1.
    const SPHERE_S: f64 = 0.1963495 * FT * FT;
    // NESC brick: S = 0.22222 ft^2, b = 0.33333 ft, c = 0.66667 ft, Clp = Cmq = Cnr = -1.
    const BRICK_S: f64 = 0.22222 * FT * FT;
    const BRICK_B: f64 = 0.33333 * FT;
    const BRICK_C: f64 = 0.66667 * FT;

    fn create(params: serde_json::Value) -> Result<StaticInstance, ModelError> {
        let ctx = CreateContext {
            kind: "constant_coefficients",
            instance: "aero",
            body: "vehicle",
            params: &params,
            logger: Logger::new("aero", Arc::new(|_, _, _| {})),
        };
        StaticInstance::create(&LIBRARY, &ctx)
    }

    fn sphere() -> StaticInstance {
        create(json!({"reference_area": SPHERE_S, "cd": 0.1})).unwrap()
    }

    fn brick() -> StaticInstance {
        create(json!({
            "reference_area": BRICK_S, "reference_span": BRICK_B, "reference_chord": BRICK_C,
            "cd": 0.0, "clp": -1.0, "cmq": -1.0, "cnr": -1.0
        }))
        .unwrap()
    }

    /// Outputs: force (3), moment (3), mach, qbar, airspeed.
    fn evaluate(
        inst: &StaticInstance,
        v: [f64; 3],
        w: [f64; 3],
        rho: f64,
        a: f64,
    ) -> Result<[f64; 9], ModelError> {
        let inputs = [v[0], v[1], v[2], w[0], w[1], w[2], rho, a];
        let mut outputs = [f64::NAN; 9];
        inst.derivatives(Buffers {
            time: 0.0,
            stage: 0,
            inputs: &inputs,
            states: &mut [],
            outputs: &mut outputs,
            derivatives: &mut [],
        })?;
        Ok(outputs)
    }

    fn parameter_error(params: serde_json::Value, needle: &str) {
        let err = create(params.clone()).err().unwrap();
        assert_eq!(err.kind, ErrorKind::Parameter, "{params}");
        assert!(err.message.contains(needle), "{params}: {}", err.message);
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = sphere();
        let got: Vec<(&str, PortRole, u32, &str, &str, u32)> = inst
            .declaration()
            .ports
            .iter()
            .map(|p| {
                (
                    p.name.as_str(),
                    p.role,
                    p.size,
                    p.unit.as_str(),
                    p.frame.as_str(),
                    p.stage,
                )
            })
            .collect();
        use PortRole::{Contribution as C, Input as I, Output as O};
        assert_eq!(
            got,
            vec![
                ("velocity_rel_body", I, 3, "m/s", "body", 0),
                ("rate_rel_earth_body", I, 3, "rad/s", "body", 0),
                ("density", I, 1, "kg/m^3", "none", 0),
                ("speed_of_sound", I, 1, "m/s", "none", 0),
                ("force_body", C, 3, "N", "body", 0),
                ("moment_body", C, 3, "N*m", "body", 0),
                ("mach", O, 1, "1", "none", 0),
                ("dynamic_pressure", O, 1, "Pa", "none", 0),
                ("airspeed", O, 1, "m/s", "none", 0),
            ]
        );
    }

    /// Sphere at the NESC case 6 end state (about 264 m/s at 4.96 km): |F| = qbar S cd,
    /// opposite v; qbar and Mach from their definitions.
    #[test]
    fn sphere_drag_is_qbar_s_cd_against_the_velocity() {
        let inst = sphere();
        let v = [30.0, -12.0, 262.0];
        let (rho, a) = (0.7365, 320.5);
        let out = evaluate(&inst, v, [0.1, 0.2, 0.3], rho, a).unwrap();
        let speed = (30.0f64 * 30.0 + 12.0 * 12.0 + 262.0 * 262.0).sqrt();
        let qbar = 0.5 * rho * speed * speed;
        // Same expressions in the same order: exact.
        assert_eq!(out[8], speed);
        assert_eq!(out[7], qbar);
        assert_eq!(out[6], speed / a);
        let f = (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]).sqrt();
        // |v/|v|| = 1 to a few ulp, so |F| = qbar S cd to a few ulp.
        assert!(
            (f - qbar * SPHERE_S * 0.1).abs() <= 4.0 * f64::EPSILON * f,
            "|F| {f}"
        );
        for k in 0..3 {
            assert!((out[k] / f + v[k] / speed).abs() < 1e-15, "component {k}");
        }
        // No moment without damping derivatives, even when rotating.
        assert_eq!(out[3..6], [0.0; 3]);
        // NESC case 6 at 30 s reports qbar 535.46 lbf/ft^2, Mach 0.82119, Fz -10.514 lbf;
        // at that qbar the sphere's drag is qbar S cd = 10.514 lbf.
        let qbar_nesc = 535.46 * 47.880_258_98; // Pa
        let drag_lbf = qbar_nesc * SPHERE_S * 0.1 / 4.448_221_615_260_5;
        assert!((drag_lbf - 10.514).abs() < 5e-4, "drag {drag_lbf} lbf");
    }

    #[test]
    fn zero_airspeed_gives_zero_force() {
        let out = evaluate(&sphere(), [0.0; 3], [0.5, 0.0, 0.0], 1.225, 340.0).unwrap();
        assert_eq!(out, [0.0; 9]);
        let out = evaluate(&brick(), [0.0; 3], [0.5, 0.2, -0.1], 1.225, 340.0).unwrap();
        // qbar = 0, so the damping vanishes too (V is floored only in p b / 2V).
        assert_eq!(out, [0.0; 9]);
    }

    /// Brick damping at the NESC case 3 start (rates 10, 20, 30 deg/s, 30 000 ft) with a
    /// falling speed, against the formula written out separately.
    #[test]
    fn brick_damping_matches_the_formula() {
        let inst = brick();
        let w = [10f64.to_radians(), 20f64.to_radians(), 30f64.to_radians()];
        let rho = 0.458_312_6;
        let v = [3.0, 4.0, 120.0];
        let out = evaluate(&inst, v, w, rho, 303.0).unwrap();
        let speed = (9.0f64 + 16.0 + 14_400.0).sqrt();
        let qbar = 0.5 * rho * speed * speed;
        let expect = [
            -(qbar * BRICK_S * BRICK_B) * w[0] * BRICK_B / (2.0 * speed),
            -(qbar * BRICK_S * BRICK_C) * w[1] * BRICK_C / (2.0 * speed),
            -(qbar * BRICK_S * BRICK_B) * w[2] * BRICK_B / (2.0 * speed),
        ];
        for k in 0..3 {
            // Products of the same factors in another order: a few ulp.
            assert!(
                (out[3 + k] - expect[k]).abs() <= 8.0 * f64::EPSILON * expect[k].abs(),
                "moment {k}: {} vs {}",
                out[3 + k],
                expect[k]
            );
            // Damping opposes the rate.
            assert!(out[3 + k] * w[k] < 0.0);
        }
        // cd = 0: no force.
        assert_eq!(out[0..3], [0.0; 3]);

        // Below the floor the rate terms use min_airspeed (0.1524 m/s) but qbar the true V.
        let v = [0.0, 0.05, 0.0];
        let out = evaluate(&inst, v, w, rho, 303.0).unwrap();
        let qbar = 0.5 * rho * 0.05 * 0.05;
        let expect_l = qbar * BRICK_S * BRICK_B * -w[0] * BRICK_B / (2.0 * 0.1524);
        assert!((out[3] - expect_l).abs() <= 8.0 * f64::EPSILON * expect_l.abs());
    }

    #[test]
    fn mach_and_dynamic_pressure() {
        // 1 Mach at sea level: V = a = 340.294 m/s, qbar = 0.5 * 1.225 * 340.294^2.
        let out = evaluate(&sphere(), [340.294, 0.0, 0.0], [0.0; 3], 1.225, 340.294).unwrap();
        assert_eq!(out[6], 1.0);
        assert_eq!(out[7], 0.5 * 1.225 * 340.294 * 340.294);
        assert!((out[7] - 70_927.504).abs() < 1e-3, "qbar {}", out[7]);
        assert_eq!(out[0], -(out[7] * SPHERE_S * 0.1));
    }

    #[test]
    fn bad_inputs_are_domain_errors() {
        let inst = sphere();
        for (v, rho, a) in [
            ([1.0, 0.0, 0.0], f64::NAN, 340.0),
            ([1.0, 0.0, 0.0], -1.0, 340.0),
            ([1.0, 0.0, 0.0], 1.2, 0.0),
            ([f64::INFINITY, 0.0, 0.0], 1.2, 340.0),
        ] {
            let err = evaluate(&inst, v, [0.0; 3], rho, a).unwrap_err();
            assert_eq!(err.kind, ErrorKind::Domain);
        }
    }

    #[test]
    fn parameters_are_validated() {
        parameter_error(json!({"cd": 0.1}), "`reference_area`");
        parameter_error(
            json!({"reference_area": 0.0, "cd": 0.1}),
            "`reference_area`",
        );
        parameter_error(
            json!({"reference_area": -1.0, "cd": 0.1}),
            "`reference_area`",
        );
        parameter_error(json!({"reference_area": 1.0}), "`cd`");
        parameter_error(json!({"reference_area": 1.0, "cd": "0.1"}), "`cd`");
        parameter_error(
            json!({"s_ref": 1.0, "cd": 0.1}),
            "unknown parameter `s_ref`",
        );
        // A damping derivative needs both reference lengths.
        parameter_error(
            json!({"reference_area": 1.0, "cd": 0.0, "clp": -1.0, "reference_chord": 1.0}),
            "`reference_span`",
        );
        parameter_error(
            json!({"reference_area": 1.0, "cd": 0.0, "cmq": -1.0, "reference_span": 1.0}),
            "`reference_chord`",
        );
        parameter_error(
            json!({"reference_area": 1.0, "cd": 0.0, "reference_span": 0.0}),
            "`reference_span`",
        );
        parameter_error(
            json!({"reference_area": 1.0, "cd": 0.0, "min_airspeed": 0.0}),
            "`min_airspeed`",
        );
        // Zero damping derivatives: lengths default to 1.
        create(json!({"reference_area": 1.0, "cd": 0.0, "clp": 0.0})).unwrap();
    }
}
