//! Test-only aerodynamic force `linear_drag`: a drag proportional to the air-relative velocity
//! and to the mass,
//!
//! ```text
//! force_body = -k m v_air
//! ```
//!
//! with `k` (1/s, parameter), `m` the vehicle mass (input `mass`, kg) and `v_air` the velocity
//! of the centre of mass relative to the air in body axes (input `velocity_air_body`, m/s, from
//! `air_data`). The resulting acceleration -k v_air does not depend on the mass, so a vertical
//! ascent with constant thrust T, mass m, gravity g and this drag has the closed form
//! `v(t) = (T/m - g)/k (1 - e^(-k t))`: the kind exists for closed-form tests of the dynamics,
//! not as a physical drag model. No moment: the force acts at the centre of mass.

use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output, ParamDoc,
};

const KIND: &str = "linear_drag";

const PARAMS: &[ParamDoc] = &[ParamDoc {
    name: "k",
    unit: "1/s",
    doc: "drag rate k >= 0: force_body = -k m v_air, an acceleration -k v_air (required)",
}];

/// The kind `linear_drag`.
pub const LINEAR_DRAG: KindInfo = KindInfo {
    name: KIND,
    doc: "Test-only linear drag at the centre of mass: contribution force_body = -k m \
          velocity_air_body (N, body axes), k in 1/s, m the input mass (kg); an acceleration \
          -k v_air independent of the mass, for closed-form flight tests. No moment. A \
          non-finite input or a mass <= 0 is a domain error.",
    params: PARAMS,
    example_params: r#"{"k": 0.1}"#,
    create: LinearDrag::create,
};

/// An instance of kind `linear_drag`.
pub struct LinearDrag {
    k: f64,
    velocity: Input,
    mass: Input,
    force: Output,
}

impl LinearDrag {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, KIND, PARAMS)?;
        let k: f64 = p.required("k")?;
        if !(k.is_finite() && k >= 0.0) {
            return Err(ModelError::parameter(format!(
                "parameter `k` must be a finite rate >= 0 in 1/s, got {k}"
            )));
        }
        let velocity = d
            .port(
                "velocity_air_body",
                3,
                "m/s",
                "body",
                "velocity of the centre of mass relative to the air, body axes, m/s",
            )
            .input();
        let mass = d.input("mass", "kg", "vehicle mass, kg");
        let force = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "linear drag -k m v_air at the centre of mass, body axes, N",
            )
            .contribution();
        Ok(Box::new(LinearDrag {
            k,
            velocity,
            mass,
            force,
        }))
    }
}

impl Model for LinearDrag {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let v = io.vector3(self.velocity);
        let m = io.scalar(self.mass);
        if !v.iter().all(|x| x.is_finite()) {
            return Err(ModelError::domain(
                "linear_drag: velocity_air_body is not finite",
            ));
        }
        if !(m.is_finite() && m > 0.0) {
            return Err(ModelError::domain(
                "linear_drag: mass must be positive and finite",
            ));
        }
        let c = -self.k * m;
        io.set(self.force, &[c * v[0], c * v[1], c * v[2]]);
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
    use serde_json::json;

    fn drag(k: f64) -> StaticInstance {
        create(&LIBRARY, KIND, json!({ "k": k })).unwrap()
    }

    /// Inputs: velocity_air_body (3), mass. Output: force_body (3).
    fn evaluate(inst: &StaticInstance, v: [f64; 3], m: f64) -> Result<[f64; 3], ModelError> {
        let mut out = [f64::NAN; 3];
        inst.derivatives(Buffers {
            time: 0.0,
            stage: 0,
            inputs: &[v[0], v[1], v[2], m],
            states: &mut [],
            outputs: &mut out,
            derivatives: &mut [],
        })?;
        Ok(out)
    }

    #[test]
    fn ports() {
        let s = |n: &str, r, size, u: &str, f: &str| {
            (n.to_string(), r, size, u.to_string(), f.to_string(), 0)
        };
        use PortRole::{Contribution as C, Input as I};
        assert_eq!(
            port_signature(&drag(0.1)),
            vec![
                s("velocity_air_body", I, 3, "m/s", "body"),
                s("mass", I, 1, "kg", "none"),
                s("force_body", C, 3, "N", "body"),
            ]
        );
    }

    /// F = -k m v. The values are chosen so that every product is exact in binary (k = 0.25,
    /// m = 12, v small integers and halves): bit-for-bit equality.
    #[test]
    fn force_is_minus_k_m_v() {
        let f = evaluate(&drag(0.25), [10.0, -2.5, 4.0], 12.0).unwrap();
        assert_eq!(f, [-30.0, 7.5, -12.0]);
        // the acceleration f/m = -k v does not depend on the mass (to rounding: 1 ulp each)
        let k = 0.137;
        let v = [123.4, -5.6, 0.78];
        for m in [0.5, 14.59, 3.0e4] {
            let f = evaluate(&drag(k), v, m).unwrap();
            for i in 0..3 {
                let a = f[i] / m;
                assert!(
                    (a + k * v[i]).abs() <= 4.0 * f64::EPSILON * (k * v[i]).abs(),
                    "m {m}: {a} vs {}",
                    -k * v[i]
                );
            }
        }
        // k = 0: no force
        assert_eq!(evaluate(&drag(0.0), v, 2.0).unwrap(), [0.0; 3]);
    }

    #[test]
    fn k_is_required_and_checked() {
        for (params, word) in [
            (json!({}), "`k`"),
            (json!({"k": -0.1}), "`k`"),
            (json!({"k": 0.1, "cd": 1.0}), "`cd`"),
        ] {
            let e = create(&LIBRARY, KIND, params.clone()).err().unwrap();
            assert_eq!(e.kind, ErrorKind::Parameter);
            assert!(e.message.contains(word), "{params}: {e}");
        }
    }

    #[test]
    fn bad_inputs_are_domain_errors() {
        let inst = drag(0.1);
        for (v, m) in [
            ([f64::NAN, 0.0, 0.0], 1.0),
            ([0.0, 0.0, 0.0], 0.0),
            ([0.0, 0.0, 0.0], f64::INFINITY),
        ] {
            let e = evaluate(&inst, v, m).unwrap_err();
            assert_eq!(e.kind, ErrorKind::Domain);
        }
        assert!(inst.declaration().ports.iter().all(|p| !p.doc.is_empty()));
    }
}
