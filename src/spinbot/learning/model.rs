//! The homework's model of the Spinbot and its least-squares fit (Problem
//! 2.1 c–d): the features `φ(q, q̇, q̈)` with `u = φᵀ θ`, the parameters
//! `θ = [m1 + m2, m2, (m1 + m2) g]` and back, the stacked system `Φ θ ≈ U`,
//! and its solution by SVD with the covariance of `θ̂`, pooled or per
//! equation.

use std::ops::Range;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::linalg::lstsq;
use crate::spinbot::data::{SpinbotData, SpinbotParameters};

/// Number of learned parameters p.
pub const PARAMETERS: usize = 3;

/// What each entry of θ stands for, in plain text.
pub const THETA_NAMES: [&str; PARAMETERS] = ["m1 + m2", "m2", "(m1 + m2) g"];

/// Units of the entries of θ.
pub const THETA_UNITS: [&str; PARAMETERS] = ["kg", "kg", "N"];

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
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// Φ does not have full column rank: the data do not excite every
    /// parameter (e.g. q̈1 constant, or q3 ≡ 0), so θ is not identifiable.
    #[error(
        "θ is not identifiable from these data: the feature matrix Φ has singular values \
         {singular_values:?}, at least one below the rank tolerance {tolerance:e} (the trajectory \
         does not excite every parameter)"
    )]
    NotIdentifiable {
        /// Singular values of Φ, largest first.
        singular_values: Vec<f64>,
        /// Singular values at or below this count as zero.
        tolerance: f64,
    },
    /// Φ is not `m × p` or U does not have Φ's `m` rows.
    #[error(
        "Φ is {}×{} and U has {u} rows; least squares needs Φ of size m×p with m ≥ p ≥ 1 and U \
         of size m",
        phi.0,
        phi.1
    )]
    Shape {
        /// Rows and columns of Φ.
        phi: (usize, usize),
        /// Length of U.
        u: usize,
    },
    /// A logged value is too large to compute with.
    #[error(transparent)]
    TooLarge(crate::spinbot::data::TooLarge),
    /// The SVD of Φ failed (a non-finite entry, or no convergence).
    #[error(transparent)]
    Numerics(crate::linalg::LinalgError),
}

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
        // Wᵀ Σ W, one entry at a time from W's columns: no m × p temporary
        // (W has 3n rows), then V S⁻¹ (Wᵀ Σ W) S⁻¹ Vᵀ.
        let p = self.w.ncols();
        let mut middle = DMatrix::zeros(p, p);
        for a in 0..p {
            for b in a..p {
                let (wa, wb) = (self.w.column(a), self.w.column(b));
                let entry: f64 = (0..wa.len()).map(|i| wa[i] * weight[i] * wb[i]).sum();
                middle[(a, b)] = entry;
                middle[(b, a)] = entry;
            }
        }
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
/// `σ_max · max(m, p) · ε` (the crate's one rank rule,
/// [`lstsq::rank_tolerance`]) mean θ is not identifiable and give [`ModelError::NotIdentifiable`].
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
    let tolerance = lstsq::rank_tolerance(sigma[0], rows, p);
    let not_identifiable = || ModelError::NotIdentifiable {
        singular_values: sigma.clone(),
        tolerance,
    };
    if lstsq::is_rank_deficient(sigma[p - 1], sigma[0], rows, p) {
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
}
