//! Everything the ProMP chapter reports (Problem 2.2 f–i), in one pure function.
//!
//! [`homework`] builds the N = 30 basis (f), learns ProMPs with N = 30, 20
//! and 10 basis functions and measures how well each reproduces the 45
//! demonstrations (g, h), and conditions the N = 30 ProMP on the via point
//! y* = 3 at index 1150 (t = 2.302 s) with variance 0.0002, sampling 10
//! trajectories from the result (i). Next to the measurements it states the
//! facts the chapter's wording depends on (`{{#if promp.…}}`), each judged
//! against a threshold named below. The returned [`ProMpResults`] serializes
//! to the chapter's `{{res promp.…}}` keys; its field names are stable.

use serde::Serialize;

use super::{At, ProMp, ProMpBasis, ProMpError, fit_weights};
use crate::course::imitation::DemoSet;

/// Basis sizes of questions g and h, in the order reported.
pub const HOMEWORK_BASIS_SIZES: [usize; 3] = [30, 20, 10];
/// Grid index of the via point (question i); t = 2.302 s on the course grid.
pub const VIA_INDEX: usize = 1150;
/// Via-point position y*.
pub const VIA_POSITION: f64 = 3.0;
/// Via-point variance Σ_y*.
pub const VIA_VARIANCE: f64 = 0.0002;
/// Number of trajectories sampled from the conditioned ProMP.
pub const N_SAMPLES: usize = 10;
/// "Far from the via point" means more than this from it, s.
pub const FAR_FROM_VIA: f64 = 0.5;
/// A sample passes the via point when it lies within this many conditioned
/// standard deviations of it: ten normal draws all do with probability
/// 0.997¹⁰ ≈ 97 %.
pub const SAMPLE_SIGMAS: f64 = 3.0;

/// How closely the conditioned standard deviation at the via point, from
/// the full covariance update, must match the scalar formula to count as the
/// same. The update subtracts nearly equal numbers there (the homework's
/// prior variance is about 2000 times the observation's), which leaves a
/// relative round-off of a few 10⁻⁸; one part in a million fails only when
/// the update is wrong.
pub const FORMULA_AGREEMENT: f64 = 1e-6;
/// A fit whose RMSE is below this fraction of the demonstrations' mean
/// spread reproduces them closely.
pub const CLOSE_FIT_RATIO: f64 = 0.05;
/// A fit whose RMSE is this fraction of the demonstrations' mean spread or
/// more is too coarse for them.
pub const COARSE_FIT_RATIO: f64 = 0.25;
/// A mean trajectory whose path is shorter than this fraction of the
/// demonstrations' average path flattens the movement.
pub const FLAT_TRAVEL_RATIO: f64 = 0.8;
/// A band whose 1σ differs somewhere from the demonstrations' std by more
/// than this fraction of their largest std has the wrong width.
pub const BAND_GAP_FRACTION: f64 = 0.25;
/// A via point within this many prior standard deviations of the prior
/// mean is a likely position.
pub const LIKELY_Z: f64 = 1.0;
/// A via point within this many prior standard deviations of the prior
/// mean is plausible; beyond it, conditioning extrapolates.
pub const PLAUSIBLE_Z: f64 = 2.0;
/// When the prior variance at the via point exceeds the observation's
/// variance by more than this factor, the observation decides the
/// conditioned position.
pub const DECISIVE_VARIANCE_RATIO: f64 = 10.0;
/// A band that keeps less than this fraction of its prior width after
/// conditioning has narrowed.
pub const NARROWED_STD_RATIO: f64 = 0.9;

/// The whole chapter's numbers and series. Keys under `promp.` in
/// results.json; the series stay out of it (they are in the figures' CSV).
#[derive(Debug, Clone, Serialize)]
pub struct ProMpResults {
    /// Time grid, s (`t` column of every figure).
    #[serde(skip)]
    pub t: Vec<f64>,
    /// End time T of the demonstrations, s (the last grid point).
    pub t_end: f64,
    /// Number of demonstrations.
    pub n_demos: usize,
    /// The demonstrations, `demos[i][k]` (columns `demo_1 …` of the fit figures), rad.
    #[serde(skip)]
    pub demos: Vec<Vec<f64>>,
    /// RBF bandwidth b, s.
    pub bandwidth: f64,
    /// Median time between successive turning points of a demonstration, s:
    /// the finest feature the basis has to resolve.
    pub demo_half_period: f64,
    /// Question f: the N = 30 basis.
    pub basis: BasisSeries,
    /// Questions g: the fit with N = 30.
    pub n30: FitSummary,
    /// Question h: the fit with N = 20.
    pub n20: FitSummary,
    /// Question h: the fit with N = 10.
    pub n10: FitSummary,
    /// `n10.rmse / n30.rmse`.
    pub rmse_ratio_10_to_30: f64,
    /// The RMSE never falls as basis functions are removed
    /// (N = 30, 20, 10 in turn).
    pub rmse_grows_steadily: bool,
    /// The largest std across the demonstrations over time, rad.
    #[serde(skip)]
    pub demo_std_max: f64,
    /// Question i: the via-point conditioning.
    pub conditioning: ConditioningSummary,
}

/// The basis functions as series (figure `promp-basis`).
#[derive(Debug, Clone, Serialize)]
pub struct BasisSeries {
    /// Number of functions N.
    pub n: usize,
    /// Centres c_j, s.
    pub centres: Vec<f64>,
    /// `phi[j][k]` = φ_j(t_k) (CSV columns `phi_1 … phi_N`).
    #[serde(skip)]
    pub phi: Vec<Vec<f64>>,
    /// max_k |Σ_j φ_j(t_k) − 1|.
    pub max_row_sum_error: f64,
}

/// One ProMP fitted with N basis functions and how well it fits.
#[derive(Debug, Clone, Serialize)]
pub struct FitSummary {
    /// Number of basis functions N.
    pub n_basis: usize,
    /// Distance between neighbouring centres, s.
    pub centre_spacing: f64,
    /// cond(ΦᵀΦ) = (σ_max/σ_min)² of the basis matrix.
    pub cond_normal_matrix: f64,
    /// μ_w.
    pub mean_weights: Vec<f64>,
    /// Largest |w| over all demonstrations' weights.
    pub max_abs_weight: f64,
    /// Largest |w_NE − w_QR| when the normal equations are solved by
    /// Cholesky instead of QR (`None` if that Cholesky fails).
    pub normal_equations_weight_gap: Option<f64>,
    /// Largest |Φw_NE − Φw_QR| over all demonstrations and times, rad.
    pub normal_equations_trajectory_gap: Option<f64>,
    /// Mean trajectory Φμ_w (CSV column `mean`), rad.
    #[serde(skip)]
    pub mean: Vec<f64>,
    /// One-σ trajectory std sqrt(diag(ΦΣ_wΦᵀ)) (CSV column `std`), rad.
    #[serde(skip)]
    pub std: Vec<f64>,
    /// RMSE of Φw_i against demo i over all demos and times, rad.
    pub rmse: f64,
    /// 1-based number of the worst-fitted demonstration.
    pub worst_demo: usize,
    /// That demonstration's RMSE, rad.
    pub worst_demo_rmse: f64,
    /// Largest pointwise |Φw_i − y_i|, rad.
    pub max_abs_error: f64,
    /// Time where the band is widest, s.
    pub widest_band_t: f64,
    /// The std there, rad.
    pub widest_band_std: f64,
    /// max_k |std_k − sample std of the demos at t_k| (ddof = 1), rad.
    pub max_std_gap: f64,
    /// Path length Σ_k |Δ mean_k| of the mean trajectory over that of the
    /// demonstrations' average: below 1 when the mean flattens the movement.
    pub travel_ratio: f64,
    /// The demonstrations' std averaged over time, rad: the spread a fit's
    /// error is judged against.
    #[serde(skip)]
    pub spread: f64,
    /// The RMSE is below [`CLOSE_FIT_RATIO`] of the spread: the band
    /// describes the demonstrations themselves.
    pub reproduces_closely: bool,
    /// The RMSE is [`COARSE_FIT_RATIO`] of the spread or more: neither the
    /// mean nor the band describes the demonstrations.
    pub too_coarse: bool,
    /// The centres are closer together than the demonstrations' median
    /// time between turning points, so every half-oscillation gets a basis
    /// function.
    pub centres_resolve_oscillation: bool,
    /// The mean's path is shorter than [`FLAT_TRAVEL_RATIO`] of the
    /// demonstrations' average path.
    pub flattens_movement: bool,
    /// The band's 1σ is off somewhere by more than [`BAND_GAP_FRACTION`] of
    /// the demonstrations' largest std.
    pub band_width_off: bool,
    /// Any of the three shortcomings: the centres do not resolve the
    /// oscillation, the mean flattens the movement, or the band's width is off.
    pub has_shortcoming: bool,
}

/// Conditioning the N = 30 ProMP on a via point (figure `promp-conditioned`).
#[derive(Debug, Clone, Serialize)]
pub struct ConditioningSummary {
    /// Grid index of the via point.
    pub index: usize,
    /// Its time, s.
    pub t: f64,
    /// y*, rad.
    pub y_star: f64,
    /// Σ_y*, rad².
    pub var: f64,
    /// Prior mean trajectory (CSV `prior_mean`), rad.
    #[serde(skip)]
    pub prior_mean: Vec<f64>,
    /// Prior one-σ (CSV `prior_std`), rad.
    #[serde(skip)]
    pub prior_std: Vec<f64>,
    /// Conditioned mean trajectory (CSV `cond_mean`), rad.
    #[serde(skip)]
    pub cond_mean: Vec<f64>,
    /// Conditioned one-σ (CSV `cond_std`), rad.
    #[serde(skip)]
    pub cond_std: Vec<f64>,
    /// Prior mean at the via point, rad.
    pub prior_mean_at_via: f64,
    /// Prior std at the via point, rad.
    pub prior_std_at_via: f64,
    /// (y* − prior mean) / prior std at the via point.
    pub prior_z: f64,
    /// |prior_z|, for prose that says whether y* lies above or below the
    /// prior mean.
    pub prior_z_abs: f64,
    /// y* lies at or above the prior mean (`prior_z ≥ 0`).
    pub via_above_prior_mean: bool,
    /// y* lies within [`LIKELY_Z`] prior standard deviations of the prior mean.
    pub via_is_likely: bool,
    /// y* lies within [`PLAUSIBLE_Z`] prior standard deviations of the prior mean.
    pub via_is_plausible: bool,
    /// The prior variance at the via point exceeds Σ_y* by more than
    /// [`DECISIVE_VARIANCE_RATIO`]: the band collapses to the observation's
    /// own uncertainty.
    pub observation_decides: bool,
    /// Conditioned mean at the via point, rad.
    pub cond_mean_at_via: f64,
    /// Conditioned std at the via point, rad.
    pub cond_std_at_via: f64,
    /// sqrt(σ²Σ_y*/(σ² + Σ_y*)), σ the prior std there: what it must be, rad.
    pub expected_cond_std_at_via: f64,
    /// `cond_std_at_via` matches `expected_cond_std_at_via` within
    /// [`FORMULA_AGREEMENT`], relatively.
    pub cond_std_matches_formula: bool,
    /// Mean shift at the first grid point, cond − prior, rad.
    pub mean_shift_at_start: f64,
    /// cond std / prior std at the first grid point.
    pub std_ratio_at_start: f64,
    /// What "far" means below: |t − t*| greater than this, s.
    pub far_distance: f64,
    /// The smallest cond std / prior std far from the via point.
    pub min_std_ratio_far: f64,
    /// Where that happens, s.
    pub min_std_ratio_far_t: f64,
    /// The band keeps less than [`NARROWED_STD_RATIO`] of its prior width at
    /// the start or somewhere far from the via point.
    pub narrows_far_from_via: bool,
    /// Most negative eigenvalue of the conditioned Σ_w (clamped to 0 when sampling).
    pub cond_min_eigenvalue: f64,
    /// Largest eigenvalue of the conditioned Σ_w.
    pub cond_max_eigenvalue: f64,
    /// N ε λ_max: eigenvalues below this are round-off and set to 0 when sampling.
    pub eigenvalue_roundoff_level: f64,
    /// Number of sampled trajectories K.
    pub n_samples: usize,
    /// The sampled trajectories (CSV `sample_1 … sample_10`), rad.
    #[serde(skip)]
    pub samples: Vec<Vec<f64>>,
    /// max_i |sample_i(t*) − y*|, rad.
    pub samples_max_dev_at_via: f64,
    /// [`SAMPLE_SIGMAS`]: how many conditioned standard deviations a sample
    /// may miss the via point by.
    pub sample_sigmas: f64,
    /// Every sample passes within [`SAMPLE_SIGMAS`] conditioned standard
    /// deviations of the via point.
    pub samples_pass_via: bool,
}

/// Compute everything the ProMP chapter needs from the 45 demonstrations.
///
/// `normal` supplies standard normal draws for the 10 samples (N·10 draws).
///
/// # Errors
/// Demonstrations a ProMP cannot be learned from (see [`ProMp::imitate`]),
/// or a grid too short for the via index 1150.
pub fn homework(
    demos: &DemoSet,
    normal: &mut dyn FnMut() -> f64,
) -> Result<ProMpResults, ProMpError> {
    let t = demos.t.clone();
    let demo_half_period = median_turning_point_spacing(demos);
    let [n30, n20, n10] = HOMEWORK_BASIS_SIZES.map(|n| fit_summary(demos, n, demo_half_period));
    let (n30, n20, n10) = (n30?, n20?, n10?);

    let basis = ProMpBasis::homework(&t, 30)?;
    let phi = basis.phi();
    let max_row_sum_error = phi
        .row_iter()
        .map(|r| (r.sum() - 1.0).abs())
        .fold(0.0, f64::max);
    let basis_series = BasisSeries {
        n: basis.len(),
        centres: basis.centres().to_vec(),
        phi: phi.column_iter().map(|c| c.as_slice().to_vec()).collect(),
        max_row_sum_error,
    };

    let prior = ProMp::imitate(basis, demos)?;
    let conditioning = conditioning_summary(&prior, normal)?;

    let rmse_ratio_10_to_30 = n10.rmse / n30.rmse;
    let rmse_grows_steadily = never_falls(&[n30.rmse, n20.rmse, n10.rmse]);
    let demo_std_max = sample_std_over_demos(demos).into_iter().fold(0.0, f64::max);
    Ok(ProMpResults {
        n_demos: demos.q.len(),
        demos: demos.q.clone(),
        t_end: *t.last().expect("a ProMP grid is never empty"),
        bandwidth: prior.basis().bandwidth(),
        demo_half_period,
        t,
        basis: basis_series,
        n30,
        n20,
        n10,
        rmse_ratio_10_to_30,
        rmse_grows_steadily,
        demo_std_max,
        conditioning,
    })
}

/// Fit N basis functions and measure the fit against the demonstrations,
/// whose median time between turning points is `demo_half_period`.
fn fit_summary(demos: &DemoSet, n: usize, demo_half_period: f64) -> Result<FitSummary, ProMpError> {
    let basis = ProMpBasis::homework(&demos.t, n)?;
    let weights = fit_weights(&basis, demos)?;
    let fitted = basis.phi() * &weights;
    let n_t = demos.t.len();

    let mut total_sq = 0.0;
    let mut max_abs_error: f64 = 0.0;
    let mut worst = (0, 0.0);
    for (i, q) in demos.q.iter().enumerate() {
        let sq: f64 = q
            .iter()
            .enumerate()
            .map(|(k, &y)| {
                let e = fitted[(k, i)] - y;
                max_abs_error = max_abs_error.max(e.abs());
                e * e
            })
            .sum();
        total_sq += sq;
        let rmse_i = (sq / n_t as f64).sqrt();
        if rmse_i > worst.1 {
            worst = (i, rmse_i);
        }
    }
    let rmse = (total_sq / (n_t * demos.q.len()) as f64).sqrt();

    let sv = crate::linalg::singular_values(basis.phi().clone(), "the ProMP basis matrix Φ")
        .map_err(ProMpError::Numerics)?;
    let cond_normal_matrix = (sv.max() / sv.min()).powi(2);
    let centre_spacing = basis
        .centres()
        .get(1)
        .map_or(0.0, |c1| c1 - basis.centres()[0]);
    let max_abs_weight = weights.amax();
    let (normal_equations_weight_gap, normal_equations_trajectory_gap) =
        normal_equations_gaps(&basis, demos, &weights).unzip();

    let promp = ProMp::from_weights(basis, &weights)?;
    let mean = promp.mean_trajectory();
    let std = promp.std_trajectory();
    let (k_wide, widest_band_std) = argmax(&std);
    let demo_std = sample_std_over_demos(demos);
    let max_std_gap = std
        .iter()
        .zip(&demo_std)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let spread = demo_std.iter().sum::<f64>() / n_t as f64;
    let spread_max = demo_std.iter().copied().fold(0.0, f64::max);
    let demo_mean: Vec<f64> = (0..n_t)
        .map(|k| demos.q.iter().map(|q| q[k]).sum::<f64>() / demos.q.len() as f64)
        .collect();
    let travel_ratio = path_length(&mean) / path_length(&demo_mean);
    let centres_resolve_oscillation = centre_spacing < demo_half_period;
    let flattens_movement = flattens(travel_ratio);
    let band_width_off = band_is_off(max_std_gap, spread_max);

    Ok(FitSummary {
        n_basis: n,
        centre_spacing,
        cond_normal_matrix,
        mean_weights: promp.mean().as_slice().to_vec(),
        max_abs_weight,
        normal_equations_weight_gap,
        normal_equations_trajectory_gap,
        mean,
        std,
        rmse,
        worst_demo: worst.0 + 1,
        worst_demo_rmse: worst.1,
        max_abs_error,
        widest_band_t: demos.t[k_wide],
        widest_band_std,
        max_std_gap,
        travel_ratio,
        spread,
        reproduces_closely: fits_closely(rmse, spread),
        too_coarse: is_too_coarse(rmse, spread),
        centres_resolve_oscillation,
        flattens_movement,
        band_width_off,
        has_shortcoming: !centres_resolve_oscillation || flattens_movement || band_width_off,
    })
}

/// How far the textbook route, `ΦᵀΦ w = Φᵀ y` by Cholesky, lands from the
/// QR weights, in weights and in trajectories. Only for the report: it
/// shows why weights are not comparable across solvers but trajectories are.
fn normal_equations_gaps(
    basis: &ProMpBasis,
    demos: &DemoSet,
    w_qr: &nalgebra::DMatrix<f64>,
) -> Option<(f64, f64)> {
    let phi = basis.phi();
    let y = nalgebra::DMatrix::from_fn(demos.t.len(), demos.q.len(), |k, i| demos.q[i][k]);
    let w_ne = (phi.transpose() * phi)
        .cholesky()?
        .solve(&(phi.transpose() * y));
    Some(((&w_ne - w_qr).amax(), (phi * (&w_ne - w_qr)).amax()))
}

/// Condition the prior on the homework's via point and sample from the result.
fn conditioning_summary(
    prior: &ProMp,
    normal: &mut dyn FnMut() -> f64,
) -> Result<ConditioningSummary, ProMpError> {
    let at = At::Index(VIA_INDEX);
    let cond = prior.condition_position(at, VIA_POSITION, VIA_VARIANCE)?;
    let t = prior.basis().t();
    let (prior_mean_at_via, prior_std_at_via) = prior.marginal(at)?;
    let (cond_mean_at_via, cond_std_at_via) = cond.marginal(at)?;
    let prior_var = prior_std_at_via.powi(2);
    let expected_cond_std_at_via = (prior_var * VIA_VARIANCE / (prior_var + VIA_VARIANCE)).sqrt();
    let prior_z = (VIA_POSITION - prior_mean_at_via) / prior_std_at_via;

    let prior_mean = prior.mean_trajectory();
    let prior_std = prior.std_trajectory();
    let cond_mean = cond.mean_trajectory();
    let cond_std = cond.std_trajectory();
    let t_via = t[VIA_INDEX];
    let (min_std_ratio_far, min_std_ratio_far_t) = (0..t.len())
        .filter(|&k| (t[k] - t_via).abs() > FAR_FROM_VIA && prior_std[k] > 0.0)
        .map(|k| (cond_std[k] / prior_std[k], t[k]))
        .fold(
            (f64::INFINITY, f64::NAN),
            |a, b| if b.0 < a.0 { b } else { a },
        );

    let eig = crate::linalg::symmetric_eigen(cond.cov().clone(), "the conditioned covariance")
        .map_err(ProMpError::Numerics)?
        .eigenvalues;
    let samples = cond.sample_trajectories(N_SAMPLES, normal)?;
    let samples_max_dev_at_via = samples
        .iter()
        .map(|s| (s[VIA_INDEX] - VIA_POSITION).abs())
        .fold(0.0, f64::max);

    let std_ratio_at_start = cond_std[0] / prior_std[0];
    let narrows_far_from_via = has_narrowed(std_ratio_at_start) || has_narrowed(min_std_ratio_far);
    Ok(ConditioningSummary {
        index: VIA_INDEX,
        t: t_via,
        y_star: VIA_POSITION,
        var: VIA_VARIANCE,
        mean_shift_at_start: cond_mean[0] - prior_mean[0],
        std_ratio_at_start,
        prior_mean,
        prior_std,
        cond_mean,
        cond_std,
        prior_mean_at_via,
        prior_std_at_via,
        prior_z,
        prior_z_abs: prior_z.abs(),
        via_above_prior_mean: prior_z >= 0.0,
        via_is_likely: within_sigmas(prior_z, LIKELY_Z),
        via_is_plausible: within_sigmas(prior_z, PLAUSIBLE_Z),
        observation_decides: observation_dominates(prior_var, VIA_VARIANCE),
        cond_mean_at_via,
        cond_std_at_via,
        expected_cond_std_at_via,
        cond_std_matches_formula: (cond_std_at_via - expected_cond_std_at_via).abs()
            <= FORMULA_AGREEMENT * expected_cond_std_at_via,
        far_distance: FAR_FROM_VIA,
        min_std_ratio_far,
        min_std_ratio_far_t,
        narrows_far_from_via,
        cond_min_eigenvalue: eig.min(),
        cond_max_eigenvalue: eig.max(),
        eigenvalue_roundoff_level: eig.len() as f64 * f64::EPSILON * eig.amax(),
        n_samples: samples.len(),
        samples,
        samples_max_dev_at_via,
        sample_sigmas: SAMPLE_SIGMAS,
        samples_pass_via: within_sigmas(samples_max_dev_at_via / cond_std_at_via, SAMPLE_SIGMAS),
    })
}

/// A fit with this RMSE against demonstrations of this mean spread
/// reproduces them closely ([`CLOSE_FIT_RATIO`]).
fn fits_closely(rmse: f64, spread: f64) -> bool {
    rmse / spread < CLOSE_FIT_RATIO
}

/// A fit with this RMSE is too coarse for demonstrations of this mean
/// spread ([`COARSE_FIT_RATIO`]).
fn is_too_coarse(rmse: f64, spread: f64) -> bool {
    rmse / spread >= COARSE_FIT_RATIO
}

/// A mean whose path is this fraction of the demonstrations' average path
/// flattens the movement ([`FLAT_TRAVEL_RATIO`]).
fn flattens(travel_ratio: f64) -> bool {
    travel_ratio < FLAT_TRAVEL_RATIO
}

/// A band off by `max_std_gap` somewhere has the wrong width for
/// demonstrations whose largest std is `spread_max` ([`BAND_GAP_FRACTION`]).
fn band_is_off(max_std_gap: f64, spread_max: f64) -> bool {
    max_std_gap > BAND_GAP_FRACTION * spread_max
}

/// `z` standard deviations lie within `sigmas` of the mean, on either side.
fn within_sigmas(z: f64, sigmas: f64) -> bool {
    z.abs() <= sigmas
}

/// The observation's variance is so much smaller than the prior's that it
/// decides the conditioned position ([`DECISIVE_VARIANCE_RATIO`]).
fn observation_dominates(prior_var: f64, observation_var: f64) -> bool {
    prior_var / observation_var > DECISIVE_VARIANCE_RATIO
}

/// A band that keeps this fraction of its prior width has narrowed
/// ([`NARROWED_STD_RATIO`]).
fn has_narrowed(std_ratio: f64) -> bool {
    std_ratio < NARROWED_STD_RATIO
}

/// Each value at least its predecessor.
fn never_falls(values: &[f64]) -> bool {
    values.windows(2).all(|w| w[0] <= w[1])
}

/// `Σ_k |y_{k+1} − y_k|`.
fn path_length(y: &[f64]) -> f64 {
    y.windows(2).map(|w| (w[1] - w[0]).abs()).sum()
}

/// Index and value of the largest entry.
fn argmax(v: &[f64]) -> (usize, f64) {
    v.iter()
        .copied()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a })
}

/// Sample std (ddof = 1) over the demonstrations at every time.
fn sample_std_over_demos(demos: &DemoSet) -> Vec<f64> {
    let m = demos.q.len() as f64;
    (0..demos.t.len())
        .map(|k| {
            let mean = demos.q.iter().map(|q| q[k]).sum::<f64>() / m;
            let var = demos.q.iter().map(|q| (q[k] - mean).powi(2)).sum::<f64>() / (m - 1.0);
            var.sqrt()
        })
        .collect()
}

/// Median time between successive strict turning points (local extrema) of
/// every demonstration, s; 0 when no demonstration turns twice.
fn median_turning_point_spacing(demos: &DemoSet) -> f64 {
    let mut gaps = Vec::new();
    for q in &demos.q {
        let turns: Vec<f64> = (1..q.len().saturating_sub(1))
            .filter(|&k| (q[k] - q[k - 1]) * (q[k + 1] - q[k]) < 0.0)
            .map(|k| demos.t[k])
            .collect();
        gaps.extend(turns.windows(2).map(|w| w[1] - w[0]));
    }
    if gaps.is_empty() {
        return 0.0;
    }
    gaps.sort_by(f64::total_cmp);
    gaps[gaps.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fit_is_close_below_five_percent_of_the_spread_and_coarse_from_a_quarter() {
        let spread = 0.2;
        assert!(fits_closely(0.009, spread));
        assert!(!fits_closely(0.011, spread));
        assert!(!is_too_coarse(0.049, spread));
        assert!(is_too_coarse(0.06, spread));
        // Between the two, a fit is neither close nor coarse.
        assert!(!fits_closely(0.03, spread) && !is_too_coarse(0.03, spread));
    }

    #[test]
    fn the_mean_flattens_below_eight_tenths_of_the_path() {
        assert!(flattens(0.79));
        assert!(!flattens(0.81));
    }

    #[test]
    fn the_band_is_off_beyond_a_quarter_of_the_largest_spread() {
        assert!(band_is_off(0.26, 1.0));
        assert!(!band_is_off(0.24, 1.0));
    }

    #[test]
    fn a_via_point_is_likely_within_one_sigma_and_plausible_within_two() {
        for z in [0.5, -1.0] {
            assert!(within_sigmas(z, LIKELY_Z), "{z}");
        }
        for z in [1.5, -1.01] {
            assert!(!within_sigmas(z, LIKELY_Z), "{z}");
            assert!(within_sigmas(z, PLAUSIBLE_Z), "{z}");
        }
        assert!(!within_sigmas(-2.5, PLAUSIBLE_Z));
    }

    #[test]
    fn the_observation_decides_beyond_ten_times_its_variance() {
        assert!(observation_dominates(0.42, 0.0002));
        assert!(!observation_dominates(0.0019, 0.0002));
    }

    #[test]
    fn a_band_has_narrowed_below_nine_tenths_of_its_width() {
        assert!(has_narrowed(0.89));
        assert!(!has_narrowed(0.91));
    }

    #[test]
    fn an_error_that_never_falls_may_stay_equal() {
        assert!(never_falls(&[0.007, 0.04, 0.5]));
        assert!(never_falls(&[0.1, 0.1, 0.2]));
        assert!(!never_falls(&[0.007, 0.5, 0.04]));
    }
}
