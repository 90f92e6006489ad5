//! rts aerodynamics models, exported as the library `aerodynamics`: [`air_data`],
//! [`linear_axisymmetric`], [`coefficient_tables`], [`constant_coefficients`], the recovery
//! [`parachute`], the NESC two-stage lift/drag tables [`wind_axis_tables`] and the test kind
//! [`linear_drag`].

pub mod air_data;
pub mod coefficient_tables;
pub mod constant_coefficients;
pub mod linear_axisymmetric;
pub mod linear_drag;
pub mod mach_table;
pub mod parachute;
pub mod wind_axis_tables;

use rts_plugin_api::{Library, ModelError};

/// An input of `N` values (a 3-vector, a row-major 3x3 matrix) as an array reference into the
/// input buffer: no copy, unlike `Io::vector3` and `Io::matrix3`. The host gathers exactly the
/// declared size, so the error (a model error) cannot happen with a port declared of size `N`.
#[inline]
pub(crate) fn input_array<const N: usize>(values: &[f64]) -> Result<&[f64; N], ModelError> {
    values.try_into().map_err(|_| {
        ModelError::model(format!(
            "an input of {N} values has {} values",
            values.len()
        ))
    })
}

/// The `aerodynamics` plugin library: aerodynamic forces and moments on a body, and air data.
pub static LIBRARY: Library = Library {
    name: "aerodynamics",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[
        constant_coefficients::CONSTANT_COEFFICIENTS,
        air_data::AIR_DATA,
        linear_drag::LINEAR_DRAG,
        linear_axisymmetric::LINEAR_AXISYMMETRIC,
        coefficient_tables::COEFFICIENT_TABLES,
        parachute::PARACHUTE,
        wind_axis_tables::WIND_AXIS_TABLES,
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

    /// `input_array` views a slice of the right length in place and refuses any other.
    #[test]
    fn input_array_views_in_place_and_checks_the_length() {
        let v = [1.0, -2.0, 3.5];
        let a = input_array::<3>(&v).unwrap();
        assert_eq!(a, &v);
        assert!(std::ptr::eq(a.as_ptr(), v.as_ptr()));
        let e = input_array::<9>(&v).unwrap_err();
        assert!(e.message.contains("9 values has 3"), "{e}");
    }
}
