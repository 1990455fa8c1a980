//! Decompositions that cannot hang or panic.
//!
//! nalgebra's iterative decompositions (`svd`, `symmetric_eigen`) loop
//! without a bound when a matrix holds NaN or infinity, and its SVD panics
//! when it sorts a NaN singular value. Every decomposition of this crate
//! goes through this module instead: the matrix is checked finite first, the
//! iteration count is capped, and the result is checked finite before it is
//! sorted. Each failure is a [`LinalgError`] naming the matrix.

use nalgebra::{DMatrix, Dim, Dyn, Matrix, RawStorage, SVD, SymmetricEigen};

pub mod lstsq;
pub mod streaming;

/// Iterations allowed per singular value or eigenvalue, squared size:
/// LAPACK's bidiagonal SVD (`dbdsqr`) allows `6 k²` QR sweeps for `k`
/// values; a converging Golub–Kahan or symmetric QR iteration needs about
/// two per value, so the cap is only reached when the iteration is stuck.
pub const ITERATIONS_PER_VALUE_SQUARED: usize = 6;

/// Floor of the iteration cap, for the smallest matrices.
const MIN_ITERATIONS: usize = 100;

/// The iteration cap for a decomposition with `k` singular values or eigenvalues.
pub fn iteration_cap(k: usize) -> usize {
    (ITERATIONS_PER_VALUE_SQUARED * k * k).max(MIN_ITERATIONS)
}

/// Why a decomposition could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinalgError {
    /// An entry of the matrix is NaN or infinite.
    #[error("{what} has the non-finite entry {value} at row {}, column {}", row + 1, column + 1)]
    NonFinite {
        /// The matrix, in words.
        what: &'static str,
        /// Row of the entry, 0-based.
        row: usize,
        /// Column of the entry, 0-based.
        column: usize,
        /// The entry.
        value: f64,
    },
    /// The iteration did not converge within [`iteration_cap`].
    #[error("the {decomposition} of {what} did not converge in {iterations} iterations")]
    NoConvergence {
        /// The matrix, in words.
        what: &'static str,
        /// `SVD`, `eigendecomposition`, or another iteration.
        decomposition: &'static str,
        /// The cap that was reached.
        iterations: usize,
    },
    /// The decomposition of a finite matrix produced NaN or infinity: its
    /// entries are too large or too small for the arithmetic of `f64`.
    #[error(
        "the {decomposition} of {what} produced NaN or infinity: its entries (largest \
         magnitude {largest:e}) are too large or too small for f64 arithmetic"
    )]
    OutOfRange {
        /// The matrix, in words.
        what: &'static str,
        /// `SVD` or `eigendecomposition`.
        decomposition: &'static str,
        /// The largest magnitude of an entry.
        largest: f64,
    },
}

/// Checks that every entry of `a` (a matrix or a vector) is finite.
pub fn check_finite<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    a: &Matrix<f64, R, C, S>,
    what: &'static str,
) -> Result<(), LinalgError> {
    match a.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        // nalgebra stores column-major.
        Some(i) => Err(LinalgError::NonFinite {
            what,
            row: i % a.nrows(),
            column: i / a.nrows(),
            value: a[i],
        }),
    }
}

/// The SVD of `a` with singular values sorted largest first, or why not.
///
/// `what` names the matrix in errors (for example "the homework model's
/// feature matrix Φ").
pub fn svd(
    a: DMatrix<f64>,
    compute_u: bool,
    compute_v: bool,
    what: &'static str,
) -> Result<SVD<f64, Dyn, Dyn>, LinalgError> {
    const NAME: &str = "SVD";
    check_finite(&a, what)?;
    let largest = a.amax();
    let iterations = iteration_cap(a.nrows().min(a.ncols()));
    let mut svd = SVD::try_new_unordered(a, compute_u, compute_v, f64::EPSILON, iterations).ok_or(
        LinalgError::NoConvergence {
            what,
            decomposition: NAME,
            iterations,
        },
    )?;
    let finite = |m: Option<&DMatrix<f64>>| m.is_none_or(|m| m.iter().all(|v| v.is_finite()));
    if !svd.singular_values.iter().all(|v| v.is_finite())
        || !finite(svd.u.as_ref())
        || !finite(svd.v_t.as_ref())
    {
        return Err(LinalgError::OutOfRange {
            what,
            decomposition: NAME,
            largest,
        });
    }
    // Safe now: sorting panics only on a NaN singular value.
    svd.sort_by_singular_values();
    Ok(svd)
}

/// The singular values of `a`, largest first.
pub fn singular_values(
    a: DMatrix<f64>,
    what: &'static str,
) -> Result<nalgebra::DVector<f64>, LinalgError> {
    Ok(svd(a, false, false, what)?.singular_values)
}

/// The eigendecomposition of the symmetric matrix `a` (only its lower
/// triangle is read), eigenvalues in nalgebra's order.
pub fn symmetric_eigen(
    a: DMatrix<f64>,
    what: &'static str,
) -> Result<SymmetricEigen<f64, Dyn>, LinalgError> {
    const NAME: &str = "eigendecomposition";
    check_finite(&a, what)?;
    let largest = a.amax();
    let iterations = iteration_cap(a.nrows());
    let eig =
        SymmetricEigen::try_new(a, f64::EPSILON, iterations).ok_or(LinalgError::NoConvergence {
            what,
            decomposition: NAME,
            iterations,
        })?;
    if eig
        .eigenvalues
        .iter()
        .chain(eig.eigenvectors.iter())
        .all(|v| v.is_finite())
    {
        Ok(eig)
    } else {
        Err(LinalgError::OutOfRange {
            what,
            decomposition: NAME,
            largest,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_entries_are_named_not_looped_on() {
        let mut a = DMatrix::from_element(4, 3, 1.0);
        a[(2, 1)] = f64::NAN;
        let e = svd(a.clone(), true, true, "A").unwrap_err();
        assert_eq!(
            e.to_string(),
            "A has the non-finite entry NaN at row 3, column 2"
        );
        a[(2, 1)] = f64::INFINITY;
        assert!(matches!(
            symmetric_eigen(DMatrix::from_element(2, 2, f64::INFINITY), "S"),
            Err(LinalgError::NonFinite {
                row: 0,
                column: 0,
                ..
            })
        ));
    }

    #[test]
    fn singular_values_are_sorted_and_zero_matrices_work() {
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 3.0, 0.0, 0.0]);
        let s = singular_values(a, "A").unwrap();
        assert_eq!(s.as_slice(), &[3.0, 1.0]);
        let z = svd(DMatrix::zeros(5, 3), true, true, "Z").unwrap();
        assert!(z.singular_values.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn huge_and_tiny_finite_entries_give_an_error_or_a_finite_result() {
        for scale in [1e300, 1e-300, f64::MAX, f64::MIN_POSITIVE] {
            let a = DMatrix::from_fn(6, 3, |r, c| scale * ((r * 3 + c) as f64).sin());
            match svd(a, true, true, "A") {
                Ok(s) => assert!(s.singular_values.iter().all(|v| v.is_finite())),
                Err(e) => assert!(matches!(e, LinalgError::OutOfRange { .. }), "{e}"),
            }
        }
    }
}
