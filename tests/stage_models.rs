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
    let model: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    same_flight_of(relative, model);
}

/// [`same_flight`] of `model`, a flight model read from `relative` (and perhaps changed).
fn same_flight_of(relative: &str, mut model: Value) {
    let file = workspace_root().join(relative);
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
    let case = "flight-models/nesc/case06_sphere_ellipsoidal.json";
    let (mut ev, t0) = static_evaluator(&workspace_root().join(case));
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

/// The evaluator of the first body of the flight model `path`, its libraries linked
/// statically, and the start time.
fn static_evaluator(path: &Path) -> (rts_host::engine::Evaluator, f64) {
    use rts_host::run::{prepare, Prepared};

    let registry = rts_tests::linked_registry();
    let flight = rts_host::config::load(path).unwrap();
    let t0 = flight.model.start_time;
    let Prepared { bodies, .. } = prepare(flight, registry).unwrap();
    let (body, _) = bodies.into_iter().next().unwrap();
    (rts_host::engine::Evaluator::new(body), t0)
}

/// NESC case 6 flying north from 30 deg latitude, with `lat_integral` (testkit `integral`,
/// a state whose derivative is the Earth model's geodetic latitude) if `read_latitude`.
fn case6_flying_north(read_latitude: bool) -> Value {
    let file = workspace_root().join("flight-models/nesc/case06_sphere_ellipsoidal.json");
    let mut model: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    let motion = &mut model["models"]["motion"]["params"];
    motion["geodetic_latitude_deg"] = 30.0.into();
    motion["velocity_rel_ned"] = serde_json::json!([600.0, 0.0, 0.0]);
    if read_latitude {
        model["plugins"]
            .as_array_mut()
            .unwrap()
            .push("testkit".into());
        model["models"]["lat_integral"] =
            serde_json::json!({"kind": "integral", "params": {"unit": "rad"}});
        model["connect"]["lat_integral.rate"] = "earth.geodetic_latitude".into();
        model["integrator"]["atol"]["lat_integral.x"] = 1e-12.into();
    }
    model
}

/// The Earth model's latitude and longitude and air_data's angles are diagnostic outputs:
/// where only the rows read them (NESC case 6), the trial stages tell those models so, and
/// they skip them; the flight is still bitwise that of every model complete at every
/// evaluation. Where a model the derivatives need reads the latitude (an integral of it),
/// the Earth model's calls stay complete at every stage (with a stale latitude at the trial
/// stages the integral, and so the flight, would differ from `stage_models` = `all`).
///
/// Both integrators: DOPRI5's inner stages and RK4's k2, k3 and k4 are trial points.
#[test]
fn diagnostic_outputs_are_skipped_only_where_no_derivative_reads_them() {
    let dir = TempDir::new("diagnostic-outputs");
    for (read_latitude, method) in [
        (false, "dopri5"),
        (true, "dopri5"),
        (false, "rk4"),
        (true, "rk4"),
    ] {
        let mut model = case6_flying_north(read_latitude);
        if method == "rk4" {
            // Case 6's rows are 0.1 s apart; 20 ms steps.
            model["integrator"] = serde_json::json!({"method": "rk4", "step": 0.02});
        }
        let path = dir
            .path()
            .join(format!("case6_north_{read_latitude}_{method}.json"));
        std::fs::write(&path, serde_json::to_string_pretty(&model).unwrap()).unwrap();
        let (ev, _) = static_evaluator(&path);
        let told = ev.trial_calls();
        assert_eq!(told.contains(&"earth"), !read_latitude, "{told:?}");
        assert!(told.contains(&"air"), "{told:?}");
        same_flight_of("flight-models/nesc/case06_sphere_ellipsoidal.json", model);
    }
}
