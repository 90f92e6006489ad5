//! The paper's 12-state 6-DOF equations of motion (seed paper eqs. 1-8 as corrected in
//! `shared/docs/models.md`, "Equations of motion" and "Rotation with variable mass"), with the
//! kinematic helpers that relate the states to ECEF, ECI and geodetic NED.
//!
//! Frames (all right-handed):
//! * F_I (ECI): Z along the spin axis; F_E (ECEF) turns about Z at Omega (rad/s) and is at the
//!   Earth rotation angle theta0 from F_I at t = 0 (`sim.earth_rotation_angle`, 0 without a
//!   launch epoch: then F_I coincides with F_E at t = 0): `C_EI(t) = R3(theta0 + Omega t)`.
//! * F_V: geocentric local vertical at the vehicle, X north, Y east, Z towards the Earth's
//!   centre, defined by the geocentric latitude lambda and the longitude mu.
//! * NED: geodetic north-east-down (Z along the inward ellipsoid normal).
//! * F_B: body, x towards the nose; attitude `C_BV = R1(phi) R3(psi) R2(theta)` (2-3-1).
//!
//! Sources: Mooij (1997), "The motion of a vehicle in a planetary atmosphere" (translational
//! equations in a rotating frame, spherical position kinematics, transport rate); Cornelisse,
//! Schöyer and Wakker (1979), "Rocket Propulsion and Spaceflight Dynamics" (rotation of a body
//! of variable mass: inertia-variation and jet-damping moments).

use crate::attitude::{dcm_231_of, dcm_321, euler231_from_dcm, euler231_rates_of, r3};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Number of states of the 12-state model.
pub const STATE_LEN: usize = 12;

/// State names in state order (units: m/s, m, rad, rad/s, rad).
pub const STATE_NAMES: [&str; STATE_LEN] = [
    "u", "v", "w", "R", "mu", "lambda", "p", "q", "r", "theta", "psi", "phi",
];

/// The 12 states, in the order of [`STATE_NAMES`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Euler231State {
    /// `[u, v, w]`: velocity relative to the Earth (d/dt of the ECEF position), F_B, m/s.
    pub v_rel_body: Vector3<f64>,
    /// `R`: distance of the CM from the Earth's centre, m.
    pub radius: f64,
    /// `mu`: longitude (ECEF, east positive), rad.
    pub longitude: f64,
    /// `lambda`: geocentric latitude, rad.
    pub latitude: f64,
    /// `[p, q, r]`: angular velocity of F_B relative to F_I, F_B components, rad/s.
    pub omega_body: Vector3<f64>,
    /// 2-3-1 angle about the F_V Y (east) axis, rad.
    pub theta: f64,
    /// 2-3-1 angle about the intermediate Z axis, rad (singular at +-pi/2).
    pub psi: f64,
    /// 2-3-1 angle about the body x axis, rad.
    pub phi: f64,
}

impl Euler231State {
    /// From the 12 values in state order.
    pub fn from_array(x: &[f64; STATE_LEN]) -> Self {
        Self {
            v_rel_body: Vector3::new(x[0], x[1], x[2]),
            radius: x[3],
            longitude: x[4],
            latitude: x[5],
            omega_body: Vector3::new(x[6], x[7], x[8]),
            theta: x[9],
            psi: x[10],
            phi: x[11],
        }
    }

    /// From the first 12 values of `x` (state order); `None` if `x` is shorter.
    pub fn from_slice(x: &[f64]) -> Option<Self> {
        let head: &[f64; STATE_LEN] = x.get(..STATE_LEN)?.try_into().ok()?;
        Some(Self::from_array(head))
    }

    /// The 12 values in state order.
    pub fn to_array(&self) -> [f64; STATE_LEN] {
        let v = &self.v_rel_body;
        let w = &self.omega_body;
        [
            v.x,
            v.y,
            v.z,
            self.radius,
            self.longitude,
            self.latitude,
            w.x,
            w.y,
            w.z,
            self.theta,
            self.psi,
            self.phi,
        ]
    }

    /// Writes the 12 values (state order) into `out[..12]`.
    ///
    /// # Panics
    /// If `out.len() < 12`.
    pub fn write_to(&self, out: &mut [f64]) {
        out[..STATE_LEN].copy_from_slice(&self.to_array());
    }

    /// `C_BV` (F_V -> F_B) of the 2-3-1 angles.
    pub fn dcm_body_from_v(&self) -> Matrix3<f64> {
        self.trig().dcm_body_from_v()
    }

    /// The sines and cosines of the five angles, each computed once.
    pub fn trig(&self) -> StateTrig {
        StateTrig {
            theta: self.theta.sin_cos(),
            psi: self.psi.sin_cos(),
            phi: self.phi.sin_cos(),
            longitude: self.longitude.sin_cos(),
            latitude: self.latitude.sin_cos(),
        }
    }
}

/// The (sine, cosine) pairs of the angles of an [`Euler231State`] (dimensionless), so that the
/// rotations, the position and the rates of one state share one `sin_cos` per angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateTrig {
    /// Of the 2-3-1 angle theta.
    pub theta: (f64, f64),
    /// Of the 2-3-1 angle psi.
    pub psi: (f64, f64),
    /// Of the 2-3-1 angle phi.
    pub phi: (f64, f64),
    /// Of the longitude mu.
    pub longitude: (f64, f64),
    /// Of the geocentric latitude lambda.
    pub latitude: (f64, f64),
}

impl StateTrig {
    /// `C_BV` (F_V -> F_B), [`crate::attitude::dcm_231`] of the angles.
    pub fn dcm_body_from_v(&self) -> Matrix3<f64> {
        dcm_231_of(self.theta, self.psi, self.phi)
    }

    /// `C_VE` (ECEF -> F_V), [`dcm_v_from_ecef`] of the longitude and latitude.
    pub fn dcm_v_from_ecef(&self) -> Matrix3<f64> {
        dcm_v_of(self.longitude, self.latitude)
    }

    /// `C_BE = C_BV C_VE` (ECEF -> F_B), [`dcm_body_from_ecef`].
    pub fn dcm_body_from_ecef(&self) -> Matrix3<f64> {
        self.dcm_body_from_v() * self.dcm_v_from_ecef()
    }

    /// ECEF position (m) at the distance `radius` (m), [`position_ecef`].
    pub fn position_ecef(&self, radius: f64) -> Vector3<f64> {
        let ((sm, cm), (sl, cl)) = (self.longitude, self.latitude);
        radius * Vector3::new(cl * cm, cl * sm, sl)
    }
}

/// Which variable-mass moments the rotational equation applies (models.md: one switch,
/// default `full`; `inertia_rate_only` reproduces the paper's RTS/ROSI comparison).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VariableMassMoments {
    /// Neither -İ ω nor the exhaust (jet-damping) term.
    None,
    /// -İ ω only (the exhaust is assumed to carry no angular momentum).
    InertiaRateOnly,
    /// -İ ω - exhaust_tensor ω.
    #[default]
    Full,
}

/// Everything the 12-state equations need besides the state, at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Euler231Inputs {
    /// Vehicle mass M, kg.
    pub mass: f64,
    /// Inertia tensor about the CM, F_B axes, kg m^2.
    pub inertia: Matrix3<f64>,
    /// İ: d/dt of the inertia as seen in F_B (negative during a burn, includes the CM's
    /// motion through the structure), kg m^2/s.
    pub inertia_rate: Matrix3<f64>,
    /// Sum over motors of ṁ_e [(r_e·r_e) 1 - r_e r_eᵀ + J_e] about the current CM, F_B axes,
    /// kg m^2/s (r_e nozzle-exit centre from the CM, J_e the exhaust's spread over the exit).
    pub exhaust_tensor: Matrix3<f64>,
    /// All external forces except gravitation (aerodynamics, thrust, ...), F_B, N.
    pub force_body: Vector3<f64>,
    /// All external moments about the CM (including r_T × F_T, excluding the variable-mass
    /// terms), F_B, N m.
    pub moment_body: Vector3<f64>,
    /// Gravitational acceleration (mass attraction only, no centrifugal part), ECEF, m/s^2;
    /// rotated to F_B internally with C_BE = C_BV C_VE.
    pub gravitation_ecef: Vector3<f64>,
    /// Earth rotation rate Omega about ECEF Z, rad/s.
    pub omega_earth: f64,
    /// Earth rotation angle theta0 at t = 0 (ECI -> ECEF about Z), rad: not used by the
    /// 12-state equations (written in ECEF-based coordinates), only by the quaternion model's
    /// `C_IE`.
    pub earth_rotation_angle: f64,
    /// Variable-mass moment switch.
    pub variable_mass: VariableMassMoments,
}

/// ECEF position (m) of the spherical coordinates: R (m), longitude mu (rad), geocentric
/// latitude lambda (rad).
pub fn position_ecef(radius: f64, longitude: f64, latitude: f64) -> Vector3<f64> {
    let (sm, cm) = longitude.sin_cos();
    let (sl, cl) = latitude.sin_cos();
    radius * Vector3::new(cl * cm, cl * sm, sl)
}

/// [`dcm_v_from_ecef`] of the (sine, cosine) pairs of the longitude and latitude.
fn dcm_v_of((sm, cm): (f64, f64), (sl, cl): (f64, f64)) -> Matrix3<f64> {
    Matrix3::new(
        -sl * cm,
        -sl * sm,
        cl,
        -sm,
        cm,
        0.0,
        -cl * cm,
        -cl * sm,
        -sl,
    )
}

/// `C_VE` (ECEF -> F_V): rows are the geocentric north, east and down unit vectors in ECEF,
/// `R2(-(lambda + pi/2)) R3(mu)` (longitude mu, geocentric latitude lambda, rad).
pub fn dcm_v_from_ecef(longitude: f64, latitude: f64) -> Matrix3<f64> {
    dcm_v_of(longitude.sin_cos(), latitude.sin_cos())
}

/// `C_NE` (ECEF -> geodetic NED): rows N, E, D in ECEF of the longitude and the geodetic
/// latitude (rad; longitude first, as in [`dcm_v_from_ecef`]).
pub fn dcm_ned_from_ecef(longitude: f64, geodetic_latitude: f64) -> Matrix3<f64> {
    dcm_v_from_ecef(longitude, geodetic_latitude)
}

/// `C_BE = C_BV C_VE` (ECEF -> F_B) of a state.
pub fn dcm_body_from_ecef(state: &Euler231State) -> Matrix3<f64> {
    state.dcm_body_from_v() * dcm_v_from_ecef(state.longitude, state.latitude)
}

/// `C_BN = C_BE C_NEᵀ` (geodetic NED at the given longitude and geodetic latitude, rad ->
/// F_B), for 3-2-1 outputs relative to geodetic NED.
pub fn dcm_body_from_ned(
    state: &Euler231State,
    longitude: f64,
    geodetic_latitude: f64,
) -> Matrix3<f64> {
    dcm_body_from_ecef(state) * dcm_ned_from_ecef(longitude, geodetic_latitude).transpose()
}

/// `C_EI = R3(theta0 + Omega t)` (ECI -> ECEF) at time `t` (s), Omega in rad/s, theta0 the
/// Earth rotation angle at t = 0 (rad; 0: ECI = ECEF at t = 0). The angle is `Omega t +
/// theta0`, which is `Omega t` itself, bit for bit, when theta0 = 0.
pub fn dcm_ecef_from_eci(t: f64, omega_earth: f64, theta0: f64) -> Matrix3<f64> {
    r3(omega_earth * t + theta0)
}

/// Earth-relative velocity (d/dt of the ECEF position), ECEF components, m/s: `C_EB V_rel`.
pub fn velocity_rel_ecef(state: &Euler231State) -> Vector3<f64> {
    dcm_body_from_ecef(state).transpose() * state.v_rel_body
}

/// Inertial position, ECI components, m, at time `t` (s): `C_IE r_E` (Omega rad/s, theta0 rad
/// as in [`dcm_ecef_from_eci`]).
pub fn position_eci(t: f64, omega_earth: f64, theta0: f64, state: &Euler231State) -> Vector3<f64> {
    dcm_ecef_from_eci(t, omega_earth, theta0).transpose()
        * position_ecef(state.radius, state.longitude, state.latitude)
}

/// Inertial velocity (d/dt of the ECI position), ECI components, m/s, at time `t` (s):
/// `C_IE (v_rel + Omega × r)` with the ECEF vectors v_rel, r and Omega = [0, 0, Omega]
/// (theta0 rad as in [`dcm_ecef_from_eci`]).
pub fn velocity_eci(t: f64, omega_earth: f64, theta0: f64, state: &Euler231State) -> Vector3<f64> {
    let r = position_ecef(state.radius, state.longitude, state.latitude);
    let omega = Vector3::new(0.0, 0.0, omega_earth);
    dcm_ecef_from_eci(t, omega_earth, theta0).transpose()
        * (velocity_rel_ecef(state) + omega.cross(&r))
}

/// Angular velocity of F_B relative to the Earth (F_E), F_B components, rad/s:
/// `omega - C_BE [0, 0, Omega]`.
pub fn omega_rel_earth_body(state: &Euler231State, omega_earth: f64) -> Vector3<f64> {
    state.omega_body - dcm_body_from_ecef(state) * Vector3::new(0.0, 0.0, omega_earth)
}

/// Angular velocity of F_V relative to F_I, F_V components, rad/s (models.md "Transport rate";
/// Mooij 1997): `[V_E/R + Omega cos lambda, -V_N/R, -V_E tan(lambda)/R - Omega sin lambda]`,
/// from the Earth-relative velocity `v_v = (V_N, V_E, V_D)` in F_V (m/s), R (m), the geocentric
/// latitude lambda (rad) and Omega (rad/s).
pub fn omega_v_inertial(
    v_v: &Vector3<f64>,
    radius: f64,
    latitude: f64,
    omega_earth: f64,
) -> Vector3<f64> {
    omega_v_inertial_of(v_v, radius, latitude.sin_cos(), omega_earth)
}

/// [`omega_v_inertial`] (rad/s, F_V) of the (sine, cosine) pair of the geocentric latitude.
fn omega_v_inertial_of(
    v_v: &Vector3<f64>,
    radius: f64,
    (sl, cl): (f64, f64),
    omega_earth: f64,
) -> Vector3<f64> {
    Vector3::new(
        v_v.y / radius + omega_earth * cl,
        -v_v.x / radius,
        -v_v.y * sl / (cl * radius) - omega_earth * sl,
    )
}

/// Angular velocity of geodetic NED relative to F_I, NED components, rad/s:
/// `[V_E/(N+h) + Omega cos phi, -V_N/(M+h), -V_E tan(phi)/(N+h) - Omega sin phi]`, from the
/// Earth-relative NED velocity (m/s), the geodetic latitude phi (rad), the meridian and
/// prime-vertical radii of curvature plus the height, M + h and N + h (m), and Omega (rad/s).
pub fn omega_ned_inertial(
    velocity_ned: &Vector3<f64>,
    geodetic_latitude: f64,
    meridian_radius_plus_h: f64,
    prime_vertical_radius_plus_h: f64,
    omega_earth: f64,
) -> Vector3<f64> {
    let (sp, cp) = geodetic_latitude.sin_cos();
    Vector3::new(
        velocity_ned.y / prime_vertical_radius_plus_h + omega_earth * cp,
        -velocity_ned.x / meridian_radius_plus_h,
        -velocity_ned.y * sp / (cp * prime_vertical_radius_plus_h) - omega_earth * sp,
    )
}

/// Rotational equation of a body of variable mass (models.md "Rotation with variable mass";
/// Cornelisse et al. 1979, Mooij 1997), about the CM, F_B components:
///
/// ```text
/// I dω/dt = M - ω × (I ω) - İ ω - E ω
/// ```
///
/// with M = `moment_body`, İ = `inertia_rate` (applied with `InertiaRateOnly` and `Full`) and
/// E = `exhaust_tensor` (applied with `Full` only). Returns dω/dt (rad/s^2); solved by
/// [`solve_3x3`] (closed-form LDL^T of a symmetric positive definite inertia, else LU); all
/// NaN if the inertia is singular.
pub fn angular_acceleration(omega: &Vector3<f64>, inputs: &Euler231Inputs) -> Vector3<f64> {
    let mut rhs = inputs.moment_body - omega.cross(&(inputs.inertia * omega));
    match inputs.variable_mass {
        VariableMassMoments::None => {}
        VariableMassMoments::InertiaRateOnly => rhs -= inputs.inertia_rate * omega,
        VariableMassMoments::Full => rhs -= (inputs.inertia_rate + inputs.exhaust_tensor) * omega,
    }
    solve_3x3(&inputs.inertia, &rhs).unwrap_or_else(|| Vector3::repeat(f64::NAN))
}

/// The solution x of `a x = b` (x in b's units over a's): for a symmetric positive definite
/// `a` (an inertia tensor) by the closed-form LDL^T factorisation of [`solve_ldlt_3x3`],
/// otherwise (not bitwise symmetric, not positive definite, not finite) by nalgebra's LU
/// factorisation with partial pivoting. `None` if `a` is singular. Allocates nothing.
pub fn solve_3x3(a: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    let symmetric = a[(1, 0)] == a[(0, 1)] && a[(2, 0)] == a[(0, 2)] && a[(2, 1)] == a[(1, 2)];
    symmetric
        .then(|| solve_ldlt_3x3(a, b))
        .flatten()
        .or_else(|| a.lu().solve(b))
}

/// The solution x of `a x = b` (x in b's units over a's) by the LDL^T factorisation of the
/// lower triangle of `a`, unrolled (no pivoting, no square roots): backward stable for a
/// symmetric positive definite `a`, forward error of order kappa(a) eps |x| as LU with partial
/// pivoting. `None` unless every pivot d_i is positive (not positive definite, or NaN).
fn solve_ldlt_3x3(a: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    let positive = |d: f64| (d > 0.0).then_some(d);
    let d0 = positive(a[(0, 0)])?;
    let l10 = a[(1, 0)] / d0;
    let l20 = a[(2, 0)] / d0;
    let d1 = positive(a[(1, 1)] - l10 * a[(1, 0)])?;
    let e21 = a[(2, 1)] - l20 * a[(1, 0)];
    let l21 = e21 / d1;
    let d2 = positive(a[(2, 2)] - l20 * a[(2, 0)] - l21 * e21)?;
    let y1 = b.y - l10 * b.x;
    let y2 = b.z - l20 * b.x - l21 * y1;
    let x2 = y2 / d2;
    let x1 = y1 / d1 - l21 * x2;
    let x0 = b.x / d0 - l10 * x1 - l20 * x2;
    Some(Vector3::new(x0, x1, x2))
}

/// Time derivatives of the 12 states (state order, SI units per second).
///
/// With V_rel in F_B, C_BV the 2-3-1 matrix, C_BE = C_BV C_VE, and in F_V
/// `R = [0, 0, -R]`, `Omega = [Omega cos lambda, 0, -Omega sin lambda]`:
///
/// * eq. 1 (models.md, as printed in the paper; Mooij 1997), every vector in F_B:
///   `dV_rel/dt|_B = F/M + g - Omega × (Omega × R) - (omega + Omega) × V_rel`
///   (g = C_BE `gravitation_ecef`, gravitation without the centrifugal part);
/// * eqs. 2-4 (models.md, **corrected**: the paper swaps the indices), with
///   `(V_N, V_E, V_D) = C_BVᵀ V_rel`: `dR/dt = -V_D`, `dmu/dt = V_E / (R cos lambda)`,
///   `dlambda/dt = V_N / R`;
/// * eq. 5: the rotational equation of [`angular_acceleration`];
/// * eqs. 6-8 ([`euler231_rates`]) driven by the rates relative to F_V,
///   `(p1, q1, r1) = omega - C_BV omega_VI` with omega_VI of [`omega_v_inertial`].
///
/// Singular (non-finite) at the poles (cos lambda = 0), at psi = +-pi/2, for R = 0 or M = 0.
/// Allocates nothing.
pub fn derivatives(state: &Euler231State, inputs: &Euler231Inputs) -> [f64; STATE_LEN] {
    derivatives_with_trig(state, &state.trig(), inputs)
}

/// [`derivatives`] with the state's sines and cosines `trig` (of [`Euler231State::trig`]).
pub fn derivatives_with_trig(
    state: &Euler231State,
    trig: &StateTrig,
    inputs: &Euler231Inputs,
) -> [f64; STATE_LEN] {
    let c_bv = trig.dcm_body_from_v();
    let c_be = c_bv * trig.dcm_v_from_ecef();
    let (sl, cl) = trig.latitude;
    let big_omega = inputs.omega_earth;
    let radius = state.radius;
    let v = state.v_rel_body;
    let omega = state.omega_body;

    let omega_earth_v = Vector3::new(big_omega * cl, 0.0, -big_omega * sl);
    let r_v = Vector3::new(0.0, 0.0, -radius);
    let centrifugal_v = omega_earth_v.cross(&omega_earth_v.cross(&r_v));
    let omega_earth_b = c_bv * omega_earth_v;
    let dv = inputs.force_body * (1.0 / inputs.mass) + c_be * inputs.gravitation_ecef
        - c_bv * centrifugal_v
        - (omega + omega_earth_b).cross(&v);

    let v_v = c_bv.transpose() * v;
    let d_radius = -v_v.z;
    let d_longitude = v_v.y / (radius * cl);
    let d_latitude = v_v.x / radius;

    let domega = angular_acceleration(&omega, inputs);

    let rel = omega - c_bv * omega_v_inertial_of(&v_v, radius, trig.latitude, big_omega);
    let (d_theta, d_psi, d_phi) = euler231_rates_of(trig.psi, trig.phi, rel.x, rel.y, rel.z);

    [
        dv.x,
        dv.y,
        dv.z,
        d_radius,
        d_longitude,
        d_latitude,
        domega.x,
        domega.y,
        domega.z,
        d_theta,
        d_psi,
        d_phi,
    ]
}

/// How the initial body angular velocity is given (all in F_B components, rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitialBodyRates {
    /// Relative to F_I (the state omega itself).
    Inertial(Vector3<f64>),
    /// Relative to the Earth (F_E): omega = rates + C_BE [0, 0, Omega]. This is what the NESC
    /// check-cases call "zero rate relative to the launch site" (their cases 1, 9, 10, 17).
    RelativeToEarth(Vector3<f64>),
    /// Relative to the local geodetic NED frame: omega = rates + C_BN omega_NI, where omega_NI
    /// (Earth rate plus transport rate, [`omega_ned_inertial`]) uses the radii of curvature.
    RelativeToNed {
        /// Body rates relative to NED, F_B, rad/s.
        rates: Vector3<f64>,
        /// Meridian radius of curvature M at the geodetic latitude, m.
        meridian_radius: f64,
        /// Prime-vertical radius of curvature N at the geodetic latitude, m.
        prime_vertical_radius: f64,
        /// Geodetic height h, m.
        height: f64,
    },
}

/// User-facing (geodetic) initial conditions for [`initial_state`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialConditions {
    /// CM position, ECEF, m (the caller converts geodetic -> ECEF with its Earth model).
    pub position_ecef: Vector3<f64>,
    /// Geodetic latitude of that position, rad (defines NED).
    pub geodetic_latitude: f64,
    /// Longitude of that position, rad (defines NED).
    pub longitude: f64,
    /// Earth-relative velocity, geodetic NED components, m/s.
    pub velocity_ned: Vector3<f64>,
    /// 3-2-1 yaw (heading) of F_B relative to geodetic NED, rad.
    pub yaw: f64,
    /// 3-2-1 pitch of F_B relative to geodetic NED, rad.
    pub pitch: f64,
    /// 3-2-1 roll of F_B relative to geodetic NED, rad.
    pub roll: f64,
    /// Initial body angular velocity.
    pub body_rates: InitialBodyRates,
    /// Earth rotation rate Omega, rad/s.
    pub omega_earth: f64,
    /// Earth rotation angle theta0 at t = 0, rad (`C_EI(t) = R3(theta0 + Omega t)`): used by
    /// the quaternion model's ECI state, not by the 12 states (ECEF-based).
    pub earth_rotation_angle: f64,
}

/// The 12 states of geodetic initial conditions: R = |r|, mu = atan2(y, x),
/// lambda = atan2(z, sqrt(x^2 + y^2)), C_BV = C_BN C_NE C_VEᵀ (2-3-1 angles extracted by
/// [`euler231_from_dcm`]; at psi = +-90 deg, e.g. NESC case 9, theta is set to 0 and the
/// state is valid but the derivatives are not), V_rel = C_BN v_ned, omega per
/// [`InitialBodyRates`].
pub fn initial_state(ic: &InitialConditions) -> Euler231State {
    let r = ic.position_ecef;
    let radius = r.norm();
    let longitude = r.y.atan2(r.x);
    let latitude = r.z.atan2(r.x.hypot(r.y));
    let c_bn = dcm_321(ic.yaw, ic.pitch, ic.roll);
    let c_ne = dcm_ned_from_ecef(ic.longitude, ic.geodetic_latitude);
    let c_be = c_bn * c_ne;
    let c_bv = c_be * dcm_v_from_ecef(longitude, latitude).transpose();
    let (theta, psi, phi) = euler231_from_dcm(&c_bv);
    let omega_body = match ic.body_rates {
        InitialBodyRates::Inertial(w) => w,
        InitialBodyRates::RelativeToEarth(w) => w + c_be * Vector3::new(0.0, 0.0, ic.omega_earth),
        InitialBodyRates::RelativeToNed {
            rates,
            meridian_radius,
            prime_vertical_radius,
            height,
        } => {
            rates
                + c_bn
                    * omega_ned_inertial(
                        &ic.velocity_ned,
                        ic.geodetic_latitude,
                        meridian_radius + height,
                        prime_vertical_radius + height,
                        ic.omega_earth,
                    )
        }
    };
    Euler231State {
        v_rel_body: c_bn * ic.velocity_ned,
        radius,
        longitude,
        latitude,
        omega_body,
        theta,
        psi,
        phi,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::{euler321_from_dcm, r1, r2, r3, vee};

    const WGS84_A: f64 = 6_378_137.0;
    const WGS84_F: f64 = 1.0 / 298.257_223_563;
    const GM: f64 = 3.986_004_418e14;
    const OMEGA_WGS84: f64 = 7.292_115e-5;
    const FT: f64 = 0.3048;

    type X = [f64; STATE_LEN];

    /// `b - a x` with each row's dot product compensated (error-free products by `mul_add`,
    /// Neumaier sums): the residual of iterative refinement, accurate to about eps^2.
    fn compensated_residual(a: &Matrix3<f64>, x: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|i, _| {
            let (mut sum, mut carry) = (b[i], 0.0);
            for j in 0..3 {
                let p = -a[(i, j)] * x[j];
                let p_error = (-a[(i, j)]).mul_add(x[j], -p);
                let t = sum + p;
                let z = t - sum;
                carry += (sum - (t - z)) + (p - z) + p_error;
                sum = t;
            }
            sum + carry
        })
    }

    /// `solve_3x3` on inertia tensors (symmetric positive definite, principal moments 1 to 1e6
    /// kg m^2 about random axes, condition number kappa up to 1e6) against the exact solution
    /// (nalgebra's LU refined three times with compensated residuals): LU with partial pivoting
    /// and LDL^T are both backward stable there, with forward errors of order kappa eps |x|
    /// (LU measured 0.76 kappa eps |x| in the max norms), so the bound is 4 kappa eps |x|.
    /// Matrices it hands to LU (not symmetric, not positive definite) give LU's bits.
    #[test]
    fn solve_3x3_is_accurate_to_round_off() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let norm = |m: &Matrix3<f64>| (0..3).map(|i| m.row(i).abs().sum()).fold(0.0, f64::max);
        let bits = |v: Option<Vector3<f64>>| v.map(|v| v.map(f64::to_bits));
        let mut worst = [0.0_f64; 2];
        for _ in 0..20_000 {
            let b = Vector3::from_fn(|_, _| uniform() * 1e3);
            let axes = r1(3.0 * uniform()) * r2(3.0 * uniform()) * r3(3.0 * uniform());
            let moments = Vector3::from_fn(|_, _| 10f64.powf(3.0 + 3.0 * uniform()));
            let mut a = axes.transpose() * Matrix3::from_diagonal(&moments) * axes;
            a = 0.5 * (a + a.transpose());
            let lu = a.lu();
            let x_lu = lu.solve(&b).expect("regular");
            let mut exact = x_lu;
            for _ in 0..3 {
                exact += lu
                    .solve(&compensated_residual(&a, &exact, &b))
                    .expect("regular");
            }
            let kappa = norm(&a) * norm(&a.try_inverse().expect("regular"));
            let scale = kappa * f64::EPSILON * exact.amax();
            let x = solve_3x3(&a, &b).expect("regular");
            worst[0] = worst[0].max((x - exact).amax() / scale);
            worst[1] = worst[1].max((x_lu - exact).amax() / scale);
            let general = Matrix3::from_fn(|_, _| uniform());
            assert_eq!(bits(solve_3x3(&general, &b)), bits(general.lu().solve(&b)));
            let indefinite = Matrix3::from_diagonal(&Vector3::new(1e7, -2e7, 3e7)) + a;
            let indefinite = 0.5 * (indefinite + indefinite.transpose());
            assert_eq!(
                bits(solve_3x3(&indefinite, &b)),
                bits(indefinite.lu().solve(&b))
            );
        }
        println!(
            "solve_3x3 (LDL^T) {:.3}, LU {:.3} kappa eps |x| at worst",
            worst[0], worst[1]
        );
        assert!(worst[0] < 4.0, "{worst:?}");
        assert_eq!(solve_3x3(&Matrix3::zeros(), &Vector3::x()), None);
        let mut singular = Matrix3::identity();
        singular.set_row(2, &(2.0 * singular.row(0)));
        assert_eq!(solve_3x3(&singular, &Vector3::x()), None);
        let nan = Matrix3::from_diagonal(&Vector3::new(f64::NAN, 1.0, 1.0));
        assert!(solve_3x3(&nan, &Vector3::x()).is_none_or(|x| x.x.is_nan()));
        let x = solve_3x3(
            &Matrix3::from_diagonal(&Vector3::new(2.0, 4.0, 8.0)),
            &Vector3::repeat(1.0),
        );
        assert_eq!(x, Some(Vector3::new(0.5, 0.25, 0.125)));
    }

    fn rk4<F: Fn(f64, &X) -> X>(f: F, x0: X, t_end: f64, h: f64) -> X {
        let n = (t_end / h).round() as usize;
        let mut x = x0;
        let axpy = |x: &X, k: &X, a: f64| -> X {
            let mut y = *x;
            for (yi, ki) in y.iter_mut().zip(k) {
                *yi += a * ki;
            }
            y
        };
        for i in 0..n {
            let t = i as f64 * h;
            let k1 = f(t, &x);
            let k2 = f(t + 0.5 * h, &axpy(&x, &k1, 0.5 * h));
            let k3 = f(t + 0.5 * h, &axpy(&x, &k2, 0.5 * h));
            let k4 = f(t + h, &axpy(&x, &k3, h));
            for j in 0..STATE_LEN {
                x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        x
    }

    fn rk4_vec<F: Fn(f64, &Vector3<f64>) -> Vector3<f64>>(
        f: F,
        x0: Vector3<f64>,
        t_end: f64,
        h: f64,
    ) -> Vector3<f64> {
        let n = (t_end / h).round() as usize;
        let mut x = x0;
        for i in 0..n {
            let t = i as f64 * h;
            let k1 = f(t, &x);
            let k2 = f(t + 0.5 * h, &(x + 0.5 * h * k1));
            let k3 = f(t + 0.5 * h, &(x + 0.5 * h * k2));
            let k4 = f(t + h, &(x + h * k3));
            x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        x
    }

    fn free_inputs(omega_earth: f64) -> Euler231Inputs {
        Euler231Inputs {
            mass: 50.0,
            inertia: Matrix3::new(10.0, 0.3, -0.2, 0.3, 20.0, 0.5, -0.2, 0.5, 25.0),
            inertia_rate: Matrix3::zeros(),
            exhaust_tensor: Matrix3::zeros(),
            force_body: Vector3::zeros(),
            moment_body: Vector3::zeros(),
            gravitation_ecef: Vector3::zeros(),
            omega_earth,
            earth_rotation_angle: 0.0,
            variable_mass: VariableMassMoments::Full,
        }
    }

    fn generic_state() -> Euler231State {
        Euler231State {
            v_rel_body: Vector3::new(300.0, -100.0, 50.0),
            radius: WGS84_A + 20_000.0,
            longitude: 0.3,
            latitude: 0.5,
            omega_body: Vector3::new(0.5, -0.2, 0.1),
            theta: 0.3,
            psi: 0.2,
            phi: -0.4,
        }
    }

    fn point_mass_gravity(state: &Euler231State) -> Vector3<f64> {
        let r = position_ecef(state.radius, state.longitude, state.latitude);
        -GM * r / r.norm().powi(3)
    }

    fn geodetic_to_ecef(lat: f64, lon: f64, h: f64) -> Vector3<f64> {
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let n = WGS84_A / (1.0 - e2 * lat.sin().powi(2)).sqrt();
        Vector3::new(
            (n + h) * lat.cos() * lon.cos(),
            (n + h) * lat.cos() * lon.sin(),
            (n * (1.0 - e2) + h) * lat.sin(),
        )
    }

    fn radii_of_curvature(lat: f64) -> (f64, f64) {
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let w2 = 1.0 - e2 * lat.sin().powi(2);
        (WGS84_A * (1.0 - e2) / w2.powf(1.5), WGS84_A / w2.sqrt())
    }

    fn max_abs(m: &Matrix3<f64>) -> f64 {
        m.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()))
    }

    #[test]
    fn state_array_helpers_round_trip() {
        let s = generic_state();
        let a = s.to_array();
        assert_eq!(Euler231State::from_array(&a), s);
        let mut buf = [0.0; 14];
        s.write_to(&mut buf);
        assert_eq!(Euler231State::from_slice(&buf), Some(s));
        assert_eq!(Euler231State::from_slice(&buf[..11]), None);
        assert_eq!(a[3], s.radius);
        assert_eq!(a[10], s.psi);
        assert_eq!(
            serde_json::from_str::<VariableMassMoments>("\"inertia_rate_only\"").ok(),
            Some(VariableMassMoments::InertiaRateOnly)
        );
        assert_eq!(VariableMassMoments::default(), VariableMassMoments::Full);
    }

    #[test]
    fn frames_are_consistent() {
        let (mu, lam) = (0.3, 0.5);
        let c_ve = dcm_v_from_ecef(mu, lam);
        let expected = r2(-(lam + std::f64::consts::FRAC_PI_2)) * r3(mu);
        assert!(max_abs(&(c_ve - expected)) < 1e-15);
        // R = [0, 0, -R] and Omega = [Omega cos lambda, 0, -Omega sin lambda] in F_V
        let r = position_ecef(7e6, mu, lam);
        assert!((c_ve * r - Vector3::new(0.0, 0.0, -7e6)).norm() < 1e-8);
        let w = c_ve * Vector3::new(0.0, 0.0, 2.0);
        assert!((w - Vector3::new(2.0 * lam.cos(), 0.0, -2.0 * lam.sin())).norm() < 1e-15);
        // C_EI rotates ECI to ECEF: the ECEF X axis at Omega t = 90 deg is the ECI Y axis
        let c_ei = dcm_ecef_from_eci(1.0, std::f64::consts::FRAC_PI_2, 0.0);
        assert!((c_ei.transpose() * Vector3::x() - Vector3::y()).norm() < 1e-15);
    }

    /// (a) g = 0, Omega = 0, no forces: a straight line at constant velocity in ECEF.
    #[test]
    fn free_motion_non_rotating_earth_is_a_straight_line_in_ecef() {
        let inputs = free_inputs(0.0);
        let s0 = generic_state();
        let r0 = position_ecef(s0.radius, s0.longitude, s0.latitude);
        let v0 = velocity_rel_ecef(&s0);
        let t_end = 100.0;
        let x = rk4(
            |_, x| derivatives(&Euler231State::from_array(x), &inputs),
            s0.to_array(),
            t_end,
            0.01,
        );
        let s = Euler231State::from_array(&x);
        let r = position_ecef(s.radius, s.longitude, s.latitude);
        let travelled = (v0 * t_end).norm();
        let pos_err = (r - (r0 + v0 * t_end)).norm() / travelled;
        let vel_err = (velocity_rel_ecef(&s) - v0).norm() / v0.norm();
        eprintln!("(a) position error {pos_err:e} of distance, velocity {vel_err:e}");
        // RK4 global error ~ (h/T)^4 with T = R/|v| for the spherical coordinates and
        // 1/|omega| = 1.7 s for the attitude that rotates V_rel: ~1e-10 (measured 8e-11);
        // 1e-8 is tighter than the 1e-6 asked for and still far above it
        assert!(pos_err < 1e-8 && vel_err < 1e-8);
    }

    /// (b) g = 0, F = 0, rotating Earth: a straight line in ECI.
    #[test]
    fn free_motion_rotating_earth_is_a_straight_line_in_eci() {
        let inputs = free_inputs(OMEGA_WGS84);
        let s0 = generic_state();
        let r0 = position_eci(0.0, OMEGA_WGS84, 0.0, &s0);
        let v0 = velocity_eci(0.0, OMEGA_WGS84, 0.0, &s0);
        let t_end = 100.0;
        let x = rk4(
            |_, x| derivatives(&Euler231State::from_array(x), &inputs),
            s0.to_array(),
            t_end,
            0.01,
        );
        let s = Euler231State::from_array(&x);
        let travelled = (v0 * t_end).norm();
        let pos_err =
            (position_eci(t_end, OMEGA_WGS84, 0.0, &s) - (r0 + v0 * t_end)).norm() / travelled;
        let vel_err = (velocity_eci(t_end, OMEGA_WGS84, 0.0, &s) - v0).norm() / v0.norm();
        eprintln!("(b) position error {pos_err:e} of distance, velocity {vel_err:e}");
        // as (a): the Coriolis and centrifugal terms add smooth O(Omega) terms only
        assert!(pos_err < 1e-8 && vel_err < 1e-8);
    }

    /// (c) torque-free brick (NESC case 2): |H|, T and the inertial H vector conserved; final
    /// rates and NED Euler angles against the NESC reference.
    #[test]
    fn torque_free_brick_conserves_momentum_and_energy() {
        let inertia = Matrix3::from_diagonal(&Vector3::new(0.00189422, 0.006211019, 0.007194665));
        let mut inputs = free_inputs(OMEGA_WGS84);
        inputs.inertia = inertia;
        inputs.mass = 0.155404754 * 14.5939029;
        let s0 = Euler231State {
            v_rel_body: Vector3::zeros(),
            radius: WGS84_A + 30_000.0 * FT,
            longitude: 0.0,
            latitude: 0.0,
            omega_body: Vector3::new(10.0, 20.0, 30.0).map(f64::to_radians),
            theta: 0.0,
            psi: 0.0,
            phi: 0.0,
        };
        let h_inertial = |t: f64, s: &Euler231State| {
            dcm_ecef_from_eci(t, OMEGA_WGS84, 0.0).transpose()
                * dcm_body_from_ecef(s).transpose()
                * (inertia * s.omega_body)
        };
        let energy = |s: &Euler231State| 0.5 * s.omega_body.dot(&(inertia * s.omega_body));
        let h0 = h_inertial(0.0, &s0);
        let e0 = energy(&s0);
        let t_end = 30.0;
        let x = rk4(
            |_, x| {
                let s = Euler231State::from_array(x);
                let mut inp = inputs;
                inp.gravitation_ecef = point_mass_gravity(&s);
                derivatives(&s, &inp)
            },
            s0.to_array(),
            t_end,
            1e-3,
        );
        let s = Euler231State::from_array(&x);
        let h_mag = ((inertia * s.omega_body).norm() - h0.norm()).abs() / h0.norm();
        let e_err = (energy(&s) - e0).abs() / e0;
        let h_vec = (h_inertial(t_end, &s) - h0).norm() / h0.norm();
        eprintln!("(c) |H| {h_mag:e}, T {e_err:e}, H_I vector {h_vec:e}");
        // RK4 at h = 1e-3 s with |omega| < 0.7 rad/s: per-step error ~ (omega h)^5 ~ 2e-16,
        // 30000 steps, so ~1e-12; 1e-10 is the brief's bound
        assert!(h_mag < 1e-10 && e_err < 1e-10 && h_vec < 1e-10);

        // NESC case 2 at 30 s, sim_04 (sims 01 and 04 agree to 1e-9 deg/s; sim_05 is 3e-5 deg/s
        // and 7e-5 deg away): p, q, r in deg/s and yaw, pitch, roll in deg relative to NED.
        // The rates do not depend on the translation; the angles see the missing J2 only
        // through the transport rate (V_east 0.16% low, ~1e-7 deg)
        let rates_deg = s.omega_body.map(f64::to_degrees);
        let ref_rates = Vector3::new(12.6183907757, -17.3974747619, 31.1195888868);
        // on the equator (lambda stays 0: no north velocity) NED = F_V
        assert!(s.latitude.abs() < 1e-15);
        let (y, p, r) = euler321_from_dcm(&s.dcm_body_from_v());
        let angles = Vector3::new(y, p, r).map(f64::to_degrees);
        let ref_angles = Vector3::new(-4.28935504226, -3.81965492189, -56.1513075938);
        let rate_err = (rates_deg - ref_rates).amax();
        let angle_err = (angles - ref_angles).amax();
        eprintln!("(c) vs NESC sim_04: rates {rate_err:e} deg/s, angles {angle_err:e} deg");
        assert!(rate_err < 1e-8 && angle_err < 1e-6);
    }

    fn variable_mass_inputs(
        inertia: Matrix3<f64>,
        inertia_rate: Matrix3<f64>,
        exhaust: Matrix3<f64>,
        variable_mass: VariableMassMoments,
    ) -> Euler231Inputs {
        Euler231Inputs {
            inertia,
            inertia_rate,
            exhaust_tensor: exhaust,
            variable_mass,
            ..free_inputs(0.0)
        }
    }

    /// Exhaust tensor of one nozzle: mdot [(r.r) 1 - r r^T + J_e], exit on the axis at
    /// x = -l_e, uniform disc of radius R_e with normal x.
    fn exhaust_tensor(mdot: f64, l_e: f64, r_e: f64) -> Matrix3<f64> {
        let r = Vector3::new(-l_e, 0.0, 0.0);
        let j_e = Matrix3::from_diagonal(&Vector3::new(
            r_e * r_e / 2.0,
            r_e * r_e / 4.0,
            r_e * r_e / 4.0,
        ));
        mdot * (Matrix3::identity() * r.dot(&r) - r * r.transpose() + j_e)
    }

    /// (d) closed forms of models.md for the variable-mass moments.
    #[test]
    fn variable_mass_closed_forms() {
        let (mdot, l_e, r_e) = (2.0, 1.5, 0.3);
        let exhaust = exhaust_tensor(mdot, l_e, r_e);
        let t_end = 8.0;
        let h = 1e-3;

        // roll: I_x = I0 - mdot k^2 t, q = r = 0
        let (i0, k) = (10.0, 0.5);
        let ix = |t: f64| i0 - mdot * k * k * t;
        let roll = |mode| {
            let w = rk4_vec(
                |t, w| {
                    let inertia = Matrix3::from_diagonal(&Vector3::new(ix(t), 40.0, 40.0));
                    let rate = Matrix3::from_diagonal(&Vector3::new(-mdot * k * k, -1.0, -1.0));
                    angular_acceleration(w, &variable_mass_inputs(inertia, rate, exhaust, mode))
                },
                Vector3::new(5.0, 0.0, 0.0),
                t_end,
                h,
            );
            w.x / 5.0
        };
        let ratio = i0 / ix(t_end);
        let full = ratio.powf(1.0 - r_e * r_e / (2.0 * k * k));
        let err_full = (roll(VariableMassMoments::Full) - full).abs() / full;
        let err_idot = (roll(VariableMassMoments::InertiaRateOnly) - ratio).abs() / ratio;
        let err_none = (roll(VariableMassMoments::None) - 1.0).abs();

        // transverse: I_t = I0 - mdot k_t^2 t, L^2 = l_e^2 + R_e^2/4, p = r = 0
        let (it0, kt) = (100.0, 2.0);
        let it = |t: f64| it0 - mdot * kt * kt * t;
        let w = rk4_vec(
            |t, w| {
                let inertia = Matrix3::from_diagonal(&Vector3::new(8.0, it(t), it(t)));
                let idot = -mdot * kt * kt;
                let rate = Matrix3::from_diagonal(&Vector3::new(-0.1, idot, idot));
                let inp = variable_mass_inputs(inertia, rate, exhaust, VariableMassMoments::Full);
                angular_acceleration(w, &inp)
            },
            Vector3::new(0.0, 0.3, 0.0),
            t_end,
            h,
        );
        let l2 = l_e * l_e + r_e * r_e / 4.0;
        let q_expected = (it0 / it(t_end)).powf(1.0 - l2 / (kt * kt));
        let err_q = (w.y / 0.3 - q_expected).abs() / q_expected;
        eprintln!(
            "(d) roll full {err_full:e} (p/p0 = {full}), idot-only {err_idot:e} (p/p0 = {ratio}), \
             none {err_none:e}; transverse {err_q:e} (q/q0 = {q_expected})"
        );
        // smooth solutions, RK4 at h = 1e-3 s over 8 s: error ~ h^4 |d^5 ln I/dt^5| << 1e-8
        assert!(err_full < 1e-8 && err_idot < 1e-8 && err_q < 1e-8);
        assert!(err_none < 1e-14 && w.x == 0.0 && w.z == 0.0);
        // the three modes differ by much more than the tolerance
        assert!((full - ratio).abs() > 0.1 && (q_expected - 1.0).abs() > 0.1);
    }

    /// (e) eqs. 2-4 and the frames: d/dt position_ecef along the state derivative equals the
    /// ECEF relative velocity C_EB V_rel.
    #[test]
    fn position_kinematics_match_relative_velocity() {
        for (lat, psi) in [(0.5, 0.2), (-1.2, -0.9), (0.0, 1.2)] {
            let mut s = generic_state();
            s.latitude = lat;
            s.psi = psi;
            let mut inputs = free_inputs(OMEGA_WGS84);
            inputs.gravitation_ecef = point_mass_gravity(&s);
            inputs.force_body = Vector3::new(1000.0, -200.0, 50.0);
            let dx = derivatives(&s, &inputs);
            let x = s.to_array();
            let h = 1e-3;
            let pos = |sign: f64| {
                position_ecef(
                    x[3] + sign * h * dx[3],
                    x[4] + sign * h * dx[4],
                    x[5] + sign * h * dx[5],
                )
            };
            let fd = (pos(1.0) - pos(-1.0)) / (2.0 * h);
            let v = velocity_rel_ecef(&s);
            let err = (fd - v).norm() / v.norm();
            eprintln!("(e) lat {lat}: {err:e}");
            // rounding 1e-16 * 6.4e6 m / 2e-3 s = 3e-7 m/s of ~330 m/s (1e-9); truncation
            // h^2 v^3/R^2 / 6 ~ 1e-13
            assert!(err < 1e-7);
        }
    }

    /// Eq. 1 and the attitude kinematics together: d/dt of velocity_eci along the state
    /// derivative equals the inertial acceleration C_IB F/M + C_IE g, and d/dt of the inertial
    /// angular momentum equals C_IB M (constant inertia).
    #[test]
    fn translational_and_rotational_equations_match_inertial_newton_euler() {
        for (lat, psi, om) in [(0.5, 0.2, OMEGA_WGS84), (-1.2, -0.9, 1e-3), (0.0, 1.2, 0.0)] {
            let mut s = generic_state();
            s.latitude = lat;
            s.psi = psi;
            let mut inputs = free_inputs(om);
            inputs.gravitation_ecef = point_mass_gravity(&s);
            inputs.force_body = Vector3::new(1000.0, -200.0, 50.0);
            inputs.moment_body = Vector3::new(3.0, -1.0, 2.0);
            let t0 = 37.0;
            let dx = derivatives(&s, &inputs);
            let x = s.to_array();
            let h = 1e-4;
            let at = |sign: f64| {
                let mut y = x;
                for (yi, di) in y.iter_mut().zip(&dx) {
                    *yi += sign * h * di;
                }
                let sy = Euler231State::from_array(&y);
                let t = t0 + sign * h;
                let c_ib =
                    dcm_ecef_from_eci(t, om, 0.0).transpose() * dcm_body_from_ecef(&sy).transpose();
                (
                    velocity_eci(t, om, 0.0, &sy),
                    c_ib * (inputs.inertia * sy.omega_body),
                )
            };
            let (vp, hp) = at(1.0);
            let (vm, hm) = at(-1.0);
            let c_ie = dcm_ecef_from_eci(t0, om, 0.0).transpose();
            let c_ib = c_ie * dcm_body_from_ecef(&s).transpose();
            let a_expected =
                c_ib * inputs.force_body / inputs.mass + c_ie * inputs.gravitation_ecef;
            let a_err = ((vp - vm) / (2.0 * h) - a_expected).norm() / a_expected.norm();
            let m_expected = c_ib * inputs.moment_body;
            let m_err = ((hp - hm) / (2.0 * h) - m_expected).norm() / m_expected.norm();
            eprintln!("(h) lat {lat}: acceleration {a_err:e}, moment {m_err:e}");
            // rounding: 1e-16 * 800 m/s / 2e-4 s = 4e-10 m/s^2 of ~25 m/s^2; truncation
            // h^2 |v'''| / 6 with |v'''| ~ a |omega|^2 ~ 10: 2e-8 relative at most
            assert!(a_err < 1e-7 && m_err < 1e-7);
        }
    }

    fn check_initial_state(lat: f64, lon: f64, h: f64, ypr_deg: [f64; 3], v_ned: Vector3<f64>) {
        let (yaw, pitch, roll) = (
            ypr_deg[0].to_radians(),
            ypr_deg[1].to_radians(),
            ypr_deg[2].to_radians(),
        );
        let (m, n) = radii_of_curvature(lat);
        let rates = Vector3::new(0.01, -0.02, 0.03);
        let mut ic = InitialConditions {
            position_ecef: geodetic_to_ecef(lat, lon, h),
            geodetic_latitude: lat,
            longitude: lon,
            velocity_ned: v_ned,
            yaw,
            pitch,
            roll,
            body_rates: InitialBodyRates::RelativeToNed {
                rates,
                meridian_radius: m,
                prime_vertical_radius: n,
                height: h,
            },
            omega_earth: OMEGA_WGS84,
            earth_rotation_angle: 0.0,
        };
        let s = initial_state(&ic);
        let c_bn = dcm_321(yaw, pitch, roll);
        let c_ne = dcm_ned_from_ecef(lon, lat);
        let dcm_err = max_abs(&(dcm_body_from_ecef(&s) - c_bn * c_ne));
        let r_err = (position_ecef(s.radius, s.longitude, s.latitude) - ic.position_ecef).norm();
        let v_err = (velocity_rel_ecef(&s) - c_ne.transpose() * v_ned).norm() / v_ned.norm();
        let (y2, p2, r2_) = euler321_from_dcm(&dcm_body_from_ned(&s, lon, lat));
        let ypr_err = (Vector3::new(y2, p2, r2_) - Vector3::new(yaw, pitch, roll)).amax();

        // independent NED rate: finite differences of C_NI(t) = C_NE(phi(t), lon(t)) C_EI(t)
        // with dphi/dt = V_N/(M+h), dlon/dt = V_E/((N+h) cos phi)
        let dt = 1e-3;
        let c_ni = |t: f64| {
            let phi = lat + t * v_ned.x / (m + h);
            let l = lon + t * v_ned.y / ((n + h) * lat.cos());
            dcm_ned_from_ecef(l, phi) * dcm_ecef_from_eci(t, OMEGA_WGS84, 0.0)
        };
        let cdot = (c_ni(dt) - c_ni(-dt)) / (2.0 * dt);
        let w_ni = vee(&(-cdot * c_ni(0.0).transpose()));
        let w_err = (c_bn.transpose() * (s.omega_body - rates) - w_ni).norm() / w_ni.norm();

        ic.body_rates = InitialBodyRates::RelativeToEarth(rates);
        let s_e = initial_state(&ic);
        let we_err = (omega_rel_earth_body(&s_e, OMEGA_WGS84) - rates).norm();
        ic.body_rates = InitialBodyRates::Inertial(rates);
        let s_i = initial_state(&ic);
        eprintln!(
            "(f) lat {lat}: dcm {dcm_err:e}, r {r_err:e} m, v {v_err:e}, ypr {ypr_err:e} rad, \
             NED rate {w_err:e}, Earth-relative rate {we_err:e} rad/s"
        );
        // products of unit matrices: a few ulps; position: a few ulps of 6.4e6 m (1e-9 m)
        assert!(dcm_err < 1e-12 && v_err < 1e-12 && ypr_err < 1e-12);
        assert!(r_err < 1e-8);
        // central-difference truncation ~ (dt |w|)^2 is negligible; rounding
        // 1e-16/1e-3 = 1e-13 rad/s of ~7e-5 rad/s is 1.4e-9 relative
        assert!(w_err < 1e-8);
        assert!(we_err < 1e-17);
        assert_eq!(s_i.omega_body, rates);
    }

    /// (f) initial-state helper round trip: NESC case 9-like (yaw 60 deg instead of the
    /// singular 90 deg) at the equator, and a general attitude at 45 deg latitude.
    #[test]
    fn initial_state_round_trip() {
        let v9 = Vector3::new(0.0, 304.8, -304.8);
        check_initial_state(0.0, 0.0, 0.0, [60.0, 0.0, 0.0], v9);
        check_initial_state(
            45f64.to_radians(),
            30f64.to_radians(),
            1000.0,
            [60.0, 20.0, -30.0],
            Vector3::new(120.0, -80.0, -300.0),
        );
    }

    /// NESC case 9 exactly (yaw 90 deg, the 2-3-1 singularity): the attitude is still
    /// reproduced, and zero rate relative to the launch site gives the NESC inertial rates.
    #[test]
    fn initial_state_case_9_singular_attitude() {
        let ic = InitialConditions {
            position_ecef: geodetic_to_ecef(0.0, 0.0, 0.0),
            geodetic_latitude: 0.0,
            longitude: 0.0,
            velocity_ned: Vector3::new(0.0, 1000.0 * FT, -1000.0 * FT),
            yaw: 90f64.to_radians(),
            pitch: 0.0,
            roll: 0.0,
            body_rates: InitialBodyRates::RelativeToEarth(Vector3::zeros()),
            omega_earth: 0.004178073f64.to_radians(),
            earth_rotation_angle: 0.0,
        };
        let s = initial_state(&ic);
        let c_bn = dcm_321(ic.yaw, 0.0, 0.0);
        // C_NE at 0 N, 0 E is a permutation; the gimbal-lock branch keeps the matrix exact
        let err = max_abs(&(dcm_body_from_ecef(&s) - c_bn * dcm_ned_from_ecef(0.0, 0.0)));
        assert!(err < 1e-15, "{err:e}");
        assert!((s.psi - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let rates = s.omega_body.map(f64::to_degrees);
        assert!((rates - Vector3::new(0.0, -0.004178073, 0.0)).norm() < 1e-15);
        // NESC: inertial east velocity 2525.92 ft/s = 1000 ft/s + Omega (a + 0)
        let v_east = velocity_eci(0.0, ic.omega_earth, 0.0, &s).y / FT;
        assert!((v_east - 2525.92).abs() < 0.01);
    }

    /// (g) NESC case 1-like drop over the WGS-84 equator with point-mass gravity. J2 is left
    /// out, which makes gravity 0.16% weaker than in the reference and the body fall ~7 m less
    /// in 30 s, so the altitude is only checked to 20 m (and V_down to 1.5 m/s).
    #[test]
    fn dropped_sphere_case_1_like() {
        let omega = OMEGA_WGS84;
        let ic = InitialConditions {
            position_ecef: geodetic_to_ecef(0.0, 0.0, 30_000.0 * FT),
            geodetic_latitude: 0.0,
            longitude: 0.0,
            velocity_ned: Vector3::zeros(),
            yaw: 0.0,
            pitch: 0.0,
            roll: 0.0,
            body_rates: InitialBodyRates::Inertial(Vector3::zeros()),
            omega_earth: omega,
            earth_rotation_angle: 0.0,
        };
        let s0 = initial_state(&ic);
        let mut inputs = free_inputs(omega);
        inputs.mass = 14.5939029;
        inputs.inertia = Matrix3::identity() * 3.6 * 1.35581795;
        let x = rk4(
            |_, x| {
                let s = Euler231State::from_array(x);
                let mut inp = inputs;
                inp.gravitation_ecef = point_mass_gravity(&s);
                derivatives(&s, &inp)
            },
            s0.to_array(),
            30.0,
            0.01,
        );
        let s = Euler231State::from_array(&x);
        let altitude = s.radius - WGS84_A;
        let v_ned = s.dcm_body_from_v().transpose() * s.v_rel_body;
        let (_, _, roll) = euler321_from_dcm(&s.dcm_body_from_v());
        let alt_err = altitude - 15_598.904 * FT;
        let vd_err = v_ned.z - 960.2931 * FT;
        eprintln!(
            "(g) altitude {altitude} m (err {alt_err} m), V_down err {vd_err} m/s, \
             V_east {} ft/s, longitude {} deg, roll {} deg",
            v_ned.y / FT,
            s.longitude.to_degrees(),
            roll.to_degrees()
        );
        assert!(alt_err.abs() < 20.0 && vd_err.abs() < 1.5);
        assert!(s.latitude.abs() < 1e-15);
        // Coriolis drift east (NESC 2.10101 ft/s, longitude 5.74552e-5 deg): J2 changes it
        // by O(0.2%), allow 2%
        assert!((v_ned.y / FT - 2.10101).abs() < 0.02 * 2.10101);
        assert!((s.longitude.to_degrees() - 5.74552e-5).abs() < 0.02 * 5.74552e-5);
        // zero inertial rotation: the body turns relative to F_V by -Omega t (-0.125342 deg)
        // plus the transport rate V_east/R (-5.8e-5 deg), which J2 changes by ~1e-7 deg;
        // NESC sim_05 -0.12539967919 deg
        assert!((roll.to_degrees() + 0.125_399_679_19).abs() < 1e-6);
    }
}
