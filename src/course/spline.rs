//! The not-a-knot cubic interpolating spline, as SciPy's
//! `interp1d(x, y, kind='cubic')` builds it (that is
//! `make_interp_spline(x, y, k=3)` with its default not-a-knot ends).
//!
//! The spline is the C² piecewise cubic through all points whose third
//! derivative is also continuous at the second and the second-to-last knot.
//! It is found from its slopes at the knots: the interior rows are the usual
//! C² conditions, the two end rows are the not-a-knot conditions already
//! reduced to tridiagonal form (the same rows SciPy's `CubicSpline` uses), and
//! the tridiagonal system is solved in O(n) by Gaussian elimination with
//! partial pivoting (LAPACK's `gtsv` scheme). The not-a-knot rows are not
//! diagonally dominant, which is why the solver pivots.
//!
//! Like SciPy, it needs at least 4 points (`make_interp_spline` with k = 3
//! raises for 2 or 3), and it refuses to extrapolate (`interp1d` raises
//! outside `[x_0, x_{n-1}]` by default). With exactly 4 points the spline is
//! the single cubic polynomial through them.

/// Why a spline could not be built or evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SplineError {
    /// Fewer than 4 points (a not-a-knot cubic needs 4; SciPy raises too).
    #[error("a not-a-knot cubic spline needs at least 4 points, got {0}")]
    TooFewPoints(usize),
    /// `x` and `y` have different lengths.
    #[error("x has {x} points but y has {y}")]
    LengthMismatch {
        /// Length of `x`.
        x: usize,
        /// Length of `y`.
        y: usize,
    },
    /// `x[index] <= x[index - 1]`.
    #[error("x is not strictly increasing at index {0}")]
    NotStrictlyIncreasing(usize),
    /// `x[index]` or `y[index]` is NaN or infinite.
    #[error("non-finite value at index {0}")]
    NonFinite(usize),
    /// The point to evaluate lies outside the knots (or is NaN).
    #[error("{0} lies outside the interpolation range")]
    OutOfRange(f64),
    /// The linear system was singular (cannot happen for valid input; kept
    /// so that a numerical surprise is an error, not a NaN).
    #[error("the spline's linear system is singular")]
    Singular,
}

/// A not-a-knot cubic interpolating spline.
///
/// On `[x_i, x_{i+1}]`, with `u = x - x_i`, it is
/// `y_i + s_i u + c2_i u² + c3_i u³`.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Slope at every knot.
    s: Vec<f64>,
    /// Quadratic and cubic coefficient of every piece.
    c2: Vec<f64>,
    c3: Vec<f64>,
}

impl CubicSpline {
    /// Builds the not-a-knot cubic through `(x[i], y[i])`.
    ///
    /// # Errors
    ///
    /// [`SplineError::LengthMismatch`], [`SplineError::TooFewPoints`] (< 4),
    /// [`SplineError::NonFinite`], [`SplineError::NotStrictlyIncreasing`].
    pub fn not_a_knot(x: &[f64], y: &[f64]) -> Result<Self, SplineError> {
        if x.len() != y.len() {
            return Err(SplineError::LengthMismatch {
                x: x.len(),
                y: y.len(),
            });
        }
        let n = x.len();
        if n < 4 {
            return Err(SplineError::TooFewPoints(n));
        }
        if let Some(i) = (0..n).find(|&i| !x[i].is_finite() || !y[i].is_finite()) {
            return Err(SplineError::NonFinite(i));
        }
        if let Some(i) = (1..n).find(|&i| x[i] <= x[i - 1]) {
            return Err(SplineError::NotStrictlyIncreasing(i));
        }

        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        let m: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();

        // Tridiagonal system for the slopes: sub[i] multiplies s[i] in row
        // i + 1, sup[i] multiplies s[i + 1] in row i.
        let mut sub = vec![0.0; n - 1];
        let mut diag = vec![0.0; n];
        let mut sup = vec![0.0; n - 1];
        let mut rhs = vec![0.0; n];
        for i in 1..n - 1 {
            // C² at x_i.
            sub[i - 1] = h[i];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            sup[i] = h[i - 1];
            rhs[i] = 3.0 * (h[i] * m[i - 1] + h[i - 1] * m[i]);
        }
        // Not-a-knot at x_1 (third derivative continuous), with s_2
        // eliminated through the C² row at x_1.
        let d = x[2] - x[0];
        diag[0] = h[1];
        sup[0] = d;
        rhs[0] = ((h[0] + 2.0 * d) * h[1] * m[0] + h[0] * h[0] * m[1]) / d;
        // Not-a-knot at x_{n-2}, likewise.
        let d = x[n - 1] - x[n - 3];
        diag[n - 1] = h[n - 3];
        sub[n - 2] = d;
        rhs[n - 1] =
            (h[n - 2] * h[n - 2] * m[n - 3] + (2.0 * d + h[n - 2]) * h[n - 3] * m[n - 2]) / d;

        let s = solve_tridiagonal(sub, diag, sup, rhs).ok_or(SplineError::Singular)?;

        // Hermite form of each piece.
        let (c2, c3) = (0..n - 1)
            .map(|i| {
                let t = (s[i] + s[i + 1] - 2.0 * m[i]) / h[i];
                ((m[i] - s[i]) / h[i] - t, t / h[i])
            })
            .unzip();
        Ok(Self {
            x: x.to_vec(),
            y: y.to_vec(),
            s,
            c2,
            c3,
        })
    }

    /// Value of the spline at `x`.
    ///
    /// # Errors
    ///
    /// [`SplineError::OutOfRange`] outside `[x_0, x_{n-1}]` or for NaN, as
    /// SciPy's `interp1d` (default `bounds_error`) refuses to extrapolate.
    pub fn eval(&self, x: f64) -> Result<f64, SplineError> {
        self.derivative(x, 0)
    }

    /// The `order`-th derivative (0 to 3; higher ones are 0) at `x`. At an
    /// interior knot the piece to its right is used (as SciPy does).
    ///
    /// # Errors
    ///
    /// As [`CubicSpline::eval`].
    pub fn derivative(&self, x: f64, order: u32) -> Result<f64, SplineError> {
        let i = self.piece(x)?;
        let u = x - self.x[i];
        let (y, s, c2, c3) = (self.y[i], self.s[i], self.c2[i], self.c3[i]);
        Ok(match order {
            0 => y + u * (s + u * (c2 + u * c3)),
            1 => s + u * (2.0 * c2 + u * 3.0 * c3),
            2 => 2.0 * c2 + 6.0 * c3 * u,
            3 => 6.0 * c3,
            _ => 0.0,
        })
    }

    /// Values at every point of `xs`.
    ///
    /// # Errors
    ///
    /// The first [`SplineError::OutOfRange`] met.
    pub fn eval_many(&self, xs: &[f64]) -> Result<Vec<f64>, SplineError> {
        xs.iter().map(|&x| self.eval(x)).collect()
    }

    /// Index of the piece `[x_i, x_{i+1}]` holding `x` (the last piece holds
    /// its right end too).
    fn piece(&self, x: f64) -> Result<usize, SplineError> {
        let n = self.x.len();
        if !(self.x[0] <= x && x <= self.x[n - 1]) {
            return Err(SplineError::OutOfRange(x));
        }
        // Number of knots <= x, minus one, kept within 0..n-1.
        Ok(self.x.partition_point(|&k| k <= x).clamp(1, n - 1) - 1)
    }
}

/// Solves a tridiagonal system by Gaussian elimination with partial pivoting
/// (LAPACK `gtsv`): row i reads `sub[i-1] v[i-1] + diag[i] v[i] + sup[i] v[i+1]`.
/// A row swap fills a second superdiagonal, kept in `sup2`. `None` if singular.
fn solve_tridiagonal(
    sub: Vec<f64>,
    mut diag: Vec<f64>,
    mut sup: Vec<f64>,
    mut rhs: Vec<f64>,
) -> Option<Vec<f64>> {
    let n = diag.len();
    let mut sup2 = vec![0.0; n.saturating_sub(2)];
    for i in 0..n - 1 {
        if diag[i].abs() >= sub[i].abs() {
            if diag[i] == 0.0 {
                return None;
            }
            let f = sub[i] / diag[i];
            diag[i + 1] -= f * sup[i];
            rhs[i + 1] -= f * rhs[i];
        } else {
            // Swap rows i and i + 1, then eliminate.
            let f = diag[i] / sub[i];
            diag[i] = sub[i];
            let old_diag = diag[i + 1];
            diag[i + 1] = sup[i] - f * old_diag;
            if i + 2 < n {
                sup2[i] = sup[i + 1];
                sup[i + 1] = -f * sup2[i];
            }
            sup[i] = old_diag;
            let old_rhs = rhs[i];
            rhs[i] = rhs[i + 1];
            rhs[i + 1] = old_rhs - f * rhs[i];
        }
    }
    if diag[n - 1] == 0.0 {
        return None;
    }
    let mut v = rhs;
    v[n - 1] /= diag[n - 1];
    v[n - 2] = (v[n - 2] - sup[n - 2] * v[n - 1]) / diag[n - 2];
    for i in (0..n - 2).rev() {
        v[i] = (v[i] - sup[i] * v[i + 1] - sup2[i] * v[i + 2]) / diag[i];
    }
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::{abs_diff_eq, assert_abs_diff_eq, relative_eq};

    fn cubic(x: f64) -> f64 {
        0.7 - 1.3 * x + 0.4 * x * x - 2.1 * x * x * x
    }

    /// Uneven, deterministic knots on [-1, 2].
    fn knots(n: usize) -> Vec<f64> {
        let mut x = vec![-1.0];
        for i in 1..n {
            let step = 1.0 + 0.7 * ((i * 7919) % 13) as f64 / 13.0;
            x.push(x[i - 1] + step);
        }
        let span = x[n - 1] - x[0];
        x.iter().map(|v| -1.0 + 3.0 * (v - x[0]) / span).collect()
    }

    #[test]
    fn reproduces_cubics() {
        for n in [4, 5, 6, 11, 50] {
            let x = knots(n);
            let y: Vec<f64> = x.iter().map(|&v| cubic(v)).collect();
            let sp = CubicSpline::not_a_knot(&x, &y).unwrap();
            for k in 0..=300 {
                let t = -1.0 + 3.0 * f64::from(k) / 300.0;
                assert!(
                    abs_diff_eq!(sp.eval(t).unwrap(), cubic(t), epsilon = 1e-12),
                    "n={n} t={t}"
                );
            }
            assert_abs_diff_eq!(sp.derivative(0.3, 3).unwrap(), -6.0 * 2.1, epsilon = 1e-9);
        }
    }

    #[test]
    fn four_points_give_the_interpolating_cubic() {
        // Through (0,1), (1,2), (2,0), (4,5): one polynomial, so the third
        // derivative is the same on all three pieces.
        let sp = CubicSpline::not_a_knot(&[0.0, 1.0, 2.0, 4.0], &[1.0, 2.0, 0.0, 5.0]).unwrap();
        let d3: Vec<f64> = [0.5, 1.5, 3.0]
            .iter()
            .map(|&t| sp.derivative(t, 3).unwrap())
            .collect();
        assert_abs_diff_eq!(d3[0], d3[1], epsilon = 1e-12);
        assert_abs_diff_eq!(d3[1], d3[2], epsilon = 1e-12);
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // knots are compared by index
    fn interpolates_and_is_smooth() {
        let n = 40;
        let x = knots(n);
        let y: Vec<f64> = x.iter().map(|&v| (3.0 * v).sin() + v.exp()).collect();
        let sp = CubicSpline::not_a_knot(&x, &y).unwrap();
        for i in 0..n {
            assert_abs_diff_eq!(sp.eval(x[i]).unwrap(), y[i], epsilon = 1e-14);
        }
        // Left-hand limits from piece i - 1, right-hand values from piece i.
        let left = |i: usize, order: u32| {
            let u = x[i] - x[i - 1];
            let (s, c2, c3) = (sp.s[i - 1], sp.c2[i - 1], sp.c3[i - 1]);
            match order {
                0 => sp.y[i - 1] + u * (s + u * (c2 + u * c3)),
                1 => s + u * (2.0 * c2 + u * 3.0 * c3),
                2 => 2.0 * c2 + 6.0 * c3 * u,
                _ => 6.0 * c3,
            }
        };
        for i in 1..n - 1 {
            for order in 0..=2 {
                let r = sp.derivative(x[i], order).unwrap();
                assert!(
                    relative_eq!(left(i, order), r, epsilon = 1e-9, max_relative = 1e-9),
                    "order {order} at knot {i}"
                );
            }
        }
        // Not-a-knot: third derivative continuous at the second and the
        // second-to-last knot, and generally not elsewhere.
        for i in [1, n - 2] {
            let r = sp.derivative(x[i], 3).unwrap();
            assert!(
                relative_eq!(left(i, 3), r, epsilon = 1e-8, max_relative = 1e-8),
                "knot {i}"
            );
        }
        assert!((left(5, 3) - sp.derivative(x[5], 3).unwrap()).abs() > 1e-6);
    }

    #[test]
    fn scipy_values() {
        // scipy.interpolate.interp1d([0, 1, 2.5, 3, 4.5, 6],
        //     [0, 1, -1, 2, 0.5, 0], kind='cubic')([0.3, 1.7, 2.9, 5.2])
        let sp = CubicSpline::not_a_knot(
            &[0.0, 1.0, 2.5, 3.0, 4.5, 6.0],
            &[0.0, 1.0, -1.0, 2.0, 0.5, 0.0],
        )
        .unwrap();
        let want = [
            1.412_043_333_333_333_5,
            -1.298_271_111_111_111_4,
            1.437_028_888_888_888_5,
            -1.618_244_938_271_605_3,
        ];
        for (t, w) in [0.3, 1.7, 2.9, 5.2].into_iter().zip(want) {
            assert!(abs_diff_eq!(sp.eval(t).unwrap(), w, epsilon = 1e-13), "{t}");
        }
    }

    #[test]
    fn errors() {
        use SplineError::*;
        assert_eq!(
            CubicSpline::not_a_knot(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0]),
            Err(TooFewPoints(3))
        );
        assert_eq!(
            CubicSpline::not_a_knot(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, 0.0]),
            Err(LengthMismatch { x: 4, y: 3 })
        );
        assert_eq!(
            CubicSpline::not_a_knot(&[0.0, 1.0, 1.0, 3.0], &[0.0; 4]),
            Err(NotStrictlyIncreasing(2))
        );
        assert_eq!(
            CubicSpline::not_a_knot(&[0.0, 1.0, 2.0, 3.0], &[0.0, f64::NAN, 0.0, 0.0]),
            Err(NonFinite(1))
        );
        let sp = CubicSpline::not_a_knot(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, 8.0, 27.0]).unwrap();
        assert_eq!(sp.eval(3.5), Err(OutOfRange(3.5)));
        assert!(sp.eval(f64::NAN).is_err());
        assert_abs_diff_eq!(sp.eval(3.0).unwrap(), 27.0, epsilon = 1e-12);
        assert_abs_diff_eq!(sp.eval(0.0).unwrap(), 0.0, epsilon = 1e-12);
    }

    #[test]
    fn pivoting_solver_matches_dense_solution() {
        // A tridiagonal system that needs row swaps (|sub| > |diag|).
        let sub = vec![3.0, -4.0, 1.0, 5.0];
        let diag = vec![0.5, 1.0, 0.1, 2.0, 1.0];
        let sup = vec![2.0, 1.0, -3.0, 0.5];
        let v_true = [1.0, -2.0, 0.5, 3.0, -1.0];
        let row = |i: usize| {
            let mut r = diag[i] * v_true[i];
            if i > 0 {
                r += sub[i - 1] * v_true[i - 1];
            }
            if i < 4 {
                r += sup[i] * v_true[i + 1];
            }
            r
        };
        let rhs: Vec<f64> = (0..5).map(row).collect();
        let v = solve_tridiagonal(sub, diag, sup, rhs).unwrap();
        for (a, b) in v.iter().zip(v_true) {
            assert_abs_diff_eq!(*a, b, epsilon = 1e-13);
        }
    }
}
