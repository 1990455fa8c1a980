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

/// `Σ_i a_i b_i` over the shorter of the two, in four running sums: a
/// floating-point sum in one is a chain of dependent additions, and four
/// independent ones let the processor overlap them (as BLAS kernels do).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut sums = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let rest: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            sums[k] += x[k] * y[k];
        }
    }
    (sums[0] + sums[1]) + (sums[2] + sums[3]) + rest
}

/// The inverse of a symmetric positive-definite `A = L Lᵀ` from its
/// Cholesky factor `l` (only its lower triangle is read), as LAPACK's
/// `dpotri` forms it: `X = L⁻¹` by forward substitution, column by column,
/// then `A⁻¹ = Xᵀ X`, lower triangle mirrored. That is `n³/3` multiply-adds
/// against `n³` for solving `A X = I`. For where the inverse itself is the
/// result (the trace terms of a Gaussian process's gradient); a system
/// `A x = b` is solved with the factor instead.
pub fn spd_inverse(l: &DMatrix<f64>) -> Result<DMatrix<f64>, crate::error::ShapeError> {
    let n = l.nrows();
    if l.ncols() != n {
        return Err(crate::error::ShapeError {
            what: "columns of a square Cholesky factor",
            expected: n,
            found: l.ncols(),
        });
    }
    let l = l.as_slice();
    // One division per diagonal entry, not one per entry of X.
    let reciprocal: Vec<f64> = (0..n).map(|k| 1.0 / l[k * n + k]).collect();
    let mut x = vec![0.0; n * n];
    for j in 0..n {
        let col = &mut x[j * n..(j + 1) * n];
        col[j] = 1.0;
        for k in j..n {
            col[k] *= reciprocal[k];
            let xk = col[k];
            for (xi, lik) in col[k + 1..].iter_mut().zip(&l[k * n + k + 1..(k + 1) * n]) {
                *xi -= lik * xk;
            }
        }
    }
    let mut inv = DMatrix::zeros(n, n);
    for j in 0..n {
        for i in j..n {
            // Column i of X is zero above row i, and i ≥ j.
            let v = dot(&x[i * n + i..(i + 1) * n], &x[j * n + i..(j + 1) * n]);
            inv[(i, j)] = v;
            inv[(j, i)] = v;
        }
    }
    Ok(inv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn dot_sums_every_product() {
        for n in 0..11 {
            let a: Vec<f64> = (0..n).map(|i| i as f64 + 1.0).collect();
            let b: Vec<f64> = (0..n + 2).map(|i| 2.0 - i as f64).collect();
            let expected: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert_eq!(dot(&a, &b), expected, "n = {n}");
        }
    }

    #[test]
    fn spd_inverse_inverts() {
        let b = DMatrix::from_fn(7, 7, |r, c| ((3 * r + 5 * c) as f64).sin());
        let a = &b * b.transpose() + DMatrix::identity(7, 7);
        let chol = a.clone().cholesky().unwrap();
        let inv = spd_inverse(chol.l_dirty()).unwrap();
        assert_relative_eq!(&a * &inv, DMatrix::identity(7, 7), epsilon = 1e-12);
        assert_relative_eq!(inv, chol.inverse(), epsilon = 1e-12);
        // The smallest sizes, and a factor that is not square.
        let one = DMatrix::from_element(1, 1, 2.0);
        assert_eq!(spd_inverse(&one).unwrap()[(0, 0)], 0.25);
        assert_eq!(spd_inverse(&DMatrix::zeros(0, 0)).unwrap().shape(), (0, 0));
        assert!(spd_inverse(&DMatrix::zeros(3, 2)).is_err());
    }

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
