//! Summary statistics of sampled signals, each written once.
//!
//! The verdicts of every chapter judge signals by a few numbers: the root
//! mean square of a tracking error (Problems 2.2 b–d), the largest magnitude
//! of a torque, the coefficient of determination R² and the lag-1
//! autocorrelation of a model's residuals (Problem 2.1 e), and the slope of a
//! log–log line (the appendix on cost). They are defined here, for slices or
//! iterators of `f64`, in the order of summation the book's numbers were
//! computed in. How a measured cost grows with its size, a fixed part plus a
//! growth term, is fitted in [`growth`].
//!
//! # References
//! - G. E. P. Box, G. M. Jenkins, G. C. Reinsel and G. M. Ljung, *Time Series
//!   Analysis: Forecasting and Control*, 5th ed., 2015, §2.1 (the sample
//!   autocorrelation and its `2/√n` band for white noise).

pub mod growth;

/// `Σ x / n`; NaN for no values.
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// `√(Σ x² / n)`; NaN for no values.
pub fn rms(values: impl IntoIterator<Item = f64>) -> f64 {
    let (sum, n) = values
        .into_iter()
        .fold((0.0, 0usize), |(sum, n), x| (sum + x * x, n + 1));
    (sum / n as f64).sqrt()
}

/// `max |x|`; 0 for no values.
pub fn max_abs<'a>(values: impl IntoIterator<Item = &'a f64>) -> f64 {
    values.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// `(min x, max x)`; `(∞, −∞)` for no values. NaN values are skipped.
pub fn min_max(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// `max x − min x`.
pub fn range(x: &[f64]) -> f64 {
    let (lo, hi) = min_max(x.iter().copied());
    hi - lo
}

/// `R² = 1 − Σ r² / Σ (u − ū)²` of a model whose residuals on `u` are
/// `residual`; NaN when `u` is constant.
pub fn r_squared(u: &[f64], residual: impl IntoIterator<Item = f64>) -> f64 {
    let ubar = mean(u);
    let total: f64 = u.iter().map(|x| (x - ubar).powi(2)).sum();
    let unexplained: f64 = residual.into_iter().map(|x| x * x).sum();
    if !is_round_off(total, u) {
        1.0 - unexplained / total
    } else {
        f64::NAN
    }
}

/// Whether `deviations`, the sum of squared deviations of `x` from its
/// mean, is no more than the mean's own round-off: a constant signal whose
/// mean is not exact in binary (0.1 at every sample) leaves deviations of
/// about n ε |x̄| each, so below `(n ε)² Σ x²` the signal counts as constant.
fn is_round_off(deviations: f64, x: &[f64]) -> bool {
    let raw: f64 = x.iter().map(|v| v * v).sum();
    deviations <= (x.len() as f64 * f64::EPSILON).powi(2) * raw
}

/// The sample autocorrelation at lag one, about the mean r̄:
/// `ρ₁ = Σ (r_k − r̄)(r_{k+1} − r̄) / Σ (r_k − r̄)²`. Near 0 (|ρ₁| < 2/√n)
/// for white noise, near 1 when the residual is a slowly varying unmodelled
/// signal. A constant offset does not count as correlation: it is the mean,
/// which is taken out first (without it, an offset alone would give ρ₁ ≈ 1).
/// 0 for a constant residual.
pub fn lag_one_autocorrelation(r: &[f64]) -> f64 {
    autocorrelation(r, 1)
}

/// The sample autocorrelation at lag `lag`, about the mean, as
/// [`lag_one_autocorrelation`]: `ρ_k = Σ (r_i − r̄)(r_{i+k} − r̄) / Σ (r_i − r̄)²`
/// (0 for a constant residual or a lag beyond the series).
pub fn autocorrelation(r: &[f64], lag: usize) -> f64 {
    let rbar = mean(r);
    let d: Vec<f64> = r.iter().map(|x| x - rbar).collect();
    let energy: f64 = d.iter().map(|x| x * x).sum();
    if is_round_off(energy, r) || lag >= d.len() {
        return 0.0;
    }
    d.iter().zip(&d[lag..]).map(|(a, b)| a * b).sum::<f64>() / energy
}

/// The median, sorting `values` in place: the middle value, or the mean of
/// the two middle values for an even count. NaN for no values.
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Least-squares slope of `y` against `x`, `Σ(x − x̄)(y − ȳ) / Σ(x − x̄)²`;
/// `None` for unequal lengths, fewer than two points or constant `x`.
pub fn slope(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let (mx, my) = (mean(x), mean(y));
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn known_answers() {
        assert_relative_eq!(rms([3.0, -4.0]), 12.5_f64.sqrt());
        assert_eq!(max_abs(&[1.0, -7.5, 2.0]), 7.5);
        assert_eq!(min_max([2.0, -1.0, 5.0]), (-1.0, 5.0));
        assert_eq!(range(&[2.0, -1.0, 5.0]), 6.0);
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
        assert_eq!(median(&mut [5.0, 1.0, 3.0]), 3.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }

    #[test]
    fn r_squared_is_one_for_a_perfect_model_and_zero_for_the_mean() {
        assert_eq!(r_squared(&[1.0, 3.0], [0.0, 0.0]), 1.0);
        // The mean's residuals are the deviations themselves.
        assert_relative_eq!(r_squared(&[1.0, 3.0], [-1.0, 1.0]), 0.0);
        assert!(r_squared(&[2.0, 2.0], [0.0, 0.0]).is_nan());
    }

    #[test]
    fn alternating_signs_are_anticorrelated_and_zero_is_uncorrelated() {
        // Σ r_k r_{k+1} = −3 over Σ r² = 4.
        assert_relative_eq!(lag_one_autocorrelation(&[1.0, -1.0, 1.0, -1.0]), -0.75);
        assert_eq!(lag_one_autocorrelation(&[0.0, 0.0]), 0.0);
        // At lag 2 an alternating series is back in phase: (n − 2)/n.
        assert_relative_eq!(autocorrelation(&[1.0, -1.0, 1.0, -1.0], 2), 0.5);
        assert_relative_eq!(autocorrelation(&[1.0, -1.0, 1.0, -1.0], 0), 1.0);
        assert_eq!(autocorrelation(&[1.0, -1.0, 1.0, -1.0], 4), 0.0);
        // An offset changes nothing: it is the mean, taken out first.
        assert_relative_eq!(
            lag_one_autocorrelation(&[11.0, 9.0, 11.0, 9.0]),
            -0.75,
            epsilon = 1e-15
        );
        assert_eq!(lag_one_autocorrelation(&[5.0, 5.0, 5.0]), 0.0);
        // 0.1 has no exact binary mean: its deviations are round-off, not signal.
        let tenth = vec![0.1; 1000];
        assert_eq!(lag_one_autocorrelation(&tenth), 0.0);
        assert!(r_squared(&tenth, tenth.iter().map(|_| 0.0)).is_nan());
    }

    #[test]
    fn slope_of_a_power_law_on_log_axes_is_its_exponent() {
        let x: Vec<f64> = [1.0_f64, 10.0, 100.0, 1000.0]
            .iter()
            .map(|v| v.log10())
            .collect();
        let y: Vec<f64> = [1.0_f64, 100.0, 1e4, 1e6]
            .iter()
            .map(|v| v.log10())
            .collect();
        assert_relative_eq!(slope(&x, &y).unwrap(), 2.0, epsilon = 1e-12);
        assert_eq!(slope(&[1.0, 1.0], &[0.0, 1.0]), None);
        assert_eq!(slope(&[1.0], &[0.0]), None);
    }
}
