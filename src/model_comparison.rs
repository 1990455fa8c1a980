//! Better models of the Spinbot, compared by cross-validation, and a forward
//! model (beyond Problem 2.1 f and g).
//!
//! Problem 2.1 f asks how the homework's inverse dynamics model could be
//! improved, 2.1 g names forward models. This module answers both with
//! numbers. Five inverse models `u = f(q, q̇, q̈)` are scored by their k-fold
//! cross-validated RMSE per joint on contiguous blocks of the trajectory:
//! the homework's three shared parameters, one parameter set per joint,
//! per-joint parameters plus viscous and Coulomb friction, the homework's
//! model constrained to physical constants (m1 ≥ 0, m2 ≥ 0, g ≥ 0, solved by
//! non-negative least squares on a reparametrization), and a Gaussian
//! process that knows no physics. The forward model `q̈ = f(q, q̇, u)` is
//! linear in the inverse masses and g and is scored the same way.
//! [`report`] computes everything the chapter and its figures need.

use std::fmt;
use std::ops::Range;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::model_learning::MeasuredVsPredicted;
use crate::spinbot_data::{SpinbotData, SpinbotParameters};

/// Number of cross-validation folds: 5 blocks of 20 samples (40 ms) for the
/// homework's 100 samples. Fewer, longer blocks test prediction on parts of
/// the trajectory the fit has not seen; more folds would leave each model
/// more training data but make the held-out blocks only a few samples long.
pub const FOLDS: usize = 5;

/// Why a comparison cannot be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum ComparisonError {
    /// Fewer samples than folds, or fewer than two folds.
    TooFewSamples {
        /// Samples in the data.
        samples: usize,
        /// Folds asked for.
        folds: usize,
    },
    /// A linear model's feature matrix is empty or has no non-zero singular value.
    NoInformation {
        /// The model's name.
        model: &'static str,
    },
    /// A Gaussian-process Gram matrix was not positive definite even with jitter.
    NotPositiveDefinite {
        /// Lengthscale of the failed kernel.
        lengthscale: f64,
        /// Noise-to-signal variance ratio of the failed kernel.
        noise_ratio: f64,
    },
    /// Inputs and targets of a regression have different lengths, or no rows.
    Shape {
        /// Rows of the inputs.
        inputs: usize,
        /// Length of the targets.
        targets: usize,
    },
}

impl fmt::Display for ComparisonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewSamples { samples, folds } => write!(
                f,
                "cannot cross-validate {samples} samples in {folds} folds: need at least 2 folds \
                 and one sample per fold"
            ),
            Self::NoInformation { model } => write!(
                f,
                "the {model} cannot be fitted: its feature matrix is empty or zero on the \
                 training samples"
            ),
            Self::NotPositiveDefinite {
                lengthscale,
                noise_ratio,
            } => write!(
                f,
                "the Gaussian process's Gram matrix (lengthscale {lengthscale}, noise ratio \
                 {noise_ratio:e}) is not positive definite even with the jitter"
            ),
            Self::Shape { inputs, targets } => write!(
                f,
                "a regression got {inputs} input rows and {targets} targets; they must be equal \
                 and non-zero"
            ),
        }
    }
}

impl std::error::Error for ComparisonError {}

/// The `k` contiguous folds of `0..n`: block `i` is
/// `⌊i n / k⌋ .. ⌊(i + 1) n / k⌋`, so the blocks differ in length by at most one.
///
/// Contiguous rather than shuffled because the samples come from one
/// trajectory at 500 Hz: neighbours are nearly the same state with nearly the
/// same error. A shuffled fold would leave each held-out sample's neighbours
/// in the training set, so a flexible model would score by interpolating
/// between them, and the score would say nothing about new motions.
pub fn contiguous_folds(n: usize, k: usize) -> Result<Vec<Range<usize>>, ComparisonError> {
    if k < 2 || n < k {
        return Err(ComparisonError::TooFewSamples {
            samples: n,
            folds: k,
        });
    }
    Ok((0..k).map(|i| i * n / k..(i + 1) * n / k).collect())
}

/// The inverse-dynamics models compared, in the order of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InverseModel {
    /// The homework's `θ = [m1 + m2, m2, (m1 + m2) g]`, shared by the joints.
    Homework,
    /// Each joint's equation with its own constants:
    /// `u1 = a q̈1 + c`, `u2 = m2' (2 q̇3 q̇2 q3 + q3² q̈2)`, `u3 = m2'' (q̈3 − q3 q̇2²)`.
    PerJoint,
    /// [`InverseModel::PerJoint`] plus `b_j q̇_j + c_j sign(q̇_j)` on every joint.
    Friction,
    /// The homework's model with `m1 ≥ 0`, `m2 ≥ 0`, `(m1 + m2) g ≥ 0`.
    Consistent,
    /// A Gaussian process per joint on the nine inputs `(q, q̇, q̈)`.
    GaussianProcess,
}

impl InverseModel {
    /// Every model, the homework's first.
    pub const ALL: [InverseModel; 5] = [
        Self::Homework,
        Self::PerJoint,
        Self::Friction,
        Self::Consistent,
        Self::GaussianProcess,
    ];

    /// Short name for tables and sentences.
    pub fn name(self) -> &'static str {
        match self {
            Self::Homework => "homework model",
            Self::PerJoint => "per-joint model",
            Self::Friction => "friction model",
            Self::Consistent => "physically consistent model",
            Self::GaussianProcess => "Gaussian process",
        }
    }

    /// Number of parameters (for the GP: hyper-parameters per joint).
    pub fn parameters(self) -> usize {
        match self {
            Self::Homework | Self::Consistent => 3,
            Self::PerJoint => 4,
            Self::Friction => 10,
            Self::GaussianProcess => 3,
        }
    }
}

/// The features of one sample for a linear model: row `j` multiplies θ to give `u_j`.
///
/// Parameter layout — homework and consistent: `[m1 + m2, m2, (m1 + m2) g]`;
/// per joint: `[a1, c1, m2', m2'']`; friction: per joint then
/// `[b1, b2, b3, c1, c2, c3]` (viscous, Coulomb).
fn linear_rows(model: InverseModel, q: [f64; 3], qd: [f64; 3], qdd: [f64; 3]) -> [Vec<f64>; 3] {
    let (q3, qd2, qd3) = (q[2], qd[1], qd[2]);
    let f2 = 2.0 * qd3 * qd2 * q3 + q3 * q3 * qdd[1];
    let f3 = qdd[2] - q3 * qd2 * qd2;
    match model {
        InverseModel::Homework | InverseModel::Consistent => [
            vec![qdd[0], 0.0, 1.0],
            vec![0.0, f2, 0.0],
            vec![0.0, f3, 0.0],
        ],
        InverseModel::PerJoint | InverseModel::Friction => {
            let mut rows = [
                vec![qdd[0], 1.0, 0.0, 0.0],
                vec![0.0, 0.0, f2, 0.0],
                vec![0.0, 0.0, 0.0, f3],
            ];
            if model == InverseModel::Friction {
                for (j, row) in rows.iter_mut().enumerate() {
                    let mut friction = [0.0; 6];
                    friction[j] = qd[j];
                    friction[3 + j] = sign(qd[j]);
                    row.extend(friction);
                }
            }
            rows
        }
        InverseModel::GaussianProcess => unreachable!("the GP has no linear features"),
    }
}

/// `sign(x)`, 0 at 0 (NumPy's `sign`): the direction Coulomb friction opposes.
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

fn sample(data: &SpinbotData, k: usize) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let at = |s: &[Vec<f64>; 3]| [s[0][k], s[1][k], s[2][k]];
    (at(data.q()), at(data.qd()), at(data.qdd()))
}

/// The stacked system `Φ θ ≈ U` of a linear model over the samples `rows`,
/// rows grouped by joint.
fn linear_system(
    model: InverseModel,
    data: &SpinbotData,
    rows: &[usize],
) -> (DMatrix<f64>, DVector<f64>) {
    let n = rows.len();
    let p = model.parameters();
    let mut phi = DMatrix::zeros(3 * n, p);
    let mut u = DVector::zeros(3 * n);
    for (i, &k) in rows.iter().enumerate() {
        let (q, qd, qdd) = sample(data, k);
        for (j, row) in linear_rows(model, q, qd, qdd).iter().enumerate() {
            phi.row_mut(j * n + i).copy_from_slice(row);
            u[j * n + i] = data.u()[j][k];
        }
    }
    (phi, u)
}

/// Divides every column of `a` by its norm (1 for a zero column) and returns the norms.
///
/// Friction columns are O(1), inertial ones O(100): equilibrating first makes
/// the rank decision of the SVD and the tolerances of NNLS independent of units.
fn equilibrate(a: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let scale: Vec<f64> = a
        .column_iter()
        .map(|c| match c.norm() {
            s if s > 0.0 => s,
            _ => 1.0,
        })
        .collect();
    let scaled = DMatrix::from_fn(a.nrows(), a.ncols(), |r, c| a[(r, c)] / scale[c]);
    (scaled, scale)
}

/// Minimum-norm least squares by truncated SVD of the equilibrated `Φ`:
/// `θ̂ = D⁻¹ V Σ⁺ Wᵀ U` for `Φ D⁻¹ = W Σ Vᵀ`. Returns θ̂ and whether a singular
/// value was truncated (below `σ_max · max(m, p) · ε`, NumPy's rank tolerance).
///
/// Truncation happens in a training fold where a Coulomb feature `sign(q̇_j)`
/// never changes sign and so equals the constant column: the fold cannot
/// tell friction from gravity, and the minimum-norm solution splits them.
fn min_norm_least_squares(
    phi: &DMatrix<f64>,
    u: &DVector<f64>,
    model: &'static str,
) -> Result<(DVector<f64>, bool), ComparisonError> {
    let (m, p) = phi.shape();
    if m == 0 || p == 0 || u.len() != m {
        return Err(ComparisonError::NoInformation { model });
    }
    let (scaled, scale) = equilibrate(phi);
    let svd = scaled.svd(true, true);
    let sigma_max = svd.singular_values.max();
    if sigma_max.is_nan() || sigma_max <= 0.0 {
        return Err(ComparisonError::NoInformation { model });
    }
    let tolerance = sigma_max * m.max(p) as f64 * f64::EPSILON;
    let truncated = svd
        .singular_values
        .iter()
        .filter(|&&s| s > tolerance)
        .count()
        < p;
    let z = svd
        .solve(u, tolerance)
        .map_err(|_| ComparisonError::NoInformation { model })?;
    let theta = DVector::from_fn(p, |i, _| z[i] / scale[i]);
    Ok((theta, truncated))
}

/// The solution of a non-negative least-squares problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Nnls {
    /// `x̂ = argmin ‖A x − b‖² subject to x ≥ 0`.
    pub x: DVector<f64>,
    /// Per entry: the bound `x_i = 0` is active at the solution.
    pub active: Vec<bool>,
}

/// Non-negative least squares `min ‖A x − b‖²` subject to `x ≥ 0`, by the
/// Lawson–Hanson active-set method.
///
/// The passive set P holds the free variables. Each outer step frees the
/// bound variable whose gradient `w = Aᵀ(b − A x)` points most into the
/// feasible side, solves the unconstrained problem on P (truncated SVD), and
/// steps back to the boundary when that solution leaves `x ≥ 0`. It stops
/// when no bound variable has `w_i > 0`: these are the KKT conditions of the
/// convex problem, so the result is its global minimum. If the unconstrained
/// solution is feasible, every variable ends free and x̂ is that solution.
/// Columns are equilibrated first (a positive scaling keeps `x ≥ 0`).
pub fn nnls(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<Nnls, ComparisonError> {
    const MODEL: &str = "non-negative least-squares problem";
    let (m, p) = a.shape();
    if m == 0 || p == 0 || b.len() != m {
        return Err(ComparisonError::Shape {
            inputs: m,
            targets: b.len(),
        });
    }
    let (scaled, scale) = equilibrate(a);
    // Gradient entries below this are rounding: the columns have unit norm,
    // so |w_i| ≤ ‖b‖ and 1e-12 of it is far below any real descent direction.
    let tol = 1e-12 * b.norm().max(f64::MIN_POSITIVE);
    let mut x = DVector::<f64>::zeros(p);
    let mut passive = vec![false; p];
    let solve_passive = |passive: &[bool]| -> Result<DVector<f64>, ComparisonError> {
        let cols: Vec<usize> = (0..p).filter(|&i| passive[i]).collect();
        let sub = DMatrix::from_fn(m, cols.len(), |r, c| scaled[(r, cols[c])]);
        let (z, _) = min_norm_least_squares(&sub, b, MODEL)?;
        let mut s = DVector::zeros(p);
        for (c, &i) in cols.iter().enumerate() {
            s[i] = z[c];
        }
        Ok(s)
    };
    // Each outer step adds one variable; inner steps only remove. 3p outer
    // steps is the customary cap, never reached on well-posed problems.
    for _ in 0..3 * p {
        let w = scaled.transpose() * (b - &scaled * &x);
        let Some(j) = (0..p)
            .filter(|&i| !passive[i] && w[i] > tol)
            .max_by(|&i, &k| w[i].total_cmp(&w[k]))
        else {
            break;
        };
        passive[j] = true;
        loop {
            let s = solve_passive(&passive)?;
            if (0..p).all(|i| !passive[i] || s[i] > 0.0) {
                x = s;
                break;
            }
            // Step from x towards s until the first passive variable hits 0.
            let alpha = (0..p)
                .filter(|&i| passive[i] && s[i] <= 0.0)
                .map(|i| x[i] / (x[i] - s[i]))
                .fold(1.0, f64::min);
            x += (&s - &x) * alpha;
            for i in 0..p {
                if passive[i] && x[i] <= tol {
                    passive[i] = false;
                    x[i] = 0.0;
                }
            }
        }
    }
    Ok(Nnls {
        x: DVector::from_fn(p, |i, _| x[i] / scale[i]),
        active: passive.iter().map(|&free| !free).collect(),
    })
}

/// The homework's model fitted with physical constants, on all samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConsistentFit {
    /// `θ = [m1 + m2, m2, (m1 + m2) g]` of the constrained fit.
    pub theta: [f64; 3],
    /// Point mass at joint 2, kg (≥ 0).
    pub m1: f64,
    /// Point mass at the end effector, kg (≥ 0).
    pub m2: f64,
    /// Gravity, m/s² (≥ 0; NaN if both masses are 0).
    pub g: f64,
    /// Which bounds are active, for `[m1, m2, (m1 + m2) g]`.
    pub active: [bool; 3],
    /// The unconstrained (homework) θ on the same samples, for comparison.
    pub unconstrained_theta: [f64; 3],
}

/// `θ = T p` with `p = [m1, m2, (m1 + m2) g]`: `θ1 = p1 + p2`, `θ2 = p2`, `θ3 = p3`.
///
/// The physical constraints are linear in θ (`θ2 ≥ 0`, `θ1 − θ2 ≥ 0`,
/// `θ3 ≥ 0`); in p they are plain bounds `p ≥ 0`, so `min ‖Φ T p − U‖²`,
/// `p ≥ 0` is an NNLS problem. `g > 0` is strict: a minimum on the open set
/// need not exist, so we solve on its closure `g ≥ 0` and report whether
/// the bound is active (it would mean the data ask for g ≤ 0).
const CONSISTENT_T: [[f64; 3]; 3] = [[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The physically consistent fit of `Φ θ ≈ U` (see [`CONSISTENT_T`]).
fn consistent_theta(
    phi: &DMatrix<f64>,
    u: &DVector<f64>,
) -> Result<(DVector<f64>, [bool; 3]), ComparisonError> {
    let t = DMatrix::from_fn(3, 3, |r, c| CONSISTENT_T[r][c]);
    let sol = nnls(&(phi * &t), u)?;
    Ok((&t * &sol.x, [sol.active[0], sol.active[1], sol.active[2]]))
}

/// Fits the homework's model subject to `m1 ≥ 0`, `m2 ≥ 0`, `(m1 + m2) g ≥ 0`.
pub fn consistent_fit(data: &SpinbotData) -> Result<ConsistentFit, ComparisonError> {
    let rows: Vec<usize> = (0..data.len()).collect();
    let (phi, u) = linear_system(InverseModel::Homework, data, &rows);
    let (theta, active) = consistent_theta(&phi, &u)?;
    let (free, _) = min_norm_least_squares(&phi, &u, InverseModel::Homework.name())?;
    Ok(ConsistentFit {
        theta: [theta[0], theta[1], theta[2]],
        m1: theta[0] - theta[1],
        m2: theta[1],
        g: theta[2] / theta[0],
        active,
        unconstrained_theta: [free[0], free[1], free[2]],
    })
}

/// Hyper-parameters of a Gaussian process on standardized inputs and targets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GpHyper {
    /// RBF lengthscale ℓ, in standard deviations of the inputs.
    pub lengthscale: f64,
    /// Noise-to-signal variance ratio `r = σ_n² / σ_f²`.
    pub noise_ratio: f64,
}

/// Added to the diagonal of the unit-variance Gram matrix before Cholesky.
///
/// The RBF Gram matrix of 80 nearby points has eigenvalues down to rounding
/// (1e-16): without a floor, Cholesky fails or amplifies rounding. 1e-10 of
/// the signal variance is far below the smallest noise ratio on the grid
/// (1e-8) and changes an interpolant only at the 1e-10 level.
pub const GP_JITTER: f64 = 1e-10;

/// Lengthscales tried by [`GaussianProcess::fit_by_marginal_likelihood`]:
/// `2^i` for i = −1..=8, 0.5 to 256 standard deviations. Nine standardized
/// inputs put typical pairs about √18 ≈ 4 apart, so the grid spans "each
/// sample on its own" to "almost a quadratic polynomial".
pub fn lengthscale_grid() -> Vec<f64> {
    (-1..=8).map(|i| 2f64.powi(i)).collect()
}

/// Noise ratios tried: `10^(−i)` for i = 0..=8 (the smallest still 100
/// times the jitter).
pub fn noise_ratio_grid() -> Vec<f64> {
    (0..=8).map(|i| 10f64.powi(-i)).collect()
}

/// Gaussian-process regression with an RBF kernel,
/// `k(x, x') = σ_f² exp(−‖x − x'‖² / (2ℓ²))`, and Gaussian noise σ_n².
///
/// Inputs are standardized per dimension and targets to zero mean and unit
/// variance with the training statistics. For given ℓ and `r = σ_n²/σ_f²`
/// the signal variance that maximizes the marginal likelihood is
/// `σ̂_f² = yᵀ (K + r I)⁻¹ y / n` (K the unit-variance Gram matrix), so only
/// (ℓ, r) are searched. The posterior mean is `m(x) = k(x, X) (K + r I)⁻¹ y`,
/// independent of σ_f².
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianProcess {
    /// Standardized training inputs, row-major `n × d`.
    inputs: Vec<f64>,
    dims: usize,
    alpha: Vec<f64>,
    input_mean: Vec<f64>,
    input_scale: Vec<f64>,
    target_mean: f64,
    target_scale: f64,
    /// The hyper-parameters used.
    pub hyper: GpHyper,
    /// `σ̂_f²` of the standardized targets.
    pub signal_variance: f64,
    /// Log marginal likelihood of the standardized targets at (ℓ, r, σ̂_f²).
    pub log_marginal_likelihood: f64,
}

/// Standardized training data and their pairwise squared distances, shared
/// by every grid point of a hyper-parameter search.
struct GpData {
    inputs: Vec<f64>,
    dims: usize,
    targets: Vec<f64>,
    squared_distances: Vec<f64>,
    input_mean: Vec<f64>,
    input_scale: Vec<f64>,
    target_mean: f64,
    target_scale: f64,
}

impl GpData {
    fn new(x: &DMatrix<f64>, y: &[f64]) -> Result<Self, ComparisonError> {
        let (n, dims) = x.shape();
        if n == 0 || y.len() != n {
            return Err(ComparisonError::Shape {
                inputs: n,
                targets: y.len(),
            });
        }
        let (input_mean, input_scale) =
            mean_and_scale(x.column_iter().map(|c| c.iter().copied().collect()));
        let inputs: Vec<f64> = (0..n * dims)
            .map(|i| (x[(i / dims, i % dims)] - input_mean[i % dims]) / input_scale[i % dims])
            .collect();
        let (target_mean, target_scale) = mean_and_scale(std::iter::once(y.to_vec()));
        let targets = y
            .iter()
            .map(|v| (v - target_mean[0]) / target_scale[0])
            .collect();
        let mut squared_distances = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..i {
                let d = squared_distance(
                    &inputs[i * dims..(i + 1) * dims],
                    &inputs[j * dims..(j + 1) * dims],
                );
                squared_distances[i * n + j] = d;
                squared_distances[j * n + i] = d;
            }
        }
        Ok(Self {
            inputs,
            dims,
            targets,
            squared_distances,
            input_mean,
            input_scale,
            target_mean: target_mean[0],
            target_scale: target_scale[0],
        })
    }

    /// The unit-variance Gram matrix `K_ij = exp(−d_ij² / (2ℓ²))`, row-major.
    fn gram(&self, lengthscale: f64) -> Vec<f64> {
        let two_l2 = 2.0 * lengthscale * lengthscale;
        self.squared_distances
            .iter()
            .map(|d| (-d / two_l2).exp())
            .collect()
    }

    /// The GP for `hyper`, given the Gram matrix of its lengthscale.
    ///
    /// With `K̃ = K + (r + jitter) I = L Lᵀ` and `α = K̃⁻¹ y`:
    /// `log p(y) = −½ n log(2π σ̂_f²) − Σ log L_ii − ½ n`.
    fn condition(&self, gram: &[f64], hyper: GpHyper) -> Result<GaussianProcess, ComparisonError> {
        let n = self.targets.len();
        // The Gram matrix is symmetric, so row-major is column-major too.
        let mut k = DMatrix::from_column_slice(n, n, gram);
        for i in 0..n {
            k[(i, i)] += hyper.noise_ratio + GP_JITTER;
        }
        let chol = k.cholesky().ok_or(ComparisonError::NotPositiveDefinite {
            lengthscale: hyper.lengthscale,
            noise_ratio: hyper.noise_ratio,
        })?;
        let alpha: Vec<f64> = chol
            .solve(&DVector::from_column_slice(&self.targets))
            .iter()
            .copied()
            .collect();
        let nf = n as f64;
        let fit: f64 = self.targets.iter().zip(&alpha).map(|(a, b)| a * b).sum();
        let signal_variance = (fit / nf).max(f64::MIN_POSITIVE);
        let log_det_half: f64 = chol.l_dirty().diagonal().iter().map(|d| d.ln()).sum();
        Ok(GaussianProcess {
            inputs: self.inputs.clone(),
            dims: self.dims,
            alpha,
            input_mean: self.input_mean.clone(),
            input_scale: self.input_scale.clone(),
            target_mean: self.target_mean,
            target_scale: self.target_scale,
            hyper,
            signal_variance,
            log_marginal_likelihood: -0.5 * nf * (std::f64::consts::TAU * signal_variance).ln()
                - log_det_half
                - 0.5 * nf,
        })
    }
}

impl GaussianProcess {
    /// Conditions the GP with hyper-parameters `hyper` on inputs `x` (one row
    /// per sample) and targets `y`.
    pub fn fit(x: &DMatrix<f64>, y: &[f64], hyper: GpHyper) -> Result<Self, ComparisonError> {
        let data = GpData::new(x, y)?;
        data.condition(&data.gram(hyper.lengthscale), hyper)
    }

    /// The GP whose (ℓ, r) on [`lengthscale_grid`] × [`noise_ratio_grid`]
    /// maximize the log marginal likelihood of the training data. A grid
    /// point whose Cholesky fails is skipped; it is an error only if all fail.
    pub fn fit_by_marginal_likelihood(
        x: &DMatrix<f64>,
        y: &[f64],
    ) -> Result<Self, ComparisonError> {
        let data = GpData::new(x, y)?;
        let mut best: Option<Self> = None;
        let mut last_error = None;
        for &lengthscale in &lengthscale_grid() {
            let gram = data.gram(lengthscale);
            for &noise_ratio in &noise_ratio_grid() {
                let hyper = GpHyper {
                    lengthscale,
                    noise_ratio,
                };
                match data.condition(&gram, hyper) {
                    Ok(gp) => {
                        if best
                            .as_ref()
                            .is_none_or(|b| gp.log_marginal_likelihood > b.log_marginal_likelihood)
                        {
                            best = Some(gp);
                        }
                    }
                    Err(e) => last_error = Some(e),
                }
            }
        }
        match (best, last_error) {
            (Some(gp), _) => Ok(gp),
            (None, Some(e)) => Err(e),
            (None, None) => unreachable!("the grids are not empty"),
        }
    }

    /// Posterior mean at `x` (raw input, one value per dimension).
    pub fn predict(&self, x: &[f64]) -> f64 {
        let z: Vec<f64> = (0..self.dims)
            .map(|c| (x[c] - self.input_mean[c]) / self.input_scale[c])
            .collect();
        let two_l2 = 2.0 * self.hyper.lengthscale.powi(2);
        let mean: f64 = self
            .inputs
            .chunks_exact(self.dims)
            .zip(&self.alpha)
            .map(|(xi, a)| a * (-squared_distance(xi, &z) / two_l2).exp())
            .sum();
        self.target_mean + self.target_scale * mean
    }
}

/// Mean and standard deviation (population; 1 if the series is constant) of each series.
fn mean_and_scale(series: impl Iterator<Item = Vec<f64>>) -> (Vec<f64>, Vec<f64>) {
    series
        .map(|s| {
            let n = s.len() as f64;
            let m = s.iter().sum::<f64>() / n;
            let sd = (s.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt();
            (m, if sd > 0.0 { sd } else { 1.0 })
        })
        .unzip()
}

fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    let mut d = 0.0;
    for k in 0..a.len() {
        d += (a[k] - b[k]) * (a[k] - b[k]);
    }
    d
}

/// The GP's input for sample `k`: `[q1, q2, q3, q̇1, q̇2, q̇3, q̈1, q̈2, q̈3]`.
fn gp_input(data: &SpinbotData, k: usize) -> [f64; 9] {
    let (q, qd, qdd) = sample(data, k);
    [
        q[0], q[1], q[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2],
    ]
}

/// An inverse model fitted to some samples.
#[derive(Debug, Clone, PartialEq)]
pub enum FittedInverse {
    /// A linear model and its θ.
    Linear {
        /// Which model.
        model: InverseModel,
        /// θ̂ in the model's parameter layout.
        theta: DVector<f64>,
        /// The fit truncated a singular value (a direction the data do not excite).
        rank_deficient: bool,
    },
    /// One Gaussian process per joint.
    Gp(Box<[GaussianProcess; 3]>),
}

impl FittedInverse {
    /// Predicted `[u1, u2, u3]` at `(q, q̇, q̈)`.
    pub fn predict(&self, q: [f64; 3], qd: [f64; 3], qdd: [f64; 3]) -> [f64; 3] {
        match self {
            Self::Linear { model, theta, .. } => {
                let rows = linear_rows(*model, q, qd, qdd);
                std::array::from_fn(|j| rows[j].iter().zip(theta.iter()).map(|(a, b)| a * b).sum())
            }
            Self::Gp(gps) => {
                let x = [
                    q[0], q[1], q[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2],
                ];
                std::array::from_fn(|j| gps[j].predict(&x))
            }
        }
    }
}

/// Fits `model` to the samples `rows` of `data`.
pub fn fit_inverse(
    model: InverseModel,
    data: &SpinbotData,
    rows: &[usize],
) -> Result<FittedInverse, ComparisonError> {
    if model == InverseModel::GaussianProcess {
        let x = DMatrix::from_fn(rows.len(), 9, |r, c| gp_input(data, rows[r])[c]);
        let mut gps = Vec::with_capacity(3);
        for j in 0..3 {
            let y: Vec<f64> = rows.iter().map(|&k| data.u()[j][k]).collect();
            gps.push(GaussianProcess::fit_by_marginal_likelihood(&x, &y)?);
        }
        let gps: [GaussianProcess; 3] = gps.try_into().expect("three joints");
        return Ok(FittedInverse::Gp(Box::new(gps)));
    }
    let (phi, u) = linear_system(model, data, rows);
    let (theta, rank_deficient) = if model == InverseModel::Consistent {
        (consistent_theta(&phi, &u)?.0, false)
    } else {
        min_norm_least_squares(&phi, &u, model.name())?
    };
    Ok(FittedInverse::Linear {
        model,
        theta,
        rank_deficient,
    })
}

/// Held-out predictions and scores of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossValidation {
    /// Per joint, the prediction of each sample by the fit without its fold.
    pub predictions: [Vec<f64>; 3],
    /// `sqrt(mean((u − û_cv)²))` per joint.
    pub rmse: [f64; 3],
    /// `1 − Σ (u − û_cv)² / Σ (u − ū)²` per joint (can be negative).
    pub r2: [f64; 3],
    /// Folds whose training fit truncated a singular value.
    pub rank_deficient_folds: usize,
}

/// k-fold cross-validation of `model` on contiguous blocks ([`contiguous_folds`]).
pub fn cross_validate(
    model: InverseModel,
    data: &SpinbotData,
    folds: usize,
) -> Result<CrossValidation, ComparisonError> {
    let n = data.len();
    let mut predictions: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
    let mut rank_deficient_folds = 0;
    for block in contiguous_folds(n, folds)? {
        let train: Vec<usize> = (0..n).filter(|k| !block.contains(k)).collect();
        let fit = fit_inverse(model, data, &train)?;
        if let FittedInverse::Linear {
            rank_deficient: true,
            ..
        } = fit
        {
            rank_deficient_folds += 1;
        }
        for k in block {
            let (q, qd, qdd) = sample(data, k);
            let u = fit.predict(q, qd, qdd);
            for j in 0..3 {
                predictions[j][k] = u[j];
            }
        }
    }
    let (rmse, r2) = scores(data.u(), &predictions);
    Ok(CrossValidation {
        predictions,
        rmse,
        r2,
        rank_deficient_folds,
    })
}

/// RMSE and R² per joint of `predicted` against `measured`.
fn scores(measured: &[Vec<f64>; 3], predicted: &[Vec<f64>; 3]) -> ([f64; 3], [f64; 3]) {
    let mut rmse = [0.0; 3];
    let mut r2 = [0.0; 3];
    for j in 0..3 {
        let n = measured[j].len() as f64;
        let sse: f64 = measured[j]
            .iter()
            .zip(&predicted[j])
            .map(|(a, b)| (a - b).powi(2))
            .sum();
        let mean = measured[j].iter().sum::<f64>() / n;
        let sst: f64 = measured[j].iter().map(|a| (a - mean).powi(2)).sum();
        rmse[j] = (sse / n).sqrt();
        r2[j] = if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN };
    }
    (rmse, r2)
}

/// Standard deviation per joint of a signal (population, over all samples).
fn spread(signal: &[Vec<f64>; 3]) -> [f64; 3] {
    std::array::from_fn(|j| {
        let n = signal[j].len() as f64;
        let mean = signal[j].iter().sum::<f64>() / n;
        (signal[j].iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n).sqrt()
    })
}

/// The forward model's parameters `ψ = [1/(m1 + m2), g, 1/m2]`.
pub const FORWARD_NAMES: [&str; 3] = ["1/(m1 + m2)", "g", "1/m2"];

/// The forward model's stacked system over the samples `rows`: `Ψ ψ ≈ Y`
/// with the known kinematic terms moved to the left, plus those terms.
///
/// From the dynamics,
/// `q̈1 = (1/(m1+m2)) u1 − g`, `q̈2 + 2 q̇3 q̇2 / q3 = (1/m2) u2 / q3²`,
/// `q̈3 − q3 q̇2² = (1/m2) u3`: linear in ψ, with the Coriolis and centrifugal
/// terms parameter-free. Rows grouped by joint; returns `(Ψ, Y, offset)`
/// with `q̈ = Ψ ψ + offset`.
pub fn forward_system(
    data: &SpinbotData,
    rows: &[usize],
) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let n = rows.len();
    let mut psi = DMatrix::zeros(3 * n, 3);
    let mut offset = DVector::zeros(3 * n);
    let mut y = DVector::zeros(3 * n);
    for (i, &k) in rows.iter().enumerate() {
        let (q, qd, qdd) = sample(data, k);
        let u = [data.u()[0][k], data.u()[1][k], data.u()[2][k]];
        let (features, known) = forward_rows(q, qd, u);
        for j in 0..3 {
            psi.row_mut(j * n + i).copy_from_slice(&features[j]);
            offset[j * n + i] = known[j];
            y[j * n + i] = qdd[j] - known[j];
        }
    }
    (psi, y, offset)
}

/// Rows of Ψ and the known terms of one sample (see [`forward_system`]).
fn forward_rows(q: [f64; 3], qd: [f64; 3], u: [f64; 3]) -> ([[f64; 3]; 3], [f64; 3]) {
    let (q3, qd2, qd3) = (q[2], qd[1], qd[2]);
    (
        [
            [u[0], -1.0, 0.0],
            [0.0, 0.0, u[1] / (q3 * q3)],
            [0.0, 0.0, u[2]],
        ],
        [0.0, -2.0 * qd3 * qd2 / q3, q3 * qd2 * qd2],
    )
}

/// The forward model fitted by least squares.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ForwardFit {
    /// `ψ̂ = [1/(m1 + m2), g, 1/m2]`.
    pub psi: [f64; 3],
    /// `m1 = 1/ψ1 − 1/ψ3`, kg.
    pub m1: f64,
    /// `m2 = 1/ψ3`, kg.
    pub m2: f64,
    /// `g = ψ2`, m/s².
    pub g: f64,
}

impl ForwardFit {
    /// Predicted `[q̈1, q̈2, q̈3]` at `(q, q̇, u)`.
    pub fn predict(&self, q: [f64; 3], qd: [f64; 3], u: [f64; 3]) -> [f64; 3] {
        let (features, known) = forward_rows(q, qd, u);
        std::array::from_fn(|j| {
            known[j]
                + features[j]
                    .iter()
                    .zip(&self.psi)
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
        })
    }
}

/// Least-squares fit of the forward model on the samples `rows`.
pub fn fit_forward(data: &SpinbotData, rows: &[usize]) -> Result<ForwardFit, ComparisonError> {
    let (psi_matrix, y, _) = forward_system(data, rows);
    let (psi, _) = min_norm_least_squares(&psi_matrix, &y, "forward model")?;
    Ok(ForwardFit {
        psi: [psi[0], psi[1], psi[2]],
        m1: 1.0 / psi[0] - 1.0 / psi[2],
        m2: 1.0 / psi[2],
        g: psi[1],
    })
}

/// One row of the comparison table, an entry of `spinbot.models`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelScore {
    /// Which model.
    pub model: InverseModel,
    /// Its name ([`InverseModel::name`]).
    pub name: &'static str,
    /// Number of parameters (GP: hyper-parameters per joint).
    pub parameters: usize,
    /// Cross-validated RMSE per joint, [N, N m, N].
    pub cv_rmse: [f64; 3],
    /// `cv_rmse` divided by the standard deviation of each u_j (dimensionless).
    pub cv_nrmse: [f64; 3],
    /// Cross-validated R² per joint.
    pub cv_r2: [f64; 3],
    /// RMSE per joint of the fit on all samples, evaluated on them.
    pub train_rmse: [f64; 3],
    /// Folds whose training fit was rank deficient (0 for the GP).
    pub rank_deficient_folds: usize,
}

/// Hyper-parameters the GP chose on all samples, per joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpChoice {
    /// Lengthscale per joint, standard deviations of the inputs.
    pub lengthscale: [f64; 3],
    /// Noise ratio σ_n²/σ_f² per joint.
    pub noise_ratio: [f64; 3],
    /// Smallest and largest lengthscale of the grid.
    pub lengthscale_range: [f64; 2],
    /// Smallest and largest noise ratio of the grid.
    pub noise_ratio_range: [f64; 2],
    /// Jitter [`GP_JITTER`] added to the unit-variance Gram matrix.
    pub jitter: f64,
    /// Per joint: a chosen value lies on the edge of its grid, so the
    /// marginal likelihood might rise further outside it.
    pub at_grid_edge: [bool; 3],
}

/// Summary of the comparison, under `spinbot.comparison`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonSummary {
    /// Number of folds k.
    pub folds: usize,
    /// Samples per fold (the shortest fold).
    pub fold_samples: usize,
    /// Duration of the shortest fold, s.
    pub fold_seconds: f64,
    /// Per joint, the index into `models` of the lowest CV RMSE.
    pub best: [usize; 3],
    /// Per joint, the name of that model.
    pub best_name: [&'static str; 3],
    /// Per joint, the homework model's CV RMSE divided by the best one's.
    pub improvement_factor: [f64; 3],
    /// Sentences: which model wins per joint and by how much.
    pub verdict: String,
    /// Sentence on the physically consistent fit.
    pub consistent_verdict: String,
    /// Sentence on the Gaussian process against the physical models.
    pub gp_verdict: String,
    /// The constrained fit on all samples.
    pub consistent: ConsistentFit,
    /// The GP's hyper-parameters on all samples.
    pub gp: GpChoice,
}

/// The forward model's scores, under `spinbot.forward`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForwardModel {
    /// [`FORWARD_NAMES`].
    pub names: [&'static str; 3],
    /// The fit on all samples.
    pub fit: ForwardFit,
    /// The data's ground truth `[1/(m1 + m2), g, 1/m2]`, null for the course's file.
    pub truth_psi: Option<[f64; 3]>,
    /// Relative errors of the recovered `[m1, m2, g]`; null without truth.
    pub truth_relative_error: Option<[f64; 3]>,
    /// Cross-validated RMSE of q̈ per joint, [m/s², rad/s², m/s²].
    pub cv_rmse: [f64; 3],
    /// Cross-validated R² of q̈ per joint.
    pub cv_r2: [f64; 3],
    /// R² per joint of the fit on all samples.
    pub train_r2: [f64; 3],
    /// Sentence judging the forward model.
    pub verdict: String,
}

/// Everything the chapter "Beyond the homework: better models of the
/// Spinbot" needs. The stage stores `models` under `spinbot.models`,
/// `comparison` under `spinbot.comparison` and `forward` under
/// `spinbot.forward`; `forward_series` feeds the figures only.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonReport {
    /// One entry per [`InverseModel::ALL`], the homework's first.
    pub models: Vec<ModelScore>,
    /// Folds, winners, verdicts, the constrained fit and the GP's choice.
    pub comparison: ComparisonSummary,
    /// The forward model.
    pub forward: ForwardModel,
    /// Figures `spinbot-forward-1` … `-3`.
    pub forward_series: [MeasuredVsPredicted; 3],
}

const U_SYMBOLS: [&str; 3] = ["u₁", "u₂", "u₃"];
const U_UNITS: [&str; 3] = ["N", "N m", "N"];

/// Two CV errors within this relative distance count as a tie: with 100
/// correlated samples, a few percent is within the scatter of the estimate.
pub const TIE_TOLERANCE: f64 = 0.05;

/// Compares the inverse models and scores the forward model on `data`.
pub fn report(data: &SpinbotData) -> Result<ComparisonReport, ComparisonError> {
    let n = data.len();
    let all: Vec<usize> = (0..n).collect();
    let folds = contiguous_folds(n, FOLDS)?;
    let u_spread = spread(data.u());

    let mut models = Vec::new();
    for model in InverseModel::ALL {
        let cv = cross_validate(model, data, FOLDS)?;
        let fit = fit_inverse(model, data, &all)?;
        let train: [Vec<f64>; 3] = std::array::from_fn(|j| {
            all.iter()
                .map(|&k| {
                    let (q, qd, qdd) = sample(data, k);
                    fit.predict(q, qd, qdd)[j]
                })
                .collect()
        });
        let (train_rmse, _) = scores(data.u(), &train);
        models.push(ModelScore {
            model,
            name: model.name(),
            parameters: model.parameters(),
            cv_rmse: cv.rmse,
            cv_nrmse: std::array::from_fn(|j| cv.rmse[j] / u_spread[j]),
            cv_r2: cv.r2,
            train_rmse,
            rank_deficient_folds: cv.rank_deficient_folds,
        });
    }

    let best: [usize; 3] = std::array::from_fn(|j| {
        (0..models.len())
            .min_by(|&a, &b| models[a].cv_rmse[j].total_cmp(&models[b].cv_rmse[j]))
            .unwrap_or(0)
    });
    let improvement_factor =
        std::array::from_fn(|j| models[0].cv_rmse[j] / models[best[j]].cv_rmse[j]);
    let verdict = judge_winners(&models, &best);

    let consistent = consistent_fit(data)?;
    let consistent_verdict = judge_consistent(&consistent, &models);
    let gp_verdict = judge_gp(&models);

    let x = DMatrix::from_fn(n, 9, |r, c| gp_input(data, r)[c]);
    let mut gp_hyper = Vec::new();
    for j in 0..3 {
        gp_hyper.push(GaussianProcess::fit_by_marginal_likelihood(&x, &data.u()[j])?.hyper);
    }
    let (ls, nr) = (lengthscale_grid(), noise_ratio_grid());
    let gp = GpChoice {
        lengthscale: std::array::from_fn(|j| gp_hyper[j].lengthscale),
        noise_ratio: std::array::from_fn(|j| gp_hyper[j].noise_ratio),
        lengthscale_range: [ls[0], ls[ls.len() - 1]],
        noise_ratio_range: [nr[nr.len() - 1], nr[0]],
        jitter: GP_JITTER,
        at_grid_edge: std::array::from_fn(|j| {
            let h = gp_hyper[j];
            [ls[0], ls[ls.len() - 1]].contains(&h.lengthscale)
                || [nr[0], nr[nr.len() - 1]].contains(&h.noise_ratio)
        }),
    };

    let fold_samples = folds.iter().map(|b| b.len()).min().unwrap_or(0);
    let comparison = ComparisonSummary {
        folds: FOLDS,
        fold_samples,
        fold_seconds: fold_samples as f64 * crate::spinbot_data::SAMPLE_PERIOD,
        best,
        best_name: best.map(|b| models[b].name),
        improvement_factor,
        verdict,
        consistent_verdict,
        gp_verdict,
        consistent,
        gp,
    };

    let (forward, forward_series) = forward_model(data, &folds)?;
    Ok(ComparisonReport {
        models,
        comparison,
        forward,
        forward_series,
    })
}

fn forward_model(
    data: &SpinbotData,
    folds: &[Range<usize>],
) -> Result<(ForwardModel, [MeasuredVsPredicted; 3]), ComparisonError> {
    let n = data.len();
    let all: Vec<usize> = (0..n).collect();
    let predict_with = |fit: &ForwardFit, k: usize| {
        let (q, qd, _) = sample(data, k);
        fit.predict(q, qd, [data.u()[0][k], data.u()[1][k], data.u()[2][k]])
    };
    let mut held_out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
    for block in folds {
        let train: Vec<usize> = all.iter().copied().filter(|k| !block.contains(k)).collect();
        let fit = fit_forward(data, &train)?;
        for k in block.clone() {
            let a = predict_with(&fit, k);
            for j in 0..3 {
                held_out[j][k] = a[j];
            }
        }
    }
    let fit = fit_forward(data, &all)?;
    let in_sample: [Vec<f64>; 3] =
        std::array::from_fn(|j| all.iter().map(|&k| predict_with(&fit, k)[j]).collect());
    let (cv_rmse, cv_r2) = scores(data.qdd(), &held_out);
    let (_, train_r2) = scores(data.qdd(), &in_sample);
    let truth = data.truth().map(|t| t.parameters);
    let truth_psi = truth.map(|p: SpinbotParameters| [1.0 / (p.m1 + p.m2), p.g, 1.0 / p.m2]);
    let truth_relative_error = truth.map(|p| {
        [
            (fit.m1 - p.m1) / p.m1,
            (fit.m2 - p.m2) / p.m2,
            (fit.g - p.g) / p.g,
        ]
    });
    let verdict = judge_forward(&cv_r2, &fit, truth_relative_error);
    let t = data.time();
    const TITLES: [&str; 3] = [
        "Acceleration of q1: measured and predicted by the forward model (held-out folds)",
        "Acceleration of q2: measured and predicted by the forward model (held-out folds)",
        "Acceleration of q3: measured and predicted by the forward model (held-out folds)",
    ];
    const AXES: [&str; 3] = ["q̈1 [m/s²]", "q̈2 [rad/s²]", "q̈3 [m/s²]"];
    let series = std::array::from_fn(|j| MeasuredVsPredicted {
        figure: format!("spinbot-forward-{}", j + 1),
        title: TITLES[j].to_owned(),
        y_label: AXES[j].to_owned(),
        t: t.clone(),
        measured: data.qdd()[j].clone(),
        predicted: held_out[j].clone(),
    });
    Ok((
        ForwardModel {
            names: FORWARD_NAMES,
            fit,
            truth_psi,
            truth_relative_error,
            cv_rmse,
            cv_r2,
            train_r2,
            verdict,
        },
        series,
    ))
}

fn judge_winners(models: &[ModelScore], best: &[usize; 3]) -> String {
    let mut sentences = Vec::new();
    for j in 0..3 {
        let winner = &models[best[j]];
        let e = winner.cv_rmse[j];
        let runner_up = (0..models.len())
            .filter(|&i| i != best[j])
            .min_by(|&a, &b| models[a].cv_rmse[j].total_cmp(&models[b].cv_rmse[j]))
            .map(|i| &models[i]);
        let homework = models[0].cv_rmse[j];
        let mut s = format!(
            "On {} the {} predicts held-out blocks best ({} {}",
            U_SYMBOLS[j],
            winner.name,
            three(e),
            U_UNITS[j]
        );
        if best[j] == 0 {
            s.push(')');
        } else if homework <= e * (1.0 + TIE_TOLERANCE) {
            s.push_str(&format!(
                ", hardly better than the homework model's {} {})",
                three(homework),
                U_UNITS[j]
            ));
        } else {
            s.push_str(&format!(
                ", {} times smaller than the homework model's {} {})",
                factor(homework / e),
                three(homework),
                U_UNITS[j]
            ));
        }
        if let Some(r) = runner_up
            && r.cv_rmse[j] <= e * (1.0 + TIE_TOLERANCE)
        {
            {
                s.push_str(&format!(
                    ", practically tied with the {} ({} {})",
                    r.name,
                    three(r.cv_rmse[j]),
                    U_UNITS[j]
                ));
            }
        }
        s.push('.');
        sentences.push(s);
    }
    for m in models.iter().filter(|m| m.rank_deficient_folds > 0) {
        sentences.push(format!(
            "In {} of the {FOLDS} folds the training blocks do not determine every parameter \
             of the {}{}, and its held-out predictions rest on the minimum-norm solution.",
            count_word(m.rank_deficient_folds),
            m.name,
            if m.model == InverseModel::Friction {
                ": where a joint velocity keeps one sign, its Coulomb feature sign(q̇) is a \
                 constant, indistinguishable from gravity"
            } else {
                ""
            }
        ));
    }
    sentences.join(" ")
}

fn judge_consistent(fit: &ConsistentFit, models: &[ModelScore]) -> String {
    const BOUNDS: [&str; 3] = ["m₁ ≥ 0", "m₂ ≥ 0", "(m₁ + m₂) g ≥ 0"];
    let active: Vec<&str> = (0..3)
        .filter(|&i| fit.active[i])
        .map(|i| BOUNDS[i])
        .collect();
    if active.is_empty() {
        return "The unconstrained fit already has positive masses and gravity, so the \
                physically consistent fit is the same fit: the constraints cost nothing and \
                change nothing."
            .to_owned();
    }
    let (free, bound) = (&models[0], &models[3]);
    let change: Vec<String> = (0..3)
        .map(|j| {
            format!(
                "{:+.0} %",
                100.0 * (bound.cv_rmse[j] / free.cv_rmse[j] - 1.0)
            )
        })
        .collect();
    format!(
        "The unconstrained fit violates {}; the constrained fit holds it at the bound \
         (m₁ = {}, m₂ = {} kg, g = {} m/s²). This changes the CV RMSE by {}, {} and {} on \
         u₁, u₂, u₃: physical consistency makes the constants meaningful but cannot repair a \
         model whose structure misses part of the physics.",
        active.join(" and "),
        three(fit.m1),
        three(fit.m2),
        three(fit.g),
        change[0],
        change[1],
        change[2]
    )
}

fn judge_gp(models: &[ModelScore]) -> String {
    let gp = &models[4];
    let physical = &models[..4];
    let beats: Vec<&str> = (0..3)
        .filter(|&j| physical.iter().all(|m| gp.cv_rmse[j] < m.cv_rmse[j]))
        .map(|j| U_SYMBOLS[j])
        .collect();
    let overfits = (0..3).any(|j| gp.train_rmse[j] < 0.5 * gp.cv_rmse[j]);
    let mut s = if beats.is_empty() {
        "The Gaussian process, which knows no physics, loses to the best physical model on \
         every joint: each held-out block is a stretch of the motion whose states it has not \
         seen, and away from its training data it falls back to the mean."
            .to_owned()
    } else {
        format!(
            "The Gaussian process, which knows no physics, beats every physical model on {}: \
             there the physical models miss an effect that the data nonetheless constrain.",
            list(&beats)
        )
    };
    if overfits {
        s.push_str(
            " Its error on its own training samples is far below its cross-validated error, \
             which is why a model must be scored on data it was not fitted to.",
        );
    }
    s
}

fn judge_forward(cv_r2: &[f64; 3], fit: &ForwardFit, truth_error: Option<[f64; 3]>) -> String {
    let good: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j] >= crate::model_learning::R2_ACCEPTABLE)
        .map(|j| ["q̈₁", "q̈₂", "q̈₃"][j])
        .collect();
    let poor: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j].is_nan() || cv_r2[j] < crate::model_learning::R2_ACCEPTABLE)
        .map(|j| ["q̈₁", "q̈₂", "q̈₃"][j])
        .collect();
    let mut s = if poor.is_empty() {
        format!(
            "The forward model predicts the held-out accelerations well on every joint \
             (cross-validated R² ≥ {:.2}).",
            crate::model_learning::R2_ACCEPTABLE
        )
    } else if good.is_empty() {
        "The forward model predicts none of the held-out accelerations well.".to_owned()
    } else {
        format!(
            "The forward model predicts {} well but not {}.",
            list(&good),
            list(&poor)
        )
    };
    let plausible = fit.m1 > 0.0 && fit.m2 > 0.0 && fit.g > 0.0;
    s.push_str(if plausible {
        " Its constants are physically plausible."
    } else {
        " Its recovered constants are not all positive, so it inherits the inverse model's \
         structural error."
    });
    if let Some(e) = truth_error {
        let worst = e.iter().fold(0.0_f64, |w, x| w.max(x.abs()));
        s.push_str(&format!(
            " The data were simulated, and the forward model recovers m₁, m₂ and g to within \
             {:.1} % of the truth.",
            100.0 * worst
        ));
    }
    s
}

fn count_word(n: usize) -> String {
    match n {
        1 => "one".to_owned(),
        2 => "two".to_owned(),
        3 => "three".to_owned(),
        4 => "four".to_owned(),
        _ => n.to_string(),
    }
}

fn list(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => (*one).to_owned(),
        [init @ .., last] => format!("{} and {}", init.join(", "), last),
    }
}

/// Three significant digits, plain decimal.
fn three(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = (2 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

/// A ratio as "1.3" or "12".
fn factor(x: f64) -> String {
    if x < 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.0}")
    }
}

/// The comparison as a markdown table: per model the CV RMSE and CV R² per
/// joint, the best of each joint in bold. The stage writes it to
/// `generated/spinbot-models.md`.
pub fn comparison_table(report: &ComparisonReport) -> String {
    let mut t = String::from(
        "| # | model | parameters | CV RMSE $u_1$ [N] | CV RMSE $u_2$ [N m] | CV RMSE $u_3$ [N] \
         | CV $R^2$ $u_1$ | CV $R^2$ $u_2$ | CV $R^2$ $u_3$ |\n\
         | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for (i, m) in report.models.iter().enumerate() {
        let cell = |j: usize| {
            let v = three(m.cv_rmse[j]);
            if report.comparison.best[j] == i {
                format!("**{v}**")
            } else {
                v
            }
        };
        t.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} |\n",
            i + 1,
            m.name,
            m.parameters,
            cell(0),
            cell(1),
            cell(2),
            m.cv_r2[0],
            m.cv_r2[1],
            m.cv_r2[2]
        ));
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_are_contiguous_and_cover_every_sample_once() {
        let folds = contiguous_folds(103, 5).unwrap();
        assert_eq!(folds.len(), 5);
        assert_eq!(folds[0].start, 0);
        assert_eq!(folds[4].end, 103);
        for w in folds.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
        assert!(folds.iter().all(|b| b.len() == 20 || b.len() == 21));
        assert!(contiguous_folds(3, 5).is_err());
        assert!(contiguous_folds(10, 1).is_err());
    }

    #[test]
    fn nnls_matches_a_hand_solved_problem() {
        // min (x1 − 1)² + (x2 + 2)²: unconstrained (1, −2), constrained (1, 0).
        let a = DMatrix::identity(2, 2);
        let b = DVector::from_row_slice(&[1.0, -2.0]);
        let s = nnls(&a, &b).unwrap();
        assert!((s.x[0] - 1.0).abs() < 1e-14 && s.x[1] == 0.0, "{}", s.x);
        assert_eq!(s.active, vec![false, true]);
        // A coupled problem: the optimum on x2 = 0 is x1 = a₁ᵀb / a₁ᵀa₁.
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 1.0, 2.0, 1.0, 3.0]);
        let b = DVector::from_row_slice(&[3.0, 2.0, 1.0]);
        let s = nnls(&a, &b).unwrap();
        assert!((s.x[0] - 2.0).abs() < 1e-12 && s.x[1] == 0.0, "{}", s.x);
    }

    #[test]
    fn forward_rows_invert_the_inverse_dynamics() {
        let p = SpinbotParameters {
            m1: 2.5,
            m2: 0.7,
            g: 9.81,
        };
        let (q, qd, qdd) = ([0.1, -0.4, 0.6], [0.3, 1.7, -0.2], [-2.0, 5.0, 0.8]);
        let u = crate::spinbot_sim::inverse_dynamics(&p, q, qd, qdd);
        let fit = ForwardFit {
            psi: [1.0 / (p.m1 + p.m2), p.g, 1.0 / p.m2],
            m1: p.m1,
            m2: p.m2,
            g: p.g,
        };
        let a = fit.predict(q, qd, u);
        for j in 0..3 {
            assert!(
                (a[j] - qdd[j]).abs() < 1e-12,
                "joint {j}: {} vs {}",
                a[j],
                qdd[j]
            );
        }
    }

    #[test]
    fn number_formats() {
        assert_eq!(three(0.012345), "0.0123");
        assert_eq!(three(12.345), "12.3");
        assert_eq!(three(1234.5), "1234");
        assert_eq!(factor(3.04159), "3.0");
        assert_eq!(factor(30.4159), "30");
    }
}
