//! Quaternion 6-DOF equations of motion (`shared/docs/models.md`, "the quaternion model"):
//! Cartesian ECI position and inertial velocity, the attitude quaternion of the body relative to
//! ECI, and the inertial body rates, with the same variable-mass rotational equation as the
//! 12-state model ([`euler231_eom::angular_acceleration`]). No singular attitude and no singular
//! position (poles included).
//!
//! Frames (as in [`crate::euler231_eom`]): F_E (ECEF) turns about the common Z axis at Omega
//! and is at the Earth rotation angle theta0 from F_I (ECI) at t = 0, `C_EI = R3(theta0 +
//! Omega t)` (theta0 = 0 without a launch epoch: F_I coincides with F_E at t = 0); F_B body.
//!
//! # Quaternion convention
//! `q = [q0, q1, q2, q3]`, **scalar first**, Hamilton product, *passive* (frame) rotation
//! from F_I to F_B ("body<-eci"): `v_B = q* ⊗ v_I ⊗ q`, i.e. the direction-cosine matrix
//!
//! ```text
//! C_BI = (q0² - |q_v|²) 1 + 2 q_v q_vᵀ - 2 q0 [q_v×]
//!      = [[q0²+q1²-q2²-q3², 2(q1q2+q0q3),    2(q1q3-q0q2)   ],
//!         [2(q1q2-q0q3),    q0²-q1²+q2²-q3², 2(q2q3+q0q1)   ],
//!         [2(q1q3+q0q2),    2(q2q3-q0q1),    q0²-q1²-q2²+q3²]]
//! ```
//!
//! so a frame rotation by angle a about the unit axis e is `q = [cos(a/2), sin(a/2) e]`
//! (`[cos(a/2), sin(a/2), 0, 0]` gives `R1(a)` of [`crate::attitude::r1`]). The sign is fixed
//! to q0 >= 0 when a quaternion is made from a matrix ([`quaternion_from_dcm`]).
//!
//! Kinematics: `dq/dt = ½ q ⊗ [0, ω]` with ω the body rate relative to F_I in F_B, which is
//! `dC_BI/dt = -[ω×] C_BI`.
//!
//! # Norm: q/|q| inside, a stabilising term, no renormalisation of the state
//! The state q is not normalised after steps. Every attitude-dependent quantity (C_BI, hence
//! the force rotation, C_BE, the outputs) is computed from `q/|q|` ([`dcm_body_from_eci`]
//! divides by |q|²), so a norm error never distorts the attitude. The derivative is
//!
//! ```text
//! dq/dt = ½ q ⊗ [0, ω] + k (1 - |q|²) q
//! ```
//!
//! Writing q = s q̂ (s = |q|), this splits exactly into `dq̂/dt = ½ q̂ ⊗ [0, ω]` (the attitude
//! rate of the normalised quaternion, whatever s is: the kinematic term is linear in q, so
//! using q there is the same as ½ (q/|q|) ⊗ ω scaled back by |q|) and `ds/dt = k (1 - s²) s`,
//! which drives s back to 1 with time constant `1/(2k)`. The integrator's own norm error (RK
//! methods do not conserve |q|) then stays bounded at about (norm error per unit time)/(2k)
//! instead of growing without bound. (The part of the norm error that oscillates with the
//! tumble, faster than 1/(2k), is not removed: it stays at the integrator's local accuracy,
//! 2.5e-11 in the 50 000 s RK4 test at h = 0.02 s, against 1.8e-9 and growing without the
//! term.)
//!
//! **k = [`QUATERNION_NORM_GAIN`] = 0.1 1/s**: time constant 5 s; the term's eigenvalue
//! -2k = -0.2 1/s stays inside the real stability interval of explicit RK4 (-2.79) and DOPRI5
//! (-3.3) for steps up to about 14 s, so it never limits the step of an accurate integration
//! (a step that resolves the rotation is far shorter) nor makes an orbital coast stiff.
//!
//! # Translation
//! In ECI, `dr/dt = v`, `dv/dt = C_IB F/m + C_IE g_E` with g_E the ECEF gravitation (mass
//! attraction only: the centrifugal and Coriolis terms do not exist in the inertial frame) and
//! `C_IE = R3(theta0 + Omega t)ᵀ`.

use crate::attitude::dcm_321;
use crate::euler231_eom::{
    self, angular_acceleration, dcm_ecef_from_eci, dcm_ned_from_ecef, Euler231Inputs,
    InitialConditions,
};
use nalgebra::{Matrix3, Vector3, Vector4};

/// Number of states of the quaternion model.
pub const STATE_LEN: usize = 13;

/// State names in state order (units: m, m/s, 1, rad/s).
pub const STATE_NAMES: [&str; STATE_LEN] = [
    "x", "y", "z", "vx", "vy", "vz", "q0", "q1", "q2", "q3", "p", "q", "r",
];

/// Gain k of the norm-stabilising term `k (1 - |q|²) q` of dq/dt, 1/s (see the module docs:
/// time constant 1/(2k) = 5 s; explicit RK4/DOPRI5 stay stable on it for steps below ~14 s).
pub const QUATERNION_NORM_GAIN: f64 = 0.1;

/// The 13 states, in the order of [`STATE_NAMES`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuaternionState {
    /// CM position, ECI, m.
    pub position_eci: Vector3<f64>,
    /// Inertial velocity (d/dt of the ECI position), ECI, m/s.
    pub velocity_eci: Vector3<f64>,
    /// Attitude quaternion body<-ECI, `[q0, q1, q2, q3]`, scalar first (not necessarily of
    /// unit norm: used as q/|q|).
    pub quaternion: Vector4<f64>,
    /// `[p, q, r]`: angular velocity of F_B relative to F_I, F_B components, rad/s.
    pub omega_body: Vector3<f64>,
}

impl QuaternionState {
    /// From the 13 values in state order.
    pub fn from_array(x: &[f64; STATE_LEN]) -> Self {
        Self {
            position_eci: Vector3::new(x[0], x[1], x[2]),
            velocity_eci: Vector3::new(x[3], x[4], x[5]),
            quaternion: Vector4::new(x[6], x[7], x[8], x[9]),
            omega_body: Vector3::new(x[10], x[11], x[12]),
        }
    }

    /// From the first 13 values of `x` (state order); `None` if `x` is shorter.
    pub fn from_slice(x: &[f64]) -> Option<Self> {
        let head: &[f64; STATE_LEN] = x.get(..STATE_LEN)?.try_into().ok()?;
        Some(Self::from_array(head))
    }

    /// The 13 values in state order.
    pub fn to_array(&self) -> [f64; STATE_LEN] {
        let (r, v, q, w) = (
            &self.position_eci,
            &self.velocity_eci,
            &self.quaternion,
            &self.omega_body,
        );
        [
            r.x, r.y, r.z, v.x, v.y, v.z, q[0], q[1], q[2], q[3], w.x, w.y, w.z,
        ]
    }

    /// `C_BI` (ECI -> F_B) of q/|q|.
    pub fn dcm_body_from_eci(&self) -> Matrix3<f64> {
        dcm_body_from_eci(&self.quaternion)
    }
}

/// `C_BI` of the quaternion `q = [q0, q1, q2, q3]` (scalar first, body<-eci, see the module
/// docs), normalised: the matrix of q/|q| (the quadratic form divided by |q|²). NaN for q = 0.
pub fn dcm_body_from_eci(q: &Vector4<f64>) -> Matrix3<f64> {
    let (q0, q1, q2, q3) = (q[0], q[1], q[2], q[3]);
    let n2 = q.norm_squared();
    let s = 1.0 / n2;
    let (a, b, c, d) = (q0 * q0, q1 * q1, q2 * q2, q3 * q3);
    s * Matrix3::new(
        a + b - c - d,
        2.0 * (q1 * q2 + q0 * q3),
        2.0 * (q1 * q3 - q0 * q2),
        2.0 * (q1 * q2 - q0 * q3),
        a - b + c - d,
        2.0 * (q2 * q3 + q0 * q1),
        2.0 * (q1 * q3 + q0 * q2),
        2.0 * (q2 * q3 - q0 * q1),
        a - b - c + d,
    )
}

/// The unit quaternion (scalar first, q0 >= 0) of a direction-cosine matrix `C_BA` in the
/// convention of [`dcm_body_from_eci`]. Shepperd's method: the largest of 4 q_i² is taken
/// from the diagonal, the other components from the off-diagonal sums and differences, so the
/// result is accurate to rounding for every rotation (no division by a small number).
pub fn quaternion_from_dcm(c: &Matrix3<f64>) -> Vector4<f64> {
    let t = c.trace();
    // 4 q_i^2 for i = 0..3
    let d = [
        1.0 + t,
        1.0 + 2.0 * c[(0, 0)] - t,
        1.0 + 2.0 * c[(1, 1)] - t,
        1.0 + 2.0 * c[(2, 2)] - t,
    ];
    let mut k = 0;
    for i in 1..4 {
        if d[i] > d[k] {
            k = i;
        }
    }
    let big = 0.5 * d[k].max(0.0).sqrt(); // |q_k|
    let f = 0.25 / big;
    // 4 q0 q1, 4 q0 q2, 4 q0 q3, 4 q1 q2, 4 q1 q3, 4 q2 q3
    let q01 = c[(1, 2)] - c[(2, 1)];
    let q02 = c[(2, 0)] - c[(0, 2)];
    let q03 = c[(0, 1)] - c[(1, 0)];
    let q12 = c[(0, 1)] + c[(1, 0)];
    let q13 = c[(0, 2)] + c[(2, 0)];
    let q23 = c[(1, 2)] + c[(2, 1)];
    let q = match k {
        0 => Vector4::new(big, q01 * f, q02 * f, q03 * f),
        1 => Vector4::new(q01 * f, big, q12 * f, q13 * f),
        2 => Vector4::new(q02 * f, q12 * f, big, q23 * f),
        _ => Vector4::new(q03 * f, q13 * f, q23 * f, big),
    };
    let q = q / q.norm();
    if q[0] < 0.0 {
        -q
    } else {
        q
    }
}

/// Kinematic quaternion rate `½ q ⊗ [0, ω]` (no stabilisation), ω in F_B, rad/s:
///
/// ```text
/// dq0/dt = -½ (q1 p + q2 q + q3 r)
/// dq_v/dt =  ½ (q0 ω + q_v × ω)
/// ```
pub fn quaternion_rate(q: &Vector4<f64>, omega: &Vector3<f64>) -> Vector4<f64> {
    let (q0, qv) = (q[0], Vector3::new(q[1], q[2], q[3]));
    let dv = 0.5 * (q0 * omega + qv.cross(omega));
    Vector4::new(-0.5 * qv.dot(omega), dv.x, dv.y, dv.z)
}

/// `½ q ⊗ [0, ω] + gain (1 - |q|²) q` (gain in 1/s; the model uses [`QUATERNION_NORM_GAIN`]).
pub fn quaternion_derivative_with_gain(
    q: &Vector4<f64>,
    omega: &Vector3<f64>,
    gain: f64,
) -> Vector4<f64> {
    quaternion_rate(q, omega) + gain * (1.0 - q.norm_squared()) * q
}

/// The state's dq/dt: [`quaternion_derivative_with_gain`] with [`QUATERNION_NORM_GAIN`].
pub fn quaternion_derivative(q: &Vector4<f64>, omega: &Vector3<f64>) -> Vector4<f64> {
    quaternion_derivative_with_gain(q, omega, QUATERNION_NORM_GAIN)
}

/// `C_BE = C_BI C_EIᵀ` (ECEF -> F_B) at time `t` (s), Omega in rad/s, theta0 (the Earth
/// rotation angle at t = 0) in rad.
pub fn dcm_body_from_ecef(
    t: f64,
    omega_earth: f64,
    theta0: f64,
    state: &QuaternionState,
) -> Matrix3<f64> {
    state.dcm_body_from_eci() * dcm_ecef_from_eci(t, omega_earth, theta0).transpose()
}

/// ECEF position, m, at time `t` (s): `C_EI r_I` (Omega rad/s, theta0 rad).
pub fn position_ecef(
    t: f64,
    omega_earth: f64,
    theta0: f64,
    state: &QuaternionState,
) -> Vector3<f64> {
    dcm_ecef_from_eci(t, omega_earth, theta0) * state.position_eci
}

/// Earth-relative velocity (d/dt of the ECEF position), ECEF components, m/s, at time `t` (s):
/// `C_EI v_I - Omega × r_E` with Omega = [0, 0, Omega] (rad/s), theta0 in rad.
pub fn velocity_rel_ecef(
    t: f64,
    omega_earth: f64,
    theta0: f64,
    state: &QuaternionState,
) -> Vector3<f64> {
    let c_ei = dcm_ecef_from_eci(t, omega_earth, theta0);
    let omega = Vector3::new(0.0, 0.0, omega_earth);
    c_ei * state.velocity_eci - omega.cross(&(c_ei * state.position_eci))
}

/// [`dcm_body_from_ecef`], [`position_ecef`] and [`velocity_rel_ecef`] at once, the Earth
/// rotation's sine and cosine formed once: the same operations, so the same bits.
pub fn ecef_kinematics(
    t: f64,
    omega_earth: f64,
    theta0: f64,
    state: &QuaternionState,
) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
    let c_ei = dcm_ecef_from_eci(t, omega_earth, theta0);
    let c_be = state.dcm_body_from_eci() * c_ei.transpose();
    let r = c_ei * state.position_eci;
    let omega = Vector3::new(0.0, 0.0, omega_earth);
    let v_rel = c_ei * state.velocity_eci - omega.cross(&r);
    (c_be, r, v_rel)
}

/// Angular velocity of F_B relative to the Earth (F_E), F_B components, rad/s:
/// `omega - C_BE [0, 0, Omega]` (C_BE of [`dcm_body_from_ecef`] at time `t`, theta0 rad).
pub fn omega_rel_earth_body(
    t: f64,
    omega_earth: f64,
    theta0: f64,
    state: &QuaternionState,
) -> Vector3<f64> {
    state.omega_body
        - dcm_body_from_ecef(t, omega_earth, theta0, state) * Vector3::new(0.0, 0.0, omega_earth)
}

/// Time derivatives of the 13 states (state order, SI units per second) at time `t` (s).
///
/// The inputs are those of the 12-state model ([`Euler231Inputs`]: mass, inertia, inertia
/// rate, exhaust tensor, force and moment in F_B, gravitation in ECEF, Omega, the variable-mass
/// switch), so that both models see the same physics:
///
/// * `dr/dt = v`;
/// * `dv/dt = C_IB F/m + C_IE g_E` with `C_IB = C_BIᵀ` of q/|q| and
///   `C_IE = R3(theta0 + Omega t)ᵀ` (theta0 = `inputs.earth_rotation_angle`);
/// * `dq/dt = ½ q ⊗ [0, ω] + k (1 - |q|²) q` ([`quaternion_derivative`]);
/// * `dω/dt`: the variable-mass rotational equation of [`angular_acceleration`]
///   (`I dω/dt = M - ω × (I ω) - İ ω - E ω` per the switch).
///
/// Non-finite for q = 0, m = 0 or a singular inertia. Allocates nothing.
pub fn derivatives(state: &QuaternionState, inputs: &Euler231Inputs, t: f64) -> [f64; STATE_LEN] {
    let c_bi = state.dcm_body_from_eci();
    let c_ie = dcm_ecef_from_eci(t, inputs.omega_earth, inputs.earth_rotation_angle).transpose();
    let v = state.velocity_eci;
    let a =
        c_bi.transpose() * inputs.force_body * (1.0 / inputs.mass) + c_ie * inputs.gravitation_ecef;
    let dq = quaternion_derivative(&state.quaternion, &state.omega_body);
    let dw = angular_acceleration(&state.omega_body, inputs);
    [
        v.x, v.y, v.z, a.x, a.y, a.z, dq[0], dq[1], dq[2], dq[3], dw.x, dw.y, dw.z,
    ]
}

/// The 13 states of geodetic initial conditions at time `t` (s; the Earth rotation angle is
/// theta0 + Omega t, theta0 = `ic.earth_rotation_angle`): `r_I = C_IE r_E`, `v_I = C_IE (C_NEᵀ v_ned + Omega × r_E)`, q of
/// `C_BI = C_BN C_NE C_EI` (C_BN the 3-2-1 matrix of yaw, pitch, roll; no Euler-angle
/// extraction, so every attitude, NESC case 9 included, is reproduced to rounding), ω per
/// [`euler231_eom::InitialBodyRates`] (the same conversion as the 12-state model's
/// [`euler231_eom::initial_state`]).
pub fn initial_state(ic: &InitialConditions, t: f64) -> QuaternionState {
    let c_ei = dcm_ecef_from_eci(t, ic.omega_earth, ic.earth_rotation_angle);
    let c_ie = c_ei.transpose();
    let c_bn = dcm_321(ic.yaw, ic.pitch, ic.roll);
    let c_ne = dcm_ned_from_ecef(ic.longitude, ic.geodetic_latitude);
    let c_bi = c_bn * c_ne * c_ei;
    let r = ic.position_ecef;
    let omega = Vector3::new(0.0, 0.0, ic.omega_earth);
    let v_rel = c_ne.transpose() * ic.velocity_ned;
    QuaternionState {
        position_eci: c_ie * r,
        velocity_eci: c_ie * (v_rel + omega.cross(&r)),
        quaternion: quaternion_from_dcm(&c_bi),
        omega_body: euler231_eom::initial_state(ic).omega_body,
    }
}

#[cfg(test)]
mod tests {
    /// The three ECEF kinematics functions and their combination agree bit for bit.
    #[test]
    fn ecef_kinematics_is_the_three_functions() {
        let state = QuaternionState {
            position_eci: Vector3::new(6.1e6, -1.2e6, 2.3e6),
            velocity_eci: Vector3::new(120.0, 7400.0, -35.0),
            quaternion: Vector4::new(0.8, 0.1, -0.3, 0.5).normalize(),
            omega_body: Vector3::new(0.1, -0.02, 0.3),
        };
        for (t, omega, theta0) in [
            (0.0, 0.0, 0.0),
            (37.5, 7.292115e-5, 1.234),
            (1e4, 7.292115e-5, -2.0),
        ] {
            let (c_be, r, v_rel) = ecef_kinematics(t, omega, theta0, &state);
            let bits = |m: &[f64]| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(c_be.as_slice()),
                bits(dcm_body_from_ecef(t, omega, theta0, &state).as_slice())
            );
            assert_eq!(
                bits(r.as_slice()),
                bits(position_ecef(t, omega, theta0, &state).as_slice())
            );
            assert_eq!(
                bits(v_rel.as_slice()),
                bits(velocity_rel_ecef(t, omega, theta0, &state).as_slice())
            );
        }
    }

    use super::*;
    use crate::attitude::{euler321_from_dcm, r1, r2, r3, rotation_angle_between, skew};
    use crate::euler231_eom::{InitialBodyRates, VariableMassMoments};
    use rts_environment::geodesy::{self, Ellipsoid};

    const WGS84_A: f64 = 6_378_137.0;
    const GM: f64 = 3.986_004_418e14;
    const OMEGA_WGS84: f64 = 7.292_115e-5;
    const FT: f64 = 0.3048;

    type X = [f64; STATE_LEN];

    fn axpy(x: &X, k: &X, a: f64) -> X {
        let mut y = *x;
        for (yi, ki) in y.iter_mut().zip(k) {
            *yi += a * ki;
        }
        y
    }

    fn rk4<F: Fn(f64, &X) -> X>(f: F, x0: X, t_end: f64, h: f64) -> X {
        let n = (t_end / h).round() as usize;
        let mut x = x0;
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

    fn max_abs(m: &Matrix3<f64>) -> f64 {
        m.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()))
    }

    fn unit(q: [f64; 4]) -> Vector4<f64> {
        let q = Vector4::from(q);
        q / q.norm()
    }

    /// Hamilton product, scalar first (independent of the module's formulas).
    fn hamilton(a: &Vector4<f64>, b: &Vector4<f64>) -> Vector4<f64> {
        let (a0, av) = (a[0], Vector3::new(a[1], a[2], a[3]));
        let (b0, bv) = (b[0], Vector3::new(b[1], b[2], b[3]));
        let v = a0 * bv + b0 * av + av.cross(&bv);
        Vector4::new(a0 * b0 - av.dot(&bv), v.x, v.y, v.z)
    }

    #[test]
    fn state_array_helpers_round_trip() {
        let s = QuaternionState {
            position_eci: Vector3::new(1.0, 2.0, 3.0),
            velocity_eci: Vector3::new(4.0, 5.0, 6.0),
            quaternion: Vector4::new(7.0, 8.0, 9.0, 10.0),
            omega_body: Vector3::new(11.0, 12.0, 13.0),
        };
        let a = s.to_array();
        assert_eq!(a, [1., 2., 3., 4., 5., 6., 7., 8., 9., 10., 11., 12., 13.]);
        assert_eq!(QuaternionState::from_array(&a), s);
        assert_eq!(QuaternionState::from_slice(&a), Some(s));
        assert_eq!(QuaternionState::from_slice(&a[..12]), None);
    }

    /// The convention: single-axis quaternions give R1, R2, R3; C is orthonormal, the matrix
    /// of q/|q| for any |q|, of the rotation v_B = q* ⊗ v_I ⊗ q, and composes as C(p ⊗ q) =
    /// C(q) C(p); the DCM -> quaternion conversion inverts it for every branch of Shepperd's
    /// method (and at 180 deg rotations).
    #[test]
    fn quaternion_convention_and_conversions() {
        let a: f64 = 0.7;
        let (s, c) = (0.5 * a).sin_cos();
        let cases = [
            (Vector4::new(c, s, 0.0, 0.0), r1(a)),
            (Vector4::new(c, 0.0, s, 0.0), r2(a)),
            (Vector4::new(c, 0.0, 0.0, s), r3(a)),
        ];
        for (q, m) in cases {
            assert!(max_abs(&(dcm_body_from_eci(&q) - m)) < 1e-15);
            // a non-unit q gives the same matrix
            assert!(max_abs(&(dcm_body_from_eci(&(3.0 * q)) - m)) < 1e-15);
            assert!((quaternion_from_dcm(&m) - q).amax() < 1e-15);
        }
        let p = unit([0.3, -0.5, 0.2, 0.8]);
        let q = unit([-0.6, 0.1, 0.7, -0.2]);
        let cq = dcm_body_from_eci(&q);
        assert!(max_abs(&(cq * cq.transpose() - Matrix3::identity())) < 1e-15);
        assert!((cq.determinant() - 1.0).abs() < 1e-15);
        let v = Vector3::new(1.0, -2.0, 0.5);
        let conj = Vector4::new(q[0], -q[1], -q[2], -q[3]);
        let rotated = hamilton(&hamilton(&conj, &Vector4::new(0.0, v.x, v.y, v.z)), &q);
        let vb = cq * v;
        assert!((Vector3::new(rotated[1], rotated[2], rotated[3]) - vb).norm() < 1e-15);
        assert!(rotated[0].abs() < 1e-15);
        let composed = dcm_body_from_eci(&hamilton(&p, &q));
        assert!(max_abs(&(composed - cq * dcm_body_from_eci(&p))) < 1e-15);
        // round trips: q0 >= 0 chosen; -q is the same rotation
        for q in [
            p,
            q,
            unit([1.0, 0.0, 0.0, 0.0]),
            unit([0.0, 1.0, 0.0, 0.0]),
            unit([0.0, 0.0, 1.0, 0.0]),
            unit([0.0, 0.0, 0.0, 1.0]),
            unit([1e-9, 0.6, -0.8, 0.0]),
            unit([0.1, 0.2, 0.3, -0.9]),
            unit([0.05, 0.95, -0.2, 0.1]),
        ] {
            let back = quaternion_from_dcm(&dcm_body_from_eci(&q));
            let expected = if q[0] < 0.0 { -q } else { q };
            let err = (back - expected).amax().min((back + expected).amax());
            assert!(err < 2e-15, "{q:?} -> {back:?}");
            assert!(back[0] >= 0.0);
            assert!((back.norm() - 1.0).abs() < 1e-15);
        }
    }

    /// dq/dt = ½ q ⊗ ω agrees with dC_BI/dt = -[ω×] C_BI (central difference of C along it)
    /// and the stabilising term is along q with the stated gain.
    #[test]
    fn quaternion_kinematics_match_the_dcm_kinematics() {
        let q = unit([0.3, -0.5, 0.2, 0.8]);
        let w = Vector3::new(0.4, -1.1, 0.7);
        let dq = quaternion_rate(&q, &w);
        let h = 1e-5;
        let cdot =
            (dcm_body_from_eci(&(q + h * dq)) - dcm_body_from_eci(&(q - h * dq))) / (2.0 * h);
        let expected = -skew(&w) * dcm_body_from_eci(&q);
        // truncation h^2 |w|^3 ~ 1e-10, rounding 1e-16 / 1e-5 = 1e-11
        assert!(max_abs(&(cdot - expected)) < 1e-9);
        assert!(q.dot(&dq).abs() < 1e-16);
        assert_eq!(
            quaternion_derivative(&q, &w),
            dq + QUATERNION_NORM_GAIN * (1.0 - q.norm_squared()) * q
        );
        let big = 1.01 * q;
        let stab = quaternion_derivative(&big, &w) - quaternion_rate(&big, &w);
        // along q, with coefficient k (1 - 1.01^2) = -2.01e-4; the difference of two
        // derivatives of ~0.6 carries their rounding, ~1e-16
        let coefficient = stab.dot(&big) / big.norm_squared();
        assert!((stab - coefficient * big).amax() < 1e-15);
        assert!((coefficient - QUATERNION_NORM_GAIN * (1.0 - 1.01_f64 * 1.01)).abs() < 1e-14);
    }

    /// The brick of NESC case 2.
    fn brick() -> (Euler231Inputs, Matrix3<f64>) {
        let inertia = Matrix3::from_diagonal(&Vector3::new(0.00189422, 0.006211019, 0.007194665));
        let mut inputs = free_inputs(OMEGA_WGS84);
        inputs.inertia = inertia;
        inputs.mass = 0.155404754 * 14.5939029;
        (inputs, inertia)
    }

    fn point_mass_gravity(t: f64, omega_earth: f64, s: &QuaternionState) -> Vector3<f64> {
        let r = position_ecef(t, omega_earth, 0.0, s);
        -GM * r / r.norm().powi(3)
    }

    /// Torque-free tumbling brick (NESC case 2 initial state, point-mass gravity): |H|, T and the
    /// inertial H vector conserved; final rates and NED Euler angles against NESC SIM 04.
    #[test]
    fn torque_free_brick_conserves_momentum_and_energy() {
        let (inputs, inertia) = brick();
        let ic = InitialConditions {
            position_ecef: Ellipsoid::WGS84.geodetic_to_ecef(0.0, 0.0, 30_000.0 * FT),
            geodetic_latitude: 0.0,
            longitude: 0.0,
            velocity_ned: Vector3::zeros(),
            yaw: 0.0,
            pitch: 0.0,
            roll: 0.0,
            body_rates: InitialBodyRates::Inertial(
                Vector3::new(10.0, 20.0, 30.0).map(f64::to_radians),
            ),
            omega_earth: OMEGA_WGS84,
            earth_rotation_angle: 0.0,
        };
        let s0 = initial_state(&ic, 0.0);
        let h_inertial =
            |s: &QuaternionState| s.dcm_body_from_eci().transpose() * (inertia * s.omega_body);
        let energy = |s: &QuaternionState| 0.5 * s.omega_body.dot(&(inertia * s.omega_body));
        let (h0, e0) = (h_inertial(&s0), energy(&s0));
        let t_end = 30.0;
        let x = rk4(
            |t, x| {
                let s = QuaternionState::from_array(x);
                let mut inp = inputs;
                inp.gravitation_ecef = point_mass_gravity(t, OMEGA_WGS84, &s);
                derivatives(&s, &inp, t)
            },
            s0.to_array(),
            t_end,
            1e-3,
        );
        let s = QuaternionState::from_array(&x);
        let h_mag = ((inertia * s.omega_body).norm() - h0.norm()).abs() / h0.norm();
        let e_err = (energy(&s) - e0).abs() / e0;
        let h_vec = (h_inertial(&s) - h0).norm() / h0.norm();
        let norm_err = (s.quaternion.norm() - 1.0).abs();
        eprintln!("brick: |H| {h_mag:e}, T {e_err:e}, H_I vector {h_vec:e}, |q| - 1 {norm_err:e}");
        // RK4 at h = 1e-3 s with |omega| < 0.7 rad/s: local error ~ (|omega| h)^5 / 120 ~ 1e-18
        // per step relative, 30000 steps: ~1e-13 plus rounding; the bound 1e-10 of the 12-state
        // test leaves room for rounding of 3e4 steps (3e4 * 1e-16 = 3e-12)
        assert!(h_mag < 1e-10 && e_err < 1e-10 && h_vec < 1e-10);
        assert!(norm_err < 1e-12);

        // NESC case 2 at 30 s, SIM 04: rates (independent of the translation) and 3-2-1 angles
        // relative to geodetic NED at the final position (on the equator: z stays 0 exactly).
        let rates_deg = s.omega_body.map(f64::to_degrees);
        let ref_rates = Vector3::new(12.6183907757, -17.3974747619, 31.1195888868);
        let r_e = position_ecef(t_end, OMEGA_WGS84, 0.0, &s);
        assert_eq!(r_e.z, 0.0);
        let c_ne = geodesy::dcm_ned_from_ecef(0.0, r_e.y.atan2(r_e.x));
        let c_bn = dcm_body_from_ecef(t_end, OMEGA_WGS84, 0.0, &s) * c_ne.transpose();
        let (y, p, r) = euler321_from_dcm(&c_bn);
        let angles = Vector3::new(y, p, r).map(f64::to_degrees);
        let ref_angles = Vector3::new(-4.28935504226, -3.81965492189, -56.1513075938);
        let rate_err = (rates_deg - ref_rates).amax();
        let angle_err = (angles - ref_angles).amax();
        eprintln!("brick vs NESC SIM 04: rates {rate_err:e} deg/s, angles {angle_err:e} deg");
        // as the 12-state test: SIM 04 prints 12 digits; the missing J2 changes the transport
        // rate (the angles relative to NED) by ~1e-7 deg
        assert!(rate_err < 1e-8 && angle_err < 1e-6);
    }

    /// Rotational states only (q, omega): a long torque-free tumble with RK4.
    fn tumble(gain: f64, h: f64, t_end: f64) -> (f64, f64) {
        let (inputs, inertia) = brick();
        let mut q = Vector4::new(1.0, 0.0, 0.0, 0.0);
        let mut w = Vector3::new(10.0, 20.0, 30.0).map(f64::to_radians);
        let h0 = inertia * w;
        let f = |q: &Vector4<f64>, w: &Vector3<f64>| {
            (
                quaternion_derivative_with_gain(q, w, gain),
                angular_acceleration(w, &inputs),
            )
        };
        let n = (t_end / h).round() as usize;
        let mut worst = 0.0_f64;
        for _ in 0..n {
            let (a1, b1) = f(&q, &w);
            let (a2, b2) = f(&(q + 0.5 * h * a1), &(w + 0.5 * h * b1));
            let (a3, b3) = f(&(q + 0.5 * h * a2), &(w + 0.5 * h * b2));
            let (a4, b4) = f(&(q + h * a3), &(w + h * b3));
            q += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
            w += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
            worst = worst.max((q.norm() - 1.0).abs());
        }
        let h_vec = (dcm_body_from_eci(&q).transpose() * (inertia * w) - h0).norm() / h0.norm();
        (worst, h_vec)
    }

    /// |q| stays within 1e-9 of 1 over a long run with the stabilising term (and drifts
    /// further without it), with no renormalisation of the state.
    #[test]
    fn quaternion_norm_is_held_by_the_stabilising_term() {
        let (h, t_end) = (0.02, 50_000.0);
        let (with_term, h_with) = tumble(QUATERNION_NORM_GAIN, h, t_end);
        let (without, h_without) = tumble(0.0, h, t_end);
        eprintln!(
            "RK4 h = {h} s over {t_end} s: max ||q| - 1| {with_term:e} with k = \
             {QUATERNION_NORM_GAIN} 1/s, {without:e} without; H_I drift {h_with:e} / {h_without:e}"
        );
        // Measured: 2.5e-11 with the term (the part of RK4's norm error that oscillates with
        // the tumble, which no slow gain removes), 1.8e-9 without (the secular part, growing
        // linearly: ~3.6e-14 per second). The term holds the secular part at
        // drift rate / 2k ~ 2e-13.
        assert!(with_term < 1e-9, "{with_term:e}");
        assert!(without > 10.0 * with_term, "{without:e} vs {with_term:e}");
        // the attitude itself (q/|q|) is unaffected by the norm: the inertial H vector drifts
        // by the same amount in both runs
        assert!((h_with - h_without).abs() < 0.01 * h_with.max(1e-12));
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

    /// Closed forms of models.md for the variable-mass moments, through the 13-state
    /// derivatives (the switch, inertia rate and exhaust tensor reach dω/dt).
    #[test]
    fn variable_mass_closed_forms() {
        let (mdot, l_e, r_e) = (2.0, 1.5, 0.3);
        let exhaust = exhaust_tensor(mdot, l_e, r_e);
        let (t_end, h) = (8.0, 1e-3);
        let s0 = QuaternionState {
            position_eci: Vector3::new(WGS84_A, 0.0, 0.0),
            velocity_eci: Vector3::zeros(),
            quaternion: unit([0.3, -0.5, 0.2, 0.8]),
            omega_body: Vector3::zeros(),
        };
        let fly =
            |w0: Vector3<f64>, inertia: &dyn Fn(f64) -> (Matrix3<f64>, Matrix3<f64>), mode| {
                let mut x0 = s0;
                x0.omega_body = w0;
                let x = rk4(
                    |t, x| {
                        let (i, idot) = inertia(t);
                        let inputs = Euler231Inputs {
                            inertia: i,
                            inertia_rate: idot,
                            exhaust_tensor: exhaust,
                            variable_mass: mode,
                            ..free_inputs(OMEGA_WGS84)
                        };
                        derivatives(&QuaternionState::from_array(x), &inputs, t)
                    },
                    x0.to_array(),
                    t_end,
                    h,
                );
                QuaternionState::from_array(&x).omega_body
            };

        // roll: I_x = I0 - mdot k^2 t, q = r = 0
        let (i0, k) = (10.0, 0.5);
        let ix = |t: f64| i0 - mdot * k * k * t;
        let roll_inertia = |t: f64| {
            (
                Matrix3::from_diagonal(&Vector3::new(ix(t), 40.0, 40.0)),
                Matrix3::from_diagonal(&Vector3::new(-mdot * k * k, -1.0, -1.0)),
            )
        };
        let roll = |mode| fly(Vector3::new(5.0, 0.0, 0.0), &roll_inertia, mode);
        let ratio = i0 / ix(t_end);
        let full = ratio.powf(1.0 - r_e * r_e / (2.0 * k * k));
        let w_full = roll(VariableMassMoments::Full);
        let err_full = (w_full.x / 5.0 - full).abs() / full;
        let err_idot = (roll(VariableMassMoments::InertiaRateOnly).x / 5.0 - ratio).abs() / ratio;
        let err_none = (roll(VariableMassMoments::None).x / 5.0 - 1.0).abs();

        // transverse: I_t = I0 - mdot k_t^2 t, L^2 = l_e^2 + R_e^2/4, p = r = 0
        let (it0, kt) = (100.0, 2.0);
        let it = |t: f64| it0 - mdot * kt * kt * t;
        let pitch_inertia = |t: f64| {
            let idot = -mdot * kt * kt;
            (
                Matrix3::from_diagonal(&Vector3::new(8.0, it(t), it(t))),
                Matrix3::from_diagonal(&Vector3::new(-0.1, idot, idot)),
            )
        };
        let w = fly(
            Vector3::new(0.0, 0.3, 0.0),
            &pitch_inertia,
            VariableMassMoments::Full,
        );
        let l2 = l_e * l_e + r_e * r_e / 4.0;
        let q_expected = (it0 / it(t_end)).powf(1.0 - l2 / (kt * kt));
        let err_q = (w.y / 0.3 - q_expected).abs() / q_expected;
        eprintln!(
            "roll full {err_full:e} (p/p0 = {full}), idot-only {err_idot:e} (p/p0 = {ratio}), \
             none {err_none:e}; transverse {err_q:e} (q/q0 = {q_expected})"
        );
        // smooth solutions, RK4 at h = 1e-3 s over 8 s: error ~ h^4 |d^5 ln I/dt^5| << 1e-8
        assert!(err_full < 1e-8 && err_idot < 1e-8 && err_q < 1e-8);
        assert!(err_none < 1e-14 && w.x == 0.0 && w.z == 0.0);
        assert!(w_full.y == 0.0 && w_full.z == 0.0);
        assert!((full - ratio).abs() > 0.1 && (q_expected - 1.0).abs() > 0.1);
    }

    /// g = 0, F = 0: a straight line in ECI at constant velocity, across the north pole, while
    /// the body spins about an arbitrary axis (no singular position or attitude).
    #[test]
    fn free_motion_is_a_straight_line_in_eci_across_the_pole() {
        let inputs = free_inputs(OMEGA_WGS84);
        let r0 = Vector3::new(-3000.0, 500.0, WGS84_A);
        let v0 = Vector3::new(300.0, -50.0, 20.0);
        let s0 = QuaternionState {
            position_eci: r0,
            velocity_eci: v0,
            quaternion: unit([0.1, 0.9, -0.3, 0.2]),
            omega_body: Vector3::new(2.0, -1.0, 3.0),
        };
        let t_end = 20.0;
        let x = rk4(
            |t, x| derivatives(&QuaternionState::from_array(x), &inputs, t),
            s0.to_array(),
            t_end,
            1e-2,
        );
        let s = QuaternionState::from_array(&x);
        let pos_err = (s.position_eci - (r0 + v0 * t_end)).norm();
        let vel_err = (s.velocity_eci - v0).norm();
        // it crossed the spin axis (x, y changed sign)
        assert!(s.position_eci.x > 0.0 && s.position_eci.y < 0.0);
        eprintln!("across the pole: position {pos_err:e} m, velocity {vel_err:e} m/s");
        // dv/dt is exactly 0 and dr/dt = v: only the rounding of 2000 additions to 6.4e6 m,
        // at most 2000 ulps (9.3e-10 m) if every one rounds the same way
        assert!(vel_err == 0.0 && pos_err < 2000.0 * 9.32e-10);
    }

    /// Eq. of translation against the 12-state model's: at the same instant, the derivative of
    /// the Earth-relative velocity in body axes, dV_B/dt = C_BE dv_E/dt - ω_rel × V_B, with
    /// dv_E/dt = C_EI a_I - 2 Ω × v_E - Ω × (Ω × r_E), equals euler231_eom's dV_rel/dt|_B.
    #[test]
    fn translation_matches_the_12_state_equation() {
        let ic = InitialConditions {
            position_ecef: Ellipsoid::WGS84.geodetic_to_ecef(0.7, -1.9, 12_000.0),
            geodetic_latitude: 0.7,
            longitude: -1.9,
            velocity_ned: Vector3::new(120.0, -80.0, -300.0),
            yaw: 1.0,
            pitch: 0.35,
            roll: -0.5,
            body_rates: InitialBodyRates::RelativeToEarth(Vector3::new(0.02, -0.03, 0.01)),
            omega_earth: OMEGA_WGS84,
            earth_rotation_angle: 0.0,
        };
        let t = 37.0;
        let s = initial_state(&ic, t);
        let s12 = euler231_eom::initial_state(&ic);
        let mut inputs = free_inputs(OMEGA_WGS84);
        let r_e = position_ecef(t, OMEGA_WGS84, 0.0, &s);
        inputs.gravitation_ecef = -GM * r_e / r_e.norm().powi(3);
        inputs.force_body = Vector3::new(1000.0, -200.0, 50.0);
        let dx = derivatives(&s, &inputs, t);
        let dx12 = euler231_eom::derivatives(&s12, &inputs);
        let a_i = Vector3::new(dx[3], dx[4], dx[5]);
        let om = Vector3::new(0.0, 0.0, OMEGA_WGS84);
        let c_ei = dcm_ecef_from_eci(t, OMEGA_WGS84, 0.0);
        let c_be = dcm_body_from_ecef(t, OMEGA_WGS84, 0.0, &s);
        let v_e = velocity_rel_ecef(t, OMEGA_WGS84, 0.0, &s);
        let dv_e = c_ei * a_i - 2.0 * om.cross(&v_e) - om.cross(&om.cross(&r_e));
        let w_rel = omega_rel_earth_body(t, OMEGA_WGS84, 0.0, &s);
        let dv_b = c_be * dv_e - w_rel.cross(&(c_be * v_e));
        let dv_b12 = Vector3::new(dx12[0], dx12[1], dx12[2]);
        let err = (dv_b - dv_b12).norm() / dv_b12.norm();
        // same rates, too
        let dw_err =
            (Vector3::new(dx[10], dx[11], dx[12]) - Vector3::new(dx12[6], dx12[7], dx12[8])).norm();
        eprintln!("dV_B/dt vs the 12-state model: {err:e} relative; dω/dt {dw_err:e}");
        // both are sums of terms of ~10 m/s^2 built from 6.4e6 m and 465 m/s: rounding only
        assert!(err < 1e-12 && dw_err < 1e-16);
        // and the attitudes agree: C_BE of both
        let angle = rotation_angle_between(&c_be, &euler231_eom::dcm_body_from_ecef(&s12));
        assert!(angle < 1e-15, "{angle:e}");
    }

    /// NESC case 9 exactly (yaw 90 deg: the 2-3-1 singularity) and the poles (pitch 90 deg
    /// too): the attitude, position and rates are reproduced to rounding.
    #[test]
    fn initial_state_at_the_2_3_1_singularity_and_the_poles() {
        let wgs84 = Ellipsoid::WGS84;
        for (lat, lon, ypr_deg, v_ned) in [
            (0.0, 0.0, [90.0, 0.0, 0.0], [0.0, 304.8, -304.8]),
            (0.0, 0.0, [-90.0, 0.0, 0.0], [0.0, -304.8, -304.8]),
            (
                90f64.to_radians(),
                0.3,
                [10.0, 90.0, 0.0],
                [0.0, 0.0, -100.0],
            ),
            (
                -90f64.to_radians(),
                -2.0,
                [170.0, -30.0, 45.0],
                [50.0, 20.0, 10.0],
            ),
        ] {
            let (yaw, pitch, roll) = (
                f64::to_radians(ypr_deg[0]),
                f64::to_radians(ypr_deg[1]),
                f64::to_radians(ypr_deg[2]),
            );
            let ic = InitialConditions {
                position_ecef: wgs84.geodetic_to_ecef(lat, lon, 0.0),
                geodetic_latitude: lat,
                longitude: lon,
                velocity_ned: Vector3::from(v_ned),
                yaw,
                pitch,
                roll,
                body_rates: InitialBodyRates::RelativeToEarth(Vector3::zeros()),
                omega_earth: OMEGA_WGS84,
                earth_rotation_angle: 0.0,
            };
            let t = 0.0;
            let s = initial_state(&ic, t);
            let c_ne = dcm_ned_from_ecef(lon, lat);
            let c_bn = dcm_321(yaw, pitch, roll);
            let dcm_err = max_abs(&(dcm_body_from_ecef(t, OMEGA_WGS84, 0.0, &s) - c_bn * c_ne));
            let v_err =
                (c_ne * velocity_rel_ecef(t, OMEGA_WGS84, 0.0, &s) - ic.velocity_ned).norm();
            let w_err = omega_rel_earth_body(t, OMEGA_WGS84, 0.0, &s).norm();
            assert!((s.quaternion.norm() - 1.0).abs() < 1e-15);
            assert!(
                dcm_err < 1e-15 && v_err < 1e-12 && w_err < 1e-18,
                "{dcm_err:e} {v_err:e} {w_err:e}"
            );
            let mut inputs = free_inputs(OMEGA_WGS84);
            inputs.gravitation_ecef = point_mass_gravity(t, OMEGA_WGS84, &s);
            assert!(derivatives(&s, &inputs, t).iter().all(|d| d.is_finite()));
        }
        // case 9: inertial rates (0, -Omega, 0), inertial east velocity 304.8 m/s + Omega a
        let ic = InitialConditions {
            position_ecef: wgs84.geodetic_to_ecef(0.0, 0.0, 0.0),
            geodetic_latitude: 0.0,
            longitude: 0.0,
            velocity_ned: Vector3::new(0.0, 1000.0 * FT, -1000.0 * FT),
            yaw: 90f64.to_radians(),
            pitch: 0.0,
            roll: 0.0,
            body_rates: InitialBodyRates::RelativeToEarth(Vector3::zeros()),
            omega_earth: OMEGA_WGS84,
            earth_rotation_angle: 0.0,
        };
        let s = initial_state(&ic, 0.0);
        assert!((s.omega_body - Vector3::new(0.0, -OMEGA_WGS84, 0.0)).norm() < 1e-19);
        // NESC: 2525.92 ft/s
        assert!((s.velocity_eci.y / FT - 2525.92).abs() < 0.01);
        // body x east = ECI y at t = 0
        let x_body_in_eci = s.dcm_body_from_eci().transpose() * Vector3::x();
        assert!((x_body_in_eci - Vector3::y()).norm() < 1e-15);
    }
}
