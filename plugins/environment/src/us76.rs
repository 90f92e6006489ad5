//! U.S. Standard Atmosphere 1976 (NOAA/NASA/USAF, 1976, part 1) from -1 km to 1000 km
//! geometric altitude.
//!
//! **Below 86 km, closed form.** The seven geopotential layers of the standard with their
//! molecular-scale temperature lapse rates; base pressures follow from the defining constants,
//! and between 80 and 86 km the kinetic temperature carries the standard's molecular-weight
//! ratio `M/M0` (its Table 8). Speed of sound and viscosity use the molecular-scale temperature
//! `T_M`, as the standard's published tables do.
//!
//! **86 km to 1000 km, the standard's sections 1.3 and 1.4.** The kinetic temperature follows
//! the four segments in geometric altitude `Z`: 186.8673 K to 91 km; the ellipse
//! `Tc + A sqrt(1 - ((Z - 91)/a)^2)` (Tc = 263.1905 K, A = -76.3232 K, a = -19.9429 km) to
//! 110 km; 240 K + 12 K/km to 120 km; `T_inf - (T_inf - 360 K) exp(-lambda xi)` to 1000 km with
//! `T_inf` = 1000 K, `lambda` = 0.01875 /km, `xi = (Z - 120)(r0 + 120)/(r0 + Z)`. Gravity is
//! `g0 (r0/(r0 + Z))^2`. The number densities of N2, O, O2, Ar and He solve the standard's
//! diffusion equation
//!
//! `n_i(Z) = n_i(86) (T(86)/T) exp(-int_86^Z [g/(R* T) (D_i M_i + K M)/(D_i + K)
//!  + alpha_i D_i/(D_i + K) (dT/dZ)/T + v_i/(D_i + K)] dZ)`
//!
//! with the standard's constants: eddy diffusion `K` = 120 m^2/s to 95 km, then
//! `K = 120 exp(1 - 400/(400 - (Z - 95)^2))` to 115 km and 0 above; molecular diffusion
//! `D_i = a_i (T/273.15)^b_i / n` against n(N2) for O and O2 and n(N2) + n(O) + n(O2) for Ar and
//! He; thermal diffusion `alpha` = -0.4 for He (0 for the others); the vertical-flux terms
//! `v_i/(D_i + K) = Q_i (Z - U_i)^2 exp(-W_i (Z - U_i)^3)` (plus O's second term below 97 km)
//! up to 150 km; `M` = M0 = 28.9644 below 100 km and M(N2) above, for N2 itself (for which the
//! bracket is `M g/(R* T)`) and in the eddy term of the others. H starts at 150 km: its
//! equations 39-40 with the escape flux 7.2e11 m^-2 s^-1 and n(H) = 8.0e10 m^-3 at 500 km
//! (above 500 km without the flux term). The state follows from `p = n k T`,
//! `rho = sum n_i m_i / N_A`, `M = rho N_A / n`.
//!
//! **Method above 86 km.** Computed once, at the first call above 86 km or by [`prepare`]
//! (the `us76` model calls it when it is created): the equations are integrated upwards for
//! `ln(n_i T)` of N2, O, O2, Ar, He (and `int M_H g/(R* T) dZ`) with classical Runge-Kutta,
//! 25 m steps to 150 km and 125 m steps above; H's flux integral is summed downwards from
//! 500 km with Simpson's rule on the same steps. The result is stored on a grid of 0.1 km
//! from 86 to 150 km and 1 km from 150 to 1000 km (1490 intervals, 95 kB) as `ln p` and `M`
//! with their exact altitude derivatives at the nodes (from the same equations), interpolated by
//! cubic Hermite polynomials. Every switch of the equations (91, 95, 97, 100, 110, 115, 120,
//! 140, 150, 500 km) is a node, and each interval takes its one-sided derivatives. The
//! temperature is evaluated in closed form; `rho = p M/(R* T)` and `n = p/(k T)`. Grid and step
//! are converged to 3e-9 (test `upper_table_is_converged`). Against us76.csv the values agree
//! to 1.4e-5 in p and rho (1.1e-5 of it is the rescaling at 86 km below) and 2e-6 in M (test
//! `matches_reference_csv_above_86_km`). Building the table takes about 7 ms (release build);
//! a call above 86 km then costs 30-50 ns (the closed form below: 45-60 ns) and does not
//! allocate.
//!
//! **Choices where the standard leaves room, all far below 0.1 %.**
//! - `M` in the diffusion equation is M0 below 100 km and M(N2) above, for every species: this
//!   reproduces the standard's tables and us76.csv (taking M(N2) in O's eddy term at all
//!   heights, as one open implementation does, would move p by 0.26 % at 100 km).
//! - Boltzmann constant `k = R*/N_A` = 1.3806188e-23 J/K (the standard lists 1.380622e-23,
//!   2.3e-6 more: its constants are not exactly consistent), so that `p = n k T` and
//!   `rho = p M/(R* T)` agree.
//! - The standard's number densities at 86 km fix the composition only: they are scaled by one
//!   common factor (1 - 1.1e-5) so that the pressure at 86 km is the closed form's. With that,
//!   temperature, pressure, density, molecular weight and number density are continuous at
//!   86 km to 6e-7 (the kinetic temperature below is `T_M M/M0` with the 6 digits of Table 8).
//! - H, absent below 150 km in the standard, is ramped in from 140 km (smoothstep to its
//!   150 km value, 7e-6 of the number density), so that pressure and density decrease
//!   monotonically instead of stepping up by 7e-6 at 150 km.
//! - The elliptical segment with the published constants ends at 239.99973 K at 110 km while
//!   the linear one starts at 240 K: temperature, density and number density step by 1.1e-6
//!   there (pressure is continuous, as in the standard's own formula `n ~ 1/T`).
//! - Speed of sound and viscosity above 86 km: see [`AtmosphereState`].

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
/// Avogadro constant of the standard, 1/mol (6.022169e26 /kmol).
pub const AVOGADRO_PER_MOL: f64 = 6.022169e23;
/// Boltzmann constant `R*/N_A`, J/K (1.3806188e-23; the standard prints 1.380622e-23).
pub const BOLTZMANN_J_K: f64 = R_STAR_J_MOL_K / AVOGADRO_PER_MOL;
/// Ratio of specific heats of air.
pub const GAMMA: f64 = 1.4;
/// Sutherland constant beta, kg/(m s K^0.5).
pub const SUTHERLAND_BETA: f64 = 1.458e-6;
/// Sutherland temperature S, K.
pub const SUTHERLAND_S_K: f64 = 110.4;
/// Lowest geometric altitude of the model, m.
pub const MIN_ALTITUDE_M: f64 = -1_000.0;
/// Top of the closed-form region (the standard's Z7), geometric, m.
pub const CLOSED_FORM_MAX_ALTITUDE_M: f64 = 86_000.0;
/// Highest geometric altitude of the model, m.
pub const MAX_ALTITUDE_M: f64 = 1_000_000.0;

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
///
/// **Speed of sound and viscosity above 86 km.** The standard defines neither above 86 km
/// (its tables of both stop there). So that Mach and Reynolds numbers stay finite and
/// continuous along a trajectory, this model holds the molecular-scale temperature at its
/// 86 km value, `T_M` = 186.945908 K, for both, as one NESC check-case simulation does:
/// above 86 km the speed of sound is `sqrt(gamma R* T_M / M0)` = 274.096254 m/s and the
/// viscosity is Sutherland's law at `T_M`, 1.2533417e-5 Pa s, both constant. Temperature,
/// pressure, density, molecular weight and number density are the standard's at every
/// altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtmosphereState {
    /// Kinetic temperature, K.
    pub temperature_k: f64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
    /// Speed of sound, m/s: `sqrt(gamma R* T_M / M0)` at the molecular-scale temperature;
    /// above 86 km at `T_M` held at its 86 km value (see the type's docs).
    pub speed_of_sound_m_s: f64,
    /// Dynamic viscosity, Pa s: Sutherland's law at the molecular-scale temperature; above
    /// 86 km at `T_M` held at its 86 km value (see the type's docs).
    pub dynamic_viscosity_pa_s: f64,
    /// Mean molecular weight (molar mass) of the air, kg/mol: M0 below 80 km, `M0 (M/M0)` of
    /// Table 8 from 80 to 86 km, `rho N_A / n` of the species above.
    pub mean_molecular_weight_kg_mol: f64,
    /// Number density of all gas particles, 1/m^3: `p / (k T)` with the kinetic temperature.
    pub number_density_per_m3: f64,
}

/// The part of an [`AtmosphereState`] a flow model reads (the state derivatives of a flight
/// need no viscosity, molecular weight or number density): [`us76_flow`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowState {
    /// Kinetic temperature, K.
    pub temperature_k: f64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
    /// Speed of sound, m/s (as [`AtmosphereState::speed_of_sound_m_s`]).
    pub speed_of_sound_m_s: f64,
}

impl FlowState {
    fn of(s: &AtmosphereState) -> Self {
        FlowState {
            temperature_k: s.temperature_k,
            pressure_pa: s.pressure_pa,
            density_kg_m3: s.density_kg_m3,
            speed_of_sound_m_s: s.speed_of_sound_m_s,
        }
    }
}

/// Why [`us76`] cannot evaluate an altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Us76Error {
    /// Geometric altitude (m) below -1000 m.
    BelowRange(f64),
    /// Geometric altitude (m) above 1000000 m.
    AboveRange(f64),
    /// The altitude is NaN or infinite.
    NonFinite(f64),
}

impl fmt::Display for Us76Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BelowRange(z) => write!(
                f,
                "geometric altitude {z} m is below the US76 range ({MIN_ALTITUDE_M} m)"
            ),
            Self::AboveRange(z) => write!(
                f,
                "geometric altitude {z} m is above the US76 range ({MAX_ALTITUDE_M} m)"
            ),
            Self::NonFinite(z) => write!(f, "geometric altitude {z} m is not a finite number"),
        }
    }
}

impl std::error::Error for Us76Error {}

/// One layer of the closed form: its base and the constants of its pressure ratio.
#[derive(Clone, Copy)]
struct LayerBase {
    /// Molecular-scale temperature at the base, K.
    temperature_k: f64,
    /// Pressure at the base, Pa.
    pressure_pa: f64,
    /// Molecular-scale temperature gradient L, K/m'.
    lapse_k_per_m: f64,
    /// `L / T_b`, 1/m' (0 in the isothermal layers).
    relative_lapse_per_m: f64,
    /// `g0 M0 / (R* L)` in the gradient layers (dimensionless); `g0 M0 / (R* T_b)` (1/m')
    /// in the isothermal layers.
    pressure_exponent: f64,
}

/// `g0 M0 / R*`, K/m'.
const HYDROSTATIC_K_M: f64 = G0_M_S2 * M0_KG_MOL / R_STAR_J_MOL_K;

impl LayerBase {
    fn new(temperature_k: f64, pressure_pa: f64, lapse_k_per_m: f64) -> Self {
        let (relative_lapse_per_m, pressure_exponent) = if lapse_k_per_m == 0.0 {
            (0.0, HYDROSTATIC_K_M / temperature_k)
        } else {
            (
                lapse_k_per_m / temperature_k,
                HYDROSTATIC_K_M / lapse_k_per_m,
            )
        };
        LayerBase {
            temperature_k,
            pressure_pa,
            lapse_k_per_m,
            relative_lapse_per_m,
            pressure_exponent,
        }
    }

    /// Pressure ratio `p / p_b` at `dh` (m') above the base: `exp(-g0 M0 dh / (R* T_b))` in
    /// an isothermal layer, `(T_b / T)^(g0 M0 / (R* L))` in a gradient layer as
    /// `exp(-(g0 M0 / (R* L)) ln_1p((L / T_b) dh))`. The gradient layers' form never rounds
    /// the temperature `T_b + L dh` on the way (`powf` of `T_b / T` does, 18 eps from the
    /// exact power): within 4 eps of the exact ratio of its inputs (tested against
    /// `data/us76_pressure_ratio.csv`; 3.4 eps measured every 10 m'), and its chain of
    /// operations after `dh` is a product, `ln_1p` and `exp`, without a division.
    fn pressure_ratio(&self, dh: f64) -> f64 {
        if self.lapse_k_per_m == 0.0 {
            (-self.pressure_exponent * dh).exp()
        } else {
            (-self.pressure_exponent * (self.relative_lapse_per_m * dh).ln_1p()).exp()
        }
    }
}

fn layer_bases() -> &'static [LayerBase; 7] {
    static BASES: OnceLock<[LayerBase; 7]> = OnceLock::new();
    BASES.get_or_init(|| {
        let mut bases = [LayerBase::new(T_SEA_LEVEL_K, P_SEA_LEVEL_PA, LAPSE[0]); 7];
        for i in 1..7 {
            let below = bases[i - 1];
            let dh = H_BASE[i] - H_BASE[i - 1];
            bases[i] = LayerBase::new(
                below.temperature_k + LAPSE[i - 1] * dh,
                below.pressure_pa * below.pressure_ratio(dh),
                LAPSE[i],
            );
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

/// Molecular-scale temperature (K) and pressure (Pa) of the closed form at a geometric
/// altitude (m), -1000 m to 86000 m.
fn closed_form_tm_p(z: f64) -> (f64, f64) {
    let h = geopotential_altitude(z);
    let layer = H_BASE.iter().rposition(|&hb| h >= hb).unwrap_or(0);
    let base = layer_bases()[layer];
    let dh = h - H_BASE[layer];
    (
        base.temperature_k + base.lapse_k_per_m * dh,
        base.pressure_pa * base.pressure_ratio(dh),
    )
}

/// Speed of sound (m/s) at a molecular-scale temperature (K).
fn speed_of_sound(t_m: f64) -> f64 {
    (GAMMA * R_STAR_J_MOL_K * t_m / M0_KG_MOL).sqrt()
}

/// Sutherland's law (Pa s) at a temperature (K).
fn sutherland(t: f64) -> f64 {
    SUTHERLAND_BETA * t * t.sqrt() / (t + SUTHERLAND_S_K)
}

/// The closed form's flow state at a geometric altitude (m), -1000 m to 86000 m, with its
/// molecular-scale temperature (K) and `M/M0`.
#[inline]
fn closed_form_flow(z: f64) -> (FlowState, f64, f64) {
    let (t_m, pressure_pa) = closed_form_tm_p(z);
    let ratio = molecular_weight_ratio(z);
    let flow = FlowState {
        temperature_k: t_m * ratio,
        pressure_pa,
        density_kg_m3: pressure_pa * (M0_KG_MOL / (R_STAR_J_MOL_K * t_m)),
        speed_of_sound_m_s: speed_of_sound(t_m),
    };
    (flow, t_m, ratio)
}

/// The closed form, -1000 m to 86000 m geometric.
fn closed_form(z: f64) -> AtmosphereState {
    let (flow, t_m, ratio) = closed_form_flow(z);
    AtmosphereState {
        temperature_k: flow.temperature_k,
        pressure_pa: flow.pressure_pa,
        density_kg_m3: flow.density_kg_m3,
        speed_of_sound_m_s: flow.speed_of_sound_m_s,
        dynamic_viscosity_pa_s: sutherland(t_m),
        mean_molecular_weight_kg_mol: M0_KG_MOL * ratio,
        number_density_per_m3: flow.pressure_pa / (BOLTZMANN_J_K * flow.temperature_k),
    }
}

/// The region above 86 km: its table and the held speed of sound and viscosity.
struct UpperRegion {
    table: upper::Table,
    speed_of_sound_m_s: f64,
    dynamic_viscosity_pa_s: f64,
}

fn upper_region() -> &'static UpperRegion {
    static UPPER: OnceLock<UpperRegion> = OnceLock::new();
    UPPER.get_or_init(|| {
        let (t_m, p86) = closed_form_tm_p(CLOSED_FORM_MAX_ALTITUDE_M);
        UpperRegion {
            table: upper::Table::build(upper::GRID, p86),
            speed_of_sound_m_s: speed_of_sound(t_m),
            dynamic_viscosity_pa_s: sutherland(t_m),
        }
    })
}

/// Builds the table above 86 km now (a few milliseconds, once per process) rather than at the
/// first call above 86 km, so that no derivative evaluation pays for it.
pub fn prepare() {
    upper_region();
}

/// US Standard Atmosphere 1976 at a geometric altitude (m above mean sea level),
/// valid from -1000 m to 1000000 m. Does not allocate (the table above 86 km is built at the
/// first call above 86 km, or by [`prepare`]).
pub fn us76(geometric_altitude_m: f64) -> Result<AtmosphereState, Us76Error> {
    let z = in_range(geometric_altitude_m)?;
    if z <= CLOSED_FORM_MAX_ALTITUDE_M {
        return Ok(closed_form(z));
    }
    Ok(upper_state(z))
}

/// [`us76`]'s temperature, pressure, density and speed of sound, bit for bit, without the
/// viscosity, molecular weight and number density (below 86 km their square root and two
/// divisions).
pub fn us76_flow(geometric_altitude_m: f64) -> Result<FlowState, Us76Error> {
    let z = in_range(geometric_altitude_m)?;
    if z <= CLOSED_FORM_MAX_ALTITUDE_M {
        return Ok(closed_form_flow(z).0);
    }
    Ok(FlowState::of(&upper_state(z)))
}

/// `z` (m) if the standard covers it.
#[inline]
fn in_range(z: f64) -> Result<f64, Us76Error> {
    if !z.is_finite() {
        return Err(Us76Error::NonFinite(z));
    }
    if z < MIN_ALTITUDE_M {
        return Err(Us76Error::BelowRange(z));
    }
    if z > MAX_ALTITUDE_M {
        return Err(Us76Error::AboveRange(z));
    }
    Ok(z)
}

/// The state above 86 km, at a geometric altitude `z` (m) up to 1000 km.
fn upper_state(z: f64) -> AtmosphereState {
    let region = upper_region();
    let z_km = z * 1e-3;
    let (pressure_pa, molar_mass) = region.table.evaluate(z_km);
    let temperature_k = upper::temperature(z_km).0;
    AtmosphereState {
        temperature_k,
        pressure_pa,
        density_kg_m3: pressure_pa * molar_mass / (R_STAR_J_MOL_K * temperature_k),
        speed_of_sound_m_s: region.speed_of_sound_m_s,
        dynamic_viscosity_pa_s: region.dynamic_viscosity_pa_s,
        mean_molecular_weight_kg_mol: molar_mass,
        number_density_per_m3: pressure_pa / (BOLTZMANN_J_K * temperature_k),
    }
}

/// The standard above 86 km (geometric altitude `z` in km throughout): temperature segments,
/// species equations and the interpolation table built from them.
mod upper {
    use super::{BOLTZMANN_J_K, G0_M_S2, M0_KG_MOL, R0_M, R_STAR_J_MOL_K};

    /// Base of the region (Z7), km.
    pub(super) const Z7_KM: f64 = 86.0;
    const Z8_KM: f64 = 91.0;
    const Z9_KM: f64 = 110.0;
    const Z10_KM: f64 = 120.0;
    const Z11_KM: f64 = 500.0;
    /// Top of the region (Z12), km.
    pub(super) const Z12_KM: f64 = 1000.0;
    /// Kinetic temperature from 86 to 91 km, K.
    pub(super) const T7_K: f64 = 186.8673;
    /// Elliptical segment, 91-110 km: `Tc + A sqrt(1 - ((z - 91)/a)^2)`.
    const TC_K: f64 = 263.1905;
    const ELLIPSE_A_K: f64 = -76.3232;
    const ELLIPSE_A_KM: f64 = -19.9429;
    /// Linear segment, 110-120 km.
    const T9_K: f64 = 240.0;
    const LAPSE9_K_KM: f64 = 12.0;
    /// Exponential segment, 120-1000 km.
    const T10_K: f64 = 360.0;
    const T_INF_K: f64 = 1000.0;
    const LAMBDA_PER_KM: f64 = 0.01875;
    const R0_KM: f64 = R0_M * 1e-3;

    /// Kinetic temperature (K) and its gradient (K/km) at `z` (km), 86 to 1000 km. Each
    /// segment includes its base; 86 to 91 km and 110 km itself take the tabulated values.
    pub(super) fn temperature(z: f64) -> (f64, f64) {
        if z <= Z8_KM {
            (T7_K, 0.0)
        } else if z < Z9_KM {
            let u = (z - Z8_KM) / ELLIPSE_A_KM;
            let s = (1.0 - u * u).sqrt();
            (TC_K + ELLIPSE_A_K * s, -ELLIPSE_A_K / ELLIPSE_A_KM * u / s)
        } else if z <= Z10_KM {
            (T9_K + LAPSE9_K_KM * (z - Z9_KM), LAPSE9_K_KM)
        } else {
            let r = (R0_KM + Z10_KM) / (R0_KM + z);
            let e = (-LAMBDA_PER_KM * (z - Z10_KM) * r).exp();
            (
                T_INF_K - (T_INF_K - T10_K) * e,
                LAMBDA_PER_KM * (T_INF_K - T10_K) * r * r * e,
            )
        }
    }

    /// Species indices (Ar is 3).
    const N2: usize = 0;
    const O: usize = 1;
    const O2: usize = 2;
    const HE: usize = 4;
    const H: usize = 5;
    /// Index of `tau86 = int_86^z M_H g/(R* T) dz` in the integrated state.
    const TAU: usize = 5;
    /// Molar masses of N2, O, O2, Ar, He, H, kg/mol (the standard's Table 3).
    const MOLAR_MASS: [f64; 6] = [
        28.0134e-3, 15.9994e-3, 31.9988e-3, 39.948e-3, 4.0026e-3, 1.00797e-3,
    ];
    /// Number densities of N2, O, O2, Ar, He at 86 km, 1/m^3 (only their ratios are used).
    const N_86: [f64; 5] = [1.129794e20, 8.6e16, 3.030898e19, 1.351400e18, 7.5817e14];
    /// Thermal-diffusion factors alpha_i.
    const ALPHA: [f64; 6] = [0.0, 0.0, 0.0, 0.0, -0.40, -0.25];
    /// Molecular diffusion `D_i = a_i (T/273.15)^b_i / n`: a_i in 1/(m s), b_i (N2: unused).
    const DIFF_A: [f64; 6] = [0.0, 6.986e20, 4.863e20, 4.487e20, 1.7e21, 3.305e21];
    const DIFF_B: [f64; 6] = [0.0, 0.75, 0.75, 0.87, 0.691, 0.5];
    /// Vertical-flux term `Q (z - U)^2 exp(-W (z - U)^3)` (1/km) of O, O2, Ar, He: Q in
    /// 1/km^3, U in km, W in 1/km^3.
    const FLUX_Q: [f64; 5] = [0.0, -5.809644e-4, 1.366212e-4, 9.434079e-5, -2.457369e-4];
    const FLUX_U: [f64; 5] = [0.0, 56.90311, 86.0, 86.0, 86.0];
    const FLUX_W: [f64; 5] = [0.0, 2.706240e-5, 8.333333e-5, 8.333333e-5, 6.666667e-4];
    /// O's second flux term `q (u - z)^2 exp(-w (u - z)^3)`, below 97 km.
    const O_FLUX_Q2: f64 = -3.416248e-3;
    const O_FLUX_U2_KM: f64 = 97.0;
    const O_FLUX_W2: f64 = 5.008765e-4;
    /// Flux terms apply up to this altitude, km.
    const FLUX_TOP_KM: f64 = 150.0;
    /// Eddy diffusion coefficient below 95 km, m^2/s.
    const EDDY_K7_M2_S: f64 = 120.0;
    /// Mixing (`M = M0`) below this altitude, `M = M(N2)` above, km.
    const MIXING_TOP_KM: f64 = 100.0;
    /// H escape flux, 1/(m^2 s), and H number density at 500 km, 1/m^3.
    const H_FLUX: f64 = 7.2e11;
    const N_H_500: f64 = 8.0e10;
    /// H is computed from 150 km (the standard) and ramped in from 140 km (this model).
    const H_BASE_KM: f64 = 150.0;
    const H_RAMP_BASE_KM: f64 = 140.0;

    /// Gravity (m/s^2) at `z` (km).
    fn gravity(z: f64) -> f64 {
        let r = R0_KM / (R0_KM + z);
        G0_M_S2 * r * r
    }

    /// Eddy diffusion coefficient (m^2/s) at `z` (km).
    fn eddy_diffusion(z: f64) -> f64 {
        if z < 95.0 {
            EDDY_K7_M2_S
        } else if z < 115.0 {
            let d = z - 95.0;
            EDDY_K7_M2_S * (1.0 - 400.0 / (400.0 - d * d)).exp()
        } else {
            0.0
        }
    }

    /// Which side of the switches at 97, 100 and 150 km an interval lies on, decided by its
    /// centre (every switch is a node), so that each interval sees one-sided equations.
    #[derive(Clone, Copy)]
    struct Side {
        mixed: bool,
        o_second_flux: bool,
        flux: bool,
    }

    impl Side {
        fn of(centre: f64) -> Self {
            Side {
                mixed: centre < MIXING_TOP_KM,
                o_second_flux: centre < O_FLUX_U2_KM,
                flux: centre < FLUX_TOP_KM,
            }
        }
    }

    /// Altitude derivatives (1/km) of the integrated state: `w_i = ln(n_i T)` of N2, O, O2, Ar,
    /// He, and `tau86`.
    fn rates(z: f64, w: &[f64; 6], side: Side) -> [f64; 6] {
        let (t, dt) = temperature(z);
        // g/(R* T) in 1/km per kg/mol of molar mass.
        let g_rt = 1e3 * gravity(z) / (R_STAR_J_MOL_K * t);
        let m_mix = if side.mixed {
            M0_KG_MOL
        } else {
            MOLAR_MASS[N2]
        };
        let n = |i: usize| w[i].exp() / t;
        let eddy = eddy_diffusion(z);
        let n_n2 = n(N2);
        let n_n2_o_o2 = n_n2 + n(O) + n(O2);
        let mut out = [0.0; 6];
        out[N2] = -m_mix * g_rt;
        for i in O..=HE {
            let background = if i <= O2 { n_n2 } else { n_n2_o_o2 };
            let d = DIFF_A[i] / background * (t / 273.15).powf(DIFF_B[i]);
            let mut f = g_rt * (d * MOLAR_MASS[i] + eddy * m_mix) / (d + eddy)
                + ALPHA[i] * d / (d + eddy) * dt / t;
            if side.flux {
                let x = z - FLUX_U[i];
                f += FLUX_Q[i] * x * x * (-FLUX_W[i] * x * x * x).exp();
            }
            if i == O && side.o_second_flux {
                let x = O_FLUX_U2_KM - z;
                f += O_FLUX_Q2 * x * x * (-O_FLUX_W2 * x * x * x).exp();
            }
            out[i] = -f;
        }
        out[TAU] = MOLAR_MASS[H] * g_rt;
        out
    }

    fn axpy(y: &[f64; 6], a: f64, x: &[f64; 6]) -> [f64; 6] {
        std::array::from_fn(|i| y[i] + a * x[i])
    }

    /// One classical Runge-Kutta step of `h` km from `z`.
    fn rk4_step(z: f64, w: &[f64; 6], h: f64, side: Side) -> [f64; 6] {
        let k1 = rates(z, w, side);
        let k2 = rates(z + 0.5 * h, &axpy(w, 0.5 * h, &k1), side);
        let k3 = rates(z + 0.5 * h, &axpy(w, 0.5 * h, &k2), side);
        let k4 = rates(z + h, &axpy(w, h, &k3), side);
        std::array::from_fn(|i| w[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }

    /// H's flux integrand `(phi/D_H) (T/T11)^(1+alpha) exp(tau86 - tau_ref)`, 1/(m^3 km).
    fn h_flux_integrand(z: f64, w: &[f64; 6], tau_ref: f64, t11: f64) -> f64 {
        let t = temperature(z).0;
        let background: f64 = w[..5].iter().map(|wi| wi.exp()).sum::<f64>() / t;
        let d = DIFF_A[H] / background * (t / 273.15).powf(DIFF_B[H]);
        1e3 * H_FLUX / d * (t / t11).powf(1.0 + ALPHA[H]) * (w[TAU] - tau_ref).exp()
    }

    /// The altitude grid: intervals per km and Runge-Kutta steps per interval below and above
    /// 150 km.
    #[derive(Clone, Copy, Debug)]
    pub(super) struct Grid {
        pub(super) low_per_km: u32,
        pub(super) low_steps: u32,
        pub(super) high_per_km: u32,
        pub(super) high_steps: u32,
    }

    /// The grid of the model: 0.1 km (4 steps of 25 m) to 150 km, 1 km (8 steps of 125 m)
    /// above.
    pub(super) const GRID: Grid = Grid {
        low_per_km: 10,
        low_steps: 4,
        high_per_km: 1,
        high_steps: 8,
    };

    impl Grid {
        fn low_intervals(&self) -> usize {
            ((H_BASE_KM - Z7_KM) as u32 * self.low_per_km) as usize
        }
        fn high_intervals(&self) -> usize {
            ((Z12_KM - H_BASE_KM) as u32 * self.high_per_km) as usize
        }
        /// Altitude (km) of node `j`, exact at whole multiples of the step.
        fn node(&self, j: usize) -> f64 {
            let low = self.low_intervals();
            if j <= low {
                let per_km = f64::from(self.low_per_km);
                (Z7_KM * per_km + j as f64) / per_km
            } else {
                let per_km = f64::from(self.high_per_km);
                (H_BASE_KM * per_km + (j - low) as f64) / per_km
            }
        }
        fn steps(&self, interval: usize) -> u32 {
            if interval < self.low_intervals() {
                self.low_steps
            } else {
                self.high_steps
            }
        }
    }

    /// `ln p`, `M` and their derivatives per km at a node, from `n_i T` of the five species and
    /// of H with their derivatives.
    fn node_values(z: f64, w: &[f64; 6], side: Side, h: (f64, f64)) -> [f64; 4] {
        let r = rates(z, w, side);
        let (mut sum, mut sum_m, mut dsum, mut dsum_m) =
            (h.0, h.0 * MOLAR_MASS[H], h.1, h.1 * MOLAR_MASS[H]);
        for i in N2..=HE {
            let v = w[i].exp();
            let dv = v * r[i];
            sum += v;
            sum_m += v * MOLAR_MASS[i];
            dsum += dv;
            dsum_m += dv * MOLAR_MASS[i];
        }
        let m = sum_m / sum;
        [
            (BOLTZMANN_J_K * sum).ln(),
            dsum / sum,
            m,
            (dsum_m - m * dsum) / sum,
        ]
    }

    /// Cubic Hermite coefficients in `u = (z - z_a)/h` from values and derivatives (per km).
    fn hermite(a: f64, da: f64, b: f64, db: f64, h: f64) -> [f64; 4] {
        let (da, db) = (da * h, db * h);
        [
            a,
            da,
            3.0 * (b - a) - 2.0 * da - db,
            2.0 * (a - b) + da + db,
        ]
    }

    /// `ln p` (Pa) and `M` (kg/mol) above 86 km, interpolated.
    pub(super) struct Table {
        low_per_km: f64,
        high_per_km: f64,
        low_intervals: usize,
        high_intervals: usize,
        /// Per interval: cubic of `ln p`, then cubic of `M`, in `u` from 0 to 1.
        coefficients: Box<[[f64; 8]]>,
    }

    impl Table {
        /// Integrates the standard's equations on `grid`, starting from pressure `p86` (Pa) at
        /// 86 km with the standard's 86 km composition.
        pub(super) fn build(grid: Grid, p86: f64) -> Table {
            let low = grid.low_intervals();
            let intervals = low + grid.high_intervals();
            let j150 = low;
            let j500 = low + ((Z11_KM - H_BASE_KM) as u32 * grid.high_per_km) as usize;
            let t11 = temperature(Z11_KM).0;

            // Upward: w_i = ln(n_i T) with n_i T = x_i p/k at 86 km, tau86 = 0.
            let total: f64 = N_86.iter().sum();
            let mut w0 = [0.0; 6];
            for i in N2..=HE {
                w0[i] = (N_86[i] / total * p86 / BOLTZMANN_J_K).ln();
            }
            let mut states = Vec::with_capacity(intervals + 1);
            states.push(w0);
            // H's flux integral over each interval from 150 to 500 km (relative to tau86(150)).
            let mut flux_integral = vec![0.0; intervals];
            let mut tau_150 = 0.0;
            for j in 0..intervals {
                let (za, zb) = (grid.node(j), grid.node(j + 1));
                let side = Side::of(0.5 * (za + zb));
                let steps = grid.steps(j);
                let h = (zb - za) / f64::from(steps);
                let mut w = states[j];
                if j == j150 {
                    tau_150 = w[TAU];
                }
                let with_h = (j150..j500).contains(&j);
                if with_h {
                    assert!(
                        steps.is_multiple_of(2),
                        "Simpson's rule needs an even step count"
                    );
                }
                let mut simpson = 0.0;
                for k in 0..=steps {
                    let z = if k == steps {
                        zb
                    } else {
                        za + f64::from(k) * h
                    };
                    if with_h {
                        let weight = if k == 0 || k == steps {
                            1.0
                        } else if k % 2 == 1 {
                            4.0
                        } else {
                            2.0
                        };
                        simpson += weight * h_flux_integrand(z, &w, tau_150, t11);
                    }
                    if k < steps {
                        w = rk4_step(z, &w, h, side);
                    }
                }
                flux_integral[j] = simpson * h / 3.0;
                states.push(w);
            }

            // Downward: G(z) = n_H(500) + int_z^500 S dz, S = (phi/D)(T/T11)^(1+alpha) e^tau,
            // tau = tau86 - tau86(500); n_H = G (T11/T)^(1+alpha) e^-tau.
            let flux_scale = (tau_150 - states[j500][TAU]).exp();
            let mut g = vec![N_H_500; intervals + 1];
            for j in (j150..j500).rev() {
                g[j] = g[j + 1] + flux_scale * flux_integral[j];
            }
            // `n_H T` and its derivative per km at node j, on the side of an interval centred at c.
            let hydrogen_exact = |j: usize, c: f64| -> (f64, f64) {
                let z = grid.node(j);
                let (t, dt) = temperature(z);
                let w = &states[j];
                let tau = w[TAU] - states[j500][TAU];
                let alpha = ALPHA[H];
                let v = g[j] * t11.powf(1.0 + alpha) * t.powf(-alpha) * (-tau).exp();
                let dg = if c < Z11_KM {
                    -flux_scale * h_flux_integrand(z, w, tau_150, t11)
                } else {
                    0.0
                };
                let tau_rate = 1e3 * MOLAR_MASS[H] * gravity(z) / (R_STAR_J_MOL_K * t);
                (v, v * (dg / g[j] - alpha * dt / t - tau_rate))
            };
            let (v150, _) = hydrogen_exact(j150, H_BASE_KM + 1.0);
            let hydrogen = |j: usize, c: f64| -> (f64, f64) {
                if c > H_BASE_KM {
                    hydrogen_exact(j, c)
                } else if c > H_RAMP_BASE_KM {
                    let span = H_BASE_KM - H_RAMP_BASE_KM;
                    let x = (grid.node(j) - H_RAMP_BASE_KM) / span;
                    (
                        v150 * x * x * (3.0 - 2.0 * x),
                        v150 * 6.0 * x * (1.0 - x) / span,
                    )
                } else {
                    (0.0, 0.0)
                }
            };

            let coefficients = (0..intervals)
                .map(|j| {
                    let (za, zb) = (grid.node(j), grid.node(j + 1));
                    let c = 0.5 * (za + zb);
                    let side = Side::of(c);
                    let a = node_values(za, &states[j], side, hydrogen(j, c));
                    let b = node_values(zb, &states[j + 1], side, hydrogen(j + 1, c));
                    let lnp = hermite(a[0], a[1], b[0], b[1], zb - za);
                    let m = hermite(a[2], a[3], b[2], b[3], zb - za);
                    [lnp[0], lnp[1], lnp[2], lnp[3], m[0], m[1], m[2], m[3]]
                })
                .collect();
            Table {
                low_per_km: f64::from(grid.low_per_km),
                high_per_km: f64::from(grid.high_per_km),
                low_intervals: low,
                high_intervals: grid.high_intervals(),
                coefficients,
            }
        }

        /// Pressure (Pa) and mean molecular weight (kg/mol) at `z` (km), 86 to 1000 km.
        pub(super) fn evaluate(&self, z: f64) -> (f64, f64) {
            let (i, u) = if z < H_BASE_KM {
                let s = (z - Z7_KM) * self.low_per_km;
                let i = (s as usize).min(self.low_intervals - 1);
                (i, s - i as f64)
            } else {
                let s = (z - H_BASE_KM) * self.high_per_km;
                let i = (s as usize).min(self.high_intervals - 1);
                (self.low_intervals + i, s - i as f64)
            };
            let c = &self.coefficients[i];
            let ln_p = c[0] + u * (c[1] + u * (c[2] + u * c[3]));
            let m = c[4] + u * (c[5] + u * (c[6] + u * c[7]));
            (ln_p.exp(), m)
        }
    }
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

    /// The rows of us76.csv as numbers, `None` for an empty field, by column name.
    struct Reference {
        header: Vec<String>,
        rows: Vec<Vec<Option<f64>>>,
    }

    impl Reference {
        fn load() -> Reference {
            let text = read_standard("us76.csv");
            let mut lines = text.lines();
            let header: Vec<String> = lines
                .next()
                .expect("empty us76.csv")
                .split(',')
                .map(|h| h.trim().to_string())
                .collect();
            let note = header.iter().position(|h| h == "note");
            let rows = lines
                .filter(|l| !l.trim().is_empty())
                .map(|line| {
                    line.split(',')
                        .enumerate()
                        .map(|(i, field)| {
                            let field = field.trim();
                            // `note` and `source` (and what follows) are text.
                            if field.is_empty() || note.is_some_and(|n| i >= n) {
                                None
                            } else {
                                Some(field.parse().unwrap_or_else(|e| {
                                    panic!("bad number in column {i} of `{line}`: {e}")
                                }))
                            }
                        })
                        .collect()
                })
                .collect();
            Reference { header, rows }
        }

        fn col(&self, name: &str) -> usize {
            self.header
                .iter()
                .position(|h| h == name)
                .unwrap_or_else(|| panic!("us76.csv has no column {name}"))
        }
    }

    /// The model's value for a us76.csv column (molecular temperature as `T M0/M`).
    fn model_column(s: &AtmosphereState, column: &str) -> f64 {
        match column {
            "temperature_K" => s.temperature_k,
            "pressure_Pa" => s.pressure_pa,
            "density_kg_m3" => s.density_kg_m3,
            "speed_of_sound_m_s" => s.speed_of_sound_m_s,
            "dynamic_viscosity_Pa_s" => s.dynamic_viscosity_pa_s,
            "mean_molecular_weight" => s.mean_molecular_weight_kg_mol * 1e3,
            "molecular_temperature_K" => {
                s.temperature_k * M0_KG_MOL / s.mean_molecular_weight_kg_mol
            }
            _ => panic!("no model value for column {column}"),
        }
    }

    /// Compares the rows of us76.csv in `zone` with `tol`; returns the rows checked and the
    /// worst relative deviation of each column with the altitude where it occurs.
    fn compare_with_csv(
        columns: &[&str],
        zone: impl Fn(f64) -> bool,
        tol: f64,
    ) -> (usize, Vec<(f64, f64)>) {
        let reference = Reference::load();
        let z_col = reference.col("z_geometric_m");
        let cols: Vec<usize> = columns.iter().map(|c| reference.col(c)).collect();
        let mut worst = vec![(0.0_f64, f64::NAN); columns.len()];
        let mut checked = 0;
        for row in &reference.rows {
            let z = row[z_col].expect("empty altitude in us76.csv");
            if !zone(z) {
                continue;
            }
            let s = us76(z).unwrap_or_else(|e| panic!("{e}"));
            for (k, (&col, &name)) in cols.iter().zip(columns).enumerate() {
                let expected =
                    row[col].unwrap_or_else(|| panic!("us76.csv: no {name} at z = {z} m"));
                let got = model_column(&s, name);
                let e = rel(got, expected);
                if e > worst[k].0 {
                    worst[k] = (e, z);
                }
                assert!(
                    e <= tol,
                    "z = {z} m, column {name}: {got} vs {expected} ({e:e})"
                );
            }
            checked += 1;
        }
        (checked, worst)
    }

    /// Each layer's pressure ratio against the exact ratio of its double-precision inputs
    /// (data/us76_pressure_ratio.csv: mpmath at 200 bits, every 250 m' of every layer to its
    /// top, generated by data/us76_pressure_ratio.py beside it): within 4 eps relative
    /// (8.9e-16; 3.4 eps measured over every 10 m', the bound leaving room for another libm's
    /// `exp` and `ln_1p`, and for the reference's rounding to a double). Three roundings of
    /// the inputs (`L / T_b`, its product with dh, the exponent) reach `exp`'s argument
    /// multiplied by it (below 2.9 in magnitude in every layer); the form `powf` of
    /// `T_b / (T_b + L dh)` is 18 eps off (the rounded temperature's error times the
    /// exponent, up to 34). The standard's tables have 5 to 6 significant digits.
    #[test]
    fn pressure_ratio_is_within_four_eps_of_the_exact_ratio() {
        let csv = include_str!("../data/us76_pressure_ratio.csv");
        let (mut checked, mut worst) = (0, 0.0_f64);
        for (i, line) in csv.lines().enumerate().skip(1) {
            let fields: Vec<&str> = line.split(',').collect();
            let parse = |k: usize| -> f64 {
                fields[k]
                    .parse()
                    .unwrap_or_else(|e| panic!("us76_pressure_ratio.csv line {}: {e}", i + 1))
            };
            let (layer, dh, want) = (parse(0) as usize, parse(1), parse(2));
            let got = layer_bases()[layer].pressure_ratio(dh);
            worst = worst.max((got - want).abs() / want);
            checked += 1;
        }
        println!("pressure ratio against the exact: worst relative {worst:e}");
        assert_eq!(checked, 347, "rows of us76_pressure_ratio.csv");
        assert!(worst <= 4.0 * f64::EPSILON, "{worst:e}");
    }

    /// The gradient layers' pressure ratio against `powf` of the rounded temperature ratio
    /// every 10 m' of every gradient layer (a check of every altitude, where the test above
    /// checks every 250 m' against the exact): within 24 eps, the 18 eps of `powf`'s form
    /// and the 4 of this one's (above) apart at most.
    #[test]
    fn gradient_layers_pressure_ratio_is_near_powf_everywhere() {
        let top = geopotential_altitude(CLOSED_FORM_MAX_ALTITUDE_M);
        let mut worst: f64 = 0.0;
        for layer in (0..7).filter(|&k| LAPSE[k] != 0.0) {
            let base = layer_bases()[layer];
            let end = H_BASE.get(layer + 1).copied().unwrap_or(top);
            let mut dh = 0.0;
            while H_BASE[layer] + dh <= end {
                let lapse = LAPSE[layer];
                let t_b = base.temperature_k;
                let want = (t_b / (t_b + lapse * dh)).powf(HYDROSTATIC_K_M / lapse);
                worst = worst.max((base.pressure_ratio(dh) - want).abs() / want);
                dh += 10.0;
            }
        }
        println!("ln_1p pressure ratio against powf: worst relative {worst:e}");
        assert!(worst <= 24.0 * f64::EPSILON, "{worst:e}");
    }

    #[test]
    fn matches_reference_csv_below_86_km() {
        // The CSV prints T and a to 1e-6 (9-10 significant digits) and p, rho, mu to 9
        // significant digits, so its rounding is below 1e-8 relative, and M/M0 enters with the
        // 6 decimals of Table 8 (M is printed to 5 decimals, 2e-7). 1e-5 (the README's
        // suggestion) sits far above that rounding and below the effect of a wrong defining
        // constant (R* = 8.314462 instead of 8.31432 moves rho by 1.7e-5).
        const TOL: f64 = 1e-5;
        let columns = [
            "temperature_K",
            "pressure_Pa",
            "density_kg_m3",
            "speed_of_sound_m_s",
            "dynamic_viscosity_Pa_s",
            "mean_molecular_weight",
            "molecular_temperature_K",
        ];
        let (checked, worst) = compare_with_csv(&columns, |z| z <= CLOSED_FORM_MAX_ALTITUDE_M, TOL);
        assert!(
            checked >= 30,
            "only {checked} rows of us76.csv at or below 86 km"
        );
        println!("us76.csv: {checked} rows at or below 86 km, worst relative (deviation, z):");
        for (name, w) in columns.iter().zip(&worst) {
            println!("  {name}: {:.2e} at {} m", w.0, w.1);
        }
    }

    #[test]
    fn matches_reference_csv_above_86_km() {
        // Required: 0.1 % for T, p, rho and M (the README's suggestion; the CSV itself agrees
        // with the published tables to 0.08 %). The two integrations of the same equations
        // agree much better, 1.4e-5 (1.1e-5 from the rescaling of the 86 km densities here,
        // 3e-6 appearing at the switch of M at 100 km, which the two treat differently), so a
        // second bound of 5e-5 guards the equations themselves: a plausible misreading such as
        // the mean molecular weight of N2+O+O2 in the eddy term of Ar and He moves p by 7e-4,
        // inside 0.1 %.
        const TOL: f64 = 1e-3;
        const EQUATIONS_TOL: f64 = 5e-5;
        let columns = [
            "temperature_K",
            "pressure_Pa",
            "density_kg_m3",
            "mean_molecular_weight",
            "molecular_temperature_K",
        ];
        let (checked, worst) = compare_with_csv(&columns, |z| z > CLOSED_FORM_MAX_ALTITUDE_M, TOL);
        assert!(checked >= 25, "only {checked} rows of us76.csv above 86 km");
        println!("us76.csv: {checked} rows above 86 km, worst relative (deviation, z):");
        for (name, w) in columns.iter().zip(&worst) {
            println!("  {name}: {:.2e} at {} m", w.0, w.1);
            assert!(w.0 <= EQUATIONS_TOL, "{name}: {:e} at {} m", w.0, w.1);
        }
    }

    #[test]
    fn sea_level_values() {
        let s = us76(0.0).unwrap();
        assert_eq!(s.temperature_k, 288.15);
        assert_eq!(s.pressure_pa, 101_325.0);
        assert!((s.density_kg_m3 - 1.225).abs() < 1e-4);
        assert_eq!(s.mean_molecular_weight_kg_mol, M0_KG_MOL);
        // Loschmidt-like sea-level number density of the standard, 2.5470e25 1/m^3 (5 digits).
        assert!(rel(s.number_density_per_m3, 2.5470e25) < 5e-5);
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

    fn fields(s: &AtmosphereState) -> [(&'static str, f64); 7] {
        [
            ("T", s.temperature_k),
            ("p", s.pressure_pa),
            ("rho", s.density_kg_m3),
            ("a", s.speed_of_sound_m_s),
            ("mu", s.dynamic_viscosity_pa_s),
            ("M", s.mean_molecular_weight_kg_mol),
            ("n", s.number_density_per_m3),
        ]
    }

    #[test]
    fn continuous_at_86_km() {
        // Left: the closed form at 86 km; right: the table 1 um above. 1e-6 (required): the
        // kinetic temperature below carries M/M0 = 0.999579 (6 digits of Table 8), which puts
        // it 5.1e-7 under the standard's 186.8673 K above; rho, M and n follow within 6e-7; a
        // and mu use the same held temperature on both sides. p is matched by construction:
        // 1e-9 bounds rounding plus the true change over 1 um (2e-10).
        const TOL: f64 = 1e-6;
        let left = us76(CLOSED_FORM_MAX_ALTITUDE_M).unwrap();
        let right = us76(CLOSED_FORM_MAX_ALTITUDE_M + 1e-6).unwrap();
        for ((name, l), (_, r)) in fields(&left).into_iter().zip(fields(&right)) {
            let e = rel(r, l);
            println!("86 km: {name} left {l:e} right {r:e} ({e:.1e})");
            assert!(e <= TOL, "{name}: left {l} right {r} ({e:e})");
        }
        assert!(rel(right.pressure_pa, left.pressure_pa) < 1e-9);
    }

    #[test]
    fn continuous_at_the_switches_above_86_km() {
        // Pressure is interpolated with nodes on every switch, so it is continuous; 1e-9 bounds
        // its true change over the 2 um between the two points (at most 4e-10, scale height
        // 5 km). Density steps only at 110 km, by the standard's own 1.1e-6 temperature step
        // (the ellipse ends at 239.99973 K); 2e-6 bounds that, 1e-9 the others.
        for z_km in [
            91.0, 95.0, 97.0, 100.0, 110.0, 115.0, 120.0, 140.0, 150.0, 500.0,
        ] {
            let z = z_km * 1e3;
            let below = us76(z - 1e-6).unwrap();
            let above = us76(z + 1e-6).unwrap();
            assert!(
                rel(above.pressure_pa, below.pressure_pa) < 1e-9,
                "p at {z_km} km: {} {}",
                below.pressure_pa,
                above.pressure_pa
            );
            let rho_tol = if z_km == 110.0 { 2e-6 } else { 1e-9 };
            assert!(
                rel(above.density_kg_m3, below.density_kg_m3) < rho_tol,
                "rho at {z_km} km: {} {}",
                below.density_kg_m3,
                above.density_kg_m3
            );
        }
    }

    #[test]
    fn pressure_and_density_decrease_monotonically() {
        let decreasing = |from: f64, to: f64, step: f64| {
            let mut previous = us76(from).unwrap();
            let n = ((to - from) / step).round() as usize;
            for k in 1..=n {
                let z = from + k as f64 * step;
                let s = us76(z).unwrap();
                assert!(
                    s.pressure_pa < previous.pressure_pa,
                    "p does not decrease at {z} m: {} -> {}",
                    previous.pressure_pa,
                    s.pressure_pa
                );
                assert!(
                    s.density_kg_m3 < previous.density_kg_m3,
                    "rho does not decrease at {z} m: {} -> {}",
                    previous.density_kg_m3,
                    s.density_kg_m3
                );
                previous = s;
            }
        };
        // Every 10 m over the whole range, then every 1 mm across 86 km and the switches.
        decreasing(MIN_ALTITUDE_M, MAX_ALTITUDE_M, 10.0);
        for z_km in [86.0, 100.0, 110.0, 140.0, 150.0, 500.0] {
            decreasing(z_km * 1e3 - 1.0, z_km * 1e3 + 1.0, 1e-3);
        }
    }

    #[test]
    fn gas_law_holds_at_every_altitude() {
        // p = n k T and rho = n M / N_A are how the state is assembled: rounding only.
        for k in 0..=200 {
            let z = MIN_ALTITUDE_M + k as f64 * (MAX_ALTITUDE_M - MIN_ALTITUDE_M) / 200.0;
            let s = us76(z).unwrap();
            let p = s.number_density_per_m3 * BOLTZMANN_J_K * s.temperature_k;
            let rho = s.number_density_per_m3 * s.mean_molecular_weight_kg_mol / AVOGADRO_PER_MOL;
            assert!(rel(p, s.pressure_pa) < 1e-12, "z = {z}");
            assert!(rel(rho, s.density_kg_m3) < 1e-12, "z = {z}");
        }
    }

    #[test]
    fn speed_of_sound_and_viscosity_policy_above_86_km() {
        // Held at T_M(86 km) = 186.945908 K (us76.csv, 86 km row): a = 274.096254 m/s and
        // mu = 1.25334174e-5 Pa s there, printed to 1e-6 m/s and 9 digits (rounding < 4e-9);
        // 1e-8 covers that. Above 86 km both are that same number (bit for bit).
        let t_m86 = closed_form_tm_p(CLOSED_FORM_MAX_ALTITUDE_M).0;
        assert!((t_m86 - 186.945908).abs() < 1e-6, "T_M(86 km) = {t_m86}");
        let a86 = (GAMMA * R_STAR_J_MOL_K * t_m86 / M0_KG_MOL).sqrt();
        assert!(rel(a86, 274.096254) < 1e-8, "a(86 km) = {a86}");
        let at86 = us76(CLOSED_FORM_MAX_ALTITUDE_M).unwrap();
        assert!(rel(at86.dynamic_viscosity_pa_s, 1.25334174e-5) < 1e-8);
        for z in [86_000.001, 90e3, 150e3, 500e3, 999_999.0, MAX_ALTITUDE_M] {
            let s = us76(z).unwrap();
            assert_eq!(s.speed_of_sound_m_s, a86, "z = {z}");
            assert_eq!(
                s.dynamic_viscosity_pa_s, at86.dynamic_viscosity_pa_s,
                "z = {z}"
            );
            let mach = 7_500.0 / s.speed_of_sound_m_s;
            assert!(mach.is_finite() && mach > 27.0, "z = {z}");
        }
    }

    #[test]
    fn upper_table_is_converged() {
        // The model's table against one with half the interval and a quarter of the
        // Runge-Kutta step (0.05 km / 6.25 m below 150 km, 0.5 km / 31.25 m above), at nodes,
        // every 25 m below 150 km and 250 m above: what remains is the model's own
        // discretisation error, 2.7e-9 in p near 110 km (where the ellipse steepens towards
        // its end), 2e-10 in M. 1e-8 is 10^5 below the 0.1 % requirement and still catches a
        // doubled interval below 150 km (1.8e-8).
        const TOL: f64 = 1e-8;
        let p86 = closed_form_tm_p(CLOSED_FORM_MAX_ALTITUDE_M).1;
        let fine = upper::Table::build(
            upper::Grid {
                low_per_km: 20,
                low_steps: 8,
                high_per_km: 2,
                high_steps: 16,
            },
            p86,
        );
        let model = &upper_region().table;
        let mut worst = (0.0_f64, 0.0_f64);
        let mut z = upper::Z7_KM;
        while z <= upper::Z12_KM {
            let (p, m) = model.evaluate(z);
            let (p_fine, m_fine) = fine.evaluate(z);
            worst.0 = worst.0.max(rel(p, p_fine));
            worst.1 = worst.1.max(rel(m, m_fine));
            z += if z < 150.0 { 0.025 } else { 0.25 };
        }
        println!(
            "table vs finer table: worst relative p {:.1e}, M {:.1e}",
            worst.0, worst.1
        );
        assert!(worst.0 < TOL && worst.1 < TOL, "{worst:?}");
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
        assert!(us76(CLOSED_FORM_MAX_ALTITUDE_M).is_ok());
        assert!(us76(MAX_ALTITUDE_M).is_ok());
        assert_eq!(us76(-1000.5), Err(Us76Error::BelowRange(-1000.5)));
        assert_eq!(us76(1_000_000.1), Err(Us76Error::AboveRange(1_000_000.1)));
        assert_eq!(us76(2.0e6), Err(Us76Error::AboveRange(2.0e6)));
        assert!(matches!(us76(f64::NAN), Err(Us76Error::NonFinite(_))));
        assert!(matches!(us76(f64::INFINITY), Err(Us76Error::NonFinite(_))));
        let message = us76(1_200_000.0).unwrap_err().to_string();
        assert!(message.contains("1200000"), "{message}");
        let message = us76(-2_000.0).unwrap_err().to_string();
        assert!(message.contains("-2000"), "{message}");
    }

    #[test]
    fn the_flow_state_is_the_full_states_bit_for_bit() {
        // Every 10 m from -1 km to 1000 km (both closed form and table), the ends, and every
        // error: the trial calls of the model write these in place of the full state's.
        let mut z = MIN_ALTITUDE_M;
        while z <= MAX_ALTITUDE_M {
            let full = us76(z).unwrap();
            let flow = us76_flow(z).unwrap();
            for (got, want) in [
                (flow.temperature_k, full.temperature_k),
                (flow.pressure_pa, full.pressure_pa),
                (flow.density_kg_m3, full.density_kg_m3),
                (flow.speed_of_sound_m_s, full.speed_of_sound_m_s),
            ] {
                assert_eq!(got.to_bits(), want.to_bits(), "at {z} m");
            }
            z += 10.0;
        }
        for z in [-1000.5, 1_000_000.1, f64::NAN, f64::INFINITY] {
            assert_eq!(
                format!("{:?}", us76_flow(z).unwrap_err()),
                format!("{:?}", us76(z).unwrap_err())
            );
        }
    }
}
