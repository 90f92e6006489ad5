//! The interface between the rts host and its model plugins.
//!
//! Plugin authors implement [`Model`], describe their kinds in a [`Library`] static and export
//! it from a cdylib crate with [`export_library!`]. The host loads libraries with
//! [`ffi::DynLibrary`] or links them statically with [`instance::StaticInstance`]; both are
//! driven through [`instance::Instance`] with the same buffers.

pub mod alloc_count;
pub mod decl;
pub mod error;
pub mod ffi;
pub mod finite;
pub mod info;
pub mod instance;
pub mod io;
pub mod model;
mod panic_hook;
pub mod params;
pub mod search;
pub mod testing;

pub use decl::{
    Declaration, Declarer, Direction, Input, Output, PortDecl, PortRole, State, StepAccepted,
};
pub use error::{ErrorKind, ModelError};
pub use io::{Buffers, Io, IoMut, TRIAL_CALL};
pub use model::{CreateContext, KindInfo, Library, LogLevel, LogSink, Logger, Model, ParamDoc};

/// The version of this crate, which plugins and host compare at load time.
pub const API_VERSION: &str = env!("CARGO_PKG_VERSION");

/// [`API_VERSION`] NUL-terminated, for the C symbol plugins export.
#[doc(hidden)]
pub const API_VERSION_C: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
