//! `rts run --convergence`: fly the flight twice, the second time with the relative tolerance
//! and every absolute tolerance divided by 10, and report how much every summary figure moved.
//! The change bounds the integration error of each figure (for a convergent integration the
//! error of the nominal run is about the change, the refined run's about a tenth of it).
//! Scaling the relative tolerance alone would report "converged" for a run limited by its
//! absolute tolerances.

use serde::Serialize;

use crate::config::Method;
use crate::run::{Prepared, RunSummary};

/// Factor applied to every tolerance for the refined run.
pub const TIGHTENING: f64 = 0.1;

/// Tighten the integration of `prepared`: rtol and every absolute tolerance (declared
/// defaults and flight-model overrides alike) times [`TIGHTENING`]; a fixed-step rk4 run,
/// which has no tolerance, halves its step instead (its error falls about 16 times).
pub fn tighten(prepared: &mut Prepared) {
    let integrator = &mut prepared.flight.model.integrator;
    match integrator.method {
        Method::Dopri5 => {
            integrator.rtol = integrator.rtol.map(|r| r * TIGHTENING);
            for v in integrator.atol.values_mut() {
                *v *= TIGHTENING;
            }
        }
        Method::Rk4 => integrator.step = integrator.step.map(|h| h * 0.5),
    }
    for (body, _) in &mut prepared.bodies {
        for a in &mut body.atol {
            *a *= TIGHTENING;
        }
    }
}

/// One summary figure in both runs.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    /// `vehicle.final.motion.geocentric_radius[0]`, `vehicle.event.phase:burn.time`, ...
    pub name: String,
    /// Value of the nominal run.
    pub nominal: f64,
    /// Value of the refined run.
    pub refined: f64,
    /// |refined - nominal|.
    pub change: f64,
}

fn figures(s: &RunSummary) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for b in &s.bodies {
        out.push((format!("{}.final_time", b.body), b.final_time));
        for e in &b.events {
            out.push((format!("{}.event.{}.time", b.body, e.name), e.time));
        }
        for (name, values) in &b.final_states {
            for (k, v) in values.iter().enumerate() {
                out.push((format!("{}.final.{name}[{k}]", b.body), *v));
            }
        }
        for (name, e) in &b.extrema {
            out.push((format!("{}.max.{name}", b.body), e.max));
            out.push((format!("{}.min.{name}", b.body), e.min));
        }
    }
    out
}

/// Pair the figures of the two runs (a figure missing from one run is left out).
pub fn compare(nominal: &RunSummary, refined: &RunSummary) -> Vec<Figure> {
    let refined: std::collections::BTreeMap<String, f64> = figures(refined).into_iter().collect();
    figures(nominal)
        .into_iter()
        .filter_map(|(name, a)| {
            refined.get(&name).map(|&b| Figure {
                change: (b - a).abs(),
                nominal: a,
                refined: b,
                name,
            })
        })
        .collect()
}

/// The report as text: one line per figure.
pub fn text(figures: &[Figure]) -> String {
    let width = figures.iter().map(|f| f.name.len()).max().unwrap_or(0);
    let mut s = format!(
        "{:width$}  {:>24}  {:>24}  {:>10}\n",
        "figure", "nominal", "tolerances / 10", "change"
    );
    for f in figures {
        s.push_str(&format!(
            "{:width$}  {:>24}  {:>24}  {:>10.3e}\n",
            f.name, f.nominal, f.refined, f.change
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::Extremum;
    use crate::run::BodyReport;

    fn summary(final_time: f64, max: f64) -> RunSummary {
        let mut extrema = indexmap::IndexMap::new();
        extrema.insert(
            "out.altitude_m".into(),
            Extremum {
                min: 0.0,
                t_min: 0.0,
                max,
                t_max: 1.0,
            },
        );
        RunSummary {
            name: "t".into(),
            provenance: serde_json::Value::Null,
            bodies: vec![BodyReport {
                body: "vehicle".into(),
                status: "completed".into(),
                error: None,
                start_time: 0.0,
                events: Vec::new(),
                final_time,
                final_states: indexmap::IndexMap::new(),
                extrema,
                stats: Default::default(),
                evaluations: 0,
                csv: Some("x.csv".into()),
            }],
        }
    }

    #[test]
    fn figures_pair_by_name_and_report_the_change() {
        let f = compare(&summary(10.0, 100.0), &summary(10.0, 100.25));
        let max = f
            .iter()
            .find(|f| f.name == "vehicle.max.out.altitude_m")
            .unwrap();
        assert_eq!(
            (max.nominal, max.refined, max.change),
            (100.0, 100.25, 0.25)
        );
        let t = f.iter().find(|f| f.name == "vehicle.final_time").unwrap();
        assert_eq!(t.change, 0.0);
        assert!(text(&f).contains("vehicle.max.out.altitude_m"));
    }
}
