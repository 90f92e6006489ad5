//! `constant_force`: a contribution to the summed `force_body` (3, N, body) equal to the
//! parameter `force_body`, optionally ramped linearly in time, for launch tests (a thrust that
//! exceeds the weight at a known time).

use rts_plugin_api::params::Params;
use rts_plugin_api::{CreateContext, Declarer, Io, KindInfo, Model, ModelError, Output, ParamDoc};

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "force_body",
        unit: "N",
        doc: "the force [x, y, z], body axes (required)",
    },
    ParamDoc {
        name: "force_rate_body",
        unit: "N/s",
        doc: "rate of change of the force, body axes (default [0, 0, 0]: constant); the \
              contribution is force_body + force_rate_body * t, t the simulation time",
    },
];

/// The kind `constant_force`.
pub const CONSTANT_FORCE: KindInfo = KindInfo {
    name: "constant_force",
    doc: "A contribution `force_body` (3, N, body) = force_body + force_rate_body * t \
          (force_rate_body defaults to zero: a constant force).",
    params: PARAMS,
    example_params: r#"{"force_body": [1000.0, 0.0, 0.0]}"#,
    create: ConstantForce::create,
};

/// An instance of kind `constant_force`.
pub struct ConstantForce {
    out: Output,
    force: [f64; 3],
    rate: [f64; 3],
}

fn finite3(name: &str, v: [f64; 3]) -> Result<[f64; 3], ModelError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(k) => Err(ModelError::parameter(format!(
            "parameter `{name}`: element {k} is not finite"
        ))),
        None => Ok(v),
    }
}

impl ConstantForce {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "constant_force", PARAMS)?;
        let force = finite3("force_body", p.required("force_body")?)?;
        let rate = finite3(
            "force_rate_body",
            p.optional("force_rate_body")?.unwrap_or([0.0; 3]),
        )?;
        let out = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "force_body + force_rate_body * t, body axes, N",
            )
            .contribution();
        Ok(Box::new(ConstantForce { out, force, rate }))
    }
}

impl Model for ConstantForce {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let t = io.time();
        let f = [
            self.force[0] + self.rate[0] * t,
            self.force[1] + self.rate[1] * t,
            self.force[2] + self.rate[2] * t,
        ];
        io.set(self.out, &f);
        Ok(())
    }
}
