//! `floor`: limited = max(input, floor) by `f64::max`, which returns the floor for a NaN
//! input, as many physical limiters do: a NaN it reads does not reach what depends on its
//! output (for checking that the host reports the values models read, not only the values
//! they write).

use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output, ParamDoc,
};
use serde::Deserialize;

use crate::shape::{check_finite, check_port_name, unit_one, value};

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "floor",
        unit: "(unit)",
        doc: "the smallest output (default 0)",
    },
    ParamDoc {
        name: "input_name",
        unit: "text",
        doc: "name of the input port (default \"value\")",
    },
    ParamDoc {
        name: "output_name",
        unit: "text",
        doc: "name of the output port (default \"limited\")",
    },
    ParamDoc {
        name: "unit",
        unit: "text",
        doc: "unit of both ports (default \"1\")",
    },
];

/// The kind `floor`.
pub const FLOOR: KindInfo = KindInfo {
    name: "floor",
    doc: "Limits a scalar input (default port `value`) from below: output (default port \
          `limited`) = max(input, floor), the floor for a NaN input.",
    params: PARAMS,
    example_params: r#"{"floor": 0.0}"#,
    create: Floor::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    #[serde(default)]
    floor: f64,
    #[serde(default = "value")]
    input_name: String,
    #[serde(default = "limited")]
    output_name: String,
    #[serde(default = "unit_one")]
    unit: String,
}

fn limited() -> String {
    "limited".to_string()
}

/// An instance of kind `floor`.
pub struct Floor {
    input: Input,
    output: Output,
    floor: f64,
}

impl Floor {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        check_finite("floor", p.floor)?;
        d.time_invariant();
        check_port_name("input_name", &p.input_name)?;
        check_port_name("output_name", &p.output_name)?;
        let input = d
            .port(&p.input_name, 1, &p.unit, "none", "the value to limit")
            .input();
        let output = d
            .port(&p.output_name, 1, &p.unit, "none", "max(input, floor)")
            .output();
        Ok(Box::new(Floor {
            input,
            output,
            floor: p.floor,
        }))
    }
}

impl Model for Floor {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        io.set_scalar(self.output, io.scalar(self.input).max(self.floor));
        Ok(())
    }
}
