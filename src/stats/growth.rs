//! Costs fitted as a fixed part plus a growth term, `t(n) = a + b·f(n)`.
//!
//! A measured cost is rarely a pure power of the size: a call has a fixed
//! part (allocation, a small factorization that does not depend on `n`)
//! beside the term that grows, and the fixed part flattens a log–log line
//! at small sizes, so the slope of that line is biased low and cannot tell
//! `n` from `n log n`. Here each candidate growth `f` of [`Growth`] is
//! fitted with its own fixed part by least squares with `a ≥ 0`, `b ≥ 0`
//! ([`fit_cost`]), on relative residuals `(a + b f(n) − t) / t`, and
//! [`choose_growth`] picks the growth whose fit leaves the smallest relative
//! RMS residual. A growth is only chosen when every other one misses the
//! data clearly more ([`RSS_RATIO`], [`RESOLUTION`]); where several are
//! within that margin the data cannot tell them apart, and the fixed part
//! alone ([`Growth::Constant`]), which has one parameter fewer, is chosen
//! when it is among them. Each fit is solved with the crate's one
//! least-squares kernel, [`crate::linalg::lstsq::qr`].
//!
//! # References
//! - C. L. Lawson and R. J. Hanson, *Solving Least Squares Problems*, 1974,
//!   ch. 23 (least squares with non-negativity constraints, and the
//!   conditions that characterize their optimum).

use crate::error::ShapeError;
use crate::linalg::lstsq::{LeastSquaresError, qr};
use nalgebra::DMatrix;
use serde::Serialize;

/// A candidate growth term `f(n)` of `t(n) = a + b·f(n)`, slowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Growth {
    /// No growth term: `t = a`.
    Constant,
    /// `f(n) = n`.
    Linear,
    /// `f(n) = n ln n`.
    Linearithmic,
    /// `f(n) = n²`.
    Quadratic,
}

impl Growth {
    /// Every candidate, slowest first.
    pub const ALL: [Growth; 4] = [
        Growth::Constant,
        Growth::Linear,
        Growth::Linearithmic,
        Growth::Quadratic,
    ];

    /// `f(n)`; `None` for [`Growth::Constant`], which has no growth term.
    pub fn term(self, n: f64) -> Option<f64> {
        match self {
            Growth::Constant => None,
            Growth::Linear => Some(n),
            Growth::Linearithmic => Some(n * n.ln()),
            Growth::Quadratic => Some(n * n),
        }
    }

    /// The power of `n` in `f(n)` (`n ln n` counts as 1): the slope a
    /// log–log line of `f` alone approaches.
    pub fn power(self) -> f64 {
        match self {
            Growth::Constant => 0.0,
            Growth::Linear | Growth::Linearithmic => 1.0,
            Growth::Quadratic => 2.0,
        }
    }
}

/// The fit of one growth: `t(n) ≈ a + b·f(n)` with `a, b ≥ 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CostFit {
    /// The growth fitted.
    pub growth: Growth,
    /// `a`, the fixed part, in the unit of the times.
    pub fixed: f64,
    /// `b`, the time per unit of `f(n)` (0 for [`Growth::Constant`]).
    pub rate: f64,
    /// `√(Σ ((a + b f(n_i) − t_i) / t_i)² / m)`: the RMS of the residuals
    /// relative to each time.
    pub relative_rms: f64,
}

impl CostFit {
    /// The fitted time `a + b·f(n)`.
    pub fn at(&self, n: f64) -> f64 {
        self.fixed + self.rate * self.growth.term(n).unwrap_or(0.0)
    }
}

/// The fits of every [`Growth`] to one set of timings, and the one chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GrowthChoice {
    /// One fit per growth, in the order of [`Growth::ALL`].
    pub fits: [CostFit; 4],
    /// The growths whose fit is within the margin of the best one (the best
    /// included), slowest first.
    pub tied: Vec<Growth>,
    /// The growth the timings follow: [`Growth::Constant`] when it is among
    /// [`Self::tied`], else the only tied growth; `None` when several growth
    /// terms fit equally well and the data cannot tell them apart.
    pub chosen: Option<Growth>,
}

impl GrowthChoice {
    /// The fit of `growth`.
    pub fn fit(&self, growth: Growth) -> &CostFit {
        &self.fits[Growth::ALL.iter().position(|g| *g == growth).unwrap_or(0)]
    }

    /// The fit with the smallest relative RMS residual (the slower growth on
    /// a tie, so the fixed part alone when no growth term helps at all).
    pub fn best(&self) -> &CostFit {
        self.fits
            .iter()
            .min_by(|x, y| x.relative_rms.total_cmp(&y.relative_rms))
            .unwrap_or(&self.fits[0])
    }

    /// Whether `growth` fits within the margin of the best.
    pub fn is_tied(&self, growth: Growth) -> bool {
        self.tied.contains(&growth)
    }
}

/// Why timings cannot be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GrowthError {
    /// Sizes and times differ in number.
    #[error(transparent)]
    Shape(#[from] ShapeError),
    /// A size below 1, or a time that is not positive and finite.
    #[error(
        "timing {index} (size {size}, time {time}) needs a size of at least 1 and a positive, \
         finite time"
    )]
    NotPositive {
        /// Position of the timing, 0-based.
        index: usize,
        /// Its size.
        size: f64,
        /// Its time.
        time: f64,
    },
    /// Fewer than [`MIN_SIZES`] distinct sizes.
    #[error("{distinct} distinct sizes cannot compare growths: a fit needs at least {MIN_SIZES}")]
    TooFewSizes {
        /// Distinct sizes given.
        distinct: usize,
    },
    /// The least-squares kernel failed.
    #[error(transparent)]
    LeastSquares(#[from] LeastSquaresError),
}

/// Distinct sizes a fit needs: `a + b·f` passes exactly through any two
/// points, so two sizes leave no residual to compare growths by.
pub const MIN_SIZES: usize = 3;

/// A growth is tied with the best fit while its residual sum of squares is
/// less than this multiple of the best's. If the best fit's residual is the
/// timings' noise, `ρ² = ρ_best² + s²` splits another fit's residual into
/// that noise and a systematic misfit `s`; a ratio of 2 asks that misfit to
/// be at least as large as all of the best fit's residual before the data
/// are said to prefer one growth over the other.
pub const RSS_RATIO: f64 = 2.0;

/// A growth is also tied with the best fit while its relative RMS residual
/// is less than this much larger (1 percentage point): repeated timings of
/// one call differ by more than that, so a smaller difference is no evidence
/// for either growth. Without it, exact synthetic timings would have the
/// ratio of [`RSS_RATIO`] tell round-off apart.
pub const RESOLUTION: f64 = 0.01;

/// Fits `t(n) ≈ a + b·f(n)` for one `growth` (`t ≈ a` for
/// [`Growth::Constant`]) to `times` measured at `sizes`, by least squares
/// with `a ≥ 0`, `b ≥ 0`.
///
/// The residuals are relative, `(a + b f(n_i) − t_i) / t_i`: timings span
/// several decades, and on absolute residuals the largest size alone would
/// set the fit (1 % of a second outweighs a miss of 100 % on a
/// millisecond), leaving the fixed part, which only the small sizes show,
/// undetermined. Relative residuals weigh every size alike, as the noise of
/// a timing is: a busy machine slows a call by a fraction, not by a fixed
/// amount. Dividing each row by `t_i` makes this an ordinary least-squares
/// problem. Its columns are scaled to unit norm before the solve, since
/// `f(n)/t` and `1/t` can differ by many orders of magnitude and the
/// kernel's rank rule compares its diagonal entries. Both columns are
/// non-negative, so the fit of either alone is non-negative; if the fit of
/// both is not, the bounded optimum (the objective is convex) lies on an
/// edge `a = 0` or `b = 0`, and is the better of the two fits alone.
///
/// # Errors
/// [`GrowthError`] for unequal lengths, fewer than [`MIN_SIZES`] distinct
/// sizes, a size below 1 or a time that is not positive and finite.
pub fn fit_cost(sizes: &[f64], times: &[f64], growth: Growth) -> Result<CostFit, GrowthError> {
    check(sizes, times)?;
    let m = sizes.len();
    let fixed_column: Vec<f64> = times.iter().map(|t| 1.0 / t).collect();
    let ones = DMatrix::from_element(m, 1, 1.0);
    let relative_rms = |fixed: f64, rate: f64| {
        let sum: f64 = sizes
            .iter()
            .zip(times)
            .map(|(&n, &t)| {
                let fitted = fixed + rate * growth.term(n).unwrap_or(0.0);
                ((fitted - t) / t).powi(2)
            })
            .sum();
        (sum / m as f64).sqrt()
    };
    let fit = |fixed: f64, rate: f64| CostFit {
        growth,
        fixed,
        rate,
        relative_rms: relative_rms(fixed, rate),
    };
    let alone = |column: &[f64]| -> Result<f64, GrowthError> {
        let scale = norm(column);
        let a = DMatrix::from_iterator(m, 1, column.iter().map(|v| v / scale));
        let x = qr(a, ones.clone(), "the timings' column", "ones")?;
        Ok(x[(0, 0)] / scale)
    };
    let fixed_only = fit(alone(&fixed_column)?, 0.0);
    let growth_column: Vec<f64> = match sizes
        .iter()
        .zip(times)
        .map(|(&n, &t)| growth.term(n).map(|f| f / t))
        .collect::<Option<Vec<f64>>>()
    {
        Some(column) => column,
        None => return Ok(fixed_only),
    };
    let rate_only = fit(0.0, alone(&growth_column)?);
    let (s_fixed, s_growth) = (norm(&fixed_column), norm(&growth_column));
    let both = DMatrix::from_fn(m, 2, |i, j| {
        if j == 0 {
            fixed_column[i] / s_fixed
        } else {
            growth_column[i] / s_growth
        }
    });
    let mut candidates = vec![fixed_only, rate_only];
    match qr(both, ones, "the timings' columns", "ones") {
        Ok(x) => {
            let (fixed, rate) = (x[(0, 0)] / s_fixed, x[(1, 0)] / s_growth);
            if fixed >= 0.0 && rate >= 0.0 {
                candidates.push(fit(fixed, rate));
            }
        }
        // Parallel columns: the objective depends on one combination of a
        // and b only, and either fit alone attains its minimum.
        Err(LeastSquaresError::RankDeficient { .. }) => {}
        Err(e) => return Err(e.into()),
    }
    Ok(candidates
        .into_iter()
        .min_by(|x, y| x.relative_rms.total_cmp(&y.relative_rms))
        .unwrap_or(fixed_only))
}

/// Fits every [`Growth`] ([`fit_cost`]) and chooses the one the timings
/// follow.
///
/// The best fit is the one with the smallest relative RMS residual `ρ`.
/// Another growth `g` is tied with it while `ρ_g² < RSS_RATIO · ρ_best²`
/// or `ρ_g < ρ_best + RESOLUTION` ([`RSS_RATIO`], [`RESOLUTION`]). The
/// fixed part alone is chosen when it is tied (no growth term explains the
/// timings clearly better than none, and it has one parameter fewer); else
/// the best growth is chosen if no other is tied, and none ("cannot tell")
/// if one is.
///
/// # Errors
/// As [`fit_cost`].
pub fn choose_growth(sizes: &[f64], times: &[f64]) -> Result<GrowthChoice, GrowthError> {
    let mut fits = [fit_cost(sizes, times, Growth::Constant)?; 4];
    for (fit, growth) in fits.iter_mut().zip(Growth::ALL).skip(1) {
        *fit = fit_cost(sizes, times, growth)?;
    }
    let best = fits
        .iter()
        .map(|f| f.relative_rms)
        .fold(f64::INFINITY, f64::min);
    let tied: Vec<Growth> = fits
        .iter()
        .filter(|f| {
            f.relative_rms.powi(2) < RSS_RATIO * best.powi(2) || f.relative_rms < best + RESOLUTION
        })
        .map(|f| f.growth)
        .collect();
    let chosen = match tied.as_slice() {
        [Growth::Constant, ..] => Some(Growth::Constant),
        [only] => Some(*only),
        _ => None,
    };
    Ok(GrowthChoice { fits, tied, chosen })
}

/// `‖x‖₂`.
fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Checks lengths, values and the number of distinct sizes.
fn check(sizes: &[f64], times: &[f64]) -> Result<(), GrowthError> {
    if sizes.len() != times.len() {
        return Err(ShapeError {
            what: "times, one per size",
            expected: sizes.len(),
            found: times.len(),
        }
        .into());
    }
    for (index, (&size, &time)) in sizes.iter().zip(times).enumerate() {
        // `!(x >= 1)` so that NaN fails too.
        if !(size >= 1.0 && size.is_finite() && time > 0.0 && time.is_finite()) {
            return Err(GrowthError::NotPositive { index, size, time });
        }
    }
    let mut distinct = sizes.to_vec();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.len() < MIN_SIZES {
        return Err(GrowthError::TooFewSizes {
            distinct: distinct.len(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::course::numpy::RandomState;
    use approx::assert_relative_eq;

    /// The least-squares and report sweeps' sizes, 10² … 10⁶.
    const SIZES: [f64; 5] = [1e2, 1e3, 1e4, 1e5, 1e6];
    /// The fixed part of the synthetic timings, s.
    const FIXED: f64 = 0.4;
    /// Their time per sample, s.
    const PER_SAMPLE: f64 = 2.7e-4;
    /// Relative noise of the noisy timings: a few percent, as a shared
    /// machine's.
    const NOISE: f64 = 0.03;
    /// Seeds of the noisy timings.
    const SEEDS: std::ops::Range<u32> = 0..20;

    /// `model(n)` at every size, times `exp(NOISE · z)` with standard
    /// normal `z` from `seed` (exact without a seed).
    fn timings(sizes: &[f64], model: impl Fn(f64) -> f64, seed: Option<u32>) -> Vec<f64> {
        let mut rng = seed.map(RandomState::new);
        sizes
            .iter()
            .map(|&n| {
                let noise = rng.as_mut().map_or(0.0, |r| NOISE * r.standard_normal());
                model(n) * noise.exp()
            })
            .collect()
    }

    fn linear(n: f64) -> f64 {
        FIXED + PER_SAMPLE * n
    }

    /// The same time at 10⁴ samples as [`linear`], growing as n ln n.
    fn linearithmic(n: f64) -> f64 {
        FIXED + PER_SAMPLE / 1e4_f64.ln() * n * n.ln()
    }

    #[test]
    fn exact_linear_timings_give_back_their_fixed_part_and_rate() {
        let choice = choose_growth(&SIZES, &timings(&SIZES, linear, None)).unwrap();
        assert_eq!(choice.chosen, Some(Growth::Linear));
        assert_eq!(choice.tied, [Growth::Linear]);
        let fit = choice.fit(Growth::Linear);
        assert_relative_eq!(fit.fixed, FIXED, max_relative = 1e-9);
        assert_relative_eq!(fit.rate, PER_SAMPLE, max_relative = 1e-9);
        assert!(fit.relative_rms < 1e-12, "{fit:?}");
        assert_eq!(choice.best(), fit);
        assert!(choice.fit(Growth::Linearithmic).relative_rms > RESOLUTION);
    }

    #[test]
    fn n_is_told_from_n_log_n_with_and_without_noise() {
        for seed in std::iter::once(None).chain(SEEDS.map(Some)) {
            let choice = choose_growth(&SIZES, &timings(&SIZES, linear, seed)).unwrap();
            assert_eq!(
                choice.chosen,
                Some(Growth::Linear),
                "seed {seed:?}: {choice:?}"
            );
            let fit = choice.fit(Growth::Linear);
            // Noise of 3 % moves the fitted parts by about as much.
            assert_relative_eq!(fit.fixed, FIXED, max_relative = 0.1);
            assert_relative_eq!(fit.rate, PER_SAMPLE, max_relative = 0.1);
        }
    }

    #[test]
    fn n_log_n_is_told_from_n_with_and_without_noise() {
        for seed in std::iter::once(None).chain(SEEDS.map(Some)) {
            let choice = choose_growth(&SIZES, &timings(&SIZES, linearithmic, seed)).unwrap();
            assert_eq!(
                choice.chosen,
                Some(Growth::Linearithmic),
                "seed {seed:?}: {choice:?}"
            );
        }
    }

    #[test]
    fn n_squared_beside_a_fixed_part_is_told_from_the_others() {
        // The DMP basis sweep's sizes, a millisecond of fixed part.
        let sizes = [10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0];
        for seed in std::iter::once(None).chain(SEEDS.map(Some)) {
            let t = timings(&sizes, |n| 1e-3 + 1.5e-6 * n * n, seed);
            let choice = choose_growth(&sizes, &t).unwrap();
            assert_eq!(choice.chosen, Some(Growth::Quadratic), "seed {seed:?}");
        }
    }

    #[test]
    fn sizes_too_close_together_cannot_tell_n_from_n_log_n() {
        // Over a factor of 2, ln n changes by 10 %: n ln n is nearly a
        // straight line, and either growth fits.
        let sizes = [1000.0, 1200.0, 1400.0, 1600.0, 1800.0, 2000.0];
        for seed in std::iter::once(None).chain(SEEDS.map(Some)) {
            let choice = choose_growth(&sizes, &timings(&sizes, linear, seed)).unwrap();
            assert_eq!(choice.chosen, None, "seed {seed:?}: {choice:?}");
            assert!(choice.is_tied(Growth::Linear) && choice.is_tied(Growth::Linearithmic));
            assert!(!choice.is_tied(Growth::Constant));
        }
    }

    #[test]
    fn a_time_that_does_not_grow_is_a_fixed_part_alone() {
        // Five microseconds whatever the size, as conditioning a ProMP.
        for seed in std::iter::once(None).chain(SEEDS.map(Some)) {
            let choice = choose_growth(&SIZES, &timings(&SIZES, |_| 5e-6, seed)).unwrap();
            assert_eq!(choice.chosen, Some(Growth::Constant), "seed {seed:?}");
            let fit = choice.fit(Growth::Constant);
            assert_eq!(fit.rate, 0.0);
            assert_relative_eq!(fit.fixed, 5e-6, max_relative = 0.05);
        }
    }

    #[test]
    fn the_bounds_hold_where_the_free_fit_would_break_them() {
        // t = n^1.5 is convex: a straight line through it has a negative
        // intercept, so the bounded fit has a = 0 and b from b·n alone.
        let t: Vec<f64> = SIZES.iter().map(|n| 1e-9 * n.powf(1.5)).collect();
        let fit = fit_cost(&SIZES, &t, Growth::Linear).unwrap();
        assert_eq!(fit.fixed, 0.0);
        // b alone minimizes Σ (b n/t − 1)²: b = Σ (n/t) / Σ (n/t)².
        let r: Vec<f64> = SIZES.iter().zip(&t).map(|(n, t)| n / t).collect();
        let b = r.iter().sum::<f64>() / r.iter().map(|v| v * v).sum::<f64>();
        assert_relative_eq!(fit.rate, b, max_relative = 1e-12);
        // The optimum: a small step into a > 0, with b refitted or not, is worse.
        for step in [1e-9, 1e-6] {
            let moved = CostFit { fixed: step, ..fit };
            let rms = |f: &CostFit| {
                let s: f64 = SIZES
                    .iter()
                    .zip(&t)
                    .map(|(&n, &t)| ((f.at(n) - t) / t).powi(2))
                    .sum();
                (s / SIZES.len() as f64).sqrt()
            };
            assert_relative_eq!(rms(&fit), fit.relative_rms, max_relative = 1e-12);
            assert!(rms(&moved) > fit.relative_rms);
        }
    }

    #[test]
    fn bad_timings_are_errors() {
        let t = timings(&SIZES, linear, None);
        assert!(matches!(
            choose_growth(&SIZES, &t[..4]),
            Err(GrowthError::Shape(_))
        ));
        let mut zero = t.clone();
        zero[2] = 0.0;
        assert_eq!(
            fit_cost(&SIZES, &zero, Growth::Linear),
            Err(GrowthError::NotPositive {
                index: 2,
                size: 1e4,
                time: 0.0
            })
        );
        let mut nan = SIZES;
        nan[0] = f64::NAN;
        assert!(matches!(
            fit_cost(&nan, &t, Growth::Linear),
            Err(GrowthError::NotPositive { index: 0, .. })
        ));
        let twice = [1e2, 1e2, 1e3, 1e3];
        let e = choose_growth(&twice, &t[..4]).unwrap_err();
        assert_eq!(e, GrowthError::TooFewSizes { distinct: 2 });
        assert_eq!(
            e.to_string(),
            "2 distinct sizes cannot compare growths: a fit needs at least 3"
        );
    }
}
