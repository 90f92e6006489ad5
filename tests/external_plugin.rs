//! Plugins built outside the workspace: a crate that only depends on rts-plugin-api (by path)
//! is built with its own `cargo build` and loaded by the already-built host from a fresh
//! plugin folder; and a plugin built against another rts-plugin-api version is refused at
//! load time with a one-line message.
//!
//! Both crates are built in `<workspace>/target/external-plugins` (the workspace's own target
//! folder is locked while its tests run), so abi_stable is compiled there once and reused.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::time::Instant;

use rts_tests::{expect_exit, fixture, read_summary, run_rts, workspace_root, Table, TempDir};

/// One external build at a time: they share a target folder, and the CI machine has two
/// cores.
static BUILD: Mutex<()> = Mutex::new(());

/// The source of a plugin library with one kind, `linear_growth`: y' = rate.
const LINEAR_GROWTH_RS: &str = r##"//! An rts plugin built outside the workspace: kind `linear_growth`, dy/dt = rate.

use rts_plugin_api::{
    CreateContext, Declarer, Io, KindInfo, Library, Model, ModelError, ParamDoc, State,
};

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    rate: f64,
    #[serde(default)]
    initial: f64,
}

struct LinearGrowth {
    y: State,
    rate: f64,
}

fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
    let p: Params = ctx.params()?;
    let y = d
        .port("y", 1, "1", "none", "a quantity growing at a constant rate")
        .state(&[p.initial], 1e-9);
    Ok(Box::new(LinearGrowth { y, rate: p.rate }))
}

impl Model for LinearGrowth {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        io.set_derivative_scalar(self.y, self.rate);
        Ok(())
    }
}

pub static LIBRARY: Library = Library {
    name: env!("CARGO_CRATE_NAME"),
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[KindInfo {
        name: "linear_growth",
        doc: "A state y growing at a constant rate: dy/dt = rate.",
        params: &[
            ParamDoc { name: "rate", unit: "1/s", doc: "growth rate (required)" },
            ParamDoc { name: "initial", unit: "1", doc: "initial y (default 0)" },
        ],
        example_params: r#"{"rate": 1.0}"#,
        create,
    }],
};

rts_plugin_api::export_library!(LIBRARY);
"##;

/// The lines of section `[section]` of the workspace's Cargo.toml as (key, value) pairs.
fn workspace_section(section: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(workspace_root().join("Cargo.toml")).unwrap();
    let header = format!("[{section}]");
    text.lines()
        .skip_while(|l| l.trim() != header)
        .skip(1)
        .take_while(|l| !l.trim_start().starts_with('['))
        .filter_map(|l| l.split_once('='))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect()
}

/// The value of `key` in `[section]` of the workspace's Cargo.toml (TOML text).
fn workspace_value(section: &str, key: &str) -> String {
    workspace_section(section)
        .into_iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v)
        .unwrap_or_else(|| panic!("no `{key}` in [{section}] of the workspace Cargo.toml"))
}

/// Write a detached cdylib crate `package` (library `lib_name`) with the `linear_growth`
/// source into `dir`, depending on the rts-plugin-api at `api_dir`.
fn write_plugin_crate(dir: &Path, package: &str, lib_name: &str, api_dir: &Path) {
    let manifest = format!(
        r#"[package]
name = "{package}"
version = "0.3.0"
edition = {edition}
publish = false

[lib]
name = "{lib_name}"
crate-type = ["cdylib"]

[dependencies]
rts-plugin-api = {{ path = "{api}" }}
abi_stable = {abi_stable}
serde = {serde}

[profile.dev]
debug = false

# Not a member of the rts workspace.
[workspace]
"#,
        edition = workspace_value("workspace.package", "edition"),
        api = api_dir.display(),
        abi_stable = workspace_value("workspace.dependencies", "abi_stable"),
        serde = workspace_value("workspace.dependencies", "serde"),
    );
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(dir.join("Cargo.toml"), manifest).unwrap();
    std::fs::write(dir.join("src/lib.rs"), LINEAR_GROWTH_RS).unwrap();
    // The workspace's lock file, so that the same dependency versions are used (and no
    // registry index is needed).
    std::fs::copy(workspace_root().join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
}

/// Build the crate in `dir` in the external target folder; returns the built library.
fn cargo_build(dir: &Path, lib_name: &str) -> PathBuf {
    let _guard = BUILD.lock().unwrap_or_else(|e| e.into_inner());
    let target = workspace_root().join("target").join("external-plugins");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let started = Instant::now();
    let out = Command::new(cargo)
        .arg("build")
        .arg("--offline")
        .arg("--manifest-path")
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .env("CARGO_INCREMENTAL", "0")
        .output()
        .unwrap();
    eprintln!(
        "cargo build of {} took {:.1} s",
        dir.display(),
        started.elapsed().as_secs_f64()
    );
    assert!(
        out.status.success(),
        "cargo build of {} failed:\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let lib = target.join("debug").join(format!(
        "{}{lib_name}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    assert!(lib.is_file(), "{} was not built", lib.display());
    lib
}

/// A fresh plugin folder holding only `lib`.
fn plugin_dir_with(lib: &Path) -> (TempDir, PathBuf) {
    let dir = TempDir::new("external-plugin-dir");
    let dest = dir.path().join(lib.file_name().unwrap());
    std::fs::copy(lib, &dest).unwrap();
    (dir, dest)
}

/// Copy the files of folder `from` into `to`, recursively, leaving out `target`.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let path = entry.path();
        if entry.file_type().unwrap().is_dir() {
            if entry.file_name() != "target" {
                copy_tree(&path, &to.join(entry.file_name()));
            }
        } else {
            std::fs::copy(&path, to.join(entry.file_name())).unwrap();
        }
    }
}

/// The manifest of rts-plugin-api made standalone at `version`: every `.workspace = true`
/// replaced by the workspace's value, the workspace lints dropped, and a `[workspace]` table
/// that detaches it.
fn standalone_manifest(manifest: &str, version: &str) -> String {
    let mut out = String::new();
    let mut section = String::new();
    for line in manifest.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with('[') {
            section = trimmed.trim_matches(['[', ']']).to_string();
            if section == "lints" {
                continue;
            }
        } else if section == "lints" {
            continue;
        } else if let Some(key) = trimmed.strip_suffix(".workspace = true") {
            let value = match section.as_str() {
                "package" if key == "version" => format!("\"{version}\""),
                "package" => workspace_value("workspace.package", key),
                s if s.ends_with("dependencies") => workspace_value("workspace.dependencies", key),
                s => panic!("`{key}.workspace = true` in unexpected section [{s}]"),
            };
            out.push_str(&format!("{key} = {value}\n"));
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    assert!(!out.contains("workspace"), "still inherits:\n{out}");
    out.push_str("\n# Not a member of the rts workspace.\n[workspace]\n");
    out
}

#[test]
fn plugin_built_outside_the_workspace_is_loaded_from_a_plugin_dir() {
    let src = TempDir::new("external-linear-growth");
    let api = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("plugin-api")
        .canonicalize()
        .unwrap();
    write_plugin_crate(src.path(), "rts-linear-growth", "rts_linear_growth", &api);
    let lib = cargo_build(src.path(), "rts_linear_growth");
    let (plugins, installed) = plugin_dir_with(&lib);

    let out_dir = TempDir::new("external-run");
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugins.path().as_os_str(),
        "run".as_ref(),
        fixture("external_linear_growth.json").as_os_str(),
        "-o".as_ref(),
        out_dir.path().as_os_str(),
    ]);
    expect_exit(&out, 0);

    // y = 1 + 0.5 t, written every 0.5 s for 2 s.
    let csv = Table::read(&out_dir.path().join("vehicle.csv"));
    let (kt, ky) = (
        csv.column("sim.time [s]").unwrap(),
        csv.column("lin.y [1]").unwrap(),
    );
    let rows: Vec<(f64, f64)> = csv.rows.iter().map(|r| (r[kt], r[ky])).collect();
    assert_eq!(rows.len(), 5, "{rows:?}");
    for (k, (t, y)) in rows.iter().enumerate() {
        assert!((t - 0.5 * k as f64).abs() < 1e-12, "{rows:?}");
        assert!((y - (1.0 + 0.5 * t)).abs() < 1e-12, "y({t}) = {y}");
    }

    let summary = read_summary(out_dir.path());
    let libs = &summary["provenance"]["libraries"];
    assert_eq!(libs.as_array().unwrap().len(), 1, "{libs}");
    assert_eq!(libs[0]["library"], "rts_linear_growth");
    assert_eq!(libs[0]["version"], "0.3.0");
    assert_eq!(libs[0]["plugin_api_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(
        libs[0]["path"].as_str().unwrap(),
        installed.display().to_string()
    );
}

#[test]
fn plugin_built_against_another_plugin_api_version_is_refused() {
    let src = TempDir::new("external-old-api");
    let api_src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("plugin-api");
    let api = src.path().join("plugin-api");
    copy_tree(&api_src, &api);
    let manifest = std::fs::read_to_string(api.join("Cargo.toml")).unwrap();
    std::fs::write(
        api.join("Cargo.toml"),
        standalone_manifest(&manifest, "0.0.1"),
    )
    .unwrap();
    let plugin = src.path().join("plugin");
    write_plugin_crate(&plugin, "rts-old-api-plugin", "rts_old_api_plugin", &api);
    let lib = cargo_build(&plugin, "rts_old_api_plugin");
    let (plugins, installed) = plugin_dir_with(&lib);

    let out_dir = TempDir::new("external-old-api-run");
    let out = run_rts([
        "--plugin-dir".as_ref(),
        plugins.path().as_os_str(),
        "run".as_ref(),
        fixture("external_old_api.json").as_os_str(),
        "-o".as_ref(),
        out_dir.path().as_os_str(),
    ]);
    let error = expect_exit(&out, 4);
    let host = env!("CARGO_PKG_VERSION");
    assert_eq!(
        error,
        format!(
            "plugin library {} was built against rts-plugin-api 0.0.1, but this host uses \
             {host}: rebuild the plugin against rts-plugin-api {host}",
            installed.display()
        )
    );
    assert!(!out_dir.path().join("vehicle.csv").exists());
}
