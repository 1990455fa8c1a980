//! Least-squares learning of the Spinbot's inverse dynamics (Problem 2.1 c–f).
//!
//! The homework's model is linear in its parameters, `u = φ(q, q̇, q̈)ᵀ θ`,
//! with `θ = [m1 + m2, m2, (m1 + m2) g]` when gravity is unknown (2.1 c).
//! Stacking every sample gives the overdetermined system `Φ θ ≈ U` (2.1 d),
//! solved here by a singular value decomposition; the masses and `g` are read
//! back from `θ` (2.1 e) and the fit is judged per joint by RMSE, R² and the
//! residuals' autocorrelation (2.1 f), each residual classified by that
//! autocorrelation ([`ResidualKind`]). [`homework`] computes everything the
//! chapter and its figures need, as numbers, series and facts.
//!
//! # References
//!
//! * C. H. An, C. G. Atkeson and J. M. Hollerbach, *Model-Based Control of a
//!   Robot Manipulator*, MIT Press, 1988 (parameters linear in the dynamics).

use crate::stats;

use nalgebra::{DVector, Matrix3, Vector3};
use serde::Serialize;

use crate::spinbot::data::{SAMPLE_PERIOD, SpinbotData, SpinbotParameters};

mod extended;
mod model;
mod truth;

pub use extended::{
    EXTENDED_NAMES, EXTENDED_PARAMETERS, ExtendedModel, IMPROVEMENT_SHARE, R2_ROUNDING,
    extended_system, improves, sign,
};
pub use model::{
    GroupedCovariance, LeastSquaresFit, ModelError, PARAMETERS, THETA_NAMES, THETA_UNITS,
    features_transposed, joint_rows, least_squares, parameters_of, stacked_system, theta_of,
};
pub use truth::{
    DEVIATION_FLOOR, GravityCause, INERTIAL_PARAMETERS, M2Cause, NOTABLE_STANDARD_ERRORS,
    OmittedEffect, TruthExplanation, TruthRecovery,
};

use extended::extended_model;

/// Earth's standard gravity, m/s², the value a plausible model must recover.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Relative deviation of the learned g from [`STANDARD_GRAVITY`] still called
/// plausible. Local gravity varies by only 0.5 % over the Earth's surface, so
/// the band is set by the estimate's uncertainty on 100 noisy samples, not by
/// geography: 5 % accepts a good fit and rejects a wrong model structure.
pub const G_RELATIVE_TOLERANCE: f64 = 0.05;

/// How many standard errors two estimates, or an estimate and the truth, may
/// lie apart and still count as agreeing: a normal deviation exceeds three
/// with probability 0.27 %, so a larger one points to a bias, not to noise.
pub const AGREEMENT_STANDARD_ERRORS: f64 = 3.0;

/// Coefficient of determination from which a joint's fit counts as accurate
/// enough for model-based control: the model explains 95 % of the variance.
pub const R2_ACCEPTABLE: f64 = 0.95;

/// Everything Problem 2.1's chapter shows, under the results key `spinbot`.
///
/// Arrays indexed by joint hold joints 1, 2, 3 in that order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpinbotResults {
    /// Number of samples n.
    pub samples: usize,
    /// Time between samples, s.
    pub sample_period: f64,
    /// Samples per second, `1 / sample_period`, Hz.
    pub sample_rate: f64,
    /// Rows of Φ, 3n.
    pub phi_rows: usize,
    /// Columns of Φ, p.
    pub phi_cols: usize,
    /// Rows of U, 3n.
    pub u_rows: usize,
    /// Learned θ̂ = [m1 + m2 (kg), m2 (kg), (m1 + m2) g (N)].
    pub theta: [f64; PARAMETERS],
    /// Names of θ's entries ([`THETA_NAMES`]).
    pub theta_names: [&'static str; PARAMETERS],
    /// Standard errors of θ̂: square roots of the diagonal of its covariance
    /// with one residual variance per equation
    /// ([`LeastSquaresFit::grouped_covariance`]).
    pub theta_std_error: [f64; PARAMETERS],
    /// Residual standard deviation σ̂_j of each joint's equation, [N, N m, N]
    /// (degrees of freedom n − tr H_jj).
    pub residual_std: [f64; 3],
    /// Condition number σ_max / σ_min of Φ.
    pub condition_number: f64,
    /// Recovered gravity g = θ3 / θ1, m/s².
    pub g: f64,
    /// Recovered m1 = θ1 − θ2, kg.
    pub m1: f64,
    /// Recovered m2 = θ2, kg.
    pub m2: f64,
    /// Standard error of g (first-order propagation of the per-equation
    /// covariance of θ̂), m/s².
    pub g_std_error: f64,
    /// Standard error of m1 (from the same covariance), kg.
    pub m1_std_error: f64,
    /// Standard error of m2, kg.
    pub m2_std_error: f64,
    /// m2 fitted from the u2 equation alone, kg (null when q3, q̇2, q̈2 vanish).
    pub m2_from_u2: f64,
    /// Its standard error, kg.
    pub m2_from_u2_std_error: f64,
    /// m2 fitted from the u3 equation alone, kg.
    pub m2_from_u3: f64,
    /// Its standard error, kg.
    pub m2_from_u3_std_error: f64,
    /// The u2 equation carries m2: its feature `2 q̇3 q̇2 q3 + q3² q̈2` is
    /// not zero at every sample (it is when q3 = 0 throughout).
    pub m2_in_u2: bool,
    /// The u3 equation carries m2: its feature `q̈3 − q3 q̇2²` is not zero
    /// at every sample.
    pub m2_in_u3: bool,
    /// Both equations carry m2, so the two single-equation fits can be
    /// compared.
    pub m2_checkable: bool,
    /// The two can be compared and agree within [`AGREEMENT_STANDARD_ERRORS`]
    /// combined standard errors.
    pub m2_consistent: bool,
    /// The two can be compared and disagree: the model's structure is wrong.
    pub m2_inconsistent: bool,
    /// |m2 from u2 − m2 from u3| in combined standard errors (null when
    /// they cannot be compared).
    pub m2_disagreement_std_errors: f64,
    /// R² of u2 and of u3 with m2 fitted to that equation alone (null where
    /// the equation does not carry m2 or its signal is constant).
    pub m2_single_r2: [f64; 2],
    /// Which of `m2_single_r2` are still below zero (or undefined): even its
    /// own m2 does not make that equation's model better than its mean.
    pub m2_single_r2_negative: [bool; 2],
    /// m1 lies more than [`AGREEMENT_STANDARD_ERRORS`] standard errors below
    /// zero ([`below_zero`]; true when undefined): a negative mass the noise
    /// cannot explain.
    pub m1_below_zero: bool,
    /// The same for m2.
    pub m2_below_zero: bool,
    /// m1 comes out negative, but within [`AGREEMENT_STANDARD_ERRORS`]
    /// standard errors of zero: no evidence either way.
    pub m1_negative_within_noise: bool,
    /// Neither mass is [`below_zero`].
    pub masses_plausible: bool,
    /// |g − 9.80665| ≤ 5 % of 9.80665.
    pub gravity_plausible: bool,
    /// The standard error of g exceeds the tolerance band
    /// [`G_RELATIVE_TOLERANCE`] · [`STANDARD_GRAVITY`]: the data hardly
    /// determine g ([`g_poorly_determined`]).
    pub g_poorly_determined: bool,
    /// [`G_RELATIVE_TOLERANCE`] in percent, for the prose.
    pub g_tolerance_percent: f64,
    /// [`AGREEMENT_STANDARD_ERRORS`], for the chapter's statement of the rule.
    pub agreement_standard_errors: f64,
    /// [`STANDARD_GRAVITY`], the value g is judged against, m/s².
    pub g_reference: f64,
    /// Masses positive, gravity within tolerance, and the two fits of m2 not
    /// in disagreement ([`Self::m2_inconsistent`]).
    pub model_plausible: bool,
    /// The file's ground truth ({m1, m2, g}), null for the course's file.
    pub truth: Option<SpinbotParameters>,
    /// Relative errors of the recovered [m1, m2, g] against the truth; null without truth.
    pub truth_relative_error: Option<[f64; 3]>,
    /// Every recovered constant lies within [`AGREEMENT_STANDARD_ERRORS`] of
    /// its standard errors from the truth ([`agrees_with_truth`]); null
    /// without truth.
    pub agrees_with_truth: Option<bool>,
    /// The errors of m1, m2, g split by the effects the file's truth
    /// declares beyond the homework's model; null without truth.
    pub explanation: Option<TruthExplanation>,
    /// Root-mean-square error per joint, [N, N m, N].
    pub rmse: [f64; 3],
    /// Coefficient of determination per joint (NaN, serialized null, for a constant signal).
    pub r2: [f64; 3],
    /// Lag-1 autocorrelation of the residuals per joint.
    pub residual_autocorrelation: [f64; 3],
    /// 2/√n: autocorrelation above it marks a systematic residual, below its
    /// negative the alternating noise of differentiated accelerations.
    pub autocorrelation_threshold: f64,
    /// Per joint: the residual is positively correlated in time
    /// ([`ResidualKind::Systematic`]).
    pub residual_systematic: [bool; 3],
    /// Per joint: the residual alternates in sign
    /// ([`ResidualKind::Differenced`]).
    pub residual_alternating: [bool; 3],
    /// Per joint: the residual is correlated in time either way, not
    /// [`ResidualKind::White`].
    pub residual_correlated: [bool; 3],
    /// Some joint's residual is [`ResidualKind::Systematic`].
    pub any_residual_systematic: bool,
    /// Some joint's residual is [`ResidualKind::Differenced`].
    pub any_residual_alternating: bool,
    /// Per joint: the residual is [`ResidualKind::Systematic`] and stays so
    /// with the extended model's inertia and friction features, by the same
    /// band (every systematic joint when the extended model was not fitted).
    pub systematic_unexplained: [bool; 3],
    /// Some joint's systematic residual is left unexplained so.
    pub any_systematic_unexplained: bool,
    /// Every joint's residual is [`ResidualKind::White`].
    pub residuals_white: bool,
    /// [`R2_ACCEPTABLE`].
    pub r2_threshold: f64,
    /// [`R2_ACCEPTABLE`] in percent, for the prose.
    pub r2_threshold_percent: f64,
    /// Per joint: R² below [`R2_ACCEPTABLE`] or undefined.
    pub r2_poor: [bool; 3],
    /// Per joint: R² below zero, a prediction worse than the signal's mean.
    pub r2_negative: [bool; 3],
    /// Per joint: the measured signal varies over the log, so its R² is
    /// defined (a constant signal has no variance to explain).
    pub r2_defined: [bool; 3],
    /// Some joint's R² is undefined.
    pub any_r2_undefined: bool,
    /// Every joint reaches [`R2_ACCEPTABLE`].
    pub accuracy_acceptable: bool,
    /// The homework's features plus inertia and friction terms; null when not identifiable.
    pub extended: Option<ExtendedModel>,
    /// The extended model was fitted: its features are linearly independent
    /// on this log, so `extended` is not null.
    pub extended_fitted: bool,
    /// The extended model was fitted and improves some joint
    /// ([`ExtendedModel::improves_any`]); false when it could not be fitted.
    pub extended_improves_any: bool,
    /// Per joint: q̇ never changes sign over the log ([`moves_one_way`]),
    /// so the joint's Coulomb friction feature sign(q̇) is constant.
    pub moves_one_way: [bool; 3],
    /// The model's prediction of u1, u2, u3 at every sample, for the
    /// figures (not serialized).
    #[serde(skip)]
    pub prediction: [Vec<f64>; 3],
}

/// What the lag-1 autocorrelation ρ₁ of a joint's residual says about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResidualKind {
    /// |ρ₁| ≤ 2/√n: white, like sensor noise.
    White,
    /// ρ₁ > 2/√n: slowly varying, an unmodelled effect.
    Systematic,
    /// ρ₁ < −2/√n: alternating sign, the signature of noise in accelerations
    /// obtained by differencing velocities (a forward difference of white
    /// noise has ρ₁ = −½).
    Differenced,
}

impl ResidualKind {
    /// The kind of a residual with lag-1 autocorrelation `rho`, against the
    /// band `±threshold` of independent samples.
    pub fn classify(rho: f64, threshold: f64) -> ResidualKind {
        if rho > threshold {
            ResidualKind::Systematic
        } else if rho < -threshold {
            ResidualKind::Differenced
        } else {
            ResidualKind::White
        }
    }
}

impl SpinbotResults {
    /// The kind of each joint's residual ([`ResidualKind::classify`]).
    pub fn residual_kinds(&self) -> [ResidualKind; 3] {
        self.residual_autocorrelation
            .map(|r| ResidualKind::classify(r, self.autocorrelation_threshold))
    }
}

/// Whether a standard error `g_std_error` of g, m/s², exceeds the band of
/// [`G_RELATIVE_TOLERANCE`] around [`STANDARD_GRAVITY`]: then even a right
/// model could not show that g is Earth's.
pub fn g_poorly_determined(g_std_error: f64) -> bool {
    g_std_error > G_RELATIVE_TOLERANCE * STANDARD_GRAVITY
}

/// Whether a learned `g`, m/s², lies within [`G_RELATIVE_TOLERANCE`] of
/// [`STANDARD_GRAVITY`].
pub fn gravity_plausible(g: f64) -> bool {
    (g - STANDARD_GRAVITY).abs() <= G_RELATIVE_TOLERANCE * STANDARD_GRAVITY
}

/// Whether each of the recovered `constants` lies within
/// [`AGREEMENT_STANDARD_ERRORS`] of its standard error `std_error` from the
/// `truth` (false for an undefined one).
pub fn agrees_with_truth(
    constants: &SpinbotParameters,
    std_error: [f64; 3],
    truth: &SpinbotParameters,
) -> bool {
    let deviation = [
        (constants.m1 - truth.m1) / std_error[0],
        (constants.m2 - truth.m2) / std_error[1],
        (constants.g - truth.g) / std_error[2],
    ];
    deviation
        .iter()
        .all(|z| z.abs() <= AGREEMENT_STANDARD_ERRORS)
}

/// Whether a learned mass `m` with standard error `std_error` lies more
/// than [`AGREEMENT_STANDARD_ERRORS`] standard errors below zero (or is
/// undefined): only then do the data show a negative mass. A point estimate
/// just below zero is what noise around a small positive mass gives.
pub fn below_zero(m: f64, std_error: f64) -> bool {
    let bound = -AGREEMENT_STANDARD_ERRORS * std_error;
    if bound.is_nan() {
        // Without a standard error only the sign can judge.
        return m < 0.0 || m.is_nan();
    }
    m < bound || m.is_nan()
}

/// Whether a joint's velocity `qd` keeps one sign (or stays 0) over the
/// whole log: then its Coulomb friction feature `sign(q̇)` is a constant
/// column, and on joint 1 the same column as the constant of `(m1 + m2) g`.
pub fn moves_one_way(qd: &[f64]) -> bool {
    let first = qd.first().map_or(0.0, |&v| sign(v));
    qd.iter().all(|&v| sign(v) == first)
}

/// Whether a joint's R² falls short of [`R2_ACCEPTABLE`] (or is undefined).
pub fn r2_poor(r2: f64) -> bool {
    r2 < R2_ACCEPTABLE || r2.is_nan()
}

/// Per-joint RMSE, R² and residual lag-1 autocorrelation of a stacked fit.
pub(super) fn joint_metrics(u: &[Vec<f64>; 3], residual: &DVector<f64>) -> [[f64; 3]; 3] {
    let n = u[0].len();
    let mut m = [[0.0; 3]; 3];
    for j in 0..3 {
        let r: Vec<f64> = residual.rows(j * n, n).iter().copied().collect();
        m[0][j] = stats::rms(r.iter().copied());
        m[1][j] = stats::r_squared(&u[j], r.iter().copied());
        m[2][j] = stats::lag_one_autocorrelation(&r);
    }
    m
}

/// One-parameter least squares `u ≈ θ f`: `θ̂ = Σ f u / Σ f²` with standard
/// error `sqrt(σ̂² / Σ f²)`, `σ̂² = Σ (u − θ̂ f)² / (n − 1)`. NaN when `f ≡ 0`.
pub(super) fn fit_one(f: &[f64], u: &[f64]) -> (f64, f64) {
    let ff: f64 = f.iter().map(|x| x * x).sum();
    let theta = f.iter().zip(u).map(|(a, b)| a * b).sum::<f64>() / ff;
    let sse: f64 = f.iter().zip(u).map(|(a, b)| (b - theta * a).powi(2)).sum();
    let dof = (f.len().max(2) - 1) as f64;
    (theta, (sse / dof / ff).sqrt())
}

/// m1, m2 and g of θ = [m1 + m2, m2, (m1 + m2) g] and their standard errors,
/// propagated to first order (delta method) from the covariance of θ̂:
/// `Var m1 = Var θ1 + Var θ2 − 2 Cov(θ1, θ2)`, `Var g = ∇gᵀ Cov ∇g` with
/// `∇g = [−θ3/θ1², 0, 1/θ1]`.
pub(super) fn constants_with_std_errors(
    theta: &Vector3<f64>,
    cov: &Matrix3<f64>,
) -> (SpinbotParameters, [f64; 3]) {
    let m1_var = cov[(0, 0)] + cov[(1, 1)] - 2.0 * cov[(0, 1)];
    let dg = Vector3::new(-theta[2] / theta[0].powi(2), 0.0, 1.0 / theta[0]);
    let g_var = (dg.transpose() * cov * dg)[0];
    (
        parameters_of(theta),
        [m1_var.sqrt(), cov[(1, 1)].sqrt(), g_var.sqrt()],
    )
}

/// Solves Problem 2.1 d–f on `data`: θ̂, the masses and g, the facts that
/// judge them, the extended model and the figure series.
pub fn homework(data: &SpinbotData) -> Result<SpinbotResults, ModelError> {
    data.check_magnitudes().map_err(ModelError::TooLarge)?;
    let n = data.len();
    let (phi, u) = stacked_system(data);
    let fit = least_squares(&phi, &u)?;
    let theta = Vector3::from_iterator(fit.theta.iter().copied());
    // u1 [N], u2 [N m] and u3 [N] have their own units and noise: one
    // residual variance per equation.
    let grouped = fit.grouped_covariance(&joint_rows(n));
    let cov = Matrix3::from_iterator(grouped.covariance.iter().copied());

    let (recovered, recovered_se) = constants_with_std_errors(&theta, &cov);
    let [m1_se, m2_se, g_se] = recovered_se;

    // m2 appears in two equations: fitted separately they must agree if the
    // model's structure is right.
    // m2's feature on the rows of u2 and of u3.
    let features: [Vec<f64>; 2] =
        std::array::from_fn(|i| phi.view(((i + 1) * n, 1), (n, 1)).iter().copied().collect());
    let (m2_from_u2, m2_from_u2_se) = fit_one(&features[0], &data.u()[1]);
    let (m2_from_u3, m2_from_u3_se) = fit_one(&features[1], &data.u()[2]);
    let single_r2 = |i: usize, m2: f64| {
        let u = &data.u()[i + 1];
        stats::r_squared(u, u.iter().zip(&features[i]).map(|(u, f)| u - m2 * f))
    };
    let m2_single_r2 = [single_r2(0, m2_from_u2), single_r2(1, m2_from_u3)];
    let [m2_in_u2, m2_in_u3] = features.each_ref().map(|f| f.iter().any(|&x| x != 0.0));
    let m2_checkable = m2_in_u2 && m2_in_u3;
    let m2_disagreement_std_errors =
        (m2_from_u2 - m2_from_u3).abs() / (m2_from_u2_se.powi(2) + m2_from_u3_se.powi(2)).sqrt();
    let m2_agree = m2_disagreement_std_errors <= AGREEMENT_STANDARD_ERRORS;
    let m2_consistent = m2_checkable && m2_agree;
    let m2_inconsistent = m2_checkable && !m2_agree;

    let m1_below_zero = below_zero(recovered.m1, m1_se);
    let m2_below_zero = below_zero(recovered.m2, m2_se);
    let masses_plausible = !m1_below_zero && !m2_below_zero;
    let gravity_plausible = gravity_plausible(recovered.g);
    // A log in which only one equation carries m2 cannot show the
    // structure wrong this way; the masses and g still judge it.
    let model_plausible = masses_plausible && gravity_plausible && !m2_inconsistent;

    let [rmse, r2, rho] = joint_metrics(data.u(), &fit.residual);
    let autocorrelation_threshold = 2.0 / (n as f64).sqrt();
    let accuracy_acceptable = !r2.iter().any(|&r| r2_poor(r));

    let explanation = data.truth().map(|t| {
        let learned = truth::Learned {
            phi: &phi,
            fit: &fit,
            constants: recovered,
            std_error: recovered_se,
            m2_single: [m2_from_u2, m2_from_u3],
        };
        truth::explain(t, data, &learned)
    });
    let (phi_rows, phi_cols, u_rows) = (phi.nrows(), phi.ncols(), u.len());
    let condition_number = fit.singular_values[0] / fit.singular_values[PARAMETERS - 1];
    let prediction: [Vec<f64>; 3] =
        std::array::from_fn(|j| fit.prediction.rows(j * n, n).iter().copied().collect());
    // Φ, U and the fit's factors (3n rows each) go before the extended
    // model builds its own, wider system: the two are never held at once.
    drop((phi, u, fit));

    let extended = extended_model(data, &r2, autocorrelation_threshold);
    let still_systematic = extended
        .as_ref()
        .map_or([true; 3], |e| e.residual_systematic);

    let truth = data.truth().map(|t| t.parameters);
    let kinds = rho.map(|r| ResidualKind::classify(r, autocorrelation_threshold));
    let residual_systematic = kinds.map(|k| k == ResidualKind::Systematic);
    let residual_alternating = kinds.map(|k| k == ResidualKind::Differenced);
    let systematic_unexplained: [bool; 3] =
        std::array::from_fn(|j| residual_systematic[j] && still_systematic[j]);
    let truth_relative_error = truth.map(|t| {
        [
            (recovered.m1 - t.m1) / t.m1,
            (recovered.m2 - t.m2) / t.m2,
            (recovered.g - t.g) / t.g,
        ]
    });

    Ok(SpinbotResults {
        samples: n,
        sample_period: SAMPLE_PERIOD,
        sample_rate: 1.0 / SAMPLE_PERIOD,
        phi_rows,
        phi_cols,
        u_rows,
        theta: theta.into(),
        theta_names: THETA_NAMES,
        theta_std_error: std::array::from_fn(|i| cov[(i, i)].sqrt()),
        residual_std: std::array::from_fn(|j| grouped.variance[j].sqrt()),
        condition_number,
        g: recovered.g,
        m1: recovered.m1,
        m2: recovered.m2,
        g_std_error: g_se,
        m1_std_error: m1_se,
        m2_std_error: m2_se,
        m2_from_u2,
        m2_from_u2_std_error: m2_from_u2_se,
        m2_from_u3,
        m2_from_u3_std_error: m2_from_u3_se,
        m2_in_u2,
        m2_in_u3,
        m2_checkable,
        m2_consistent,
        m2_inconsistent,
        m2_disagreement_std_errors,
        m2_single_r2,
        m2_single_r2_negative: m2_single_r2.map(|r| r < 0.0 || r.is_nan()),
        m1_below_zero,
        m2_below_zero,
        m1_negative_within_noise: recovered.m1 < 0.0 && !m1_below_zero,
        masses_plausible,
        gravity_plausible,
        g_poorly_determined: g_poorly_determined(g_se),
        g_tolerance_percent: 100.0 * G_RELATIVE_TOLERANCE,
        agreement_standard_errors: AGREEMENT_STANDARD_ERRORS,
        g_reference: STANDARD_GRAVITY,
        model_plausible,
        truth,
        truth_relative_error,
        agrees_with_truth: truth.map(|t| agrees_with_truth(&recovered, recovered_se, &t)),
        explanation,
        rmse,
        r2,
        residual_autocorrelation: rho,
        autocorrelation_threshold,
        residual_systematic,
        residual_alternating,
        residual_correlated: kinds.map(|k| k != ResidualKind::White),
        any_residual_systematic: residual_systematic.contains(&true),
        any_residual_alternating: residual_alternating.contains(&true),
        systematic_unexplained,
        any_systematic_unexplained: systematic_unexplained.contains(&true),
        residuals_white: kinds.iter().all(|&k| k == ResidualKind::White),
        r2_threshold: R2_ACCEPTABLE,
        r2_threshold_percent: 100.0 * R2_ACCEPTABLE,
        r2_poor: r2.map(r2_poor),
        r2_negative: r2.map(|r| r < 0.0),
        r2_defined: r2.map(|r| !r.is_nan()),
        any_r2_undefined: r2.iter().any(|r| r.is_nan()),
        accuracy_acceptable,
        extended_fitted: extended.is_some(),
        extended_improves_any: extended.as_ref().is_some_and(|e| e.improves_any),
        moves_one_way: std::array::from_fn(|j| moves_one_way(&data.qd()[j])),
        extended,
        prediction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mass_is_below_zero_only_beyond_its_standard_errors() {
        // The course's m1: −0.073 ± 0.047 kg is 1.5 standard errors below zero.
        assert!(!below_zero(-0.073, 0.047));
        assert!(below_zero(-0.2, 0.047));
        assert!(!below_zero(0.3, 0.047));
        assert!(below_zero(f64::NAN, 0.047));
        assert!(below_zero(-0.073, f64::NAN));
        assert!(!below_zero(0.3, f64::NAN));
    }

    #[test]
    fn a_joint_moves_one_way_while_its_velocity_keeps_its_sign() {
        assert!(moves_one_way(&[0.1, 2.0, 0.3]));
        assert!(moves_one_way(&[-0.1, -2.0]));
        assert!(moves_one_way(&[0.0, 0.0]));
        assert!(!moves_one_way(&[0.1, -0.1]));
        // Resting, then moving: sign(q̇) is 0, then 1, not constant.
        assert!(!moves_one_way(&[0.0, 0.5]));
    }

    #[test]
    fn g_is_poorly_determined_only_beyond_the_tolerance_band() {
        let band = G_RELATIVE_TOLERANCE * STANDARD_GRAVITY;
        assert!(!g_poorly_determined(0.9 * band));
        assert!(g_poorly_determined(1.1 * band));
    }

    #[test]
    fn constants_agree_with_the_truth_within_the_agreement_band() {
        let truth = SpinbotParameters {
            m1: 2.0,
            m2: 1.0,
            g: 9.81,
        };
        let se = [0.1, 0.1, 0.1];
        let off = |dg: f64| SpinbotParameters {
            g: truth.g + dg,
            ..truth
        };
        let band = AGREEMENT_STANDARD_ERRORS * 0.1;
        assert!(agrees_with_truth(&off(0.9 * band), se, &truth));
        assert!(!agrees_with_truth(&off(-1.1 * band), se, &truth));
        let nan = SpinbotParameters {
            m1: f64::NAN,
            ..truth
        };
        assert!(!agrees_with_truth(&nan, se, &truth));
    }

    #[test]
    fn r2_is_poor_below_the_threshold_and_when_undefined() {
        assert!(!r2_poor(R2_ACCEPTABLE));
        assert!(!r2_poor(0.99));
        assert!(r2_poor(R2_ACCEPTABLE - 0.01));
        assert!(r2_poor(f64::NAN));
    }

    #[test]
    fn residual_facts_follow_their_kinds() {
        let data =
            crate::spinbot::sim::simulate_data(&crate::spinbot::sim::SimConfig::default()).unwrap();
        let r = homework(&data).unwrap();
        for (j, kind) in r.residual_kinds().into_iter().enumerate() {
            assert_eq!(r.residual_systematic[j], kind == ResidualKind::Systematic);
            assert_eq!(r.residual_alternating[j], kind == ResidualKind::Differenced);
            assert_eq!(r.residual_correlated[j], kind != ResidualKind::White);
            assert_eq!(r.r2_poor[j], r.r2[j] < R2_ACCEPTABLE);
        }
        assert_eq!(r.residuals_white, !r.residual_correlated.contains(&true));
        let e = r.extended.as_ref().unwrap();
        for j in 0..3 {
            assert_eq!(
                r.systematic_unexplained[j],
                r.residual_systematic[j] && e.residual_systematic[j]
            );
            assert_eq!(e.improves[j], improves(r.r2[j], e.r2[j]));
        }
        assert_eq!(e.improves_any, e.improves.contains(&true));
        assert_eq!(r.accuracy_acceptable, !r.r2_poor.contains(&true));
        assert_eq!(!r.m1_below_zero && !r.m2_below_zero, r.masses_plausible);
        // u2 and u3 hold only m2's feature: m2 fitted to one of them alone is
        // that equation's least-squares optimum, so its R² is never lower.
        assert!(r.m2_single_r2[0] >= r.r2[1] && r.m2_single_r2[1] >= r.r2[2]);
    }
}
