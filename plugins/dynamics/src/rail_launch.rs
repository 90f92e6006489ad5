//! Model kind `rail_launch`: the vehicle slides along a straight launch rail fixed to the Earth,
//! one degree of freedom, until a declared point of it leaves the rail (models.md, "Launch
//! phases").
//!
//! # Geometry
//! The rail is a straight line fixed in ECEF. Its lower end is given geodetically
//! (`geodetic_latitude_deg`, `longitude_deg`, `geodetic_altitude` above the ellipsoid of
//! `sim.earth_semi_major_axis` and `sim.earth_flattening`), and its direction by `elevation_deg`
//! and `azimuth_deg` in the geodetic NED frame of that point:
//! `s_ned = [cos el cos az, cos el sin az, -sin el]`, `s = C_NE^T s_ned` (ECEF, unit).
//! **The vehicle's centre of mass starts at the given point** (distance 0) and its position is
//! `r = r0 + rail_distance s`.
//!
//! The body x axis lies along the rail (towards the upper end); the body attitude is the 3-2-1
//! sequence (yaw, pitch, roll) = (`azimuth_deg`, `elevation_deg`, `roll_deg`) from the NED of the
//! lower end (at elevation 90 deg only azimuth + roll matter). The body is fixed to the Earth:
//! its rate relative to the Earth is zero and its inertial rate is the Earth rate,
//! `rate_inertial_body = C_BE [0, 0, Omega]`.
//!
//! `exit_distance` is the distance the vehicle travels until the declared point (e.g. the aft
//! rail shoe) leaves the rail, i.e. the rail length above that point's initial position. The
//! event indicator `exit` = `rail_distance - exit_distance` (direction up) fires there; a flight
//! model ends the rail phase with `"until": {"event": "<instance>.exit"}` and hands the state
//! over to a free-flight kind through its initial inputs (see `six_dof_euler231`,
//! `initial_state: "inputs"`).
//!
//! # Equation along the rail
//! In ECEF (rotating with the Earth at Omega = [0, 0, Omega]), with F the summed force
//! (`force_body`, rotated by C_BE^T), g the gravitation (`gravitation_ecef`, no centrifugal
//! part) and m the mass:
//!
//! ```text
//! d(rail_distance)/dt = rail_speed
//! d(rail_speed)/dt    = a_s - friction / m,   a_s = s . (F/m + g - Omega x (Omega x r))
//! ```
//!
//! The Coriolis acceleration -2 Omega x (rail_speed s) is normal to s and so has no along-rail
//! component; it does press the vehicle against the rail and is part of the normal force:
//! `N = m |(F/m + g - Omega x (Omega x r) - 2 Omega x v) - a_s s|` (the component normal to the
//! rail of everything but the rail's reaction). Friction (`friction_coefficient` mu, default 0)
//! is Coulomb friction of magnitude mu N opposing the motion: `-mu N sign(rail_speed)` when
//! moving; when momentarily at rest above the lower end, static friction holds the vehicle
//! while |a_s| <= mu N / m and otherwise reduces a_s by mu N / m.
//!
//! # The lower end is a stop
//! The vehicle cannot slide back below its start. While `rail_distance <= 0` and
//! `rail_speed <= 0` (at the stop) the acceleration is `max(0, a_s - mu N / m)`: it stays at
//! rest until the net along-rail force pushes it up the rail (e.g. until the thrust exceeds the
//! along-rail weight and the friction). This is continuous in time: `max(0, a)` is a
//! continuous function of a, which is continuous in time when the force is, so the rate of
//! change of the speed has a kink, not a jump, at the moment the vehicle starts to move; and
//! held at rest the states stay exactly 0 (every Runge-Kutta stage from the zero state with
//! zero derivatives is the zero state). Inside the stop region the same formula is used for a
//! trial stage that dips to a slightly negative distance or speed, so the right-hand side is
//! continuous in the speed there. A vehicle that slides back down from above is not stopped
//! (the impact on the stop is not modelled): `derivatives` returns a domain error once
//! `rail_distance < -`[`STOP_DOMAIN_DISTANCE`] (a trial step is retried smaller; a trajectory
//! that really gets there fails with that message).
//!
//! # Stages
//! * Stage 0 reads the states, `time`, `earth_rotation_rate` and `earth_rotation_angle` and
//!   writes the ports every dynamics kind writes — `position_ecef`, `velocity_rel_ecef`, `dcm_body_from_ecef`,
//!   `position_eci`, `velocity_eci`, `rate_rel_earth_body` (zero) — plus the outputs
//!   `velocity_rel_body` (= [rail_speed, 0, 0]) and `rate_inertial_body` (which the 6-DOF kinds
//!   hold as states), and the event indicator `exit`. `C_EI = R3(theta0 + Omega t)` with
//!   theta0 = `earth_rotation_angle` (ECI = ECEF at t = 0 without a launch epoch).
//! * Stage 1 reads `force_body` (sum), `gravitation_ecef` and `mass` and writes the two state
//!   derivatives.
//!
//! `earth_semi_major_axis` and `earth_flattening` are read in `initialise` (geodetic -> ECEF).
//!
//! Because it writes the port names of the 6-DOF kinds, enable it in phases where no 6-DOF
//! kind is enabled (list the phase's `models`): an input resolves by port name to the unique
//! producer enabled in the phase.

use nalgebra::{Matrix3, Vector3};
use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Direction, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc,
    State,
};

use crate::attitude::dcm_321;
use crate::common::{in_range, row_major, two_stages, EarthInputs};
use crate::launch_site::{KinematicOutputs, LaunchInputs, Site};

/// Default absolute tolerance of `rail_distance`, m.
pub const ATOL_DISTANCE: f64 = 1e-6;
/// Default absolute tolerance of `rail_speed`, m/s.
pub const ATOL_SPEED: f64 = 1e-6;
/// How far below the lower end of the rail (m) the distance may dip (trial stages) before
/// `derivatives` reports that the vehicle slid back off the stop (a domain error).
pub const STOP_DOMAIN_DISTANCE: f64 = 1e-3;

/// Along-rail acceleration (m/s^2) of the stop-and-friction rules of the module docs, from the
/// states (distance m, speed m/s), the along-rail specific force `along` = a_s (m/s^2) and the
/// friction deceleration magnitude `friction` = mu N / m (m/s^2, >= 0).
pub fn rail_acceleration(distance: f64, speed: f64, along: f64, friction: f64) -> f64 {
    if distance <= 0.0 && speed <= 0.0 {
        // at the lower stop: held until the net force pushes the vehicle up the rail
        (along - friction).max(0.0)
    } else if speed > 0.0 {
        along - friction
    } else if speed < 0.0 {
        along + friction
    } else if along > friction {
        // momentarily at rest above the stop: static friction holds up to mu N
        along - friction
    } else if along < -friction {
        along + friction
    } else {
        0.0
    }
}

/// The `rail_launch` model.
pub struct RailLaunch {
    site: Site,
    /// C_BN of the rail (3-2-1 azimuth, elevation, roll).
    c_bn: Matrix3<f64>,
    exit_distance: f64,
    friction_coefficient: f64,
    // geometry, set in initialise
    r0: Vector3<f64>,
    s: Vector3<f64>,
    c_be: Matrix3<f64>,
    c_be_row_major: [f64; 9],
    // ports
    earth: EarthInputs,
    distance: State,
    speed: State,
    kinematics: KinematicOutputs,
    exit: Output,
    inputs: LaunchInputs,
}

impl RailLaunch {
    /// Constructor of the kind: parse and check the parameters, declare the ports.
    pub fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "rail_launch", PARAMS)?;
        let site = Site::from_params(&p)?;
        let elevation = in_range(
            "elevation_deg",
            p.required("elevation_deg")?,
            0.0,
            90.0,
            "deg",
        )?;
        let azimuth = in_range(
            "azimuth_deg",
            p.required("azimuth_deg")?,
            -360.0,
            360.0,
            "deg",
        )?;
        let roll = in_range(
            "roll_deg",
            p.optional("roll_deg")?.unwrap_or(0.0),
            -360.0,
            360.0,
            "deg",
        )?;
        let exit_distance: f64 = p.required("exit_distance")?;
        if !(exit_distance.is_finite() && exit_distance > 0.0) {
            return Err(ModelError::parameter(format!(
                "parameter `exit_distance` must be a positive distance (m), got {exit_distance}"
            )));
        }
        let friction_coefficient: f64 = p.optional("friction_coefficient")?.unwrap_or(0.0);
        if !(friction_coefficient.is_finite() && friction_coefficient >= 0.0) {
            return Err(ModelError::parameter(format!(
                "parameter `friction_coefficient` must be finite and >= 0, got \
                 {friction_coefficient}"
            )));
        }
        let c_bn = dcm_321(
            azimuth.to_radians(),
            elevation.to_radians(),
            roll.to_radians(),
        );

        let earth = EarthInputs::declare(d);
        let distance = d
            .port(
                "rail_distance",
                1,
                "m",
                "none",
                "distance travelled along the rail from the lower end, m",
            )
            .state(&[0.0], ATOL_DISTANCE);
        let speed = d
            .port(
                "rail_speed",
                1,
                "m/s",
                "none",
                "speed along the rail (towards the upper end) relative to the Earth, m/s",
            )
            .state(&[0.0], ATOL_SPEED);
        let kinematics = KinematicOutputs::declare(d);
        let exit = d
            .port(
                "exit",
                1,
                "m",
                "none",
                "rail_distance - exit_distance: fires (up) when the declared point leaves the \
                 rail",
            )
            .event(Direction::Up);
        let inputs = LaunchInputs::declare(d);
        Ok(Box::new(RailLaunch {
            site,
            c_bn,
            exit_distance,
            friction_coefficient,
            r0: Vector3::zeros(),
            s: Vector3::zeros(),
            c_be: Matrix3::zeros(),
            c_be_row_major: [0.0; 9],
            earth,
            distance,
            speed,
            kinematics,
            exit,
            inputs,
        }))
    }

    fn kinematics(&self, io: &mut Io<'_>) {
        let d = io.state_scalar(self.distance);
        let v = io.state_scalar(self.speed);
        let r = self.r0 + d * self.s;
        let v_rel = v * self.s;
        self.kinematics.write(
            io,
            &self.earth,
            &r,
            &v_rel,
            &self.c_be,
            &self.c_be_row_major,
        );
        io.set_scalar(self.exit, d - self.exit_distance);
    }

    fn state_derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let d = io.state_scalar(self.distance);
        let v = io.state_scalar(self.speed);
        if d < -STOP_DOMAIN_DISTANCE {
            return Err(ModelError::domain(
                "rail_launch: the vehicle slid back down the rail past its lower end (more \
                 than 1 mm below the start); the impact on the stop is not modelled",
            ));
        }
        let m = self.inputs.mass(io, "rail_launch")?;
        let omega = Vector3::new(0.0, 0.0, io.scalar(self.earth.rotation_rate));
        let r = self.r0 + d * self.s;
        let force = self.c_be.transpose() * Vector3::from(io.vector3(self.inputs.force_body));
        let specific = force * (1.0 / m) + Vector3::from(io.vector3(self.inputs.gravitation_ecef))
            - omega.cross(&omega.cross(&r));
        let along = self.s.dot(&specific);
        // Frictionless (the default): no normal force needed. A non-finite normal force comes
        // from a non-finite specific force or rotation rate, which `along` carries too.
        let friction = if self.friction_coefficient == 0.0 {
            0.0
        } else {
            let normal = specific - along * self.s - 2.0 * omega.cross(&(v * self.s));
            self.friction_coefficient * normal.norm()
        };
        let a = rail_acceleration(d, v, along, friction);
        if !(a.is_finite() && friction.is_finite()) {
            return Err(ModelError::domain(
                "rail_launch: non-finite along-rail acceleration (non-finite force, \
                 gravitation or state)",
            ));
        }
        io.set_derivative_scalar(self.distance, v);
        io.set_derivative_scalar(self.speed, a);
        Ok(())
    }
}

impl Model for RailLaunch {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        let (ellipsoid, _, _) = self.earth.read(io, "rail_launch")?;
        let (r0, c_ne) = self.site.on(&ellipsoid)?;
        self.r0 = r0;
        self.c_be = self.c_bn * c_ne;
        self.c_be_row_major = row_major(&self.c_be);
        // body x along the rail: the first row of C_BE is the rail direction in ECEF
        self.s = self.c_be.row(0).transpose();
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        two_stages(
            io,
            "rail_launch",
            |io| {
                self.kinematics(io);
                Ok(())
            },
            |io| self.state_derivatives(io),
        )
    }
}

/// Parameter documentation of `rail_launch`.
const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "geodetic_latitude_deg",
        unit: "deg",
        doc: "geodetic latitude of the rail's lower end, where the vehicle's CM starts, in \
              [-90, 90] (required)",
    },
    ParamDoc {
        name: "longitude_deg",
        unit: "deg",
        doc: "longitude of the rail's lower end, east positive, in [-360, 360] (required)",
    },
    ParamDoc {
        name: "geodetic_altitude",
        unit: "m",
        doc: "height of the rail's lower end (the CM's start) above the ellipsoid of \
              sim.earth_semi_major_axis and sim.earth_flattening (required)",
    },
    ParamDoc {
        name: "elevation_deg",
        unit: "deg",
        doc: "rail elevation above the local geodetic horizontal at the lower end, in [0, 90] \
              (required)",
    },
    ParamDoc {
        name: "azimuth_deg",
        unit: "deg",
        doc: "rail azimuth from geodetic north towards east, in [-360, 360] (required)",
    },
    ParamDoc {
        name: "exit_distance",
        unit: "m",
        doc: "distance the vehicle travels along the rail until the declared point (e.g. the \
              aft rail shoe) leaves the rail, > 0 (required); event `exit` fires there",
    },
    ParamDoc {
        name: "friction_coefficient",
        unit: "1",
        doc: "Coulomb friction coefficient mu: friction mu |N| opposing the motion, N the \
              force normal to the rail (default 0)",
    },
    ParamDoc {
        name: "roll_deg",
        unit: "deg",
        doc: "roll of the body about the rail axis: the 3-2-1 roll of the body relative to \
              geodetic NED after yaw = azimuth and pitch = elevation (default 0)",
    },
];

/// The `rail_launch` kind.
pub const KIND: KindInfo = KindInfo {
    name: "rail_launch",
    doc: "Launch rail: one degree of freedom along a straight rail fixed to the Earth, from \
          its lower end (geodetic latitude, longitude, height; where the CM starts) in the \
          direction of elevation and azimuth (geodetic NED), body x along the rail, body fixed \
          to the Earth. States rail_distance (m) and rail_speed (m/s, relative to the Earth); \
          d(speed)/dt = s.(F/m + g - Omega x (Omega x r)) minus Coulomb friction mu |N| / m; the \
          lower end is a stop (held at rest while the net along-rail force does not push the \
          vehicle up). Stage 0 writes the ports of the 6-DOF kinds (position_ecef, \
          velocity_rel_ecef, dcm_body_from_ecef, position_eci, velocity_eci, \
          rate_rel_earth_body = 0) and velocity_rel_body, rate_inertial_body (the Earth rate); \
          event `exit` (up) = rail_distance - exit_distance. Stage 1 reads force_body (sum), \
          gravitation_ecef and mass.",
    params: PARAMS,
    example_params: r#"{"geodetic_latitude_deg": 67.89, "longitude_deg": 21.1, "geodetic_altitude": 330.0, "elevation_deg": 85.0, "azimuth_deg": 0.0, "exit_distance": 12.0}"#,
    create: RailLaunch::create,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::euler321_from_dcm;
    use crate::euler231_eom::{dcm_ecef_from_eci, dcm_ned_from_ecef};
    use crate::test_harness::*;
    use rts_environment::geodesy::Ellipsoid;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::Instance;
    use rts_plugin_api::ErrorKind;
    use serde_json::json;

    fn params() -> serde_json::Value {
        json!({
            "geodetic_latitude_deg": 67.89,
            "longitude_deg": 21.1,
            "geodetic_altitude": 330.0,
            "elevation_deg": 80.0,
            "azimuth_deg": 30.0,
            "exit_distance": 12.0
        })
    }

    #[test]
    fn declares_the_ports_of_the_free_flight_kinds() {
        let h = create("rail_launch", params()).unwrap();
        let decl = h.inst.declaration();
        use PortRole::*;
        let expected: &[(&str, PortRole, u32, &str, &str, u32)] = &[
            ("time", Input, 1, "s", "none", 0),
            ("earth_rotation_rate", Input, 1, "rad/s", "none", 0),
            ("earth_rotation_angle", Input, 1, "rad", "none", 0),
            ("earth_semi_major_axis", Input, 1, "m", "none", 0),
            ("earth_flattening", Input, 1, "1", "none", 0),
            ("rail_distance", State, 1, "m", "none", 0),
            ("rail_speed", State, 1, "m/s", "none", 0),
            ("position_ecef", Output, 3, "m", "ecef", 0),
            ("velocity_rel_ecef", Output, 3, "m/s", "ecef", 0),
            ("dcm_body_from_ecef", Output, 9, "1", "body<-ecef", 0),
            ("position_eci", Output, 3, "m", "eci", 0),
            ("velocity_eci", Output, 3, "m/s", "eci", 0),
            ("rate_rel_earth_body", Output, 3, "rad/s", "body", 0),
            ("velocity_rel_body", Output, 3, "m/s", "body", 0),
            ("rate_inertial_body", Output, 3, "rad/s", "body", 0),
            ("exit", Event, 1, "m", "none", 0),
            ("force_body", SumInput, 3, "N", "body", 1),
            ("gravitation_ecef", Input, 3, "m/s^2", "ecef", 1),
            ("mass", Input, 1, "kg", "none", 1),
        ];
        assert_ports(decl, expected);
        let exit = decl.ports.iter().find(|p| p.name == "exit").unwrap();
        assert_eq!(exit.direction, Some(rts_plugin_api::Direction::Up));
        // the ports shared with six_dof_euler231 have its units and frames (so that readers
        // wire to either): compare with an instance of it
        let six = create(
            "six_dof_euler231",
            json!({"geodetic_latitude_deg": 0.0, "longitude_deg": 0.0, "geodetic_altitude": 0.0,
                   "velocity_rel_ned": [0.0, 0.0, 0.0], "euler321_deg": [0.0, 0.0, 0.0],
                   "rate_inertial_body_deg_s": [0.0, 0.0, 0.0]}),
        )
        .unwrap();
        for p in decl.ports.iter().filter(|p| p.role != Event) {
            if let Some(q) = six
                .inst
                .declaration()
                .ports
                .iter()
                .find(|q| q.name == p.name)
            {
                assert_eq!(
                    (p.size, &p.unit, &p.frame, p.stage),
                    (q.size, &q.unit, &q.frame, q.stage),
                    "{}",
                    p.name
                );
            }
        }
        let example: serde_json::Value = serde_json::from_str(KIND.example_params).unwrap();
        assert!(create("rail_launch", example).is_ok());
    }

    /// Position, direction, attitude, velocity and rates of the rail at a general site.
    #[test]
    fn geometry_of_the_rail() {
        let mut h = create("rail_launch", with(params(), "roll_deg", json!(-40.0))).unwrap();
        h.initialise().unwrap();
        let (lat, lon) = (67.89_f64.to_radians(), 21.1_f64.to_radians());
        let (el, az) = (80_f64.to_radians(), 30_f64.to_radians());
        let r0 = Ellipsoid::WGS84.geodetic_to_ecef(lat, lon, 330.0);
        let c_ne = dcm_ned_from_ecef(lon, lat);
        let s_ned = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), -el.sin());
        let s = c_ne.transpose() * s_ned;

        h.call(0.0, 0).unwrap();
        // at rest at the lower end: ulps of 6.4e6 m
        assert!((h.vec3("position_ecef") - r0).norm() < 1e-8);
        assert_eq!(h.vec3("velocity_rel_ecef"), Vector3::zeros());
        assert_eq!(h.output("exit"), &[-12.0]);

        h.set_state("rail_distance", &[5.0]);
        h.set_state("rail_speed", &[20.0]);
        let t = 100.0;
        h.call(t, 0).unwrap();
        let r = r0 + 5.0 * s;
        let r_err = (h.vec3("position_ecef") - r).norm();
        let v_err = (h.vec3("velocity_rel_ecef") - 20.0 * s).norm();
        // velocity in body axes is [speed, 0, 0]; Earth-relative rate zero
        let vb_err = (h.vec3("velocity_rel_body") - Vector3::new(20.0, 0.0, 0.0)).norm();
        assert_eq!(h.vec3("rate_rel_earth_body"), Vector3::zeros());
        assert_eq!(h.output("exit"), &[5.0 - 12.0]);
        // attitude: 3-2-1 from geodetic NED = (azimuth, elevation, roll)
        let c_be = h.mat3("dcm_body_from_ecef");
        let (y, p, ro) = euler321_from_dcm(&(c_be * c_ne.transpose()));
        let a_err =
            (Vector3::new(y, p, ro).map(f64::to_degrees) - Vector3::new(30.0, 80.0, -40.0)).amax();
        let orth = (c_be * c_be.transpose() - Matrix3::identity()).amax();
        // inertial rate = Earth rate in body axes
        let w_err = (h.vec3("rate_inertial_body") - c_be * Vector3::new(0.0, 0.0, OMEGA)).norm();
        // ECI: turned by Omega t about z; inertial velocity adds Omega x r
        let c_ie = dcm_ecef_from_eci(t, OMEGA, 0.0).transpose();
        let ri_err = (h.vec3("position_eci") - c_ie * r).norm();
        let vi = c_ie * (20.0 * s + Vector3::new(0.0, 0.0, OMEGA).cross(&r));
        let vi_err = (h.vec3("velocity_eci") - vi).norm();
        eprintln!(
            "rail geometry: r {r_err:e} m, v {v_err:e}, v_body {vb_err:e} m/s, angles {a_err:e} \
             deg, orthogonality {orth:e}, w {w_err:e} rad/s, eci {ri_err:e} m {vi_err:e} m/s"
        );
        // a few ulps of 6.4e6 m, of 20 m/s and 180 m/s, of the angles (rad -> deg)
        assert!(r_err < 1e-8 && v_err < 1e-13 && vb_err < 1e-13);
        assert!(a_err < 1e-12 && orth < 1e-15 && w_err < 1e-19);
        assert!(ri_err < 1e-8 && vi_err < 1e-12);
    }

    /// Along-rail acceleration at the equator on a vertical rail over a rotating sphere:
    /// a = T/m - GM/r^2 + Omega^2 r exactly (centrifugal included, Coriolis normal to s).
    #[test]
    fn along_rail_acceleration_includes_the_centrifugal_term() {
        let p = json!({
            "geodetic_latitude_deg": 0.0, "longitude_deg": 0.0, "geodetic_altitude": 0.0,
            "elevation_deg": 90.0, "azimuth_deg": 0.0, "exit_distance": 10.0
        });
        let mut h = create("rail_launch", p).unwrap();
        h.set_input("earth_flattening", &[0.0]);
        h.initialise().unwrap();
        let (m, thrust) = (50.0, 2000.0);
        h.set_input("mass", &[m]);
        h.set_input("force_body", &[thrust, 0.0, 0.0]);
        for (d, v) in [(0.0, 0.0), (3.0, 15.0)] {
            h.set_state("rail_distance", &[d]);
            h.set_state("rail_speed", &[v]);
            let r = WGS84_A + d;
            h.set_input("gravitation_ecef", &[-GM / (r * r), 0.0, 0.0]);
            h.eval(0.0).unwrap();
            let expected = thrust / m - GM / (r * r) + OMEGA * OMEGA * r;
            let got = h.derivative("rail_speed")[0];
            eprintln!("vertical rail at the equator, d = {d}: {got} m/s^2 (expected {expected})");
            // a few ulps of 40 m/s^2
            assert!((got - expected).abs() < 1e-13, "{got} vs {expected}");
            assert_eq!(h.derivative("rail_distance"), &[v]);
        }
    }

    /// Hold-down at the stop, static and sliding friction against hand-computed values on a
    /// non-rotating Earth with a uniform gravitation (g straight down at the lower end).
    #[test]
    fn stop_and_friction() {
        let el = 60_f64.to_radians();
        let (m, g, mu) = (10.0, 9.8, 0.2);
        let p = with(
            with(params(), "elevation_deg", json!(60.0)),
            "friction_coefficient",
            json!(mu),
        );
        let mut h = create("rail_launch", p).unwrap();
        h.set_input("earth_rotation_rate", &[0.0]);
        h.initialise().unwrap();
        let c_ne = dcm_ned_from_ecef(21.1_f64.to_radians(), 67.89_f64.to_radians());
        let g_ecef = c_ne.transpose() * Vector3::new(0.0, 0.0, g);
        h.set_input("gravitation_ecef", g_ecef.as_slice());
        h.set_input("mass", &[m]);
        // weight along the rail g sin(el) = 8.487, normal g cos(el) = 4.9: friction 0.98 m/s^2
        let (along_weight, friction) = (g * el.sin(), mu * g * el.cos());
        let accel = |h: &mut Harness, thrust: f64, d: f64, v: f64| {
            h.set_input("force_body", &[thrust, 0.0, 0.0]);
            h.set_state("rail_distance", &[d]);
            h.set_state("rail_speed", &[v]);
            h.eval(0.0).unwrap();
            h.derivative("rail_speed")[0]
        };
        // at the stop: held while T/m <= g sin(el) + mu g cos(el), exactly zero
        for thrust in [
            0.0,
            m * along_weight,
            m * (along_weight + friction) * (1.0 - 1e-12),
        ] {
            assert_eq!(accel(&mut h, thrust, 0.0, 0.0), 0.0, "thrust {thrust}");
            assert_eq!(h.derivative("rail_distance"), &[0.0]);
        }
        // a trial stage just below the stop sees the same clamp
        assert_eq!(accel(&mut h, 0.0, -1e-9, -1e-7), 0.0);
        let thrust = 150.0;
        let up = thrust / m - along_weight - friction;
        let cases = [
            ("leaving the stop", 0.0, 0.0, up),
            ("sliding up", 2.0, 5.0, up),
            (
                "sliding down",
                2.0,
                -5.0,
                thrust / m - along_weight + friction,
            ),
        ];
        for (what, d, v, expected) in cases {
            let got = accel(&mut h, thrust, d, v);
            eprintln!("{what}: {got} m/s^2 (expected {expected})");
            // ulps of 15 m/s^2 (C_NE round trips)
            assert!(
                (got - expected).abs() < 1e-13,
                "{what}: {got} vs {expected}"
            );
        }
        // at rest above the stop: static friction holds for |a_s| <= mu g cos(el)
        assert_eq!(accel(&mut h, m * along_weight, 2.0, 0.0), 0.0);
        assert_eq!(
            accel(&mut h, m * (along_weight - 0.9 * friction), 2.0, 0.0),
            0.0
        );
        let got = accel(&mut h, 0.0, 2.0, 0.0);
        assert!((got - (-along_weight + friction)).abs() < 1e-13, "{got}");
        // a thrust component normal to the rail adds to N: with roll 0 body z lies in the
        // vertical plane of the rail, pointing down-range and down, so the weight's normal
        // component is +g cos(el) along body z and a thrust Tz adds to it
        let got = {
            h.set_input("force_body", &[thrust, 0.0, 30.0]);
            h.set_state("rail_distance", &[2.0]);
            h.set_state("rail_speed", &[5.0]);
            h.eval(0.0).unwrap();
            h.derivative("rail_speed")[0]
        };
        let expected = thrust / m - along_weight - mu * (g * el.cos() + 30.0 / m);
        assert!((got - expected).abs() < 1e-13, "{got} vs {expected}");

        // the pure rule
        assert_eq!(rail_acceleration(0.0, 0.0, -3.0, 1.0), 0.0);
        assert_eq!(rail_acceleration(0.0, 0.0, 3.0, 1.0), 2.0);
        assert_eq!(rail_acceleration(1.0, 0.0, 0.5, 1.0), 0.0);
        assert_eq!(rail_acceleration(1.0, 0.0, -3.0, 1.0), -2.0);
        assert_eq!(rail_acceleration(1.0, -1.0, -3.0, 1.0), -2.0);
        assert_eq!(rail_acceleration(1.0, 1.0, -3.0, 1.0), -4.0);
    }

    /// Fly a thrust ramp with RK4 through the model: held at the stop until the thrust along
    /// the rail exceeds the weight component at t* = g sin(el) / k = 0.4733 s, then, with
    /// a_s = k (t - t*), v = k (t - t*)^2 / 2 and d = k (t - t*)^3 / 6 (uniform gravitation,
    /// non-rotating).
    #[test]
    fn thrust_ramp_leaves_the_stop_when_thrust_exceeds_weight() {
        let el = 75_f64.to_radians();
        let (m, g, k) = (10.0, 9.8, 20.0); // k: jerk of the specific thrust, m/s^3
        let p = with(params(), "elevation_deg", json!(75.0));
        let mut h = create("rail_launch", p).unwrap();
        h.set_input("earth_rotation_rate", &[0.0]);
        h.initialise().unwrap();
        let c_ne = dcm_ned_from_ecef(21.1_f64.to_radians(), 67.89_f64.to_radians());
        let g_ecef = c_ne.transpose() * Vector3::new(0.0, 0.0, g);
        h.set_input("gravitation_ecef", g_ecef.as_slice());
        h.set_input("mass", &[m]);
        let t_star = g * el.sin() / k;
        let f = |h: &mut Harness, t: f64, x: &[f64]| -> [f64; 2] {
            h.states.copy_from_slice(x);
            h.set_input("force_body", &[m * k * t, 0.0, 0.0]);
            h.eval(t).unwrap();
            [h.derivatives[0], h.derivatives[1]]
        };
        let step = 1e-3;
        let mut x = [0.0, 0.0];
        let mut t = 0.0;
        let mut held_until = 0.0;
        for _ in 0..1000 {
            let k1 = f(&mut h, t, &x);
            let y = [x[0] + 0.5 * step * k1[0], x[1] + 0.5 * step * k1[1]];
            let k2 = f(&mut h, t + 0.5 * step, &y);
            let y = [x[0] + 0.5 * step * k2[0], x[1] + 0.5 * step * k2[1]];
            let k3 = f(&mut h, t + 0.5 * step, &y);
            let y = [x[0] + step * k3[0], x[1] + step * k3[1]];
            let k4 = f(&mut h, t + step, &y);
            for i in 0..2 {
                x[i] += step / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += step;
            if x == [0.0, 0.0] {
                held_until = t;
            }
        }
        let tau = t - t_star;
        let (d_exact, v_exact) = (k * tau.powi(3) / 6.0, k * tau * tau / 2.0);
        let (d_err, v_err) = ((x[0] - d_exact).abs(), (x[1] - v_exact).abs());
        eprintln!(
            "ramp: held exactly at rest until t = {held_until} s (t* = {t_star} s); at t = {t}: \
             d = {} m (err {d_err:e}), v = {} m/s (err {v_err:e})",
            x[0], x[1]
        );
        // exactly at rest up to the step that contains t*, moving after it
        assert!(
            held_until <= t_star && held_until > t_star - step,
            "{held_until}"
        );
        // RK4 is exact for the cubic after the kink; in the step that contains t* its
        // quadrature of a = k max(0, t - t*) errs by at most k h^2 / 24 in v (worst at t* half
        // a step before the step's end), which then carries into d over (t - t*), plus the
        // step's own O(k h^3) error in d
        let v_bound = k * step * step / 24.0;
        assert!(v_err <= v_bound, "{v_err:e} > {v_bound:e}");
        assert!(d_err <= v_bound * tau + k * step.powi(3), "{d_err:e}");
    }

    #[test]
    fn domain_errors() {
        let mut h = create("rail_launch", params()).unwrap();
        h.initialise().unwrap();
        h.set_input("mass", &[0.0]);
        let e = h.eval(0.0).unwrap_err();
        assert!(
            e.kind == ErrorKind::Domain && e.message.contains("mass"),
            "{e}"
        );
        h.set_input("mass", &[1.0]);
        h.set_state("rail_distance", &[-0.01]);
        h.set_state("rail_speed", &[-1.0]);
        h.derivatives.fill(0.0);
        let e = h.eval(0.0).unwrap_err();
        assert!(
            e.kind == ErrorKind::Domain && e.message.contains("lower end"),
            "{e}"
        );
        assert!(h.derivatives.iter().all(|d| *d == 0.0));
        h.set_input("force_body", &[f64::NAN, 0.0, 0.0]);
        h.set_state("rail_distance", &[1.0]);
        assert_eq!(h.eval(0.0).unwrap_err().kind, ErrorKind::Domain);
        assert!(h.call(0.0, 2).unwrap_err().message.contains("stages"));
    }

    #[test]
    fn parameter_errors_name_the_parameter() {
        let p = params();
        let cases: Vec<(serde_json::Value, &str)> = vec![
            (without(p.clone(), "exit_distance"), "exit_distance"),
            (
                with(p.clone(), "exit_distance", json!(0.0)),
                "exit_distance",
            ),
            (without(p.clone(), "elevation_deg"), "elevation_deg"),
            (
                with(p.clone(), "elevation_deg", json!(95.0)),
                "elevation_deg",
            ),
            (
                with(p.clone(), "elevation_deg", json!(-1.0)),
                "elevation_deg",
            ),
            (
                with(p.clone(), "azimuth_deg", json!("north")),
                "azimuth_deg",
            ),
            (
                with(p.clone(), "friction_coefficient", json!(-0.1)),
                "friction_coefficient",
            ),
            (with(p.clone(), "roll_deg", json!(400.0)), "roll_deg"),
            (
                with(p.clone(), "geodetic_latitude_deg", json!(91.0)),
                "geodetic_latitude_deg",
            ),
            (without(p.clone(), "geodetic_altitude"), "geodetic_altitude"),
            (with(p.clone(), "length", json!(3.0)), "length"),
        ];
        for (params, word) in cases {
            let e = param_error("rail_launch", params.clone());
            assert!(e.message.contains(word), "{params}: `{e}` lacks `{word}`");
        }
        let mut h = create("rail_launch", params()).unwrap();
        h.set_input("earth_flattening", &[1.0]);
        let e = h.initialise().unwrap_err();
        assert!(e.message.contains("earth_flattening"), "{e}");
        let mut h = create(
            "rail_launch",
            with(params(), "geodetic_altitude", json!(-7e6)),
        )
        .unwrap();
        let e = h.initialise().unwrap_err();
        assert!(e.message.contains("geodetic_altitude"), "{e}");
    }
}
