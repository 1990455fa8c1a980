//! Non-negative least squares (Lawson–Hanson) and the physically consistent
//! fit it makes possible: the homework model with m1, m2, g ≥ 0.

use super::*;

/// The solution of a non-negative least-squares problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Nnls {
    /// `x̂ = argmin ‖A x − b‖² subject to x ≥ 0`.
    pub x: DVector<f64>,
    /// Per entry: the bound `x_i = 0` is active at the solution.
    pub active: Vec<bool>,
}

/// Non-negative least squares `min ‖A x − b‖²` subject to `x ≥ 0`, by the
/// Lawson–Hanson active-set method.
///
/// The passive set P holds the free variables. Each outer step frees the
/// bound variable whose gradient `w = Aᵀ(b − A x)` points most into the
/// feasible side, solves the unconstrained problem on P (truncated SVD), and
/// steps back to the boundary when that solution leaves `x ≥ 0`. It stops
/// when no bound variable has `w_i > 0`: these are the KKT conditions of the
/// convex problem, so the result is its global minimum. If the unconstrained
/// solution is feasible, every variable ends free and x̂ is that solution.
/// Columns are equilibrated first (a positive scaling keeps `x ≥ 0`).
pub fn nnls(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<Nnls, ComparisonError> {
    const MODEL: &str = "non-negative least-squares problem";
    let (m, p) = a.shape();
    if m == 0 || p == 0 || b.len() != m {
        return Err(ComparisonError::Shape {
            inputs: m,
            targets: b.len(),
        });
    }
    let (scaled, scale) = equilibrate(a);
    // Gradient entries below this are rounding: the columns have unit norm,
    // so |w_i| ≤ ‖b‖ and 1e-12 of it is far below any real descent direction.
    let tol = 1e-12 * b.norm().max(f64::MIN_POSITIVE);
    let mut x = DVector::<f64>::zeros(p);
    let mut passive = vec![false; p];
    let solve_passive = |passive: &[bool]| -> Result<DVector<f64>, ComparisonError> {
        let cols: Vec<usize> = (0..p).filter(|&i| passive[i]).collect();
        let sub = DMatrix::from_fn(m, cols.len(), |r, c| scaled[(r, cols[c])]);
        let (z, _) = min_norm_least_squares(&sub, b, MODEL)?;
        let mut s = DVector::zeros(p);
        for (c, &i) in cols.iter().enumerate() {
            s[i] = z[c];
        }
        Ok(s)
    };
    // Each outer step adds one variable; inner steps only remove. 3p outer
    // steps is the customary cap, never reached on well-posed problems.
    for _ in 0..3 * p {
        let w = scaled.transpose() * (b - &scaled * &x);
        let Some(j) = (0..p)
            .filter(|&i| !passive[i] && w[i] > tol)
            .max_by(|&i, &k| w[i].total_cmp(&w[k]))
        else {
            break;
        };
        passive[j] = true;
        // Every inner step but the last returns at least one passive variable
        // to its bound, so p + 1 steps always suffice; only NaN in the
        // solution could go on.
        let mut inner = 0;
        loop {
            inner += 1;
            if inner > p + 1 {
                return Err(ComparisonError::Numerics {
                    model: MODEL,
                    error: LinalgError::NoConvergence {
                        what: "its passive set",
                        decomposition: "Lawson–Hanson inner iteration",
                        iterations: p + 1,
                    },
                });
            }
            let s = solve_passive(&passive)?;
            if (0..p).all(|i| !passive[i] || s[i] > 0.0) {
                x = s;
                break;
            }
            // Step from x towards s until the first passive variable hits 0.
            let alpha = (0..p)
                .filter(|&i| passive[i] && s[i] <= 0.0)
                .map(|i| x[i] / (x[i] - s[i]))
                .fold(1.0, f64::min);
            x += (&s - &x) * alpha;
            for i in 0..p {
                if passive[i] && x[i] <= tol {
                    passive[i] = false;
                    x[i] = 0.0;
                }
            }
        }
    }
    Ok(Nnls {
        x: DVector::from_fn(p, |i, _| x[i] / scale[i]),
        active: passive.iter().map(|&free| !free).collect(),
    })
}

/// The homework's model fitted with physical constants, on all samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConsistentFit {
    /// `θ = [m1 + m2, m2, (m1 + m2) g]` of the constrained fit.
    pub theta: [f64; 3],
    /// Point mass at joint 2, kg (≥ 0).
    pub m1: f64,
    /// Point mass at the end effector, kg (≥ 0).
    pub m2: f64,
    /// Gravity, m/s² (≥ 0; NaN if both masses are 0).
    pub g: f64,
    /// Which bounds are active, for `[m1, m2, (m1 + m2) g]`.
    pub active: [bool; 3],
    /// No bound is active: the unconstrained fit is already physical, and
    /// the two fits coincide.
    pub unconstrained_is_physical: bool,
    /// The unconstrained (homework) θ on the same samples, for comparison.
    pub unconstrained_theta: [f64; 3],
    /// The largest correlation `|G_ij| / √(G_ii G_jj)` between two columns
    /// of `Φ T`, with `G = (Φ T)ᵀ(Φ T)`: 0 when `G` is diagonal, where the
    /// bounded problem separates per parameter and clipping the
    /// unconstrained `p` to `p ≥ 0` is its exact solution, whatever the
    /// condition number.
    pub coherence: f64,
    /// `G` is diagonal to rounding ([`DIAGONAL_COHERENCE`]).
    pub gram_is_diagonal: bool,
    /// `[m1, m2, g]` of the unconstrained `p` clipped to its bounds.
    pub clipped: [f64; 3],
    /// Clipping gives the constrained solution (to [`CLIPPING_AGREEMENT`]).
    pub clipping_matches: bool,
    /// The data's true `[m1, m2, g]`, null for the course's file.
    pub truth: Option<[f64; 3]>,
    /// The data state their true constants.
    pub truth_known: bool,
    /// The largest relative error of `[m1, m2, g]` against the truth, in
    /// percent (null without truth; 100 for a mass held at 0).
    pub truth_worst_error_percent: Option<f64>,
}

/// Columns of `Φ T` count as orthogonal below this correlation: rounding of
/// a Gram matrix of O(1) equilibrated columns.
pub const DIAGONAL_COHERENCE: f64 = 1e-12;

/// Clipping counts as giving the constrained solution when every one of
/// `[m1, m2, (m1 + m2) g]` agrees to this fraction of the largest of them.
pub const CLIPPING_AGREEMENT: f64 = 1e-9;

/// `θ = T p` with `p = [m1, m2, (m1 + m2) g]`: `θ1 = p1 + p2`, `θ2 = p2`, `θ3 = p3`.
///
/// The physical constraints are linear in θ (`θ2 ≥ 0`, `θ1 − θ2 ≥ 0`,
/// `θ3 ≥ 0`); in p they are plain bounds `p ≥ 0`, so `min ‖Φ T p − U‖²`,
/// `p ≥ 0` is an NNLS problem. `g > 0` is strict: a minimum on the open set
/// need not exist, so we solve on its closure `g ≥ 0` and report whether
/// the bound is active (it would mean the data ask for g ≤ 0).
const CONSISTENT_T: [[f64; 3]; 3] = [[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The physically consistent fit of `Φ θ ≈ U` (see [`CONSISTENT_T`]); `Φ`
/// may be the reduced factor `R` of a streamed system with `c` for `U`.
pub(super) fn consistent_theta(
    phi: &DMatrix<f64>,
    u: &DVector<f64>,
) -> Result<(DVector<f64>, [bool; 3]), ComparisonError> {
    let t = DMatrix::from_fn(3, 3, |r, c| CONSISTENT_T[r][c]);
    let sol = nnls(&(phi * &t), u)?;
    Ok((&t * &sol.x, [sol.active[0], sol.active[1], sol.active[2]]))
}

/// Fits the homework's model subject to `m1 ≥ 0`, `m2 ≥ 0`, `(m1 + m2) g ≥ 0`.
pub fn consistent_fit(data: &SpinbotData) -> Result<ConsistentFit, ComparisonError> {
    let rows: Vec<usize> = (0..data.len()).collect();
    let reduced = reduced_system(InverseModel::Homework, data, &rows)?;
    let (r, c) = (reduced.r(), reduced.c());
    let (theta, active) = consistent_theta(r, c)?;
    let (free, _) = reduced_min_norm(r, c, reduced.rows(), InverseModel::Homework.name())?;
    let t = DMatrix::from_fn(3, 3, |i, j| CONSISTENT_T[i][j]);
    let rt = r * &t;
    let gram = rt.transpose() * &rt;
    let coherence = (0..3)
        .flat_map(|i| (0..3).filter(move |&j| j != i).map(move |j| (i, j)))
        .map(|(i, j)| gram[(i, j)].abs() / (gram[(i, i)] * gram[(j, j)]).sqrt())
        .fold(0.0, f64::max);
    // p = T⁻¹ θ: [θ1 − θ2, θ2, θ3], clipped to p ≥ 0.
    let clipped_p = [free[0] - free[1], free[1], free[2]].map(|v: f64| v.max(0.0));
    let p = [theta[0] - theta[1], theta[1], theta[2]];
    let largest = p.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let clipping_matches =
        (0..3).all(|i| (clipped_p[i] - p[i]).abs() <= CLIPPING_AGREEMENT * largest);
    let clipped = [
        clipped_p[0],
        clipped_p[1],
        clipped_p[2] / (clipped_p[0] + clipped_p[1]),
    ];
    let fitted = [theta[0] - theta[1], theta[1], theta[2] / theta[0]];
    let truth = data
        .truth()
        .map(|t| [t.parameters.m1, t.parameters.m2, t.parameters.g]);
    Ok(ConsistentFit {
        coherence,
        gram_is_diagonal: coherence < DIAGONAL_COHERENCE,
        clipped,
        clipping_matches,
        truth,
        truth_known: truth.is_some(),
        truth_worst_error_percent: truth
            .map(|t| 100.0 * worst_magnitude(&std::array::from_fn(|i| fitted[i] / t[i] - 1.0))),
        theta: [theta[0], theta[1], theta[2]],
        m1: theta[0] - theta[1],
        m2: theta[1],
        g: theta[2] / theta[0],
        active,
        unconstrained_is_physical: !active.iter().any(|&a| a),
        unconstrained_theta: [free[0], free[1], free[2]],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unconstrained least-squares solution of `A x ≈ b`, clipped to `x ≥ 0`.
    fn clipped(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
        let (x, _) = min_norm_least_squares(a, b, "test").unwrap();
        x.map(|v| v.max(0.0))
    }

    #[test]
    fn clipping_is_the_bounded_solution_exactly_when_the_gram_matrix_is_diagonal() {
        // Orthogonal columns of very different norms (condition number 10⁴):
        // the problem separates, and clipping is exact.
        let a = DMatrix::from_row_slice(3, 2, &[1e4, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let b = DVector::from_row_slice(&[-3.0, 2.0, 5.0]);
        let s = nnls(&a, &b).unwrap();
        assert!((s.x - clipped(&a, &b)).norm() < 1e-12);
        // Correlated columns of equal norm (a far better condition number):
        // holding x1 at 0 moves the optimum of x2, so clipping is wrong.
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.8, 0.0, 0.6, 0.0, 0.0]);
        let b = DVector::from_row_slice(&[-1.0, 2.0, 0.0]);
        let s = nnls(&a, &b).unwrap();
        let c = clipped(&a, &b);
        assert_eq!((s.x[0], c[0]), (0.0, 0.0));
        assert!((s.x[1] - c[1]).abs() > 0.1, "{} vs {}", s.x[1], c[1]);
    }
}
