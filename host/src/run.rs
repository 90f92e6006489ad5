//! Running a flight: load, wire, integrate every body through its phases, write the outputs.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rts_plugin_api::LogSink;
use serde::Serialize;

use crate::config::{CrossingDirection, EventLanding, LoadedFlightModel, Method};
use crate::engine::{ConeId, Evaluator, Schedule, System};
use crate::error::{HostError, RunError, WiringError, WiringProblem};
use crate::integrator::{
    locate_crossing, Dopri5, IntegratorError, Rk4, Stats, StepLimits, Stepper, Tolerances,
};
use crate::loader::Registry;
use crate::output::{select_columns, Columns, CsvSink, Extrema, Extremum};
use crate::wiring::{wire, Body, Created, EndCondition, Inherited};

/// A flight model with its libraries loaded and every body wired.
pub struct Prepared {
    /// The flight model.
    pub flight: LoadedFlightModel,
    /// Its libraries.
    pub registry: Registry,
    /// Wired bodies with their output columns.
    pub bodies: Vec<(Body, Columns)>,
}

/// A log sink printing `[body/instance] message` to standard error.
pub fn stderr_log(body: &str) -> LogSink {
    let body = body.to_string();
    Arc::new(move |level, instance, message| {
        eprintln!("[{level:?}] {body}/{instance}: {message}");
    })
}

/// A log sink printing only warnings and errors, as [`stderr_log`] does (a campaign's runs:
/// the information a model logs at creation would repeat once per run).
pub fn stderr_warnings(body: &str) -> LogSink {
    let body = body.to_string();
    Arc::new(move |level, instance, message| {
        if level as u32 >= rts_plugin_api::LogLevel::Warn as u32 {
            eprintln!("[{level:?}] {body}/{instance}: {message}");
        }
    })
}

/// Create every instance and wire every body, reporting all problems together.
pub fn prepare(flight: LoadedFlightModel, registry: Registry) -> Result<Prepared, WiringError> {
    prepare_logging(flight, registry, stderr_log)
}

/// As [`prepare`], with the log sink of each body from `log` (given the body's name).
pub fn prepare_logging(
    flight: LoadedFlightModel,
    registry: Registry,
    log: fn(&str) -> LogSink,
) -> Result<Prepared, WiringError> {
    let mut problems: Vec<WiringProblem> = Vec::new();
    let mut bodies = Vec::new();
    let base_dir = flight
        .path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    for (body_name, spec) in flight.bodies() {
        let mut created = Vec::new();
        for (name, mspec) in &spec.models {
            match registry.create(mspec, name, &body_name, &base_dir, log(&body_name)) {
                Ok(instance) => created.push(Created {
                    name: name.clone(),
                    kind: mspec.kind.clone(),
                    instance,
                }),
                Err(p) => problems.push(p),
            }
        }
        if !problems.is_empty() {
            continue;
        }
        let inherited = match &spec.separates_from {
            Some(sep) => match bodies
                .iter()
                .find(|(b, _): &&(Body, Columns)| b.name == sep.body)
            {
                Some((parent, _)) => inherited_variables(&body_name, &spec, parent, &mut problems),
                None => continue,
            },
            None => Vec::new(),
        };
        match wire(
            &body_name,
            created,
            &spec,
            &flight.model.earth,
            flight.model.earth_rotation_angle(),
            &flight.model.integrator.atol,
            &inherited,
        ) {
            Ok(mut body) => {
                if flight.model.integrator.stage_models == crate::config::StageModels::All {
                    for plan in &mut body.phases {
                        plan.for_derivatives.fill(true);
                        plan.derivative_models.fill(true);
                        plan.fold_constants = false;
                        plan.trial_calls = false;
                    }
                }
                let out = &flight.model.output;
                match select_columns(&body, &out.variables, out.column_names) {
                    Ok(cols) => {
                        let partial = flight.model.integrator.stage_models
                            == crate::config::StageModels::Derivatives;
                        body.schedule = Some(schedule_of(&body, &cols.slots, partial));
                        bodies.push((body, cols));
                    }
                    Err(mut p) => problems.append(&mut p),
                }
            }
            Err(mut p) => problems.append(&mut p),
        }
    }
    if problems.is_empty() {
        Ok(Prepared {
            flight,
            registry,
            bodies,
        })
    } else {
        Err(WiringError {
            path: flight.path.clone(),
            problems,
        })
    }
}

/// The evaluation schedule of a wired body, with the cones its flight will ask for when
/// `partial` (`stage_models` = `derivatives`): in every phase, that of the output columns
/// `columns` (rows) and that of each crossing's variable (its location).
fn schedule_of(body: &Body, columns: &[usize], partial: bool) -> Schedule {
    let mut schedule = Schedule::of(body);
    if partial {
        let mut members = Vec::new();
        for (k, plan) in body.phases.iter().enumerate() {
            schedule.cone(body, k, columns);
            members.clear();
            leaf_conditions(&plan.until, &mut members);
            for member in &members {
                if let EndCondition::Crossing { slot, .. } = member {
                    schedule.cone(body, k, &[*slot]);
                }
            }
        }
    }
    schedule
}

/// The variables of `parent` that a separated body's connections name
/// (`<parent>.<instance>.<port>`); unknown ones are problems.
fn inherited_variables(
    body: &str,
    spec: &crate::config::BodySpec,
    parent: &Body,
    problems: &mut Vec<WiringProblem>,
) -> Vec<Inherited> {
    let prefix = format!("{}.", parent.name);
    let mut out: Vec<Inherited> = Vec::new();
    for (input, source) in &spec.connect {
        // Names of this body have one dot (`instance.port`); another body's have two.
        if source.matches('.').count() < 2 || out.iter().any(|v| v.name == *source) {
            continue;
        }
        let found = source
            .strip_prefix(&prefix)
            .and_then(|name| parent.by_name.get(name))
            .map(|&k| &parent.variables[k]);
        match found {
            Some(v) => out.push(Inherited {
                name: source.clone(),
                size: v.size,
                unit: v.unit.clone(),
                frame: v.frame.clone(),
                doc: v.doc.clone(),
                source_slot: v.slot,
            }),
            None => {
                let names: Vec<String> = parent
                    .variables
                    .iter()
                    .map(|v| format!("{prefix}{}", v.name))
                    .collect();
                problems.push(WiringProblem::UnknownSource {
                    input: format!("{input}` of body `{body}"),
                    source_name: source.clone(),
                    hint: crate::error::did_you_mean(source, names.iter().map(String::as_str)),
                });
            }
        }
    }
    out
}

/// An event that ended a phase.
#[derive(Debug, Clone, Serialize)]
pub struct EventRecord {
    /// `phase:<name>` ended by its condition.
    pub name: String,
    /// The phase it ended.
    pub phase: String,
    /// What it was (`time 30`, `out.altitude_m crosses 1000 down`).
    pub condition: String,
    /// Simulation time, s.
    pub time: f64,
    /// States at the event: name -> values.
    pub states: indexmap::IndexMap<Arc<str>, Vec<f64>>,
    /// The whole store at the event, before the models' event handlers (what a body that
    /// separates at this event copies from).
    #[serde(skip)]
    pub store: Vec<f64>,
}

/// How one body's flight went.
#[derive(Debug, Clone, Serialize)]
pub struct BodyReport {
    /// Body name.
    pub body: String,
    /// `completed` or `failed`.
    pub status: String,
    /// The error of a failed run.
    pub error: Option<String>,
    /// Start time, s (a separated body's separation time).
    pub start_time: f64,
    /// Events, in order.
    pub events: Vec<EventRecord>,
    /// Final time, s.
    pub final_time: f64,
    /// States at the final time.
    pub final_states: indexmap::IndexMap<Arc<str>, Vec<f64>>,
    /// Extrema of every output column.
    pub extrema: indexmap::IndexMap<Arc<str>, Extremum>,
    /// Integrator work.
    pub stats: Stats,
    /// Model-graph evaluations, including output and event-location evaluations.
    pub evaluations: u64,
    /// The CSV file (none for a run kept in memory or a body that never started).
    pub csv: Option<PathBuf>,
}

impl BodyReport {
    /// The report of a body that did not fly.
    fn not_flown(body: &str, error: String) -> Self {
        BodyReport {
            body: body.to_string(),
            status: "not_started".to_string(),
            error: Some(error),
            start_time: f64::NAN,
            events: Vec::new(),
            final_time: f64::NAN,
            final_states: indexmap::IndexMap::new(),
            extrema: indexmap::IndexMap::new(),
            stats: Stats::default(),
            evaluations: 0,
            csv: None,
        }
    }
}

/// The whole run.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Flight-model name.
    pub name: String,
    /// Provenance.
    pub provenance: serde_json::Value,
    /// One report per body.
    pub bodies: Vec<BodyReport>,
}

fn states_of(ev: &Evaluator) -> indexmap::IndexMap<Arc<str>, Vec<f64>> {
    let states = ev.state_variables();
    let mut map = indexmap::IndexMap::with_capacity(states.len());
    for (name, v) in states {
        map.insert(name.clone(), ev.store[v.slot..v.slot + v.size].to_vec());
    }
    map
}

/// Provenance recorded in the summary: libraries with paths, versions and hashes, Earth
/// constants, the launch epoch (null without one), integrator settings, CPU.
pub fn provenance(p: &Prepared) -> serde_json::Value {
    provenance_of(&p.flight, &p.registry)
}

fn provenance_of(flight: &LoadedFlightModel, registry: &Registry) -> serde_json::Value {
    let libs: Vec<serde_json::Value> = registry
        .libraries()
        .iter()
        .map(|l| {
            serde_json::json!({
                "library": l.info().library,
                "version": l.info().library_version,
                "plugin_api_version": l.info().api_version,
                "path": l.path().map(|p| p.display().to_string()),
                "sha256": l.sha256(),
            })
        })
        .collect();
    let i = &flight.model.integrator;
    let e = &flight.model.earth;
    serde_json::json!({
        "flight_model": flight.path.display().to_string(),
        "rts_version": env!("CARGO_PKG_VERSION"),
        "plugin_api_version": rts_plugin_api::API_VERSION,
        "libraries": libs,
        "earth": {
            "semi_major_axis": e.semi_major_axis, "flattening": e.flattening, "gm": e.gm,
            "j2": e.j2, "rotation_rate": e.rotation_rate,
        },
        "epoch": flight.model.epoch.as_ref().map(|ep| serde_json::json!({
            "utc": ep.utc, "earth_rotation_angle": ep.earth_rotation_angle,
            "earth_rotation_angle_deg": ep.earth_rotation_angle.to_degrees(),
            "source": if ep.overridden { "earth_rotation_angle_deg" } else { "utc (UT1 = UTC)" },
        })),
        "integrator": {
            "method": format!("{:?}", i.method).to_lowercase(), "rtol": i.rtol, "atol": i.atol,
            "h_init": i.h_init, "h_min": i.h_min, "h_max": i.h_max, "step": i.step,
            "event_landing": i.event_landing,
        },
        "cpu": cpu_model(),
    })
}

/// The CPU model name (read once per process).
fn cpu_model() -> String {
    static CPU: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    CPU.get_or_init(|| {
        std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|v| v.trim().to_string())
            })
            .unwrap_or_else(|| std::env::consts::ARCH.to_string())
    })
    .clone()
}

/// Run every body and write `<body>.csv` and `summary.json` into `out_dir`. A failed body
/// keeps (and flushes) what it wrote; the summary records the failure.
pub fn run(prepared: Prepared, out_dir: &Path) -> Result<RunSummary, HostError> {
    std::fs::create_dir_all(out_dir).map_err(|e| RunError::Output {
        path: out_dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut teardown = Teardown::empty();
    let (summary, first_error) = fly_bodies(prepared, Some(out_dir), &mut teardown, true)?;
    let summary_path = out_dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).map_err(|e| RunError::Output {
        path: summary_path.clone(),
        message: e.to_string(),
    })?;
    std::fs::write(&summary_path, text + "\n").map_err(|e| RunError::Output {
        path: summary_path.clone(),
        message: e.to_string(),
    })?;
    match first_error {
        Some(e) => Err(e.into()),
        None => Ok(summary),
    }
}

/// Run every body without writing anything: the summary alone (a Monte Carlo run). A failed
/// body is recorded in its report (`status` `failed`, `error`), as in [`run`]; the extrema are
/// those of the same output rows [`run`] would write.
pub fn run_in_memory(prepared: Prepared) -> RunSummary {
    let (mut summary, teardown) = run_in_memory_deferred(prepared);
    summary.provenance = teardown.provenance();
    summary
}

/// What a flight leaves behind: the flight model, the wired bodies with their model
/// instances, and the plugin libraries. Dropping it frees the instances, then unloads the
/// libraries.
pub struct Teardown {
    /// Held only to be dropped first: the instances go before their libraries.
    #[allow(dead_code)]
    evaluators: Vec<Evaluator>,
    flight: Option<LoadedFlightModel>,
    registry: Option<Registry>,
}

impl Teardown {
    fn empty() -> Self {
        Teardown {
            evaluators: Vec::new(),
            flight: None,
            registry: None,
        }
    }

    /// The provenance record of the flight (see [`provenance`]); `null` if the flight model
    /// never got as far as flying.
    pub fn provenance(&self) -> serde_json::Value {
        match (&self.flight, &self.registry) {
            (Some(flight), Some(registry)) => provenance_of(flight, registry),
            _ => serde_json::Value::Null,
        }
    }
}

/// As [`run_in_memory`], handing back what the flight leaves behind instead of freeing it,
/// for a caller that frees it later (outside a timed region, or on another thread); the
/// summary's provenance is left `null` (ask [`Teardown::provenance`]).
pub fn run_in_memory_deferred(prepared: Prepared) -> (RunSummary, Teardown) {
    let mut teardown = Teardown::empty();
    let summary = match fly_bodies(prepared, None, &mut teardown, false) {
        Ok((summary, _)) => summary,
        // Without files there is no output error to stop on.
        Err(e) => RunSummary {
            name: String::new(),
            provenance: serde_json::Value::Null,
            bodies: vec![BodyReport::not_flown("", e.to_string())],
        },
    };
    (summary, teardown)
}

/// Fly every body in order, writing `<body>.csv` into `out_dir` when given. Returns the
/// summary and the first body error.
fn fly_bodies(
    prepared: Prepared,
    out_dir: Option<&Path>,
    teardown: &mut Teardown,
    with_provenance: bool,
) -> Result<(RunSummary, Option<RunError>), HostError> {
    let Prepared {
        flight,
        registry,
        bodies,
    } = prepared;
    let mut reports: Vec<BodyReport> = Vec::new();
    let mut first_error: Option<RunError> = None;
    for (body, columns) in bodies {
        let start = match &body.separates_from {
            None => Ok((flight.model.start_time, Vec::new())),
            Some(sep) => separation_start(&body, sep, &reports),
        };
        let (t0, copies) = match start {
            Ok(s) => s,
            Err(message) => {
                reports.push(BodyReport::not_flown(&body.name, message));
                continue;
            }
        };
        let csv_path = out_dir.map(|d| d.join(format!("{}.csv", body.name)));
        let (report, error, ev) =
            run_body(&flight, body, &columns, csv_path.as_deref(), t0, &copies)?;
        teardown.evaluators.push(ev);
        reports.push(report);
        if first_error.is_none() {
            first_error = error;
        }
    }
    // After the flight: the libraries' hashes were computed meanwhile in the background.
    let name = flight.model.name.clone();
    let provenance = if with_provenance {
        provenance_of(&flight, &registry)
    } else {
        serde_json::Value::Null
    };
    teardown.flight = Some(flight);
    teardown.registry = Some(registry);
    let summary = RunSummary {
        name,
        provenance,
        bodies: reports,
    };
    Ok((summary, first_error))
}

/// The start time of a separated body and the values it copies (store index, value), from
/// the report of the body it separates from; an error message if that body never reached the
/// event.
fn separation_start(
    body: &Body,
    sep: &crate::config::SeparatesFrom,
    reports: &[BodyReport],
) -> Result<(f64, Vec<(usize, f64)>), String> {
    let parent = reports.iter().find(|r| r.body == sep.body);
    let event = parent.and_then(|r| r.events.iter().find(|e| e.name == sep.event));
    let Some(event) = event else {
        return Err(format!(
            "body `{}` did not start: body `{}` did not reach its event `{}`{}",
            body.name,
            sep.body,
            sep.event,
            parent
                .and_then(|r| r.error.as_ref())
                .map(|e| format!(" ({e})"))
                .unwrap_or_default()
        ));
    };
    let mut values = Vec::new();
    for c in &body.inherited {
        for k in 0..c.size {
            values.push((c.to + k, event.store[c.from + k]));
        }
    }
    Ok((event.time, values))
}

enum AnyStepper {
    Dopri5(Dopri5),
    Rk4(Rk4),
}

macro_rules! dispatch {
    ($s:expr, $x:ident => $body:expr) => {
        match $s {
            AnyStepper::Dopri5($x) => $body,
            AnyStepper::Rk4($x) => $body,
        }
    };
}

impl AnyStepper {
    fn start(
        &mut self,
        sys: &mut System<'_>,
        t: f64,
        y: &[f64],
    ) -> Result<(), IntegratorError<RunError>> {
        dispatch!(self, s => s.start(sys, t, y))
    }
    fn start_with_step(
        &mut self,
        sys: &mut System<'_>,
        t: f64,
        y: &[f64],
        h: f64,
    ) -> Result<(), IntegratorError<RunError>> {
        dispatch!(self, s => s.start_with_step(sys, t, y, h))
    }
    fn step(
        &mut self,
        sys: &mut System<'_>,
        t_stop: f64,
    ) -> Result<f64, IntegratorError<RunError>> {
        dispatch!(self, s => s.step(sys, t_stop))
    }
    fn y(&self) -> &[f64] {
        dispatch!(self, s => s.y())
    }
    /// The step size the next step would try (s).
    fn next_h(&self) -> f64 {
        match self {
            AnyStepper::Dopri5(s) => s.next_h(),
            AnyStepper::Rk4(s) => s.last_h(),
        }
    }
    fn dense(&self, t: f64, out: &mut [f64]) {
        dispatch!(self, s => s.dense(t, out))
    }
    fn stats(&self) -> Stats {
        dispatch!(self, s => s.stats())
    }
}

/// The stepper of a phase whose own `h_max` is `h_max_phase` (s): `spare`, the previous
/// phase's DOPRI5 stepper, reset to this phase's limits (its buffers kept), or a new one.
fn make_stepper(
    flight: &LoadedFlightModel,
    atol: &[f64],
    h_max_phase: Option<f64>,
    spare: Option<AnyStepper>,
) -> Result<AnyStepper, String> {
    let i = &flight.model.integrator;
    let n = atol.len();
    match i.method {
        Method::Dopri5 => {
            let h_min = i.h_min.unwrap_or(1e-12);
            let h_max = h_max_phase.or(i.h_max).unwrap_or(f64::INFINITY);
            let limits = StepLimits {
                h_init: i.h_init.map(|h| h.min(h_max)),
                h_min,
                h_max,
                max_steps: i.max_steps.unwrap_or(10_000_000),
            };
            if let Some(AnyStepper::Dopri5(mut stepper)) = spare {
                stepper.reset(limits)?;
                return Ok(AnyStepper::Dopri5(stepper));
            }
            Dopri5::new(
                n,
                Tolerances {
                    rtol: i.rtol.unwrap_or(1e-6),
                    atol: atol.to_vec(),
                },
                limits,
            )
            .map(AnyStepper::Dopri5)
        }
        Method::Rk4 => Rk4::new(n, i.step.unwrap_or(0.01)).map(AnyStepper::Rk4),
    }
}

fn add_stats(total: &mut Stats, s: Stats) {
    total.steps += s.steps;
    total.rejected += s.rejected;
    total.non_finite += s.non_finite;
    total.evaluations += s.evaluations;
}

struct Progress {
    csv: CsvSink,
    extrema: Extrema,
    interval: f64,
    start: f64,
    next_row: u64,
    /// Store index of every column.
    column_slots: Vec<usize>,
    /// The models the columns need in the current phase: what a grid row evaluates.
    row_cone: Option<ConeId>,
}

impl Progress {
    fn grid_time(&self) -> f64 {
        self.start + self.next_row as f64 * self.interval
    }

    fn same_time(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
    }

    /// Write the row of the store's current values unless one was written at that time.
    fn row(&mut self, store: &[f64]) -> Result<(), RunError> {
        let t = store[crate::wiring::SLOT_TIME];
        if self.csv.last_time().is_some_and(|l| Self::same_time(l, t)) {
            self.extrema.update(store);
            return Ok(());
        }
        self.row_always(store)
    }

    /// Write the row of the store's current values, also when a row was written at that
    /// time: the first row of a phase repeats the event time with the values after the event.
    fn row_always(&mut self, store: &[f64]) -> Result<(), RunError> {
        let t = store[crate::wiring::SLOT_TIME];
        self.extrema.update(store);
        while self.grid_time() < t || Self::same_time(self.grid_time(), t) {
            self.next_row += 1;
        }
        self.csv.row(store)
    }
}

fn integrator_error(
    body: &str,
    phase: &str,
    ev: &Evaluator,
    e: IntegratorError<RunError>,
) -> RunError {
    match e {
        IntegratorError::NonFinite { source, h, .. } => match source {
            RunError::Model {
                body,
                instance,
                call,
                time,
                mut error,
            } => {
                error
                    .message
                    .push_str(&format!(" (the step was retried down to h = {h:e} s)"));
                RunError::Model {
                    body,
                    instance,
                    call,
                    time,
                    error,
                }
            }
            RunError::NonFinite {
                body,
                variable,
                value,
                time,
                context,
            } => RunError::NonFinite {
                body,
                variable,
                value,
                time,
                context: format!("{context} (the step was retried down to h = {h:e} s)"),
            },
            other => other,
        },
        IntegratorError::Fatal { source, .. } => source,
        IntegratorError::StepTooSmall { t, h, worst_state } => RunError::Integrator {
            body: body.to_string(),
            phase: phase.to_string(),
            time: t,
            message: format!(
                "error test failed at the minimum step h = {h} s; the largest error is in `{}`",
                ev.state_name(worst_state)
            ),
        },
        IntegratorError::NonFiniteState { t, state } => RunError::Integrator {
            body: body.to_string(),
            phase: phase.to_string(),
            time: t,
            message: format!("state `{}` is not finite", ev.state_name(state)),
        },
        IntegratorError::TooManySteps { t, max_steps } => RunError::Integrator {
            body: body.to_string(),
            phase: phase.to_string(),
            time: t,
            message: format!("more than {max_steps} steps (integrator.max_steps)"),
        },
        IntegratorError::InvalidSettings(m) => RunError::Integrator {
            body: body.to_string(),
            phase: phase.to_string(),
            time: f64::NAN,
            message: format!("invalid integrator settings: {m}"),
        },
    }
}

fn condition_value(ev: &Evaluator, slot: usize, value: f64) -> f64 {
    ev.store[slot] - value
}

fn crossed(direction: CrossingDirection, before: f64, after: f64) -> bool {
    match direction {
        CrossingDirection::Down => before > 0.0 && after <= 0.0,
        CrossingDirection::Up => before < 0.0 && after >= 0.0,
        CrossingDirection::Either => {
            (before > 0.0 && after <= 0.0) || (before < 0.0 && after >= 0.0)
        }
    }
}

fn holds_at_entry(direction: CrossingDirection, g: f64) -> bool {
    match direction {
        CrossingDirection::Down => g <= 0.0,
        CrossingDirection::Up => g >= 0.0,
        CrossingDirection::Either => g == 0.0,
    }
}

/// The members of `until` that are not `any`/`all`, in JSON order (the order of
/// [`Ending::leaves`]), into `out`.
fn leaf_conditions<'a>(until: &'a EndCondition, out: &mut Vec<&'a EndCondition>) {
    match until {
        EndCondition::Any(m) | EndCondition::All(m) => {
            for c in m {
                leaf_conditions(c, out);
            }
        }
        _ => out.push(until),
    }
}

/// One member (a leaf) of a phase's condition during the run.
#[derive(Debug, Clone, Copy)]
enum Leaf {
    /// Fires when the time reaches it (an `after` resolved at phase entry).
    Time(f64),
    /// Fires when the store value crosses the threshold.
    Crossing {
        slot: usize,
        value: f64,
        direction: CrossingDirection,
    },
}

/// The shape of a condition, over indices into `Ending::leaves` (numbered in JSON order).
enum Tree {
    Leaf(usize),
    Any(Vec<Tree>),
    All(Vec<Tree>),
}

/// A phase's condition during the run: which members fired, and when.
struct Ending {
    tree: Tree,
    leaves: Vec<Leaf>,
    /// Firing time of every leaf.
    fired: Vec<Option<f64>>,
    /// Leaves in the order they fired.
    order: Vec<usize>,
    /// Condition value of every unfired crossing at the start of the step.
    g_prev: Vec<Option<f64>>,
}

impl Ending {
    fn new(until: &EndCondition, events: &[EventRecord], start: f64) -> Self {
        let mut e = Ending {
            tree: Tree::Leaf(0),
            leaves: Vec::new(),
            fired: Vec::new(),
            order: Vec::new(),
            g_prev: Vec::new(),
        };
        e.tree = e.build(until, events, start);
        e.fired = vec![None; e.leaves.len()];
        e.g_prev = vec![None; e.leaves.len()];
        e
    }

    fn build(&mut self, c: &EndCondition, events: &[EventRecord], start: f64) -> Tree {
        let leaf = match c {
            EndCondition::Time(t) => Leaf::Time(*t),
            EndCondition::Crossing {
                slot,
                value,
                direction,
                ..
            } => Leaf::Crossing {
                slot: *slot,
                value: *value,
                direction: *direction,
            },
            // Wiring checked that the event is an earlier phase's, which has happened.
            EndCondition::After { phase, delay, .. } => {
                Leaf::Time(phase.map_or(start, |k| events[k].time) + delay)
            }
            EndCondition::Any(m) => {
                return Tree::Any(m.iter().map(|c| self.build(c, events, start)).collect())
            }
            EndCondition::All(m) => {
                return Tree::All(m.iter().map(|c| self.build(c, events, start)).collect())
            }
        };
        self.leaves.push(leaf);
        Tree::Leaf(self.leaves.len() - 1)
    }

    fn holds(&self, tree: &Tree) -> bool {
        match tree {
            Tree::Leaf(i) => self.fired[*i].is_some(),
            Tree::Any(m) => m.iter().any(|t| self.holds(t)),
            Tree::All(m) => m.iter().all(|t| self.holds(t)),
        }
    }

    /// Mark leaf `i` fired at `t`; true if the whole condition now holds.
    fn fire(&mut self, i: usize, t: f64) -> bool {
        self.fired[i] = Some(t);
        self.order.push(i);
        self.holds(&self.tree)
    }

    /// Fire, in JSON order, the members already true at phase entry; true if that ends the
    /// phase.
    fn fire_at_entry(&mut self, ev: &Evaluator, t: f64) -> bool {
        for i in 0..self.leaves.len() {
            let now = match self.leaves[i] {
                Leaf::Time(te) => t >= te,
                Leaf::Crossing {
                    slot,
                    value,
                    direction,
                } => holds_at_entry(direction, condition_value(ev, slot, value)),
            };
            if now && self.fire(i, t) {
                return true;
            }
        }
        false
    }

    /// The unfired crossings into `out` (cleared first): (leaf, slot, value, direction).
    fn crossings_into(&self, out: &mut Vec<(usize, usize, f64, CrossingDirection)>) {
        out.clear();
        out.extend(
            (0..self.leaves.len())
                .filter(|&i| self.fired[i].is_none())
                .filter_map(|i| match self.leaves[i] {
                    Leaf::Crossing {
                        slot,
                        value,
                        direction,
                    } => Some((i, slot, value, direction)),
                    Leaf::Time(_) => None,
                }),
        );
    }

    /// The earliest time of an unfired time member (infinity if none).
    fn t_end(&self) -> f64 {
        (0..self.leaves.len())
            .filter(|&i| self.fired[i].is_none())
            .filter_map(|i| match self.leaves[i] {
                Leaf::Time(te) => Some(te),
                Leaf::Crossing { .. } => None,
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The event record's text: the condition (`text`, its description), and for a
    /// combination the members that fired.
    fn condition(&self, until: &EndCondition, text: &str) -> String {
        match until {
            EndCondition::Any(_) | EndCondition::All(_) => {
                let mut members = Vec::new();
                leaf_conditions(until, &mut members);
                format!(
                    "{text} (fired: {})",
                    self.order
                        .iter()
                        .map(|&i| format!(
                            "{} at {} s",
                            members[i].describe(),
                            self.fired[i].unwrap_or(f64::NAN)
                        ))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
            _ => text.to_string(),
        }
    }
}

/// Integrate one body through all its phases. Returns its report and, for a failed run, the
/// error (after flushing the CSV). Only output failures that prevent writing abort early.
fn run_body(
    flight: &LoadedFlightModel,
    body: Body,
    columns: &Columns,
    csv_path: Option<&Path>,
    t0: f64,
    copies: &[(usize, f64)],
) -> Result<(BodyReport, Option<RunError>, Evaluator), HostError> {
    let name = body.name.clone();
    let mut ev = Evaluator::new(body);
    for &(slot, value) in copies {
        ev.store[slot] = value;
    }
    let n = ev.body.n_states;
    let mut progress = Progress {
        csv: match csv_path {
            Some(path) => CsvSink::create(path, columns)?,
            None => CsvSink::discard(),
        },
        extrema: Extrema::new(columns),
        interval: flight.model.output.interval,
        start: flight.model.start_time,
        next_row: 0,
        column_slots: columns.slots.clone(),
        row_cone: None,
    };
    let mut y = vec![0.0; n];
    let mut dydt = vec![0.0; n];
    let mut events = Vec::new();
    let mut stats = Stats::default();
    let mut t = t0;
    let result = fly(
        flight,
        &mut ev,
        &mut progress,
        &mut y,
        &mut dydt,
        &mut t,
        &mut events,
        &mut stats,
    );
    let flushed = progress.csv.flush();
    let error = match (result, flushed) {
        (Err(e), _) => Some(e),
        (Ok(()), Err(e)) => Some(e),
        (Ok(()), Ok(())) => None,
    };
    let mut extrema = indexmap::IndexMap::with_capacity(progress.extrema.values.len());
    extrema.extend(
        columns.names[1..]
            .iter()
            .zip(&progress.extrema.values)
            .filter_map(|(n, e)| e.map(|e| (n.clone(), e))),
    );
    let report = BodyReport {
        body: name,
        status: if error.is_some() {
            "failed"
        } else {
            "completed"
        }
        .to_string(),
        error: error.as_ref().map(|e| e.to_string()),
        start_time: t0,
        events,
        final_time: t,
        final_states: states_of(&ev),
        extrema,
        stats,
        evaluations: ev.evaluations,
        csv: csv_path.map(Path::to_path_buf),
    };
    Ok((report, error, ev))
}

#[allow(clippy::too_many_arguments)]
fn fly(
    flight: &LoadedFlightModel,
    ev: &mut Evaluator,
    progress: &mut Progress,
    y: &mut [f64],
    dydt: &mut [f64],
    t: &mut f64,
    events: &mut Vec<EventRecord>,
    stats: &mut Stats,
) -> Result<(), RunError> {
    let body_name = ev.body.name.clone();
    let atol = ev.body.atol.clone();
    let mut y_event = vec![0.0; y.len()];
    let mut y_start = vec![0.0; y.len()];
    // Per-step bookkeeping of the phase conditions, reused across steps (no allocation in
    // the step loop): the unfired crossings, their values at the end of the step, and the
    // members firing in the step.
    let mut unfired: Vec<(usize, usize, f64, CrossingDirection)> = Vec::new();
    let mut g_new: Vec<f64> = Vec::new();
    let mut fires: Vec<(f64, usize, bool)> = Vec::new();
    let t_start = *t;
    let mut clock = DiscreteClock::new(ev, t_start);
    let mut spare_stepper = None;
    let dense_landing = flight.model.integrator.event_landing == EventLanding::DenseOutput;
    ev.states_from_store(y);
    for k in 0..ev.body.phases.len() {
        ev.phase = k;
        let phase_name = ev.body.phases[k].name.clone();
        let until = ev.body.phases[k].until.clone();
        ev.initialise(*t, y, dydt)?;
        clock.run_due(ev, *t, y, dydt)?;
        if k == 0 {
            progress.row(&ev.store)?;
        } else {
            progress.row_always(&ev.store)?;
        }
        let spare = spare_stepper.take();
        let mut stepper =
            make_stepper(flight, &atol, ev.body.phases[k].h_max, spare).map_err(|m| {
                RunError::Integrator {
                    body: body_name.clone(),
                    phase: phase_name.clone(),
                    time: *t,
                    message: format!("invalid integrator settings: {m}"),
                }
            })?;
        let mut ending = Ending::new(&until, events, t_start);
        let ended_at_entry = ending.fire_at_entry(ev, *t);
        // Rows and the location of a crossing evaluate only the models their values need
        // (every model with `stage_models` = `all`).
        let partial =
            flight.model.integrator.stage_models == crate::config::StageModels::Derivatives;
        progress.row_cone = partial.then(|| ev.cone(&progress.column_slots));
        let leaf_cones: Vec<Option<ConeId>> = ending
            .leaves
            .iter()
            .map(|leaf| match *leaf {
                Leaf::Crossing { slot, .. } if partial => Some(ev.cone(&[slot])),
                Leaf::Crossing { .. } | Leaf::Time(_) => None,
            })
            .collect();
        // The models' next breakpoint: no step spans it, and the integration restarts there
        // (with the step size it had: `resume_h`), because the derivatives may jump.
        let mut next_break = ev.next_breakpoint(*t)?;
        let mut resume_h: Option<f64> = None;
        let mut restart = true;
        let mut end_now = false;
        // The store holds output rows' values instead of those at (t, y): evaluate at (t, y)
        // before anything reads it (deferred: the next step overwrites it anyway).
        let mut stale = false;
        loop {
            if ended_at_entry {
                break;
            }
            if restart {
                if stale {
                    ev.evaluate(*t, y, dydt)?;
                    stale = false;
                }
                // The store holds the state at t here; `start` leaves it at a trial point.
                ending.crossings_into(&mut unfired);
                for &(i, slot, value, _) in &unfired {
                    ending.g_prev[i] = Some(condition_value(ev, slot, value));
                }
                let started = match resume_h.take() {
                    Some(h) => stepper.start_with_step(&mut System::new(ev), *t, y, h),
                    None => stepper.start(&mut System::new(ev), *t, y),
                };
                started.map_err(|e| integrator_error(&body_name, &phase_name, ev, e))?;
                restart = false;
            }
            let t_prev = *t;
            y_start.copy_from_slice(y);
            let t_end = ending.t_end();
            let t_stop = t_end.min(clock.next_tick(ev)).min(next_break);
            let evaluations_before = ev.evaluations;
            let mut system = System {
                evaluator: ev,
                breakpoint: next_break,
            };
            let t_new = match stepper.step(&mut system, t_stop) {
                Ok(t_new) => t_new,
                Err(e) => {
                    if stale && ev.evaluations == evaluations_before {
                        // Failed before evaluating anything: leave the store at (t, y), as
                        // without the deferred evaluation.
                        let _ = ev.evaluate(*t, y, dydt);
                    }
                    return Err(integrator_error(&body_name, &phase_name, ev, e));
                }
            };
            stale = false;
            y.copy_from_slice(stepper.y());
            // The last stage of the step (DOPRI5's FSAL stage) was evaluated at (t_new, y):
            // the store holds it, so this only copies its derivatives.
            ev.evaluate_cached(t_new, y, dydt)?;
            // Every member that fires in this step, with its time: crossings located on the
            // dense output, time members at the end of the step.
            ending.crossings_into(&mut unfired);
            g_new.clear();
            g_new.extend(
                unfired
                    .iter()
                    .map(|&(_, slot, value, _)| condition_value(ev, slot, value)),
            );
            fires.clear();
            for (&(i, slot, value, dir), &gn) in unfired.iter().zip(&g_new) {
                let Some(gp) = ending.g_prev[i] else {
                    continue;
                };
                if crossed(dir, gp, gn) {
                    let cone = leaf_cones[i];
                    let t_cross = locate_crossing(
                        |tt| {
                            stepper.dense(tt, &mut y_event);
                            match cone {
                                Some(cone) => ev.evaluate_cone(tt, &y_event, dydt, cone)?,
                                None => ev.evaluate(tt, &y_event, dydt)?,
                            }
                            Ok::<f64, RunError>(condition_value(ev, slot, value))
                        },
                        t_prev,
                        gp,
                        t_new,
                        gn,
                    )?;
                    fires.push((t_cross, i, true));
                }
            }
            let located = !fires.is_empty();
            if t_new >= t_end {
                for i in 0..ending.leaves.len() {
                    if let (None, Leaf::Time(te)) = (ending.fired[i], ending.leaves[i]) {
                        if t_new >= te {
                            fires.push((t_new, i, false));
                        }
                    }
                }
            }
            // In time order; members firing at the same instant in JSON order.
            fires.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut crossing_end = None;
            for &(tf, i, is_crossing) in &fires {
                if ending.fire(i, tf) {
                    if is_crossing {
                        crossing_end = Some(tf);
                    } else {
                        end_now = true;
                    }
                    break;
                }
            }
            if let Some(t_event) = crossing_end {
                // Land on the event by integrating again from the start of the step (unless
                // `event_landing` is `dense_output`): the dense output of a step that spans
                // a discontinuity of the right-hand side (a thrust cut-off at burnout) is
                // less accurate than steps ending there.
                if t_event == t_new {
                    // The step ended on the event (a crossing exactly at a breakpoint or at
                    // the step's end): its end state is the state at the event.
                    write_grid_rows(progress, &stepper, ev, &mut y_event, dydt, t_new, false)?;
                } else if t_event > t_prev && dense_landing {
                    // The state the crossing was located on.
                    write_grid_rows(progress, &stepper, ev, &mut y_event, dydt, t_event, false)?;
                    stepper.dense(t_event, y);
                } else if t_event > t_prev {
                    // One step over the whole span first: shorter than the accepted step
                    // that contained the event, and no longer across it.
                    stepper
                        .start_with_step(&mut System::new(ev), t_prev, &y_start, t_event - t_prev)
                        .map_err(|e| integrator_error(&body_name, &phase_name, ev, e))?;
                    loop {
                        let reached = stepper
                            .step(&mut System::new(ev), t_event)
                            .map_err(|e| integrator_error(&body_name, &phase_name, ev, e))?;
                        let last = reached >= t_event;
                        write_grid_rows(
                            progress,
                            &stepper,
                            ev,
                            &mut y_event,
                            dydt,
                            reached,
                            !last,
                        )?;
                        if last {
                            break;
                        }
                    }
                    y.copy_from_slice(stepper.y());
                } else {
                    y.copy_from_slice(&y_start);
                }
                ev.evaluate(t_event, y, dydt)?;
                *t = t_event;
                break;
            }
            for (&(i, ..), &gn) in unfired.iter().zip(&g_new) {
                ending.g_prev[i] = Some(gn);
            }
            if located {
                // Locating left the store at a point inside the step.
                ev.evaluate_cached(t_new, y, dydt)?;
            }
            if ev.step_accepted(t_new, dydt)? {
                ev.evaluate(t_new, y, dydt)?;
            }
            if t_new == next_break {
                restart = true;
                resume_h = Some(stepper.next_h());
            }
            next_break = ev.next_breakpoint(t_new)?;
            progress.extrema.update(&ev.store);
            // A row at a sample time shows the values after that sample's update.
            let sample_now = Progress::same_time(t_new, clock.next_tick(ev));
            // Rows leave the store at their own times: the store is at t_new again only after
            // another evaluation there, made when something reads it (at the end of the phase
            // or at a sample time; the next step overwrites it).
            stale = write_grid_rows(
                progress,
                &stepper,
                ev,
                &mut y_event,
                dydt,
                t_new,
                !sample_now,
            )?;
            *t = t_new;
            if end_now {
                break;
            }
            // A model due evaluates at (t, y) first.
            if clock.run_due(ev, *t, y, dydt)? {
                stale = false;
                restart = true;
                if write_grid_rows(progress, &stepper, ev, &mut y_event, dydt, t_new, true)? {
                    ev.evaluate(t_new, y, dydt)?;
                }
                // The update may have moved a model's next breakpoint.
                next_break = ev.next_breakpoint(t_new)?;
            }
        }
        if stale {
            ev.evaluate(*t, y, dydt)?;
        }
        add_stats(stats, stepper.stats());
        spare_stepper = Some(stepper);
        clock.run_due(ev, *t, y, dydt)?;
        progress.row(&ev.store)?;
        let plan = &ev.body.phases[k];
        events.push(EventRecord {
            name: plan.event_name.clone(),
            phase: phase_name.clone(),
            condition: ending.condition(&until, &plan.until_text),
            time: *t,
            states: states_of(ev),
            store: ev.store.clone(),
        });
        ev.on_event(*t, &events[events.len() - 1].name, dydt)?;
        ev.states_from_store(y);
    }
    Ok(())
}

/// The sample times of the discrete models: model i updates at start + k * period.
struct DiscreteClock {
    start: f64,
    models: Vec<(usize, f64)>,
    next: Vec<u64>,
    due: Vec<usize>,
}

impl DiscreteClock {
    fn new(ev: &Evaluator, start: f64) -> Self {
        let models: Vec<(usize, f64)> = ev
            .body
            .layouts
            .iter()
            .enumerate()
            .filter_map(|(i, l)| l.decl.sample_period.map(|p| (i, p)))
            .collect();
        DiscreteClock {
            start,
            next: vec![0; models.len()],
            due: Vec::with_capacity(models.len()),
            models,
        }
    }

    fn tick(&self, k: usize) -> f64 {
        self.start + self.next[k] as f64 * self.models[k].1
    }

    /// The next sample time of any enabled discrete model (infinity if none).
    fn next_tick(&self, ev: &Evaluator) -> f64 {
        let enabled = &ev.body.phases[ev.phase].enabled;
        (0..self.models.len())
            .filter(|&k| enabled[self.models[k].0])
            .map(|k| self.tick(k))
            .fold(f64::INFINITY, f64::min)
    }

    /// Run `discrete_update` of every enabled model whose sample time is `t`; true if any ran
    /// (the integrator must then restart: its inputs jumped).
    fn run_due(
        &mut self,
        ev: &mut Evaluator,
        t: f64,
        y: &mut [f64],
        dydt: &mut [f64],
    ) -> Result<bool, RunError> {
        self.due.clear();
        let enabled = &ev.body.phases[ev.phase].enabled;
        for k in 0..self.models.len() {
            while self.tick(k) < t || Progress::same_time(self.tick(k), t) {
                if enabled[self.models[k].0] && Progress::same_time(self.tick(k), t) {
                    self.due.push(self.models[k].0);
                }
                self.next[k] += 1;
            }
        }
        if self.due.is_empty() {
            return Ok(false);
        }
        ev.evaluate_cached(t, y, dydt)?;
        ev.discrete_update(t, &self.due, dydt)?;
        ev.states_from_store(y);
        ev.evaluate(t, y, dydt)?;
        Ok(true)
    }
}

/// Write the grid rows in (t_prev, t_to] (or up to but not at t_to when `inclusive` is false),
/// from the dense output, evaluating the models at each.
fn write_grid_rows(
    progress: &mut Progress,
    stepper: &AnyStepper,
    ev: &mut Evaluator,
    y_row: &mut [f64],
    dydt: &mut [f64],
    t_to: f64,
    inclusive: bool,
) -> Result<bool, RunError> {
    let mut wrote = false;
    loop {
        let tg = progress.grid_time();
        let before_end = if inclusive {
            tg <= t_to || Progress::same_time(tg, t_to)
        } else {
            tg < t_to && !Progress::same_time(tg, t_to)
        };
        if !before_end {
            return Ok(wrote);
        }
        let tg = if Progress::same_time(tg, t_to) {
            t_to
        } else {
            tg
        };
        stepper.dense(tg, y_row);
        match progress.row_cone {
            Some(cone) => ev.evaluate_cone(tg, y_row, dydt, cone)?,
            None => ev.evaluate(tg, y_row, dydt)?,
        }
        progress.row(&ev.store)?;
        wrote = true;
        if progress.grid_time() <= tg {
            progress.next_row += 1;
        }
    }
}

/// Load, wire and run a flight-model file: the library entry point behind `rts run`.
pub fn run_file(
    path: &Path,
    plugin_path: &crate::loader::PluginPath,
    out_dir: &Path,
) -> Result<RunSummary, HostError> {
    let flight = crate::config::load(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let registry = Registry::load(&flight.model.plugins, plugin_path, base)?;
    let prepared = prepare(flight, registry)?;
    run(prepared, out_dir)
}
