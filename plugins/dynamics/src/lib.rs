//! rts dynamics models.
//!
//! The pure equations live in [`attitude`] (rotation helpers, 2-3-1 and 3-2-1 Euler angles) and
//! [`euler231_eom`] (the paper's 12-state equations); [`six_dof_euler231`] wraps them as the
//! model kind `six_dof_euler231`, exported by [`LIBRARY`] (library name `dynamics`).

pub mod attitude;
pub mod euler231_eom;
pub mod six_dof_euler231;

use rts_plugin_api::Library;

/// The `dynamics` plugin library: kind `six_dof_euler231`.
pub static LIBRARY: Library = Library {
    name: "dynamics",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[six_dof_euler231::KIND],
};
