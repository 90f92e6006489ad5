//! Ellipsoid geometry: geodetic <-> ECEF conversion, radii of curvature, and the NED
//! (geodetic) and F_V (geocentric local vertical) rotations.
//!
//! ECEF: Z along the spin axis, X through the prime meridian. All angles in radians,
//! lengths in metres.

use nalgebra::{Matrix3, RowVector3, Vector3};
use std::f64::consts::FRAC_PI_2;

/// A reference ellipsoid of revolution about ECEF Z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Semi-major (equatorial) axis, m.
    pub a: f64,
    /// Flattening (a - b) / a; 0 for a sphere, negative for a prolate spheroid. Must be < 1.
    pub f: f64,
}

/// Geodetic coordinates relative to an [`Ellipsoid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude (angle of the ellipsoid normal with the equatorial plane), rad,
    /// in [-pi/2, pi/2].
    pub latitude: f64,
    /// Longitude east of the prime meridian, rad, in [-pi, pi].
    pub longitude: f64,
    /// Height above the ellipsoid along its normal, m.
    pub height: f64,
}

/// The largest flattening [`Ellipsoid::geodetic_by_iteration`] converts (tested up to it).
const ITERATION_MAX_FLATTENING: f64 = 0.01;
/// The distances from the centre, in units of a, between which
/// [`Ellipsoid::geodetic_by_iteration`] converts (its tests sweep them): some 950 km below the
/// Earth's surface to 2e8 m.
const ITERATION_RADII: [f64; 2] = [0.85, 32.0];
/// The distance from the axis, in units of a, above which [`Ellipsoid::geodetic_by_iteration`]
/// converts (6 mm for the Earth): nearer, its ratios underflow.
const ITERATION_MIN_AXIS_DISTANCE: f64 = 1e-9;
/// The largest flattening at which [`Ellipsoid::geodetic_by_iteration`] stops after its
/// Halley step near the surface (WGS-84's and GRS 80's 1/298.257 are below it).
const HALLEY_ONLY_MAX_FLATTENING: f64 = 0.0034;
/// The half-width of the shell about the surface, in units of the ellipsoid's own axes,
/// within which [`Ellipsoid::geodetic_by_iteration`] stops after its Halley step:
/// `(p / a)^2 + (z / b)^2` within `(1 +- δ)^2`, heights within about δ a (32 km for the
/// Earth), where one Halley step is at round-off (tested with the heights around it).
const HALLEY_ONLY_SHELL: f64 = 0.005;

impl Ellipsoid {
    /// WGS-84: a = 6378137 m, f = 1/298.257223563.
    pub const WGS84: Ellipsoid = Ellipsoid {
        a: 6_378_137.0,
        f: 1.0 / 298.257_223_563,
    };

    /// A sphere of radius `radius_m` (m).
    pub const fn sphere(radius_m: f64) -> Self {
        Ellipsoid {
            a: radius_m,
            f: 0.0,
        }
    }

    /// First eccentricity squared, e^2 = f (2 - f) (dimensionless).
    pub fn e2(&self) -> f64 {
        self.f * (2.0 - self.f)
    }

    /// Semi-minor (polar) axis b = a (1 - f), m.
    pub fn b(&self) -> f64 {
        self.a * (1.0 - self.f)
    }

    /// Prime-vertical radius of curvature N at geodetic latitude `lat` (rad), m.
    pub fn prime_vertical_radius(&self, lat: f64) -> f64 {
        let s = lat.sin();
        self.a / (1.0 - self.e2() * s * s).sqrt()
    }

    /// Meridian radius of curvature M at geodetic latitude `lat` (rad), m.
    pub fn meridian_radius(&self, lat: f64) -> f64 {
        let s = lat.sin();
        let w2 = 1.0 - self.e2() * s * s;
        let one_minus_f = 1.0 - self.f;
        self.a * one_minus_f * one_minus_f / (w2 * w2.sqrt())
    }

    /// ECEF position (m) of geodetic latitude `lat` (rad), longitude `lon` (rad), height `h` (m).
    pub fn geodetic_to_ecef(&self, lat: f64, lon: f64, h: f64) -> Vector3<f64> {
        let n = self.prime_vertical_radius(lat);
        let one_minus_f = 1.0 - self.f;
        let (sin_lat, cos_lat) = lat.sin_cos();
        let (sin_lon, cos_lon) = lon.sin_cos();
        let horizontal = (n + h) * cos_lat;
        Vector3::new(
            horizontal * cos_lon,
            horizontal * sin_lon,
            (n * one_minus_f * one_minus_f + h) * sin_lat,
        )
    }

    /// Geodetic coordinates of an ECEF position (m).
    ///
    /// From 0.85 a to 32 a on ellipsoids of flattening up to 0.01 (the Earth's), one Halley step
    /// on the parametric latitude (Fukushima 2006) and one Newton step (not within some 32 km
    /// of the surface of ellipsoids up to the Earth's flattening: not needed there); elsewhere
    /// the closed form of Vermeille (2002) with Karney's (GeographicLib `Geocentric`) treatment
    /// of cancellation, the equatorial plane inside the evolute, spheres and prolate
    /// spheroids. Round-off level (tested: < 1e-14 rad, < 1e-7 m) from
    /// the centre to 1e8 m.
    /// The height is that of the nearest surface point. On the Z axis the longitude is 0; the
    /// centre of an oblate ellipsoid maps to the north pole at height -b. Beyond 2a/epsilon
    /// (~6e22 m for the Earth) the Earth is treated as a point.
    pub fn ecef_to_geodetic(&self, r: &Vector3<f64>) -> Geodetic {
        self.geodetic_and_trig::<true>(r).0
    }

    /// Geodetic coordinates of an ECEF position (m), as [`Ellipsoid::ecef_to_geodetic`], and the
    /// rotation from ECEF to geodetic NED there ([`dcm_ned_from_ecef`] of them). Its sines and
    /// cosines come from the ratios the conversion has already formed (the longitude's from
    /// x/p, y/p, the latitude's from the normal's components off the equatorial plane and
    /// the axis) rather than from sin_cos of the angles: equal to round-off (tested: entries
    /// within 4e-16 of `dcm_ned_from_ecef`), one sin_cos for the whole matrix at most.
    pub fn ecef_to_geodetic_ned(&self, r: &Vector3<f64>) -> (Geodetic, Matrix3<f64>) {
        self.geodetic_ned::<true>(r)
    }

    /// The height (m) and the ECEF -> NED rotation of [`Ellipsoid::ecef_to_geodetic_ned`],
    /// bit for bit, without forming the latitude and longitude angles where the rotation does
    /// not need them (two `atan2` fewer off the special cases).
    pub fn ecef_to_height_ned(&self, r: &Vector3<f64>) -> (f64, Matrix3<f64>) {
        let (g, c) = self.geodetic_ned::<false>(r);
        (g.height, c)
    }

    /// [`Ellipsoid::ecef_to_geodetic_ned`]; without `ANGLES` the latitude and longitude are
    /// NaN where the rotation did not need them.
    #[inline]
    fn geodetic_ned<const ANGLES: bool>(&self, r: &Vector3<f64>) -> (Geodetic, Matrix3<f64>) {
        let (g, lat_trig, p) = self.geodetic_and_trig::<ANGLES>(r);
        let (sin_lon, cos_lon) = if p > 0.0 && p.is_finite() {
            (r.y / p, r.x / p)
        } else if ANGLES {
            g.longitude.sin_cos()
        } else {
            r.y.atan2(r.x).sin_cos()
        };
        let (sin_lat, cos_lat) = lat_trig.unwrap_or_else(|| g.latitude.sin_cos());
        (
            g,
            Matrix3::new(
                -sin_lat * cos_lon,
                -sin_lat * sin_lon,
                cos_lat,
                -sin_lon,
                cos_lon,
                0.0,
                -cos_lat * cos_lon,
                -cos_lat * sin_lon,
                -sin_lat,
            ),
        )
    }

    /// The geodetic coordinates of an ECEF position `r` (m) of [`Ellipsoid::ecef_to_geodetic`],
    /// off the special cases (beyond 2a/epsilon, the centre of a sphere, the equatorial plane
    /// inside the evolute) the sine and cosine of the latitude (`None` in those cases), and
    /// the distance from the axis (m). Without `ANGLES` the longitude, and the latitude
    /// where its sine and cosine are returned, are NaN instead (not formed).
    ///
    /// Within [`Ellipsoid::iterates_at`] by [`Ellipsoid::geodetic_by_iteration`], elsewhere
    /// by Vermeille's closed form.
    #[inline]
    fn geodetic_and_trig<const ANGLES: bool>(
        &self,
        r: &Vector3<f64>,
    ) -> (Geodetic, Option<(f64, f64)>, f64) {
        if self.iterates_at(r) {
            self.geodetic_by_iteration::<ANGLES>(r)
        } else {
            self.geodetic_closed_form::<ANGLES>(r)
        }
    }

    /// Whether [`Ellipsoid::geodetic_by_iteration`] converts `r` (ECEF, m): an oblate
    /// ellipsoid of flattening up to [`ITERATION_MAX_FLATTENING`], a distance from the centre
    /// within [`ITERATION_RADII`] (in units of a) and from the axis above
    /// [`ITERATION_MIN_AXIS_DISTANCE`] a (false for NaN). The domain its tests sweep.
    #[inline]
    fn iterates_at(&self, r: &Vector3<f64>) -> bool {
        let p2 = r.x * r.x + r.y * r.y;
        let r2 = p2 + r.z * r.z;
        let a2 = self.a * self.a;
        let [inner, outer] = ITERATION_RADII;
        self.f > 0.0
            && self.f <= ITERATION_MAX_FLATTENING
            && p2 > ITERATION_MIN_AXIS_DISTANCE * ITERATION_MIN_AXIS_DISTANCE * a2
            && r2 >= inner * inner * a2
            && r2 <= outer * outer * a2
    }

    /// Whether one Halley step from T0 is at round-off at `r` (ECEF, m) within
    /// [`Ellipsoid::iterates_at`]: a flattening up to [`HALLEY_ONLY_MAX_FLATTENING`] and
    /// `(p / a)^2 + (z / b)^2` within `(1 +- HALLEY_ONLY_SHELL)^2`, compared as
    /// `(1 - f)^2 p^2 + z^2` against `b^2 (1 +- δ)^2` (no division).
    #[inline]
    fn halley_suffices_at(&self, r: &Vector3<f64>) -> bool {
        let ec = 1.0 - self.f;
        let q = ec * ec * (r.x * r.x + r.y * r.y) + r.z * r.z;
        let b = self.a * ec;
        let (inner, outer) = (b * (1.0 - HALLEY_ONLY_SHELL), b * (1.0 + HALLEY_ONLY_SHELL));
        self.f <= HALLEY_ONLY_MAX_FLATTENING && q >= inner * inner && q <= outer * outer
    }

    /// [`Ellipsoid::geodetic_and_trig`] where [`Ellipsoid::iterates_at`] holds: the latitude
    /// equation solved for the tangent T of the parametric latitude,
    /// `g(T) = P T - (1 - f) Z - e^2 T / sqrt(1 + T^2) = 0` (P = p / a, Z = |z| / a), by one
    /// Halley step from T0 = Z / ((1 - f) P) (exact on the surface) in Fukushima's (2006)
    /// division-free form, then one Newton step, T kept as a ratio S / C throughout: a chain
    /// of four square roots and one division (Vermeille's has five roots, a cube root and
    /// five divisions). One Halley step alone is at round-off only within some 50 km of the
    /// surface on the Earth's flattening (1e-15 at 100 km, 4e-13 at 1000 km; 10 km at
    /// f = 0.01), so the Newton step after it is left out only within
    /// [`Ellipsoid::halley_suffices_at`]'s shell (three square roots on the chain there);
    /// elsewhere it brings the latitude's sine and cosine to within 4e-16 of those of the
    /// exact latitude from 0.85 a to 32 a (tests; measured 3.3e-16 on both paths), the
    /// height within 4 eps |r| as the closed form's.
    #[inline]
    fn geodetic_by_iteration<const ANGLES: bool>(
        &self,
        r: &Vector3<f64>,
    ) -> (Geodetic, Option<(f64, f64)>, f64) {
        let e2 = self.e2();
        let ec = 1.0 - self.f;
        let p = (r.x * r.x + r.y * r.y).sqrt();
        let z_abs = r.z.abs();
        let inv_a = 1.0 / self.a;
        let big_p = p * inv_a;
        // Halley: g, g' and g'' at T0 = S0 / C0 with S0 = Z, C0 = (1 - f) P, where
        // P S0 - (1 - f) Z C0 = e^2 P Z.
        let s0 = z_abs * inv_a;
        let c0 = ec * big_p;
        let a0 = (s0 * s0 + c0 * c0).sqrt();
        let a0_cubed = a0 * a0 * a0;
        let d0 = ec * s0 * a0_cubed + e2 * s0 * s0 * s0;
        let f0 = big_p * a0_cubed - e2 * c0 * c0 * c0;
        let b0 = 1.5 * e2 * e2 * s0 * s0 * c0 * c0 * big_p * (a0 - ec);
        let s1 = d0 * f0 - b0 * s0;
        let c1 = f0 * f0 - b0 * c0;
        // tan(latitude) = T / (1 - f) = s2 / c2.
        let (s2, c2) = if self.halley_suffices_at(r) {
            (s1, ec * c1)
        } else {
            // Newton: T - g / g' = (S G' - G A^2) / (C G') with G = g C A, G' = g' A^3.
            let a1_squared = s1 * s1 + c1 * c1;
            let a1 = a1_squared.sqrt();
            let g = (big_p * s1 - ec * s0 * c1) * a1 - e2 * s1 * c1;
            let g_prime = big_p * a1_squared * a1 - e2 * c1 * c1 * c1;
            (s1 * g_prime - g * a1_squared, ec * c1 * g_prime)
        };
        let norm = (s2 * s2 + c2 * c2).sqrt();
        let inv_norm = 1.0 / norm;
        let (sin_lat, cos_lat) = (s2 * inv_norm, c2 * inv_norm);
        // h = p cos + |z| sin - a sqrt(1 - e^2 sin^2), the root over norm^2.
        let w = (c2 * c2 + ec * ec * s2 * s2).sqrt();
        let height = (p * c2 + z_abs * s2 - self.a * w) * inv_norm;
        let sin_lat = if r.z < 0.0 { -sin_lat } else { sin_lat };
        let latitude = if ANGLES {
            sin_lat.atan2(cos_lat)
        } else {
            f64::NAN
        };
        let longitude = if ANGLES { r.y.atan2(r.x) } else { f64::NAN };
        (
            Geodetic {
                latitude,
                longitude,
                height,
            },
            Some((sin_lat, cos_lat)),
            hypot(r.x, r.y),
        )
    }

    /// [`Ellipsoid::geodetic_and_trig`] by Vermeille's closed form (everywhere).
    #[inline]
    fn geodetic_closed_form<const ANGLES: bool>(
        &self,
        r: &Vector3<f64>,
    ) -> (Geodetic, Option<(f64, f64)>, f64) {
        let (x, y, z) = (r.x, r.y, r.z);
        let p = hypot(x, y);
        let longitude = if ANGLES { y.atan2(x) } else { f64::NAN };
        // The distance from the centre only where it is used: beyond 2a/epsilon (never
        // within `p + |z|` of it or less) and on spheres.
        let dist = || p.hypot(z);
        let e2 = self.e2();
        let e4 = e2 * e2;
        let e2m = (1.0 - self.f) * (1.0 - self.f);
        let max_radius = 2.0 * self.a / f64::EPSILON;

        let (latitude, height);
        let mut lat_trig = None;
        if p + z.abs() > max_radius && dist() > max_radius {
            latitude = (0.5 * z).atan2((0.5 * x).hypot(0.5 * y));
            height = dist();
        } else if e4 == 0.0 {
            let dist = dist();
            height = dist - self.a;
            if dist > 0.0 && dist.is_finite() {
                // On a sphere the normal is the position's direction.
                lat_trig = Some((z / dist, p / dist));
                latitude = if ANGLES { z.atan2(p) } else { f64::NAN };
            } else {
                latitude = if dist == 0.0 { FRAC_PI_2 } else { z.atan2(p) };
            }
        } else {
            // Vermeille's p, q, r; S = r^3 s; T = r t; u, v, w, k as in his paper. His p from
            // x and y, not from hypot(x, y): the chain of square roots and divisions below
            // does not wait for the hypot.
            let mut pp = (x / self.a).powi(2) + (y / self.a).powi(2);
            let mut qq = e2m * (z / self.a).powi(2);
            let rr = (pp + qq - e4) / 6.0;
            if self.f < 0.0 {
                std::mem::swap(&mut pp, &mut qq);
            }
            if !(e4 * qq == 0.0 && rr <= 0.0) {
                let s = e4 * pp * qq / 4.0;
                let r2 = rr * rr;
                let r3 = rr * r2;
                let disc = s * (2.0 * r3 + s);
                let mut u = rr;
                if disc >= 0.0 {
                    let mut t3 = s + r3;
                    t3 += if t3 < 0.0 { -disc.sqrt() } else { disc.sqrt() };
                    let t = cbrt(t3);
                    u += t + if t != 0.0 { r2 / t } else { 0.0 };
                } else {
                    let ang = (-disc).sqrt().atan2(-(s + r3));
                    u += 2.0 * rr * (ang / 3.0).cos();
                }
                let v = (u * u + e4 * qq).sqrt();
                let uv = if u < 0.0 { e4 * qq / (v - u) } else { u + v };
                let w = (e2.abs() * (uv - qq) / (2.0 * v)).max(0.0);
                let k = uv / ((uv + w * w).sqrt() + w);
                let (k1, k2) = if self.f >= 0.0 {
                    (k, k + e2)
                } else {
                    (k - e2, k)
                };
                // The normal's direction (p / k2, z / k1) scaled by k1 k2 > 0: no divisions.
                let (off_axis, along_axis) = (k1 * p, k2 * z);
                let normal = (off_axis * off_axis + along_axis * along_axis).sqrt();
                height = (k1 - e2m) * normal / (k1 * k2);
                if normal > 0.0 && normal.is_finite() {
                    lat_trig = Some((along_axis / normal, off_axis / normal));
                }
                latitude = if ANGLES || lat_trig.is_none() {
                    along_axis.atan2(off_axis)
                } else {
                    f64::NAN
                };
            } else {
                // On the equatorial plane inside the evolute (oblate), or on the axis (prolate).
                let zz = (if self.f >= 0.0 { e4 - pp } else { pp } / e2m).sqrt();
                let xx = if self.f < 0.0 { e4 - pp } else { pp }.sqrt();
                latitude = if z < 0.0 { -zz } else { zz }.atan2(xx);
                height = -self.a * if self.f >= 0.0 { e2m } else { 1.0 } * zz.hypot(xx) / e2.abs();
            }
        }
        (
            Geodetic {
                latitude,
                longitude,
                height,
            },
            lat_trig,
            p,
        )
    }
}

/// Cube root of `x` (any unit), within 0.667 ulp (not correctly rounded, unlike `f64::cbrt`
/// of this toolchain, which is several times slower): FreeBSD's `s_cbrt.c` (Sun Microsystems
/// 1993, Bruce D. Evans; also musl's): an estimate from the exponent bits, a polynomial to 23
/// bits, rounding to 22 bits and one Newton step in double precision. NaN, infinities, zeros
/// and subnormals as `f64::cbrt`.
#[allow(clippy::excessive_precision)] // the polynomial's digits as published in s_cbrt.c
fn cbrt(x: f64) -> f64 {
    const B1: u32 = 715_094_163;
    const B2: u32 = 696_219_795;
    const P0: f64 = 1.875_951_824_271_770_096_43;
    const P1: f64 = -1.884_979_795_433_771_698_75;
    const P2: f64 = 1.621_429_720_105_354_466_140;
    const P3: f64 = -0.758_397_934_778_766_047_437;
    const P4: f64 = 0.145_996_192_886_612_446_982;

    let bits = x.to_bits();
    let mut hx = (bits >> 32) as u32 & 0x7fff_ffff;
    if hx >= 0x7ff0_0000 {
        return x + x;
    }
    if hx < 0x0010_0000 {
        hx = ((x * f64::from_bits(0x4350_0000_0000_0000)).to_bits() >> 32) as u32 & 0x7fff_ffff;
        if hx == 0 {
            return x;
        }
        hx = hx / 3 + B2;
    } else {
        hx = hx / 3 + B1;
    }
    let mut t = f64::from_bits((bits & (1 << 63)) | (u64::from(hx) << 32));
    let r = (t * t) * (t / x);
    t *= (P0 + r * (P1 + r * P2)) + ((r * r) * r) * (P3 + r * P4);
    t = f64::from_bits((t.to_bits() + 0x8000_0000) & 0xffff_ffff_c000_0000);
    let s = t * t;
    let r = x / s;
    let w = t + t;
    let r = (r - t) / (w + r);
    t + t * r
}

/// `x.hypot(y)` (any unit) inline, for the distance from the axis: where both magnitudes lie
/// within [2^-459, 2^511] and the smaller exceeds 2^-54 of the larger, sqrt(x^2 + y^2)
/// corrected by one step without fused multiply-adds (Borges 2019, "An improved algorithm for
/// hypot(a, b)", the algorithm glibc's `hypot` uses in that range: bit for bit its result on
/// this platform, tested within 1 ulp of `f64::hypot`), elsewhere `f64::hypot` itself.
#[inline]
fn hypot(x: f64, y: f64) -> f64 {
    const TINY: f64 = f64::from_bits(0x2340_0000_0000_0000);
    const LARGE: f64 = f64::from_bits(0x5fe0_0000_0000_0000);
    const EPS: f64 = f64::from_bits(0x3c90_0000_0000_0000);
    let (x, y) = (x.abs(), y.abs());
    let (ax, ay) = if x < y { (y, x) } else { (x, y) };
    // Also false for a NaN.
    if !(ay >= TINY && ax <= LARGE && ay > ax * EPS) {
        return x.hypot(y);
    }
    let h = (ax * ax + ay * ay).sqrt();
    let (t1, t2) = if h <= 2.0 * ay {
        let delta = h - ay;
        (ax * (2.0 * delta - ax), (delta - 2.0 * (ax - ay)) * delta)
    } else {
        let delta = h - ax;
        (
            2.0 * delta * (ax - 2.0 * ay),
            (4.0 * delta - ay) * ay + delta * delta,
        )
    };
    h - (t1 + t2) / (2.0 * h)
}

/// Geocentric latitude (rad) of an ECEF position (m): the angle of the position vector with the
/// equatorial plane.
pub fn geocentric_latitude(r_ecef: &Vector3<f64>) -> f64 {
    r_ecef.z.atan2(r_ecef.x.hypot(r_ecef.y))
}

/// Rotation from ECEF to the local North-East-Down axes at latitude `lat` and longitude `lon`
/// (rad): rows are the N, E, D unit vectors in ECEF, so `v_ned = C * v_ecef`.
///
/// With the geodetic latitude this is geodetic NED (D along the inward ellipsoid normal).
pub fn dcm_ned_from_ecef(lat: f64, lon: f64) -> Matrix3<f64> {
    let (sl, cl) = lat.sin_cos();
    let (so, co) = lon.sin_cos();
    Matrix3::from_rows(&[
        RowVector3::new(-sl * co, -sl * so, cl),
        RowVector3::new(-so, co, 0.0),
        RowVector3::new(-cl * co, -cl * so, -sl),
    ])
}

/// Rotation from ECEF to the geocentric local vertical F_V at ECEF position `r_ecef` (m): X north,
/// Y east, Z towards the Earth's centre; `v_fv = C * v_ecef`. On the Z axis the longitude is
/// taken as 0.
pub fn dcm_ned_from_ecef_geocentric(r_ecef: &Vector3<f64>) -> Matrix3<f64> {
    dcm_ned_from_ecef(geocentric_latitude(r_ecef), r_ecef.y.atan2(r_ecef.x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    const WGS84: Ellipsoid = Ellipsoid::WGS84;

    #[test]
    fn hypot_is_within_an_ulp_of_the_librarys() {
        // Positions' components (up to 1e9 m, the smaller down to 1e-12 of the larger) and
        // arbitrary bit patterns (every magnitude, both kernels' branches, the fallbacks), from
        // a fixed xorshift sequence. Within 1 ulp is the guarantee across platforms; on glibc,
        // whose hypot is this algorithm in its range, every result is the same bit for bit.
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let unit = |bits: u64| (bits >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let mut pairs = vec![
            (0.0, 0.0),
            (-0.0, 3.0),
            (f64::INFINITY, f64::NAN),
            (f64::NAN, 1.0),
            (f64::MAX, f64::MAX),
            (f64::MIN_POSITIVE, 5e-324),
            (3.0, 4.0),
        ];
        for _ in 0..200_000 {
            let x = unit(next()) * 2e9;
            let y = unit(next()) * 2e9 * 10f64.powf(-12.0 * unit(next()).abs() * 2.0);
            pairs.push((x, y));
            pairs.push((f64::from_bits(next()), f64::from_bits(next())));
        }
        let (mut same, mut total) = (0, 0);
        for (x, y) in pairs {
            let (got, want) = (hypot(x, y), x.hypot(y));
            if want.is_nan() {
                assert!(got.is_nan(), "hypot({x:e}, {y:e}) = {got:e}, not NaN");
                continue;
            }
            total += 1;
            let ulps = (got.to_bits() as i64 - want.to_bits() as i64).abs();
            assert!(ulps <= 1, "hypot({x:e}, {y:e}) = {got:e}, library {want:e}");
            same += usize::from(ulps == 0);
        }
        eprintln!("hypot: {same} of {total} bit for bit the library's");
        // (sqrt(x^2 + y^2) alone is within 1 ulp too, but not bit for bit.)
        if cfg!(all(
            target_os = "linux",
            target_env = "gnu",
            target_arch = "x86_64"
        )) {
            assert_eq!(same, total, "glibc's hypot is the same algorithm");
        }
    }

    fn latitudes_deg() -> Vec<f64> {
        let mut lats: Vec<f64> = (-18..=18).map(|i| 5.0 * i as f64).collect();
        lats.extend([
            -89.999_999,
            -89.9,
            -0.001,
            1e-9,
            0.1,
            45.0 + 1e-7,
            89.0,
            89.999,
            89.999_999_9,
        ]);
        lats
    }

    const HEIGHTS_M: [f64; 14] = [
        -6.3e6, -5.0e6, -1.0e6, -1.0e4, -500.0, -1e-3, 0.0, 1e-3, 1.0e3, 4.0e5, 3.6e6, 3.6e7,
        3.5786e7, 1.0e8,
    ];

    #[test]
    fn round_trip_geodetic_ecef_geodetic() {
        let mut worst_lat = 0.0_f64;
        let mut worst_h = 0.0_f64;
        for ellipsoid in [
            WGS84,
            Ellipsoid {
                a: 6.4e6,
                f: 1.0 / 30.0,
            },
        ] {
            for lat_deg in latitudes_deg() {
                for lon_deg in [-180.0, -135.0, -1e-6, 0.0, 37.5, 90.0, 179.9] {
                    let lat = lat_deg.to_radians();
                    let lon = f64::to_radians(lon_deg);
                    // Below -N (1 - e^2) the inward normal has crossed the equatorial plane and
                    // the mirror foot point is nearer, so another (lat, h) is the right answer.
                    let deepest = -ellipsoid.prime_vertical_radius(lat) * (1.0 - ellipsoid.e2());
                    for h in HEIGHTS_M.into_iter().filter(|&h| h > deepest + 2.0e4) {
                        let r = ellipsoid.geodetic_to_ecef(lat, lon, h);
                        let g = ellipsoid.ecef_to_geodetic(&r);
                        let dlat = (g.latitude - lat).abs();
                        let dh = (g.height - h).abs();
                        worst_lat = worst_lat.max(dlat);
                        worst_h = worst_h.max(dh);
                        assert!(dlat < 1e-11, "lat {lat_deg} h {h}: dlat {dlat:e}");
                        assert!(dh < 1e-3, "lat {lat_deg} h {h}: dh {dh:e}");
                        if lat_deg.abs() < 90.0 {
                            let dlon = (g.longitude - lon).abs();
                            let dlon = dlon.min(2.0 * PI - dlon);
                            assert!(dlon < 1e-12, "lon {lon_deg}: {dlon:e}");
                        }
                    }
                }
            }
        }
        println!("round trip: worst |dlat| = {worst_lat:e} rad, worst |dh| = {worst_h:e} m");
    }

    /// Round trip geodetic -> ECEF -> geodetic on WGS-84 from -10 km to 40000 km, every 0.05
    /// deg of latitude with the poles and the equator: the ECEF position itself is only known
    /// to an ulp of |r| (1e-9 m at the surface, 7e-9 m at 40000 km), so the height is within
    /// 4 eps |r| (measured 3.3 eps |r|, the same as the conversion's sin_cos version) and the
    /// latitude within 1e-15 rad (measured 3.3e-16); the NED rotation of the conversion's
    /// ratios is within 4e-16 of `dcm_ned_from_ecef` of the angles (measured 3.3e-16).
    #[test]
    fn round_trip_is_at_round_off_from_minus_10_km_to_40000_km() {
        let e = WGS84;
        let mut heights: Vec<f64> = vec![-1.0e4, -1.0, -1e-3, 0.0, 1e-3, 1.0, 4.0e5, 3.5786e7];
        heights.extend((0..=40).map(|i| -1.0e4 + (4.0e7 + 1.0e4) * (i as f64 / 40.0).powi(3)));
        let mut lats_deg: Vec<f64> = (0..=3600).map(|i| -90.0 + 0.05 * i as f64).collect();
        lats_deg.extend([-89.999_999_9, 89.999_999_9, 1e-9, -1e-9, 1e-300]);
        let (mut worst_lat, mut worst_h, mut worst_c) = (0.0_f64, 0.0_f64, 0.0_f64);
        for &lat_deg in &lats_deg {
            for lon_deg in [-180.0_f64, -97.3, 0.0, 37.5, 179.9] {
                for &h in &heights {
                    let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
                    let r = e.geodetic_to_ecef(lat, lon, h);
                    let (g, c) = e.ecef_to_geodetic_ned(&r);
                    assert_eq!(g, e.ecef_to_geodetic(&r));
                    let dh = (g.height - h).abs() / (f64::EPSILON * r.norm());
                    let dlat = (g.latitude - lat).abs();
                    let dc = (c - dcm_ned_from_ecef(g.latitude, g.longitude)).amax();
                    assert!(dh < 4.0, "lat {lat_deg} h {h}: dh {dh} eps |r|");
                    assert!(dlat < 1e-15, "lat {lat_deg} h {h}: dlat {dlat:e}");
                    assert!(dc < 4e-16, "lat {lat_deg} lon {lon_deg} h {h}: dC {dc:e}");
                    worst_h = worst_h.max(dh);
                    worst_lat = worst_lat.max(dlat);
                    worst_c = worst_c.max(dc);
                }
            }
        }
        println!("worst dh {worst_h:.2} eps |r|, dlat {worst_lat:e} rad, dC {worst_c:e}");
    }

    /// The iteration (Halley, then Newton outside the Halley-only shell) over its whole
    /// domain, on WGS-84, on an ellipsoid at the Halley-only flattening bound and on a
    /// flatter one at the iteration's (Newton everywhere): round trips from geodetic
    /// coordinates whose ECEF positions lie from 0.85 a to 32 a (-900 km to 1.9e8 m; -850 km
    /// for the other two), every 0.1 deg of latitude with the poles, 1e-7 deg from them
    /// (p = 1 cm) and the equator.
    /// Bounds as the closed form's round trip above: height within 4 eps |r| (the position is
    /// known to an ulp of |r|; measured 3.3 eps |r|), latitude within 1e-15 rad, the NED
    /// rotation within 4e-16 of the angles' (measured 3.3e-16); the latitude's sine and
    /// cosine within 4e-16 of sin_cos of the latitude (measured 3.3e-16, the closed form's
    /// 2.2e-16 on WGS-84), the heights of both forms within 6 eps |r| of each other (each
    /// within 4 of the truth; measured 3.0 apart).
    #[test]
    fn iteration_is_at_round_off_over_its_domain() {
        for (e, deepest) in [
            (WGS84, -9.0e5),
            (
                Ellipsoid {
                    a: 6.4e6,
                    f: HALLEY_ONLY_MAX_FLATTENING,
                },
                -8.5e5,
            ),
            (
                Ellipsoid {
                    a: 6.4e6,
                    f: ITERATION_MAX_FLATTENING,
                },
                -8.5e5,
            ),
        ] {
            let mut heights: Vec<f64> = vec![deepest, -1.0e4, -1e-3, 0.0, 1e-3, 4.0e5, 1.9e8];
            heights
                .extend((0..=36).map(|i| deepest + (1.9e8 - deepest) * (i as f64 / 36.0).powi(3)));
            // Every 2 km across the Halley-only shell (32 km) and to 60 km on either side,
            // where one Halley step alone reaches 4.4e-16 (a shell of 0.0095 fails here).
            heights.extend((-30..=30).map(|i| 2.0e3 * f64::from(i)));
            let mut lats_deg: Vec<f64> = (0..=1800).map(|i| -90.0 + 0.1 * i as f64).collect();
            lats_deg.extend([-89.999_999_9, 89.999_999_9, 1e-9, -1e-9]);
            let (mut worst_h, mut worst_lat, mut worst_c, mut worst_trig, mut worst_dh) =
                (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
            let mut worst_trig_cf = 0.0_f64;
            for &lat_deg in &lats_deg {
                for lon_deg in [-180.0_f64, 0.0, 37.5] {
                    for &h in &heights {
                        let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
                        let r = e.geodetic_to_ecef(lat, lon, h);
                        if lat_deg.abs() < 90.0 {
                            assert!(e.iterates_at(&r), "lat {lat_deg} h {h}: outside the domain");
                        }
                        let (g, c) = e.ecef_to_geodetic_ned(&r);
                        let eps_r = f64::EPSILON * r.norm();
                        let dh = (g.height - h).abs() / eps_r;
                        let dlat = (g.latitude - lat).abs();
                        let dc = (c - dcm_ned_from_ecef(g.latitude, g.longitude)).amax();
                        assert!(dh < 4.0, "lat {lat_deg} h {h}: dh {dh} eps |r|");
                        assert!(dlat < 1e-15, "lat {lat_deg} h {h}: dlat {dlat:e}");
                        assert!(dc < 4e-16, "lat {lat_deg} lon {lon_deg} h {h}: dC {dc:e}");
                        let (it, it_trig, _) = e.geodetic_by_iteration::<true>(&r);
                        let (cf, cf_trig, _) = e.geodetic_closed_form::<true>(&r);
                        let truth = lat.sin_cos();
                        let off = |t: Option<(f64, f64)>| {
                            let (s, c) = t.unwrap();
                            (s - truth.0).abs().max((c - truth.1).abs())
                        };
                        let (dtrig, dtrig_cf) = (off(it_trig), off(cf_trig));
                        let dh_forms = (it.height - cf.height).abs() / eps_r;
                        assert!(dtrig < 4e-16, "lat {lat_deg} h {h}: trig {dtrig:e}");
                        assert!(dh_forms < 6.0, "lat {lat_deg} h {h}: {dh_forms} eps |r|");
                        worst_trig_cf = worst_trig_cf.max(dtrig_cf);
                        worst_h = worst_h.max(dh);
                        worst_lat = worst_lat.max(dlat);
                        worst_c = worst_c.max(dc);
                        worst_trig = worst_trig.max(dtrig);
                        worst_dh = worst_dh.max(dh_forms);
                    }
                }
            }
            println!(
                "f {}: worst dh {worst_h:.2} eps |r|, dlat {worst_lat:e} rad, dC {worst_c:e}; \
                 sine and cosine {worst_trig:e} from sin_cos of the latitude (the closed \
                 form's {worst_trig_cf:e}); heights {worst_dh:.2} eps |r| apart",
                e.f
            );
        }
    }

    /// The Halley-only shell: heights within about δ a = 31.9 km of the WGS-84 surface at
    /// every latitude; not beyond 33 km, not for ellipsoids flatter than its bound.
    #[test]
    fn halley_only_shell_bounds() {
        let e = WGS84;
        let flatter = Ellipsoid {
            a: e.a,
            f: 1.01 * HALLEY_ONLY_MAX_FLATTENING,
        };
        for lat_deg in [0.0_f64, 30.0, 45.0, 60.0, 89.0, -89.999_999_9] {
            let at = |h: f64| e.geodetic_to_ecef(lat_deg.to_radians(), 0.4, h);
            for h in [-31.0e3, -1.0e3, 0.0, 1.0e3, 31.0e3] {
                assert!(e.halley_suffices_at(&at(h)), "lat {lat_deg} h {h}");
                assert!(!flatter.halley_suffices_at(&at(h)), "lat {lat_deg} h {h}");
            }
            for h in [-33.0e3, 33.0e3, 1.0e5] {
                assert!(!e.halley_suffices_at(&at(h)), "lat {lat_deg} h {h}");
            }
        }
    }

    /// The iteration's domain: not for NaN, spheres, flatter ellipsoids, near the axis, or
    /// beyond its radii, where the closed form converts.
    #[test]
    fn iteration_domain_bounds() {
        let e = WGS84;
        let at = |x: f64, y: f64, z: f64| e.iterates_at(&Vector3::new(x, y, z));
        assert!(at(e.a, 0.0, 0.0));
        assert!(at(0.0, 0.0 + 1e-8 * e.a, e.b()));
        assert!(!at(0.0, 1e-10 * e.a, e.b()));
        assert!(!at(0.0, 0.0, e.b()));
        assert!(!at(0.84 * e.a, 0.0, 0.0));
        assert!(at(0.86 * e.a, 0.0, 0.0));
        assert!(at(31.9 * e.a, 0.0, 0.0));
        assert!(!at(32.1 * e.a, 0.0, 0.0));
        assert!(!at(f64::NAN, 0.0, e.b()));
        let r = Vector3::new(e.a, 0.0, 1.0e5);
        assert!(!Ellipsoid::sphere(e.a).iterates_at(&r));
        let flatter = Ellipsoid {
            a: e.a,
            f: 1.01 * ITERATION_MAX_FLATTENING,
        };
        assert!(!flatter.iterates_at(&r));
    }

    /// The NED rotation on the axis (cos of the latitude exactly 0 there, where sin_cos of the
    /// angle gives 6e-17) and at the centre.
    #[test]
    fn ned_rotation_on_the_axis() {
        for r in [
            Vector3::new(0.0, 0.0, 7.0e6),
            Vector3::new(0.0, 0.0, -7.0e6),
            Vector3::zeros(),
        ] {
            let (g, c) = WGS84.ecef_to_geodetic_ned(&r);
            let c_of_angles = dcm_ned_from_ecef(g.latitude, g.longitude);
            assert!(
                (c - c_of_angles).amax() < 4e-16,
                "{r:?}: {c} vs {c_of_angles}"
            );
        }
    }

    /// The FreeBSD cube root is within 0.667 ulp of the exact root, so within 1 ulp of the
    /// correctly rounded `f64::cbrt`, over 1e-320 to 1e300 of both signs; special values as
    /// `f64::cbrt`.
    #[test]
    fn cbrt_is_within_an_ulp() {
        let mut x = 1e-320_f64;
        while x < 1e300 {
            for v in [x, -x, x * 1.234_567, -x * 7.654_321] {
                let (got, want) = (cbrt(v), v.cbrt());
                let ulp = f64::from_bits(want.abs().to_bits() + 1) - want.abs();
                assert!(
                    (got - want).abs() <= ulp,
                    "cbrt({v:e}) = {got:e}, not {want:e}"
                );
            }
            x *= 1.001_7;
        }
        for v in [0.0, -0.0, 1.0, -8.0, 27.0, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(cbrt(v).to_bits(), v.cbrt().to_bits(), "cbrt({v})");
        }
        assert!(cbrt(f64::NAN).is_nan());
    }

    #[test]
    fn ecef_round_trip_and_nearest_point_near_centre() {
        let mut worst = 0.0_f64;
        for (e, i) in [WGS84, Ellipsoid { a: 6.0e6, f: -0.05 }]
            .into_iter()
            .flat_map(|e| (-20_i32..=20).map(move |i| (e, i)))
        {
            for j in 0..=20 {
                let p = 4.0e3 * j as f64 * j as f64;
                let z = 2.0e3 * i as f64 * i.abs() as f64;
                let r = Vector3::new(p * 0.6, p * 0.8, z);
                let g = e.ecef_to_geodetic(&r);
                let back = e.geodetic_to_ecef(g.latitude, g.longitude, g.height);
                worst = worst.max((back - r).norm());
                assert!((back - r).norm() < 1e-6, "r = {r:?}: back {back:?}");
                // No surface point is nearer than the foot point.
                let dist = -g.height;
                let nearest = (0..=20_000)
                    .map(|k| {
                        let t = -FRAC_PI_2 + PI * k as f64 / 20_000.0;
                        (e.a * t.cos() - p).hypot(e.b() * t.sin() - z)
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!(dist <= nearest + 1e-6, "r = {r:?}: {dist} vs {nearest}");
                assert!(dist >= nearest - 1.0, "r = {r:?}: {dist} vs {nearest}");
            }
        }
        println!("near-centre ECEF round trip: worst {worst:e} m");
    }

    #[test]
    fn centre_and_axis_points() {
        let e = WGS84;
        let g = e.ecef_to_geodetic(&Vector3::zeros());
        assert_eq!(g.latitude, FRAC_PI_2);
        assert!((g.height + e.b()).abs() < 1e-6);
        let g = e.ecef_to_geodetic(&Vector3::new(0.0, 0.0, -e.b() - 100.0));
        assert_eq!(g.latitude, -FRAC_PI_2);
        assert!((g.height - 100.0).abs() < 1e-8);
        assert_eq!(g.longitude, 0.0);
        let g = e.ecef_to_geodetic(&Vector3::new(1.0e4, 0.0, 0.0));
        let expected_height = -e.prime_vertical_radius(g.latitude) * (1.0 - e.e2());
        assert!(
            g.latitude > 0.0 && (g.height - expected_height).abs() < 1e-6,
            "{g:?}"
        );
        let back = e.geodetic_to_ecef(g.latitude, g.longitude, g.height);
        assert!((back - Vector3::new(1.0e4, 0.0, 0.0)).norm() < 1e-6);
    }

    #[test]
    fn known_values_wgs84() {
        let e = WGS84;
        let g = e.ecef_to_geodetic(&Vector3::new(e.a, 0.0, 0.0));
        assert_eq!((g.latitude, g.longitude), (0.0, 0.0));
        assert!(g.height.abs() < 1e-9);
        assert!((e.b() - 6_356_752.314_245).abs() < 1e-6);
        assert!((e.e2() - 6.694_379_990_14e-3).abs() < 1e-14);
        let lat = 45f64.to_radians();
        let r = e.geodetic_to_ecef(lat, 0.0, 0.0);
        let diff_deg = (lat - geocentric_latitude(&r)).to_degrees();
        assert!((diff_deg - 0.1924).abs() < 1e-4, "{diff_deg}");
        assert!((e.prime_vertical_radius(0.0) - e.a).abs() < 1e-9);
        assert!((e.meridian_radius(0.0) - e.a * (1.0 - e.e2())).abs() < 1e-6);
        let polar = e.a * e.a / e.b();
        assert!((e.meridian_radius(FRAC_PI_2) - polar).abs() < 1e-6);
        assert!((e.prime_vertical_radius(FRAC_PI_2) - polar).abs() < 1e-6);
    }

    #[test]
    fn radii_match_the_curvature_of_the_meridian() {
        let e = WGS84;
        for lat_deg in [0.0_f64, 20.0, 45.0, 70.0, 89.0] {
            let lat = lat_deg.to_radians();
            let d = 1e-5;
            let arc = (e.geodetic_to_ecef(lat + d, 0.0, 0.0)
                - e.geodetic_to_ecef(lat - d, 0.0, 0.0))
            .norm();
            let m = e.meridian_radius(lat);
            assert!((arc / (2.0 * d) - m).abs() / m < 1e-9, "lat {lat_deg}");
            let horizontal = e.geodetic_to_ecef(lat, 0.0, 0.0).x;
            let n = e.prime_vertical_radius(lat);
            assert!((horizontal - n * lat.cos()).abs() < 1e-6);
        }
    }

    #[test]
    fn sphere_is_exact() {
        let radius = 6_371_000.0;
        let s = Ellipsoid::sphere(radius);
        assert_eq!(s.e2(), 0.0);
        assert_eq!(s.b(), radius);
        for lat_deg in latitudes_deg() {
            let lat = lat_deg.to_radians();
            assert_eq!(s.prime_vertical_radius(lat), radius);
            assert_eq!(s.meridian_radius(lat), radius);
            for h in HEIGHTS_M {
                let r = s.geodetic_to_ecef(lat, 0.3, h);
                assert_eq!(r.z, (radius + h) * lat.sin());
                let g = s.ecef_to_geodetic(&r);
                assert_eq!(g.latitude, geocentric_latitude(&r));
                assert_eq!(g.height, r.x.hypot(r.y).hypot(r.z) - radius);
                assert_eq!(g.longitude, r.y.atan2(r.x));
                assert!((g.latitude - lat).abs() < 1e-15 * (1.0 + radius / (radius + h).abs()));
                // The NED rotation from the position's direction: the angles' to round-off
                // (measured 2.2e-16), and the same bits without forming the angles.
                let (same, c) = s.ecef_to_geodetic_ned(&r);
                assert_eq!(same, g);
                let dc = (c - dcm_ned_from_ecef(g.latitude, g.longitude)).amax();
                assert!(dc < 4e-16, "lat {lat_deg} h {h}: dC {dc:e}");
                assert_eq!(s.ecef_to_height_ned(&r), (g.height, c));
            }
        }
        let g = s.ecef_to_geodetic(&Vector3::zeros());
        assert_eq!((g.latitude, g.height), (FRAC_PI_2, -radius));
    }

    #[test]
    fn prolate_round_trip() {
        let e = Ellipsoid { a: 6.0e6, f: -0.05 };
        for lat_deg in latitudes_deg() {
            for h in [-5.0e5, 0.0, 1.0e3, 4.0e5, 3.6e7] {
                let lat = lat_deg.to_radians();
                let g = e.ecef_to_geodetic(&e.geodetic_to_ecef(lat, 1.0, h));
                assert!((g.latitude - lat).abs() < 1e-11, "lat {lat_deg} h {h}");
                assert!((g.height - h).abs() < 1e-3, "lat {lat_deg} h {h}");
            }
        }
    }

    fn assert_orthonormal(c: &Matrix3<f64>) {
        assert!((c * c.transpose() - Matrix3::identity()).abs().max() < 1e-15);
        assert!((c.determinant() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn geodetic_ned_dcm() {
        let e = WGS84;
        for lat_deg in latitudes_deg() {
            for lon_deg in [-170.0_f64, -30.0, 0.0, 60.0, 135.0] {
                let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
                let c = dcm_ned_from_ecef(lat, lon);
                assert_orthonormal(&c);
                // D is the inward normal: moving up by 1 m changes ECEF by -D.
                let up = e.geodetic_to_ecef(lat, lon, 1.0) - e.geodetic_to_ecef(lat, lon, 0.0);
                assert!((c * up - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-8);
                // N points towards increasing latitude, E towards increasing longitude.
                let north =
                    e.geodetic_to_ecef(lat + 1e-7, lon, 0.0) - e.geodetic_to_ecef(lat, lon, 0.0);
                let ned = c * north.normalize();
                assert!(ned.x > 0.999_999 && ned.y.abs() < 1e-6, "{ned:?}");
                if lat_deg.abs() < 89.0 {
                    let east = e.geodetic_to_ecef(lat, lon + 1e-7, 0.0)
                        - e.geodetic_to_ecef(lat, lon, 0.0);
                    let ned = c * east.normalize();
                    assert!(ned.y > 0.999_999 && ned.x.abs() < 1e-6, "{ned:?}");
                }
            }
        }
        let c = dcm_ned_from_ecef(0.0, 0.0);
        assert_eq!(
            c * Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, -1.0)
        );
        assert_eq!(c * Vector3::new(0.0, 0.0, 1.0), Vector3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn geocentric_dcm_points_down_to_the_centre() {
        let e = WGS84;
        for lat_deg in latitudes_deg() {
            for lon_deg in [-170.0_f64, 0.0, 60.0] {
                for h in [-1.0e4, 0.0, 4.0e5, 3.6e7] {
                    let r = e.geodetic_to_ecef(lat_deg.to_radians(), lon_deg.to_radians(), h);
                    let c = dcm_ned_from_ecef_geocentric(&r);
                    assert_orthonormal(&c);
                    let v = c * r;
                    assert!((v.z + r.norm()).abs() < 1e-8 * r.norm(), "{v:?}");
                    assert!(v.x.abs() < 1e-8 * r.norm() && v.y.abs() < 1e-8 * r.norm());
                    let delta = lat_deg.to_radians() - geocentric_latitude(&r);
                    let between = dcm_ned_from_ecef(lat_deg.to_radians(), lon_deg.to_radians())
                        * c.transpose();
                    // NED = R2(-delta) F_V: a rotation about the common east axis.
                    assert!((between[(1, 1)] - 1.0).abs() < 1e-12);
                    assert!((between[(0, 2)] - delta.sin()).abs() < 1e-12, "{between}");
                }
            }
        }
        let c = dcm_ned_from_ecef_geocentric(&Vector3::new(0.0, 0.0, 7.0e6));
        assert_orthonormal(&c);
        let down = c * Vector3::new(0.0, 0.0, 1.0);
        assert!(
            (down - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-15,
            "{down:?}"
        );
    }
}
