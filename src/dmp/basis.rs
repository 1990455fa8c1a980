//! The DMP's phase variable and its normalized Gaussian basis, as the course's
//! `getDMPBasis` computes them (Problem 2.2 c, Eqs. (2)–(4)).
//!
//! The phase starts at `z = 1` and decays by explicit Euler steps of Eq. (2);
//! the basis functions sit at phases equally spaced in *time* over the horizon
//! and are normalized and multiplied by `z`, so the forcing term
//! `f_w(z) = ψ(z)ᵀ w` fades out with the phase.

use nalgebra::{DMatrix, DVector};

use super::DmpError;
use crate::error::ParameterError;

/// The Euler-stepped phase of Eq. (2), one value per time step:
///
/// `z_0 = 1`, `z_{k+1} = z_k − α_z z_k τ Δt`, hence `z_k = (1 − α_z τ Δt)^k`
/// (the discrete counterpart of `z(t) = exp(−α_z τ t)`).
pub fn phase(alpha_z: f64, tau: f64, dt: f64, n_steps: usize) -> Vec<f64> {
    let mut z = Vec::with_capacity(n_steps);
    let mut zk = 1.0;
    for _ in 0..n_steps {
        z.push(zk);
        // Same operation order as the course: z − ((α_z z) τ) Δt.
        zk -= alpha_z * zk * tau * dt;
    }
    z
}

/// Centres and widths of the `N` Gaussian basis functions of Eq. (4).
#[derive(Debug, Clone, PartialEq)]
pub struct DmpBasis {
    centres: Vec<f64>,
    widths: Vec<f64>,
}

impl DmpBasis {
    /// The course's layout over a horizon of `duration = T_s` seconds:
    ///
    /// `c_i = exp(−α_z (i / (N − 1)) T_s)` for `i = 0 … N−1` (the phase reached
    /// at equally spaced times, so `c_0 = 1`, `c_{N−1} = exp(−α_z T_s)`), and
    /// `h_i = 0.5 / (0.65 (c_{i+1} − c_i)²)` with `h_{N−1} = h_{N−2}`.
    pub fn new(n_basis: usize, alpha_z: f64, duration: f64) -> Result<Self, DmpError> {
        if n_basis < 2 {
            return Err(DmpError::TooFewBasisFunctions(n_basis));
        }
        ParameterError::positive("alpha_z", alpha_z)?;
        ParameterError::positive("duration", duration)?;
        let last = (n_basis - 1) as f64;
        let centres: Vec<f64> = (0..n_basis)
            .map(|i| (-alpha_z * (i as f64 / last) * duration).exp())
            .collect();
        let mut widths: Vec<f64> = centres
            .windows(2)
            .map(|c| 0.5 / (0.65 * (c[1] - c[0]).powi(2)))
            .collect();
        widths.push(widths[widths.len() - 1]);
        if widths.iter().any(|h| !h.is_finite()) {
            // Centres closer than the floating-point resolution.
            return Err(ParameterError {
                name: "alpha_z * duration",
                value: alpha_z * duration,
                rule: "small enough that neighbouring basis centres differ in f64",
            }
            .into());
        }
        Ok(Self { centres, widths })
    }

    /// Number of basis functions `N`.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false: a basis has at least two functions.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// The centres `c_i` (phase values).
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// The widths `h_i` (inverse squared phase distances).
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// The features of Eq. (3) at phase `z`:
    ///
    /// `ψ_i(z) = φ_i(z) z / Σ_j φ_j(z)` with `φ_i(z) = exp(−h_i (z − c_i)²)`.
    ///
    /// So `Σ_i ψ_i(z) = z`. The exponents are shifted by their maximum
    /// before exponentiating, which leaves the ratio unchanged but keeps the
    /// sum from underflowing to zero for phases far from every centre.
    pub fn psi(&self, z: f64) -> DVector<f64> {
        let mut psi = DVector::zeros(self.len());
        self.psi_into(z, &mut psi);
        psi
    }

    /// [`DmpBasis::psi`] into `psi` (of length `N`), allocating nothing: the
    /// rollouts call it once per step.
    pub fn psi_into(&self, z: f64, psi: &mut DVector<f64>) {
        for ((e, c), h) in psi.iter_mut().zip(&self.centres).zip(&self.widths) {
            *e = -h * (z - c).powi(2);
        }
        let top = psi.max();
        // Below this exponent `exp` underflows to exactly 0: skipping it
        // changes no bit and saves most of the exponentials far from a centre.
        psi.apply(|e| {
            let shifted = *e - top;
            *e = if shifted < EXP_UNDERFLOW {
                0.0
            } else {
                shifted.exp()
            };
        });
        let total = psi.sum();
        *psi *= z / total;
    }

    /// The feature matrix `Ψ` (`n_steps × N`): row `k` is `ψ(z_k)ᵀ`.
    pub fn psi_matrix(&self, phase: &[f64]) -> DMatrix<f64> {
        let mut psi = DMatrix::zeros(phase.len(), self.len());
        for (k, &z) in phase.iter().enumerate() {
            psi.set_row(k, &self.psi(z).transpose());
        }
        psi
    }
}

/// `exp(x)` is exactly 0.0 for every `x` below this (the natural logarithm
/// of half the smallest subnormal double, rounded down).
const EXP_UNDERFLOW: f64 = -745.2;

#[cfg(test)]
mod tests {
    use super::*;
    use approx::{abs_diff_eq, assert_abs_diff_eq, assert_relative_eq};

    const TS: f64 = 2.996;

    #[test]
    fn centres_span_the_phase_range() {
        let basis = DmpBasis::new(50, 3.0 / TS, TS).unwrap();
        assert_eq!(basis.centres()[0], 1.0);
        assert_abs_diff_eq!(basis.centres()[49], (-3.0f64).exp(), epsilon = 1e-15);
        assert!(basis.centres().windows(2).all(|c| c[1] < c[0]));
        assert_eq!(basis.widths()[49], basis.widths()[48]);
        let h0 = 0.5 / (0.65 * (basis.centres()[1] - 1.0).powi(2));
        assert_relative_eq!(basis.widths()[0], h0, max_relative = 1e-12);
    }

    #[test]
    fn features_sum_to_the_phase() {
        let basis = DmpBasis::new(50, 3.0 / TS, TS).unwrap();
        for z in [1.0, 0.5, 0.2, 0.0496, 1e-3, 0.0, 3.0] {
            let psi = basis.psi(z);
            assert!(
                abs_diff_eq!(psi.sum(), z, epsilon = 1e-14),
                "z = {z}: {}",
                psi.sum()
            );
            assert!(psi.iter().all(|p| p.is_finite()));
        }
    }

    #[test]
    fn each_feature_peaks_near_its_centre() {
        let basis = DmpBasis::new(10, 1.0, 3.0).unwrap();
        for (i, &c) in basis.centres().iter().enumerate() {
            let psi = basis.psi(c);
            assert_eq!(psi.imax(), i, "at centre {i}");
        }
    }

    #[test]
    fn euler_phase_matches_its_closed_form() {
        let alpha_z = 3.0 / TS;
        let z = phase(alpha_z, 1.0, 0.002, 1499);
        assert_eq!(z[0], 1.0);
        let r: f64 = 1.0 - alpha_z * 0.002;
        assert_abs_diff_eq!(z[1498], r.powi(1498), epsilon = 1e-14);
        assert_abs_diff_eq!(z[1498], 0.04964, epsilon = 5e-6);
    }

    #[test]
    fn exp_underflows_to_zero_below_the_cutoff() {
        assert_eq!(EXP_UNDERFLOW.exp(), 0.0);
        assert!((EXP_UNDERFLOW + 1.0).exp() > 0.0);
    }

    #[test]
    fn rejects_bad_parameters() {
        assert_eq!(
            DmpBasis::new(1, 1.0, 1.0),
            Err(DmpError::TooFewBasisFunctions(1))
        );
        assert!(DmpBasis::new(5, -1.0, 1.0).is_err());
        assert!(DmpBasis::new(5, 1.0, f64::NAN).is_err());
    }
}
