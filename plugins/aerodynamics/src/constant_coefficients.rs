//! Constant aerodynamic coefficients (kind `constant_coefficients`): drag along minus the
//! air-relative velocity and linear rate damping, as the NESC sphere and brick check-cases
//! define them.
//!
//! The model reads the air data written by the `air_data` kind (`velocity_air_body`,
//! `airspeed`, `dynamic_pressure`, which account for the wind) and the body rates relative to
//! the Earth from the dynamics. With `v` the air-relative velocity in body axes, `V` the
//! airspeed (`|v|`) and `qbar` the dynamic pressure (`rho V^2 / 2`):
//!
//! * drag `F = -qbar S cd v / V` (zero when `V` is exactly 0);
//! * damping `L = qbar S b clp (p b / 2V')`, `M = qbar S c cmq (q c / 2V')`,
//!   `N = qbar S b cnr (r b / 2V')`, with `(p, q, r)` the body rates relative to the air (the
//!   rates relative to the Earth: the air turns with the Earth; a wind that varies in space
//!   is taken as translating, not rotating, the air) and `V' = max(V, min_airspeed)` (the
//!   NESC brick floors V at 0.5 ft/s in the non-dimensional rates only), moments about the
//!   centre of mass.
//!
//! Mach number, dynamic pressure and airspeed are outputs of `air_data`, not of this model.

use rts_plugin_api::finite::non_negative_finite;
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
          the body rates relative to the air (= relative to the Earth), V floored at \
          min_airspeed in the rate terms only. Reads the air data (velocity_air_body, \
          airspeed, dynamic_pressure) of an air_data model, so the wind is accounted for \
          there.",
    params: PARAMS,
    example_params: r#"{"reference_area": 0.018241469, "cd": 0.1}"#,
    create: ConstantCoefficients::create,
};

/// An instance of kind `constant_coefficients`.
pub struct ConstantCoefficients {
    velocity_air: Input,
    airspeed: Input,
    dynamic_pressure: Input,
    rate: Input,
    force: Output,
    moment: Output,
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

        let velocity_air = d
            .port(
                "velocity_air_body",
                3,
                "m/s",
                "body",
                "velocity of the centre of mass relative to the air (air_data), body axes, m/s",
            )
            .input();
        let airspeed = d.input(
            "airspeed",
            "m/s",
            "true airspeed |velocity_air_body| (air_data), m/s",
        );
        let dynamic_pressure = d.input(
            "dynamic_pressure",
            "Pa",
            "dynamic pressure rho V^2 / 2 on the airspeed (air_data), Pa",
        );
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
        Ok(Box::new(ConstantCoefficients {
            velocity_air,
            airspeed,
            dynamic_pressure,
            rate,
            force,
            moment,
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
        let v = io.vector3(self.velocity_air);
        let speed = io.scalar(self.airspeed);
        let qbar = io.scalar(self.dynamic_pressure);
        let [p, q, r] = io.vector3(self.rate);
        if !(non_negative_finite(speed)) {
            return Err(ModelError::domain(
                "airspeed is negative or not finite: no aerodynamic forces",
            ));
        }
        if !(non_negative_finite(qbar)) {
            return Err(ModelError::domain(
                "dynamic_pressure is negative or not finite: no aerodynamic forces",
            ));
        }
        if !(v.iter().all(|x| x.is_finite()) && p.is_finite() && q.is_finite() && r.is_finite()) {
            return Err(ModelError::domain(
                "velocity_air_body or rate_rel_earth_body is not finite",
            ));
        }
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
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::json;

    const FT: f64 = 0.3048;
    // US customary units from their exact definitions.
    const LBF: f64 = 0.453_592_37 * 9.806_65; // N
    const LBF_FT2: f64 = LBF / (FT * FT); // Pa
                                          // NESC sphere: S = 0.1963495 ft^2, CD = 0.1.
    const SPHERE_S: f64 = 0.1963495 * FT * FT;
    // NESC brick: S = 0.22222 ft^2, b = 0.33333 ft, c = 0.66667 ft, Clp = Cmq = Cnr = -1.
    const BRICK_S: f64 = 0.22222 * FT * FT;
    const BRICK_B: f64 = 0.33333 * FT;
    const BRICK_C: f64 = 0.66667 * FT;

    fn create_kind(kind: &str, params: serde_json::Value) -> Result<StaticInstance, ModelError> {
        rts_plugin_api::testing::create(&LIBRARY, kind, params.clone())
    }

    fn create(params: serde_json::Value) -> Result<StaticInstance, ModelError> {
        create_kind("constant_coefficients", params)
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

    /// Airspeed and dynamic pressure of an air-relative velocity `v` at density `rho`, by the
    /// expressions of `air_data`.
    fn air(v: [f64; 3], rho: f64) -> (f64, f64) {
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        (speed, 0.5 * rho * speed * speed)
    }

    /// Inputs: velocity_air_body (3), airspeed, dynamic_pressure, rate_rel_earth_body (3).
    /// Outputs: force (3), moment (3).
    fn evaluate(
        inst: &StaticInstance,
        v: [f64; 3],
        airspeed: f64,
        qbar: f64,
        w: [f64; 3],
    ) -> Result<[f64; 6], ModelError> {
        let inputs = [v[0], v[1], v[2], airspeed, qbar, w[0], w[1], w[2]];
        let mut outputs = [f64::NAN; 6];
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

    /// `evaluate` with the airspeed and dynamic pressure of `v` at `rho`.
    fn evaluate_at(
        inst: &StaticInstance,
        v: [f64; 3],
        rho: f64,
        w: [f64; 3],
    ) -> Result<[f64; 6], ModelError> {
        let (speed, qbar) = air(v, rho);
        evaluate(inst, v, speed, qbar, w)
    }

    fn parameter_error(params: serde_json::Value, needle: &str) {
        let err = create(params.clone()).err().unwrap();
        assert_eq!(err.kind, ErrorKind::Parameter, "{params}");
        assert!(err.message.contains(needle), "{params}: {}", err.message);
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = sphere();
        rts_plugin_api::testing::assert_documented(&inst);
        let got = rts_plugin_api::testing::port_table(&inst);
        use PortRole::{Contribution as C, Input as I};
        assert_eq!(
            got,
            vec![
                ("velocity_air_body", I, 3, "m/s", "body", 0),
                ("airspeed", I, 1, "m/s", "none", 0),
                ("dynamic_pressure", I, 1, "Pa", "none", 0),
                ("rate_rel_earth_body", I, 3, "rad/s", "body", 0),
                ("force_body", C, 3, "N", "body", 0),
                ("moment_body", C, 3, "N*m", "body", 0),
            ]
        );
    }

    /// The inputs are named and sized as the outputs of `air_data` (which writes them) and
    /// the dynamics' `rate_rel_earth_body`, so that a flight model wires them by default.
    #[test]
    fn inputs_are_outputs_of_air_data() {
        let air = create_kind("air_data", json!({})).unwrap();
        for ip in sphere().declaration().ports.iter() {
            if ip.role != PortRole::Input || ip.name == "rate_rel_earth_body" {
                continue;
            }
            let src = air
                .declaration()
                .ports
                .iter()
                .find(|p| p.name == ip.name && p.role == PortRole::Output)
                .unwrap_or_else(|| panic!("air_data writes no `{}`", ip.name));
            assert_eq!(
                (src.size, &src.unit, &src.frame),
                (ip.size, &ip.unit, &ip.frame),
                "{}",
                ip.name
            );
        }
    }

    /// Sphere at the NESC case 6 end state (about 264 m/s at 4.96 km): |F| = qbar S cd,
    /// opposite v.
    #[test]
    fn sphere_drag_is_qbar_s_cd_against_the_velocity() {
        let inst = sphere();
        let v = [30.0, -12.0, 262.0];
        let rho = 0.7365;
        let out = evaluate_at(&inst, v, rho, [0.1, 0.2, 0.3]).unwrap();
        let (speed, qbar) = air(v, rho);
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
        let qbar_nesc = 535.46 * LBF_FT2;
        let drag_lbf = qbar_nesc * SPHERE_S * 0.1 / LBF;
        assert!((drag_lbf - 10.514).abs() < 5e-4, "drag {drag_lbf} lbf");
    }

    /// The force uses the given airspeed and dynamic pressure (those of `air_data`), not
    /// values recomputed here: NESC case 7 at t = 0 (SIM 04's first row). The sphere is at
    /// rest relative to the Earth, nose north, in a wind of 20 ft/s toward the east: the air
    /// comes from the west, at (0, -20, 0) ft/s in body axes, so the drag pushes the sphere
    /// east (+y) with qbar S cd. SIM 04 writes qbar 0.178137090242 lbf/ft^2 and
    /// F_y = 0.00349771358773 lbf (12 digits), whose ratio is S cd with S = pi/16 ft^2 (the
    /// exact 3 in radius) to 1e-12: the model's S = 0.1963495 ft^2 is 2.08e-7 smaller, so
    /// F_y is within 2.1e-7 relative of SIM 04's (3e-7 allowed).
    #[test]
    fn wind_drag_at_nesc_case_7_start() {
        let inst = sphere();
        let qbar = 0.178_137_090_242 * LBF_FT2;
        let out = evaluate(&inst, [0.0, -20.0 * FT, 0.0], 20.0 * FT, qbar, [0.0; 3]).unwrap();
        assert_eq!(out[0], 0.0);
        assert_eq!(out[2], 0.0);
        let fy_lbf = out[1] / LBF;
        assert_eq!(out[1], qbar * SPHERE_S * 0.1);
        let rel = (fy_lbf - 0.003_497_713_587_73).abs() / 0.003_497_713_587_73;
        assert!(rel < 3e-7, "F_y {fy_lbf} lbf ({rel:e} relative)");
        // A dynamic pressure that is not rho V^2 / 2 of the velocity (e.g. a wind model's
        // gust) is taken as given: twice the qbar, twice the force.
        let twice = evaluate(
            &inst,
            [0.0, -20.0 * FT, 0.0],
            20.0 * FT,
            2.0 * qbar,
            [0.0; 3],
        );
        assert_eq!(twice.unwrap()[1], 2.0 * out[1]);
    }

    /// With no wind, `air_data` followed by this model gives exactly what the model computed
    /// when it derived airspeed and qbar from the Earth-relative velocity and the density
    /// itself (the NESC results stay bit-identical).
    #[test]
    fn air_data_with_still_air_gives_the_former_forces_exactly() {
        let air = create_kind("air_data", json!({})).unwrap();
        let brick = brick();
        let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let (rho, a) = (0.4583126, 303.0);
        let w = [0.17, -0.35, 0.52];
        for v in [
            [3.0, 4.0, 120.0],
            [-0.01, 0.03, 0.02],
            [250.0, -30.0, -140.0],
        ] {
            let mut inputs = Vec::new();
            inputs.extend_from_slice(&v);
            inputs.extend_from_slice(&[0.0; 3]);
            inputs.extend_from_slice(&identity);
            inputs.extend_from_slice(&identity);
            inputs.extend_from_slice(&[rho, a]);
            let mut air_out = [f64::NAN; 9];
            air.derivatives(Buffers {
                time: 0.0,
                stage: 0,
                inputs: &inputs,
                states: &mut [],
                outputs: &mut air_out,
                derivatives: &mut [],
            })
            .unwrap();
            // air_data outputs: velocity_air_body (3), airspeed, mach, dynamic_pressure, ...
            let v_air = [air_out[0], air_out[1], air_out[2]];
            let out = evaluate(&brick, v_air, air_out[3], air_out[5], w).unwrap();
            // The former computation, written out (clp = cmq = cnr = -1).
            let derivative = -1.0;
            let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let qs = 0.5 * rho * speed * speed * BRICK_S;
            let two_v = 2.0 * speed.max(DEFAULT_MIN_AIRSPEED);
            let former = [
                qs * BRICK_B * derivative * (w[0] * BRICK_B / two_v),
                qs * BRICK_C * derivative * (w[1] * BRICK_C / two_v),
                qs * BRICK_B * derivative * (w[2] * BRICK_B / two_v),
            ];
            assert_eq!(out[3..6], former, "{v:?}");
            let sphere_out = evaluate(&sphere(), v_air, air_out[3], air_out[5], w).unwrap();
            let drag = 0.5 * rho * speed * speed * SPHERE_S * 0.1;
            let former = [
                -drag * (v[0] / speed),
                -drag * (v[1] / speed),
                -drag * (v[2] / speed),
            ];
            assert_eq!(sphere_out[0..3], former, "{v:?}");
        }
    }

    #[test]
    fn zero_airspeed_gives_zero_force() {
        let out = evaluate(&sphere(), [0.0; 3], 0.0, 0.0, [0.5, 0.0, 0.0]).unwrap();
        assert_eq!(out, [0.0; 6]);
        let out = evaluate(&brick(), [0.0; 3], 0.0, 0.0, [0.5, 0.2, -0.1]).unwrap();
        // qbar = 0, so the damping vanishes too (V is floored only in p b / 2V).
        assert_eq!(out, [0.0; 6]);
    }

    /// Brick damping at the NESC case 3 start (rates 10, 20, 30 deg/s, 30 000 ft) with a
    /// falling speed, against the formula written out separately.
    #[test]
    fn brick_damping_matches_the_formula() {
        let inst = brick();
        let w = [10f64.to_radians(), 20f64.to_radians(), 30f64.to_radians()];
        let rho = 0.458_312_6;
        let v = [3.0, 4.0, 120.0];
        let out = evaluate_at(&inst, v, rho, w).unwrap();
        let (speed, qbar) = air(v, rho);
        assert_eq!(speed, 14_425f64.sqrt());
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
        let out = evaluate_at(&inst, v, rho, w).unwrap();
        let qbar = 0.5 * rho * 0.05 * 0.05;
        let expect_l = qbar * BRICK_S * BRICK_B * -w[0] * BRICK_B / (2.0 * 0.1524);
        assert!((out[3] - expect_l).abs() <= 8.0 * f64::EPSILON * expect_l.abs());
    }

    #[test]
    fn drag_at_mach_1() {
        // Mach 1 at sea level: V = 340.294 m/s along body x, qbar = 0.5 * 1.225 * V^2.
        let v = [340.294, 0.0, 0.0];
        let (speed, qbar) = air(v, 1.225);
        assert!((qbar - 70_927.504).abs() < 1e-3, "qbar {qbar}");
        let out = evaluate(&sphere(), v, speed, qbar, [0.0; 3]).unwrap();
        assert_eq!(out[0], -(qbar * SPHERE_S * 0.1));
        assert_eq!(out[1..6], [0.0; 5]);
    }

    #[test]
    fn bad_inputs_are_domain_errors() {
        let inst = sphere();
        let v = [1.0, 0.0, 0.0];
        for (v, speed, qbar, w) in [
            (v, f64::NAN, 0.6, [0.0; 3]),
            (v, -1.0, 0.6, [0.0; 3]),
            (v, f64::INFINITY, 0.6, [0.0; 3]),
            (v, 1.0, f64::NAN, [0.0; 3]),
            (v, 1.0, -0.6, [0.0; 3]),
            ([f64::INFINITY, 0.0, 0.0], 1.0, 0.6, [0.0; 3]),
            ([0.0, f64::NAN, 0.0], 1.0, 0.6, [0.0; 3]),
            (v, 1.0, 0.6, [0.0, 0.0, f64::NAN]),
        ] {
            let err = evaluate(&inst, v, speed, qbar, w).unwrap_err();
            assert_eq!(err.kind, ErrorKind::Domain, "{v:?} {speed} {qbar} {w:?}");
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
