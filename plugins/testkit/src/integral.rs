//! `integral`: a state that integrates an input, dx/dt = rate (from x = 0), so that a state
//! derivative depends on any scalar variable of the flight (for checking that the host
//! computes, at every stage, what a derivative reads).

use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, ParamDoc, State,
};
use serde::Deserialize;

use crate::shape::{check_port_name, unit_one};

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "input_name",
        unit: "1",
        doc: "name of the input port integrated (default `rate`)",
    },
    ParamDoc {
        name: "unit",
        unit: "1",
        doc: "unit of the input (default `1`); the state's is `<unit>*s`",
    },
];

/// The kind `integral`.
pub const INTEGRAL: KindInfo = KindInfo {
    name: "integral",
    doc: "State x (from 0) integrating a scalar input: dx/dt = the input (port `rate`, \
          renamable, of unit `unit`).",
    params: PARAMS,
    example_params: r#"{"input_name": "rate"}"#,
    create: Integral::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    #[serde(default = "rate")]
    input_name: String,
    #[serde(default = "unit_one")]
    unit: String,
}

fn rate() -> String {
    "rate".to_string()
}

/// An instance of kind `integral`.
pub struct Integral {
    x: State,
    rate: Input,
}

impl Integral {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        check_port_name("input_name", &p.input_name)?;
        let x = d
            .port(
                "x",
                1,
                &format!("{}*s", p.unit),
                "none",
                "the integral of the input, from 0",
            )
            .state(&[0.0], 1e-12);
        let rate = d
            .port(&p.input_name, 1, &p.unit, "none", "the value integrated")
            .input();
        Ok(Box::new(Integral { x, rate }))
    }
}

impl Model for Integral {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        io.set_derivative_scalar(self.x, io.scalar(self.rate));
        Ok(())
    }
}
