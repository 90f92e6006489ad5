//! A Monte Carlo campaign: the nominal flight loaded and wired once, then runs flown in
//! parallel (rayon), each from its own dispersed copy of the flight-model JSON, with one
//! summary row per run streamed to `runs.csv` in run-index order.
//!
//! * **Row**: `run, seed, status, error`, the dispersed values (by dispersion name; a choice
//!   records the alternative's index), then per body `<body>.status`, `<body>.final_time_s`,
//!   the time of every phase event (`<body>.phase:<name>.time_s`), the maximum of every output
//!   column whose name mentions altitude, Mach or dynamic pressure (`<body>.max.<column>`),
//!   the impact point (the final position: `impact_north_m`, `impact_east_m` over a
//!   `flat_earth`, else geodetic `impact_lat_deg`, `impact_lon_deg`), the osculating orbital
//!   elements at the final time (`final_sma_m`, `final_ecc`, `final_inc_deg`, when the
//!   dynamics has `position_eci` and `velocity_eci` states over a round Earth), and the
//!   summary variables the JSON names (`<body>.<name>`). Floats are written by `ryu` (they
//!   read back bitwise); a figure a run did not reach is empty.
//! * **Status**: `completed`, `failed` (a model error, a non-finite value, the integrator, a
//!   dispersed value the model refused) or `panicked` (a model panicked: its plugin library is
//!   named suspect in the error and in `stats.json`; the campaign goes on with fresh instances).
//! * **Order and memory**: workers take run indices from one counter and never start a run more
//!   than 256 per thread ahead of the last row written, so the rows in flight are bounded; a
//!   reorder buffer writes them in run-index order and flushes after every batch. No time
//!   history is kept.
//! * **Resume**: an existing `runs.csv` whose `campaign.json` matches (model, libraries,
//!   seed, runs, shard, columns) is kept up to its last complete line (a line cut by a kill is
//!   dropped) and the campaign continues after it.
//! * **Shards**: shard K of N runs the runs `[K R / N, (K + 1) R / N)`.

use std::collections::BTreeMap;
use std::io::{IsTerminal, Read, Seek};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

use super::sampling::Stream;
use super::spec::{self, CampaignSpec, EllipseSpec, Stat};
use super::{fmt_f64, McError};
use crate::config::{self, EarthConstants};
use crate::error::did_you_mean;
use crate::loader::{PluginPath, Registry};
use crate::run::{self, BodyReport, RunSummary};
use crate::wiring::Producer;

/// The fixed leading columns of `runs.csv`.
pub const LEADING: [&str; 4] = ["run", "seed", "status", "error"];

/// Where a body's impact point comes from.
#[derive(Debug, Clone)]
enum Impact {
    /// No position state the campaign understands.
    None,
    /// A `position_eci` state over a `flat_earth` (x north, y west, z up).
    Flat(String),
    /// A `position_eci` state over a round Earth.
    Eci(String),
    /// Geocentric radius, latitude and longitude states (six_dof_euler231).
    Geocentric {
        radius: String,
        latitude: String,
        longitude: String,
    },
}

/// A summary variable named in the JSON, resolved.
#[derive(Debug, Clone)]
enum Custom {
    Extremum(String, Stat),
    State {
        name: String,
        index: usize,
        at: Option<String>,
    },
    Event(String),
}

#[derive(Debug, Clone)]
struct BodyLayout {
    name: String,
    events: Vec<String>,
    maxima: Vec<String>,
    impact: Impact,
    orbit: Option<(String, String)>,
    custom: Vec<Custom>,
}

/// The summary columns of a campaign, from the wired nominal flight.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Every column of `runs.csv`, in order.
    pub columns: Vec<String>,
    bodies: Vec<BodyLayout>,
}

/// A loaded campaign: the flight-model JSON, its checked `monte_carlo` section, the loaded
/// libraries (shared by every run) and the row layout.
pub struct Campaign {
    /// The flight-model file (relative paths in it resolve against its folder).
    pub path: PathBuf,
    /// SHA-256 of the file's text, hex.
    pub model_sha256: String,
    /// The flight-model JSON.
    pub flight: Value,
    /// The checked `monte_carlo` section.
    pub spec: CampaignSpec,
    /// The libraries, loaded once.
    pub registry: Registry,
    /// The columns of `runs.csv`.
    pub layout: Layout,
    /// Earth constants of the flight.
    pub earth: EarthConstants,
    /// Earth rotation angle at t = 0, rad (the flight's epoch; 0: ECI = ECEF at t = 0).
    pub earth_rotation_angle: f64,
    /// Library of each model kind (for naming a suspect library after a panic).
    kind_library: BTreeMap<String, String>,
    /// Kind of each model instance, over all bodies.
    instance_kind: BTreeMap<String, String>,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn state_names(body: &crate::wiring::Body) -> Vec<(String, String, usize)> {
    body.variables
        .iter()
        .filter(|v| matches!(v.producer, Producer::State(_)))
        .map(|v| (v.name.clone(), v.port.clone(), v.size))
        .collect()
}

fn mentions_summary_quantity(column: &str) -> bool {
    let c = column.to_lowercase();
    c.contains("altitude") || c.contains("mach") || c.contains("dynamic_pressure")
}

impl Campaign {
    /// Read the flight model at `path`, check its `monte_carlo` section, load its libraries
    /// from `plugin_path` and wire the nominal flight (and the flight with each alternative of
    /// every choice), so that a bad model fails here, before any run.
    pub fn load(path: &Path, plugin_path: &PluginPath) -> Result<Self, McError> {
        let text = std::fs::read_to_string(path).map_err(|e| crate::error::ConfigError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let loaded = config::parse(path, &text)?;
        let flight: Value = serde_json::from_str(&text).map_err(|e| McError::Spec {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let spec = spec::check(path, &flight)?;
        let base = path.parent().unwrap_or(Path::new("."));
        let registry = Registry::load(&loaded.model.plugins, plugin_path, base)?;
        let earth = loaded.model.earth;
        let earth_rotation_angle = loaded.model.earth_rotation_angle();
        let mut instance_kind = BTreeMap::new();
        let mut flat_bodies = Vec::new();
        for (body, b) in loaded.bodies() {
            if b.models.values().any(|m| m.kind == "flat_earth") {
                flat_bodies.push(body.clone());
            }
            for (name, m) in &b.models {
                instance_kind.insert(name.clone(), m.kind.clone());
            }
        }
        let mut kind_library = BTreeMap::new();
        for lib in registry.libraries() {
            for k in &lib.info().kinds {
                kind_library
                    .entry(k.name.to_string())
                    .or_insert_with(|| lib.info().library.to_string());
            }
        }
        let prepared = run::prepare(loaded, registry.clone())?;
        let layout = Self::layout(path, &spec, &prepared, &flat_bodies)?;
        // Every alternative of every choice must wire (all other values nominal).
        for d in spec.dispersions.iter().filter(|d| !d.choices.is_empty()) {
            for k in 0..d.choices.len() {
                let mut v = flight.clone();
                d.apply(&mut v, k as f64).map_err(|m| McError::Spec {
                    path: path.to_path_buf(),
                    message: m,
                })?;
                let f = config::parse(path, &v.to_string()).map_err(|e| McError::Spec {
                    path: path.to_path_buf(),
                    message: format!("monte_carlo.dispersions.{}.choice[{k}]: {e}", d.name),
                })?;
                run::prepare_logging(f, registry.clone(), run::stderr_warnings).map_err(|e| {
                    McError::Spec {
                        path: path.to_path_buf(),
                        message: format!(
                            "monte_carlo.dispersions.{}.choice[{k}] does not wire: {}",
                            d.name,
                            e.problems
                                .iter()
                                .map(|p| p.to_string())
                                .collect::<Vec<_>>()
                                .join("; ")
                        ),
                    }
                })?;
            }
        }
        Ok(Campaign {
            path: path.to_path_buf(),
            model_sha256: hex(&Sha256::digest(text.as_bytes())),
            flight,
            spec,
            registry,
            layout,
            earth,
            earth_rotation_angle,
            kind_library,
            instance_kind,
        })
    }

    fn layout(
        path: &Path,
        spec: &CampaignSpec,
        prepared: &run::Prepared,
        flat_bodies: &[String],
    ) -> Result<Layout, McError> {
        let err = |message: String| McError::Spec {
            path: path.to_path_buf(),
            message,
        };
        let mut columns: Vec<String> = LEADING.iter().map(|s| s.to_string()).collect();
        columns.extend(spec.dispersions.iter().map(|d| d.name.clone()));
        let body_names: Vec<&str> = prepared
            .bodies
            .iter()
            .map(|(b, _)| b.name.as_str())
            .collect();
        let mut bodies = Vec::new();
        for (body, cols) in &prepared.bodies {
            let states = state_names(body);
            let find_port = |port: &str| {
                states
                    .iter()
                    .find(|(_, p, size)| p == port && *size == 3)
                    .map(|(n, _, _)| n.clone())
            };
            let find_scalar = |port: &str| {
                states
                    .iter()
                    .find(|(_, p, size)| p == port && *size == 1)
                    .map(|(n, _, _)| n.clone())
            };
            let flat = flat_bodies.contains(&body.name);
            let impact = match (
                find_port("position_eci"),
                find_scalar("geocentric_radius"),
                find_scalar("geocentric_latitude"),
                find_scalar("geocentric_longitude"),
            ) {
                (Some(p), ..) if flat => Impact::Flat(p),
                (Some(p), ..) => Impact::Eci(p),
                (None, Some(radius), Some(latitude), Some(longitude)) if !flat => {
                    Impact::Geocentric {
                        radius,
                        latitude,
                        longitude,
                    }
                }
                _ => Impact::None,
            };
            let orbit = match (find_port("position_eci"), find_port("velocity_eci")) {
                (Some(p), Some(v)) if !flat => Some((p, v)),
                _ => None,
            };
            let events: Vec<String> = body
                .phases
                .iter()
                .map(|p| format!("phase:{}", p.name))
                .collect();
            let maxima: Vec<String> = cols.names[1..]
                .iter()
                .filter(|c| mentions_summary_quantity(c))
                .map(|c| c.to_string())
                .collect();
            bodies.push(BodyLayout {
                name: body.name.clone(),
                events,
                maxima,
                impact,
                orbit,
                custom: Vec::new(),
            });
        }
        let mut custom_names: Vec<Vec<String>> = vec![Vec::new(); bodies.len()];
        for (name, s) in &spec.summary {
            let here = format!("monte_carlo.summary.{name}");
            let bi = match &s.body {
                Some(b) => body_names.iter().position(|n| n == b).ok_or_else(|| {
                    err(format!(
                        "{here}.body: no body `{b}`{}",
                        did_you_mean(b, body_names.iter().copied())
                    ))
                })?,
                None if bodies.len() == 1 => 0,
                None => {
                    return Err(err(format!(
                        "{here}: give `body` (one of {})",
                        body_names.join(", ")
                    )))
                }
            };
            let (body, cols) = &prepared.bodies[bi];
            let layout = &bodies[bi];
            let check_event = |e: &str, key: &str| {
                if layout.events.iter().any(|x| x == e) {
                    Ok(())
                } else {
                    Err(err(format!(
                        "{here}.{key}: body `{}` has no event `{e}`{}",
                        body.name,
                        did_you_mean(e, layout.events.iter().map(String::as_str))
                    )))
                }
            };
            let c = match (&s.variable, &s.state, &s.event) {
                (Some(v), None, None) => {
                    if s.index.is_some() || s.at.is_some() {
                        return Err(err(format!(
                            "{here}: `index` and `at` go with `state`, not `variable`"
                        )));
                    }
                    if !cols.names[1..].iter().any(|c| **c == **v) {
                        return Err(err(format!(
                            "{here}.variable: `{v}` is not an output column of body `{}` \
                             (output.variables){}",
                            body.name,
                            did_you_mean(v, cols.names[1..].iter().map(|c| &**c))
                        )));
                    }
                    let stat = s.stat.ok_or_else(|| {
                        err(format!("{here}: give `stat` (max, min, t_max or t_min)"))
                    })?;
                    Custom::Extremum(v.clone(), stat)
                }
                (None, Some(st), None) => {
                    if s.stat.is_some() {
                        return Err(err(format!("{here}: `stat` goes with `variable`")));
                    }
                    let states = state_names(body);
                    let Some((_, _, size)) = states.iter().find(|(n, _, _)| n == st) else {
                        return Err(err(format!(
                            "{here}.state: body `{}` has no state `{st}`{}",
                            body.name,
                            did_you_mean(st, states.iter().map(|(n, _, _)| n.as_str()))
                        )));
                    };
                    let index = s.index.unwrap_or(0);
                    if index >= *size {
                        return Err(err(format!(
                            "{here}.index: state `{st}` has {size} elements, no element {index}"
                        )));
                    }
                    let at = match s.at.as_deref() {
                        None | Some("final") => None,
                        Some(e) => {
                            check_event(e, "at")?;
                            Some(e.to_string())
                        }
                    };
                    Custom::State {
                        name: st.clone(),
                        index,
                        at,
                    }
                }
                (None, None, Some(e)) => {
                    if s.stat.is_some() || s.index.is_some() || s.at.is_some() {
                        return Err(err(format!("{here}: `event` takes no other key")));
                    }
                    check_event(e, "event")?;
                    Custom::Event(e.clone())
                }
                _ => {
                    return Err(err(format!(
                        "{here}: give exactly one of `variable`, `state`, `event`"
                    )))
                }
            };
            bodies[bi].custom.push(c);
            custom_names[bi].push(name.clone());
        }
        for (b, names) in bodies.iter().zip(&custom_names) {
            let p = &b.name;
            columns.push(format!("{p}.status"));
            columns.push(format!("{p}.final_time_s"));
            columns.extend(b.events.iter().map(|e| format!("{p}.{e}.time_s")));
            columns.extend(b.maxima.iter().map(|c| format!("{p}.max.{c}")));
            match b.impact {
                Impact::None => {}
                Impact::Flat(_) => {
                    columns.push(format!("{p}.impact_north_m"));
                    columns.push(format!("{p}.impact_east_m"));
                }
                Impact::Eci(_) | Impact::Geocentric { .. } => {
                    columns.push(format!("{p}.impact_lat_deg"));
                    columns.push(format!("{p}.impact_lon_deg"));
                }
            }
            if b.orbit.is_some() {
                columns.push(format!("{p}.final_sma_m"));
                columns.push(format!("{p}.final_ecc"));
                columns.push(format!("{p}.final_inc_deg"));
            }
            columns.extend(names.iter().map(|n| format!("{p}.{n}")));
        }
        for (i, c) in columns.iter().enumerate() {
            if columns[..i].contains(c) {
                return Err(err(format!(
                    "monte_carlo: column `{c}` would appear twice in runs.csv (rename a \
                     dispersion or summary variable)"
                )));
            }
        }
        Ok(Layout { columns, bodies })
    }

    /// The dispersed flight-model JSON of run `run` of the campaign with seed `seed`, and the
    /// drawn values (a choice's index as a float), in dispersion order.
    pub fn dispersed(&self, seed: u64, run: u64) -> Result<(Value, Vec<f64>), String> {
        let mut v = self.flight.clone();
        let mut draws = Vec::with_capacity(self.spec.dispersions.len());
        for d in &self.spec.dispersions {
            let mut stream = Stream::new(seed, run, &d.name);
            let x = d
                .distribution
                .sample(&mut stream)
                .map_err(|m| format!("dispersion `{}`: {m}", d.name))?;
            d.apply(&mut v, x)?;
            draws.push(x);
        }
        Ok((v, draws))
    }

    /// Fly run `run` in memory and return its `runs.csv` record. Never fails: a failure is
    /// recorded in the row's `status` and `error`.
    pub fn row(&self, seed: u64, run: u64) -> Vec<String> {
        let mut row = vec![run.to_string(), seed.to_string()];
        let (draws, outcome) = match self.dispersed(seed, run) {
            Err(e) => (None, Err(e)),
            Ok((v, draws)) => (Some(draws), self.fly(&v)),
        };
        let n_disp = self.spec.dispersions.len();
        let draw_cells: Vec<String> = match &draws {
            Some(d) => d
                .iter()
                .zip(&self.spec.dispersions)
                .map(|(x, disp)| {
                    if disp.choices.is_empty() {
                        fmt_f64(*x)
                    } else {
                        (*x as usize).to_string()
                    }
                })
                .collect(),
            None => vec![String::new(); n_disp],
        };
        let (status, error, cells) = match outcome {
            Err(e) => {
                let (status, e) = self.classify(&e);
                let blanks = self.layout.columns.len() - LEADING.len() - n_disp;
                (status, e, vec![String::new(); blanks])
            }
            Ok(summary) => {
                let first_error = summary.bodies.iter().find_map(|b| {
                    b.error
                        .as_ref()
                        .filter(|_| b.status != "completed")
                        .map(|e| format!("body `{}`: {e}", b.body))
                });
                let (status, error) = match first_error {
                    None => ("completed", String::new()),
                    Some(e) => self.classify(&e),
                };
                (status, error, self.summary_cells(&summary))
            }
        };
        row.push(status.to_string());
        row.push(error.replace(['\n', '\r'], " | "));
        row.extend(draw_cells);
        row.extend(cells);
        row
    }

    /// `failed` or `panicked`, and the error with the suspect library named after a panic.
    fn classify(&self, error: &str) -> (&'static str, String) {
        if !error.contains("panicked") {
            return ("failed", error.to_string());
        }
        let library = error
            .split("model `")
            .nth(1)
            .and_then(|rest| rest.split('`').next())
            .and_then(|instance| self.instance_kind.get(instance))
            .and_then(|kind| self.kind_library.get(kind));
        match library {
            Some(l) => (
                "panicked",
                format!("{error} [plugin library `{l}` is suspect]"),
            ),
            None => ("panicked", format!("{error} [the host panicked]")),
        }
    }

    fn fly(&self, flight: &Value) -> Result<RunSummary, String> {
        let loaded = config::parse(&self.path, &flight.to_string()).map_err(|e| e.to_string())?;
        let prepared = run::prepare_logging(loaded, self.registry.clone(), run::stderr_warnings)
            .map_err(|e| {
                format!(
                    "{}: wiring: {}",
                    e.path.display(),
                    e.problems
                        .iter()
                        .map(|p| p.to_string())
                        .collect::<Vec<_>>()
                        .join("; ")
                )
            })?;
        // The runs' rows need no provenance record (the campaign records its own).
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run::run_in_memory_deferred(prepared).0
        }))
        .map_err(|p| {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            format!("host panicked: {msg}")
        })
    }

    fn summary_cells(&self, summary: &RunSummary) -> Vec<String> {
        let mut cells = Vec::new();
        let num = |x: Option<f64>| x.map(fmt_f64).unwrap_or_default();
        for b in &self.layout.bodies {
            let report = summary.bodies.iter().find(|r| r.body == b.name);
            let Some(r) = report else {
                let n = 2
                    + b.events.len()
                    + b.maxima.len()
                    + match b.impact {
                        Impact::None => 0,
                        _ => 2,
                    }
                    + if b.orbit.is_some() { 3 } else { 0 }
                    + b.custom.len();
                cells.extend(std::iter::repeat_n(String::new(), n));
                continue;
            };
            cells.push(r.status.clone());
            cells.push(num(Some(r.final_time).filter(|t| !t.is_nan())));
            for e in &b.events {
                cells.push(num(r.events.iter().find(|x| &x.name == e).map(|x| x.time)));
            }
            for c in &b.maxima {
                cells.push(num(r.extrema.get(c.as_str()).map(|x| x.max)));
            }
            match self.impact(&b.impact, r) {
                Some((u, v)) => {
                    cells.push(fmt_f64(u));
                    cells.push(fmt_f64(v));
                }
                None if matches!(b.impact, Impact::None) => {}
                None => cells.extend([String::new(), String::new()]),
            }
            if let Some((p, v)) = &b.orbit {
                match (
                    vec3(r.final_states.get(p.as_str())),
                    vec3(r.final_states.get(v.as_str())),
                ) {
                    (Some(p), Some(v)) => {
                        let (a, e, i) = super::geo::orbital_elements(p, v, self.earth.gm);
                        cells.push(fmt_f64(a));
                        cells.push(fmt_f64(e));
                        cells.push(fmt_f64(i.to_degrees()));
                    }
                    _ => cells.extend(std::iter::repeat_n(String::new(), 3)),
                }
            }
            for c in &b.custom {
                let x = match c {
                    Custom::Extremum(col, stat) => {
                        r.extrema.get(col.as_str()).map(|e| match stat {
                            Stat::Max => e.max,
                            Stat::Min => e.min,
                            Stat::TMax => e.t_max,
                            Stat::TMin => e.t_min,
                        })
                    }
                    Custom::State { name, index, at } => {
                        let states = match at {
                            None => Some(&r.final_states),
                            Some(e) => r.events.iter().find(|x| &x.name == e).map(|x| &x.states),
                        };
                        states
                            .and_then(|s| s.get(name.as_str()))
                            .and_then(|v| v.get(*index).copied())
                    }
                    Custom::Event(e) => r.events.iter().find(|x| &x.name == e).map(|x| x.time),
                };
                cells.push(num(x));
            }
        }
        cells
    }

    /// The impact point of a body: (north, east) in m over a flat Earth, else geodetic
    /// (latitude, longitude) in deg, from the final states.
    fn impact(&self, impact: &Impact, r: &BodyReport) -> Option<(f64, f64)> {
        let e = &self.earth;
        match impact {
            Impact::None => None,
            Impact::Flat(p) => vec3(r.final_states.get(p.as_str())).map(|p| (p[0], -p[1])),
            Impact::Eci(p) => vec3(r.final_states.get(p.as_str())).map(|p| {
                let ecef = super::geo::ecef_from_eci(
                    p,
                    e.rotation_rate,
                    r.final_time,
                    self.earth_rotation_angle,
                );
                let (lat, lon, _) =
                    super::geo::geodetic_from_ecef(e.semi_major_axis, e.flattening, ecef);
                (lat.to_degrees(), lon.to_degrees())
            }),
            Impact::Geocentric {
                radius,
                latitude,
                longitude,
            } => {
                let get = |n: &String| {
                    r.final_states
                        .get(n.as_str())
                        .and_then(|v| v.first().copied())
                };
                let (rad, lat, lon) = (get(radius)?, get(latitude)?, get(longitude)?);
                let ecef = [
                    rad * libm::cos(lat) * libm::cos(lon),
                    rad * libm::cos(lat) * libm::sin(lon),
                    rad * libm::sin(lat),
                ];
                let (lat, lon, _) =
                    super::geo::geodetic_from_ecef(e.semi_major_axis, e.flattening, ecef);
                Some((lat.to_degrees(), lon.to_degrees()))
            }
        }
    }

    /// The manifest of a campaign folder holding shard `shard` of `runs` runs with `seed`.
    pub fn manifest(&self, seed: u64, runs: u64, shard: Shard) -> Manifest {
        let range = shard.range(runs);
        Manifest {
            format: MANIFEST_FORMAT.to_string(),
            model: self.path.display().to_string(),
            model_sha256: self.model_sha256.clone(),
            libraries: self
                .registry
                .libraries()
                .iter()
                .map(|l| {
                    (
                        l.info().library.to_string(),
                        l.sha256().unwrap_or("linked").to_string(),
                    )
                })
                .collect(),
            rts_version: env!("CARGO_PKG_VERSION").to_string(),
            seed,
            runs,
            shard_index: shard.index,
            shard_count: shard.count,
            first_run: range.start,
            end_run: range.end,
            columns: self.layout.columns.clone(),
            ellipses: self.spec.ellipses.clone(),
            kml_origin_deg: self.spec.kml_origin_deg,
            semi_major_axis: self.earth.semi_major_axis,
            flattening: self.earth.flattening,
        }
    }
}

fn vec3(v: Option<&Vec<f64>>) -> Option<[f64; 3]> {
    match v.map(Vec::as_slice) {
        Some(&[a, b, c]) => Some([a, b, c]),
        _ => None,
    }
}

/// Version of `campaign.json`.
pub const MANIFEST_FORMAT: &str = "rts-mc-1";

/// `campaign.json`: what a campaign folder holds, checked on resume and merge.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// The flight-model file as given.
    pub model: String,
    /// SHA-256 of its text.
    pub model_sha256: String,
    /// (library, SHA-256 of its file) of every plugin library.
    pub libraries: Vec<(String, String)>,
    /// rts version.
    pub rts_version: String,
    /// Campaign seed.
    pub seed: u64,
    /// Runs in the whole campaign.
    pub runs: u64,
    /// This shard's index (0-based).
    pub shard_index: u64,
    /// Number of shards.
    pub shard_count: u64,
    /// First run of this folder.
    pub first_run: u64,
    /// One past its last run.
    pub end_run: u64,
    /// Columns of runs.csv.
    pub columns: Vec<String>,
    /// Ellipses to compute.
    pub ellipses: EllipseSpec,
    /// Where a flat-Earth frame is placed in the KML: latitude, longitude, deg.
    pub kml_origin_deg: [f64; 2],
    /// Earth equatorial radius, m.
    pub semi_major_axis: f64,
    /// Earth flattening.
    pub flattening: f64,
}

impl Manifest {
    /// Read `dir/campaign.json`.
    pub fn read(dir: &Path) -> Result<Self, McError> {
        let path = dir.join("campaign.json");
        let text = std::fs::read_to_string(&path).map_err(|e| McError::output(&path, e))?;
        serde_json::from_str(&text).map_err(|e| McError::output(&path, e))
    }

    /// Write `dir/campaign.json`.
    pub fn write(&self, dir: &Path) -> Result<(), McError> {
        let path = dir.join("campaign.json");
        let text = serde_json::to_string_pretty(self).map_err(|e| McError::output(&path, e))?;
        std::fs::write(&path, text + "\n").map_err(|e| McError::output(&path, e))
    }
}

/// One slice of a campaign.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based index.
    pub index: u64,
    /// Number of shards (> index).
    pub count: u64,
}

impl Shard {
    /// The whole campaign.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// `K/N`.
    pub fn parse(text: &str) -> Result<Self, McError> {
        let usage = || McError::Usage {
            message: format!("--shard `{text}`: expected K/N with 0 <= K < N"),
        };
        let (k, n) = text.split_once('/').ok_or_else(usage)?;
        let s = Shard {
            index: k.trim().parse().map_err(|_| usage())?,
            count: n.trim().parse().map_err(|_| usage())?,
        };
        if s.index < s.count {
            Ok(s)
        } else {
            Err(usage())
        }
    }

    /// From the batch system when `--shard` is not given: Slurm job arrays (K =
    /// SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN, N = SLURM_ARRAY_TASK_COUNT), Kubernetes
    /// indexed Jobs (K = JOB_COMPLETION_INDEX, N = `shards` or RTS_MC_SHARDS), else the
    /// whole campaign. `var` reads the environment.
    pub fn from_env(
        shards: Option<u64>,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<Self, McError> {
        let num = |name: &str| -> Result<Option<u64>, McError> {
            match var(name) {
                None => Ok(None),
                Some(v) => v.trim().parse().map(Some).map_err(|_| McError::Usage {
                    message: format!("environment variable {name}=`{v}` is not a count"),
                }),
            }
        };
        let shard = if let (Some(id), Some(count)) =
            (num("SLURM_ARRAY_TASK_ID")?, num("SLURM_ARRAY_TASK_COUNT")?)
        {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            Shard {
                index: id.checked_sub(min).ok_or_else(|| McError::Usage {
                    message: format!(
                        "SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
                    ),
                })?,
                count: shards.unwrap_or(count),
            }
        } else if let Some(index) = num("JOB_COMPLETION_INDEX")? {
            let count = match shards {
                Some(n) => n,
                None => num("RTS_MC_SHARDS")?.ok_or_else(|| McError::Usage {
                    message: "JOB_COMPLETION_INDEX is set: give the number of shards with \
                              --shards N or RTS_MC_SHARDS"
                        .to_string(),
                })?,
            };
            Shard { index, count }
        } else {
            return Ok(Shard::WHOLE);
        };
        if shard.index < shard.count {
            Ok(shard)
        } else {
            Err(McError::Usage {
                message: format!(
                    "shard index {} is not below the shard count {}",
                    shard.index, shard.count
                ),
            })
        }
    }

    /// Its runs among `runs`: `[K R / N, (K + 1) R / N)`.
    pub fn range(&self, runs: u64) -> Range<u64> {
        let at = |k: u64| (u128::from(k) * u128::from(runs) / u128::from(self.count)) as u64;
        at(self.index)..at(self.index + 1)
    }
}

/// How a campaign reports progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    /// A progress bar with ETA on a terminal, line-oriented progress otherwise.
    Auto,
    /// Nothing.
    Quiet,
}

/// Settings of a campaign run.
#[derive(Debug, Clone)]
pub struct Options {
    /// Runs in the whole campaign.
    pub runs: u64,
    /// Campaign seed.
    pub seed: u64,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// The slice to run.
    pub shard: Shard,
    /// Output folder.
    pub out: PathBuf,
    /// Progress reporting.
    pub progress: ProgressMode,
}

/// What a campaign run did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Outcome {
    /// Runs of this folder.
    pub range: Range<u64>,
    /// Runs found already written (resumed after them).
    pub resumed: u64,
    /// Runs flown now.
    pub flown: u64,
    /// Runs flown now that failed or panicked.
    pub failed: u64,
}

enum Progress {
    Bar(indicatif::ProgressBar),
    Lines {
        start: Instant,
        last: Instant,
        first: u64,
        total: u64,
    },
    Quiet,
}

impl Progress {
    fn new(mode: ProgressMode, done: u64, total: u64) -> Self {
        match mode {
            ProgressMode::Quiet => Progress::Quiet,
            ProgressMode::Auto if std::io::stderr().is_terminal() => {
                let bar = indicatif::ProgressBar::new(total);
                if let Ok(style) = indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} runs, {per_sec}, ETA {eta}",
                ) {
                    bar.set_style(style);
                }
                bar.set_position(done);
                Progress::Bar(bar)
            }
            ProgressMode::Auto => {
                let now = Instant::now();
                Progress::Lines {
                    start: now,
                    last: now,
                    first: done,
                    total,
                }
            }
        }
    }

    fn update(&mut self, done: u64) {
        match self {
            Progress::Bar(b) => b.set_position(done),
            Progress::Lines {
                start,
                last,
                first,
                total,
            } => {
                let step = (*total / 10).max(1);
                let crossed = done / step != done.saturating_sub(1) / step || done == *total;
                if crossed || last.elapsed() >= Duration::from_secs(10) {
                    *last = Instant::now();
                    let rate = (done - *first) as f64 / start.elapsed().as_secs_f64().max(1e-9);
                    let eta = (*total - done) as f64 / rate.max(1e-9);
                    eprintln!(
                        "mc: {done}/{total} runs ({:.1} %), {rate:.1} runs/s, ETA {eta:.0} s",
                        100.0 * done as f64 / (*total).max(1) as f64
                    );
                }
            }
            Progress::Quiet => {}
        }
    }

    fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish();
        }
    }
}

/// Keep the complete rows of an existing `runs.csv` (truncating a line cut by a kill) and
/// return how many runs it holds; check its header and run indices.
fn resume(path: &Path, columns: &[String], range: &Range<u64>) -> Result<u64, McError> {
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .map_err(|e| McError::output(path, e))?;
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes)
        .map_err(|e| McError::output(path, e))?;
    let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if keep < bytes.len() {
        file.set_len(keep as u64)
            .map_err(|e| McError::output(path, e))?;
    }
    if keep == 0 {
        return Ok(0);
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(&bytes[..keep]);
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| McError::output(path, e))?
        .iter()
        .map(str::to_string)
        .collect();
    if header != columns {
        return Err(McError::output(
            path,
            "its columns differ from this campaign's: use another output folder",
        ));
    }
    let mut n = 0u64;
    for record in reader.records() {
        let record = record.map_err(|e| McError::output(path, e))?;
        let expected = range.start + n;
        if record.get(0) != Some(expected.to_string().as_str()) || expected >= range.end {
            return Err(McError::output(
                path,
                format!("row {} is not run {expected}: not a campaign prefix", n + 1),
            ));
        }
        n += 1;
    }
    file.seek(std::io::SeekFrom::End(0))
        .map_err(|e| McError::output(path, e))?;
    Ok(n)
}

/// Fly the runs of `options.shard` of `campaign` into `options.out` (`runs.csv`,
/// `campaign.json`), resuming after the rows already there, then write the statistics when
/// the folder is complete.
pub fn run(campaign: &Campaign, options: &Options) -> Result<Outcome, McError> {
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|e| McError::output(out, e))?;
    let manifest = campaign.manifest(options.seed, options.runs, options.shard);
    let range = manifest.first_run..manifest.end_run;
    let csv_path = out.join("runs.csv");
    let mut resumed = 0;
    if csv_path.exists() {
        let existing = Manifest::read(out)?;
        if existing != manifest {
            return Err(McError::output(
                out,
                "holds a different campaign (campaign.json differs in model, libraries, seed, \
                 runs, shard or columns): use another output folder",
            ));
        }
        resumed = resume(&csv_path, &manifest.columns, &range)?;
    } else {
        manifest.write(out)?;
    }
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&csv_path)
        .map_err(|e| McError::output(&csv_path, e))?;
    let header_present = std::fs::metadata(&csv_path).map_or(0, |m| m.len()) > 0;
    let mut writer = csv::WriterBuilder::new().from_writer(file);
    let werr = |e: csv::Error| McError::output(&csv_path, e);
    if !header_present {
        writer.write_record(&manifest.columns).map_err(werr)?;
        writer.flush().map_err(|e| McError::output(&csv_path, e))?;
    }
    let first = range.start + resumed;
    let threads = if options.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        options.threads
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| McError::Usage {
            message: format!("cannot start {threads} threads: {e}"),
        })?;
    let mut progress = Progress::new(options.progress, resumed, range.end - range.start);
    let next = AtomicU64::new(first);
    // Rows written so far: a worker does not start a run more than WINDOW runs ahead of it,
    // so that one slow run cannot make the reorder buffer grow without bound.
    let written = AtomicU64::new(first);
    let window = 256 * threads as u64;
    let stop = AtomicBool::new(false);
    let end = range.end;
    let (tx, rx) = mpsc::channel::<(u64, Vec<String>)>();
    let seed = options.seed;
    let result: Result<u64, McError> = pool.in_place_scope(|s| {
        for _ in 0..threads {
            let tx = tx.clone();
            let (next, written, stop) = (&next, &written, &stop);
            s.spawn(move |_| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= end || stop.load(Ordering::Relaxed) {
                    break;
                }
                // The run the writer waits for is never held back (k = written < written +
                // window), so this cannot deadlock.
                while k >= written.load(Ordering::Acquire) + window {
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    std::thread::sleep(Duration::from_millis(1));
                }
                let row = campaign.row(seed, k);
                if tx.send((k, row)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        let mut pending: BTreeMap<u64, Vec<String>> = BTreeMap::new();
        let mut want = first;
        let mut failed = 0;
        for (k, row) in &rx {
            pending.insert(k, row);
            let before = want;
            while let Some(row) = pending.remove(&want) {
                if row[2] != "completed" {
                    failed += 1;
                    eprintln!("mc: run {want} {}: {}", row[2], row[3]);
                }
                if let Err(e) = writer.write_record(&row) {
                    // Stop the workers, also those waiting for the window.
                    stop.store(true, Ordering::Relaxed);
                    return Err(werr(e));
                }
                want += 1;
            }
            written.store(want, Ordering::Release);
            if want > before {
                if let Err(e) = writer.flush() {
                    // Stop the workers, also those waiting for the window.
                    stop.store(true, Ordering::Relaxed);
                    return Err(McError::output(&csv_path, e));
                }
                progress.update(want - range.start);
            }
        }
        Ok(failed)
    });
    progress.finish();
    let failed = result?;
    drop(writer);
    super::stats::write_all(out, &manifest)?;
    Ok(Outcome {
        range: range.clone(),
        resumed,
        flown: range.end - first,
        failed,
    })
}

/// Replay run `run` alone: its `runs.csv` record (header and row), and with `out` the run's
/// files as `rts run` writes them (`<body>.csv`, `summary.json`) plus the dispersed flight
/// model `flight.json`.
pub fn replay(
    campaign: &Campaign,
    seed: u64,
    run: u64,
    out: Option<&Path>,
) -> Result<String, McError> {
    let row = campaign.row(seed, run);
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    let bad = |e: csv::Error| McError::output("stdout", e);
    w.write_record(&campaign.layout.columns).map_err(bad)?;
    w.write_record(&row).map_err(bad)?;
    let text = String::from_utf8(
        w.into_inner()
            .map_err(|e| McError::output("stdout", e.to_string()))?,
    )
    .map_err(|e| McError::output("stdout", e))?;
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| McError::output(dir, e))?;
        let (flight, _) = campaign.dispersed(seed, run).map_err(|m| McError::Spec {
            path: campaign.path.clone(),
            message: m,
        })?;
        let json_path = dir.join("flight.json");
        let pretty =
            serde_json::to_string_pretty(&flight).map_err(|e| McError::output(&json_path, e))?;
        std::fs::write(&json_path, pretty + "\n").map_err(|e| McError::output(&json_path, e))?;
        let loaded = config::parse(&campaign.path, &flight.to_string())?;
        let prepared = run::prepare(loaded, campaign.registry.clone())?;
        // A failed run still wrote its files; the row above records the failure.
        if let Err(e) = run::run(prepared, dir) {
            eprintln!("run {run}: {e}");
        }
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_runs() {
        for runs in [0u64, 1, 7, 100, 10_001] {
            for count in 1..6u64 {
                let mut next = 0;
                for index in 0..count {
                    let r = Shard { index, count }.range(runs);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, runs);
            }
        }
    }

    #[test]
    fn shard_from_arguments_and_environment() {
        assert_eq!(
            Shard::parse("2/3").expect("valid"),
            Shard { index: 2, count: 3 }
        );
        for bad in ["3/3", "x/2", "1", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "12"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            Shard::from_env(None, slurm).expect("valid"),
            Shard { index: 2, count: 4 }
        );
        let k8s = env(&[("JOB_COMPLETION_INDEX", "1"), ("RTS_MC_SHARDS", "3")]);
        assert_eq!(
            Shard::from_env(None, k8s).expect("valid"),
            Shard { index: 1, count: 3 }
        );
        let k8s_no_count = env(&[("JOB_COMPLETION_INDEX", "1")]);
        assert!(Shard::from_env(None, k8s_no_count).is_err());
        assert_eq!(
            Shard::from_env(Some(5), env(&[("JOB_COMPLETION_INDEX", "4")])).expect("valid"),
            Shard { index: 4, count: 5 }
        );
        assert_eq!(
            Shard::from_env(None, env(&[])).expect("valid"),
            Shard::WHOLE
        );
    }

    #[test]
    fn resume_keeps_complete_rows_and_drops_a_cut_line() {
        let dir = std::env::temp_dir().join(format!("rts-mc-resume-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("runs.csv");
        let columns: Vec<String> = ["run", "x"].iter().map(|s| s.to_string()).collect();
        std::fs::write(&path, "run,x\n5,1.5\n6,2.5\n7,3.").expect("write");
        assert_eq!(resume(&path, &columns, &(5..10)).expect("resumes"), 2);
        assert_eq!(
            std::fs::read_to_string(&path).expect("read"),
            "run,x\n5,1.5\n6,2.5\n"
        );
        std::fs::write(&path, "run,x\n5,1.5\n7,2.5\n").expect("write");
        assert!(resume(&path, &columns, &(5..10)).is_err());
        std::fs::write(&path, "run,y\n").expect("write");
        assert!(resume(&path, &columns, &(5..10)).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
