//! Wiring errors of the host: every class reported at load time, in one line each naming the
//! model, port and phase, all problems of a flight model together, with exit code 5; and the
//! reports of a valid model (`rts validate`, `rts graph --dot`).
#![allow(clippy::unwrap_used)]

use rts_tests::{expect_exit, fixture, plugin_dir, plugin_library, run_rts, stdout_of, TempDir};

/// Validate `name`, expect exit code 5, and return the problem lines after checking the
/// header names the file and counts them.
fn wiring_problems(name: &str) -> Vec<String> {
    plugin_library("testkit");
    let path = fixture(name);
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "validate".as_ref(),
        path.as_os_str(),
    ]);
    let header = expect_exit(&out, 5);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let problems: Vec<String> = stderr
        .lines()
        .skip_while(|l| !l.starts_with("error: "))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .map(|l| l.trim().to_string())
        .collect();
    assert_eq!(
        header,
        format!("{}: {} wiring error(s):", path.display(), problems.len()),
        "{stderr}"
    );
    assert!(stdout_of(&out).is_empty(), "validate printed a report");
    problems
}

#[test]
fn unknown_model_kind_is_reported_with_a_suggestion() {
    assert_eq!(
        wiring_problems("wiring_unknown_kind.json"),
        [
            "model `decay`: unknown model kind `exponentail` (did you mean `exponential`?) \
          in libraries [testkit]"
        ]
    );
}

#[test]
fn unresolved_input_is_reported_with_a_suggestion() {
    assert_eq!(
        wiring_problems("wiring_unresolved.json"),
        [
            "input `g.valeu` in phase `p`: no enabled model writes `valeu` \
          (did you mean `value`?)"
        ]
    );
}

#[test]
fn duplicate_writer_names_both_writers() {
    assert_eq!(
        wiring_problems("wiring_duplicate_writer.json"),
        [
            "input `g.value` in phase `p`: `value` has several writers (first.value, \
          second.value); connect it explicitly in \"connect\""
        ]
    );
}

#[test]
fn size_mismatch_names_reader_source_and_sizes() {
    assert_eq!(
        wiring_problems("wiring_size_mismatch.json"),
        [
            "`g.value` (size 1, unit 1, frame none) cannot read `src.value` (size 3, unit 1, \
          frame none): size differs"
        ]
    );
}

#[test]
fn unit_mismatch_names_reader_source_and_units() {
    assert_eq!(
        wiring_problems("wiring_unit_mismatch.json"),
        [
            "`g.value` (size 1, unit s, frame none) cannot read `src.value` (size 1, unit m, \
          frame none): unit differs"
        ]
    );
}

#[test]
fn frame_mismatch_names_reader_source_and_frames() {
    assert_eq!(
        wiring_problems("wiring_frame_mismatch.json"),
        [
            "`g.value` (size 3, unit m, frame ned) cannot read `src.value` (size 3, unit m, \
          frame body): frame differs"
        ]
    );
}

#[test]
fn cycle_is_reported_as_a_path() {
    assert_eq!(
        wiring_problems("wiring_cycle.json"),
        ["dependency cycle in phase `p`: a -> b -> a (via a.a_out, b.b_out)"]
    );
}

#[test]
fn phase_naming_an_unknown_model_is_reported_with_a_suggestion() {
    assert_eq!(
        wiring_problems("wiring_phase_unknown_model.json"),
        ["phase `p` names unknown model `decya` (did you mean `decay`?)"]
    );
}

#[test]
fn several_wiring_errors_are_reported_together() {
    assert_eq!(
        wiring_problems("wiring_several_errors.json"),
        [
            "integrator.atol: no variable `decay.y` (did you mean `decay.x`?)",
            "input `g1.decay_valeu` in phase `first`: no enabled model writes `decay_valeu` \
             (did you mean `decay_value`?)",
            "input `g2.level` in phase `first`: `level` has several writers (c1.level, \
             c2.level); connect it explicitly in \"connect\"",
            "`g3.speed` (size 1, unit m, frame none) cannot read `c3.speed` (size 1, unit m/s, \
             frame none): unit differs",
            "phase `second` names unknown model `gian`",
        ]
    );
}

#[test]
fn several_create_errors_are_reported_together() {
    assert_eq!(
        wiring_problems("wiring_create_errors.json"),
        [
            "model `decay`: unknown model kind `exponentail` (did you mean `exponential`?) \
             in libraries [testkit]",
            "model `g`: unknown model kind `gian` (did you mean `gain`?) in libraries [testkit]",
            "model `c` (kind `constant`): parameter error: missing field `value`",
        ]
    );
}

#[test]
fn run_of_a_model_with_wiring_errors_exits_5_before_writing_anything() {
    let out_dir = TempDir::new("wiring-run");
    let target = out_dir.path().join("out");
    let path = fixture("wiring_cycle.json");
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "run".as_ref(),
        path.as_os_str(),
        "-o".as_ref(),
        target.as_os_str(),
    ]);
    let error = expect_exit(&out, 5);
    assert_eq!(error, format!("{}: 1 wiring error(s):", path.display()));
    assert!(!target.exists(), "{} was created", target.display());
}

#[test]
fn validate_accepts_a_valid_model_and_lists_call_order_and_default_connections() {
    let lib = plugin_library("testkit");
    let path = fixture("valid.json");
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "validate".as_ref(),
        path.as_os_str(),
    ]);
    expect_exit(&out, 0);
    let stdout = stdout_of(&out);
    let lines: Vec<&str> = stdout.lines().collect();
    let expected = [
        format!(
            "library testkit {v} (plugin-api {v}) from {}",
            lib.display(),
            v = env!("CARGO_PKG_VERSION")
        ),
        "body vehicle: 1 states".to_string(),
        "  model src (kind constant): 0 inputs, 1 outputs, 0 states, 1 stage(s)".to_string(),
        "  model decay (kind exponential): 0 inputs, 1 outputs, 1 states, 1 stage(s)".to_string(),
        "  model g (kind gain): 1 inputs, 1 outputs, 0 states, 1 stage(s)".to_string(),
        "  phase coast: call order src -> decay -> g".to_string(),
        "  default connection [coast] g.value <- src.value".to_string(),
        format!("{}: valid", path.display()),
    ];
    assert_eq!(lines, expected, "{stdout}");
}

#[test]
fn graph_dot_prints_a_digraph_of_the_connections() {
    plugin_library("testkit");
    let path = fixture("valid.json");
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "graph".as_ref(),
        path.as_os_str(),
        "--dot".as_ref(),
    ]);
    expect_exit(&out, 0);
    let dot = stdout_of(&out);
    assert!(dot.starts_with("digraph rts {\n"), "{dot}");
    assert!(dot.trim_end().ends_with('}'), "{dot}");
    assert_eq!(
        dot.matches('{').count(),
        dot.matches('}').count(),
        "unbalanced braces:\n{dot}"
    );
    for node in ["\"vehicle/src\";", "\"vehicle/decay\";", "\"vehicle/g\";"] {
        assert!(dot.contains(node), "no node {node}:\n{dot}");
    }
    assert!(
        dot.contains("\"vehicle/src\" -> \"vehicle/g\" [label=\"value\", style=solid];"),
        "{dot}"
    );
    assert_eq!(dot.matches("->").count(), 1, "{dot}");
}
