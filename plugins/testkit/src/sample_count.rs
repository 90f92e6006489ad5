//! `sample_count`: a discrete model without inputs that counts its samples. It declares itself
//! time-invariant, so the host runs it (and the time-invariant models reading it) only at the
//! phase start and after each discrete update: the fixture for that refresh.

use rts_plugin_api::{
    CreateContext, Declarer, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc,
};
use serde::Deserialize;

const PARAMS: &[ParamDoc] = &[ParamDoc {
    name: "period",
    unit: "s",
    doc: "sample period (required, > 0)",
}];

/// The kind `sample_count`.
pub const SAMPLE_COUNT: KindInfo = KindInfo {
    name: "sample_count",
    doc: "Discrete counter: the output `count` is the number of samples taken so far (1 after \
          the sample at the start time, k + 1 after start + k * period); no inputs, \
          time-invariant.",
    params: PARAMS,
    example_params: r#"{"period": 0.25}"#,
    create: SampleCount::create,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    period: f64,
}

/// An instance of kind `sample_count`.
pub struct SampleCount {
    count: Output,
    samples: u64,
}

impl SampleCount {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        d.sample_period(p.period);
        d.time_invariant();
        let count = d
            .port(
                "count",
                1,
                "1",
                "none",
                "the number of samples taken so far",
            )
            .output();
        Ok(Box::new(SampleCount { count, samples: 0 }))
    }
}

impl Model for SampleCount {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        io.set_scalar(self.count, self.samples as f64);
        Ok(())
    }

    fn discrete_update(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        self.samples += 1;
        io.set_scalar(self.count, self.samples as f64);
        Ok(())
    }
}
