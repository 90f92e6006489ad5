//! The host's side of a model instance, whether it lives in a dynamic library or is linked
//! statically: both are driven through the same [`Instance`] trait and the same buffers.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::decl::{Declaration, Declarer};
use crate::error::{ErrorKind, ModelError};
use crate::ffi::HotCall;
use crate::io::{Buffers, Io, IoMut};
use crate::model::{CreateContext, Library, Model};

/// The result of the hot `derivatives` call ([`HotCall::call`]): the error boxed, so that the
/// result is one pointer-sized word, returned in a register through every layer of the call
/// chain. (A `Result<(), ModelError>` is four words returned through memory, and each layer
/// copied it with 16-byte loads of the layer below's 8-byte stores: a store-forwarding stall
/// of some ten cycles per copy, several per call.)
pub type CallResult = Result<(), Box<ModelError>>;

/// A created model instance as the host drives it.
pub trait Instance: Send {
    /// The ports it declared.
    fn declaration(&self) -> &Declaration;
    /// See [`Model::initialise`].
    fn initialise(&mut self, b: Buffers<'_>) -> Result<(), ModelError>;
    /// See [`Model::derivatives`]: buffers shorter than the declared lengths are refused
    /// (a model error) before the model sees them.
    fn derivatives(&self, b: Buffers<'_>) -> Result<(), ModelError> {
        check_lengths(&b, self.buffer_lengths())?;
        // SAFETY: the buffers hold the declared lengths (checked), live for the call; the
        // writable ones are distinct `&mut` slices, so disjoint from each other and the
        // inputs; the instance is alive and borrowed for the call.
        unsafe {
            self.hot_call().call(
                b.time,
                b.stage,
                b.inputs.as_ptr(),
                b.states.as_mut_ptr(),
                b.outputs.as_mut_ptr(),
                b.derivatives.as_mut_ptr(),
            )
        }
        .map_err(|e| *e)
    }
    /// The declared lengths `[inputs, states, outputs]` of its buffers.
    fn buffer_lengths(&self) -> [usize; 3];
    /// [`Instance::derivatives`] without the length check, as a bare function and object
    /// pointer ([`HotCall::call`]), valid while the instance lives and does not move (an
    /// instance in a `Box` does not): the host's hot call, made without this trait.
    fn hot_call(&self) -> HotCall;
    /// See [`Model::discrete_update`].
    fn discrete_update(&mut self, b: Buffers<'_>) -> Result<(), ModelError>;
    /// See [`Model::step_accepted`].
    fn step_accepted(&mut self, b: Buffers<'_>) -> Result<(), ModelError>;
    /// See [`Model::on_event`].
    fn on_event(&mut self, event: &str, b: Buffers<'_>) -> Result<(), ModelError>;
}

/// A model behind a panic guard: a panic becomes a [`ErrorKind::Panicked`] error and poisons
/// the instance, so that every later call fails too.
pub struct Guarded {
    model: Box<dyn Model>,
    poisoned: AtomicBool,
}

/// A panic's message, with where it panicked when the hook saw it.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let text = if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    };
    match crate::panic_hook::take_location() {
        Some(loc) => format!("{text} (at {loc})"),
        None => text,
    }
}

impl Guarded {
    /// Guard `model`.
    pub fn new(model: Box<dyn Model>) -> Self {
        crate::panic_hook::install();
        Guarded {
            model,
            poisoned: AtomicBool::new(false),
        }
    }

    /// See [`Model::initialise`].
    pub fn initialise(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        let model = &mut self.model;
        guard(&self.poisoned, "initialise", || {
            model.initialise(&mut IoMut::new(b))
        })
    }

    /// See [`Model::derivatives`].
    pub fn derivatives(&self, b: Buffers<'_>) -> Result<(), ModelError> {
        let mut io = Io::new(b);
        let io = &mut io;
        guard(&self.poisoned, "derivatives", || self.model.derivatives(io))
    }

    /// [`Guarded::derivatives`] on a view made by the caller: the hot call of every
    /// evaluation, the same for statically and dynamically linked models (the model gets the
    /// host's frame as its [`Io`], [`crate::ffi::FfiFrame`]). With `in_library` (a plugin
    /// library's model) the call is not marked as model code: every panic there is one.
    #[inline(always)]
    pub(crate) fn derivatives_io(&self, in_library: bool, io: &mut Io<'_>) -> CallResult {
        guard_call(&self.poisoned, "derivatives", in_library, || {
            self.model.derivatives(io)
        })
    }

    /// See [`Model::discrete_update`].
    pub fn discrete_update(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        let model = &mut self.model;
        guard(&self.poisoned, "discrete_update", || {
            model.discrete_update(&mut IoMut::new(b))
        })
    }

    /// See [`Model::step_accepted`].
    pub fn step_accepted(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        let model = &mut self.model;
        guard(&self.poisoned, "step_accepted", || {
            model.step_accepted(&Io::new(b))
        })
    }

    /// See [`Model::on_event`].
    pub fn on_event(&mut self, event: &str, b: Buffers<'_>) -> Result<(), ModelError> {
        let model = &mut self.model;
        guard(&self.poisoned, "on_event", || {
            model.on_event(event, &mut IoMut::new(b))
        })
    }
}

/// The declared lengths `[inputs, states, outputs]` of a model's buffers.
pub(crate) fn buffer_lengths(decl: &Declaration) -> [usize; 3] {
    [
        decl.len_of(&crate::decl::INPUT_ROLES),
        decl.len_of(&crate::decl::STATE_ROLES),
        decl.len_of(&crate::decl::OUTPUT_ROLES),
    ]
}

/// A model error unless the buffers of a call hold at least the declared `lengths` (see
/// [`buffer_lengths`]; the derivatives the states' length): the model sees that many.
pub(crate) fn check_lengths(b: &Buffers<'_>, lengths: [usize; 3]) -> Result<(), ModelError> {
    let [n_inputs, n_states, n_outputs] = lengths;
    if b.inputs.len() >= n_inputs
        && b.states.len() >= n_states
        && b.outputs.len() >= n_outputs
        && b.derivatives.len() >= n_states
    {
        return Ok(());
    }
    Err(ModelError::model(format!(
        "host buffers of {} inputs, {} states, {} outputs and {} derivatives for a model \
         declaring {n_inputs}, {n_states}, {n_outputs} and {n_states}",
        b.inputs.len(),
        b.states.len(),
        b.outputs.len(),
        b.derivatives.len()
    )))
}

fn guard(
    poisoned: &AtomicBool,
    what: &str,
    f: impl FnOnce() -> Result<(), ModelError>,
) -> Result<(), ModelError> {
    guard_call(poisoned, what, false, f).map_err(|e| *e)
}

/// Run model code `f` behind the panic guard of an instance: a poisoned instance is not
/// called, a panic poisons it. The model's result is reduced to a [`CallResult`] right
/// where the model returns it. `in_library`: `f` runs in a plugin library, whose every panic
/// is a model's ([`crate::panic_hook::in_model`] is not needed).
#[inline]
fn guard_call(
    poisoned: &AtomicBool,
    what: &str,
    in_library: bool,
    f: impl FnOnce() -> Result<(), ModelError>,
) -> CallResult {
    if poisoned.load(Ordering::Relaxed) {
        return Err(poisoned_error(what));
    }
    let guarded = || catch_unwind(AssertUnwindSafe(|| f().map_err(boxed)));
    let r = if in_library {
        guarded()
    } else {
        crate::panic_hook::in_model(guarded)
    };
    match r {
        Ok(r) => r,
        Err(payload) => {
            poisoned.store(true, Ordering::Relaxed);
            Err(panicked_error(what, payload))
        }
    }
}

/// A model's error as a [`CallResult`]'s (out of the hot call's line).
#[cold]
#[inline(never)]
fn boxed(e: ModelError) -> Box<ModelError> {
    Box::new(e)
}

/// The error of a call to a poisoned instance.
#[cold]
#[inline(never)]
fn poisoned_error(what: &str) -> Box<ModelError> {
    Box::new(ModelError::new(
        ErrorKind::Panicked,
        format!("instance poisoned by an earlier panic; {what} not called"),
    ))
}

/// The error of a panic in a model call.
#[cold]
#[inline(never)]
fn panicked_error(what: &str, payload: Box<dyn std::any::Any + Send>) -> Box<ModelError> {
    Box::new(ModelError::new(
        ErrorKind::Panicked,
        format!("panicked in {what}: {}", panic_message(payload.as_ref())),
    ))
}

/// Create an instance of `ctx.kind` from `library`, catching a panic in the constructor.
pub fn create_guarded(
    library: &Library,
    ctx: &CreateContext<'_>,
) -> Result<(Guarded, Declaration), ModelError> {
    crate::panic_hook::install();
    let kind = library.kind(ctx.kind).ok_or_else(|| {
        ModelError::model(format!(
            "library `{}` has no model kind `{}`",
            library.name, ctx.kind
        ))
    })?;
    let built = crate::panic_hook::in_model(|| {
        catch_unwind(AssertUnwindSafe(|| {
            let mut declarer = Declarer::new();
            let model = (kind.create)(ctx, &mut declarer)?;
            Ok::<_, ModelError>((model, declarer.finish()?))
        }))
    });
    match built {
        Ok(Ok((model, decl))) => Ok((Guarded::new(model), decl)),
        Ok(Err(e)) => Err(e),
        Err(payload) => Err(ModelError::new(
            ErrorKind::Panicked,
            format!(
                "panicked while creating: {}",
                panic_message(payload.as_ref())
            ),
        )),
    }
}

/// A model linked into the host binary, driven exactly like a plugin's.
pub struct StaticInstance {
    guarded: Guarded,
    declaration: Declaration,
    lengths: [usize; 3],
}

impl StaticInstance {
    /// Create an instance of `ctx.kind` from a statically linked `library`.
    pub fn create(library: &Library, ctx: &CreateContext<'_>) -> Result<Self, ModelError> {
        let (guarded, declaration) = create_guarded(library, ctx)?;
        Ok(StaticInstance {
            guarded,
            lengths: buffer_lengths(&declaration),
            declaration,
        })
    }
}

impl crate::ffi::HotTarget for StaticInstance {
    const IN_LIBRARY: bool = false;
    fn guarded(&self) -> &Guarded {
        &self.guarded
    }
}

impl Instance for StaticInstance {
    fn declaration(&self) -> &Declaration {
        &self.declaration
    }
    fn initialise(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        self.guarded.initialise(b)
    }
    fn buffer_lengths(&self) -> [usize; 3] {
        self.lengths
    }
    fn hot_call(&self) -> HotCall {
        HotCall::of_static(self)
    }
    fn discrete_update(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        self.guarded.discrete_update(b)
    }
    fn step_accepted(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        self.guarded.step_accepted(b)
    }
    fn on_event(&mut self, event: &str, b: Buffers<'_>) -> Result<(), ModelError> {
        self.guarded.on_event(event, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_shorter_than_declared_are_refused_before_the_model_sees_them() {
        let inputs = [0.0; 3];
        let (mut states, mut outputs, mut derivatives) = ([0.0; 2], [0.0; 4], [0.0; 2]);
        let b = Buffers {
            time: 0.0,
            stage: 0,
            inputs: &inputs,
            states: &mut states,
            outputs: &mut outputs,
            derivatives: &mut derivatives,
        };
        assert!(check_lengths(&b, [3, 2, 4]).is_ok());
        // Longer buffers are fine: the model sees the declared lengths.
        assert!(check_lengths(&b, [2, 1, 3]).is_ok());
        for declared in [[4, 2, 4], [3, 3, 4], [3, 2, 5]] {
            let e = check_lengths(&b, declared).unwrap_err();
            assert_eq!(e.kind, ErrorKind::Model, "{declared:?}");
        }
    }
}
