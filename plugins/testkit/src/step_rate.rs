//! `step_rate`: a state whose rate jumps at given times, dx/dt = rates[k] on
//! [t0 + times[k], t0 + times[k + 1]) (t0: the first enable; 0 before times[0], rates[last]
//! after the last time), so that x(t) is piecewise linear and known exactly. With
//! `breakpoints` it declares the jump times as breakpoints (output `next_breakpoint`), for
//! checking that the host ends integration steps there.

use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc, State,
};
use serde::Deserialize;

use crate::shape::check_finite;

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "times",
        unit: "s",
        doc: "times of the rate changes after the first enable, strictly increasing (required)",
    },
    ParamDoc {
        name: "rates",
        unit: "1/s",
        doc: "dx/dt from each time on, one per time (required)",
    },
    ParamDoc {
        name: "breakpoints",
        unit: "bool",
        doc: "declare the times as breakpoints, output `next_breakpoint` (default true)",
    },
];

/// The kind `step_rate`.
pub const STEP_RATE: KindInfo = KindInfo {
    name: "step_rate",
    doc: "State x (unit 1, from 0) with a piecewise-constant rate: dx/dt = rates[k] from \
          times[k] after the first enable; the times are breakpoints (output \
          `next_breakpoint`) unless `breakpoints` is false.",
    params: PARAMS,
    example_params: r#"{"times": [0.0, 0.3], "rates": [1.0, 5.0]}"#,
    create: StepRate::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    times: Vec<f64>,
    rates: Vec<f64>,
    #[serde(default = "yes")]
    breakpoints: bool,
}

fn yes() -> bool {
    true
}

/// An instance of kind `step_rate`.
pub struct StepRate {
    x: State,
    time: Input,
    next_out: Option<Output>,
    times: Vec<f64>,
    rates: Vec<f64>,
    /// Host time of the first enable, s.
    start: Option<f64>,
}

impl StepRate {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        if p.times.is_empty() || p.times.len() != p.rates.len() {
            return Err(ModelError::parameter(format!(
                "parameters `times` and `rates` must be non-empty and of equal length, got {} \
                 and {}",
                p.times.len(),
                p.rates.len()
            )));
        }
        for (k, (&t, &r)) in p.times.iter().zip(&p.rates).enumerate() {
            check_finite("times", t)?;
            check_finite("rates", r)?;
            if k > 0 && t <= p.times[k - 1] {
                return Err(ModelError::parameter(format!(
                    "parameter `times` must increase strictly: point {k} ({t} s) is not after \
                     {} s",
                    p.times[k - 1]
                )));
            }
        }
        let x = d
            .port("x", 1, "1", "none", "the integral of the rate, from 0")
            .state(&[0.0], 1e-12);
        let time = d.input("time", "s", "simulation time (host sim.time), s");
        let next_out = p.breakpoints.then(|| {
            d.port(
                "next_breakpoint",
                1,
                "s",
                "none",
                "host time of the next rate change, s (+inf after the last)",
            )
            .breakpoint()
        });
        Ok(Box::new(StepRate {
            x,
            time,
            next_out,
            times: p.times,
            rates: p.rates,
            start: None,
        }))
    }
}

impl Model for StepRate {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        self.start = Some(io.scalar(self.time));
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let t0 = self
            .start
            .ok_or_else(|| ModelError::model("step_rate: derivatives called before initialise"))?;
        let t = io.scalar(self.time);
        // The changes at or before t, compared in host time as the breakpoints are.
        let k = self.times.partition_point(|&x| t0 + x <= t);
        let rate = if k == 0 { 0.0 } else { self.rates[k - 1] };
        io.set_derivative_scalar(self.x, rate);
        if let Some(out) = self.next_out {
            let next = self.times.get(k).map_or(f64::INFINITY, |&x| t0 + x);
            io.set_scalar(out, next);
        }
        Ok(())
    }
}
