//! The launch site shared by the launch kinds ([`crate::rail_launch`], [`crate::pad_launch`]):
//! the geodetic point fixed to the Earth, the stage-0 kinematic outputs of a body fixed in
//! attitude to the Earth, and the stage-1 inputs `force_body`, `gravitation_ecef` and `mass`.

use nalgebra::{Matrix3, Vector3};
use rts_environment::geodesy::Ellipsoid;
use rts_plugin_api::params::Params;
use rts_plugin_api::{Declarer, Input, Io, ModelError, Output};

use crate::common::{
    declare_gravitation_ecef, declare_mass, geodetic_position, in_range, positive_mass,
    EarthInputs, EciOutputs,
};
use crate::euler231_eom::dcm_ned_from_ecef;

/// A launch site: geodetic latitude, longitude and height (rad, rad, m) of a point fixed to
/// the Earth, from the parameters `geodetic_latitude_deg`, `longitude_deg`, `geodetic_altitude`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Site {
    pub latitude: f64,
    pub longitude: f64,
    pub height: f64,
}

impl Site {
    /// The site of the parameters (all three required).
    pub(crate) fn from_params(p: &Params<'_>) -> Result<Self, ModelError> {
        let lat = in_range(
            "geodetic_latitude_deg",
            p.required("geodetic_latitude_deg")?,
            -90.0,
            90.0,
            "deg",
        )?;
        let lon = in_range(
            "longitude_deg",
            p.required("longitude_deg")?,
            -360.0,
            360.0,
            "deg",
        )?;
        let height: f64 = p.required("geodetic_altitude")?;
        if !height.is_finite() {
            return Err(ModelError::parameter(format!(
                "parameter `geodetic_altitude` must be finite, got {height}"
            )));
        }
        Ok(Site {
            latitude: lat.to_radians(),
            longitude: lon.to_radians(),
            height,
        })
    }

    /// ECEF position (m) and `C_NE` (ECEF -> geodetic NED) of the site on the ellipsoid (a, f).
    pub(crate) fn on(
        &self,
        ellipsoid: &Ellipsoid,
    ) -> Result<(Vector3<f64>, Matrix3<f64>), ModelError> {
        let r = geodetic_position(ellipsoid, self.latitude, self.longitude, self.height)?;
        Ok((r, dcm_ned_from_ecef(self.longitude, self.latitude)))
    }
}

/// The stage-0 kinematic outputs of a body fixed in attitude to the Earth: the ports the 6-DOF
/// kinds write, plus `velocity_rel_body` and `rate_inertial_body` (states of the 6-DOF kinds),
/// so that every reader finds the same port names whichever dynamics kind a phase enables.
pub(crate) struct KinematicOutputs {
    position_ecef: Output,
    velocity_rel_ecef: Output,
    dcm_body_from_ecef: Output,
    eci: EciOutputs,
    rate_rel_earth_body: Output,
    velocity_rel_body: Output,
    rate_inertial_body: Output,
}

impl KinematicOutputs {
    pub(crate) fn declare(d: &mut Declarer) -> Self {
        KinematicOutputs {
            position_ecef: d
                .port("position_ecef", 3, "m", "ecef", "CM position, ECEF, m")
                .output(),
            velocity_rel_ecef: d
                .port(
                    "velocity_rel_ecef",
                    3,
                    "m/s",
                    "ecef",
                    "velocity relative to the Earth, ECEF components, m/s",
                )
                .output(),
            dcm_body_from_ecef: d
                .port(
                    "dcm_body_from_ecef",
                    9,
                    "1",
                    "body<-ecef",
                    "direction-cosine matrix C_BE (v_body = C_BE v_ecef), row-major, \
                     dimensionless (constant: the body is fixed in attitude to the Earth)",
                )
                .output(),
            eci: EciOutputs::declare(d),
            rate_rel_earth_body: d
                .port(
                    "rate_rel_earth_body",
                    3,
                    "rad/s",
                    "body",
                    "angular velocity of the body relative to the Earth, body axes, rad/s \
                     (zero)",
                )
                .output(),
            velocity_rel_body: d
                .port(
                    "velocity_rel_body",
                    3,
                    "m/s",
                    "body",
                    "velocity relative to the Earth, body axes, m/s",
                )
                .output(),
            rate_inertial_body: d
                .port(
                    "rate_inertial_body",
                    3,
                    "rad/s",
                    "body",
                    "angular velocity of the body relative to ECI, body axes, rad/s (the Earth \
                     rate C_BE [0, 0, Omega])",
                )
                .output(),
        }
    }

    /// Write the outputs at the time, Earth rate and rotation angle at t = 0 of the host inputs
    /// `earth` for the ECEF
    /// position `r` (m) and Earth-relative velocity `v` (m/s), the constant `c_be` (also given
    /// row-major). Allocates nothing.
    pub(crate) fn write(
        &self,
        io: &mut Io<'_>,
        earth: &EarthInputs,
        r: &Vector3<f64>,
        v: &Vector3<f64>,
        c_be: &Matrix3<f64>,
        c_be_row_major: &[f64; 9],
    ) {
        let earth_rate = Vector3::new(0.0, 0.0, io.scalar(earth.rotation_rate));
        self.eci.write(io, earth, r, v);
        let v_body = c_be * v;
        let w_inertial = c_be * earth_rate;
        io.set(self.position_ecef, r.as_slice());
        io.set(self.velocity_rel_ecef, v.as_slice());
        io.set(self.dcm_body_from_ecef, c_be_row_major);
        io.set(self.rate_rel_earth_body, &[0.0; 3]);
        io.set(self.velocity_rel_body, v_body.as_slice());
        io.set(self.rate_inertial_body, w_inertial.as_slice());
    }
}

/// The stage-1 inputs of a launch kind: `force_body` (sum), `gravitation_ecef` and `mass`.
pub(crate) struct LaunchInputs {
    pub force_body: Input,
    pub gravitation_ecef: Input,
    pub mass: Input,
}

impl LaunchInputs {
    pub(crate) fn declare(d: &mut Declarer) -> Self {
        let force_body = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "sum of the external forces except gravitation (thrust, aerodynamics), body \
                 axes, N",
            )
            .stage(1)
            .sum_input();
        let gravitation_ecef = declare_gravitation_ecef(d);
        let mass = declare_mass(d);
        LaunchInputs {
            force_body,
            gravitation_ecef,
            mass,
        }
    }

    /// The input `mass` (kg), or a domain error of `kind` unless positive and finite.
    pub(crate) fn mass(&self, io: &Io<'_>, kind: &str) -> Result<f64, ModelError> {
        positive_mass(io, self.mass, kind)
    }
}
