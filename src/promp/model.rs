//! The ProMP itself: a Gaussian `N(w | μ_w, Σ_w)` over basis weights
//! (Problem 2.2 g–i).
//!
//! [`ProMp::imitate`] fits one weight vector per demonstration by least
//! squares and a Gaussian over them (g, h); [`ProMp::condition_position`]
//! applies Gaussian conditioning on a via point and [`ProMp::sample`] draws
//! weight vectors (i).

use nalgebra::{DMatrix, DVector};

use super::{ProMpBasis, ProMpError};
use crate::course::imitation::DemoSet;
use crate::linalg::lstsq::{self, LeastSquaresError};

/// Time grids agree when every point differs by less than this (s).
const GRID_TOLERANCE: f64 = 1e-9;

/// Relative round-off allowed when checking a covariance: asymmetry and
/// negative eigenvalues up to this times the largest eigenvalue's size are
/// accepted (and clamped when sampling).
const COVARIANCE_TOLERANCE: f64 = 1e-8;

/// Where a via point sits: a grid index or a time in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum At {
    /// 0-based index into the basis' time grid.
    Index(usize),
    /// A time in seconds, on or off the grid.
    Time(f64),
}

/// A Probabilistic Movement Primitive: weights `w ~ N(μ_w, Σ_w)` and the
/// basis that turns them into trajectories `y = Φ w`.
#[derive(Debug, Clone, PartialEq)]
pub struct ProMp {
    mean: DVector<f64>,
    cov: DMatrix<f64>,
    basis: ProMpBasis,
}

/// Least-squares weights for every demonstration: column `i` minimizes `‖Φ w_i − y_i‖²`.
///
/// Solved by Householder QR of `Φ` (`Φ = QR`, `w = R⁻¹ Qᵀ y`, the crate's
/// one kernel [`lstsq::qr`]), never through
/// the normal equations: for N = 30, `cond(ΦᵀΦ) ≈ 4e11`, so forming `ΦᵀΦ`
/// would lose about 11 of 16 digits, while QR works with `cond(Φ) ≈ 6e5`.
/// One factorization serves all demonstrations.
// ANCHOR: fit_weights
pub fn fit_weights(basis: &ProMpBasis, demos: &DemoSet) -> Result<DMatrix<f64>, ProMpError> {
    check_demos(basis, demos)?;
    let y = DMatrix::from_fn(basis.phi().nrows(), demos.q.len(), |k, i| demos.q[i][k]);
    lstsq::qr(
        basis.phi().clone(),
        y,
        "the ProMP basis matrix Φ",
        "the demonstrations",
    )
    .map_err(|e| match e {
        LeastSquaresError::TooFewRows { rows, cols } => ProMpError::TooFewSamples {
            samples: rows,
            basis: cols,
        },
        LeastSquaresError::RankDeficient { .. } => ProMpError::RankDeficient,
        LeastSquaresError::Numerics(e) => ProMpError::Numerics(e),
    })
}
// ANCHOR_END: fit_weights

impl ProMp {
    /// Learn a ProMP from demonstrations: weights by [`fit_weights`], then
    /// `μ_w = mean_i w_i`, `Σ_w = Σ_i (w_i − μ_w)(w_i − μ_w)ᵀ / (M − 1)`.
    ///
    /// # Errors
    /// Fewer than two demonstrations, demonstrations off the basis' grid,
    /// non-finite data, or a rank-deficient basis.
    pub fn imitate(basis: ProMpBasis, demos: &DemoSet) -> Result<Self, ProMpError> {
        let weights = fit_weights(&basis, demos)?;
        Self::from_weights(basis, &weights)
    }

    /// The Gaussian (sample mean, sample covariance with ddof = 1) over the
    /// columns of `weights`.
    ///
    /// # Errors
    /// Fewer than two columns, a row count other than the basis size, or
    /// non-finite weights.
    // ANCHOR: fit_gaussian
    pub fn from_weights(basis: ProMpBasis, weights: &DMatrix<f64>) -> Result<Self, ProMpError> {
        let (n, m) = weights.shape();
        if n != basis.len() {
            return Err(ProMpError::DimensionMismatch {
                what: "weight vectors",
                got: n,
                expected: basis.len(),
            });
        }
        if m < 2 {
            return Err(ProMpError::TooFewDemos(m));
        }
        if weights.iter().any(|x| !x.is_finite()) {
            return Err(ProMpError::NonFinite("weights"));
        }
        let mean = weights.column_mean();
        let mut centred = weights.clone();
        for mut col in centred.column_iter_mut() {
            col -= &mean;
        }
        let cov = symmetrized(&centred * centred.transpose() / (m - 1) as f64);
        Ok(Self { mean, cov, basis })
    }
    // ANCHOR_END: fit_gaussian

    /// A ProMP from a given weight mean and covariance.
    ///
    /// # Errors
    /// Sizes that do not match the basis, non-finite entries, or a covariance
    /// that is not symmetric positive semi-definite up to a relative
    /// round-off of 1e-8.
    pub fn new(
        basis: ProMpBasis,
        mean: DVector<f64>,
        cov: DMatrix<f64>,
    ) -> Result<Self, ProMpError> {
        let n = basis.len();
        if mean.len() != n {
            return Err(ProMpError::DimensionMismatch {
                what: "mean",
                got: mean.len(),
                expected: n,
            });
        }
        if cov.shape() != (n, n) {
            return Err(ProMpError::DimensionMismatch {
                what: "covariance rows",
                got: cov.nrows(),
                expected: n,
            });
        }
        if mean.iter().chain(cov.iter()).any(|x| !x.is_finite()) {
            return Err(ProMpError::NonFinite("mean or covariance"));
        }
        let scale = cov.amax().max(f64::MIN_POSITIVE);
        if (&cov - cov.transpose()).amax() > COVARIANCE_TOLERANCE * scale {
            return Err(ProMpError::NotSymmetric);
        }
        let cov = symmetrized(cov);
        let eig = crate::linalg::symmetric_eigen(cov.clone(), "the weight covariance Σ_w")
            .map_err(ProMpError::Numerics)?;
        let min = eig.eigenvalues.min();
        if min < -COVARIANCE_TOLERANCE * eig.eigenvalues.amax() {
            return Err(ProMpError::NotPositiveSemidefinite {
                min_eigenvalue: min,
            });
        }
        Ok(Self { mean, cov, basis })
    }

    /// The weight mean `μ_w`.
    pub fn mean(&self) -> &DVector<f64> {
        &self.mean
    }

    /// The weight covariance `Σ_w` (exactly symmetric).
    pub fn cov(&self) -> &DMatrix<f64> {
        &self.cov
    }

    /// The basis.
    pub fn basis(&self) -> &ProMpBasis {
        &self.basis
    }

    /// The trajectory `y = Φ w` of one weight vector.
    ///
    /// # Errors
    /// `w` does not have one entry per basis function.
    pub fn trajectory(&self, w: &DVector<f64>) -> Result<Vec<f64>, ProMpError> {
        if w.len() != self.basis.len() {
            return Err(ProMpError::DimensionMismatch {
                what: "weight vector",
                got: w.len(),
                expected: self.basis.len(),
            });
        }
        Ok((self.basis.phi() * w).as_slice().to_vec())
    }

    /// The mean trajectory `E[y(t_k)] = φ(t_k)ᵀ μ_w`.
    pub fn mean_trajectory(&self) -> Vec<f64> {
        (self.basis.phi() * &self.mean).as_slice().to_vec()
    }

    /// The trajectory's standard deviation `sqrt(diag(Φ Σ_w Φᵀ))`.
    ///
    /// Each diagonal entry is `φ_kᵀ Σ_w φ_k = Σ_j (ΦΣ_w)_kj Φ_kj`, so only the
    /// `len(t) × N` product `ΦΣ_w` is formed, never the `len(t)²` matrix.
    pub fn std_trajectory(&self) -> Vec<f64> {
        let phi = self.basis.phi();
        let phi_sigma = phi * &self.cov;
        phi_sigma
            .component_mul(phi)
            .column_sum()
            .iter()
            .map(|v| v.max(0.0).sqrt()) // round-off can leave -1e-17 where the variance is 0
            .collect()
    }

    /// The basis row `φ` at a via point.
    fn phi_at(&self, at: At) -> Result<DVector<f64>, ProMpError> {
        match at {
            At::Index(k) => self.basis.row(k).ok_or(ProMpError::IndexOutOfRange {
                index: k,
                len: self.basis.t().len(),
            }),
            At::Time(t) if t.is_finite() => Ok(self.basis.row_at(t)),
            At::Time(_) => Err(ProMpError::NonFinite("via-point time")),
        }
    }

    /// The mean and standard deviation of `y` at one point.
    ///
    /// # Errors
    /// An index off the grid or a non-finite time.
    pub fn marginal(&self, at: At) -> Result<(f64, f64), ProMpError> {
        let phi = self.phi_at(at)?;
        let var = (&self.cov * &phi).dot(&phi);
        Ok((phi.dot(&self.mean), var.max(0.0).sqrt()))
    }

    /// Condition on passing through `y*` at `at` with observation variance `Σ_y*`:
    ///
    /// `K = Σ_w φ / (Σ_y* + φᵀ Σ_w φ)`, `μ' = μ_w + K (y* − φᵀ μ_w)`,
    /// `Σ' = Σ_w − K φᵀ Σ_w`.
    ///
    /// With `s = Σ_y* + φᵀ Σ_w φ`, `K φᵀ Σ_w = (Σ_w φ)(Σ_w φ)ᵀ / s` for
    /// symmetric `Σ_w`, so `Σ'` is computed from that outer product, which is
    /// symmetric to the last bit.
    ///
    /// # Errors
    /// An index off the grid, non-finite `y*` or time, a negative or
    /// non-finite variance, or `Σ_y* + φᵀ Σ_w φ = 0`.
    // ANCHOR: condition
    pub fn condition_position(&self, at: At, y_star: f64, var: f64) -> Result<Self, ProMpError> {
        if !y_star.is_finite() {
            return Err(ProMpError::NonFinite("via-point position"));
        }
        if !(var.is_finite() && var >= 0.0) {
            return Err(ProMpError::BadVariance(var));
        }
        let phi = self.phi_at(at)?;
        let sigma_phi = &self.cov * &phi; // Σ_w φ
        let s = var + phi.dot(&sigma_phi); // Σ_y* + φᵀ Σ_w φ
        if s <= 0.0 {
            return Err(ProMpError::DegenerateConditioning);
        }
        let gain = &sigma_phi / s; // K
        let mean = &self.mean + &gain * (y_star - phi.dot(&self.mean));
        let cov = &self.cov - (&sigma_phi * sigma_phi.transpose()) / s;
        Ok(Self {
            mean,
            cov,
            basis: self.basis.clone(),
        })
    }
    // ANCHOR_END: condition

    /// `k` weight vectors drawn from `N(μ_w, Σ_w)`: `w = μ_w + V Λ^½ z` with
    /// `Σ_w = V Λ Vᵀ` and `z` from `normal` (sample `i` takes draws
    /// `iN … iN + N − 1`).
    ///
    /// A covariance learned from 45 demonstrations that move along few
    /// directions, and more so one conditioned on a nearly exact via point,
    /// is only semi-definite: its smallest eigenvalues are zero up to
    /// round-off: the homework's conditioned `Σ'` has one of −3e-9 beside a
    /// largest of 2e7. A Cholesky factorization would fail there or need a
    /// jitter that adds variance where there is none. The symmetric
    /// eigendecomposition does not need definiteness; eigenvalues below its
    /// round-off level `N ε λ_max` (either sign: they are not resolved) are
    /// set to 0, which changes nothing real. This is NumPy's
    /// `multivariate_normal` (an SVD) made safe for semi-definite input.
    // ANCHOR: sample
    pub fn sample(
        &self,
        k: usize,
        normal: &mut dyn FnMut() -> f64,
    ) -> Result<Vec<DVector<f64>>, ProMpError> {
        let n = self.mean.len();
        let eig = crate::linalg::symmetric_eigen(self.cov.clone(), "the weight covariance Σ_w")
            .map_err(ProMpError::Numerics)?;
        let floor = n as f64 * f64::EPSILON * eig.eigenvalues.amax();
        let sqrt_lambda = eig
            .eigenvalues
            .map(|l| if l > floor { l.sqrt() } else { 0.0 });
        let factor = eig.eigenvectors * DMatrix::from_diagonal(&sqrt_lambda);
        Ok((0..k)
            .map(|_| {
                let z = DVector::from_fn(n, |_, _| normal());
                &self.mean + &factor * z
            })
            .collect())
    }
    // ANCHOR_END: sample

    /// The trajectories `Φ w` of `k` sampled weight vectors.
    pub fn sample_trajectories(
        &self,
        k: usize,
        normal: &mut dyn FnMut() -> f64,
    ) -> Result<Vec<Vec<f64>>, ProMpError> {
        Ok(self
            .sample(k, normal)?
            .iter()
            .map(|w| (self.basis.phi() * w).as_slice().to_vec())
            .collect())
    }
}

/// `(A + Aᵀ) / 2`: removes the round-off asymmetry of a computed covariance.
fn symmetrized(a: DMatrix<f64>) -> DMatrix<f64> {
    (&a + a.transpose()) * 0.5
}

/// The demonstrations must lie on the basis' grid and be finite.
fn check_demos(basis: &ProMpBasis, demos: &DemoSet) -> Result<(), ProMpError> {
    let t = basis.t();
    if demos.q.len() < 2 {
        return Err(ProMpError::TooFewDemos(demos.q.len()));
    }
    if demos.t.len() != t.len() {
        return Err(ProMpError::DemoLength {
            demo: 0,
            len: demos.t.len(),
            expected: t.len(),
        });
    }
    if demos.t.iter().any(|x| !x.is_finite()) {
        return Err(ProMpError::NonFinite("demonstration times"));
    }
    if let Some(index) = (0..t.len()).find(|&k| (demos.t[k] - t[k]).abs() >= GRID_TOLERANCE) {
        return Err(ProMpError::GridMismatch { index });
    }
    for (demo, q) in demos.q.iter().enumerate() {
        if q.len() != t.len() {
            return Err(ProMpError::DemoLength {
                demo,
                len: q.len(),
                expected: t.len(),
            });
        }
        if q.iter().any(|x| !x.is_finite()) {
            return Err(ProMpError::NonFinite("demonstrations"));
        }
    }
    Ok(())
}
