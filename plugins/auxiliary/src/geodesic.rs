//! The inverse geodesic problem on an ellipsoid of revolution: the distance and the forward
//! azimuths of the shortest path between two points given by geodetic latitude and longitude.
//!
//! Method: C. F. F. Karney, "Algorithms for geodesics", J. Geodesy 87 (2013) 43-55, through
//! the crate `geographiclib-rs` (a port of GeographicLib, pinned in Cargo.toml): series in the
//! third flattening to order 6 and Newton's method on the auxiliary sphere for the inverse
//! problem, which converges everywhere including nearly antipodal points (where Vincenty's
//! iteration fails). Errors are about 15 nm for the WGS-84 ellipsoid (Karney 2013). This
//! module only wraps it: radians instead of degrees, our ellipsoid constants (a, f) as
//! parameters, and the azimuths normalised to [0, 2 pi).
//!
//! Allocation-free: [`Geodesic`] is a small `Copy` value of precomputed series coefficients
//! and [`Geodesic::inverse`] works on the stack, so both may run in a model's `derivatives`.

use std::f64::consts::TAU;

use geographiclib_rs::{DirectGeodesic, InverseGeodesic};

/// Solution of the inverse problem from point 1 to point 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inverse {
    /// Length of the geodesic (shortest path on the ellipsoid surface), m.
    pub distance: f64,
    /// Forward azimuth at point 1, clockwise from north, rad, in [0, 2 pi).
    pub azimuth1: f64,
    /// Forward azimuth at point 2 (direction of travel on arrival), clockwise from north,
    /// rad, in [0, 2 pi).
    pub azimuth2: f64,
}

/// The geodesic machinery of one ellipsoid (semi-major axis `a`, flattening `f`).
#[derive(Debug, Clone, Copy)]
pub struct Geodesic {
    inner: geographiclib_rs::Geodesic,
}

/// Azimuth in degrees (any range) to radians in [0, 2 pi).
fn azimuth_rad(deg: f64) -> f64 {
    let r = deg.to_radians().rem_euclid(TAU);
    // rem_euclid may round up to exactly TAU for tiny negative inputs
    if r >= TAU {
        0.0
    } else {
        r
    }
}

impl Geodesic {
    /// The ellipsoid with semi-major axis `a` (m, finite and positive) and flattening `f`
    /// (finite, `-1 < f < 1`; Karney's series are meant for |f| <= 0.01, where they are
    /// accurate to round-off; larger |f| is accepted, less accurately). Returns `None` outside
    /// that domain.
    pub fn new(a: f64, f: f64) -> Option<Self> {
        if !(a.is_finite() && a > 0.0 && f.is_finite() && f.abs() < 1.0) {
            return None;
        }
        Some(Geodesic {
            inner: geographiclib_rs::Geodesic::new(a, f),
        })
    }

    /// Semi-major axis, m.
    pub fn a(&self) -> f64 {
        self.inner.a
    }

    /// Flattening.
    pub fn f(&self) -> f64 {
        self.inner.f
    }

    /// The inverse problem from (`lat1`, `lon1`) to (`lat2`, `lon2`) (geodetic latitude and
    /// longitude, rad; latitudes in [-pi/2, pi/2], longitudes any). Coincident points give
    /// distance 0 and GeographicLib's conventional azimuth (callers must not rely on it).
    pub fn inverse(&self, lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> Inverse {
        let (s12, azi1, azi2, _a12): (f64, f64, f64, f64) = self.inner.inverse(
            lat1.to_degrees(),
            lon1.to_degrees(),
            lat2.to_degrees(),
            lon2.to_degrees(),
        );
        Inverse {
            distance: s12,
            azimuth1: azimuth_rad(azi1),
            azimuth2: azimuth_rad(azi2),
        }
    }

    /// The direct problem: the point reached from (`lat1`, `lon1`) (rad) along the geodesic
    /// of initial azimuth `azimuth1` (rad, clockwise from north) after `distance` m; returns
    /// (latitude, longitude in (-pi, pi], forward azimuth in [0, 2 pi)), rad.
    pub fn direct(&self, lat1: f64, lon1: f64, azimuth1: f64, distance: f64) -> (f64, f64, f64) {
        let (lat2, lon2, azi2): (f64, f64, f64) = self.inner.direct(
            lat1.to_degrees(),
            lon1.to_degrees(),
            azimuth1.to_degrees(),
            distance,
        );
        (lat2.to_radians(), lon2.to_radians(), azimuth_rad(azi2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    const WGS84_A: f64 = 6_378_137.0;
    const WGS84_F: f64 = 1.0 / 298.257_223_563;

    fn wgs84() -> Geodesic {
        Geodesic::new(WGS84_A, WGS84_F).unwrap()
    }

    /// Smallest signed difference of two angles, rad.
    fn dang(a: f64, b: f64) -> f64 {
        let d = (a - b).rem_euclid(TAU);
        if d > PI {
            d - TAU
        } else {
            d
        }
    }

    /// GeographicLib's published test values: GeodSolve0 (JFK to CDG, from the GeographicLib
    /// test suite, given to 0.5 m and 0.5e-5 deg) and three lines of GeodTest.dat (exact to
    /// the printed digits).
    #[test]
    // the published digits, verbatim
    #[allow(clippy::excessive_precision)]
    fn published_geodesics() {
        let g = wgs84();
        let jfk_cdg = g.inverse(
            40.6f64.to_radians(),
            (-73.8f64).to_radians(),
            49.016_666_67f64.to_radians(),
            2.55f64.to_radians(),
        );
        eprintln!("JFK-CDG: {jfk_cdg:?}");
        assert!((jfk_cdg.distance - 5_853_226.0).abs() < 0.5);
        assert!((jfk_cdg.azimuth1.to_degrees() - 53.470_22).abs() < 0.5e-5);
        assert!((jfk_cdg.azimuth2.to_degrees() - 111.593_67).abs() < 0.5e-5);

        // (lat1, lon1, azi1, lat2, lon2, azi2, s12), deg and m, GeodTest.dat
        let lines: [[f64; 7]; 3] = [
            [
                35.60777,
                -139.44815,
                111.098_748_429_560_326,
                -11.17491,
                -69.95921,
                129.289_270_889_708_762,
                8_935_244.560_481_830_5,
            ],
            [
                55.52454,
                106.05087,
                22.020_059_880_982_801,
                77.03196,
                197.18234,
                109.112_041_110_671_519,
                4_105_086.171_392_440_6,
            ],
            [
                -21.97856,
                142.59065,
                -32.444_568_764_331_89,
                41.84138,
                98.56635,
                -41.843_599_514_404_66,
                8_394_328.894_657_671,
            ],
        ];
        let (mut ds, mut da) = (0.0f64, 0.0f64);
        for [lat1, lon1, azi1, lat2, lon2, azi2, s12] in lines {
            let r = g.inverse(
                lat1.to_radians(),
                lon1.to_radians(),
                lat2.to_radians(),
                lon2.to_radians(),
            );
            ds = ds.max((r.distance - s12).abs());
            da = da
                .max(dang(r.azimuth1, azi1.to_radians()).abs())
                .max(dang(r.azimuth2, azi2.to_radians()).abs());
        }
        eprintln!("GeodTest lines: distance {ds:e} m, azimuths {da:e} rad");
        assert!(ds < 1e-8 && da < 1e-13, "{ds:e} m, {da:e} rad");
    }

    /// The meridian arc from the equator, against an independent Gauss-Legendre quadrature
    /// of the meridian radius of curvature M(phi) = a (1 - e^2) / (1 - e^2 sin^2 phi)^1.5,
    /// and the quarter meridian against its textbook value 10 001 965.729 m.
    #[test]
    fn meridian_arc_matches_quadrature() {
        let g = wgs84();
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let m = |phi: f64| {
            let s = phi.sin();
            WGS84_A * (1.0 - e2) / (1.0 - e2 * s * s).powf(1.5)
        };
        // 5-point Gauss-Legendre on 400 panels, Kahan-summed
        let r = (10.0f64 / 7.0).sqrt();
        let x = [
            0.0,
            (5.0 - 2.0 * r).sqrt() / 3.0,
            -(5.0 - 2.0 * r).sqrt() / 3.0,
            (5.0 + 2.0 * r).sqrt() / 3.0,
            -(5.0 + 2.0 * r).sqrt() / 3.0,
        ];
        let s70 = 70.0f64.sqrt();
        let w = [
            128.0 / 225.0,
            (322.0 + 13.0 * s70) / 900.0,
            (322.0 + 13.0 * s70) / 900.0,
            (322.0 - 13.0 * s70) / 900.0,
            (322.0 - 13.0 * s70) / 900.0,
        ];
        let arc = |phi: f64| {
            let n = 400;
            let h = phi / n as f64;
            let (mut sum, mut c) = (0.0f64, 0.0f64);
            for k in 0..n {
                let mid = (k as f64 + 0.5) * h;
                for (xi, wi) in x.iter().zip(w) {
                    let y = wi * 0.5 * h * m(mid + 0.5 * h * xi) - c;
                    let t = sum + y;
                    c = (t - sum) - y;
                    sum = t;
                }
            }
            sum
        };
        let mut worst = 0.0f64;
        for (lat_deg, lon_deg) in [(1.0, 0.0), (10.0, 20.0), (45.0, -100.0), (89.0, 179.0)] {
            let lat: f64 = f64::to_radians(lat_deg);
            let lon: f64 = f64::to_radians(lon_deg);
            let north = g.inverse(0.0, lon, lat, lon);
            let south = g.inverse(lat, lon, -lat, lon);
            let q = arc(lat);
            // 1e-9 m, or 4 ulps where the distance itself has ulps near 1e-9 m
            let tol = |d: f64| 1e-9f64.max(4.0 * f64::EPSILON * d);
            let (en, es) = ((north.distance - q).abs(), (south.distance - 2.0 * q).abs());
            worst = worst.max(en).max(es);
            assert!(
                en <= tol(q) && es <= tol(2.0 * q),
                "lat {lat_deg}: {en:e}, {es:e} m"
            );
            assert!(north.azimuth1.min(TAU - north.azimuth1) < 1e-15);
            assert!((south.azimuth1 - PI).abs() < 1e-15);
        }
        let quarter = g.inverse(0.0, 0.0, FRAC_PI_2, 0.0).distance;
        let q = arc(FRAC_PI_2);
        eprintln!(
            "meridian arcs: worst {worst:e} m; quarter meridian {quarter:.6} m, \
             quadrature {q:.6} m, difference {:e} m",
            quarter - q
        );
        // 1e7 m has an ulp of 1.9e-9 m: a few ulps
        assert!((quarter - q).abs() < 8e-9);
        assert!((quarter - 10_001_965.729).abs() < 5e-4);
    }

    /// Along the equator (for |dlon| <= (1 - f) pi the equator is the geodesic): a |dlon|,
    /// azimuth 90 or 270 deg.
    #[test]
    fn equatorial_distance_is_a_dlon() {
        let g = wgs84();
        let mut worst = 0.0f64;
        for dlon_deg in [1e-6, 0.5, 1.0, 45.0, 90.0, 170.0, 179.0] {
            let dlon = f64::to_radians(dlon_deg);
            for (lon1, sign) in [(0.3, 1.0), (-2.0, -1.0)] {
                let r = g.inverse(0.0, lon1, 0.0, lon1 + sign * dlon);
                let err = (r.distance - WGS84_A * dlon).abs();
                // a few ulps of the distance, plus those of the longitudes (converted to
                // degrees for the library): a |lon| eps
                let tol = 4.0 * f64::EPSILON * WGS84_A * (dlon + lon1.abs() + dlon);
                worst = worst.max(err / (WGS84_A * dlon));
                assert!(err <= tol, "{dlon_deg}: {err:e}");
                let east = if sign > 0.0 { FRAC_PI_2 } else { 1.5 * PI };
                assert!((r.azimuth1 - east).abs() < 1e-14 && (r.azimuth2 - east).abs() < 1e-14);
            }
        }
        eprintln!("equator: worst relative error {worst:e}");
        assert!(worst < 1e-8);
    }

    /// Exchanging the points keeps the distance and reverses the path: azi1(2->1) =
    /// azi2(1->2) + pi.
    #[test]
    fn symmetric_in_the_points() {
        let g = wgs84();
        let mut worst = (0.0f64, 0.0f64);
        let mut seed = 12_345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let (lat1, lon1) = ((rnd() - 0.5) * PI, (rnd() - 0.5) * TAU);
            let (lat2, lon2) = ((rnd() - 0.5) * PI, (rnd() - 0.5) * TAU);
            let f = g.inverse(lat1, lon1, lat2, lon2);
            let b = g.inverse(lat2, lon2, lat1, lon1);
            worst.0 = worst.0.max((f.distance - b.distance).abs());
            worst.1 = worst
                .1
                .max(dang(b.azimuth1, f.azimuth2 + PI).abs())
                .max(dang(b.azimuth2, f.azimuth1 + PI).abs());
        }
        eprintln!(
            "symmetry: distance {:e} m, azimuth {:e} rad",
            worst.0, worst.1
        );
        assert!(worst.0 < 1e-8 && worst.1 < 1e-12);
    }

    /// Nearly antipodal pairs (Vincenty's failure region): the inverse solution, fed to the
    /// direct problem, lands on point 2; the distance is below the half meridian-ish bound
    /// pi a and above pi b.
    #[test]
    fn nearly_antipodal_points_round_trip() {
        let g = wgs84();
        let b = WGS84_A * (1.0 - WGS84_F);
        let mut worst = 0.0f64;
        for (lat1, lat2, dlon) in [
            (0.5, -0.5, 179.7),
            (0.0, 0.0, 179.9),
            (0.0, 0.0, 180.0),
            (1e-3, -1e-3, 179.995),
            (30.0, -30.0, 179.8),
            (-60.0, 59.99, 179.99),
            (89.9, -89.9, 180.0),
            (10.0, -10.0000001, 180.0),
        ] {
            let (p1, p2) = (f64::to_radians(lat1), f64::to_radians(lat2));
            let l2 = f64::to_radians(dlon);
            let r = g.inverse(p1, 0.0, p2, l2);
            assert!(r.distance.is_finite() && r.azimuth1.is_finite(), "{r:?}");
            assert!(
                r.distance <= PI * WGS84_A && r.distance > PI * b * 0.999,
                "{r:?}"
            );
            let (lat, lon, _) = g.direct(p1, 0.0, r.azimuth1, r.distance);
            // position error on the surface, m
            let err = (lat - p2).abs() * WGS84_A + dang(lon, l2).abs() * WGS84_A * p2.cos();
            worst = worst.max(err);
            assert!(err < 1e-6, "({lat1}, {lat2}, {dlon}): {err:e} m");
        }
        eprintln!("nearly antipodal round trips: worst {worst:e} m");
    }

    /// On a sphere (f = 0) the geodesic is the great circle: haversine distance and the
    /// spherical initial course.
    #[test]
    fn sphere_matches_great_circle() {
        let r0 = 6_371_000.0;
        let g = Geodesic::new(r0, 0.0).unwrap();
        let mut worst = 0.0f64;
        for (lat1, lon1, lat2, lon2) in [
            (0.1, 0.2, 0.5, 1.0),
            (-0.7, 2.0, 0.3, -2.5),
            (1.2, -0.4, 1.1, 0.4),
        ] {
            let r = g.inverse(lat1, lon1, lat2, lon2);
            let h = ((lat2 - lat1) / 2.0).sin().powi(2)
                + lat1.cos() * lat2.cos() * ((lon2 - lon1) / 2.0).sin().powi(2);
            let d = 2.0 * r0 * h.sqrt().asin();
            let course = (((lon2 - lon1).sin() * lat2.cos())
                .atan2(lat1.cos() * lat2.sin() - lat1.sin() * lat2.cos() * (lon2 - lon1).cos()))
            .rem_euclid(TAU);
            worst = worst.max((r.distance - d).abs());
            assert!((r.distance - d).abs() < 1e-7, "{} vs {d}", r.distance);
            assert!(dang(r.azimuth1, course).abs() < 1e-13);
        }
        eprintln!("sphere: worst {worst:e} m");
        assert!(Geodesic::new(0.0, 0.0).is_none());
        assert!(Geodesic::new(WGS84_A, 1.0).is_none());
        assert!(Geodesic::new(f64::NAN, 0.0).is_none());
    }
}
