//! The error a model returns to the host.

use std::fmt;

/// What went wrong, as an open set of codes that cross the plugin boundary as a `u32`.
///
/// New codes may be added; a host that does not know a code treats it as [`ErrorKind::Model`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// The model cannot compute (generic failure).
    Model,
    /// A parameter in the flight model is missing, malformed or out of range.
    Parameter,
    /// The model was evaluated outside its domain (e.g. an altitude below the atmosphere table).
    /// At a trial integration stage the host rejects the step and retries with a smaller one.
    Domain,
    /// The model panicked; the instance is poisoned and every later call fails.
    Panicked,
    /// The host asked for something this model does not implement.
    Unsupported,
    /// A code this version of the API does not know.
    Other(u32),
}

impl ErrorKind {
    /// The wire code of this kind.
    pub fn code(self) -> u32 {
        match self {
            ErrorKind::Model => 1,
            ErrorKind::Parameter => 2,
            ErrorKind::Domain => 3,
            ErrorKind::Panicked => 4,
            ErrorKind::Unsupported => 5,
            ErrorKind::Other(c) => c,
        }
    }

    /// The kind of a wire code.
    pub fn from_code(code: u32) -> Self {
        match code {
            1 => ErrorKind::Model,
            2 => ErrorKind::Parameter,
            3 => ErrorKind::Domain,
            4 => ErrorKind::Panicked,
            5 => ErrorKind::Unsupported,
            c => ErrorKind::Other(c),
        }
    }
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorKind::Model => f.write_str("model error"),
            ErrorKind::Parameter => f.write_str("parameter error"),
            ErrorKind::Domain => f.write_str("outside the model's domain"),
            ErrorKind::Panicked => f.write_str("model panicked"),
            ErrorKind::Unsupported => f.write_str("unsupported"),
            ErrorKind::Other(c) => write!(f, "error code {c}"),
        }
    }
}

/// An error returned by a model: a kind and a one-line message.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{kind}: {message}")]
pub struct ModelError {
    /// What class of failure this is.
    pub kind: ErrorKind,
    /// One line saying what failed, naming the parameter, port or value involved.
    pub message: String,
}

impl ModelError {
    /// An error of the given kind.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        ModelError {
            kind,
            message: message.into(),
        }
    }

    /// A generic model failure.
    pub fn model(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Model, message)
    }

    /// A bad parameter.
    pub fn parameter(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Parameter, message)
    }

    /// An evaluation outside the model's domain (retryable at trial stages).
    pub fn domain(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Domain, message)
    }
}
