//! `cargo xtask bench`: how the cost of each computation grows with its size,
//! for the appendix "How the cost grows". The command times least squares for
//! 10² … 10⁶ Spinbot-like samples (batch SVD and the streaming QR of
//! [`rlbook::linalg::streaming`]), DMP training for 10 … 1000 basis functions
//! and 10³ … 10⁶ steps, ProMP fitting and conditioning for 10 … 10⁴
//! demonstrations, and the whole report on 10² … 10⁵ simulated samples
//! ([`workloads`]). Each size reports the median time of a few repetitions and
//! the peak heap above the baseline, counted by the binary's global allocator
//! ([`CountingAllocator`]); a time budget per sweep skips the sizes that would
//! not fit ([`harness`]). The measurements go to `bench/bench.json` ([`file`]),
//! committed with the machine and the date, because `cargo xtask report` must
//! stay quick and deterministic: its `bench` stage only reads that file
//! ([`read_report`]), fits the growth exponents and chooses the verdicts
//! ([`analyse`]), and draws the figures and tables ([`render`]) of the stages
//! the [`catalogue`] describes.

mod alloc;
mod analyse;
mod catalogue;
mod file;
mod harness;
mod render;
mod workloads;

pub use alloc::CountingAllocator;
pub use analyse::BenchReport;
pub use render::{figures, measurement_table, summary_table};

use anyhow::{Context, Result, bail, ensure};
use file::{BenchFile, Machine};
use harness::Bench;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The bench's default time budget, s: the whole run stays within a few
/// minutes on two cores.
pub const DEFAULT_BUDGET: f64 = 240.0;

/// Where `cargo xtask bench` writes and the report reads the measurements.
pub const BENCH_FILE: &str = "bench/bench.json";

/// The command that produces [`BENCH_FILE`] with optimizations.
pub const BENCH_COMMAND: &str = "cargo run --release -p xtask -- bench";

/// Options of `cargo xtask bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Where to write the measurements [default: bench/bench.json in the workspace].
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// Time budget of the whole run in seconds; sizes that would not fit are skipped.
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_BUDGET)]
    pub budget: f64,
    /// Run even though this binary is unoptimized, instead of re-running
    /// with `cargo run --release` (timings are then not representative).
    #[arg(long)]
    pub unoptimized: bool,
}

/// `cargo xtask bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    if cfg!(debug_assertions) && !args.unoptimized {
        return rerun_optimized(args);
    }
    ensure!(
        args.budget.is_finite() && args.budget > 0.0,
        "the budget must be a positive number of seconds, got {}",
        args.budget
    );
    if cfg!(debug_assertions) {
        eprintln!(
            "warning: this xtask is unoptimized (debug build): timings are far slower than \
             release and large sizes will be skipped; use `{BENCH_COMMAND}`"
        );
    }
    let start = Instant::now();
    let mut bench = Bench::new(args.budget);
    // Shares of the budget; the largest sizes of each sweep dominate, and
    // the whole report at 10⁵ samples takes the most.
    workloads::least_squares_sweep(&mut bench, 0.07)?;
    workloads::dmp_basis_sweep(&mut bench, 0.08)?;
    workloads::dmp_steps_sweep(&mut bench, 0.13)?;
    workloads::promp_sweep(&mut bench, 0.075)?;
    workloads::report_sweep(&mut bench, 0.62)?;
    let file = BenchFile {
        date: file::utc_date(),
        machine: Machine::current(),
        command: BENCH_COMMAND.to_string(),
        budget_seconds: args.budget,
        total_seconds: start.elapsed().as_secs_f64(),
        measurements: bench.measurements,
        skipped: bench.skipped,
    };
    let mut json = serde_json::to_string_pretty(&file)?;
    json.push('\n');
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(BENCH_FILE));
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(&out, json).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "{:>24}  {:>8.1} s  → {}",
        "total",
        file.total_seconds,
        out.display()
    );
    Ok(())
}

/// Re-runs the bench from a release build of xtask (the `cargo xtask` alias builds debug).
fn rerun_optimized(args: &BenchArgs) -> Result<()> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    eprintln!("xtask is unoptimized; running `{BENCH_COMMAND}` (the first build takes a while)");
    let status = std::process::Command::new(cargo)
        .args(["run", "--release", "--quiet", "-p", "xtask", "--", "bench"])
        .args(
            args.out
                .iter()
                .flat_map(|out| [std::ffi::OsStr::new("--out"), out.as_os_str()]),
        )
        .arg("--budget")
        .arg(args.budget.to_string())
        .status()
        .context("starting cargo")?;
    if !status.success() {
        bail!("the optimized bench failed ({status})");
    }
    Ok(())
}

/// Reads [`BENCH_FILE`] (or another path) and fits the growth of every stage.
///
/// # Errors
/// The file exists but cannot be read, is not valid JSON of the expected
/// shape, names an unknown stage, or holds a non-positive size or time; the
/// message names the file. An absent file is no error: the report then
/// says that the bench has not been run.
pub fn read_report(path: &Path) -> Result<BenchReport> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(analyse::not_run(path)),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    let file: BenchFile = serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is malformed (expected the output of `cargo xtask bench`)",
            path.display()
        )
    })?;
    analyse::analyse(&file).with_context(|| format!("in {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::catalogue::{FIGURES, LS_STREAMING};
    use super::file::fixtures::{file, power_law};
    use super::*;

    #[test]
    fn absent_file_is_not_an_error_but_malformed_is() {
        let dir = std::env::temp_dir().join(format!("rlbook-bench-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let absent = dir.join("none.json");
        let r = read_report(&absent).unwrap();
        assert!(!r.ran);
        assert!(r.status.contains("has not been run"));
        assert_eq!(figures(&r).len(), FIGURES.len());
        for f in figures(&r) {
            f.to_svg().unwrap();
        }
        let bad = dir.join("bad.json");
        std::fs::write(&bad, "{\"date\": 3}").unwrap();
        let e = format!("{:#}", read_report(&bad).unwrap_err());
        assert!(e.contains("bad.json is malformed"), "{e}");
        let mut unknown = file(power_law(LS_STREAMING, 1.0, |_| 1.0));
        unknown.measurements[0].stage = "warp-drive".into();
        std::fs::write(&bad, serde_json::to_string(&unknown).unwrap()).unwrap();
        let e = format!("{:#}", read_report(&bad).unwrap_err());
        assert!(e.contains("warp-drive") && e.contains("bad.json"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
