//! `constant`: an output holding a fixed value of any size, unit and frame, under any port
//! name (two instances with the same `name` make two writers of one port).

use rts_plugin_api::{CreateContext, Declarer, Io, KindInfo, Model, ModelError, Output, ParamDoc};
use serde::Deserialize;

use crate::shape::{check_port_name, frame_none, unit_one, value};

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "value",
        unit: "(unit)",
        doc: "the value: a number, or an array of numbers for a vector port (required)",
    },
    ParamDoc {
        name: "unit",
        unit: "text",
        doc: "unit of the port (default \"1\")",
    },
    ParamDoc {
        name: "frame",
        unit: "text",
        doc: "frame of the port (default \"none\")",
    },
    ParamDoc {
        name: "name",
        unit: "text",
        doc: "name of the output port (default \"value\")",
    },
];

/// The kind `constant`.
pub const CONSTANT: KindInfo = KindInfo {
    name: "constant",
    doc: "A constant output (default port `value`) of the given size, unit and frame.",
    params: PARAMS,
    example_params: r#"{"value": 1.0}"#,
    create: Constant::create,
};

#[derive(Deserialize)]
#[serde(untagged)]
enum Values {
    Scalar(f64),
    Vector(Vec<f64>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    value: Values,
    #[serde(default = "unit_one")]
    unit: String,
    #[serde(default = "frame_none")]
    frame: String,
    #[serde(default = "value")]
    name: String,
}

/// An instance of kind `constant`.
pub struct Constant {
    out: Output,
    values: Vec<f64>,
}

impl Constant {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        let values = match p.value {
            Values::Scalar(v) => vec![v],
            Values::Vector(v) => v,
        };
        if values.is_empty() {
            return Err(ModelError::parameter(
                "parameter `value` must be a number or a non-empty array",
            ));
        }
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::parameter(format!(
                "parameter `value`: element {k} is not finite"
            )));
        }
        check_port_name("name", &p.name)?;
        let out = d
            .port(
                &p.name,
                values.len(),
                &p.unit,
                &p.frame,
                "the constant value",
            )
            .output();
        Ok(Box::new(Constant { out, values }))
    }
}

impl Model for Constant {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        io.set(self.out, &self.values);
        Ok(())
    }
}
