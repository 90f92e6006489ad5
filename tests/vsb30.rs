//! The VSB-30 flight models (`flight-models/vsb30/vsb30.json`, 400 kg payload, and
//! `vsb30_365kg.json`; issue 6) through the built host: eight bodies (the stack on the rail and
//! in the S31 burn, the spent S31 to the ground, the upper stack through the S30 burn to the
//! yo-yo release, the two yo-yos to the ground, the despun upper stack to the payload
//! separation, the payload through apogee, re-entry and parachute descent to the ground, the
//! spent S30 to the ground).
//!
//! The checks:
//! * both models validate, every body flies to completion, each separated body starts at its
//!   parent's event, and every body that ends on the ground ends on the stated ground height;
//! * each separation keeps the structure: the children's mass components are the parent's
//!   (same names, masses, stations and inertias), less the propellant burnt;
//! * the flight-record sanity bands of the issue (`../shared/reference/vehicles-data.md` 1.2):
//!   apogee 245 +- 10 km at 400 kg and 262 +- 8 km at 365 kg, time above 100 km 347-397 s;
//! * the key figures (burnout states, despin, apogee, time above 100 km, impact points of
//!   every body) pinned as regression values from this code at the flight model's own
//!   integrator tolerance (rtol 1e-5), to 1e-6 relative;
//! * the roll rate of the stack and the upper stack for `variable_mass_moments` `none`,
//!   `inertia_rate_only` and `full` (the paper's RTS/ROSI point): written with an SVG plot
//!   into `target/vsb30-roll/`, the order of the three at S30 burnout checked and pinned.
//!
//! Run with `cargo build --workspace && cargo test -p rts-tests --test vsb30 -- --nocapture` to
//! see the figures.
#![allow(clippy::unwrap_used)]

use plotters::prelude::*;
use rts_tests::{
    col, expect_exit, plugin_dir, row_at, run_rts, value, workspace_root, Bodies, Table, TempDir,
};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Relative tolerance of the regression pins: the values come from this code at the model's
/// own tolerances (rtol 1e-5), and the host is deterministic, so a change of 1e-6 means the
/// physics, the models, the flight model or the integrator changed. They are not accuracy
/// claims (`rts run --convergence` gives the integration error of each figure).
const PIN_RTOL: f64 = 1e-6;

/// How close (m) a body that ends on the ground must end to the ground height: the host
/// locates a crossing on the dense output to a small fraction of a millimetre; 1 mm is far
/// above that and far below anything that matters for an impact point.
const GROUND_TOL: f64 = 1e-3;

struct Flight {
    bodies: Bodies,
    seconds: f64,
    _dir: TempDir,
}

fn model_path(name: &str) -> PathBuf {
    workspace_root().join("flight-models/vsb30").join(name)
}

fn load(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(model_path(name)).unwrap()).unwrap()
}

/// Make the motors' `eng_file` absolute, so that an edited copy flies from another folder.
fn absolute_eng_files(model: &mut Value) {
    let folder = model_path("");
    for body in model["bodies"].as_object_mut().unwrap().values_mut() {
        for m in body["models"].as_object_mut().unwrap().values_mut() {
            if let Some(f) = m.get_mut("params").and_then(|p| p.get_mut("eng_file")) {
                let p = folder.join(f.as_str().unwrap());
                *f = Value::String(p.to_str().unwrap().to_string());
            }
        }
    }
}

/// Fly `model` (a flight model whose eng files are absolute) in a fresh folder.
fn fly(model: &Value, label: &str) -> Flight {
    let dir = TempDir::new(label);
    let path = dir.path().join("flight.json");
    std::fs::write(&path, serde_json::to_string_pretty(model).unwrap()).unwrap();
    let out_dir = dir.path().join("out");
    let start = std::time::Instant::now();
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "run".as_ref(),
        path.as_os_str(),
        "-o".as_ref(),
        out_dir.as_os_str(),
    ]);
    let seconds = start.elapsed().as_secs_f64();
    expect_exit(&out, 0);
    let bodies = Bodies::read(&out_dir);
    println!("{label}: {seconds:.2} s wall time (rts run)");
    Flight {
        bodies,
        seconds,
        _dir: dir,
    }
}

/// Fly the flight model `name` of the folder as it is (from its own folder).
fn fly_file(name: &str) -> (Value, Flight) {
    let mut model = load(name);
    absolute_eng_files(&mut model);
    let f = fly(&model, name.trim_end_matches(".json"));
    (load(name), f)
}

impl std::ops::Deref for Flight {
    type Target = Bodies;
    fn deref(&self) -> &Bodies {
        &self.bodies
    }
}

/// Speed relative to the Earth (m/s) and flight-path angle (deg) from the NED velocity.
fn speed_fpa(t: &Table, row: usize) -> (f64, f64) {
    let v = [0, 1, 2].map(|i| value(t, row, &format!("out.velocity_ned_m_s[{i}]")));
    let horizontal = v[0].hypot(v[1]);
    (
        (horizontal * horizontal + v[2] * v[2]).sqrt(),
        (-v[2]).atan2(horizontal).to_degrees(),
    )
}

/// Check `actual` against the pinned `expected` to `PIN_RTOL` of `scale` (the value itself,
/// or the size of the quantity for a value that is a near-zero cancellation).
fn pin(failures: &mut Vec<String>, name: &str, actual: f64, expected: f64, scale: f64) {
    println!("  pin {name:<36} {actual:>20.12e}");
    if actual.is_nan() || (actual - expected).abs() > PIN_RTOL * scale.abs() {
        failures.push(format!(
            "{name}: {actual:.12e}, pinned {expected:.12e} (relative change {:.2e})",
            (actual - expected) / expected
        ));
    }
}

fn validate(name: &str) {
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "validate".as_ref(),
        model_path(name).as_os_str(),
    ]);
    expect_exit(&out, 0);
}

/// The mass components of instance `instance` of `body` in the flight model.
fn components<'a>(model: &'a Value, body: &str, instance: &str) -> &'a Vec<Value> {
    model["bodies"][body]["models"][instance]["params"]["components"]
        .as_array()
        .unwrap_or_else(|| panic!("no components in {body}.{instance}"))
}

/// The children's components are the parent's, with the same mass, station and inertia; a
/// parent component missing from every child must be a propellant burnt at the separation.
fn check_structure(model: &Value, parent: (&str, &str), children: &[(&str, &str)]) {
    let parent_components = components(model, parent.0, parent.1);
    let mut seen = Vec::new();
    for &(body, instance) in children {
        for c in components(model, body, instance) {
            let name = c["name"].as_str().unwrap();
            assert!(
                !seen.contains(&name),
                "{name} in two children of {parent:?}"
            );
            seen.push(name);
            let p = parent_components
                .iter()
                .find(|p| p["name"] == name)
                .unwrap_or_else(|| panic!("{body}.{instance}: {name} is not in {parent:?}"));
            for key in ["mass", "cm_station", "cm_offset", "inertia_diag"] {
                assert_eq!(
                    c.get(key),
                    p.get(key),
                    "{body}.{instance}: {name}.{key} differs from {parent:?}"
                );
            }
        }
    }
    for p in parent_components {
        let name = p["name"].as_str().unwrap();
        assert!(
            seen.contains(&name) || p["propellant"] == true,
            "{parent:?}: {name} is in no child and is not a burnt propellant"
        );
    }
}

/// The key figures of one flight, in a fixed order.
fn figures(f: &Flight) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    let mut put = |name: &str, v: f64| out.push((name.to_string(), v));
    let stack = f.table("stack");
    let t31 = f.event("stack", "phase:s31_burn");
    let r = row_at(stack, t31);
    let (v, g) = speed_fpa(stack, r);
    put("s31_burnout.altitude_m", value(stack, r, "out.altitude_m"));
    put("s31_burnout.speed_m_s", v);
    put("s31_burnout.flight_path_deg", g);
    put(
        "s31_burnout.roll_deg_s",
        value(stack, r, "out.rate_inertial_body_deg_s[0]"),
    );
    let rail = f.table("stack");
    let re = row_at(rail, f.event("stack", "phase:rail"));
    put("rail_exit.time_s", f.event("stack", "phase:rail"));
    put("rail_exit.speed_m_s", speed_fpa(rail, re).0);
    let upper = f.table("upper");
    let t30 = f.event("upper", "phase:s30_burn");
    let r = row_at(upper, t30);
    let (v, g) = speed_fpa(upper, r);
    put("s30_burnout.time_s", t30);
    put("s30_burnout.altitude_m", value(upper, r, "out.altitude_m"));
    put("s30_burnout.speed_m_s", v);
    put("s30_burnout.flight_path_deg", g);
    put(
        "s30_burnout.roll_deg_s",
        value(upper, r, "out.rate_inertial_body_deg_s[0]"),
    );
    let release = f.event("upper", "phase:spin_coast");
    put(
        "despin.roll_before_deg_s",
        value(
            upper,
            row_at(upper, release),
            "out.rate_inertial_body_deg_s[0]",
        ),
    );
    let despun = f.table("despun");
    put(
        "despin.roll_after_deg_s",
        value(
            despun,
            row_at(despun, release),
            "out.rate_inertial_body_deg_s[0]",
        ),
    );
    let payload = f.table("payload");
    let t_apogee = f.event("payload", "phase:to_apogee");
    put("payload.apogee_time_s", t_apogee);
    put(
        "payload.apogee_m",
        value(payload, row_at(payload, t_apogee), "out.altitude_m"),
    );
    put(
        "payload.time_above_100km_s",
        f.event("payload", "phase:descent") - f.event("payload", "phase:climb"),
    );
    for body in ["s31_spent", "yoyo_1", "yoyo_2", "s30_spent", "payload"] {
        let t = f.table(body);
        let last = t.rows.len() - 1;
        put(&format!("{body}.impact_time_s"), value(t, last, "sim.time"));
        put(
            &format!("{body}.impact_latitude_deg"),
            value(t, last, "out.latitude_deg"),
        );
        put(
            &format!("{body}.impact_longitude_deg"),
            value(t, last, "out.longitude_deg"),
        );
        put(
            &format!("{body}.impact_range_m"),
            value(t, last, "range.ground_range"),
        );
    }
    out
}

/// Completion, separation times, the ground at the end, the structure at each separation.
fn check_bodies(model: &Value, f: &Flight) {
    for b in f.summary["bodies"].as_array().unwrap() {
        assert_eq!(b["status"], "completed", "{b}");
    }
    let bodies = model["bodies"].as_object().unwrap();
    for (name, spec) in bodies {
        if let Some(sep) = spec.get("separates_from") {
            let t = f.event(
                sep["body"].as_str().unwrap(),
                sep["event"].as_str().unwrap(),
            );
            let table = f.table(name);
            let start = value(table, 0, "sim.time");
            assert_eq!(
                start, t,
                "{name} starts at {start}, its parent's event at {t}"
            );
        }
        let last_phase = spec["phases"].as_array().unwrap().last().unwrap();
        let until = &last_phase["until"];
        if until["variable"] == "out.altitude_m" && until["direction"] == "down" {
            let ground = until["crosses"].as_f64().unwrap();
            let t = f.table(name);
            let h = value(t, t.rows.len() - 1, "out.altitude_m");
            assert!(
                (h - ground).abs() < GROUND_TOL,
                "{name} ends at {h} m, the ground is at {ground} m"
            );
        }
    }
    for body in ["s31_spent", "yoyo_1", "yoyo_2", "s30_spent", "payload"] {
        let last = bodies[body]["phases"].as_array().unwrap().last().unwrap();
        assert_eq!(
            last["until"]["variable"], "out.altitude_m",
            "{body} does not end on the ground"
        );
    }
    check_structure(
        model,
        ("stack", "mass"),
        &[("upper", "mass_unlit"), ("s31_spent", "mass")],
    );
    check_structure(
        model,
        ("upper", "mass"),
        &[("despun", "mass"), ("yoyo_1", "mass"), ("yoyo_2", "mass")],
    );
    check_structure(
        model,
        ("despun", "mass"),
        &[("payload", "mass"), ("s30_spent", "mass")],
    );
}

fn check_pins(label: &str, got: &[(String, f64)], pins: &[(&str, f64)]) {
    println!("{label}: key figures (as pins, for a deliberate re-pin):");
    for (name, v) in got {
        println!("    (\"{name}\", {v:e}),");
    }
    assert_eq!(
        got.len(),
        pins.len(),
        "figure list and pins differ in length"
    );
    let mut failures = Vec::new();
    for ((name, v), (pin_name, expected)) in got.iter().zip(pins) {
        assert_eq!(name, pin_name);
        // the yo-yos are sized for a full despin: the rate after the release is a cancellation
        // (~1e-5 deg/s), so it is pinned relative to the rate before the release
        let scale = if name == "despin.roll_after_deg_s" {
            figure(got, "despin.roll_before_deg_s")
        } else {
            *expected
        };
        pin(&mut failures, name, *v, *expected, scale);
    }
    assert!(failures.is_empty(), "{label}: {}", failures.join("\n"));
}

fn figure(got: &[(String, f64)], name: &str) -> f64 {
    got.iter().find(|(n, _)| n == name).unwrap().1
}

fn check_record_bands(label: &str, got: &[(String, f64)], apogee_km: (f64, f64)) {
    let apogee = figure(got, "payload.apogee_m") / 1000.0;
    let above = figure(got, "payload.time_above_100km_s");
    println!("{label}: apogee {apogee:.2} km, {above:.1} s above 100 km");
    assert!(
        apogee >= apogee_km.0 && apogee <= apogee_km.1,
        "{label}: apogee {apogee} km outside the flight-record band {apogee_km:?} km"
    );
    assert!(
        (347.0..=397.0).contains(&above),
        "{label}: {above} s above 100 km, outside the flight record 347-397 s"
    );
}

#[test]
fn vsb30_models_validate() {
    validate("vsb30.json");
    validate("vsb30_365kg.json");
}

#[test]
fn vsb30_400kg_flies_inside_the_flight_record_and_keeps_its_figures() {
    let (model, f) = fly_file("vsb30.json");
    check_bodies(&model, &f);
    let got = figures(&f);
    check_record_bands("vsb30 400 kg", &got, (235.0, 255.0));
    check_pins("vsb30 400 kg", &got, PINS_400);
    println!("vsb30 400 kg: {:.2} s", f.seconds);
}

#[test]
fn vsb30_365kg_flies_inside_the_flight_record_and_keeps_its_figures() {
    let (model, f) = fly_file("vsb30_365kg.json");
    check_bodies(&model, &f);
    let got = figures(&f);
    check_record_bands("vsb30 365 kg", &got, (254.0, 270.0));
    check_pins("vsb30 365 kg", &got, PINS_365);
}

/// The sum of every body's graph evaluations of a flight.
fn evaluations(f: &Flight) -> u64 {
    f.summary["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["evaluations"].as_u64().unwrap())
        .sum()
}

/// `integrator.event_landing` `dense_output` (the state at each crossing from the dense output
/// the crossing was located on) against the default landing by a step: the figures move by
/// far less than the convergence bounds at rtol 1e-5 (apogee 1 m, impact points
/// 10 m; measured 0.3 mm and 2 mm). Its evaluations are printed, not compared: the saving
/// (no step again to each crossing, some 70 of ~32 000) is smaller than the difference the
/// landing's round-off makes to the steps of every phase after the first crossing (after a
/// round-off change of the models: 32 103 with the dense output against 32 056 by steps);
/// tests/events.rs shows the saving on flights that end at their crossing.
#[test]
fn vsb30_dense_output_landing_stays_within_the_convergence_bounds() {
    let mut model = load("vsb30.json");
    absolute_eng_files(&mut model);
    let step = fly(&model, "vsb30-landing-step");
    model["integrator"]["event_landing"] = "dense_output".into();
    let dense = fly(&model, "vsb30-landing-dense");
    check_bodies(&model, &dense);
    let (a, b) = (figures(&step), figures(&dense));
    let apogee = figure(&b, "payload.apogee_m") - figure(&a, "payload.apogee_m");
    println!("dense-output landing: apogee {apogee:e} m from the step landing");
    assert!(apogee.abs() < 1.0, "apogee moved by {apogee} m");
    // Metres per degree of latitude near the launch site, and of longitude at its latitude
    // (Alcantara, 2.3 deg S): within 1 % of the local radii of curvature, plenty for a
    // 10 m bound.
    let m_per_deg = 6.378e6_f64.to_radians();
    for body in ["s31_spent", "yoyo_1", "yoyo_2", "s30_spent", "payload"] {
        let lat = |f: &[(String, f64)]| figure(f, &format!("{body}.impact_latitude_deg"));
        let lon = |f: &[(String, f64)]| figure(f, &format!("{body}.impact_longitude_deg"));
        let north = (lat(&b) - lat(&a)) * m_per_deg;
        let east = (lon(&b) - lon(&a)) * m_per_deg * lat(&a).to_radians().cos();
        let moved = north.hypot(east);
        println!("dense-output landing: {body} impact point {moved:.4} m from the step landing");
        assert!(moved < 10.0, "{body}: impact point moved by {moved} m");
    }
    let (ea, eb) = (evaluations(&step), evaluations(&dense));
    println!("evaluations: step landing {ea}, dense-output landing {eb}");
}

/// The roll rate (deg/s) against time of the stack and then the upper stack (to the yo-yo
/// release) of `flight`.
fn roll_history(f: &Flight) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for body in ["stack", "upper"] {
        let t = f.table(body);
        let (kt, kp) = (
            col(t, "sim.time"),
            col(t, "out.rate_inertial_body_deg_s[0]"),
        );
        out.extend(t.rows.iter().map(|r| (r[kt], r[kp])));
    }
    out
}

fn roll_plot(
    path: &Path,
    series: &[(&str, Vec<(f64, f64)>)],
) -> Result<(), Box<dyn std::error::Error>> {
    let t_end = series[0].1.last().unwrap().0;
    let p_max = series
        .iter()
        .flat_map(|s| s.1.iter().map(|p| p.1))
        .fold(0.0_f64, f64::max);
    let root = SVGBackend::new(path, (960, 540)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "VSB-30 (estimated model): roll rate for the three variable-mass moments",
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..t_end, 0f64..p_max * 1.1)?;
    chart
        .configure_mesh()
        .x_desc("time (s): S31 burn 0-13, coast, S30 burn 22-43.5, yo-yo release at the end")
        .y_desc("roll rate p (deg/s)")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    let colours = [RED, BLUE, BLACK];
    for ((label, points), colour) in series.iter().zip(colours) {
        chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
            .label(*label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

#[test]
fn vsb30_roll_rate_for_the_three_variable_mass_moments() {
    let mut base = load("vsb30.json");
    absolute_eng_files(&mut base);
    // only the stack and the upper stack: the variable-mass moments act while a motor burns
    let bodies = base["bodies"].as_object_mut().unwrap();
    bodies.retain(|k, _| k == "stack" || k == "upper");
    base["output"]["interval"] = Value::from(0.1);
    let mut series = Vec::new();
    let mut at_burnout = Vec::new();
    for variant in ["none", "inertia_rate_only", "full"] {
        let mut model = base.clone();
        for body in ["stack", "upper"] {
            model["bodies"][body]["models"]["motion"]["params"]["variable_mass_moments"] =
                Value::from(variant);
        }
        let f = fly(&model, &format!("vsb30-roll-{variant}"));
        let upper = f.table("upper");
        let t30 = f.event("upper", "phase:s30_burn");
        let t31 = f.event("stack", "phase:s31_burn");
        let p30 = value(upper, row_at(upper, t30), "out.rate_inertial_body_deg_s[0]");
        let stack = f.table("stack");
        let p31 = value(stack, row_at(stack, t31), "out.rate_inertial_body_deg_s[0]");
        println!(
            "{variant:>18}: roll at S31 burnout {p31:.3} deg/s, at S30 burnout {p30:.3} deg/s"
        );
        at_burnout.push((variant, p31, p30));
        series.push((variant, roll_history(&f)));
    }
    // data and plot
    let dir = workspace_root().join("target").join("vsb30-roll");
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = String::from("time_s,p_none_deg_s,p_inertia_rate_only_deg_s,p_full_deg_s\n");
    let n = series.iter().map(|s| s.1.len()).min().unwrap();
    for i in 0..n {
        let t = series[0].1[i].0;
        // same output grid and events in the three flights (the event times do not depend on
        // the roll): the rows line up
        assert!(series.iter().all(|s| (s.1[i].0 - t).abs() < 1e-9));
        csv.push_str(&format!(
            "{t},{},{},{}\n",
            series[0].1[i].1, series[1].1[i].1, series[2].1[i].1
        ));
    }
    std::fs::write(dir.join("roll_rate.csv"), csv).unwrap();
    let labelled: Vec<(&str, Vec<(f64, f64)>)> = series
        .iter()
        .map(|(v, s)| {
            let label = match *v {
                "none" => "none (ROSI: no variable-mass moment)",
                "inertia_rate_only" => "inertia_rate_only (the paper's RTS: -Idot w)",
                _ => "full (-Idot w and jet damping)",
            };
            (label, s.clone())
        })
        .collect();
    roll_plot(&dir.join("roll_rate.svg"), &labelled).unwrap();
    println!("roll-rate comparison written to {}", dir.display());
    // The physics: -Idot w spins up (Idot < 0 in a burn), the exhaust's angular-momentum flux
    // takes part of that back (its factor 1 - R_e^2/(2 k^2) > 0 for these motors), so at S30
    // burnout none < full < inertia_rate_only; the gaps exceed 1 % of the rate (they are 3.6 %
    // and 3.4 % in this model: below 1 % the switch or the physics broke).
    let (p_none, p_iro, p_full) = (at_burnout[0].2, at_burnout[1].2, at_burnout[2].2);
    assert!(
        p_none * 1.01 < p_full && p_full * 1.01 < p_iro,
        "roll at S30 burnout: none {p_none}, full {p_full}, inertia_rate_only {p_iro}"
    );
    let got: Vec<(String, f64)> = at_burnout
        .iter()
        .flat_map(|(v, p31, p30)| {
            [
                (format!("{v}.s31_burnout_roll_deg_s"), *p31),
                (format!("{v}.s30_burnout_roll_deg_s"), *p30),
            ]
        })
        .collect();
    check_pins("vsb30 roll variants", &got, PINS_ROLL);
}

/// Regression values (this code, rtol 1e-5), `vsb30.json`.
const PINS_400: &[(&str, f64)] = &[
    ("s31_burnout.altitude_m", 4.13063420229845e3),
    ("s31_burnout.speed_m_s", 4.8704720051418343e2),
    ("s31_burnout.flight_path_deg", 8.534576892741497e1),
    ("s31_burnout.roll_deg_s", 2.4468103702218292e2),
    ("rail_exit.time_s", 1.1136301737491547e0),
    ("rail_exit.speed_m_s", 5.753135169556625e1),
    ("s30_burnout.time_s", 4.35e1),
    ("s30_burnout.altitude_m", 3.1354531872794567e4),
    ("s30_burnout.speed_m_s", 2.0367390059488903e3),
    ("s30_burnout.flight_path_deg", 8.260545562656561e1),
    ("s30_burnout.roll_deg_s", 6.763591490740661e2),
    ("despin.roll_before_deg_s", 6.953544942579385e2),
    ("despin.roll_after_deg_s", -3.7617915731673964e-5),
    ("payload.apogee_time_s", 2.5950896130927134e2),
    ("payload.apogee_m", 2.4601476189785e5),
    ("payload.time_above_100km_s", 3.569796847874727e2),
    ("s31_spent.impact_time_s", 8.85095185434576e1),
    ("s31_spent.impact_latitude_deg", 6.790405570103859e1),
    ("s31_spent.impact_longitude_deg", 2.110667623697135e1),
    ("s31_spent.impact_range_m", 1.2269455369095135e3),
    ("yoyo_1.impact_time_s", 6.048650817305735e2),
    ("yoyo_1.impact_latitude_deg", 6.888220634720616e1),
    ("yoyo_1.impact_longitude_deg", 2.058414096276182e1),
    ("yoyo_1.impact_range_m", 1.1240474568725974e5),
    ("yoyo_2.impact_time_s", 6.047632734504348e2),
    ("yoyo_2.impact_latitude_deg", 6.893210329152755e1),
    ("yoyo_2.impact_longitude_deg", 2.1525509239270495e1),
    ("yoyo_2.impact_range_m", 1.171643273794235e5),
    ("s30_spent.impact_time_s", 6.816108296203078e2),
    ("s30_spent.impact_latitude_deg", 6.890343070640442e1),
    ("s30_spent.impact_longitude_deg", 2.105377222108118e1),
    ("s30_spent.impact_range_m", 1.1271952596354352e5),
    ("payload.impact_time_s", 1.1964722825508254e3),
    ("payload.impact_latitude_deg", 6.890164116772908e1),
    ("payload.impact_longitude_deg", 2.105346713742857e1),
    ("payload.impact_range_m", 1.1252019021881926e5),
];

/// Regression values (this code, rtol 1e-5), `vsb30_365kg.json`.
const PINS_365: &[(&str, f64)] = &[
    ("s31_burnout.altitude_m", 4.193860016942683e3),
    ("s31_burnout.speed_m_s", 4.9532007647220337e2),
    ("s31_burnout.flight_path_deg", 8.537439969674105e1),
    ("s31_burnout.roll_deg_s", 2.4884733721232698e2),
    ("rail_exit.time_s", 1.105578338841617e0),
    ("rail_exit.speed_m_s", 5.799639965419533e1),
    ("s30_burnout.time_s", 4.35e1),
    ("s30_burnout.altitude_m", 3.2186610323577257e4),
    ("s30_burnout.speed_m_s", 2.111201569767847e3),
    ("s30_burnout.flight_path_deg", 8.272338269302855e1),
    ("s30_burnout.roll_deg_s", 6.952361458418433e2),
    ("despin.roll_before_deg_s", 7.157945094569121e2),
    ("despin.roll_after_deg_s", 1.5101464463312626e-6),
    ("payload.apogee_time_s", 2.684195382007398e2),
    ("payload.apogee_m", 2.638452436566041e5),
    ("payload.time_above_100km_s", 3.790064235629989e2),
    ("s31_spent.impact_time_s", 8.9247155182569e1),
    ("s31_spent.impact_latitude_deg", 6.790416106965374e1),
    ("s31_spent.impact_longitude_deg", 2.110667288844473e1),
    ("s31_spent.impact_range_m", 1.2386985586678893e3),
    ("yoyo_1.impact_time_s", 6.212351537730535e2),
    ("yoyo_1.impact_latitude_deg", 6.909823193486781e1),
    ("yoyo_1.impact_longitude_deg", 2.071614522415756e1),
    ("yoyo_1.impact_range_m", 1.3537562048685589e5),
    ("yoyo_2.impact_time_s", 6.2315608510187e2),
    ("yoyo_2.impact_latitude_deg", 6.883220327851178e1),
    ("yoyo_2.impact_longitude_deg", 2.137910409760176e1),
    ("yoyo_2.impact_range_m", 1.0535028727898897e5),
    ("s30_spent.impact_time_s", 6.990233059489456e2),
    ("s30_spent.impact_latitude_deg", 6.896141939218542e1),
    ("s30_spent.impact_longitude_deg", 2.10482961132189e1),
    ("s30_spent.impact_range_m", 1.191911856351187e5),
    ("payload.impact_time_s", 1.2240850039386694e3),
    ("payload.impact_latitude_deg", 6.89590143065666e1),
    ("payload.impact_longitude_deg", 2.1047914468403782e1),
    ("payload.impact_range_m", 1.18923277201088e5),
];

/// Regression values (this code, rtol 1e-5): roll rate at the burnouts per variant.
const PINS_ROLL: &[(&str, f64)] = &[
    ("none.s31_burnout_roll_deg_s", 2.4466257946498635e2),
    ("none.s30_burnout_roll_deg_s", 6.528813410896624e2),
    (
        "inertia_rate_only.s31_burnout_roll_deg_s",
        2.4469451048835217e2,
    ),
    (
        "inertia_rate_only.s30_burnout_roll_deg_s",
        6.991212714287059e2,
    ),
    ("full.s31_burnout_roll_deg_s", 2.4468103702218292e2),
    ("full.s30_burnout_roll_deg_s", 6.763591490740661e2),
];
