//! Shared helpers for the integration tests: where the built host, the plugin libraries, the
//! flight models and the shared reference data are, and how to run the host.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub mod nesc;
pub mod nesc17;

/// A registry of the model libraries linked statically into the test binary (environment,
/// mass, aerodynamics, dynamics, auxiliary, testkit), driven through the same buffers as the
/// dynamic ones.
pub fn linked_registry() -> rts_host::loader::Registry {
    let mut registry = rts_host::loader::Registry::new();
    for lib in [
        &rts_environment::LIBRARY,
        &rts_mass::LIBRARY,
        &rts_aerodynamics::LIBRARY,
        &rts_dynamics::LIBRARY,
        &rts_auxiliary::LIBRARY,
        &rts_testkit::LIBRARY,
    ] {
        registry.push(rts_host::loader::LoadedLibrary::linked(lib));
    }
    registry
}

/// The workspace root (the folder holding the top-level Cargo.toml).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent folder")
        .to_path_buf()
}

/// The folder holding the built `rts` executable and the plugin libraries: the parent of the
/// folder of the running test executable (`target/<profile>/deps/..`), or the folder of the
/// running binary of this package (`target/<profile>`, e.g. `nesc-report`).
pub fn build_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the running executable has a path");
    let dir = exe.parent().expect("the running executable is in a folder");
    if dir.file_name().is_some_and(|n| n == "deps") {
        dir.parent()
            .expect("test executables live in target/<profile>/deps")
            .to_path_buf()
    } else {
        dir.to_path_buf()
    }
}

/// The built host executable; panics with the command to build it when missing
/// (`cargo test` does not build the cdylib plugins or the binary of another package).
pub fn rts_binary() -> PathBuf {
    let p = build_dir().join(format!("rts{}", std::env::consts::EXE_SUFFIX));
    assert!(
        p.is_file(),
        "{} is missing: build the workspace first (cargo build --workspace)",
        p.display()
    );
    p
}

/// The folder the plugin libraries are built into.
pub fn plugin_dir() -> PathBuf {
    let dir = build_dir();
    let probe = dir.join(format!(
        "{}environment{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    assert!(
        probe.is_file(),
        "{} is missing: build the workspace first (cargo build --workspace)",
        probe.display()
    );
    dir
}

/// Run the built host with `args`, with no plugin path from the environment.
pub fn run_rts<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    Command::new(rts_binary())
        .args(args)
        .env_remove("RTS_PLUGIN_PATH")
        .output()
        .expect("the rts executable runs")
}

/// The shared folder beside the repository (`RTS_SHARED_DIR` overrides); panics naming the
/// path when it is missing, so that reference comparisons never pass by skipping.
pub fn shared_dir() -> PathBuf {
    let p = std::env::var_os("RTS_SHARED_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("..").join("shared"));
    assert!(
        p.join("reference").is_dir(),
        "reference data folder {} is missing (set RTS_SHARED_DIR to the shared folder)",
        p.join("reference").display()
    );
    p
}

/// A CSV file as a header and rows of numbers.
pub struct Table {
    /// Column names.
    pub headers: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Read a numeric CSV file (non-numeric cells read as NaN).
    pub fn read(path: &Path) -> Table {
        let mut reader = csv::Reader::from_path(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let headers = reader
            .headers()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .iter()
            .map(|h| h.trim().to_string())
            .collect();
        let rows = reader
            .records()
            .map(|r| {
                r.unwrap_or_else(|e| panic!("{}: {e}", path.display()))
                    .iter()
                    .map(|c| c.trim().parse::<f64>().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        Table { headers, rows }
    }

    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.headers.iter().position(|h| h == name)
    }
}

/// A flight-model fixture of the host tests (`tests/fixtures/<name>`).
pub fn fixture(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name);
    assert!(p.is_file(), "fixture {} is missing", p.display());
    p
}

/// The file of plugin library `name` in [`plugin_dir`]; panics with the command to build it
/// when missing.
pub fn plugin_library(name: &str) -> PathBuf {
    let p = build_dir().join(format!(
        "{}{name}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    assert!(
        p.is_file(),
        "{} is missing: build the workspace first (cargo build --workspace)",
        p.display()
    );
    p
}

/// A fresh, empty folder under the system's temporary folder, removed (with its content) when
/// dropped.
pub struct TempDir {
    path: PathBuf,
}

impl TempDir {
    /// A new folder whose name starts with `rts-<label>-`.
    pub fn new(label: &str) -> TempDir {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let path = std::env::temp_dir().join(format!(
            "rts-{label}-{}-{}-{nanos}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
        TempDir { path }
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// Standard error of a finished process, as text.
pub fn stderr_of(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Standard output of a finished process, as text.
pub fn stdout_of(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Check that the host exited with `code` and printed no panic message or backtrace, and
/// return its one `error: ` line (without the prefix) when the code is not 0.
pub fn expect_exit(out: &Output, code: i32) -> String {
    let stderr = stderr_of(out);
    assert_eq!(
        out.status.code(),
        Some(code),
        "expected exit code {code}; stderr:\n{stderr}\nstdout:\n{}",
        stdout_of(out)
    );
    for bad in [
        "panicked at",
        "stack backtrace",
        "RUST_BACKTRACE",
        "thread '",
    ] {
        assert!(!stderr.contains(bad), "stderr contains `{bad}`:\n{stderr}");
    }
    let errors: Vec<&str> = stderr
        .lines()
        .filter_map(|l| l.strip_prefix("error: "))
        .collect();
    if code == 0 {
        assert!(errors.is_empty(), "an error was printed:\n{stderr}");
        String::new()
    } else {
        assert_eq!(errors.len(), 1, "expected one error line:\n{stderr}");
        errors[0].to_string()
    }
}

/// The `summary.json` of a run into `dir`.
pub fn read_summary(dir: &Path) -> serde_json::Value {
    let p = dir.join("summary.json");
    let text =
        std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A flight model written into a fresh folder and flown by the built host.
pub struct Flown {
    /// The folder (removed when this is dropped).
    pub dir: TempDir,
    /// The run's output folder (`<dir>/out`).
    pub out: PathBuf,
    /// The host's one `error:` line (empty on success) and, on the lines after it, its whole
    /// standard error (wiring errors list their problems there).
    pub error: String,
}

impl Flown {
    /// The run's `summary.json`.
    pub fn summary(&self) -> serde_json::Value {
        read_summary(&self.out)
    }

    /// The time history of `body`.
    pub fn table(&self, body: &str) -> Table {
        Table::read(&self.out.join(format!("{body}.csv")))
    }
}

/// Write `model` into a fresh folder named after `label`, fly it with the built host (plugin
/// libraries from [`plugin_dir`], each short name in its `plugins` checked first) and check
/// that the host exits with `code` (see [`expect_exit`]).
pub fn fly_model(model: &serde_json::Value, label: &str, code: i32) -> Flown {
    for lib in model["plugins"].as_array().into_iter().flatten() {
        if let Some(name) = lib.as_str().filter(|n| !n.contains('/')) {
            plugin_library(name);
        }
    }
    let dir = TempDir::new(label);
    let path = dir.path().join("flight.json");
    let text = serde_json::to_string_pretty(model).expect("a JSON value serialises");
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let out = dir.path().join("out");
    let result = run_rts([
        "--plugin-dir".as_ref(),
        plugin_dir().as_os_str(),
        "run".as_ref(),
        path.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    let line = expect_exit(&result, code);
    let error = if code == 0 {
        line
    } else {
        format!("{line}\n{}", stderr_of(&result))
    };
    Flown { dir, out, error }
}

/// Every body's summary record and time history of a run folder.
pub struct Bodies {
    /// `summary.json`.
    pub summary: serde_json::Value,
    /// (body, its CSV), in the summary's order.
    pub tables: Vec<(String, Table)>,
}

impl Bodies {
    /// Read the summary of `out_dir` and the CSV of every body it names.
    pub fn read(out_dir: &Path) -> Bodies {
        let summary = read_summary(out_dir);
        let tables = summary["bodies"]
            .as_array()
            .expect("summary.json lists its bodies")
            .iter()
            .filter_map(|b| {
                let name = b["body"].as_str()?.to_string();
                let csv = PathBuf::from(b["csv"].as_str()?);
                Some((name, Table::read(&csv)))
            })
            .collect();
        Bodies { summary, tables }
    }

    /// The time history of `body`.
    pub fn table(&self, body: &str) -> &Table {
        &self
            .tables
            .iter()
            .find(|(n, _)| n == body)
            .unwrap_or_else(|| panic!("no body {body}"))
            .1
    }

    /// The summary record of `body`.
    pub fn body(&self, body: &str) -> &serde_json::Value {
        self.summary["bodies"]
            .as_array()
            .and_then(|bs| bs.iter().find(|b| b["body"] == body))
            .unwrap_or_else(|| panic!("no body {body} in the summary"))
    }

    /// Time of event `name` (`phase:<phase>`) of `body`, s.
    pub fn event(&self, body: &str, name: &str) -> f64 {
        self.body(body)["events"]
            .as_array()
            .and_then(|es| es.iter().find(|e| e["name"] == name))
            .and_then(|e| e["time"].as_f64())
            .unwrap_or_else(|| panic!("no event {name} in body {body}"))
    }
}

/// Column `name` (qualified, without the unit) of `t`.
pub fn col(t: &Table, name: &str) -> usize {
    t.headers
        .iter()
        .position(|h| h.split(" [").next() == Some(name))
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// The value of column `name` (without the unit) in row `row`.
pub fn value(t: &Table, row: usize, name: &str) -> f64 {
    t.rows[row][col(t, name)]
}

/// The last row at `time` (rows are also written at every event: the last is the state after
/// it); panics unless a row lies within 1e-9 s of it.
pub fn row_at(t: &Table, time: f64) -> usize {
    let k = col(t, "sim.time");
    let r = t
        .rows
        .iter()
        .rposition(|r| r[k] <= time + 1e-9)
        .unwrap_or_else(|| panic!("no row at or before {time}"));
    assert!(
        (t.rows[r][k] - time).abs() < 1e-9,
        "no row at the event time {time} (nearest {})",
        t.rows[r][k]
    );
    r
}

/// A flight-model fixture (`tests/fixtures/<name>`) as JSON, for a test to modify and fly.
pub fn load_fixture(name: &str) -> serde_json::Value {
    let path = fixture(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The event record `phase:<phase>` of the first body of a run's summary.
pub fn phase_event<'a>(summary: &'a serde_json::Value, phase: &str) -> &'a serde_json::Value {
    let name = format!("phase:{phase}");
    summary["bodies"][0]["events"]
        .as_array()
        .unwrap_or_else(|| panic!("no events in {summary}"))
        .iter()
        .find(|e| e["name"] == name.as_str())
        .unwrap_or_else(|| panic!("no event {name} in {summary}"))
}

/// The values of state `name` (`instance.port`) in an event record.
pub fn event_state(record: &serde_json::Value, name: &str) -> Vec<f64> {
    record["states"][name]
        .as_array()
        .unwrap_or_else(|| panic!("no state {name} in {record}"))
        .iter()
        .map(|v| {
            v.as_f64()
                .unwrap_or_else(|| panic!("state {name}: {v} is not a number"))
        })
        .collect()
}
