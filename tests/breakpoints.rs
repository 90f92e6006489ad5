//! Breakpoints: a model's declared time of an abrupt change (a corner or jump of a table in
//! time) ends the integration step there. `step_rate` (testkit) integrates a rate that jumps
//! at given times, so its state is piecewise linear: with the steps ending at the jumps,
//! DOPRI5 reproduces it to rounding with no rejected step; without, every step across a jump
//! is a first-order error the step-size control has to reject its way through.

#![allow(clippy::unwrap_used)]

use rts_tests::{col, fly_model, value, Flown};
use serde_json::{json, Value};

/// Jump times after the first enable (s) and the rates from each on (1/s).
const TIMES: [f64; 4] = [0.0, 0.3, 0.55, 0.8];
const RATES: [f64; 4] = [1.0, 5.0, -2.0, 0.5];

/// The exact x(t) for a start at t = 0.
fn exact(t: f64) -> f64 {
    let mut x = 0.0;
    for k in 0..TIMES.len() {
        let end = TIMES.get(k + 1).copied().unwrap_or(f64::INFINITY).min(t);
        if end > TIMES[k] {
            x += RATES[k] * (end - TIMES[k]);
        }
    }
    x
}

fn model(breakpoints: bool) -> Value {
    json!({
        "name": "breakpoints",
        "plugins": ["testkit"],
        "earth": {"semi_major_axis": 6378137.0, "flattening": 0.0, "gm": 3.986004418e14,
                  "j2": 0.0, "rotation_rate": 0.0},
        "integrator": {"method": "dopri5", "rtol": 1e-10},
        "models": {
            "ramp": {"kind": "step_rate",
                     "params": {"times": TIMES, "rates": RATES, "breakpoints": breakpoints}}
        },
        "phases": [{"name": "p", "until": {"time": 1.0}}],
        "output": {"interval": 0.05, "column_names": "qualified"}
    })
}

fn stats(f: &Flown) -> (u64, u64, u64) {
    let s = &f.summary()["bodies"][0]["stats"];
    (
        s["steps"].as_u64().unwrap(),
        s["rejected"].as_u64().unwrap(),
        s["evaluations"].as_u64().unwrap(),
    )
}

#[test]
fn steps_end_on_declared_breakpoints() {
    let with = fly_model(&model(true), "breakpoints-on", 0);
    let table = with.table("vehicle");
    let x = col(&table, "ramp.x");
    let t_col = col(&table, "sim.time");
    let mut worst: f64 = 0.0;
    for row in &table.rows {
        worst = worst.max((row[x] - exact(row[t_col])).abs());
    }
    // Piecewise linear in time and every step inside one piece: exact to the rounding of
    // ~20 steps and the dense-output polynomial at values of O(1).
    assert!(
        worst < 1e-13,
        "x differs from the exact solution by {worst}"
    );
    let last = table.rows.len() - 1;
    assert_eq!(value(&table, last, "sim.time"), 1.0);
    let (steps, rejected, _) = stats(&with);
    assert_eq!(rejected, 0, "{steps} steps, {rejected} rejected");
    // The breakpoint output is the next jump after each row's time, +inf after the last.
    let next = col(&table, "ramp.next_breakpoint");
    for row in &table.rows {
        let t = row[t_col];
        let want = TIMES
            .iter()
            .copied()
            .find(|&b| b > t)
            .unwrap_or(f64::INFINITY);
        assert_eq!(row[next], want, "next breakpoint at t = {t}");
    }

    let without = fly_model(&model(false), "breakpoints-off", 0);
    let (steps_off, rejected_off, evals_off) = stats(&without);
    let (_, _, evals) = stats(&with);
    assert!(
        rejected_off > 0 && evals < evals_off,
        "without breakpoints: {steps_off} steps, {rejected_off} rejected, {evals_off} \
         evaluations; with: {steps} steps, {evals} evaluations"
    );
}
