//! Gaussian-process regression with an RBF kernel, its hyper-parameters
//! chosen by marginal likelihood: the model of the comparison that knows no
//! physics.

use super::*;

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
pub(super) fn gp_input(data: &SpinbotData, k: usize) -> [f64; 9] {
    let (q, qd, qdd) = sample(data, k);
    [
        q[0], q[1], q[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2],
    ]
}
