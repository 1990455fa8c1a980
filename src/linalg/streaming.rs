//! Least squares over a stream of rows in O(p²) memory (the "How the cost
//! grows" appendix; a variant of Problem 2.1 d for data that do not fit in
//! memory).
//!
//! The batch solver of [`crate::spinbot::learning::least_squares`] holds the
//! whole `m × p` feature matrix `Φ`. Here the rows arrive one at a time and
//! only the triangular factor of a QR factorization is kept: if
//! `Φ_k = Q_k [R_k; 0]` for the first `k` rows, the factorization of
//! `[Φ_k; φᵀ]` follows from that of `[R_k; φᵀ]`, a `(p + 1) × p` matrix, by
//! `p` Givens rotations that zero the new row against `R`'s diagonal. The
//! same rotations applied to the right-hand side carry `c = (Qᵀ U)[..p]`
//! along, and the entry each row leaves behind adds to the residual sum of
//! squares. At the end `R θ̂ = c` is solved by back substitution. Memory is
//! `p² + p + O(1)` numbers whatever the number of rows, the work `O(m p²)`,
//! and, unlike accumulating the normal equations `ΦᵀΦ`, the condition
//! number that matters is `cond(Φ)`, not its square.

use nalgebra::{DMatrix, DVector};

/// Why rows cannot be added or the system cannot be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StreamingLsError {
    /// The solver was asked for zero parameters.
    #[error("least squares needs at least one parameter")]
    NoParameters,
    /// A row does not have one entry per parameter.
    #[error("row {row} has {len} features, the solver was made for {expected} parameters")]
    RowLength {
        /// 0-based index the row would have had.
        row: usize,
        /// Its number of entries.
        len: usize,
        /// The number of parameters p.
        expected: usize,
    },
    /// A row or its target holds NaN or an infinity; it was not added.
    #[error("row {row} holds a non-finite feature or target")]
    NonFinite {
        /// 0-based index the row would have had.
        row: usize,
    },
    /// Fewer rows than parameters: θ is not determined.
    #[error("{rows} rows cannot determine {parameters} parameters (need at least {parameters})")]
    TooFewRows {
        /// Rows seen.
        rows: usize,
        /// Parameters p.
        parameters: usize,
    },
    /// `R` has a (numerically) zero diagonal entry: the rows do not excite
    /// every parameter.
    #[error(
        "the rows do not determine θ: the triangular factor's diagonal ratio min/max is {ratio:e}"
    )]
    RankDeficient {
        /// `min |R_jj| / max |R_jj|`.
        ratio: f64,
    },
}

/// The solution of a streamed least-squares problem.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamingFit {
    /// `θ̂ = argmin Σ_i (u_i − φ_iᵀ θ)²`.
    pub theta: DVector<f64>,
    /// `Σ_i (u_i − φ_iᵀ θ̂)²`, the residual sum of squares.
    pub residual_sum_of_squares: f64,
    /// Number of rows m.
    pub rows: usize,
    /// `σ̂² (ΦᵀΦ)⁻¹ = σ̂² R⁻¹ R⁻ᵀ` with `σ̂² = RSS / (m − p)`, as the batch solver reports it.
    pub covariance: DMatrix<f64>,
}

/// The state of a streamed least-squares problem: `R` (`p × p`, upper
/// triangular), `c = (Qᵀ U)[..p]` and the residual sum of squares so far.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamingLeastSquares {
    r: DMatrix<f64>,
    c: DVector<f64>,
    residual_sum_of_squares: f64,
    rows: usize,
    /// Scratch copy of the incoming row, reused so adding a row allocates nothing.
    work: Vec<f64>,
}

impl StreamingLeastSquares {
    /// An empty problem with `p` parameters.
    ///
    /// # Errors
    /// `p == 0`.
    pub fn new(p: usize) -> Result<Self, StreamingLsError> {
        if p == 0 {
            return Err(StreamingLsError::NoParameters);
        }
        Ok(Self {
            r: DMatrix::zeros(p, p),
            c: DVector::zeros(p),
            residual_sum_of_squares: 0.0,
            rows: 0,
            work: vec![0.0; p],
        })
    }

    /// Solves the problem whose rows `(φ_i, u_i)` an iterator yields, holding
    /// one row at a time.
    ///
    /// # Errors
    /// As [`Self::push_row`] and [`Self::solve`].
    pub fn fit<I, R>(p: usize, rows: I) -> Result<StreamingFit, StreamingLsError>
    where
        I: IntoIterator<Item = (R, f64)>,
        R: AsRef<[f64]>,
    {
        let mut ls = Self::new(p)?;
        for (phi, u) in rows {
            ls.push_row(phi.as_ref(), u)?;
        }
        ls.solve()
    }

    /// Number of parameters p.
    pub fn parameters(&self) -> usize {
        self.c.len()
    }

    /// Number of rows added so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// How many numbers the solver stores: `p² + 2p + 2` whatever the
    /// number of rows (`R`, `c`, the scratch row, the residual sum and the
    /// row count), shown so that tests can check it.
    pub fn stored_numbers(&self) -> usize {
        self.r.len() + self.c.len() + self.work.len() + 2
    }

    /// The current triangular factor `R` (`RᵀR = ΦᵀΦ` of the rows so far).
    pub fn r(&self) -> &DMatrix<f64> {
        &self.r
    }

    /// The rotated right-hand side `c = (Qᵀ U)[..p]`, so that
    /// `‖Φ θ − U‖² = ‖R θ − c‖² + RSS` for every θ.
    pub fn c(&self) -> &DVector<f64> {
        &self.c
    }

    // ANCHOR: givens_update
    /// Adds the row `φᵀ θ ≈ u`.
    ///
    /// For `j = 0 … p−1` a Givens rotation of rows `j` of `[R | c]` and
    /// `[φᵀ | u]`, with `r = hypot(R_jj, φ_j)`, `cos = R_jj / r`, `sin = φ_j / r`,
    ///
    /// `R_jk ← cos R_jk + sin φ_k`, `φ_k ← −sin R_jk + cos φ_k` (k ≥ j),
    ///
    /// zeroes `φ_j`. Rotations are orthogonal, so `RᵀR` grows by exactly
    /// `φ φᵀ` and `‖R θ − c‖² + RSS` stays equal to `Σ_i (u_i − φ_iᵀ θ)²`.
    /// What is left of `u` after the last rotation is the part no θ can
    /// explain: its square adds to the residual sum of squares.
    ///
    /// # Errors
    /// A row of the wrong length or with non-finite values (the state is
    /// left unchanged).
    pub fn push_row(&mut self, phi: &[f64], u: f64) -> Result<(), StreamingLsError> {
        let p = self.parameters();
        if phi.len() != p {
            return Err(StreamingLsError::RowLength {
                row: self.rows,
                len: phi.len(),
                expected: p,
            });
        }
        if !u.is_finite() || phi.iter().any(|x| !x.is_finite()) {
            return Err(StreamingLsError::NonFinite { row: self.rows });
        }
        self.work.copy_from_slice(phi);
        let (x, mut y) = (&mut self.work, u);
        for j in 0..p {
            if x[j] == 0.0 {
                continue;
            }
            let r = self.r[(j, j)].hypot(x[j]);
            let (cos, sin) = (self.r[(j, j)] / r, x[j] / r);
            self.r[(j, j)] = r;
            for (k, xk) in x.iter_mut().enumerate().skip(j + 1) {
                let rjk = self.r[(j, k)];
                self.r[(j, k)] = cos * rjk + sin * *xk;
                *xk = -sin * rjk + cos * *xk;
            }
            let cj = self.c[j];
            self.c[j] = cos * cj + sin * y;
            y = -sin * cj + cos * y;
        }
        self.residual_sum_of_squares += y * y;
        self.rows += 1;
        Ok(())
    }
    // ANCHOR_END: givens_update

    /// Adds a block of rows `Φ_b θ ≈ u_b` (row by row; same result as stacking).
    ///
    /// # Errors
    /// As [`Self::push_row`]; rows before the bad one stay added.
    pub fn push_rows(
        &mut self,
        phi: &DMatrix<f64>,
        u: &DVector<f64>,
    ) -> Result<(), StreamingLsError> {
        if phi.nrows() != u.len() {
            return Err(StreamingLsError::RowLength {
                row: self.rows,
                len: u.len(),
                expected: phi.nrows(),
            });
        }
        let mut row = vec![0.0; phi.ncols()];
        for (i, &ui) in u.iter().enumerate() {
            for (k, v) in row.iter_mut().enumerate() {
                *v = phi[(i, k)];
            }
            self.push_row(&row, ui)?;
        }
        Ok(())
    }

    /// Solves `R θ̂ = c` by back substitution.
    ///
    /// # Errors
    /// Fewer rows than parameters, or a diagonal entry of `R` at or below
    /// `max(m, p) ε max_j |R_jj|` (θ not identifiable; the crate's one rank
    /// rule, [`super::lstsq::rank_tolerance`], with `R`'s diagonal in place of
    /// the singular values). Without column pivoting that
    /// test can miss near-dependence but never accepts an exactly singular `R`.
    pub fn solve(&self) -> Result<StreamingFit, StreamingLsError> {
        let p = self.parameters();
        if self.rows < p {
            return Err(StreamingLsError::TooFewRows {
                rows: self.rows,
                parameters: p,
            });
        }
        let diag = self.r.diagonal().abs();
        let ratio = diag.min() / diag.max();
        if super::lstsq::is_rank_deficient(diag.min(), diag.max(), self.rows, p) {
            return Err(StreamingLsError::RankDeficient { ratio });
        }
        let rank_deficient = StreamingLsError::RankDeficient { ratio };
        let theta = self
            .r
            .solve_upper_triangular(&self.c)
            .ok_or(rank_deficient.clone())?;
        // (ΦᵀΦ)⁻¹ = R⁻¹ R⁻ᵀ: solve R X = I once, then X Xᵀ.
        let r_inv = self
            .r
            .solve_upper_triangular(&DMatrix::identity(p, p))
            .ok_or(rank_deficient)?;
        let sigma2 = self.residual_sum_of_squares / (self.rows - p).max(1) as f64;
        let covariance = &r_inv * r_inv.transpose() * sigma2;
        Ok(StreamingFit {
            theta,
            residual_sum_of_squares: self.residual_sum_of_squares,
            rows: self.rows,
            covariance,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::course::numpy::RandomState;
    use crate::spinbot::learning::least_squares;
    use approx::{abs_diff_eq, assert_abs_diff_eq};

    /// A well-posed random problem: rows of scale 1…100 and noisy targets.
    fn problem(m: usize, p: usize, seed: u32) -> (DMatrix<f64>, DVector<f64>) {
        let mut rng = RandomState::new(seed);
        let phi = DMatrix::from_fn(m, p, |_, k| (1.0 + 10.0 * k as f64) * rng.standard_normal());
        let theta = DVector::from_fn(p, |k, _| k as f64 - 1.5);
        let noise = DVector::from_fn(m, |_, _| 0.1 * rng.standard_normal());
        let u = &phi * theta + noise;
        (phi, u)
    }

    fn rows_of(phi: &DMatrix<f64>, u: &DVector<f64>) -> Vec<(Vec<f64>, f64)> {
        (0..u.len())
            .map(|i| (phi.row(i).iter().copied().collect(), u[i]))
            .collect()
    }

    #[test]
    fn agrees_with_the_batch_solver() {
        for (m, p, seed) in [(3, 3, 1), (50, 3, 2), (300, 5, 3), (2000, 8, 4)] {
            let (phi, u) = problem(m, p, seed);
            let batch = least_squares(&phi, &u).unwrap();
            let stream = StreamingLeastSquares::fit(p, rows_of(&phi, &u)).unwrap();
            assert_eq!(stream.rows, m);
            let scale = batch.theta.amax();
            assert!(
                abs_diff_eq!(stream.theta, batch.theta, epsilon = 1e-10 * scale),
                "m = {m}, p = {p}: {} vs {}",
                stream.theta,
                batch.theta
            );
            // RSS is a small difference of large sums: compare it at the scale of ‖U‖².
            let rss = batch.residual.norm_squared();
            assert_abs_diff_eq!(
                stream.residual_sum_of_squares,
                rss,
                epsilon = 1e-10 * u.norm_squared()
            );
            if m == p {
                continue; // an exact fit: σ̂² is round-off in both solvers
            }
            assert!(
                abs_diff_eq!(
                    stream.covariance,
                    batch.covariance,
                    epsilon = 1e-10 * batch.covariance.amax()
                ),
                "m = {m}: covariance {} vs {}",
                stream.covariance,
                batch.covariance
            );
        }
    }

    #[test]
    fn agrees_with_batch_on_the_spinbot_system() {
        let data = crate::spinbot::data::SpinbotData::parse(
            &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/spinbotdata.txt"))
                .unwrap(),
            "data/spinbotdata.txt",
        )
        .unwrap();
        let (phi, u) = crate::spinbot::learning::stacked_system(&data);
        let batch = least_squares(&phi, &u).unwrap();
        let mut ls = StreamingLeastSquares::new(3).unwrap();
        ls.push_rows(&phi, &u).unwrap();
        let stream = ls.solve().unwrap();
        assert_abs_diff_eq!(
            stream.theta,
            batch.theta,
            epsilon = 1e-10 * batch.theta.amax()
        );
    }

    #[test]
    fn r_is_triangular_and_reproduces_the_normal_matrix() {
        let (phi, u) = problem(200, 4, 7);
        let mut ls = StreamingLeastSquares::new(4).unwrap();
        ls.push_rows(&phi, &u).unwrap();
        let r = ls.r();
        for i in 0..4 {
            for k in 0..i {
                assert_eq!(r[(i, k)], 0.0, "below the diagonal at ({i}, {k})");
            }
        }
        let gram = phi.transpose() * &phi;
        assert_abs_diff_eq!(r.transpose() * r, gram, epsilon = 1e-12 * gram.amax());
    }

    #[test]
    fn memory_does_not_depend_on_the_number_of_rows() {
        // The rows come from a lazy iterator: nothing but the solver's
        // fixed-size state holds them.
        let p = 3;
        let stream = |m: usize| {
            (0..m).map(move |i| {
                let x = i as f64 / m as f64;
                ([1.0, x, x * x], 2.0 - x + 0.5 * x * x)
            })
        };
        let mut small = StreamingLeastSquares::new(p).unwrap();
        let mut large = StreamingLeastSquares::new(p).unwrap();
        for (phi, u) in stream(10) {
            small.push_row(&phi, u).unwrap();
        }
        for (phi, u) in stream(200_000) {
            large.push_row(&phi, u).unwrap();
        }
        assert_eq!(small.stored_numbers(), p * p + 2 * p + 2);
        assert_eq!(large.stored_numbers(), small.stored_numbers());
        assert_eq!(large.rows(), 200_000);
        let fit = large.solve().unwrap();
        let expected = [2.0, -1.0, 0.5];
        for (got, want) in fit.theta.iter().zip(expected) {
            assert_abs_diff_eq!(*got, want, epsilon = 1e-9);
        }
        assert!(fit.residual_sum_of_squares < 1e-15);
    }

    #[test]
    fn bad_input_is_an_error_and_leaves_the_state_alone() {
        assert_eq!(
            StreamingLeastSquares::new(0),
            Err(StreamingLsError::NoParameters)
        );
        let mut ls = StreamingLeastSquares::new(2).unwrap();
        ls.push_row(&[1.0, 2.0], 3.0).unwrap();
        let before = ls.clone();
        assert!(matches!(
            ls.push_row(&[1.0], 1.0),
            Err(StreamingLsError::RowLength {
                row: 1,
                len: 1,
                expected: 2
            })
        ));
        assert_eq!(
            ls.push_row(&[1.0, f64::NAN], 1.0),
            Err(StreamingLsError::NonFinite { row: 1 })
        );
        assert_eq!(ls, before);
        assert_eq!(
            ls.solve(),
            Err(StreamingLsError::TooFewRows {
                rows: 1,
                parameters: 2
            })
        );
        // The second feature is twice the first: θ is not identifiable.
        let dependent = (0..10).map(|i| ([i as f64, 2.0 * i as f64], 1.0));
        assert!(matches!(
            StreamingLeastSquares::fit(2, dependent),
            Err(StreamingLsError::RankDeficient { .. })
        ));
        assert!(
            StreamingLsError::TooFewRows {
                rows: 1,
                parameters: 2
            }
            .to_string()
            .contains("at least 2")
        );
    }
}
