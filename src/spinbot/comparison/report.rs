//! The comparison as the chapter shows it: scores per model, winners,
//! verdicts chosen from the numbers, and the results table.

use super::*;
use crate::report::Exhibits;
use crate::report::plot::{Figure, Style};
use crate::report::prose::{Notation, Place, factor, fixed, number, signed, significant};
use crate::report::table::{Align, Table};

/// One row of the comparison table, an entry of `spinbot.models`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelScore {
    /// Which model.
    pub model: InverseModel,
    /// Its name ([`InverseModel::name`]).
    pub name: &'static str,
    /// Number of parameters (GP: hyper-parameters per joint).
    pub parameters: usize,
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
}

/// Hyper-parameters the Gaussian processes chose on all samples, and their approximation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpChoice {
    /// Names of the nine inputs, in the order of the lengthscales.
    pub inputs: [&'static str; 9],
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
    /// Per joint, the input with the shortest residual lengthscale (the
    /// one the residual depends on most).
    pub residual_main_input: [&'static str; 3],
    /// Largest number of L-BFGS iterations any fit may take.
    pub max_iterations: u64,
    /// Where every fit starts: the lengthscale, in standard deviations of
    /// the standardized inputs, and the noise variance over the signal's.
    pub start_lengthscale: f64,
    pub start_noise_ratio: f64,
    /// The bound `L` of the log-hyper-parameters, `ϑ = L tanh(φ / L)`.
    pub log_limit: f64,
    /// Most L-BFGS iterations a fit on all samples took.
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
    /// Sentence on the approximation, chosen from the numbers.
    pub approximation_verdict: String,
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
    /// Sentences: which model wins per joint and by how much.
    pub verdict: String,
    /// Sentence on the physically consistent fit.
    pub consistent_verdict: String,
    /// Sentence on the Gaussian process against the physical models.
    pub gp_verdict: String,
    /// Sentences on the semi-parametric model against the parametric ones.
    pub semi_parametric_verdict: String,
    /// Sentence on blocked against random folds.
    pub fold_verdict: String,
    /// Per joint, the index into `models` of the lowest random-fold CV RMSE.
    pub best_random: [usize; 3],
    /// The constrained fit on all samples.
    pub consistent: ConsistentFit,
    /// The GP's hyper-parameters on all samples.
    pub gp: GpChoice,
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
    /// Sentence judging the forward model.
    pub verdict: String,
    /// Figures `spinbot-forward-1` … `-3`: measured accelerations and the
    /// held-out predictions.
    #[serde(skip)]
    pub exhibits: Exhibits,
}

/// The inverse models' part of the chapter "Beyond the homework: better
/// models of the Spinbot". The stage stores `models` under `spinbot.models`
/// and `comparison` under `spinbot.comparison`; the forward model
/// ([`forward_model`]) is computed on its own, so that data it cannot use
/// (q3 = 0) leave this part standing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonReport {
    /// One entry per [`InverseModel::ALL`], the homework's first.
    pub models: Vec<ModelScore>,
    /// Folds, winners, verdicts, the constrained fit and the GP's choice.
    pub comparison: ComparisonSummary,
    /// Figure `spinbot-models` and the tables `spinbot-models` and
    /// `spinbot-models-r2`.
    #[serde(skip)]
    pub exhibits: Exhibits,
}

use crate::spinbot::{
    ACCELERATION_SYMBOLS, ACCELERATION_UNITS, FORCE_SYMBOLS as U_SYMBOLS, FORCE_UNITS as U_UNITS,
};

/// Two CV errors within this relative distance count as a tie: with 100
/// correlated samples, a few percent is within the scatter of the estimate.
pub const TIE_TOLERANCE: f64 = 0.05;

/// Names of the GP's inputs, in [`gp_input`]'s order.
const GP_INPUT_NAMES: [&str; 9] = [
    "$q_1$",
    "$q_2$",
    "$q_3$",
    "$\\dot q_1$",
    "$\\dot q_2$",
    "$\\dot q_3$",
    "$\\ddot q_1$",
    "$\\ddot q_2$",
    "$\\ddot q_3$",
];

/// One model's scores: its cross-validations on both fold kinds and its
/// fit on all samples.
struct Scored {
    blocks: CrossValidation,
    random: CrossValidation,
    fit: FittedInverse,
}

fn score(model: InverseModel, data: &SpinbotData) -> Result<Scored, ComparisonError> {
    let all: Vec<usize> = (0..data.len()).collect();
    Ok(Scored {
        blocks: cross_validate_on(model, data, FoldKind::Blocks, FOLDS)?,
        random: cross_validate_on(model, data, FoldKind::Random, FOLDS)?,
        fit: fit_inverse(model, data, &all)?,
    })
}

/// Resumes a worker's panic in the caller (a panic is a bug, not bad input).
fn joined<T>(h: std::thread::ScopedJoinHandle<'_, T>) -> T {
    h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
}

/// Compares the inverse models on `data` (the forward model is [`forward_model`]).
///
/// The models are independent, so each is scored on its own thread; the
/// Gaussian processes, which cost the most, split their work per fold kind.
pub fn report(data: &SpinbotData) -> Result<ComparisonReport, ComparisonError> {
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

    let scored = std::thread::scope(|scope| {
        let jobs: Vec<_> = InverseModel::ALL
            .iter()
            .map(|&model| {
                if model.is_parametric() {
                    let h = scope.spawn(move || score(model, data));
                    (h, None, None)
                } else {
                    let fit = scope.spawn(move || {
                        let all: Vec<usize> = (0..data.len()).collect();
                        let fit = fit_inverse(model, data, &all)?;
                        let blocks = cross_validate_on(model, data, FoldKind::Blocks, FOLDS)?;
                        Ok(Scored {
                            random: blocks.clone(),
                            blocks,
                            fit,
                        })
                    });
                    let random = scope
                        .spawn(move || cross_validate_on(model, data, FoldKind::Random, FOLDS));
                    (fit, Some(random), Some(()))
                }
            })
            .collect();
        jobs.into_iter()
            .map(|(h, random, _)| {
                let mut s = joined(h)?;
                if let Some(r) = random {
                    s.random = joined(r)?;
                }
                Ok(s)
            })
            .collect::<Vec<Result<Scored, ComparisonError>>>()
    });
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
        models.push(ModelScore {
            model: *model,
            name: model.name(),
            parameters: model.parameters(),
            cv_rmse: s.blocks.rmse,
            cv_nrmse: std::array::from_fn(|j| s.blocks.rmse[j] / u_spread[j]),
            cv_r2: s.blocks.r2,
            cv_rmse_random: s.random.rmse,
            cv_nrmse_random: std::array::from_fn(|j| s.random.rmse[j] / u_spread[j]),
            cv_r2_random: s.random.r2,
            train_rmse,
            rank_deficient_folds: s.blocks.rank_deficient_folds,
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
    let verdict = judge_winners(&models, &best);

    let consistent = consistent_fit(data)?;
    let consistent_verdict = judge_consistent(&consistent, &models);
    let gp_verdict = judge_gp(&models);
    let semi_parametric_verdict = judge_semi_parametric(&models);
    let fold_verdict = judge_folds(&models);

    let index_of = |m: InverseModel| InverseModel::ALL.iter().position(|&x| x == m).unwrap_or(0);
    let gp = gp_choice(
        data,
        &scored[index_of(InverseModel::GaussianProcess)].fit,
        &scored[index_of(InverseModel::SemiParametric)].fit,
        &u_spread,
    )?;

    let fold_samples = folds.iter().map(|b| b.len()).min().unwrap_or(0);
    let comparison = ComparisonSummary {
        folds: FOLDS,
        random_fold_seed: RANDOM_FOLD_SEED,
        fold_samples,
        fold_seconds: fold_samples as f64 * crate::spinbot::data::SAMPLE_PERIOD,
        best,
        best_name: best.map(|b| models[b].name),
        best_random,
        improvement_factor,
        verdict,
        consistent_verdict,
        gp_verdict,
        semi_parametric_verdict,
        fold_verdict,
        consistent,
        gp,
    };

    let mut report = ComparisonReport {
        models,
        comparison,
        exhibits: Exhibits::default(),
    };
    report.exhibits = Exhibits {
        figures: vec![scores_figure(&report.models)],
        drawings: Vec::new(),
        tables: vec![comparison_table(&report), r2_table(&report)],
    };
    Ok(report)
}

/// The GPs' hyper-parameters on all samples and the size of their approximation.
fn gp_choice(
    data: &SpinbotData,
    plain: &FittedInverse,
    semi: &FittedInverse,
    u_spread: &[f64; 3],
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
    let iterations = plain_gps
        .iter()
        .chain(semi_gps.iter())
        .map(|g| g.iterations)
        .max()
        .unwrap_or(0);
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
    let approximation_verdict = judge_approximation(n, exact, halving_change);
    Ok(GpChoice {
        inputs: GP_INPUT_NAMES,
        lengthscales: std::array::from_fn(|j| plain_gps[j].hyper.lengthscales.clone()),
        noise_ratio: std::array::from_fn(|j| ratio(&plain_gps[j])),
        residual_lengthscales: std::array::from_fn(|j| semi_gps[j].hyper.lengthscales.clone()),
        residual_noise_ratio: std::array::from_fn(|j| ratio(&semi_gps[j])),
        residual_signal_std: std::array::from_fn(|j| {
            semi_gps[j].hyper.signal_variance.sqrt() * semi_gps[j].target_scale()
        }),
        residual_main_input: std::array::from_fn(|j| {
            let l = &semi_gps[j].hyper.lengthscales;
            let i = (0..l.len())
                .min_by(|&a, &b| l[a].total_cmp(&l[b]))
                .unwrap_or(0);
            GP_INPUT_NAMES[i]
        }),
        max_iterations: GP_MAX_ITERATIONS,
        start_lengthscale: super::gp::START_LOG_LENGTHSCALE.exp(),
        start_noise_ratio: super::gp::START_LOG_NOISE.exp(),
        log_limit: super::gp::LOG_LIMIT,
        iterations,
        subset: GP_SUBSET,
        hyper_subset: GP_HYPER_SUBSET,
        noise_floor: GP_NOISE_FLOOR,
        exact,
        halving_change,
        approximation_verdict,
    })
}

fn judge_approximation(n: usize, exact: bool, halving: Option<[f64; 3]>) -> String {
    if exact {
        return format!(
            "With {n} samples every training set fits both subsets, so these Gaussian \
             processes are exact: no sample is left out of either the likelihood or the \
             posterior."
        );
    }
    let mut s = format!(
        "With {n} samples the hyper-parameters are fitted on {} and the posterior is \
         conditioned on {} samples spaced evenly along the trajectory.",
        GP_HYPER_SUBSET.min(n),
        GP_SUBSET.min(n)
    );
    if let Some(h) = halving {
        let worst = h.iter().copied().fold(0.0, f64::max);
        s.push_str(&format!(
            " Halving the posterior's subset moves the semi-parametric predictions by at most \
             {:.2} % of the signal's standard deviation, {}.",
            100.0 * worst,
            if worst < 0.01 {
                "so the neighbouring samples it leaves out add almost nothing"
            } else {
                "so the samples it leaves out still carry information: the approximation \
                 costs accuracy here"
            }
        ));
    }
    s
}

/// Fits and cross-validates the forward model on `data` (the same blocks as
/// [`report`]), with its figures `spinbot-forward-1` … `-3`.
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
    for block in &folds {
        let train: Vec<usize> = all.iter().copied().filter(|k| !block.contains(k)).collect();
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
    let verdict = judge_forward(&cv_r2, &fit, truth_relative_error);
    let t = data.time();
    const TITLES: [&str; 3] = [
        "Acceleration of q1: measured and predicted by the forward model (held-out folds)",
        "Acceleration of q2: measured and predicted by the forward model (held-out folds)",
        "Acceleration of q3: measured and predicted by the forward model (held-out folds)",
    ];
    const AXES: [&str; 3] = ["q̈₁ [m/s²]", "q̈₂ [rad/s²]", "q̈₃ [m/s²]"];
    let figures = (0..3)
        .map(|j| {
            crate::spinbot::measured_vs_predicted(
                &format!("spinbot-forward-{}", j + 1),
                TITLES[j],
                AXES[j],
                t.clone(),
                (data.qdd()[j].clone(), held_out[j].clone()),
                "forward model, held-out fold",
            )
        })
        .collect();
    Ok(ForwardModel {
        names: FORWARD_NAMES,
        fit,
        truth_psi,
        truth_relative_error,
        cv_rmse,
        cv_r2,
        train_r2,
        verdict,
        exhibits: Exhibits::default(),
    }
    .with_exhibits(figures))
}

fn judge_winners(models: &[ModelScore], best: &[usize; 3]) -> String {
    let mut sentences = Vec::new();
    for j in 0..3 {
        let winner = &models[best[j]];
        let e = winner.cv_rmse[j];
        let runner_up = (0..models.len())
            .filter(|&i| i != best[j])
            .min_by(|&a, &b| models[a].cv_rmse[j].total_cmp(&models[b].cv_rmse[j]))
            .map(|i| &models[i]);
        let homework = models[0].cv_rmse[j];
        let mut s = format!(
            "On {} the {} predicts held-out blocks best ({} {}",
            U_SYMBOLS[j],
            winner.name,
            significant(e, 3),
            U_UNITS[j]
        );
        if best[j] == 0 {
            s.push(')');
        } else if homework <= e * (1.0 + TIE_TOLERANCE) {
            s.push_str(&format!(
                ", hardly better than the homework model's {} {})",
                significant(homework, 3),
                U_UNITS[j]
            ));
        } else {
            s.push_str(&format!(
                ", {} times smaller than the homework model's {} {})",
                factor(homework / e),
                significant(homework, 3),
                U_UNITS[j]
            ));
        }
        if let Some(r) = runner_up
            && r.cv_rmse[j] <= e * (1.0 + TIE_TOLERANCE)
        {
            {
                s.push_str(&format!(
                    ", practically tied with the {} ({} {})",
                    r.name,
                    significant(r.cv_rmse[j], 3),
                    U_UNITS[j]
                ));
            }
        }
        s.push('.');
        sentences.push(s);
    }
    for m in models.iter().filter(|m| m.rank_deficient_folds > 0) {
        sentences.push(format!(
            "In {} of the {FOLDS} folds the training blocks do not determine every parameter \
             of the {}{}, and its held-out predictions rest on the minimum-norm solution.",
            count_word(m.rank_deficient_folds),
            m.name,
            if m.model == InverseModel::Friction {
                ": where a joint velocity keeps one sign, its Coulomb feature $\\operatorname{sign}(\\dot q_j)$ is a \
                 constant, indistinguishable from gravity"
            } else {
                ""
            }
        ));
    }
    sentences.join(" ")
}

fn judge_consistent(fit: &ConsistentFit, models: &[ModelScore]) -> String {
    const BOUNDS: [&str; 3] = ["$m_1 \\ge 0$", "$m_2 \\ge 0$", "$(m_1 + m_2) g \\ge 0$"];
    let active: Vec<&str> = (0..3)
        .filter(|&i| fit.active[i])
        .map(|i| BOUNDS[i])
        .collect();
    if active.is_empty() {
        return "The unconstrained fit already has positive masses and gravity, so the \
                physically consistent fit is the same fit: the constraints cost nothing and \
                change nothing."
            .to_owned();
    }
    let (free, bound) = (&models[0], &models[3]);
    let change: Vec<String> = (0..3)
        .map(|j| {
            format!(
                "{} %",
                signed(100.0 * (bound.cv_rmse[j] / free.cv_rmse[j] - 1.0), 0)
            )
        })
        .collect();
    format!(
        "The unconstrained fit violates {}; the constrained fit holds it at the bound \
         ($m_1$ = {}, $m_2$ = {} kg, $g$ = {} m/s²). This changes the CV RMSE by {}, {} and {} on \
         $u_1, u_2, u_3$: physical consistency makes the constants meaningful but cannot repair a \
         model whose structure misses part of the physics.",
        active.join(" and "),
        significant(fit.m1, 3),
        significant(fit.m2, 3),
        significant(fit.g, 3),
        change[0],
        change[1],
        change[2]
    )
}

fn judge_gp(models: &[ModelScore]) -> String {
    let Some(gp) = models
        .iter()
        .find(|m| m.model == InverseModel::GaussianProcess)
    else {
        return String::new();
    };
    let physical: Vec<&ModelScore> = models.iter().filter(|m| m.model.is_parametric()).collect();
    let beats: Vec<&str> = (0..3)
        .filter(|&j| physical.iter().all(|m| gp.cv_rmse[j] < m.cv_rmse[j]))
        .map(|j| U_SYMBOLS[j])
        .collect();
    let overfits = (0..3).any(|j| gp.train_rmse[j] < 0.5 * gp.cv_rmse[j]);
    let mut s = if beats.is_empty() {
        "The Gaussian process, which knows no physics, loses to the best physical model on \
         every joint: each held-out block is a stretch of the motion whose states it has not \
         seen, and away from its training data it falls back to the mean."
            .to_owned()
    } else {
        format!(
            "The Gaussian process, which knows no physics, beats every physical model on {}: \
             there the physical models miss an effect that the data nonetheless constrain.",
            list(&beats)
        )
    };
    if overfits {
        s.push_str(
            " Its error on its own training samples is far below its cross-validated error, \
             which is why a model must be scored on data it was not fitted to.",
        );
    }
    s
}

/// How one score compares with another: clearly lower, within the tie, or higher.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    Wins,
    Ties,
    Loses,
}

fn outcome(mine: f64, theirs: f64) -> Outcome {
    if mine * (1.0 + TIE_TOLERANCE) < theirs {
        Outcome::Wins
    } else if mine <= theirs * (1.0 + TIE_TOLERANCE) {
        Outcome::Ties
    } else {
        Outcome::Loses
    }
}

/// The semi-parametric model against the best parametric model of each
/// joint, on both fold kinds, and the reason the numbers give when it does
/// not win on the held-out blocks.
fn judge_semi_parametric(models: &[ModelScore]) -> String {
    let (Some(semi), Some(mean)) = (
        models
            .iter()
            .find(|m| m.model == InverseModel::SemiParametric),
        models.iter().find(|m| m.model == InverseModel::Friction),
    ) else {
        return String::new();
    };
    let parametric: Vec<&ModelScore> = models.iter().filter(|m| m.model.is_parametric()).collect();
    let best_of = |j: usize, key: fn(&ModelScore) -> [f64; 3]| {
        parametric
            .iter()
            .copied()
            .min_by(|a, b| key(a)[j].total_cmp(&key(b)[j]))
            .expect("there are parametric models")
    };
    let mut blocks = [Outcome::Ties; 3];
    let mut random = [Outcome::Ties; 3];
    for j in 0..3 {
        blocks[j] = outcome(semi.cv_rmse[j], best_of(j, |m| m.cv_rmse).cv_rmse[j]);
        random[j] = outcome(
            semi.cv_rmse_random[j],
            best_of(j, |m| m.cv_rmse_random).cv_rmse_random[j],
        );
    }
    let joints = |o: &[Outcome; 3], want: Outcome| -> Vec<&str> {
        (0..3)
            .filter(|&j| o[j] == want)
            .map(|j| U_SYMBOLS[j])
            .collect()
    };
    let number = |j: usize, v: f64| format!("{} {}", significant(v, 3), U_UNITS[j]);
    let pairs = |js: &[&str], key: fn(&ModelScore) -> [f64; 3]| -> String {
        let items: Vec<String> = js
            .iter()
            .map(|name| {
                let j = U_SYMBOLS.iter().position(|s| s == name).unwrap_or(0);
                let b = best_of(j, key);
                format!(
                    "{} on {name} against the {}'s {}",
                    number(j, key(semi)[j]),
                    b.name,
                    number(j, key(b)[j])
                )
            })
            .collect();
        items.join(", ")
    };
    let won = joints(&blocks, Outcome::Wins);
    let mut s = if won.len() == 3 {
        format!(
            "The semi-parametric model beats every parametric model on held-out blocks of \
             every joint ({}): the friction model's residuals hold a systematic effect that \
             carries over to stretches of the motion the fit has not seen, and the Gaussian \
             process learns it.",
            pairs(&won, |m| m.cv_rmse)
        )
    } else {
        let mut parts = Vec::new();
        if !won.is_empty() {
            parts.push(format!("beats them on {}", pairs(&won, |m| m.cv_rmse)));
        }
        let tied = joints(&blocks, Outcome::Ties);
        if !tied.is_empty() {
            parts.push(format!("ties on {}", list(&tied)));
        }
        let lost = joints(&blocks, Outcome::Loses);
        if !lost.is_empty() {
            parts.push(format!("loses on {}", pairs(&lost, |m| m.cv_rmse)));
        }
        format!(
            "On held-out blocks the semi-parametric model does not beat every parametric \
             model: against the best of them per joint it {}.",
            parts.join("; it ")
        )
    };
    // Why not, joint by joint, from the friction model's own numbers.
    let noise_like: Vec<&str> = (0..3)
        .filter(|&j| blocks[j] != Outcome::Wins)
        .filter(|&j| mean.cv_rmse[j] <= mean.train_rmse[j] * (1.0 + 2.0 * TIE_TOLERANCE))
        .map(|j| U_SYMBOLS[j])
        .collect();
    if !noise_like.is_empty() {
        let ratios: Vec<String> = noise_like
            .iter()
            .map(|name| {
                let j = U_SYMBOLS.iter().position(|s| s == name).unwrap_or(0);
                format!("{:.2}", mean.cv_rmse[j] / mean.train_rmse[j])
            })
            .collect();
        s.push_str(&format!(
            " On {} the friction model predicts held-out blocks almost as well as its own \
             training samples (ratios {} of held-out to training RMSE): what it leaves is \
             noise, which no model of the state can predict, so a Gaussian process on the \
             residuals has nothing to learn there.",
            list(&noise_like),
            ratios.join(", ")
        ));
    }
    let inherited: Vec<&str> = (0..3)
        .filter(|&j| blocks[j] == Outcome::Loses)
        .filter(|&j| outcome(semi.cv_rmse[j], mean.cv_rmse[j]) != Outcome::Wins)
        .filter(|&j| {
            outcome(mean.cv_rmse[j], best_of(j, |m| m.cv_rmse).cv_rmse[j]) == Outcome::Loses
        })
        .map(|j| U_SYMBOLS[j])
        .collect();
    if !inherited.is_empty() {
        s.push_str(&format!(
            " On {} it inherits the error of its mean: the friction model itself predicts \
             held-out blocks there worse than a simpler parametric model, and a Gaussian process \
             on its residuals cannot repair an extrapolation error of the mean it has never \
             seen in training.",
            list(&inherited)
        ));
    }
    let local: Vec<&str> = (0..3)
        .filter(|&j| blocks[j] != Outcome::Wins && random[j] == Outcome::Wins)
        .map(|j| U_SYMBOLS[j])
        .collect();
    if !local.is_empty() {
        s.push_str(&format!(
            " On random folds it does win on {} ({}): the residual has structure that the \
             Gaussian process learns from neighbouring samples but that does not carry over \
             to a stretch of the motion it has not seen, so it interpolates but cannot \
             extrapolate.",
            list(&local),
            pairs(&local, |m| m.cv_rmse_random)
        ));
    }
    s
}

/// Blocked against random folds: how much easier interpolation is.
fn judge_folds(models: &[ModelScore]) -> String {
    let ratio = |m: &ModelScore| -> f64 {
        (0..3)
            .map(|j| m.cv_rmse[j] / m.cv_rmse_random[j])
            .fold(0.0, f64::max)
    };
    let (flexible, rigid): (Vec<&ModelScore>, Vec<&ModelScore>) =
        models.iter().partition(|m| !m.model.is_parametric());
    let top = |ms: &[&ModelScore]| ms.iter().map(|m| ratio(m)).fold(0.0, f64::max);
    let (r_flex, r_rigid) = (top(&flexible), top(&rigid));
    format!(
        "Random folds flatter the flexible models most: the Gaussian processes' held-out \
         error on blocks is up to {} times their error on random folds, the parametric \
         models' up to {} times. {}",
        factor(r_flex),
        factor(r_rigid),
        if r_flex > r_rigid * (1.0 + TIE_TOLERANCE) {
            "A model with few physical parameters extrapolates along the trajectory about as \
             well as it interpolates between neighbours; a flexible one interpolates far \
             better than it extrapolates."
        } else {
            "Here the flexible models extrapolate about as well as the parametric ones, \
             relative to how they interpolate."
        }
    )
}

fn judge_forward(cv_r2: &[f64; 3], fit: &ForwardFit, truth_error: Option<[f64; 3]>) -> String {
    let good: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j] >= crate::spinbot::learning::R2_ACCEPTABLE)
        .map(|j| ["$\\ddot q_1$", "$\\ddot q_2$", "$\\ddot q_3$"][j])
        .collect();
    let poor: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j].is_nan() || cv_r2[j] < crate::spinbot::learning::R2_ACCEPTABLE)
        .map(|j| ["$\\ddot q_1$", "$\\ddot q_2$", "$\\ddot q_3$"][j])
        .collect();
    let mut s = if poor.is_empty() {
        format!(
            "The forward model predicts the held-out accelerations well on every joint \
             (cross-validated R² ≥ {:.2}).",
            crate::spinbot::learning::R2_ACCEPTABLE
        )
    } else if good.is_empty() {
        "The forward model predicts none of the held-out accelerations well.".to_owned()
    } else {
        format!(
            "The forward model predicts {} well but not {}.",
            list(&good),
            list(&poor)
        )
    };
    let plausible = fit.m1 > 0.0 && fit.m2 > 0.0 && fit.g > 0.0;
    s.push_str(if plausible {
        " Its constants are physically plausible."
    } else {
        " Its recovered constants are not all positive, so it inherits the inverse model's \
         structural error."
    });
    if let Some(e) = truth_error {
        let worst = e.iter().fold(0.0_f64, |w, x| w.max(x.abs()));
        s.push_str(&if worst <= crate::spinbot::learning::G_RELATIVE_TOLERANCE {
            format!(
                " The data were simulated, and the forward model recovers $m_1$, $m_2$ and $g$ to \
                 within {:.1} % of the truth.",
                100.0 * worst
            )
        } else {
            format!(
                " The data were simulated, and the forward model misses the true $m_1$, $m_2$ and $g$ \
                 by up to {:.0} %: the robot's effects that its features lack bias it.",
                100.0 * worst
            )
        });
    }
    s
}

fn count_word(n: usize) -> String {
    match n {
        1 => "one".to_owned(),
        2 => "two".to_owned(),
        3 => "three".to_owned(),
        4 => "four".to_owned(),
        _ => n.to_string(),
    }
}

fn list(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => (*one).to_owned(),
        [init @ .., last] => format!("{} and {}", init.join(", "), last),
    }
}

impl ForwardModel {
    /// Adds the figures and the table `spinbot-forward`.
    fn with_exhibits(mut self, figures: Vec<Figure>) -> Self {
        let mut t = Table::new("spinbot-forward")
            .column("joint", Align::Left)
            .column("CV RMSE", Align::Right)
            .column("CV $R^2$", Align::Right)
            .column("$R^2$ on the training data", Align::Right);
        let cell = |x: f64, notation| number(x, notation, Place::Text);
        for j in 0..3 {
            t.push(vec![
                ACCELERATION_SYMBOLS[j].to_string(),
                format!(
                    "{} {}",
                    cell(self.cv_rmse[j], Notation::Significant(3)),
                    ACCELERATION_UNITS[j]
                ),
                cell(self.cv_r2[j], Notation::Decimals(3)),
                cell(self.train_r2[j], Notation::Decimals(3)),
            ]);
        }
        self.exhibits = Exhibits {
            figures,
            drawings: Vec::new(),
            tables: vec![t],
        };
        self
    }
}

/// Figure `spinbot-models`: each model's cross-validated RMSE per joint
/// relative to the signal's spread, on a log scale, models numbered as in
/// the tables.
fn scores_figure(models: &[ModelScore]) -> Figure {
    let index: Vec<f64> = (1..=models.len()).map(|i| i as f64).collect();
    let numbered: Vec<String> = models
        .iter()
        .enumerate()
        .map(|(i, m)| format!("{} {}", i + 1, m.name))
        .collect();
    let mut fig = Figure::new(
        "spinbot-models",
        &format!(
            "Cross-validated RMSE on held-out blocks per joint, relative to the signal's \
             standard deviation (log10); models {}",
            numbered.join(", ")
        ),
        "model (numbered as in the tables)",
        "log₁₀(CV RMSE / std(uⱼ)) [–]",
        index,
    )
    .x_name("model");
    for j in 0..3 {
        let name = format!("u{}", j + 1);
        let values = models.iter().map(|m| m.cv_nrmse[j].log10()).collect();
        fig = fig
            .line(&name, values, &name, Style::solid(j))
            .points(&name, j);
    }
    fig
}

/// Table `spinbot-models`: per model the cross-validated RMSE per joint on
/// contiguous blocks and on random folds, the best of each column in bold.
pub fn comparison_table(report: &ComparisonReport) -> Table {
    score_table(
        report,
        "spinbot-models",
        "CV RMSE",
        ["[N]", "[N m]", "[N]"],
        |m| m.cv_rmse,
        |m| m.cv_rmse_random,
        |v| significant(v, 3),
        true,
    )
}

/// Table `spinbot-models-r2`: the cross-validated R² of both fold kinds,
/// same layout.
pub fn r2_table(report: &ComparisonReport) -> Table {
    score_table(
        report,
        "spinbot-models-r2",
        "CV $R^2$",
        ["", "", ""],
        |m| m.cv_r2,
        |m| m.cv_r2_random,
        |v| fixed(v, 3),
        false,
    )
}

#[allow(clippy::too_many_arguments)]
fn score_table(
    report: &ComparisonReport,
    id: &str,
    what: &str,
    units: [&str; 3],
    blocks: fn(&ModelScore) -> [f64; 3],
    random: fn(&ModelScore) -> [f64; 3],
    show: fn(f64) -> String,
    lowest_best: bool,
) -> Table {
    let mut t = Table::new(id)
        .column("#", Align::Right)
        .column("model", Align::Left)
        .column("parameters", Align::Right);
    for kind in ["blocks", "random"] {
        for (j, unit) in units.iter().enumerate() {
            let heading = format!("{what} $u_{}$ {unit} {kind}", j + 1).replace("  ", " ");
            t = t.column(&heading, Align::Right);
        }
    }
    let best = |key: fn(&ModelScore) -> [f64; 3], j: usize| {
        (0..report.models.len())
            .min_by(|&a, &b| {
                let (x, y) = (key(&report.models[a])[j], key(&report.models[b])[j]);
                if lowest_best {
                    x.total_cmp(&y)
                } else {
                    y.total_cmp(&x)
                }
            })
            .unwrap_or(0)
    };
    for (i, m) in report.models.iter().enumerate() {
        let mut row = vec![
            (i + 1).to_string(),
            m.name.to_string(),
            m.parameters.to_string(),
        ];
        for key in [blocks, random] {
            for j in 0..3 {
                let v = show(key(m)[j]);
                row.push(if best(key, j) == i {
                    format!("**{v}**")
                } else {
                    v
                });
            }
        }
        t.push(row);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formats() {
        assert_eq!(significant(0.012345, 3), "0.0123");
        assert_eq!(significant(12.345, 3), "12.3");
        assert_eq!(significant(1234.5, 3), "1234");
        assert_eq!(factor(3.04159), "3.0");
        assert_eq!(factor(30.4159), "30");
    }
}
