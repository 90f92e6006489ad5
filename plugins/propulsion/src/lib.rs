//! rts propulsion models, exported as the library `propulsion`:
//!
//! * `fixed_motor` ([`fixed_motor`]): fixed-nozzle motor with a thrust curve (table or RASP
//!   `.eng` text, [`rasp`]) at a vacuum or test-stand reference, altitude correction, mass flow
//!   from the vacuum Isp, a table or proportional to the thrust, its own propellant state,
//!   thrust point, exit and misalignment; contributions `force_body`, `moment_body`,
//!   `exhaust_tensor`; event `burnout`;
//! * `gimballed_motor` ([`gimballed_motor`]): the same motor with its thrust axis deflected by
//!   pitch and yaw commands (input `deflection_command`, rad), deflection limit, optional
//!   first-order actuator with a smooth rate limit (state or output `deflection`);
//! * `spin_motors` ([`spin_motors`]): a roll couple vs time (`moment_body`);
//! * `force_moment_table` ([`force_moment_table`]): force and moment tables vs time in body
//!   axes (`force_body`, `moment_body`).
//!
//! Every kind runs on the time since its instance was first enabled ([`common`]): a flight
//! model ignites a motor by enabling it in a phase. Several instances may be enabled at once;
//! the host sums their contributions. Tables ([`table`]) interpolate linearly and are zero after
//! their last point. The two motor kinds share their implementation ([`motor`]).

pub mod common;
pub mod fixed_motor;
pub mod force_moment_table;
pub mod gimballed_motor;
pub mod motor;
pub mod rasp;
pub mod spin_motors;
pub mod table;

use rts_plugin_api::Library;

/// The `propulsion` plugin library: motors and tabulated propulsive forces of a body.
pub static LIBRARY: Library = Library {
    name: "propulsion",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[
        fixed_motor::FIXED_MOTOR,
        gimballed_motor::GIMBALLED_MOTOR,
        spin_motors::SPIN_MOTORS,
        force_moment_table::FORCE_MOMENT_TABLE,
    ],
};

#[cfg(test)]
mod tests {
    use super::*;

    /// What `rts plugins` does: create every kind from its example parameters.
    #[test]
    fn every_kind_creates_from_its_example_params() {
        rts_plugin_api::testing::check_examples(&LIBRARY).unwrap();
        assert_eq!(LIBRARY.kinds.len(), 4);
    }

    /// Every documented parameter has a unit and a description.
    #[test]
    fn every_parameter_is_documented() {
        for kind in LIBRARY.kinds {
            assert!(!kind.doc.is_empty(), "{}", kind.name);
            for p in kind.params {
                assert!(
                    !p.unit.is_empty() && p.doc.len() > 20,
                    "{}.{}",
                    kind.name,
                    p.name
                );
            }
        }
    }
}
