//! Probabilistic Movement Primitives (Problem 2.2 f–i).
//!
//! A ProMP is a Gaussian over the weights `w` of a basis-function model
//! `y(t) = φ(t)ᵀ w`, and so a Gaussian over trajectories. This module builds
//! the homework's normalized RBF basis ([`basis`], question f), learns the
//! weight distribution from demonstrations ([`model`], g and h), conditions it
//! on a via point and samples from it ([`model`], i), and computes everything
//! the chapter reports ([`report`]).
//!
//! # References
//!
//! * A. Paraschos, C. Daniel, J. Peters and G. Neumann, "Probabilistic
//!   movement primitives", NIPS 2013.
//! * A. Paraschos, C. Daniel, J. Peters and G. Neumann, "Using probabilistic
//!   movement primitives in robotics", Autonomous Robots 42(3), 2018.

pub mod basis;
pub mod model;
pub mod results;

pub use basis::{HOMEWORK_BANDWIDTH, ProMpBasis};
pub use model::{At, ProMp, fit_weights};
pub use results::{BasisSeries, ConditioningSummary, FitSummary, ProMpResults, homework};

/// What can go wrong building, fitting, conditioning or sampling a ProMP.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProMpError {
    /// The time grid has no points.
    #[error("the time grid is empty")]
    EmptyGrid,
    /// A value that must be finite is not (the argument names which).
    #[error("{0} contains a non-finite value")]
    NonFinite(&'static str),
    /// A basis needs at least one function.
    #[error("a ProMP basis needs at least one function")]
    NoBasisFunctions,
    /// The RBF bandwidth must be a positive finite number of seconds.
    #[error("RBF bandwidth must be positive and finite, got {0}")]
    BadBandwidth(f64),
    /// The sample covariance (ddof = 1) needs at least two demonstrations.
    #[error("the sample covariance needs at least 2 demonstrations, got {0}")]
    TooFewDemos(usize),
    /// A demonstration's length differs from the basis' time grid.
    #[error("demonstration {demo} has {len} samples, the time grid has {expected}")]
    DemoLength {
        /// 0-based index of the demonstration.
        demo: usize,
        /// Its number of samples.
        len: usize,
        /// The grid's number of points.
        expected: usize,
    },
    /// The demonstrations' time grid is not the basis' grid.
    #[error("the demonstrations' time grid differs from the basis' grid at index {index}")]
    GridMismatch {
        /// First index where the grids differ.
        index: usize,
    },
    /// Least squares needs at least as many time points as basis functions.
    #[error(
        "least squares with {basis} basis functions needs at least {basis} time points, got {samples}"
    )]
    TooFewSamples {
        /// Grid points.
        samples: usize,
        /// Basis functions.
        basis: usize,
    },
    /// `Φ` has (numerically) dependent columns: the weights are not determined.
    #[error("the basis matrix is rank deficient: the weights are not determined")]
    RankDeficient,
    /// A vector or matrix has the wrong size.
    #[error("{what} has size {got}, expected {expected}")]
    DimensionMismatch {
        /// What was passed.
        what: &'static str,
        /// Its size.
        got: usize,
        /// The size the basis needs.
        expected: usize,
    },
    /// A grid index past the end of the grid.
    #[error("time index {index} is outside the grid of {len} points")]
    IndexOutOfRange {
        /// The index given.
        index: usize,
        /// The grid's length.
        len: usize,
    },
    /// An observation variance must be finite and non-negative.
    #[error("an observation variance must be finite and non-negative, got {0}")]
    BadVariance(f64),
    /// A covariance must be symmetric.
    #[error("the covariance matrix is not symmetric")]
    NotSymmetric,
    /// A covariance must be positive semi-definite (up to round-off).
    #[error("the covariance matrix is not positive semi-definite (eigenvalue {min_eigenvalue})")]
    NotPositiveSemidefinite {
        /// Its most negative eigenvalue.
        min_eigenvalue: f64,
    },
    /// Conditioning with zero observation variance where the prior variance
    /// is also zero: `Σ_y* + φᵀΣφ = 0`, the update is 0/0.
    #[error("cannot condition on an exact observation where the prior variance is zero")]
    DegenerateConditioning,
    /// A decomposition failed (a non-finite entry, or no convergence).
    #[error(transparent)]
    Numerics(crate::linalg::LinalgError),
}
