//! The safe interface plugin authors implement.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::decl::Declarer;
use crate::error::ModelError;
use crate::io::{Io, IoMut};

/// A model instance: one flight-model entry of some kind.
///
/// The host integrates the states the model declared. `derivatives` takes `&self` because it
/// runs at trial Runge-Kutta stages that may be rejected: it must have no side effects. Mutation
/// happens only in `initialise`, `discrete_update`, `step_accepted` and `on_event`. Keep all
/// model state in `self`: plugin statics are shared by every instance and thread.
pub trait Model: Send + 'static {
    /// Before t = 0, once, after the models this one reads from have run: set initial states
    /// from inputs (e.g. geodetic initial conditions through the Earth model's a and f).
    fn initialise(&mut self, _io: &mut IoMut<'_>) -> Result<(), ModelError> {
        Ok(())
    }

    /// Compute the outputs of `io.stage()` and, in the last stage, the state derivatives.
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError>;

    /// For discrete models: update held outputs at each sample time.
    fn discrete_update(&mut self, _io: &mut IoMut<'_>) -> Result<(), ModelError> {
        Ok(())
    }

    /// After each accepted integration step, at the accepted state (counters, hysteresis
    /// flags, logging; never a continuous state). Called only on a model that declared it
    /// with [`Declarer::step_accepted`](crate::Declarer::step_accepted), which also says
    /// whether it may change the model's outputs.
    fn step_accepted(&mut self, _io: &Io<'_>) -> Result<(), ModelError> {
        Ok(())
    }

    /// When an event fires (`event` is its full name, e.g. `rail.exit` or `phase:boost`); may
    /// reset the model's states.
    fn on_event(&mut self, _event: &str, _io: &mut IoMut<'_>) -> Result<(), ModelError> {
        Ok(())
    }
}

/// Message severity for [`Logger`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Detail for debugging.
    Debug = 0,
    /// Normal information.
    Info = 1,
    /// Something the user should know.
    Warn = 2,
    /// A failure.
    Error = 3,
}

impl LogLevel {
    /// The level of a wire code (unknown codes are `Info`).
    pub fn from_code(code: u32) -> Self {
        match code {
            0 => LogLevel::Debug,
            2 => LogLevel::Warn,
            3 => LogLevel::Error,
            _ => LogLevel::Info,
        }
    }
}

/// A sink for log messages, provided by the host (each plugin library has its own std, so
/// printing from a plugin would bypass the host's logging).
pub type LogSink = Arc<dyn Fn(LogLevel, &str, &str) + Send + Sync>;

/// The host's logger, bound to one instance name.
#[derive(Clone)]
pub struct Logger {
    instance: String,
    sink: LogSink,
}

impl Logger {
    /// A logger that sends messages for `instance` to `sink`.
    pub fn new(instance: &str, sink: LogSink) -> Self {
        Logger {
            instance: instance.to_string(),
            sink,
        }
    }

    /// Log at the given level.
    pub fn log(&self, level: LogLevel, message: &str) {
        (self.sink)(level, &self.instance, message);
    }

    /// Log an informational message.
    pub fn info(&self, message: &str) {
        self.log(LogLevel::Info, message);
    }

    /// Log a warning.
    pub fn warn(&self, message: &str) {
        self.log(LogLevel::Warn, message);
    }
}

/// What the host tells a model kind when creating an instance.
pub struct CreateContext<'a> {
    /// The model kind (`us76`).
    pub kind: &'a str,
    /// The instance name in the flight model (`atm`).
    pub instance: &'a str,
    /// The body the instance belongs to (`vehicle`).
    pub body: &'a str,
    /// The instance's `params` object from the flight model (an empty object if absent).
    pub params: &'a serde_json::Value,
    /// Folder of the flight-model file: relative data-file paths in the parameters resolve
    /// against it (see [`CreateContext::resolve_path`]).
    pub base_dir: &'a Path,
    /// The host's logger for this instance.
    pub logger: Logger,
}

impl CreateContext<'_> {
    /// A data-file path from the parameters: absolute as given, relative to the flight-model
    /// file's folder otherwise.
    pub fn resolve_path(&self, path: &str) -> PathBuf {
        self.base_dir.join(path)
    }

    /// Deserialize the parameters into `T` (use `#[serde(deny_unknown_fields)]` on `T`), with
    /// an error naming the offending field, also for a value of the wrong type.
    pub fn params<T: DeserializeOwned>(&self) -> Result<T, ModelError> {
        if !self.params.is_object() {
            return Err(ModelError::parameter(format!(
                "the params of kind `{}` must be a JSON object, got {}",
                self.kind, self.params
            )));
        }
        serde_path_to_error::deserialize(self.params).map_err(|e| {
            let path = e.path().to_string();
            if path == "." {
                ModelError::parameter(e.inner().to_string())
            } else {
                ModelError::parameter(format!("parameter `{path}`: {}", e.inner()))
            }
        })
    }
}

/// Documentation of one parameter of a model kind.
#[derive(Clone, Debug, Serialize)]
pub struct ParamDoc {
    /// Key in the `params` object.
    pub name: &'static str,
    /// Unit (SI; `deg` only where the key ends in `_deg`), or `1`.
    pub unit: &'static str,
    /// What it is, and its default if it has one (`required` otherwise).
    pub doc: &'static str,
}

/// Constructor of a model kind: parse the parameters, declare the ports, return the model.
pub type CreateFn = fn(&CreateContext<'_>, &mut Declarer) -> Result<Box<dyn Model>, ModelError>;

/// One model kind a library provides.
pub struct KindInfo {
    /// Kind name used in flight models (`us76`).
    pub name: &'static str,
    /// One paragraph saying what the kind computes, in which frames.
    pub doc: &'static str,
    /// Its parameters.
    pub params: &'static [ParamDoc],
    /// A valid `params` object (JSON) with which `rts plugins` creates an instance to list
    /// its ports.
    pub example_params: &'static str,
    /// Its constructor.
    pub create: CreateFn,
}

/// A library of model kinds: the unit a plugin crate exports.
pub struct Library {
    /// Library name (`environment`); by convention the plugin file's stem.
    pub name: &'static str,
    /// Library version.
    pub version: &'static str,
    /// The kinds it provides.
    pub kinds: &'static [KindInfo],
}

impl Library {
    /// The kind called `name`.
    pub fn kind(&self, name: &str) -> Option<&KindInfo> {
        self.kinds.iter().find(|k| k.name == name)
    }
}
