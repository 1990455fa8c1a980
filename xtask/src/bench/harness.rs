//! How one size of a computation is timed: a [`Bench`] collects the
//! measurements of every [`Sweep`] and keeps each sweep within its share of
//! the time budget, skipping the sizes whose predicted time would not fit.
//! A first call measures the peak heap (with [`super::alloc`]) and estimates
//! the time; short calls are then repeated until one repetition lasts
//! [`MIN_REPETITION`], and the time reported is the [`median`] of at most
//! [`MAX_REPETITIONS`] repetitions.

use super::alloc::{peak_above, reset_peak};
use super::catalogue::{StageInfo, stage_info};
use super::file::{Measurement, Skipped, StageTime};
use crate::exhibits::prose::{Notation, Place, number};
use anyhow::{Context, Result};
use rlbook::stats::median;
use std::hint::black_box;
use std::time::Instant;

/// Shortest repetition worth timing, s: shorter calls are repeated within one.
pub(super) const MIN_REPETITION: f64 = 0.01;
/// Most repetitions per size; the median is taken over them.
pub(super) const MAX_REPETITIONS: usize = 5;
/// Most calls in one repetition.
const MAX_CALLS: usize = 1_000_000;
/// Calls a size costs at least: the first (memory and estimate) and one
/// timed repetition.
const LEAST_CALLS: f64 = 2.0;
/// Share of what is left of a sweep's budget the repetitions of one size
/// may take, so that the larger sizes still find room.
const REPETITIONS_SHARE: f64 = 0.25;
/// A call at least this long, s, is timed once, by the first call: its time
/// varies far less than a repetition would cost (the heap counting it runs
/// with costs a few allocations' bookkeeping, nothing next to its work).
pub(super) const SINGLE_CALL: f64 = 20.0;

/// Calls a size whose one call is predicted to take `seconds` costs.
fn calls_of(seconds: f64) -> f64 {
    if seconds >= SINGLE_CALL {
        1.0
    } else {
        LEAST_CALLS
    }
}

/// Collects measurements and keeps each sweep within its share of the budget.
pub(super) struct Bench {
    budget: f64,
    pub measurements: Vec<Measurement>,
    pub skipped: Vec<Skipped>,
    pub report_stages: Vec<StageTime>,
}

/// One sweep: its stages, measured together at each size, and its budget.
pub(super) struct Sweep {
    stages: Vec<&'static StageInfo>,
    left: f64,
    /// Last size measured and the time all its stages took, s.
    last: Option<(u64, f64)>,
    /// Set once a size is skipped: every larger size is skipped too.
    stopped: bool,
}

impl Bench {
    /// A bench with `budget` seconds for all its sweeps.
    pub(super) fn new(budget: f64) -> Self {
        Self {
            budget,
            measurements: Vec::new(),
            skipped: Vec::new(),
            report_stages: Vec::new(),
        }
    }

    /// A sweep over the stages `ids` with `share` of the budget.
    pub(super) fn sweep(&self, ids: &[&str], share: f64) -> Result<Sweep> {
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
    /// scaled by the theory's growth (at least linear), times the calls a
    /// size costs ([`LEAST_CALLS`], one from [`SINGLE_CALL`] on).
    pub(super) fn fits(&mut self, sweep: &mut Sweep, size: u64) -> bool {
        if !sweep.stopped {
            if let Some((last, seconds)) = sweep.last {
                let growth = sweep
                    .stages
                    .iter()
                    .map(|s| s.predicted.power())
                    .fold(1.0, f64::max);
                let call = seconds * (size as f64 / last as f64).powf(growth);
                let predicted = calls_of(call) * call;
                if predicted > sweep.left {
                    sweep.stopped = true;
                    let seconds = |s: f64| number(s, Notation::Decimals(1), Place::Text);
                    for s in &sweep.stages {
                        self.skipped.push(Skipped {
                            stage: s.id.to_string(),
                            size,
                            reason: format!(
                                "predicted {} s, {} s of the budget left",
                                seconds(predicted),
                                seconds(sweep.left.max(0.0))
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
    /// repetitions then get at most [`REPETITIONS_SHARE`] of what is left of
    /// the sweep's budget. A first call of [`SINGLE_CALL`] or longer is the
    /// measurement itself.
    pub(super) fn measure<T>(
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
                if elapsed >= MIN_REPETITION || calls >= MAX_CALLS {
                    break;
                }
                let factor = (1.2 * MIN_REPETITION / elapsed.max(1e-9)).clamp(2.0, 100.0);
                calls = ((calls as f64 * factor).ceil() as usize).min(MAX_CALLS);
            }
        }
        let allowance = (sweep.left - first) * REPETITIONS_SHARE;
        let (repetitions, mut times) = if first >= SINGLE_CALL {
            (1, vec![first])
        } else {
            let repetitions = ((allowance / (per_call * calls as f64)).floor() as usize)
                .clamp(1, MAX_REPETITIONS);
            (repetitions, Vec::with_capacity(repetitions))
        };
        for _ in times.len()..repetitions {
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
