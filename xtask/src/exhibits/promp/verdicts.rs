//! The sentences of the ProMP chapter that judge its numbers (Problem
//! 2.2 g–i): how each fit reproduces the demonstrations, how the three
//! basis sizes compare, and what conditioning on the via point does. Each
//! reads measurements of [`rlbook::promp::homework`] and chooses its wording
//! by thresholds stated here.

use rlbook::promp::FitSummary;
use rlbook::promp::results::{N_SAMPLES, SAMPLE_SIGMAS};

/// Judge a fit by its RMSE relative to the demonstrations' mean spread.
pub(super) fn fit_verdict(rmse: f64, spread: f64) -> &'static str {
    let r = rmse / spread;
    if r < 0.05 {
        "reproduces every demonstration closely: the fit error is a small fraction of the spread between demonstrations, so the band describes the demonstrations themselves"
    } else if r < 0.25 {
        "follows the demonstrations, but its fit error is no longer small against the spread between demonstrations"
    } else {
        "is too coarse for the demonstrations: its fit error is comparable to the spread between demonstrations, so neither the mean nor the band describes them"
    }
}

/// Question h's comparison, from the RMSEs, the centre spacing against the
/// demonstrations' half period, and the band's error against `spread_max`,
/// the largest std across the demonstrations.
pub(super) fn h_analysis(fits: &[&FitSummary], half_period: f64, spread_max: f64) -> String {
    let fine: Vec<String> = fits
        .iter()
        .filter(|f| f.centre_spacing < half_period)
        .map(|f| format!("$N$ = {}", f.n_basis))
        .collect();
    let monotone = fits.windows(2).all(|w| w[0].rmse <= w[1].rmse);
    let mut s = String::new();
    if monotone {
        s.push_str("Fewer basis functions fit worse at every step. ");
    } else {
        s.push_str("The fit error does not grow steadily as basis functions are removed. ");
    }
    if !fine.is_empty() {
        s.push_str(&format!(
            "With {} the centres are closer together than the demonstrations' turning points, so each half-oscillation gets at least one basis function. ",
            fine.join(" and ")
        ));
    }
    for f in fits {
        let mut clauses = Vec::new();
        if f.centre_spacing >= half_period {
            clauses.push("the centres are farther apart than two turning points, and a weighted sum of such sparse bumps cannot follow the oscillation");
        }
        if f.travel_ratio < 0.8 {
            clauses.push("the mean flattens the movement, travelling a clearly shorter path than the demonstrations' average");
        }
        if f.max_std_gap > 0.25 * spread_max {
            clauses.push("the band's width is off, in places by a quarter or more of the demonstrations' largest spread");
        }
        if let Some((last, rest)) = clauses.split_last() {
            let joined = if rest.is_empty() {
                (*last).to_string()
            } else {
                format!("{}; and {last}", rest.join("; "))
            };
            s.push_str(&format!("With $N$ = {}, {joined}. ", f.n_basis));
        }
    }
    s.trim_end().to_string()
}

/// Question i's analysis, from how surprising the via point is, how far the
/// narrowing reaches and where the samples pass.
pub(super) fn conditioning_verdict(
    prior_z: f64,
    prior_var_over_obs: f64,
    start_ratio: f64,
    far_ratio: f64,
    sample_dev_sigmas: f64,
) -> String {
    let mut s = String::new();
    s.push_str(if prior_z.abs() <= 1.0 {
        "The via point lies within one prior standard deviation of the prior mean: the demonstrations make it a likely position, so conditioning selects among them rather than forcing a new movement. "
    } else if prior_z.abs() <= 2.0 {
        "The via point lies between one and two prior standard deviations from the prior mean: plausible, but only the more extreme demonstrations pass there. "
    } else {
        "The via point lies more than two prior standard deviations from the prior mean: the demonstrations hardly support it, and the conditioned movement is an extrapolation. "
    });
    s.push_str(if prior_var_over_obs > 10.0 {
        "At the via point the band collapses to the observation's own uncertainty: the prior variance there is far larger than the via point's, so the observation decides. "
    } else {
        "At the via point the band narrows to a compromise between the prior's uncertainty and the observation's, as both variances are of similar size. "
    });
    if far_ratio < 0.9 || start_ratio < 0.9 {
        s.push_str("The band narrows far from the via point as well, because the weights are correlated: the demonstrations differ mainly by a common offset and a frequency, so knowing the position at one time tells much about the others. ");
    } else {
        s.push_str("Far from the via point the band keeps its prior width: there the weights are nearly uncorrelated with the observed position. ");
    }
    s.push_str(&if sample_dev_sigmas <= SAMPLE_SIGMAS {
        format!(
            "All sampled trajectories pass within {SAMPLE_SIGMAS} conditioned standard deviations \
             of the via point."
        )
    } else {
        format!(
            "Some sampled trajectories miss the via point by more than {SAMPLE_SIGMAS} conditioned \
             standard deviations, more than {N_SAMPLES} draws should."
        )
    });
    s
}
