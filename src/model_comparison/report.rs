//! The comparison as the chapter shows it: scores per model, winners,
//! verdicts chosen from the numbers, and the results table.

use super::*;
use crate::prose::significant;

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
    /// RMSE per joint of the fit on all samples, evaluated on them.
    pub train_rmse: [f64; 3],
    /// Folds whose training fit was rank deficient (0 for the GP).
    pub rank_deficient_folds: usize,
}

/// Hyper-parameters the GP chose on all samples, per joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpChoice {
    /// Lengthscale per joint, standard deviations of the inputs.
    pub lengthscale: [f64; 3],
    /// Noise ratio σ_n²/σ_f² per joint.
    pub noise_ratio: [f64; 3],
    /// Smallest and largest lengthscale of the grid.
    pub lengthscale_range: [f64; 2],
    /// Smallest and largest noise ratio of the grid.
    pub noise_ratio_range: [f64; 2],
    /// Jitter [`GP_JITTER`] added to the unit-variance Gram matrix.
    pub jitter: f64,
    /// Per joint: a chosen value lies on the edge of its grid, so the
    /// marginal likelihood might rise further outside it.
    pub at_grid_edge: [bool; 3],
}

/// Summary of the comparison, under `spinbot.comparison`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonSummary {
    /// Number of folds k.
    pub folds: usize,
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
}

const U_SYMBOLS: [&str; 3] = ["u₁", "u₂", "u₃"];
const U_UNITS: [&str; 3] = ["N", "N m", "N"];

/// Two CV errors within this relative distance count as a tie: with 100
/// correlated samples, a few percent is within the scatter of the estimate.
pub const TIE_TOLERANCE: f64 = 0.05;

/// Compares the inverse models on `data`.
pub fn report(data: &SpinbotData) -> Result<ComparisonReport, ComparisonError> {
    data.check_magnitudes().map_err(ComparisonError::TooLarge)?;
    let n = data.len();
    let all: Vec<usize> = (0..n).collect();
    let folds = contiguous_folds(n, FOLDS)?;
    let u_spread = spread(data.u());
    if let Some(j) = (0..3).find(|&j| u_spread[j] == 0.0) {
        return Err(ComparisonError::ConstantSignal {
            // u1, u2, u3 are the last three rows.
            signal: crate::spinbot_data::ROW_NAMES[9 + j],
            value: data.u()[j][0],
        });
    }

    let mut models = Vec::new();
    for model in InverseModel::ALL {
        let cv = cross_validate(model, data, FOLDS)?;
        let fit = fit_inverse(model, data, &all)?;
        let train: [Vec<f64>; 3] = std::array::from_fn(|j| {
            all.iter()
                .map(|&k| {
                    let (q, qd, qdd) = sample(data, k);
                    fit.predict(q, qd, qdd)[j]
                })
                .collect()
        });
        let (train_rmse, _) = scores(data.u(), &train);
        models.push(ModelScore {
            model,
            name: model.name(),
            parameters: model.parameters(),
            cv_rmse: cv.rmse,
            cv_nrmse: std::array::from_fn(|j| cv.rmse[j] / u_spread[j]),
            cv_r2: cv.r2,
            train_rmse,
            rank_deficient_folds: cv.rank_deficient_folds,
        });
    }

    let best: [usize; 3] = std::array::from_fn(|j| {
        (0..models.len())
            .min_by(|&a, &b| models[a].cv_rmse[j].total_cmp(&models[b].cv_rmse[j]))
            .unwrap_or(0)
    });
    let improvement_factor =
        std::array::from_fn(|j| models[0].cv_rmse[j] / models[best[j]].cv_rmse[j]);
    let verdict = judge_winners(&models, &best);

    let consistent = consistent_fit(data)?;
    let consistent_verdict = judge_consistent(&consistent, &models);
    let gp_verdict = judge_gp(&models);

    let x = DMatrix::from_fn(n, 9, |r, c| gp_input(data, r)[c]);
    let mut gp_hyper = Vec::new();
    for j in 0..3 {
        gp_hyper.push(GaussianProcess::fit_by_marginal_likelihood(&x, &data.u()[j])?.hyper);
    }
    let (ls, nr) = (lengthscale_grid(), noise_ratio_grid());
    let gp = GpChoice {
        lengthscale: std::array::from_fn(|j| gp_hyper[j].lengthscale),
        noise_ratio: std::array::from_fn(|j| gp_hyper[j].noise_ratio),
        lengthscale_range: [ls[0], ls[ls.len() - 1]],
        noise_ratio_range: [nr[nr.len() - 1], nr[0]],
        jitter: GP_JITTER,
        at_grid_edge: std::array::from_fn(|j| {
            let h = gp_hyper[j];
            [ls[0], ls[ls.len() - 1]].contains(&h.lengthscale)
                || [nr[0], nr[nr.len() - 1]].contains(&h.noise_ratio)
        }),
    };

    let fold_samples = folds.iter().map(|b| b.len()).min().unwrap_or(0);
    let comparison = ComparisonSummary {
        folds: FOLDS,
        fold_samples,
        fold_seconds: fold_samples as f64 * crate::spinbot_data::SAMPLE_PERIOD,
        best,
        best_name: best.map(|b| models[b].name),
        improvement_factor,
        verdict,
        consistent_verdict,
        gp_verdict,
        consistent,
        gp,
    };

    Ok(ComparisonReport { models, comparison })
}

/// Fits and cross-validates the forward model on `data` (same folds as
/// [`report`]); also returns the series of figures `spinbot-forward-1` … `-3`.
pub fn forward_model(
    data: &SpinbotData,
) -> Result<(ForwardModel, [MeasuredVsPredicted; 3]), ComparisonError> {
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
    const AXES: [&str; 3] = ["q̈1 [m/s²]", "q̈2 [rad/s²]", "q̈3 [m/s²]"];
    let series = std::array::from_fn(|j| MeasuredVsPredicted {
        figure: format!("spinbot-forward-{}", j + 1),
        title: TITLES[j].to_owned(),
        y_label: AXES[j].to_owned(),
        t: t.clone(),
        measured: data.qdd()[j].clone(),
        predicted: held_out[j].clone(),
    });
    Ok((
        ForwardModel {
            names: FORWARD_NAMES,
            fit,
            truth_psi,
            truth_relative_error,
            cv_rmse,
            cv_r2,
            train_r2,
            verdict,
        },
        series,
    ))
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
                ": where a joint velocity keeps one sign, its Coulomb feature sign(q̇) is a \
                 constant, indistinguishable from gravity"
            } else {
                ""
            }
        ));
    }
    sentences.join(" ")
}

fn judge_consistent(fit: &ConsistentFit, models: &[ModelScore]) -> String {
    const BOUNDS: [&str; 3] = ["m₁ ≥ 0", "m₂ ≥ 0", "(m₁ + m₂) g ≥ 0"];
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
                "{:+.0} %",
                100.0 * (bound.cv_rmse[j] / free.cv_rmse[j] - 1.0)
            )
        })
        .collect();
    format!(
        "The unconstrained fit violates {}; the constrained fit holds it at the bound \
         (m₁ = {}, m₂ = {} kg, g = {} m/s²). This changes the CV RMSE by {}, {} and {} on \
         u₁, u₂, u₃: physical consistency makes the constants meaningful but cannot repair a \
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
    let gp = &models[4];
    let physical = &models[..4];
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

fn judge_forward(cv_r2: &[f64; 3], fit: &ForwardFit, truth_error: Option<[f64; 3]>) -> String {
    let good: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j] >= crate::model_learning::R2_ACCEPTABLE)
        .map(|j| ["q̈₁", "q̈₂", "q̈₃"][j])
        .collect();
    let poor: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j].is_nan() || cv_r2[j] < crate::model_learning::R2_ACCEPTABLE)
        .map(|j| ["q̈₁", "q̈₂", "q̈₃"][j])
        .collect();
    let mut s = if poor.is_empty() {
        format!(
            "The forward model predicts the held-out accelerations well on every joint \
             (cross-validated R² ≥ {:.2}).",
            crate::model_learning::R2_ACCEPTABLE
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
        s.push_str(&format!(
            " The data were simulated, and the forward model recovers m₁, m₂ and g to within \
             {:.1} % of the truth.",
            100.0 * worst
        ));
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

/// A ratio as "1.3" or "12".
fn factor(x: f64) -> String {
    if x < 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.0}")
    }
}

/// The comparison as a markdown table: per model the CV RMSE and CV R² per
/// joint, the best of each joint in bold. The stage writes it to
/// `generated/spinbot-models.md`.
pub fn comparison_table(report: &ComparisonReport) -> String {
    let mut t = String::from(
        "| # | model | parameters | CV RMSE $u_1$ [N] | CV RMSE $u_2$ [N m] | CV RMSE $u_3$ [N] \
         | CV $R^2$ $u_1$ | CV $R^2$ $u_2$ | CV $R^2$ $u_3$ |\n\
         | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for (i, m) in report.models.iter().enumerate() {
        let cell = |j: usize| {
            let v = significant(m.cv_rmse[j], 3);
            if report.comparison.best[j] == i {
                format!("**{v}**")
            } else {
                v
            }
        };
        t.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} |\n",
            i + 1,
            m.name,
            m.parameters,
            cell(0),
            cell(1),
            cell(2),
            m.cv_r2[0],
            m.cv_r2[1],
            m.cv_r2[2]
        ));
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
