//! Fault handling of the host: bad flight-model files (exit 3), missing plugins (exit 4),
//! failures during the run (exit 6: a panicking model, NaN outputs, domain errors), output
//! errors (exit 7); and the integration features the faults tests lean on: domain errors at
//! trial stages retried, phases ended by crossings located against a closed form, conditions
//! already true at phase entry, the rk4 method.
//!
//! Every failure must be one `error:` line naming the file, model, variable and time, and
//! never a panic message or backtrace.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::Output;

use rts_tests::{
    expect_exit, fixture, plugin_dir, plugin_library, read_summary, run_rts, Table, TempDir,
};

/// `rts --plugin-dir <build dir> run <fixture> -o <out>`.
fn run_fixture(name: &str, out: &Path) -> Output {
    plugin_library("testkit");
    run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "run".as_ref(),
        fixture(name).as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ])
}

/// The time of a run error: `t = <time> s, ...`.
fn error_time(error: &str) -> f64 {
    let rest = error
        .strip_prefix("t = ")
        .unwrap_or_else(|| panic!("no time in: {error}"));
    let end = rest.find(" s,").unwrap();
    rest[..end].parse().unwrap()
}

/// Column `name` of a CSV table.
fn column(table: &Table, name: &str) -> Vec<f64> {
    let k = table
        .column(name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", table.headers));
    table.rows.iter().map(|r| r[k]).collect()
}

fn body(summary: &serde_json::Value) -> &serde_json::Value {
    &summary["bodies"][0]
}

/// (name, time, state `decay.x`) of every event.
fn events(summary: &serde_json::Value) -> Vec<(String, f64, f64)> {
    body(summary)["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["name"].as_str().unwrap().to_string(),
                e["time"].as_f64().unwrap(),
                e["states"]["decay.x"][0].as_f64().unwrap_or(f64::NAN),
            )
        })
        .collect()
}

#[test]
fn malformed_json_names_file_line_and_column() {
    let out_dir = TempDir::new("malformed");
    let out = run_fixture("malformed.json", out_dir.path());
    let error = expect_exit(&out, 3);
    // Line 3 lacks its comma, which serde_json notices at the next key: line 4, column 3.
    assert_eq!(
        error,
        format!(
            "{}:4:3: expected `,` or `}}`",
            fixture("malformed.json").display()
        )
    );
}

#[test]
fn unknown_json_field_names_the_field_and_its_position() {
    let out_dir = TempDir::new("unknown-field");
    let out = run_fixture("unknown_field.json", out_dir.path());
    let error = expect_exit(&out, 3);
    assert_eq!(
        error,
        format!(
            "{}:6:24: unknown field `rtoll`, expected one of `method`, `rtol`, `atol`, \
             `h_init`, `h_min`, `h_max`, `step`, `max_steps`, `stage_models`, `event_landing`",
            fixture("unknown_field.json").display()
        )
    );
}

#[test]
fn plugin_not_found_names_the_searched_folders() {
    let out_dir = TempDir::new("not-found");
    let extra = TempDir::new("empty-plugin-dir");
    let out = run_rts([
        "--plugin-dir".as_ref(),
        extra.path().as_os_str(),
        "run".as_ref(),
        fixture("plugin_not_found.json").as_os_str(),
        "-o".as_ref(),
        out_dir.path().as_os_str(),
    ]);
    let error = expect_exit(&out, 4);
    let file = format!(
        "{}no_such_testkit{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    // --plugin-dir first, then the folder of the executable.
    assert_eq!(
        error,
        format!(
            "plugin library `no_such_testkit` not found (looked for {file} in: {}, {})",
            extra.path().display(),
            plugin_dir().display()
        )
    );
}

#[test]
fn panic_in_derivatives_is_a_clean_error_with_partial_output() {
    // `boom` panics at every evaluation from t = 0.55 s; steps are at most 0.01 s.
    let out_dir = TempDir::new("panic");
    let out = run_fixture("panic.json", out_dir.path());
    let error = expect_exit(&out, 6);
    let prefix = "body `vehicle`: model `boom` derivatives: model panicked: panicked in \
                  derivatives: panic_after: deliberate panic at t = ";
    assert!(error.contains(prefix), "{error}");
    assert!(
        error.contains("(at plugins/testkit/src/faults.rs:"),
        "{error}"
    );
    let t = error_time(&error);
    assert!(
        (0.55..=0.56).contains(&t),
        "panic reported at t = {t} s: {error}"
    );

    // The rows written before the panic are on disk: the 0.1 s grid up to 0.5 s.
    let csv = Table::read(&out_dir.path().join("vehicle.csv"));
    let times = column(&csv, "sim.time [s]");
    assert_eq!(times.len(), 6, "{times:?}");
    for (k, t) in times.iter().enumerate() {
        assert!((t - 0.1 * k as f64).abs() < 1e-12, "{times:?}");
    }
    let elapsed = column(&csv, "boom.elapsed [s]");
    for (e, t) in elapsed.iter().zip(&times) {
        assert!((e - t).abs() < 1e-12, "elapsed {e} at t = {t}");
    }

    let summary = read_summary(out_dir.path());
    assert_eq!(body(&summary)["status"], "failed");
    assert_eq!(body(&summary)["error"].as_str().unwrap(), error);
}

#[test]
fn nan_output_at_an_accepted_state_names_the_port_and_time() {
    // `bad.value` turns NaN from the first accepted step at or after 0.3 s (trial stages
    // beyond 0.3 s stay finite), so the host meets it at an accepted state.
    let out_dir = TempDir::new("nan-accepted");
    let out = run_fixture("nan_accepted.json", out_dir.path());
    let error = expect_exit(&out, 6);
    let t = error_time(&error);
    assert_eq!(
        error,
        format!("t = {t} s, body `vehicle`: `bad.value` is not finite (NaN)")
    );
    assert!((0.3..=0.31).contains(&t), "NaN reported at t = {t} s");
    let summary = read_summary(out_dir.path());
    assert_eq!(body(&summary)["status"], "failed");
    let csv = Table::read(&out_dir.path().join("vehicle.csv"));
    let values = column(&csv, "bad.value [1]");
    assert!(
        !values.is_empty() && values.iter().all(|v| *v == 1.0),
        "{values:?}"
    );
}

#[test]
fn nan_output_at_every_trial_stage_is_retried_down_to_h_min_then_reported() {
    // `bad.value` is NaN at every evaluation from 0.3 s: the integrator rejects and shrinks
    // the step until h_min = 1e-9 s, then reports the NaN with the time of the last trial.
    let out_dir = TempDir::new("nan-trial");
    let out = run_fixture("nan_trial.json", out_dir.path());
    let error = expect_exit(&out, 6);
    let t = error_time(&error);
    assert!(
        error.ends_with(
            "body `vehicle`: `bad.value` is not finite (NaN) (the step was retried down to \
             h = 1e-9 s)"
        ),
        "{error}"
    );
    assert!((0.3..0.3 + 1e-6).contains(&t), "NaN reported at t = {t} s");
}

#[test]
fn domain_errors_at_trial_stages_are_retried_and_the_run_completes() {
    // x' = -10 x from 1 with a first step of 1 s: its trial stages overshoot below 0, where
    // `guard` (reading -x) is outside its domain. The host must reject those trials and retry
    // with smaller steps; the accepted solution never leaves the domain.
    let out_dir = TempDir::new("domain-trial");
    let out = run_fixture("domain_trial.json", out_dir.path());
    expect_exit(&out, 0);
    let summary = read_summary(out_dir.path());
    let b = body(&summary);
    assert_eq!(b["status"], "completed");
    let non_finite = b["stats"]["non_finite"].as_u64().unwrap();
    assert!(
        non_finite >= 1,
        "no trial was rejected for a domain error: {}",
        b["stats"]
    );
    assert_eq!(b["final_time"].as_f64().unwrap(), 1.0);
    let x = b["final_states"]["decay.x"][0].as_f64().unwrap();
    let exact = (-10.0_f64).exp();
    assert!(
        ((x - exact) / exact).abs() < 1e-6,
        "x(1) = {x}, exact {exact}"
    );
    let csv = Table::read(&out_dir.path().join("vehicle.csv"));
    assert!(column(&csv, "guard.margin [1]").iter().all(|m| *m > 0.0));
}

#[test]
fn domain_error_on_the_solution_ends_the_run_at_the_boundary() {
    // x = e^t leaves the domain x <= 2 of `guard` at t = ln 2: shrinking the step cannot
    // help, and the error names the model, the input and the time.
    let out_dir = TempDir::new("domain-persistent");
    let out = run_fixture("domain_persistent.json", out_dir.path());
    let error = expect_exit(&out, 6);
    let t = error_time(&error);
    assert!(
        (t - 2.0_f64.ln()).abs() < 1e-6,
        "domain error reported at t = {t} s"
    );
    let rest = format!(
        "t = {t} s, body `vehicle`: model `guard` derivatives: outside the model's domain: \
         input `x` = "
    );
    assert!(error.starts_with(&rest), "{error}");
    assert!(
        error.ends_with(" is above the bound 2 (the step was retried down to h = 1e-9 s)"),
        "{error}"
    );
    assert_eq!(body(&read_summary(out_dir.path()))["status"], "failed");
}

#[test]
fn crossing_ends_the_phase_at_the_analytic_time() {
    // x = 2 e^(-t/2) crosses 0.25 down at ln(2 / 0.25) / 0.5 s.
    let out_dir = TempDir::new("crossing");
    let out = run_fixture("crossing.json", out_dir.path());
    expect_exit(&out, 0);
    let summary = read_summary(out_dir.path());
    let ev = events(&summary);
    assert_eq!(ev.len(), 2, "{ev:?}");
    assert_eq!(ev[0].0, "phase:decay");
    let exact = (2.0_f64 / 0.25).ln() / 0.5;
    assert!(
        (ev[0].1 - exact).abs() < 1e-9,
        "crossing at {} s, exact {exact} s (difference {:e} s)",
        ev[0].1,
        ev[0].1 - exact
    );
    // The state at the event comes from steps that end there, so x(t_event) carries the
    // integration error of a 1e-12 relative tolerance: within 1e-12 of the threshold.
    assert!((ev[0].2 - 0.25).abs() < 1e-12, "x = {}", ev[0].2);
    assert_eq!(
        body(&summary)["events"][0]["condition"],
        "decay.x crosses 0.25 down"
    );
    assert_eq!((ev[1].0.as_str(), ev[1].1), ("phase:after", 5.0));
    // Two rows at the event, between the grid rows: the end of the phase, then the start of
    // the next one (its phase index).
    let csv = Table::read(&out_dir.path().join("vehicle.csv"));
    let times = column(&csv, "sim.time [s]");
    let phase = column(&csv, "sim.phase [1]");
    let k = times.iter().position(|t| *t == ev[0].1).unwrap();
    assert!((times[k - 1] - 4.0).abs() < 1e-12 && (times[k + 2] - 4.5).abs() < 1e-12);
    assert_eq!(times[k + 1], ev[0].1);
    assert_eq!((phase[k], phase[k + 1]), (0.0, 1.0));
}

#[test]
/// Regression: the condition's value at phase entry was read after `stepper.start`, whose
/// initial-step estimate leaves the store at a trial point, so this crossing was missed.
fn crossing_inside_the_first_step_is_located() {
    // x = e^(-t) crosses 0.998 at ln(1 / 0.998) s = 2.0 ms, inside the first step (about
    // 4 ms); the initial-step estimate evaluates the models at x = 0.99, past the threshold.
    let out_dir = TempDir::new("crossing-first-step");
    let out = run_fixture("crossing_first_step.json", out_dir.path());
    expect_exit(&out, 0);
    let ev = events(&read_summary(out_dir.path()));
    let exact = (1.0_f64 / 0.998).ln();
    assert_eq!(ev[0].0, "phase:decay");
    assert!(
        (ev[0].1 - exact).abs() < 1e-9,
        "crossing at {} s, exact {exact} s",
        ev[0].1
    );
}

#[test]
/// Regression: the same bug reported this crossing at the phase start.
fn either_crossing_just_after_the_first_step_is_not_reported_early() {
    // x = e^(-t) crosses 0.995 at ln(1 / 0.995) s = 5.0 ms, after the first step (about
    // 4 ms); the initial-step estimate evaluates the models at x = 0.99, below the threshold,
    // and the run then ends the phase at t = 4e-16 s with x = 1.
    let out_dir = TempDir::new("crossing-first-step-either");
    let out = run_fixture("crossing_first_step_either.json", out_dir.path());
    expect_exit(&out, 0);
    let ev = events(&read_summary(out_dir.path()));
    let exact = (1.0_f64 / 0.995).ln();
    assert_eq!(ev[0].0, "phase:decay");
    assert!(
        (ev[0].1 - exact).abs() < 1e-9,
        "crossing at {} s (x = {}), exact {exact} s",
        ev[0].1,
        ev[0].2
    );
}

#[test]
fn conditions_already_true_at_phase_entry_fire_at_once() {
    // x = 1 at the start time 0.25 s: `crosses 2 down`, `crosses 0.5 up` and `time 0.25` all
    // hold at entry, so the first three phases end at 0.25 s without a step.
    let out_dir = TempDir::new("entry");
    let out = run_fixture("entry_condition.json", out_dir.path());
    expect_exit(&out, 0);
    let summary = read_summary(out_dir.path());
    let ev = events(&summary);
    let names: Vec<&str> = ev.iter().map(|e| e.0.as_str()).collect();
    assert_eq!(
        names,
        ["phase:below", "phase:above", "phase:instant", "phase:run"]
    );
    for e in &ev[..3] {
        assert_eq!((e.1, e.2), (0.25, 1.0), "{e:?}");
    }
    assert_eq!(ev[3].1, 1.0);
    let exact = (-0.75_f64).exp();
    assert!((ev[3].2 - exact).abs() < 1e-8, "x(1) = {}", ev[3].2);
    let csv = Table::read(&out_dir.path().join("vehicle.csv"));
    let times = column(&csv, "sim.time [s]");
    // One row at the start of each of the four phases, all at 0.25 s.
    assert_eq!(times[..4], [0.25; 4]);
    assert!(times[4] > 0.25, "{times:?}");
}

#[test]
fn rk4_takes_fixed_steps_to_the_end_time() {
    // x = e^(-t), h = 0.01 s for 1 s: 100 steps, global error ~ h^4 / 120 ~ 1e-10.
    let out_dir = TempDir::new("rk4");
    let out = run_fixture("rk4.json", out_dir.path());
    expect_exit(&out, 0);
    let summary = read_summary(out_dir.path());
    let b = body(&summary);
    assert_eq!(b["status"], "completed");
    assert_eq!(b["stats"]["steps"].as_u64().unwrap(), 100);
    assert_eq!(b["stats"]["rejected"].as_u64().unwrap(), 0);
    assert_eq!(summary["provenance"]["integrator"]["method"], "rk4");
    let x = b["final_states"]["decay.x"][0].as_f64().unwrap();
    let exact = (-1.0_f64).exp();
    assert!((x - exact).abs() < 1e-9, "x(1) = {x}, exact {exact}");
    let csv = Table::read(&out_dir.path().join("vehicle.csv"));
    let times = column(&csv, "sim.time [s]");
    let xs = column(&csv, "decay.x [1]");
    assert_eq!(times.len(), 11, "{times:?}");
    for (t, x) in times.iter().zip(&xs) {
        assert!((x - (-t).exp()).abs() < 1e-9, "x({t}) = {x}");
    }
}

#[test]
fn output_folder_that_cannot_be_created_exits_7() {
    let tmp = TempDir::new("output-error");
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let target = file.join("out");
    let out = run_fixture("valid.json", &target);
    let error = expect_exit(&out, 7);
    assert!(
        error.starts_with(&format!("cannot write {}: ", target.display())),
        "{error}"
    );
}

#[test]
fn discrete_model_samples_at_its_period_and_holds_between_samples() {
    // x = e^(-t); `hold` samples x at 0, 0.25, 0.5, 0.75, 1 s and holds it; `twice` reads the
    // held value. Between samples the held value is e^(-0.25 k) exactly up to the integration
    // error of x (rtol 1e-10: 1e-9 covers it), and the integrator stops at every sample.
    let out_dir = TempDir::new("sample-hold");
    let out = run_fixture("sample_hold.json", out_dir.path());
    expect_exit(&out, 0);
    let csv = Table::read(&out_dir.path().join("vehicle.csv"));
    let times = column(&csv, "sim.time [s]");
    let held = column(&csv, "hold.held [1]");
    let twice = column(&csv, "twice.scaled [1]");
    assert_eq!(times.len(), 21, "{times:?}");
    for ((t, h), d) in times.iter().zip(&held).zip(&twice) {
        let sample = (t / 0.25 + 1e-9).floor() * 0.25;
        let expected = (-sample).exp();
        assert!(
            (h - expected).abs() < 1e-9,
            "held({t}) = {h}, expected {expected}"
        );
        assert!((d - 2.0 * h).abs() < 1e-15, "twice({t}) = {d}");
    }
    let steps = read_summary(out_dir.path())["bodies"][0]["stats"]["steps"]
        .as_u64()
        .unwrap();
    assert!(
        steps >= 4,
        "the integration stops at every sample ({steps} steps)"
    );
}

#[test]
fn initial_input_hands_a_state_over_to_the_next_phase() {
    // `second.start` reads `first.x`, whose model is disabled in phase two: the value is the
    // one at the end of phase one, e^(-1); then x2 = e^(-1) e^(-2 (t - 1)). rtol 1e-12: the
    // comparison at 1e-10 leaves two orders of margin.
    let out_dir = TempDir::new("handover");
    let out = run_fixture("handover.json", out_dir.path());
    expect_exit(&out, 0);
    let b = &read_summary(out_dir.path())["bodies"][0];
    let x2 = b["final_states"]["second.x"][0].as_f64().unwrap();
    let exact = (-1.0_f64).exp() * (-2.0_f64).exp();
    assert!((x2 - exact).abs() < 1e-10, "x2(2) = {x2}, exact {exact}");
}

#[test]
fn convergence_rerun_reports_the_change_of_every_summary_figure() {
    // The crossing fixture (x = 2 e^(-t/2) down through 0.25) flown at rtol 1e-12 and again
    // at 1e-13: the event time and the final state move by far less than 1e-9, and both
    // runs' figures are listed.
    let out_dir = TempDir::new("convergence");
    plugin_library("testkit");
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "run".as_ref(),
        fixture("crossing.json").as_os_str(),
        "-o".as_ref(),
        out_dir.path().as_os_str(),
        "--convergence".as_ref(),
    ]);
    expect_exit(&out, 0);
    let text = std::fs::read_to_string(out_dir.path().join("convergence.json")).unwrap();
    let figures: serde_json::Value = serde_json::from_str(&text).unwrap();
    let figures = figures.as_array().unwrap();
    let event = figures
        .iter()
        .find(|f| f["name"] == "vehicle.event.phase:decay.time")
        .unwrap();
    assert!((event["nominal"].as_f64().unwrap() - 8.0_f64.ln() / 0.5).abs() < 1e-9);
    assert!(event["change"].as_f64().unwrap() < 1e-9, "{event}");
    assert!(figures
        .iter()
        .any(|f| f["name"] == "vehicle.final.decay.x[0]"));
    assert!(out_dir.path().join("convergence/vehicle.csv").is_file());
    assert!(String::from_utf8_lossy(&out.stdout).contains("vehicle.final.decay.x[0]"));
}

#[test]
fn plugins_lists_libraries_kinds_parameters_and_ports() {
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "plugins".as_ref(),
    ]);
    expect_exit(&out, 0);
    let text = String::from_utf8_lossy(&out.stdout);
    // The libraries and the plugin API share the workspace version.
    let version = env!("CARGO_PKG_VERSION");
    let library_line = format!("environment {version} (plugin-api {version}) at ");
    for expected in [
        library_line.as_str(),
        "  kind us76: ",
        "    Output density (1 x [kg/m^3], frame none): ",
        "  kind six_dof_euler231: ",
        "    param geodetic_altitude [m]: ",
        "    State velocity_rel_body (3 x [m/s], frame body): ",
        "    Input gravitation_ecef (3 x [m/s^2], frame ecef, stage 1): ",
        "  kind sample_hold: ",
    ] {
        assert!(
            text.contains(expected),
            "`{expected}` missing from:\n{text}"
        );
    }
}

#[test]
fn a_disabled_models_state_is_frozen_and_readable() {
    // `first` is disabled in phase two: its state keeps the value at 1 s, e^(-1), which
    // `twice` reads through an explicit connection (rtol 1e-12: 1e-10 leaves margin).
    let out_dir = TempDir::new("frozen-state");
    let out = run_fixture("frozen_state.json", out_dir.path());
    expect_exit(&out, 0);
    let csv = Table::read(&out_dir.path().join("vehicle.csv"));
    let times = column(&csv, "sim.time [s]");
    let x = column(&csv, "first.x [1]");
    let scaled = column(&csv, "twice.scaled [1]");
    let last = times.len() - 1;
    assert_eq!(times[last], 2.0);
    let frozen = (-1.0_f64).exp();
    assert!((x[last] - frozen).abs() < 1e-10, "x(2) = {}", x[last]);
    assert!(
        (scaled[last] - 2.0 * frozen).abs() < 1e-10,
        "{}",
        scaled[last]
    );
}

/// (name, time, condition) of every event.
fn event_conditions(summary: &serde_json::Value) -> Vec<(String, f64, String)> {
    body(summary)["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["name"].as_str().unwrap().to_string(),
                e["time"].as_f64().unwrap(),
                e["condition"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// State `name` (element 0) at event `k`.
fn event_state(summary: &serde_json::Value, k: usize, name: &str) -> f64 {
    body(summary)["events"][k]["states"][name][0]
        .as_f64()
        .unwrap()
}

// In the combination fixtures a = 2 e^(-t/2) and b = e^(-t), flown at rtol 1e-12. As in
// `crossing_ends_the_phase_at_the_analytic_time`, a located crossing is within 1e-9 s of the
// analytic time: the state error at rtol 1e-12 is ~1e-12 relative, which shifts a crossing of
// a state decaying at rate r by ~1e-12 / r s (2e-12 s here), and the root finder's own time
// tolerance is far below that; 1e-9 s leaves a wide margin. States at an event carry the same
// 1e-12 relative error, checked at 1e-10 absolute.

#[test]
fn any_ends_the_phase_at_the_earlier_of_two_crossings() {
    // b crosses 0.05 at ln(20) = 3.00 s, before a crosses 0.25 at ln(8) / 0.5 = 4.16 s.
    let out_dir = TempDir::new("combo-any");
    let out = run_fixture("combo_any.json", out_dir.path());
    expect_exit(&out, 0);
    let summary = read_summary(out_dir.path());
    let ev = event_conditions(&summary);
    assert_eq!(ev.len(), 2, "{ev:?}");
    assert_eq!(ev[0].0, "phase:either");
    let exact = 20.0_f64.ln();
    assert!(
        (ev[0].1 - exact).abs() < 1e-9,
        "any ended at {} s, exact {exact} s (difference {:e} s)",
        ev[0].1,
        ev[0].1 - exact
    );
    assert_eq!(
        ev[0].2,
        format!(
            "any(a.x crosses 0.25 down, b.x crosses 0.05 down) (fired: b.x crosses 0.05 down \
             at {} s)",
            ev[0].1
        )
    );
    assert!((event_state(&summary, 0, "b.x") - 0.05).abs() < 1e-10);
    assert!((event_state(&summary, 0, "a.x") - 2.0 * (-exact / 2.0).exp()).abs() < 1e-10);
    assert_eq!((ev[1].0.as_str(), ev[1].1), ("phase:rest", 5.0));
}

#[test]
fn all_ends_at_the_later_crossing_and_after_adds_its_delay_exactly() {
    let out_dir = TempDir::new("combo-all");
    let out = run_fixture("combo_all.json", out_dir.path());
    expect_exit(&out, 0);
    let summary = read_summary(out_dir.path());
    let ev = event_conditions(&summary);
    let names: Vec<&str> = ev.iter().map(|e| e.0.as_str()).collect();
    assert_eq!(names, ["phase:both", "phase:hold", "phase:end"]);
    // `all` ends at the later crossing, a's at ln(8) / 0.5 s; b's at ln(20) s stays fired.
    let exact = 8.0_f64.ln() / 0.5;
    assert!(
        (ev[0].1 - exact).abs() < 1e-9,
        "all ended at {} s, exact {exact} s (difference {:e} s)",
        ev[0].1,
        ev[0].1 - exact
    );
    let (head, fired) = ev[0].2.split_once(" (fired: ").unwrap();
    assert_eq!(head, "all(a.x crosses 0.25 down, b.x crosses 0.05 down)");
    let (b_part, a_part) = fired.split_once(", ").unwrap();
    let b_time: f64 = b_part
        .strip_prefix("b.x crosses 0.05 down at ")
        .and_then(|s| s.strip_suffix(" s"))
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (b_time - 20.0_f64.ln()).abs() < 1e-9,
        "b fired at {b_time} s"
    );
    assert_eq!(a_part, format!("a.x crosses 0.25 down at {} s)", ev[0].1));
    assert!((event_state(&summary, 0, "a.x") - 0.25).abs() < 1e-10);
    // `after phase:both` with delay 0.75 s: the event time plus the delay, to the last bit
    // (a time member is reached by a step ending exactly there).
    assert_eq!(ev[1].1, ev[0].1 + 0.75);
    assert_eq!(ev[1].2, "after phase:both + 0.75 s");
    // `end`: b is below 0.05 at entry, so that member fires at once; the phase waits for 6 s.
    assert_eq!(ev[2].1, 6.0);
    assert_eq!(
        ev[2].2,
        format!(
            "all(b.x crosses 0.05 down, time 6) (fired: b.x crosses 0.05 down at {} s, time 6 at \
             6 s)",
            ev[1].1
        )
    );
}

#[test]
fn nested_combinations_entry_members_and_simultaneous_members_in_json_order() {
    let out_dir = TempDir::new("combo-nested");
    let out = run_fixture("combo_nested.json", out_dir.path());
    expect_exit(&out, 0);
    let summary = read_summary(out_dir.path());
    let ev = event_conditions(&summary);
    let names: Vec<&str> = ev.iter().map(|e| e.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "phase:nested",
            "phase:entry",
            "phase:tie",
            "phase:tie_all",
            "phase:end"
        ]
    );
    // any(all(a crosses 1 at ln(2) / 0.5 s, b crosses 0.05 at ln(20) s), time 10): the inner
    // `all` completes at b's crossing.
    let exact = 20.0_f64.ln();
    assert!(
        (ev[0].1 - exact).abs() < 1e-9,
        "nested ended at {} s, exact {exact} s",
        ev[0].1
    );
    assert!(
        ev[0].2.starts_with(
            "any(all(a.x crosses 1 down, b.x crosses 0.05 down), time 10) (fired: a.x crosses 1 \
             down at 1.38"
        ),
        "{}",
        ev[0].2
    );
    assert!(
        ev[0]
            .2
            .ends_with(&format!(", b.x crosses 0.05 down at {} s)", ev[0].1)),
        "{}",
        ev[0].2
    );
    // `entry`: b (0.05) is already below 0.1, so the phase ends at once, without a step.
    assert_eq!(ev[1].1, ev[0].1);
    assert_eq!(
        ev[1].2,
        format!(
            "any(time 100, b.x crosses 0.1 down) (fired: b.x crosses 0.1 down at {} s)",
            ev[1].1
        )
    );
    assert_eq!(
        event_state(&summary, 1, "b.x"),
        event_state(&summary, 0, "b.x")
    );
    // `tie`: two members on the same state and threshold locate at the same instant, a
    // crossing 0.2 at ln(10) / 0.5 s; the first in JSON order fires and ends the `any`.
    let exact = 10.0_f64.ln() / 0.5;
    assert!(
        (ev[2].1 - exact).abs() < 1e-9,
        "tie at {} s, exact {exact}",
        ev[2].1
    );
    assert_eq!(
        ev[2].2,
        format!(
            "any(a.x crosses 0.2 either, a.x crosses 0.2 down) (fired: a.x crosses 0.2 either at \
             {} s)",
            ev[2].1
        )
    );
    // `tie_all`: both fire at ln(20) / 0.5 s, listed in JSON order.
    let exact = 20.0_f64.ln() / 0.5;
    assert!(
        (ev[3].1 - exact).abs() < 1e-9,
        "tie at {} s, exact {exact}",
        ev[3].1
    );
    assert_eq!(
        ev[3].2,
        format!(
            "all(a.x crosses 0.1 down, a.x crosses 0.1 either) (fired: a.x crosses 0.1 down at {t} \
             s, a.x crosses 0.1 either at {t} s)",
            t = ev[3].1
        )
    );
    assert!((event_state(&summary, 3, "a.x") - 0.1).abs() < 1e-10);
    assert_eq!(ev[4].1, 7.0);
}

#[test]
fn after_an_event_that_has_not_happened_is_a_wiring_error() {
    let out_dir = TempDir::new("combo-after-unknown");
    let out = run_fixture("combo_after_unknown.json", out_dir.path());
    let error = expect_exit(&out, 5);
    let text = String::from_utf8_lossy(&out.stderr).to_string();
    for expected in [
        "phase `one` until.after: `phase:two` is not the event of a phase listed before it in \
         this body (`phase:<name>`) nor `start`",
        "phase `two` until.after: `phase:on` is not the event of a phase listed before it in \
         this body (`phase:<name>`) nor `start` (did you mean `phase:one`?)",
    ] {
        assert!(
            text.contains(expected),
            "`{expected}` missing from:\n{error}\n{text}"
        );
    }
}
