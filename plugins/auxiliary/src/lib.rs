//! rts auxiliary models.
//!
//! [`standard_outputs`]: the kind `standard_outputs` (geodetic position, NED velocity, 3-2-1
//! Euler angles and body rates, optionally the NESC check-case columns), exported by
//! [`LIBRARY`] (library name `auxiliary`).

pub mod standard_outputs;

use rts_plugin_api::Library;

/// The `auxiliary` plugin library: kind `standard_outputs`.
pub static LIBRARY: Library = Library {
    name: "auxiliary",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[standard_outputs::KIND],
};
