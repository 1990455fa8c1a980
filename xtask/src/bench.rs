//! `cargo xtask bench`: how the cost of each computation grows with its size
//! (the appendix "How the cost grows", project issue 6).
//!
//! The command times least squares for 10² … 10⁶ Spinbot-like samples (batch
//! SVD and the streaming QR of [`rlbook::linalg::streaming`]), DMP training for
//! 10 … 1000 basis functions and 10³ … 10⁶ steps, and ProMP fitting and
//! conditioning for 10 … 10⁴ demonstrations. Each size reports the median
//! time of a few repetitions and the peak heap above the baseline, counted by
//! the binary's global allocator ([`CountingAllocator`]). A time budget per
//! sweep skips the sizes that would not fit, so the whole run stays under two
//! minutes. The measurements go to `bench/bench.json`, committed with the
//! machine and the date, because `cargo xtask report` must stay quick and
//! deterministic: its `bench` stage only reads that file ([`read_report`]),
//! fits the growth exponents and chooses the verdicts.

use anyhow::{Context, Result, bail, ensure};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rlbook::course::imitation::{DemoSet, Demonstration};
use rlbook::course::numpy::{RandomState, promp_time_grid};
use rlbook::dmp::{Dmp, DmpConfig};
use rlbook::linalg::streaming::StreamingLeastSquares;
use rlbook::promp::{At, ProMp, ProMpBasis};
use rlbook::report::plot::{Figure, Style};
use rlbook::spinbot::data::SpinbotParameters;
use rlbook::spinbot::learning::{PARAMETERS, features_transposed, least_squares, theta_of};
use serde::{Deserialize, Serialize};
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicIsize, Ordering};
use std::time::Instant;

/// Where `cargo xtask bench` writes and the report reads the measurements.
pub const BENCH_FILE: &str = "bench/bench.json";

/// The command that produces [`BENCH_FILE`] with optimizations.
pub const BENCH_COMMAND: &str = "cargo run --release -p xtask -- bench";

// ---------------------------------------------------------------------------
// Heap accounting
// ---------------------------------------------------------------------------

/// Heap bytes currently allocated through [`CountingAllocator`] since
/// counting was switched on (signed: a block allocated before and freed
/// after takes it below zero, which only shifts the baseline).
static CURRENT: AtomicIsize = AtomicIsize::new(0);
/// Largest value of [`CURRENT`] since the last [`reset_peak`].
static PEAK: AtomicIsize = AtomicIsize::new(0);
/// Whether allocations are counted: only while the bench runs. The report
/// shares this binary, and counting costs every allocation of its eight
/// stage threads two contended atomic operations.
static COUNTING: AtomicBool = AtomicBool::new(false);

/// The system allocator, counting the bytes in use and their peak.
///
/// Relaxed atomics suffice: the counters are only read between measured
/// calls, after the threads that allocated have been joined.
pub struct CountingAllocator;

fn grown(bytes: usize) {
    if COUNTING.load(Ordering::Relaxed) {
        let now = CURRENT.fetch_add(bytes as isize, Ordering::Relaxed) + bytes as isize;
        if now > PEAK.load(Ordering::Relaxed) {
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
    }
}

fn shrunk(bytes: usize) {
    if COUNTING.load(Ordering::Relaxed) {
        CURRENT.fetch_sub(bytes as isize, Ordering::Relaxed);
    }
}

/// Switches counting on (for the rest of the process).
fn start_counting() {
    COUNTING.store(true, Ordering::Relaxed);
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds the
// `GlobalAlloc` contract; the counters only observe sizes.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as ours.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grown(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as ours.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grown(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with `layout` (we forward every allocation).
        unsafe { System.dealloc(ptr, layout) };
        shrunk(layout.size());
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: same contract as ours.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                grown(new_size - layout.size());
            } else {
                shrunk(layout.size() - new_size);
            }
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Starts a memory measurement: the peak is set to the bytes in use now,
/// which are returned as the baseline.
fn reset_peak() -> isize {
    start_counting();
    let now = CURRENT.load(Ordering::Relaxed);
    PEAK.store(now, Ordering::Relaxed);
    now
}

/// Peak heap above `baseline` since the matching [`reset_peak`].
fn peak_above(baseline: isize) -> usize {
    (PEAK.load(Ordering::Relaxed) - baseline).max(0) as usize
}

// ---------------------------------------------------------------------------
// What is measured
// ---------------------------------------------------------------------------

/// One timed computation and the theory of its cost.
#[derive(Debug, Clone, Copy)]
pub struct StageInfo {
    /// Id in `bench.json` and key under `bench.stages` of `results.json`.
    pub id: &'static str,
    /// What one call computes.
    pub what: &'static str,
    /// The size that varies, with its symbol (`samples n`).
    pub size_name: &'static str,
    /// The size's symbol.
    pub symbol: &'static str,
    /// The theory's cost, in LaTeX.
    pub theory: &'static str,
    /// The exponent of the size in the leading term.
    pub theory_exponent: f64,
    /// Why a measured exponent below the theory's is expected at small sizes.
    pub below: &'static str,
}

/// The stages, in the order of the appendix's table.
pub const STAGES: [StageInfo; 7] = [
    StageInfo {
        id: "ls-batch",
        what: "batch least squares (stack Φ of 3n × 3, SVD)",
        size_name: "samples n",
        symbol: "n",
        theory: r"O(n\,p^2)",
        theory_exponent: 1.0,
        below: "fixed costs (the SVD's small p × p part, allocation) still matter at small n",
    },
    StageInfo {
        id: "ls-streaming",
        what: "streaming least squares (Givens QR update per row)",
        size_name: "samples n",
        symbol: "n",
        theory: r"O(n\,p^2)",
        theory_exponent: 1.0,
        below: "the fixed cost of the final p × p solve still matters at small n",
    },
    StageInfo {
        id: "dmp-train-basis",
        what: "DMP training, T = 5000 steps, 2 joints (Ψ, then QR)",
        size_name: "basis functions N",
        symbol: "N",
        theory: r"O(T N^2)",
        theory_exponent: 2.0,
        below: "lower-order terms (building Ψ, T·N exponentials; the QR's −2N³/3 flops) and \
                a cost per flop that changes with the matrix size bend the line",
    },
    StageInfo {
        id: "dmp-train-steps",
        what: "DMP training, N = 50 basis functions, 2 joints (Ψ, then QR)",
        size_name: "time steps T",
        symbol: "T",
        theory: r"O(T N^2)",
        theory_exponent: 1.0,
        below: "fixed costs (the N × N triangular solve) still matter at small T",
    },
    StageInfo {
        id: "promp-fit",
        what: "ProMP fit, N = 30, T = 1499 (QR of Φ, weights, Gaussian)",
        size_name: "demonstrations M",
        symbol: "M",
        theory: r"O(M T N) + O(T N^2) + O(M N^2)",
        theory_exponent: 1.0,
        below: "for few demonstrations the single QR of Φ, O(T N²) and independent of M, \
                outweighs the per-demonstration work",
    },
    StageInfo {
        id: "promp-condition",
        what: "ProMP conditioning on one via point, N = 30",
        size_name: "demonstrations M",
        symbol: "M",
        theory: r"O(N^2)",
        theory_exponent: 0.0,
        below: "",
    },
    StageInfo {
        id: "report",
        what: "the whole report (every stage, the figures and the book) on n simulated \
               Spinbot samples",
        size_name: "samples n",
        symbol: "n",
        theory: r"O(n)",
        theory_exponent: 1.0,
        below: "the stages that do not depend on n (DMPs, ProMPs, the pendulum, the book) \
                dominate at small n",
    },
];

/// The stage with this id.
pub fn stage_info(id: &str) -> Option<&'static StageInfo> {
    STAGES.iter().find(|s| s.id == id)
}

/// The figures: id, title, x label, the stages drawn. Stages of one figure
/// share their sizes (they are measured together), so they share the x axis.
const FIGURES: [(&str, &str, &[&str]); 5] = [
    (
        "bench-ls",
        "Least squares: time against samples (log–log)",
        &["ls-batch", "ls-streaming"],
    ),
    (
        "bench-dmp-basis",
        "DMP training: time against basis functions (log–log)",
        &["dmp-train-basis"],
    ),
    (
        "bench-dmp-steps",
        "DMP training: time against time steps (log–log)",
        &["dmp-train-steps"],
    ),
    (
        "bench-promp",
        "ProMP: time against demonstrations (log–log)",
        &["promp-fit", "promp-condition"],
    ),
    (
        "bench-report",
        "The whole report: time against Spinbot samples (log–log)",
        &["report"],
    ),
];

/// The figure of peak heap against samples for the two least-squares solvers.
const MEMORY_FIGURE: &str = "bench-ls-memory";

// ---------------------------------------------------------------------------
// The file
// ---------------------------------------------------------------------------

/// `bench/bench.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchFile {
    /// UTC date of the run, `YYYY-MM-DD`.
    pub date: String,
    /// Where it ran.
    pub machine: Machine,
    /// The command that wrote the file.
    pub command: String,
    /// The time budget of the whole run, s.
    pub budget_seconds: f64,
    /// Wall time of the whole run, s.
    pub total_seconds: f64,
    /// One entry per stage and size.
    pub measurements: Vec<Measurement>,
    /// Sizes left out because they would not fit the budget.
    #[serde(default)]
    pub skipped: Vec<Skipped>,
}

/// The machine a bench ran on.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Machine {
    pub os: String,
    pub arch: String,
    /// Logical CPUs the process may use (the bench itself is single-threaded).
    pub cpus: usize,
    /// `model name` of `/proc/cpuinfo`, if readable.
    pub cpu: String,
    /// `release` or `debug` (unoptimized: timings are not representative).
    pub profile: String,
    /// `/proc/loadavg` when the run started: other work on the machine
    /// slows the wall-clock times measured here.
    #[serde(default)]
    pub load_average: String,
}

/// One stage at one size.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Measurement {
    pub stage: String,
    pub size: u64,
    /// Median time of one call over the repetitions, s.
    pub seconds: f64,
    /// Peak heap above the baseline during one call, bytes.
    pub peak_bytes: u64,
    /// Timed repetitions the median is taken over.
    #[serde(default)]
    pub repetitions: usize,
    /// Calls per repetition (several for calls shorter than 10 ms).
    #[serde(default)]
    pub calls: usize,
}

/// A size that was not measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Skipped {
    pub stage: String,
    pub size: u64,
    pub reason: String,
}

// ---------------------------------------------------------------------------
// Running the bench
// ---------------------------------------------------------------------------

/// Options of `cargo xtask bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Where to write the measurements [default: bench/bench.json in the workspace].
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// Time budget of the whole run in seconds; sizes that would not fit are skipped.
    #[arg(long, value_name = "SECONDS", default_value_t = 240.0)]
    pub budget: f64,
    /// Run even though this binary is unoptimized, instead of re-running
    /// with `cargo run --release` (timings are then not representative).
    #[arg(long)]
    pub unoptimized: bool,
}

/// Shortest repetition worth timing: shorter calls are repeated within one.
const MIN_REPETITION: f64 = 0.01;
/// Most repetitions per size; the median is taken over them.
const MAX_REPETITIONS: usize = 5;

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
    least_squares_sweep(&mut bench, 0.07)?;
    dmp_basis_sweep(&mut bench, 0.08)?;
    dmp_steps_sweep(&mut bench, 0.13)?;
    promp_sweep(&mut bench, 0.075)?;
    report_sweep(&mut bench, 0.62)?;
    let file = BenchFile {
        date: utc_date(),
        machine: machine(),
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

/// Collects measurements and keeps each sweep within its share of the budget.
struct Bench {
    budget: f64,
    measurements: Vec<Measurement>,
    skipped: Vec<Skipped>,
}

/// One sweep: its stages, measured together at each size, and its budget.
struct Sweep {
    stages: Vec<&'static StageInfo>,
    left: f64,
    /// Last size measured and the time all its stages took, s.
    last: Option<(u64, f64)>,
    /// Set once a size is skipped: every larger size is skipped too.
    stopped: bool,
}

impl Bench {
    fn new(budget: f64) -> Self {
        Self {
            budget,
            measurements: Vec::new(),
            skipped: Vec::new(),
        }
    }

    fn sweep(&self, ids: &[&str], share: f64) -> Result<Sweep> {
        let stages = ids
            .iter()
            .map(|id| stage_info(id).with_context(|| format!("no stage `{id}`")))
            .collect::<Result<_>>()?;
        Ok(Sweep {
            stages,
            left: self.budget * share,
            last: None,
            stopped: false,
        })
    }

    /// Whether `size` fits the sweep's budget: the time of the last size is
    /// scaled by the theory's growth (at least linear), times two calls (the
    /// memory/estimate call and at least one timed repetition).
    fn fits(&mut self, sweep: &mut Sweep, size: u64) -> bool {
        if !sweep.stopped {
            if let Some((last, seconds)) = sweep.last {
                let growth = sweep
                    .stages
                    .iter()
                    .map(|s| s.theory_exponent)
                    .fold(1.0, f64::max);
                let predicted = 2.0 * seconds * (size as f64 / last as f64).powf(growth);
                if predicted > sweep.left {
                    sweep.stopped = true;
                    for s in &sweep.stages {
                        self.skipped.push(Skipped {
                            stage: s.id.to_string(),
                            size,
                            reason: format!(
                                "predicted {predicted:.1} s, {:.1} s of the budget left",
                                sweep.left.max(0.0)
                            ),
                        });
                    }
                }
            }
        } else {
            for s in &sweep.stages {
                self.skipped.push(Skipped {
                    stage: s.id.to_string(),
                    size,
                    reason: "a smaller size did not fit the budget".into(),
                });
            }
        }
        if sweep.stopped {
            println!("{:>24}  {size:>8}  skipped (budget)", sweep.stages[0].id);
        }
        !sweep.stopped
    }

    /// Times `call` (median over repetitions) and records its peak heap.
    ///
    /// A first call measures the peak and estimates the time; the
    /// repetitions then get at most a quarter of what is left of the sweep's
    /// budget, so the larger sizes still find room.
    fn measure<T>(
        &mut self,
        sweep: &mut Sweep,
        stage: &str,
        size: u64,
        mut call: impl FnMut() -> Result<T>,
    ) -> Result<()> {
        let began = Instant::now();
        let baseline = reset_peak();
        let start = Instant::now();
        black_box(call()?);
        let first = start.elapsed().as_secs_f64();
        let peak_bytes = peak_above(baseline) as u64;
        // Calls per repetition: grown until one repetition lasts MIN_REPETITION
        // (the first call, cold, overestimates short calls).
        let mut calls = 1usize;
        let mut per_call = first;
        if first < MIN_REPETITION {
            loop {
                let start = Instant::now();
                for _ in 0..calls {
                    black_box(call()?);
                }
                let elapsed = start.elapsed().as_secs_f64();
                per_call = elapsed / calls as f64;
                if elapsed >= MIN_REPETITION || calls >= 1_000_000 {
                    break;
                }
                let factor = (1.2 * MIN_REPETITION / elapsed.max(1e-9)).clamp(2.0, 100.0);
                calls = ((calls as f64 * factor).ceil() as usize).min(1_000_000);
            }
        }
        let allowance = (sweep.left - first) / 4.0;
        let repetitions =
            ((allowance / (per_call * calls as f64)).floor() as usize).clamp(1, MAX_REPETITIONS);
        let mut times = Vec::with_capacity(repetitions);
        for _ in 0..repetitions {
            let start = Instant::now();
            for _ in 0..calls {
                black_box(call()?);
            }
            times.push(start.elapsed().as_secs_f64() / calls as f64);
        }
        let seconds = median(&mut times);
        let spent = began.elapsed().as_secs_f64();
        sweep.left -= spent;
        sweep.last = Some(match sweep.last {
            Some((s, t)) if s == size => (size, t + seconds),
            _ => (size, seconds),
        });
        println!(
            "{stage:>24}  {size:>8}  {:>10.3} ms  {:>10} B peak  ({repetitions} × {calls})",
            seconds * 1e3,
            peak_bytes
        );
        self.measurements.push(Measurement {
            stage: stage.to_string(),
            size,
            seconds,
            peak_bytes,
            repetitions,
            calls,
        });
        Ok(())
    }
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Spinbot-like constants the synthetic torques are computed with.
const SYNTHETIC_SPINBOT: SpinbotParameters = SpinbotParameters {
    m1: 2.0,
    m2: 0.75,
    g: 9.81,
};

/// Standard deviation of the noise on the synthetic torques, N or N m.
const SYNTHETIC_NOISE: f64 = 0.01;

/// Synthetic Spinbot samples: random states and the torques of the known
/// inverse dynamics, `u = φᵀ θ + noise` (no simulator: only the features'
/// cost matters here, not realistic trajectories). `q3` stays near 0.5 m so
/// every parameter is excited.
struct SpinbotStream {
    rng: RandomState,
    theta: Vector3<f64>,
    left: usize,
}

impl SpinbotStream {
    fn new(samples: usize) -> Self {
        Self {
            rng: RandomState::new(6),
            theta: theta_of(&SYNTHETIC_SPINBOT),
            left: samples,
        }
    }
}

impl Iterator for SpinbotStream {
    /// `(φᵀ, u)`: the 3 × 3 feature rows of one sample and its 3 torques.
    type Item = (Matrix3<f64>, Vector3<f64>);

    fn next(&mut self) -> Option<Self::Item> {
        self.left = self.left.checked_sub(1)?;
        let mut z = || self.rng.standard_normal();
        let q = [0.1 * z(), z(), 0.5 + 0.1 * z()];
        let qd = [z(), z(), z()];
        let qdd = [z(), z(), z()];
        let phi_t = features_transposed(q, qd, qdd);
        let noise = Vector3::new(z(), z(), z()) * SYNTHETIC_NOISE;
        Some((phi_t, phi_t * self.theta + noise))
    }
}

/// θ̂ must be close to the θ the data were made with, else the bench timed nonsense.
fn check_theta(theta: &DVector<f64>, what: &str) -> Result<()> {
    let truth = theta_of(&SYNTHETIC_SPINBOT);
    let error = (theta - DVector::from_column_slice(truth.as_slice())).amax();
    ensure!(
        error < 0.05 * truth.amax(),
        "{what}: θ̂ = {theta:?} is far from the synthetic θ = {truth:?}"
    );
    Ok(())
}

fn least_squares_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&["ls-batch", "ls-streaming"], share)?;
    for n in [100, 1_000, 10_000, 100_000, 1_000_000] {
        if !bench.fits(&mut sweep, n) {
            continue;
        }
        let samples = n as usize;
        bench.measure(&mut sweep, "ls-streaming", n, || {
            let rows = SpinbotStream::new(samples).flat_map(|(phi_t, u)| {
                (0..3).map(move |j| ([phi_t[(j, 0)], phi_t[(j, 1)], phi_t[(j, 2)]], u[j]))
            });
            let fit = StreamingLeastSquares::fit(PARAMETERS, rows)?;
            check_theta(&fit.theta, "streaming least squares")
        })?;
        bench.measure(&mut sweep, "ls-batch", n, || {
            // The same stream, collected into Φ (3n × p) and U first.
            let mut phi = DMatrix::zeros(3 * samples, PARAMETERS);
            let mut u = DVector::zeros(3 * samples);
            for (k, (phi_t, uk)) in SpinbotStream::new(samples).enumerate() {
                for j in 0..3 {
                    phi.row_mut(3 * k + j).copy_from(&phi_t.row(j));
                    u[3 * k + j] = uk[j];
                }
            }
            let fit = least_squares(&phi, &u)?;
            check_theta(&fit.theta, "batch least squares")
        })?;
    }
    Ok(())
}

/// A smooth two-joint demonstration over 3 s sampled at `steps` points,
/// with the course's forward differences for velocity and acceleration.
fn smooth_demo(steps: usize) -> Demonstration {
    let dt = 3.0 / steps as f64;
    let t: Vec<f64> = (0..steps).map(|k| dt + k as f64 * dt).collect();
    let ramp = |s: f64| {
        let x = (s / 3.0).clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    };
    let q1: Vec<f64> = t
        .iter()
        .map(|&s| -std::f64::consts::PI + 3.44 * ramp(s) + 0.5 * (4.0 * s).sin())
        .collect();
    let q2: Vec<f64> = t.iter().map(|&s| -0.8 * ramp(s)).collect();
    Demonstration::from_positions(dt, t, vec![q1, q2])
}

/// Steps of the DMP basis sweep: well above the largest N, so that the
/// QR's `2TN² − 2N³/3` flops stay close to their leading term `2TN²`.
const DMP_BASIS_STEPS: usize = 5000;

fn dmp_basis_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&["dmp-train-basis"], share)?;
    let demo = smooth_demo(DMP_BASIS_STEPS);
    for n in [10, 20, 50, 100, 200, 500, 1000] {
        if !bench.fits(&mut sweep, n) {
            continue;
        }
        let config = DmpConfig {
            n_basis: n as usize,
            ..DmpConfig::HOMEWORK
        };
        bench.measure(&mut sweep, "dmp-train-basis", n, || {
            Ok(Dmp::imitate(&demo, &config)?)
        })?;
    }
    Ok(())
}

fn dmp_steps_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&["dmp-train-steps"], share)?;
    for steps in [1_000, 3_162, 10_000, 31_623, 100_000, 316_228, 1_000_000] {
        if !bench.fits(&mut sweep, steps) {
            continue;
        }
        // Made before the measurement: the baseline includes the demonstration.
        let demo = smooth_demo(steps as usize);
        bench.measure(&mut sweep, "dmp-train-steps", steps, || {
            Ok(Dmp::imitate(&demo, &DmpConfig::HOMEWORK)?)
        })?;
    }
    Ok(())
}

/// `m` one-joint demonstrations on the ProMP grid, `o_i + sin(2π f_i t)`
/// with the course's spread of frequencies and offsets (no spline ends:
/// the fit's cost does not depend on the shape).
fn sine_demos(m: usize) -> DemoSet {
    let t = promp_time_grid();
    let mut rng = RandomState::new(10);
    let q = (0..m)
        .map(|_| {
            let f = 2.0 + 0.05 * rng.standard_normal();
            let o = 1.0 + 0.35 * rng.standard_normal();
            t.iter()
                .map(|&s| o + (2.0 * std::f64::consts::PI * f * s).sin())
                .collect()
        })
        .collect();
    DemoSet {
        dt: rlbook::course::numpy::DT,
        t,
        q,
    }
}

/// ProMP basis functions in the sweep over demonstrations (the homework's N).
const PROMP_BASIS: usize = 30;

fn promp_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&["promp-fit", "promp-condition"], share)?;
    let basis = ProMpBasis::homework(&promp_time_grid(), PROMP_BASIS)?;
    for m in [10, 32, 100, 316, 1_000, 3_162, 10_000] {
        if !bench.fits(&mut sweep, m) {
            continue;
        }
        let demos = sine_demos(m as usize);
        bench.measure(&mut sweep, "promp-fit", m, || {
            Ok(ProMp::imitate(basis.clone(), &demos)?)
        })?;
        let promp = ProMp::imitate(basis.clone(), &demos)?;
        bench.measure(&mut sweep, "promp-condition", m, || {
            Ok(promp.condition_position(At::Index(1150), 3.0, 0.0002)?)
        })?;
    }
    Ok(())
}

/// Where the whole-report sweep keeps its data files and its copy of the book.
const REPORT_BENCH_DIR: &str = "target/bench-report";

/// The whole report (`cargo xtask report`, book included) on simulated
/// Spinbot logs of growing length: the simulator's default experiment run
/// for `n` samples. The book is built from a copy of `book/` beside a link
/// to `src/` (the chapters include library code by relative path), so the
/// real book is never touched.
fn report_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&["report"], share)?;
    let root = Path::new(REPORT_BENCH_DIR);
    let book = root.join("book");
    if book.exists() {
        std::fs::remove_dir_all(&book).with_context(|| format!("removing {}", book.display()))?;
    }
    copy_dir(Path::new("book"), &book, &["build", ".stage", "generated"])?;
    let src_link = root.join("src");
    if !src_link.exists() {
        std::os::unix::fs::symlink(std::fs::canonicalize("src")?, &src_link)
            .with_context(|| format!("linking {}", src_link.display()))?;
    }
    for n in [100, 1_000, 10_000, 100_000] {
        if !bench.fits(&mut sweep, n) {
            continue;
        }
        let config = rlbook::spinbot::sim::SimConfig {
            samples: n as usize,
            ..Default::default()
        };
        let data = root.join(format!("spinbot-{n}.txt"));
        std::fs::write(&data, rlbook::spinbot::sim::simulate(&config)?)
            .with_context(|| format!("writing {}", data.display()))?;
        let args = crate::ReportArgs {
            spinbot_data: Some(data),
            book: Some(book.clone()),
            name: None,
            surname: None,
            student_id: None,
            pdf: false,
            chromium_timeout: crate::pdf::DEFAULT_TIMEOUT_SECONDS,
            no_wait: true,
            watch: false,
            port: 0,
        };
        let workspace = std::env::current_dir().context("the workspace directory")?;
        bench.measure(&mut sweep, "report", n, || crate::report(&workspace, &args))?;
    }
    Ok(())
}

/// Copies the directory `from` to `to`, leaving out the entries named in `skip`.
fn copy_dir(from: &Path, to: &Path, skip: &[&str]) -> Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for entry in std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        let name = entry.file_name();
        if skip.iter().any(|s| name == *s) {
            continue;
        }
        let target = to.join(&name);
        if entry.file_type()?.is_dir() {
            copy_dir(&entry.path(), &target, skip)?;
        } else {
            std::fs::copy(entry.path(), &target)
                .with_context(|| format!("copying {}", entry.path().display()))?;
        }
    }
    Ok(())
}

/// Today's UTC date from the system clock (civil-from-days, proleptic Gregorian).
fn utc_date() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Year, month, day of the day `days` after 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // day of era, 0 … 146096
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // year of era
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // day of year from March 1
    let mp = (5 * doy + 2) / 153; // month from March, 0 … 11
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let load_average = std::fs::read_to_string("/proc/loadavg")
        .map(|l| l.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default();
    Machine {
        load_average,
        os: std::env::consts::OS.into(),
        arch: std::env::consts::ARCH.into(),
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        cpu,
        profile: if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        }
        .into(),
    }
}

// ---------------------------------------------------------------------------
// Reading the file for the report
// ---------------------------------------------------------------------------

/// The appendix's results (key `bench` of `results.json`).
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Whether [`BENCH_FILE`] was found.
    pub ran: bool,
    /// A sentence on when and where the numbers were measured, or that the
    /// bench has not been run.
    pub status: String,
    /// Per stage id: sizes, times and the fitted growth.
    pub stages: BTreeMap<String, StageGrowth>,
    /// Whether the streaming solver's memory stays flat while the batch
    /// solver's grows (a sentence from the numbers).
    pub memory_verdict: String,
    /// Sizes the budget left out, as a sentence (empty if none).
    pub skipped: String,
    /// The whole report's time and peak heap at the long-log sizes, as a sentence.
    pub report_verdict: String,
}

/// One stage's measurements and growth.
#[derive(Debug, Clone, Serialize)]
pub struct StageGrowth {
    pub what: String,
    pub size_name: String,
    /// The theory's cost, LaTeX.
    pub theory: String,
    pub theory_exponent: f64,
    /// Sizes measured, ascending.
    pub sizes: Vec<f64>,
    /// Median seconds per call at each size.
    pub seconds: Vec<f64>,
    /// Peak heap above baseline at each size, bytes.
    pub peak_bytes: Vec<f64>,
    /// Slope of log10(seconds) against log10(size), least squares over all
    /// sizes (null with fewer than two sizes).
    pub exponent: Option<f64>,
    /// The same slope over the three largest sizes: the leading term.
    pub upper_exponent: Option<f64>,
    /// The measured growth judged against the theory (a sentence).
    pub verdict: String,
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
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(not_run(path)),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    let file: BenchFile = serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is malformed (expected the output of `cargo xtask bench`)",
            path.display()
        )
    })?;
    analyse(&file).with_context(|| format!("in {}", path.display()))
}

fn not_run(path: &Path) -> BenchReport {
    let stages = STAGES
        .iter()
        .map(|s| (s.id.to_string(), growth(s, Vec::new())))
        .collect();
    BenchReport {
        ran: false,
        status: format!(
            "**The bench has not been run:** there is no `{}`. Run `{BENCH_COMMAND}` to \
             measure, then rebuild the report.",
            path.display()
        ),
        stages,
        memory_verdict: "Not measured yet.".into(),
        skipped: String::new(),
        report_verdict: "Not measured yet.".into(),
    }
}

/// Fits the growth of every stage in a bench file.
pub fn analyse(file: &BenchFile) -> Result<BenchReport> {
    let mut points: BTreeMap<&str, Vec<(f64, f64, f64)>> = BTreeMap::new();
    for (i, m) in file.measurements.iter().enumerate() {
        let Some(info) = stage_info(&m.stage) else {
            bail!("measurement {i} names an unknown stage `{}`", m.stage);
        };
        ensure!(
            m.size > 0 && m.seconds.is_finite() && m.seconds > 0.0,
            "measurement {i} ({}, size {}) needs a positive size and time, has {} s",
            m.stage,
            m.size,
            m.seconds
        );
        points
            .entry(info.id)
            .or_default()
            .push((m.size as f64, m.seconds, m.peak_bytes as f64));
    }
    let stages: BTreeMap<String, StageGrowth> = STAGES
        .iter()
        .map(|s| {
            let mut p = points.remove(s.id).unwrap_or_default();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            (s.id.to_string(), growth(s, p))
        })
        .collect();
    let profile = if file.machine.profile == "release" {
        String::new()
    } else {
        format!(
            " **Warning:** this run was built `{}`, unoptimized; its times are not representative.",
            file.machine.profile
        )
    };
    let status = format!(
        "Measured on {} with `{}` on {} ({}, {} logical CPUs, `{}` `{}`); the whole run took \
         {:.0} s of a {:.0} s budget, with a load average of {} at its start.{profile}",
        file.date,
        file.command,
        file.machine.cpu,
        file.machine.profile,
        file.machine.cpus,
        file.machine.os,
        file.machine.arch,
        file.total_seconds,
        file.budget_seconds,
        if file.machine.load_average.is_empty() {
            "(unknown)"
        } else {
            &file.machine.load_average
        },
    );
    let skipped = skipped_sentence(&file.skipped);
    let memory_verdict = memory_verdict(&stages);
    let report_verdict = report_verdict(&stages);
    Ok(BenchReport {
        ran: true,
        status,
        stages,
        memory_verdict,
        skipped,
        report_verdict,
    })
}

/// Least-squares slope of `y` against `x`: `Σ(x − x̄)(y − ȳ) / Σ(x − x̄)²`.
pub fn slope(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// How far a measured exponent may stray from the theory's and still count as agreeing.
pub const EXPONENT_TOLERANCE: f64 = 0.25;

fn growth(s: &StageInfo, points: Vec<(f64, f64, f64)>) -> StageGrowth {
    let sizes: Vec<f64> = points.iter().map(|p| p.0).collect();
    let seconds: Vec<f64> = points.iter().map(|p| p.1).collect();
    let peak_bytes: Vec<f64> = points.iter().map(|p| p.2).collect();
    let lx: Vec<f64> = sizes.iter().map(|v| v.log10()).collect();
    let ly: Vec<f64> = seconds.iter().map(|v| v.log10()).collect();
    let exponent = slope(&lx, &ly);
    let top = lx.len().saturating_sub(3);
    let upper_exponent = slope(&lx[top..], &ly[top..]);
    let verdict = stage_verdict(s, &sizes, &peak_bytes, exponent, upper_exponent);
    StageGrowth {
        what: s.what.into(),
        size_name: s.size_name.into(),
        theory: s.theory.into(),
        theory_exponent: s.theory_exponent,
        sizes,
        seconds,
        peak_bytes,
        exponent,
        upper_exponent,
        verdict,
    }
}

/// The measured growth against the theory, in one sentence.
fn stage_verdict(
    s: &StageInfo,
    sizes: &[f64],
    peak_bytes: &[f64],
    exponent: Option<f64>,
    upper: Option<f64>,
) -> String {
    let (Some(all), Some(e)) = (exponent, upper) else {
        return format!(
            "{}: too few sizes measured to fit a growth exponent.",
            capitalized(s.what)
        );
    };
    let (lo, hi) = (sizes[0], sizes[sizes.len() - 1]);
    let range = format!("from {} = {} to {}", s.symbol, count(lo), count(hi));
    let v = s.symbol;
    let measured = format!(
        "over the three largest sizes the time grows as ${v}^{{{}}}$ \
         (${v}^{{{}}}$ over all sizes {range})",
        two_decimals(e),
        two_decimals(all)
    );
    let theory = format!("${}$", s.theory);
    let gap = e - s.theory_exponent;
    if gap.abs() <= EXPONENT_TOLERANCE {
        if s.theory_exponent == 0.0 {
            format!(
                "The time does not depend on {v}: {measured}, as {theory} says, since the \
                 data enter only through the fitted Gaussian."
            )
        } else {
            format!(
                "{}: {measured}, as the leading term of {theory} predicts.",
                capitalized(s.what)
            )
        }
    } else if gap < 0.0 {
        format!(
            "{}: {measured}, more slowly than the leading term of {theory}: {}.",
            capitalized(s.what),
            s.below
        )
    } else {
        format!(
            "{}: {measured}, faster than {theory} predicts. The likely cause is memory \
             traffic: at the largest size one call uses {} of heap, far more than the \
             caches hold, so each operation waits longer for its data.",
            capitalized(s.what),
            bytes(peak_bytes.last().copied().unwrap_or(0.0))
        )
    }
}

fn memory_verdict(stages: &BTreeMap<String, StageGrowth>) -> String {
    let (Some(stream), Some(batch)) = (stages.get("ls-streaming"), stages.get("ls-batch")) else {
        return "Not measured.".into();
    };
    // From 10⁴ samples on, as the task of the appendix asks.
    let from = 1e4;
    let streamed: Vec<f64> = stream
        .sizes
        .iter()
        .zip(&stream.peak_bytes)
        .filter(|(n, _)| **n >= from)
        .map(|(_, b)| *b)
        .collect();
    if streamed.len() < 2 {
        return "Too few least-squares sizes were measured to judge memory.".into();
    }
    let (lo, hi) = (
        streamed.iter().copied().fold(f64::INFINITY, f64::min),
        streamed.iter().copied().fold(0.0, f64::max),
    );
    let n_max = stream.sizes[stream.sizes.len() - 1];
    let stream_part = if hi <= lo + 1024.0 {
        let level = if hi == lo {
            bytes(lo)
        } else {
            format!("{}–{}", bytes(lo), bytes(hi))
        };
        format!(
            "The streaming solver's peak heap stays flat at {level} from n = {} to n = {}: \
             its state is R, c and one row, $O(p^2)$ whatever n.",
            count(from),
            count(n_max)
        )
    } else {
        format!(
            "The streaming solver's peak heap is **not** flat: it grows from {} to {} between \
             n = {} and n = {}.",
            bytes(lo),
            bytes(hi),
            count(from),
            count(n_max)
        )
    };
    let lx: Vec<f64> = batch.sizes.iter().map(|v| v.log10()).collect();
    let lb: Vec<f64> = batch
        .peak_bytes
        .iter()
        .map(|v| v.max(1.0).log10())
        .collect();
    let batch_part = match (slope(&lx, &lb), batch.peak_bytes.last()) {
        (Some(e), Some(&last)) => format!(
            " The batch solver's grows as $n^{{{}}}$, to {} at n = {}: it holds Φ, its \
             copy for the SVD, the left singular vectors and the residuals.",
            two_decimals(e),
            bytes(last),
            count(batch.sizes[batch.sizes.len() - 1])
        ),
        _ => String::new(),
    };
    stream_part + &batch_part
}

/// Longest whole-report times the long logs may take: (samples, seconds).
pub const REPORT_TARGETS: [(f64, f64); 2] = [(1e4, 10.0), (1e5, 60.0)];

fn report_verdict(stages: &BTreeMap<String, StageGrowth>) -> String {
    let Some(r) = stages.get("report") else {
        return "Not measured.".into();
    };
    let parts: Vec<String> = REPORT_TARGETS
        .iter()
        .map(|&(n, limit)| match r.sizes.iter().position(|&m| m == n) {
            Some(i) => format!(
                "at n = {} it takes {} with a peak heap of {} ({} the target of {limit:.0} s)",
                count(n),
                duration(r.seconds[i]),
                bytes(r.peak_bytes[i]),
                if r.seconds[i] <= limit {
                    "within"
                } else {
                    "**over**"
                }
            ),
            None => format!("n = {} was not measured", count(n)),
        })
        .collect();
    format!("The whole report on long logs: {}.", parts.join("; "))
}

fn skipped_sentence(skipped: &[Skipped]) -> String {
    if skipped.is_empty() {
        return String::new();
    }
    let mut first: BTreeMap<&str, u64> = BTreeMap::new();
    for s in skipped {
        let e = first.entry(s.stage.as_str()).or_insert(s.size);
        *e = (*e).min(s.size);
    }
    let list: Vec<String> = first
        .iter()
        .map(|(stage, size)| format!("{stage} from size {}", count(*size as f64)))
        .collect();
    format!("The time budget left out {}.", list.join(", "))
}

/// Two decimals, without a "−0.00" for a slope that rounds to zero.
fn two_decimals(x: f64) -> String {
    let text = format!("{x:.2}");
    if text == "-0.00" { "0.00".into() } else { text }
}

fn capitalized(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// A count as digits with thin-space thousands groups (10 000, 1 000 000).
fn count(v: f64) -> String {
    let digits = format!("{}", v.round() as u64);
    let mut out = String::new();
    for (i, ch) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 && digits.len() > 4 {
            out.push('\u{202f}');
        }
        out.push(ch);
    }
    out
}

/// Bytes with a binary unit.
fn bytes(b: f64) -> String {
    const UNITS: [&str; 4] = ["B", "KiB", "MiB", "GiB"];
    let mut v = b;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{v:.0} B")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

/// Seconds with a readable unit.
fn duration(s: f64) -> String {
    if s >= 1.0 {
        format!("{s:.2} s")
    } else if s >= 1e-3 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{:.1} µs", s * 1e6)
    }
}

/// The figures: log10(time) against log10(size), one measured line per
/// stage plus a dashed line of the theory's slope through its largest
/// point; and log10(peak heap) against log10(n) for least squares.
pub fn figures(report: &BenchReport) -> Vec<Figure> {
    let mut figs = Vec::new();
    for (id, title, ids) in FIGURES {
        let first = &report.stages[ids[0]];
        let symbol = stage_info(ids[0]).map_or("n", |s| s.symbol);
        let x_label = format!("log₁₀({}) [–]", first.size_name);
        // Sizes every stage of the figure has (they are measured together).
        let sizes: Vec<f64> = first
            .sizes
            .iter()
            .copied()
            .filter(|n| ids.iter().all(|s| report.stages[*s].sizes.contains(n)))
            .collect();
        let title = if sizes.is_empty() {
            format!("{title}: not measured yet")
        } else {
            title.to_string()
        };
        let x: Vec<f64> = sizes.iter().map(|n| n.log10()).collect();
        let mut fig = Figure::new(id, &title, &x_label, "log₁₀(time / s) [–]", x.clone());
        for (i, sid) in ids.iter().enumerate() {
            let g = &report.stages[*sid];
            let y: Vec<f64> = at_sizes(g, &sizes, &g.seconds)
                .into_iter()
                .map(f64::log10)
                .collect();
            if let (Some(&xl), Some(&yl)) = (x.last(), y.last()) {
                let reference: Vec<f64> = x
                    .iter()
                    .map(|xi| yl + g.theory_exponent * (xi - xl))
                    .collect();
                fig = fig.line(sid, y, sid, Style::solid(i + 1)).line(
                    &format!("{sid}_theory"),
                    reference,
                    &format!(
                        "slope {} ({symbol}^{})",
                        g.theory_exponent, g.theory_exponent
                    ),
                    Style::dashed(i + 1),
                );
            }
        }
        figs.push(fig);
    }
    figs.push(memory_figure(report));
    figs
}

/// A stage's `values` (one per size it measured) at each of `sizes`.
fn at_sizes(g: &StageGrowth, sizes: &[f64], values: &[f64]) -> Vec<f64> {
    sizes
        .iter()
        .map(|n| values[g.sizes.iter().position(|m| m == n).unwrap_or(0)])
        .collect()
}

fn memory_figure(report: &BenchReport) -> Figure {
    let ids = ["ls-batch", "ls-streaming"];
    let first = &report.stages[ids[0]];
    let sizes: Vec<f64> = first
        .sizes
        .iter()
        .copied()
        .filter(|n| report.stages[ids[1]].sizes.contains(n))
        .collect();
    let title = if sizes.is_empty() {
        "Least squares: peak heap against samples: not measured yet"
    } else {
        "Least squares: peak heap against samples (log–log)"
    };
    let x: Vec<f64> = sizes.iter().map(|n| n.log10()).collect();
    let mut fig = Figure::new(
        MEMORY_FIGURE,
        title,
        "log₁₀(samples n) [–]",
        "log₁₀(peak heap / B) [–]",
        x,
    );
    for (i, sid) in ids.iter().enumerate() {
        let g = &report.stages[*sid];
        // A peak of 0 bytes is drawn at 1 B (log10 = 0).
        let y: Vec<f64> = at_sizes(g, &sizes, &g.peak_bytes)
            .into_iter()
            .map(|b| b.max(1.0).log10())
            .collect();
        if !y.is_empty() {
            fig = fig.line(sid, y, sid, Style::solid(i + 1));
        }
    }
    fig
}

/// The per-stage summary: theory, fitted exponents.
pub fn summary_table(report: &BenchReport) -> String {
    let mut t = String::from(
        "| stage | sizes | theory | exponent, all sizes | exponent, three largest |\n\
         | --- | --- | --- | ---: | ---: |\n",
    );
    let fmt = |e: Option<f64>| e.map_or("–".to_string(), two_decimals);
    for s in &STAGES {
        let g = &report.stages[s.id];
        let sizes = match (g.sizes.first(), g.sizes.last()) {
            (Some(a), Some(b)) => format!("{} = {} … {}", s.symbol, count(*a), count(*b)),
            _ => "not measured".into(),
        };
        t.push_str(&format!(
            "| `{}` | {} | ${}$ | {} | {} |\n",
            s.id,
            sizes,
            s.theory,
            fmt(g.exponent),
            fmt(g.upper_exponent)
        ));
    }
    t
}

/// Every measurement: stage, size, median time, peak heap.
pub fn measurement_table(report: &BenchReport) -> String {
    if !report.ran {
        return "*No measurements: the bench has not been run.*\n".into();
    }
    let mut t =
        String::from("| stage | size | median time | peak heap |\n| --- | ---: | ---: | ---: |\n");
    for s in &STAGES {
        let g = &report.stages[s.id];
        for k in 0..g.sizes.len() {
            t.push_str(&format!(
                "| `{}` | {} = {} | {} | {} |\n",
                s.id,
                s.symbol,
                count(g.sizes[k]),
                duration(g.seconds[k]),
                bytes(g.peak_bytes[k])
            ));
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(measurements: Vec<Measurement>) -> BenchFile {
        BenchFile {
            date: "2025-01-01".into(),
            machine: Machine {
                os: "linux".into(),
                arch: "x86_64".into(),
                cpus: 2,
                cpu: "test".into(),
                profile: "release".into(),
                load_average: "0.5 0.5 0.5".into(),
            },
            command: BENCH_COMMAND.into(),
            budget_seconds: 90.0,
            total_seconds: 10.0,
            measurements,
            skipped: Vec::new(),
        }
    }

    fn power_law(stage: &str, exponent: f64, bytes: impl Fn(f64) -> f64) -> Vec<Measurement> {
        [100u64, 1_000, 10_000, 100_000, 1_000_000]
            .iter()
            .map(|&n| Measurement {
                stage: stage.into(),
                size: n,
                seconds: 1e-6 * (n as f64).powf(exponent),
                peak_bytes: bytes(n as f64) as u64,
                repetitions: 3,
                calls: 1,
            })
            .collect()
    }

    #[test]
    fn slope_of_a_power_law_is_its_exponent() {
        let x = [1.0, 2.0, 3.0, 4.0];
        let y: Vec<f64> = x.iter().map(|v| 0.5 + 1.5 * v).collect();
        assert!((slope(&x, &y).unwrap() - 1.5).abs() < 1e-12);
        assert_eq!(slope(&[1.0], &[2.0]), None);
        assert_eq!(slope(&[1.0, 1.0], &[2.0, 3.0]), None);
    }

    #[test]
    fn verdicts_follow_the_numbers() {
        let mut m = power_law("ls-streaming", 1.0, |_| 200.0);
        m.extend(power_law("ls-batch", 1.6, |n| 120.0 * n));
        let r = analyse(&file(m)).unwrap();
        let s = &r.stages["ls-streaming"];
        assert!((s.exponent.unwrap() - 1.0).abs() < 1e-12);
        assert!(s.verdict.contains("as the leading term"), "{}", s.verdict);
        let b = &r.stages["ls-batch"];
        assert!(b.verdict.contains("faster than"), "{}", b.verdict);
        assert!(
            r.memory_verdict.contains("stays flat"),
            "{}",
            r.memory_verdict
        );
        assert!(
            r.memory_verdict.contains("n^{1.00}"),
            "{}",
            r.memory_verdict
        );
        assert!(r.stages["promp-fit"].verdict.contains("too few sizes"));
    }

    #[test]
    fn growing_streaming_memory_is_called_out() {
        let m = power_law("ls-streaming", 1.0, |n| 8.0 * n);
        let r = analyse(&file(m)).unwrap();
        assert!(
            r.memory_verdict.contains("**not** flat"),
            "{}",
            r.memory_verdict
        );
    }

    #[test]
    fn absent_file_is_not_an_error_but_malformed_is() {
        let dir = std::env::temp_dir().join(format!("rlbook-bench-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let absent = dir.join("none.json");
        let r = read_report(&absent).unwrap();
        assert!(!r.ran);
        assert!(r.status.contains("has not been run"));
        assert_eq!(figures(&r).len(), FIGURES.len() + 1);
        for f in figures(&r) {
            f.to_svg().unwrap();
        }
        let bad = dir.join("bad.json");
        std::fs::write(&bad, "{\"date\": 3}").unwrap();
        let e = format!("{:#}", read_report(&bad).unwrap_err());
        assert!(e.contains("bad.json is malformed"), "{e}");
        let mut unknown = file(power_law("ls-streaming", 1.0, |_| 1.0));
        unknown.measurements[0].stage = "warp-drive".into();
        std::fs::write(&bad, serde_json::to_string(&unknown).unwrap()).unwrap();
        let e = format!("{:#}", read_report(&bad).unwrap_err());
        assert!(e.contains("warp-drive") && e.contains("bad.json"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn figures_plot_log10_of_the_measurements() {
        let mut m = power_law("ls-streaming", 1.0, |_| 200.0);
        m.extend(power_law("ls-batch", 1.0, |n| 48.0 * n));
        let r = analyse(&file(m)).unwrap();
        let figs = figures(&r);
        let ls = figs.iter().find(|f| f.id == "bench-ls").unwrap();
        assert_eq!(ls.t, vec![2.0, 3.0, 4.0, 5.0, 6.0]);
        let y = ls.column("ls-streaming").unwrap();
        assert!((y[4] - 0.0).abs() < 1e-12); // 1e-6 · 1e6 = 1 s
        assert_eq!(ls.column("ls-streaming_theory").unwrap()[4], y[4]);
        let mem = figs.iter().find(|f| f.id == MEMORY_FIGURE).unwrap();
        assert!((mem.column("ls-batch").unwrap()[0] - 4800f64.log10()).abs() < 1e-12);
        for f in &figs {
            f.to_svg().unwrap();
        }
    }

    #[test]
    fn dates_and_counts() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_782), (2024, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
        assert_eq!(count(1_000_000.0), "1\u{202f}000\u{202f}000");
        assert_eq!(count(1000.0), "1000");
        assert_eq!(bytes(1536.0), "1.5 KiB");
        assert_eq!(two_decimals(-0.001), "0.00");
        assert_eq!(two_decimals(-0.5), "-0.50");
    }

    #[test]
    fn the_counting_allocator_sees_a_large_vector() {
        let base = reset_peak();
        let v = black_box(vec![0u8; 1 << 20]);
        drop(v);
        // Other tests run in parallel threads and may free a little meanwhile.
        assert!(peak_above(base) >= 1 << 19, "{}", peak_above(base));
    }
}
