//! Test-only Earth model `flat_earth`: a flat, non-rotating ground with uniform gravitation,
//! for closed-form checks of the Cartesian dynamics (`six_dof_quaternion`).
//!
//! # Frame
//! The "ecef" frame of a flight model flown with `flat_earth` is a flat-Earth frame fixed to
//! the ground, right-handed, with its origin on the ground plane z = 0:
//!
//! | axis | direction |
//! | --- | --- |
//! | x | north |
//! | y | west |
//! | z | up (normal to the ground plane) |
//!
//! so that the local NED axes are the same at every point: `v_ned = (x, -y, -z)`, i.e.
//! `dcm_ned_from_ecef = diag(1, -1, -1)` (constant). With `sim.earth_rotation_rate` = 0 the
//! Cartesian dynamics' ECI frame coincides with this frame at all times (ECI = ECEF at t = 0,
//! and the Earth does not turn).
//!
//! # Outputs (the port names of the Earth kinds `wgs84_j2` and `spherical_earth`)
//! * `gravitation_ecef` = (0, 0, -g), uniform, with g = parameter `gravity` (m/s^2, >= 0;
//!   0 gives a gravity-free space);
//! * `geodetic_altitude` = z, the height above the ground plane (negative below it: no
//!   domain limit, the plane is only a reference);
//! * `geodetic_latitude` = 0 and `longitude` = 0: a flat Earth has no geographic coordinates,
//!   and these constants keep the readers of the Earth kinds' ports working (the NED axes they
//!   imply are not used: `dcm_ned_from_ecef` is the flat frame's);
//! * `dcm_ned_from_ecef` = diag(1, -1, -1), row-major, `v_ned = C v_ecef`.
//!
//! # Earth constants
//! The model reads `sim.earth_rotation_rate` and refuses, in `initialise`, a flight model
//! whose rotation rate is not 0 (a flat Earth does not rotate: a rotating frame would add
//! Coriolis and centrifugal terms the closed forms leave out). The other constants (a, f, GM,
//! J2) must still be stated in the flight model but play no part here. Note that the dynamics
//! convert geodetic initial-condition parameters on the ellipsoid of a and f, which is not
//! this frame: start the dynamics with `initial_state: "inputs"` (a position, velocity,
//! attitude and rate in this frame, e.g. from testkit `constant` models).

use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc,
};

const KIND: &str = "flat_earth";

const PARAMS: &[ParamDoc] = &[ParamDoc {
    name: "gravity",
    unit: "m/s^2",
    doc: "magnitude g >= 0 of the uniform gravitation (0, 0, -g) of the flat frame (z up); \
          0 for none (required)",
}];

/// The kind `flat_earth`.
pub const FLAT_EARTH: KindInfo = KindInfo {
    name: KIND,
    doc: "Test-only flat, non-rotating Earth: the ecef frame is a ground-fixed frame with x \
          north, y west, z up from the ground plane z = 0 (NED = (x, -y, -z)). Outputs the \
          Earth kinds' ports: uniform gravitation_ecef (0, 0, -gravity), geodetic_altitude = \
          z, geodetic_latitude = 0 and longitude = 0 (no geographic coordinates), constant \
          dcm_ned_from_ecef = diag(1, -1, -1). Refuses sim.earth_rotation_rate != 0 in \
          initialise. Start the dynamics with initial_state \"inputs\" (their geodetic \
          parameters refer to the ellipsoid, not to this frame).",
    params: PARAMS,
    example_params: r#"{"gravity": 9.80665}"#,
    create: FlatEarth::create,
};

/// `dcm_ned_from_ecef` of the flat frame (x north, y west, z up), row-major.
pub const DCM_NED_FROM_FLAT: [f64; 9] = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0];

/// An instance of kind `flat_earth`.
pub struct FlatEarth {
    gravity: f64,
    position: Input,
    rotation_rate: Input,
    gravitation: Output,
    altitude: Output,
    latitude: Output,
    longitude: Output,
    dcm_ned: Output,
}

impl FlatEarth {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, KIND, PARAMS)?;
        let gravity: f64 = p.required("gravity")?;
        if !(gravity.is_finite() && gravity >= 0.0) {
            return Err(ModelError::parameter(format!(
                "parameter `gravity` must be a finite acceleration >= 0 in m/s^2, got {gravity}"
            )));
        }
        let position = d
            .port(
                "position_ecef",
                3,
                "m",
                "ecef",
                "position of the vehicle's centre of mass in the flat frame (x north, y west, \
                 z up from the ground plane), m",
            )
            .input();
        let rotation_rate = d.input(
            "earth_rotation_rate",
            "rad/s",
            "Earth rotation rate (host variable), rad/s; must be 0 for a flat Earth (checked \
             in initialise)",
        );
        let gravitation = d
            .port(
                "gravitation_ecef",
                3,
                "m/s^2",
                "ecef",
                "uniform gravitational acceleration (0, 0, -gravity) in the flat frame, m/s^2",
            )
            .output();
        let altitude = d
            .port(
                "geodetic_altitude",
                1,
                "m",
                "none",
                "height z above the ground plane (negative below it), m",
            )
            .output();
        let latitude = d
            .port(
                "geodetic_latitude",
                1,
                "rad",
                "none",
                "always 0 (a flat Earth has no latitude; kept for the Earth kinds' readers), rad",
            )
            .output();
        let longitude = d
            .port(
                "longitude",
                1,
                "rad",
                "none",
                "always 0 (a flat Earth has no longitude; kept for the Earth kinds' readers), \
                 rad",
            )
            .output();
        let dcm_ned = d
            .port(
                "dcm_ned_from_ecef",
                9,
                "1",
                "ned<-ecef",
                "rotation from the flat frame to NED, constant diag(1, -1, -1), row-major, \
                 v_ned = C v_ecef",
            )
            .output();
        Ok(Box::new(FlatEarth {
            gravity,
            position,
            rotation_rate,
            gravitation,
            altitude,
            latitude,
            longitude,
            dcm_ned,
        }))
    }
}

impl Model for FlatEarth {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        let omega = io.scalar(self.rotation_rate);
        if omega != 0.0 {
            return Err(ModelError::parameter(format!(
                "flat_earth needs earth_rotation_rate = 0 (a flat Earth does not rotate), got \
                 {omega} rad/s: set the flight model's earth.rotation_rate to 0"
            )));
        }
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let r = io.vector3(self.position);
        if !r.iter().all(|x| x.is_finite()) {
            return Err(ModelError::domain(
                "flat_earth: position_ecef is not finite",
            ));
        }
        io.set(self.gravitation, &[0.0, 0.0, -self.gravity]);
        io.set_scalar(self.altitude, r[2]);
        io.set_scalar(self.latitude, 0.0);
        io.set_scalar(self.longitude, 0.0);
        io.set(self.dcm_ned, &DCM_NED_FROM_FLAT);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::testing::{create, port_signature};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::json;

    /// Outputs: gravitation 0..3, altitude 3, latitude 4, longitude 5, DCM 6..15.
    const N_OUT: usize = 15;

    fn earth(g: f64) -> StaticInstance {
        create(&LIBRARY, KIND, json!({ "gravity": g })).unwrap()
    }

    fn initialise(inst: &mut StaticInstance, omega: f64) -> Result<(), ModelError> {
        inst.initialise(Buffers {
            time: 0.0,
            stage: 0,
            inputs: &[0.0, 0.0, 0.0, omega],
            states: &mut [],
            outputs: &mut [0.0; N_OUT],
            derivatives: &mut [],
        })
    }

    fn evaluate(inst: &StaticInstance, r: [f64; 3]) -> Result<[f64; N_OUT], ModelError> {
        let mut out = [f64::NAN; N_OUT];
        inst.derivatives(Buffers {
            time: 3.0,
            stage: 0,
            inputs: &[r[0], r[1], r[2], 0.0],
            states: &mut [],
            outputs: &mut out,
            derivatives: &mut [],
        })?;
        Ok(out)
    }

    /// The Earth kinds' output ports (names, sizes, units, frames, stage 0), so that every
    /// reader of an Earth model connects to a flat Earth unchanged.
    #[test]
    fn outputs_are_the_earth_kinds_ports() {
        let flat = earth(9.8);
        let round = create(&LIBRARY, "wgs84_j2", json!({})).unwrap();
        let outputs = |inst: &StaticInstance| {
            port_signature(inst)
                .into_iter()
                .filter(|p| p.1 == PortRole::Output)
                .collect::<Vec<_>>()
        };
        assert_eq!(outputs(&flat), outputs(&round));
        let inputs: Vec<_> = port_signature(&flat)
            .into_iter()
            .filter(|p| p.1 == PortRole::Input)
            .map(|p| (p.0, p.2, p.3, p.4))
            .collect();
        let s = String::from;
        assert_eq!(
            inputs,
            vec![
                (s("position_ecef"), 3, s("m"), s("ecef")),
                (s("earth_rotation_rate"), 1, s("rad/s"), s("none")),
            ]
        );
        assert!(flat.declaration().ports.iter().all(|p| !p.doc.is_empty()));
    }

    /// Uniform gravitation, altitude = z, zero latitude and longitude, and the constant DCM
    /// (exact values: nothing is computed but a copy).
    #[test]
    fn uniform_gravitation_and_altitude_z() {
        let mut inst = earth(9.80665);
        initialise(&mut inst, 0.0).unwrap();
        for r in [[0.0, 0.0, 0.0], [1.0e4, -3.0e3, 2.5e5], [-7.0, 8.0, -12.5]] {
            let out = evaluate(&inst, r).unwrap();
            assert_eq!(out[0..3], [0.0, 0.0, -9.80665]);
            assert_eq!(out[3], r[2]);
            assert_eq!((out[4], out[5]), (0.0, 0.0));
            assert_eq!(out[6..15], DCM_NED_FROM_FLAT);
        }
        // gravity 0: no gravitation at all
        let out = evaluate(&earth(0.0), [1.0, 2.0, 3.0]).unwrap();
        assert_eq!(out[0..3], [0.0, 0.0, 0.0]);
    }

    /// The DCM maps the frame's axes to NED as documented: x north, y west, z up; it is a
    /// proper rotation (right-handed frame).
    #[test]
    fn frame_is_north_west_up() {
        let c = DCM_NED_FROM_FLAT;
        let apply = |v: [f64; 3]| -> [f64; 3] {
            [0, 1, 2].map(|i| (0..3).map(|j| c[3 * i + j] * v[j]).sum())
        };
        assert_eq!(apply([1.0, 0.0, 0.0]), [1.0, 0.0, 0.0]); // x: north
        assert_eq!(apply([0.0, 1.0, 0.0]), [0.0, -1.0, 0.0]); // y: west = -east
        assert_eq!(apply([0.0, 0.0, 1.0]), [0.0, 0.0, -1.0]); // z: up = -down
        let det = c[0] * (c[4] * c[8] - c[5] * c[7]) - c[1] * (c[3] * c[8] - c[5] * c[6])
            + c[2] * (c[3] * c[7] - c[4] * c[6]);
        assert_eq!(det, 1.0);
    }

    #[test]
    fn refuses_a_rotating_earth() {
        let mut inst = earth(9.8);
        let e = initialise(&mut inst, 7.292115e-5).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Parameter);
        assert!(e.message.contains("earth_rotation_rate"), "{e}");
        initialise(&mut inst, 0.0).unwrap();
    }

    #[test]
    fn gravity_is_required_and_checked() {
        for (params, word) in [
            (json!({}), "`gravity`"),
            (json!({"gravity": -1.0}), "`gravity`"),
            (json!({"gravity": "9.8"}), "`gravity`"),
            (json!({"gravity": 9.8, "g": 1.0}), "`g`"),
        ] {
            let e = create(&LIBRARY, KIND, params.clone()).err().unwrap();
            assert_eq!(e.kind, ErrorKind::Parameter);
            assert!(e.message.contains(word), "{params}: {e}");
        }
    }

    #[test]
    fn non_finite_position_is_a_domain_error() {
        let e = evaluate(&earth(1.0), [0.0, f64::NAN, 0.0]).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Domain);
    }
}
