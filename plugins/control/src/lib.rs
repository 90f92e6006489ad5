//! rts control models, exported as the library `control`:
//!
//! * `pid_attitude` ([`pid_attitude`]): PID attitude control of roll, pitch and yaw,
//!   continuous (integral as a state) or discrete (sample period, outputs held), following a
//!   3-2-1 reference attitude table vs time in the local NED frame or an inertial launch frame;
//!   the error is the body-axis rotation vector between the actual and the reference attitude
//!   ([`rotation`]), not a difference of Euler angles; output limits with anti-windup; outputs
//!   the deflection commands of a `gimballed_motor` (library `propulsion`) and a roll-moment
//!   command.
//!
//! The reference programme is a linear table ([`reference`]) against the time since the
//! controller was first enabled.

pub mod pid_attitude;
pub mod reference;
pub mod rotation;

#[cfg(test)]
mod closed_loop_tests;

use rts_plugin_api::Library;

/// The `control` plugin library: kind `pid_attitude`.
pub static LIBRARY: Library = Library {
    name: "control",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[pid_attitude::PID_ATTITUDE],
};

#[cfg(test)]
mod tests {
    use super::*;

    /// What `rts plugins` does: create every kind from its example parameters.
    #[test]
    fn every_kind_creates_from_its_example_params() {
        rts_plugin_api::testing::check_examples(&LIBRARY).unwrap();
        assert_eq!(LIBRARY.kinds.len(), 1);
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
