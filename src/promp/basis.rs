//! Normalized Gaussian radial basis functions over time (Problem 2.2 f).
//!
//! A ProMP represents a trajectory as `y(t) = φ(t)ᵀ w`. The homework's basis
//! is `N` Gaussians of bandwidth (standard deviation) `b` whose centres are
//! spread uniformly over `[-2b, T + 2b]`, normalized so that at every time
//! the `N` values sum to one (the course's `getProMPBasis`).

use nalgebra::{DMatrix, DVector};

use super::ProMpError;

/// The bandwidth (standard deviation) of the homework's RBFs, in seconds.
pub const HOMEWORK_BANDWIDTH: f64 = 0.2;

/// `N` normalized Gaussian RBFs evaluated on a time grid.
///
/// `phi()` is the `len(t) × N` matrix `Φ` with rows `φ(t_k)ᵀ`.
#[derive(Debug, Clone, PartialEq)]
pub struct ProMpBasis {
    t: Vec<f64>,
    centres: Vec<f64>,
    bandwidth: f64,
    phi: DMatrix<f64>,
}

impl ProMpBasis {
    /// The basis on grid `t` with `n` functions of bandwidth `bandwidth` (s).
    ///
    /// Centres are NumPy's `linspace(-2b, T + 2b, n)` with `T = t[last]`.
    ///
    /// # Errors
    /// An empty or non-finite grid, `n == 0`, or a bandwidth that is not a
    /// positive finite number.
    pub fn new(t: &[f64], n: usize, bandwidth: f64) -> Result<Self, ProMpError> {
        let Some(&t_end) = t.last() else {
            return Err(ProMpError::EmptyGrid);
        };
        if t.iter().any(|x| !x.is_finite()) {
            return Err(ProMpError::NonFinite("time grid"));
        }
        if n == 0 {
            return Err(ProMpError::NoBasisFunctions);
        }
        if !(bandwidth.is_finite() && bandwidth > 0.0) {
            return Err(ProMpError::BadBandwidth(bandwidth));
        }
        let centres = linspace(-2.0 * bandwidth, t_end + 2.0 * bandwidth, n);
        let mut phi = DMatrix::zeros(t.len(), n);
        for (k, &tk) in t.iter().enumerate() {
            let row = normalized_rbf(tk, &centres, bandwidth);
            phi.row_mut(k).copy_from(&row.transpose());
        }
        Ok(Self {
            t: t.to_vec(),
            centres,
            bandwidth,
            phi,
        })
    }

    /// The homework's basis: bandwidth [`HOMEWORK_BANDWIDTH`] = 0.2 s.
    ///
    /// # Errors
    /// As [`ProMpBasis::new`].
    pub fn homework(t: &[f64], n: usize) -> Result<Self, ProMpError> {
        Self::new(t, n, HOMEWORK_BANDWIDTH)
    }

    /// The time grid, s.
    pub fn t(&self) -> &[f64] {
        &self.t
    }

    /// The centres `c_j`, s.
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// The bandwidth `b`, s.
    pub fn bandwidth(&self) -> f64 {
        self.bandwidth
    }

    /// Number of basis functions `N`.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Never true: a basis has at least one function.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// The `len(t) × N` matrix `Φ`.
    pub fn phi(&self) -> &DMatrix<f64> {
        &self.phi
    }

    /// The row `φ(t_k)` at grid index `k`, or `None` past the grid's end.
    pub fn row(&self, k: usize) -> Option<DVector<f64>> {
        (k < self.t.len()).then(|| self.phi.row(k).transpose())
    }

    /// `φ(t)` at any time `t`, on or off the grid.
    pub fn row_at(&self, t: f64) -> DVector<f64> {
        normalized_rbf(t, &self.centres, self.bandwidth)
    }
}

/// One row of the basis: `φ_j(t) = exp(-(t - c_j)² / (2b²)) / Σ_i exp(-(t - c_i)² / (2b²))`.
// ANCHOR: basis
fn normalized_rbf(t: f64, centres: &[f64], b: f64) -> DVector<f64> {
    let mut row = DVector::from_iterator(
        centres.len(),
        centres
            .iter()
            .map(|&c| (-(t - c).powi(2) / (2.0 * b * b)).exp()),
    );
    let mut sum = row.sum();
    if sum < f64::MIN_POSITIVE {
        // Far outside the centres every exponential underflows: shift the
        // exponents by the nearest centre's (a common factor that cancels).
        let d_min = centres
            .iter()
            .map(|&c| (t - c).abs())
            .fold(f64::INFINITY, f64::min);
        row = DVector::from_iterator(
            centres.len(),
            centres
                .iter()
                .map(|&c| ((d_min.powi(2) - (t - c).powi(2)) / (2.0 * b * b)).exp()),
        );
        sum = row.sum();
    }
    row /= sum;
    row
}

/// NumPy's `linspace(start, stop, n)`: `start + j·step`, last point exactly `stop`.
fn linspace(start: f64, stop: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![start];
    }
    let step = (stop - start) / (n - 1) as f64;
    let mut c: Vec<f64> = (0..n).map(|j| j as f64 * step + start).collect();
    c[n - 1] = stop;
    c
}
// ANCHOR_END: basis

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn linspace_matches_numpy_endpoints_and_step() {
        let c = linspace(-0.4, 3.398, 30);
        assert_eq!(c[0], -0.4);
        assert_eq!(c[29], 3.398);
        assert_abs_diff_eq!(c[1] - c[0], 3.798 / 29.0, epsilon = 1e-15);
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(ProMpBasis::new(&[], 3, 0.2), Err(ProMpError::EmptyGrid));
        assert_eq!(
            ProMpBasis::new(&[0.0], 0, 0.2),
            Err(ProMpError::NoBasisFunctions)
        );
        assert!(ProMpBasis::new(&[0.0], 3, -1.0).is_err());
        assert!(ProMpBasis::new(&[f64::NAN], 3, 0.2).is_err());
    }
}
