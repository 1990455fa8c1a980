//! What the appendix concludes from a bench file: [`analyse`] fits, for
//! every stage, its time as a fixed part plus a growth term,
//! `t = a + b·f(size)` ([`choose_growth`]), and states as facts whether the
//! growth the fits choose is the one the theory predicts, grows faster or
//! more slowly, or cannot be told apart from another ([`StageGrowth`]), with
//! the [`slope`] of log time against log size beside it for comparison;
//! whether the streaming least-squares solver's memory stays flat while the
//! batch solver's grows ([`MemoryGrowth`]); and whether the whole report
//! meets its time targets on long logs ([`ReportTarget`]), with the numbers
//! the appendix quotes written in the bench's units ([`super::units`]). The
//! chapter `bench.md` words the sentences from these facts. The result, a
//! [`BenchAnalysis`], is the key `bench` of `results.json`.

use super::catalogue::{LS_BATCH, LS_STREAMING, REPORT, STAGES, StageInfo, stage_info};
use super::file::{BENCH_COMMAND, BenchFile, Machine, RELEASE, Skipped, StageTime};
use super::units::{bytes, count, duration, fitted_time};
use anyhow::{Context, Result, bail, ensure};
use rlbook::stats::growth::{self, CostFit, Growth, GrowthChoice, GrowthError, choose_growth};
use rlbook::stats::slope;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The appendix's results (key `bench` of `results.json`).
#[derive(Debug, Clone, Serialize)]
pub struct BenchAnalysis {
    /// Whether the bench file was found.
    pub ran: bool,
    /// The path the bench file was looked for at, when it was absent.
    pub missing_file: Option<String>,
    /// The command that measures ([`BENCH_COMMAND`]).
    pub bench_command: &'static str,
    /// When, where and how long the bench ran; `None` when it has not.
    pub run: Option<Run>,
    /// Per stage id: sizes, times and the fitted growth.
    pub stages: BTreeMap<String, StageGrowth>,
    /// The two least-squares solvers' peak heap against the samples.
    pub memory: MemoryGrowth,
    /// The whole report at each of [`REPORT_TARGETS`], in that order.
    pub report_targets: Vec<ReportTarget>,
    /// The whole report's stages against the samples, in the order of
    /// their timing lines.
    pub report_stages: Vec<ReportStage>,
    /// The bench timed the whole report's stages.
    pub report_stages_measured: bool,
    /// How the bench measures and fits, for the appendix's description.
    #[serde(flatten)]
    pub method: Method,
}

/// When, where and how long a bench ran.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// UTC date of the run, `YYYY-MM-DD`.
    pub date: String,
    /// The command that wrote the file.
    pub command: String,
    /// The machine it ran on.
    pub machine: Machine,
    /// Wall time of the whole run, s.
    pub total_seconds: f64,
    /// The time budget of the whole run, s.
    pub budget_seconds: f64,
    /// Whether it was built optimized (profile [`RELEASE`]): the times of
    /// an unoptimized build are not representative.
    pub is_release: bool,
    /// Whether the machine's load average at the start was recorded.
    pub load_average_known: bool,
}

/// The bench's fixed rules, as the appendix states them.
#[derive(Debug, Clone, Serialize)]
pub struct Method {
    /// [`UPPER_SIZES`]: the largest sizes the upper exponent is fitted over.
    pub upper_sizes: usize,
    /// [`growth::MIN_SIZES`]: the fewest sizes a growth is fitted to.
    pub min_fit_sizes: usize,
    /// [`growth::RSS_RATIO`]: another growth is tied with the best fit while
    /// its residual sum of squares is less than this multiple of the best's.
    pub rss_ratio: f64,
    /// [`growth::RESOLUTION`] in percent: or while its relative RMS residual
    /// is less than this many percentage points larger.
    pub resolution_percent: f64,
    /// [`FIXED_SHARE`] in percent.
    pub fixed_share_percent: f64,
    /// [`CACHE_BYTES`] in binary units.
    pub cache_text: String,
    /// The shortest timed repetition, ms.
    pub min_repetition_ms: f64,
    /// The most repetitions a size is timed over.
    pub max_repetitions: usize,
    /// The default time budget of a run, s.
    pub default_budget: f64,
    /// A first call at least this long is the measurement itself, s.
    pub single_call_seconds: f64,
}

/// One stage of the whole report (a timing line of `cargo xtask report`)
/// against the Spinbot samples.
#[derive(Debug, Clone, Serialize)]
pub struct ReportStage {
    /// Its name, as its timing line prints it.
    pub name: String,
    /// Samples measured, ascending.
    pub sizes: Vec<f64>,
    /// Its median wall time at each, s.
    pub seconds: Vec<f64>,
    /// Slope of log time against log samples over the [`UPPER_SIZES`]
    /// largest sizes (`None` with fewer than two sizes or a time of 0).
    pub upper_exponent: Option<f64>,
}

impl Method {
    /// The rules of this build.
    pub fn current() -> Method {
        Method {
            upper_sizes: UPPER_SIZES,
            min_fit_sizes: growth::MIN_SIZES,
            rss_ratio: growth::RSS_RATIO,
            resolution_percent: PERCENT * growth::RESOLUTION,
            fixed_share_percent: PERCENT * FIXED_SHARE,
            cache_text: bytes(CACHE_BYTES),
            min_repetition_ms: 1000.0 * super::harness::MIN_REPETITION,
            max_repetitions: super::harness::MAX_REPETITIONS,
            default_budget: super::DEFAULT_BUDGET,
            single_call_seconds: super::harness::SINGLE_CALL,
        }
    }
}

/// One stage's measurements and growth.
#[derive(Debug, Clone, Serialize)]
pub struct StageGrowth {
    /// What one call computes, as a name that may open a sentence.
    pub what: String,
    /// The size that varies, with its symbol (`samples n`).
    pub size_name: String,
    /// The theory's cost, LaTeX.
    pub theory: String,
    /// The power of the size in the theory's leading term (the slope of the
    /// figures' dashed line).
    pub theory_exponent: f64,
    /// The growth of the theory's leading term.
    pub predicted: Growth,
    /// That growth's term in LaTeX, in the stage's symbol (`n`, `N^2`; `1`
    /// for no growth).
    pub predicted_term: String,
    /// Sizes measured, ascending.
    pub sizes: Vec<f64>,
    /// Median seconds per call at each size.
    pub seconds: Vec<f64>,
    /// Peak heap above baseline at each size, bytes.
    pub peak_bytes: Vec<f64>,
    /// `t = a + b·f` fitted for each growth term (n, n ln n, n²), the
    /// smallest residual first; empty unless [`Self::is_fitted`].
    pub fits: Vec<FittedGrowth>,
    /// `t = a` fitted, the fixed part alone (`None` unless fitted).
    pub fixed_alone: Option<FittedGrowth>,
    /// At least [`growth::MIN_SIZES`] distinct sizes were measured, and the
    /// growths fitted.
    pub is_fitted: bool,
    /// The fixed part alone is chosen: no growth term fits clearly better.
    pub does_not_grow: bool,
    /// The growth chosen is the theory's ([`StageInfo::predicted`]).
    pub as_predicted: bool,
    /// A growth was chosen, faster than the theory's.
    pub faster_than_predicted: bool,
    /// A growth was chosen, slower than the theory's.
    pub slower_than_predicted: bool,
    /// Fitted, and more than one growth term is within the margin of the
    /// best fit: the times cannot tell them apart.
    pub cannot_tell: bool,
    /// [`Self::cannot_tell`], and the theory's growth is among those tied.
    pub predicted_is_tied: bool,
    /// In the best growth fit, the fixed part is more than [`FIXED_SHARE`]
    /// of the fitted time at the smallest size (and the fixed part alone is
    /// not the finding).
    pub fixed_part_dominates: bool,
    /// The fixed part's share of the best growth fit's time at the smallest
    /// size, percent (0 unless fitted).
    pub fixed_share_percent: f64,
    /// The peak heap at the largest size is at least [`CACHE_BYTES`].
    pub outgrows_caches: bool,
    /// Slope of log10(seconds) against log10(size), least squares over all
    /// sizes (null with fewer than two sizes), for comparison only.
    pub exponent: Option<f64>,
    /// The same slope over the [`UPPER_SIZES`] largest sizes.
    pub upper_exponent: Option<f64>,
    /// The smallest size measured, as a count ([`count`]; empty when none).
    pub smallest_size_text: String,
    /// The largest size measured, as a count (empty when none).
    pub largest_size_text: String,
    /// The peak heap at the largest size, in binary units ([`bytes`];
    /// empty when none).
    pub largest_peak_text: String,
    /// Whether the time budget left out a size of this stage.
    pub budget_left_out: bool,
    /// The smallest size the budget left out, as a count (empty when none).
    pub first_left_out_text: String,
}

/// One growth's fit `t = a + b·f(size)` of a stage, as the appendix quotes it.
#[derive(Debug, Clone, Serialize)]
pub struct FittedGrowth {
    /// The growth.
    pub growth: Growth,
    /// Its term `f` in LaTeX, in the stage's symbol (`n \ln n`; `1` for
    /// the fixed part alone).
    pub term: String,
    /// `a`, s.
    pub fixed: f64,
    /// `b`, s per unit of `f`.
    pub rate: f64,
    /// `a` in the bench's units ([`fitted_time`]).
    pub fixed_text: String,
    /// `b` in the bench's units.
    pub rate_text: String,
    /// The relative RMS residual, percent.
    pub residual_percent: f64,
    /// Within the margin of the best fit ([`GrowthChoice::tied`]).
    pub tied: bool,
}

/// Percent in one.
const PERCENT: f64 = 100.0;

/// The fixed part dominates the smallest size when it is more than this
/// share of the fitted time there: then it, not the growth term, sets the
/// time, and it flattens a log–log line of the times.
pub(super) const FIXED_SHARE: f64 = 0.5;

/// Peak heap from which one call's data no longer stay in a processor's
/// caches, bytes: 64 MiB, twice the 32 MiB last-level cache of the two-core
/// machine the committed measurements were made on (`lscpu`).
pub(super) const CACHE_BYTES: f64 = 64.0 * 1024.0 * 1024.0;

/// `growth`'s term in LaTeX with `symbol` for the size.
fn term(growth: Growth, symbol: &str) -> String {
    match growth {
        Growth::Constant => "1".to_string(),
        Growth::Linear => symbol.to_string(),
        Growth::Linearithmic => format!(r"{symbol} \ln {symbol}"),
        Growth::Quadratic => format!("{symbol}^2"),
    }
}

/// A fit as the appendix quotes it.
fn fitted(fit: &CostFit, choice: &GrowthChoice, symbol: &str) -> FittedGrowth {
    FittedGrowth {
        growth: fit.growth,
        term: term(fit.growth, symbol),
        fixed: fit.fixed,
        rate: fit.rate,
        fixed_text: fitted_time(fit.fixed),
        rate_text: fitted_time(fit.rate),
        residual_percent: PERCENT * fit.relative_rms,
        tied: choice.is_tied(fit.growth),
    }
}

/// The peak heap of the two least-squares solvers against the samples n.
#[derive(Debug, Clone, Serialize)]
pub struct MemoryGrowth {
    /// At least two streaming sizes from [`FLAT_MEMORY_FROM`] samples on
    /// were measured, so flatness can be judged.
    pub is_judged: bool,
    /// The streaming solver's peak heap varies by at most
    /// [`FLAT_MEMORY_SLACK`] over those sizes.
    pub streaming_is_flat: bool,
    /// It is the same at every one of them.
    pub streaming_is_constant: bool,
    /// Its lowest value over those sizes, in binary units (empty unless judged).
    pub streaming_lowest_text: String,
    /// Its highest value over those sizes, in binary units (empty unless judged).
    pub streaming_highest_text: String,
    /// [`FLAT_MEMORY_FROM`] as a count.
    pub flat_from_text: String,
    /// Slope of log10(peak heap) against log10(n) of the batch solver over
    /// all sizes (null with fewer than two sizes).
    pub batch_exponent: Option<f64>,
    /// Whether [`Self::batch_exponent`] was fitted.
    pub batch_is_fitted: bool,
}

/// The whole report at one of [`REPORT_TARGETS`].
#[derive(Debug, Clone, Serialize)]
pub struct ReportTarget {
    /// Simulated Spinbot samples n.
    pub samples: f64,
    /// The same as a count.
    pub samples_text: String,
    /// The longest time the report may take there, s.
    pub limit_seconds: f64,
    /// Whether the report was measured at this size.
    pub is_measured: bool,
    /// Its median time there, in s, ms or µs ([`duration`]; empty unless measured).
    pub seconds_text: String,
    /// Its peak heap there, in binary units (empty unless measured).
    pub peak_text: String,
    /// [`REPORT_HEAP_LIMIT`] in binary units.
    pub limit_heap_text: String,
    /// Measured, and within [`Self::limit_seconds`].
    pub within_target: bool,
    /// Measured, and its peak heap within [`REPORT_HEAP_LIMIT`].
    pub within_heap: bool,
}

/// How many of the largest sizes [`StageGrowth::upper_exponent`] is fitted over.
pub(super) const UPPER_SIZES: usize = 3;

/// Samples from which the streaming solver's peak heap is judged: below,
/// the few rows' allocations still show.
const FLAT_MEMORY_FROM: f64 = 1e4;
/// How much the streaming solver's peak heap may vary over the sizes from
/// [`FLAT_MEMORY_FROM`] and still count as flat, bytes.
const FLAT_MEMORY_SLACK: f64 = 1024.0;

/// Longest whole-report times the long logs may take: (samples, seconds).
pub(super) const REPORT_TARGETS: [(f64, f64); 2] = [(1e5, 15.0), (1e6, 120.0)];

/// The most heap a whole report may use on a long log, bytes: 1 GiB, what a
/// small machine spares a run beside its desktop.
pub(super) const REPORT_HEAP_LIMIT: f64 = 1024.0 * 1024.0 * 1024.0;

/// The report of a bench that has not been run: no file at `path`.
pub(super) fn not_run(path: &Path) -> BenchAnalysis {
    let stages: BTreeMap<String, StageGrowth> = STAGES
        .iter()
        .map(|s| (s.id.to_string(), growth(s, Vec::new(), None, None)))
        .collect();
    BenchAnalysis {
        ran: false,
        missing_file: Some(path.display().to_string()),
        bench_command: BENCH_COMMAND,
        run: None,
        memory: memory_growth(&stages),
        report_targets: report_targets(&stages),
        report_stages: Vec::new(),
        report_stages_measured: false,
        stages,
        method: Method::current(),
    }
}

/// Fits the growth of every stage in a bench file.
pub(super) fn analyse(file: &BenchFile) -> Result<BenchAnalysis> {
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
    let left_out = first_left_out(&file.skipped)?;
    let stages: BTreeMap<String, StageGrowth> = STAGES
        .iter()
        .map(|s| {
            let mut p = points.remove(s.id).unwrap_or_default();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            let choice = fit_growth(s, &p)?;
            let left_out = left_out.get(s.id).copied();
            Ok((s.id.to_string(), growth(s, p, left_out, choice)))
        })
        .collect::<Result<_>>()?;
    let machine = file.machine.clone();
    let report_stages = report_stages(&file.report_stages)?;
    Ok(BenchAnalysis {
        ran: true,
        missing_file: None,
        bench_command: BENCH_COMMAND,
        run: Some(Run {
            date: file.date.clone(),
            command: file.command.clone(),
            is_release: machine.profile == RELEASE,
            load_average_known: !machine.load_average.is_empty(),
            machine,
            total_seconds: file.total_seconds,
            budget_seconds: file.budget_seconds,
        }),
        memory: memory_growth(&stages),
        report_targets: report_targets(&stages),
        report_stages_measured: !report_stages.is_empty(),
        report_stages,
        stages,
        method: Method::current(),
    })
}

/// Each report stage's times from the bench file, by name in the order
/// first seen, sizes ascending.
fn report_stages(times: &[StageTime]) -> Result<Vec<ReportStage>> {
    let mut stages: Vec<ReportStage> = Vec::new();
    for (i, t) in times.iter().enumerate() {
        ensure!(
            t.size > 0 && t.seconds.is_finite() && t.seconds >= 0.0,
            "report stage time {i} ({}, size {}) needs a positive size and a time of 0 or more, \
             has {} s",
            t.stage,
            t.size,
            t.seconds
        );
        let at = match stages.iter().position(|s| s.name == t.stage) {
            Some(at) => at,
            None => {
                stages.push(ReportStage {
                    name: t.stage.clone(),
                    sizes: Vec::new(),
                    seconds: Vec::new(),
                    upper_exponent: None,
                });
                stages.len() - 1
            }
        };
        stages[at].sizes.push(t.size as f64);
        stages[at].seconds.push(t.seconds);
    }
    for s in &mut stages {
        let mut points: Vec<(f64, f64)> = s.sizes.iter().copied().zip(s.seconds.clone()).collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        (s.sizes, s.seconds) = points.into_iter().unzip();
        let top = s.sizes.len().saturating_sub(UPPER_SIZES);
        let lx: Vec<f64> = s.sizes[top..].iter().map(|v| v.log10()).collect();
        let ly: Vec<f64> = s.seconds[top..].iter().map(|v| v.log10()).collect();
        s.upper_exponent = slope(&lx, &ly).filter(|e| e.is_finite());
    }
    Ok(stages)
}

/// The growths fitted to a stage's `(size, seconds, peak bytes)` points
/// ([`choose_growth`]); `None` with fewer than [`growth::MIN_SIZES`]
/// distinct sizes.
///
/// # Errors
/// The growths cannot be fitted to the times.
fn fit_growth(s: &StageInfo, points: &[(f64, f64, f64)]) -> Result<Option<GrowthChoice>> {
    let sizes: Vec<f64> = points.iter().map(|p| p.0).collect();
    let seconds: Vec<f64> = points.iter().map(|p| p.1).collect();
    match choose_growth(&sizes, &seconds) {
        Ok(choice) => Ok(Some(choice)),
        Err(GrowthError::TooFewSizes { .. }) => Ok(None),
        Err(e) => Err(e).with_context(|| format!("fitting the growth of {}", s.id)),
    }
}

/// A stage's growth from its `(size, seconds, peak bytes)` points, ascending
/// in size, the smallest size the budget left out of it and the growths
/// fitted to it ([`fit_growth`]).
fn growth(
    s: &StageInfo,
    points: Vec<(f64, f64, f64)>,
    left_out: Option<u64>,
    choice: Option<GrowthChoice>,
) -> StageGrowth {
    let sizes: Vec<f64> = points.iter().map(|p| p.0).collect();
    let seconds: Vec<f64> = points.iter().map(|p| p.1).collect();
    let peak_bytes: Vec<f64> = points.iter().map(|p| p.2).collect();
    let lx: Vec<f64> = sizes.iter().map(|v| v.log10()).collect();
    let ly: Vec<f64> = seconds.iter().map(|v| v.log10()).collect();
    let exponent = slope(&lx, &ly);
    let top = lx.len().saturating_sub(UPPER_SIZES);
    let upper_exponent = slope(&lx[top..], &ly[top..]);
    let mut fits: Vec<FittedGrowth> = Vec::new();
    let mut fixed_alone = None;
    let mut fixed_share = 0.0;
    if let Some(choice) = &choice {
        let mut by_residual: Vec<&CostFit> = choice
            .fits
            .iter()
            .filter(|f| f.growth != Growth::Constant)
            .collect();
        // Stable: a tie keeps the slower growth first.
        by_residual.sort_by(|x, y| x.relative_rms.total_cmp(&y.relative_rms));
        if let (Some(best), Some(&n)) = (by_residual.first(), sizes.first()) {
            fixed_share = best.fixed / best.at(n);
        }
        fits = by_residual
            .iter()
            .map(|f| fitted(f, choice, s.symbol))
            .collect();
        fixed_alone = Some(fitted(choice.fit(Growth::Constant), choice, s.symbol));
    }
    let chosen = choice.as_ref().and_then(|c| c.chosen);
    let does_not_grow = chosen == Some(Growth::Constant);
    let text =
        |v: Option<&f64>, write: fn(f64) -> String| v.copied().map(write).unwrap_or_default();
    StageGrowth {
        what: s.what.clone(),
        size_name: s.size_name.into(),
        theory: s.theory.into(),
        theory_exponent: s.predicted.power(),
        predicted: s.predicted,
        predicted_term: term(s.predicted, s.symbol),
        is_fitted: choice.is_some(),
        does_not_grow,
        as_predicted: chosen == Some(s.predicted),
        faster_than_predicted: chosen.is_some_and(|g| g > s.predicted),
        slower_than_predicted: chosen.is_some_and(|g| g < s.predicted),
        cannot_tell: choice.is_some() && chosen.is_none(),
        predicted_is_tied: choice
            .as_ref()
            .is_some_and(|c| c.chosen.is_none() && c.is_tied(s.predicted)),
        fixed_part_dominates: choice.is_some() && !does_not_grow && fixed_share > FIXED_SHARE,
        fixed_share_percent: PERCENT * fixed_share,
        outgrows_caches: peak_bytes.last().is_some_and(|&b| b >= CACHE_BYTES),
        fits,
        fixed_alone,
        smallest_size_text: text(sizes.first(), count),
        largest_size_text: text(sizes.last(), count),
        largest_peak_text: text(peak_bytes.last(), bytes),
        budget_left_out: left_out.is_some(),
        first_left_out_text: left_out.map(|n| count(n as f64)).unwrap_or_default(),
        sizes,
        seconds,
        peak_bytes,
        exponent,
        upper_exponent,
    }
}

/// Whether the streaming solver's peak heap stays flat from
/// [`FLAT_MEMORY_FROM`] samples on, and how the batch solver's grows.
fn memory_growth(stages: &BTreeMap<String, StageGrowth>) -> MemoryGrowth {
    let streamed: Vec<f64> = stages.get(LS_STREAMING).map_or_else(Vec::new, |s| {
        s.sizes
            .iter()
            .zip(&s.peak_bytes)
            .filter(|(n, _)| **n >= FLAT_MEMORY_FROM)
            .map(|(_, b)| *b)
            .collect()
    });
    let is_judged = streamed.len() >= 2;
    let (lo, hi) = (
        streamed.iter().copied().fold(f64::INFINITY, f64::min),
        streamed.iter().copied().fold(0.0, f64::max),
    );
    let batch_exponent = stages.get(LS_BATCH).and_then(|b| {
        let lx: Vec<f64> = b.sizes.iter().map(|v| v.log10()).collect();
        let lb: Vec<f64> = b.peak_bytes.iter().map(|v| v.max(1.0).log10()).collect();
        slope(&lx, &lb)
    });
    let judged_text = |v: f64| if is_judged { bytes(v) } else { String::new() };
    MemoryGrowth {
        is_judged,
        streaming_is_flat: is_judged && hi <= lo + FLAT_MEMORY_SLACK,
        streaming_is_constant: is_judged && hi == lo,
        streaming_lowest_text: judged_text(lo),
        streaming_highest_text: judged_text(hi),
        flat_from_text: count(FLAT_MEMORY_FROM),
        batch_is_fitted: batch_exponent.is_some(),
        batch_exponent,
    }
}

/// The whole report's time and peak heap at each of [`REPORT_TARGETS`].
fn report_targets(stages: &BTreeMap<String, StageGrowth>) -> Vec<ReportTarget> {
    REPORT_TARGETS
        .iter()
        .map(|&(n, limit)| {
            let at = stages
                .get(REPORT)
                .and_then(|r| r.sizes.iter().position(|&m| m == n).map(|i| (r, i)));
            ReportTarget {
                samples: n,
                samples_text: count(n),
                limit_seconds: limit,
                is_measured: at.is_some(),
                seconds_text: at.map(|(r, i)| duration(r.seconds[i])).unwrap_or_default(),
                peak_text: at.map(|(r, i)| bytes(r.peak_bytes[i])).unwrap_or_default(),
                limit_heap_text: bytes(REPORT_HEAP_LIMIT),
                within_target: at.is_some_and(|(r, i)| r.seconds[i] <= limit),
                within_heap: at.is_some_and(|(r, i)| r.peak_bytes[i] <= REPORT_HEAP_LIMIT),
            }
        })
        .collect()
}

/// The smallest size the budget left out, per stage id.
///
/// # Errors
/// A left-out size names a stage the catalogue does not know.
fn first_left_out(skipped: &[Skipped]) -> Result<BTreeMap<&'static str, u64>> {
    let mut first: BTreeMap<&'static str, u64> = BTreeMap::new();
    for (i, s) in skipped.iter().enumerate() {
        let Some(info) = stage_info(&s.stage) else {
            bail!("skipped size {i} names an unknown stage `{}`", s.stage);
        };
        let e = first.entry(info.id).or_insert(s.size);
        *e = (*e).min(s.size);
    }
    Ok(first)
}

#[cfg(test)]
mod tests {
    use super::super::catalogue::{DMP_TRAIN_BASIS, DMP_TRAIN_STEPS, PROMP_CONDITION, PROMP_FIT};
    use super::super::file::fixtures::{file, power_law, timed};
    use super::*;

    #[test]
    fn report_stages_are_grouped_by_name_and_fitted_over_the_largest_sizes() {
        let mut f = file(Vec::new());
        for n in [1_000_000u64, 100, 10_000, 1_000, 100_000] {
            for (stage, seconds) in [("parse", 1e-6 * n as f64), ("meta", 0.0)] {
                f.report_stages.push(StageTime {
                    stage: stage.into(),
                    size: n,
                    seconds,
                });
            }
        }
        let r = analyse(&f).unwrap();
        assert!(r.report_stages_measured);
        let names: Vec<&str> = r.report_stages.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["parse", "meta"]);
        let parse = &r.report_stages[0];
        assert_eq!(parse.sizes, [1e2, 1e3, 1e4, 1e5, 1e6]);
        assert!((parse.upper_exponent.unwrap() - 1.0).abs() < 1e-12);
        // A stage that takes no measurable time has no exponent.
        assert_eq!(r.report_stages[1].upper_exponent, None);
        f.report_stages[0].seconds = f64::NAN;
        assert!(analyse(&f).is_err());
    }

    /// The sweeps' sizes 10² … 10⁶.
    const DECADES: [u64; 5] = [100, 1_000, 10_000, 100_000, 1_000_000];

    #[test]
    fn stage_facts_follow_the_fitted_growth() {
        // 10 µs plus 1 µs per sample: linear, as predicted.
        let mut m = timed(LS_STREAMING, &DECADES, |n| 1e-5 + 1e-6 * n, |_| 200.0);
        // n ln n where n is predicted, with 114 MiB at the largest size.
        m.extend(timed(
            LS_BATCH,
            &DECADES,
            |n| 1e-5 + 1e-7 * n * n.ln(),
            |n| 120.0 * n,
        ));
        // 0.4 s fixed and 0.27 ms per demonstration: the fixed part is 94 %
        // of the time at M = 100.
        m.extend(timed(PROMP_FIT, &DECADES, |n| 0.4 + 2.7e-4 * n, |_| 1.0));
        // No growth, as predicted for conditioning and not for the report.
        m.extend(timed(PROMP_CONDITION, &DECADES, |_| 5e-6, |_| 1.0));
        m.extend(timed(REPORT, &DECADES, |_| 0.2, |_| 1.0));
        // Over a factor of 2, n and n ln n fit alike.
        let close = [1000, 1200, 1400, 1600, 1800, 2000];
        m.extend(timed(DMP_TRAIN_STEPS, &close, |n| 1e-3 + 1e-6 * n, |_| 1.0));
        // Two sizes are too few to fit.
        m.extend(timed(DMP_TRAIN_BASIS, &[10, 20], |n| 1e-6 * n * n, |_| 1.0));
        let r = analyse(&file(m)).unwrap();

        let s = &r.stages[LS_STREAMING];
        assert!(s.is_fitted && s.as_predicted && !s.cannot_tell);
        assert!(!s.slower_than_predicted && !s.faster_than_predicted && !s.does_not_grow);
        let best = &s.fits[0];
        assert_eq!(best.growth, Growth::Linear);
        assert_eq!(best.term, "n");
        assert_eq!(best.fixed_text, "10.0 µs");
        assert_eq!(best.rate_text, "1.00 µs");
        assert!(best.tied && !s.fits[1].tied && !s.fixed_alone.as_ref().unwrap().tied);
        assert!(s.fits[0].residual_percent < s.fits[1].residual_percent);
        assert!(s.fits[1].residual_percent <= s.fits[2].residual_percent);
        assert!(!s.fixed_part_dominates && !s.outgrows_caches);
        assert_eq!(s.smallest_size_text, "100");
        assert_eq!(s.largest_size_text, "1\u{202f}000\u{202f}000");
        assert_eq!(s.largest_peak_text, "200 B");

        let b = &r.stages[LS_BATCH];
        assert!(b.faster_than_predicted && !b.as_predicted && b.outgrows_caches);
        assert_eq!(b.fits[0].growth, Growth::Linearithmic);
        assert_eq!(b.fits[0].term, r"n \ln n");
        assert_eq!(b.predicted_term, "n");
        assert_eq!(b.largest_peak_text, "114.4 MiB");

        let p = &r.stages[PROMP_FIT];
        assert!(p.as_predicted && p.fixed_part_dominates);
        assert!((p.fixed_share_percent - 100.0 * 0.4 / 0.427).abs() < 1e-6);
        assert_eq!(p.fits[0].fixed_text, "400 ms");
        // The fixed part flattens the log–log line far below slope 1.
        assert!(p.exponent.unwrap() < 0.75);

        let c = &r.stages[PROMP_CONDITION];
        assert!(c.does_not_grow && c.as_predicted && !c.fixed_part_dominates);
        assert_eq!(c.predicted_term, "1");
        assert_eq!(c.fixed_alone.as_ref().unwrap().fixed_text, "5.00 µs");
        let report = &r.stages[REPORT];
        assert!(report.does_not_grow && report.slower_than_predicted && !report.as_predicted);

        let steps = &r.stages[DMP_TRAIN_STEPS];
        assert!(steps.cannot_tell && steps.predicted_is_tied && !steps.as_predicted);
        assert!(!steps.faster_than_predicted && !steps.slower_than_predicted);
        assert!(steps.fits[0].tied && steps.fits[1].tied);

        let basis = &r.stages[DMP_TRAIN_BASIS];
        assert!(!basis.is_fitted && !basis.as_predicted && !basis.cannot_tell);
        assert!(basis.fits.is_empty() && basis.fixed_alone.is_none());
        assert!(basis.exponent.is_some());
    }

    #[test]
    fn the_committed_measurements_are_judged_by_their_fits() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/bench.json");
        let r = super::super::read_report(&path).unwrap();
        let stage = |id: &str| &r.stages[id];
        // Reference values: the same bounded fits solved independently, by
        // the 2 × 2 normal equations of the relative residuals.
        let s = stage(LS_STREAMING);
        assert!(s.as_predicted && s.fits[0].growth == Growth::Linear);
        assert!((s.fits[0].fixed / 8.865894604071e-06 - 1.0).abs() < 1e-8);
        assert!((s.fits[0].rate / 6.170971740364e-07 - 1.0).abs() < 1e-8);
        assert!((s.fits[0].residual_percent / 3.807180332013 - 1.0).abs() < 1e-8);
        assert_eq!(s.fits[0].rate_text, "617 ns");
        let basis = stage(DMP_TRAIN_BASIS);
        assert!(basis.as_predicted && basis.fits[0].growth == Growth::Quadratic);
        assert!((basis.fits[0].fixed / 1.625515248176e-03 - 1.0).abs() < 1e-8);
        assert!((basis.fits[0].rate / 4.444741376848e-06 - 1.0).abs() < 1e-8);
        // On n and n ln n the bound a ≥ 0 is active.
        assert!(basis.fits[1..].iter().all(|f| f.fixed == 0.0));
        // Growing as n ln n where n is predicted, with data beyond the caches.
        for id in [LS_BATCH, DMP_TRAIN_STEPS, PROMP_FIT] {
            let g = stage(id);
            assert!(g.faster_than_predicted && g.outgrows_caches, "{id}");
            assert_eq!(g.fits[0].growth, Growth::Linearithmic, "{id}");
        }
        // A log–log slope within 0.25 of 1 would have called ls-batch and
        // dmp-train-steps linear; their fits do not.
        for id in [LS_BATCH, DMP_TRAIN_STEPS] {
            assert!(
                (stage(id).upper_exponent.unwrap() - 1.0).abs() < 0.25,
                "{id}"
            );
        }
        let c = stage(PROMP_CONDITION);
        assert!(c.does_not_grow && c.as_predicted);
        // The file has no whole-report measurements.
        assert!(!stage(REPORT).is_fitted);
    }

    #[test]
    fn flat_streaming_memory_and_the_batch_solvers_growth() {
        let mut m = power_law(LS_STREAMING, 1.0, |_| 200.0);
        m.extend(power_law(LS_BATCH, 1.0, |n| 120.0 * n));
        let memory = analyse(&file(m)).unwrap().memory;
        assert!(memory.is_judged && memory.streaming_is_flat && memory.streaming_is_constant);
        assert_eq!(memory.streaming_lowest_text, "200 B");
        assert_eq!(memory.flat_from_text, "10\u{202f}000");
        assert!(memory.batch_is_fitted);
        assert!((memory.batch_exponent.unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn streaming_memory_is_flat_within_its_slack() {
        let peak = |extra: f64| move |n: f64| if n >= 1e5 { 200.0 + extra } else { 200.0 };
        let within = analyse(&file(power_law(LS_STREAMING, 1.0, peak(FLAT_MEMORY_SLACK))));
        let memory = within.unwrap().memory;
        assert!(memory.streaming_is_flat && !memory.streaming_is_constant);
        assert_eq!(memory.streaming_highest_text, "1.2 KiB");
        let beyond = file(power_law(LS_STREAMING, 1.0, peak(FLAT_MEMORY_SLACK + 1.0)));
        let memory = analyse(&beyond).unwrap().memory;
        assert!(memory.is_judged && !memory.streaming_is_flat);
        assert!(!memory.batch_is_fitted && memory.batch_exponent.is_none());
    }

    #[test]
    fn memory_needs_two_sizes_from_where_it_is_judged() {
        let mut m = power_law(LS_STREAMING, 1.0, |_| 200.0);
        m.retain(|m| (m.size as f64) <= FLAT_MEMORY_FROM);
        let memory = analyse(&file(m)).unwrap().memory;
        assert!(!memory.is_judged && !memory.streaming_is_flat);
        assert!(memory.streaming_lowest_text.is_empty());
    }

    #[test]
    fn report_targets_on_both_sides_of_their_limits() {
        // 1e-6 · n s: 0.1 s at 10⁵ samples, 1 s at 10⁶, both within.
        let fast = analyse(&file(power_law(REPORT, 1.0, |_| 2048.0))).unwrap();
        let [small, large] = &fast.report_targets[..] else {
            panic!("{} targets", fast.report_targets.len());
        };
        assert!(small.is_measured && small.within_target && large.within_target);
        assert!(small.within_heap && large.within_heap);
        assert_eq!(large.limit_heap_text, "1.0 GiB");
        assert_eq!(small.samples_text, "100\u{202f}000");
        assert_eq!(small.seconds_text, "100.00 ms");
        assert_eq!(large.peak_text, "2.0 KiB");
        assert_eq!(small.limit_seconds, REPORT_TARGETS[0].1);
        // 1e-6 · n² s: 10⁴ s at 10⁵ samples, over its 15 s.
        let mut slow = power_law(REPORT, 2.0, |_| 1.0);
        slow.retain(|m| m.size != 1_000_000);
        let slow = analyse(&file(slow)).unwrap();
        let [small, large] = &slow.report_targets[..] else {
            panic!("{} targets", slow.report_targets.len());
        };
        assert!(small.is_measured && !small.within_target);
        // 2 GiB at every size: over the heap limit wherever measured.
        let heavy = analyse(&file(power_law(REPORT, 1.0, |_| 2.0 * REPORT_HEAP_LIMIT))).unwrap();
        for target in &heavy.report_targets {
            assert!(target.is_measured && target.within_target && !target.within_heap);
        }
        assert!(!large.is_measured && !large.within_target && large.seconds_text.is_empty());
    }

    #[test]
    fn the_smallest_size_left_out_per_stage() {
        let mut f = file(power_law(LS_BATCH, 1.0, |_| 1.0));
        let skip = |stage: &str, size| Skipped {
            stage: stage.into(),
            size,
            reason: "budget".into(),
        };
        f.skipped = vec![skip(LS_BATCH, 1_000_000), skip(LS_BATCH, 100_000)];
        let r = analyse(&f).unwrap();
        let b = &r.stages[LS_BATCH];
        assert!(b.budget_left_out);
        assert_eq!(b.first_left_out_text, "100\u{202f}000");
        assert!(!r.stages[LS_STREAMING].budget_left_out);
        f.skipped.push(skip("warp-drive", 10));
        let e = format!("{:#}", analyse(&f).unwrap_err());
        assert!(e.contains("warp-drive"), "{e}");
    }

    #[test]
    fn the_run_and_its_build() {
        let mut f = file(Vec::new());
        let r = analyse(&f).unwrap();
        let run = r.run.unwrap();
        assert!(r.ran && run.is_release && run.load_average_known);
        assert!(r.missing_file.is_none());
        f.machine.profile = "debug".into();
        f.machine.load_average = String::new();
        let run = analyse(&f).unwrap().run.unwrap();
        assert!(!run.is_release && !run.load_average_known);
    }

    #[test]
    fn a_bench_not_run_has_no_facts() {
        let r = not_run(Path::new("none.json"));
        assert!(!r.ran && r.run.is_none());
        assert_eq!(r.missing_file.as_deref(), Some("none.json"));
        assert_eq!(r.bench_command, BENCH_COMMAND);
        assert!(
            r.stages
                .values()
                .all(|s| !s.is_fitted && !s.budget_left_out)
        );
        assert!(!r.memory.is_judged && !r.memory.batch_is_fitted);
        assert!(r.report_targets.iter().all(|t| !t.is_measured));
    }
}
