//! rts test models: small kinds with exactly known behaviour, exported as the library
//! `testkit`, for the host's integration tests (wiring errors, fault handling, event location,
//! determinism). They are not physics models.
//!
//! | kind           | ports                                                  | behaviour |
//! |----------------|--------------------------------------------------------|-----------|
//! | `exponential`  | state `x`; output `value` (renamable)                  | dx/dt = -rate x, so x(t) = initial e^(-rate t) |
//! | `constant`     | output `value` (renamable; any size, unit, frame)      | a fixed value |
//! | `gain`         | input `value`, output `scaled` (both renamable)        | scaled = gain * value |
//! | `panic_after`  | state `elapsed`                                        | d(elapsed)/dt = 1; `derivatives` panics once t >= time |
//! | `nan_after`    | output `value` (renamable)                             | a constant that turns NaN once t >= time |
//! | `domain_above` | input `value` (renamable), output `margin`             | margin = bound - value; a domain error when value > bound |
//! | `constant_force` | contribution `force_body` (3, N, body)               | force_body + force_rate_body * t (rate default 0) |
//! | `step_rate`    | input `time`, state `x`; breakpoint `next_breakpoint`  | dx/dt jumps to rates[k] at times[k] after the first enable (piecewise-linear x) |
//! | `integral`     | input `rate` (renamable), state `x`                    | dx/dt = rate, from 0 |
//! | `floor`        | input `value`, output `limited` (both renamable)       | limited = max(value, floor), the floor for a NaN value |
//! | `launch_velocity` | output `launch_velocity_rel_ecef` (3, m/s, ecef; renamable) | flat-Earth launch velocity from speed, elevation and azimuth |
//!
//! Port names, units, frames and sizes are parameters, so that a flight model can provoke
//! every wiring error (unresolved input, duplicate writer, size, unit and frame mismatch,
//! cycle) with these kinds alone.

pub mod constant;
pub mod constant_force;
pub mod exponential;
pub mod faults;
pub mod floor;
pub mod gain;
pub mod integral;
pub mod launch_velocity;
pub mod sample_count;
pub mod sample_hold;
mod shape;
pub mod step_rate;

use rts_plugin_api::Library;

/// The `testkit` plugin library.
pub static LIBRARY: Library = Library {
    name: "testkit",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[
        exponential::EXPONENTIAL,
        constant::CONSTANT,
        gain::GAIN,
        faults::PANIC_AFTER,
        faults::NAN_AFTER,
        faults::DOMAIN_ABOVE,
        sample_hold::SAMPLE_HOLD,
        sample_count::SAMPLE_COUNT,
        constant_force::CONSTANT_FORCE,
        launch_velocity::LAUNCH_VELOCITY,
        step_rate::STEP_RATE,
        integral::INTEGRAL,
        floor::FLOOR,
    ],
};

#[cfg(test)]
mod tests {
    use super::*;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind, ModelError, PortRole};

    fn create(kind: &str, params: serde_json::Value) -> Result<StaticInstance, ModelError> {
        rts_plugin_api::testing::create(&LIBRARY, kind, params.clone())
    }

    /// Buffers sized from the declaration: (inputs, states, outputs, derivatives).
    struct Bufs {
        inputs: Vec<f64>,
        states: Vec<f64>,
        outputs: Vec<f64>,
        derivatives: Vec<f64>,
    }

    impl Bufs {
        fn of(inst: &StaticInstance) -> Self {
            let d = inst.declaration();
            let states: Vec<f64> = d
                .ports
                .iter()
                .filter(|p| p.role == PortRole::State)
                .flat_map(|p| p.initial.clone())
                .collect();
            let n_in = d.len_of(&[PortRole::Input, PortRole::SumInput]);
            let n_out = d.len_of(&[PortRole::Output, PortRole::Contribution, PortRole::Event]);
            Bufs {
                inputs: vec![0.0; n_in],
                derivatives: vec![0.0; states.len()],
                states,
                outputs: vec![0.0; n_out],
            }
        }

        fn at(&mut self, time: f64) -> Buffers<'_> {
            Buffers {
                time,
                stage: 0,
                inputs: &self.inputs,
                states: &mut self.states,
                outputs: &mut self.outputs,
                derivatives: &mut self.derivatives,
            }
        }
    }

    /// What `rts plugins` does: create every kind from its example parameters.
    #[test]
    fn every_kind_creates_from_its_example_params() {
        for kind in LIBRARY.kinds {
            let params: serde_json::Value = serde_json::from_str(kind.example_params).unwrap();
            create(kind.name, params).unwrap_or_else(|e| panic!("{}: {e}", kind.name));
        }
    }

    #[test]
    fn exponential_writes_minus_rate_times_x_and_outputs_x() {
        let inst = create(
            "exponential",
            serde_json::json!({"rate": 2.0, "initial": 3.0}),
        )
        .unwrap();
        let d = inst.declaration();
        assert_eq!(d.ports[0].name, "x");
        assert_eq!(d.ports[0].initial, vec![3.0]);
        assert_eq!(d.ports[1].name, "value");
        let mut b = Bufs::of(&inst);
        inst.derivatives(b.at(0.0)).unwrap();
        assert_eq!(b.derivatives, vec![-6.0]);
        assert_eq!(b.outputs, vec![3.0]);
    }

    #[test]
    fn floor_limits_from_below_and_drops_a_nan() {
        let inst = create("floor", serde_json::json!({"floor": 1.0})).unwrap();
        let mut b = Bufs::of(&inst);
        for (input, limited) in [(2.5, 2.5), (-2.5, 1.0), (f64::NAN, 1.0)] {
            b.inputs[0] = input;
            inst.derivatives(b.at(0.0)).unwrap();
            assert_eq!(b.outputs, vec![limited], "input {input}");
        }
    }

    #[test]
    fn constant_takes_a_vector_with_unit_frame_and_port_name() {
        let inst = create(
            "constant",
            serde_json::json!({"value": [1.0, 2.0, 3.0], "unit": "m", "frame": "body", "name": "offset"}),
        )
        .unwrap();
        let p = &inst.declaration().ports[0];
        assert_eq!(
            (p.name.as_str(), p.size, p.unit.as_str(), p.frame.as_str()),
            ("offset", 3, "m", "body")
        );
        let mut b = Bufs::of(&inst);
        inst.derivatives(b.at(0.0)).unwrap();
        assert_eq!(b.outputs, vec![1.0, 2.0, 3.0]);
    }

    #[test]
    fn constant_force_contributes_a_ramped_force() {
        let inst = create(
            "constant_force",
            serde_json::json!({"force_body": [100.0, -2.0, 0.5], "force_rate_body": [10.0, 0.0, -1.0]}),
        )
        .unwrap();
        let p = &inst.declaration().ports[0];
        assert_eq!(inst.declaration().ports.len(), 1);
        assert_eq!(
            (
                p.name.as_str(),
                p.role,
                p.size,
                p.unit.as_str(),
                p.frame.as_str()
            ),
            ("force_body", PortRole::Contribution, 3, "N", "body")
        );
        let mut b = Bufs::of(&inst);
        inst.derivatives(b.at(0.0)).unwrap();
        assert_eq!(b.outputs, vec![100.0, -2.0, 0.5]);
        inst.derivatives(b.at(2.5)).unwrap();
        assert_eq!(b.outputs, vec![125.0, -2.0, -2.0]);
        let constant = create(
            "constant_force",
            serde_json::json!({"force_body": [1.0, 2.0, 3.0]}),
        )
        .unwrap();
        let mut b = Bufs::of(&constant);
        constant.derivatives(b.at(1e6)).unwrap();
        assert_eq!(b.outputs, vec![1.0, 2.0, 3.0]);
        for (params, word) in [
            (serde_json::json!({}), "force_body"),
            (serde_json::json!({"force_body": [1.0, 2.0]}), "force_body"),
            (
                serde_json::json!({"force_body": [1.0, 2.0, 3.0], "force_rate_body": [0.0, "fast", 0.0]}),
                "force_rate_body",
            ),
            (
                serde_json::json!({"force_body": [1.0, 2.0, 3.0], "force": 1.0}),
                "force",
            ),
        ] {
            let e = create("constant_force", params.clone()).err().unwrap();
            assert!(e.message.contains(word), "{params}: {e}");
        }
    }

    #[test]
    fn gain_scales_every_element() {
        let inst = create(
            "gain",
            serde_json::json!({"gain": -2.0, "size": 3, "input_name": "u", "output_name": "y"}),
        )
        .unwrap();
        let mut b = Bufs::of(&inst);
        b.inputs.copy_from_slice(&[1.0, -0.5, 4.0]);
        inst.derivatives(b.at(0.0)).unwrap();
        assert_eq!(b.outputs, vec![-2.0, 1.0, -8.0]);
    }

    #[test]
    fn parameter_errors_name_the_parameter() {
        let e = create("exponential", serde_json::json!({"rate": 1.0, "rat": 2.0}))
            .err()
            .unwrap();
        assert_eq!(e.kind, ErrorKind::Parameter);
        assert!(e.message.contains("unknown field `rat`"), "{e}");
        let e = create("gain", serde_json::json!({"size": 0}))
            .err()
            .unwrap();
        assert!(e.message.contains("`size`"), "{e}");
        let e = create("constant", serde_json::json!({"value": [], "name": "a"}))
            .err()
            .unwrap();
        assert!(e.message.contains("`value`"), "{e}");
        let e = create(
            "exponential",
            serde_json::json!({"rate": 1.0, "output_name": "a.b"}),
        )
        .err()
        .unwrap();
        assert!(e.message.contains("`output_name`"), "{e}");
    }

    #[test]
    fn domain_above_returns_a_domain_error_above_the_bound() {
        let inst = create("domain_above", serde_json::json!({"bound": 1.0})).unwrap();
        let mut b = Bufs::of(&inst);
        b.inputs[0] = 0.25;
        inst.derivatives(b.at(0.0)).unwrap();
        assert_eq!(b.outputs, vec![0.75]);
        b.inputs[0] = 1.5;
        let e = inst.derivatives(b.at(0.0)).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Domain);
        assert!(e.message.contains("1.5"), "{e}");
        b.inputs[0] = f64::NAN;
        assert_eq!(
            inst.derivatives(b.at(0.0)).unwrap_err().kind,
            ErrorKind::Domain
        );
    }

    #[test]
    fn panic_after_panics_at_its_time_and_is_then_poisoned() {
        let inst = create("panic_after", serde_json::json!({"time": 1.0})).unwrap();
        let mut b = Bufs::of(&inst);
        inst.derivatives(b.at(0.5)).unwrap();
        assert_eq!(b.derivatives, vec![1.0]);
        let e = inst.derivatives(b.at(1.0)).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Panicked);
        assert!(e.message.contains("deliberate panic"), "{e}");
        let e = inst.derivatives(b.at(0.5)).unwrap_err();
        assert!(e.message.contains("poisoned"), "{e}");
    }

    #[test]
    fn nan_after_turns_nan_at_its_time_or_latched_at_an_accepted_step() {
        let inst = create("nan_after", serde_json::json!({"time": 1.0, "value": 2.0})).unwrap();
        let mut b = Bufs::of(&inst);
        inst.derivatives(b.at(0.999)).unwrap();
        assert_eq!(b.outputs, vec![2.0]);
        inst.derivatives(b.at(1.0)).unwrap();
        assert!(b.outputs[0].is_nan());

        let mut inst =
            create("nan_after", serde_json::json!({"time": 1.0, "latch": true})).unwrap();
        let mut b = Bufs::of(&inst);
        // A trial stage beyond `time` stays finite until a step is accepted there.
        inst.derivatives(b.at(5.0)).unwrap();
        assert_eq!(b.outputs, vec![1.0]);
        inst.step_accepted(b.at(0.5)).unwrap();
        inst.derivatives(b.at(0.6)).unwrap();
        assert_eq!(b.outputs, vec![1.0]);
        inst.step_accepted(b.at(1.0)).unwrap();
        inst.derivatives(b.at(1.0)).unwrap();
        assert!(b.outputs[0].is_nan());
    }
}
