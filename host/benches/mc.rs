//! Monte Carlo campaign throughput: flights per second with 1 and 2 worker threads, and the
//! peak resident memory of the process, for a campaign of 100 000 runs of a small flight (the
//! drag-free shot of `tests/fixtures/mc_ballistic.json`: six_dof_quaternion over flat_earth,
//! about 20 integrator steps a run).
//!
//! ```sh
//! cargo build --release --workspace && cargo bench -p rts-host --bench mc
//! ```
//!
//! Each thread count runs in a child process of this bench (the same executable, with
//! `--mc-child`), so that its peak memory (`VmHWM` of /proc/self/status, at the end of the
//! campaign, statistics, KML and plots included) is its own. `RTS_MC_BENCH_RUNS` overrides the
//! number of runs. The campaign folders go to a temporary folder, removed afterwards.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rts_host::loader::PluginPath;
use rts_host::mc::campaign::{self, Campaign, Options, ProgressMode, Shard};

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Peak resident set size of this process, kB (VmHWM), if the system reports it.
fn peak_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
}

/// CPU time of this process (all threads, user + system), s: /proc/self/stat fields 14 and
/// 15, in USER_HZ = 100 ticks per second (fixed by the Linux ABI for /proc).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?;
    Some(ticks as f64 / 100.0)
}

/// Run one campaign in this process and print `threads runs seconds peak_kb`.
fn child(threads: usize, runs: u64, out: &Path) -> Result<()> {
    let model = workspace_root().join("tests/fixtures/mc_ballistic.json");
    let plugin_path = PluginPath::new(&[common::plugin_dir("testkit")?], None);
    let c = Campaign::load(&model, &plugin_path)?;
    let start = Instant::now();
    let o = campaign::run(
        &c,
        &Options {
            runs,
            seed: 1,
            threads,
            shard: Shard::WHOLE,
            out: out.to_path_buf(),
            progress: ProgressMode::Quiet,
        },
    )?;
    let seconds = start.elapsed().as_secs_f64();
    if o.failed != 0 {
        bail!("{} runs failed", o.failed);
    }
    println!(
        "{threads} {runs} {seconds} {} {}",
        peak_kb().unwrap_or(0),
        cpu_seconds().unwrap_or(f64::NAN)
    );
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--mc-child") {
        let threads: usize = args.get(i + 1).context("threads")?.parse()?;
        let runs: u64 = args.get(i + 2).context("runs")?.parse()?;
        let out = PathBuf::from(args.get(i + 3).context("folder")?);
        return child(threads, runs, &out);
    }
    let runs: u64 = match std::env::var("RTS_MC_BENCH_RUNS") {
        Ok(v) => v.parse().context("RTS_MC_BENCH_RUNS")?,
        Err(_) => 100_000,
    };
    let tmp = std::env::temp_dir().join(format!("rts-mc-bench-{}", std::process::id()));
    let exe = std::env::current_exe()?;
    println!("Monte Carlo campaign of {runs} runs of tests/fixtures/mc_ballistic.json");
    println!(
        "| threads | wall time (s) | flights/s | CPU time (s) | flights per CPU-s | peak memory (MB) |\n| --- | --- | --- | --- | --- | --- |"
    );
    let mut rates = Vec::new();
    for threads in [1usize, 2] {
        let out = tmp.join(format!("t{threads}"));
        let o = Command::new(&exe)
            .args(["--mc-child", &threads.to_string(), &runs.to_string()])
            .arg(&out)
            .output()?;
        if !o.status.success() {
            bail!(
                "child with {threads} threads failed: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let line = String::from_utf8_lossy(&o.stdout);
        let f: Vec<f64> = line
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        let [_, _, seconds, kb, cpu] = f[..] else {
            bail!("unexpected child output: {line}");
        };
        let rate = runs as f64 / seconds;
        rates.push(rate);
        println!(
            "| {threads} | {seconds:.2} | {rate:.0} | {cpu:.2} | {:.0} | {:.1} |",
            runs as f64 / cpu,
            kb / 1024.0
        );
    }
    // On a machine shared with other work the wall-time speed-up understates the scaling: the
    // flights per CPU-second show whether the threads contend.
    let same = std::fs::read(tmp.join("t1/runs.csv"))? == std::fs::read(tmp.join("t2/runs.csv"))?;
    println!(
        "speed-up with 2 threads: {:.2}; runs.csv bitwise identical: {same}",
        rates[1] / rates[0]
    );
    std::fs::remove_dir_all(&tmp).ok();
    if !same {
        bail!("the 1- and 2-thread campaigns differ");
    }
    Ok(())
}
