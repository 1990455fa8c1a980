//! Least-squares learning of the Spinbot's inverse dynamics (Problem 2.1 c–f).
//!
//! The homework's model is linear in its parameters, `u = φ(q, q̇, q̈)ᵀ θ`,
//! with `θ = [m1 + m2, m2, (m1 + m2) g]` when gravity is unknown (2.1 c).
//! Stacking every sample gives the overdetermined system `Φ θ ≈ U` (2.1 d),
//! solved here by a singular value decomposition; the masses and `g` are read
//! back from `θ` (2.1 e) and the fit is judged per joint by RMSE, R² and the
//! residuals' autocorrelation (2.1 f). [`homework`] computes everything the
//! chapter and its figures need.

use crate::prose::significant;
use std::fmt;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::Serialize;

use crate::spinbot_data::{SAMPLE_PERIOD, SpinbotData, SpinbotParameters};

/// Number of learned parameters p.
pub const PARAMETERS: usize = 3;

/// What each entry of θ stands for, in plain text.
pub const THETA_NAMES: [&str; PARAMETERS] = ["m1 + m2", "m2", "(m1 + m2) g"];

/// What each entry of θ stands for, in LaTeX (for the chapter's table).
const THETA_LATEX: [&str; PARAMETERS] = ["m_1 + m_2", "m_2", "(m_1 + m_2)\\,g"];

/// Units of the entries of θ.
const THETA_UNITS: [&str; PARAMETERS] = ["kg", "kg", "N"];

/// Earth's standard gravity, m/s², the value a plausible model must recover.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Relative deviation of the learned g from [`STANDARD_GRAVITY`] still called
/// plausible. Local gravity varies by only 0.5 % over the Earth's surface, so
/// the band is set by the estimate's uncertainty on 100 noisy samples, not by
/// geography: 5 % accepts a good fit and rejects a wrong model structure.
pub const G_RELATIVE_TOLERANCE: f64 = 0.05;

/// Coefficient of determination from which a joint's fit counts as accurate
/// enough for model-based control: the model explains 95 % of the variance.
pub const R2_ACCEPTABLE: f64 = 0.95;

/// φ(q, q̇, q̈)ᵀ: row `j` holds the features of `u_j`, so that `u = φᵀ θ`.
///
/// ```text
///        ⎡ q̈1                       0   1 ⎤
/// φᵀ  =  ⎢ 0   2 q̇3 q̇2 q3 + q3² q̈2   0 ⎥
///        ⎣ 0       q̈3 − q3 q̇2²       0 ⎦
/// ```
// ANCHOR: features
pub fn features_transposed(q: [f64; 3], qd: [f64; 3], qdd: [f64; 3]) -> Matrix3<f64> {
    let [_, _, q3] = q;
    let [_, qd2, qd3] = qd;
    let [qdd1, qdd2, qdd3] = qdd;
    Matrix3::new(
        qdd1,
        0.0,
        1.0,
        0.0,
        2.0 * qd3 * qd2 * q3 + q3 * q3 * qdd2,
        0.0,
        0.0,
        qdd3 - q3 * qd2 * qd2,
        0.0,
    )
}
// ANCHOR_END: features

/// θ of given physical constants: `[m1 + m2, m2, (m1 + m2) g]`.
pub fn theta_of(p: &SpinbotParameters) -> Vector3<f64> {
    Vector3::new(p.m1 + p.m2, p.m2, (p.m1 + p.m2) * p.g)
}

/// The physical constants behind θ (2.1 e): `m2 = θ2`, `m1 = θ1 − θ2`, `g = θ3 / θ1`.
pub fn parameters_of(theta: &Vector3<f64>) -> SpinbotParameters {
    SpinbotParameters {
        m1: theta[0] - theta[1],
        m2: theta[1],
        g: theta[2] / theta[0],
    }
}

/// The stacked system `Φ θ ≈ U` (2.1 d), sizes `3n × p` and `3n`.
///
/// Rows are grouped by joint: row `j n + k` is joint `j + 1` at sample `k`,
/// so `Φ = [φ_1ᵀ; φ_2ᵀ; φ_3ᵀ]` with `φ_jᵀ` the `n × p` block of joint `j`.
// ANCHOR: stacked_system
pub fn stacked_system(data: &SpinbotData) -> (DMatrix<f64>, DVector<f64>) {
    let n = data.len();
    let mut phi = DMatrix::zeros(3 * n, PARAMETERS);
    let mut u = DVector::zeros(3 * n);
    let (q, qd, qdd, force) = (data.q(), data.qd(), data.qdd(), data.u());
    for k in 0..n {
        let at = |s: &[Vec<f64>; 3]| [s[0][k], s[1][k], s[2][k]];
        let rows = features_transposed(at(q), at(qd), at(qdd));
        for j in 0..3 {
            phi.row_mut(j * n + k).copy_from(&rows.row(j));
            u[j * n + k] = force[j][k];
        }
    }
    (phi, u)
}
// ANCHOR_END: stacked_system

/// Why the parameters cannot be learned from the data.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// Φ does not have full column rank: the data do not excite every
    /// parameter (e.g. q̈1 constant, or q3 ≡ 0), so θ is not identifiable.
    NotIdentifiable {
        /// Singular values of Φ, largest first.
        singular_values: Vec<f64>,
        /// Singular values at or below this count as zero.
        tolerance: f64,
    },
    /// Φ is not `m × p` or U does not have Φ's `m` rows.
    Shape {
        /// Rows and columns of Φ.
        phi: (usize, usize),
        /// Length of U.
        u: usize,
    },
    /// A logged value is too large to compute with.
    TooLarge(crate::spinbot_data::TooLarge),
    /// The SVD of Φ failed (a non-finite entry, or no convergence).
    Numerics(crate::linalg::LinalgError),
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotIdentifiable {
                singular_values,
                tolerance,
            } => write!(
                f,
                "θ is not identifiable from these data: the feature matrix Φ has singular values \
                 {singular_values:?}, at least one below the rank tolerance {tolerance:e} \
                 (the trajectory does not excite every parameter)"
            ),
            Self::Shape { phi, u } => write!(
                f,
                "Φ is {}×{} and U has {u} rows; least squares needs Φ of size m×{PARAMETERS} \
                 and U of size m",
                phi.0, phi.1
            ),
            Self::TooLarge(e) => write!(f, "{e}"),
            Self::Numerics(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ModelError {}

/// The least-squares solution of `Φ θ ≈ U` and its statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct LeastSquaresFit {
    /// `θ̂ = argmin ‖Φ θ − U‖²`.
    pub theta: DVector<f64>,
    /// `Φ θ̂`, the predicted forces/torques.
    pub prediction: DVector<f64>,
    /// `U − Φ θ̂`.
    pub residual: DVector<f64>,
    /// Singular values of Φ, largest first.
    pub singular_values: DVector<f64>,
    /// `σ̂² (ΦᵀΦ)⁻¹` with `σ̂² = ‖U − Φ θ̂‖² / (m − p)`: the covariance of θ̂
    /// if the residuals were independent with equal variance.
    pub covariance: DMatrix<f64>,
}

/// Solves `Φ θ ≈ U` (Φ of size m × p, m ≥ p) in the least-squares sense by
/// the SVD `Φ = W Σ Vᵀ`:
///
/// `θ̂ = V Σ⁻¹ Wᵀ U`, `Cov θ̂ = σ̂² V Σ⁻² Vᵀ`.
///
/// The SVD never forms ΦᵀΦ (whose condition number is the square of Φ's) and
/// shows rank deficiency directly; singular values at or below
/// `σ_max · max(m, p) · ε` (NumPy's `matrix_rank` tolerance) mean θ is not
/// identifiable and give [`ModelError::NotIdentifiable`].
pub fn least_squares(phi: &DMatrix<f64>, u: &DVector<f64>) -> Result<LeastSquaresFit, ModelError> {
    let (rows, p) = phi.shape();
    if p == 0 || rows < p || rows != u.len() {
        return Err(ModelError::Shape {
            phi: (rows, p),
            u: u.len(),
        });
    }
    crate::linalg::check_finite(u, "the force vector U").map_err(ModelError::Numerics)?;
    let svd = crate::linalg::svd(phi.clone(), true, true, "the feature matrix Φ")
        .map_err(ModelError::Numerics)?;
    let mut sigma: Vec<f64> = svd.singular_values.iter().copied().collect();
    // nalgebra does not promise an order; sort largest first for reporting.
    sigma.sort_by(|a, b| b.total_cmp(a));
    let tolerance = sigma[0] * rows as f64 * f64::EPSILON;
    let not_identifiable = || ModelError::NotIdentifiable {
        singular_values: sigma.clone(),
        tolerance,
    };
    let full_rank = sigma[p - 1] > tolerance;
    if !full_rank {
        return Err(not_identifiable());
    }
    let (Ok(theta), Some(v_t)) = (svd.solve(u, tolerance), svd.v_t.as_ref()) else {
        return Err(not_identifiable());
    };
    let prediction = phi * &theta;
    let residual = u - &prediction;
    let sigma2 = residual.norm_squared() / (rows - p).max(1) as f64;
    let v_t_scaled = DMatrix::from_fn(p, p, |i, c| v_t[(i, c)] / svd.singular_values[i].powi(2));
    let covariance = v_t.transpose() * v_t_scaled * sigma2;
    Ok(LeastSquaresFit {
        theta,
        prediction,
        residual,
        singular_values: DVector::from_vec(sigma),
        covariance,
    })
}

/// One figure's data: a logged signal of one joint and a model's prediction
/// of it over time (forces and torques here, accelerations for the forward
/// model of the comparison chapter).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredVsPredicted {
    /// Figure id, e.g. `spinbot-u1`.
    pub figure: String,
    /// Figure title.
    pub title: String,
    /// Label of the vertical axis, with unit.
    pub y_label: String,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// The logged signal.
    pub measured: Vec<f64>,
    /// The model's prediction at the logged state (`φᵀ θ̂` for 2.1).
    pub predicted: Vec<f64>,
}

/// Everything Problem 2.1's chapter shows, under the results key `spinbot`.
///
/// Arrays indexed by joint hold joints 1, 2, 3 in that order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpinbotReport {
    /// Number of samples n.
    pub samples: usize,
    /// Time between samples, s.
    pub sample_period: f64,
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
    /// Standard errors of θ̂ (square roots of the covariance's diagonal).
    pub theta_std_error: [f64; PARAMETERS],
    /// Residual standard deviation σ̂ over all 3n equations.
    pub residual_std: f64,
    /// Condition number σ_max / σ_min of Φ.
    pub condition_number: f64,
    /// Recovered gravity g = θ3 / θ1, m/s².
    pub g: f64,
    /// Recovered m1 = θ1 − θ2, kg.
    pub m1: f64,
    /// Recovered m2 = θ2, kg.
    pub m2: f64,
    /// Standard error of g (first-order propagation), m/s².
    pub g_std_error: f64,
    /// Standard error of m1, kg.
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
    /// The two agree within three combined standard errors.
    pub m2_consistent: bool,
    /// Both masses positive.
    pub masses_plausible: bool,
    /// |g − 9.80665| ≤ 5 % of 9.80665.
    pub gravity_plausible: bool,
    /// [`G_RELATIVE_TOLERANCE`] in percent, for the prose.
    pub g_tolerance_percent: f64,
    /// [`STANDARD_GRAVITY`], the value g is judged against, m/s².
    pub g_reference: f64,
    /// Masses positive, gravity within tolerance and m2 consistent.
    pub model_plausible: bool,
    /// Sentence judging 2.1 e, chosen from the numbers.
    pub plausibility_verdict: String,
    /// The file's ground truth ({m1, m2, g}), null for the course's file.
    pub truth: Option<SpinbotParameters>,
    /// Relative errors of the recovered [m1, m2, g] against the truth; null without truth.
    pub truth_relative_error: Option<[f64; 3]>,
    /// Sentence comparing with the ground truth; empty without truth.
    pub truth_verdict: String,
    /// Root-mean-square error per joint, [N, N m, N].
    pub rmse: [f64; 3],
    /// Coefficient of determination per joint (NaN, serialized null, for a constant signal).
    pub r2: [f64; 3],
    /// Lag-1 autocorrelation of the residuals per joint.
    pub residual_autocorrelation: [f64; 3],
    /// 2/√n: autocorrelation above it marks a systematic residual, below its
    /// negative the alternating noise of differentiated accelerations.
    pub autocorrelation_threshold: f64,
    /// [`R2_ACCEPTABLE`].
    pub r2_threshold: f64,
    /// Every joint reaches [`R2_ACCEPTABLE`].
    pub accuracy_acceptable: bool,
    /// Sentence judging 2.1 f, chosen from the numbers.
    pub accuracy_verdict: String,
    /// How to improve the model, chosen from the numbers.
    pub improvement: String,
    /// The homework's features plus inertia and friction terms; null when not identifiable.
    pub extended: Option<ExtendedModel>,
    /// Figures `spinbot-u1` … `spinbot-u3`.
    pub series: [MeasuredVsPredicted; 3],
}

const JOINT_SYMBOLS: [&str; 3] = ["u₁", "u₂", "u₃"];
const JOINT_TITLES: [&str; 3] = [
    "Force u1 on the linear axis q1",
    "Torque u2 on the rotational axis q2",
    "Force u3 on the linear axis q3",
];
const JOINT_AXES: [&str; 3] = ["u1 [N]", "u2 [N m]", "u3 [N]"];

/// Names of the extended model's parameters: the homework's θ, a rotational
/// inertia I2 about joint 2 that does not move with q3 (link, motor), and a
/// viscous friction coefficient per joint.
pub const EXTENDED_NAMES: [&str; 7] = ["m1 + m2", "m2", "(m1 + m2) g", "I2", "b1", "b2", "b3"];

/// The stacked system of the extended model (2.1 f, "how would you improve
/// it"): Φ of [`stacked_system`] with four more columns,
///
/// `u1 = θ1 q̈1 + θ3 + b1 q̇1`, `u2 = θ2 (2 q̇3 q̇2 q3 + q3² q̈2) + I2 q̈2 + b2 q̇2`,
/// `u3 = θ2 (q̈3 − q3 q̇2²) + b3 q̇3`, rows grouped by joint as before.
pub fn extended_system(data: &SpinbotData) -> (DMatrix<f64>, DVector<f64>) {
    let n = data.len();
    let (basic, u) = stacked_system(data);
    let mut phi = basic.resize_horizontally(EXTENDED_NAMES.len(), 0.0);
    for k in 0..n {
        phi[(n + k, 3)] = data.qdd()[1][k];
        for j in 0..3 {
            phi[(j * n + k, 4 + j)] = data.qd()[j][k];
        }
    }
    (phi, u)
}

/// The extended model's fit, to show what richer features buy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExtendedModel {
    /// [`EXTENDED_NAMES`].
    pub theta_names: [&'static str; 7],
    /// Learned parameters (kg, kg, N, kg m², N s/m, N m s, N s/m).
    pub theta: Vec<f64>,
    /// Their standard errors.
    pub theta_std_error: Vec<f64>,
    /// RMSE per joint.
    pub rmse: [f64; 3],
    /// R² per joint.
    pub r2: [f64; 3],
    /// Lag-1 autocorrelation of the residuals per joint.
    pub residual_autocorrelation: [f64; 3],
    /// m1 = θ1 − θ2 of the extended model, kg.
    pub m1: f64,
    /// m2 = θ2 of the extended model, kg.
    pub m2: f64,
    /// g = θ3 / θ1 of the extended model, m/s².
    pub g: f64,
    /// Both masses positive and g within tolerance.
    pub plausible: bool,
    /// Per joint: the extended model at least halves the unexplained variance 1 − R².
    pub improves: [bool; 3],
    /// Sentence judging the extension, chosen from the numbers.
    pub verdict: String,
}

/// Per-joint RMSE, R² and residual lag-1 autocorrelation of a stacked fit.
fn joint_metrics(u: &[Vec<f64>; 3], residual: &DVector<f64>) -> [[f64; 3]; 3] {
    let n = u[0].len();
    let mut m = [[0.0; 3]; 3];
    for j in 0..3 {
        let r: Vec<f64> = residual.rows(j * n, n).iter().copied().collect();
        m[0][j] = root_mean_square(&r);
        m[1][j] = coefficient_of_determination(&u[j], &r);
        m[2][j] = lag_one_autocorrelation(&r);
    }
    m
}

/// One-parameter least squares `u ≈ θ f`: `θ̂ = Σ f u / Σ f²` with standard
/// error `sqrt(σ̂² / Σ f²)`, `σ̂² = Σ (u − θ̂ f)² / (n − 1)`. NaN when `f ≡ 0`.
fn fit_one(f: &[f64], u: &[f64]) -> (f64, f64) {
    let ff: f64 = f.iter().map(|x| x * x).sum();
    let theta = f.iter().zip(u).map(|(a, b)| a * b).sum::<f64>() / ff;
    let sse: f64 = f.iter().zip(u).map(|(a, b)| (b - theta * a).powi(2)).sum();
    let dof = (f.len().max(2) - 1) as f64;
    (theta, (sse / dof / ff).sqrt())
}

/// Solves Problem 2.1 d–f on `data`: θ̂, the masses and g, the verdicts, the
/// extended model and the figure series.
pub fn homework(data: &SpinbotData) -> Result<SpinbotReport, ModelError> {
    data.check_magnitudes().map_err(ModelError::TooLarge)?;
    let n = data.len();
    let (phi, u) = stacked_system(data);
    let fit = least_squares(&phi, &u)?;
    let theta = Vector3::from_iterator(fit.theta.iter().copied());
    let cov = Matrix3::from_iterator(fit.covariance.iter().copied());
    let recovered = parameters_of(&theta);

    // First-order (delta-method) propagation of Cov θ̂ to m1 = θ1 − θ2 and g = θ3/θ1.
    let m1_var = cov[(0, 0)] + cov[(1, 1)] - 2.0 * cov[(0, 1)];
    let dg = Vector3::new(-theta[2] / theta[0].powi(2), 0.0, 1.0 / theta[0]);
    let g_var = (dg.transpose() * cov * dg)[0];

    // m2 appears in two equations: fitted separately they must agree if the
    // model's structure is right.
    let column = |j: usize| -> Vec<f64> { phi.view((j * n, 1), (n, 1)).iter().copied().collect() };
    let (m2_from_u2, m2_from_u2_se) = fit_one(&column(1), &data.u()[1]);
    let (m2_from_u3, m2_from_u3_se) = fit_one(&column(2), &data.u()[2]);
    let m2_consistent = (m2_from_u2 - m2_from_u3).abs()
        <= 3.0 * (m2_from_u2_se.powi(2) + m2_from_u3_se.powi(2)).sqrt();

    let masses_plausible = recovered.m1 > 0.0 && recovered.m2 > 0.0;
    let g_band = G_RELATIVE_TOLERANCE * STANDARD_GRAVITY;
    let gravity_plausible = (recovered.g - STANDARD_GRAVITY).abs() <= g_band;
    let model_plausible = masses_plausible && gravity_plausible && m2_consistent;
    let plausibility_verdict = judge_plausibility(
        &recovered,
        gravity_plausible,
        m2_consistent,
        g_var.sqrt() > g_band,
    );

    let [rmse, r2, rho] = joint_metrics(data.u(), &fit.residual);
    let autocorrelation_threshold = 2.0 / (n as f64).sqrt();
    let accuracy_acceptable = r2.iter().all(|&r| r >= R2_ACCEPTABLE);
    let kinds = rho.map(|r| classify(r, autocorrelation_threshold));

    let extended = extended_model(data, &r2, autocorrelation_threshold, model_plausible);
    let accuracy_verdict = judge_accuracy(&r2, &kinds, accuracy_acceptable);
    let improvement = suggest_improvement(
        &kinds,
        accuracy_acceptable,
        m2_consistent,
        extended.as_ref().map(|e| e.improves),
    );

    let truth = data.truth().map(|t| t.parameters);
    let truth_relative_error = truth.map(|t| {
        [
            (recovered.m1 - t.m1) / t.m1,
            (recovered.m2 - t.m2) / t.m2,
            (recovered.g - t.g) / t.g,
        ]
    });
    let truth_verdict = judge_truth(truth.as_ref(), &recovered, [m1_var, cov[(1, 1)], g_var]);

    let t = data.time();
    let series = std::array::from_fn(|j| MeasuredVsPredicted {
        figure: format!("spinbot-u{}", j + 1),
        title: JOINT_TITLES[j].to_owned(),
        y_label: JOINT_AXES[j].to_owned(),
        t: t.clone(),
        measured: data.u()[j].clone(),
        predicted: fit.prediction.rows(j * n, n).iter().copied().collect(),
    });

    Ok(SpinbotReport {
        samples: n,
        sample_period: SAMPLE_PERIOD,
        phi_rows: phi.nrows(),
        phi_cols: phi.ncols(),
        u_rows: u.len(),
        theta: theta.into(),
        theta_names: THETA_NAMES,
        theta_std_error: std::array::from_fn(|i| cov[(i, i)].sqrt()),
        residual_std: (fit.residual.norm_squared() / (u.len() - PARAMETERS) as f64).sqrt(),
        condition_number: fit.singular_values[0] / fit.singular_values[PARAMETERS - 1],
        g: recovered.g,
        m1: recovered.m1,
        m2: recovered.m2,
        g_std_error: g_var.sqrt(),
        m1_std_error: m1_var.sqrt(),
        m2_std_error: cov[(1, 1)].sqrt(),
        m2_from_u2,
        m2_from_u2_std_error: m2_from_u2_se,
        m2_from_u3,
        m2_from_u3_std_error: m2_from_u3_se,
        m2_consistent,
        masses_plausible,
        gravity_plausible,
        g_tolerance_percent: 100.0 * G_RELATIVE_TOLERANCE,
        g_reference: STANDARD_GRAVITY,
        model_plausible,
        plausibility_verdict,
        truth,
        truth_relative_error,
        truth_verdict,
        rmse,
        r2,
        residual_autocorrelation: rho,
        autocorrelation_threshold,
        r2_threshold: R2_ACCEPTABLE,
        accuracy_acceptable,
        accuracy_verdict,
        improvement,
        extended,
        series,
    })
}

/// Fits the extended model; `None` when the data do not identify its seven
/// parameters.
fn extended_model(
    data: &SpinbotData,
    basic_r2: &[f64; 3],
    rho_max: f64,
    basic_plausible: bool,
) -> Option<ExtendedModel> {
    let (phi, u) = extended_system(data);
    let fit = least_squares(&phi, &u).ok()?;
    let [rmse, r2, rho] = joint_metrics(data.u(), &fit.residual);
    // Only a joint with something left to explain (1 − R² above rounding) can improve.
    let improves = std::array::from_fn(|j| {
        basic_r2[j] < 1.0 - 1e-9 && 1.0 - r2[j] <= 0.5 * (1.0 - basic_r2[j])
    });
    let better = joint_list(|j| improves[j]);
    let still_structured = joint_list(|j| classify(rho[j], rho_max) == ResidualKind::Systematic);
    let mut verdict = if better.is_empty() {
        "The extra features change the fit little: the homework's features already capture \
         what the data can show."
            .to_owned()
    } else {
        format!(
            "The extra features pay off: they remove at least half of the unexplained variance \
             of {better}."
        )
    };
    if !still_structured.is_empty() {
        verdict.push_str(&format!(
            " The residuals of {still_structured} are still positively correlated in time."
        ));
    }
    let recovered = parameters_of(&Vector3::new(fit.theta[0], fit.theta[1], fit.theta[2]));
    let plausible = recovered.m1 > 0.0
        && recovered.m2 > 0.0
        && (recovered.g - STANDARD_GRAVITY).abs() <= G_RELATIVE_TOLERANCE * STANDARD_GRAVITY;
    verdict.push_str(match (basic_plausible, plausible) {
        (false, true) => {
            " With them the recovered masses are positive and g is close to Earth's gravity: \
             the constants become physically plausible."
        }
        (true, false) => " With them, though, the recovered constants are no longer plausible.",
        _ => "",
    });
    Some(ExtendedModel {
        m1: recovered.m1,
        m2: recovered.m2,
        g: recovered.g,
        plausible,
        theta_names: EXTENDED_NAMES,
        theta: fit.theta.iter().copied().collect(),
        theta_std_error: fit.covariance.diagonal().iter().map(|v| v.sqrt()).collect(),
        rmse,
        r2,
        residual_autocorrelation: rho,
        improves,
        verdict,
    })
}

/// "u₁", "u₁ and u₃", "u₁, u₂ and u₃" for the joints `pick` selects.
fn joint_list(pick: impl Fn(usize) -> bool) -> String {
    let picked: Vec<&str> = (0..3)
        .filter(|&j| pick(j))
        .map(|j| JOINT_SYMBOLS[j])
        .collect();
    match picked.as_slice() {
        [] => String::new(),
        [one] => (*one).to_owned(),
        [init @ .., last] => format!("{} and {}", init.join(", "), last),
    }
}

/// `sqrt(mean(r²))`.
fn root_mean_square(r: &[f64]) -> f64 {
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

/// `R² = 1 − Σ r² / Σ (u − ū)²`; NaN when `u` is constant.
fn coefficient_of_determination(u: &[f64], residual: &[f64]) -> f64 {
    let mean = u.iter().sum::<f64>() / u.len() as f64;
    let total: f64 = u.iter().map(|x| (x - mean).powi(2)).sum();
    let unexplained: f64 = residual.iter().map(|x| x * x).sum();
    if total > 0.0 {
        1.0 - unexplained / total
    } else {
        f64::NAN
    }
}

/// `ρ₁ = Σ r_k r_{k+1} / Σ r_k²`: near 0 (|ρ₁| < 2/√n) for white noise,
/// near 1 when the residual is a slowly varying unmodelled signal.
fn lag_one_autocorrelation(r: &[f64]) -> f64 {
    let energy: f64 = r.iter().map(|x| x * x).sum();
    if energy == 0.0 {
        return 0.0;
    }
    r.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / energy
}

fn judge_plausibility(
    p: &SpinbotParameters,
    gravity: bool,
    m2_consistent: bool,
    g_uncertain: bool,
) -> String {
    let mut problems = Vec::new();
    if p.m1 <= 0.0 || p.m1.is_nan() {
        problems.push("m₁ = θ₁ − θ₂ comes out negative");
    }
    if p.m2 <= 0.0 || p.m2.is_nan() {
        problems.push("m₂ = θ₂ comes out negative");
    }
    if !gravity {
        problems.push("g = θ₃/θ₁ is far from Earth's gravity");
    }
    if !m2_consistent {
        problems.push(
            "the u₂ and u₃ equations, fitted alone, disagree on m₂ by more than three standard \
             errors",
        );
    }
    let mut verdict = if problems.is_empty() {
        "Yes: the masses follow from θ (m₂ = θ₂, m₁ = θ₁ − θ₂, g = θ₃/θ₁), both are positive, \
         the two equations that carry m₂ agree on it, and g matches Earth's gravity within the \
         tolerance, so the learned inverse dynamics are physically plausible."
            .to_owned()
    } else {
        let last = problems.pop().unwrap_or_default();
        let listed = if problems.is_empty() {
            last.to_owned()
        } else {
            format!("{}, and {last}", problems.join(", "))
        };
        format!(
            "Algebraically yes (m₂ = θ₂, m₁ = θ₁ − θ₂, g = θ₃/θ₁), physically no: {listed}. \
             The learned numbers fit the data but cannot be the robot's constants, so the \
             model's structure does not match the robot that produced the data."
        )
    };
    if g_uncertain {
        verdict.push_str(
            " Moreover g is poorly determined: its standard error exceeds the tolerance, since \
             only the variation of q̈₁ separates (m₁ + m₂) q̈₁ from (m₁ + m₂) g.",
        );
    }
    verdict
}

fn judge_truth(truth: Option<&SpinbotParameters>, p: &SpinbotParameters, var: [f64; 3]) -> String {
    let Some(t) = truth else {
        return String::new();
    };
    // Deviation from the truth in standard errors.
    let z = [
        (p.m1 - t.m1) / var[0].sqrt(),
        (p.m2 - t.m2) / var[1].sqrt(),
        (p.g - t.g) / var[2].sqrt(),
    ];
    if z.iter().all(|z| z.abs() <= 3.0) {
        "The data were simulated, so the true constants are known: every recovered value lies \
         within three standard errors of the truth, a deviation the sensor noise explains."
            .to_owned()
    } else {
        "The data were simulated, so the true constants are known: at least one recovered value \
         lies more than three standard errors from the truth, a bias beyond what the noise \
         explains."
            .to_owned()
    }
}

/// What the lag-1 autocorrelation ρ₁ of a joint's residual says about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ResidualKind {
    /// |ρ₁| ≤ 2/√n: white, like sensor noise.
    White,
    /// ρ₁ > 2/√n: slowly varying, an unmodelled effect.
    Systematic,
    /// ρ₁ < −2/√n: alternating sign, the signature of noise in accelerations
    /// obtained by differencing velocities (a forward difference of white
    /// noise has ρ₁ = −½).
    Differenced,
}

fn classify(rho: f64, threshold: f64) -> ResidualKind {
    if rho > threshold {
        ResidualKind::Systematic
    } else if rho < -threshold {
        ResidualKind::Differenced
    } else {
        ResidualKind::White
    }
}

fn judge_accuracy(r2: &[f64; 3], kinds: &[ResidualKind; 3], acceptable: bool) -> String {
    let percent = 100.0 * R2_ACCEPTABLE;
    let poor = joint_list(|j| r2[j] < R2_ACCEPTABLE || r2[j].is_nan());
    let systematic = joint_list(|j| kinds[j] == ResidualKind::Systematic);
    let differenced = joint_list(|j| kinds[j] == ResidualKind::Differenced);
    let mut verdict = if acceptable {
        format!(
            "The accuracy is acceptable: the predictions follow the measurements on every joint \
             and the model explains at least {percent:.0} % of each signal's variance."
        )
    } else {
        format!(
            "The accuracy is not acceptable for model-based control: the model explains less \
             than {percent:.0} % of the variance of {poor}."
        )
    };
    if systematic.is_empty() && differenced.is_empty() {
        verdict.push_str(" The residuals are uncorrelated in time, as sensor noise would be.");
    }
    if !systematic.is_empty() {
        verdict.push_str(&format!(
            " The residuals of {systematic} are positively correlated in time: {} error remains \
             that is not sensor noise.",
            if acceptable {
                "a small systematic"
            } else {
                "a systematic"
            }
        ));
    }
    if !differenced.is_empty() {
        verdict.push_str(&format!(
            " The residuals of {differenced} alternate in sign from sample to sample, the \
             signature of noise in accelerations obtained by differencing velocities."
        ));
    }
    verdict
}

fn suggest_improvement(
    kinds: &[ResidualKind; 3],
    acceptable: bool,
    m2_consistent: bool,
    extended_improves: Option<[bool; 3]>,
) -> String {
    let mut advice: Vec<String> = Vec::new();
    if !m2_consistent {
        advice.push(
            "Since u₂ and u₃ disagree on m₂, the equations do not describe this robot: fix the \
             structure first."
                .to_owned(),
        );
    }
    let improves = extended_improves.unwrap_or([false; 3]);
    let better = joint_list(|j| improves[j]);
    if !better.is_empty() {
        advice.push(format!(
            "Add the missing physics as features: a rotational inertia I₂ q̈₂ about joint 2 \
             (link and motor, independent of q₃) and viscous friction bⱼ q̇ⱼ on every joint keep \
             the problem linear in 7 parameters and remove most of the error of {better}; what \
             remains can be learned by a non-parametric regressor (Gaussian process, LWPR) on \
             the residual."
        ));
    }
    let unexplained = joint_list(|j| kinds[j] == ResidualKind::Systematic && !improves[j]);
    if !unexplained.is_empty() {
        advice.push(format!(
            "The systematic residual of {unexplained} is not removed by inertia and friction \
             features: check the time alignment of the logged signals (a finite-difference \
             acceleration belongs to the interval after its sample, not to the sample), look \
             for other unmodelled effects, or learn the residual non-parametrically."
        ));
    }
    let differenced = joint_list(|j| kinds[j] == ResidualKind::Differenced);
    if !differenced.is_empty() {
        advice.push(format!(
            "For {differenced}, low-pass filter the differentiated accelerations (or estimate \
             q̈ with a smoothing filter) and weight each equation by its noise (weighted least \
             squares)."
        ));
    }
    if advice.is_empty() {
        advice.push(if acceptable {
            "Nothing in the residuals asks for new features; longer and more exciting \
             trajectories (larger, more varied q̈₁ and q̇₂) would shrink the parameters' \
             uncertainty further."
                .to_owned()
        } else {
            "The residuals look like white noise: reduce the noise (better sensors, filtering, \
             weighted least squares) and collect longer, more exciting trajectories."
                .to_owned()
        });
    }
    advice.join(" ")
}

/// The learned θ as a markdown table (2.1 d), with standard errors and, when
/// the data declare it, the true value: the lead writes it to
/// `generated/spinbot-theta.md`.
pub fn theta_table(report: &SpinbotReport) -> String {
    let truth = report.truth.as_ref().map(theta_of);
    let mut table = String::from("| parameter | meaning | learned value | standard error |");
    if truth.is_some() {
        table.push_str(" true value |");
    }
    table.push_str("\n| --- | --- | ---: | ---: |");
    if truth.is_some() {
        table.push_str(" ---: |");
    }
    table.push('\n');
    for i in 0..PARAMETERS {
        let unit = THETA_UNITS[i];
        table.push_str(&format!(
            "| $\\theta_{}$ | ${}$ | {} {unit} | {} {unit} |",
            i + 1,
            THETA_LATEX[i],
            significant(report.theta[i], 5),
            significant(report.theta_std_error[i], 2),
        ));
        if let Some(t) = &truth {
            table.push_str(&format!(" {} {unit} |", significant(t[i], 5)));
        }
        table.push('\n');
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn features_reproduce_the_given_inverse_dynamics() {
        let p = SpinbotParameters {
            m1: 2.5,
            m2: 0.7,
            g: 9.81,
        };
        let (q, qd, qdd) = ([0.1, -0.4, 0.6], [0.3, 1.7, -0.2], [-2.0, 5.0, 0.8]);
        let u = features_transposed(q, qd, qdd) * theta_of(&p);
        let expect = [
            (p.m1 + p.m2) * (qdd[0] + p.g),
            p.m2 * (2.0 * qd[2] * qd[1] * q[2] + q[2] * q[2] * qdd[1]),
            p.m2 * (qdd[2] - q[2] * qd[1] * qd[1]),
        ];
        for j in 0..3 {
            assert!(
                (u[j] - expect[j]).abs() < 1e-12,
                "joint {j}: {} vs {}",
                u[j],
                expect[j]
            );
        }
        let back = parameters_of(&theta_of(&p));
        assert!((back.m1 - p.m1).abs() < 1e-12 && back.m2 == p.m2 && (back.g - p.g).abs() < 1e-12);
    }

    #[test]
    fn exact_data_give_exact_theta_and_zero_residual() {
        let phi = DMatrix::from_row_slice(
            4,
            3,
            &[1.0, 0.0, 1.0, 2.0, 0.0, 1.0, 0.0, 3.0, 0.0, 0.0, -1.0, 0.0],
        );
        let theta = DVector::from_row_slice(&[2.0, 0.5, 20.0]);
        let u = &phi * &theta;
        let fit = least_squares(&phi, &u).unwrap();
        assert!((fit.theta - theta).norm() < 1e-12);
        assert!(fit.residual.norm() < 1e-12);
        assert!(fit.singular_values[0] >= fit.singular_values[2]);
    }

    #[test]
    fn rank_deficient_data_are_rejected() {
        // q̈1 constant: the first and third columns are parallel in the u1 block.
        let phi = DMatrix::from_row_slice(
            4,
            3,
            &[2.0, 0.0, 1.0, 2.0, 0.0, 1.0, 0.0, 3.0, 0.0, 0.0, -1.0, 0.0],
        );
        let u = DVector::from_row_slice(&[1.0, 2.0, 3.0, 4.0]);
        let e = least_squares(&phi, &u).unwrap_err();
        assert!(e.to_string().starts_with("θ is not identifiable"), "{e}");
    }

    #[test]
    fn statistics_match_hand_computations() {
        assert!((root_mean_square(&[3.0, -4.0]) - 12.5_f64.sqrt()).abs() < 1e-15);
        assert_eq!(coefficient_of_determination(&[1.0, 3.0], &[0.0, 0.0]), 1.0);
        assert!((coefficient_of_determination(&[1.0, 3.0], &[1.0, -1.0]) - 0.0).abs() < 1e-15);
        assert!(coefficient_of_determination(&[2.0, 2.0], &[0.0, 0.0]).is_nan());
        assert!((lag_one_autocorrelation(&[1.0, -1.0, 1.0, -1.0]) + 0.75).abs() < 1e-15);
        assert_eq!(significant(9.80665, 3), "9.81");
        assert_eq!(significant(0.0012345, 2), "0.0012");
        assert_eq!(significant(-29.4321, 5), "-29.432");
    }
}
