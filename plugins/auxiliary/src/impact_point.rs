//! Model kinds `launch_range` (ground range and azimuth from the launch point on the
//! ellipsoid) and `instantaneous_impact_point` (where a drag-free Keplerian trajectory from
//! the current inertial state meets the ellipsoid at a given height).
//!
//! # `launch_range`
//!
//! Ground range = length of the geodesic on the ellipsoid (a = `earth_semi_major_axis`, f =
//! `earth_flattening`) from the launch point (parameters, geodetic degrees) to the current
//! sub-vehicle point (`geodetic_latitude`, `longitude`); ground azimuth = forward azimuth of
//! that geodesic at the launch point, clockwise from north, in [0, 2 pi). Karney's inverse
//! method ([`crate::geodesic`]). At the launch point itself the range is 0 and the azimuth
//! is a convention (GeographicLib's value for coincident points).
//!
//! # `instantaneous_impact_point`
//!
//! From `position_eci`, `velocity_eci` at time t0 (ECEF = R3(theta0 + Omega t) ECI with Omega =
//! `earth_rotation_rate` and theta0 = `earth_rotation_angle`, the Earth rotation angle at
//! t = 0 of the launch epoch, 0 without one: ECI = ECEF at t = 0; as in the dynamics
//! models), the vehicle is
//! propagated on the Kepler conic of point-mass gravity GM = `earth_gm` (no drag, no J2, no
//! thrust). The impact is the first point where the geodetic height above the ellipsoid
//! equals `ground_height`. Method, allocation-free:
//!
//! * The conic is parameterised by the universal anomaly chi (Vallado, "Fundamentals of
//!   Astrodynamics", Sec. 2.3; Curtis, Sec. 3.7): with alpha = 2/r0 - v0^2/GM, z = alpha
//!   chi^2 and the Stumpff functions C(z), S(z), the time is explicit (universal Kepler
//!   equation) sqrt(GM) tau = sigma0 chi^2 C + (1 - alpha r0) chi^3 S + r0 chi, sigma0 = r0.v0 /
//!   sqrt(GM), and the position is r = f r0 + g v0 with f = 1 - chi^2 C / r0, g = tau - chi^3 S
//!   / sqrt(GM). Elliptic, parabolic and hyperbolic conics alike; tau(chi) is increasing.
//! * The geodetic height h is invariant under rotations about the polar axis, so h(chi) needs
//!   no Earth rotation. The search marches in chi by steps (h - H) / L, where L bounds
//!   |dr/dchi| = sqrt(r (2 - alpha r)) on the conic (1/sqrt(alpha) for an ellipse) and h is
//!   1-Lipschitz in position, so that no crossing is stepped over; a floor of 1e-3
//!   sqrt(a) (about 0.06 deg of arc near the Earth) on the step bounds the work, at the cost
//!   of possibly missing a graze that dips below the surface for less than that. The first
//!   sign change is then refined by the Illinois variant of regula falsi to |h - H| < 1e-7 m.
//! * Periapsis radius p / (1 + e) above max(a, b) + |H| (every point of the impact surface is
//!   inside that sphere): no impact, without marching (orbits cost one cross product).
//! * No impact (an ellipse that stays above the surface for a whole period, or a
//!   parabola / hyperbola that passes periapsis, or outward-bound, without reaching it):
//!   `iip_valid` = 0, `iip_time_to_impact` = -1, and the latitude and longitude are those of
//!   the current sub-vehicle point (outputs must stay finite for the host).
//! * At or below the surface already (h0 <= H, e.g. on the pad): impact now, tau = 0, the
//!   current sub-vehicle point.
//! * The impact ECI position is rotated to ECEF at t0 + tau and converted to geodetic latitude
//!   and longitude on the ellipsoid (Vermeille / Karney closed form,
//!   [`rts_environment::geodesy::Ellipsoid::ecef_to_geodetic`]).

use std::f64::consts::PI;

use nalgebra::Vector3;
use rts_environment::geodesy::Ellipsoid;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, IoMut, KindInfo, Model, ModelError, Output, ParamDoc,
    StepAccepted,
};
use serde::Deserialize;

use crate::geodesic::Geodesic;

// ---------------------------------------------------------------------------------------
// launch_range

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LaunchRangeParams {
    launch_latitude_deg: f64,
    launch_longitude_deg: f64,
}

/// The `launch_range` model.
pub struct LaunchRange {
    launch_latitude: f64,
    launch_longitude: f64,
    geodetic_latitude: Input,
    longitude: Input,
    semi_major_axis: Input,
    flattening: Input,
    ground_range: Output,
    ground_azimuth: Output,
    /// The geodesic machinery of the ellipsoid last seen at `initialise` or `step_accepted`,
    /// with the bits of its (a, f): reused while the inputs are bitwise those (built anew
    /// otherwise; `Geodesic::new` is a pure function of them).
    geodesic: Option<(u64, u64, Geodesic)>,
}

impl LaunchRange {
    /// The geodesic machinery of the ellipsoid (a, f): the cached one when (a, f) are its.
    fn geodesic(&self, a: f64, f: f64) -> Option<Geodesic> {
        match self.geodesic {
            Some((ab, fb, g)) if ab == a.to_bits() && fb == f.to_bits() => Some(g),
            _ => Geodesic::new(a, f),
        }
    }

    /// Remember the machinery of the ellipsoid (a, f) unless it is the cached one.
    fn cache_geodesic(&mut self, a: f64, f: f64) {
        if !matches!(self.geodesic, Some((ab, fb, _)) if ab == a.to_bits() && fb == f.to_bits()) {
            self.geodesic = Geodesic::new(a, f).map(|g| (a.to_bits(), f.to_bits(), g));
        }
    }

    /// Constructor of the kind: parse the parameters, declare the ports.
    pub fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: LaunchRangeParams = ctx.params()?;
        d.step_accepted(StepAccepted::Observes);
        if !(p.launch_latitude_deg.is_finite() && p.launch_latitude_deg.abs() <= 90.0) {
            return Err(ModelError::parameter(format!(
                "launch_latitude_deg must be in [-90, 90] deg, got {}",
                p.launch_latitude_deg
            )));
        }
        if !p.launch_longitude_deg.is_finite() {
            return Err(ModelError::parameter(format!(
                "launch_longitude_deg must be finite, got {}",
                p.launch_longitude_deg
            )));
        }
        let geodetic_latitude = d.input("geodetic_latitude", "rad", "geodetic latitude, rad");
        let longitude = d.input("longitude", "rad", "longitude, east positive, rad");
        let semi_major_axis = d.input(
            "earth_semi_major_axis",
            "m",
            "ellipsoid semi-major axis a, m",
        );
        let flattening = d.input("earth_flattening", "1", "ellipsoid flattening f");
        let ground_range = d.output(
            "ground_range",
            "m",
            "geodesic distance on the ellipsoid from the launch point to the sub-vehicle point, m",
        );
        let ground_azimuth = d.output(
            "ground_azimuth",
            "rad",
            "forward azimuth of that geodesic at the launch point, clockwise from north, \
             [0, 2 pi), rad",
        );
        Ok(Box::new(LaunchRange {
            launch_latitude: p.launch_latitude_deg.to_radians(),
            launch_longitude: p.launch_longitude_deg.to_radians(),
            geodetic_latitude,
            longitude,
            semi_major_axis,
            flattening,
            ground_range,
            ground_azimuth,
            geodesic: None,
        }))
    }
}

impl Model for LaunchRange {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        self.cache_geodesic(io.scalar(self.semi_major_axis), io.scalar(self.flattening));
        Ok(())
    }

    fn step_accepted(&mut self, io: &Io<'_>) -> Result<(), ModelError> {
        self.cache_geodesic(io.scalar(self.semi_major_axis), io.scalar(self.flattening));
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let Some(g) = self.geodesic(io.scalar(self.semi_major_axis), io.scalar(self.flattening))
        else {
            return Err(ModelError::domain(
                "launch_range: earth_semi_major_axis must be positive and |earth_flattening| < 1",
            ));
        };
        let lat = io.scalar(self.geodetic_latitude);
        let lon = io.scalar(self.longitude);
        if !(lat.abs() <= 0.5 * PI + 1e-12 && lon.is_finite()) {
            return Err(ModelError::domain(
                "launch_range: geodetic_latitude outside [-pi/2, pi/2] or longitude not finite",
            ));
        }
        let r = g.inverse(
            self.launch_latitude,
            self.launch_longitude,
            lat.clamp(-0.5 * PI, 0.5 * PI),
            lon,
        );
        io.set_scalar(self.ground_range, r.distance);
        io.set_scalar(self.ground_azimuth, r.azimuth1);
        Ok(())
    }
}

const LAUNCH_RANGE_PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "launch_latitude_deg",
        unit: "deg",
        doc: "geodetic latitude of the launch point, [-90, 90] (required)",
    },
    ParamDoc {
        name: "launch_longitude_deg",
        unit: "deg",
        doc: "longitude of the launch point, east positive (required)",
    },
];

/// The `launch_range` kind.
pub const LAUNCH_RANGE_KIND: KindInfo = KindInfo {
    name: "launch_range",
    doc: "Ground range (geodesic distance on the ellipsoid, Karney's method) and forward \
          azimuth at the launch point from the launch point to the sub-vehicle point.",
    params: LAUNCH_RANGE_PARAMS,
    example_params: r#"{"launch_latitude_deg": 67.893, "launch_longitude_deg": 21.107}"#,
    create: LaunchRange::create,
};

// ---------------------------------------------------------------------------------------
// instantaneous_impact_point

/// Stumpff functions C(z) = (1 - cos sqrt z) / z and S(z) = (sqrt z - sin sqrt z) / z^1.5
/// (continued to z <= 0 with cosh / sinh), by their series for |z| < 1.
pub fn stumpff(z: f64) -> (f64, f64) {
    if z.abs() < 1.0 {
        // C = sum (-z)^k / (2k+2)!, S = sum (-z)^k / (2k+3)!; 1/19! < 1e-17
        let (mut c, mut s) = (0.0, 0.0);
        let (mut tc, mut ts) = (0.5, 1.0 / 6.0);
        for k in 0..9 {
            c += tc;
            s += ts;
            let k2 = 2.0 * k as f64;
            tc *= -z / ((k2 + 3.0) * (k2 + 4.0));
            ts *= -z / ((k2 + 4.0) * (k2 + 5.0));
        }
        (c, s)
    } else if z > 0.0 {
        let w = z.sqrt();
        ((1.0 - w.cos()) / z, (w - w.sin()) / (z * w))
    } else {
        let w = (-z).sqrt();
        ((w.cosh() - 1.0) / -z, (w.sinh() - w) / (-z * w))
    }
}

/// The Kepler conic of an initial state, parameterised by the universal anomaly.
#[derive(Debug, Clone, Copy)]
pub struct Conic {
    r0: Vector3<f64>,
    v0: Vector3<f64>,
    r0n: f64,
    sqrt_mu: f64,
    /// 2/r0 - v0^2/GM, 1/m (reciprocal semi-major axis).
    pub alpha: f64,
    sigma0: f64,
}

impl Conic {
    /// The conic through position `r0` (m) with velocity `v0` (m/s), inertial, for GM = `mu`.
    pub fn new(r0: Vector3<f64>, v0: Vector3<f64>, mu: f64) -> Self {
        let r0n = r0.norm();
        let sqrt_mu = mu.sqrt();
        Conic {
            r0,
            v0,
            r0n,
            sqrt_mu,
            alpha: 2.0 / r0n - v0.norm_squared() / mu,
            sigma0: r0.dot(&v0) / sqrt_mu,
        }
    }

    /// (time since the initial state, s; position, m; r.v / sqrt(GM), sqrt(m)) at universal
    /// anomaly `chi` (sqrt(m)).
    pub fn at(&self, chi: f64) -> (f64, Vector3<f64>, f64) {
        let chi2 = chi * chi;
        let z = self.alpha * chi2;
        let (c, s) = stumpff(z);
        let one_ar = 1.0 - self.alpha * self.r0n;
        let tau =
            (self.sigma0 * chi2 * c + one_ar * chi2 * chi * s + self.r0n * chi) / self.sqrt_mu;
        let f = 1.0 - chi2 * c / self.r0n;
        let g = tau - chi2 * chi * s / self.sqrt_mu;
        let r = self.r0 * f + self.v0 * g;
        let sigma = self.sigma0 * (1.0 - z * c) + one_ar * chi * (1.0 - z * s);
        (tau, r, sigma)
    }
}

/// An impact found by [`impact`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impact {
    /// Time from the initial state to the impact, s.
    pub time: f64,
    /// Inertial position at the impact, m.
    pub position: Vector3<f64>,
}

/// Maximum number of marching steps of [`impact`] (the step floor makes one period at most
/// 2 pi / 1e-3 ~ 6300 steps).
const MAX_STEPS: usize = 10_000;

/// The first point at or after the initial state where the Kepler conic of (`r0`, `v0`, GM
/// `mu`) reaches geodetic height `height` above `ellipsoid` (see the module documentation);
/// `None` if it never does. The initial state at or below `height` is an impact at time 0.
pub fn impact(
    r0: Vector3<f64>,
    v0: Vector3<f64>,
    mu: f64,
    ellipsoid: &Ellipsoid,
    height: f64,
) -> Option<Impact> {
    let conic = Conic::new(r0, v0, mu);
    let gap = |r: &Vector3<f64>| ellipsoid.ecef_to_geodetic(r).height - height;
    let g0 = gap(&r0);
    if g0 <= 0.0 {
        return Some(Impact {
            time: 0.0,
            position: r0,
        });
    }
    let alpha = conic.alpha;
    // periapsis above the sphere enclosing the impact surface: no impact (fast path for orbits)
    let p = r0.cross(&v0).norm_squared() / mu;
    let e = (1.0 - p * alpha).max(0.0).sqrt();
    let r_max = ellipsoid.a.max(ellipsoid.a * (1.0 - ellipsoid.f)) + height.abs();
    if p / (1.0 + e) > r_max {
        return None;
    }
    // bound of |dr/dchi| = sqrt(r (2 - alpha r)): at r = 1/alpha for an ellipse; for a
    // hyperbola increasing in r, and r <= r0 on the inbound branch searched
    let (lipschitz, chi_end) = if alpha > 0.0 {
        (1.0 / alpha.sqrt(), 2.0 * PI / alpha.sqrt())
    } else {
        if conic.sigma0 >= 0.0 {
            return None; // outbound on an open conic
        }
        let r = conic.r0n;
        ((r * (2.0 - alpha * r)).sqrt(), f64::INFINITY)
    };
    let floor = 1e-3 * lipschitz;
    let (mut chi_lo, mut g_lo) = (0.0, g0);
    let mut bracket = None;
    for _ in 0..MAX_STEPS {
        let chi = (chi_lo + (g_lo / lipschitz).max(floor)).min(chi_end);
        let (_, r, sigma) = conic.at(chi);
        let g = gap(&r);
        if !g.is_finite() {
            return None;
        }
        if g <= 0.0 {
            bracket = Some((chi, g));
            break;
        }
        if chi >= chi_end || (alpha <= 0.0 && sigma > 0.0) {
            return None; // a whole period above the surface, or past periapsis
        }
        chi_lo = chi;
        g_lo = g;
    }
    let (mut chi_hi, mut g_hi) = bracket?;
    // Illinois regula falsi on [chi_lo, chi_hi], g_lo > 0 >= g_hi
    let mut side = 0i8;
    let mut best = (chi_hi, g_hi);
    for _ in 0..200 {
        if g_hi.abs() < 1e-7 || chi_hi - chi_lo <= 4.0 * f64::EPSILON * chi_hi {
            break;
        }
        let chi = (chi_lo * g_hi - chi_hi * g_lo) / (g_hi - g_lo);
        let chi = if chi > chi_lo && chi < chi_hi {
            chi
        } else {
            0.5 * (chi_lo + chi_hi)
        };
        let (_, r, _) = conic.at(chi);
        let g = gap(&r);
        if g.abs() < best.1.abs() {
            best = (chi, g);
        }
        if g.abs() < 1e-7 {
            best = (chi, g);
            break;
        }
        if g > 0.0 {
            chi_lo = chi;
            g_lo = g;
            if side == 1 {
                g_hi *= 0.5;
            }
            side = 1;
        } else {
            chi_hi = chi;
            g_hi = g;
            if side == -1 {
                g_lo *= 0.5;
            }
            side = -1;
        }
    }
    let (time, position, _) = conic.at(best.0);
    Some(Impact { time, position })
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct IipParams {
    #[serde(default)]
    ground_height: f64,
}

/// The `instantaneous_impact_point` model.
pub struct InstantaneousImpactPoint {
    ground_height: f64,
    position_eci: Input,
    velocity_eci: Input,
    gm: Input,
    rotation_rate: Input,
    rotation_angle: Input,
    semi_major_axis: Input,
    flattening: Input,
    latitude: Output,
    longitude: Output,
    time_to_impact: Output,
    valid: Output,
}

impl InstantaneousImpactPoint {
    /// Constructor of the kind: parse the parameters, declare the ports.
    pub fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: IipParams = ctx.params()?;
        if !(p.ground_height.is_finite() && p.ground_height.abs() < 1e5) {
            return Err(ModelError::parameter(format!(
                "ground_height must be within +-100 km, got {} m",
                p.ground_height
            )));
        }
        let position_eci = d
            .port("position_eci", 3, "m", "eci", "CM position, ECI, m")
            .input();
        let velocity_eci = d
            .port(
                "velocity_eci",
                3,
                "m/s",
                "eci",
                "inertial velocity, ECI components, m/s",
            )
            .input();
        let gm = d.input("earth_gm", "m^3/s^2", "Earth gravitational parameter GM");
        let rotation_rate = d.input(
            "earth_rotation_rate",
            "rad/s",
            "Earth rotation rate Omega about the ECEF z axis (ECEF = R3(theta0 + Omega t) \
             ECI), rad/s",
        );
        let rotation_angle = d.input(
            "earth_rotation_angle",
            "rad",
            "Earth rotation angle theta0 at t = 0 (sim.earth_rotation_angle): angle of the \
             ECEF x axis from the ECI x axis about Z, rad (0 without a launch epoch)",
        );
        let semi_major_axis = d.input(
            "earth_semi_major_axis",
            "m",
            "ellipsoid semi-major axis a, m",
        );
        let flattening = d.input("earth_flattening", "1", "ellipsoid flattening f");
        let latitude = d.output(
            "iip_latitude",
            "rad",
            "geodetic latitude of the instantaneous impact point, rad",
        );
        let longitude = d.output(
            "iip_longitude",
            "rad",
            "longitude of the instantaneous impact point, east positive, (-pi, pi], rad",
        );
        let time_to_impact = d.output(
            "iip_time_to_impact",
            "s",
            "time of flight to the impact on the drag-free Kepler trajectory, s (-1 if none)",
        );
        let valid = d.output(
            "iip_valid",
            "1",
            "1 if the Kepler trajectory reaches the ground, 0 if not (orbit or escape: then \
             the IIP outputs are the current sub-vehicle point and time -1)",
        );
        Ok(Box::new(InstantaneousImpactPoint {
            ground_height: p.ground_height,
            position_eci,
            velocity_eci,
            gm,
            rotation_rate,
            rotation_angle,
            semi_major_axis,
            flattening,
            latitude,
            longitude,
            time_to_impact,
            valid,
        }))
    }
}

/// ECEF components of the ECI vector `r` at time `t` (s): R3(theta0 + Omega t) r (Omega
/// rad/s, theta0 rad; `Omega t + theta0` is `Omega t` bit for bit when theta0 = 0).
fn ecef_from_eci(r: &Vector3<f64>, omega: f64, theta0: f64, t: f64) -> Vector3<f64> {
    let (s, c) = (omega * t + theta0).sin_cos();
    Vector3::new(c * r.x + s * r.y, -s * r.x + c * r.y, r.z)
}

impl Model for InstantaneousImpactPoint {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let a = io.scalar(self.semi_major_axis);
        let f = io.scalar(self.flattening);
        let mu = io.scalar(self.gm);
        let omega = io.scalar(self.rotation_rate);
        let theta0 = io.scalar(self.rotation_angle);
        if !(a.is_finite() && a > 0.0 && f.is_finite() && f.abs() < 1.0) {
            return Err(ModelError::domain(
                "instantaneous_impact_point: earth_semi_major_axis must be positive and \
                 |earth_flattening| < 1",
            ));
        }
        if !(mu.is_finite() && mu > 0.0 && omega.is_finite() && theta0.is_finite()) {
            return Err(ModelError::domain(
                "instantaneous_impact_point: earth_gm must be positive, earth_rotation_rate and \
                 earth_rotation_angle finite",
            ));
        }
        let r0 = Vector3::from(io.vector3(self.position_eci));
        let v0 = Vector3::from(io.vector3(self.velocity_eci));
        if !(r0.iter().chain(v0.iter()).all(|x| x.is_finite()) && r0.norm() > 0.0) {
            return Err(ModelError::domain(
                "instantaneous_impact_point: position_eci / velocity_eci not finite or at the centre",
            ));
        }
        let ellipsoid = Ellipsoid { a, f };
        let t0 = io.time();
        let (point, time, valid) = match impact(r0, v0, mu, &ellipsoid, self.ground_height) {
            Some(i) => (
                ecef_from_eci(&i.position, omega, theta0, t0 + i.time),
                i.time,
                1.0,
            ),
            None => (ecef_from_eci(&r0, omega, theta0, t0), -1.0, 0.0),
        };
        let geo = ellipsoid.ecef_to_geodetic(&point);
        io.set_scalar(self.latitude, geo.latitude);
        io.set_scalar(self.longitude, geo.longitude);
        io.set_scalar(self.time_to_impact, time);
        io.set_scalar(self.valid, valid);
        Ok(())
    }
}

const IIP_PARAMS: &[ParamDoc] = &[ParamDoc {
    name: "ground_height",
    unit: "m",
    doc: "geodetic height of the impact surface above the ellipsoid, within +-100 km; \
          default 0",
}];

/// The `instantaneous_impact_point` kind.
pub const IIP_KIND: KindInfo = KindInfo {
    name: "instantaneous_impact_point",
    doc: "Instantaneous impact point: where the drag-free Kepler trajectory (point-mass \
          gravity earth_gm) from the current ECI state meets the ellipsoid at ground_height, \
          on the Earth rotating at earth_rotation_rate from earth_rotation_angle at t = 0: \
          geodetic latitude, longitude and time \
          to impact (universal-variable propagation, marching plus Illinois root finding).",
    params: IIP_PARAMS,
    example_params: r#"{"ground_height": 0.0}"#,
    create: InstantaneousImpactPoint::create,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::{PortRole, INPUT_ROLES, OUTPUT_ROLES};
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::json;

    const A: f64 = 6_378_137.0;
    const F: f64 = 1.0 / 298.257_223_563;
    const GM: f64 = 3.986_004_418e14;
    const OMEGA: f64 = 7.292_115e-5;
    const WGS84: Ellipsoid = Ellipsoid { a: A, f: F };

    /// An instance with its input and output buffers addressed by port name.
    struct Harness {
        inst: StaticInstance,
        inputs: Vec<f64>,
        outputs: Vec<f64>,
    }

    impl Harness {
        fn new(kind: &str, params: serde_json::Value) -> Result<Self, ModelError> {
            let inst = rts_plugin_api::testing::create(&LIBRARY, kind, params)?;
            let d = inst.declaration();
            let (ni, no) = (d.len_of(&INPUT_ROLES), d.len_of(&OUTPUT_ROLES));
            Ok(Harness {
                inst,
                inputs: vec![0.0; ni],
                outputs: vec![f64::NAN; no],
            })
        }
        fn offset(&self, roles: &[PortRole], name: &str) -> (usize, usize) {
            let mut at = 0;
            for p in self.inst.declaration().ports.iter() {
                if roles.contains(&p.role) {
                    if p.name == name {
                        return (at, p.size as usize);
                    }
                    at += p.size as usize;
                }
            }
            panic!("no port {name}");
        }
        fn set(&mut self, name: &str, v: &[f64]) {
            let (at, n) = self.offset(&INPUT_ROLES, name);
            assert_eq!(n, v.len());
            self.inputs[at..at + n].copy_from_slice(v);
        }
        fn out(&self, name: &str) -> f64 {
            let (at, n) = self.offset(&OUTPUT_ROLES, name);
            assert_eq!(n, 1);
            self.outputs[at]
        }
        fn call(&mut self, time: f64) -> Result<(), ModelError> {
            self.inst.derivatives(Buffers {
                time,
                stage: 0,
                inputs: &self.inputs,
                states: &mut [],
                outputs: &mut self.outputs,
                derivatives: &mut [],
            })
        }
        fn signature(&self) -> Vec<(String, PortRole, u32, String, String)> {
            rts_plugin_api::testing::port_signature(&self.inst)
                .into_iter()
                .map(|(n, r, s, u, f, _)| (n, r, s, u, f))
                .collect()
        }
    }

    fn sig(
        v: &[(&str, PortRole, u32, &str, &str)],
    ) -> Vec<(String, PortRole, u32, String, String)> {
        v.iter()
            .map(|(n, r, s, u, f)| (n.to_string(), *r, *s, u.to_string(), f.to_string()))
            .collect()
    }

    fn range(lat0: f64, lon0: f64) -> Harness {
        let mut h = Harness::new(
            "launch_range",
            json!({"launch_latitude_deg": lat0, "launch_longitude_deg": lon0}),
        )
        .unwrap();
        h.set("earth_semi_major_axis", &[A]);
        h.set("earth_flattening", &[F]);
        h
    }

    #[test]
    fn kinds_declare_their_ports_and_accept_their_examples() {
        use PortRole::*;
        rts_plugin_api::testing::check_examples(&LIBRARY).unwrap();
        assert_eq!(
            range(0.0, 0.0).signature(),
            sig(&[
                ("geodetic_latitude", Input, 1, "rad", "none"),
                ("longitude", Input, 1, "rad", "none"),
                ("earth_semi_major_axis", Input, 1, "m", "none"),
                ("earth_flattening", Input, 1, "1", "none"),
                ("ground_range", Output, 1, "m", "none"),
                ("ground_azimuth", Output, 1, "rad", "none"),
            ])
        );
        assert_eq!(
            Harness::new("instantaneous_impact_point", json!({}))
                .unwrap()
                .signature(),
            sig(&[
                ("position_eci", Input, 3, "m", "eci"),
                ("velocity_eci", Input, 3, "m/s", "eci"),
                ("earth_gm", Input, 1, "m^3/s^2", "none"),
                ("earth_rotation_rate", Input, 1, "rad/s", "none"),
                ("earth_rotation_angle", Input, 1, "rad", "none"),
                ("earth_semi_major_axis", Input, 1, "m", "none"),
                ("earth_flattening", Input, 1, "1", "none"),
                ("iip_latitude", Output, 1, "rad", "none"),
                ("iip_longitude", Output, 1, "rad", "none"),
                ("iip_time_to_impact", Output, 1, "s", "none"),
                ("iip_valid", Output, 1, "1", "none"),
            ])
        );
    }

    #[test]
    fn parameter_errors_name_the_parameter() {
        for (kind, params, word) in [
            (
                "launch_range",
                json!({"launch_latitude_deg": 91.0, "launch_longitude_deg": 0.0}),
                "launch_latitude_deg",
            ),
            (
                "launch_range",
                json!({"launch_latitude_deg": 10.0}),
                "launch_longitude_deg",
            ),
            (
                "launch_range",
                json!({"launch_latitude_deg": 1.0, "launch_longitude_deg": 0.0, "x": 1}),
                "x",
            ),
            (
                "instantaneous_impact_point",
                json!({"ground_height": 2e5}),
                "ground_height",
            ),
            (
                "instantaneous_impact_point",
                json!({"ground_hight": 0.0}),
                "ground_hight",
            ),
        ] {
            match Harness::new(kind, params) {
                Ok(_) => panic!("expected an error for {word}"),
                Err(e) => {
                    assert_eq!(e.kind, ErrorKind::Parameter);
                    assert!(e.message.contains(word), "{e}");
                }
            }
        }
    }

    /// GeodSolve0 of the GeographicLib test suite (JFK to CDG) through the model's ports, the
    /// launch point itself, and the ellipsoid taken from the inputs.
    #[test]
    fn launch_range_through_the_ports() {
        let mut h = range(40.6, -73.8);
        h.set("geodetic_latitude", &[49.016_666_67f64.to_radians()]);
        h.set("longitude", &[2.55f64.to_radians()]);
        h.call(0.0).unwrap();
        let (s, az) = (h.out("ground_range"), h.out("ground_azimuth"));
        eprintln!(
            "JFK-CDG through the ports: {s:.4} m, {:.7} deg",
            az.to_degrees()
        );
        assert!((s - 5_853_226.0).abs() < 0.5 && (az.to_degrees() - 53.470_22).abs() < 0.5e-5);

        h.set("geodetic_latitude", &[40.6f64.to_radians()]);
        h.set("longitude", &[(-73.8f64).to_radians()]);
        h.call(0.0).unwrap();
        assert_eq!(h.out("ground_range"), 0.0);
        assert!((0.0..std::f64::consts::TAU).contains(&h.out("ground_azimuth")));

        // a sphere from the inputs: great-circle distance along the equator, due west
        h = range(0.0, 10.0);
        h.set("earth_semi_major_axis", &[6_371_000.0]);
        h.set("earth_flattening", &[0.0]);
        h.set("longitude", &[5f64.to_radians()]);
        h.call(0.0).unwrap();
        assert!((h.out("ground_range") - 6_371_000.0 * 5f64.to_radians()).abs() < 1e-8);
        assert!((h.out("ground_azimuth") - 1.5 * PI).abs() < 1e-14);

        h.set("earth_semi_major_axis", &[0.0]);
        assert_eq!(h.call(0.0).unwrap_err().kind, ErrorKind::Domain);
        h.set("earth_semi_major_axis", &[A]);
        h.set("geodetic_latitude", &[2.0]);
        assert_eq!(h.call(0.0).unwrap_err().kind, ErrorKind::Domain);
    }

    /// Reference: RK4 integration of r'' = -GM r / |r|^3 in ECI at 0.01 s, the crossing of the
    /// geodetic height H located by bisection on the length of the last step.
    fn integrated_impact(r0: Vector3<f64>, v0: Vector3<f64>, height: f64) -> (f64, Vector3<f64>) {
        let acc = |r: &Vector3<f64>| -GM * r / r.norm().powi(3);
        let rk4 = |r: Vector3<f64>, v: Vector3<f64>, dt: f64| {
            let (k1r, k1v) = (v, acc(&r));
            let (k2r, k2v) = (v + 0.5 * dt * k1v, acc(&(r + 0.5 * dt * k1r)));
            let (k3r, k3v) = (v + 0.5 * dt * k2v, acc(&(r + 0.5 * dt * k2r)));
            let (k4r, k4v) = (v + dt * k3v, acc(&(r + dt * k3r)));
            (
                r + dt / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r),
                v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
            )
        };
        let gap = |r: &Vector3<f64>| WGS84.ecef_to_geodetic(r).height - height;
        let dt = 0.01;
        let (mut r, mut v, mut t) = (r0, v0, 0.0);
        loop {
            let (r1, v1) = rk4(r, v, dt);
            if gap(&r1) <= 0.0 {
                let (mut lo, mut hi) = (0.0, dt);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if gap(&rk4(r, v, mid).0) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let tm = 0.5 * (lo + hi);
                return (t + tm, rk4(r, v, tm).0);
            }
            (r, v, t) = (r1, v1, t + dt);
            assert!(t < 2e4, "no impact");
        }
    }

    /// ECI state of a vehicle at time t (s) at geodetic (lat, lon, h) with NED velocity
    /// relative to the Earth `v_ned`.
    fn eci_state(
        t: f64,
        lat: f64,
        lon: f64,
        h: f64,
        v_ned: [f64; 3],
    ) -> (Vector3<f64>, Vector3<f64>) {
        let r_ecef = WGS84.geodetic_to_ecef(lat, lon, h);
        let c_ne = rts_environment::geodesy::dcm_ned_from_ecef(lat, lon);
        let v_rel = c_ne.transpose() * Vector3::from(v_ned);
        let v_ecef = v_rel + Vector3::new(0.0, 0.0, OMEGA).cross(&r_ecef);
        // ECI = R3(-Omega t) ECEF
        let back = |x: &Vector3<f64>| ecef_from_eci(x, -OMEGA, 0.0, t);
        (back(&r_ecef), back(&v_ecef))
    }

    fn iip(height: f64) -> Harness {
        let mut h = Harness::new(
            "instantaneous_impact_point",
            json!({"ground_height": height}),
        )
        .unwrap();
        h.set("earth_gm", &[GM]);
        h.set("earth_rotation_rate", &[OMEGA]);
        h.set("earth_semi_major_axis", &[A]);
        h.set("earth_flattening", &[F]);
        h
    }

    /// Counts the calling thread's allocations (the test binary's global allocator: one per
    /// binary, so other modules' allocation tests should use [`allocations`]).
    struct CountingAllocator;

    thread_local! {
        static ALLOCATIONS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    }

    fn count() {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    }

    // SAFETY: forwards every call unchanged to the system allocator.
    unsafe impl std::alloc::GlobalAlloc for CountingAllocator {
        unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
            count();
            // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract.
            unsafe { std::alloc::System.alloc(layout) }
        }

        unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
            count();
            // SAFETY: the caller upholds `GlobalAlloc::alloc_zeroed`'s contract.
            unsafe { std::alloc::System.alloc_zeroed(layout) }
        }

        unsafe fn realloc(
            &self,
            ptr: *mut u8,
            layout: std::alloc::Layout,
            new_size: usize,
        ) -> *mut u8 {
            count();
            // SAFETY: the caller upholds `GlobalAlloc::realloc`'s contract.
            unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
        }

        unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
            // SAFETY: the caller upholds `GlobalAlloc::dealloc`'s contract.
            unsafe { std::alloc::System.dealloc(ptr, layout) }
        }
    }

    #[global_allocator]
    static GLOBAL: CountingAllocator = CountingAllocator;

    /// Allocations made so far by the calling thread.
    pub(crate) fn allocations() -> u64 {
        ALLOCATIONS.with(std::cell::Cell::get)
    }

    /// `derivatives` of both kinds allocates nothing, on every branch of the IIP search.
    #[test]
    fn derivatives_do_not_allocate() {
        let mut lr = range(67.89, 21.1);
        lr.set("geodetic_latitude", &[0.5]);
        lr.set("longitude", &[-2.0]);
        let mut hs = Vec::new();
        for (t0, lat, lon, alt, v_ned) in [
            (60.0, 67.89, 21.10, 60_000.0, [150.0, 80.0, -1_900.0]), // impact
            (0.0, 10.0, 20.0, 0.0, [0.0; 3]),                        // on the ground
            (0.0, 5.0, 5.0, 800_000.0, [0.0, -1_000.0, 11_500.0]),   // hyperbola, inbound
            (0.0, 5.0, 5.0, 800_000.0, [0.0, -1_000.0, -11_500.0]),  // hyperbola, outbound
        ] {
            let (r0, v0) = eci_state(t0, f64::to_radians(lat), f64::to_radians(lon), alt, v_ned);
            let mut h = iip(0.0);
            h.set("position_eci", r0.as_slice());
            h.set("velocity_eci", v0.as_slice());
            hs.push((t0, h));
        }
        let mut orbit = iip(0.0);
        let r = A + 400e3;
        orbit.set("position_eci", &[r, 0.0, 0.0]);
        orbit.set("velocity_eci", &[0.0, (GM / r).sqrt(), 0.0]);
        hs.push((0.0, orbit));
        let before = allocations();
        lr.call(0.0).unwrap();
        for (t0, h) in hs.iter_mut() {
            h.call(*t0).unwrap();
        }
        let n = allocations() - before;
        assert_eq!(n, 0, "{n} allocations");
        // the counter counts
        let v = std::hint::black_box(vec![1.0f64; 3]);
        assert!(allocations() > before && v.len() == 3);
        for (t0, h) in hs.iter_mut() {
            let start = std::time::Instant::now();
            for _ in 0..1000 {
                h.call(*t0).unwrap();
            }
            eprintln!(
                "IIP valid {}: {:.2} us per call",
                h.out("iip_valid"),
                start.elapsed().as_secs_f64() * 1e3
            );
        }
        assert_eq!(
            hs.iter()
                .map(|(_, h)| h.out("iip_valid"))
                .collect::<Vec<_>>(),
            [1.0, 1.0, 1.0, 0.0, 0.0]
        );
    }

    /// With a launch epoch (Earth rotation angle theta0 at t = 0) the same flight has its ECI
    /// state turned by R3(theta0)^T: the impact point and time are those of theta0 = 0. The
    /// Kepler search is invariant under rotations about Z (the geodetic height is), so the two
    /// differ by the rounding of the rotated inputs only: 1e-12 rad (6 um on the ground) and
    /// 1e-9 s, far above that rounding (~1e-15 relative) and far below any physical effect.
    #[test]
    fn the_earth_rotation_angle_turns_the_eci_input_only() {
        let theta0 = 4.321_f64;
        let t0 = 60.0;
        let (r0, v0) = eci_state(
            t0,
            67.89f64.to_radians(),
            21.1f64.to_radians(),
            60e3,
            [150.0, 80.0, -1_900.0],
        );
        let turn = |x: &Vector3<f64>| ecef_from_eci(x, 0.0, -theta0, 0.0);
        let mut outs = Vec::new();
        for (angle, r, v) in [(0.0, r0, v0), (theta0, turn(&r0), turn(&v0))] {
            let mut h = iip(0.0);
            h.set("earth_rotation_angle", &[angle]);
            h.set("position_eci", r.as_slice());
            h.set("velocity_eci", v.as_slice());
            h.call(t0).unwrap();
            assert_eq!(h.out("iip_valid"), 1.0);
            outs.push([
                h.out("iip_latitude"),
                h.out("iip_longitude"),
                h.out("iip_time_to_impact"),
            ]);
        }
        assert!((outs[0][0] - outs[1][0]).abs() < 1e-12, "{outs:?}");
        assert!((outs[0][1] - outs[1][1]).abs() < 1e-12, "{outs:?}");
        assert!((outs[0][2] - outs[1][2]).abs() < 1e-9, "{outs:?}");
        let mut h = iip(0.0);
        h.set("earth_rotation_angle", &[f64::NAN]);
        h.set("position_eci", r0.as_slice());
        h.set("velocity_eci", v0.as_slice());
        let e = h.call(t0).unwrap_err();
        assert!(e.message.contains("earth_rotation_angle"), "{e}");
    }

    /// (name, t0 s, latitude deg, longitude deg, height m, NED velocity relative to the Earth
    /// m/s, ground height m).
    type Case = (&'static str, f64, f64, f64, f64, [f64; 3], f64);

    /// Against the integrated ballistic trajectory: a sounding rocket after burnout over
    /// Esrange, a long-range ballistic arc across the equator, a shallow re-entry from a
    /// decayed orbit, a westward lob to a 1 km plateau, and an inbound hyperbola.
    #[test]
    fn iip_matches_an_integrated_trajectory() {
        let cases: [Case; 5] = [
            (
                "sounding rocket",
                60.0,
                67.89,
                21.10,
                60_000.0,
                [150.0, 80.0, -1_900.0],
                0.0,
            ),
            (
                "long range",
                400.0,
                30.0,
                -40.0,
                150_000.0,
                [-5_000.0, 3_000.0, -1_500.0],
                0.0,
            ),
            (
                "shallow re-entry",
                1_000.0,
                -10.0,
                100.0,
                120_000.0,
                [1_000.0, 6_800.0, 100.0],
                0.0,
            ),
            (
                "westward lob",
                5.0,
                45.0,
                7.0,
                5_000.0,
                [0.0, -300.0, -300.0],
                1_000.0,
            ),
            (
                "hyperbola",
                0.0,
                5.0,
                5.0,
                800_000.0,
                [0.0, -1_000.0, 11_500.0],
                0.0,
            ),
        ];
        let (mut worst_pos, mut worst_t) = (0.0f64, 0.0f64);
        for (name, t0, lat, lon, alt, v_ned, height) in cases {
            let (r0, v0) = eci_state(t0, lat.to_radians(), lon.to_radians(), alt, v_ned);
            let (t_ref, r_ref) = integrated_impact(r0, v0, height);
            let ref_geo = WGS84.ecef_to_geodetic(&ecef_from_eci(&r_ref, OMEGA, 0.0, t0 + t_ref));
            let mut h = iip(height);
            h.set("position_eci", r0.as_slice());
            h.set("velocity_eci", v0.as_slice());
            h.call(t0).unwrap();
            let (la, lo, tt) = (
                h.out("iip_latitude"),
                h.out("iip_longitude"),
                h.out("iip_time_to_impact"),
            );
            assert_eq!(h.out("iip_valid"), 1.0, "{name}");
            // surface distance of the two points, m (small: local flat-Earth metric)
            let d = ((la - ref_geo.latitude) * A).hypot((lo - ref_geo.longitude) * A * la.cos());
            let dt = tt - t_ref;
            eprintln!(
                "{name}: time {tt:.6} s (integrated {t_ref:.6} s, {dt:+e} s), \
                 lat {:.6} lon {:.6} deg, point {d:e} m",
                la.to_degrees(),
                lo.to_degrees()
            );
            worst_pos = worst_pos.max(d);
            worst_t = worst_t.max(dt.abs());
            // the direct call agrees with the port values
            let i = impact(r0, v0, GM, &WGS84, height).unwrap();
            assert_eq!(i.time, tt);
            assert!(
                (WGS84.ecef_to_geodetic(&i.position).height - height).abs() < 1e-6,
                "{name}"
            );
        }
        eprintln!("IIP vs integration: worst point {worst_pos:e} m, worst time {worst_t:e} s");
        assert!(
            worst_pos < 1e-3 && worst_t < 1e-6,
            "{worst_pos:e} m, {worst_t:e} s"
        );
    }

    /// On the pad (at the ground height, at rest relative to the Earth) the impact is now and
    /// here; a circular orbit and an outbound hyperbola have none; the conic's time equation
    /// agrees with the period.
    #[test]
    fn iip_special_cases() {
        let mut h = iip(0.0);
        let (lat, lon) = (0.3, -1.2);
        let (r0, v0) = eci_state(123.0, lat, lon, 0.0, [0.0; 3]);
        h.set("position_eci", r0.as_slice());
        h.set("velocity_eci", v0.as_slice());
        h.call(123.0).unwrap();
        assert_eq!(h.out("iip_time_to_impact"), 0.0);
        assert_eq!(h.out("iip_valid"), 1.0);
        assert!((h.out("iip_latitude") - lat).abs() < 1e-14);
        assert!((h.out("iip_longitude") - lon).abs() < 1e-14);

        // circular orbit at 400 km, inclined 51.6 deg
        let r = A + 400e3;
        let vc = (GM / r).sqrt();
        let inc = 51.6f64.to_radians();
        let r0 = Vector3::new(r, 0.0, 0.0);
        let v0 = Vector3::new(0.0, vc * inc.cos(), vc * inc.sin());
        h.set("position_eci", r0.as_slice());
        h.set("velocity_eci", v0.as_slice());
        h.call(10.0).unwrap();
        assert_eq!(h.out("iip_valid"), 0.0);
        assert_eq!(h.out("iip_time_to_impact"), -1.0);
        assert!(h.out("iip_latitude").abs() < 1e-12);
        assert!((h.out("iip_longitude") + OMEGA * 10.0).abs() < 1e-12);

        // the ellipsoid's shape: an ellipse from apoapsis 7000 km to periapsis 6375 km (below
        // a, above b) hits the Earth when its periapsis is over the equator, and passes 18 km
        // over the pole when it is over the pole (a whole period marched)
        let (ra, rp) = (7_000e3, 6_375e3);
        let va = (GM * (2.0 / ra - 2.0 / (ra + rp))).sqrt();
        for (r0, v0, hits) in [
            (
                Vector3::new(-ra, 0.0, 0.0),
                Vector3::new(0.0, -va, 0.0),
                true,
            ),
            (
                Vector3::new(0.0, 0.0, -ra),
                Vector3::new(va, 0.0, 0.0),
                false,
            ),
        ] {
            h.set("position_eci", r0.as_slice());
            h.set("velocity_eci", v0.as_slice());
            h.call(0.0).unwrap();
            assert_eq!(h.out("iip_valid"), f64::from(u8::from(hits)));
            if hits {
                let (t_ref, r_ref) = integrated_impact(r0, v0, 0.0);
                let geo = WGS84.ecef_to_geodetic(&ecef_from_eci(&r_ref, OMEGA, 0.0, t_ref));
                let d = ((h.out("iip_latitude") - geo.latitude) * A)
                    .hypot((h.out("iip_longitude") - geo.longitude) * A);
                let dt = h.out("iip_time_to_impact") - t_ref;
                eprintln!("equatorial periapsis below a: {t_ref:.6} s, {dt:+e} s, {d:e} m");
                assert!(dt.abs() < 1e-6 && d < 1e-3);
            }
        }

        // outbound hyperbola
        h.set("velocity_eci", &[12_000.0, 0.0, 0.0]);
        h.call(0.0).unwrap();
        assert_eq!(h.out("iip_valid"), 0.0);

        // the conic: one period of the circular orbit at chi = 2 pi sqrt(a)
        let c = Conic::new(r0, v0, GM);
        let (t, rp, _) = c.at(2.0 * PI / c.alpha.sqrt());
        let period = 2.0 * PI * (r.powi(3) / GM).sqrt();
        assert!(
            (t - period).abs() < 1e-9 * period && (rp - r0).norm() < 1e-5,
            "{t} {period}"
        );
        // Stumpff functions: the series (|z| < 1) against the closed forms, and continuity
        // across the switch at |z| = 1
        for z in [0.9f64, -0.9] {
            let (c, s) = stumpff(z);
            let (cf, sf) = if z > 0.0 {
                let w = z.sqrt();
                ((1.0 - w.cos()) / z, (w - w.sin()) / (z * w))
            } else {
                let w = (-z).sqrt();
                ((w.cosh() - 1.0) / -z, (w.sinh() - w) / (-z * w))
            };
            assert!((c - cf).abs() < 1e-15 && (s - sf).abs() < 1e-15, "{z}");
        }
        for z in [-1.0f64, 1.0] {
            let (c0, s0) = stumpff(z * (1.0 - 1e-12));
            let (c1, s1) = stumpff(z * (1.0 + 1e-12));
            assert!((c0 - c1).abs() < 1e-13 && (s0 - s1).abs() < 1e-13, "{z}");
        }
        assert_eq!(stumpff(0.0), (0.5, 1.0 / 6.0));

        h.set("earth_gm", &[0.0]);
        assert_eq!(h.call(0.0).unwrap_err().kind, ErrorKind::Domain);
    }
}
