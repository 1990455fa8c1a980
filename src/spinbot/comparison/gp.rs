//! Gaussian-process regression with an ARD squared-exponential kernel, its
//! hyper-parameters fitted by maximizing the log marginal likelihood with
//! L-BFGS (`argmin`) on analytic gradients: the comparison's model that
//! knows no physics, and the residual part of the semi-parametric model.
//!
//! The cost is bounded whatever the number of samples `n`: the
//! hyper-parameters are fitted on a subset of at most [`GP_HYPER_SUBSET`]
//! samples and the posterior is conditioned on at most [`GP_SUBSET`]
//! (subsets of data, evenly spaced along the samples' order, which is the
//! trajectory's time). Below those sizes the GP is exact.

use std::cell::RefCell;

use argmin::core::{CostFunction, Executor, Gradient, State, TerminationReason};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;

use super::*;

/// Most training samples the posterior is conditioned on (a subset of data).
///
/// At 500 Hz neighbouring samples are nearly the same state, so a subset
/// spaced evenly along the trajectory keeps its coverage of the state space
/// and loses little; an exact GP on all `n` samples would cost `O(n³)`. 200
/// samples are 0.4 s of the 500 Hz log, twice the homework's 100; one
/// Cholesky factorization of their Gram matrix costs about 3 · 10⁶ flops,
/// and each prediction 200 kernel evaluations, which at 10⁵ samples is what
/// the cross-validation spends most of its time on.
pub const GP_SUBSET: usize = 200;

/// Most samples the marginal likelihood is maximized on (a subset of the
/// conditioning subset). Each L-BFGS iteration costs `O(s³)` for `s` samples
/// (a Cholesky factorization and the inverse the gradient needs), and the
/// report fits 66 of them (two GP models, three joints, eleven fits each);
/// 40 samples, every second sample of a homework-sized fold, keep that
/// within a few hundredths of a second. At 500 Hz a sample adds little to
/// its neighbour's information about the lengthscales.
pub const GP_HYPER_SUBSET: usize = 40;

/// L-BFGS iterations per run of a hyper-parameter fit: the optimizer stops
/// earlier when the gradient or the change of the cost is below its
/// tolerance, which the fits of the report reach within a few dozen.
pub const GP_MAX_ITERATIONS: u64 = 100;

/// Runs of L-BFGS after the first that a fit may start, each from the best
/// point so far with an empty history, when a run hits
/// [`GP_MAX_ITERATIONS`], its line search fails, or it stops by the cost
/// tolerance with the gradient still above its own after making progress:
/// a fresh history often gets past a point where the curvature pairs no
/// longer describe the cost. A fit therefore takes at most `(1 + GP_MAX_RESTARTS)
/// GP_MAX_ITERATIONS` iterations.
pub const GP_MAX_RESTARTS: usize = 3;

/// L-BFGS stops when the gradient of `−log p / n` is below this norm...
pub const GP_GRADIENT_TOLERANCE: f64 = 1e-4;
/// ...or when an iteration improves `log p / n` by less than this: 10⁻⁵
/// nats per sample, far below any difference that would change a prediction.
pub const GP_COST_TOLERANCE: f64 = 1e-5;

/// L-BFGS history length (pairs of steps and gradient changes kept).
const LBFGS_MEMORY: usize = 7;

/// Floor of the noise variance, in units of the signal variance `σ_f²`,
/// added to the fitted one: it keeps `K + σ_n² I` positive definite
/// wherever the optimizer steps (the RBF Gram matrix of nearby samples has
/// eigenvalues down to rounding, so its condition number stays below 10⁶),
/// and 10⁻⁶ of the signal's variance is far below any sensor noise of the logs.
pub const GP_NOISE_FLOOR: f64 = 1e-6;

/// Bound of every log-hyper-parameter: the optimizer works on `φ` with
/// `θ = L tanh(φ / L)`, smooth and nearly the identity for `|θ| ≪ L`, so
/// no step can overflow `exp` or leave the Gram matrix numerically
/// singular. `e^{±10}` spans lengthscales from 5 · 10⁻⁵ to 2 · 10⁴
/// standard deviations, wider than any input's relevance can ask.
pub(super) const LOG_LIMIT: f64 = 10.0;

/// Starting log-hyper-parameters: lengthscale 2 (standard deviations of
/// the standardized inputs), signal variance 1 (the standardized target's),
/// noise variance 10⁻² of it.
pub(super) const START_LOG_LENGTHSCALE: f64 = std::f64::consts::LN_2;
pub(super) const START_LOG_NOISE: f64 = -4.605_170_185_988_091; // ln 0.01

/// Hyper-parameters of a Gaussian process on standardized inputs and targets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpHyper {
    /// One lengthscale `ℓ_d` per input, in standard deviations of that input.
    pub lengthscales: Vec<f64>,
    /// Signal variance `σ_f²` (the standardized target's variance is 1).
    pub signal_variance: f64,
    /// Noise variance `σ_n²` (including [`GP_NOISE_FLOOR`] `σ_f²`).
    pub noise_variance: f64,
}

impl GpHyper {
    /// From log-parameters `[ln ℓ_1 … ln ℓ_D, ln σ_f², ln(σ_n² − floor σ_f²)]`.
    fn from_log(p: &[f64]) -> Self {
        let d = p.len() - 2;
        let signal_variance = p[d].exp();
        Self {
            lengthscales: p[..d].iter().map(|v| v.exp()).collect(),
            signal_variance,
            noise_variance: GP_NOISE_FLOOR * signal_variance + p[d + 1].exp(),
        }
    }
}

/// Standardized inputs (row-major `n × d`) and targets.
struct Standardized {
    inputs: Vec<f64>,
    targets: Vec<f64>,
    dims: usize,
}

impl Standardized {
    fn len(&self) -> usize {
        self.targets.len()
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.inputs[i * self.dims..(i + 1) * self.dims]
    }

    /// The rows `idx`.
    fn subset(&self, idx: &[usize]) -> Self {
        Self {
            inputs: idx.iter().flat_map(|&i| self.row(i).to_vec()).collect(),
            targets: idx.iter().map(|&i| self.targets[i]).collect(),
            dims: self.dims,
        }
    }
}

/// `m` indices spread evenly over `0..n` (all of them if `m ≥ n`).
pub fn evenly_spaced(n: usize, m: usize) -> Vec<usize> {
    if m >= n {
        return (0..n).collect();
    }
    (0..m).map(|i| i * n / m).collect()
}

/// The squared differences `(x_id − x_jd)²` of every pair `j < i`, pair
/// after pair in that order: they do not depend on the hyper-parameters, so
/// a fit computes them once for all its evaluations of the likelihood.
struct SquaredDifferences {
    n: usize,
    dims: usize,
    values: Vec<f64>,
}

impl SquaredDifferences {
    fn of(data: &Standardized) -> Self {
        let (n, dims) = (data.len(), data.dims);
        let mut values = Vec::with_capacity(n * n.saturating_sub(1) / 2 * dims);
        for i in 0..n {
            for j in 0..i {
                values.extend(
                    data.row(i)
                        .iter()
                        .zip(data.row(j))
                        .map(|(a, b)| (a - b) * (a - b)),
                );
            }
        }
        Self { n, dims, values }
    }

    /// The pairs in order, each with its `dims` squared differences.
    fn pairs(&self) -> std::slice::ChunksExact<'_, f64> {
        self.values.chunks_exact(self.dims)
    }
}

/// The Gram matrix `K_ij = σ_f² exp(−½ Σ_d (x_id − x_jd)² / ℓ_d²)` plus `σ_n² I`
/// of `n` samples, where `scaled(i, j, w)` is `Σ_d w_d (x_id − x_jd)²` and is
/// asked for every pair `j < i` in that order.
fn gram(
    n: usize,
    hyper: &GpHyper,
    mut scaled: impl FnMut(usize, usize, &[f64]) -> f64,
) -> DMatrix<f64> {
    let w: Vec<f64> = hyper.lengthscales.iter().map(|l| 0.5 / (l * l)).collect();
    let mut k = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..i {
            let v = hyper.signal_variance * exp_of_negative(scaled(i, j, &w));
            k[(i, j)] = v;
            k[(j, i)] = v;
        }
        k[(i, i)] = hyper.signal_variance + hyper.noise_variance;
    }
    k
}

/// [`gram`] of the samples whose pairwise differences `sq` holds.
fn gram_of_pairs(sq: &SquaredDifferences, hyper: &GpHyper) -> DMatrix<f64> {
    let mut pairs = sq.pairs();
    gram(sq.n, hyper, |_, _, w| {
        pairs.next().map_or(0.0, |d2| crate::linalg::dot(w, d2))
    })
}

/// [`gram`] of standardized data, from its rows (no pairwise table: for a
/// matrix built once).
fn gram_of_rows(data: &Standardized, hyper: &GpHyper) -> DMatrix<f64> {
    gram(data.len(), hyper, |i, j, w| {
        scaled_distance(data.row(i), data.row(j), w)
    })
}

/// Exponents `s` beyond which `e^{−s}` rounds to 0 in f64: `e^{−746}` is
/// below 2⁻¹⁰⁷⁵, half the smallest subnormal.
const EXP_UNDERFLOW: f64 = 746.0;

/// `e^{−s}`, with 0 and no call to `exp` where the result underflows to 0:
/// libm's `exp` takes a slow path for those arguments (it sets `errno`), and
/// for most pairs of a prediction's input and the conditioning samples the
/// kernel is that far out in its tail. The values are `exp`'s own.
fn exp_of_negative(s: f64) -> f64 {
    if s > EXP_UNDERFLOW { 0.0 } else { (-s).exp() }
}

/// `Σ_d w_d (a_d − b_d)²`.
fn scaled_distance(a: &[f64], b: &[f64], w: &[f64]) -> f64 {
    let mut s = 0.0;
    for d in 0..a.len() {
        let e = a[d] - b[d];
        s += w[d] * e * e;
    }
    s
}

/// The log marginal likelihood of standardized data and its gradient with
/// respect to the log-parameters ([`GpHyper`]'s layout):
///
/// `log p(y) = −½ yᵀ α − Σ_i log L_ii − ½ n log 2π`, `K = L Lᵀ`, `α = K⁻¹ y`,
///
/// `∂ log p / ∂θ_j = ½ tr((α αᵀ − K⁻¹) ∂K/∂θ_j)`, where for `θ = ln ℓ_d`
/// `∂K_ik/∂θ = K_ik^f (x_id − x_kd)² / ℓ_d²` (the noise-free part), for
/// `θ = ln σ_f²` it is `K^f`, and for the noise `e^θ I`.
fn log_marginal_likelihood(
    data: &Standardized,
    sq: &SquaredDifferences,
    log_hyper: &[f64],
) -> Option<(f64, Vec<f64>)> {
    let hyper = GpHyper::from_log(log_hyper);
    let n = data.len();
    let d = data.dims;
    let k = gram_of_pairs(sq, &hyper);
    let chol = k.clone().cholesky()?;
    let y = DVector::from_column_slice(&data.targets);
    let alpha = chol.solve(&y);
    let log_det_half: f64 = chol.l_dirty().diagonal().iter().map(|v| v.ln()).sum();
    let lml = -0.5 * y.dot(&alpha) - log_det_half - 0.5 * n as f64 * std::f64::consts::TAU.ln();
    let k_inv = crate::linalg::spd_inverse(chol.l_dirty()).ok()?;
    let mut grad = vec![0.0; d + 2];
    let mut trace_signal = 0.0;
    let mut pairs = sq.pairs();
    for i in 0..n {
        for (j, d2) in (0..i).zip(&mut pairs) {
            // W = α αᵀ − K⁻¹, symmetric: each off-diagonal pair counts twice.
            let w = 2.0 * (alpha[i] * alpha[j] - k_inv[(i, j)]);
            let wk = w * k[(i, j)];
            for (g, e2) in grad.iter_mut().zip(d2) {
                *g += wk * e2;
            }
            trace_signal += wk;
        }
        let w = alpha[i] * alpha[i] - k_inv[(i, i)];
        trace_signal += w * hyper.signal_variance * (1.0 + GP_NOISE_FLOOR);
        grad[d + 1] += w;
    }
    for (g, l) in grad.iter_mut().zip(&hyper.lengthscales) {
        *g *= 0.5 / (l * l);
    }
    grad[d] = 0.5 * trace_signal;
    grad[d + 1] *= 0.5 * log_hyper[d + 1].exp();
    lml.is_finite().then_some((lml, grad))
}

/// A point `φ`, `−log p / n` there and its gradient.
type Evaluation = (Vec<f64>, f64, Vec<f64>);

/// `θ = L tanh(φ / L)` ([`LOG_LIMIT`]) and `dθ/dφ`.
fn bounded(phi: &[f64]) -> (Vec<f64>, Vec<f64>) {
    phi.iter()
        .map(|p| {
            let t = (p / LOG_LIMIT).tanh();
            (LOG_LIMIT * t, 1.0 - t * t)
        })
        .unzip()
}

/// The `φ` of a `θ` inside the bounds.
fn unbounded(theta: &[f64]) -> Vec<f64> {
    theta
        .iter()
        .map(|t| LOG_LIMIT * (t / LOG_LIMIT).clamp(-0.999, 0.999).atanh())
        .collect()
}

/// `−log p(y) / n` for argmin, as a function of the unbounded `φ`,
/// evaluated once per point for cost and gradient. Dividing by the sample
/// count keeps the first quasi-Newton step, `−∇`, of order one.
struct NegativeLml<'a> {
    data: &'a Standardized,
    sq: &'a SquaredDifferences,
    last: RefCell<Option<Evaluation>>,
}

impl NegativeLml<'_> {
    fn evaluate(&self, p: &[f64]) -> Result<(f64, Vec<f64>), argmin::core::Error> {
        if let Some((q, f, g)) = self.last.borrow().as_ref()
            && q.as_slice() == p
        {
            return Ok((*f, g.clone()));
        }
        let (theta, slope) = bounded(p);
        let (lml, grad) = log_marginal_likelihood(self.data, self.sq, &theta)
            .ok_or_else(|| argmin::core::Error::msg("the Gram matrix is not positive definite"))?;
        let n = self.data.len() as f64;
        let out = (
            -lml / n,
            grad.iter()
                .zip(&slope)
                .map(|(g, s)| -g * s / n)
                .collect::<Vec<f64>>(),
        );
        *self.last.borrow_mut() = Some((p.to_vec(), out.0, out.1.clone()));
        Ok(out)
    }
}

impl CostFunction for NegativeLml<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self.evaluate(p)?.0)
    }
}

impl Gradient for NegativeLml<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, p: &Self::Param) -> Result<Vec<f64>, argmin::core::Error> {
        Ok(self.evaluate(p)?.1)
    }
}

/// Why a hyper-parameter fit stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GpStop {
    /// The gradient's norm fell below its tolerance: converged.
    Gradient,
    /// An iteration changed the cost by less than its tolerance: converged.
    Cost,
    /// Every run hit [`GP_MAX_ITERATIONS`]: not converged.
    IterationCap,
    /// The line search failed, also after a restart: not converged.
    LineSearch,
    /// The hyper-parameters were given, not fitted.
    Given,
}

/// How a hyper-parameter fit ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpConvergence {
    /// The fit stopped by a tolerance ([`GpStop::Gradient`] or [`GpStop::Cost`]).
    pub converged: bool,
    /// L-BFGS iterations over all runs.
    pub iterations: u64,
    /// Runs after the first ([`GP_MAX_RESTARTS`] at most).
    pub restarts: usize,
    /// Why it stopped.
    pub stop: GpStop,
    /// Norm of the gradient of `−log p / n` (in the optimizer's unbounded
    /// parameters) where it stopped: below the gradient tolerance
    /// ([`GP_GRADIENT_TOLERANCE`]) for [`GpStop::Gradient`]; 0 if given.
    pub gradient_norm: f64,
    /// The line search's error when it failed, else null.
    pub error: Option<String>,
}

impl GpConvergence {
    /// Of hyper-parameters that were given.
    fn given() -> Self {
        Self {
            converged: true,
            iterations: 0,
            restarts: 0,
            stop: GpStop::Given,
            gradient_norm: 0.0,
            error: None,
        }
    }
}

/// The result of maximizing the marginal likelihood.
#[derive(Debug, Clone, PartialEq)]
struct Optimum {
    log_hyper: Vec<f64>,
    lml: f64,
    convergence: GpConvergence,
}

/// What one L-BFGS run ended with.
struct Run {
    /// The best point and its cost.
    best: Vec<f64>,
    cost: f64,
    iterations: u64,
    /// Why it stopped: `None` when by a tolerance.
    stop: Option<GpStop>,
    /// The line search's error, if it failed.
    error: Option<String>,
}

/// One L-BFGS run on `data` (pairwise differences `sq`) from `start`; an
/// error when the cost could not be evaluated on the way.
fn lbfgs_run(
    data: &Standardized,
    sq: &SquaredDifferences,
    start: Vec<f64>,
    max_iterations: u64,
) -> Result<Run, String> {
    let problem = NegativeLml {
        data,
        sq,
        last: RefCell::new(None),
    };
    let solver = LBFGS::new(MoreThuenteLineSearch::new(), LBFGS_MEMORY)
        .with_tolerance_grad(GP_GRADIENT_TOLERANCE)
        .and_then(|s| s.with_tolerance_cost(GP_COST_TOLERANCE))
        .map_err(|e| e.to_string())?;
    let result = Executor::new(problem, solver)
        .configure(|s| s.param(start.clone()).max_iters(max_iterations))
        .run()
        .map_err(|e| e.to_string())?;
    let state = result.state();
    let (stop, error) = match state.get_termination_reason() {
        Some(TerminationReason::SolverConverged) => (None, None),
        Some(TerminationReason::SolverExit(message)) => {
            (Some(GpStop::LineSearch), Some(message.clone()))
        }
        _ => (Some(GpStop::IterationCap), None),
    };
    Ok(Run {
        best: state.get_best_param().cloned().unwrap_or(start),
        cost: state.get_best_cost(),
        iterations: state.get_iter(),
        stop,
        error,
    })
}

/// [`maximize_within`] the report's limits, [`GP_MAX_ITERATIONS`] per run
/// and [`GP_MAX_RESTARTS`].
fn maximize(data: &Standardized, start: Vec<f64>) -> Option<Optimum> {
    maximize_within(data, start, GP_MAX_ITERATIONS, GP_MAX_RESTARTS)
}

/// Maximizes the log marginal likelihood of `data` from the log-parameters
/// `start` by L-BFGS with a Moré–Thuente line search: runs of at most
/// `max_iterations` iterations, each after the first (`max_restarts` at
/// most) from the best point of the one before, until one stops by a
/// tolerance. A fit whose last run hit the cap or whose
/// line search failed returns its best point with `converged: false` and
/// the reason; `None` only when the likelihood cannot be evaluated at the
/// start.
fn maximize_within(
    data: &Standardized,
    start: Vec<f64>,
    max_iterations: u64,
    max_restarts: usize,
) -> Option<Optimum> {
    let sq = SquaredDifferences::of(data);
    let problem = NegativeLml {
        data,
        sq: &sq,
        last: RefCell::new(None),
    };
    let n = data.len() as f64;
    let mut point = unbounded(&start);
    let mut cost = problem.evaluate(&point).ok()?.0;
    let mut iterations = 0;
    let mut restarts = 0;
    let (stop, error) = loop {
        let run = match lbfgs_run(data, &sq, point.clone(), max_iterations) {
            Ok(run) => run,
            // The cost failed to evaluate somewhere on the way: the best
            // point so far stands, reported as a failed search.
            Err(message) => break (GpStop::LineSearch, Some(message)),
        };
        iterations += run.iterations;
        let improved = run.cost < cost;
        // The run moved the cost by more than its tolerance.
        let progressed = cost - run.cost > GP_COST_TOLERANCE;
        if improved {
            point = run.best;
            cost = run.cost;
        }
        match run.stop {
            None => {
                let gradient = problem.evaluate(&point).ok()?.1;
                if crate::linalg::dot(&gradient, &gradient).sqrt() < GP_GRADIENT_TOLERANCE {
                    break (GpStop::Gradient, None);
                }
                // Stopped by the cost with the gradient above its
                // tolerance: the steps may have stalled on stale curvature
                // pairs, so a fresh run goes on while runs still make progress.
                if !progressed || restarts == max_restarts {
                    break (GpStop::Cost, None);
                }
                restarts += 1;
            }
            // A restart from the best point, unless the runs are used up or
            // a failed line search made no progress at all.
            Some(s) if restarts < max_restarts && (improved || s == GpStop::IterationCap) => {
                restarts += 1;
            }
            Some(s) => break (s, run.error),
        }
    };
    let gradient = problem.evaluate(&point).ok()?.1;
    Some(Optimum {
        log_hyper: bounded(&point).0,
        lml: -cost * n,
        convergence: GpConvergence {
            converged: matches!(stop, GpStop::Gradient | GpStop::Cost),
            iterations,
            restarts,
            stop,
            gradient_norm: crate::linalg::dot(&gradient, &gradient).sqrt(),
            error,
        },
    })
}

/// Gaussian-process regression with an ARD squared-exponential kernel,
/// `k(x, x') = σ_f² exp(−½ Σ_d (x_d − x'_d)² / ℓ_d²)`, and Gaussian noise σ_n².
///
/// Inputs are standardized per dimension and targets to zero mean and unit
/// variance with the training statistics. The posterior mean is
/// `m(x) = k(x, X_s) (K_ss + σ_n² I)⁻¹ y_s` on the conditioning subset `s`.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianProcess {
    /// Standardized conditioning inputs, row-major `m × d`.
    inputs: Vec<f64>,
    dims: usize,
    alpha: Vec<f64>,
    input_mean: Vec<f64>,
    input_scale: Vec<f64>,
    target_mean: f64,
    target_scale: f64,
    /// `0.5 / ℓ_d²`, for predictions.
    half_inverse_square: Vec<f64>,
    /// The hyper-parameters used.
    pub hyper: GpHyper,
    /// Log marginal likelihood of the standardized hyper-parameter subset.
    pub log_marginal_likelihood: f64,
    /// Samples the posterior is conditioned on.
    pub subset: usize,
    /// Samples the hyper-parameters were fitted on (0 if given).
    pub hyper_subset: usize,
    /// How the hyper-parameter fit ended.
    pub convergence: GpConvergence,
}

fn standardize(x: &DMatrix<f64>, y: &[f64]) -> Result<(Standardized, Scaling), ComparisonError> {
    let (n, dims) = x.shape();
    if n == 0 || y.len() != n {
        return Err(ComparisonError::Shape {
            inputs: n,
            targets: y.len(),
        });
    }
    if dims == 0 {
        return Err(ShapeError {
            what: "Gaussian-process input dimensions",
            expected: 1,
            found: 0,
        }
        .into());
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
    Ok((
        Standardized {
            inputs,
            targets,
            dims,
        },
        Scaling {
            input_mean,
            input_scale,
            target_mean: target_mean[0],
            target_scale: target_scale[0],
        },
    ))
}

struct Scaling {
    input_mean: Vec<f64>,
    input_scale: Vec<f64>,
    target_mean: f64,
    target_scale: f64,
}

impl GaussianProcess {
    /// Conditions the GP with hyper-parameters `hyper` (for standardized
    /// data) on inputs `x` (one row per sample) and targets `y`, using at
    /// most `subset` samples spaced evenly over the rows.
    pub fn fit(
        x: &DMatrix<f64>,
        y: &[f64],
        hyper: GpHyper,
        subset: usize,
    ) -> Result<Self, ComparisonError> {
        let (data, scaling) = standardize(x, y)?;
        if hyper.lengthscales.len() != data.dims {
            return Err(ShapeError {
                what: "Gaussian-process lengthscales (one per input dimension)",
                expected: data.dims,
                found: hyper.lengthscales.len(),
            }
            .into());
        }
        Self::condition(
            &data,
            scaling,
            hyper,
            subset,
            0,
            GpConvergence::given(),
            f64::NAN,
        )
    }

    fn condition(
        data: &Standardized,
        scaling: Scaling,
        hyper: GpHyper,
        subset: usize,
        hyper_subset: usize,
        convergence: GpConvergence,
        lml: f64,
    ) -> Result<Self, ComparisonError> {
        let cond = data.subset(&evenly_spaced(data.len(), subset));
        let chol =
            gram_of_rows(&cond, &hyper)
                .cholesky()
                .ok_or(ComparisonError::NotPositiveDefinite {
                    noise_variance: hyper.noise_variance,
                })?;
        let alpha = chol
            .solve(&DVector::from_column_slice(&cond.targets))
            .iter()
            .copied()
            .collect();
        Ok(Self {
            subset: cond.len(),
            inputs: cond.inputs,
            dims: cond.dims,
            alpha,
            input_mean: scaling.input_mean,
            input_scale: scaling.input_scale,
            target_mean: scaling.target_mean,
            target_scale: scaling.target_scale,
            half_inverse_square: hyper.lengthscales.iter().map(|l| 0.5 / (l * l)).collect(),
            hyper,
            log_marginal_likelihood: lml,
            hyper_subset,
            convergence,
        })
    }

    /// The GP whose hyper-parameters maximize the log marginal likelihood of
    /// (an evenly spaced subset of at most [`GP_HYPER_SUBSET`] of) the
    /// training data, conditioned on at most [`GP_SUBSET`] samples.
    pub fn fit_by_marginal_likelihood(
        x: &DMatrix<f64>,
        y: &[f64],
    ) -> Result<Self, ComparisonError> {
        Self::fit_with_subsets(x, y, GP_SUBSET, GP_HYPER_SUBSET)
    }

    /// [`Self::fit_by_marginal_likelihood`] with other subset sizes.
    pub fn fit_with_subsets(
        x: &DMatrix<f64>,
        y: &[f64],
        subset: usize,
        hyper_subset: usize,
    ) -> Result<Self, ComparisonError> {
        let (data, scaling) = standardize(x, y)?;
        let cond_idx = evenly_spaced(data.len(), subset);
        let cond = data.subset(&cond_idx);
        let fit_data = cond.subset(&evenly_spaced(cond.len(), hyper_subset));
        let mut start = vec![START_LOG_LENGTHSCALE; data.dims];
        start.push(0.0);
        start.push(START_LOG_NOISE);
        let best = maximize(&fit_data, start).ok_or(ComparisonError::NotPositiveDefinite {
            noise_variance: START_LOG_NOISE.exp(),
        })?;
        Self::condition(
            &cond,
            scaling,
            GpHyper::from_log(&best.log_hyper),
            usize::MAX,
            fit_data.len(),
            best.convergence,
            best.lml,
        )
    }

    /// The effective degrees of freedom of the posterior mean on its `m`
    /// conditioning samples: the trace of the hat matrix
    /// `S = K_f (K_f + σ_n² I)⁻¹` that maps their targets to the fitted
    /// values, with `K_f` the noise-free Gram matrix. It is `m` when the
    /// noise vanishes (the GP interpolates) and falls towards 0 as the
    /// noise dominates. `tr S = tr((K_f + σ_n² I)⁻¹ K_f)`, by one Cholesky
    /// factorization and a solve with `K_f` as right-hand side.
    pub fn effective_dof(&self) -> Result<f64, ComparisonError> {
        let m = self.subset;
        let cond = Standardized {
            inputs: self.inputs.clone(),
            targets: vec![0.0; m],
            dims: self.dims,
        };
        let k = gram_of_rows(&cond, &self.hyper);
        let mut noise_free = k.clone();
        for i in 0..m {
            noise_free[(i, i)] -= self.hyper.noise_variance;
        }
        let chol = k.cholesky().ok_or(ComparisonError::NotPositiveDefinite {
            noise_variance: self.hyper.noise_variance,
        })?;
        Ok(chol.solve(&noise_free).trace())
    }

    /// Per input, the typical spacing of the conditioning samples along it,
    /// in the standardized units of the lengthscales: the median over the
    /// samples of the distance to the nearest other sample along that input
    /// alone. A lengthscale well below it makes the kernel between almost
    /// every two samples vanish, whatever the other inputs: the GP then
    /// treats each sample as unrelated to the rest.
    pub fn input_spacing(&self) -> Vec<f64> {
        (0..self.dims)
            .map(|d| {
                let mut x: Vec<f64> = self
                    .inputs
                    .iter()
                    .skip(d)
                    .step_by(self.dims)
                    .copied()
                    .collect();
                x.sort_by(f64::total_cmp);
                let mut gaps: Vec<f64> = (0..x.len())
                    .filter_map(|i| {
                        let before = i.checked_sub(1).map(|h| x[i] - x[h]);
                        let after = x.get(i + 1).map(|b| b - x[i]);
                        match (before, after) {
                            (Some(a), Some(b)) => Some(a.min(b)),
                            (a, b) => a.or(b),
                        }
                    })
                    .collect();
                crate::stats::median(&mut gaps)
            })
            .collect()
    }

    /// Standard deviation of the training targets (the unit of the
    /// standardized targets the hyper-parameters refer to).
    pub fn target_scale(&self) -> f64 {
        self.target_scale
    }

    /// Posterior mean at `x` (raw input, one value per dimension).
    pub fn predict(&self, x: &[f64]) -> f64 {
        let z: Vec<f64> = (0..self.dims)
            .map(|c| (x[c] - self.input_mean[c]) / self.input_scale[c])
            .collect();
        let mean: f64 = self
            .inputs
            .chunks_exact(self.dims)
            .zip(&self.alpha)
            .map(|(xi, a)| a * exp_of_negative(scaled_distance(xi, &z, &self.half_inverse_square)))
            .sum();
        self.target_mean + self.target_scale * self.hyper.signal_variance * mean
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

/// The GP's input for sample `k`: `[q1, q2, q3, q̇1, q̇2, q̇3, q̈1, q̈2, q̈3]`.
pub(super) fn gp_input(data: &SpinbotData, k: usize) -> [f64; 9] {
    let (q, qd, qdd) = sample(data, k);
    [
        q[0], q[1], q[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::relative_eq;

    fn toy(n: usize) -> Standardized {
        let inputs: Vec<f64> = (0..n * 2)
            .map(|i| ((i * 7 % 13) as f64 * 0.37).sin())
            .collect();
        let targets = (0..n)
            .map(|i| (3.0 * inputs[2 * i]).cos() + 0.1 * inputs[2 * i + 1])
            .collect();
        Standardized {
            inputs,
            targets,
            dims: 2,
        }
    }

    #[test]
    fn gradient_matches_central_differences() {
        let data = toy(30);
        let p = vec![-0.3, 0.8, 0.2, -3.0];
        let sq = SquaredDifferences::of(&data);
        let (_, grad) = log_marginal_likelihood(&data, &sq, &p).unwrap();
        for j in 0..p.len() {
            let h = 1e-5;
            let mut up = p.clone();
            up[j] += h;
            let mut down = p.clone();
            down[j] -= h;
            let fd = (log_marginal_likelihood(&data, &sq, &up).unwrap().0
                - log_marginal_likelihood(&data, &sq, &down).unwrap().0)
                / (2.0 * h);
            assert!(
                relative_eq!(fd, grad[j], epsilon = 1e-5, max_relative = 1e-5),
                "θ_{j}: analytic {} vs {fd}",
                grad[j]
            );
        }
    }

    /// The optimizer's start on the two-input toy data and its log marginal
    /// likelihood.
    fn toy_start(data: &Standardized) -> (Vec<f64>, f64) {
        let start = vec![
            START_LOG_LENGTHSCALE,
            START_LOG_LENGTHSCALE,
            0.0,
            START_LOG_NOISE,
        ];
        let before = log_marginal_likelihood(data, &SquaredDifferences::of(data), &start)
            .unwrap()
            .0;
        (start, before)
    }

    #[test]
    fn optimizer_raises_the_likelihood_and_finds_the_irrelevant_input() {
        let data = toy(60);
        let (start, before) = toy_start(&data);
        let best = maximize(&data, start).unwrap();
        assert!(best.lml > before + 1.0, "{} vs {before}", best.lml);
        let c = &best.convergence;
        assert!(c.converged, "{c:?}");
        assert!(c.iterations <= (1 + GP_MAX_RESTARTS as u64) * GP_MAX_ITERATIONS);
        // The target varies fast along input 0 and barely along input 1.
        let h = GpHyper::from_log(&best.log_hyper);
        assert!(h.lengthscales[1] > 2.0 * h.lengthscales[0], "{h:?}");
    }

    #[test]
    fn a_fit_stopped_by_its_cap_says_so_and_keeps_its_best_point() {
        let data = toy(60);
        let (start, before) = toy_start(&data);
        let capped = maximize_within(&data, start.clone(), 2, 1).unwrap();
        let c = &capped.convergence;
        assert!(!c.converged, "{c:?}");
        assert_eq!(
            (c.stop, c.iterations, c.restarts),
            (GpStop::IterationCap, 4, 1)
        );
        assert!(c.gradient_norm > GP_GRADIENT_TOLERANCE);
        assert!(capped.lml > before, "the best point, not the start");
        assert_ne!(capped.log_hyper, start);
        // Within the report's limits the same fit converges, higher still.
        let full = maximize(&data, start).unwrap();
        assert!(full.convergence.converged, "{:?}", full.convergence);
        assert!(full.lml >= capped.lml);
    }

    /// A GP of 30 distinct samples with given hyper-parameters, conditioned on all of them.
    fn toy_gp(noise_variance: f64, lengthscale: f64) -> GaussianProcess {
        let x = DMatrix::from_fn(
            30,
            2,
            |i, c| if c == 0 { i as f64 } else { (i as f64).sin() },
        );
        let y: Vec<f64> = (0..30).map(|i| (0.3 * i as f64).cos()).collect();
        let hyper = GpHyper {
            lengthscales: vec![lengthscale, 2.0 * lengthscale],
            signal_variance: 1.5,
            noise_variance,
        };
        GaussianProcess::fit(&x, &y, hyper, 30).unwrap()
    }

    #[test]
    fn effective_dof_is_the_sum_of_the_shrunk_eigenvalues() {
        // tr K_f (K_f + σ² I)⁻¹ = Σ λ_i / (λ_i + σ²) over K_f's eigenvalues.
        for noise in [1e-3, 0.1, 10.0] {
            let gp = toy_gp(noise, 0.7);
            let cond = Standardized {
                inputs: gp.inputs.clone(),
                targets: vec![0.0; gp.subset],
                dims: gp.dims,
            };
            let mut k = gram_of_rows(&cond, &gp.hyper);
            for i in 0..gp.subset {
                k[(i, i)] -= noise;
            }
            let expected: f64 = k
                .symmetric_eigenvalues()
                .iter()
                .map(|l| l / (l + noise))
                .sum();
            let dof = gp.effective_dof().unwrap();
            assert!(
                relative_eq!(dof, expected, max_relative = 1e-9),
                "{dof} vs {expected}"
            );
        }
        // It falls with the noise.
        let dof = |noise| toy_gp(noise, 0.7).effective_dof().unwrap();
        assert!(dof(1e-3) > dof(0.1) && dof(0.1) > dof(10.0) && dof(10.0) > 0.0);
        // With lengthscales far below the samples' spacing K_f is σ_f² I:
        // every sample is fitted by itself, 30 σ_f² / (σ_f² + σ_n²) in all,
        // which is nearly the sample count when the noise vanishes.
        for noise in [1e-9, 0.5] {
            let white = toy_gp(noise, 1e-4).effective_dof().unwrap();
            let expected = 30.0 * 1.5 / (1.5 + noise);
            assert!(
                relative_eq!(white, expected, max_relative = 1e-9),
                "{white} vs {expected}"
            );
        }
    }

    #[test]
    fn the_spacing_of_evenly_spaced_inputs_is_one_step_in_standard_deviations() {
        // x = 0, 1, …, 9 has population standard deviation √8.25; the second
        // input repeats each value twice, so its nearest neighbour is at 0.
        let x = DMatrix::from_fn(10, 2, |i, c| if c == 0 { i as f64 } else { (i / 2) as f64 });
        let y: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let hyper = GpHyper {
            lengthscales: vec![1.0, 1.0],
            signal_variance: 1.0,
            noise_variance: 0.1,
        };
        let gp = GaussianProcess::fit(&x, &y, hyper, 10).unwrap();
        let s = gp.input_spacing();
        assert!(
            relative_eq!(s[0], 1.0 / 8.25_f64.sqrt(), max_relative = 1e-12),
            "{s:?}"
        );
        assert_eq!(s[1], 0.0);
    }

    #[test]
    fn the_kernel_s_exponential_is_exp_s_own_value_on_both_sides_of_the_cutoff() {
        let mut s = 0.0;
        while s < 2.0 * EXP_UNDERFLOW {
            assert_eq!(
                exp_of_negative(s).to_bits(),
                (-s).exp().to_bits(),
                "s = {s}"
            );
            s += 0.173;
        }
        for s in [
            745.0,
            745.1,
            745.2,
            745.9,
            EXP_UNDERFLOW,
            746.1,
            f64::INFINITY,
        ] {
            assert_eq!(
                exp_of_negative(s).to_bits(),
                (-s).exp().to_bits(),
                "s = {s}"
            );
        }
        assert!(exp_of_negative(f64::NAN).is_nan());
    }

    #[test]
    fn evenly_spaced_subsets_are_distinct_and_cover_the_range() {
        assert_eq!(evenly_spaced(5, 10), vec![0, 1, 2, 3, 4]);
        let s = evenly_spaced(1000, 7);
        assert_eq!(s.len(), 7);
        assert!(s.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(s[0], 0);
        assert!(s[6] + 1000 / 7 >= 999);
    }
}
