//! What the appendix concludes from a bench file: [`analyse`] fits, for
//! every stage, the [`slope`] of log time against log size over all sizes
//! and over the largest ones (where the leading term of the cost should
//! dominate), and chooses the sentences that judge it against the theory's
//! exponent, whether the streaming least-squares solver's memory stays flat
//! while the batch solver's grows, and whether the whole report meets its
//! time targets on long logs. The result, a [`BenchAnalysis`], is the key
//! `bench` of `results.json`.

use super::catalogue::{LS_BATCH, LS_STREAMING, REPORT, STAGES, StageInfo, stage_info};
use super::file::BENCH_COMMAND;
use super::file::{BenchFile, RELEASE, Skipped};
use super::units::{bytes, capitalized, count, duration, exponent};
use crate::exhibits::prose::{Notation, Place, number};
use anyhow::{Result, bail, ensure};
use rlbook::stats::slope;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The appendix's results (key `bench` of `results.json`).
#[derive(Debug, Clone, Serialize)]
pub struct BenchAnalysis {
    /// Whether [`BENCH_FILE`](super::BENCH_FILE) was found.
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
    /// How the bench measures and fits, for the appendix's description.
    #[serde(flatten)]
    pub method: Method,
}

/// The bench's fixed rules, as the appendix states them.
#[derive(Debug, Clone, Serialize)]
pub struct Method {
    /// [`UPPER_SIZES`]: the largest sizes the upper exponent is fitted over.
    pub upper_sizes: usize,
    /// The shortest timed repetition, ms.
    pub min_repetition_ms: f64,
    /// The most repetitions a size is timed over.
    pub max_repetitions: usize,
    /// The default time budget of a run, s.
    pub default_budget: f64,
}

impl Method {
    /// The rules of this build.
    pub const CURRENT: Method = Method {
        upper_sizes: UPPER_SIZES,
        min_repetition_ms: 1000.0 * super::harness::MIN_REPETITION,
        max_repetitions: super::harness::MAX_REPETITIONS,
        default_budget: super::DEFAULT_BUDGET,
    };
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
    /// The same slope over the [`UPPER_SIZES`] largest sizes: the leading term.
    pub upper_exponent: Option<f64>,
    /// The measured growth judged against the theory (a sentence).
    pub verdict: String,
}

/// How many of the largest sizes [`StageGrowth::upper_exponent`] is fitted over.
pub(super) const UPPER_SIZES: usize = 3;

/// How far a measured exponent may stray from the theory's and still count as agreeing.
pub(super) const EXPONENT_TOLERANCE: f64 = 0.25;

/// Samples from which the streaming solver's peak heap is judged: below,
/// the few rows' allocations still show.
const FLAT_MEMORY_FROM: f64 = 1e4;
/// How much the streaming solver's peak heap may vary over the sizes from
/// [`FLAT_MEMORY_FROM`] and still count as flat, bytes.
const FLAT_MEMORY_SLACK: f64 = 1024.0;

/// Longest whole-report times the long logs may take: (samples, seconds).
pub(super) const REPORT_TARGETS: [(f64, f64); 2] = [(1e4, 10.0), (1e5, 60.0)];

/// The report of a bench that has not been run: no file at `path`.
pub(super) fn not_run(path: &Path) -> BenchAnalysis {
    let stages = STAGES
        .iter()
        .map(|s| (s.id.to_string(), growth(s, Vec::new())))
        .collect();
    BenchAnalysis {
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
        method: Method::CURRENT,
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
    let stages: BTreeMap<String, StageGrowth> = STAGES
        .iter()
        .map(|s| {
            let mut p = points.remove(s.id).unwrap_or_default();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            (s.id.to_string(), growth(s, p))
        })
        .collect();
    Ok(BenchAnalysis {
        ran: true,
        status: status(file),
        memory_verdict: memory_verdict(&stages),
        skipped: skipped_sentence(&file.skipped),
        report_verdict: report_verdict(&stages),
        stages,
        method: Method::CURRENT,
    })
}

/// When, where and how long the bench ran, in a sentence, with a warning
/// for an unoptimized build.
fn status(file: &BenchFile) -> String {
    let machine = &file.machine;
    let profile = if machine.profile == RELEASE {
        String::new()
    } else {
        format!(
            " **Warning:** this run was built `{}`, unoptimized; its times are not representative.",
            machine.profile
        )
    };
    let seconds = |s: f64| number(s, Notation::Decimals(0), Place::Text);
    format!(
        "Measured on {} with `{}` on {} ({}, {} logical CPUs, `{}` `{}`); the whole run took \
         {} s of a {} s budget, with a load average of {} at its start.{profile}",
        file.date,
        file.command,
        machine.cpu,
        machine.profile,
        machine.cpus,
        machine.os,
        machine.arch,
        seconds(file.total_seconds),
        seconds(file.budget_seconds),
        if machine.load_average.is_empty() {
            "(unknown)"
        } else {
            &machine.load_average
        },
    )
}

/// A stage's growth from its `(size, seconds, peak bytes)` points, ascending in size.
fn growth(s: &StageInfo, points: Vec<(f64, f64, f64)>) -> StageGrowth {
    let sizes: Vec<f64> = points.iter().map(|p| p.0).collect();
    let seconds: Vec<f64> = points.iter().map(|p| p.1).collect();
    let peak_bytes: Vec<f64> = points.iter().map(|p| p.2).collect();
    let lx: Vec<f64> = sizes.iter().map(|v| v.log10()).collect();
    let ly: Vec<f64> = seconds.iter().map(|v| v.log10()).collect();
    let exponent = slope(&lx, &ly);
    let top = lx.len().saturating_sub(UPPER_SIZES);
    let upper_exponent = slope(&lx[top..], &ly[top..]);
    let verdict = stage_verdict(s, &sizes, &peak_bytes, exponent, upper_exponent);
    StageGrowth {
        what: s.what.clone(),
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
    all: Option<f64>,
    upper: Option<f64>,
) -> String {
    let (Some(all), Some(e)) = (all, upper) else {
        return format!(
            "{}: too few sizes measured to fit a growth exponent.",
            capitalized(&s.what)
        );
    };
    let (lo, hi) = (sizes[0], sizes[sizes.len() - 1]);
    let range = format!("from {} = {} to {}", s.symbol, count(lo), count(hi));
    let v = s.symbol;
    let measured = format!(
        "over the {UPPER_SIZES} largest sizes the time grows as ${v}^{{{}}}$ \
         (${v}^{{{}}}$ over all sizes {range})",
        exponent(e, Place::Math),
        exponent(all, Place::Math)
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
                capitalized(&s.what)
            )
        }
    } else if gap < 0.0 {
        format!(
            "{}: {measured}, more slowly than the leading term of {theory}: {}.",
            capitalized(&s.what),
            s.below
        )
    } else {
        format!(
            "{}: {measured}, faster than {theory} predicts. The likely cause is memory \
             traffic: at the largest size one call uses {} of heap, far more than the \
             caches hold, so each operation waits longer for its data.",
            capitalized(&s.what),
            bytes(peak_bytes.last().copied().unwrap_or(0.0))
        )
    }
}

/// Whether the streaming solver's peak heap stays flat from
/// [`FLAT_MEMORY_FROM`] samples on, and how the batch solver's grows.
fn memory_verdict(stages: &BTreeMap<String, StageGrowth>) -> String {
    let (Some(stream), Some(batch)) = (stages.get(LS_STREAMING), stages.get(LS_BATCH)) else {
        return "Not measured.".into();
    };
    let streamed: Vec<f64> = stream
        .sizes
        .iter()
        .zip(&stream.peak_bytes)
        .filter(|(n, _)| **n >= FLAT_MEMORY_FROM)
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
    let stream_part = if hi <= lo + FLAT_MEMORY_SLACK {
        let level = if hi == lo {
            bytes(lo)
        } else {
            format!("{}–{}", bytes(lo), bytes(hi))
        };
        format!(
            "The streaming solver's peak heap stays flat at {level} from n = {} to n = {}: \
             its state is R, c and one row, $O(p^2)$ whatever n.",
            count(FLAT_MEMORY_FROM),
            count(n_max)
        )
    } else {
        format!(
            "The streaming solver's peak heap is **not** flat: it grows from {} to {} between \
             n = {} and n = {}.",
            bytes(lo),
            bytes(hi),
            count(FLAT_MEMORY_FROM),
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
            exponent(e, Place::Math),
            bytes(last),
            count(batch.sizes[batch.sizes.len() - 1])
        ),
        _ => String::new(),
    };
    stream_part + &batch_part
}

/// The whole report's time and peak heap at each of [`REPORT_TARGETS`].
fn report_verdict(stages: &BTreeMap<String, StageGrowth>) -> String {
    let Some(r) = stages.get(REPORT) else {
        return "Not measured.".into();
    };
    let parts: Vec<String> = REPORT_TARGETS
        .iter()
        .map(|&(n, limit)| match r.sizes.iter().position(|&m| m == n) {
            Some(i) => format!(
                "at n = {} it takes {} with a peak heap of {} ({} the target of {} s)",
                count(n),
                duration(r.seconds[i]),
                bytes(r.peak_bytes[i]),
                if r.seconds[i] <= limit {
                    "within"
                } else {
                    "**over**"
                },
                number(limit, Notation::Decimals(0), Place::Text)
            ),
            None => format!("n = {} was not measured", count(n)),
        })
        .collect();
    format!("The whole report on long logs: {}.", parts.join("; "))
}

/// The smallest size the budget left out of each stage, as a sentence
/// (empty when nothing was left out).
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

#[cfg(test)]
mod tests {
    use super::super::file::fixtures::{file, power_law};
    use super::*;

    #[test]
    fn verdicts_follow_the_numbers() {
        let mut m = power_law(LS_STREAMING, 1.0, |_| 200.0);
        m.extend(power_law(LS_BATCH, 1.6, |n| 120.0 * n));
        let r = analyse(&file(m)).unwrap();
        let s = &r.stages[LS_STREAMING];
        assert!((s.exponent.unwrap() - 1.0).abs() < 1e-12);
        assert!(s.verdict.contains("as the leading term"), "{}", s.verdict);
        let b = &r.stages[LS_BATCH];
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
        assert!(
            r.stages[super::super::catalogue::PROMP_FIT]
                .verdict
                .contains("too few sizes")
        );
    }

    #[test]
    fn growing_streaming_memory_is_called_out() {
        let m = power_law(LS_STREAMING, 1.0, |n| 8.0 * n);
        let r = analyse(&file(m)).unwrap();
        assert!(
            r.memory_verdict.contains("**not** flat"),
            "{}",
            r.memory_verdict
        );
    }
}
