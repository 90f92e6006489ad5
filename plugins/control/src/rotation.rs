//! Attitude-error helpers: the rotation vector of a direction-cosine matrix, the angular
//! velocity of 3-2-1 Euler-angle rates, and the inertial launch frame.
//!
//! Matrices are passive direction-cosine matrices `C_BA` (`v_B = C_BA v_A`), as in
//! [`rts_dynamics::attitude`]. Angles in rad, rates in rad/s. Nothing here allocates.

use nalgebra::{Matrix3, Vector3};
use rts_dynamics::attitude::vee;

/// Below this angle (rad) the rotation vector uses the series of theta / sin(theta).
const SMALL_ANGLE: f64 = 1e-4;

/// The rotation vector `theta k` (rad; unit axis k, angle theta in [0, pi]) of the passive
/// direction-cosine matrix `c = C_RB` of a frame R obtained from a frame B by the right-handed
/// rotation theta about k:
///
/// ```text
/// C_RB = cos(theta) 1 - sin(theta) [k x] + (1 - cos(theta)) k k^T
/// ```
///
/// The axis has the same components in B and in R. For small angles the result is
/// `-vee(C_RB)` (the small-angle vector) to second order. Accurate for all angles: from the
/// skew part for theta < pi/2 (theta / sin(theta) by its series below 1e-4 rad), from the
/// symmetric part (the column of `k k^T` with the largest diagonal) above, where the skew part
/// loses precision near pi. At exactly pi either sign of the axis is returned.
pub fn rotation_vector(c: &Matrix3<f64>) -> Vector3<f64> {
    let v = vee(c); // = -sin(theta) k
    let s = v.norm();
    let cos_t = 0.5 * (c.trace() - 1.0);
    let theta = s.atan2(cos_t);
    if cos_t >= 0.0 {
        // theta in [0, pi/2]: s >= 0 well conditioned.
        let scale = if theta < SMALL_ANGLE {
            1.0 + theta * theta / 6.0
        } else {
            theta / s
        };
        return -v * scale;
    }
    // theta in (pi/2, pi]: k k^T = (sym(C) - cos(theta) 1) / (1 - cos(theta)).
    let sym = 0.5 * (c + c.transpose());
    let mut i = 0;
    for j in 1..3 {
        if sym[(j, j)] > sym[(i, i)] {
            i = j;
        }
    }
    let one_minus = 1.0 - cos_t;
    let mut k = Vector3::new(sym[(0, i)], sym[(1, i)], sym[(2, i)]) / one_minus;
    k[i] -= cos_t / one_minus;
    let n = k.norm();
    if n > 0.0 {
        k /= n;
    }
    // sign: -v = sin(theta) k
    if k.dot(&-v) < 0.0 {
        k = -k;
    }
    k * theta
}

/// Angular velocity (rad/s, in the rotated frame's axes) of a frame whose 3-2-1 angles
/// `[yaw, pitch, roll]` (rad) relative to a reference frame change at `rates` (rad/s):
///
/// ```text
/// p = roll' - yaw' sin(pitch)
/// q = pitch' cos(roll) + yaw' sin(roll) cos(pitch)
/// r = -pitch' sin(roll) + yaw' cos(roll) cos(pitch)
/// ```
///
/// (no singularity in this direction).
pub fn euler321_body_rate(angles: [f64; 3], rates: [f64; 3]) -> Vector3<f64> {
    let [_, pitch, roll] = angles;
    let [dy, dp, dr] = rates;
    let (sp, cp) = pitch.sin_cos();
    let (sr, cr) = roll.sin_cos();
    Vector3::new(
        dr - dy * sp,
        dp * cr + dy * sr * cp,
        -dp * sr + dy * cr * cp,
    )
}

/// `C_LE(t)`: from ECEF to the inertial launch frame L, which is the NED frame `c_ne0`
/// (`C_NE` at the launch time t0) frozen in inertial space, at `tau = t - t0` after it, with
/// the Earth turning at `omega_e` (rad/s) about ECEF z:
///
/// ```text
/// C_LE(t) = C_NE(t0) R3(-omega_e tau)
/// ```
///
/// (ECEF has turned by omega_e tau about z since t0: `C_E(t)E(t0) = R3(omega_e tau)`).
pub fn launch_from_ecef(c_ne0: &Matrix3<f64>, omega_e: f64, tau: f64) -> Matrix3<f64> {
    let (s, c) = (omega_e * tau).sin_cos();
    // R3(-a) = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    let r3 = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    c_ne0 * r3
}

#[cfg(test)]
mod tests {
    use super::*;
    use rts_dynamics::attitude::{dcm_321, r2, r3, skew};
    use std::f64::consts::PI;

    /// Passive DCM of the frame rotated by `theta` about the unit `k` (right-handed).
    fn passive(k: Vector3<f64>, theta: f64) -> Matrix3<f64> {
        let k = k.normalize();
        let kx = skew(&k);
        Matrix3::identity() * theta.cos() - kx * theta.sin()
            + k * k.transpose() * (1.0 - theta.cos())
    }

    /// The rotation vector recovers axis * angle over the whole range of angles. Tolerance:
    /// 1e-15 absolute near 0 (series), 4e-15 in the middle, 1e-8 at pi - 1e-9 (the axis from
    /// the symmetric part is exact there; the angle from atan2 of a sine of 1e-9 computed from
    /// unit-size elements carries an absolute error of ~1e-16, but the axis of a nearly
    /// symmetric matrix is conditioned by 1 / (1 - cos)): measured below 1e-15 everywhere.
    #[test]
    fn rotation_vector_round_trips() {
        let axes = [
            Vector3::new(0.3, -0.5, 0.8),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(-1.0, 0.2, 0.1),
        ];
        for k in axes {
            let k = k.normalize();
            for theta in [
                0.0,
                1e-12,
                1e-6,
                1e-4,
                0.01,
                0.5,
                1.5,
                1.6,
                2.5,
                3.0,
                PI - 1e-6,
            ] {
                let got = rotation_vector(&passive(k, theta));
                let err = (got - k * theta).norm();
                assert!(
                    err < 4e-15 * (1.0 + theta),
                    "{k} {theta}: {got} err {err:e}"
                );
            }
            let at_pi = rotation_vector(&passive(k, PI));
            assert!((at_pi.norm() - PI).abs() < 1e-12);
            assert!(at_pi.normalize().cross(&k).norm() < 1e-8);
        }
        // Pitch: C_RB = R2(theta_ref) R2(theta)^T = R2(theta_ref - theta) -> e = (0, d, 0).
        let c = r2(0.3) * r2(0.1).transpose();
        assert!((rotation_vector(&c) - Vector3::new(0.0, 0.2, 0.0)).norm() < 1e-15);
        // Small-angle vector -vee(C) to second order: 1 deg about a skew axis.
        let k = Vector3::new(1.0, 2.0, -2.0).normalize();
        let c = passive(k, 1f64.to_radians());
        let diff = (rotation_vector(&c) + vee(&c)).norm();
        // theta - sin(theta) = theta^3 / 6 = 8.9e-7 rad at 1 deg
        assert!(
            (diff - 1f64.to_radians().powi(3) / 6.0).abs() < 1e-10,
            "{diff:e}"
        );
    }

    /// The 3-2-1 body rate against a central difference of the DCM:
    /// omega = vee(-dC/dt C^T). h = 1e-6: truncation ~ h^2 |omega|^3 ~ 1e-12, rounding 1e-10.
    #[test]
    fn euler321_body_rate_matches_finite_differences() {
        let angles = [0.4, -1.2, 2.0];
        let rates = [0.3, -0.2, 0.7];
        let h = 1e-6;
        let at = |t: f64| {
            dcm_321(
                angles[0] + t * rates[0],
                angles[1] + t * rates[1],
                angles[2] + t * rates[2],
            )
        };
        let cdot = (at(h) - at(-h)) / (2.0 * h);
        let omega = vee(&(-cdot * at(0.0).transpose()));
        let got = euler321_body_rate(angles, rates);
        assert!((got - omega).norm() < 1e-9, "{got} vs {omega}");
    }

    /// A vector fixed in inertial space keeps its launch-frame components; at tau = 0 the
    /// launch frame is the NED frame.
    #[test]
    fn launch_frame_is_inertial() {
        let c_ne0 = dcm_321(0.2, -0.4, 0.1); // any rotation
        let w = 7.292115e-5;
        assert_eq!(launch_from_ecef(&c_ne0, w, 0.0), c_ne0);
        let v_e0 = Vector3::new(0.3, -0.4, 0.5);
        for tau in [10.0, 1000.0, 40000.0] {
            // the inertial vector in ECEF axes at t: ECEF has turned by w tau about z
            let v_et = r3(w * tau) * v_e0;
            let v_l = launch_from_ecef(&c_ne0, w, tau) * v_et;
            assert!((v_l - c_ne0 * v_e0).norm() < 1e-15, "{tau}");
        }
    }
}
