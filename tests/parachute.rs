//! Parachute descent through the built host, over the test-only `flat_earth` (uniform gravity,
//! non-rotating: its frame is the inertial frame of `six_dof_quaternion`):
//!
//! * `parachute_still_air.json`: a point mass falling from rest under a fully open parachute
//!   (drag -1/2 rho CdS |v| v) in still air of constant density, against the closed form
//!   v(t) = -v_t tanh(g t / v_t), z(t) = z0 - v_t^2/g ln cosh(g t / v_t), with the terminal
//!   speed v_t = sqrt(2 m g / (rho CdS));
//! * `parachute_wind.json`: the same in a steady wind: from rest the horizontal velocity tends
//!   to the wind (the drift) and the vertical one to -v_t; started with the wind's velocity,
//!   the motion relative to the air is exactly the still-air one (Galilean invariance of the
//!   drag, which depends only on the air-relative velocity).
//!
//! The fixtures state their integrator (dopri5, rtol 1e-12, absolute tolerances 1e-9 m,
//! 1e-11 m/s, 1e-13 for the quaternion and rates); the tolerances below keep a margin of 10
//! or more over what that integration achieves (measured values are printed with
//! `--nocapture`). The phases end at the comparison times, where summary.json records every
//! state.
#![allow(clippy::unwrap_used)]

use rts_tests::col as column;
use rts_tests::{event_state as state, load_fixture as load, phase_event as event};
use rts_tests::{fly_model, Table, TempDir};
use serde_json::Value;

/// Run the built host on `model` in a fresh folder; return the folder (kept alive while the
/// caller reads it), the summary and the CSV time history of the body.
fn run(model: &Value, label: &str) -> (TempDir, Value, Table) {
    let flown = fly_model(model, label, 0);
    let (summary, table) = (flown.summary(), flown.table("vehicle"));
    (flown.dir, summary, table)
}

fn num(v: &Value, what: &str) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("no number {what}"))
}

/// The descent's constants from the model: (m, g, rho, CdS, z0).
fn constants(model: &Value) -> (f64, f64, f64, f64, f64) {
    let m = &model["models"];
    assert_eq!(
        num(&m["chute"]["params"]["inflation_time"], "inflation_time"),
        0.0
    );
    (
        num(&m["mass"]["params"]["mass"], "mass"),
        num(&m["earth"]["params"]["gravity"], "gravity"),
        num(&m["density"]["params"]["value"], "density"),
        num(&m["chute"]["params"]["drag_area"], "drag_area"),
        num(&m["launch_position"]["params"]["value"][2], "z0"),
    )
}

/// The phase ends of the fixtures (name, time).
const PHASES: [(&str, f64); 6] = [
    ("t0_5", 0.5),
    ("t1", 1.0),
    ("t2", 2.0),
    ("t5", 5.0),
    ("t10", 10.0),
    ("t30", 30.0),
];

/// Check the vertical fall (velocity and height) against the closed form at every phase end
/// and CSV row, with the horizontal velocity `drift` (m/s, flat x and y) and the horizontal
/// position `drift t`. Returns the worst relative errors (phase ends, rows).
fn check_closed_form(model: &Value, summary: &Value, table: &Table, drift: [f64; 2]) -> (f64, f64) {
    let (m, g, rho, cds, z0) = constants(model);
    let v_t = (2.0 * m * g / (rho * cds)).sqrt();
    let v_exact = |t: f64| -v_t * (g * t / v_t).tanh();
    // ln cosh x = x + ln((1 + e^(-2x)) / 2): no overflow, no cancellation at large x
    let fall = |t: f64| {
        let x = g * t / v_t;
        v_t * v_t / g * (x + (-2.0 * x).exp().ln_1p() - std::f64::consts::LN_2)
    };
    let mut worst: f64 = 0.0;
    for (phase, t_end) in PHASES {
        let record = event(summary, phase);
        let t = num(&record["time"], "time");
        assert_eq!(t, t_end, "phase {phase} ends at its time");
        let v = state(record, "motion.velocity_eci");
        let r = state(record, "motion.position_eci");
        let ev = (v[2] - v_exact(t)).abs() / v_exact(t).abs();
        let ez = (z0 - r[2] - fall(t)).abs() / fall(t);
        eprintln!(
            "parachute, t = {t} s: v_z {} m/s (exact {}) {ev:e}; fall {} m (exact {}) {ez:e}; \
             horizontal v {:?}, r {:?}",
            v[2],
            v_exact(t),
            z0 - r[2],
            fall(t),
            &v[0..2],
            &r[0..2]
        );
        worst = worst.max(ev).max(ez);
        for i in 0..2 {
            // The horizontal motion is uniform: rounding only (1e-12 of the speeds, 1e-11 m
            // of the position: atol 1e-9 m with a margin, the drift is a few 10 m)
            assert!((v[i] - drift[i]).abs() < 1e-12 * v_t, "v[{i}] = {}", v[i]);
            assert!((r[i] - drift[i] * t).abs() < 1e-9, "r[{i}] = {}", r[i]);
        }
    }
    // The CSV rows between the phase ends come from the dense output (a 4th-order
    // interpolant of the 5th-order steps, measured ~2e-10 relative): 1e-8 at every row after
    // t = 0 (the first is at 0.25 s, where v = 2.4 m/s and the fall 0.3 m are far above the
    // absolute tolerances).
    let (ct, cv, cz) = (
        column(table, "sim.time"),
        column(table, "motion.velocity_eci[2]"),
        column(table, "motion.position_eci[2]"),
    );
    let mut worst_row: f64 = 0.0;
    for row in &table.rows {
        let t = row[ct];
        if t == 0.0 {
            assert_eq!(row[cv], 0.0);
            continue;
        }
        let e = ((row[cv] - v_exact(t)).abs() / v_exact(t).abs())
            .max((z0 - row[cz] - fall(t)).abs() / fall(t));
        assert!(e < 1e-8, "row t = {t} s: {e:e}");
        worst_row = worst_row.max(e);
    }
    (worst, worst_row)
}

/// From rest in still air: v(t) = -v_t tanh(g t / v_t) and the fall v_t^2/g ln cosh(g t/v_t).
#[test]
fn still_air_descent_matches_the_closed_form() {
    let model = load("parachute_still_air.json");
    let (_dir, summary, table) = run(&model, "parachute-still");
    let (worst, worst_row) = check_closed_form(&model, &summary, &table, [0.0, 0.0]);
    eprintln!(
        "still air: worst relative error {worst:e} at the phase ends, {worst_row:e} over {} \
         CSV rows",
        table.rows.len()
    );
    // Exact solution: 1e-9 relative at every phase end. The integration's local error is held
    // at rtol 1e-12 per step; over ~300 steps of a contracting (stable) fall it stays near
    // 1e-12 (measured ~1e-12 to 1e-11), so 1e-9 leaves a margin of 100 and still catches
    // a wrong law (a drag off by one part in 1e9 of v_t would show at 30 s).
    assert!(worst < 1e-9, "worst relative error {worst:e}");
    // At 30 s (33 time constants) the fall is at the terminal speed to rounding: the fixed
    // point of the descent is v_t.
    let (m, g, rho, cds, _) = constants(&model);
    let v_t = (2.0 * m * g / (rho * cds)).sqrt();
    let v = state(event(&summary, "t30"), "motion.velocity_eci");
    assert!((v[2] + v_t).abs() < 1e-10 * v_t, "{} vs {v_t}", v[2]);
}

/// In a steady wind, from rest: the drift velocity tends to the wind, the descent to v_t.
#[test]
fn wind_drift_tends_to_the_wind_speed() {
    let model = load("parachute_wind.json");
    let (_dir, summary, table) = run(&model, "parachute-wind");
    let wind = &model["models"]["wind"]["params"];
    let (north, east) = (
        num(&wind["north"][0], "north"),
        num(&wind["east"][0], "east"),
    );
    // flat frame: x north, y west
    let w = [north, -east];
    let (m, g, rho, cds, _) = constants(&model);
    let v_t = (2.0 * m * g / (rho * cds)).sqrt();
    let w_speed = w[0].hypot(w[1]);
    let mut previous = f64::INFINITY;
    for (phase, _) in PHASES {
        let record = event(&summary, phase);
        let v = state(record, "motion.velocity_eci");
        let gap = (v[0] - w[0]).hypot(v[1] - w[1]);
        eprintln!(
            "wind drift, t = {} s: horizontal v {:?} (wind {w:?}), |v_h - w| = {gap:e} m/s, \
             v_z = {} m/s (v_t = {v_t})",
            record["time"],
            &v[0..2],
            v[2]
        );
        // the air-relative horizontal velocity only decays (the drag opposes it)...
        assert!(gap < previous, "{phase}: {gap} >= {previous}");
        previous = gap;
        // ...along the wind direction: the drift is parallel to the wind (rounding)
        let cross = v[0] * w[1] - v[1] * w[0];
        assert!(
            cross.abs() < 1e-12 * w_speed * w_speed,
            "{phase}: {cross:e}"
        );
    }
    // At 30 s: the relative horizontal velocity decays like e^(-g t / v_t) or faster
    // (e^(-33) = 5e-15 of the wind); what is left is the integration error, bounded by the
    // absolute velocity tolerance times the step count (~1e-11 * 300): 1e-8 m/s.
    let v = state(event(&summary, "t30"), "motion.velocity_eci");
    assert!((v[0] - w[0]).hypot(v[1] - w[1]) < 1e-8, "{v:?} vs {w:?}");
    assert!((v[2] + v_t).abs() < 1e-8, "{} vs {v_t}", v[2]);
    // The CSV's drift columns too
    let (cx, cy) = (
        column(&table, "motion.velocity_eci[0]"),
        column(&table, "motion.velocity_eci[1]"),
    );
    let last = table.rows.last().unwrap();
    assert!((last[cx] - w[0]).abs() < 1e-8 && (last[cy] - w[1]).abs() < 1e-8);
}

/// Started with the wind's velocity, the payload is at rest relative to the air and falls
/// exactly as in still air, drifting with the wind: the closed form again.
#[test]
fn starting_with_the_wind_gives_the_still_air_fall_plus_the_drift() {
    let mut model = load("parachute_wind.json");
    let wind = &model["models"]["wind"]["params"];
    let (north, east) = (
        num(&wind["north"][0], "north"),
        num(&wind["east"][0], "east"),
    );
    let w = [north, -east];
    model["models"]["launch_velocity"]["params"]["value"] = serde_json::json!([w[0], w[1], 0.0]);
    let (_dir, summary, table) = run(&model, "parachute-galilean");
    let (worst, worst_row) = check_closed_form(&model, &summary, &table, w);
    eprintln!("with the wind: worst relative error {worst:e} (phase ends), {worst_row:e} (rows)");
    // As in still air (same steps: the relative motion is the same)
    assert!(worst < 1e-9, "worst relative error {worst:e}");
}
