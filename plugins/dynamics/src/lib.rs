//! rts dynamics models.
//!
//! The pure equations live in [`attitude`] (rotation helpers, 2-3-1 and 3-2-1 Euler angles),
//! [`euler231_eom`] (the paper's 12-state equations) and [`quaternion_eom`] (the quaternion
//! 6-DOF equations: Cartesian ECI position and velocity, attitude quaternion); the model kinds
//! [`six_dof_euler231`] (`six_dof_euler231`) and [`six_dof_quaternion`] (`six_dof_quaternion`,
//! a drop-in replacement without the 2-3-1 and pole singularities) wrap them, exported by
//! [`LIBRARY`] (library name `dynamics`). The launch kinds [`rail_launch`] (`rail_launch`: one
//! degree of freedom along a rail, event `exit`) and [`pad_launch`] (`pad_launch`: at rest until
//! the event `liftoff`) write the same kinematic ports and hand their state over to a 6-DOF kind
//! through its initial inputs.
//!
//! What the kinds share lives once, in private modules: `common` (row-major matrices,
//! parameter checks, the geodetic position, the host Earth inputs), `initial_conditions` (the
//! 6-DOF kinds' parameters, geodetic initial conditions and initial inputs), `six_dof_ports`
//! (their common ports) and `launch_site` (the launch kinds' site, kinematic outputs and
//! stage-1 inputs); `test_harness` drives any kind in the unit tests.

pub mod attitude;
mod common;
pub mod euler231_eom;
mod initial_conditions;
mod launch_site;
pub mod pad_launch;
pub mod quaternion_eom;
pub mod rail_launch;
pub mod six_dof_euler231;
mod six_dof_ports;
pub mod six_dof_quaternion;
#[cfg(test)]
mod test_harness;

use rts_plugin_api::Library;

/// The `dynamics` plugin library: kinds `six_dof_euler231`, `six_dof_quaternion`, `rail_launch`
/// and `pad_launch`.
pub static LIBRARY: Library = Library {
    name: "dynamics",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[
        six_dof_euler231::KIND,
        six_dof_quaternion::KIND,
        rail_launch::KIND,
        pad_launch::KIND,
    ],
};
