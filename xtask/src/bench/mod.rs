//! `cargo xtask bench`: how the cost of each computation grows with its size,
//! for the appendix "How the cost grows". The command times least squares for
//! 10² … 10⁶ Spinbot-like samples (batch SVD and the streaming QR of
//! [`rlbook::linalg::streaming`]), DMP training for 10 … 1000 basis functions
//! and 10³ … 10⁶ steps, ProMP fitting and conditioning for 10 … 10⁴
//! demonstrations, and the whole report on 10² … 10⁶ simulated samples,
//! with the time of each of its stages ([`workloads`]). Each size reports the median time of a few repetitions and
//! the peak heap above the baseline, counted by the binary's global allocator
//! ([`CountingAllocator`]); a time budget per sweep skips the sizes that would
//! not fit ([`harness`]). The measurements go to `bench/bench.json` ([`file`]),
//! committed with the machine and the date, because `cargo xtask report` must
//! stay quick and deterministic: its `bench` stage only reads that file
//! ([`read_report`]), fits each stage's time as a fixed part plus a growth
//! term and states how the growth found compares with the theory
//! ([`analyse`]), for the chapter to word, and draws the
//! figures and tables ([`render`]) of the stages the [`catalogue`] describes.

mod alloc;
mod analyse;
pub mod appendix;
mod catalogue;
pub mod file;
mod harness;
mod render;
pub(crate) mod units;
mod workloads;

pub use alloc::CountingAllocator;
pub use analyse::BenchAnalysis;

use anyhow::{Context, Result, bail, ensure};
use file::{BenchFile, Machine};
use harness::Bench;
use std::ffi::OsString;
use std::path::PathBuf;
use std::time::Instant;

/// The bench's default time budget, s: the whole run stays within a few
/// minutes on two cores, the report at 10⁶ samples included.
pub const DEFAULT_BUDGET: f64 = 360.0;

pub use appendix::read_report;
pub use file::{BENCH_COMMAND, BENCH_FILE};

/// Options of the bench.
#[derive(Debug, Clone)]
pub struct Options {
    /// Where to write the measurements; `None`: [`BENCH_FILE`] in the
    /// current directory, which the bench binary makes the workspace.
    pub out: Option<PathBuf>,
    /// Time budget of the whole run in seconds; sizes that would not fit
    /// are skipped.
    pub budget: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            out: None,
            budget: DEFAULT_BUDGET,
        }
    }
}

/// `cargo xtask bench ARGS`: runs the `bench` binary, optimized unless
/// ARGS ask for `--unoptimized`, through cargo, which builds it first.
pub fn run_optimized(args: &[OsString]) -> Result<()> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let release = !args.iter().any(|a| a == UNOPTIMIZED_FLAG);
    if release {
        eprintln!("running the bench optimized (the first release build takes a while)");
    }
    let status = std::process::Command::new(cargo)
        .arg("run")
        .args(release.then_some("--release"))
        .args(["--quiet", "-p", "xtask", "--bin", "bench", "--"])
        .args(args)
        .status()
        .context("starting cargo")?;
    if !status.success() {
        bail!("the bench failed ({status})");
    }
    Ok(())
}

/// The bench binary's flag that lets it run unoptimized.
pub const UNOPTIMIZED_FLAG: &str = "--unoptimized";

/// Times every sweep and writes the measurements (see the module's doc).
pub fn run(options: &Options) -> Result<()> {
    ensure!(
        options.budget.is_finite() && options.budget > 0.0,
        "the budget must be a positive number of seconds, got {}",
        options.budget
    );
    if cfg!(debug_assertions) {
        eprintln!(
            "warning: this bench is unoptimized (debug build): timings are far slower than \
             release and large sizes will be skipped; use `{BENCH_COMMAND}`"
        );
    }
    let start = Instant::now();
    let mut bench = Bench::new(options.budget);
    // Shares of the budget; the largest sizes of each sweep dominate, and
    // the whole report at 10⁶ samples takes the most.
    workloads::least_squares_sweep(&mut bench, 0.07)?;
    workloads::dmp_basis_sweep(&mut bench, 0.08)?;
    workloads::dmp_steps_sweep(&mut bench, 0.13)?;
    workloads::promp_sweep(&mut bench, 0.075)?;
    workloads::report_sweep(&mut bench, 0.62)?;
    let file = BenchFile {
        date: file::utc_date(),
        machine: Machine::current(),
        command: BENCH_COMMAND.to_string(),
        budget_seconds: options.budget,
        total_seconds: start.elapsed().as_secs_f64(),
        measurements: bench.measurements,
        skipped: bench.skipped,
        report_stages: bench.report_stages,
    };
    let mut json = serde_json::to_string_pretty(&file)?;
    json.push('\n');
    let out = options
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

#[cfg(test)]
mod tests {
    use super::appendix::figures;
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
        assert!(r.run.is_none());
        assert!(
            r.missing_file
                .as_ref()
                .is_some_and(|f| f.ends_with("none.json"))
        );
        // The catalogue's figures and the report's stages.
        assert_eq!(figures(&r).len(), FIGURES.len() + 1);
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
