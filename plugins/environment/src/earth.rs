//! Earth models: gravitation and geometry at the vehicle's ECEF position.
//!
//! Both kinds read the Earth constants from the host variables (`sim.earth_semi_major_axis`,
//! `sim.earth_flattening`, `sim.earth_gm`, `sim.earth_j2`, bound by port name), so that the
//! dynamics, the Earth model and the outputs use one set of constants. They differ in the
//! gravitation and in what they accept:
//!
//! * `wgs84_j2`: central plus J2 zonal gravitation ([`gravity::j2_ecef`]) on the ellipsoid
//!   (a, f) of the constants;
//! * `spherical_earth`: inverse-square gravitation ([`gravity::point_mass_ecef`]) on a sphere
//!   of radius a; it refuses constants with f != 0 or J2 != 0, so that a flight model cannot
//!   fly a sphere with ellipsoid constants (or the reverse) without noticing.
//!
//! The geometry of both goes through [`Ellipsoid`] built from the inputs a and f: geodetic
//! altitude (height above the ellipsoid along its normal), geodetic latitude, longitude and the
//! rotation from ECEF to geodetic NED. The gravitation has no centrifugal term.

use nalgebra::{Matrix3, Vector3};
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Model, ModelError, Output,
};

use crate::geodesy::Ellipsoid;
use crate::gravity;
use rts_plugin_api::params::Params;

/// Which gravitation (and which constants) an Earth model uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Figure {
    /// Ellipsoid of flattening f with J2 gravitation.
    OblateJ2,
    /// Sphere of radius a (f = 0) with inverse-square gravitation (J2 = 0).
    Sphere,
}

impl Figure {
    fn kind(self) -> &'static str {
        match self {
            Figure::OblateJ2 => "wgs84_j2",
            Figure::Sphere => "spherical_earth",
        }
    }
}

/// An Earth model of kind `wgs84_j2` or `spherical_earth`.
pub struct EarthModel {
    figure: Figure,
    position: Input,
    semi_major_axis: Input,
    flattening: Input,
    gm: Input,
    j2: Input,
    gravitation: Output,
    altitude: Output,
    latitude: Output,
    longitude: Output,
    dcm_ned: Output,
}

/// The kind `wgs84_j2`.
pub const WGS84_J2: KindInfo = KindInfo {
    name: "wgs84_j2",
    doc: "Rotating-Earth geometry and gravitation on the ellipsoid of the Earth constants \
          (sim.earth_semi_major_axis a, sim.earth_flattening f; WGS-84 when the flight model \
          uses its values): J2 gravitation in ECEF with GM = sim.earth_gm and J2 = sim.earth_j2 \
          referred to a (attraction only, no centrifugal term); geodetic altitude, latitude and \
          longitude of the ECEF position; rotation from ECEF to geodetic NED. Requires a > 0 \
          and 0 <= f < 1. No parameters.",
    params: &[],
    example_params: "{}",
    create: create_oblate,
};

/// The kind `spherical_earth`.
pub const SPHERICAL_EARTH: KindInfo = KindInfo {
    name: "spherical_earth",
    doc: "Homogeneous spherical Earth of radius sim.earth_semi_major_axis: inverse-square \
          gravitation -GM r/|r|^3 in ECEF (GM = sim.earth_gm, no centrifugal term); altitude \
          |r| - a, latitude (geodetic = geocentric on a sphere), longitude, and the rotation \
          from ECEF to NED. Refuses Earth constants with sim.earth_flattening != 0 or \
          sim.earth_j2 != 0. Same ports as wgs84_j2. No parameters.",
    params: &[],
    example_params: "{}",
    create: create_sphere,
};

fn create_oblate(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
    EarthModel::create(Figure::OblateJ2, ctx, d)
}

fn create_sphere(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
    EarthModel::create(Figure::Sphere, ctx, d)
}

/// Row-major values of a 3x3 matrix (nalgebra stores columns).
fn row_major(m: &Matrix3<f64>) -> [f64; 9] {
    let mut out = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            out[3 * i + j] = m[(i, j)];
        }
    }
    out
}

impl EarthModel {
    fn create(
        figure: Figure,
        ctx: &CreateContext<'_>,
        d: &mut Declarer,
    ) -> Result<Box<dyn Model>, ModelError> {
        Params::new(ctx.params, figure.kind(), &[])?;
        let position = d
            .port(
                "position_ecef",
                3,
                "m",
                "ecef",
                "position of the vehicle's centre of mass, ECEF axes, m",
            )
            .input();
        let semi_major_axis = d.input(
            "earth_semi_major_axis",
            "m",
            "equatorial radius a of the Earth (host variable), m; also the J2 reference radius",
        );
        let flattening = d.input(
            "earth_flattening",
            "1",
            "flattening f = (a - b)/a of the Earth ellipsoid (host variable), dimensionless",
        );
        let gm = d.input(
            "earth_gm",
            "m^3/s^2",
            "gravitational parameter GM of the Earth (host variable), m^3/s^2",
        );
        let j2 = d.input(
            "earth_j2",
            "1",
            "unnormalised J2 zonal coefficient of the Earth (host variable), dimensionless",
        );
        let gravitation = d
            .port(
                "gravitation_ecef",
                3,
                "m/s^2",
                "ecef",
                match figure {
                    Figure::OblateJ2 => {
                        "J2 gravitational acceleration (attraction only, no centrifugal term), \
                         ECEF axes, m/s^2"
                    }
                    Figure::Sphere => {
                        "inverse-square gravitational acceleration (no centrifugal term), \
                         ECEF axes, m/s^2"
                    }
                },
            )
            .stage(0)
            .output();
        let altitude = d
            .port(
                "geodetic_altitude",
                1,
                "m",
                "none",
                "height above the Earth ellipsoid along its normal, m",
            )
            .stage(0)
            .output();
        let latitude = d
            .port(
                "geodetic_latitude",
                1,
                "rad",
                "none",
                "geodetic latitude (angle of the ellipsoid normal with the equator), rad",
            )
            .stage(0)
            .diagnostic_output();
        let longitude = d
            .port(
                "longitude",
                1,
                "rad",
                "none",
                "longitude east of the prime meridian, in [-pi, pi], rad",
            )
            .stage(0)
            .diagnostic_output();
        let dcm_ned = d
            .port(
                "dcm_ned_from_ecef",
                9,
                "1",
                "ned<-ecef",
                "rotation from ECEF to geodetic NED axes, row-major, v_ned = C v_ecef",
            )
            .stage(0)
            .output();
        Ok(Box::new(EarthModel {
            figure,
            position,
            semi_major_axis,
            flattening,
            gm,
            j2,
            gravitation,
            altitude,
            latitude,
            longitude,
            dcm_ned,
        }))
    }

    /// Check the Earth constants once, before t = 0.
    fn check_constants(&self, io: &IoMut<'_>) -> Result<(), ModelError> {
        let kind = self.figure.kind();
        let a = io.scalar(self.semi_major_axis);
        let f = io.scalar(self.flattening);
        let gm = io.scalar(self.gm);
        let j2 = io.scalar(self.j2);
        if !(a.is_finite() && a > 0.0) {
            return Err(ModelError::parameter(format!(
                "{kind}: earth_semi_major_axis must be a positive length in m, got {a}"
            )));
        }
        if !(f.is_finite() && (0.0..1.0).contains(&f)) {
            return Err(ModelError::parameter(format!(
                "{kind}: earth_flattening must be in [0, 1), got {f}"
            )));
        }
        if !(gm.is_finite() && gm > 0.0) {
            return Err(ModelError::parameter(format!(
                "{kind}: earth_gm must be a positive number of m^3/s^2, got {gm}"
            )));
        }
        if !j2.is_finite() {
            return Err(ModelError::parameter(format!(
                "{kind}: earth_j2 must be a finite number, got {j2}"
            )));
        }
        if self.figure == Figure::Sphere {
            if f != 0.0 {
                return Err(ModelError::parameter(format!(
                    "spherical_earth needs earth_flattening = 0, got {f} \
                     (use kind wgs84_j2 for an ellipsoid, or set the flattening to 0)"
                )));
            }
            if j2 != 0.0 {
                return Err(ModelError::parameter(format!(
                    "spherical_earth needs earth_j2 = 0, got {j2} \
                     (its gravitation is inverse-square; use kind wgs84_j2 for J2)"
                )));
            }
        }
        Ok(())
    }
}

impl Model for EarthModel {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        self.check_constants(io)
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let r = match *io.input(self.position) {
            [x, y, z, ..] => Vector3::new(x, y, z),
            _ => Vector3::from(io.vector3(self.position)),
        };
        if !(r.x.is_finite() && r.y.is_finite() && r.z.is_finite()) {
            return Err(ModelError::domain(
                "position_ecef is not finite: no gravitation or geodetic coordinates",
            ));
        }
        if r.x == 0.0 && r.y == 0.0 && r.z == 0.0 {
            return Err(ModelError::domain(
                "position_ecef is the Earth's centre, where gravitation is not defined",
            ));
        }
        let a = io.scalar(self.semi_major_axis);
        let f = io.scalar(self.flattening);
        let gm = io.scalar(self.gm);
        let g = match self.figure {
            Figure::OblateJ2 => gravity::j2_ecef(gm, a, io.scalar(self.j2), &r),
            Figure::Sphere => gravity::point_mass_ecef(gm, &r),
        };
        let ellipsoid = Ellipsoid { a, f };
        io.set(self.gravitation, &[g.x, g.y, g.z]);
        let c = if io.trial() {
            // The latitude and longitude (diagnostic) are not needed here: their atan2s skipped.
            let (height, c) = ellipsoid.ecef_to_height_ned(&r);
            io.set_scalar(self.altitude, height);
            c
        } else {
            let (geodetic, c) = ellipsoid.ecef_to_geodetic_ned(&r);
            io.set_scalar(self.altitude, geodetic.height);
            io.set_scalar(self.latitude, geodetic.latitude);
            io.set_scalar(self.longitude, geodetic.longitude);
            c
        };
        io.set(self.dcm_ned, &row_major(&c));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geodesy::dcm_ned_from_ecef;
    use crate::LIBRARY;
    use rts_plugin_api::decl::{PortRole, OUTPUT_ROLES, STATE_ROLES};
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind};

    // The WGS-84 constants the NESC core sims used (shared/reference/nesc/README.md).
    const A: f64 = 6_378_137.0;
    const F: f64 = 1.0 / 298.257_223_563;
    const GM: f64 = 3.986_004_418e14;
    const J2: f64 = 1.082_629_821e-3;
    // Round-Earth radius of NESC cases 4 and 5.
    const R_ROUND: f64 = 6_371_007.180_9;

    fn create(kind: &str, params: serde_json::Value) -> Result<StaticInstance, ModelError> {
        rts_plugin_api::testing::create(&LIBRARY, kind, params.clone())
    }

    /// Inputs in declaration order: position, a, f, GM, J2.
    fn inputs(r: [f64; 3], a: f64, f: f64, gm: f64, j2: f64) -> [f64; 7] {
        [r[0], r[1], r[2], a, f, gm, j2]
    }

    fn initialise(inst: &mut StaticInstance, input: &[f64]) -> Result<(), ModelError> {
        let mut outputs = [0.0; 15];
        inst.initialise(Buffers {
            time: 0.0,
            stage: 0,
            inputs: input,
            states: &mut [],
            outputs: &mut outputs,
            derivatives: &mut [],
        })
    }

    fn evaluate(inst: &StaticInstance, input: &[f64]) -> Result<[f64; 15], ModelError> {
        let mut outputs = [f64::NAN; 15];
        inst.derivatives(Buffers {
            time: 0.0,
            stage: 0,
            inputs: input,
            states: &mut [],
            outputs: &mut outputs,
            derivatives: &mut [],
        })?;
        Ok(outputs)
    }

    #[test]
    fn ports_follow_the_contract() {
        for kind in ["wgs84_j2", "spherical_earth"] {
            let inst = create(kind, serde_json::json!({})).unwrap();
            let decl = inst.declaration();
            let got = rts_plugin_api::testing::port_table(&inst);
            use PortRole::{Input as I, Output as O};
            assert_eq!(
                got,
                vec![
                    ("position_ecef", I, 3, "m", "ecef", 0),
                    ("earth_semi_major_axis", I, 1, "m", "none", 0),
                    ("earth_flattening", I, 1, "1", "none", 0),
                    ("earth_gm", I, 1, "m^3/s^2", "none", 0),
                    ("earth_j2", I, 1, "1", "none", 0),
                    ("gravitation_ecef", O, 3, "m/s^2", "ecef", 0),
                    ("geodetic_altitude", O, 1, "m", "none", 0),
                    ("geodetic_latitude", O, 1, "rad", "none", 0),
                    ("longitude", O, 1, "rad", "none", 0),
                    ("dcm_ned_from_ecef", O, 9, "1", "ned<-ecef", 0),
                ],
                "{kind}"
            );
            assert_eq!(decl.len_of(&OUTPUT_ROLES), 15);
            assert_eq!(decl.len_of(&STATE_ROLES), 0);
            assert!(decl.ports.iter().all(|p| !p.doc.is_empty()));
        }
    }

    #[test]
    fn earth_kinds_take_no_parameters() {
        let err = create("wgs84_j2", serde_json::json!({"j2": 1e-3}))
            .err()
            .unwrap();
        assert_eq!(err.kind, ErrorKind::Parameter);
        assert!(err.message.contains("`j2`"), "{}", err.message);
    }

    /// Wiring test: the outputs are exactly what the tested math modules give for the same
    /// inputs (same operations on the same values, so bit-for-bit equal: tolerance 0).
    #[test]
    fn wgs84_j2_outputs_are_the_geodesy_and_gravity_functions() {
        let ell = Ellipsoid { a: A, f: F };
        let points = [
            // NESC case 1 start: 30 000 ft over the equator at the prime meridian.
            ell.geodetic_to_ecef(0.0, 0.0, 9144.0),
            ell.geodetic_to_ecef(45f64.to_radians(), 120f64.to_radians(), 10_000.0),
            ell.geodetic_to_ecef(-67.5f64.to_radians(), -33f64.to_radians(), 250_000.0),
            ell.geodetic_to_ecef(89.9f64.to_radians(), 179f64.to_radians(), -500.0),
        ];
        let mut inst = create("wgs84_j2", serde_json::json!({})).unwrap();
        for r in points {
            let input = inputs([r.x, r.y, r.z], A, F, GM, J2);
            initialise(&mut inst, &input).unwrap();
            let out = evaluate(&inst, &input).unwrap();
            let g = gravity::j2_ecef(GM, A, J2, &r);
            let geo = ell.ecef_to_geodetic(&r);
            let (same_geo, c) = ell.ecef_to_geodetic_ned(&r);
            assert_eq!(same_geo, geo);
            // The DCM of the conversion's own ratios: sin_cos of the angles to round-off.
            let c_of_angles = dcm_ned_from_ecef(geo.latitude, geo.longitude);
            assert!((c - c_of_angles).amax() < 4e-16, "{c} vs {c_of_angles}");
            assert_eq!(out[0..3], [g.x, g.y, g.z]);
            assert_eq!(out[3], geo.height);
            assert_eq!(out[4], geo.latitude);
            assert_eq!(out[5], geo.longitude);
            for i in 0..3 {
                for j in 0..3 {
                    assert_eq!(out[6 + 3 * i + j], c[(i, j)], "C[{i}][{j}]");
                }
            }
        }
    }

    /// Physical spot checks on top of the wiring: geodetic round trip and the equatorial J2
    /// gravitation, and that the DCM maps the position to NED with the D axis down.
    #[test]
    fn wgs84_j2_values_at_known_points() {
        let inst = create("wgs84_j2", serde_json::json!({})).unwrap();
        let ell = Ellipsoid { a: A, f: F };
        let (lat, lon, h) = (0.7, -2.0, 12_345.678);
        let r = ell.geodetic_to_ecef(lat, lon, h);
        let out = evaluate(&inst, &inputs([r.x, r.y, r.z], A, F, GM, J2)).unwrap();
        // geodesy.rs documents round-off-level inversion: < 1e-7 m, < 1e-14 rad.
        assert!((out[3] - h).abs() < 1e-7, "h {}", out[3]);
        assert!((out[4] - lat).abs() < 1e-14, "lat {}", out[4]);
        assert!((out[5] - lon).abs() < 1e-14, "lon {}", out[5]);
        // The third row of C is the down unit vector: minus the ellipsoid normal, whose
        // geodetic latitude is lat.
        let down = [out[12], out[13], out[14]];
        let expect = [-lat.cos() * lon.cos(), -lat.cos() * lon.sin(), -lat.sin()];
        for k in 0..3 {
            assert!((down[k] - expect[k]).abs() < 1e-15);
        }

        // On the equator at r = a: |g| = GM/a^2 (1 + 3/2 J2), radial (9.814197... m/s^2).
        let out = evaluate(&inst, &inputs([A, 0.0, 0.0], A, F, GM, J2)).unwrap();
        let expect = GM / (A * A) * (1.0 + 1.5 * J2);
        // A few roundings of a product of O(1) factors: 4 ulp of relative error at most.
        assert!((-out[0] - expect).abs() <= 4.0 * f64::EPSILON * expect);
        assert_eq!((out[1], out[2]), (0.0, 0.0));
        assert_eq!(out[3], 0.0);
    }

    #[test]
    fn wgs84_j2_refuses_bad_constants() {
        let mut inst = create("wgs84_j2", serde_json::json!({})).unwrap();
        let r = [A + 1000.0, 0.0, 0.0];
        let cases = [
            (inputs(r, 0.0, F, GM, J2), "earth_semi_major_axis"),
            (inputs(r, -A, F, GM, J2), "earth_semi_major_axis"),
            (inputs(r, f64::NAN, F, GM, J2), "earth_semi_major_axis"),
            (inputs(r, A, 1.0, GM, J2), "earth_flattening"),
            (inputs(r, A, -0.01, GM, J2), "earth_flattening"),
            (inputs(r, A, F, 0.0, J2), "earth_gm"),
            (inputs(r, A, F, GM, f64::INFINITY), "earth_j2"),
        ];
        for (input, name) in cases {
            let err = initialise(&mut inst, &input).unwrap_err();
            assert_eq!(err.kind, ErrorKind::Parameter);
            assert!(err.message.contains(name), "{}", err.message);
        }
        // A sphere's constants are fine for the ellipsoid kind.
        initialise(&mut inst, &inputs(r, R_ROUND, 0.0, GM, 0.0)).unwrap();
    }

    #[test]
    fn spherical_earth_refuses_flattening_and_j2() {
        let mut inst = create("spherical_earth", serde_json::json!({})).unwrap();
        let r = [R_ROUND + 9144.0, 0.0, 0.0];
        let err = initialise(&mut inst, &inputs(r, R_ROUND, F, GM, 0.0)).unwrap_err();
        assert_eq!(err.kind, ErrorKind::Parameter);
        assert!(err.message.contains("earth_flattening"), "{}", err.message);
        let err = initialise(&mut inst, &inputs(r, R_ROUND, 0.0, GM, J2)).unwrap_err();
        assert_eq!(err.kind, ErrorKind::Parameter);
        assert!(err.message.contains("earth_j2"), "{}", err.message);
        let err = initialise(&mut inst, &inputs(r, -1.0, 0.0, GM, 0.0)).unwrap_err();
        assert!(
            err.message.contains("earth_semi_major_axis"),
            "{}",
            err.message
        );
        initialise(&mut inst, &inputs(r, R_ROUND, 0.0, GM, 0.0)).unwrap();
    }

    #[test]
    fn spherical_earth_is_inverse_square_on_a_sphere() {
        let mut inst = create("spherical_earth", serde_json::json!({})).unwrap();
        let r = Vector3::new(3.0e6, -4.0e6, 4.5e6);
        let input = inputs([r.x, r.y, r.z], R_ROUND, 0.0, GM, 0.0);
        initialise(&mut inst, &input).unwrap();
        let out = evaluate(&inst, &input).unwrap();
        // Wiring: exactly the point-mass function.
        let g = gravity::point_mass_ecef(GM, &r);
        assert_eq!(out[0..3], [g.x, g.y, g.z]);
        // |g| = GM/|r|^2 to a few ulp; direction -r/|r|.
        let n = r.norm();
        let gn = (out[0].powi(2) + out[1].powi(2) + out[2].powi(2)).sqrt();
        assert!((gn - GM / (n * n)).abs() <= 8.0 * f64::EPSILON * gn);
        for k in 0..3 {
            assert!((out[k] / gn + r[k] / n).abs() < 1e-15);
        }
        // Altitude |r| - a: |r| ~ 7.2e6 m, whose ulp is 9.3e-10 m; hypot vs norm may differ
        // by a couple of ulp.
        assert!((out[3] - (n - R_ROUND)).abs() < 5e-9, "h {}", out[3]);
        // Latitude geocentric = geodetic on a sphere.
        assert!((out[4] - (r.z / r.x.hypot(r.y)).atan()).abs() < 1e-15);
        assert!((out[5] - r.y.atan2(r.x)).abs() < 1e-15);
    }

    #[test]
    fn non_finite_or_central_position_is_a_domain_error() {
        let inst = create("wgs84_j2", serde_json::json!({})).unwrap();
        for r in [[f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0]] {
            let err = evaluate(&inst, &inputs(r, A, F, GM, J2)).unwrap_err();
            assert_eq!(err.kind, ErrorKind::Domain, "{r:?}");
        }
    }
}
