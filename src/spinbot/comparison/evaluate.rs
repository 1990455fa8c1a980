//! The comparison's evaluation: every inverse model scored by
//! cross-validation on both fold kinds, the winners per joint, the
//! constrained fit, the Gaussian processes' choice and the size of their
//! approximation, and the forward model's scores with its held-out
//! predictions.

use super::*;

/// One row of the comparison table, an entry of `spinbot.models`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelScore {
    /// Which model.
    pub model: InverseModel,
    /// Its name ([`InverseModel::name`]).
    pub name: &'static str,
    /// Number of parameters (GP: hyper-parameters per joint).
    pub parameters: usize,
    /// Per joint, the effective degrees of freedom of the fit on all
    /// samples ([`FittedInverse::effective_dof`]).
    pub effective_dof: [f64; 3],
    /// Cross-validated RMSE per joint, [N, N m, N].
    pub cv_rmse: [f64; 3],
    /// `cv_rmse` divided by the standard deviation of each u_j (dimensionless).
    pub cv_nrmse: [f64; 3],
    /// Cross-validated R² per joint.
    pub cv_r2: [f64; 3],
    /// Cross-validated RMSE per joint on random folds ([`random_folds`]).
    pub cv_rmse_random: [f64; 3],
    /// `cv_rmse_random` divided by the standard deviation of each u_j.
    pub cv_nrmse_random: [f64; 3],
    /// Cross-validated R² per joint on random folds.
    pub cv_r2_random: [f64; 3],
    /// RMSE per joint of the fit on all samples, evaluated on them.
    pub train_rmse: [f64; 3],
    /// Folds whose training fit was rank deficient (0 for the GP).
    pub rank_deficient_folds: usize,
    /// Some fold's training fit was rank deficient.
    pub rank_deficient: bool,
    /// Exactly one fold's training fit was rank deficient.
    pub rank_deficient_in_one_fold: bool,
    /// The first rank-deficient fold, counted from 1 (null if none).
    pub first_rank_deficient_fold: Option<usize>,
    /// The time its held-out block starts and ends, s (null if none).
    pub first_rank_deficient_seconds: Option<[f64; 2]>,
    /// Per joint, `q̇_j` keeps one sign over that fold's training samples, so
    /// its Coulomb feature is a constant column (false if no fold is deficient).
    pub one_sign_joints: [bool; 3],
    /// `one_sign_joints` on some joint.
    pub one_sign_somewhere: bool,
}

/// Hyper-parameters the Gaussian processes chose on all samples, and their approximation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpChoice {
    /// Per joint, the plain GP's nine lengthscales (standard deviations of each input).
    pub lengthscales: [Vec<f64>; 3],
    /// Per joint, the plain GP's noise ratio σ_n²/σ_f².
    pub noise_ratio: [f64; 3],
    /// Per joint, the lengthscales of the semi-parametric model's residual GP.
    pub residual_lengthscales: [Vec<f64>; 3],
    /// Per joint, the residual GP's noise ratio σ_n²/σ_f².
    pub residual_noise_ratio: [f64; 3],
    /// Per joint, the residual GP's signal standard deviation σ_f, in the
    /// units of u_j: how large a systematic residual it found.
    pub residual_signal_std: [f64; 3],
    /// Largest number of L-BFGS iterations any fit may take, over all its
    /// runs ([`GP_MAX_ITERATIONS`] per run, [`GP_MAX_RESTARTS`] restarts).
    pub max_iterations: u64,
    /// L-BFGS iterations per run ([`GP_MAX_ITERATIONS`]).
    pub iterations_per_run: u64,
    /// Restarts a fit may take ([`GP_MAX_RESTARTS`]).
    pub max_restarts: usize,
    /// Every hyper-parameter fit of both Gaussian-process models: on all
    /// samples and in every training fold of both fold kinds, per joint.
    pub fits: Vec<GpFit>,
    /// Number of `fits`.
    pub fit_count: usize,
    /// Fits that did not converge.
    pub unconverged: usize,
    /// Every fit converged.
    pub all_converged: bool,
    /// The first fit that did not converge, if any.
    pub first_unconverged: Option<GpFit>,
    /// Most restarts any fit took.
    pub most_restarts: usize,
    /// Some fit needed a restart.
    pub restarted: bool,
    /// The gradient tolerance of a fit ([`GP_GRADIENT_TOLERANCE`]).
    pub gradient_tolerance: f64,
    /// The cost tolerance of a fit ([`GP_COST_TOLERANCE`]), nats per sample.
    pub cost_tolerance: f64,
    /// Fits that stopped by the gradient tolerance.
    pub by_gradient: usize,
    /// Fits that stopped by the cost tolerance.
    pub by_cost: usize,
    /// The largest gradient norm where a fit stopped.
    pub worst_gradient_norm: f64,
    /// Per joint, the plain GP's effective degrees of freedom on all samples
    /// (the trace of its hat matrix), against [`GpChoice::posterior_samples`].
    pub effective_dof: [f64; 3],
    /// Per joint, the residual GP's effective degrees of freedom.
    pub residual_effective_dof: [f64; 3],
    /// Per joint, the residual GP's effective degrees of freedom are at
    /// least [`INTERPOLATING_DOF_FRACTION`] of its conditioning samples: it
    /// passes through its training targets, noise included.
    pub residual_interpolates: [bool; 3],
    /// `residual_interpolates` on some joint.
    pub residual_interpolates_somewhere: bool,
    /// Per input, the typical spacing of the conditioning samples along it,
    /// standardized units ([`GaussianProcess::input_spacing`]).
    pub input_spacing: Vec<f64>,
    /// The plain GP's lengthscales per joint: the shortest of them.
    pub shortest: ShortestLengthscales,
    /// The same for the residual GP.
    pub residual_shortest: ShortestLengthscales,
    /// Where every fit starts: the lengthscale, in standard deviations of
    /// the standardized inputs, and the noise variance over the signal's.
    pub start_lengthscale: f64,
    pub start_noise_ratio: f64,
    /// The bound `L` of the log-hyper-parameters, `ϑ = L tanh(φ / L)`.
    pub log_limit: f64,
    /// Most L-BFGS iterations any fit took (over all its runs).
    pub iterations: u64,
    /// Samples the posterior is conditioned on at most ([`GP_SUBSET`]).
    pub subset: usize,
    /// Samples the hyper-parameters are fitted on at most ([`GP_HYPER_SUBSET`]).
    pub hyper_subset: usize,
    /// Noise-variance floor ([`GP_NOISE_FLOOR`]), standardized units.
    pub noise_floor: f64,
    /// Whether every fit of this data set is exact (all training samples
    /// used for both the hyper-parameters and the posterior).
    pub exact: bool,
    /// Per joint, RMS change of the semi-parametric model's predictions at
    /// all samples when the conditioning subset is halved, divided by the
    /// standard deviation of u_j (null when the fit is exact).
    pub halving_change: Option<[f64; 3]>,
    /// Samples the Gaussian processes were fitted to.
    pub samples: usize,
    /// Samples the hyper-parameters are fitted on: `hyper_subset`, or all
    /// samples when there are fewer.
    pub hyper_samples: usize,
    /// Samples the posterior is conditioned on: `subset`, or all samples
    /// when there are fewer.
    pub posterior_samples: usize,
    /// The posterior is conditioned on a subset that leaves samples out
    /// (and `halving_change` is measured).
    pub posterior_is_subset: bool,
    /// The largest `halving_change` over the joints, in percent (null when
    /// the posterior uses every sample).
    pub halving_worst_percent: Option<f64>,
    /// Halving the subset moves no joint's predictions by as much as
    /// [`HALVING_NEGLIGIBLE`] of its signal's spread (false when not measured).
    pub halving_is_negligible: bool,
}

/// One hyper-parameter fit of a Gaussian process and how it ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpFit {
    /// The GP model it belongs to.
    pub model: InverseModel,
    /// Its name.
    pub name: &'static str,
    /// The joint, 1 to 3.
    pub joint: usize,
    /// The fold kind whose training fold it was fitted on; null for the fit
    /// on all samples.
    pub folds: Option<FoldKind>,
    /// The held-out fold, 1 to [`FOLDS`]; null for the fit on all samples.
    pub fold: Option<usize>,
    /// Its convergence (`converged`, `iterations`, `restarts`, `stop`, `error`).
    #[serde(flatten)]
    pub convergence: GpConvergence,
    /// It stopped at the iteration cap (not converged).
    pub by_iteration_cap: bool,
    /// Its line search failed (not converged).
    pub by_line_search: bool,
}

impl GpFit {
    fn new(
        model: InverseModel,
        joint: usize,
        folds: Option<(FoldKind, usize)>,
        convergence: &GpConvergence,
    ) -> Self {
        Self {
            model,
            name: model.name(),
            joint: joint + 1,
            folds: folds.map(|f| f.0),
            fold: folds.map(|f| f.1 + 1),
            convergence: convergence.clone(),
            by_iteration_cap: convergence.stop == GpStop::IterationCap,
            by_line_search: convergence.stop == GpStop::LineSearch,
        }
    }
}

/// A GP interpolates its training targets when its effective degrees of
/// freedom are at least this fraction of its conditioning samples: nine
/// tenths of the targets are then reproduced rather than smoothed.
pub const INTERPOLATING_DOF_FRACTION: f64 = 0.9;

/// A lengthscale counts as fitting noise when it is below this fraction of
/// the typical spacing of the samples along its input
/// ([`GaussianProcess::input_spacing`]): at `ℓ = s` the kernel between
/// nearest neighbours along that input alone is already at most `e^{−1/2}`,
/// and it falls as `exp(−s²/2ℓ²)` below (`e^{−18}` at `ℓ = s/6`), so most
/// pairs of samples are unrelated and the GP fits each target by itself.
pub const NOISE_LENGTHSCALE_FRACTION: f64 = 1.0;

/// Per joint, a GP's shortest lengthscale, its input, and whether it is
/// below the samples' spacing along that input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShortestLengthscales {
    /// Per joint, the index (0 to 8) of the input with the shortest lengthscale.
    pub input: [usize; 3],
    /// Per joint, that lengthscale, standardized units.
    pub lengthscale: [f64; 3],
    /// Per joint, the spacing of the samples along that input.
    pub spacing: [f64; 3],
    /// Per joint, spacing over lengthscale.
    pub spacing_ratio: [f64; 3],
    /// Per joint, the lengthscale is below [`NOISE_LENGTHSCALE_FRACTION`]
    /// times the spacing: the GP fits noise along that input.
    pub fits_noise: [bool; 3],
    /// `fits_noise` on some joint.
    pub fits_noise_somewhere: bool,
    /// `fits_noise` on every joint.
    pub fits_noise_everywhere: bool,
}

impl ShortestLengthscales {
    /// Of the three GPs `gps`, against the spacing `spacing` of their inputs.
    pub fn of(gps: &[GaussianProcess; 3], spacing: &[f64]) -> Self {
        let input: [usize; 3] = std::array::from_fn(|j| {
            let l = &gps[j].hyper.lengthscales;
            (0..l.len())
                .min_by(|&a, &b| l[a].total_cmp(&l[b]))
                .unwrap_or(0)
        });
        let lengthscale: [f64; 3] = std::array::from_fn(|j| gps[j].hyper.lengthscales[input[j]]);
        let at: [f64; 3] = std::array::from_fn(|j| spacing[input[j]]);
        let fits_noise: [bool; 3] =
            std::array::from_fn(|j| lengthscale[j] < NOISE_LENGTHSCALE_FRACTION * at[j]);
        Self {
            input,
            lengthscale,
            spacing: at,
            spacing_ratio: std::array::from_fn(|j| at[j] / lengthscale[j]),
            fits_noise,
            fits_noise_somewhere: fits_noise.iter().any(|&b| b),
            fits_noise_everywhere: fits_noise.iter().all(|&b| b),
        }
    }
}

/// Longest gap, in samples, between a held-out block and the training set:
/// one block's length ([`contiguous_folds`]), so that at least `k − 3`
/// blocks are left to train on whatever the residuals' correlation.
fn max_gap(n: usize) -> usize {
    n / FOLDS
}

/// The gap of the h-block cross-validation, from the correlation of the
/// friction model's residuals (its fit on all samples), under
/// `spinbot.comparison.gap`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CvGap {
    /// Per joint, the first lag at which the residual's autocorrelation
    /// falls inside the white-noise band `±2/√n`: its correlation time in samples.
    pub lags: [usize; 3],
    /// Per joint, the residual's autocorrelation at lag 1.
    pub lag_one: [f64; 3],
    /// The band `2/√n`.
    pub band: f64,
    /// The gap: the longest of `lags`, at most [`max_gap`].
    pub samples: usize,
    /// The gap in seconds.
    pub seconds: f64,
    /// The correlation time was longer than the largest gap allowed.
    pub capped: bool,
    /// The gap is a single sample.
    pub single_sample: bool,
}

impl CvGap {
    /// The gap for `data`, from its friction model's residuals.
    fn of(data: &SpinbotData) -> Result<Self, ComparisonError> {
        let n = data.len();
        let all: Vec<usize> = (0..n).collect();
        let fit = fit_inverse(InverseModel::Friction, data, &all)?;
        let band = 2.0 / (n as f64).sqrt();
        let residual = |j: usize| -> Vec<f64> {
            all.iter()
                .map(|&k| {
                    let (q, qd, qdd) = sample(data, k);
                    data.u()[j][k] - fit.predict(q, qd, qdd)[j]
                })
                .collect()
        };
        let residuals: [Vec<f64>; 3] = std::array::from_fn(residual);
        let longest = max_gap(n).max(1);
        let lags: [usize; 3] = std::array::from_fn(|j| {
            (1..=longest + 1)
                .find(|&k| stats::autocorrelation(&residuals[j], k).abs() < band)
                .unwrap_or(longest + 1)
        });
        let wanted = lags.iter().copied().max().unwrap_or(1);
        let samples = wanted.min(longest);
        Ok(Self {
            lags,
            lag_one: std::array::from_fn(|j| stats::lag_one_autocorrelation(&residuals[j])),
            band,
            samples,
            seconds: samples as f64 * crate::spinbot::data::SAMPLE_PERIOD,
            capped: wanted > longest,
            single_sample: samples == 1,
        })
    }
}

/// Summary of the comparison, under `spinbot.comparison`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonSummary {
    /// Number of folds k (blocks and random alike).
    pub folds: usize,
    /// Seed of the random folds' shuffle.
    pub random_fold_seed: u32,
    /// Samples per fold (the shortest fold).
    pub fold_samples: usize,
    /// Duration of the shortest fold, s.
    pub fold_seconds: f64,
    /// Per joint, the index into `models` of the lowest CV RMSE.
    pub best: [usize; 3],
    /// Per joint, the name of that model.
    pub best_name: [&'static str; 3],
    /// Per joint, the homework model's CV RMSE divided by the best one's.
    pub improvement_factor: [f64; 3],
    /// Per joint, the index into `models` of the lowest random-fold CV RMSE.
    pub best_random: [usize; 3],
    /// The constrained fit on all samples.
    pub consistent: ConsistentFit,
    /// The GP's hyper-parameters on all samples.
    pub gp: GpChoice,
    /// Per joint, the best model's CV RMSE.
    pub best_cv_rmse: [f64; 3],
    /// Per joint, the homework model has the lowest CV RMSE.
    pub homework_is_best: [bool; 3],
    /// Per joint, the homework model's CV RMSE is within [`TIE_TOLERANCE`]
    /// of the best one's.
    pub homework_ties_best: [bool; 3],
    /// Per joint, the index into `models` of the second-lowest CV RMSE.
    pub runner_up: [usize; 3],
    /// Per joint, the name of that model.
    pub runner_up_name: [&'static str; 3],
    /// Per joint, its CV RMSE.
    pub runner_up_cv_rmse: [f64; 3],
    /// Per joint, the runner-up's CV RMSE is within [`TIE_TOLERANCE`] of the best one's.
    pub runner_up_ties: [bool; 3],
    /// Per joint, how much the constraints change the homework model's CV
    /// RMSE, `100 (consistent / homework − 1)`, in percent.
    pub consistent_rmse_change_percent: [f64; 3],
    /// Per joint, the constraints raise the CV RMSE by at least
    /// [`RISE_PERCENT`] percent.
    pub consistent_raises_rmse: [bool; 3],
    /// Per joint, the Gaussian process's CV RMSE is below every parametric model's.
    pub gp_beats_physical: [bool; 3],
    /// `gp_beats_physical` on some joint.
    pub gp_beats_physical_somewhere: bool,
    /// On some joint the Gaussian process's training RMSE is below
    /// [`OVERFIT_FRACTION`] of its CV RMSE.
    pub gp_overfits: bool,
    /// The largest ratio of blocked to random-fold CV RMSE over the joints
    /// and the Gaussian processes.
    pub flexible_fold_ratio: f64,
    /// The same over the parametric models.
    pub parametric_fold_ratio: f64,
    /// `flexible_fold_ratio` exceeds `parametric_fold_ratio` by more than
    /// [`TIE_TOLERANCE`]: random folds flatter the flexible models most.
    pub flexible_flattered_most: bool,
    /// The semi-parametric model against the parametric ones.
    pub semi_parametric: SemiParametricFacts,
    /// The gap between held-out blocks and their training samples.
    pub gap: CvGap,
    /// The log's duration, s.
    pub duration: f64,
    /// Per joint, the fraction of held-out block samples whose `q_j` lies
    /// outside the range of `q_j` over their training samples: how much
    /// of a held-out block asks for extrapolation in the joint's position.
    pub outside_training_range: [f64; 3],
    /// The largest of `outside_training_range`, in percent.
    pub outside_training_range_worst_percent: f64,
    /// The residual floor the input noise predicts, beside the friction
    /// model's residuals.
    pub floor: ResidualFloor,
}

/// The forward model's scores, under `spinbot.forward`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForwardModel {
    /// [`FORWARD_NAMES`].
    pub names: [&'static str; 3],
    /// The fit on all samples.
    pub fit: ForwardFit,
    /// The data's ground truth `[1/(m1 + m2), g, 1/m2]`, null for the course's file.
    pub truth_psi: Option<[f64; 3]>,
    /// Relative errors of the recovered `[m1, m2, g]`; null without truth.
    pub truth_relative_error: Option<[f64; 3]>,
    /// Cross-validated RMSE of q̈ per joint, [m/s², rad/s², m/s²].
    pub cv_rmse: [f64; 3],
    /// Cross-validated R² of q̈ per joint.
    pub cv_r2: [f64; 3],
    /// R² per joint of the fit on all samples.
    pub train_r2: [f64; 3],
    /// Per joint, the cross-validated R² reaches
    /// [`crate::spinbot::learning::R2_ACCEPTABLE`] (false for NaN).
    pub predicts_well: [bool; 3],
    /// `predicts_well` on every joint.
    pub predicts_every_joint_well: bool,
    /// `predicts_well` on no joint.
    pub predicts_no_joint_well: bool,
    /// The recovered m1, m2 and g are all positive.
    pub constants_plausible: bool,
    /// The data state their true constants (`truth_relative_error` is set).
    pub truth_known: bool,
    /// The largest magnitude of `truth_relative_error`, in percent; null without truth.
    pub truth_worst_error_percent: Option<f64>,
    /// The worst relative error is within
    /// [`crate::spinbot::learning::G_RELATIVE_TOLERANCE`] (false without truth).
    pub recovers_truth: bool,
    /// Per joint, the accelerations predicted by the fits on the other
    /// folds, at every sample, for the figures (not serialized).
    #[serde(skip)]
    pub held_out: [Vec<f64>; 3],
}

/// The inverse models' part of the chapter "Beyond the homework: better
/// models of the Spinbot". The stage stores `models` under `spinbot.models`
/// and `comparison` under `spinbot.comparison`; the forward model
/// ([`forward_model`]) is computed on its own, so that data it cannot use
/// (q3 = 0) leave this part standing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonResults {
    /// One entry per [`InverseModel::ALL`], the homework's first.
    pub models: Vec<ModelScore>,
    /// Folds, winners, the constrained fit and the GP's choice.
    pub comparison: ComparisonSummary,
}

/// Two CV errors within this relative distance count as a tie: with 100
/// correlated samples, a few percent is within the scatter of the estimate.
pub const TIE_TOLERANCE: f64 = 0.05;

/// One model's scores: its cross-validations on both fold kinds and its
/// fit on all samples.
struct Scored {
    blocks: CrossValidation,
    random: CrossValidation,
    fit: FittedInverse,
}

fn score(model: InverseModel, data: &SpinbotData, gap: usize) -> Result<Scored, ComparisonError> {
    let all: Vec<usize> = (0..data.len()).collect();
    Ok(Scored {
        blocks: cross_validate_with_gap(model, data, FoldKind::Blocks, FOLDS, gap)?,
        random: cross_validate_on(model, data, FoldKind::Random, FOLDS)?,
        fit: fit_inverse(model, data, &all)?,
    })
}

/// [`score`] but for the random folds, which are left equal to the blocked
/// ones for the caller to replace: a Gaussian process's random folds cost as
/// much as the rest, so they run as a task of their own.
fn score_without_random_folds(
    model: InverseModel,
    data: &SpinbotData,
    gap: usize,
) -> Result<Scored, ComparisonError> {
    let all: Vec<usize> = (0..data.len()).collect();
    let fit = fit_inverse(model, data, &all)?;
    let blocks = cross_validate_with_gap(model, data, FoldKind::Blocks, FOLDS, gap)?;
    Ok(Scored {
        random: blocks.clone(),
        blocks,
        fit,
    })
}

/// Compares the inverse models on `data` (the forward model is [`forward_model`]).
///
/// The models are independent, so each is scored in a task of its own
/// ([`crate::parallel`]); the Gaussian processes, which cost the most, split
/// their work per fold kind.
pub fn evaluate(data: &SpinbotData) -> Result<ComparisonResults, ComparisonError> {
    data.check_magnitudes().map_err(ComparisonError::TooLarge)?;
    let n = data.len();
    let all: Vec<usize> = (0..n).collect();
    let folds = contiguous_folds(n, FOLDS)?;
    let u_spread = spread(data.u());
    if let Some(j) = (0..3).find(|&j| u_spread[j] == 0.0) {
        return Err(ComparisonError::ConstantSignal {
            // u1, u2, u3 are the last three rows.
            signal: crate::spinbot::data::ROW_NAMES[9 + j],
            value: data.u()[j][0],
        });
    }

    let cv_gap = CvGap::of(data)?;
    let gap = cv_gap.samples;

    // Each model is scored in a task of its own (a Gaussian process in two:
    // its fit with the blocked folds, and its random folds), on the
    // process's one budget of threads; each task fills its own slot.
    type Slot<T> = Option<Result<T, ComparisonError>>;
    let mut scored: Vec<Slot<Scored>> = InverseModel::ALL.iter().map(|_| None).collect();
    let mut random: Vec<Slot<CrossValidation>> = InverseModel::ALL.iter().map(|_| None).collect();
    let mut tasks: Vec<crate::parallel::Task<'_>> = Vec::new();
    let mut sizes = Vec::new();
    for ((&model, slot), random_slot) in InverseModel::ALL
        .iter()
        .zip(scored.iter_mut())
        .zip(random.iter_mut())
    {
        if model.is_parametric() {
            tasks.push(Box::new(move || *slot = Some(score(model, data, gap))));
            sizes.push(1);
        } else {
            tasks.push(Box::new(move || {
                *slot = Some(score_without_random_folds(model, data, gap));
            }));
            tasks.push(Box::new(move || {
                *random_slot = Some(cross_validate_on(model, data, FoldKind::Random, FOLDS));
            }));
            sizes.extend([10, 8]);
        }
    }
    crate::parallel::run(tasks, &sizes);
    let filled = "every scoring task fills its slot";
    let scored: Vec<Result<Scored, ComparisonError>> = scored
        .into_iter()
        .zip(random)
        .map(|(s, r)| {
            let mut s = s.expect(filled)?;
            if let Some(r) = r {
                s.random = r?;
            }
            Ok(s)
        })
        .collect();
    let scored = scored.into_iter().collect::<Result<Vec<_>, _>>()?;

    let mut models = Vec::new();
    for (model, s) in InverseModel::ALL.iter().zip(&scored) {
        let train: [Vec<f64>; 3] = std::array::from_fn(|j| {
            all.iter()
                .map(|&k| {
                    let (q, qd, qdd) = sample(data, k);
                    s.fit.predict(q, qd, qdd)[j]
                })
                .collect()
        });
        let (train_rmse, _) = scores(data.u(), &train);
        let first_deficient = s.blocks.rank_deficient_fold_indices.first().copied();
        let one_sign_joints: [bool; 3] = first_deficient.map_or([false; 3], |f| {
            let block: Vec<usize> = folds[f].clone().collect();
            let rows = training_set(n, &block, gap, &mut vec![false; n]);
            std::array::from_fn(|j| {
                let qd = &data.qd()[j];
                rows.iter().all(|&k| qd[k] > 0.0) || rows.iter().all(|&k| qd[k] < 0.0)
            })
        });
        models.push(ModelScore {
            model: *model,
            name: model.name(),
            parameters: model.parameters(),
            effective_dof: s.fit.effective_dof()?,
            cv_rmse: s.blocks.rmse,
            cv_nrmse: std::array::from_fn(|j| s.blocks.rmse[j] / u_spread[j]),
            cv_r2: s.blocks.r2,
            cv_rmse_random: s.random.rmse,
            cv_nrmse_random: std::array::from_fn(|j| s.random.rmse[j] / u_spread[j]),
            cv_r2_random: s.random.r2,
            train_rmse,
            rank_deficient_folds: s.blocks.rank_deficient_folds,
            rank_deficient: s.blocks.rank_deficient_folds > 0,
            rank_deficient_in_one_fold: s.blocks.rank_deficient_folds == 1,
            first_rank_deficient_fold: first_deficient.map(|f| f + 1),
            first_rank_deficient_seconds: first_deficient.map(|f| {
                let dt = crate::spinbot::data::SAMPLE_PERIOD;
                [folds[f].start as f64 * dt, folds[f].end as f64 * dt]
            }),
            one_sign_joints,
            one_sign_somewhere: one_sign_joints.iter().any(|&b| b),
        });
    }

    let lowest = |key: fn(&ModelScore) -> [f64; 3]| -> [usize; 3] {
        std::array::from_fn(|j| {
            (0..models.len())
                .min_by(|&a, &b| key(&models[a])[j].total_cmp(&key(&models[b])[j]))
                .unwrap_or(0)
        })
    };
    let best = lowest(|m| m.cv_rmse);
    let best_random = lowest(|m| m.cv_rmse_random);
    let improvement_factor =
        std::array::from_fn(|j| models[0].cv_rmse[j] / models[best[j]].cv_rmse[j]);

    let consistent = consistent_fit(data)?;

    let index_of = |m: InverseModel| InverseModel::ALL.iter().position(|&x| x == m).unwrap_or(0);
    let fits: Vec<GpFit> = [InverseModel::GaussianProcess, InverseModel::SemiParametric]
        .into_iter()
        .flat_map(|model| gp_fits(model, &scored[index_of(model)]))
        .collect();
    let gp = gp_choice(
        data,
        &scored[index_of(InverseModel::GaussianProcess)].fit,
        &scored[index_of(InverseModel::SemiParametric)].fit,
        &u_spread,
        fits,
    )?;

    let fold_samples = folds.iter().map(|b| b.len()).min().unwrap_or(0);
    let outside_training_range: [f64; 3] = std::array::from_fn(|j| {
        let q = &data.q()[j];
        let outside: usize = folds
            .iter()
            .map(|b| {
                let (lo, hi) = (0..n)
                    .filter(|i| i + gap < b.start || *i >= b.end + gap)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), i| {
                        (lo.min(q[i]), hi.max(q[i]))
                    });
                b.clone().filter(|&i| q[i] < lo || q[i] > hi).count()
            })
            .sum();
        outside as f64 / n as f64
    });
    let winners = Winners::of(&models, &best);
    let fold_ratios = FoldRatios::of(&models);
    let gp_facts = GpFacts::of(&models);
    let consistent_change = ConsistentChange::of(&models);
    let semi_parametric = SemiParametricFacts::of(&models);
    let comparison = ComparisonSummary {
        folds: FOLDS,
        random_fold_seed: RANDOM_FOLD_SEED,
        fold_samples,
        fold_seconds: fold_samples as f64 * crate::spinbot::data::SAMPLE_PERIOD,
        best,
        best_name: best.map(|b| models[b].name),
        best_random,
        improvement_factor,
        consistent,
        gp,
        best_cv_rmse: winners.best_cv_rmse,
        homework_is_best: winners.homework_is_best,
        homework_ties_best: winners.homework_ties_best,
        runner_up: winners.runner_up,
        runner_up_name: winners.runner_up.map(|r| models[r].name),
        runner_up_cv_rmse: winners.runner_up_cv_rmse,
        runner_up_ties: winners.runner_up_ties,
        consistent_rmse_change_percent: consistent_change.percent,
        consistent_raises_rmse: consistent_change.raises,
        gp_beats_physical: gp_facts.beats_physical,
        gp_beats_physical_somewhere: gp_facts.beats_physical.iter().any(|&b| b),
        gp_overfits: gp_facts.overfits,
        flexible_fold_ratio: fold_ratios.flexible,
        parametric_fold_ratio: fold_ratios.parametric,
        flexible_flattered_most: fold_ratios.flexible_flattered_most(),
        semi_parametric,
        gap: cv_gap,
        duration: n as f64 * crate::spinbot::data::SAMPLE_PERIOD,
        outside_training_range,
        outside_training_range_worst_percent: 100.0 * worst_magnitude(&outside_training_range),
        floor: residual_floor(
            data,
            &scored[index_of(InverseModel::Friction)].fit,
            &models[index_of(InverseModel::Friction)],
        ),
    };

    Ok(ComparisonResults { models, comparison })
}

/// Every hyper-parameter fit of a GP model: on all samples, then per fold
/// kind and fold, each joint's.
fn gp_fits(model: InverseModel, scored: &Scored) -> Vec<GpFit> {
    let mut fits = Vec::new();
    if let FittedInverse::Gp { gps, .. } = &scored.fit {
        for (j, gp) in gps.iter().enumerate() {
            fits.push(GpFit::new(model, j, None, &gp.convergence));
        }
    }
    for (kind, cv) in [
        (FoldKind::Blocks, &scored.blocks),
        (FoldKind::Random, &scored.random),
    ] {
        for (f, joints) in cv.gp_convergence.iter().enumerate() {
            for (j, c) in joints.iter().enumerate() {
                fits.push(GpFit::new(model, j, Some((kind, f)), c));
            }
        }
    }
    fits
}

/// The GPs' hyper-parameters on all samples, the size of their
/// approximation, and how every hyper-parameter fit (`fits`) ended.
fn gp_choice(
    data: &SpinbotData,
    plain: &FittedInverse,
    semi: &FittedInverse,
    u_spread: &[f64; 3],
    fits: Vec<GpFit>,
) -> Result<GpChoice, ComparisonError> {
    let gps = |f: &FittedInverse| match f {
        FittedInverse::Gp { gps, .. } => Some(gps.clone()),
        FittedInverse::Linear { .. } => None,
    };
    let (Some(plain_gps), Some(semi_gps)) = (gps(plain), gps(semi)) else {
        unreachable!("the GP models are fitted as GPs")
    };
    let n = data.len();
    let exact = n <= GP_HYPER_SUBSET.min(GP_SUBSET);
    let ratio = |g: &GaussianProcess| g.hyper.noise_variance / g.hyper.signal_variance;
    let iterations = fits
        .iter()
        .map(|f| f.convergence.iterations)
        .max()
        .unwrap_or(0);
    let most_restarts = fits
        .iter()
        .map(|f| f.convergence.restarts)
        .max()
        .unwrap_or(0);
    let unconverged = fits.iter().filter(|f| !f.convergence.converged).count();
    let first_unconverged = fits.iter().find(|f| !f.convergence.converged).cloned();
    let stopped_by = |s: GpStop| fits.iter().filter(|f| f.convergence.stop == s).count();
    let (by_gradient, by_cost) = (stopped_by(GpStop::Gradient), stopped_by(GpStop::Cost));
    let worst_gradient_norm = fits
        .iter()
        .map(|f| f.convergence.gradient_norm)
        .fold(0.0, f64::max);
    let spacing = plain_gps[0].input_spacing();
    let residual_effective_dof: [f64; 3] = [
        semi_gps[0].effective_dof()?,
        semi_gps[1].effective_dof()?,
        semi_gps[2].effective_dof()?,
    ];
    let residual_interpolates =
        residual_effective_dof.map(|d| d >= INTERPOLATING_DOF_FRACTION * semi_gps[0].subset as f64);
    let dof = |gps: &[GaussianProcess; 3]| -> Result<[f64; 3], ComparisonError> {
        Ok([
            gps[0].effective_dof()?,
            gps[1].effective_dof()?,
            gps[2].effective_dof()?,
        ])
    };
    let halving_change = if n <= GP_SUBSET {
        None
    } else {
        // The semi-parametric fit conditioned on half the subset, same hyper-parameters.
        let all: Vec<usize> = (0..n).collect();
        let FittedInverse::Gp {
            mean: Some(mean), ..
        } = semi
        else {
            unreachable!("the semi-parametric model has a mean")
        };
        let x = DMatrix::from_fn(n, 9, |r, c| gp_input(data, r)[c]);
        let mut change = [0.0; 3];
        for j in 0..3 {
            let y: Vec<f64> = all
                .iter()
                .map(|&k| {
                    let (q, qd, qdd) = sample(data, k);
                    data.u()[j][k] - mean.predict(q, qd, qdd)[j]
                })
                .collect();
            let half =
                GaussianProcess::fit(&x, &y, semi_gps[j].hyper.clone(), semi_gps[j].subset / 2)?;
            let ss: f64 = all
                .iter()
                .map(|&k| {
                    let xk = gp_input(data, k);
                    (semi_gps[j].predict(&xk) - half.predict(&xk)).powi(2)
                })
                .sum();
            change[j] = (ss / n as f64).sqrt() / u_spread[j];
        }
        Some(change)
    };
    Ok(GpChoice {
        lengthscales: std::array::from_fn(|j| plain_gps[j].hyper.lengthscales.clone()),
        noise_ratio: std::array::from_fn(|j| ratio(&plain_gps[j])),
        residual_lengthscales: std::array::from_fn(|j| semi_gps[j].hyper.lengthscales.clone()),
        residual_noise_ratio: std::array::from_fn(|j| ratio(&semi_gps[j])),
        residual_signal_std: std::array::from_fn(|j| {
            semi_gps[j].hyper.signal_variance.sqrt() * semi_gps[j].target_scale()
        }),
        max_iterations: (1 + GP_MAX_RESTARTS as u64) * GP_MAX_ITERATIONS,
        iterations_per_run: GP_MAX_ITERATIONS,
        max_restarts: GP_MAX_RESTARTS,
        fit_count: fits.len(),
        unconverged,
        all_converged: unconverged == 0,
        first_unconverged,
        fits,
        most_restarts,
        restarted: most_restarts > 0,
        gradient_tolerance: GP_GRADIENT_TOLERANCE,
        cost_tolerance: GP_COST_TOLERANCE,
        by_gradient,
        by_cost,
        worst_gradient_norm,
        effective_dof: dof(&plain_gps)?,
        residual_effective_dof,
        residual_interpolates,
        residual_interpolates_somewhere: residual_interpolates.iter().any(|&b| b),
        shortest: ShortestLengthscales::of(&plain_gps, &spacing),
        residual_shortest: ShortestLengthscales::of(&semi_gps, &spacing),
        input_spacing: spacing,
        start_lengthscale: super::gp::START_LOG_LENGTHSCALE.exp(),
        start_noise_ratio: super::gp::START_LOG_NOISE.exp(),
        log_limit: super::gp::LOG_LIMIT,
        iterations,
        subset: GP_SUBSET,
        hyper_subset: GP_HYPER_SUBSET,
        noise_floor: GP_NOISE_FLOOR,
        exact,
        halving_change,
        samples: n,
        hyper_samples: GP_HYPER_SUBSET.min(n),
        posterior_samples: GP_SUBSET.min(n),
        posterior_is_subset: halving_change.is_some(),
        halving_worst_percent: halving_change.map(|h| 100.0 * worst_magnitude(&h)),
        halving_is_negligible: halving_change.is_some_and(|h| halving_is_negligible(&h)),
    })
}

/// Fits and cross-validates the forward model on `data` (the same blocks
/// and gap as [`evaluate`]), with its held-out predictions for the figures.
pub fn forward_model(data: &SpinbotData) -> Result<ForwardModel, ComparisonError> {
    data.check_magnitudes().map_err(ComparisonError::TooLarge)?;
    let n = data.len();
    let folds = contiguous_folds(n, FOLDS)?;
    let all: Vec<usize> = (0..n).collect();
    let predict_with = |fit: &ForwardFit, k: usize| {
        let (q, qd, _) = sample(data, k);
        fit.predict(q, qd, [data.u()[0][k], data.u()[1][k], data.u()[2][k]])
    };
    let mut held_out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
    // The inverse models' h-block gap, so that both are scored alike.
    let gap = CvGap::of(data)?.samples;
    for block in &folds {
        let train: Vec<usize> = all
            .iter()
            .copied()
            .filter(|&k| k + gap < block.start || k >= block.end + gap)
            .collect();
        let fit = fit_forward(data, &train)?;
        for k in block.clone() {
            let a = predict_with(&fit, k);
            for j in 0..3 {
                held_out[j][k] = a[j];
            }
        }
    }
    let fit = fit_forward(data, &all)?;
    let in_sample: [Vec<f64>; 3] =
        std::array::from_fn(|j| all.iter().map(|&k| predict_with(&fit, k)[j]).collect());
    let (cv_rmse, cv_r2) = scores(data.qdd(), &held_out);
    let (_, train_r2) = scores(data.qdd(), &in_sample);
    let truth = data.truth().map(|t| t.parameters);
    let truth_psi = truth.map(|p: SpinbotParameters| [1.0 / (p.m1 + p.m2), p.g, 1.0 / p.m2]);
    let truth_relative_error = truth.map(|p| {
        [
            (fit.m1 - p.m1) / p.m1,
            (fit.m2 - p.m2) / p.m2,
            (fit.g - p.g) / p.g,
        ]
    });
    let predicts_well = cv_r2.map(predicts_well);
    Ok(ForwardModel {
        names: FORWARD_NAMES,
        constants_plausible: constants_plausible(&fit),
        fit,
        truth_psi,
        truth_known: truth_relative_error.is_some(),
        truth_worst_error_percent: truth_relative_error.map(|e| 100.0 * worst_magnitude(&e)),
        recovers_truth: truth_relative_error.is_some_and(|e| recovers_truth(&e)),
        truth_relative_error,
        cv_rmse,
        cv_r2,
        train_r2,
        predicts_well,
        predicts_every_joint_well: predicts_well.iter().all(|&w| w),
        predicts_no_joint_well: !predicts_well.iter().any(|&w| w),
        held_out,
    })
}
