//! Least-squares learning of the Spinbot's inverse dynamics (Problem 2.1 c–f).
//!
//! The homework's model is linear in its parameters, `u = φ(q, q̇, q̈)ᵀ θ`,
//! with `θ = [m1 + m2, m2, (m1 + m2) g]` when gravity is unknown (2.1 c).
//! Stacking every sample gives the overdetermined system `Φ θ ≈ U` (2.1 d),
//! solved here by a singular value decomposition; the masses and `g` are read
//! back from `θ` (2.1 e) and the fit is judged per joint by RMSE, R² and the
//! residuals' autocorrelation (2.1 f). [`homework`] computes everything the
//! chapter and its figures need.
//!
//! # References
//!
//! * C. H. An, C. G. Atkeson and J. M. Hollerbach, *Model-Based Control of a
//!   Robot Manipulator*, MIT Press, 1988 (parameters linear in the dynamics).

use crate::report::Exhibits;
use crate::report::prose::{Notation, Place, number, significant};
use crate::report::table::{Align, Table};
use crate::spinbot::{FORCE_SYMBOLS, FORCE_UNITS};
use std::fmt;
use std::ops::Range;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::Serialize;

use crate::spinbot::data::{SAMPLE_PERIOD, SpinbotData, SpinbotParameters};

mod truth;
pub use truth::{OmittedEffect, TruthExplanation};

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
    TooLarge(crate::spinbot::data::TooLarge),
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
                "Φ is {}×{} and U has {u} rows; least squares needs Φ of size m×p with \
                 m ≥ p ≥ 1 and U of size m",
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
    /// if every row's residual had the same variance (one equation, one
    /// unit). For stacked equations of different units and noise use
    /// [`LeastSquaresFit::grouped_covariance`].
    pub covariance: DMatrix<f64>,
    /// `W` of the thin SVD `Φ = W S Vᵀ` (m × p), columns in `s`'s order.
    w: DMatrix<f64>,
    /// `S` of the SVD, in nalgebra's order.
    s: DVector<f64>,
    /// `Vᵀ` of the SVD (p × p).
    v_t: DMatrix<f64>,
}

/// The covariance of θ̂ when groups of rows have their own residual variance.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupedCovariance {
    /// `σ̂_g²` per group, in the squared unit of its rows.
    pub variance: Vec<f64>,
    /// Degrees of freedom `n_g − tr H_gg` behind each `σ̂_g²`.
    pub dof: Vec<f64>,
    /// `(ΦᵀΦ)⁻¹ Φᵀ Σ Φ (ΦᵀΦ)⁻¹` with `Σ` diagonal, `σ̂_g²` on group g's rows.
    pub covariance: DMatrix<f64>,
}

impl GroupedCovariance {
    /// Standard errors: square roots of the covariance's diagonal.
    pub fn std_errors(&self) -> Vec<f64> {
        self.covariance
            .diagonal()
            .iter()
            .map(|v| v.sqrt())
            .collect()
    }
}

impl LeastSquaresFit {
    /// The least-squares coefficients `Φ⁺ b = V S⁻¹ Wᵀ b` of another
    /// right-hand side `b` (length m) with the same Φ. Least squares is
    /// linear in the right-hand side, so the coefficients of a sum are the
    /// sum of the coefficients: `θ̂` splits exactly into the parts that each
    /// part of `U` contributes.
    pub fn coefficients_of(&self, b: &DVector<f64>) -> DVector<f64> {
        let scaled = (self.w.transpose() * b).component_div(&self.s);
        self.v_t.transpose() * scaled
    }

    /// Covariance of θ̂ when the rows fall into groups (the equations of
    /// different joints: u1 in N, u2 in N m, u3 in N) whose residuals have
    /// each their own variance:
    ///
    /// `Cov θ̂ = (ΦᵀΦ)⁻¹ Φᵀ Σ Φ (ΦᵀΦ)⁻¹ = V S⁻¹ (Wᵀ Σ W) S⁻¹ Vᵀ`,
    ///
    /// `Σ` diagonal with `σ̂_g² = ‖r_g‖² / (n_g − tr H_gg)` on group g's rows,
    /// computed from the SVD without inverting anything. `groups` should
    /// partition `0..m`; rows outside every group count as exact.
    ///
    /// The degrees of freedom: with `H = Φ Φ⁺ = W Wᵀ` the hat matrix and
    /// `r = (I − H) ε`, `E ‖r_g‖² = σ_g² (n_g − tr H_gg) + Σ_l (σ_l² − σ_g²)
    /// tr(H_gl H_lg)`. The correction `n_g − tr H_gg` (the leverages
    /// `h_ii = ‖W_i‖²` of the group's rows subtracted from its row count) is
    /// the per-group analogue of `m − p`: the groups' degrees of freedom sum
    /// to `m − p`, and `σ̂_g²` is unbiased when the groups' variances are equal
    /// or when no parameter is shared between groups (`H_gl = 0`). Where a
    /// parameter is shared (m2 by u2 and u3) the leak
    /// `Σ_{l≠g} tr(H_gl H_lg) = tr H_gg − tr H_gg²` is at most the group's
    /// share of the p parameters, against its `n_g` rows: a relative bias of
    /// order `p / n_g` times the variances' ratio. A group with less than one
    /// degree of freedom left is given one, as `m − p` is for the whole system.
    pub fn grouped_covariance(&self, groups: &[Range<usize>]) -> GroupedCovariance {
        let leverage = |i: usize| self.w.row(i).norm_squared();
        let mut weight = DVector::zeros(self.residual.len());
        let mut variance = Vec::with_capacity(groups.len());
        let mut dof = Vec::with_capacity(groups.len());
        for group in groups {
            let rows = group.clone();
            let left = (rows.len() as f64 - rows.clone().map(leverage).sum::<f64>()).max(1.0);
            let sigma2 = rows.clone().map(|i| self.residual[i].powi(2)).sum::<f64>() / left;
            for i in rows {
                weight[i] = sigma2;
            }
            variance.push(sigma2);
            dof.push(left);
        }
        // Wᵀ Σ W, then V S⁻¹ (Wᵀ Σ W) S⁻¹ Vᵀ.
        let sigma_w = DMatrix::from_fn(self.w.nrows(), self.w.ncols(), |i, c| {
            weight[i] * self.w[(i, c)]
        });
        let middle = self.w.transpose() * sigma_w;
        let v_s = DMatrix::from_fn(self.v_t.ncols(), self.v_t.nrows(), |r, c| {
            self.v_t[(c, r)] / self.s[c]
        });
        GroupedCovariance {
            variance,
            dof,
            covariance: &v_s * middle * v_s.transpose(),
        }
    }
}

/// Solves `Φ θ ≈ U` (Φ of size m × p, m ≥ p) in the least-squares sense by
/// the SVD `Φ = W S Vᵀ`:
///
/// `θ̂ = V S⁻¹ Wᵀ U`, `Cov θ̂ = σ̂² V S⁻² Vᵀ` (one residual variance for all rows).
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
    let (Ok(theta), Some(w), Some(v_t)) = (svd.solve(u, tolerance), svd.u, svd.v_t) else {
        return Err(not_identifiable());
    };
    let prediction = phi * &theta;
    let residual = u - &prediction;
    let sigma2 = residual.norm_squared() / (rows - p).max(1) as f64;
    let s = svd.singular_values;
    let v_t_scaled = DMatrix::from_fn(p, p, |i, c| v_t[(i, c)] / s[i].powi(2));
    let covariance = v_t.transpose() * v_t_scaled * sigma2;
    Ok(LeastSquaresFit {
        theta,
        prediction,
        residual,
        singular_values: DVector::from_vec(sigma),
        covariance,
        w,
        s,
        v_t,
    })
}

/// The row ranges of the three joints' equations in a stacked system of `n`
/// samples per joint (rows grouped by joint, as [`stacked_system`] builds them).
pub fn joint_rows(n: usize) -> [Range<usize>; 3] {
    std::array::from_fn(|j| j * n..(j + 1) * n)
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
    /// The errors of m1, m2, g split by the effects the file's truth
    /// declares beyond the homework's model; null without truth.
    pub explanation: Option<TruthExplanation>,
    /// Sentences explaining the homework model's errors from the truth, or
    /// saying that the file declares none.
    pub explanation_verdict: String,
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
    /// Figures `spinbot-u1` … `spinbot-u3` and the tables `spinbot-theta`
    /// and `spinbot-bias`.
    #[serde(skip)]
    pub exhibits: Exhibits,
}

const JOINT_TITLES: [&str; 3] = [
    "Force u₁ on the linear axis q₁",
    "Torque u₂ on the rotational axis q₂",
    "Force u₃ on the linear axis q₃",
];
const JOINT_AXES: [&str; 3] = ["u₁ [N]", "u₂ [N m]", "u₃ [N]"];

/// Number of parameters of the extended model.
pub const EXTENDED_PARAMETERS: usize = 10;

/// Names of the extended model's parameters: the homework's θ, a rotational
/// inertia I2 about joint 2 that does not move with q3 (link, motor), a
/// viscous friction coefficient per joint and a Coulomb friction force or
/// torque per joint.
pub const EXTENDED_NAMES: [&str; EXTENDED_PARAMETERS] = [
    "m1 + m2",
    "m2",
    "(m1 + m2) g",
    "I2",
    "b1",
    "b2",
    "b3",
    "fc1",
    "fc2",
    "fc3",
];

/// `sign(x)`, 0 at 0 (NumPy's `sign`): the direction Coulomb friction opposes.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The stacked system of the extended model (2.1 f, "how would you improve
/// it"): Φ of [`stacked_system`] with seven more columns,
///
/// `u1 = θ1 q̈1 + θ3 + b1 q̇1 + fc1 sign(q̇1)`,
/// `u2 = θ2 (2 q̇3 q̇2 q3 + q3² q̈2) + I2 q̈2 + b2 q̇2 + fc2 sign(q̇2)`,
/// `u3 = θ2 (q̈3 − q3 q̇2²) + b3 q̇3 + fc3 sign(q̇3)`, rows grouped by joint as before.
///
/// Coulomb friction on joint 1 is told apart from gravity only where q̇1
/// changes sign: while it keeps one sign, `fc1 sign(q̇1)` is a constant force
/// like `(m1 + m2) g`.
pub fn extended_system(data: &SpinbotData) -> (DMatrix<f64>, DVector<f64>) {
    let n = data.len();
    let (basic, u) = stacked_system(data);
    let mut phi = basic.resize_horizontally(EXTENDED_PARAMETERS, 0.0);
    for k in 0..n {
        phi[(n + k, 3)] = data.qdd()[1][k];
        for j in 0..3 {
            let qd = data.qd()[j][k];
            phi[(j * n + k, 4 + j)] = qd;
            phi[(j * n + k, 7 + j)] = sign(qd);
        }
    }
    (phi, u)
}

/// The extended model's fit, to show what richer features buy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExtendedModel {
    /// Number of parameters, [`EXTENDED_PARAMETERS`].
    pub parameters: usize,
    /// [`EXTENDED_NAMES`].
    pub theta_names: [&'static str; EXTENDED_PARAMETERS],
    /// Learned parameters (kg, kg, N, kg m², N s/m, N m s/rad, N s/m, N, N m, N).
    pub theta: Vec<f64>,
    /// Their standard errors, with one residual variance per equation.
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
    /// Standard error of m1 (first-order propagation, as for the homework's model), kg.
    pub m1_std_error: f64,
    /// Standard error of m2, kg.
    pub m2_std_error: f64,
    /// Standard error of g, m/s².
    pub g_std_error: f64,
    /// The true parameters (an effect the file does not declare is 0); null without truth.
    pub truth: Option<Vec<f64>>,
    /// `(θ̂ − θ) / θ` per parameter, null where θ = 0; null without truth.
    pub truth_relative_error: Option<Vec<Option<f64>>>,
    /// `(θ̂ − θ) / se` per parameter; null without truth.
    pub truth_deviation: Option<Vec<f64>>,
    /// Sentence comparing with the truth; empty without truth.
    pub truth_verdict: String,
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

/// m1, m2 and g of θ = [m1 + m2, m2, (m1 + m2) g] and their standard errors,
/// propagated to first order (delta method) from the covariance of θ̂:
/// `Var m1 = Var θ1 + Var θ2 − 2 Cov(θ1, θ2)`, `Var g = ∇gᵀ Cov ∇g` with
/// `∇g = [−θ3/θ1², 0, 1/θ1]`.
fn constants_with_std_errors(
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

/// Solves Problem 2.1 d–f on `data`: θ̂, the masses and g, the verdicts, the
/// extended model and the figure series.
pub fn homework(data: &SpinbotData) -> Result<SpinbotReport, ModelError> {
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
    let column = |j: usize| -> Vec<f64> { phi.view((j * n, 1), (n, 1)).iter().copied().collect() };
    let (m2_from_u2, m2_from_u2_se) = fit_one(&column(1), &data.u()[1]);
    let (m2_from_u3, m2_from_u3_se) = fit_one(&column(2), &data.u()[2]);
    let m2_consistent = (m2_from_u2 - m2_from_u3).abs()
        <= 3.0 * (m2_from_u2_se.powi(2) + m2_from_u3_se.powi(2)).sqrt();

    let masses_plausible = recovered.m1 > 0.0 && recovered.m2 > 0.0;
    let g_band = G_RELATIVE_TOLERANCE * STANDARD_GRAVITY;
    let gravity_plausible = (recovered.g - STANDARD_GRAVITY).abs() <= g_band;
    let model_plausible = masses_plausible && gravity_plausible && m2_consistent;
    let plausibility_verdict =
        judge_plausibility(&recovered, gravity_plausible, m2_consistent, g_se > g_band);

    let [rmse, r2, rho] = joint_metrics(data.u(), &fit.residual);
    let autocorrelation_threshold = 2.0 / (n as f64).sqrt();
    let accuracy_acceptable = r2.iter().all(|&r| r >= R2_ACCEPTABLE);
    let kinds = rho.map(|r| classify(r, autocorrelation_threshold));

    let extended = extended_model(data, &r2, autocorrelation_threshold, model_plausible);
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
    let explanation_verdict = truth::judge_explanation(explanation.as_ref());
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
    let truth_verdict = judge_truth(truth.as_ref(), &recovered, recovered_se);

    let t = data.time();
    let figures = (0..3)
        .map(|j| {
            super::measured_vs_predicted(
                &format!("spinbot-u{}", j + 1),
                JOINT_TITLES[j],
                JOINT_AXES[j],
                t.clone(),
                (
                    data.u()[j].clone(),
                    fit.prediction.rows(j * n, n).iter().copied().collect(),
                ),
                "predicted by the model",
            )
        })
        .collect();

    let mut report = SpinbotReport {
        samples: n,
        sample_period: SAMPLE_PERIOD,
        phi_rows: phi.nrows(),
        phi_cols: phi.ncols(),
        u_rows: u.len(),
        theta: theta.into(),
        theta_names: THETA_NAMES,
        theta_std_error: std::array::from_fn(|i| cov[(i, i)].sqrt()),
        residual_std: std::array::from_fn(|j| grouped.variance[j].sqrt()),
        condition_number: fit.singular_values[0] / fit.singular_values[PARAMETERS - 1],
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
        explanation,
        explanation_verdict,
        rmse,
        r2,
        residual_autocorrelation: rho,
        autocorrelation_threshold,
        r2_threshold: R2_ACCEPTABLE,
        accuracy_acceptable,
        accuracy_verdict,
        improvement,
        extended,
        exhibits: Exhibits {
            figures,
            ..Exhibits::default()
        },
    };
    report.exhibits.tables = vec![
        theta_table(&report),
        fit_table(&report),
        bias_table(&report),
    ];
    Ok(report)
}

/// Fits the extended model; `None` when the data do not identify its ten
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
    let grouped = fit.grouped_covariance(&joint_rows(data.len()));
    let theta_std_error = grouped.std_errors();
    let (recovered, recovered_se) = constants_with_std_errors(
        &Vector3::new(fit.theta[0], fit.theta[1], fit.theta[2]),
        &grouped.covariance.fixed_view::<3, 3>(0, 0).into_owned(),
    );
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
    let theta: Vec<f64> = fit.theta.iter().copied().collect();
    let check = data
        .truth()
        .map(|t| truth::check_extended(t, &theta, &theta_std_error));
    Some(ExtendedModel {
        m1: recovered.m1,
        m2: recovered.m2,
        g: recovered.g,
        m1_std_error: recovered_se[0],
        m2_std_error: recovered_se[1],
        g_std_error: recovered_se[2],
        plausible,
        parameters: EXTENDED_PARAMETERS,
        theta_names: EXTENDED_NAMES,
        truth_verdict: check
            .as_ref()
            .map_or_else(String::new, |c| c.verdict.clone()),
        truth: check.as_ref().map(|c| c.truth.clone()),
        truth_relative_error: check.as_ref().map(|c| c.relative_error.clone()),
        truth_deviation: check.map(|c| c.deviation),
        theta,
        theta_std_error,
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
        .map(|j| FORCE_SYMBOLS[j])
        .collect();
    and_list(&picked)
}

/// "a", "a and b", "a, b and c".
fn and_list<S: AsRef<str>>(items: &[S]) -> String {
    match items {
        [] => String::new(),
        [one] => one.as_ref().to_owned(),
        [init @ .., last] => {
            let init: Vec<&str> = init.iter().map(AsRef::as_ref).collect();
            format!("{} and {}", init.join(", "), last.as_ref())
        }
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
        problems.push("$m_1 = \\theta_1 - \\theta_2$ comes out negative");
    }
    if p.m2 <= 0.0 || p.m2.is_nan() {
        problems.push("$m_2 = \\theta_2$ comes out negative");
    }
    if !gravity {
        problems.push("$g = \\theta_3/\\theta_1$ is far from Earth's gravity");
    }
    if !m2_consistent {
        problems.push(
            "the $u_2$ and $u_3$ equations, fitted alone, disagree on $m_2$ by more than three standard \
             errors",
        );
    }
    let mut verdict = if problems.is_empty() {
        "Yes: the masses follow from $\\theta$ ($m_2 = \\theta_2$, $m_1 = \\theta_1 - \\theta_2$, $g = \\theta_3/\\theta_1$), both are positive, \
         the two equations that carry $m_2$ agree on it, and $g$ matches Earth's gravity within the \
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
            "Algebraically yes ($m_2 = \\theta_2$, $m_1 = \\theta_1 - \\theta_2$, $g = \\theta_3/\\theta_1$), physically no: {listed}. \
             The learned numbers fit the data but cannot be the robot's constants, so the \
             model's structure does not match the robot that produced the data."
        )
    };
    if g_uncertain {
        verdict.push_str(
            " Moreover $g$ is poorly determined: its standard error exceeds the tolerance, since \
             only the variation of $\\ddot q_1$ separates $(m_1 + m_2)\\ddot q_1$ from $(m_1 + m_2) g$.",
        );
    }
    verdict
}

fn judge_truth(truth: Option<&SpinbotParameters>, p: &SpinbotParameters, se: [f64; 3]) -> String {
    let Some(t) = truth else {
        return String::new();
    };
    // Deviation from the truth in standard errors.
    let z = [
        (p.m1 - t.m1) / se[0],
        (p.m2 - t.m2) / se[1],
        (p.g - t.g) / se[2],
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
            "Since $u_2$ and $u_3$ disagree on $m_2$, the equations do not describe this robot: fix the \
             structure first."
                .to_owned(),
        );
    }
    let improves = extended_improves.unwrap_or([false; 3]);
    let better = joint_list(|j| improves[j]);
    if !better.is_empty() {
        advice.push(format!(
            "Add the missing physics as features: a rotational inertia $I_2 \\ddot q_2$ about joint 2 \
             (link and motor, independent of $q_3$) and viscous and Coulomb friction \
             $b_j\\dot q_j + f_{{cj}}\\operatorname{{sign}}\\dot q_j$ on every joint keep the problem linear in \
             {EXTENDED_PARAMETERS} parameters and remove most of the error of {better}; what \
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
             $\\ddot q$ with a smoothing filter) and weight each equation by its noise (weighted least \
             squares)."
        ));
    }
    if advice.is_empty() {
        advice.push(if acceptable {
            "Nothing in the residuals asks for new features; longer and more exciting \
             trajectories (larger, more varied $\\ddot q_1$ and $\\dot q_2$) would shrink the parameters' \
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

/// The learned θ (2.1 d), with standard errors and, when the data declare
/// it, the true value: table `spinbot-theta`.
pub fn theta_table(report: &SpinbotReport) -> Table {
    let truth = report.truth.as_ref().map(theta_of);
    let mut table = Table::new("spinbot-theta")
        .column("parameter", Align::Left)
        .column("meaning", Align::Left)
        .column("learned value", Align::Right)
        .column("standard error", Align::Right);
    if truth.is_some() {
        table = table.column("true value", Align::Right);
    }
    for i in 0..PARAMETERS {
        let unit = THETA_UNITS[i];
        let mut row = vec![
            format!("$\\theta_{}$", i + 1),
            format!("${}$", THETA_LATEX[i]),
            format!("{} {unit}", significant(report.theta[i], 5)),
            format!("{} {unit}", significant(report.theta_std_error[i], 2)),
        ];
        if let Some(t) = &truth {
            row.push(format!("{} {unit}", significant(t[i], 5)));
        }
        table.push(row);
    }
    table
}

/// How well the model fits each joint (2.1 f): table `spinbot-fit`.
pub fn fit_table(report: &SpinbotReport) -> Table {
    let mut t = Table::new("spinbot-fit")
        .column("joint", Align::Left)
        .column("RMSE", Align::Right)
        .column("$R^2$", Align::Right)
        .column("lag-1 autocorrelation of the residual", Align::Right);
    let cell = |x: f64, notation| number(x, notation, Place::Text);
    for j in 0..3 {
        t.push(vec![
            FORCE_SYMBOLS[j].to_string(),
            format!(
                "{} {}",
                cell(report.rmse[j], Notation::Decimals(3)),
                FORCE_UNITS[j]
            ),
            cell(report.r2[j], Notation::Decimals(4)),
            cell(report.residual_autocorrelation[j], Notation::Decimals(2)),
        ]);
    }
    t
}

/// The split of the homework model's errors by the truth's effects (the
/// section after 2.1 f): table `spinbot-bias`, without rows when the data
/// declare no truth.
pub fn bias_table(report: &SpinbotReport) -> Table {
    truth::bias_table(
        report.explanation.as_ref(),
        [report.m1_std_error, report.m2_std_error, report.g_std_error],
        [report.m2_from_u2_std_error, report.m2_from_u3_std_error],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::{abs_diff_eq, assert_abs_diff_eq};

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
                abs_diff_eq!(u[j], expect[j], epsilon = 1e-12),
                "joint {j}: {} vs {}",
                u[j],
                expect[j]
            );
        }
        let back = parameters_of(&theta_of(&p));
        assert_abs_diff_eq!(back.m1, p.m1, epsilon = 1e-12);
        assert_eq!(back.m2, p.m2);
        assert_abs_diff_eq!(back.g, p.g, epsilon = 1e-12);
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
        assert_abs_diff_eq!(fit.theta, theta, epsilon = 1e-12);
        assert!(fit.residual.norm() < 1e-12);
        assert!(fit.singular_values[0] >= fit.singular_values[2]);
    }

    #[test]
    fn grouped_covariance_of_one_group_is_the_pooled_one() {
        let phi = DMatrix::from_fn(40, 3, |r, c| {
            ((r * 7 + c * 13) % 11) as f64 - 5.0 + c as f64
        });
        let u = DVector::from_fn(40, |r, _| ((r * 5) % 9) as f64 - 4.0);
        let fit = least_squares(&phi, &u).unwrap();
        let one = fit.grouped_covariance(&[Range { start: 0, end: 40 }]);
        assert_abs_diff_eq!(one.dof[0], 37.0, epsilon = 1e-12);
        let scale = fit.covariance.amax();
        assert_abs_diff_eq!(one.covariance, fit.covariance, epsilon = 1e-12 * scale);
        // Two groups: their degrees of freedom sum to m − p.
        let two = fit.grouped_covariance(&[0..15, 15..40]);
        assert_abs_diff_eq!(two.dof.iter().sum::<f64>(), 37.0, epsilon = 1e-12);
        // The coefficients of U are θ̂; of a column of Φ, a unit vector.
        assert_abs_diff_eq!(fit.coefficients_of(&u), fit.theta, epsilon = 1e-12);
        let unit = fit.coefficients_of(&phi.column(1).into_owned());
        assert_abs_diff_eq!(
            unit,
            DVector::from_row_slice(&[0.0, 1.0, 0.0]),
            epsilon = 1e-12
        );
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
        assert_abs_diff_eq!(
            root_mean_square(&[3.0, -4.0]),
            12.5_f64.sqrt(),
            epsilon = 1e-15
        );
        assert_eq!(coefficient_of_determination(&[1.0, 3.0], &[0.0, 0.0]), 1.0);
        assert_abs_diff_eq!(
            coefficient_of_determination(&[1.0, 3.0], &[1.0, -1.0]),
            0.0,
            epsilon = 1e-15
        );
        assert!(coefficient_of_determination(&[2.0, 2.0], &[0.0, 0.0]).is_nan());
        assert_abs_diff_eq!(
            lag_one_autocorrelation(&[1.0, -1.0, 1.0, -1.0]),
            -0.75,
            epsilon = 1e-15
        );
        assert_eq!(significant(9.80665, 3), "9.81");
        assert_eq!(significant(0.0012345, 2), "0.0012");
        assert_eq!(significant(-29.4321, 5), "-29.432");
    }
}
