//! What a run writes: the CSV time history of the selected variables, with units in the
//! header, and the extrema of every column.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::config::ColumnNames;
use crate::error::{did_you_mean, RunError, WiringProblem};
use crate::wiring::{Body, SLOT_TIME};

/// The columns of a body's time history.
#[derive(Debug, Clone)]
pub struct Columns {
    /// Header of each column (time first).
    pub headers: Vec<String>,
    /// Qualified name of each column (`motion.position_ecef[0]`), shared with the reports'
    /// extrema.
    pub names: Vec<std::sync::Arc<str>>,
    /// Store index of each column.
    pub slots: Vec<usize>,
}

/// Whether `name` matches `pattern`, where `*` matches any run of characters.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let mut rest = name;
    for (k, part) in parts.iter().enumerate() {
        if k == 0 {
            match rest.strip_prefix(part) {
                Some(r) => rest = r,
                None => return false,
            }
        } else if k == parts.len() - 1 {
            return rest.ends_with(part);
        } else {
            match rest.find(part) {
                Some(i) => rest = &rest[i + part.len()..],
                None => return false,
            }
        }
    }
    true
}

/// Select the columns named by `patterns`, in pattern order then variable order.
pub fn select_columns(
    body: &Body,
    patterns: &[String],
    naming: ColumnNames,
) -> Result<Columns, Vec<WiringProblem>> {
    let mut problems = Vec::new();
    let mut chosen: Vec<usize> = Vec::new();
    for pattern in patterns {
        let before = chosen.len();
        for (k, v) in body.variables.iter().enumerate() {
            if v.slot != SLOT_TIME && glob_match(pattern, &v.name) && !chosen.contains(&k) {
                chosen.push(k);
            }
        }
        let matched_any = body.variables.iter().any(|v| glob_match(pattern, &v.name));
        if chosen.len() == before && !matched_any {
            problems.push(WiringProblem::UnknownVariable {
                context: "output.variables".to_string(),
                name: pattern.clone(),
                hint: did_you_mean(pattern, body.variables.iter().map(|v| v.name.as_str())),
            });
        }
    }
    let mut cols = Columns {
        headers: vec![match naming {
            ColumnNames::Qualified => "sim.time [s]".to_string(),
            ColumnNames::Port => "time".to_string(),
        }],
        names: vec!["sim.time".into()],
        slots: vec![SLOT_TIME],
    };
    for k in chosen {
        let v = &body.variables[k];
        for e in 0..v.size {
            let suffix = if v.size == 1 {
                String::new()
            } else {
                format!("[{e}]")
            };
            let header = match naming {
                ColumnNames::Qualified => format!("{}{suffix} [{}]", v.name, v.unit),
                ColumnNames::Port => format!("{}{suffix}", v.port),
            };
            if cols.headers.contains(&header) {
                problems.push(WiringProblem::UnknownVariable {
                    context: "output.column_names \"port\"".to_string(),
                    name: format!(
                        "{header} (two variables give this column name; use \"qualified\")"
                    ),
                    hint: String::new(),
                });
            }
            cols.headers.push(header);
            cols.names.push(format!("{}{suffix}", v.name).into());
            cols.slots.push(v.slot + e);
        }
    }
    if problems.is_empty() {
        Ok(cols)
    } else {
        Err(problems)
    }
}

/// A CSV time history being written (or, for a run without time history, only counted).
///
/// The header goes through the `csv` crate (quoting where a name needs it); the rows, numbers
/// only (shortest round-trip text from `ryu`, `NaN`, `inf`, `-inf`, none of which needs
/// quoting), are formatted straight into a reused line buffer: the same bytes as the `csv`
/// crate writes, without its per-field quoting scan.
pub struct CsvSink {
    path: PathBuf,
    writer: Option<BufWriter<File>>,
    slots: Vec<usize>,
    last_time: Option<f64>,
    line: Vec<u8>,
}

/// Size of the file buffer: a few hundred rows of a NESC case.
const FILE_BUFFER: usize = 1 << 16;

fn csv_error(path: &Path, e: impl std::fmt::Display) -> RunError {
    RunError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl CsvSink {
    /// Create `path` and write the header.
    pub fn create(path: &Path, columns: &Columns) -> Result<Self, RunError> {
        let file = File::create(path).map_err(|e| csv_error(path, e))?;
        let mut header = csv::Writer::from_writer(Vec::new());
        header
            .write_record(&columns.headers)
            .map_err(|e| csv_error(path, e))?;
        let header = header.into_inner().map_err(|e| csv_error(path, e))?;
        let mut writer = BufWriter::with_capacity(FILE_BUFFER, file);
        writer.write_all(&header).map_err(|e| csv_error(path, e))?;
        Ok(CsvSink {
            path: path.to_path_buf(),
            writer: Some(writer),
            slots: columns.slots.clone(),
            last_time: None,
            line: Vec::with_capacity(25 * columns.slots.len()),
        })
    }

    /// A sink that writes nothing (a run kept in memory: its summary only).
    pub fn discard() -> Self {
        CsvSink {
            path: PathBuf::new(),
            writer: None,
            slots: Vec::new(),
            last_time: None,
            line: Vec::new(),
        }
    }

    /// Time of the last row written.
    pub fn last_time(&self) -> Option<f64> {
        self.last_time
    }

    /// Write one row from the store.
    pub fn row(&mut self, store: &[f64]) -> Result<(), RunError> {
        self.last_time = Some(store[SLOT_TIME]);
        let Some(writer) = self.writer.as_mut() else {
            return Ok(());
        };
        let mut buf = ryu::Buffer::new();
        let line = &mut self.line;
        line.clear();
        for (k, &s) in self.slots.iter().enumerate() {
            if k > 0 {
                line.push(b',');
            }
            let v = store[s];
            let text = if v.is_finite() {
                buf.format_finite(v)
            } else if v.is_nan() {
                "NaN"
            } else if v > 0.0 {
                "inf"
            } else {
                "-inf"
            };
            line.extend_from_slice(text.as_bytes());
        }
        line.push(b'\n');
        writer.write_all(line).map_err(|e| csv_error(&self.path, e))
    }

    /// Flush everything written so far.
    pub fn flush(&mut self) -> Result<(), RunError> {
        match self.writer.as_mut() {
            Some(w) => w.flush().map_err(|e| csv_error(&self.path, e)),
            None => Ok(()),
        }
    }
}

/// Minimum and maximum of one column, with their times.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Extremum {
    /// Smallest value seen.
    pub min: f64,
    /// Time of the smallest value, s.
    pub t_min: f64,
    /// Largest value seen.
    pub max: f64,
    /// Time of the largest value, s.
    pub t_max: f64,
}

/// Extrema of every column over accepted steps, output rows and events.
pub struct Extrema {
    slots: Vec<usize>,
    /// Per column.
    pub values: Vec<Option<Extremum>>,
}

impl Extrema {
    /// Track the given columns.
    pub fn new(columns: &Columns) -> Self {
        Extrema {
            slots: columns.slots[1..].to_vec(),
            values: vec![None; columns.slots.len() - 1],
        }
    }

    /// Take the store's current values into account.
    pub fn update(&mut self, store: &[f64]) {
        let t = store[SLOT_TIME];
        for (e, &s) in self.values.iter_mut().zip(&self.slots) {
            let v = store[s];
            if !v.is_finite() {
                continue;
            }
            match e {
                None => {
                    *e = Some(Extremum {
                        min: v,
                        t_min: t,
                        max: v,
                        t_max: t,
                    })
                }
                Some(x) => {
                    if v < x.min {
                        x.min = v;
                        x.t_min = t;
                    }
                    if v > x.max {
                        x.max = v;
                        x.t_max = t;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glob_matches_prefix_suffix_and_middle() {
        assert!(glob_match("out.*", "out.altitude_m"));
        assert!(!glob_match("out.*", "aero.mach"));
        assert!(glob_match("*", "anything"));
        assert!(glob_match("*.mach", "aero.mach"));
        assert!(glob_match("a*c*e", "abcde"));
        assert!(!glob_match("a*c*e", "abcdf"));
        assert!(glob_match("exact", "exact"));
    }
}
