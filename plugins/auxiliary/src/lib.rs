//! rts auxiliary models.
//!
//! [`standard_outputs`]: the kind `standard_outputs` (geodetic position, NED velocity, 3-2-1
//! Euler angles and body rates, optionally the NESC check-case columns), exported by
//! [`LIBRARY`] (library name `auxiliary`).
//!
//! [`orbital_elements`]: the kind `orbital_elements` (classical elements of the ECI state, apogee
//! and perigee altitudes).
//!
//! [`impact_point`]: the kinds `launch_range` (geodesic ground range and azimuth from the launch
//! point, Karney's method via [`geodesic`]) and `instantaneous_impact_point` (drag-free Kepler
//! impact point on the rotating ellipsoid).

pub mod geodesic;
pub mod impact_point;
pub mod orbital_elements;
pub mod standard_outputs;

use rts_plugin_api::Library;

/// The `auxiliary` plugin library: kinds `standard_outputs`, `orbital_elements`, `launch_range`
/// and `instantaneous_impact_point`.
pub static LIBRARY: Library = Library {
    name: "auxiliary",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[
        standard_outputs::KIND,
        orbital_elements::KIND,
        impact_point::LAUNCH_RANGE_KIND,
        impact_point::IIP_KIND,
    ],
};
