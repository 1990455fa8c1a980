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
    /// Shifted exponent below which a basis function is left out of `ψ`
    /// ([`negligible_exponent`]).
    negligible: f64,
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
        Ok(Self {
            negligible: negligible_exponent(n_basis),
            centres,
            widths,
        })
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

    /// The shifted exponent below which [`DmpBasis::psi_into`] leaves a
    /// basis function out ([`negligible_exponent`]): whoever recomputes `ψ`
    /// elsewhere needs it to reproduce `ψ` to the bit.
    pub fn negligible(&self) -> f64 {
        self.negligible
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
    /// rollouts call it once per step. Returns the index range outside which
    /// every `ψ_i` is exactly 0, so a forcing term need only sum over it.
    pub fn psi_into(&self, z: f64, psi: &mut DVector<f64>) -> std::ops::Range<usize> {
        let psi = psi.as_mut_slice();
        let mut top = f64::NEG_INFINITY;
        for ((e, c), h) in psi.iter_mut().zip(&self.centres).zip(&self.widths) {
            let d = z - c;
            *e = -h * (d * d);
            top = top.max(*e);
        }
        // The largest exponent contributes exactly 1 to the sum; the terms
        // below `negligible` could not change it together by more than one
        // rounding, so they are left out (about two thirds of the
        // exponentials, which are most of a rollout's time).
        let (mut total, mut window) = (0.0, psi.len()..0);
        for (i, e) in psi.iter_mut().enumerate() {
            let shifted = *e - top;
            if shifted < self.negligible {
                *e = 0.0;
            } else {
                *e = shifted.exp();
                total += *e;
                window = window.start.min(i)..i + 1;
            }
        }
        let scale = z / total;
        psi[window.clone()].iter_mut().for_each(|e| *e *= scale);
        window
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

/// The shifted exponent below which `N` basis functions together weigh
/// less than half an ulp of the normalizing sum, which is at least 1 (the
/// largest term is `exp(0)`): `ln(ε / (2N))`, −40.6 for the homework's 50.
/// A function left out changes each `ψ_i` by less than `z ε / (2N)` relative
/// to `z`, the size of the rounding error of the sum itself.
fn negligible_exponent(n_basis: usize) -> f64 {
    (0.5 * f64::EPSILON / n_basis as f64).ln()
}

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
    fn functions_left_out_weigh_less_than_a_rounding_of_the_sum() {
        let n = 50;
        let basis = DmpBasis::new(n, 3.0 / TS, TS).unwrap();
        assert_abs_diff_eq!(basis.negligible, -40.6, epsilon = 0.05);
        // Every dropped term together: below half an ulp of a sum ≥ 1.
        assert_relative_eq!(
            n as f64 * basis.negligible.exp(),
            0.5 * f64::EPSILON,
            max_relative = 1e-12
        );
        // ψ against the sum over every function, without the cutoff.
        for k in 0..=400 {
            let z = 1.2 * k as f64 / 400.0 + 1e-3;
            let e: Vec<f64> = (0..n)
                .map(|i| -basis.widths[i] * (z - basis.centres[i]).powi(2))
                .collect();
            let top = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let phi: Vec<f64> = e.iter().map(|v| (v - top).exp()).collect();
            let total: f64 = phi.iter().sum();
            let mut psi = DVector::zeros(n);
            let window = basis.psi_into(z, &mut psi);
            for i in 0..n {
                assert_abs_diff_eq!(psi[i], phi[i] * z / total, epsilon = 4.0 * f64::EPSILON * z);
                // Outside the window every entry is exactly zero; inside,
                // every entry is one that was computed.
                assert_eq!(window.contains(&i), psi[i] != 0.0, "z = {z}, i = {i}");
            }
            assert!(!window.is_empty());
        }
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
