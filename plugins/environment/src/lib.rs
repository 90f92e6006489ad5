//! rts environment models.
//!
//! The pure math ([`us76`], [`geodesy`], [`gravity`]) and the model kinds built on it:
//! `wgs84_j2` and `spherical_earth` ([`earth`]), `us76` ([`atmosphere`]) and `wind_profile` and
//! `still_air` ([`wind`]), and the test-only `flat_earth` ([`flat_earth`]), exported as the
//! library `environment`.

pub mod atmosphere;
pub mod earth;
pub mod flat_earth;
pub mod geodesy;
pub mod gravity;
pub mod us76;
pub mod wind;

use rts_plugin_api::Library;

/// The `environment` plugin library: Earth models, the standard atmosphere and wind.
pub static LIBRARY: Library = Library {
    name: "environment",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[
        earth::WGS84_J2,
        earth::SPHERICAL_EARTH,
        atmosphere::US76,
        wind::WIND_PROFILE,
        wind::STILL_AIR,
        flat_earth::FLAT_EARTH,
    ],
};

#[cfg(test)]
mod tests {
    use super::*;

    /// What `rts plugins` does: create every kind from its example parameters.
    #[test]
    fn every_kind_creates_from_its_example_params() {
        for kind in LIBRARY.kinds {
            let params: serde_json::Value = serde_json::from_str(kind.example_params).unwrap();
            rts_plugin_api::testing::create(&LIBRARY, kind.name, params.clone()).unwrap();
        }
    }
}
