//! The views a model gets of its own data during a call.
//!
//! A model sees only its gathered inputs, its states, its outputs and its state derivatives, as
//! plain slices addressed by the handles it declared. It never sees the host's slot numbers.

use std::marker::PhantomData;

use crate::decl::{Input, Output, State};
use crate::ffi::FfiFrame;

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
/// writable. Its data is an [`FfiFrame`], the frame the host lays out for the call and the
/// library's hot entry hands to the model as it is.
#[repr(transparent)]
pub struct Io<'a> {
    frame: FfiFrame,
    _buffers: PhantomData<&'a mut [f64]>,
}

// SAFETY: an `Io` is its slices (`&[f64]` and `&mut [f64]`, which are `Send` and `Sync`) held
// as pointers and lengths.
unsafe impl Send for Io<'_> {}
// SAFETY: as for `Send`; a shared `Io` only reads.
unsafe impl Sync for Io<'_> {}

/// The view passed to `initialise`, `discrete_update` and `on_event`: as [`Io`], and the
/// states may be set.
pub struct IoMut<'a> {
    time: f64,
    stage: u32,
    inputs: &'a [f64],
    states: &'a mut [f64],
    outputs: &'a mut [f64],
}

/// The positions of a port of `size` values from `offset` (summed as `usize`: the sum of two
/// `u32` cannot wrap, so a slice by it checks its end only).
#[inline(always)]
fn range(offset: u32, size: u32) -> std::ops::Range<usize> {
    offset as usize..offset as usize + size as usize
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
        /// The values of an input.
        #[inline]
        pub fn input(&self, h: Input) -> &[f64] {
            &self.inputs()[range(h.offset, h.size)]
        }

        /// The first value of an input (for scalars).
        #[inline]
        pub fn scalar(&self, h: Input) -> f64 {
            self.inputs()[h.offset as usize]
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
            &self.states()[range(h.offset, h.size)]
        }

        /// The first value of a state (for scalars).
        #[inline]
        pub fn state_scalar(&self, h: State) -> f64 {
            self.states()[h.offset as usize]
        }

        /// Write an output (or contribution, or event indicator).
        #[inline(always)]
        pub fn set(&mut self, h: Output, values: &[f64]) {
            self.outputs_mut()[range(h.offset, h.size)].copy_from_slice(values);
        }

        /// Write a scalar output.
        #[inline]
        pub fn set_scalar(&mut self, h: Output, value: f64) {
            self.outputs_mut()[h.offset as usize] = value;
        }

        /// The current value of one of the model's own outputs.
        #[inline]
        pub fn output(&self, h: Output) -> &[f64] {
            &self.outputs()[range(h.offset, h.size)]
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
            frame: FfiFrame {
                time,
                stage,
                inputs: inputs.as_ptr(),
                n_inputs: inputs.len(),
                states: states.as_ptr(),
                n_states: states.len(),
                outputs: outputs.as_mut_ptr(),
                n_outputs: outputs.len(),
                derivatives: derivatives.as_mut_ptr(),
                n_derivatives: derivatives.len(),
            },
            _buffers: PhantomData,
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

    /// The view a frame is.
    ///
    /// # Safety
    ///
    /// Each pointer of `frame` is non-null, aligned and addresses its length of initialised
    /// values, valid for `'a`; the writable ones (outputs, derivatives) are disjoint from each
    /// other and from the read-only ones, and nothing else writes any of them, or reads the
    /// writable ones, during `'a`.
    #[inline(always)]
    pub(crate) unsafe fn from_frame<'f>(frame: &'f mut FfiFrame) -> &'f mut Io<'a> {
        // SAFETY: `Io` is a transparent `FfiFrame`; the rest is the caller's contract.
        unsafe { &mut *(frame as *mut FfiFrame as *mut Io<'a>) }
    }

    /// Simulation time, s.
    #[inline]
    pub fn time(&self) -> f64 {
        self.frame.time
    }

    /// The call stage being evaluated (without [`TRIAL_CALL`]: see [`Io::trial`]).
    #[inline]
    pub fn stage(&self) -> u32 {
        self.frame.stage & !TRIAL_CALL
    }

    #[inline]
    pub(crate) fn inputs(&self) -> &[f64] {
        // SAFETY: made from a slice, or a frame of the host's contract (`from_frame`).
        unsafe { std::slice::from_raw_parts(self.frame.inputs, self.frame.n_inputs) }
    }

    /// All states of the model, in declaration order.
    #[inline]
    pub fn states(&self) -> &[f64] {
        // SAFETY: as `inputs`.
        unsafe { std::slice::from_raw_parts(self.frame.states, self.frame.n_states) }
    }

    #[inline]
    pub(crate) fn outputs(&self) -> &[f64] {
        // SAFETY: as `inputs`.
        unsafe { std::slice::from_raw_parts(self.frame.outputs, self.frame.n_outputs) }
    }

    #[inline]
    pub(crate) fn outputs_mut(&mut self) -> &mut [f64] {
        // SAFETY: as `inputs`; borrowed mutably through `self`, the only way to them.
        unsafe { std::slice::from_raw_parts_mut(self.frame.outputs, self.frame.n_outputs) }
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
        self.frame.stage & TRIAL_CALL != 0
    }

    /// Write the time derivative of a state.
    #[inline]
    pub fn set_derivative(&mut self, h: State, values: &[f64]) {
        self.derivatives_mut()[range(h.offset, h.size)].copy_from_slice(values);
    }

    /// Write the time derivative of a scalar state.
    #[inline]
    pub fn set_derivative_scalar(&mut self, h: State, value: f64) {
        self.derivatives_mut()[h.offset as usize] = value;
    }

    /// All state derivatives of the model, in declaration order.
    #[inline]
    pub fn derivatives_mut(&mut self) -> &mut [f64] {
        // SAFETY: as `outputs_mut`.
        unsafe { std::slice::from_raw_parts_mut(self.frame.derivatives, self.frame.n_derivatives) }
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

    #[inline]
    fn inputs(&self) -> &[f64] {
        self.inputs
    }

    /// All states of the model, in declaration order.
    #[inline]
    pub fn states(&self) -> &[f64] {
        self.states
    }

    #[inline]
    fn outputs(&self) -> &[f64] {
        self.outputs
    }

    #[inline]
    fn outputs_mut(&mut self) -> &mut [f64] {
        self.outputs
    }

    reading_methods!();

    /// Set a state (initial conditions, resets at events).
    #[inline]
    pub fn set_state(&mut self, h: State, values: &[f64]) {
        self.states[range(h.offset, h.size)].copy_from_slice(values);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::panic::{catch_unwind, AssertUnwindSafe};

    #[test]
    fn a_handle_past_its_buffer_panics_even_where_its_end_would_wrap() {
        let inputs = [1.0, 2.0, 3.0, 4.0];
        let (mut outputs, mut derivatives) = ([0.0; 3], [0.0; 1]);
        let mut io = Io::from_parts(0.0, 0, &inputs, &[5.0], &mut outputs, &mut derivatives);
        assert_eq!(io.input(Input { offset: 1, size: 3 }), &[2.0, 3.0, 4.0]);
        assert_eq!(io.vector3(Input { offset: 3, size: 1 }), [4.0, 0.0, 0.0]);
        io.set(Output { offset: 1, size: 2 }, &[7.0, 8.0]);
        assert_eq!(io.output(Output { offset: 0, size: 3 }), &[0.0, 7.0, 8.0]);
        // Two values past the three outputs (the sizes match the values: only the range
        // can fail), and past the four inputs; u32::MAX + 2 would wrap to 1 in u32.
        for offset in [2, u32::MAX] {
            let past = Output { offset, size: 2 };
            let r = catch_unwind(AssertUnwindSafe(|| io.set(past, &[0.0, 0.0])));
            assert!(r.is_err(), "{past:?} was written");
        }
        for (offset, size) in [(3, 2), (5, 0), (u32::MAX, 2), (1, u32::MAX)] {
            let past = Input { offset, size };
            let r = catch_unwind(AssertUnwindSafe(|| io.input(past).len()));
            assert!(r.is_err(), "{past:?} was read");
        }
        assert_eq!(io.output(Output { offset: 0, size: 3 }), &[0.0, 7.0, 8.0]);
    }
}
