//! Model kind `six_dof_euler231`: the paper's 12-state 6-DOF equations of motion
//! ([`crate::euler231_eom`]) as a two-stage rts model.
//!
//! # States
//! | port | size | unit | frame | meaning |
//! | --- | --- | --- | --- | --- |
//! | `velocity_rel_body` | 3 | m/s | body | velocity relative to the Earth (d/dt of the ECEF position) |
//! | `geocentric_radius` | 1 | m | none | distance of the CM from the Earth's centre |
//! | `geocentric_longitude` | 1 | rad | none | longitude, east positive |
//! | `geocentric_latitude` | 1 | rad | none | geocentric latitude |
//! | `rate_inertial_body` | 3 | rad/s | body | angular velocity relative to ECI |
//! | `euler231` | 3 | rad | body<-local_vertical | 2-3-1 angles theta, psi, phi from F_V (geocentric N, E, D) |
//!
//! # Stages
//! * Stage 0 reads the states, `time`, `earth_rotation_rate` and `earth_rotation_angle` and
//!   writes the kinematic outputs `position_ecef`, `velocity_rel_ecef`, `dcm_body_from_ecef`,
//!   `position_eci`, `velocity_eci` and `rate_rel_earth_body` (`C_EI = R3(theta0 + Omega t)`
//!   with theta0 = `earth_rotation_angle`, the Earth rotation angle at t = 0 of the launch
//!   epoch; ECI = ECEF at t = 0 without one). The states are ECEF-based: the angle changes
//!   only the two ECI outputs.
//! * Stage 1 reads `gravitation_ecef`, the sums `force_body`, `moment_body`, `exhaust_tensor`,
//!   and `mass`, `inertia`, `inertia_rate`, and writes the 12 state derivatives
//!   ([`euler231_eom::derivatives`], variable-mass moments per `variable_mass_moments`).
//!
//! # Initial conditions
//! With `initial_state: "params"` (the default), `initialise` converts the geodetic parameters
//! (geodetic latitude, longitude and height, NED velocity, 3-2-1 attitude relative to geodetic
//! NED, body rates) to the states with the Earth's `earth_semi_major_axis` and
//! `earth_flattening` read from the host, so that the flight model's Earth constants are the
//! only ones used.
//!
//! With `initial_state: "inputs"` the model takes its initial state over from another model
//! (the launch rail or pad, or a previous flight phase) when it is first enabled: it declares
//! the initial inputs (read only in `initialise`, no ordering edge, source may be disabled in
//! the phase) `initial_position_ecef` (3, m, ecef), `initial_velocity_rel_ecef` (3, m/s, ecef),
//! `initial_dcm_body_from_ecef` (9, 1, "body<-ecef") and `initial_rate_inertial_body` (3, rad/s,
//! body), which the flight model connects explicitly (`"motion.initial_position_ecef":
//! "rail.position_ecef"`, ...), and sets R, mu, lambda from the position, V_rel = C_BE v_rel,
//! C_BV = C_BE C_VE^T (2-3-1 angles) and omega from them. The geodetic parameters must then be
//! absent. The DCM must be a rotation (orthonormal to [`DCM_ORTHONORMAL_TOL`], determinant +1).
//!
//! # Singularities
//! * The 2-3-1 sequence is singular at psi = +-90 deg (body x axis horizontal, pointing east or
//!   west): `derivatives` returns a [`ModelError::domain`] naming the singularity when
//!   |cos psi| < [`SINGULAR_COS_PSI`] (at a trial stage the host retries with a smaller step;
//!   a trajectory that really reaches it fails with that message), and `initialise` refuses
//!   an initial attitude on it (NESC case 9). The angle rates grow as 1/cos psi well before
//!   that, so keep |psi| clear of 90 deg; fly such trajectories (eastward pitch-over to the
//!   horizontal, tumbling bodies, orbit) with the quaternion 6-DOF model.
//! * The spherical position coordinates are singular at the poles (cos latitude <
//!   [`POLE_COS_LATITUDE`], also a domain error); the quaternion model has no such limit.
//!
//! # Tolerances
//! Default absolute tolerances (flight models override them per state): velocity
//! [`ATOL_VELOCITY`], radius [`ATOL_RADIUS`], longitude and latitude
//! [`ATOL_ANGULAR_POSITION`] (derived from a length: [`ATOL_POSITION_LENGTH`] over
//! [`ATOL_REFERENCE_RADIUS`], never a generic angle), rates [`ATOL_RATE`], Euler angles
//! [`ATOL_EULER`].

use std::cell::Cell;

use nalgebra::Vector3;
use rts_environment::geodesy::Ellipsoid;
use rts_plugin_api::{
    CreateContext, Declarer, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc, State,
};

use crate::attitude::euler231_from_dcm;
use crate::common::{two_stages, EarthInputs, EciOutputs};
use crate::euler231_eom::{self, Euler231State, StateTrig, VariableMassMoments};
use crate::initial_conditions::{self, HandedOver, Initial, InitialInputs, Params, Poles, Start};
use crate::six_dof_ports::{
    declare_rate_inertial_body, declare_rate_rel_earth_body, EcefOutputs, FlightInputs,
};

/// |cos psi| below which the 2-3-1 angle rates are treated as singular (domain error).
pub const SINGULAR_COS_PSI: f64 = 1e-9;
/// cos(geocentric latitude) below which the longitude rate is treated as singular (a pole;
/// about 6 mm from the spin axis at the Earth's radius).
pub const POLE_COS_LATITUDE: f64 = 1e-9;

pub use crate::initial_conditions::DCM_ORTHONORMAL_TOL;

/// Default absolute tolerance of `velocity_rel_body`, m/s.
pub const ATOL_VELOCITY: f64 = 1e-6;
/// Default absolute tolerance of `geocentric_radius`, m.
pub const ATOL_RADIUS: f64 = 1e-4;
/// Length from which the angular-position tolerance is derived, m.
pub const ATOL_POSITION_LENGTH: f64 = 1e-4;
/// Radius that turns [`ATOL_POSITION_LENGTH`] into an angle, m (about the Earth's radius).
pub const ATOL_REFERENCE_RADIUS: f64 = 6.4e6;
/// Default absolute tolerance of `geocentric_longitude` and `geocentric_latitude`, rad:
/// 1e-4 m over 6.4e6 m (1.6e-11 rad).
pub const ATOL_ANGULAR_POSITION: f64 = ATOL_POSITION_LENGTH / ATOL_REFERENCE_RADIUS;
/// Default absolute tolerance of `rate_inertial_body`, rad/s.
pub const ATOL_RATE: f64 = 1e-9;
/// Default absolute tolerance of `euler231`, rad.
pub const ATOL_EULER: f64 = 1e-9;

/// The `six_dof_euler231` model.
pub struct SixDofEuler231 {
    initial: Start,
    variable_mass: VariableMassMoments,
    // stage-0 inputs
    earth: EarthInputs,
    // states
    velocity_rel_body: State,
    geocentric_radius: State,
    geocentric_longitude: State,
    geocentric_latitude: State,
    rate_inertial_body: State,
    euler231: State,
    // stage-0 outputs
    ecef: EcefOutputs,
    eci: EciOutputs,
    rate_rel_earth_body: Output,
    // stage-1 inputs
    inputs: FlightInputs,
    /// The sines and cosines of the last angles seen (the bits of theta, psi, phi, longitude
    /// and latitude, and their `sin_cos`): stage 1 of an evaluation reads the states stage 0
    /// read, so it reuses stage 0's trigonometry (a pure memo: the same bits give the same
    /// values).
    trig_memo: Cell<Option<([u64; 5], StateTrig)>>,
}

impl SixDofEuler231 {
    /// Constructor of the kind: parse and check the parameters, declare the ports.
    pub fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        let initial = p.initial(Poles::Refused)?;

        let earth = EarthInputs::declare(d);

        let zeros3 = [0.0; 3];
        let velocity_rel_body = d
            .port(
                "velocity_rel_body",
                3,
                "m/s",
                "body",
                "velocity relative to the Earth (d/dt of the ECEF position), body axes, m/s",
            )
            .state(&zeros3, ATOL_VELOCITY);
        let geocentric_radius = d
            .port(
                "geocentric_radius",
                1,
                "m",
                "none",
                "distance of the CM from the Earth's centre R, m (set in initialise)",
            )
            .state(&[0.0], ATOL_RADIUS);
        let geocentric_longitude = d
            .port(
                "geocentric_longitude",
                1,
                "rad",
                "none",
                "longitude mu, east positive, rad (atol derived from 1e-4 m over 6.4e6 m)",
            )
            .state(&[0.0], ATOL_ANGULAR_POSITION);
        let geocentric_latitude = d
            .port(
                "geocentric_latitude",
                1,
                "rad",
                "none",
                "geocentric latitude lambda, rad (atol derived from 1e-4 m over 6.4e6 m)",
            )
            .state(&[0.0], ATOL_ANGULAR_POSITION);
        let rate_inertial_body = declare_rate_inertial_body(d, ATOL_RATE);
        let euler231 = d
            .port(
                "euler231",
                3,
                "rad",
                "body<-local_vertical",
                "2-3-1 Euler angles (theta, psi, phi) of the body from the geocentric local \
                 vertical F_V (N, E, D), rad; singular at psi = +-90 deg",
            )
            .state(&zeros3, ATOL_EULER);

        let ecef = EcefOutputs::declare(d);
        let eci = EciOutputs::declare(d);
        let rate_rel_earth_body = declare_rate_rel_earth_body(d);

        let inputs = FlightInputs::declare(d);

        let initial = Start::declare(initial, p.separation()?, d);

        Ok(Box::new(SixDofEuler231 {
            initial,
            variable_mass: p.variable_mass_moments,
            earth,
            velocity_rel_body,
            geocentric_radius,
            geocentric_longitude,
            geocentric_latitude,
            rate_inertial_body,
            euler231,
            ecef,
            eci,
            rate_rel_earth_body,
            inputs,
            trig_memo: Cell::new(None),
        }))
    }

    /// [`Euler231State::trig`] of `s`, from the memo when its angles are those of the last
    /// call.
    fn trig_of(&self, s: &Euler231State) -> StateTrig {
        let key = [s.theta, s.psi, s.phi, s.longitude, s.latitude].map(f64::to_bits);
        match self.trig_memo.get() {
            Some((k, trig)) if k == key => trig,
            _ => {
                let trig = s.trig();
                self.trig_memo.set(Some((key, trig)));
                trig
            }
        }
    }

    fn state_of(&self, io: &Io<'_>) -> Euler231State {
        let v = io.state(self.velocity_rel_body);
        let w = io.state(self.rate_inertial_body);
        let e = io.state(self.euler231);
        Euler231State {
            v_rel_body: Vector3::new(v[0], v[1], v[2]),
            radius: io.state_scalar(self.geocentric_radius),
            longitude: io.state_scalar(self.geocentric_longitude),
            latitude: io.state_scalar(self.geocentric_latitude),
            omega_body: Vector3::new(w[0], w[1], w[2]),
            theta: e[0],
            psi: e[1],
            phi: e[2],
        }
    }

    /// Stage 0: the kinematic outputs of the states, time and the Earth rate.
    fn kinematics(&self, io: &mut Io<'_>) {
        let s = self.state_of(io);
        let omega_earth = io.scalar(self.earth.rotation_rate);
        let trig = self.trig_of(&s);
        let c_be = trig.dcm_body_from_ecef();
        let r = trig.position_ecef(s.radius);
        let v_rel = c_be.transpose() * s.v_rel_body;
        let earth_rate = Vector3::new(0.0, 0.0, omega_earth);
        self.eci.write(io, &self.earth, &r, &v_rel);
        let w_rel = s.omega_body - c_be * earth_rate;
        self.ecef.write(io, &r, &v_rel, &c_be);
        io.set(self.rate_rel_earth_body, w_rel.as_slice());
    }

    /// Stage 1: the 12 state derivatives.
    fn state_derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let s = self.state_of(io);
        let trig = self.trig_of(&s);
        if trig.psi.1.abs() < SINGULAR_COS_PSI {
            return Err(ModelError::domain(
                "six_dof_euler231: 2-3-1 Euler angle psi reached +-90 deg (body x axis \
                 horizontal, pointing east or west), where the 2-3-1 angle rates are singular; \
                 fly this trajectory with the quaternion 6-DOF model",
            ));
        }
        if trig.latitude.1 < POLE_COS_LATITUDE {
            return Err(ModelError::domain(
                "six_dof_euler231: the vehicle is at a pole (geocentric latitude +-90 deg), \
                 where the spherical position coordinates are singular; use the quaternion \
                 6-DOF model",
            ));
        }
        if s.radius.is_nan() || s.radius <= 0.0 {
            return Err(ModelError::domain(
                "six_dof_euler231: state `geocentric_radius` is not positive",
            ));
        }
        let inputs = self.inputs.read(
            io,
            "six_dof_euler231",
            io.scalar(self.earth.rotation_rate),
            io.scalar(self.earth.rotation_angle),
            self.variable_mass,
        )?;
        let dx = euler231_eom::derivatives_with_trig(&s, &trig, &inputs);
        if !dx.iter().all(|v| v.is_finite()) {
            return Err(ModelError::domain(
                "six_dof_euler231: non-finite state derivative (singular `inertia`, or a \
                 non-finite input or state)",
            ));
        }
        io.set_derivative(self.velocity_rel_body, &dx[0..3]);
        io.set_derivative_scalar(self.geocentric_radius, dx[3]);
        io.set_derivative_scalar(self.geocentric_longitude, dx[4]);
        io.set_derivative_scalar(self.geocentric_latitude, dx[5]);
        io.set_derivative(self.rate_inertial_body, &dx[6..9]);
        io.set_derivative(self.euler231, &dx[9..12]);
        Ok(())
    }
}

/// The 12 states of the geodetic parameters on `ellipsoid`, with the Earth rate (rad/s) and
/// rotation angle at t = 0 (rad; recorded in the conditions, not used by the ECEF states).
fn state_from_params(
    ic: &Initial,
    ellipsoid: &Ellipsoid,
    omega_earth: f64,
    theta0: f64,
) -> Result<Euler231State, ModelError> {
    let s = euler231_eom::initial_state(&ic.conditions(ellipsoid, omega_earth, theta0)?);
    if s.latitude.cos() < POLE_COS_LATITUDE {
        return Err(ModelError::parameter(
            "parameter `geodetic_latitude_deg`: the initial position is at a pole of the \
             spherical position coordinates; use the quaternion 6-DOF model",
        ));
    }
    if s.psi.cos().abs() < SINGULAR_COS_PSI {
        return Err(ModelError::parameter(
            "parameter `euler321_deg`: the initial attitude has the body x axis horizontal \
             and pointing east or west (2-3-1 angle psi = +-90 deg), where the \
             six_dof_euler231 equations are singular; fly it with the quaternion 6-DOF \
             model",
        ));
    }
    Ok(s)
}

/// The 12 states of the initial inputs (`initial_state: "inputs"`): R, mu, lambda of the ECEF
/// position, V_rel = C_BE v_rel, the 2-3-1 angles of C_BV = C_BE C_VE^T, omega as given.
fn state_from_inputs(
    io: &IoMut<'_>,
    h: &InitialInputs,
    omega_earth: f64,
) -> Result<Euler231State, ModelError> {
    let HandedOver {
        position_ecef: r,
        velocity_rel_ecef: v,
        c_be,
        rate_inertial_body: w,
    } = h.read(io, "six_dof_euler231", omega_earth)?;
    let radius = r.norm();
    if radius == 0.0 {
        return Err(ModelError::model(
            "six_dof_euler231: initial input `initial_position_ecef` is the Earth's centre \
             (is it connected?)",
        ));
    }
    let longitude = r.y.atan2(r.x);
    let latitude = r.z.atan2(r.x.hypot(r.y));
    if latitude.cos() < POLE_COS_LATITUDE {
        return Err(ModelError::model(
            "six_dof_euler231: initial input `initial_position_ecef` is at a pole of the \
             spherical position coordinates; use the quaternion 6-DOF model",
        ));
    }
    let c_bv = c_be * euler231_eom::dcm_v_from_ecef(longitude, latitude).transpose();
    let (theta, psi, phi) = euler231_from_dcm(&c_bv);
    if psi.cos().abs() < SINGULAR_COS_PSI {
        return Err(ModelError::model(
            "six_dof_euler231: initial input `initial_dcm_body_from_ecef` has the body x axis \
             horizontal and pointing east or west (2-3-1 angle psi = +-90 deg), where the \
             six_dof_euler231 equations are singular; fly it with the quaternion 6-DOF model",
        ));
    }
    Ok(Euler231State {
        v_rel_body: c_be * v,
        radius,
        longitude,
        latitude,
        omega_body: w,
        theta,
        psi,
        phi,
    })
}

impl Model for SixDofEuler231 {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        let (ellipsoid, omega_earth, theta0) = self.earth.read(io, "six_dof_euler231")?;
        let s = match &self.initial {
            Start::Params(ic) => state_from_params(ic, &ellipsoid, omega_earth, theta0)?,
            Start::Inputs(h) => state_from_inputs(io, h, omega_earth)?,
        };
        io.set_state(self.velocity_rel_body, s.v_rel_body.as_slice());
        io.set_state(self.geocentric_radius, &[s.radius]);
        io.set_state(self.geocentric_longitude, &[s.longitude]);
        io.set_state(self.geocentric_latitude, &[s.latitude]);
        io.set_state(self.rate_inertial_body, s.omega_body.as_slice());
        io.set_state(self.euler231, &[s.theta, s.psi, s.phi]);
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        two_stages(
            io,
            "six_dof_euler231",
            |io| {
                self.kinematics(io);
                Ok(())
            },
            |io| self.state_derivatives(io),
        )
    }
}

/// Parameter documentation of `six_dof_euler231`.
const PARAMS: &[ParamDoc] = &[
    initial_conditions::INITIAL_STATE_DOC,
    initial_conditions::RELEASE_STATE_DOC,
    ParamDoc {
        name: "geodetic_latitude_deg",
        unit: "deg",
        doc: "initial geodetic latitude, strictly between -90 and 90 (required)",
    },
    ParamDoc {
        name: "longitude_deg",
        unit: "deg",
        doc: "initial longitude, east positive, in [-360, 360] (required)",
    },
    initial_conditions::GEODETIC_ALTITUDE_DOC,
    initial_conditions::VELOCITY_REL_NED_DOC,
    ParamDoc {
        name: "euler321_deg",
        unit: "deg",
        doc: "initial attitude [yaw, pitch, roll], 3-2-1 from geodetic NED; yaw and roll in \
              [-360, 360], pitch in [-90, 90] (required); x horizontal east or west (2-3-1 \
              singularity) is refused",
    },
    initial_conditions::RATE_INERTIAL_BODY_DOC,
    initial_conditions::RATE_REL_EARTH_BODY_DOC,
    ParamDoc {
        name: "rate_rel_ned_body_deg_s",
        unit: "deg/s",
        doc: "initial body angular velocity relative to geodetic NED (Earth rate plus \
              transport rate with the radii of curvature), body axes",
    },
    initial_conditions::VARIABLE_MASS_MOMENTS_DOC,
];

/// The `six_dof_euler231` kind.
pub const KIND: KindInfo = KindInfo {
    name: "six_dof_euler231",
    doc: "The paper's 12-state 6-DOF equations of motion over a rotating ellipsoidal Earth: \
          velocity relative to the Earth in body axes, geocentric radius, longitude and \
          latitude, inertial body rates and 2-3-1 Euler angles from the geocentric local \
          vertical, with the variable-mass moments. Stage 0 writes ECEF/ECI position and \
          velocity, C_BE and the Earth-relative body rates; stage 1 writes the derivatives from \
          gravitation (ECEF), summed forces, moments and exhaust tensors (body), mass, inertia \
          and inertia rate. Initial conditions are geodetic (NED) by default. Singular at \
          2-3-1 psi = +-90 deg (body x horizontal east or west) and at the poles: use the \
          quaternion 6-DOF model for such flights. With initial_state = \"inputs\" the \
          initial state is handed over through the initial inputs initial_position_ecef, \
          initial_velocity_rel_ecef, initial_dcm_body_from_ecef and initial_rate_inertial_body \
          (e.g. from rail_launch or pad_launch at their exit or lift-off event).",
    params: PARAMS,
    example_params: r#"{"geodetic_latitude_deg": 0.0, "longitude_deg": 0.0, "geodetic_altitude": 9144.0, "velocity_rel_ned": [0.0, 0.0, 0.0], "euler321_deg": [0.0, 0.0, 0.0], "rate_inertial_body_deg_s": [0.0, 0.0, 0.0]}"#,
    create: SixDofEuler231::create,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::euler321_from_dcm;
    use crate::common::row_major;
    use crate::test_harness::{self, *};
    use crate::LIBRARY;
    use nalgebra::Matrix3;
    use rts_environment::geodesy::{self, Ellipsoid};
    use rts_environment::gravity;
    use rts_plugin_api::decl::{PortRole, STATE_ROLES};
    use rts_plugin_api::instance::Instance;
    use rts_plugin_api::ErrorKind;
    use serde_json::json;
    use std::collections::HashMap;
    use std::path::{Path, PathBuf};

    fn create(params: serde_json::Value) -> Result<Harness, ModelError> {
        test_harness::create("six_dof_euler231", params)
    }

    fn param_error(params: serde_json::Value) -> ModelError {
        test_harness::param_error(KIND.name, params)
    }

    fn max_abs(m: &Matrix3<f64>) -> f64 {
        m.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()))
    }

    #[test]
    fn declares_the_contract_ports() {
        let h = create(case_1_params()).unwrap();
        let decl = h.inst.declaration();
        use PortRole::*;
        // (name, role, size, unit, frame, stage) from the port contract
        let expected: &[(&str, PortRole, u32, &str, &str, u32)] = &[
            ("time", Input, 1, "s", "none", 0),
            ("earth_rotation_rate", Input, 1, "rad/s", "none", 0),
            ("earth_rotation_angle", Input, 1, "rad", "none", 0),
            ("earth_semi_major_axis", Input, 1, "m", "none", 0),
            ("earth_flattening", Input, 1, "1", "none", 0),
            ("velocity_rel_body", State, 3, "m/s", "body", 0),
            ("geocentric_radius", State, 1, "m", "none", 0),
            ("geocentric_longitude", State, 1, "rad", "none", 0),
            ("geocentric_latitude", State, 1, "rad", "none", 0),
            ("rate_inertial_body", State, 3, "rad/s", "body", 0),
            ("euler231", State, 3, "rad", "body<-local_vertical", 0),
            ("position_ecef", Output, 3, "m", "ecef", 0),
            ("velocity_rel_ecef", Output, 3, "m/s", "ecef", 0),
            ("dcm_body_from_ecef", Output, 9, "1", "body<-ecef", 0),
            ("position_eci", Output, 3, "m", "eci", 0),
            ("velocity_eci", Output, 3, "m/s", "eci", 0),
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
        // the 12 states in the order of euler231_eom::STATE_NAMES
        assert_eq!(decl.len_of(&STATE_ROLES), crate::euler231_eom::STATE_LEN);
        let atol: Vec<f64> = decl
            .ports
            .iter()
            .filter(|p| p.role == State)
            .map(|p| p.atol)
            .collect();
        assert_eq!(atol, [1e-6, 1e-4, 1e-4 / 6.4e6, 1e-4 / 6.4e6, 1e-9, 1e-9]);
        // the example parameters create an instance (`rts plugins` lists its ports with them)
        let example: serde_json::Value = serde_json::from_str(KIND.example_params).unwrap();
        assert!(create(example).is_ok());
        assert_eq!(LIBRARY.name, "dynamics");
    }

    /// NESC case 1 initial conditions: stage-0 outputs against SIM 04's first row.
    #[test]
    fn case_1_initial_outputs_match_nesc_sim_04() {
        let mut h = create(case_1_params()).unwrap();
        h.initialise().unwrap();
        h.call(0.0, 0).unwrap();
        let r_eci = h.vec3("position_eci");
        let v_eci = h.vec3("velocity_eci");
        let x_ref = 20_955_646.325_5 * FT;
        let vy_ref = 1_528.109_829_05 * FT;
        let x_err = (r_eci.x - x_ref).abs() / x_ref;
        let vy_err = (v_eci.y - vy_ref).abs() / vy_ref;
        eprintln!(
            "case 1 t = 0: eiPosition_X {} ft (rel err {x_err:e}), eiVelocity_Y {} ft/s \
             (rel err {vy_err:e})",
            r_eci.x / FT,
            v_eci.y / FT
        );
        // SIM 04 prints 12 significant digits (rounding 2.4e-12 and 3.3e-12 relative); the
        // conversion itself is exact to a few ulps
        assert!(x_err < 1e-9 && vy_err < 1e-9);
        // on the equator at the prime meridian everything else is exactly zero
        assert_eq!((r_eci.y, r_eci.z, v_eci.x, v_eci.z), (0.0, 0.0, 0.0, 0.0));
        assert_eq!(h.vec3("position_ecef"), r_eci);
        assert_eq!(h.vec3("velocity_rel_ecef"), Vector3::zeros());
        // body = NED = F_V at 0 N 0 E: rows N = z_E, E = y_E, D = -x_E
        let c_be = Matrix3::from_row_slice(h.output("dcm_body_from_ecef"));
        let expected = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
        assert!(max_abs(&(c_be - expected)) < 1e-15);
        // zero inertial rate: relative to the Earth the body turns at -Omega about north
        let w_rel = h.vec3("rate_rel_earth_body");
        assert!((w_rel - Vector3::new(-OMEGA, 0.0, 0.0)).norm() < 1e-20);
        assert_eq!(h.state("geocentric_radius"), &[WGS84_A + 30_000.0 * FT]);

        // later the ECI axes have turned by Omega t relative to ECEF
        let t = 1000.0;
        h.call(t, 0).unwrap();
        let r = WGS84_A + 30_000.0 * FT;
        let (s, c) = (OMEGA * t).sin_cos();
        let r_err = (h.vec3("position_eci") - r * Vector3::new(c, s, 0.0)).norm();
        let v_err = (h.vec3("velocity_eci") - OMEGA * r * Vector3::new(-s, c, 0.0)).norm();
        // a few ulps of 6.4e6 m and of 466 m/s
        assert!(r_err < 1e-8 && v_err < 1e-12, "{r_err:e} {v_err:e}");
    }

    /// Stage 1 for a body at rest relative to the Earth under point-mass gravity, and the
    /// force, moment and variable-mass inputs.
    #[test]
    fn stage_1_derivatives_at_rest_under_point_mass_gravity() {
        let mut h = create(case_1_params()).unwrap();
        h.initialise().unwrap();
        h.call(0.0, 0).unwrap();
        let r_ecef = h.vec3("position_ecef");
        let g = gravity::point_mass_ecef(GM, &r_ecef);
        h.set_input("gravitation_ecef", g.as_slice());
        h.set_vehicle(SLUG, [3.6 * SLUG_FT2; 3]);
        h.call(0.0, 1).unwrap();
        let r = r_ecef.norm();
        let expected = GM / (r * r) - OMEGA * OMEGA * r;
        let dv = h.derivative("velocity_rel_body");
        eprintln!("at rest: dV/dt = {dv:?} m/s^2, expected [0, 0, {expected}]");
        // body axes = NED: the effective gravity points down; a few ulps of 9.77 m/s^2
        assert!(dv[0].abs() < 1e-15 && dv[1].abs() < 1e-15);
        assert!((dv[2] - expected).abs() < 1e-14 * expected);
        assert_eq!(h.derivative("geocentric_radius"), &[0.0]);
        assert_eq!(h.derivative("geocentric_longitude"), &[0.0]);
        assert_eq!(h.derivative("geocentric_latitude"), &[0.0]);
        assert_eq!(h.derivative("rate_inertial_body"), &[0.0; 3]);
        // F_V turns at Omega about north relative to the non-rotating body: dphi/dt = -Omega
        let de = h.derivative("euler231");
        assert!(de[0] == 0.0 && de[1] == 0.0 && (de[2] + OMEGA).abs() < 1e-20);

        // the summed force adds F/M and the summed moment I^-1 M (no rotation yet)
        h.set_input("force_body", &[2.0 * SLUG, -SLUG, 0.5 * SLUG]);
        h.set_input("moment_body", &[3.6 * SLUG_FT2, 0.0, -7.2 * SLUG_FT2]);
        h.call(0.0, 1).unwrap();
        let dv = h.derivative("velocity_rel_body");
        let dw = h.derivative("rate_inertial_body");
        // a few ulps
        assert!((dv[0] - 2.0).abs() < 1e-14 && (dv[1] + 1.0).abs() < 1e-14);
        assert!((dv[2] - expected - 0.5).abs() < 1e-14 * expected);
        assert!((dw[0] - 1.0).abs() < 1e-15 && dw[1] == 0.0 && (dw[2] + 2.0).abs() < 1e-15);
    }

    /// The variable_mass_moments switch reaches the rotational equation.
    #[test]
    fn variable_mass_switch() {
        check_variable_mass_switch(KIND.name);
    }

    /// NESC case 2 rates: inertial rates are taken as they are; the NESC "local" (Earth-
    /// relative) rates give the same inertial rates.
    #[test]
    fn initial_body_rates() {
        let params = with(
            case_1_params(),
            "rate_inertial_body_deg_s",
            json!([10.0, 20.0, 30.0]),
        );
        let mut h = create(params.clone()).unwrap();
        h.initialise().unwrap();
        let w: Vec<f64> = h
            .state("rate_inertial_body")
            .iter()
            .map(|x| x.to_degrees())
            .collect();
        // to_radians and back: an ulp
        assert!((w[0] - 10.0).abs() < 1e-13 && (w[1] - 20.0).abs() < 1e-13);
        assert!((w[2] - 30.0).abs() < 1e-13);

        let local = with(
            without(params, "rate_inertial_body_deg_s"),
            "rate_rel_earth_body_deg_s",
            json!([9.995_821_927, 20.0, 30.0]),
        );
        let mut h = create(local.clone()).unwrap();
        h.initialise().unwrap();
        let w: Vec<f64> = h
            .state("rate_inertial_body")
            .iter()
            .map(|x| x.to_degrees())
            .collect();
        eprintln!("case 2 from local rates: inertial {w:?} deg/s");
        // NESC's local roll rate 10 - 0.004178073 deg/s uses the workbook's Omega
        // (7.2921130e-5 rad/s); with WGS-84's 7.292115e-5 (0.0041780741 deg/s) the inertial
        // roll rate comes out 1.13e-9 deg/s high
        assert!((w[0] - 10.0 - 1.132e-9).abs() < 1e-12, "{w:?}");
        assert!((w[1] - 20.0).abs() < 1e-13 && (w[2] - 30.0).abs() < 1e-13);
        h.call(0.0, 0).unwrap();
        let w_rel = h.vec3("rate_rel_earth_body").map(f64::to_degrees);
        assert!((w_rel - Vector3::new(9.995_821_927, 20.0, 30.0)).norm() < 1e-13);

        // relative to NED at rest = relative to the Earth (no transport rate)
        let ned = with(
            without(local, "rate_rel_earth_body_deg_s"),
            "rate_rel_ned_body_deg_s",
            json!([9.995_821_927, 20.0, 30.0]),
        );
        let mut h2 = create(ned).unwrap();
        h2.initialise().unwrap();
        for (a, b) in h2
            .state("rate_inertial_body")
            .iter()
            .zip(h.state("rate_inertial_body"))
        {
            assert!((a - b).abs() < 1e-17);
        }
    }

    #[test]
    fn initial_state_at_a_general_position() {
        // 45 N 30 E, 1 km, moving and pitched: the stage-0 outputs reproduce the inputs
        let mut h = create(general_params()).unwrap();
        h.initialise().unwrap();
        h.call(0.0, 0).unwrap();
        let (lat, lon) = (45f64.to_radians(), 30f64.to_radians());
        let wgs84 = Ellipsoid::WGS84;
        let r_err = (h.vec3("position_ecef") - wgs84.geodetic_to_ecef(lat, lon, 1000.0)).norm();
        let c_ne = geodesy::dcm_ned_from_ecef(lat, lon);
        let v_ned = c_ne * h.vec3("velocity_rel_ecef");
        let v_err = (v_ned - Vector3::new(120.0, -80.0, -300.0)).norm();
        let c_bn = Matrix3::from_row_slice(h.output("dcm_body_from_ecef")) * c_ne.transpose();
        let (y, p, r) = euler321_from_dcm(&c_bn);
        let a_err =
            (Vector3::new(y, p, r).map(f64::to_degrees) - Vector3::new(60.0, 20.0, -30.0)).amax();
        let w_err = (h.vec3("rate_rel_earth_body").map(f64::to_degrees)
            - Vector3::new(1.0, -2.0, 3.0))
        .norm();
        eprintln!("general IC: r {r_err:e} m, v {v_err:e} m/s, angles {a_err:e} deg, w {w_err:e}");
        // ulps of 6.4e6 m, of 350 m/s, of angles (rad -> deg), of rates
        assert!(r_err < 1e-8 && v_err < 1e-12 && a_err < 1e-12 && w_err < 1e-14);
        // the geocentric latitude state differs from the geodetic latitude by ~0.19 deg here
        let lambda = h.state("geocentric_latitude")[0].to_degrees();
        assert!((45.0 - lambda - 0.1924).abs() < 1e-3, "{lambda}");
    }

    #[test]
    fn singular_attitude_is_a_domain_error() {
        let mut h = create(case_1_params()).unwrap();
        h.initialise().unwrap();
        h.set_vehicle(1.0, [1.0; 3]);
        h.set_state("velocity_rel_body", &[10.0, 20.0, 30.0]);
        h.set_state("rate_inertial_body", &[0.1, 0.2, 0.3]);
        for psi in [
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            3.0 * std::f64::consts::FRAC_PI_2,
            std::f64::consts::FRAC_PI_2 + 5e-10,
        ] {
            h.derivatives.fill(0.0);
            h.set_state("euler231", &[0.3, psi, -0.2]);
            h.call(0.0, 0).unwrap();
            let e = h.call(0.0, 1).unwrap_err();
            assert_eq!(e.kind, ErrorKind::Domain);
            assert!(
                e.message.contains("psi") && e.message.contains("quaternion"),
                "{e}"
            );
            // nothing written: no NaN reaches the integrator
            assert!(h.derivatives.iter().all(|d| *d == 0.0));
        }
        // just outside the threshold the derivatives are finite (and large)
        h.set_state("euler231", &[0.3, std::f64::consts::FRAC_PI_2 - 1e-8, -0.2]);
        h.call(0.0, 1).unwrap();
        assert!(h.derivatives.iter().all(|d| d.is_finite()));
        assert!(h.derivative("euler231")[0].abs() > 1e6);

        // a pole, a singular inertia and a zero mass are domain errors too
        h.set_state("euler231", &[0.3, 0.1, -0.2]);
        h.set_state("geocentric_latitude", &[std::f64::consts::FRAC_PI_2]);
        let e = h.call(0.0, 1).unwrap_err();
        assert!(
            e.kind == ErrorKind::Domain && e.message.contains("pole"),
            "{e}"
        );
        h.set_state("geocentric_latitude", &[0.1]);
        check_inertia_mass_and_stage_errors(&mut h);
    }

    #[test]
    fn initialise_refuses_the_singular_attitude_of_nesc_case_9() {
        let mut h = create(case_9_params()).unwrap();
        let e = h.initialise().unwrap_err();
        assert_eq!(e.kind, ErrorKind::Parameter);
        assert!(
            e.message.contains("euler321_deg") && e.message.contains("quaternion"),
            "{e}"
        );
    }

    #[test]
    fn parameter_errors_name_the_parameter() {
        let p = case_1_params();
        let mut cases = shared_param_error_cases(&p);
        cases.extend::<[(serde_json::Value, &[&str]); 3]>([
            (
                with(p.clone(), "longitude_deg", json!("east")),
                &["longitude_deg"],
            ),
            (
                with(p.clone(), "geodetic_latitude_deg", json!(90.0)),
                &["geodetic_latitude_deg"],
            ),
            (
                with(p.clone(), "geodetic_latitude_deg", json!(-95.0)),
                &["geodetic_latitude_deg"],
            ),
        ]);
        assert_param_errors(KIND.name, cases);
        check_earth_constants_and_altitude(KIND.name);
    }

    // ----- initial_state = "inputs": a hand-over from another model -----

    #[test]
    fn initial_state_inputs_declares_the_initial_inputs() {
        let plain = create(case_1_params()).unwrap();
        let h = create(json!({"initial_state": "inputs"})).unwrap();
        let ports = &h.inst.declaration().ports;
        let n = plain.inst.declaration().ports.len();
        // the ports of "params" first, unchanged, then the four initial inputs
        assert_eq!(&ports[..n], &plain.inst.declaration().ports[..]);
        let extra: Vec<_> = ports[n..]
            .iter()
            .map(|p| {
                (
                    p.name.as_str(),
                    p.role,
                    p.size,
                    p.unit.as_str(),
                    p.frame.as_str(),
                )
            })
            .collect();
        use PortRole::InitialInput;
        assert_eq!(
            extra,
            [
                ("initial_position_ecef", InitialInput, 3, "m", "ecef"),
                ("initial_velocity_rel_ecef", InitialInput, 3, "m/s", "ecef"),
                (
                    "initial_dcm_body_from_ecef",
                    InitialInput,
                    9,
                    "1",
                    "body<-ecef"
                ),
                (
                    "initial_rate_inertial_body",
                    InitialInput,
                    3,
                    "rad/s",
                    "body"
                ),
            ]
        );
        // explicit "params" is the default
        let explicit = create(with(case_1_params(), "initial_state", json!("params"))).unwrap();
        assert_eq!(explicit.inst.declaration(), plain.inst.declaration());
    }

    /// An instance started from the outputs of another one (the hand-over) has the same states
    /// and the same outputs and derivatives.
    #[test]
    fn initial_state_inputs_reproduces_the_handed_over_state() {
        let mut a = create(general_params()).unwrap();
        a.initialise().unwrap();
        a.call(0.0, 0).unwrap();
        let mut b = create(json!({"initial_state": "inputs"})).unwrap();
        b.set_input("initial_position_ecef", a.output("position_ecef"));
        b.set_input("initial_velocity_rel_ecef", a.output("velocity_rel_ecef"));
        b.set_input("initial_dcm_body_from_ecef", a.output("dcm_body_from_ecef"));
        b.set_input("initial_rate_inertial_body", a.state("rate_inertial_body"));
        b.initialise().unwrap();
        let mut worst = 0.0_f64;
        for (x, y) in a.states.iter().zip(&b.states) {
            worst = worst.max((x - y).abs() / x.abs().max(1.0));
        }
        assert_eq!(a.state("rate_inertial_body"), b.state("rate_inertial_body"));
        b.call(0.0, 0).unwrap();
        let (r_err, v_err) = (
            (a.vec3("position_ecef") - b.vec3("position_ecef")).norm(),
            (a.vec3("velocity_rel_ecef") - b.vec3("velocity_rel_ecef")).norm(),
        );
        let c_err = max_abs(
            &(Matrix3::from_row_slice(a.output("dcm_body_from_ecef"))
                - Matrix3::from_row_slice(b.output("dcm_body_from_ecef"))),
        );
        for h in [&mut a, &mut b] {
            h.set_vehicle(100.0, [10.0, 20.0, 30.0]);
            h.set_input("gravitation_ecef", &[-9.0, 1.0, -2.0]);
            h.set_input("force_body", &[500.0, 10.0, -20.0]);
            h.call(0.0, 1).unwrap();
        }
        let mut d_err = 0.0_f64;
        for (x, y) in a.derivatives.iter().zip(&b.derivatives) {
            d_err = d_err.max((x - y).abs() / x.abs().max(1e-3));
        }
        eprintln!(
            "hand-over: states {worst:e} (relative), position {r_err:e} m, velocity {v_err:e} \
             m/s, C_BE {c_err:e}, derivatives {d_err:e} (relative)"
        );
        // the round trip through ECEF (atan2, the 2-3-1 extraction, C_BE products) costs a few
        // ulps: 1e-15 relative of the states, of 6.4e6 m, of 350 m/s
        assert!(worst < 1e-14 && r_err < 1e-8 && v_err < 1e-12 && c_err < 1e-14);
        assert!(d_err < 1e-11, "{d_err:e}");
    }

    #[test]
    fn initial_state_inputs_refuses_geodetic_params_and_bad_inputs() {
        let e = param_error(with(
            with(
                json!({"initial_state": "inputs"}),
                "geodetic_altitude",
                json!(0.0),
            ),
            "rate_inertial_body_deg_s",
            json!([0.0, 0.0, 0.0]),
        ));
        for w in [
            "geodetic_altitude",
            "rate_inertial_body_deg_s",
            "initial_position_ecef",
        ] {
            assert!(e.message.contains(w), "`{e}` lacks `{w}`");
        }
        let e = param_error(with(case_1_params(), "initial_state", json!("state")));
        assert!(e.message.contains("initial_state"), "{e}");

        let good = |h: &mut Harness| {
            let r = Ellipsoid::WGS84.geodetic_to_ecef(0.3, 0.2, 100.0);
            h.set_input("initial_position_ecef", r.as_slice());
            h.set_input("initial_velocity_rel_ecef", &[1.0, 2.0, 3.0]);
            // body = ECEF axes: x along the spin axis is not singular here
            let c = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
            h.set_input("initial_dcm_body_from_ecef", &row_major(&c));
        };
        let mut h = create(json!({"initial_state": "inputs"})).unwrap();
        good(&mut h);
        h.initialise().unwrap();
        let cases: Vec<(&str, Vec<f64>, &str)> = vec![
            ("initial_dcm_body_from_ecef", vec![0.0; 9], "rotation"),
            (
                "initial_dcm_body_from_ecef",
                vec![-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                "rotation",
            ),
            ("initial_position_ecef", vec![0.0; 3], "centre"),
            ("initial_position_ecef", vec![0.0, 0.0, 6.4e6], "pole"),
            (
                "initial_velocity_rel_ecef",
                vec![f64::NAN, 0.0, 0.0],
                "finite",
            ),
            (
                "initial_dcm_body_from_ecef",
                // body x horizontal east at 0 N 0 E: x = ECEF y
                vec![0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0],
                "psi",
            ),
        ];
        for (name, value, word) in cases {
            let mut h = create(json!({"initial_state": "inputs"})).unwrap();
            good(&mut h);
            if word == "psi" {
                h.set_input("initial_position_ecef", &[6.4e6, 0.0, 0.0]);
            }
            h.set_input(name, &value);
            let e = h.initialise().unwrap_err();
            assert!(
                e.message.contains(name) && e.message.contains(word),
                "{name} = {value:?}: {e}"
            );
        }
    }

    // ----- NESC check-cases 1 and 2 flown through the model with RK4 -----

    /// The shared data directory: `RTS_SHARED_DIR`, or `../../../shared` from this crate.
    fn shared_dir() -> PathBuf {
        let dir = std::env::var_os("RTS_SHARED_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
        assert!(
            dir.is_dir(),
            "shared data directory {} not found (set RTS_SHARED_DIR)",
            dir.display()
        );
        dir
    }

    /// A NESC CSV: column name -> values at the 0.1 s marks (index = round(10 t)).
    fn read_nesc(case_dir: &str, file: &str) -> HashMap<String, Vec<f64>> {
        let path = shared_dir()
            .join("reference/nesc")
            .join(case_dir)
            .join(file);
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .unwrap_or_else(|| panic!("{} is empty", path.display()))
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut columns: HashMap<String, Vec<f64>> = HashMap::new();
        for line in lines.filter(|l| !l.trim().is_empty()) {
            let values: Vec<f64> = line
                .split(',')
                .map(|s| s.trim().parse().unwrap_or(f64::NAN))
                .collect();
            // times carry float32 noise (1e-6 s at 30 s); 100 Hz rows are 0.1 tenth apart
            let tenths = values[0] * 10.0;
            if (tenths - tenths.round()).abs() > 1e-3 {
                continue; // 100 Hz files: keep the 0.1 s marks
            }
            let mark = tenths.round() as usize;
            for (name, v) in header.iter().zip(&values) {
                // first occurrence wins (sim_05 repeats feVelocity_ft_s_Z at the end)
                let col = columns.entry(name.clone()).or_default();
                if col.len() == mark {
                    col.push(*v);
                }
            }
        }
        for (name, col) in &columns {
            assert_eq!(col.len(), 301, "{}: column {name}", path.display());
        }
        columns
    }

    /// The quantities NESC reports, from the model's stage-0 outputs and states.
    struct Row {
        altitude_ft: f64,
        longitude_deg: f64,
        latitude_deg: f64,
        v_ned_ft_s: Vector3<f64>,
        ypr_deg: Vector3<f64>,
        rates_deg_s: Vector3<f64>,
    }

    fn nesc_row(h: &Harness) -> Row {
        let g = Ellipsoid::WGS84.ecef_to_geodetic(&h.vec3("position_ecef"));
        let c_ne = geodesy::dcm_ned_from_ecef(g.latitude, g.longitude);
        let c_bn = Matrix3::from_row_slice(h.output("dcm_body_from_ecef")) * c_ne.transpose();
        let (y, p, r) = euler321_from_dcm(&c_bn);
        Row {
            altitude_ft: g.height / FT,
            longitude_deg: g.longitude.to_degrees(),
            latitude_deg: g.latitude.to_degrees(),
            v_ned_ft_s: c_ne * h.vec3("velocity_rel_ecef") / FT,
            ypr_deg: Vector3::new(y, p, r).map(f64::to_degrees),
            rates_deg_s: Vector3::from_column_slice(h.state("rate_inertial_body"))
                .map(f64::to_degrees),
        }
    }

    /// One host-like derivative evaluation: stage 0, the Earth model (J2 gravitation of the
    /// core sims' constants), stage 1.
    fn evaluate(h: &mut Harness, t: f64, x: &[f64]) -> Vec<f64> {
        h.states.copy_from_slice(x);
        h.call(t, 0).unwrap();
        let g = gravity::j2_ecef(GM, WGS84_A, J2, &h.vec3("position_ecef"));
        h.set_input("gravitation_ecef", g.as_slice());
        h.call(t, 1).unwrap();
        h.derivatives.clone()
    }

    /// Fly 30 s with classical RK4 at `step` s, calling `each` at every 0.1 s mark.
    fn fly(h: &mut Harness, step: f64, mut each: impl FnMut(usize, &Harness)) {
        let per_mark = (0.1 / step).round() as usize;
        let mut x = h.states.clone();
        h.states.copy_from_slice(&x);
        h.call(0.0, 0).unwrap();
        each(0, h);
        for mark in 1..=300 {
            for k in 0..per_mark {
                let t = ((mark - 1) * per_mark + k) as f64 * step;
                let k1 = evaluate(h, t, &x);
                let y: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * step * b).collect();
                let k2 = evaluate(h, t + 0.5 * step, &y);
                let y: Vec<f64> = x.iter().zip(&k2).map(|(a, b)| a + 0.5 * step * b).collect();
                let k3 = evaluate(h, t + 0.5 * step, &y);
                let y: Vec<f64> = x.iter().zip(&k3).map(|(a, b)| a + step * b).collect();
                let k4 = evaluate(h, t + step, &y);
                for i in 0..x.len() {
                    x[i] += step / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            h.states.copy_from_slice(&x);
            h.call(mark as f64 * 0.1, 0).unwrap();
            each(mark, h);
        }
    }

    fn wrap_deg(a: f64) -> f64 {
        (a + 180.0).rem_euclid(360.0) - 180.0
    }

    /// NESC case 1 (dragless sphere over the rotating WGS-84 ellipsoid with J2) against the
    /// mean of SIMs 04, 05, 06 at every 0.1 s mark.
    #[test]
    fn nesc_case_1_flown_through_the_model() {
        let sims: Vec<_> = [
            "Atmos_01_sim_04.csv",
            "Atmos_01_sim_05.csv",
            "Atmos_01_sim_06.csv",
        ]
        .iter()
        .map(|f| read_nesc("Atmos_01_DroppedSphere", f))
        .collect();
        let mean =
            |name: &str, i: usize| sims.iter().map(|s| s[name][i]).sum::<f64>() / sims.len() as f64;
        let mut h = create(case_1_params()).unwrap();
        h.set_vehicle(SLUG, [3.6 * SLUG_FT2; 3]);
        h.initialise().unwrap();
        let (mut e_alt, mut e_v, mut e_ang, mut e_lon) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        fly(&mut h, 0.01, |i, h| {
            let row = nesc_row(h);
            e_alt = e_alt.max((row.altitude_ft - mean("altitudeMsl_ft", i)).abs());
            for (k, c) in ["X", "Y", "Z"].iter().enumerate() {
                let r = mean(&format!("feVelocity_ft_s_{c}"), i);
                e_v = e_v.max((row.v_ned_ft_s[k] - r).abs());
            }
            for (k, c) in ["Yaw", "Pitch", "Roll"].iter().enumerate() {
                let r = mean(&format!("eulerAngle_deg_{c}"), i);
                e_ang = e_ang.max(wrap_deg(row.ypr_deg[k] - r).abs());
            }
            e_lon = e_lon.max((row.longitude_deg - mean("longitude_deg", i)).abs());
            e_lon = e_lon.max((row.latitude_deg - mean("latitude_deg", i)).abs());
            assert!(row.rates_deg_s.norm() == 0.0);
        });
        eprintln!(
            "NESC case 1 vs mean(04, 05, 06), 0-30 s: altitude {e_alt:e} ft, NED velocity \
             {e_v:e} ft/s, Euler {e_ang:e} deg, lat/lon {e_lon:e} deg"
        );
        // the brief's accuracy targets; the core sims spread 3e-6 ft, 4.7e-9 ft/s, 9e-13 deg
        // (README) and RK4 at 0.01 s is exact to ~1e-12 on this smooth 30 s fall
        assert!(e_alt < 1e-4 && e_v < 1e-6 && e_ang < 1e-7 && e_lon < 1e-7);
    }

    /// NESC case 2 (torque-free tumbling brick) against SIM 04 (README: SIMs 01 and 04 match
    /// an independent torque-free solution to 3e-9 deg).
    #[test]
    fn nesc_case_2_flown_through_the_model() {
        let sim = read_nesc("Atmos_02_TumblingBrickNoDamping", "Atmos_02_sim_04.csv");
        let params = with(
            case_1_params(),
            "rate_inertial_body_deg_s",
            json!([10.0, 20.0, 30.0]),
        );
        let mut h = create(params).unwrap();
        h.set_vehicle(
            0.155_404_754 * SLUG,
            [
                0.001_894_22 * SLUG_FT2,
                0.006_211_019 * SLUG_FT2,
                0.007_194_665 * SLUG_FT2,
            ],
        );
        h.initialise().unwrap();
        let (mut e_alt, mut e_v, mut e_ang, mut e_rate) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        fly(&mut h, 0.0025, |i, h| {
            let row = nesc_row(h);
            e_alt = e_alt.max((row.altitude_ft - sim["altitudeMsl_ft"][i]).abs());
            for (k, c) in ["X", "Y", "Z"].iter().enumerate() {
                let r = sim[&format!("feVelocity_ft_s_{c}")][i];
                e_v = e_v.max((row.v_ned_ft_s[k] - r).abs());
            }
            for (k, c) in ["Yaw", "Pitch", "Roll"].iter().enumerate() {
                let r = sim[&format!("eulerAngle_deg_{c}")][i];
                e_ang = e_ang.max(wrap_deg(row.ypr_deg[k] - r).abs());
            }
            for (k, c) in ["Roll", "Pitch", "Yaw"].iter().enumerate() {
                let r = sim[&format!("bodyAngularRateWrtEi_deg_s_{c}")][i];
                e_rate = e_rate.max((row.rates_deg_s[k] - r).abs());
            }
        });
        eprintln!(
            "NESC case 2 vs SIM 04, 0-30 s: altitude {e_alt:e} ft, NED velocity {e_v:e} ft/s, \
             Euler {e_ang:e} deg, rates {e_rate:e} deg/s"
        );
        // SIM 04 prints 12 significant digits: 1e-10 deg of -56 deg, 1e-8 ft of 2e4 ft;
        // the brief's targets 1e-4 ft, 1e-6 ft/s, 1e-7 deg
        assert!(e_alt < 1e-4 && e_v < 1e-6 && e_ang < 1e-7 && e_rate < 1e-7);
    }
    /// A launch epoch (`earth_rotation_angle` theta0) changes only the ECI outputs, by
    /// R3(theta0 + Omega t)^T instead of R3(Omega t)^T: the states are ECEF-based, so every
    /// state, derivative and Earth-relative output is bit-for-bit that of theta0 = 0.
    /// Tolerance on the ECI outputs 1e-14 relative: one more rotation's rounding.
    #[test]
    fn the_earth_rotation_angle_changes_the_eci_outputs_only() {
        let theta0 = 2.345_f64;
        let t = 100.0;
        let mut hs = Vec::new();
        for angle in [0.0, theta0] {
            let mut h = create(general_params()).unwrap();
            h.set_input("earth_rotation_angle", &[angle]);
            h.initialise().unwrap();
            h.set_vehicle(30.0, [2.0, 3.0, 4.0]);
            h.set_input("gravitation_ecef", &[-3.0, 4.0, -8.0]);
            h.eval(t).unwrap();
            hs.push(h);
        }
        let (h0, h1) = (&hs[0], &hs[1]);
        assert_eq!(h0.states, h1.states);
        assert_eq!(h0.derivatives, h1.derivatives);
        for port in [
            "position_ecef",
            "velocity_rel_ecef",
            "dcm_body_from_ecef",
            "rate_rel_earth_body",
        ] {
            assert_eq!(h0.output(port), h1.output(port), "{port}");
        }
        let turn = crate::attitude::r3(-theta0);
        for port in ["position_eci", "velocity_eci"] {
            let expected = turn * h0.vec3(port);
            let err = (h1.vec3(port) - expected).norm() / expected.norm();
            assert!(err < 1e-14, "{port}: {err:e}");
        }
    }
}
