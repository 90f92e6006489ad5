//! The flight-model JSON format.
//!
//! Every object is parsed with `deny_unknown_fields`, so that a misspelt key is an error with
//! its line and column, never a silently ignored setting. Maps keep their JSON order (the order
//! of models breaks ties in the call order).

use std::path::{Path, PathBuf};

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// A flight model.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightModel {
    /// One line naming the flight.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Plugin libraries to load: short names looked up on the plugin path (`environment`), or
    /// paths relative to the flight-model file.
    pub plugins: Vec<String>,
    /// Earth constants, stated explicitly by every flight model.
    pub earth: EarthConstants,
    /// Integrator settings.
    pub integrator: IntegratorConfig,
    /// Time at the start of the flight, s.
    #[serde(default)]
    pub start_time: f64,
    /// Models of a single-body flight (use `bodies` for several).
    #[serde(default)]
    pub models: IndexMap<String, ModelSpec>,
    /// Explicit connections of a single-body flight: `"reader.port": "writer.port"`.
    #[serde(default)]
    pub connect: IndexMap<String, String>,
    /// Phases of a single-body flight.
    #[serde(default)]
    pub phases: Vec<PhaseSpec>,
    /// The bodies of a multi-body flight, each with its models, connections and phases.
    #[serde(default)]
    pub bodies: IndexMap<String, BodySpec>,
    /// What to write.
    #[serde(default)]
    pub output: OutputConfig,
    /// Monte Carlo campaign (`rts mc`): dispersions and summary variables, checked by
    /// [`crate::mc::spec`]; a single run ignores it.
    #[serde(default)]
    pub monte_carlo: Option<serde_json::Value>,
    /// Launch epoch: the UTC of simulation time t = 0 and the Earth rotation angle then,
    /// which ties the inertial frame to the sky (absent: the angle is 0, ECI = ECEF at t = 0).
    #[serde(default)]
    pub epoch: Option<Epoch>,
}

impl FlightModel {
    /// Earth rotation angle theta0 at simulation time t = 0, rad: the angle of the ECEF x axis
    /// from the ECI x axis about Z (`C_EI(t) = R3(theta0 + Omega t)`); 0 without an epoch.
    pub fn earth_rotation_angle(&self) -> f64 {
        self.epoch.as_ref().map_or(0.0, |e| e.earth_rotation_angle)
    }
}

/// The launch epoch (`"epoch": {"utc": "2026-12-14T12:00:00Z", "earth_rotation_angle_deg":
/// 80.6}`), checked when the flight model is read.
///
/// `utc` is the instant of simulation time t = 0 (the launch when `start_time` is 0, the
/// default), RFC 3339 (`Z` or a numeric offset, converted to UTC). The Earth rotation angle
/// theta0 of that instant is computed by [`earth_rotation_angle`] (IERS Conventions 2010
/// eq. 5.15) with UT1 taken equal to UTC: |UT1 - UTC| < 0.9 s since 1972 (kept so by leap
/// seconds), an angle error below 0.9 s x 360.9856 deg/day = 3.8e-3 deg (6.6e-5 rad, 0.42 km
/// along the equator). `earth_rotation_angle_deg` overrides the computed angle (deg, in
/// [-360, 360]), e.g. with UT1 from IERS Bulletin A or a value from another tool.
///
/// The ECI frame it defines (`C_EI(t) = R3(theta0 + Omega t)`, polar motion neglected) has Z
/// along the Earth's spin axis of date (the CIP) and X toward the Celestial Intermediate
/// Origin, the point the Earth rotation angle is measured from: the CIRS, a frame of date
/// with no precession-nutation model applied. The CIO does not rotate about the pole with
/// respect to the J2000 (GCRS) axes, so the approximation against J2000 is the tilt of the
/// pole of date, the precession in declination of 20.0 arcsec a year since 2000 (0.15 deg in
/// 2026) plus nutation (within 20 arcsec): a RAAN here is a J2000 one to about that angle for
/// moderate inclinations (more near i = 0, where the node is ill-defined). It is not an
/// equinox-based RAAN of date: the CIO is the equation of the origins away from the true
/// equinox, 46.1 arcsec a year since 2000 (0.33 deg in 2026) plus the equation of the
/// equinoxes (within 18 arcsec).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "EpochSpec")]
pub struct Epoch {
    /// The UTC instant of t = 0, as written in the flight model (RFC 3339).
    pub utc: String,
    /// Unix time of `utc`, s (leap seconds not counted, as in UTC day numbering).
    pub unix_seconds: i64,
    /// Nanoseconds after `unix_seconds`.
    pub nanoseconds: u32,
    /// Earth rotation angle theta0 at t = 0, rad: the override, or the angle of `utc`
    /// (UT1 = UTC) in [0, 2 pi).
    pub earth_rotation_angle: f64,
    /// Whether `earth_rotation_angle_deg` gave it (else it is computed from `utc`).
    pub overridden: bool,
}

/// The `epoch` object as written (values checked by hand, so that every error names its
/// field).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct EpochSpec {
    /// UTC of t = 0, RFC 3339.
    utc: serde_json::Value,
    /// Earth rotation angle at t = 0, deg (overrides the angle of `utc`).
    #[serde(default)]
    earth_rotation_angle_deg: Option<serde_json::Value>,
}

impl TryFrom<EpochSpec> for Epoch {
    type Error = String;

    fn try_from(spec: EpochSpec) -> Result<Self, String> {
        use time::format_description::well_known::Rfc3339;
        let serde_json::Value::String(utc) = spec.utc else {
            return Err(format!(
                "epoch.utc must be a string, an RFC 3339 UTC date and time such as \
                 \"2026-12-14T12:00:00Z\", got {}",
                spec.utc
            ));
        };
        let instant = time::OffsetDateTime::parse(&utc, &Rfc3339).map_err(|e| {
            format!(
                "epoch.utc `{utc}` is not an RFC 3339 date and time such as \
                 2026-12-14T12:00:00Z ({e})"
            )
        })?;
        let unix_seconds = instant.unix_timestamp();
        let nanoseconds = instant.nanosecond();
        let (earth_rotation_angle, overridden) = match spec.earth_rotation_angle_deg {
            None => (earth_rotation_angle(unix_seconds, nanoseconds), false),
            Some(value) => match value.as_f64() {
                Some(deg) if deg.is_finite() && (-360.0..=360.0).contains(&deg) => {
                    (deg.to_radians(), true)
                }
                _ => {
                    return Err(format!(
                        "epoch.earth_rotation_angle_deg must be a number of degrees in \
                         [-360, 360], got {value}"
                    ))
                }
            },
        };
        Ok(Epoch {
            utc,
            unix_seconds,
            nanoseconds,
            earth_rotation_angle,
            overridden,
        })
    }
}

/// Unix time of J2000.0 as a UT instant, 2000-01-01T12:00:00, s (JD 2451545.0).
const J2000_UNIX_SECONDS: i64 = 946_728_000;

/// Earth rotation angle, rad in [0, 2 pi), of the UT1 instant `unix_seconds` + `nanoseconds`
/// (counted as Unix time: 86 400 s a day), IERS Conventions 2010 eq. 5.15:
///
/// ```text
/// ERA = 2 pi (0.7790572732640 + 1.00273781191135448 Tu),  Tu = JD_UT1 - 2451545.0
/// ```
///
/// evaluated as SOFA's `iauEra00` does, `2 pi (frac(Tu) + 0.7790572732640 +
/// 0.00273781191135448 Tu)` (the whole days of 1.0 Tu are whole turns), with Tu split into
/// whole days (exact) and the fraction of the day, so that the result keeps f64 precision
/// (about 1e-14 rad over centuries).
pub fn earth_rotation_angle(unix_seconds: i64, nanoseconds: u32) -> f64 {
    let since_j2000 = unix_seconds - J2000_UNIX_SECONDS;
    let days = since_j2000.div_euclid(86_400);
    let seconds_of_day = since_j2000.rem_euclid(86_400) as f64 + f64::from(nanoseconds) * 1e-9;
    let fraction = seconds_of_day / 86_400.0;
    let tu = days as f64 + fraction;
    let turns = (fraction + 0.779_057_273_264_0 + 0.002_737_811_911_354_48 * tu).rem_euclid(1.0);
    std::f64::consts::TAU * turns
}

/// Earth constants (WGS-84 for instance); no defaults, so every flight model says which set
/// it flies.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EarthConstants {
    /// Equatorial radius a, m.
    pub semi_major_axis: f64,
    /// Flattening f (0 for a sphere).
    pub flattening: f64,
    /// Gravitational parameter GM, m^3/s^2.
    pub gm: f64,
    /// Second zonal harmonic J2 (0 for a homogeneous sphere).
    pub j2: f64,
    /// Rotation rate Omega about the ECEF z axis, rad/s (0 for a non-rotating Earth).
    pub rotation_rate: f64,
}

/// Integration method.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Adaptive Dormand-Prince 5(4) with dense output.
    Dopri5,
    /// Classic fixed-step fourth-order Runge-Kutta.
    Rk4,
}

/// Integrator settings.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorConfig {
    /// Method.
    pub method: Method,
    /// Relative tolerance (dopri5).
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Absolute tolerances per state (`"motion.position": 1e-6`), in the state's unit;
    /// overrides the model's declared default.
    #[serde(default)]
    pub atol: IndexMap<String, f64>,
    /// Initial step, s (default: chosen by the integrator).
    #[serde(default)]
    pub h_init: Option<f64>,
    /// Smallest step, s; an error below it (default 1e-12 s).
    #[serde(default)]
    pub h_min: Option<f64>,
    /// Largest step, s (default: unlimited).
    #[serde(default)]
    pub h_max: Option<f64>,
    /// Fixed step of rk4, s.
    #[serde(default)]
    pub step: Option<f64>,
    /// Most steps per phase (default 10 000 000).
    #[serde(default)]
    pub max_steps: Option<u64>,
    /// Which models run at the integrator's trial stages.
    #[serde(default)]
    pub stage_models: StageModels,
    /// How the integration lands on a crossing that ends a phase.
    #[serde(default)]
    pub event_landing: EventLanding,
}

/// Where the state at a phase-ending crossing comes from.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum EventLanding {
    /// Integrate again from the start of the step that contains the crossing to its time
    /// (default): the state at the event is the end of a step, as accurate as any, also when
    /// the step spanned a jump of the derivatives that no breakpoint announced.
    #[default]
    Step,
    /// The dense output of the step that contains the crossing, at its time (as MATLAB's
    /// ode45 and RocketPy land on events): no re-integration (about 7 evaluations fewer per
    /// event), an error of the order of the step's local error (DOPRI5's 4th-order
    /// interpolant, the one the crossing was located on). dopri5 only.
    DenseOutput,
}

/// Which models run at the integrator's trial stages.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum StageModels {
    /// Those the state derivatives need (default); the others (outputs for the time history,
    /// conditions, telemetry) run at accepted steps, output rows and event location, so their
    /// domain errors end the run there instead of shrinking the step.
    #[default]
    Derivatives,
    /// Every enabled model, at every stage.
    All,
}

/// One model instance.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// Model kind (`us76`).
    pub kind: String,
    /// Library providing the kind, when several loaded libraries do.
    #[serde(default)]
    pub library: Option<String>,
    /// Parameters of the kind.
    #[serde(default = "empty_object")]
    pub params: serde_json::Value,
}

fn empty_object() -> serde_json::Value {
    serde_json::Value::Object(serde_json::Map::new())
}

/// One body of a multi-body flight.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// The event of another body at which this one starts (a separation): dormant until then,
    /// it starts at that event's time, and its `connect` may read that body's variables at
    /// the event into initial inputs (`"<body>.<instance>.<port>"`). Absent: it starts at
    /// `start_time`.
    #[serde(default)]
    pub separates_from: Option<SeparatesFrom>,
    /// Its models.
    pub models: IndexMap<String, ModelSpec>,
    /// Its explicit connections.
    #[serde(default)]
    pub connect: IndexMap<String, String>,
    /// Its phases.
    pub phases: Vec<PhaseSpec>,
}

/// Where a separated body starts.
#[derive(Debug, Clone, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct SeparatesFrom {
    /// The body it separates from, listed before it.
    pub body: String,
    /// That body's event (`phase:<name>`).
    pub event: String,
}

/// Which models a phase enables.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum PhaseModels {
    /// `"all"`.
    All(String),
    /// A list of instance names.
    List(Vec<String>),
}

/// A phase: a set of enabled models, ended by a condition.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// Phase name.
    pub name: String,
    /// Enabled models (default: all).
    #[serde(default)]
    pub models: Option<PhaseModels>,
    /// What ends the phase.
    pub until: Condition,
    /// Largest step in this phase, s (overrides the integrator's).
    #[serde(default)]
    pub h_max: Option<f64>,
}

/// Direction of a crossing.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CrossingDirection {
    /// Rising through the value.
    Up,
    /// Falling through the value.
    Down,
    /// Either.
    Either,
}

/// A phase-ending condition.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged, deny_unknown_fields)]
pub enum Condition {
    /// At a known time, s (the paper's sequence of events).
    Time {
        /// Simulation time, s.
        time: f64,
    },
    /// When `variable` (element `index`, default 0) crosses `crosses` in `direction`.
    Crossing {
        /// Global variable name (`out.altitude`).
        variable: String,
        /// Element of a vector variable.
        #[serde(default)]
        index: usize,
        /// Threshold, in the variable's unit.
        crosses: f64,
        /// Direction.
        direction: CrossingDirection,
    },
    /// When a model's event indicator fires (`rail.exit`).
    Event {
        /// Event indicator name `<instance>.<port>`.
        event: String,
    },
    /// At the first of its conditions to fire (ties in JSON order).
    Any {
        /// The conditions.
        any: Vec<Condition>,
    },
    /// When every one of its conditions has fired; a member that has fired stays fired.
    All {
        /// The conditions.
        all: Vec<Condition>,
    },
    /// At the time of an earlier event of this body (`phase:boost`), or of its start
    /// (`start`), plus `delay`.
    After {
        /// Event name `phase:<name>` of a phase listed before this one, or `start`.
        after: String,
        /// Delay after the event, s (non-negative).
        delay: f64,
    },
}

impl Condition {
    /// Check the numbers of a condition and of every member of a combination.
    fn check(&self, phase: &str) -> Result<(), String> {
        match self {
            Condition::Time { time } if !time.is_finite() => {
                Err(format!("phase `{phase}`: time must be finite"))
            }
            Condition::After { delay, .. } if !(delay.is_finite() && *delay >= 0.0) => Err(
                format!("phase `{phase}`: delay must be finite and non-negative, got {delay}"),
            ),
            Condition::Any { any: list } | Condition::All { all: list } => {
                if list.is_empty() {
                    return Err(format!(
                        "phase `{phase}`: `any` and `all` need at least one condition"
                    ));
                }
                list.iter().try_for_each(|c| c.check(phase))
            }
            _ => Ok(()),
        }
    }
}

/// How CSV columns are named.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ColumnNames {
    /// `instance.port [unit]` (default).
    #[default]
    Qualified,
    /// The bare port name (`altitudeMsl_ft`), for comparison with files that use those names.
    Port,
}

/// What to write.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Interval of the CSV time history, s; rows are also written at every event.
    #[serde(default = "default_interval")]
    pub interval: f64,
    /// Variables to write: names or patterns with `*` (default: everything).
    #[serde(default = "all_variables")]
    pub variables: Vec<String>,
    /// Column naming.
    #[serde(default)]
    pub column_names: ColumnNames,
}

fn default_interval() -> f64 {
    0.1
}

fn all_variables() -> Vec<String> {
    vec!["*".to_string()]
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            interval: default_interval(),
            variables: all_variables(),
            column_names: ColumnNames::default(),
        }
    }
}

/// A flight model read from a file, with the file's path.
#[derive(Debug, Clone)]
pub struct LoadedFlightModel {
    /// The file.
    pub path: PathBuf,
    /// Its content.
    pub model: FlightModel,
}

impl LoadedFlightModel {
    /// The bodies of the flight, in order: the top-level single body (named `vehicle`) or the
    /// `bodies` map.
    pub fn bodies(&self) -> Vec<(String, BodySpec)> {
        let m = &self.model;
        if m.bodies.is_empty() {
            vec![(
                "vehicle".to_string(),
                BodySpec {
                    separates_from: None,
                    models: m.models.clone(),
                    connect: m.connect.clone(),
                    phases: m.phases.clone(),
                },
            )]
        } else {
            m.bodies
                .iter()
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect()
        }
    }
}

/// Read and check a flight-model file.
pub fn load(path: &Path) -> Result<LoadedFlightModel, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    parse(path, &text)
}

/// Parse and check flight-model text (`path` names it in errors).
pub fn parse(path: &Path, text: &str) -> Result<LoadedFlightModel, ConfigError> {
    let model: FlightModel = serde_json::from_str(text).map_err(|e| ConfigError::Json {
        path: path.to_path_buf(),
        line: e.line(),
        column: e.column(),
        message: strip_position(&e.to_string()),
    })?;
    let loaded = LoadedFlightModel {
        path: path.to_path_buf(),
        model,
    };
    check(&loaded)?;
    Ok(loaded)
}

fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message.to_string(),
    }
}

fn invalid(path: &Path, what: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        path: path.to_path_buf(),
        message: what.into(),
    }
}

fn check(loaded: &LoadedFlightModel) -> Result<(), ConfigError> {
    let path = &loaded.path;
    let m = &loaded.model;
    let e = &m.earth;
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(invalid(
                path,
                format!("earth.{name} must be positive, got {v}"),
            ))
        }
    };
    positive("semi_major_axis", e.semi_major_axis)?;
    positive("gm", e.gm)?;
    if !(e.flattening.is_finite() && (0.0..0.5).contains(&e.flattening)) {
        return Err(invalid(
            path,
            format!("earth.flattening must be in [0, 0.5), got {}", e.flattening),
        ));
    }
    if !(e.j2.is_finite() && e.rotation_rate.is_finite()) {
        return Err(invalid(
            path,
            "earth.j2 and earth.rotation_rate must be finite",
        ));
    }
    let single = !m.models.is_empty() || !m.phases.is_empty() || !m.connect.is_empty();
    if single && !m.bodies.is_empty() {
        return Err(invalid(
            path,
            "give either top-level `models`/`phases`/`connect` or `bodies`, not both",
        ));
    }
    let bodies = loaded.bodies();
    for (k, (body, spec)) in bodies.iter().enumerate() {
        if let Some(sep) = &spec.separates_from {
            let Some((_, parent)) = bodies[..k].iter().find(|(name, _)| *name == sep.body) else {
                let listed: Vec<&str> = bodies[..k].iter().map(|(n, _)| n.as_str()).collect();
                return Err(invalid(
                    path,
                    format!(
                        "body `{body}`: separates_from.body `{}` is not a body listed before \
                         it (listed before: [{}])",
                        sep.body,
                        listed.join(", ")
                    ),
                ));
            };
            let events: Vec<String> = parent
                .phases
                .iter()
                .map(|p| format!("phase:{}", p.name))
                .collect();
            if !events.contains(&sep.event) {
                return Err(invalid(
                    path,
                    format!(
                        "body `{body}`: separates_from.event `{}` is not an event of body `{}` \
                         (its events: [{}])",
                        sep.event,
                        sep.body,
                        events.join(", ")
                    ),
                ));
            }
        }
        if spec.models.is_empty() {
            return Err(invalid(path, format!("body `{body}` has no models")));
        }
        if spec.phases.is_empty() {
            return Err(invalid(path, format!("body `{body}` has no phases")));
        }
        for name in spec.models.keys() {
            if name == "sim" || name == "sum" || name.contains('.') || name.is_empty() {
                return Err(invalid(
                    path,
                    format!(
                        "model name `{name}` in body `{body}`: names must be non-empty, \
                         without dots, and not `sim` or `sum` (reserved)"
                    ),
                ));
            }
        }
        for p in &spec.phases {
            if let Some(PhaseModels::All(s)) = &p.models {
                if s != "all" {
                    return Err(invalid(
                        path,
                        format!(
                            "phase `{}`: models must be \"all\" or a list, got \"{s}\"",
                            p.name
                        ),
                    ));
                }
            }
            p.until.check(&p.name).map_err(|m| invalid(path, m))?;
            if let Some(h) = p.h_max {
                if !(h.is_finite() && h > 0.0) {
                    return Err(invalid(
                        path,
                        format!("phase `{}`: h_max must be positive", p.name),
                    ));
                }
            }
        }
    }
    let i = &m.integrator;
    let pos_opt = |name: &str, v: Option<f64>| match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(invalid(
            path,
            format!("integrator.{name} must be positive, got {x}"),
        )),
        _ => Ok(()),
    };
    pos_opt("rtol", i.rtol)?;
    pos_opt("h_init", i.h_init)?;
    pos_opt("h_min", i.h_min)?;
    pos_opt("h_max", i.h_max)?;
    pos_opt("step", i.step)?;
    match i.method {
        Method::Dopri5 if i.rtol.is_none() => {
            return Err(invalid(path, "integrator.rtol is required for dopri5"))
        }
        Method::Rk4 if i.step.is_none() => {
            return Err(invalid(path, "integrator.step is required for rk4"))
        }
        Method::Rk4 if i.event_landing == EventLanding::DenseOutput => {
            return Err(invalid(
                path,
                "integrator.event_landing `dense_output` needs method dopri5 \
                 (rk4's interpolant is cubic, less accurate than its steps)",
            ))
        }
        _ => {}
    }
    for (k, v) in &i.atol {
        if !(v.is_finite() && *v > 0.0) {
            return Err(invalid(
                path,
                format!("integrator.atol.{k} must be positive, got {v}"),
            ));
        }
    }
    if !(m.output.interval.is_finite() && m.output.interval > 0.0) {
        return Err(invalid(
            path,
            format!(
                "output.interval must be positive, got {}",
                m.output.interval
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"{
        "name": "t", "plugins": [],
        "earth": {"semi_major_axis": 6378137.0, "flattening": 0.0, "gm": 3.986e14, "j2": 0.0, "rotation_rate": 0.0},
        "integrator": {"method": "dopri5", "rtol": 1e-9},
        "models": {"a": {"kind": "k"}},
        "phases": [{"name": "p", "until": {"time": 1.0}}]
    }"#;

    #[test]
    fn minimal_model_parses_with_defaults() {
        let m = parse(Path::new("t.json"), MINIMAL).unwrap();
        assert_eq!(m.bodies().len(), 1);
        assert_eq!(m.model.output.interval, 0.1);
    }

    #[test]
    fn event_landing_defaults_to_a_step_and_dense_output_needs_dopri5() {
        let m = parse(Path::new("t.json"), MINIMAL).unwrap();
        assert_eq!(m.model.integrator.event_landing, EventLanding::Step);
        let dense = MINIMAL.replace(
            r#""rtol": 1e-9}"#,
            r#""rtol": 1e-9, "event_landing": "dense_output"}"#,
        );
        let m = parse(Path::new("t.json"), &dense).unwrap();
        assert_eq!(m.model.integrator.event_landing, EventLanding::DenseOutput);
        let rk4 = MINIMAL.replace(
            r#""method": "dopri5", "rtol": 1e-9}"#,
            r#""method": "rk4", "step": 0.01, "event_landing": "dense_output"}"#,
        );
        let err = parse(Path::new("t.json"), &rk4).unwrap_err().to_string();
        assert!(
            err.contains("t.json")
                && err.contains("event_landing `dense_output` needs method dopri5"),
            "{err}"
        );
        let unknown = MINIMAL.replace(
            r#""rtol": 1e-9}"#,
            r#""rtol": 1e-9, "event_landing": "near"}"#,
        );
        let err = parse(Path::new("t.json"), &unknown)
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown variant `near`"), "{err}");
    }

    /// Numbers parse to the nearest double, as Rust's own parser gives them (serde_json's
    /// `float_roundtrip`): without it 195.36363576470478 (NESC case 17's end of sustain in
    /// its summary) parses an ulp high. Regression: a test read that event time back from
    /// summary.json an ulp after the CSV's row at it.
    #[test]
    fn numbers_parse_to_the_nearest_double() {
        let text = "195.36363576470478";
        let want: f64 = text.parse().unwrap();
        let m = parse(
            Path::new("t.json"),
            &MINIMAL.replace(r#""time": 1.0"#, &format!(r#""time": {text}"#)),
        )
        .unwrap();
        let got = match &m.model.phases[0].until {
            Condition::Time { time } => *time,
            other => panic!("{other:?}"),
        };
        assert_eq!(got.to_bits(), want.to_bits());
        let value: f64 = serde_json::from_str(text).unwrap();
        assert_eq!(value.to_bits(), want.to_bits());
    }

    #[test]
    fn malformed_json_names_file_line_and_column() {
        let err = parse(Path::new("bad.json"), "{\n  \"name\": \"x\",\n  oops\n}").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("bad.json:3:3"), "{text}");
    }

    #[test]
    fn unknown_field_is_an_error() {
        let text = MINIMAL.replace("\"plugins\"", "\"plugns\": [], \"plugins\"");
        let err = parse(Path::new("t.json"), &text).unwrap_err().to_string();
        assert!(err.contains("unknown field `plugns`"), "{err}");
    }

    #[test]
    fn combinations_parse_and_their_members_are_checked() {
        let text = MINIMAL.replace(
            r#"{"time": 1.0}"#,
            r#"{"any": [{"all": [{"time": 1.0}, {"variable": "a.x", "crosses": 1.0,
                "direction": "up"}]}, {"after": "phase:p", "delay": 2.0}]}"#,
        );
        let m = parse(Path::new("t.json"), &text).unwrap();
        assert!(matches!(&m.model.phases[0].until, Condition::Any { any } if any.len() == 2));
        for (bad, message) in [
            (r#"{"any": []}"#, "need at least one condition"),
            (
                r#"{"all": [{"after": "phase:p", "delay": -1.0}]}"#,
                "delay must be",
            ),
        ] {
            let text = MINIMAL.replace(r#"{"time": 1.0}"#, bad);
            let err = parse(Path::new("t.json"), &text).unwrap_err().to_string();
            assert!(err.contains(message), "{err}");
        }
    }

    /// `"epoch"` added to [`MINIMAL`].
    fn with_epoch(epoch: &str) -> String {
        MINIMAL.replace("\"plugins\"", &format!("\"epoch\": {epoch}, \"plugins\""))
    }

    #[test]
    fn no_epoch_means_angle_zero() {
        let m = parse(Path::new("t.json"), MINIMAL).unwrap();
        assert!(m.model.epoch.is_none());
        assert_eq!(m.model.earth_rotation_angle().to_bits(), 0.0f64.to_bits());
    }

    // Reference values. The tolerance 1e-12 rad is SOFA's own for this test (t_sofa_c.c); the
    // f64 evaluation is good to about 1e-15 rad here (Tu < 3e3 days: 0.0027 Tu < 8 turns).
    #[test]
    #[allow(clippy::excessive_precision)] // the published digits, as published
    fn earth_rotation_angle_matches_references() {
        // At J2000.0 (2000-01-01T12:00:00 UT1, Tu = 0) the angle is 0.7790572732640 turn
        // exactly, 280.46061837504 deg.
        let j2000 = earth_rotation_angle(J2000_UNIX_SECONDS, 0);
        assert!((j2000 - std::f64::consts::TAU * 0.779_057_273_264).abs() < 1e-12);
        assert!((j2000.to_degrees() - 280.460_618_375_04).abs() < 1e-9);
        // SOFA/ERFA's published test value: iauEra00(2400000.5, 54388.0) =
        // 0.4022837240028158102 rad, MJD 54388.0 = 2007-10-15T00:00:00 UT1.
        let m = parse(
            Path::new("t.json"),
            &with_epoch(r#"{"utc": "2007-10-15T00:00:00Z"}"#),
        )
        .unwrap();
        let e = m.model.epoch.as_ref().unwrap();
        assert_eq!(e.unix_seconds, (54_388 - 40_587) * 86_400);
        assert!(!e.overridden);
        let era = m.model.earth_rotation_angle();
        assert!((era - 0.402_283_724_002_815_810_2).abs() < 1e-12, "{era}");
        // One sidereal rotation later (1 / 1.00273781191135448 day) the angle is the same,
        // to the rounding of the second count (1e-9 s is 7e-14 rad).
        let sidereal_day: f64 = 86_400.0 / 1.002_737_811_911_354_48;
        let later = earth_rotation_angle(
            e.unix_seconds + sidereal_day.floor() as i64,
            (sidereal_day.fract() * 1e9).round() as u32,
        );
        assert!((later - era).abs() < 1e-12, "{later} {era}");
        // Before J2000 (negative Tu): 1999-12-31T12:00:00 UT1, one day earlier, is
        // 0.00273781191135448 turn less.
        let before = earth_rotation_angle(J2000_UNIX_SECONDS - 86_400, 0);
        let expected = std::f64::consts::TAU * (0.779_057_273_264 - 0.002_737_811_911_354_48);
        assert!((before - expected).abs() < 1e-12);
    }

    #[test]
    fn epoch_offsets_and_the_override() {
        // the same instant with an offset
        let a = parse(
            Path::new("t.json"),
            &with_epoch(r#"{"utc": "2026-12-14T12:00:00Z"}"#),
        )
        .unwrap();
        let b = parse(
            Path::new("t.json"),
            &with_epoch(r#"{"utc": "2026-12-14T09:00:00-03:00"}"#),
        )
        .unwrap();
        assert_eq!(
            a.model.earth_rotation_angle(),
            b.model.earth_rotation_angle()
        );
        let theta = a.model.earth_rotation_angle();
        assert!((0.0..std::f64::consts::TAU).contains(&theta));
        let c = parse(
            Path::new("t.json"),
            &with_epoch(r#"{"utc": "2026-12-14T12:00:00Z", "earth_rotation_angle_deg": 90.0}"#),
        )
        .unwrap();
        assert!(c.model.epoch.as_ref().unwrap().overridden);
        assert_eq!(c.model.earth_rotation_angle(), std::f64::consts::FRAC_PI_2);
    }

    #[test]
    fn a_bad_epoch_is_a_one_line_error_naming_the_file_and_the_field() {
        for (epoch, field) in [
            (r#"{"utc": "2026-13-14T12:00:00Z"}"#, "epoch.utc"),
            (r#"{"utc": "2026-12-14 12:00"}"#, "epoch.utc"),
            (r#"{"utc": "2026-12-14T12:00:00"}"#, "epoch.utc"),
            (
                r#"{"utc": "2026-12-14T12:00:00Z", "earth_rotation_angle_deg": 400.0}"#,
                "epoch.earth_rotation_angle_deg",
            ),
            (
                r#"{"utc": "2026-12-14T12:00:00Z", "era": 1.0}"#,
                "unknown field `era`",
            ),
            (
                r#"{"earth_rotation_angle_deg": 1.0}"#,
                "missing field `utc`",
            ),
            (r#"{"utc": 20261214}"#, "epoch.utc must be a string"),
            (
                r#"{"utc": "2026-12-14T12:00:00Z", "earth_rotation_angle_deg": "90"}"#,
                "epoch.earth_rotation_angle_deg",
            ),
        ] {
            let err = parse(Path::new("flights/launch.json"), &with_epoch(epoch))
                .unwrap_err()
                .to_string();
            assert!(err.starts_with("flights/launch.json:"), "{err}");
            assert!(err.contains(field), "{err}");
            assert!(!err.contains('\n'), "{err}");
        }
    }

    #[test]
    fn reserved_model_name_is_an_error() {
        let text = MINIMAL.replace("{\"a\":", "{\"sim\":");
        let err = parse(Path::new("t.json"), &text).unwrap_err().to_string();
        assert!(err.contains("reserved"), "{err}");
    }
}
