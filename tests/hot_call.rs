//! The bare `derivatives` entry of an instance (`Instance::hot_call`, the host's hot call):
//! the same outputs, derivatives and errors, panics included, whether the model lives in a
//! plugin library or is linked statically, and the same as the checked call through the
//! instance (`Instance::derivatives`).
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::sync::Arc;

use rts_plugin_api::ffi::DynLibrary;
use rts_plugin_api::instance::{Instance, StaticInstance};
use rts_plugin_api::{ErrorKind, ModelError};
use rts_tests::plugin_library;
use serde_json::json;

/// One call's buffers, sized by the instance's declared lengths.
struct Call {
    inputs: Vec<f64>,
    states: Vec<f64>,
    outputs: Vec<f64>,
    derivatives: Vec<f64>,
}

impl Call {
    fn new(instance: &dyn Instance, inputs: &[f64], states: &[f64]) -> Self {
        let [n_inputs, n_states, n_outputs] = instance.buffer_lengths();
        assert_eq!((inputs.len(), states.len()), (n_inputs, n_states));
        Call {
            inputs: inputs.to_vec(),
            states: states.to_vec(),
            outputs: vec![0.0; n_outputs],
            derivatives: vec![0.0; n_states],
        }
    }

    /// Through the instance's hot call (`hot`) or its checked call.
    fn run(&mut self, instance: &dyn Instance, time: f64, hot: bool) -> Result<(), ModelError> {
        if !hot {
            return instance.derivatives(rts_plugin_api::Buffers {
                time,
                stage: 0,
                inputs: &self.inputs,
                states: &mut self.states,
                outputs: &mut self.outputs,
                derivatives: &mut self.derivatives,
            });
        }
        // SAFETY: the buffers have the declared lengths (asserted in `new`), live for the
        // call, distinct allocations; the instance is alive and not moved since `hot_call`.
        unsafe {
            instance.hot_call().call(
                time,
                0,
                self.inputs.as_ptr(),
                self.states.as_mut_ptr(),
                self.outputs.as_mut_ptr(),
                self.derivatives.as_mut_ptr(),
            )
        }
        .map_err(|e| *e)
    }
}

fn testkit() -> DynLibrary {
    DynLibrary::load(&plugin_library("testkit")).unwrap()
}

fn dynamic(lib: &DynLibrary, kind: &str, params: serde_json::Value) -> Box<dyn Instance> {
    let log = Arc::new(|_: rts_plugin_api::LogLevel, _: &str, _: &str| {});
    Box::new(
        lib.create(kind, "m", "body", &params, Path::new("."), log)
            .unwrap(),
    )
}

fn linked(kind: &str, params: serde_json::Value) -> Box<dyn Instance> {
    let instance: StaticInstance =
        rts_plugin_api::testing::create(&rts_testkit::LIBRARY, kind, params).unwrap();
    Box::new(instance)
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// The hot call of `a` and of `b` (the same model, from the library and linked) and the
/// checked call of `b` give the same outputs and derivatives, and the same error.
fn same_every_way(
    a: &dyn Fn() -> Box<dyn Instance>,
    b: &dyn Fn() -> Box<dyn Instance>,
    inputs: &[f64],
    states: &[f64],
) {
    for time in [0.0, 0.5, 1.0, 2.0] {
        let mut results = Vec::new();
        for (make, hot) in [(a, true), (b, true), (b, false)] {
            let instance = make();
            let mut call = Call::new(&*instance, inputs, states);
            let r = call.run(&*instance, time, hot);
            results.push((
                r.map_err(|e| (e.kind, e.message)),
                bits(&call.outputs),
                bits(&call.derivatives),
            ));
        }
        assert_eq!(results[0], results[1], "t = {time}: library against linked");
        assert_eq!(results[1], results[2], "t = {time}: hot against checked");
    }
}

#[test]
fn hot_call_gives_the_same_from_a_library_linked_and_checked() {
    let lib = testkit();
    let gain = json!({"gain": 2.5});
    same_every_way(
        &|| dynamic(&lib, "gain", gain.clone()),
        &|| linked("gain", gain.clone()),
        &[3.0],
        &[],
    );
    let exponential = json!({"rate": 0.3, "initial": 2.0});
    same_every_way(
        &|| dynamic(&lib, "exponential", exponential.clone()),
        &|| linked("exponential", exponential.clone()),
        &[],
        &[1.5],
    );
}

#[test]
fn hot_call_reports_model_errors_as_the_checked_call_does() {
    let lib = testkit();
    let params = json!({"bound": 1.0});
    // 2 > bound: a domain error at every call, whichever way.
    same_every_way(
        &|| dynamic(&lib, "domain_above", params.clone()),
        &|| linked("domain_above", params.clone()),
        &[2.0],
        &[],
    );
    let instance = dynamic(&lib, "domain_above", params);
    let e = Call::new(&*instance, &[2.0], &[])
        .run(&*instance, 0.0, true)
        .unwrap_err();
    assert_eq!(e.kind, ErrorKind::Domain, "{}", e.message);
    assert!(e.message.contains("bound"), "{}", e.message);
}

#[test]
fn a_panic_in_the_hot_call_is_an_error_and_poisons_the_instance() {
    let lib = testkit();
    for instance in [
        dynamic(&lib, "panic_after", json!({"time": 1.0})),
        linked("panic_after", json!({"time": 1.0})),
    ] {
        let mut call = Call::new(&*instance, &[], &[0.0]);
        call.run(&*instance, 0.5, true).unwrap();
        let e = call.run(&*instance, 1.0, true).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Panicked);
        assert!(
            e.message.contains("deliberate panic at t = 1 s"),
            "{}",
            e.message
        );
        // The guard is the instance's, whichever way it is called.
        for hot in [true, false] {
            let e = call.run(&*instance, 0.5, hot).unwrap_err();
            assert!(e.message.contains("poisoned"), "{}", e.message);
        }
    }
}
