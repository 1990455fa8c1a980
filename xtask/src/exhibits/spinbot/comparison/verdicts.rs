//! The sentences that judge the model comparison and the forward model,
//! each chosen from the numbers of [`rlbook::spinbot::comparison`]'s
//! results: which model wins per joint, what the physical constraints, the
//! Gaussian process and the semi-parametric model change, what the fold
//! kinds show, and how well the forward model predicts.

use crate::exhibits::prose::significant;
use crate::exhibits::spinbot::{FORCE_SYMBOLS as U_SYMBOLS, FORCE_UNITS as U_UNITS};
use rlbook::spinbot::comparison::{ForwardFit, InverseModel, ModelScore, TIE_TOLERANCE};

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
pub(super) fn judge_semi_parametric(models: &[ModelScore]) -> String {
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

pub(super) fn judge_forward(
    cv_r2: &[f64; 3],
    fit: &ForwardFit,
    truth_error: Option<[f64; 3]>,
) -> String {
    let good: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j] >= rlbook::spinbot::learning::R2_ACCEPTABLE)
        .map(|j| ["$\\ddot q_1$", "$\\ddot q_2$", "$\\ddot q_3$"][j])
        .collect();
    let poor: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j].is_nan() || cv_r2[j] < rlbook::spinbot::learning::R2_ACCEPTABLE)
        .map(|j| ["$\\ddot q_1$", "$\\ddot q_2$", "$\\ddot q_3$"][j])
        .collect();
    let mut s = if poor.is_empty() {
        format!(
            "The forward model predicts the held-out accelerations well on every joint \
             (cross-validated R² ≥ {:.2}).",
            rlbook::spinbot::learning::R2_ACCEPTABLE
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
        s.push_str(&if worst <= rlbook::spinbot::learning::G_RELATIVE_TOLERANCE {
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

fn list(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => (*one).to_owned(),
        [init @ .., last] => format!("{} and {}", init.join(", "), last),
    }
}
