//! Rotation helpers: passive rotation matrices, the 2-3-1 (paper) and 3-2-1 (output) Euler
//! sequences, their kinematics, and robust angle measures.
//!
//! Every matrix here is a direction-cosine matrix `C_BA` that maps components in frame A to
//! components in frame B (`v_B = C_BA v_A`), built from *frame* (passive) rotations as in
//! `shared/reference/standards/euler231.md`. Angles in radians, rates in rad/s.

use nalgebra::{Matrix3, Vector3};

/// Below this value of `cos` of the middle angle an Euler extraction is treated as gimbal lock
/// (the first and third angles are then no longer separable; the first is set to 0).
const GIMBAL_LOCK_COS: f64 = 1e-12;

/// Passive rotation by `a` (rad) about axis 1: `R1(a) = [[1,0,0],[0,c,s],[0,-s,c]]`
/// maps components in the old frame to components in the frame rotated by `a` about x.
pub fn r1(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)
}

/// Passive rotation by `a` (rad) about axis 2: `R2(a) = [[c,0,-s],[0,1,0],[s,0,c]]`.
pub fn r2(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
}

/// Passive rotation by `a` (rad) about axis 3: `R3(a) = [[c,s,0],[-s,c,0],[0,0,1]]`.
pub fn r3(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Cross-product matrix: `skew(a) * b == a.cross(b)` (components in any one frame).
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Inverse of [`skew`] applied to the skew-symmetric part of `m`: `(m - m^T)/2` as a vector.
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    )
}

/// 2-3-1 direction-cosine matrix `C_BV = R1(phi) R3(psi) R2(theta)` from the local vertical
/// F_V (N, E, D) to the body F_B (angles in rad; closed form of euler231.md).
pub fn dcm_231(theta: f64, psi: f64, phi: f64) -> Matrix3<f64> {
    dcm_231_of(theta.sin_cos(), psi.sin_cos(), phi.sin_cos())
}

/// [`dcm_231`] of the (sine, cosine) pairs of theta, psi and phi (dimensionless).
pub fn dcm_231_of(
    (st, ct): (f64, f64),
    (ss, cs): (f64, f64),
    (sf, cf): (f64, f64),
) -> Matrix3<f64> {
    Matrix3::new(
        cs * ct,
        ss,
        -cs * st,
        -cf * ss * ct + sf * st,
        cf * cs,
        cf * ss * st + sf * ct,
        sf * ss * ct + cf * st,
        -sf * cs,
        -sf * ss * st + cf * ct,
    )
}

/// 2-3-1 angles `(theta, psi, phi)` (rad) of a direction-cosine matrix `C_BV` (F_V -> F_B).
///
/// Ranges: theta, phi in (-pi, pi], psi in [-pi/2, pi/2] (psi from `atan2(C12, |(C11, C13)|)`,
/// which stays accurate near +-pi/2). At the singularity (|cos psi| < 1e-12: body x horizontal,
/// pointing east or west) theta is set to 0 and phi = atan2(C23, C33) carries theta +- phi.
pub fn euler231_from_dcm(c: &Matrix3<f64>) -> (f64, f64, f64) {
    let cos_psi = c[(0, 0)].hypot(c[(0, 2)]);
    let psi = c[(0, 1)].atan2(cos_psi);
    if cos_psi < GIMBAL_LOCK_COS {
        (0.0, psi, c[(1, 2)].atan2(c[(2, 2)]))
    } else {
        let theta = (-c[(0, 2)]).atan2(c[(0, 0)]);
        let phi = (-c[(2, 1)]).atan2(c[(1, 1)]);
        (theta, psi, phi)
    }
}

/// 2-3-1 Euler-angle rates (rad/s), paper eqs. 6-8, from the body angular velocity *relative
/// to F_V* `(p1, q1, r1)` (rad/s, body axes):
///
/// ```text
/// dtheta/dt = (q1 cos phi - r1 sin phi) / cos psi
/// dpsi/dt   =  q1 sin phi + r1 cos phi
/// dphi/dt   =  p1 - (q1 cos phi - r1 sin phi) tan psi
/// ```
///
/// The rates do not depend on theta (kept for the paper's signature). Singular (infinite) at
/// psi = +-pi/2.
pub fn euler231_rates(
    _theta: f64,
    psi: f64,
    phi: f64,
    p1: f64,
    q1: f64,
    r1: f64,
) -> (f64, f64, f64) {
    euler231_rates_of(psi.sin_cos(), phi.sin_cos(), p1, q1, r1)
}

/// [`euler231_rates`] (rad/s) of the (sine, cosine) pairs of psi and phi and the body rates
/// relative to F_V `(p1, q1, r1)` (rad/s, body axes).
pub fn euler231_rates_of(
    (ss, cs): (f64, f64),
    (sf, cf): (f64, f64),
    p1: f64,
    q1: f64,
    r1: f64,
) -> (f64, f64, f64) {
    let a = q1 * cf - r1 * sf;
    (a / cs, q1 * sf + r1 * cf, p1 - a * ss / cs)
}

/// 3-2-1 direction-cosine matrix `C_BN = R1(roll) R2(pitch) R3(yaw)` from a reference frame
/// N (here geodetic NED) to the body (angles in rad).
pub fn dcm_321(yaw: f64, pitch: f64, roll: f64) -> Matrix3<f64> {
    let (sy, cy) = yaw.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sr, cr) = roll.sin_cos();
    Matrix3::new(
        cp * cy,
        cp * sy,
        -sp,
        sr * sp * cy - cr * sy,
        sr * sp * sy + cr * cy,
        sr * cp,
        cr * sp * cy + sr * sy,
        cr * sp * sy - sr * cy,
        cr * cp,
    )
}

/// 3-2-1 angles `(yaw, pitch, roll)` (rad) of a direction-cosine matrix `C_BN`.
///
/// Ranges: yaw, roll in (-pi, pi], pitch in [-pi/2, pi/2]. Pitch is `atan2(-C13, |(C11, C12)|)`,
/// the clamped-asin value without its loss of accuracy near +-pi/2. At gimbal lock
/// (cos pitch < 1e-12) roll is set to 0 and yaw = atan2(-C21, C22).
pub fn euler321_from_dcm(c: &Matrix3<f64>) -> (f64, f64, f64) {
    let cos_pitch = c[(0, 0)].hypot(c[(0, 1)]);
    let pitch = (-c[(0, 2)]).atan2(cos_pitch);
    if cos_pitch < GIMBAL_LOCK_COS {
        ((-c[(1, 0)]).atan2(c[(1, 1)]), pitch, 0.0)
    } else {
        let yaw = c[(0, 1)].atan2(c[(0, 0)]);
        let roll = c[(1, 2)].atan2(c[(2, 2)]);
        (yaw, pitch, roll)
    }
}

/// Principal angle (rad, in [0, pi]) of the rotation `C_a C_b^T` between two attitudes given as
/// direction-cosine matrices from the same reference frame.
///
/// `atan2(|vee(C - C^T)|/2 ... , (tr C - 1)/2)`: accurate to machine precision in absolute terms
/// for tiny angles (where `acos` of the trace loses half the digits) and near pi.
pub fn rotation_angle_between(c_a: &Matrix3<f64>, c_b: &Matrix3<f64>) -> f64 {
    let c = c_a * c_b.transpose();
    let sin_angle = vee(&c).norm();
    let cos_angle = 0.5 * (c.trace() - 1.0);
    sin_angle.atan2(cos_angle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    struct Vector231 {
        angles_deg: [f64; 3],
        rates: [f64; 3],
        dcm: [[f64; 3]; 3],
        angle_rates: [f64; 3],
    }

    /// The five test vectors of shared/reference/standards/euler231.md, copied verbatim.
    #[allow(clippy::excessive_precision)]
    fn vectors() -> Vec<Vector231> {
        vec![
            Vector231 {
                angles_deg: [90.0, 0.0, 0.0],
                rates: [1.0, 0.01, -0.02],
                dcm: [
                    [0.000000000000000, 0.000000000000000, -1.000000000000000],
                    [0.000000000000000, 1.000000000000000, 0.000000000000000],
                    [1.000000000000000, 0.000000000000000, 0.000000000000000],
                ],
                angle_rates: [
                    1.000000000000000e-02,
                    -2.000000000000000e-02,
                    1.000000000000000e+00,
                ],
            },
            Vector231 {
                angles_deg: [85.0, 10.0, 45.0],
                rates: [15.707963267949, -0.02, 0.01],
                dcm: [
                    [0.085831651177431, 0.173648177666930, -0.981060262190407],
                    [0.693714364147489, 0.696364240320019, 0.183948976020439],
                    [0.715117688658028, -0.696364240320019, -0.060692142588000],
                ],
                angle_rates: [
                    -2.154045129185073e-02,
                    -7.071067811865473e-03,
                    1.571170372806192e+01,
                ],
            },
            Vector231 {
                angles_deg: [30.0, -20.0, 120.0],
                rates: [0.3, 0.1, -0.2],
                dcm: [
                    [0.813797681349374, -0.342020143325669, -0.469846310392954],
                    [0.284913635529207, -0.469846310392954, 0.835505035831417],
                    [-0.506515107494251, -0.813797681349374, -0.284913635529207],
                ],
                angle_rates: [
                    1.311121083975797e-01,
                    1.866025403784438e-01,
                    3.448429821058708e-01,
                ],
            },
            Vector231 {
                angles_deg: [-45.0, 60.0, -75.0],
                rates: [-1.0, 0.5, 0.25],
                dcm: [
                    [0.353553390593274, 0.866025403784439, 0.353553390593274],
                    [0.524519052838329, 0.129409522551260, -0.841506350946110],
                    [-0.774519052838329, 0.482962913144534, -0.408493649053890],
                ],
                angle_rates: [
                    7.417819582470547e-01,
                    -4.182581518689040e-01,
                    -1.642402019910917e+00,
                ],
            },
            Vector231 {
                angles_deg: [135.0, -35.0, 200.0],
                rates: [12.0, -0.7, 1.3],
                dcm: [
                    [-0.579227965339569, -0.573576436351046, -0.579227965339569],
                    [0.139275570967919, -0.769751131320057, 0.622965096263869],
                    [-0.803179481498465, 0.280166499593235, 0.525746567278884],
                ],
                angle_rates: [
                    1.345795360652950e+00,
                    -9.821863066937130e-01,
                    1.277191650702109e+01,
                ],
            },
        ]
    }

    fn rad3(a: [f64; 3]) -> (f64, f64, f64) {
        (a[0].to_radians(), a[1].to_radians(), a[2].to_radians())
    }

    fn wrap(a: f64) -> f64 {
        let w = a.rem_euclid(2.0 * PI);
        if w > PI {
            w - 2.0 * PI
        } else {
            w
        }
    }

    fn max_abs(m: &Matrix3<f64>) -> f64 {
        m.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()))
    }

    /// Rotation matrix (passive, `C_BA`) of a frame B rotated by `angle` about the unit `axis`.
    fn axis_angle_dcm(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
        let k = skew(&axis.normalize());
        // passive = transpose of the active Rodrigues rotation
        (Matrix3::identity() + angle.sin() * k + (1.0 - angle.cos()) * k * k).transpose()
    }

    #[test]
    fn rotation_matrices_match_euler231_md_definitions() {
        let a = 0.7_f64;
        let (s, c) = a.sin_cos();
        assert_eq!(r1(a), Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c));
        assert_eq!(r2(a), Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c));
        assert_eq!(r3(a), Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0));
        let u = Vector3::new(0.3, -1.2, 2.5);
        let w = Vector3::new(-0.7, 0.4, 1.1);
        assert!((skew(&u) * w - u.cross(&w)).norm() < 1e-15);
        assert!((vee(&skew(&u)) - u).norm() < 1e-15);
    }

    #[test]
    fn dcm_231_matches_test_vectors() {
        for v in vectors() {
            let (t, p, f) = rad3(v.angles_deg);
            let c = dcm_231(t, p, f);
            let expected = Matrix3::from_fn(|i, j| v.dcm[i][j]);
            // the tables carry 15 decimals: rounding 5e-16, plus a few ulps of trigonometry
            assert!(max_abs(&(c - expected)) < 2e-15, "{:?}", v.angles_deg);
            let product = r1(f) * r3(p) * r2(t);
            assert!(max_abs(&(c - product)) < 1e-15);
            assert!(max_abs(&(c * c.transpose() - Matrix3::identity())) < 1e-15);
        }
    }

    #[test]
    fn euler231_rates_match_test_vectors_and_finite_differences() {
        for v in vectors() {
            let (t, p, f) = rad3(v.angles_deg);
            let [p1, q1, r1] = v.rates;
            let (dt, dp, df) = euler231_rates(t, p, f, p1, q1, r1);
            let got = Vector3::new(dt, dp, df);
            let expected = Vector3::from(v.angle_rates);
            // tabulated to 16 significant digits; a few ulps of trigonometry on top
            assert!(
                (got - expected).norm() < 1e-14 * (1.0 + expected.norm()),
                "{:?}: {got} vs {expected}",
                v.angles_deg
            );

            // forward kinematics of euler231.md: (p1, q1, r1) from the angle rates
            let (sf, cf) = f.sin_cos();
            let (ss, cs) = p.sin_cos();
            let back = Vector3::new(df + dt * ss, dp * sf + dt * cf * cs, dp * cf - dt * sf * cs);
            assert!((back - Vector3::from(v.rates)).norm() < 1e-14 * (1.0 + back.norm()));

            // finite differences as euler231.md describes: h = 1e-6 s, omega = vee(-dC/dt C^T).
            // Truncation ~ h^2 |omega|^3 / 6 (6.5e-10 for E2 at 15.7 rad/s) plus rounding
            // ~ 1e-16/h = 1e-10: the document's largest error is 6.8e-10, allow 2e-9.
            let h = 1e-6;
            let cp = dcm_231(t + h * dt, p + h * dp, f + h * df);
            let cm = dcm_231(t - h * dt, p - h * dp, f - h * df);
            let cdot = (cp - cm) / (2.0 * h);
            let w = -cdot * dcm_231(t, p, f).transpose();
            let sym = w + w.transpose();
            let omega = vee(&w);
            let err = (omega - Vector3::from(v.rates)).norm();
            assert!(err < 2e-9, "{:?}: fd error {err:e}", v.angles_deg);
            assert!(max_abs(&sym) < 1e-9);
        }
    }

    #[test]
    fn euler231_extraction_round_trips() {
        for v in vectors() {
            let (t, p, f) = rad3(v.angles_deg);
            let (t2, p2, f2) = euler231_from_dcm(&dcm_231(t, p, f));
            // angles recovered to a few ulps of the matrix elements divided by cos psi <= 1/cos 60
            assert!(wrap(t2 - t).abs() < 1e-14, "{:?}", v.angles_deg);
            assert!((p2 - p).abs() < 1e-14);
            assert!(wrap(f2 - f).abs() < 1e-14);
        }
        let mut n = 0;
        for i in 0..13 {
            for j in 0..11 {
                for k in 0..13 {
                    let t = -PI + 0.49 * f64::from(i);
                    let p = -1.5 + 0.3 * f64::from(j);
                    let f = -3.1 + 0.5 * f64::from(k);
                    let c = dcm_231(t, p, f);
                    let (t2, p2, f2) = euler231_from_dcm(&c);
                    assert!(wrap(t2 - t).abs() < 1e-13, "{t} {p} {f}");
                    assert!((p2 - p).abs() < 1e-13);
                    assert!(wrap(f2 - f).abs() < 1e-13);
                    n += 1;
                }
            }
        }
        assert_eq!(n, 13 * 11 * 13);
        // at the singularity the matrix is still reproduced
        for psi in [PI / 2.0, -PI / 2.0] {
            let c = dcm_231(0.4, psi, -1.1);
            let (t2, p2, f2) = euler231_from_dcm(&c);
            assert!(max_abs(&(dcm_231(t2, p2, f2) - c)) < 1e-15);
        }
    }

    #[test]
    fn euler321_round_trips() {
        let c = dcm_321(0.3, -0.2, 0.1);
        let product = r1(0.1) * r2(-0.2) * r3(0.3);
        assert!(max_abs(&(c - product)) < 1e-15);
        for i in 0..13 {
            for j in 0..11 {
                for k in 0..13 {
                    let y = -3.1 + 0.5 * f64::from(i);
                    let p = -1.5 + 0.3 * f64::from(j);
                    let r = -PI + 0.49 * f64::from(k);
                    let (y2, p2, r2_) = euler321_from_dcm(&dcm_321(y, p, r));
                    assert!(wrap(y2 - y).abs() < 1e-13, "{y} {p} {r}");
                    assert!((p2 - p).abs() < 1e-13);
                    assert!(wrap(r2_ - r).abs() < 1e-13);
                }
            }
        }
        for pitch in [PI / 2.0, -PI / 2.0] {
            let c = dcm_321(0.4, pitch, -1.1);
            let (y2, p2, r2_) = euler321_from_dcm(&c);
            assert!(max_abs(&(dcm_321(y2, p2, r2_) - c)) < 1e-15);
            assert!((p2 - pitch).abs() < 1e-15);
        }
        // slightly non-orthonormal input (|C13| > 1 by rounding) must not give NaN
        let mut c = dcm_321(0.0, PI / 2.0, 0.0);
        c[(0, 2)] = -1.0 - 1e-15;
        let (y2, p2, r2_) = euler321_from_dcm(&c);
        assert!(y2.is_finite() && r2_.is_finite() && (p2 - PI / 2.0).abs() < 1e-15);
    }

    #[test]
    fn rotation_angle_is_accurate_for_tiny_and_large_angles() {
        let base = dcm_321(0.7, -0.3, 2.0);
        let axis = Vector3::new(0.3, -0.5, 0.8);
        for angle in [1e-9, 1e-6, 0.3, 2.0, PI - 1e-6, PI - 1e-9] {
            let c_a = axis_angle_dcm(&axis, angle) * base;
            let got = rotation_angle_between(&c_a, &base);
            // absolute accuracy: a few ulps (1.1e-16) of the unit-size matrix elements
            assert!(
                (got - angle).abs() < 4e-15,
                "{angle}: {got} err {:e}",
                got - angle
            );
            assert!((rotation_angle_between(&base, &c_a) - got).abs() < 1e-15);
        }
        let c_a = axis_angle_dcm(&axis, PI) * base;
        assert!((rotation_angle_between(&c_a, &base) - PI).abs() < 1e-8);
        assert_eq!(rotation_angle_between(&base, &base), 0.0);
        // acos of the trace alone would return ~1.5e-8 or 0 here, not 1e-9
        let tiny = axis_angle_dcm(&axis, 1e-9);
        let acos = (0.5 * (tiny.trace() - 1.0)).clamp(-1.0, 1.0).acos();
        assert!((acos - 1e-9).abs() > 1e-10);
    }
}
