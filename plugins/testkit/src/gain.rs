//! `gain`: scaled = gain * input, element by element, with the names, size, unit and frame of
//! both ports chosen by parameters (the output has the input's size, unit and frame).

use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output, ParamDoc,
};
use serde::Deserialize;

use crate::shape::{check_finite, check_port_name, frame_none, one, unit_one, value, MAX_SIZE};

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "gain",
        unit: "1",
        doc: "the factor (default 1)",
    },
    ParamDoc {
        name: "input_name",
        unit: "text",
        doc: "name of the input port (default \"value\")",
    },
    ParamDoc {
        name: "output_name",
        unit: "text",
        doc: "name of the output port (default \"scaled\")",
    },
    ParamDoc {
        name: "unit",
        unit: "text",
        doc: "unit of both ports (default \"1\")",
    },
    ParamDoc {
        name: "frame",
        unit: "text",
        doc: "frame of both ports (default \"none\")",
    },
    ParamDoc {
        name: "size",
        unit: "1",
        doc: "number of elements of both ports, 1 to 16 (default 1)",
    },
];

/// The kind `gain`.
pub const GAIN: KindInfo = KindInfo {
    name: "gain",
    doc: "Scales its input (default port `value`) by a constant: output (default port \
          `scaled`) = gain * input, element by element, in the input's unit and frame.",
    params: PARAMS,
    example_params: r#"{"gain": 2.0}"#,
    create: Gain::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    #[serde(default = "one")]
    gain: f64,
    #[serde(default = "value")]
    input_name: String,
    #[serde(default = "scaled")]
    output_name: String,
    #[serde(default = "unit_one")]
    unit: String,
    #[serde(default = "frame_none")]
    frame: String,
    #[serde(default = "size_one")]
    size: usize,
}

fn scaled() -> String {
    "scaled".to_string()
}

fn size_one() -> usize {
    1
}

/// An instance of kind `gain`.
pub struct Gain {
    input: Input,
    output: Output,
    gain: f64,
    size: usize,
}

impl Gain {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        check_finite("gain", p.gain)?;
        d.time_invariant();
        check_port_name("input_name", &p.input_name)?;
        check_port_name("output_name", &p.output_name)?;
        if !(1..=MAX_SIZE).contains(&p.size) {
            return Err(ModelError::parameter(format!(
                "parameter `size` must be in 1..={MAX_SIZE}, got {}",
                p.size
            )));
        }
        let input = d
            .port(
                &p.input_name,
                p.size,
                &p.unit,
                &p.frame,
                "the value to scale",
            )
            .input();
        let output = d
            .port(&p.output_name, p.size, &p.unit, &p.frame, "gain * input")
            .output();
        Ok(Box::new(Gain {
            input,
            output,
            gain: p.gain,
            size: p.size,
        }))
    }
}

impl Model for Gain {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let mut out = [0.0; MAX_SIZE];
        for (o, v) in out.iter_mut().zip(io.input(self.input)) {
            *o = self.gain * v;
        }
        io.set(self.output, &out[..self.size]);
        Ok(())
    }
}
