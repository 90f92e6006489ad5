//! Model kind `six_dof_quaternion`: the quaternion 6-DOF equations of motion
//! ([`crate::quaternion_eom`]) as a two-stage rts model, a drop-in replacement for
//! [`crate::six_dof_euler231`] without its singularities (2-3-1 psi = +-90 deg, the poles).
//!
//! # States
//! | port | size | unit | frame | meaning |
//! | --- | --- | --- | --- | --- |
//! | `position_eci` | 3 | m | eci | CM position, ECI (`C_EI = R3(theta0 + Omega t)`; = ECEF at t = 0 without a launch epoch) |
//! | `velocity_eci` | 3 | m/s | eci | inertial velocity (d/dt of the ECI position) |
//! | `quaternion_body_from_eci` | 4 | 1 | body<-eci | attitude `[q0, q1, q2, q3]`, scalar first, passive ECI -> body: `C_BI = (q0² - q_v·q_v) 1 + 2 q_v q_vᵀ - 2 q0 [q_v×]` (of q/|q|) |
//! | `rate_inertial_body` | 3 | rad/s | body | angular velocity relative to ECI |
//!
//! The quaternion is never renormalised by the model: every attitude-dependent quantity uses
//! q/|q|, and dq/dt carries the stabilising term `k (1 - |q|²) q` with
//! k = [`quaternion_eom::QUATERNION_NORM_GAIN`] (0.1 1/s; see [`crate::quaternion_eom`]).
//!
//! # Stages
//! * Stage 0 reads the states, `time`, `earth_rotation_rate` and `earth_rotation_angle` and
//!   writes `position_ecef`, `velocity_rel_ecef`, `dcm_body_from_ecef`, `velocity_rel_body`
//!   and `rate_rel_earth_body` (`C_EI = R3(theta0 + Omega t)`, theta0 = `earth_rotation_angle`,
//!   the Earth rotation angle at t = 0 of the launch epoch; 0 without one: ECI = ECEF at
//!   t = 0). With the states `position_eci`,
//!   `velocity_eci` and `rate_inertial_body`, the ports other models can read by default are
//!   those of `six_dof_euler231` (where `velocity_rel_body` is a state and `position_eci`,
//!   `velocity_eci` are outputs): a flight model swaps the two kinds by changing `kind` and
//!   the `atol` keys of the states. Only each kind's own coordinates differ
//!   (`geocentric_radius`, `geocentric_longitude`, `geocentric_latitude`, `euler231` there,
//!   `quaternion_body_from_eci` here).
//! * Stage 1 reads exactly the inputs of `six_dof_euler231` (`gravitation_ecef`, the sums
//!   `force_body`, `moment_body`, `exhaust_tensor`, and `mass`, `inertia`, `inertia_rate`) and
//!   writes the 13 derivatives ([`quaternion_eom::derivatives`]: translation in ECI with the
//!   gravitation rotated by `C_IE`, the same variable-mass rotational equation and switch).
//!
//! # Initial conditions
//! The parameters of `six_dof_euler231`, with the same names and meaning: geodetic latitude,
//! longitude and height, NED velocity, 3-2-1 attitude relative to geodetic NED, body rates
//! (inertial, relative to the Earth, or relative to NED) and `variable_mass_moments`.
//! `initialise` converts them with `earth_semi_major_axis`, `earth_flattening` and
//! `earth_rotation_rate` and `earth_rotation_angle` read from the host, at the Earth rotation
//! angle theta0 + Omega t of the initialisation time. Unlike `six_dof_euler231`, latitude +-90 deg and every attitude
//! (NESC case 9's yaw 90 deg included) are accepted; at a pole geodetic NED is that of the
//! given longitude (N = -cos(lon) x - sin(lon) y at the north pole), and rates relative to NED
//! are refused there (the transport rate is singular).
//!
//! With `initial_state: "inputs"` (as in `six_dof_euler231`) the model takes its initial state
//! over from another model (the launch rail or pad) when it is first enabled, through the
//! initial inputs `initial_position_ecef` (3, m, ecef), `initial_velocity_rel_ecef` (3, m/s,
//! ecef), `initial_dcm_body_from_ecef` (9, 1, "body<-ecef") and `initial_rate_inertial_body`
//! (3, rad/s, body), connected explicitly by the flight model; at the initialisation time t,
//! `r_I = C_IE r_E`, `v_I = C_IE (v_rel + Omega x r_E)`, q of `C_BI = C_BE C_EI`, omega as
//! given. The geodetic parameters must then be absent; the DCM must be a rotation
//! (orthonormal to [`DCM_ORTHONORMAL_TOL`], determinant +1).
//!
//! # Tolerances
//! Default absolute tolerances (flight models override them per state): position
//! [`ATOL_POSITION`], velocity [`ATOL_VELOCITY`], quaternion [`ATOL_QUATERNION`], rates
//! [`ATOL_RATE`].

use nalgebra::{Vector3, Vector4};
use rts_environment::geodesy::Ellipsoid;
use rts_plugin_api::{
    CreateContext, Declarer, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc, State,
};

use crate::common::{two_stages, EarthInputs};
use crate::euler231_eom::VariableMassMoments;
use crate::initial_conditions::{self, HandedOver, Initial, InitialInputs, Params, Poles, Start};
use crate::quaternion_eom::{self, QuaternionState};
use crate::six_dof_ports::{
    declare_rate_inertial_body, declare_rate_rel_earth_body, EcefOutputs, FlightInputs,
};

/// Default absolute tolerance of `position_eci`, m.
pub const ATOL_POSITION: f64 = 1e-4;
/// Default absolute tolerance of `velocity_eci`, m/s.
pub const ATOL_VELOCITY: f64 = 1e-6;
/// Default absolute tolerance of `quaternion_body_from_eci` (dimensionless; 1e-10 of a unit
/// quaternion is an attitude error of 2e-10 rad).
pub const ATOL_QUATERNION: f64 = 1e-10;
/// Default absolute tolerance of `rate_inertial_body`, rad/s.
pub const ATOL_RATE: f64 = 1e-9;
/// The quaternion norm must stay within (1/2, 2): the stabilising term holds it at 1 to
/// ~1e-12 in a normal run, so a norm outside means a corrupted state or a diverging trial step
/// (a domain error, which makes the host retry with a smaller step).
pub const QUATERNION_NORM_RANGE: (f64, f64) = (0.5, 2.0);
pub use crate::initial_conditions::{DCM_ORTHONORMAL_TOL, POLE_COS_LATITUDE};

/// The `six_dof_quaternion` model.
pub struct SixDofQuaternion {
    initial: Start,
    variable_mass: VariableMassMoments,
    // stage-0 inputs
    earth: EarthInputs,
    // states
    position_eci: State,
    velocity_eci: State,
    quaternion_body_from_eci: State,
    rate_inertial_body: State,
    // stage-0 outputs
    ecef: EcefOutputs,
    velocity_rel_body: Output,
    rate_rel_earth_body: Output,
    // stage-1 inputs
    inputs: FlightInputs,
}

impl SixDofQuaternion {
    /// Constructor of the kind: parse and check the parameters, declare the ports.
    pub fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        let initial = p.initial(Poles::Accepted)?;

        let earth = EarthInputs::declare(d);

        let zeros3 = [0.0; 3];
        let position_eci = d
            .port(
                "position_eci",
                3,
                "m",
                "eci",
                "CM position, ECI (C_EI = R3(theta0 + Omega t): = ECEF at t = 0 without a \
                 launch epoch), m (set in initialise)",
            )
            .state(&zeros3, ATOL_POSITION);
        let velocity_eci = d
            .port(
                "velocity_eci",
                3,
                "m/s",
                "eci",
                "inertial velocity (d/dt of the ECI position), ECI components, m/s",
            )
            .state(&zeros3, ATOL_VELOCITY);
        let quaternion_body_from_eci = d
            .port(
                "quaternion_body_from_eci",
                4,
                "1",
                "body<-eci",
                "attitude quaternion [q0, q1, q2, q3], scalar first, passive ECI -> body \
                 (C_BI = (q0^2 - qv.qv) 1 + 2 qv qv^T - 2 q0 [qv x], of q/|q|); not \
                 renormalised: dq/dt holds |q| at 1 with k (1 - |q|^2) q, k = 0.1 1/s",
            )
            .state(&[1.0, 0.0, 0.0, 0.0], ATOL_QUATERNION);
        let rate_inertial_body = declare_rate_inertial_body(d, ATOL_RATE);

        let ecef = EcefOutputs::declare(d);
        let velocity_rel_body = d
            .port(
                "velocity_rel_body",
                3,
                "m/s",
                "body",
                "velocity relative to the Earth (d/dt of the ECEF position), body axes, m/s",
            )
            .output();
        let rate_rel_earth_body = declare_rate_rel_earth_body(d);

        let inputs = FlightInputs::declare(d);

        let initial = Start::declare(initial, p.separation()?, d);

        Ok(Box::new(SixDofQuaternion {
            initial,
            variable_mass: p.variable_mass_moments,
            earth,
            position_eci,
            velocity_eci,
            quaternion_body_from_eci,
            rate_inertial_body,
            ecef,
            velocity_rel_body,
            rate_rel_earth_body,
            inputs,
        }))
    }

    /// The states, or a domain error if the quaternion norm left [`QUATERNION_NORM_RANGE`]
    /// (or is not finite).
    fn state_of(&self, io: &Io<'_>) -> Result<QuaternionState, ModelError> {
        let r = io.state(self.position_eci);
        let v = io.state(self.velocity_eci);
        let q = io.state(self.quaternion_body_from_eci);
        let w = io.state(self.rate_inertial_body);
        let q = Vector4::new(q[0], q[1], q[2], q[3]);
        let n2 = q.norm_squared();
        let (lo, hi) = QUATERNION_NORM_RANGE;
        if !(n2 > lo * lo && n2 < hi * hi) {
            return Err(ModelError::domain(
                "six_dof_quaternion: state `quaternion_body_from_eci` has a norm outside (0.5, \
                 2) or is not finite (the stabilising term holds it at 1: the state was \
                 corrupted or the trial step diverged)",
            ));
        }
        Ok(QuaternionState {
            position_eci: Vector3::new(r[0], r[1], r[2]),
            velocity_eci: Vector3::new(v[0], v[1], v[2]),
            quaternion: q,
            omega_body: Vector3::new(w[0], w[1], w[2]),
        })
    }

    /// Stage 0: the kinematic outputs of the states, time and the Earth rate and angle.
    fn kinematics(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let s = self.state_of(io)?;
        let t = io.scalar(self.earth.time);
        let omega_earth = io.scalar(self.earth.rotation_rate);
        let theta0 = io.scalar(self.earth.rotation_angle);
        let (c_be, r, v_rel) = quaternion_eom::ecef_kinematics(t, omega_earth, theta0, &s);
        let v_rel_body = c_be * v_rel;
        let w_rel = s.omega_body - c_be * Vector3::new(0.0, 0.0, omega_earth);
        self.ecef.write(io, &r, &v_rel, &c_be);
        io.set(self.velocity_rel_body, v_rel_body.as_slice());
        io.set(self.rate_rel_earth_body, w_rel.as_slice());
        Ok(())
    }

    /// Stage 1: the 13 state derivatives.
    fn state_derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let s = self.state_of(io)?;
        let inputs = self.inputs.read(
            io,
            "six_dof_quaternion",
            io.scalar(self.earth.rotation_rate),
            io.scalar(self.earth.rotation_angle),
            self.variable_mass,
        )?;
        let dx = quaternion_eom::derivatives(&s, &inputs, io.scalar(self.earth.time));
        if !dx.iter().all(|v| v.is_finite()) {
            return Err(ModelError::domain(
                "six_dof_quaternion: non-finite state derivative (singular `inertia`, or a \
                 non-finite input or state)",
            ));
        }
        io.set_derivative(self.position_eci, &dx[0..3]);
        io.set_derivative(self.velocity_eci, &dx[3..6]);
        io.set_derivative(self.quaternion_body_from_eci, &dx[6..10]);
        io.set_derivative(self.rate_inertial_body, &dx[10..13]);
        Ok(())
    }
}

/// The 13 states of the geodetic parameters on `ellipsoid` at time `t` (s), Omega in rad/s,
/// theta0 (the Earth rotation angle at t = 0) in rad.
fn state_from_params(
    ic: &Initial,
    ellipsoid: &Ellipsoid,
    omega_earth: f64,
    theta0: f64,
    t: f64,
) -> Result<QuaternionState, ModelError> {
    let s = quaternion_eom::initial_state(&ic.conditions(ellipsoid, omega_earth, theta0)?, t);
    if !s.to_array().iter().all(|v| v.is_finite()) {
        return Err(ModelError::parameter(
            "six_dof_quaternion: the initial conditions give a non-finite state (check \
             `geodetic_altitude`, `velocity_rel_ned` and the rates)",
        ));
    }
    Ok(s)
}

/// The 13 states of the initial inputs (`initial_state: "inputs"`) at the initialisation
/// time t: `r_I = C_IE r_E`, `v_I = C_IE (v_rel + Omega x r_E)`, q of `C_BI = C_BE C_EI`,
/// `C_EI = R3(theta0 + Omega t)` (Omega rad/s, theta0 rad).
fn state_from_inputs(
    io: &IoMut<'_>,
    h: &InitialInputs,
    omega_earth: f64,
    theta0: f64,
) -> Result<QuaternionState, ModelError> {
    let HandedOver {
        position_ecef: r,
        velocity_rel_ecef: v,
        c_be,
        rate_inertial_body: w,
    } = h.read(io, "six_dof_quaternion", omega_earth)?;
    let c_ei = crate::euler231_eom::dcm_ecef_from_eci(io.time(), omega_earth, theta0);
    let c_ie = c_ei.transpose();
    let earth_rate = Vector3::new(0.0, 0.0, omega_earth);
    Ok(QuaternionState {
        position_eci: c_ie * r,
        velocity_eci: c_ie * (v + earth_rate.cross(&r)),
        quaternion: quaternion_eom::quaternion_from_dcm(&(c_be * c_ei)),
        omega_body: w,
    })
}

impl Model for SixDofQuaternion {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        let (ellipsoid, omega_earth, theta0) = self.earth.read(io, "six_dof_quaternion")?;
        let s = match &self.initial {
            Start::Params(ic) => state_from_params(ic, &ellipsoid, omega_earth, theta0, io.time())?,
            Start::Inputs(h) => state_from_inputs(io, h, omega_earth, theta0)?,
        };
        io.set_state(self.position_eci, s.position_eci.as_slice());
        io.set_state(self.velocity_eci, s.velocity_eci.as_slice());
        io.set_state(self.quaternion_body_from_eci, s.quaternion.as_slice());
        io.set_state(self.rate_inertial_body, s.omega_body.as_slice());
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        two_stages(
            io,
            "six_dof_quaternion",
            |io| self.kinematics(io),
            |io| self.state_derivatives(io),
        )
    }
}

/// Parameter documentation of `six_dof_quaternion` (the parameters of `six_dof_euler231`).
const PARAMS: &[ParamDoc] = &[
    initial_conditions::INITIAL_STATE_DOC,
    initial_conditions::RELEASE_STATE_DOC,
    ParamDoc {
        name: "geodetic_latitude_deg",
        unit: "deg",
        doc: "initial geodetic latitude in [-90, 90], the poles included (required)",
    },
    ParamDoc {
        name: "longitude_deg",
        unit: "deg",
        doc: "initial longitude, east positive, in [-360, 360] (required; at a pole it fixes \
              the NED axes the attitude and velocity refer to)",
    },
    initial_conditions::GEODETIC_ALTITUDE_DOC,
    initial_conditions::VELOCITY_REL_NED_DOC,
    ParamDoc {
        name: "euler321_deg",
        unit: "deg",
        doc: "initial attitude [yaw, pitch, roll], 3-2-1 from geodetic NED; yaw and roll in \
              [-360, 360], pitch in [-90, 90] (required); every attitude is accepted",
    },
    initial_conditions::RATE_INERTIAL_BODY_DOC,
    initial_conditions::RATE_REL_EARTH_BODY_DOC,
    ParamDoc {
        name: "rate_rel_ned_body_deg_s",
        unit: "deg/s",
        doc: "initial body angular velocity relative to geodetic NED (Earth rate plus \
              transport rate with the radii of curvature), body axes; refused at the poles",
    },
    initial_conditions::VARIABLE_MASS_MOMENTS_DOC,
];

/// The `six_dof_quaternion` kind.
pub const KIND: KindInfo = KindInfo {
    name: "six_dof_quaternion",
    doc: "Quaternion 6-DOF equations of motion over a rotating ellipsoidal Earth: Cartesian \
          ECI position and inertial velocity, the attitude quaternion body<-ECI (scalar first, \
          held at unit norm by a stabilising term, used as q/|q|) and inertial body rates, with \
          the variable-mass moments. Drop-in replacement for six_dof_euler231 (same parameters, \
          same stage-1 inputs, and the same readable ports: position_ecef, velocity_rel_ecef, \
          dcm_body_from_ecef, velocity_rel_body and rate_rel_earth_body are stage-0 outputs, \
          position_eci, velocity_eci and rate_inertial_body are states) with no singular \
          attitude and no singular position: tumbling bodies, orbit, the poles, NESC case 9. \
          With initial_state = \"inputs\" the initial state is handed over through the \
          initial inputs initial_position_ecef, initial_velocity_rel_ecef, \
          initial_dcm_body_from_ecef and initial_rate_inertial_body (e.g. from rail_launch or \
          pad_launch at their exit or lift-off event).",
    params: PARAMS,
    example_params: r#"{"geodetic_latitude_deg": 0.0, "longitude_deg": 0.0, "geodetic_altitude": 9144.0, "velocity_rel_ned": [0.0, 0.0, 0.0], "euler321_deg": [0.0, 0.0, 0.0], "rate_inertial_body_deg_s": [0.0, 0.0, 0.0]}"#,
    create: SixDofQuaternion::create,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::{dcm_321, euler321_from_dcm, rotation_angle_between};
    use crate::test_harness::{self, *};
    use crate::LIBRARY;
    use nalgebra::Matrix3;
    use rts_environment::geodesy::{self, Ellipsoid};
    use rts_environment::gravity;
    use rts_plugin_api::decl::{PortDecl, PortRole, INPUT_ROLES, STATE_ROLES};
    use rts_plugin_api::instance::Instance;
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::json;

    const QUAT: &str = "six_dof_quaternion";
    const EULER: &str = "six_dof_euler231";

    fn create_kind(kind: &str, params: serde_json::Value) -> Result<Harness, ModelError> {
        test_harness::create(kind, params)
    }

    fn create(params: serde_json::Value) -> Result<Harness, ModelError> {
        create_kind(QUAT, params)
    }

    impl Harness {
        /// Stage 0, J2 gravitation of the NESC core sims' constants, stage 1.
        fn evaluate(&mut self, t: f64) -> Result<(), ModelError> {
            self.call(t, 0)?;
            let g = gravity::j2_ecef(GM, WGS84_A, J2, &self.vec3("position_ecef"));
            self.set_input("gravitation_ecef", g.as_slice());
            self.call(t, 1)
        }
    }

    fn param_error(params: serde_json::Value) -> ModelError {
        test_harness::param_error(KIND.name, params)
    }

    /// |a - b| / max(|a|, |b|), 0 when both are 0.
    fn rel(a: &[f64], b: &[f64]) -> f64 {
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let diff: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
        let scale = norm(a).max(norm(b));
        if scale == 0.0 {
            norm(&diff)
        } else {
            norm(&diff) / scale
        }
    }

    #[test]
    fn declares_the_contract_ports() {
        let h = create(case_1_params()).unwrap();
        let decl = h.inst.declaration();
        use PortRole::*;
        let expected: &[(&str, PortRole, u32, &str, &str, u32)] = &[
            ("time", Input, 1, "s", "none", 0),
            ("earth_rotation_rate", Input, 1, "rad/s", "none", 0),
            ("earth_rotation_angle", Input, 1, "rad", "none", 0),
            ("earth_semi_major_axis", Input, 1, "m", "none", 0),
            ("earth_flattening", Input, 1, "1", "none", 0),
            ("position_eci", State, 3, "m", "eci", 0),
            ("velocity_eci", State, 3, "m/s", "eci", 0),
            ("quaternion_body_from_eci", State, 4, "1", "body<-eci", 0),
            ("rate_inertial_body", State, 3, "rad/s", "body", 0),
            ("position_ecef", Output, 3, "m", "ecef", 0),
            ("velocity_rel_ecef", Output, 3, "m/s", "ecef", 0),
            ("dcm_body_from_ecef", Output, 9, "1", "body<-ecef", 0),
            ("velocity_rel_body", Output, 3, "m/s", "body", 0),
            ("rate_rel_earth_body", Output, 3, "rad/s", "body", 0),
            ("gravitation_ecef", Input, 3, "m/s^2", "ecef", 1),
            ("force_body", SumInput, 3, "N", "body", 1),
            ("moment_body", SumInput, 3, "N*m", "body", 1),
            ("exhaust_tensor", SumInput, 9, "kg*m^2/s", "body", 1),
            ("mass", Input, 1, "kg", "none", 1),
            ("inertia", Input, 9, "kg*m^2", "body", 1),
            ("inertia_rate", Input, 9, "kg*m^2/s", "body", 1),
        ];
        assert_ports(decl, expected);
        assert_eq!(decl.stages(), 2);
        assert_eq!(decl.len_of(&STATE_ROLES), quaternion_eom::STATE_LEN);
        let atol: Vec<f64> = decl
            .ports
            .iter()
            .filter(|p| p.role == State)
            .map(|p| p.atol)
            .collect();
        assert_eq!(atol, [1e-4, 1e-6, 1e-10, 1e-9]);
        let example: serde_json::Value = serde_json::from_str(KIND.example_params).unwrap();
        assert!(create(example).is_ok());
        // registered next to the 12-state kind
        let names: Vec<&str> = LIBRARY.kinds.iter().map(|k| k.name).collect();
        assert!(names.contains(&EULER) && names.contains(&QUAT), "{names:?}");
        // the parameters are those of six_dof_euler231
        let ours: Vec<&str> = KIND.params.iter().map(|p| p.name).collect();
        let theirs: Vec<&str> = crate::six_dof_euler231::KIND
            .params
            .iter()
            .map(|p| p.name)
            .collect();
        assert_eq!(ours, theirs);
    }

    /// Drop-in: the readable ports of six_dof_euler231 (outputs, and its states other than
    /// its own coordinates) are readable here with the same size, unit and frame, nothing else
    /// is added but the quaternion, and the inputs are identical.
    #[test]
    fn readable_ports_and_inputs_are_those_of_six_dof_euler231() {
        let q = create(case_1_params()).unwrap();
        let e = create_kind(EULER, case_1_params()).unwrap();
        let readable = |h: &Harness| -> Vec<(String, u32, String, String)> {
            let mut v: Vec<_> = h
                .inst
                .declaration()
                .ports
                .iter()
                .filter(|p| matches!(p.role, PortRole::Output | PortRole::State))
                .map(|p| (p.name.clone(), p.size, p.unit.clone(), p.frame.clone()))
                .collect();
            v.sort();
            v
        };
        let own_coordinates = [
            "geocentric_radius",
            "geocentric_longitude",
            "geocentric_latitude",
            "euler231",
            "quaternion_body_from_eci",
        ];
        let shared = |h: &Harness| -> Vec<(String, u32, String, String)> {
            readable(h)
                .into_iter()
                .filter(|p| !own_coordinates.contains(&p.0.as_str()))
                .collect()
        };
        assert_eq!(shared(&q), shared(&e));
        assert_eq!(shared(&q).len(), 8);
        let inputs = |h: &Harness| -> Vec<PortDecl> {
            h.inst
                .declaration()
                .ports
                .iter()
                .filter(|p| INPUT_ROLES.contains(&p.role))
                .cloned()
                .collect()
        };
        let (iq, ie) = (inputs(&q), inputs(&e));
        assert_eq!(iq.len(), ie.len());
        for (a, b) in iq.iter().zip(&ie) {
            assert_eq!(
                (&a.name, a.role, a.size, &a.unit, &a.frame, a.stage),
                (&b.name, b.role, b.size, &b.unit, &b.frame, b.stage)
            );
        }
    }

    /// Both kinds initialised from the same parameters, their stage-0 outputs at t.
    fn both(params: serde_json::Value) -> (Harness, Harness) {
        let mut q = create(params.clone()).unwrap();
        let mut e = create_kind(EULER, params).unwrap();
        q.initialise().unwrap();
        e.initialise().unwrap();
        (q, e)
    }

    const SHARED_PORTS: [&str; 8] = [
        "position_ecef",
        "velocity_rel_ecef",
        "dcm_body_from_ecef",
        "position_eci",
        "velocity_eci",
        "velocity_rel_body",
        "rate_inertial_body",
        "rate_rel_earth_body",
    ];

    /// NESC case 1 initial conditions (and a general position, attitude, velocity and rates):
    /// every shared readable port of both kinds at t = 0.
    #[test]
    fn same_stage_0_outputs_as_six_dof_euler231() {
        for (name, params) in [("case 1", case_1_params()), ("general", general_params())] {
            let (mut q, mut e) = both(params);
            q.call(0.0, 0).unwrap();
            e.call(0.0, 0).unwrap();
            let mut worst = (0.0_f64, "");
            for port in SHARED_PORTS {
                let err = rel(q.port(port), e.port(port));
                if err > worst.0 {
                    worst = (err, port);
                }
                // the 12-state model goes through R, mu, lambda and the 2-3-1 angles, this
                // one through ECI and a quaternion: both exact to a few ulps
                assert!(err < 1e-9, "{name}: {port}: {err:e}");
            }
            eprintln!(
                "{name}: stage-0 outputs, worst relative difference {:e} ({})",
                worst.0, worst.1
            );
        }
        // case 1 exactly: on the equator at the prime meridian, at rest, zero inertial rate
        let (mut q, _) = both(case_1_params());
        q.call(0.0, 0).unwrap();
        let r = WGS84_A + 30_000.0 * FT;
        assert_eq!(q.vec3("position_ecef"), Vector3::new(r, 0.0, 0.0));
        assert_eq!(q.vec3("velocity_rel_ecef"), Vector3::zeros());
        assert_eq!(q.vec3("velocity_rel_body"), Vector3::zeros());
        // C_BE = R2(-90 deg): q = [cos 45, 0, -sin 45, 0]
        let quat = Vector4::from_column_slice(q.state("quaternion_body_from_eci"));
        let half = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (quat - Vector4::new(half, 0.0, -half, 0.0)).amax() < 2.3e-16, // an ulp of 0.7 is 1.1e-16
            "{quat:?}"
        );
        let w_rel = q.vec3("rate_rel_earth_body");
        // C_BE's rounding (1e-16) times Omega: a few ulps of Omega (1.4e-20 each)
        assert!((w_rel - Vector3::new(-OMEGA, 0.0, 0.0)).norm() < 1e-19);
        // SIM 04's first row: eiVelocity_Y 1528.10982905 ft/s (12 digits)
        assert!((q.vec3("velocity_eci").y / FT - 1_528.109_829_05).abs() < 1e-8);
    }

    /// The derivative of the Earth-relative velocity in body axes: the 12-state model's
    /// d(velocity_rel_body)/dt state derivative against (a) the same quantity from the 13
    /// derivatives here, dV_B/dt = C_BE (C_EI a_I - 2 Ω × v_E - Ω × (Ω × r_E)) - ω_rel × V_B,
    /// and (b) a central difference of this model's `velocity_rel_body` output along its
    /// derivative.
    #[test]
    fn same_earth_relative_acceleration_as_six_dof_euler231() {
        for (name, params, force) in [
            ("case 1", case_1_params(), [0.0; 3]),
            ("general", general_params(), [300.0, -50.0, 20.0]),
        ] {
            let (mut q, mut e) = both(params);
            for h in [&mut q, &mut e] {
                h.set_vehicle(SLUG, [3.6 * SLUG_FT2, 4.0 * SLUG_FT2, 5.0 * SLUG_FT2]);
                h.set_input("force_body", &force);
                h.set_input("moment_body", &[0.1, -0.2, 0.3]);
                h.evaluate(0.0).unwrap();
            }
            let reference = Vector3::from_column_slice(e.derivative("velocity_rel_body"));
            let om = Vector3::new(0.0, 0.0, OMEGA);
            let c_be = Matrix3::from_row_slice(q.port("dcm_body_from_ecef"));
            let r_e = q.vec3("position_ecef");
            let v_e = q.vec3("velocity_rel_ecef");
            let a_i = Vector3::from_column_slice(q.derivative("velocity_eci"));
            let dv_e = a_i - 2.0 * om.cross(&v_e) - om.cross(&om.cross(&r_e)); // C_EI = 1 at t = 0
            let dv_b = c_be * dv_e
                - q.vec3("rate_rel_earth_body")
                    .cross(&q.vec3("velocity_rel_body"));
            let err_a = (dv_b - reference).norm() / reference.norm();

            // (b) finite difference of the output
            let x0 = q.states.clone();
            let dx = q.derivatives.clone();
            let step = 1e-3;
            let mut at = |sign: f64| {
                for i in 0..x0.len() {
                    q.states[i] = x0[i] + sign * step * dx[i];
                }
                q.call(sign * step, 0).unwrap();
                q.vec3("velocity_rel_body")
            };
            let fd = (at(1.0) - at(-1.0)) / (2.0 * step);
            let err_b = (fd - reference).norm() / reference.norm();
            // and the rate equations: same dω/dt
            let err_w = rel(
                q.derivative("rate_inertial_body"),
                e.derivative("rate_inertial_body"),
            );
            eprintln!(
                "{name}: dV_rel/dt|_B {reference:?} m/s^2: transformed {err_a:e}, finite \
                 difference {err_b:e} relative; dω/dt {err_w:e}"
            );
            // (a) rounding of terms of ~10 m/s^2 built from 6.4e6 m and 465 m/s
            assert!(err_a < 1e-12, "{name}: {err_a:e}");
            // (b) rounding 1e-16 * 465 m/s / 1e-3 s = 5e-11 m/s^2 of ~10 (5e-12); truncation
            // step^2 |d^3 V/dt^3| / 6 with the rates of ~0.1 rad/s: ~1e-8 relative at most
            assert!(err_b < 1e-7, "{name}: {err_b:e}");
            assert!(err_w < 1e-14, "{name}: {err_w:e}");
        }
    }

    /// NESC case 9 starts exactly on the 2-3-1 singularity, which six_dof_euler231 refuses:
    /// here it initialises, reproduces the initial conditions and flies.
    #[test]
    fn case_9_initialises_on_the_2_3_1_singularity() {
        let e = {
            let mut e = create_kind(EULER, case_9_params()).unwrap();
            e.initialise().unwrap_err()
        };
        assert!(e.message.contains("quaternion"), "{e}");
        let mut h = create(case_9_params()).unwrap();
        h.initialise().unwrap();
        h.call(0.0, 0).unwrap();
        let wgs84 = Ellipsoid::WGS84;
        let r_err = (h.vec3("position_ecef") - wgs84.geodetic_to_ecef(0.0, 0.0, 0.0)).norm();
        let c_ne = geodesy::dcm_ned_from_ecef(0.0, 0.0);
        let v_ned = c_ne * h.vec3("velocity_rel_ecef");
        let v_err = (v_ned - Vector3::new(0.0, 304.8, -304.8)).norm();
        let c_bn = Matrix3::from_row_slice(h.port("dcm_body_from_ecef")) * c_ne.transpose();
        let a_err = rotation_angle_between(&c_bn, &dcm_321(90f64.to_radians(), 0.0, 0.0));
        let w_rel = h.vec3("rate_rel_earth_body").norm();
        let w = h.vec3("rate_inertial_body");
        eprintln!(
            "case 9 t = 0: r {r_err:e} m, v {v_err:e} m/s, attitude {a_err:e} rad, rates {:?} \
             deg/s, inertial east {} ft/s",
            w.map(f64::to_degrees),
            h.vec3("velocity_eci").y / FT
        );
        assert!(r_err == 0.0 && v_err < 1e-12 && a_err < 1e-15 && w_rel < 1e-19);
        // NESC: inertial rates (0, -0.004178073, 0) deg/s (their Omega), east 2525.92 ft/s
        assert!((w - Vector3::new(0.0, -OMEGA, 0.0)).norm() < 1e-19);
        assert!((h.vec3("velocity_eci").y / FT - 2525.92).abs() < 0.01);
        // body x along the velocity's east component, body y south, z down
        assert!((h.vec3("velocity_rel_body") - Vector3::new(304.8, 0.0, -304.8)).norm() < 1e-12);
        h.set_vehicle(SLUG, [3.6 * SLUG_FT2; 3]);
        h.evaluate(0.0).unwrap();
        assert!(h.derivatives.iter().all(|d| d.is_finite()));
        // 10 s of flight with RK4 stays finite and on the equator's vertical plane
        fly_rk4(&mut h, 0.01, 10.0, |_, _| {});
        let g = wgs84.ecef_to_geodetic(&h.vec3("position_ecef"));
        eprintln!(
            "case 9 at 10 s: h {} m, lon {} deg, lat {:e} deg",
            g.height,
            g.longitude.to_degrees(),
            g.latitude.to_degrees()
        );
        assert!(g.height > 2000.0 && g.longitude > 0.0 && g.latitude.abs() < 1e-6);
    }

    /// RK4 through the model (stage 0, J2 gravitation, stage 1), calling `each` after every
    /// step with the stage-0 outputs of the new state.
    fn fly_rk4(h: &mut Harness, step: f64, t_end: f64, mut each: impl FnMut(f64, &Harness)) {
        let n = (t_end / step).round() as usize;
        let mut x = h.states.clone();
        let k = |h: &mut Harness, t: f64, y: &[f64]| -> Vec<f64> {
            h.states.copy_from_slice(y);
            h.evaluate(t).unwrap();
            h.derivatives.clone()
        };
        for i in 0..n {
            let t = i as f64 * step;
            let k1 = k(h, t, &x);
            let y: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * step * b).collect();
            let k2 = k(h, t + 0.5 * step, &y);
            let y: Vec<f64> = x.iter().zip(&k2).map(|(a, b)| a + 0.5 * step * b).collect();
            let k3 = k(h, t + 0.5 * step, &y);
            let y: Vec<f64> = x.iter().zip(&k3).map(|(a, b)| a + step * b).collect();
            let k4 = k(h, t + step, &y);
            for j in 0..x.len() {
                x[j] += step / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            h.states.copy_from_slice(&x);
            h.call((i + 1) as f64 * step, 0).unwrap();
            each((i + 1) as f64 * step, h);
        }
    }

    /// NESC case 2 flown by both kinds with RK4 at the same step: the same trajectory.
    #[test]
    fn both_kinds_fly_nesc_case_2_alike() {
        let params = with(
            case_1_params(),
            "rate_inertial_body_deg_s",
            json!([10.0, 20.0, 30.0]),
        );
        let brick = [
            0.001_894_22 * SLUG_FT2,
            0.006_211_019 * SLUG_FT2,
            0.007_194_665 * SLUG_FT2,
        ];
        let (mut q, mut e) = both(params);
        q.set_vehicle(0.155_404_754 * SLUG, brick);
        e.set_vehicle(0.155_404_754 * SLUG, brick);
        let mut rows = Vec::new();
        fly_rk4(&mut e, 0.0025, 30.0, |t, h| {
            rows.push((
                t,
                h.vec3("position_ecef"),
                h.vec3("velocity_rel_ecef"),
                Matrix3::from_row_slice(h.port("dcm_body_from_ecef")),
                h.vec3("rate_inertial_body"),
            ));
        });
        let (mut e_r, mut e_v, mut e_a, mut e_w, mut e_n) =
            (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        let mut i = 0;
        fly_rk4(&mut q, 0.0025, 30.0, |t, h| {
            let (te, r, v, c, w) = &rows[i];
            i += 1;
            assert_eq!(t, *te);
            e_r = e_r.max((h.vec3("position_ecef") - r).norm());
            e_v = e_v.max((h.vec3("velocity_rel_ecef") - v).norm());
            e_a = e_a.max(rotation_angle_between(
                &Matrix3::from_row_slice(h.port("dcm_body_from_ecef")),
                c,
            ));
            e_w = e_w.max((h.vec3("rate_inertial_body") - w).norm());
            let qn = Vector4::from_column_slice(h.state("quaternion_body_from_eci")).norm();
            e_n = e_n.max((qn - 1.0).abs());
        });
        let c_ne = geodesy::dcm_ned_from_ecef(0.0, 0.0);
        let (y, p, r) = euler321_from_dcm(
            &(Matrix3::from_row_slice(q.port("dcm_body_from_ecef")) * c_ne.transpose()),
        );
        eprintln!(
            "case 2, RK4 0.0025 s, quaternion vs 2-3-1 over 30 s: position {e_r:e} m, velocity \
             {e_v:e} m/s, attitude {:e} deg, rates {:e} deg/s, ||q| - 1| {e_n:e}; final \
             yaw/pitch/roll {} {} {} deg",
            e_a.to_degrees(),
            e_w.to_degrees(),
            y.to_degrees(),
            p.to_degrees(),
            r.to_degrees()
        );
        // two discretisations of the same ODE with RK4 errors of ~1e-12: far below the NESC
        // targets (1e-4 ft = 3e-5 m, 1e-6 ft/s = 3e-7 m/s, 1e-5 deg)
        assert!(e_r < 1e-6 && e_v < 1e-8 && e_a.to_degrees() < 1e-8 && e_w < 1e-10);
        assert!(e_n < 1e-12);
    }

    /// At and across a pole (six_dof_euler231 refuses latitude 90 deg): initial conditions
    /// at the pole are reproduced and fly; a body launched 0.01 deg from the north pole
    /// northward flies across it to the far side.
    #[test]
    fn starts_at_and_flies_across_the_pole() {
        let wgs84 = Ellipsoid::WGS84;
        let at_pole = json!({
            "geodetic_latitude_deg": 90.0,
            "longitude_deg": 0.0,
            "geodetic_altitude": 10_000.0,
            "velocity_rel_ned": [200.0, 0.0, -50.0],
            "euler321_deg": [0.0, 10.0, 0.0],
            "rate_rel_earth_body_deg_s": [5.0, 0.0, 0.0]
        });
        assert!(create_kind(EULER, at_pole.clone()).is_err());
        let mut h = create(at_pole).unwrap();
        h.initialise().unwrap();
        h.call(0.0, 0).unwrap();
        let r0 = h.vec3("position_ecef");
        assert!((r0 - Vector3::new(0.0, 0.0, wgs84.b() + 10_000.0)).norm() < 1e-8);
        // NED at the north pole of longitude 0: N = -x_E, E = y_E, D = -z_E
        let v0 = h.vec3("velocity_rel_ecef");
        assert!(
            (v0 - Vector3::new(-200.0, 0.0, 50.0)).norm() < 1e-12,
            "{v0:?}"
        );
        let c_bn = Matrix3::from_row_slice(h.port("dcm_body_from_ecef"))
            * geodesy::dcm_ned_from_ecef(std::f64::consts::FRAC_PI_2, 0.0).transpose();
        let a_err = rotation_angle_between(&c_bn, &dcm_321(0.0, 10f64.to_radians(), 0.0));
        assert!(a_err < 1e-15, "{a_err:e}");
        assert!(
            (h.vec3("rate_rel_earth_body").map(f64::to_degrees) - Vector3::new(5.0, 0.0, 0.0))
                .norm()
                < 1e-13
        );
        h.set_vehicle(SLUG, [3.6 * SLUG_FT2; 3]);
        fly_rk4(&mut h, 0.01, 2.0, |_, h| {
            assert!(h.outputs.iter().all(|x| x.is_finite()));
        });

        let near_pole = json!({
            "geodetic_latitude_deg": 89.99,
            "longitude_deg": 0.0,
            "geodetic_altitude": 10_000.0,
            "velocity_rel_ned": [200.0, 0.0, 0.0],
            "euler321_deg": [0.0, 0.0, 0.0],
            "rate_rel_earth_body_deg_s": [5.0, 3.0, -2.0]
        });
        let mut h = create(near_pole).unwrap();
        h.initialise().unwrap();
        h.set_vehicle(SLUG, [3.6 * SLUG_FT2, 4.0 * SLUG_FT2, 5.0 * SLUG_FT2]);
        let mut min_axis_distance = f64::INFINITY;
        fly_rk4(&mut h, 0.01, 20.0, |_, h| {
            let r = h.vec3("position_ecef");
            min_axis_distance = min_axis_distance.min(r.x.hypot(r.y));
            assert!(h.outputs.iter().all(|x| x.is_finite()));
        });
        let r = h.vec3("position_ecef");
        let g = wgs84.ecef_to_geodetic(&r);
        eprintln!(
            "across the pole: closest {min_axis_distance} m from the axis; after 20 s lat {} \
             deg, lon {} deg, h {} m",
            g.latitude.to_degrees(),
            g.longitude.to_degrees(),
            g.height
        );
        // 1113 m to the pole at 200 m/s: it passes within a few metres of the axis (samples
        // 2 m apart, Coriolis drift ~0.5 m) and ends ~2.9 km beyond it, at longitude ~180
        assert!(min_axis_distance < 5.0, "{min_axis_distance}");
        assert!(r.x < -2500.0 && g.longitude.abs().to_degrees() > 170.0);
        assert!(g.latitude.to_degrees() > 89.9);
    }

    #[test]
    fn variable_mass_switch() {
        check_variable_mass_switch(KIND.name);
    }

    #[test]
    fn bad_states_and_inputs_are_domain_errors() {
        let mut h = create(case_1_params()).unwrap();
        h.initialise().unwrap();
        h.set_vehicle(1.0, [1.0; 3]);
        for q in [
            [0.0; 4],
            [0.3, 0.0, 0.0, 0.0],
            [3.0, 0.0, 0.0, 0.0],
            [f64::NAN, 0.0, 0.0, 1.0],
        ] {
            h.set_state("quaternion_body_from_eci", &q);
            for stage in [0, 1] {
                h.derivatives.fill(0.0);
                let e = h.call(0.0, stage).unwrap_err();
                assert!(
                    e.kind == ErrorKind::Domain && e.message.contains("quaternion"),
                    "{e}"
                );
                assert!(h.derivatives.iter().all(|d| *d == 0.0));
            }
        }
        // a non-unit quaternion within range is used as q/|q|
        h.set_state("quaternion_body_from_eci", &[1.5, 0.0, 0.0, 0.0]);
        h.call(0.0, 0).unwrap();
        // body axes = ECI axes = ECEF axes at t = 0
        let c = Matrix3::from_row_slice(h.port("dcm_body_from_ecef"));
        assert!((c - Matrix3::identity()).amax() < 1e-16);
        h.call(0.0, 1).unwrap();
        // d|q|^2/dt = 2 q . dq/dt = 4 k (1 - |q|^2) |q|^2 < 0
        let dq = h.derivative("quaternion_body_from_eci")[0];
        let k = quaternion_eom::QUATERNION_NORM_GAIN;
        assert!((dq - k * (1.0 - 2.25) * 1.5).abs() < 1e-16);

        h.set_state("quaternion_body_from_eci", &[1.0, 0.0, 0.0, 0.0]);
        check_inertia_mass_and_stage_errors(&mut h);
    }

    #[test]
    fn parameter_errors_name_the_parameter() {
        let p = case_1_params();
        let mut cases = shared_param_error_cases(&p);
        cases.extend::<[(serde_json::Value, &[&str]); 2]>([
            (
                with(p.clone(), "geodetic_latitude_deg", json!(90.5)),
                &["geodetic_latitude_deg"],
            ),
            (
                with(
                    with(
                        without(p.clone(), "rate_inertial_body_deg_s"),
                        "rate_rel_ned_body_deg_s",
                        json!([0.0, 0.0, 0.0]),
                    ),
                    "geodetic_latitude_deg",
                    json!(-90.0),
                ),
                &["rate_rel_ned_body_deg_s", "pole"],
            ),
        ]);
        assert_param_errors(KIND.name, cases);
        check_earth_constants_and_altitude(KIND.name);
        // rates relative to NED are fine away from the poles, and equal the Earth-relative
        // ones at rest
        let ned = with(
            without(case_1_params(), "rate_inertial_body_deg_s"),
            "rate_rel_ned_body_deg_s",
            json!([1.0, 2.0, 3.0]),
        );
        let earth = with(
            without(case_1_params(), "rate_inertial_body_deg_s"),
            "rate_rel_earth_body_deg_s",
            json!([1.0, 2.0, 3.0]),
        );
        let (mut a, mut b) = (create(ned).unwrap(), create(earth).unwrap());
        a.initialise().unwrap();
        b.initialise().unwrap();
        assert!(rel(a.state("rate_inertial_body"), b.state("rate_inertial_body")) < 1e-15);
    }

    /// The initialisation time sets the Earth rotation angle: ECI = R3(Omega t)^T ECEF.
    #[test]
    fn initialise_at_a_later_time_uses_the_earth_rotation_angle() {
        let mut h = create(general_params()).unwrap();
        let t = 5000.0;
        h.inst
            .initialise(Buffers {
                time: t,
                stage: 0,
                inputs: &h.inputs,
                states: &mut h.states,
                outputs: &mut h.outputs,
                derivatives: &mut [],
            })
            .unwrap();
        h.call(t, 0).unwrap();
        let mut e = create_kind(EULER, general_params()).unwrap();
        e.initialise().unwrap();
        e.call(t, 0).unwrap();
        for port in SHARED_PORTS {
            let err = rel(h.port(port), e.port(port));
            assert!(err < 1e-9, "{port}: {err:e}");
        }
    }

    /// A launch epoch (`earth_rotation_angle` theta0) turns the ECI state by R3(theta0)^T and
    /// nothing Earth-relative: the ECEF outputs, the attitude relative to ECEF, the rates and
    /// the ECEF-equivalent accelerations equal those of theta0 = 0, at t = 0 and later
    /// (Omega t + theta0). Tolerance 1e-14 relative: the two differ only by the rounding of
    /// one more rotation and of the rotated sums (a few ulps of each product, ~1e-16, summed
    /// over a handful of operations).
    #[test]
    fn the_earth_rotation_angle_turns_the_eci_state_only() {
        let theta0 = 2.345_f64;
        let c_ie = crate::attitude::r3(theta0).transpose();
        for t in [0.0, 5000.0] {
            let mut hs = Vec::new();
            for angle in [0.0, theta0] {
                let mut h = create(general_params()).unwrap();
                h.set_input("earth_rotation_angle", &[angle]);
                initialise_at(&mut h, t).unwrap();
                h.set_vehicle(30.0, [2.0, 3.0, 4.0]);
                h.set_input("gravitation_ecef", &[-3.0, 4.0, -8.0]);
                h.set_input("force_body", &[100.0, -20.0, 5.0]);
                h.eval(t).unwrap();
                hs.push(h);
            }
            let (h0, h1) = (&hs[0], &hs[1]);
            for state in ["position_eci", "velocity_eci"] {
                let rotated = c_ie * h0.vec3(state);
                let err = rel(h1.state(state), rotated.as_slice());
                assert!(err < 1e-14, "{state} at t = {t}: {err:e}");
                let d0 = Vector3::from_column_slice(h0.derivative(state));
                let err = rel(h1.derivative(state), (c_ie * d0).as_slice());
                assert!(err < 1e-14, "d {state}/dt at t = {t}: {err:e}");
            }
            for port in [
                "position_ecef",
                "velocity_rel_ecef",
                "dcm_body_from_ecef",
                "velocity_rel_body",
                "rate_inertial_body",
                "rate_rel_earth_body",
            ] {
                let err = rel(h1.port(port), h0.port(port));
                assert!(err < 1e-14, "{port} at t = {t}: {err:e}");
            }
            let err = rel(
                h1.derivative("rate_inertial_body"),
                h0.derivative("rate_inertial_body"),
            );
            assert!(err < 1e-14, "d omega/dt: {err:e}");
        }
    }

    // ----- initial_state = "inputs": a hand-over from another model -----

    /// Initialise `h` at time `t` (s).
    fn initialise_at(h: &mut Harness, t: f64) -> Result<(), ModelError> {
        h.inst.initialise(Buffers {
            time: t,
            stage: 0,
            inputs: &h.inputs,
            states: &mut h.states,
            outputs: &mut h.outputs,
            derivatives: &mut [],
        })
    }

    #[test]
    fn initial_state_inputs_declares_the_initial_inputs_of_six_dof_euler231() {
        let q = create(json!({"initial_state": "inputs"})).unwrap();
        let e = create_kind(EULER, json!({"initial_state": "inputs"})).unwrap();
        let initial = |h: &Harness| -> Vec<(String, u32, String, String)> {
            h.inst
                .declaration()
                .ports
                .iter()
                .filter(|p| p.role == PortRole::InitialInput)
                .map(|p| (p.name.clone(), p.size, p.unit.clone(), p.frame.clone()))
                .collect()
        };
        assert_eq!(initial(&q).len(), 4);
        assert_eq!(initial(&q), initial(&e));
        let plain = create(case_1_params()).unwrap();
        assert!(initial(&plain).is_empty());
    }

    /// Handed the outputs of a model initialised from parameters (of either kind), at a later
    /// time (the Earth rotation angle matters for the ECI states), the model has the same
    /// readable ports.
    #[test]
    fn initial_state_inputs_reproduces_the_handed_over_state() {
        let t = 5000.0;
        for kind in [QUAT, EULER] {
            let mut a = create_kind(kind, general_params()).unwrap();
            initialise_at(&mut a, t).unwrap();
            a.call(t, 0).unwrap();
            let mut b = create(json!({"initial_state": "inputs"})).unwrap();
            b.set_input("initial_position_ecef", a.port("position_ecef"));
            b.set_input("initial_velocity_rel_ecef", a.port("velocity_rel_ecef"));
            b.set_input("initial_dcm_body_from_ecef", a.port("dcm_body_from_ecef"));
            b.set_input("initial_rate_inertial_body", a.port("rate_inertial_body"));
            initialise_at(&mut b, t).unwrap();
            b.call(t, 0).unwrap();
            let mut worst = (0.0_f64, "");
            for port in SHARED_PORTS {
                let err = rel(a.port(port), b.port(port));
                if err >= worst.0 {
                    worst = (err, port);
                }
            }
            eprintln!(
                "hand-over from {kind} at t = {t} s: worst relative difference {:e} ({})",
                worst.0, worst.1
            );
            // rounding of the ECEF <-> ECI rotation and of the quaternion <-> DCM round trip
            assert!(worst.0 < 1e-13, "{kind}: {:e} in {}", worst.0, worst.1);
        }
    }

    #[test]
    fn initial_state_inputs_refuses_geodetic_params_and_bad_inputs() {
        let e = param_error(with(
            with(
                json!({"initial_state": "inputs"}),
                "euler321_deg",
                json!([0.0, 0.0, 0.0]),
            ),
            "longitude_deg",
            json!(0.0),
        ));
        for w in [
            "euler321_deg",
            "longitude_deg",
            "initial_dcm_body_from_ecef",
        ] {
            assert!(e.message.contains(w), "`{e}` lacks `{w}`");
        }
        let e = param_error(without(case_1_params(), "geodetic_altitude"));
        assert!(e.message.contains("geodetic_altitude"), "{e}");
        for (name, value, word) in [
            ("initial_dcm_body_from_ecef", vec![0.0; 9], "rotation"),
            (
                "initial_rate_inertial_body",
                vec![0.0, f64::NAN, 0.0],
                "finite",
            ),
        ] {
            let mut h = create(json!({"initial_state": "inputs"})).unwrap();
            h.set_input("initial_position_ecef", &[7e6, 0.0, 0.0]);
            h.set_input(
                "initial_dcm_body_from_ecef",
                &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            );
            h.initialise().unwrap();
            h.set_input(name, &value);
            let e = h.initialise().unwrap_err();
            assert!(
                e.message.contains(name) && e.message.contains(word),
                "{name}: {e}"
            );
        }
    }
}
