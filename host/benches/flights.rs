//! Flight benchmarks of the host: a plain bench binary (`harness = false`) timed with
//! `std::time::Instant`, reporting medians over repeated runs and their spread.
//!
//! ```sh
//! cargo build --release --workspace && cargo bench -p rts-host --bench flights
//! ```
//!
//! For every NESC check-case in `flight-models/nesc` and the closed-form fixtures it measures,
//! side by side in one run:
//!
//! - load and wire (not flying): `config::load` (parse), `Registry::load` of the plugin
//!   libraries built by `cargo build --release --workspace` (open, ABI check, SHA-256 of the
//!   file) and `run::prepare` (create the instances and wire), each a median;
//! - the flight (`run::run` into a temporary folder, CSV and summary included), a median,
//!   with the models called through the dynamic libraries and with the same model crates
//!   linked statically into this binary (`LoadedLibrary::linked`), both through the same
//!   host gather/scatter, so the ratio is the cost of the plugin call alone;
//! - the cost of one evaluation of the model graph (`Evaluator::evaluate` repeated at the
//!   initial point), dynamic and static;
//! - the integrator work of every body: accepted and rejected steps, right-hand-side
//!   evaluations, and all model-graph evaluations (including output rows and event location);
//! - a tolerance sweep (rtol 1e-6 .. 1e-12) of one case: steps, rejections and evaluations
//!   against the tolerance, with the absolute tolerances scaled with rtol and left alone.
//!
//! - allocations, counted by a counting global allocator of this binary on the statically
//!   linked build (the allocator of a plugin library is its own, invisible to the host's):
//!   heap allocations per model-graph evaluation after the first, and per accepted step of a
//!   whole flight (the flight flown at the model's tolerances and at tolerances ten times
//!   tighter, in memory: the difference in allocations over the difference in steps);
//! - the flight in memory (`run::run_in_memory_deferred`: from t = 0 to the last row and the
//!   summary, no files; freeing the wired bodies and unloading the libraries afterwards, the
//!   counterpart of loading and wiring, is not timed).
//!
//! - a per-model breakdown of one evaluation (VSB-30's stack, upper and payload, NESC case 6,
//!   the RocketPy-comparable rocket on the rail and in the boost):
//!   every model call of the phase's order timed alone, statically linked
//!   (`RTS_BENCH_BREAKDOWN=1`: only that).
//!
//! VLM-1 and VSB-30 (`flight-models/vlm1`, `flight-models/vsb30`, when present) are flown with
//! every body. `RTS_BENCH_PROFILE_EVAL=<case>` or `RTS_BENCH_PROFILE_FLIGHT=<case>` only
//! evaluate or fly that case repeatedly (for `perf record`).
//!
//! Ratios are medians of the ratios of runs made back to back (dynamic, then static), so slow
//! drift of the machine cancels. `RTS_BENCH_REPEATS` (default 11) sets the repetitions (short
//! flights are flown more often, until their dynamic runs add up to 0.3 s); a command-line word filters the cases by name (`cargo bench -p rts-host --bench flights --
//! case02`).

mod common;

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rts_host::config::{self, LoadedFlightModel};
use rts_host::engine::Evaluator;
use rts_host::loader::{library_file_name, LoadedLibrary, PluginPath, Registry};
use rts_host::run::{prepare, run, run_in_memory, run_in_memory_deferred, Prepared, RunSummary};
use rts_host::wiring::Node;
use rts_plugin_api::ffi::read_plugin_allocations;
use rts_plugin_api::Library;
use sha2::Digest;

/// Counts the heap allocations (and reallocations) of the current thread: the background
/// hashing threads of the loader do not disturb the figures.
#[global_allocator]
static ALLOCATOR: rts_host::alloc_count::CountingAllocator =
    rts_host::alloc_count::CountingAllocator;

use rts_host::alloc_count::allocations;

/// The flights benchmarked, relative to the workspace root.
const CASES: &[&str] = &[
    "flight-models/nesc/case01_dropped_sphere.json",
    "flight-models/nesc/case01_dropped_sphere_quaternion.json",
    "flight-models/nesc/case02_tumbling_brick.json",
    "flight-models/nesc/case02_tumbling_brick_quaternion.json",
    "flight-models/nesc/case03_tumbling_brick_damping.json",
    "flight-models/nesc/case04_sphere_round_nonrotating.json",
    "flight-models/nesc/case05_sphere_round_rotating.json",
    "flight-models/nesc/case06_sphere_ellipsoidal.json",
    "flight-models/nesc/case07_sphere_steady_wind.json",
    "flight-models/nesc/case08_sphere_wind_shear.json",
    "flight-models/nesc/case09_eastward_cannonball.json",
    "flight-models/nesc/case10_northward_cannonball.json",
    "tests/fixtures/tsiolkovsky.json",
    "tests/fixtures/gimbal_pitch_over.json",
    "tests/fixtures/eng_file_motor.json",
    "flight-models/vlm1/vlm1.json",
    "flight-models/vsb30/vsb30.json",
];

/// The case of the tolerance sweep.
const SWEEP_CASE: &str = "flight-models/nesc/case02_tumbling_brick.json";

/// Short flights are repeated until the dynamic runs add up to this many seconds...
const MIN_FLIGHT_SECONDS: f64 = 0.3;

/// ... or this many dynamic/static pairs were flown.
const MAX_FLIGHT_PAIRS: usize = 101;

/// Evaluations per timing of a single evaluation.
const EVALS_PER_SAMPLE: u64 = 20_000;

fn workspace_root() -> PathBuf {
    let host = Path::new(env!("CARGO_MANIFEST_DIR"));
    host.parent().map(Path::to_path_buf).unwrap_or_default()
}

/// The model crates linked into this binary, by the library name flight models give.
fn linked_library(name: &str) -> Result<&'static Library> {
    Ok(match name {
        "environment" => &rts_environment::LIBRARY,
        "mass" => &rts_mass::LIBRARY,
        "aerodynamics" => &rts_aerodynamics::LIBRARY,
        "dynamics" => &rts_dynamics::LIBRARY,
        "auxiliary" => &rts_auxiliary::LIBRARY,
        "propulsion" => &rts_propulsion::LIBRARY,
        "control" => &rts_control::LIBRARY,
        "testkit" => &rts_testkit::LIBRARY,
        other => bail!("no statically linked library `{other}` in the bench"),
    })
}

#[derive(Clone, Copy, PartialEq)]
enum Linking {
    Dynamic,
    Static,
}

struct Bench {
    root: PathBuf,
    plugins: PluginPath,
    scratch: PathBuf,
    repeats: usize,
}

impl Bench {
    fn flight(&self, case: &str) -> Result<LoadedFlightModel> {
        Ok(config::load(&self.root.join(case))?)
    }

    fn registry(&self, flight: &LoadedFlightModel, linking: Linking) -> Result<Registry> {
        match linking {
            Linking::Dynamic => {
                let base = flight.path.parent().unwrap_or(Path::new("."));
                Ok(Registry::load(&flight.model.plugins, &self.plugins, base)?)
            }
            Linking::Static => {
                let mut reg = Registry::new();
                for name in &flight.model.plugins {
                    reg.push(LoadedLibrary::linked(linked_library(name)?));
                }
                Ok(reg)
            }
        }
    }

    fn prepared(&self, case: &str, linking: Linking) -> Result<Prepared> {
        let flight = self.flight(case)?;
        let registry = self.registry(&flight, linking)?;
        Ok(prepare(flight, registry)?)
    }

    /// Seconds to parse, to load the libraries and to create and wire, one sample.
    fn load_and_wire(&self, case: &str) -> Result<[f64; 3]> {
        let t0 = Instant::now();
        let flight = self.flight(case)?;
        let t1 = Instant::now();
        let registry = self.registry(&flight, Linking::Dynamic)?;
        let t2 = Instant::now();
        let prepared = prepare(flight, registry)?;
        let t3 = Instant::now();
        black_box(&prepared);
        drop(prepared);
        Ok([
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            (t3 - t2).as_secs_f64(),
        ])
    }

    /// Fly a prepared flight into the scratch folder: seconds and the summary.
    fn fly(&self, prepared: Prepared, tag: &str) -> Result<(f64, RunSummary)> {
        let out = self.scratch.join(tag);
        let t0 = Instant::now();
        let summary = run(prepared, &out)?;
        let dt = t0.elapsed().as_secs_f64();
        if let Some(b) = summary.bodies.iter().find(|b| b.status != "completed") {
            bail!("{tag}: body {} {}", b.body, b.status);
        }
        Ok((dt, summary))
    }

    /// One evaluation of the first body's model graph at its initial point: ns per full
    /// evaluation (every model of the phase, as at an output row), ns per derivative evaluation
    /// (only the models the state derivatives need: what the integrator calls at each stage),
    /// the model calls of each, and the heap allocations per evaluation after the first (of
    /// this binary: those of the models on the static build only).
    fn evaluation_ns(&self, case: &str, linking: Linking) -> Result<EvalCost> {
        let Prepared {
            flight,
            registry,
            bodies,
        } = self.prepared(case, linking)?;
        let (body, _) = bodies.into_iter().next().context("no body")?;
        let t = flight.model.start_time;
        let plan = &body.phases[0];
        let is_call = |n: &Node| matches!(n, Node::Call(..));
        let calls = plan.order.iter().filter(|n| is_call(n)).count();
        let mut ev = Evaluator::new(body);
        let derivative_calls = ev.stage_nodes().iter().filter(|n| is_call(n)).count();
        let n = ev.body.n_states;
        let (mut y, mut dydt) = (vec![0.0; n], vec![0.0; n]);
        ev.states_from_store(&mut y);
        ev.initialise(t, &mut y, &mut dydt)?;
        ev.evaluate(t, &y, &mut dydt)?;
        ev.evaluate_derivatives(t, &y, &mut dydt)?;
        let a0 = allocations();
        let t0 = Instant::now();
        for _ in 0..EVALS_PER_SAMPLE {
            ev.evaluate(black_box(t), black_box(&y), &mut dydt)?;
            black_box(&dydt);
        }
        let full_ns = t0.elapsed().as_nanos() as f64 / EVALS_PER_SAMPLE as f64;
        // Two times a microsecond apart, alternately: the same work, but the store never holds
        // the point asked for (a held evaluation is reused, not evaluated). (Not a float
        // apart: from t = 0 that is a subnormal time, and subnormal arithmetic is slow.)
        let times = [t, t + 1e-6];
        let t0 = Instant::now();
        for k in 0..EVALS_PER_SAMPLE {
            ev.evaluate_derivatives(black_box(times[(k % 2) as usize]), black_box(&y), &mut dydt)?;
            black_box(&dydt);
        }
        let derivative_ns = t0.elapsed().as_nanos() as f64 / EVALS_PER_SAMPLE as f64;
        let t0 = Instant::now();
        for k in 0..EVALS_PER_SAMPLE {
            ev.evaluate_trial(black_box(times[(k % 2) as usize]), black_box(&y), &mut dydt)?;
            black_box(&dydt);
        }
        let trial_ns = t0.elapsed().as_nanos() as f64 / EVALS_PER_SAMPLE as f64;
        let trial_told = ev.trial_calls().len();
        let allocs = (allocations() - a0) as f64 / (2 * EVALS_PER_SAMPLE) as f64;
        drop(ev);
        drop(registry);
        Ok(EvalCost {
            full_ns,
            derivative_ns,
            trial_ns,
            trial_told,
            calls,
            derivative_calls,
            allocs,
        })
    }

    /// Seconds to fly in memory (no CSV, no summary file): from t = 0 to the last row and the
    /// summary (the teardown of the wired bodies and libraries afterwards not timed).
    fn fly_in_memory(&self, case: &str, linking: Linking) -> Result<f64> {
        let prepared = self.prepared(case, linking)?;
        let t0 = Instant::now();
        let (summary, teardown) = run_in_memory_deferred(prepared);
        let dt = t0.elapsed().as_secs_f64();
        drop(teardown);
        if let Some(b) = summary.bodies.iter().find(|b| b.status != "completed") {
            bail!("{case}: body {} {}", b.body, b.status);
        }
        black_box(&summary);
        Ok(dt)
    }

    /// Heap allocations per accepted step of the whole flight, statically linked, in memory:
    /// the flight at the model's tolerances and with every tolerance divided by 10 (more
    /// steps, the same rows and events); (allocations, steps) of both.
    fn allocations_per_step(&self, case: &str) -> Result<(f64, [(u64, u64); 2])> {
        let mut out = [(0, 0); 2];
        for (k, o) in out.iter_mut().enumerate() {
            let mut p = self.prepared(case, Linking::Static)?;
            if k == 1 {
                let rtol = p.flight.model.integrator.rtol.unwrap_or(1e-6);
                p = with_tolerance(p, rtol / 10.0, true);
            }
            let a0 = allocations();
            let summary = run_in_memory(p);
            let allocs = allocations() - a0;
            if let Some(b) = summary.bodies.iter().find(|b| b.status != "completed") {
                bail!("{case}: body {} {}", b.body, b.status);
            }
            let steps = summary.bodies.iter().map(|b| b.stats.steps).sum();
            *o = (allocs, steps);
        }
        let extra_steps = out[1].1.saturating_sub(out[0].1).max(1);
        Ok((
            (out[1].0 as f64 - out[0].0 as f64) / extra_steps as f64,
            out,
        ))
    }
}

/// The per-model breakdowns: a case and the (body, phase) evaluations of it whose model calls
/// are timed one by one (an empty name: the first body or phase).
const BREAKDOWNS: &[(&str, &[(&str, &str)])] = &[
    (
        "flight-models/vsb30/vsb30.json",
        &[
            ("stack", "rail"),
            ("stack", "s31_burn"),
            ("upper", "s30_burn"),
            ("payload", "climb"),
        ],
    ),
    (
        "flight-models/nesc/case06_sphere_ellipsoidal.json",
        &[("", "")],
    ),
    (
        "validation/rocketpy/matched.json",
        &[("", "rail"), ("", "boost")],
    ),
];

/// Calls per timing of a single model call.
const CALLS_PER_SAMPLE: u64 = 20_000;

/// One timed model call of a phase's order.
struct CallTime {
    instance: String,
    kind: String,
    stage: u32,
    /// Called at the integrator's stages (the state derivatives need it).
    derivative: bool,
    /// Median ns per call.
    ns: f64,
}

/// The breakdown of one (body, phase) evaluation.
struct Breakdown {
    body: String,
    phase: String,
    /// Median ns of the whole evaluation (`Evaluator::evaluate`).
    eval_ns: f64,
    /// Why the evaluation stops early at that made-up point (its `eval` then times only the
    /// calls up to the failing one; the per-call figures are unaffected).
    failed: Option<String>,
    calls: Vec<CallTime>,
}

impl Bench {
    /// Time every model call of the phases `wanted` of `case`, statically linked, one call at
    /// a time on a copy of its inputs, states and outputs as the evaluation at the flight's
    /// start time left them (a separated body takes what it inherits from its parent's store
    /// evaluated there, its parent's last timed phase or its first one).
    fn model_breakdown(&self, case: &str, wanted: &[(&str, &str)]) -> Result<Vec<Breakdown>> {
        let Prepared {
            flight,
            registry,
            bodies,
        } = self.prepared(case, Linking::Static)?;
        let t = flight.model.start_time;
        let mut stores: Vec<(String, Vec<f64>)> = Vec::new();
        let mut out = Vec::new();
        for (k, (body, _)) in bodies.into_iter().enumerate() {
            let mut ev = Evaluator::new(body);
            if let Some(sep) = &ev.body.separates_from {
                if let Some((_, s)) = stores.iter().find(|(n, _)| *n == sep.body) {
                    for c in &ev.body.inherited {
                        ev.store[c.to..c.to + c.size].copy_from_slice(&s[c.from..c.from + c.size]);
                    }
                }
            }
            let n = ev.body.n_states;
            let (mut y, mut dydt) = (vec![0.0; n], vec![0.0; n]);
            ev.states_from_store(&mut y);
            // Errors (a non-finite value at a separated body's made-up start) do not matter
            // for timing: the store holds what the models computed.
            let _ = ev.initialise(t, &mut y, &mut dydt);
            for &(b, p) in wanted {
                if !(b == ev.body.name || (b.is_empty() && k == 0)) {
                    continue;
                }
                let phase = if p.is_empty() {
                    0
                } else {
                    ev.body
                        .phases
                        .iter()
                        .position(|q| q.name == p)
                        .with_context(|| format!("no phase {p} in body {b}"))?
                };
                ev.phase = phase;
                ev.invalidate();
                // The models this phase enables first (initialised in call order).
                let _ = ev.initialise(t, &mut y, &mut dydt);
                let failed = ev.evaluate(t, &y, &mut dydt).err().map(|e| e.to_string());
                let mut evals = Vec::new();
                for _ in 0..self.repeats.max(1) {
                    let t0 = Instant::now();
                    for _ in 0..EVALS_PER_SAMPLE {
                        let _ = ev.evaluate(black_box(t), black_box(&y), &mut dydt);
                        black_box(&dydt);
                    }
                    evals.push(t0.elapsed().as_nanos() as f64 / EVALS_PER_SAMPLE as f64);
                }
                let plan = &ev.body.phases[phase];
                let mut calls = Vec::new();
                for node in &plan.order {
                    let Node::Call(i, stage) = *node else {
                        continue;
                    };
                    let derivative = ev.stage_nodes().contains(node);
                    let l = &ev.body.layouts[i];
                    let inputs: Vec<f64> = plan.gather[i]
                        .iter()
                        .map(|&s| ev.store[s as usize])
                        .collect();
                    let mut states = ev.store[l.state_slot..l.state_slot + l.n_states].to_vec();
                    let mut outputs = ev.store[l.output_slot..l.output_slot + l.n_outputs].to_vec();
                    let mut derivatives = vec![0.0; l.n_states];
                    let instance = &ev.body.instances()[i];
                    let mut samples = Vec::new();
                    for _ in 0..self.repeats.max(1) {
                        let t0 = Instant::now();
                        for _ in 0..CALLS_PER_SAMPLE {
                            let _ = instance.derivatives(rts_plugin_api::Buffers {
                                time: black_box(t),
                                stage,
                                inputs: black_box(&inputs),
                                states: &mut states,
                                outputs: &mut outputs,
                                derivatives: &mut derivatives,
                            });
                            black_box(&outputs);
                        }
                        samples.push(t0.elapsed().as_nanos() as f64 / CALLS_PER_SAMPLE as f64);
                    }
                    calls.push(CallTime {
                        instance: l.name.clone(),
                        kind: l.kind.clone(),
                        stage,
                        derivative,
                        ns: median(&samples),
                    });
                }
                out.push(Breakdown {
                    body: ev.body.name.clone(),
                    phase: plan.name.clone(),
                    eval_ns: median(&evals),
                    failed,
                    calls,
                });
            }
            stores.push((ev.body.name.clone(), ev.store.clone()));
        }
        drop(registry);
        Ok(out)
    }
}

/// Print the per-model breakdowns of the cases the filter selects.
fn print_breakdowns(b: &Bench, filter: &[String]) -> Result<()> {
    for &(case, wanted) in BREAKDOWNS {
        if !filter.is_empty() && !filter.iter().any(|f| case.contains(f.as_str())) {
            continue;
        }
        if !b.root.join(case).is_file() {
            continue;
        }
        println!();
        println!(
            "Per-model cost of one evaluation, {} (statically linked, at the start time; ns per \
             call, median of {} samples of {CALLS_PER_SAMPLE} calls; sum: of the calls; eval: \
             the whole evaluation, host gather/sums/checks included)",
            short_name(case),
            b.repeats.max(1)
        );
        for r in b.model_breakdown(case, wanted)? {
            let sum: f64 = r.calls.iter().map(|c| c.ns).sum();
            println!(
                "  {}/{}: {} calls, sum {:.1} ns, eval {:.1} ns",
                r.body,
                r.phase,
                r.calls.len(),
                sum,
                r.eval_ns
            );
            if let Some(e) = &r.failed {
                println!("    (the evaluation stops early here: {e})");
            }
            let derivative_sum: f64 = r.calls.iter().filter(|c| c.derivative).map(|c| c.ns).sum();
            println!("    calls at the integrator's stages (*): sum {derivative_sum:.1} ns");
            for c in &r.calls {
                println!(
                    "  {} {:<14} {:<24} stage {} {:>8.1} ns",
                    if c.derivative { "*" } else { " " },
                    c.instance,
                    c.kind,
                    c.stage,
                    c.ns
                );
            }
        }
    }
    Ok(())
}

/// Median and interquartile range relative to the median (%).
fn median_iqr(samples: &[f64]) -> (f64, f64) {
    let mut v = samples.to_vec();
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let x = p * (v.len() - 1) as f64;
        let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
        v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
    };
    let m = q(0.5);
    (
        m,
        if m > 0.0 {
            100.0 * (q(0.75) - q(0.25)) / m
        } else {
            0.0
        },
    )
}

fn median(samples: &[f64]) -> f64 {
    median_iqr(samples).0
}

fn short_name(case: &str) -> String {
    Path::new(case)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| case.to_string())
}

/// Final states of two runs equal bit for bit.
fn same_flight(a: &RunSummary, b: &RunSummary) -> bool {
    a.bodies.len() == b.bodies.len()
        && a.bodies.iter().zip(&b.bodies).all(|(x, y)| {
            x.final_time.to_bits() == y.final_time.to_bits()
                && x.stats == y.stats
                && x.final_states.len() == y.final_states.len()
                && x.final_states.iter().zip(&y.final_states).all(|(p, q)| {
                    p.0 == q.0
                        && p.1.len() == q.1.len()
                        && p.1.iter().zip(q.1).all(|(u, v)| u.to_bits() == v.to_bits())
                })
        })
}

struct CaseResult {
    name: String,
    parse: (f64, f64),
    libraries: (f64, f64),
    wire: (f64, f64),
    flight_dynamic: (f64, f64),
    flight_static: (f64, f64),
    flight_ratio: f64,
    pairs: usize,
    eval_dynamic: (f64, f64),
    eval_static: (f64, f64),
    eval_ratio: f64,
    deriv_dynamic: (f64, f64),
    deriv_static: (f64, f64),
    deriv_ratio: f64,
    trial_dynamic: (f64, f64),
    trial_static: (f64, f64),
    derivative_calls: usize,
    /// Models told at the trial stages ([`Evaluator::trial_calls`]).
    trial_told: usize,
    calls: usize,
    call_ns: f64,
    identical: bool,
    summary: RunSummary,
    in_memory: (f64, f64),
    allocs_per_eval: f64,
    allocs_per_step: (f64, [(u64, u64); 2]),
}

/// The cost of one model-graph evaluation (see [`Bench::evaluation_ns`]).
struct EvalCost {
    full_ns: f64,
    derivative_ns: f64,
    /// As `derivative_ns` at a trial stage ([`Evaluator::evaluate_trial`]).
    trial_ns: f64,
    calls: usize,
    derivative_calls: usize,
    trial_told: usize,
    allocs: f64,
}

fn bench_case(b: &Bench, case: &str) -> Result<CaseResult> {
    let name = short_name(case);
    // Warm up: page the libraries in, fill the caches, check the flight completes.
    b.load_and_wire(case)?;
    b.fly(
        b.prepared(case, Linking::Dynamic)?,
        &format!("{name}-dynamic"),
    )?;
    b.fly(
        b.prepared(case, Linking::Static)?,
        &format!("{name}-static"),
    )?;

    let mut load = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..b.repeats {
        for (v, s) in load.iter_mut().zip(b.load_and_wire(case)?) {
            v.push(s);
        }
    }
    let (mut fd, mut fs, mut fr) = (Vec::new(), Vec::new(), Vec::new());
    let mut summaries = None;
    while fd.len() < b.repeats
        || (fd.iter().sum::<f64>() < MIN_FLIGHT_SECONDS && fd.len() < MAX_FLIGHT_PAIRS)
    {
        let (d, sd) = b.fly(
            b.prepared(case, Linking::Dynamic)?,
            &format!("{name}-dynamic"),
        )?;
        let (s, ss) = b.fly(
            b.prepared(case, Linking::Static)?,
            &format!("{name}-static"),
        )?;
        fd.push(d);
        fs.push(s);
        fr.push(d / s);
        summaries = Some((sd, ss));
    }
    let mut mem = Vec::new();
    while mem.len() < b.repeats
        || (mem.iter().sum::<f64>() < MIN_FLIGHT_SECONDS && mem.len() < MAX_FLIGHT_PAIRS)
    {
        mem.push(b.fly_in_memory(case, Linking::Dynamic)?);
    }
    let (mut ed, mut es, mut er, mut ec) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut dd, mut ds, mut dr) = (Vec::new(), Vec::new(), Vec::new());
    let (mut td, mut ts) = (Vec::new(), Vec::new());
    let (mut calls, mut derivative_calls, mut trial_told) = (0, 0, 0);
    let mut allocs_per_eval: f64 = 0.0;
    for _ in 0..b.repeats {
        let d = b.evaluation_ns(case, Linking::Dynamic)?;
        let s = b.evaluation_ns(case, Linking::Static)?;
        allocs_per_eval = allocs_per_eval.max(s.allocs);
        calls = d.calls;
        derivative_calls = d.derivative_calls;
        trial_told = d.trial_told;
        td.push(d.trial_ns);
        ts.push(s.trial_ns);
        ed.push(d.full_ns);
        es.push(s.full_ns);
        er.push(d.full_ns / s.full_ns);
        ec.push((d.full_ns - s.full_ns) / d.calls.max(1) as f64);
        dd.push(d.derivative_ns);
        ds.push(s.derivative_ns);
        dr.push(d.derivative_ns / s.derivative_ns);
    }
    let (sd, ss) = summaries.context("no repetitions (RTS_BENCH_REPEATS=0)")?;
    Ok(CaseResult {
        name,
        parse: median_iqr(&load[0]),
        libraries: median_iqr(&load[1]),
        wire: median_iqr(&load[2]),
        flight_dynamic: median_iqr(&fd),
        flight_static: median_iqr(&fs),
        flight_ratio: median(&fr),
        pairs: fd.len(),
        eval_dynamic: median_iqr(&ed),
        eval_static: median_iqr(&es),
        eval_ratio: median(&er),
        calls,
        deriv_dynamic: median_iqr(&dd),
        deriv_static: median_iqr(&ds),
        deriv_ratio: median(&dr),
        trial_dynamic: median_iqr(&td),
        trial_static: median_iqr(&ts),
        derivative_calls,
        trial_told,
        call_ns: median(&ec),
        identical: same_flight(&sd, &ss),
        summary: sd,
        in_memory: median_iqr(&mem),
        allocs_per_eval,
        allocs_per_step: b.allocations_per_step(case)?,
    })
}

fn ms((m, iqr): (f64, f64)) -> String {
    format!("{:8.3} ±{:4.1}%", m * 1e3, iqr / 2.0)
}

fn ns((m, iqr): (f64, f64)) -> String {
    format!("{:7.1} ±{:4.1}%", m, iqr / 2.0)
}

fn print_results(results: &[CaseResult]) {
    println!();
    println!("Load and wire (dynamic libraries), ms: median ± half the interquartile range");
    println!(
        "{:<38} {:>15} {:>15} {:>15} {:>9}",
        "case", "parse", "load libraries", "create+wire", "total"
    );
    for r in results {
        println!(
            "{:<38} {:>15} {:>15} {:>15} {:>9.3}",
            r.name,
            ms(r.parse),
            ms(r.libraries),
            ms(r.wire),
            (r.parse.0 + r.libraries.0 + r.wire.0) * 1e3
        );
    }

    println!();
    println!(
        "Flight (run into a temp dir, CSV and summary included) and one model-graph evaluation: \
         dynamic libraries vs the same model crates linked statically, same host gather/scatter"
    );
    println!(
        "(pairs: dynamic/static flights flown back to back, at least the repetitions, more for \
         short flights until {MIN_FLIGHT_SECONDS} s of dynamic flight, at most \
         {MAX_FLIGHT_PAIRS}; dyn/st: median ratio of back-to-back pairs; calls: model calls per evaluation; \
         ns/call: (dynamic - static) evaluation time per call, the boundary cost of one call; \
         same: the dynamic and static flights end in bitwise the same states)"
    );
    println!(
        "{:<38} {:>5} {:>15} {:>15} {:>7} {:>14} {:>14} {:>7} {:>5} {:>7} {:>8}",
        "case",
        "pairs",
        "flight dyn ms",
        "flight stat ms",
        "dyn/st",
        "eval dyn ns",
        "eval stat ns",
        "dyn/st",
        "calls",
        "ns/call",
        "same"
    );
    for r in results {
        println!(
            "{:<38} {:>5} {:>15} {:>15} {:>7.3} {:>14} {:>14} {:>7.3} {:>5} {:>7.1} {:>8}",
            r.name,
            r.pairs,
            ms(r.flight_dynamic),
            ms(r.flight_static),
            r.flight_ratio,
            ns(r.eval_dynamic),
            ns(r.eval_static),
            r.eval_ratio,
            r.calls,
            r.call_ns,
            if r.identical { "bitwise" } else { "DIFFERS" }
        );
    }

    println!();
    println!(
        "One derivative evaluation (only the models the state derivatives need, as at each \
         integrator stage), same point: dynamic vs static; trial: the same at DOPRI5's inner \
         stages (5 of 6), where the models with unread diagnostic outputs (told) skip them"
    );
    println!(
        "{:<38} {:>14} {:>14} {:>7} {:>5} {:>14} {:>14} {:>5}",
        "case",
        "deriv dyn ns",
        "deriv stat ns",
        "dyn/st",
        "calls",
        "trial dyn ns",
        "trial stat ns",
        "told"
    );
    for r in results {
        println!(
            "{:<38} {:>14} {:>14} {:>7.3} {:>5} {:>14} {:>14} {:>5}",
            r.name,
            ns(r.deriv_dynamic),
            ns(r.deriv_static),
            r.deriv_ratio,
            r.derivative_calls,
            ns(r.trial_dynamic),
            ns(r.trial_static),
            r.trial_told
        );
    }

    println!();
    println!(
        "Flight in memory (run::run_in_memory_deferred, dynamic libraries: t = 0 to the last row \
         and the summary, no files, teardown not timed) and heap allocations on the statically linked build (a counting global \
         allocator): per evaluation after the first, and per accepted step of the whole flight \
         ((allocations at tolerances / 10 - allocations at the model's tolerances) / (steps \
         at tolerances / 10 - steps at the model's))"
    );
    println!(
        "{:<38} {:>15} {:>11} {:>11} {:>17} {:>17}",
        "case",
        "in memory ms",
        "alloc/eval",
        "alloc/step",
        "allocs, steps",
        "tol/10: allocs, steps"
    );
    for r in results {
        let (per_step, [(a0, s0), (a1, s1)]) = r.allocs_per_step;
        println!(
            "{:<38} {:>15} {:>11.3} {:>11.3} {:>17} {:>17}",
            r.name,
            ms(r.in_memory),
            r.allocs_per_eval,
            per_step,
            format!("{a0}, {s0}"),
            format!("{a1}, {s1}"),
        );
    }

    println!();
    println!(
        "Integrator work per body (rhs = right-hand-side evaluations of the integrator; graph = \
         every model-graph evaluation, also output rows and event location; ns/graph = dynamic \
         flight time / graph evaluations; eval shr = one evaluation's cost / ns/graph, the share of \
         the flight spent evaluating the models)"
    );
    println!(
        "{:<38} {:>8} {:>8} {:>8} {:>9} {:>9} {:>10} {:>10} {:>9}",
        "case/body",
        "steps",
        "rejected",
        "nonfin",
        "rhs",
        "graph",
        "rhs/step",
        "ns/graph",
        "eval shr"
    );
    for r in results {
        let total_graph: u64 = r.summary.bodies.iter().map(|b| b.evaluations).sum();
        for body in &r.summary.bodies {
            let s = body.stats;
            let per_graph = r.flight_dynamic.0 * 1e9 / total_graph.max(1) as f64;
            println!(
                "{:<38} {:>8} {:>8} {:>8} {:>9} {:>9} {:>10.2} {:>10.1} {:>9.2}",
                format!("{}/{}", r.name, body.body),
                s.steps,
                s.rejected,
                s.non_finite,
                s.evaluations,
                body.evaluations,
                s.evaluations as f64 / s.steps.max(1) as f64,
                per_graph,
                r.eval_dynamic.0 / per_graph,
            );
        }
    }
}

/// Fly `case` at relative tolerances 1e-6 .. 1e-12, once with every absolute tolerance scaled
/// by the same factor as rtol (as `rts run --convergence` does), once with rtol alone.
fn tolerance_sweep(b: &Bench, case: &str) -> Result<()> {
    println!();
    println!(
        "Tolerance sweep, {} (model: rtol {:e}); scaled = every atol scaled with rtol, \
         rtol only = model atol kept; flight ms: dynamic, median ± half IQR",
        short_name(case),
        b.flight(case)?.model.integrator.rtol.unwrap_or(1e-6)
    );
    println!(
        "{:>7} | {:>7} {:>8} {:>8} {:>8} {:>9} {:>15} | {:>7} {:>8} {:>8} {:>9}",
        "rtol",
        "steps",
        "rejected",
        "rhs",
        "graph",
        "rhs x/dec",
        "flight ms",
        "steps",
        "rejected",
        "rhs",
        "rhs x/dec"
    );
    let mut previous: Option<(u64, u64)> = None;
    for k in 6..=12 {
        let rtol = 10f64.powi(-k);
        let mut times = Vec::new();
        let mut scaled = None;
        for _ in 0..b.repeats.max(1) {
            let p = with_tolerance(b.prepared(case, Linking::Dynamic)?, rtol, true);
            let (t, s) = b.fly(p, "sweep")?;
            times.push(t);
            scaled = Some(s);
        }
        let scaled = scaled.context("no run")?;
        let (_, loose) = b.fly(
            with_tolerance(b.prepared(case, Linking::Dynamic)?, rtol, false),
            "sweep",
        )?;
        let (s, g) = (scaled.bodies[0].stats, scaled.bodies[0].evaluations);
        let l = loose.bodies[0].stats;
        let growth = |prev: Option<u64>, now: u64| {
            prev.map_or_else(String::new, |p| {
                format!("{:.2}", now as f64 / p.max(1) as f64)
            })
        };
        println!(
            "{:>7.0e} | {:>7} {:>8} {:>8} {:>8} {:>9} {:>15} | {:>7} {:>8} {:>8} {:>9}",
            rtol,
            s.steps,
            s.rejected,
            s.evaluations,
            g,
            growth(previous.map(|p| p.0), s.evaluations),
            ms(median_iqr(&times)),
            l.steps,
            l.rejected,
            l.evaluations,
            growth(previous.map(|p| p.1), l.evaluations),
        );
        previous = Some((s.evaluations, l.evaluations));
    }
    println!(
        "(rhs x/dec: growth of the evaluations per decade of tolerance; a 5th-order method \
              limited by its error test grows about 10^(1/5) = 1.58)"
    );
    Ok(())
}

fn with_tolerance(mut p: Prepared, rtol: f64, scale_atol: bool) -> Prepared {
    let integrator = &mut p.flight.model.integrator;
    let factor = rtol / integrator.rtol.unwrap_or(1e-6);
    integrator.rtol = Some(rtol);
    if scale_atol {
        for v in integrator.atol.values_mut() {
            *v *= factor;
        }
        for (body, _) in &mut p.bodies {
            for a in &mut body.atol {
                *a *= factor;
            }
        }
    }
    p
}

/// The cases whose allocations are counted inside the plugin libraries.
const PLUGIN_ALLOCATION_CASES: &[&str] = &[
    "flight-models/nesc/case02_tumbling_brick.json",
    "flight-models/nesc/case06_sphere_ellipsoidal.json",
    "flight-models/nesc/case08_sphere_wind_shear.json",
    "flight-models/vlm1/vlm1.json",
    "flight-models/vsb30/vsb30.json",
];

/// `RTS_BENCH_PLUGIN_ALLOCATIONS=<folder>`: the plugin libraries of that folder, built with
/// rts-plugin-api's `count-allocations` feature, count their own heap allocations; fly each
/// case in memory at its tolerances and at tolerances / 10 (more steps, the same rows and
/// events) and print, per library, its allocations during each flight. Equal counts mean no
/// allocation per step inside the plugins; 1000 evaluations of the first body after the first
/// must allocate nothing either.
fn plugin_allocations(dir: &Path) -> Result<()> {
    let bench = Bench {
        root: workspace_root(),
        plugins: PluginPath {
            dirs: vec![dir.to_path_buf()],
        },
        scratch: std::env::temp_dir(),
        repeats: 1,
    };
    println!(
        "Heap allocations counted inside the plugin libraries of {} (their own allocators), \
         while the models are created (proof that the counters run), per flight in memory at \
         the model's tolerances / at tolerances / 10 (steps), and over 1000 evaluations after \
         the first",
        dir.display()
    );
    for case in PLUGIN_ALLOCATION_CASES {
        let libraries: Vec<(String, PathBuf)> = bench
            .flight(case)?
            .model
            .plugins
            .iter()
            .map(|n| (n.clone(), dir.join(library_file_name(n))))
            .collect();
        let counts = || -> Result<Vec<u64>> {
            libraries
                .iter()
                .map(|(name, path)| {
                    read_plugin_allocations(path)?.with_context(|| {
                        format!(
                            "{}: library `{name}` does not count its allocations (build it \
                             with --features rts-plugin-api/count-allocations)",
                            path.display()
                        )
                    })
                })
                .collect()
        };
        let mut per_flight = Vec::new();
        let mut creating = Vec::new();
        for k in 0..2 {
            let before_create = counts()?;
            let mut p = bench.prepared(case, Linking::Dynamic)?;
            creating = counts()?
                .iter()
                .zip(&before_create)
                .map(|(a, b)| a - b)
                .collect();
            if k == 1 {
                let rtol = p.flight.model.integrator.rtol.unwrap_or(1e-6);
                p = with_tolerance(p, rtol / 10.0, true);
            }
            let before = counts()?;
            let (summary, teardown) = run_in_memory_deferred(p);
            let after = counts()?;
            drop(teardown);
            if let Some(b) = summary.bodies.iter().find(|b| b.status != "completed") {
                bail!("{case}: body {} {}", b.body, b.status);
            }
            let steps: u64 = summary.bodies.iter().map(|b| b.stats.steps).sum();
            let allocs: Vec<u64> = after.iter().zip(&before).map(|(a, b)| a - b).collect();
            per_flight.push((allocs, steps));
        }
        let Prepared {
            flight,
            registry,
            bodies,
        } = bench.prepared(case, Linking::Dynamic)?;
        let (body, _) = bodies.into_iter().next().context("no body")?;
        let mut ev = Evaluator::new(body);
        let n = ev.body.n_states;
        let (mut y, mut dydt) = (vec![0.0; n], vec![0.0; n]);
        ev.states_from_store(&mut y);
        let t = flight.model.start_time;
        ev.initialise(t, &mut y, &mut dydt)?;
        ev.evaluate(t, &y, &mut dydt)?;
        let before = counts()?;
        let later = t + 1e-6;
        for _ in 0..1000 {
            ev.evaluate(t, &y, &mut dydt)?;
            // At another time: the held evaluation at t would be reused.
            ev.evaluate_derivatives(later, &y, &mut dydt)?;
        }
        let per_eval: Vec<u64> = counts()?.iter().zip(&before).map(|(a, b)| a - b).collect();
        drop(ev);
        drop(registry);
        println!(
            "{} ({} / {} steps):",
            short_name(case),
            per_flight[0].1,
            per_flight[1].1
        );
        for (k, (name, _)) in libraries.iter().enumerate() {
            let (a, b) = (per_flight[0].0[k], per_flight[1].0[k]);
            println!(
                "  {name:<14} creating the models {:>6}   flight {a:>6} / {b:>6}{}   1000 \
                 evaluations: {}",
                creating[k],
                if a == b {
                    "  (none per step)"
                } else {
                    "  PER-STEP ALLOCATIONS"
                },
                per_eval[k]
            );
        }
    }
    Ok(())
}

/// `RTS_BENCH_TIME_MODEL=<flight model>`: fly it in memory with the dynamic libraries
/// (`RTS_BENCH_RTOL`: at that relative tolerance, every absolute tolerance scaled with it;
/// `RTS_BENCH_INTERVAL`: with that output interval), `repeats` times, and print one JSON line:
/// the median and all flight times (s, from t = 0 to the last row and the summary, loading
/// and wiring and the teardown after excluded), load-and-wire time, integrator work, and the final states and extrema of every
/// body (`validation/rocketpy/timing.py` reads it). Each flight is parsed, loaded and wired
/// anew; with `RTS_BENCH_LIBRARIES_ONCE` set the libraries are loaded once and each flight
/// parsed and wired anew with them, as `rts mc` flies its runs (the load-and-wire time is then
/// the parse and wiring alone).
fn time_model(dir: &Path, model: &str, repeats: usize) -> Result<()> {
    let bench = Bench {
        root: workspace_root(),
        plugins: PluginPath {
            dirs: vec![dir.to_path_buf()],
        },
        scratch: std::env::temp_dir(),
        repeats,
    };
    let rtol: Option<f64> = match std::env::var("RTS_BENCH_RTOL") {
        Ok(v) => Some(v.parse().with_context(|| format!("RTS_BENCH_RTOL={v}"))?),
        Err(_) => None,
    };
    let interval: Option<f64> = match std::env::var("RTS_BENCH_INTERVAL") {
        Ok(v) => Some(
            v.parse()
                .with_context(|| format!("RTS_BENCH_INTERVAL={v}"))?,
        ),
        Err(_) => None,
    };
    let loaded = if std::env::var_os("RTS_BENCH_LIBRARIES_ONCE").is_some() {
        let flight = bench.flight(model)?;
        Some(bench.registry(&flight, Linking::Dynamic)?)
    } else {
        None
    };
    let prepared = || -> Result<(Prepared, f64)> {
        let t0 = Instant::now();
        let mut p = match &loaded {
            Some(registry) => prepare(bench.flight(model)?, registry.clone())?,
            None => bench.prepared(model, Linking::Dynamic)?,
        };
        let load = t0.elapsed().as_secs_f64();
        if let Some(r) = rtol {
            p = with_tolerance(p, r, true);
        }
        if let Some(i) = interval {
            p.flight.model.output.interval = i;
        }
        Ok((p, load))
    };
    if std::env::var_os("RTS_BENCH_PROFILE_BATCH").is_some() {
        // For a profiler: load and wire every flight first, then fly them back to back.
        let batch: Vec<Prepared> = (0..repeats.max(1))
            .map(|_| prepared().map(|(p, _)| p))
            .collect::<Result<_>>()?;
        eprintln!("{model}: prepared {} flights", repeats.max(1));
        let t0 = Instant::now();
        for p in batch {
            let (summary, teardown) = run_in_memory_deferred(p);
            black_box(summary);
            drop(teardown);
        }
        eprintln!(
            "{model}: {} flights in {:.3} s",
            repeats.max(1),
            t0.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let mut times = Vec::new();
    let mut loads = Vec::new();
    let mut last = None;
    for _ in 0..repeats.max(1) + 1 {
        let (p, load) = prepared()?;
        let t0 = Instant::now();
        let (summary, teardown) = run_in_memory_deferred(p);
        times.push(t0.elapsed().as_secs_f64());
        drop(teardown);
        loads.push(load);
        if let Some(b) = summary.bodies.iter().find(|b| b.status != "completed") {
            bail!("{model}: body {} {}: {:?}", b.body, b.status, b.error);
        }
        last = Some(summary);
    }
    // The first flight warms up the caches and pages the libraries in.
    times.remove(0);
    loads.remove(0);
    let summary = last.context("no flight")?;
    let bodies: Vec<serde_json::Value> = summary
        .bodies
        .iter()
        .map(|b| {
            serde_json::json!({
                "body": b.body, "final_time": b.final_time, "stats": b.stats,
                "evaluations": b.evaluations, "final_states": b.final_states,
                "extrema": b.extrema,
            })
        })
        .collect();
    println!(
        "{}",
        serde_json::json!({
            "model": model, "rtol": rtol, "interval": interval,
            "median_s": median(&times), "times_s": times,
            "load_and_wire_median_s": median(&loads), "bodies": bodies,
        })
    );
    Ok(())
}

fn main() -> Result<()> {
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let repeats = match std::env::var("RTS_BENCH_REPEATS") {
        Ok(v) => v
            .parse::<usize>()
            .with_context(|| format!("RTS_BENCH_REPEATS={v} is not a count"))?,
        Err(_) => 11,
    };
    let dir = common::plugin_dir("environment")?;
    if let Some(counting) = std::env::var_os("RTS_BENCH_PLUGIN_ALLOCATIONS") {
        return plugin_allocations(Path::new(&counting));
    }
    if let Ok(model) = std::env::var("RTS_BENCH_TIME_MODEL") {
        return time_model(&dir, &model, repeats);
    }
    if let Ok(case) = std::env::var("RTS_BENCH_PROFILE_EVAL") {
        let bench = Bench {
            root: workspace_root(),
            plugins: PluginPath {
                dirs: vec![dir.clone()],
            },
            scratch: std::env::temp_dir(),
            repeats,
        };
        for _ in 0..repeats {
            let c = bench.evaluation_ns(&case, Linking::Dynamic)?;
            println!(
                "{case}: {:.1} ns per evaluation ({} calls), {:.1} ns per derivative \
                 evaluation ({} calls), {:.1} ns per trial-stage evaluation",
                c.full_ns, c.calls, c.derivative_ns, c.derivative_calls, c.trial_ns
            );
        }
        return Ok(());
    }
    if let Ok(case) = std::env::var("RTS_BENCH_PROFILE_FLIGHT") {
        let bench = Bench {
            root: workspace_root(),
            plugins: PluginPath {
                dirs: vec![dir.clone()],
            },
            scratch: std::env::temp_dir().join(format!("rts-bench-{}", std::process::id())),
            repeats,
        };
        for _ in 0..repeats {
            let (s, _) = bench.fly(bench.prepared(&case, Linking::Dynamic)?, "profile")?;
            println!("{case}: flight {:.3} ms", s * 1e3);
        }
        let _ = std::fs::remove_dir_all(&bench.scratch);
        return Ok(());
    }
    let scratch = std::env::temp_dir().join(format!("rts-bench-{}", std::process::id()));
    let bench = Bench {
        root: workspace_root(),
        plugins: PluginPath {
            dirs: vec![dir.clone()],
        },
        scratch: scratch.clone(),
        repeats,
    };
    println!(
        "rts flight benchmarks: plugin libraries from {}, {} repetitions per figure, \
         {EVALS_PER_SAMPLE} evaluations per single-evaluation sample",
        dir.display(),
        repeats
    );
    // The first load of the libraries in this process (later loads find them mapped).
    let cold = bench.load_and_wire(CASES[0])?;
    println!(
        "first (cold) load of {}: parse {:.3} ms, libraries {:.3} ms, create+wire {:.3} ms",
        short_name(CASES[0]),
        cold[0] * 1e3,
        cold[1] * 1e3,
        cold[2] * 1e3
    );

    // How much of loading a library is hashing its file for the provenance record.
    let files: Vec<PathBuf> = bench
        .flight(CASES[0])?
        .model
        .plugins
        .iter()
        .map(|n| dir.join(library_file_name(n)))
        .collect();
    let mut hashing = Vec::new();
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        for f in &files {
            let bytes = std::fs::read(f).with_context(|| format!("{}", f.display()))?;
            black_box(sha2::Sha256::digest(&bytes));
        }
        hashing.push(t0.elapsed().as_secs_f64());
    }
    let bytes: u64 = files
        .iter()
        .filter_map(|f| std::fs::metadata(f).ok())
        .map(|m| m.len())
        .sum();
    println!(
        "reading and SHA-256 hashing the {} library files of {} ({:.1} MB): {} ms",
        files.len(),
        short_name(CASES[0]),
        bytes as f64 / 1e6,
        ms(median_iqr(&hashing)).trim()
    );

    if std::env::var_os("RTS_BENCH_BREAKDOWN").is_some() {
        print_breakdowns(&bench, &filter)?;
        let _ = std::fs::remove_dir_all(&scratch);
        return Ok(());
    }
    let mut results = Vec::new();
    for case in CASES {
        if !filter.is_empty() && !filter.iter().any(|f| case.contains(f.as_str())) {
            continue;
        }
        if !bench.root.join(case).is_file() {
            eprintln!("skipping {case}: not found");
            continue;
        }
        eprintln!("benchmarking {case}");
        results.push(bench_case(&bench, case).with_context(|| format!("case {case}"))?);
    }
    print_results(&results);
    print_breakdowns(&bench, &filter)?;
    if filter.is_empty() || filter.iter().any(|f| SWEEP_CASE.contains(f.as_str())) {
        tolerance_sweep(&bench, SWEEP_CASE)?;
    }
    let _ = std::fs::remove_dir_all(&scratch);
    Ok(())
}
