//! Least squares, solved one way with one rank rule.
//!
//! Every fit of the book is a linear least-squares problem `A x ≈ b`: the
//! DMP forcing weights (Problem 2.2 a), the ProMP weights (Problem 2.3) and
//! the Spinbot parameters (Problem 2.1, by SVD, because its covariance and
//! condition number are reported too). None of them forms `AᵀA`, whose
//! condition number is the square of `A`'s. [`qr`] solves by Householder QR
//! (`A = QR`, `R x = Qᵀ b`); the SVD fits build on [`super::svd`] and decide
//! rank with the same [`rank_tolerance`].
//!
//! The rank rule is NumPy's `matrix_rank` and LAPACK `gelsd`'s default: a
//! direction whose singular value, or for QR whose `|R_ii|`, is at most
//! `max(m, n) · ε · largest` is zero to round-off, and the fit does not
//! determine it. Householder QR without pivoting is not rank revealing in
//! general, but a diagonal entry of `R` that small does mean a direction is
//! undetermined.
//!
//! # References
//! - G. H. Golub and C. F. Van Loan, *Matrix Computations*, 4th ed., 2013,
//!   §5.3 (full-rank least squares by QR) and §5.5 (rank deficiency).

use super::{LinalgError, check_finite};
use nalgebra::DMatrix;

/// Why a least-squares problem has no unique solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LeastSquaresError {
    /// Fewer equations than unknowns.
    #[error("{rows} equations cannot determine {cols} unknowns")]
    TooFewRows {
        /// Equations (rows of `A`).
        rows: usize,
        /// Unknowns (columns of `A`).
        cols: usize,
    },
    /// A direction of `x` is not determined: `smallest / largest` is at or
    /// below the rank rule's `max(m, n) ε` (NaN for a zero matrix).
    #[error("the system is rank deficient (smallest / largest = {ratio:e})")]
    RankDeficient {
        /// Ratio of the smallest to the largest `|R_ii|` or singular value.
        ratio: f64,
    },
    /// An entry of `A` or `b` is not finite.
    #[error(transparent)]
    Numerics(#[from] LinalgError),
}

/// The rank rule's threshold for an `rows × cols` matrix whose largest
/// singular value (or `|R_ii|`) is `largest`: `max(rows, cols) · ε · largest`.
pub fn rank_tolerance(largest: f64, rows: usize, cols: usize) -> f64 {
    largest * rows.max(cols) as f64 * f64::EPSILON
}

/// Whether `smallest` is zero to round-off beside `largest` by the rank rule.
/// True for NaN, and for a zero matrix (`0` is not above `0`).
pub fn is_rank_deficient(smallest: f64, largest: f64, rows: usize, cols: usize) -> bool {
    // "Not above", so that NaN counts as deficient.
    smallest.partial_cmp(&rank_tolerance(largest, rows, cols)) != Some(std::cmp::Ordering::Greater)
}

/// Solves `A X ≈ B`, column by column, by Householder QR. `what` and `rhs`
/// name `A` and `B` in errors.
// ANCHOR: qr
pub fn qr(
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    what: &'static str,
    rhs: &'static str,
) -> Result<DMatrix<f64>, LeastSquaresError> {
    let (rows, cols) = a.shape();
    if rows < cols {
        return Err(LeastSquaresError::TooFewRows { rows, cols });
    }
    // Householder QR does not iterate, but NaN would pass through it silently.
    check_finite(&a, what)?;
    check_finite(&b, rhs)?;
    let qr = a.qr();
    let r = qr.r();
    let diagonal = r.diagonal().abs();
    let (smallest, largest) = (diagonal.min(), diagonal.max());
    let rank_deficient = LeastSquaresError::RankDeficient {
        ratio: smallest / largest,
    };
    if is_rank_deficient(smallest, largest, rows, cols) {
        return Err(rank_deficient);
    }
    let mut qtb = b;
    qr.q_tr_mul(&mut qtb);
    r.solve_upper_triangular(&qtb.rows(0, cols))
        .ok_or(rank_deficient)
}
// ANCHOR_END: qr

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn an_overdetermined_consistent_system_is_solved_exactly() {
        // Rows of a Vandermonde matrix; b = 1 + 2t − t² has the solution [1, 2, −1].
        let t = [0.0_f64, 0.5, 1.0, 1.5, 2.0];
        let a = DMatrix::from_fn(5, 3, |i, j| t[i].powi(j as i32));
        let b = DMatrix::from_fn(5, 1, |i, _| 1.0 + 2.0 * t[i] - t[i] * t[i]);
        let x = qr(a, b, "A", "b").unwrap();
        assert_relative_eq!(x[0], 1.0, epsilon = 1e-13);
        assert_relative_eq!(x[1], 2.0, epsilon = 1e-13);
        assert_relative_eq!(x[2], -1.0, epsilon = 1e-13);
    }

    #[test]
    fn the_residual_is_orthogonal_to_the_columns() {
        let a = DMatrix::from_fn(7, 2, |i, j| ((i + 1) as f64).powi(j as i32));
        let b = DMatrix::from_fn(7, 1, |i, _| (i as f64).sin());
        let x = qr(a.clone(), b.clone(), "A", "b").unwrap();
        let normal = a.transpose() * (b - &a * x);
        assert!(normal.amax() < 1e-12, "{normal}");
    }

    #[test]
    fn dependent_columns_zero_matrices_and_short_systems_are_errors() {
        let a = DMatrix::from_fn(4, 2, |i, _| i as f64);
        let b = DMatrix::from_element(4, 1, 1.0);
        assert!(matches!(
            qr(a, b.clone(), "A", "b"),
            Err(LeastSquaresError::RankDeficient { .. })
        ));
        match qr(DMatrix::zeros(4, 2), b.clone(), "A", "b") {
            Err(LeastSquaresError::RankDeficient { ratio }) => assert!(ratio.is_nan()),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            qr(DMatrix::zeros(1, 2), DMatrix::zeros(1, 1), "A", "b"),
            Err(LeastSquaresError::TooFewRows { rows: 1, cols: 2 })
        );
        let mut nan = DMatrix::from_element(4, 1, 1.0);
        nan[2] = f64::NAN;
        assert!(matches!(
            qr(DMatrix::identity(4, 1), nan, "A", "b"),
            Err(LeastSquaresError::Numerics(LinalgError::NonFinite {
                what: "b",
                ..
            }))
        ));
    }

    #[test]
    fn the_rank_rule_scales_with_size_and_magnitude() {
        assert_eq!(rank_tolerance(2.0, 10, 3), 20.0 * f64::EPSILON);
        assert_eq!(rank_tolerance(1.0, 3, 10), 10.0 * f64::EPSILON);
        assert!(is_rank_deficient(f64::NAN, 1.0, 2, 2));
        assert!(is_rank_deficient(0.0, 0.0, 2, 2));
        assert!(is_rank_deficient(2.0 * f64::EPSILON, 1.0, 2, 2));
        assert!(!is_rank_deficient(3.0 * f64::EPSILON, 1.0, 2, 2));
    }
}
