//! U.S. Standard Atmosphere 1976 from -1 km to 86 km geometric altitude, in closed form.
//!
//! The seven geopotential layers of the standard with their molecular-scale temperature
//! lapse rates; base pressures follow from the defining constants, and between 80 and 86 km
//! the kinetic temperature carries the standard's molecular-weight ratio `M/M0` (its Table 8).
//! Speed of sound and viscosity use the molecular-scale temperature `T_M`, as the standard's
//! published tables do.

use std::fmt;
use std::sync::OnceLock;

/// Effective Earth radius for geopotential altitude, m.
pub const R0_M: f64 = 6_356_766.0;
/// Sea-level gravity of the geopotential metre, m/s^2.
pub const G0_M_S2: f64 = 9.80665;
/// Universal gas constant, J/(mol K).
pub const R_STAR_J_MOL_K: f64 = 8.31432;
/// Sea-level mean molecular weight, kg/mol (28.9644 kg/kmol).
pub const M0_KG_MOL: f64 = 28.9644e-3;
/// Ratio of specific heats of air.
pub const GAMMA: f64 = 1.4;
/// Sutherland constant beta, kg/(m s K^0.5).
pub const SUTHERLAND_BETA: f64 = 1.458e-6;
/// Sutherland temperature S, K.
pub const SUTHERLAND_S_K: f64 = 110.4;
/// Lowest geometric altitude of the model, m.
pub const MIN_ALTITUDE_M: f64 = -1_000.0;
/// Highest geometric altitude of the model, m.
pub const MAX_ALTITUDE_M: f64 = 86_000.0;

const T_SEA_LEVEL_K: f64 = 288.15;
const P_SEA_LEVEL_PA: f64 = 101_325.0;

/// Layer base geopotential altitudes, m'.
const H_BASE: [f64; 7] = [0.0, 11e3, 20e3, 32e3, 47e3, 51e3, 71e3];
/// Molecular-scale temperature gradients, K/m'.
const LAPSE: [f64; 7] = [-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3];

/// Geometric altitude where the `M/M0` table starts, m; its step, m.
const MW_TABLE_START_M: f64 = 80_000.0;
const MW_TABLE_STEP_M: f64 = 500.0;
/// `M/M0` at 80.0, 80.5, ..., 86.0 km geometric (US76 Table 8).
const MW_RATIO: [f64; 13] = [
    1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870, 0.999829, 0.999786,
    0.999741, 0.999694, 0.999641, 0.999579,
];

/// Atmospheric state at one altitude (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtmosphereState {
    /// Kinetic temperature, K.
    pub temperature_k: f64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
    /// Speed of sound, m/s (from the molecular-scale temperature).
    pub speed_of_sound_m_s: f64,
    /// Dynamic viscosity, Pa s (Sutherland's law at the molecular-scale temperature).
    pub dynamic_viscosity_pa_s: f64,
}

/// Why [`us76`] cannot evaluate an altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Us76Error {
    /// Geometric altitude (m) below -1000 m.
    BelowRange(f64),
    /// Geometric altitude (m) above 86000 m.
    AboveRange(f64),
    /// The altitude is NaN or infinite.
    NonFinite(f64),
}

impl fmt::Display for Us76Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BelowRange(z) => write!(
                f,
                "geometric altitude {z} m is below the US76 closed-form range ({MIN_ALTITUDE_M} m)"
            ),
            Self::AboveRange(z) => write!(
                f,
                "geometric altitude {z} m is above the US76 closed-form range ({MAX_ALTITUDE_M} m)"
            ),
            Self::NonFinite(z) => write!(f, "geometric altitude {z} m is not a finite number"),
        }
    }
}

impl std::error::Error for Us76Error {}

/// Base molecular-scale temperature (K) and pressure (Pa) of each layer.
#[derive(Clone, Copy)]
struct LayerBase {
    temperature_k: f64,
    pressure_pa: f64,
}

/// `g0 M0 / R*`, K/m'.
const HYDROSTATIC_K_M: f64 = G0_M_S2 * M0_KG_MOL / R_STAR_J_MOL_K;

/// Pressure ratio `dh` (m') above the base of a layer of base temperature `t_b` (K) and
/// gradient `lapse` (K/m').
fn pressure_ratio(t_b: f64, lapse: f64, dh: f64) -> f64 {
    if lapse == 0.0 {
        (-HYDROSTATIC_K_M * dh / t_b).exp()
    } else {
        (t_b / (t_b + lapse * dh)).powf(HYDROSTATIC_K_M / lapse)
    }
}

fn layer_bases() -> &'static [LayerBase; 7] {
    static BASES: OnceLock<[LayerBase; 7]> = OnceLock::new();
    BASES.get_or_init(|| {
        let mut bases = [LayerBase {
            temperature_k: T_SEA_LEVEL_K,
            pressure_pa: P_SEA_LEVEL_PA,
        }; 7];
        for i in 1..7 {
            let below = bases[i - 1];
            let dh = H_BASE[i] - H_BASE[i - 1];
            bases[i] = LayerBase {
                temperature_k: below.temperature_k + LAPSE[i - 1] * dh,
                pressure_pa: below.pressure_pa
                    * pressure_ratio(below.temperature_k, LAPSE[i - 1], dh),
            };
        }
        bases
    })
}

/// Geopotential altitude (m') of a geometric altitude (m), with r0 = 6356766 m.
pub fn geopotential_altitude(geometric_altitude_m: f64) -> f64 {
    R0_M * geometric_altitude_m / (R0_M + geometric_altitude_m)
}

/// `M/M0` at a geometric altitude (m): 1 below 80 km, linear in the standard's table above.
fn molecular_weight_ratio(z: f64) -> f64 {
    if z <= MW_TABLE_START_M {
        return 1.0;
    }
    let s = (z - MW_TABLE_START_M) / MW_TABLE_STEP_M;
    let i = (s.floor() as usize).min(MW_RATIO.len() - 2);
    let t = s - i as f64;
    MW_RATIO[i] + t * (MW_RATIO[i + 1] - MW_RATIO[i])
}

/// US Standard Atmosphere 1976 at a geometric altitude (m above mean sea level),
/// valid from -1000 m to 86000 m.
pub fn us76(geometric_altitude_m: f64) -> Result<AtmosphereState, Us76Error> {
    let z = geometric_altitude_m;
    if !z.is_finite() {
        return Err(Us76Error::NonFinite(z));
    }
    if z < MIN_ALTITUDE_M {
        return Err(Us76Error::BelowRange(z));
    }
    if z > MAX_ALTITUDE_M {
        return Err(Us76Error::AboveRange(z));
    }

    let h = geopotential_altitude(z);
    let layer = H_BASE.iter().rposition(|&hb| h >= hb).unwrap_or(0);
    let base = layer_bases()[layer];
    let dh = h - H_BASE[layer];
    let molecular_temperature_k = base.temperature_k + LAPSE[layer] * dh;
    let pressure_pa = base.pressure_pa * pressure_ratio(base.temperature_k, LAPSE[layer], dh);
    let t_m = molecular_temperature_k;

    Ok(AtmosphereState {
        temperature_k: t_m * molecular_weight_ratio(z),
        pressure_pa,
        density_kg_m3: pressure_pa * M0_KG_MOL / (R_STAR_J_MOL_K * t_m),
        speed_of_sound_m_s: (GAMMA * R_STAR_J_MOL_K * t_m / M0_KG_MOL).sqrt(),
        dynamic_viscosity_pa_s: SUTHERLAND_BETA * t_m * t_m.sqrt() / (t_m + SUTHERLAND_S_K),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::{Path, PathBuf};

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

    fn rel(value: f64, reference: f64) -> f64 {
        ((value - reference) / reference).abs()
    }

    #[test]
    fn matches_reference_csv_below_86_km() {
        // The CSV prints T and a to 1e-6 (9-10 significant digits) and p, rho, mu to 9
        // significant digits, so its rounding is below 1e-8 relative, and M/M0 enters with the
        // 6 decimals of Table 8. 1e-5 (the README's suggestion) sits far above that rounding and
        // below the effect of a wrong defining constant (R* = 8.314462 instead of 8.31432 moves
        // rho by 1.7e-5).
        const TOL: f64 = 1e-5;
        let text = read_standard("us76.csv");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("empty us76.csv").split(',').collect();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h.trim() == name)
                .unwrap_or_else(|| panic!("us76.csv has no column {name}"))
        };
        let cols = [
            col("z_geometric_m"),
            col("temperature_K"),
            col("pressure_Pa"),
            col("density_kg_m3"),
            col("speed_of_sound_m_s"),
            col("dynamic_viscosity_Pa_s"),
        ];
        let mut checked = 0;
        let mut worst = [0.0_f64; 5];
        for line in lines.filter(|l| !l.trim().is_empty()) {
            let fields: Vec<&str> = line.split(',').collect();
            let num = |i: usize| -> f64 {
                fields[i]
                    .trim()
                    .parse()
                    .unwrap_or_else(|e| panic!("bad number in column {i} of `{line}`: {e}"))
            };
            let z = num(cols[0]);
            if z > MAX_ALTITUDE_M {
                continue;
            }
            let s = us76(z).unwrap_or_else(|e| panic!("{e}"));
            let got = [
                s.temperature_k,
                s.pressure_pa,
                s.density_kg_m3,
                s.speed_of_sound_m_s,
                s.dynamic_viscosity_pa_s,
            ];
            for k in 0..5 {
                let e = rel(got[k], num(cols[k + 1]));
                worst[k] = worst[k].max(e);
                assert!(
                    e <= TOL,
                    "z = {z} m, column {}: {} vs {} ({e:e})",
                    header[cols[k + 1]],
                    got[k],
                    num(cols[k + 1])
                );
            }
            checked += 1;
        }
        assert!(
            checked >= 30,
            "only {checked} rows of us76.csv at or below 86 km"
        );
        println!("us76.csv: {checked} rows, worst relative T p rho a mu = {worst:?}");
    }

    #[test]
    fn sea_level_values() {
        let s = us76(0.0).unwrap();
        assert_eq!(s.temperature_k, 288.15);
        assert_eq!(s.pressure_pa, 101_325.0);
        assert!((s.density_kg_m3 - 1.225).abs() < 1e-4);
    }

    #[test]
    fn continuous_at_layer_boundaries() {
        for &hb in &H_BASE[1..] {
            let z = R0_M * hb / (R0_M - hb);
            let below = us76(z - 1e-6).unwrap();
            let above = us76(z + 1e-6).unwrap();
            assert!(rel(below.pressure_pa, above.pressure_pa) < 1e-9, "z = {z}");
            assert!(
                rel(below.temperature_k, above.temperature_k) < 1e-9,
                "z = {z}"
            );
        }
    }

    #[test]
    fn molecular_weight_ratio_nodes_and_ends() {
        for (i, &ratio) in MW_RATIO.iter().enumerate() {
            let z = MW_TABLE_START_M + MW_TABLE_STEP_M * i as f64;
            assert!((molecular_weight_ratio(z) - ratio).abs() < 1e-15, "z = {z}");
        }
        assert_eq!(molecular_weight_ratio(79_999.0), 1.0);
        let mid = molecular_weight_ratio(85_750.0);
        assert!((mid - 0.5 * (0.999641 + 0.999579)).abs() < 1e-15);
    }

    #[test]
    fn range_and_input_errors() {
        assert!(us76(MIN_ALTITUDE_M).is_ok());
        assert!(us76(MAX_ALTITUDE_M).is_ok());
        assert_eq!(us76(-1000.5), Err(Us76Error::BelowRange(-1000.5)));
        assert_eq!(us76(86_000.1), Err(Us76Error::AboveRange(86_000.1)));
        assert!(matches!(us76(f64::NAN), Err(Us76Error::NonFinite(_))));
        assert!(matches!(us76(f64::INFINITY), Err(Us76Error::NonFinite(_))));
        let message = us76(90_000.0).unwrap_err().to_string();
        assert!(message.contains("90000"), "{message}");
        let message = us76(-2_000.0).unwrap_err().to_string();
        assert!(message.contains("-2000"), "{message}");
    }
}
