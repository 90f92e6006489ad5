//! What the propulsion kinds share: the ignition clock, time tables read from parameters, and
//! small vector helpers.
//!
//! # The clock
//! Every kind of this library runs on the time since it was **first enabled**: its
//! `initialise` (which the host calls once, in the first phase in which the instance is
//! enabled) records the host time `t0` from the input `time`, and the tables are evaluated at
//! `tau = time - t0`. A flight model ignites a motor by enabling it in a phase; nothing tests
//! `t > t_ign` inside `derivatives`. Disabling and re-enabling the instance does not restart
//! the clock.

use rts_plugin_api::{Declarer, Input, ModelError, Output};
use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::Value;

use crate::table::{AfterEnd, Table, TableError, VectorTable};

/// The ignition clock of an instance (see the module documentation).
#[derive(Clone, Copy, Debug, Default)]
pub struct Clock {
    start: Option<f64>,
}

impl Clock {
    /// Declare the `time` input the clock reads (host variable `sim.time`).
    pub fn declare(d: &mut Declarer) -> Input {
        d.port(
            "time",
            1,
            "s",
            "none",
            "simulation time (host sim.time), s; the clock starts at its value when the \
             instance is first enabled",
        )
        .input()
    }

    /// Start the clock at `t` (in `initialise`).
    pub fn start(&mut self, t: f64) {
        self.start = Some(t);
    }

    /// The start time, if started.
    pub fn start_time(&self) -> Option<f64> {
        self.start
    }

    /// Host time of the first of `points` (s since the start, sorted) after host time `t`
    /// (s): `+inf` after the last or before the start. Compared in host time, so that a step
    /// landing on a point moves on to the next.
    pub fn next_point(&self, points: &[f64], t: f64) -> f64 {
        let Some(t0) = self.start else {
            return f64::INFINITY;
        };
        let k = points.partition_point(|&c| t0 + c <= t);
        points.get(k).map_or(f64::INFINITY, |&c| t0 + c)
    }

    /// Time since the start, s (allocation-free; the error path allocates its message).
    pub fn elapsed(&self, kind: &'static str, t: f64) -> Result<f64, ModelError> {
        match self.start {
            Some(t0) => Ok(t - t0),
            None => Err(ModelError::model(format!(
                "{kind}: derivatives called before initialise (the ignition time is unknown)"
            ))),
        }
    }
}

/// Declare the breakpoint output `next_breakpoint`: the host time of the next point of the
/// model's `tables` (their corners), s, `+inf` after the last.
pub fn declare_breakpoint(d: &mut Declarer, tables: &str) -> Output {
    d.port(
        "next_breakpoint",
        1,
        "s",
        "none",
        &format!(
            "host time of the next point of the {tables} after now (corners of the curve), s; \
             +inf after the last: a breakpoint, the integrator ends steps there"
        ),
    )
    .breakpoint()
}

/// The sorted, distinct abscissae of several tables (their corners).
pub fn corners<'a>(abscissae: impl IntoIterator<Item = &'a [f64]>) -> Vec<f64> {
    let mut all: Vec<f64> = abscissae.into_iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    all.dedup();
    all
}

/// The domain error of a table evaluated before the clock's start.
pub fn before_start(kind: &'static str) -> ModelError {
    ModelError::domain(format!(
        "{kind}: evaluated at a time before the instance was first enabled (negative time since \
         ignition)"
    ))
}

/// Read a table against time as a flight model writes it, `{"time": [...], "<key>": [...]}`
/// (exactly these two keys), from the value of parameter `param`; errors name `param.<key>`.
pub fn table_columns<T: DeserializeOwned>(
    param: &str,
    key: &str,
    value: &Value,
) -> Result<(Vec<f64>, Vec<T>), ModelError> {
    let Value::Object(map) = value else {
        return Err(ModelError::parameter(format!(
            "parameter `{param}` must be an object {{\"time\": [...], \"{key}\": [...]}}, \
             got {value}"
        )));
    };
    if let Some(other) = map.keys().find(|k| *k != "time" && *k != key) {
        return Err(ModelError::parameter(format!(
            "parameter `{param}`: unknown key `{other}` (it takes `time` and `{key}`)"
        )));
    }
    fn column<C: DeserializeOwned>(
        param: &str,
        map: &serde_json::Map<String, Value>,
        name: &str,
    ) -> Result<Vec<C>, ModelError> {
        let v = map.get(name).ok_or_else(|| {
            ModelError::parameter(format!("parameter `{param}`: missing key `{name}`"))
        })?;
        Vec::<C>::deserialize(v)
            .map_err(|e| ModelError::parameter(format!("parameter `{param}.{name}`: {e}")))
    }
    let time: Vec<f64> = column(param, map, "time")?;
    let values: Vec<T> = column(param, map, key)?;
    Ok((time, values))
}

fn table_error(param: &str, e: TableError) -> ModelError {
    ModelError::parameter(format!("parameter `{param}`: {e}"))
}

fn check_starts_at_zero(param: &str, time: &[f64]) -> Result<(), ModelError> {
    match time.first() {
        Some(&t) if t.eq(&0.0) => Ok(()),
        Some(&t) => Err(ModelError::parameter(format!(
            "parameter `{param}`: the times are since ignition and must start at 0 s, got {t} s \
             (add a point at 0)"
        ))),
        None => Err(ModelError::parameter(format!(
            "parameter `{param}`: the table is empty"
        ))),
    }
}

/// A scalar table against the time since ignition from parameter `param` with value key `key`:
/// starts at 0 s, strictly increasing, values >= 0 if `non_negative`.
pub fn time_table(
    param: &str,
    key: &str,
    value: &Value,
    after_end: AfterEnd,
    non_negative: bool,
) -> Result<Table, ModelError> {
    let (time, values) = table_columns(param, key, value)?;
    scalar_time_table(param, time, values, after_end, non_negative)
}

/// As [`time_table`] from separate columns.
pub fn scalar_time_table(
    param: &str,
    time: Vec<f64>,
    values: Vec<f64>,
    after_end: AfterEnd,
    non_negative: bool,
) -> Result<Table, ModelError> {
    check_starts_at_zero(param, &time)?;
    let table = Table::new(time, values, after_end).map_err(|e| table_error(param, e))?;
    if non_negative {
        if let Some(k) = table.y().iter().position(|&v| v < 0.0) {
            return Err(ModelError::parameter(format!(
                "parameter `{param}`: value {k} is negative ({})",
                table.y()[k]
            )));
        }
    }
    Ok(table)
}

/// A 3-vector table against the time since ignition from parameter `param`, value key `key`.
pub fn vector_time_table(
    param: &str,
    key: &str,
    value: &Value,
    after_end: AfterEnd,
) -> Result<VectorTable, ModelError> {
    let (time, values) = table_columns(param, key, value)?;
    check_starts_at_zero(param, &time)?;
    VectorTable::new(time, values, after_end).map_err(|e| table_error(param, e))
}

/// Reject a non-finite parameter value.
pub fn finite(param: &str, v: f64, unit: &str) -> Result<f64, ModelError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ModelError::parameter(format!(
            "parameter `{param}` must be a finite number of {unit}, got {v}"
        )))
    }
}

/// Reject a negative or non-finite parameter value.
pub fn non_negative(param: &str, v: f64, unit: &str) -> Result<f64, ModelError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ModelError::parameter(format!(
            "parameter `{param}` must be a finite number >= 0 {unit}, got {v}"
        )))
    }
}

/// Reject a non-positive or non-finite parameter value.
pub fn positive(param: &str, v: f64, unit: &str) -> Result<f64, ModelError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ModelError::parameter(format!(
            "parameter `{param}` must be a finite number > 0 {unit}, got {v}"
        )))
    }
}

/// Cross product a x b.
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Dot product a . b.
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The "after the end" policy of the generic tables, from a parameter.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum AfterEndParam {
    /// Zero after the last point.
    Zero,
    /// The last value after the last point.
    Hold,
}

impl From<AfterEndParam> for AfterEnd {
    fn from(p: AfterEndParam) -> Self {
        match p {
            AfterEndParam::Zero => AfterEnd::Zero,
            AfterEndParam::Hold => AfterEnd::Hold,
        }
    }
}
