//! The ports shared by the 6-DOF kinds ([`crate::six_dof_euler231`],
//! [`crate::six_dof_quaternion`]): the state `rate_inertial_body`, the stage-0 outputs
//! `position_ecef`, `velocity_rel_ecef`, `dcm_body_from_ecef` and `rate_rel_earth_body`, and
//! the stage-1 inputs (gravitation, the summed forces, moments and exhaust tensors, mass,
//! inertia and inertia rate).

use nalgebra::{Matrix3, Vector3};
use rts_plugin_api::{Declarer, Input, Io, ModelError, Output, State};

use crate::common::{
    declare_gravitation_ecef, declare_mass, input_matrix3, input_vector3, positive_mass, row_major,
};
use crate::euler231_eom::{Euler231Inputs, VariableMassMoments};

/// Declares the state `rate_inertial_body` (rad/s, body axes; initially zero) with the
/// absolute tolerance `atol`.
pub(crate) fn declare_rate_inertial_body(d: &mut Declarer, atol: f64) -> State {
    d.port(
        "rate_inertial_body",
        3,
        "rad/s",
        "body",
        "angular velocity of the body relative to ECI (p, q, r), body axes, rad/s",
    )
    .state(&[0.0; 3], atol)
}

/// Declares the stage-0 output `rate_rel_earth_body` (rad/s, body axes).
pub(crate) fn declare_rate_rel_earth_body(d: &mut Declarer) -> Output {
    d.port(
        "rate_rel_earth_body",
        3,
        "rad/s",
        "body",
        "angular velocity of the body relative to the Earth (ECEF), body axes, rad/s",
    )
    .output()
}

/// The stage-0 outputs `position_ecef`, `velocity_rel_ecef` and `dcm_body_from_ecef`.
pub(crate) struct EcefOutputs {
    position_ecef: Output,
    velocity_rel_ecef: Output,
    dcm_body_from_ecef: Output,
}

impl EcefOutputs {
    pub(crate) fn declare(d: &mut Declarer) -> Self {
        let position_ecef = d
            .port("position_ecef", 3, "m", "ecef", "CM position, ECEF, m")
            .output();
        let velocity_rel_ecef = d
            .port(
                "velocity_rel_ecef",
                3,
                "m/s",
                "ecef",
                "velocity relative to the Earth, ECEF components, m/s",
            )
            .output();
        let dcm_body_from_ecef = d
            .port(
                "dcm_body_from_ecef",
                9,
                "1",
                "body<-ecef",
                "direction-cosine matrix C_BE (v_body = C_BE v_ecef), row-major, dimensionless",
            )
            .output();
        EcefOutputs {
            position_ecef,
            velocity_rel_ecef,
            dcm_body_from_ecef,
        }
    }

    /// Writes the ECEF position `r` (m), the velocity relative to the Earth `v_rel` (m/s,
    /// ECEF) and `c_be`. Allocates nothing.
    pub(crate) fn write(
        &self,
        io: &mut Io<'_>,
        r: &Vector3<f64>,
        v_rel: &Vector3<f64>,
        c_be: &Matrix3<f64>,
    ) {
        io.set(self.position_ecef, r.as_slice());
        io.set(self.velocity_rel_ecef, v_rel.as_slice());
        io.set(self.dcm_body_from_ecef, &row_major(c_be));
    }
}

/// The stage-1 input ports of a 6-DOF kind.
pub(crate) struct FlightInputs {
    gravitation_ecef: Input,
    force_body: Input,
    moment_body: Input,
    exhaust_tensor: Input,
    mass: Input,
    inertia: Input,
    inertia_rate: Input,
}

impl FlightInputs {
    pub(crate) fn declare(d: &mut Declarer) -> Self {
        let gravitation_ecef = declare_gravitation_ecef(d);
        let force_body = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "sum of the external forces except gravitation, body axes, N",
            )
            .stage(1)
            .sum_input();
        let moment_body = d
            .port(
                "moment_body",
                3,
                "N*m",
                "body",
                "sum of the external moments about the CM (no variable-mass terms), body axes, N*m",
            )
            .stage(1)
            .sum_input();
        let exhaust_tensor = d
            .port(
                "exhaust_tensor",
                9,
                "kg*m^2/s",
                "body",
                "sum of the motors' exhaust tensors mdot [(r.r) 1 - r r^T + J_e] about the CM, \
                 body axes, row-major, kg*m^2/s (applied with variable_mass_moments = full)",
            )
            .stage(1)
            .sum_input();
        let mass = declare_mass(d);
        let inertia = d
            .port(
                "inertia",
                9,
                "kg*m^2",
                "body",
                "inertia tensor about the CM, body axes, row-major, kg*m^2",
            )
            .stage(1)
            .input();
        let inertia_rate = d
            .port(
                "inertia_rate",
                9,
                "kg*m^2/s",
                "body",
                "d/dt of the inertia tensor seen in body axes, row-major, kg*m^2/s (applied \
                 with variable_mass_moments = inertia_rate_only or full)",
            )
            .stage(1)
            .input();
        FlightInputs {
            gravitation_ecef,
            force_body,
            moment_body,
            exhaust_tensor,
            mass,
            inertia,
            inertia_rate,
        }
    }

    /// The inputs of the equations, with the Earth rate `omega_earth` (rad/s) and rotation
    /// angle at t = 0 `earth_rotation_angle` (rad); a domain error of `kind` unless the mass
    /// is positive and finite. Allocates nothing.
    pub(crate) fn read(
        &self,
        io: &Io<'_>,
        kind: &str,
        omega_earth: f64,
        earth_rotation_angle: f64,
        variable_mass: VariableMassMoments,
    ) -> Result<Euler231Inputs, ModelError> {
        Ok(Euler231Inputs {
            mass: positive_mass(io, self.mass, kind)?,
            inertia: input_matrix3(io, self.inertia),
            inertia_rate: input_matrix3(io, self.inertia_rate),
            exhaust_tensor: input_matrix3(io, self.exhaust_tensor),
            force_body: input_vector3(io, self.force_body),
            moment_body: input_vector3(io, self.moment_body),
            gravitation_ecef: input_vector3(io, self.gravitation_ecef),
            omega_earth,
            earth_rotation_angle,
            variable_mass,
        })
    }
}
