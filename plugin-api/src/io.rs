//! The views a model gets of its own data during a call.
//!
//! A model sees only its gathered inputs, its states, its outputs and its state derivatives, as
//! plain slices addressed by the handles it declared. It never sees the host's slot numbers.

use crate::decl::{Input, Output, State};

/// The bit of a `derivatives` call's stage value that marks a trial call ([`Io::trial`]);
/// the stage is the value without it. Only the host sets it, and only for a model that
/// declared diagnostic outputs.
pub const TRIAL_CALL: u32 = 1 << 31;

/// The slices of one call, shared by every view.
pub struct Buffers<'a> {
    /// Simulation time, s.
    pub time: f64,
    /// The call stage being evaluated (0 for single-stage models), with [`TRIAL_CALL`] set
    /// on a trial `derivatives` call.
    pub stage: u32,
    /// Gathered input values.
    pub inputs: &'a [f64],
    /// The model's continuous states.
    pub states: &'a mut [f64],
    /// The model's outputs, contributions and event indicators.
    pub outputs: &'a mut [f64],
    /// Time derivatives of the states.
    pub derivatives: &'a mut [f64],
}

/// The view passed to `derivatives`: inputs and states read-only; outputs and derivatives
/// writable.
pub struct Io<'a> {
    time: f64,
    stage: u32,
    trial: bool,
    inputs: &'a [f64],
    states: &'a [f64],
    outputs: &'a mut [f64],
    derivatives: &'a mut [f64],
}

/// The view passed to `initialise`, `discrete_update` and `on_event`: as [`Io`], and the
/// states may be set.
pub struct IoMut<'a> {
    time: f64,
    stage: u32,
    inputs: &'a [f64],
    states: &'a mut [f64],
    outputs: &'a mut [f64],
}

#[inline]
fn range(offset: u32, size: u32) -> std::ops::Range<usize> {
    offset as usize..(offset + size) as usize
}

#[inline]
fn fixed<const N: usize>(values: &[f64]) -> [f64; N] {
    let mut out = [0.0; N];
    let n = N.min(values.len());
    out[..n].copy_from_slice(&values[..n]);
    out
}

macro_rules! reading_methods {
    () => {
        /// Simulation time, s.
        #[inline]
        pub fn time(&self) -> f64 {
            self.time
        }

        /// The call stage being evaluated.
        #[inline]
        pub fn stage(&self) -> u32 {
            self.stage
        }

        /// The values of an input.
        #[inline]
        pub fn input(&self, h: Input) -> &[f64] {
            &self.inputs[range(h.offset, h.size)]
        }

        /// The first value of an input (for scalars).
        #[inline]
        pub fn scalar(&self, h: Input) -> f64 {
            self.inputs[h.offset as usize]
        }

        /// A 3-vector input (zero-padded if the input is shorter).
        #[inline]
        pub fn vector3(&self, h: Input) -> [f64; 3] {
            let values = self.input(h);
            match values.first_chunk::<3>() {
                Some(v) => *v,
                None => fixed(values),
            }
        }

        /// A 3x3 matrix input, row-major (zero-padded if the input is shorter).
        #[inline]
        pub fn matrix3(&self, h: Input) -> [f64; 9] {
            let values = self.input(h);
            match values.first_chunk::<9>() {
                Some(v) => *v,
                None => fixed(values),
            }
        }

        /// The values of a state.
        #[inline]
        pub fn state(&self, h: State) -> &[f64] {
            &self.states[range(h.offset, h.size)]
        }

        /// The first value of a state (for scalars).
        #[inline]
        pub fn state_scalar(&self, h: State) -> f64 {
            self.states[h.offset as usize]
        }

        /// All states of the model, in declaration order.
        #[inline]
        pub fn states(&self) -> &[f64] {
            self.states
        }

        /// Write an output (or contribution, or event indicator).
        #[inline]
        pub fn set(&mut self, h: Output, values: &[f64]) {
            self.outputs[range(h.offset, h.size)].copy_from_slice(values);
        }

        /// Write a scalar output.
        #[inline]
        pub fn set_scalar(&mut self, h: Output, value: f64) {
            self.outputs[h.offset as usize] = value;
        }

        /// The current value of one of the model's own outputs.
        #[inline]
        pub fn output(&self, h: Output) -> &[f64] {
            &self.outputs[range(h.offset, h.size)]
        }
    };
}

impl<'a> Io<'a> {
    /// The view of a `derivatives` call, from its parts (see [`Buffers`]).
    #[inline]
    pub fn from_parts(
        time: f64,
        stage: u32,
        inputs: &'a [f64],
        states: &'a [f64],
        outputs: &'a mut [f64],
        derivatives: &'a mut [f64],
    ) -> Self {
        Io {
            time,
            stage: stage & !TRIAL_CALL,
            trial: stage & TRIAL_CALL != 0,
            inputs,
            states,
            outputs,
            derivatives,
        }
    }

    /// The view of a `derivatives` call.
    #[inline]
    pub fn new(b: Buffers<'a>) -> Self {
        Io::from_parts(
            b.time,
            b.stage,
            b.inputs,
            b.states,
            b.outputs,
            b.derivatives,
        )
    }

    reading_methods!();

    /// A trial call: an integrator stage whose point the host will not keep, where no model
    /// the state derivatives need reads this model's diagnostic outputs
    /// ([`crate::decl::PortSpec::diagnostic_output`]) or its breakpoint
    /// ([`crate::decl::PortRole::Breakpoint`], which the host reads at accepted points only).
    /// The model may leave those unwritten (they keep their last values); everything else it
    /// writes as always.
    #[inline]
    pub fn trial(&self) -> bool {
        self.trial
    }

    /// Write the time derivative of a state.
    #[inline]
    pub fn set_derivative(&mut self, h: State, values: &[f64]) {
        self.derivatives[range(h.offset, h.size)].copy_from_slice(values);
    }

    /// Write the time derivative of a scalar state.
    #[inline]
    pub fn set_derivative_scalar(&mut self, h: State, value: f64) {
        self.derivatives[h.offset as usize] = value;
    }

    /// All state derivatives of the model, in declaration order.
    #[inline]
    pub fn derivatives_mut(&mut self) -> &mut [f64] {
        self.derivatives
    }
}

impl<'a> IoMut<'a> {
    /// The view of an `initialise`, `discrete_update` or `on_event` call.
    #[inline]
    pub fn new(b: Buffers<'a>) -> Self {
        IoMut {
            time: b.time,
            stage: b.stage,
            inputs: b.inputs,
            states: b.states,
            outputs: b.outputs,
        }
    }

    reading_methods!();

    /// Set a state (initial conditions, resets at events).
    #[inline]
    pub fn set_state(&mut self, h: State, values: &[f64]) {
        self.states[range(h.offset, h.size)].copy_from_slice(values);
    }
}
