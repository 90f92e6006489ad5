//! Helpers for plugin crates' unit tests: create instances the way the host does, check that
//! every kind accepts its example parameters, and find the shared reference data.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::decl::PortRole;
use crate::error::ModelError;
use crate::instance::{Instance, StaticInstance};
use crate::model::{CreateContext, Library, Logger};

/// Create an instance of `kind` from `library` with `params`, as the host would (in body
/// `vehicle`, instance `x`, data files relative to the current folder, log messages dropped).
pub fn create(
    library: &Library,
    kind: &str,
    params: serde_json::Value,
) -> Result<StaticInstance, ModelError> {
    create_in(library, kind, params, Path::new("."))
}

/// As [`create`], with relative data-file paths resolving against `base_dir` (the folder a
/// flight-model file would be in).
pub fn create_in(
    library: &Library,
    kind: &str,
    params: serde_json::Value,
    base_dir: &Path,
) -> Result<StaticInstance, ModelError> {
    let ctx = CreateContext {
        kind,
        instance: "x",
        body: "vehicle",
        params: &params,
        base_dir,
        logger: Logger::new("x", Arc::new(|_, _, _| {})),
    };
    StaticInstance::create(library, &ctx)
}

/// Create every kind of `library` from its example parameters (what `rts plugins` does);
/// the error names the kind that failed.
pub fn check_examples(library: &Library) -> Result<(), String> {
    for kind in library.kinds {
        let params: serde_json::Value = serde_json::from_str(kind.example_params)
            .map_err(|e| format!("kind `{}`: example params are not JSON: {e}", kind.name))?;
        create(library, kind.name, params)
            .map_err(|e| format!("kind `{}`: example params rejected: {e}", kind.name))?;
    }
    Ok(())
}

/// (name, role, size, unit, frame, stage) of every declared port, for comparing a
/// declaration with a port contract.
pub fn port_signature(
    instance: &dyn Instance,
) -> Vec<(String, PortRole, u32, String, String, u32)> {
    instance
        .declaration()
        .ports
        .iter()
        .map(|p| {
            (
                p.name.clone(),
                p.role,
                p.size,
                p.unit.clone(),
                p.frame.clone(),
                p.stage,
            )
        })
        .collect()
}

/// As [`port_signature`], borrowing from the declaration, for comparison with a literal table
/// of `&str` tuples.
pub fn port_table(instance: &dyn Instance) -> Vec<(&str, PortRole, u32, &str, &str, u32)> {
    instance
        .declaration()
        .ports
        .iter()
        .map(|p| {
            (
                p.name.as_str(),
                p.role,
                p.size,
                p.unit.as_str(),
                p.frame.as_str(),
                p.stage,
            )
        })
        .collect()
}

/// Panic naming the first port that has no one-line doc.
pub fn assert_documented(instance: &dyn Instance) {
    for p in &instance.declaration().ports {
        assert!(!p.doc.is_empty(), "port `{}` has no doc", p.name);
    }
}

/// The shared folder holding `reference/`: `RTS_SHARED_DIR`, else `shared/` beside the first
/// ancestor of `manifest_dir` (pass `env!("CARGO_MANIFEST_DIR")`) that has one. Panics naming
/// where it looked when it is missing, so that a reference test never passes by skipping.
pub fn shared_dir(manifest_dir: &str) -> PathBuf {
    if let Some(dir) = std::env::var_os("RTS_SHARED_DIR") {
        let dir = PathBuf::from(dir);
        assert!(
            dir.join("reference").is_dir(),
            "RTS_SHARED_DIR={} has no reference/ folder",
            dir.display()
        );
        return dir;
    }
    let start = Path::new(manifest_dir);
    for ancestor in start.ancestors() {
        let candidate = ancestor.join("shared");
        if candidate.join("reference").is_dir() {
            return candidate;
        }
    }
    panic!(
        "reference data missing: no shared/reference beside any folder above {} \
         (set RTS_SHARED_DIR to the shared folder)",
        start.display()
    );
}
