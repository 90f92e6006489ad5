//! Wind models: the velocity of the air relative to the Earth, in geodetic NED axes.
//!
//! * `wind_profile`: horizontal wind tabulated against geodetic altitude. The table is given
//!   either as north/east components or as speed and meteorological direction (the direction
//!   the wind blows FROM, clockwise from true north: 270 deg is a west wind, blowing east).
//!   Speed/direction rows are converted to components once, at creation, and the model
//!   interpolates the **components** linearly in altitude. A shear through zero (NESC case 8:
//!   V_east = 0.003 h - 20 ft/s, from the east at sea level and from the west aloft) therefore
//!   passes through calm along the east axis instead of sweeping the direction through north or
//!   south, which interpolating speed and direction would do. Outside the table the end rows are
//!   held: below the first altitude the wind is the first row, above the last the last row
//!   (a one-row table is a steady wind at every altitude, NESC case 7).
//! * `still_air`: the air is at rest relative to the Earth (a flight model says so explicitly
//!   instead of leaving the wind out).
//!
//! Both write `wind_ned` with a zero down component: no vertical wind.

use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output, ParamDoc,
};

const WIND_PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "altitude",
        unit: "m",
        doc: "geodetic altitudes of the table rows, strictly increasing, at least 1 entry \
              (required); outside the table the first/last row is held",
    },
    ParamDoc {
        name: "north",
        unit: "m/s",
        doc: "north component of the wind (the air's velocity relative to the Earth, toward \
              north positive) at each altitude; with `east`, instead of speed/direction",
    },
    ParamDoc {
        name: "east",
        unit: "m/s",
        doc: "east component of the wind (toward east positive) at each altitude; with `north`",
    },
    ParamDoc {
        name: "speed",
        unit: "m/s",
        doc: "wind speed >= 0 at each altitude; with `direction_from_deg`, instead of \
              north/east",
    },
    ParamDoc {
        name: "direction_from_deg",
        unit: "deg",
        doc: "meteorological wind direction at each altitude: where the wind blows FROM, \
              clockwise from true north (0 = from the north, blowing south; 270 = from the \
              west, blowing east); with `speed`",
    },
];

/// The kind `wind_profile`.
pub const WIND_PROFILE: KindInfo = KindInfo {
    name: "wind_profile",
    doc: "Horizontal wind in geodetic NED tabulated against geodetic altitude: the table is \
          north/east components (m/s) or speed (m/s) and meteorological direction_from_deg \
          (where the wind blows from, clockwise from north; 270 = from the west), converted to \
          components once. Linear interpolation in altitude on the components (a shear \
          through zero does not sweep the direction); the end rows are held outside the \
          table. Output wind_ned: the air's velocity relative to the Earth, down component 0.",
    params: WIND_PARAMS,
    // NESC case 8: V_east = 0.003 h - 20 ft/s (-20 ft/s at sea level, +70 ft/s at 30 000 ft).
    example_params: r#"{"altitude": [0.0, 9144.0], "north": [0.0, 0.0], "east": [-6.096, 21.336]}"#,
    create: WindProfile::create,
};

/// The kind `still_air`.
pub const STILL_AIR: KindInfo = KindInfo {
    name: "still_air",
    doc: "No wind: the air is at rest relative to the Earth (wind_ned = 0 at every altitude). \
          No inputs, no parameters.",
    params: &[],
    example_params: "{}",
    create: StillAir::create,
};

/// `(sin, cos)` of an angle in degrees, exact at multiples of 90 deg.
///
/// The angle is reduced exactly to `90 q + x` with `|x| <= 45` (`rem_euclid` by 360 is exact,
/// and `r - 90 q` is exact by Sterbenz's lemma since `r` and `90 q` are within a factor 2 of
/// each other when `q >= 1`), so that 270 deg gives (-1, 0) and not (-1, -1.8e-16).
pub fn sin_cos_deg(deg: f64) -> (f64, f64) {
    let r = deg.rem_euclid(360.0);
    let q = (r / 90.0).round();
    let (s, c) = (r - 90.0 * q).to_radians().sin_cos();
    // q is 0..=4 (4 when r rounds up to 360).
    match q as i64 % 4 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// North and east components (m/s) of a wind of `speed` blowing FROM `direction_from_deg`
/// (meteorological convention, clockwise from north). The air moves toward the opposite
/// direction: from 270 deg (west) it moves east, `[0, speed]`.
pub fn components_from_speed_direction(speed: f64, direction_from_deg: f64) -> [f64; 2] {
    let (s, c) = sin_cos_deg(direction_from_deg);
    // `+ 0.0` turns the -0.0 of a cardinal direction into +0.0.
    [-speed * c + 0.0, -speed * s + 0.0]
}

/// A horizontal wind table: north and east components against geodetic altitude.
#[derive(Clone, Debug, PartialEq)]
pub struct WindTable {
    altitude: Vec<f64>,
    north: Vec<f64>,
    east: Vec<f64>,
}

fn parameter(message: String) -> ModelError {
    ModelError::parameter(message)
}

fn check_altitudes(altitude: &[f64]) -> Result<(), ModelError> {
    if altitude.is_empty() {
        return Err(parameter(
            "parameter `altitude` needs at least 1 entry (m)".to_string(),
        ));
    }
    for (i, &h) in altitude.iter().enumerate() {
        if !h.is_finite() {
            return Err(parameter(format!(
                "parameter `altitude`: entry {i} must be a finite number of m, got {h}"
            )));
        }
    }
    for (i, pair) in altitude.windows(2).enumerate() {
        let step = pair[1] - pair[0];
        if !(step > 0.0 && step.is_finite()) {
            return Err(parameter(format!(
                "parameter `altitude` must be strictly increasing: entry {} ({} m) does not \
                 exceed entry {i} ({} m)",
                i + 1,
                pair[1],
                pair[0]
            )));
        }
    }
    Ok(())
}

fn check_column(name: &str, values: &[f64], rows: usize, unit: &str) -> Result<(), ModelError> {
    if values.len() != rows {
        return Err(parameter(format!(
            "parameter `{name}` has {} entries but `altitude` has {rows}",
            values.len()
        )));
    }
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(parameter(format!(
            "parameter `{name}`: entry {i} must be a finite number of {unit}, got {v}"
        )));
    }
    Ok(())
}

impl WindTable {
    /// A table of north and east components (m/s) at strictly increasing `altitude` (m).
    pub fn from_components(
        altitude: Vec<f64>,
        north: Vec<f64>,
        east: Vec<f64>,
    ) -> Result<Self, ModelError> {
        check_altitudes(&altitude)?;
        check_column("north", &north, altitude.len(), "m/s")?;
        check_column("east", &east, altitude.len(), "m/s")?;
        Ok(WindTable {
            altitude,
            north,
            east,
        })
    }

    /// A table of speeds (m/s, >= 0) and meteorological directions (deg, where the wind blows
    /// from) at strictly increasing `altitude` (m), converted to components here.
    pub fn from_speed_direction(
        altitude: Vec<f64>,
        speed: Vec<f64>,
        direction_from_deg: Vec<f64>,
    ) -> Result<Self, ModelError> {
        check_altitudes(&altitude)?;
        check_column("speed", &speed, altitude.len(), "m/s")?;
        check_column(
            "direction_from_deg",
            &direction_from_deg,
            altitude.len(),
            "deg",
        )?;
        if let Some((i, v)) = speed.iter().enumerate().find(|(_, v)| **v < 0.0) {
            return Err(parameter(format!(
                "parameter `speed`: entry {i} must be >= 0 m/s (the direction says where the \
                 wind blows from), got {v}"
            )));
        }
        let (north, east) = speed
            .iter()
            .zip(&direction_from_deg)
            .map(|(&s, &d)| {
                let [n, e] = components_from_speed_direction(s, d);
                (n, e)
            })
            .unzip();
        Ok(WindTable {
            altitude,
            north,
            east,
        })
    }

    /// North and east wind (m/s) at geodetic altitude `h` (m): linear in `h` on the components
    /// between rows, the end rows held outside the table. NaN gives NaN.
    pub fn at(&self, h: f64) -> [f64; 2] {
        let a = &self.altitude;
        let last = a.len() - 1; // at least one row (checked at construction)
        if h.is_nan() {
            return [f64::NAN; 2];
        }
        if h <= a[0] {
            return [self.north[0], self.east[0]];
        }
        if h >= a[last] {
            return [self.north[last], self.east[last]];
        }
        // a[0] < h < a[last]: the first row above h is in 1..=last.
        let i = a.partition_point(|&x| x <= h);
        let t = (h - a[i - 1]) / (a[i] - a[i - 1]);
        let lerp = |c: &[f64]| c[i - 1] + t * (c[i] - c[i - 1]);
        [lerp(&self.north), lerp(&self.east)]
    }
}

/// An instance of kind `wind_profile`.
pub struct WindProfile {
    altitude: Input,
    wind: Output,
    table: WindTable,
}

fn declare_wind(d: &mut Declarer, doc: &str) -> Output {
    d.port("wind_ned", 3, "m/s", "ned", doc).output()
}

impl WindProfile {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, "wind_profile", WIND_PARAMS)?;
        d.time_invariant();
        let altitude: Vec<f64> = p.required("altitude")?;
        let north: Option<Vec<f64>> = p.optional("north")?;
        let east: Option<Vec<f64>> = p.optional("east")?;
        let speed: Option<Vec<f64>> = p.optional("speed")?;
        let direction: Option<Vec<f64>> = p.optional("direction_from_deg")?;
        let components = north.is_some() || east.is_some();
        let polar = speed.is_some() || direction.is_some();
        let table = match (components, polar) {
            (true, true) => {
                return Err(parameter(
                    "give the wind either as `north` and `east` or as `speed` and \
                     `direction_from_deg`, not both"
                        .to_string(),
                ))
            }
            (false, false) => {
                return Err(parameter(
                    "missing wind: give `north` and `east` (m/s), or `speed` (m/s) and \
                     `direction_from_deg` (deg), one entry per `altitude`"
                        .to_string(),
                ))
            }
            (true, false) => {
                let missing = |name: &str| {
                    parameter(format!(
                        "missing parameter `{name}`: `north` and `east` go together"
                    ))
                };
                WindTable::from_components(
                    altitude,
                    north.ok_or_else(|| missing("north"))?,
                    east.ok_or_else(|| missing("east"))?,
                )?
            }
            (false, true) => {
                let missing = |name: &str| {
                    parameter(format!(
                        "missing parameter `{name}`: `speed` and `direction_from_deg` go \
                         together"
                    ))
                };
                WindTable::from_speed_direction(
                    altitude,
                    speed.ok_or_else(|| missing("speed"))?,
                    direction.ok_or_else(|| missing("direction_from_deg"))?,
                )?
            }
        };
        let altitude = d.input(
            "geodetic_altitude",
            "m",
            "height above the Earth ellipsoid at which the wind table is read, m",
        );
        let wind = declare_wind(
            d,
            "wind: velocity of the air relative to the Earth, geodetic NED axes, m/s \
             (interpolated north/east table, down component 0)",
        );
        Ok(Box::new(WindProfile {
            altitude,
            wind,
            table,
        }))
    }
}

impl Model for WindProfile {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let h = io.scalar(self.altitude);
        if !h.is_finite() {
            return Err(ModelError::domain(
                "geodetic_altitude is not finite: no wind",
            ));
        }
        let [n, e] = self.table.at(h);
        io.set(self.wind, &[n, e, 0.0]);
        Ok(())
    }
}

/// An instance of kind `still_air`.
pub struct StillAir {
    wind: Output,
}

impl StillAir {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        Params::new(ctx.params, "still_air", &[])?;
        d.time_invariant();
        let wind = declare_wind(
            d,
            "wind: velocity of the air relative to the Earth, geodetic NED axes, m/s \
             (always zero: still air)",
        );
        Ok(Box::new(StillAir { wind }))
    }
}

impl Model for StillAir {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        io.set(self.wind, &[0.0; 3]);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::json;

    const FT: f64 = 0.3048;

    fn create(kind: &str, params: serde_json::Value) -> Result<StaticInstance, ModelError> {
        rts_plugin_api::testing::create(&LIBRARY, kind, params.clone())
    }

    fn profile(params: serde_json::Value) -> StaticInstance {
        create("wind_profile", params).unwrap()
    }

    fn evaluate(inst: &StaticInstance, inputs: &[f64]) -> Result<[f64; 3], ModelError> {
        let mut outputs = [f64::NAN; 3];
        inst.derivatives(Buffers {
            time: 0.0,
            stage: 0,
            inputs,
            states: &mut [],
            outputs: &mut outputs,
            derivatives: &mut [],
        })?;
        Ok(outputs)
    }

    fn wind_at(inst: &StaticInstance, h: f64) -> [f64; 3] {
        evaluate(inst, &[h]).unwrap()
    }

    /// NESC case 8: V_east = 0.003 h - 20 ft/s, given by its values at 0 and 30 000 ft.
    fn case8_components() -> StaticInstance {
        profile(json!({
            "altitude": [0.0, 30_000.0 * FT],
            "north": [0.0, 0.0],
            "east": [-20.0 * FT, 70.0 * FT],
        }))
    }

    fn parameter_error(kind: &str, params: serde_json::Value, needle: &str) {
        let err = create(kind, params.clone()).err().unwrap();
        assert_eq!(err.kind, ErrorKind::Parameter, "{params}");
        assert!(err.message.contains(needle), "{params}: {}", err.message);
    }

    #[test]
    fn ports_follow_the_contract() {
        let ports = |inst: &StaticInstance| -> Vec<(String, PortRole, u32, String, String, u32)> {
            inst.declaration()
                .ports
                .iter()
                .map(|p| {
                    assert!(!p.doc.is_empty());
                    (
                        p.name.clone(),
                        p.role,
                        p.size,
                        p.unit.clone(),
                        p.frame.clone(),
                        p.stage,
                    )
                })
                .collect()
        };
        let s = |x: &str| x.to_string();
        assert_eq!(
            ports(&case8_components()),
            vec![
                (
                    s("geodetic_altitude"),
                    PortRole::Input,
                    1,
                    s("m"),
                    s("none"),
                    0
                ),
                (s("wind_ned"), PortRole::Output, 3, s("m/s"), s("ned"), 0),
            ]
        );
        assert_eq!(
            ports(&create("still_air", json!({})).unwrap()),
            vec![(s("wind_ned"), PortRole::Output, 3, s("m/s"), s("ned"), 0)]
        );
    }

    /// Linear on the components between rows, exact at the rows. The first checks use
    /// dyadic fractions of the segment and small integers, so every operation is exact and the
    /// comparison is bit-for-bit.
    #[test]
    fn interpolation_is_linear_in_the_components() {
        let inst = profile(json!({
            "altitude": [0.0, 1000.0, 3000.0],
            "north": [0.0, 10.0, -10.0],
            "east": [5.0, 5.0, 25.0],
        }));
        assert_eq!(wind_at(&inst, 0.0), [0.0, 5.0, 0.0]);
        assert_eq!(wind_at(&inst, 1000.0), [10.0, 5.0, 0.0]);
        assert_eq!(wind_at(&inst, 3000.0), [-10.0, 25.0, 0.0]);
        assert_eq!(wind_at(&inst, 500.0), [5.0, 5.0, 0.0]);
        assert_eq!(wind_at(&inst, 750.0), [7.5, 5.0, 0.0]);
        assert_eq!(wind_at(&inst, 2000.0), [0.0, 15.0, 0.0]);
        assert_eq!(wind_at(&inst, 2500.0), [-5.0, 20.0, 0.0]);
        // A non-dyadic point: t = 234.5/2000 = 0.11725, north = 10 - 20 t = 7.655,
        // east = 5 + 20 t = 7.345. One rounding each in t, the product and the sum, on values
        // below 16: 4 ulp of 16 (1.4e-14 m/s) bounds it.
        let w = wind_at(&inst, 1234.5);
        assert!((w[0] - 7.655).abs() <= 4.0 * 16.0 * f64::EPSILON, "{w:?}");
        assert!((w[1] - 7.345).abs() <= 4.0 * 16.0 * f64::EPSILON, "{w:?}");
        assert_eq!(w[2], 0.0);
    }

    #[test]
    fn end_rows_are_held_outside_the_table() {
        let inst = profile(json!({
            "altitude": [1000.0, 2000.0],
            "north": [1.0, 3.0],
            "east": [-2.0, 4.0],
        }));
        for h in [999.999, 0.0, -1000.0, -1.0e6] {
            assert_eq!(wind_at(&inst, h), [1.0, -2.0, 0.0], "h = {h}");
        }
        for h in [2000.001, 1.0e4, 1.0e7] {
            assert_eq!(wind_at(&inst, h), [3.0, 4.0, 0.0], "h = {h}");
        }
        // A one-row table is a steady wind: NESC case 7, 20 ft/s from due west.
        let inst = profile(json!({
            "altitude": [0.0], "speed": [20.0 * FT], "direction_from_deg": [270.0]
        }));
        for h in [-1000.0, 0.0, 4963.6, 9144.0, 86_000.0] {
            assert_eq!(wind_at(&inst, h), [0.0, 20.0 * FT, 0.0], "h = {h}");
        }
    }

    /// NESC case 8's law V_east = 0.003 h - 20 ft/s is linear in h, so the two-point table
    /// through its values at 0 and 30 000 ft reproduces it at every altitude in between up to
    /// rounding: t = h/9144 (1 rounding), times 27.432 (itself 21.336 + 6.096 rounded, and the
    /// product rounded), plus -6.096: 4 roundings of values up to 28 m/s, bounded by
    /// 8 ulp of 32 (5.7e-14 m/s; measured max 7.1e-15). North stays exactly 0 (0 + t * 0) and
    /// the wind turns from east to west through calm at 6 666.7 ft, with no north component.
    #[test]
    fn nesc_case_8_shear_through_zero_is_reproduced_without_direction_sweep() {
        let inst = case8_components();
        let law = |h_ft: f64| (0.003 * h_ft - 20.0) * FT;
        let mut altitudes_ft: Vec<f64> = (0..=120).map(|k| 250.0 * k as f64).collect();
        // The calm altitude, NESC's end altitude (case 8 at 30 s) and sim_04's at 15 s.
        altitudes_ft.extend([20_000.0 / 3.0, 16_291.00, 26_441.348_724_6]);
        for h_ft in altitudes_ft {
            let w = wind_at(&inst, h_ft * FT);
            assert_eq!(w[0], 0.0, "north at {h_ft} ft");
            assert_eq!(w[2], 0.0, "down at {h_ft} ft");
            let err = (w[1] - law(h_ft)).abs();
            assert!(err <= 8.0 * 32.0 * f64::EPSILON, "east at {h_ft} ft: {w:?}");
            // The sign follows the law: toward the west below the calm, east above it.
            if h_ft < 6666.0 {
                assert!(w[1] < 0.0);
            } else if h_ft > 6667.0 {
                assert!(w[1] > 0.0);
            }
        }
        // The README's quoted points: 70 ft/s east at 30 000 ft, 20 ft/s west at sea level.
        assert_eq!(wind_at(&inst, 30_000.0 * FT), [0.0, 70.0 * FT, 0.0]);
        assert_eq!(wind_at(&inst, 0.0), [0.0, -20.0 * FT, 0.0]);
        assert!(wind_at(&inst, 20_000.0 / 3.0 * FT)[1].abs() < 1e-14);

        // The same shear as speed/direction: 20 ft/s from the east (90) at sea level, 70 ft/s
        // from the west (270) at 30 000 ft. The conversion is exact at cardinal directions, so
        // the component table is the same bit for bit, and so is every interpolated value;
        // interpolating the direction instead would turn it through 180 (a north wind).
        let polar = profile(json!({
            "altitude": [0.0, 30_000.0 * FT],
            "speed": [20.0 * FT, 70.0 * FT],
            "direction_from_deg": [90.0, 270.0],
        }));
        for k in 0..=60 {
            let h = 500.0 * k as f64 * FT;
            assert_eq!(wind_at(&polar, h), wind_at(&inst, h), "h = {h} m");
        }
    }

    /// Meteorological convention: the direction is where the wind comes from, so the
    /// components point the other way. Exact at multiples of 90 deg (see `sin_cos_deg`).
    #[test]
    fn speed_direction_converts_to_components() {
        let c = components_from_speed_direction;
        assert_eq!(c(10.0, 270.0), [0.0, 10.0]); // from the west: blowing east
        assert_eq!(c(10.0, 90.0), [0.0, -10.0]); // from the east: blowing west
        assert_eq!(c(10.0, 0.0), [-10.0, 0.0]); // from the north: blowing south
        assert_eq!(c(10.0, 180.0), [10.0, 0.0]); // from the south: blowing north
        assert_eq!(c(10.0, 360.0), c(10.0, 0.0));
        assert_eq!(c(10.0, -90.0), c(10.0, 270.0));
        assert_eq!(c(10.0, 630.0), c(10.0, 270.0));
        assert_eq!(c(0.0, 123.0), [0.0, 0.0]);
        // No negative zeros at the cardinal points.
        assert!(c(10.0, 270.0)[0].is_sign_positive());
        // Off-axis: from the south-west (225) blows north-east; from 30 deg blows toward
        // 210 deg. sin/cos of a reduced angle <= 45 deg are within 1 ulp, times 10: 1e-14.
        let s = 10.0 / 2f64.sqrt();
        let [n, e] = c(10.0, 225.0);
        assert!((n - s).abs() < 1e-14 && (e - s).abs() < 1e-14, "{n} {e}");
        let [n, e] = c(10.0, 30.0);
        assert!((n + 10.0 * 3f64.sqrt() / 2.0).abs() < 1e-14, "{n}");
        assert!((e + 5.0).abs() < 1e-14, "{e}");
        let [n, e] = c(10.0, 300.0); // from WNW: toward ESE, north -5, east +8.66
        assert!((n + 5.0).abs() < 1e-14 && (e - 5.0 * 3f64.sqrt()).abs() < 1e-14);

        // Through the model: 270 deg from => +east.
        let inst = profile(json!({
            "altitude": [0.0, 1000.0],
            "speed": [4.0, 8.0],
            "direction_from_deg": [270.0, 270.0],
        }));
        assert_eq!(wind_at(&inst, 500.0), [0.0, 6.0, 0.0]);
    }

    #[test]
    fn still_air_is_zero() {
        let inst = create("still_air", json!({})).unwrap();
        assert_eq!(evaluate(&inst, &[]).unwrap(), [0.0; 3]);
        // Null params mean none.
        create("still_air", serde_json::Value::Null).unwrap();
    }

    #[test]
    fn non_finite_altitude_is_a_domain_error() {
        let inst = case8_components();
        for h in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let err = evaluate(&inst, &[h]).unwrap_err();
            assert_eq!(err.kind, ErrorKind::Domain, "h = {h}");
            assert!(err.message.contains("geodetic_altitude"), "{}", err.message);
        }
    }

    #[test]
    fn parameter_errors_name_the_parameter() {
        let k = "wind_profile";
        parameter_error(k, json!({"north": [0.0], "east": [1.0]}), "`altitude`");
        parameter_error(
            k,
            json!({"altitude": [], "north": [], "east": []}),
            "`altitude` needs at least 1 entry",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0, 0.0], "north": [0.0, 0.0], "east": [1.0, 1.0]}),
            "`altitude` must be strictly increasing",
        );
        parameter_error(
            k,
            json!({"altitude": [10.0, 0.0], "north": [0.0, 0.0], "east": [1.0, 1.0]}),
            "`altitude` must be strictly increasing",
        );
        parameter_error(
            k,
            json!({"altitude": 0.0, "north": [0.0], "east": [1.0]}),
            "`altitude`",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0, "1"], "north": [0.0, 0.0], "east": [1.0, 1.0]}),
            "`altitude`",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0, 1.0], "north": [0.0, 0.0], "east": [1.0]}),
            "`east` has 1 entries but `altitude` has 2",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0], "north": [0.0]}),
            "missing parameter `east`",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0], "east": [0.0]}),
            "missing parameter `north`",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0], "speed": [1.0]}),
            "missing parameter `direction_from_deg`",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0], "direction_from_deg": [1.0]}),
            "missing parameter `speed`",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0], "speed": [-1.0], "direction_from_deg": [270.0]}),
            "`speed`: entry 0 must be >= 0",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0, 1.0], "speed": [1.0, 2.0], "direction_from_deg": [270.0]}),
            "`direction_from_deg` has 1 entries",
        );
        parameter_error(
            k,
            json!({"altitude": [0.0], "north": [0.0], "east": [1.0], "speed": [1.0],
                   "direction_from_deg": [270.0]}),
            "not both",
        );
        parameter_error(k, json!({"altitude": [0.0]}), "missing wind");
        parameter_error(
            k,
            json!({"altitude": [0.0], "north": [0.0], "east": [1.0], "down": [0.0]}),
            "unknown parameter `down`",
        );
        parameter_error(
            "still_air",
            json!({"speed": [1.0]}),
            "unknown parameter `speed`",
        );
    }
}
