//! The host's side of a model instance, whether it lives in a dynamic library or is linked
//! statically: both are driven through the same [`Instance`] trait and the same buffers.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::decl::{Declaration, Declarer};
use crate::error::{ErrorKind, ModelError};
use crate::io::{Buffers, Io, IoMut};
use crate::model::{CreateContext, Library, Model};

/// A created model instance as the host drives it.
pub trait Instance: Send {
    /// The ports it declared.
    fn declaration(&self) -> &Declaration;
    /// See [`Model::initialise`].
    fn initialise(&mut self, b: Buffers<'_>) -> Result<(), ModelError>;
    /// See [`Model::derivatives`].
    fn derivatives(&self, b: Buffers<'_>) -> Result<(), ModelError>;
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

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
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
        guard(&self.poisoned, "derivatives", || {
            self.model.derivatives(&mut Io::new(b))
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

fn guard(
    poisoned: &AtomicBool,
    what: &str,
    f: impl FnOnce() -> Result<(), ModelError>,
) -> Result<(), ModelError> {
    if poisoned.load(Ordering::Relaxed) {
        return Err(ModelError::new(
            ErrorKind::Panicked,
            format!("instance poisoned by an earlier panic; {what} not called"),
        ));
    }
    match crate::panic_hook::in_model(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(r) => r,
        Err(payload) => {
            poisoned.store(true, Ordering::Relaxed);
            Err(ModelError::new(
                ErrorKind::Panicked,
                format!("panicked in {what}: {}", panic_message(payload.as_ref())),
            ))
        }
    }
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
}

impl StaticInstance {
    /// Create an instance of `ctx.kind` from a statically linked `library`.
    pub fn create(library: &Library, ctx: &CreateContext<'_>) -> Result<Self, ModelError> {
        let (guarded, declaration) = create_guarded(library, ctx)?;
        Ok(StaticInstance {
            guarded,
            declaration,
        })
    }
}

impl Instance for StaticInstance {
    fn declaration(&self) -> &Declaration {
        &self.declaration
    }
    fn initialise(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        self.guarded.initialise(b)
    }
    fn derivatives(&self, b: Buffers<'_>) -> Result<(), ModelError> {
        self.guarded.derivatives(b)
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
