//! Better models of the Spinbot, compared by cross-validation, and a forward
//! model (beyond Problem 2.1 f and g).
//!
//! Problem 2.1 f asks how the homework's inverse dynamics model could be
//! improved, 2.1 g names forward models. This module answers both with
//! numbers. Six inverse models `u = f(q, q̇, q̈)` are scored by their k-fold
//! cross-validated RMSE per joint, on contiguous blocks of the trajectory
//! and on random folds: the homework's three shared parameters, one
//! parameter set per joint, per-joint parameters plus link inertia and
//! viscous and Coulomb friction, the homework's model constrained to
//! physical constants (m1 ≥ 0, m2 ≥ 0, g ≥ 0, solved by non-negative least
//! squares on a reparametrization), a Gaussian process that knows no
//! physics, and the semi-parametric model: the friction model as the mean
//! plus a Gaussian process on its residuals. The linear models are fitted by
//! streaming QR ([`crate::linalg::streaming`]), so their memory does not grow with
//! the samples. The forward model `q̈ = f(q, q̇, u)` is linear in the inverse
//! masses and g and is scored the same way.
//! [`evaluate`] and [`forward_model`] compute everything the chapter and its
//! figures need, as numbers and series, and the facts that choose the
//! chapter's wording (in `facts`).
//!
//! # References
//!
//! * C. E. Rasmussen and C. K. I. Williams, *Gaussian Processes for Machine
//!   Learning*, MIT Press, 2006.
//! * D. Nguyen-Tuong and J. Peters, "Model learning for robot control: a
//!   survey", Cognitive Processing 12(4), 2011 (semi-parametric models).

mod evaluate;
mod facts;
mod floor;
mod forward;
mod gp;
mod nnls;

pub use evaluate::*;
pub use facts::*;
pub use floor::*;
pub use forward::*;
pub use gp::*;
pub use nnls::*;

use crate::stats;
use std::fmt;
use std::ops::Range;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::ShapeError;
use crate::linalg::LinalgError;
use crate::linalg::streaming::StreamingLeastSquares;
use crate::spinbot::data::{SpinbotData, SpinbotParameters};
use crate::spinbot::learning::sign;

/// Number of cross-validation folds: 5 blocks of 20 samples (40 ms) for the
/// homework's 100 samples. Fewer, longer blocks test prediction on parts of
/// the trajectory the fit has not seen; more folds would leave each model
/// more training data but make the held-out blocks only a few samples long.
pub const FOLDS: usize = 5;

/// Seed of the NumPy-compatible generator that shuffles the samples into
/// the random folds.
pub const RANDOM_FOLD_SEED: u32 = 12;

/// Why a comparison cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ComparisonError {
    /// Fewer samples than folds, or fewer than two folds.
    #[error(
        "cannot cross-validate {samples} samples in {folds} folds: need at least 2 folds and one \
         sample per fold"
    )]
    TooFewSamples {
        /// Samples in the data.
        samples: usize,
        /// Folds asked for.
        folds: usize,
    },
    /// A linear model's feature matrix is empty or has no non-zero singular value.
    #[error(
        "the {model} cannot be fitted: its feature matrix is empty or zero on the training samples"
    )]
    NoInformation {
        /// The model's name.
        model: &'static str,
    },
    /// A Gaussian-process Gram matrix was not positive definite even with
    /// the noise floor.
    #[error(
        "the Gaussian process's Gram matrix (noise variance {noise_variance:e}) is not positive \
         definite"
    )]
    NotPositiveDefinite {
        /// Noise variance of the failed kernel (standardized units).
        noise_variance: f64,
    },
    /// Inputs and targets of a regression have different lengths, or no rows.
    #[error(
        "a regression got {inputs} input rows and {targets} targets; they must be equal and \
         non-zero"
    )]
    Shape {
        /// Rows of the inputs.
        inputs: usize,
        /// Length of the targets.
        targets: usize,
    },
    /// Two things that must have the same length do not.
    #[error(transparent)]
    DimensionMismatch(#[from] ShapeError),
    /// A logged value is too large to compute with.
    #[error(transparent)]
    TooLarge(crate::spinbot::data::TooLarge),
    /// A decomposition of a model's matrix failed; the decomposition's error
    /// is the source.
    #[error("the {model} cannot be fitted")]
    Numerics {
        /// The model's name.
        model: &'static str,
        /// What went wrong.
        #[source]
        error: LinalgError,
    },
    /// The forward model divides by `q3²`, which is 0 at this sample.
    #[error(fmt = divides_by_zero)]
    DividesByZero {
        /// The sample, counted from 1 (the value's column in the data file's rows).
        sample: usize,
        /// Its `q3`, 0 or so small that `q3²` underflows.
        q3: f64,
    },
    /// A force or torque is the same at every sample: errors relative to its
    /// spread, and R², are undefined.
    #[error(
        "{signal} is {} at every sample: the comparison scores errors relative to each \
         signal's spread, which is 0",
        readable(*.value)
    )]
    ConstantSignal {
        /// `u1`, `u2` or `u3`.
        signal: &'static str,
        /// Its value.
        value: f64,
    },
    /// A model's features or targets overflow at a sample.
    #[error(
        "the {model}'s features are not finite at sample {sample}: products of the data's values \
         there exceed the range of f64"
    )]
    NonFiniteFeature {
        /// The model's name.
        model: &'static str,
        /// The sample, counted from 1.
        sample: usize,
    },
}

/// The message of [`ComparisonError::DividesByZero`], with the sample's time.
fn divides_by_zero(sample: &usize, q3: &f64, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let t = (sample - 1) as f64 * crate::spinbot::data::SAMPLE_PERIOD;
    if *q3 == 0.0 {
        write!(f, "q3 is 0 at sample {sample} (t = {t:.3} s)")?;
    } else {
        write!(
            f,
            "q3 = {q3:e} at sample {sample} (t = {t:.3} s) is so small that q3² is 0 in f64"
        )?;
    }
    write!(f, ": the forward model divides by q3²")
}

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

/// How the samples are split into held-out folds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FoldKind {
    /// Contiguous blocks of the trajectory ([`contiguous_folds`]):
    /// extrapolation along the motion.
    Blocks,
    /// A random partition ([`random_folds`]): interpolation between neighbours.
    Random,
}

/// The `k` folds of `0..n` after shuffling with [`RANDOM_FOLD_SEED`]: fold
/// `i` holds the samples at shuffled positions `⌊i n / k⌋ .. ⌊(i + 1) n / k⌋`,
/// sorted. Each held-out sample then has its neighbours in the training
/// set, so the score measures interpolation between nearby states.
pub fn random_folds(n: usize, k: usize) -> Result<Vec<Vec<usize>>, ComparisonError> {
    let blocks = contiguous_folds(n, k)?;
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = crate::course::numpy::RandomState::new(RANDOM_FOLD_SEED);
    // Fisher–Yates with uniform draws from the generator.
    for i in (1..n).rev() {
        let j = ((rng.random_sample() * (i + 1) as f64) as usize).min(i);
        order.swap(i, j);
    }
    Ok(blocks
        .into_iter()
        .map(|b| {
            let mut f: Vec<usize> = order[b].to_vec();
            f.sort_unstable();
            f
        })
        .collect())
}

/// The held-out index sets of a fold kind.
pub fn folds(kind: FoldKind, n: usize, k: usize) -> Result<Vec<Vec<usize>>, ComparisonError> {
    match kind {
        FoldKind::Blocks => Ok(contiguous_folds(n, k)?
            .into_iter()
            .map(|b| b.collect())
            .collect()),
        FoldKind::Random => random_folds(n, k),
    }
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
    /// [`InverseModel::PerJoint`] plus the rotational inertia `I q̈2` of
    /// joint 2's link and `b_j q̇_j + c_j sign(q̇_j)` on every joint.
    Friction,
    /// The homework's model with `m1 ≥ 0`, `m2 ≥ 0`, `(m1 + m2) g ≥ 0`.
    Consistent,
    /// A Gaussian process per joint on the nine inputs `(q, q̇, q̈)`.
    GaussianProcess,
    /// The friction model as the mean plus a Gaussian process on its residuals.
    SemiParametric,
}

/// Parameters of the friction model: per joint (4), link inertia (1),
/// viscous (3) and Coulomb (3).
const FRICTION_PARAMETERS: usize = 11;

/// Hyper-parameters of a GP on the nine inputs: nine lengthscales, signal
/// and noise variance.
const GP_PARAMETERS: usize = 11;

impl InverseModel {
    /// Every model, the homework's first.
    pub const ALL: [InverseModel; 6] = [
        Self::Homework,
        Self::PerJoint,
        Self::Friction,
        Self::Consistent,
        Self::GaussianProcess,
        Self::SemiParametric,
    ];

    /// Short name for tables and sentences.
    pub fn name(self) -> &'static str {
        match self {
            Self::Homework => "homework model",
            Self::PerJoint => "per-joint model",
            Self::Friction => "friction model",
            Self::Consistent => "physically consistent model",
            Self::GaussianProcess => "Gaussian process",
            Self::SemiParametric => "semi-parametric model",
        }
    }

    /// Number of parameters per joint's fit (GPs: hyper-parameters per
    /// joint; semi-parametric: the friction model's plus the GP's).
    pub fn parameters(self) -> usize {
        match self {
            Self::Homework | Self::Consistent => 3,
            Self::PerJoint => 4,
            Self::Friction => FRICTION_PARAMETERS,
            Self::GaussianProcess => GP_PARAMETERS,
            Self::SemiParametric => FRICTION_PARAMETERS + GP_PARAMETERS,
        }
    }

    /// Whether the model is linear in its parameters (fitted by least squares).
    pub fn is_parametric(self) -> bool {
        !matches!(self, Self::GaussianProcess | Self::SemiParametric)
    }
}

/// The features of one sample for a linear model: row `j` multiplies θ to give `u_j`.
///
/// Parameter layout — homework and consistent: `[m1 + m2, m2, (m1 + m2) g]`;
/// per joint: `[a1, c1, m2', m2'']`; friction: per joint, then the link
/// inertia `I`, then `[b1, b2, b3, c1, c2, c3]` (viscous, Coulomb).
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
        InverseModel::PerJoint | InverseModel::Friction | InverseModel::SemiParametric => {
            let mut rows = [
                vec![qdd[0], 1.0, 0.0, 0.0],
                vec![0.0, 0.0, f2, 0.0],
                vec![0.0, 0.0, 0.0, f3],
            ];
            if model != InverseModel::PerJoint {
                for (j, row) in rows.iter_mut().enumerate() {
                    let mut extra = [0.0; 7];
                    if j == 1 {
                        extra[0] = qdd[1];
                    }
                    extra[1 + j] = qd[j];
                    extra[4 + j] = sign(qd[j]);
                    row.extend(extra);
                }
            }
            rows
        }
        InverseModel::GaussianProcess => unreachable!("the GP has no linear features"),
    }
}

/// Number of columns of [`linear_rows`].
fn linear_columns(model: InverseModel) -> usize {
    match model {
        InverseModel::SemiParametric => FRICTION_PARAMETERS,
        m => m.parameters(),
    }
}

fn sample(data: &SpinbotData, k: usize) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let at = |s: &[Vec<f64>; 3]| [s[0][k], s[1][k], s[2][k]];
    (at(data.q()), at(data.qd()), at(data.qdd()))
}

/// The stacked system `Φ θ ≈ U` of a linear model over the samples `rows`,
/// reduced as it streams by ([`StreamingLeastSquares`]): only the
/// triangular factor `R` of `Φ = Q R` and `c = Qᵀ U` are kept, `O(p²)`
/// numbers whatever the number of samples, and `‖Φ θ − U‖² = ‖R θ − c‖² + RSS`
/// for every θ, so every least-squares problem on `Φ` is one on `R`.
///
/// A sample whose features are not finite (their products overflow) is an error.
fn reduced_system(
    model: InverseModel,
    data: &SpinbotData,
    rows: &[usize],
) -> Result<StreamingLeastSquares, ComparisonError> {
    let no_information = |_| ComparisonError::NoInformation {
        model: model.name(),
    };
    let mut ls = StreamingLeastSquares::new(linear_columns(model)).map_err(no_information)?;
    for &k in rows {
        let (q, qd, qdd) = sample(data, k);
        for (j, row) in linear_rows(model, q, qd, qdd).iter().enumerate() {
            if !row.iter().all(|v| v.is_finite()) {
                return Err(ComparisonError::NonFiniteFeature {
                    model: model.name(),
                    sample: k + 1,
                });
            }
            ls.push_row(row, data.u()[j][k]).map_err(no_information)?;
        }
    }
    Ok(ls)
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
/// `θ̂ = D⁻¹ V Σ⁺ Wᵀ U` for `Φ D⁻¹ = W Σ Vᵀ`. Returns θ̂ and the rank, the
/// number of singular values kept (above `σ_max · max(m, p) · ε`, the crate's one
/// rank rule [`crate::linalg::lstsq::rank_tolerance`],
/// with `m` the rows of the original system: `rows` if `phi` is a reduced
/// factor `R`, whose singular values and column norms are those of `Φ`).
///
/// Truncation happens in a training fold where a Coulomb feature `sign(q̇_j)`
/// never changes sign and so equals the constant column: the fold cannot
/// tell friction from gravity, and the minimum-norm solution splits them.
fn reduced_min_norm(
    phi: &DMatrix<f64>,
    u: &DVector<f64>,
    rows: usize,
    model: &'static str,
) -> Result<(DVector<f64>, usize), ComparisonError> {
    let (m, p) = phi.shape();
    if m == 0 || p == 0 || u.len() != m {
        return Err(ComparisonError::NoInformation { model });
    }
    let (scaled, scale) = equilibrate(phi);
    let svd = crate::linalg::svd(scaled, true, true, "its equilibrated feature matrix")
        .map_err(|error| ComparisonError::Numerics { model, error })?;
    let sigma_max = svd.singular_values.max();
    if sigma_max <= 0.0 {
        return Err(ComparisonError::NoInformation { model });
    }
    let tolerance = crate::linalg::lstsq::rank_tolerance(sigma_max, rows.max(m), p);
    let rank = svd
        .singular_values
        .iter()
        .filter(|&&s| s > tolerance)
        .count();
    let z = svd
        .solve(u, tolerance)
        .map_err(|_| ComparisonError::NoInformation { model })?;
    let theta = DVector::from_fn(p, |i, _| z[i] / scale[i]);
    Ok((theta, rank))
}

/// [`reduced_min_norm`] of a full system `Φ θ ≈ U`.
fn min_norm_least_squares(
    phi: &DMatrix<f64>,
    u: &DVector<f64>,
    model: &'static str,
) -> Result<(DVector<f64>, usize), ComparisonError> {
    reduced_min_norm(phi, u, phi.nrows(), model)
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
        /// The trace of its hat matrix: the rank of the features (of the
        /// free ones for the constrained fit, whose active bounds fix the rest).
        effective_dof: usize,
    },
    /// One Gaussian process per joint, on top of a linear mean (the
    /// semi-parametric model) or of none.
    Gp {
        /// The mean: a fitted linear model, or `None` for the plain GP.
        mean: Option<Box<FittedInverse>>,
        /// One GP per joint, on the targets less the mean.
        gps: Box<[GaussianProcess; 3]>,
    },
}

impl FittedInverse {
    /// Predicted `[u1, u2, u3]` at `(q, q̇, q̈)`.
    pub fn predict(&self, q: [f64; 3], qd: [f64; 3], qdd: [f64; 3]) -> [f64; 3] {
        match self {
            Self::Linear { model, theta, .. } => {
                let rows = linear_rows(*model, q, qd, qdd);
                std::array::from_fn(|j| rows[j].iter().zip(theta.iter()).map(|(a, b)| a * b).sum())
            }
            Self::Gp { mean, gps } => {
                let x = [
                    q[0], q[1], q[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2],
                ];
                let base = mean.as_ref().map_or([0.0; 3], |m| m.predict(q, qd, qdd));
                std::array::from_fn(|j| base[j] + gps[j].predict(&x))
            }
        }
    }

    /// Per joint, the effective degrees of freedom: a linear model's rank
    /// (its parameters are shared by the joints, so the same on each), a
    /// GP's trace of its hat matrix ([`GaussianProcess::effective_dof`]),
    /// plus its mean's rank for the semi-parametric model.
    pub fn effective_dof(&self) -> Result<[f64; 3], ComparisonError> {
        match self {
            Self::Linear { effective_dof, .. } => Ok([*effective_dof as f64; 3]),
            Self::Gp { mean, gps } => {
                let base = mean.as_ref().map_or(Ok([0.0; 3]), |m| m.effective_dof())?;
                let mut dof = base;
                for (d, gp) in dof.iter_mut().zip(gps.iter()) {
                    *d += gp.effective_dof()?;
                }
                Ok(dof)
            }
        }
    }

    /// Whether a linear fit (or the semi-parametric model's mean) was rank deficient.
    pub fn rank_deficient(&self) -> bool {
        match self {
            Self::Linear { rank_deficient, .. } => *rank_deficient,
            Self::Gp { mean, .. } => mean.as_ref().is_some_and(|m| m.rank_deficient()),
        }
    }
}

/// Fits the linear `model` to the samples `rows` of `data` by streaming QR.
fn fit_linear(
    model: InverseModel,
    data: &SpinbotData,
    rows: &[usize],
) -> Result<FittedInverse, ComparisonError> {
    let reduced = reduced_system(model, data, rows)?;
    let (r, c) = (reduced.r().clone(), reduced.c().clone());
    let p = linear_columns(model);
    let (theta, rank_deficient, effective_dof) = if model == InverseModel::Consistent {
        let (theta, active) = consistent_theta(&r, &c)?;
        (theta, false, active.iter().filter(|&&a| !a).count())
    } else {
        let (theta, rank) = reduced_min_norm(&r, &c, reduced.rows(), model.name())?;
        (theta, rank < p, rank)
    };
    Ok(FittedInverse::Linear {
        model,
        theta,
        rank_deficient,
        effective_dof,
    })
}

/// Fits a GP per joint to the targets less `mean`'s predictions.
fn fit_gps(
    data: &SpinbotData,
    rows: &[usize],
    mean: Option<FittedInverse>,
) -> Result<FittedInverse, ComparisonError> {
    let x = DMatrix::from_fn(rows.len(), 9, |r, c| gp_input(data, rows[r])[c]);
    let base: Vec<[f64; 3]> = rows
        .iter()
        .map(|&k| {
            let (q, qd, qdd) = sample(data, k);
            mean.as_ref().map_or([0.0; 3], |m| m.predict(q, qd, qdd))
        })
        .collect();
    let gps: Vec<GaussianProcess> = (0..3)
        .map(|j| {
            let y: Vec<f64> = rows
                .iter()
                .zip(&base)
                .map(|(&k, b)| data.u()[j][k] - b[j])
                .collect();
            GaussianProcess::fit_by_marginal_likelihood(&x, &y)
        })
        .collect::<Result<_, _>>()?;
    let gps: [GaussianProcess; 3] = gps.try_into().expect("three joints");
    Ok(FittedInverse::Gp {
        mean: mean.map(Box::new),
        gps: Box::new(gps),
    })
}

/// Fits `model` to the samples `rows` of `data`.
pub fn fit_inverse(
    model: InverseModel,
    data: &SpinbotData,
    rows: &[usize],
) -> Result<FittedInverse, ComparisonError> {
    match model {
        InverseModel::GaussianProcess => fit_gps(data, rows, None),
        InverseModel::SemiParametric => {
            let mean = fit_linear(InverseModel::Friction, data, rows)?;
            fit_gps(data, rows, Some(mean))
        }
        linear => fit_linear(linear, data, rows),
    }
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
    /// Those folds, by index.
    pub rank_deficient_fold_indices: Vec<usize>,
    /// Per fold, how each joint's hyper-parameter fit ended (empty for a
    /// linear model).
    pub gp_convergence: Vec<[GpConvergence; 3]>,
}

/// k-fold cross-validation of `model` on contiguous blocks ([`contiguous_folds`]).
pub fn cross_validate(
    model: InverseModel,
    data: &SpinbotData,
    folds: usize,
) -> Result<CrossValidation, ComparisonError> {
    cross_validate_on(model, data, FoldKind::Blocks, folds)
}

/// k-fold cross-validation of `model` on folds of the given kind, every
/// held-out sample's neighbours in the training set.
pub fn cross_validate_on(
    model: InverseModel,
    data: &SpinbotData,
    kind: FoldKind,
    k: usize,
) -> Result<CrossValidation, ComparisonError> {
    cross_validate_with_gap(model, data, kind, k, 0)
}

/// k-fold cross-validation of `model` with `gap` samples left out of the
/// training set on each side of a held-out block (h-block
/// cross-validation): a residual correlated over `gap` samples then links no
/// training sample to a held-out one. The gap applies to blocks only; a
/// random fold has no edges.
pub fn cross_validate_with_gap(
    model: InverseModel,
    data: &SpinbotData,
    kind: FoldKind,
    k: usize,
    gap: usize,
) -> Result<CrossValidation, ComparisonError> {
    let n = data.len();
    let held_out = folds(kind, n, k)?;
    let gap = if kind == FoldKind::Blocks { gap } else { 0 };
    let mut predictions: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
    let mut rank_deficient_folds = 0;
    let mut rank_deficient_fold_indices = Vec::new();
    let mut gp_convergence = Vec::new();
    let mut in_fold = vec![false; n];
    for (index, fold) in held_out.iter().enumerate() {
        let train = training_set(n, fold, gap, &mut in_fold);
        let fit = fit_inverse(model, data, &train)?;
        if fit.rank_deficient() {
            rank_deficient_folds += 1;
            rank_deficient_fold_indices.push(index);
        }
        if let FittedInverse::Gp { gps, .. } = &fit {
            gp_convergence.push(std::array::from_fn(|j| gps[j].convergence.clone()));
        }
        for &i in fold {
            let (q, qd, qdd) = sample(data, i);
            let u = fit.predict(q, qd, qdd);
            for j in 0..3 {
                predictions[j][i] = u[j];
            }
        }
    }
    let (rmse, r2) = scores(data.u(), &predictions);
    Ok(CrossValidation {
        predictions,
        rmse,
        r2,
        rank_deficient_folds,
        rank_deficient_fold_indices,
        gp_convergence,
    })
}

/// The samples of `0..n` outside the held-out `fold` and, when `gap > 0`
/// (for a contiguous block), outside the `gap` samples on either side of
/// it; `in_fold` is scratch of length `n`.
pub(super) fn training_set(
    n: usize,
    fold: &[usize],
    gap: usize,
    in_fold: &mut [bool],
) -> Vec<usize> {
    in_fold.iter_mut().for_each(|f| *f = false);
    if let (Some(&first), Some(&last), true) = (fold.first(), fold.last(), gap > 0) {
        (first.saturating_sub(gap)..(last + 1 + gap).min(n)).for_each(|i| in_fold[i] = true);
    }
    fold.iter().for_each(|&i| in_fold[i] = true);
    (0..n).filter(|&i| !in_fold[i]).collect()
}

/// RMSE and R² per joint of `predicted` against `measured`.
fn scores(measured: &[Vec<f64>; 3], predicted: &[Vec<f64>; 3]) -> ([f64; 3], [f64; 3]) {
    let mut rmse = [0.0; 3];
    let mut r2 = [0.0; 3];
    for j in 0..3 {
        let residual = || measured[j].iter().zip(&predicted[j]).map(|(a, b)| a - b);
        rmse[j] = stats::rms(residual());
        r2[j] = stats::r_squared(&measured[j], residual());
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

/// `v` as `Display` writes it where that is short, else in scientific
/// notation: `0.5`, `1e-310` (not three hundred zeros), `1.5e20`.
fn readable(v: f64) -> String {
    if v == 0.0 || (1e-4..1e15).contains(&v.abs()) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::{abs_diff_eq, assert_abs_diff_eq};

    #[test]
    fn a_constant_signal_is_named_with_a_readable_value() {
        let message = |value| {
            ComparisonError::ConstantSignal {
                signal: "u2",
                value,
            }
            .to_string()
        };
        assert!(message(1e-310).starts_with("u2 is 1e-310 at every sample"));
        assert!(message(0.5).starts_with("u2 is 0.5 at every sample"));
        assert!(message(0.0).starts_with("u2 is 0 at every sample"));
        assert!(message(-2.5e20).starts_with("u2 is -2.5e20 at every sample"));
    }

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
    fn an_h_block_training_set_leaves_the_gap_out_on_both_sides() {
        let mut scratch = vec![false; 20];
        let block: Vec<usize> = (8..12).collect();
        let train = training_set(20, &block, 3, &mut scratch);
        let expected: Vec<usize> = (0..5).chain(15..20).collect();
        assert_eq!(train, expected);
        // At the ends of the series the gap is cut off by them.
        assert_eq!(
            training_set(20, &[0, 1], 3, &mut scratch),
            (5..20).collect::<Vec<_>>()
        );
        // Without a gap only the fold is left out (a random fold has gaps of its own).
        let train = training_set(20, &[3, 9], 0, &mut scratch);
        assert_eq!(train.len(), 18);
        assert!(!train.contains(&3) && !train.contains(&9) && train.contains(&4));
    }

    #[test]
    fn nnls_matches_a_hand_solved_problem() {
        // min (x1 − 1)² + (x2 + 2)²: unconstrained (1, −2), constrained (1, 0).
        let a = DMatrix::identity(2, 2);
        let b = DVector::from_row_slice(&[1.0, -2.0]);
        let s = nnls(&a, &b).unwrap();
        assert_abs_diff_eq!(s.x[0], 1.0, epsilon = 1e-14);
        assert_eq!(s.x[1], 0.0);
        assert_eq!(s.active, vec![false, true]);
        // A coupled problem: the optimum on x2 = 0 is x1 = a₁ᵀb / a₁ᵀa₁.
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 1.0, 2.0, 1.0, 3.0]);
        let b = DVector::from_row_slice(&[3.0, 2.0, 1.0]);
        let s = nnls(&a, &b).unwrap();
        assert_abs_diff_eq!(s.x[0], 2.0, epsilon = 1e-12);
        assert_eq!(s.x[1], 0.0);
    }

    #[test]
    fn forward_rows_invert_the_inverse_dynamics() {
        let p = SpinbotParameters {
            m1: 2.5,
            m2: 0.7,
            g: 9.81,
        };
        let (q, qd, qdd) = ([0.1, -0.4, 0.6], [0.3, 1.7, -0.2], [-2.0, 5.0, 0.8]);
        let u = crate::spinbot::sim::inverse_dynamics(&p, q, qd, qdd);
        let fit = ForwardFit {
            psi: [1.0 / (p.m1 + p.m2), p.g, 1.0 / p.m2],
            m1: p.m1,
            m2: p.m2,
            g: p.g,
        };
        let a = fit.predict(q, qd, u);
        for j in 0..3 {
            assert!(
                abs_diff_eq!(a[j], qdd[j], epsilon = 1e-12),
                "joint {j}: {} vs {}",
                a[j],
                qdd[j]
            );
        }
    }
}
