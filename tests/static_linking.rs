//! The same model code linked statically into the test binary, driven through the host library
//! with the same gather/scatter, gives bitwise the same trajectory as the dynamic libraries
//! loaded by the built `rts` executable.

#![allow(clippy::unwrap_used)]

use rts_tests::{linked_registry, plugin_dir, run_rts, workspace_root};

#[test]
fn statically_linked_models_match_the_plugin_libraries_bit_for_bit() {
    let model = workspace_root().join("flight-models/nesc/case02_tumbling_brick.json");
    let base = std::env::temp_dir().join(format!("rts-static-{}", std::process::id()));
    let (dynamic_dir, static_dir) = (base.join("dynamic"), base.join("static"));

    let out = run_rts([
        "run".as_ref(),
        model.as_os_str(),
        "-o".as_ref(),
        dynamic_dir.as_os_str(),
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let flight = rts_host::config::load(&model).unwrap();
    let prepared = rts_host::run::prepare(flight, linked_registry()).unwrap();
    let summary = rts_host::run::run(prepared, &static_dir).unwrap();
    assert_eq!(summary.bodies[0].status, "completed");

    let dynamic = std::fs::read(dynamic_dir.join("vehicle.csv")).unwrap();
    let linked = std::fs::read(static_dir.join("vehicle.csv")).unwrap();
    assert!(
        dynamic.len() > 10_000,
        "the CSV holds the 30 s time history"
    );
    assert!(dynamic == linked, "static and dynamic trajectories differ");
    let _ = std::fs::remove_dir_all(&base);
}
