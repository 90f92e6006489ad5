//! Models that fail on purpose, to exercise the host's fault handling:
//!
//! - `panic_after`: integrates a clock and panics in `derivatives` once t >= `time` (the host
//!   must report it as an error naming the model and time, keep the partial output, and
//!   never print a panic message or backtrace).
//! - `nan_after`: an output that turns NaN once t >= `time`, either at every evaluation
//!   (trial stages included) or, with `latch`, only from the first accepted step at or after
//!   `time` (so the first NaN the host sees is at an accepted state).
//! - `domain_above`: a domain error when its input exceeds a bound (the host rejects a trial
//!   step that meets it and retries with a smaller one).

use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output, ParamDoc, State,
    StepAccepted,
};
use serde::Deserialize;

use crate::shape::{check_finite, check_port_name, one, unit_one, value};

const PANIC_PARAMS: &[ParamDoc] = &[ParamDoc {
    name: "time",
    unit: "s",
    doc: "simulation time from which `derivatives` panics (required)",
}];

/// The kind `panic_after`.
pub const PANIC_AFTER: KindInfo = KindInfo {
    name: "panic_after",
    doc: "A clock state `elapsed` (s, d/dt = 1) whose `derivatives` panics at every call with \
          t >= time.",
    params: PANIC_PARAMS,
    example_params: r#"{"time": 1.0}"#,
    create: PanicAfter::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PanicParams {
    time: f64,
}

/// An instance of kind `panic_after`.
pub struct PanicAfter {
    elapsed: State,
    time: f64,
}

impl PanicAfter {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: PanicParams = ctx.params()?;
        check_finite("time", p.time)?;
        let elapsed = d
            .port("elapsed", 1, "s", "none", "time integrated by the model")
            .state(&[0.0], 1e-9);
        Ok(Box::new(PanicAfter {
            elapsed,
            time: p.time,
        }))
    }
}

impl Model for PanicAfter {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let t = io.time();
        if t >= self.time {
            panic!(
                "panic_after: deliberate panic at t = {t} s (time = {} s)",
                self.time
            );
        }
        io.set_derivative_scalar(self.elapsed, 1.0);
        Ok(())
    }
}

const NAN_PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "time",
        unit: "s",
        doc: "simulation time from which the output is NaN (required)",
    },
    ParamDoc {
        name: "value",
        unit: "(unit)",
        doc: "the output before `time` (default 1)",
    },
    ParamDoc {
        name: "name",
        unit: "text",
        doc: "name of the output port (default \"value\")",
    },
    ParamDoc {
        name: "unit",
        unit: "text",
        doc: "unit of the output port (default \"1\")",
    },
    ParamDoc {
        name: "latch",
        unit: "bool",
        doc: "false (default): NaN at every evaluation with t >= time, trial stages included; \
              true: NaN only from the first accepted step with t >= time (set in step_accepted)",
    },
];

/// The kind `nan_after`.
pub const NAN_AFTER: KindInfo = KindInfo {
    name: "nan_after",
    doc: "A constant scalar output (default port `value`) that becomes NaN once t >= time \
          (with `latch`, once an accepted step reaches time).",
    params: NAN_PARAMS,
    example_params: r#"{"time": 1.0}"#,
    create: NanAfter::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NanParams {
    time: f64,
    #[serde(default = "one")]
    value: f64,
    #[serde(default = "value")]
    name: String,
    #[serde(default = "unit_one")]
    unit: String,
    #[serde(default)]
    latch: bool,
}

/// An instance of kind `nan_after`.
pub struct NanAfter {
    out: Output,
    time: f64,
    value: f64,
    latch: bool,
    /// An accepted step has reached `time` (latched mode).
    tripped: bool,
}

impl NanAfter {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: NanParams = ctx.params()?;
        check_finite("time", p.time)?;
        check_finite("value", p.value)?;
        check_port_name("name", &p.name)?;
        if p.latch {
            d.step_accepted(StepAccepted::ChangesOutputs);
        }
        let out = d
            .port(
                &p.name,
                1,
                &p.unit,
                "none",
                "a constant that turns NaN at `time`",
            )
            .output();
        Ok(Box::new(NanAfter {
            out,
            time: p.time,
            value: p.value,
            latch: p.latch,
            tripped: false,
        }))
    }
}

impl Model for NanAfter {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let nan = if self.latch {
            self.tripped
        } else {
            io.time() >= self.time
        };
        io.set_scalar(self.out, if nan { f64::NAN } else { self.value });
        Ok(())
    }

    fn step_accepted(&mut self, io: &Io<'_>) -> Result<(), ModelError> {
        if self.latch && io.time() >= self.time {
            self.tripped = true;
        }
        Ok(())
    }
}

const DOMAIN_PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "bound",
        unit: "(unit)",
        doc: "largest input inside the domain (required)",
    },
    ParamDoc {
        name: "input_name",
        unit: "text",
        doc: "name of the input port (default \"value\")",
    },
    ParamDoc {
        name: "output_name",
        unit: "text",
        doc: "name of the output port (default \"margin\")",
    },
    ParamDoc {
        name: "unit",
        unit: "text",
        doc: "unit of both ports (default \"1\")",
    },
];

/// The kind `domain_above`.
pub const DOMAIN_ABOVE: KindInfo = KindInfo {
    name: "domain_above",
    doc: "Reads a scalar input (default port `value`) and writes `margin` = bound - input; \
          returns a domain error when the input exceeds `bound` (or is NaN).",
    params: DOMAIN_PARAMS,
    example_params: r#"{"bound": 1.0}"#,
    create: DomainAbove::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DomainParams {
    bound: f64,
    #[serde(default = "value")]
    input_name: String,
    #[serde(default = "margin")]
    output_name: String,
    #[serde(default = "unit_one")]
    unit: String,
}

fn margin() -> String {
    "margin".to_string()
}

/// An instance of kind `domain_above`.
pub struct DomainAbove {
    input: Input,
    margin: Output,
    bound: f64,
    input_name: String,
}

impl DomainAbove {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: DomainParams = ctx.params()?;
        check_finite("bound", p.bound)?;
        check_port_name("input_name", &p.input_name)?;
        check_port_name("output_name", &p.output_name)?;
        let input = d
            .port(&p.input_name, 1, &p.unit, "none", "the checked value")
            .input();
        let margin = d
            .port(
                &p.output_name,
                1,
                &p.unit,
                "none",
                "bound - input (>= 0 inside the domain)",
            )
            .output();
        Ok(Box::new(DomainAbove {
            input,
            margin,
            bound: p.bound,
            input_name: p.input_name,
        }))
    }
}

impl Model for DomainAbove {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let v = io.scalar(self.input);
        if v > self.bound || v.is_nan() {
            return Err(ModelError::domain(format!(
                "input `{}` = {v} is above the bound {}",
                self.input_name, self.bound
            )));
        }
        io.set_scalar(self.margin, self.bound - v);
        Ok(())
    }
}
