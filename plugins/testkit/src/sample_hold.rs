//! `sample_hold`: a discrete model. At every sample time (start time + k * period) it copies
//! its input into its output, which the host holds between samples.

use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc,
};
use serde::Deserialize;

use crate::shape::{check_port_name, unit_one, value};

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "period",
        unit: "s",
        doc: "sample period (required, > 0)",
    },
    ParamDoc {
        name: "input_name",
        unit: "text",
        doc: "name of the sampled input port (default \"value\")",
    },
    ParamDoc {
        name: "unit",
        unit: "text",
        doc: "unit of the input and output (default \"1\")",
    },
];

/// The kind `sample_hold`.
pub const SAMPLE_HOLD: KindInfo = KindInfo {
    name: "sample_hold",
    doc: "Zero-order hold: at every sample time the output `held` takes the value of the \
          input (default port `value`) and keeps it until the next sample.",
    params: PARAMS,
    example_params: r#"{"period": 0.1}"#,
    create: SampleHold::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    period: f64,
    #[serde(default = "value")]
    input_name: String,
    #[serde(default = "unit_one")]
    unit: String,
}

/// An instance of kind `sample_hold`.
pub struct SampleHold {
    input: Input,
    held: Output,
}

impl SampleHold {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        check_port_name("input_name", &p.input_name)?;
        d.sample_period(p.period);
        let input = d
            .port(&p.input_name, 1, &p.unit, "none", "the sampled value")
            .input();
        let held = d
            .port(
                "held",
                1,
                &p.unit,
                "none",
                "the input at the last sample time",
            )
            .output();
        Ok(Box::new(SampleHold { input, held }))
    }
}

impl Model for SampleHold {
    fn derivatives(&self, _io: &mut Io<'_>) -> Result<(), ModelError> {
        Ok(())
    }

    fn discrete_update(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        let v = io.scalar(self.input);
        io.set_scalar(self.held, v);
        Ok(())
    }
}
