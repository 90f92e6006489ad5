//! Determinism of the host: the same flight model run twice gives byte-identical CSV files
//! and the same events and final states.
#![allow(clippy::unwrap_used)]

use rts_tests::{expect_exit, fixture, plugin_dir, plugin_library, read_summary, run_rts, TempDir};

#[test]
fn the_same_flight_model_run_twice_gives_identical_output() {
    plugin_library("testkit");
    let path = fixture("determinism.json");
    let dirs = [TempDir::new("determinism-a"), TempDir::new("determinism-b")];
    for d in &dirs {
        let out = run_rts([
            "--plugin-dir".as_ref(),
            plugin_dir().as_os_str(),
            "run".as_ref(),
            path.as_os_str(),
            "-o".as_ref(),
            d.path().as_os_str(),
        ]);
        expect_exit(&out, 0);
    }
    let a = std::fs::read(dirs[0].path().join("vehicle.csv")).unwrap();
    let b = std::fs::read(dirs[1].path().join("vehicle.csv")).unwrap();
    // A run that writes little would make the comparison vacuous: 2.5 s at 0.05 s plus the
    // crossing row, 14 columns.
    let text = String::from_utf8(a.clone()).unwrap();
    assert!(text.lines().count() >= 52, "{text}");
    assert!(a == b, "the two CSV files differ");

    let (sa, sb) = (read_summary(dirs[0].path()), read_summary(dirs[1].path()));
    for key in [
        "events",
        "final_states",
        "final_time",
        "stats",
        "evaluations",
        "extrema",
    ] {
        assert_eq!(
            sa["bodies"][0][key], sb["bodies"][0][key],
            "summary field {key} differs"
        );
    }
    assert_eq!(sa["bodies"][0]["events"][0]["name"], "phase:fall");
}
