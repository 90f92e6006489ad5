//! Helpers shared by the bench binaries.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use rts_host::loader::library_file_name;

/// `target/<profile>`: the parent of the folder of this executable (`target/<profile>/deps`),
/// where `cargo build` puts the plugin libraries; an error naming the missing file unless
/// the library `probe` is there.
pub fn plugin_dir(probe: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe().context("the bench executable has no path")?;
    let mut dir = exe
        .parent()
        .context("the bench executable is in no folder")?
        .to_path_buf();
    if dir.file_name().is_some_and(|n| n == "deps") {
        if let Some(p) = dir.parent() {
            dir = p.to_path_buf();
        }
    }
    let probe = dir.join(library_file_name(probe));
    if !probe.is_file() {
        bail!(
            "{} is missing: build the plugin libraries first (cargo build --release --workspace)",
            probe.display()
        );
    }
    Ok(dir)
}
