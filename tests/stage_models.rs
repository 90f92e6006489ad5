//! The integrator's trial stages run only the models the state derivatives need
//! (`integrator.stage_models` = `derivatives`, the default); the output models run at the
//! points the host keeps, and output rows and the location of a phase's crossing evaluate
//! only the models their values need, and time-invariant models without states that read only
//! constants run at the phase start and after events. The time history, events and final
//! states must be bitwise those of `stage_models` = `all`, where every model runs at every
//! evaluation.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use rts_tests::{
    col as column, expect_exit, plugin_dir, read_summary, run_rts, workspace_root, Table, TempDir,
};
use serde_json::Value;

fn fly(model: &Value, dir: &Path) -> Value {
    let path = dir.join("flight.json");
    std::fs::write(&path, serde_json::to_string_pretty(model).unwrap()).unwrap();
    let out = dir.join("out");
    let result = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "run".as_ref(),
        path.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    expect_exit(&result, 0);
    read_summary(&out)
}

fn same_flight(relative: &str) {
    let file = workspace_root().join(relative);
    let mut model: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    // Data files beside the flight model (thrust curves) resolve against its folder.
    let base = file.parent().unwrap().to_path_buf();
    let dir_fast = TempDir::new("stages-derivatives");
    let dir_all = TempDir::new("stages-all");
    for d in [dir_fast.path(), dir_all.path()] {
        for entry in std::fs::read_dir(&base).unwrap().flatten() {
            let p = entry.path();
            if p.is_file() && p.extension().is_some_and(|e| e != "json") {
                std::fs::copy(&p, d.join(entry.file_name())).unwrap();
            }
        }
    }
    let fast = fly(&model, dir_fast.path());
    model["integrator"]["stage_models"] = "all".into();
    let all = fly(&model, dir_all.path());
    let bodies = |s: &Value| s["bodies"].as_array().unwrap().clone();
    for (f, a) in bodies(&fast).iter().zip(bodies(&all).iter()) {
        let name = f["body"].as_str().unwrap();
        for key in [
            "status",
            "events",
            "final_time",
            "final_states",
            "extrema",
            "stats",
        ] {
            assert_eq!(f[key], a[key], "{relative}: body {name}: `{key}` differs");
        }
        let csv = |d: &Path| std::fs::read(d.join("out").join(format!("{name}.csv"))).unwrap();
        assert!(
            csv(dir_fast.path()) == csv(dir_all.path()),
            "{relative}: body {name}: the CSV differs"
        );
        let (ef, ea) = (
            f["evaluations"].as_u64().unwrap(),
            a["evaluations"].as_u64().unwrap(),
        );
        assert!(ef <= ea, "{relative}: body {name}: {ef} > {ea} evaluations");
    }
}

#[test]
fn derivative_stages_give_the_same_flight_nesc_case_6() {
    same_flight("flight-models/nesc/case06_sphere_ellipsoidal.json");
}

#[test]
fn derivative_stages_give_the_same_flight_vlm1() {
    same_flight("flight-models/vlm1/vlm1.json");
}

/// Eight bodies, separations, parachutes and rows every 0.5 s: the rows and the location of
/// every phase's crossing evaluate only the models their values need.
#[test]
fn derivative_stages_give_the_same_flight_vsb30() {
    same_flight("flight-models/vsb30/vsb30.json");
}

/// `counter` (sample_count: no inputs, its output changed only by its discrete update every
/// 0.25 s) and `twice` (gain, reading it) declare themselves time-invariant: they run at the
/// phase start and after each update only. Every row must show the samples taken so far and
/// twice that (a stale constant would keep the phase start's 1 and 2), and the flight must be
/// bitwise that of every model at every evaluation.
#[test]
fn constant_models_follow_every_discrete_update() {
    let relative = "tests/fixtures/constant_after_discrete_update.json";
    same_flight(relative);
    let model: Value =
        serde_json::from_str(&std::fs::read_to_string(workspace_root().join(relative)).unwrap())
            .unwrap();
    let dir = TempDir::new("constant-after-discrete-update");
    fly(&model, dir.path());
    let csv = Table::read(&dir.path().join("out").join("vehicle.csv"));
    let (t, count, twice) = (
        column(&csv, "sim.time"),
        column(&csv, "counter.count"),
        column(&csv, "twice.scaled"),
    );
    let mut distinct = Vec::new();
    for row in &csv.rows {
        // Samples at 0, 0.25, ...: a row at a sample time shows the value after it.
        let expected = (row[t] / 0.25 + 1e-9).floor() + 1.0;
        assert_eq!(row[count], expected, "count at t = {}", row[t]);
        assert_eq!(row[twice], 2.0 * expected, "twice at t = {}", row[t]);
        if distinct.last() != Some(&row[count]) {
            distinct.push(row[count]);
        }
    }
    assert_eq!(distinct, [1.0, 2.0, 3.0, 4.0, 5.0]);
}

/// Graph evaluations the host made beyond the integrator's (initialisation, phase ends, event
/// location, output rows, re-evaluations after `step_accepted`) with output rows only at the
/// phase ends: an accepted step must cost none (the FSAL stage's evaluation is completed in
/// place, and `step_accepted` is called only on the models that declare it: `component_mass`
/// declares it as only observing, so no re-evaluation follows).
fn host_evaluations_per_step(relative: &str) -> Vec<(String, u64, u64)> {
    let file = workspace_root().join(relative);
    let mut model: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    model["output"]["interval"] = 1e6.into();
    let base = file.parent().unwrap().to_path_buf();
    let dir = TempDir::new("host-evaluations");
    for entry in std::fs::read_dir(&base).unwrap().flatten() {
        let p = entry.path();
        if p.is_file() && p.extension().is_some_and(|e| e != "json") {
            std::fs::copy(&p, dir.path().join(entry.file_name())).unwrap();
        }
    }
    let summary = fly(&model, dir.path());
    summary["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            let total = b["evaluations"].as_u64().unwrap();
            let integrator = b["stats"]["evaluations"].as_u64().unwrap();
            let steps = b["stats"]["steps"].as_u64().unwrap();
            (
                b["body"].as_str().unwrap().to_string(),
                total - integrator,
                steps,
            )
        })
        .collect()
}

#[test]
fn accepted_steps_cost_no_extra_evaluation() {
    for relative in [
        "flight-models/nesc/case02_tumbling_brick.json",
        "flight-models/vsb30/vsb30.json",
    ] {
        let bodies = host_evaluations_per_step(relative);
        let mut checked = 0;
        for (body, host, steps) in bodies {
            // Per phase: initialisation (2), the phase-end row and event record (1-2), an
            // event located on the dense output (~10 secant points): a few tens per body,
            // far below one per step once a body takes hundreds of steps.
            if steps < 200 {
                continue;
            }
            checked += 1;
            assert!(
                host * 4 < steps,
                "{relative}: body {body}: {host} host evaluations for {steps} steps"
            );
        }
        assert!(checked > 0, "{relative}: no body with 200 steps");
    }
}

/// An integrator starting where the host last evaluated (a phase start, a restart at a
/// breakpoint) gets that evaluation's derivatives without evaluating again; anywhere else it
/// evaluates, and evaluating at the first point again gives bitwise the reused derivatives.
#[test]
fn the_first_stage_reuses_the_held_evaluation() {
    use rts_host::engine::Evaluator;
    use rts_host::loader::{LoadedLibrary, Registry};
    use rts_host::run::{prepare, Prepared};

    let mut registry = Registry::new();
    for lib in [
        &rts_environment::LIBRARY,
        &rts_mass::LIBRARY,
        &rts_aerodynamics::LIBRARY,
        &rts_dynamics::LIBRARY,
        &rts_auxiliary::LIBRARY,
    ] {
        registry.push(LoadedLibrary::linked(lib));
    }
    let case = "flight-models/nesc/case06_sphere_ellipsoidal.json";
    let flight = rts_host::config::load(&workspace_root().join(case)).unwrap();
    let t0 = flight.model.start_time;
    let Prepared { bodies, .. } = prepare(flight, registry).unwrap();
    let (body, _) = bodies.into_iter().next().unwrap();
    let mut ev = Evaluator::new(body);
    let n = ev.body.n_states;
    let (mut y, mut dydt) = (vec![0.0; n], vec![0.0; n]);
    ev.states_from_store(&mut y);
    ev.initialise(t0, &mut y, &mut dydt).unwrap();
    let held = ev.evaluations;
    let mut reused = vec![f64::NAN; n];
    ev.evaluate_derivatives(t0, &y, &mut reused).unwrap();
    assert_eq!(ev.evaluations, held, "the held evaluation was not reused");
    ev.evaluate_derivatives(t0 + 0.01, &y, &mut dydt).unwrap();
    let mut again = vec![f64::NAN; n];
    ev.evaluate_derivatives(t0, &y, &mut again).unwrap();
    assert_eq!(ev.evaluations, held + 2);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&reused), bits(&again));
}
