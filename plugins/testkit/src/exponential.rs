//! `exponential`: first-order decay dx/dt = -rate x, with the exact solution
//! x(t) = initial e^(-rate (t - t0)), for checking integration and event location against a
//! closed form (a crossing of `threshold` at t0 + ln(initial / threshold) / rate).

use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc, State,
};
use serde::Deserialize;

use crate::shape::{check_finite, check_port_name, one, value};

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "rate",
        unit: "1/s",
        doc: "decay rate (required; negative for growth)",
    },
    ParamDoc {
        name: "initial",
        unit: "1",
        doc: "initial value of the state x (default 1)",
    },
    ParamDoc {
        name: "atol",
        unit: "1",
        doc: "default absolute tolerance of x (default 1e-12)",
    },
    ParamDoc {
        name: "initial_from",
        unit: "1",
        doc: "if true, x starts from the initial input `start` when the model is first \
              enabled (a hand-over), instead of `initial` (default false)",
    },
    ParamDoc {
        name: "output_name",
        unit: "text",
        doc: "name of the output port that repeats x (default \"value\")",
    },
];

/// The kind `exponential`.
pub const EXPONENTIAL: KindInfo = KindInfo {
    name: "exponential",
    doc: "First-order decay: state x (unit 1) with dx/dt = -rate * x, and an output (default \
          `value`, unit 1) equal to x for readers.",
    params: PARAMS,
    example_params: r#"{"rate": 1.0, "initial": 1.0}"#,
    create: Exponential::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    rate: f64,
    #[serde(default = "one")]
    initial: f64,
    #[serde(default = "default_atol")]
    atol: f64,
    #[serde(default = "value")]
    output_name: String,
    #[serde(default)]
    initial_from: bool,
}

fn default_atol() -> f64 {
    1e-12
}

/// An instance of kind `exponential`.
pub struct Exponential {
    x: State,
    value: Output,
    rate: f64,
    start: Option<Input>,
}

impl Exponential {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        check_finite("rate", p.rate)?;
        check_finite("initial", p.initial)?;
        if !(p.atol.is_finite() && p.atol > 0.0) {
            return Err(ModelError::parameter(format!(
                "parameter `atol` must be positive, got {}",
                p.atol
            )));
        }
        check_port_name("output_name", &p.output_name)?;
        let x = d
            .port("x", 1, "1", "none", "the decaying quantity x")
            .state(&[p.initial], p.atol);
        let value = d
            .port(&p.output_name, 1, "1", "none", "x, repeated as an output")
            .output();
        let start = p.initial_from.then(|| {
            d.port(
                "start",
                1,
                "1",
                "none",
                "initial value of x, read when first enabled",
            )
            .initial_input()
        });
        Ok(Box::new(Exponential {
            x,
            value,
            rate: p.rate,
            start,
        }))
    }
}

impl Model for Exponential {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        if let Some(start) = self.start {
            let x0 = io.scalar(start);
            io.set_state(self.x, &[x0]);
        }
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let x = io.state_scalar(self.x);
        io.set_scalar(self.value, x);
        io.set_derivative_scalar(self.x, -self.rate * x);
        Ok(())
    }
}
