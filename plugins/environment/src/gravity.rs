//! Gravitation (attraction only, no centrifugal term) in ECEF axes.
//!
//! Positions in m, gravitational parameters in m^3/s^2, results in m/s^2. The functions are
//! frame-agnostic for any Earth-centred axes whose Z is the spin axis (ECEF or ECI).

use nalgebra::Vector3;

/// Point-mass (homogeneous sphere) gravitation `-gm r / |r|^3` at `r_ecef` (m), m/s^2.
///
/// Not finite at the centre.
pub fn point_mass_ecef(gm: f64, r_ecef: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r_ecef.norm_squared();
    -gm / (r2 * r2.sqrt()) * r_ecef
}

/// Central plus J2 zonal gravitation at `r_ecef` (m), m/s^2 (Vallado eq. 8-30 with the central
/// term): `gm` in m^3/s^2, `a` the reference (equatorial) radius of `j2` in m, `j2` unnormalised
/// (about 1.0826e-3 for the Earth). Not finite at the centre.
pub fn j2_ecef(gm: f64, a: f64, j2: f64, r_ecef: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r_ecef.norm_squared();
    let central = -gm / (r2 * r2.sqrt());
    let k = 1.5 * j2 * a * a / r2;
    let z2_r2 = 5.0 * r_ecef.z * r_ecef.z / r2;
    let horizontal = central * (1.0 + k * (1.0 - z2_r2));
    let axial = central * (1.0 + k * (3.0 - z2_r2));
    Vector3::new(
        horizontal * r_ecef.x,
        horizontal * r_ecef.y,
        axial * r_ecef.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geodesy::{
        dcm_ned_from_ecef, dcm_ned_from_ecef_geocentric, geocentric_latitude, Ellipsoid,
    };
    use std::collections::HashMap;
    use std::path::{Path, PathBuf};

    // The constants of gravity.csv (shared/reference/standards/README.md).
    const GM: f64 = 3.986004418e14;
    const A: f64 = 6_378_137.0;
    const F: f64 = 1.0 / 298.257223563;
    const J2: f64 = 1.08262668e-3;
    const OMEGA: f64 = 7.292115e-5;
    const TOL: f64 = 1e-9;

    /// `<workspace root>/../shared/reference/standards/<file>`, or under `$RTS_SHARED_DIR`.
    fn read_standard(file: &str) -> String {
        let shared = std::env::var_os("RTS_SHARED_DIR")
            .filter(|dir| !dir.is_empty())
            .map(PathBuf::from)
            .unwrap_or_else(|| {
                Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("../..")
                    .join("../shared")
            });
        let path = shared.join("reference/standards").join(file);
        std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!(
                "reference file {} is missing or unreadable ({e}); \
                 set RTS_SHARED_DIR to the `shared` folder",
                path.display()
            )
        })
    }

    struct Row(HashMap<String, String>);

    impl Row {
        fn text(&self, col: &str) -> &str {
            self.0
                .get(col)
                .unwrap_or_else(|| panic!("gravity.csv has no column {col}"))
        }
        fn opt(&self, col: &str) -> Option<f64> {
            let t = self.text(col).trim();
            (!t.is_empty()).then(|| {
                t.parse()
                    .unwrap_or_else(|e| panic!("bad number `{t}` in column {col}: {e}"))
            })
        }
        fn num(&self, col: &str) -> f64 {
            self.opt(col)
                .unwrap_or_else(|| panic!("empty column {col} in row {}", self.text("pos_id")))
        }
        fn vec(&self, cols: [&str; 3]) -> Option<Vector3<f64>> {
            Some(Vector3::new(
                self.opt(cols[0])?,
                self.opt(cols[1])?,
                self.opt(cols[2])?,
            ))
        }
    }

    fn rows() -> Vec<Row> {
        let text = read_standard("gravity.csv");
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .expect("empty gravity.csv")
            .split(',')
            .map(|h| h.trim().to_owned())
            .collect();
        lines
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let fields: Vec<&str> = l.split(',').collect();
                assert_eq!(fields.len(), header.len(), "ragged row `{l}`");
                Row(header
                    .iter()
                    .cloned()
                    .zip(fields.iter().map(|f| f.to_string()))
                    .collect())
            })
            .collect()
    }

    fn rel_err(got: &Vector3<f64>, reference: &Vector3<f64>) -> f64 {
        (got - reference).norm() / reference.norm()
    }

    #[test]
    fn matches_reference_csv() {
        let mut worst: HashMap<&str, [f64; 3]> = HashMap::new();
        let mut checked = 0;
        for row in rows() {
            let model = row.text("model").trim().to_owned();
            let r = Vector3::new(
                row.num("x_ecef_m"),
                row.num("y_ecef_m"),
                row.num("z_ecef_m"),
            );
            let g = match model.as_str() {
                "spherical" => point_mass_ecef(GM, &r),
                "J2" => j2_ecef(GM, A, J2, &r),
                "J2+centrifugal" => {
                    let omega = Vector3::new(0.0, 0.0, OMEGA);
                    j2_ecef(GM, A, J2, &r) - omega.cross(&omega.cross(&r))
                }
                other => panic!("unknown model {other}"),
            };
            let id = format!("{} {model}", row.text("pos_id"));
            let key = match model.as_str() {
                "spherical" => "spherical",
                "J2" => "J2",
                _ => "J2+centrifugal",
            };
            let entry = worst.entry(key).or_default();

            let ecef_ref = row
                .vec(["gx_ecef", "gy_ecef", "gz_ecef"])
                .unwrap_or_else(|| panic!("{id}: no ECEF vector"));
            let e = rel_err(&g, &ecef_ref);
            entry[0] = entry[0].max(e);
            assert!(e <= TOL, "{id} ECEF: {g:?} vs {ecef_ref:?} ({e:e})");

            let geocentric_ref = row
                .vec(["gN_geocentric", "gE_geocentric", "gD_geocentric"])
                .unwrap_or_else(|| panic!("{id}: no geocentric NED vector"));
            let e = rel_err(&(dcm_ned_from_ecef_geocentric(&r) * g), &geocentric_ref);
            entry[2] = entry[2].max(e);
            assert!(e <= TOL, "{id} geocentric NED ({e:e})");

            if let (Some(lat), Some(ned_ref)) = (
                row.opt("geodetic_lat_deg"),
                row.vec(["gN_geodetic", "gE_geodetic", "gD_geodetic"]),
            ) {
                let c = dcm_ned_from_ecef(lat.to_radians(), row.num("lon_deg").to_radians());
                let e = rel_err(&(c * g), &ned_ref);
                entry[1] = entry[1].max(e);
                assert!(e <= TOL, "{id} geodetic NED ({e:e})");
            }
            checked += 1;
        }
        assert!(checked >= 50, "only {checked} rows in gravity.csv");
        let mut report: Vec<_> = worst.into_iter().collect();
        report.sort_by(|x, y| x.0.cmp(y.0));
        for (model, [ecef, geodetic, geocentric]) in report {
            println!(
                "gravity.csv {model}: worst relative ECEF {ecef:e}, geodetic NED {geodetic:e}, \
                 geocentric NED {geocentric:e}"
            );
        }
    }

    #[test]
    fn reference_positions_match_geodesy() {
        let wgs84 = Ellipsoid { a: A, f: F };
        let mut worst = 0.0_f64;
        for row in rows() {
            let r = Vector3::new(
                row.num("x_ecef_m"),
                row.num("y_ecef_m"),
                row.num("z_ecef_m"),
            );
            let lon = row.num("lon_deg").to_radians();
            if let Some(lat) = row.opt("geodetic_lat_deg") {
                let h = row.num("height_m");
                let d = (wgs84.geodetic_to_ecef(lat.to_radians(), lon, h) - r).norm();
                worst = worst.max(d);
                assert!(d < 2e-6, "{}: {d:e} m", row.text("pos_id"));
                let g = wgs84.ecef_to_geodetic(&r);
                assert!((g.latitude - lat.to_radians()).abs() < 1e-12);
                assert!((g.height - h).abs() < 2e-6);
            }
            let psi = geocentric_latitude(&r).to_degrees();
            assert!((psi - row.num("geocentric_lat_deg")).abs() < 1e-10);
        }
        println!("gravity.csv positions: worst geodetic_to_ecef deviation {worst:e} m");
    }

    #[test]
    fn j2_reduces_to_point_mass_and_is_symmetric() {
        let r = Vector3::new(4.0e6, -3.0e6, 3.5e6);
        assert_eq!(j2_ecef(GM, A, 0.0, &r), point_mass_ecef(GM, &r));
        let g = j2_ecef(GM, A, J2, &r);
        let mirrored = j2_ecef(GM, A, J2, &Vector3::new(r.x, r.y, -r.z));
        assert_eq!((g.x, g.y, g.z), (mirrored.x, mirrored.y, -mirrored.z));
        // Gradient of U = gm/r (1 - J2 (a/r)^2 (3 sin^2 - 1)/2), by central differences.
        let potential = |p: &Vector3<f64>| {
            let rn = p.norm();
            let s2 = (p.z / rn).powi(2);
            GM / rn * (1.0 - 0.5 * J2 * (A / rn).powi(2) * (3.0 * s2 - 1.0))
        };
        let step = 1.0;
        let grad = Vector3::from_fn(|i, _| {
            let mut e = Vector3::zeros();
            e[i] = step;
            (potential(&(r + e)) - potential(&(r - e))) / (2.0 * step)
        });
        assert!(rel_err(&g, &grad) < 1e-8, "{g:?} vs {grad:?}");
    }
}
