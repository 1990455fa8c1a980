//! The facts the chapter reads off the comparison's scores: which model
//! wins each joint and by how much, what the constraints change, where the
//! Gaussian process beats the physics and whether it overfits, how much
//! random folds flatter each kind of model, how the semi-parametric model
//! fares against the parametric ones and why, and how well the forward model
//! does. Each is a number or a `bool` computed here from the scores, with
//! its threshold a named constant, so the chapter only chooses its words.

use super::*;

/// A Gaussian process overfits when its RMSE on its own training samples
/// is below this fraction of its cross-validated RMSE on some joint.
pub const OVERFIT_FRACTION: f64 = 0.5;

/// Halving the posterior's subset is negligible when it moves every joint's
/// predictions by less than this fraction of the signal's standard deviation.
pub const HALVING_NEGLIGIBLE: f64 = 0.01;

/// The constraints raise a joint's CV RMSE when they change it by at least
/// this many percent: below, the change rounds to 0 % in whole percent.
pub const RISE_PERCENT: f64 = 0.5;

/// A model's fit on a joint counts as stable when its CV RMSE is at most
/// this many times its RMSE on its training samples: it predicts data it has
/// not seen about as well as data it has, so it does not overfit. That says
/// nothing of a bias: a misspecified model can be as stable.
pub const STABLE_RATIO: f64 = 1.0 + 2.0 * TIE_TOLERANCE;

/// How one score compares with another: clearly lower, within
/// [`TIE_TOLERANCE`], or higher.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Lower by more than the tolerance.
    Wins,
    /// Within the tolerance either way.
    Ties,
    /// Higher by more than the tolerance.
    Loses,
}

impl Outcome {
    /// How the error `mine` compares with the error `theirs`.
    pub fn of(mine: f64, theirs: f64) -> Outcome {
        if mine * (1.0 + TIE_TOLERANCE) < theirs {
            Outcome::Wins
        } else if mine <= theirs * (1.0 + TIE_TOLERANCE) {
            Outcome::Ties
        } else {
            Outcome::Loses
        }
    }
}

/// The index of `model` in `models` (the scores follow [`InverseModel::ALL`]).
fn index_of(models: &[ModelScore], model: InverseModel) -> usize {
    models.iter().position(|m| m.model == model).unwrap_or(0)
}

/// Per joint, the best model's score and the runner-up.
pub(super) struct Winners {
    pub best_cv_rmse: [f64; 3],
    pub homework_is_best: [bool; 3],
    pub homework_ties_best: [bool; 3],
    pub runner_up: [usize; 3],
    pub runner_up_cv_rmse: [f64; 3],
    pub runner_up_ties: [bool; 3],
}

impl Winners {
    /// The winners `best` of `models` (the homework's first) and who comes next.
    pub fn of(models: &[ModelScore], best: &[usize; 3]) -> Winners {
        let best_cv_rmse: [f64; 3] = std::array::from_fn(|j| models[best[j]].cv_rmse[j]);
        let runner_up: [usize; 3] = std::array::from_fn(|j| {
            (0..models.len())
                .filter(|&i| i != best[j])
                .min_by(|&a, &b| models[a].cv_rmse[j].total_cmp(&models[b].cv_rmse[j]))
                .unwrap_or(best[j])
        });
        let within_tie = |j: usize, e: f64| e <= best_cv_rmse[j] * (1.0 + TIE_TOLERANCE);
        Winners {
            best_cv_rmse,
            homework_is_best: std::array::from_fn(|j| best[j] == 0),
            homework_ties_best: std::array::from_fn(|j| within_tie(j, models[0].cv_rmse[j])),
            runner_up,
            runner_up_cv_rmse: std::array::from_fn(|j| models[runner_up[j]].cv_rmse[j]),
            runner_up_ties: std::array::from_fn(|j| {
                runner_up[j] != best[j] && within_tie(j, models[runner_up[j]].cv_rmse[j])
            }),
        }
    }
}

/// What the constraints change in the homework model's CV RMSE.
pub(super) struct ConsistentChange {
    pub percent: [f64; 3],
    pub raises: [bool; 3],
}

impl ConsistentChange {
    /// The physically consistent model's CV RMSE against the homework model's.
    pub fn of(models: &[ModelScore]) -> ConsistentChange {
        let free = &models[index_of(models, InverseModel::Homework)];
        let bound = &models[index_of(models, InverseModel::Consistent)];
        let percent: [f64; 3] =
            std::array::from_fn(|j| 100.0 * (bound.cv_rmse[j] / free.cv_rmse[j] - 1.0));
        ConsistentChange {
            percent,
            raises: percent.map(|p| p >= RISE_PERCENT),
        }
    }
}

/// The plain Gaussian process against the parametric models.
pub(super) struct GpFacts {
    pub beats_physical: [bool; 3],
    pub overfits: bool,
}

impl GpFacts {
    /// Where the Gaussian process beats every parametric model, and whether it overfits.
    pub fn of(models: &[ModelScore]) -> GpFacts {
        let gp = &models[index_of(models, InverseModel::GaussianProcess)];
        let beats_physical = std::array::from_fn(|j| {
            models
                .iter()
                .filter(|m| m.model.is_parametric())
                .all(|m| gp.cv_rmse[j] < m.cv_rmse[j])
        });
        GpFacts {
            beats_physical,
            overfits: (0..3).any(|j| gp.train_rmse[j] < OVERFIT_FRACTION * gp.cv_rmse[j]),
        }
    }
}

/// The largest ratio of blocked to random-fold CV RMSE, per kind of model.
pub(super) struct FoldRatios {
    pub flexible: f64,
    pub parametric: f64,
}

impl FoldRatios {
    /// The largest ratio over joints and models, for the Gaussian processes
    /// and for the parametric models.
    pub fn of(models: &[ModelScore]) -> FoldRatios {
        let ratio = |m: &ModelScore| -> f64 {
            (0..3)
                .map(|j| m.cv_rmse[j] / m.cv_rmse_random[j])
                .fold(0.0, f64::max)
        };
        let top = |parametric: bool| {
            models
                .iter()
                .filter(|m| m.model.is_parametric() == parametric)
                .map(ratio)
                .fold(0.0, f64::max)
        };
        FoldRatios {
            flexible: top(false),
            parametric: top(true),
        }
    }

    /// Random folds flatter the flexible models more than the parametric ones.
    pub fn flexible_flattered_most(&self) -> bool {
        self.flexible > self.parametric * (1.0 + TIE_TOLERANCE)
    }
}

/// The semi-parametric model against the best parametric model of each
/// joint, on both fold kinds, and what the friction model (its mean) says
/// about why it does not win; under `spinbot.comparison.semi_parametric`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SemiParametricFacts {
    /// Per joint, the index into `models` of the parametric model with the
    /// lowest blocked CV RMSE.
    pub best_parametric: [usize; 3],
    /// Per joint, its name.
    pub best_parametric_name: [&'static str; 3],
    /// Per joint, its blocked CV RMSE.
    pub best_parametric_cv_rmse: [f64; 3],
    /// Per joint, the parametric model with the lowest random-fold CV RMSE.
    pub best_parametric_random: [usize; 3],
    /// Per joint, its name.
    pub best_parametric_random_name: [&'static str; 3],
    /// Per joint, its random-fold CV RMSE.
    pub best_parametric_cv_rmse_random: [f64; 3],
    /// Per joint, the semi-parametric model wins on held-out blocks ([`Outcome::Wins`]).
    pub wins_blocks: [bool; 3],
    /// Per joint, it ties on held-out blocks.
    pub ties_blocks: [bool; 3],
    /// Per joint, it loses on held-out blocks.
    pub loses_blocks: [bool; 3],
    /// It wins on held-out blocks of every joint.
    pub wins_every_block: bool,
    /// It wins on held-out blocks of some joint.
    pub wins_some_block: bool,
    /// It ties on held-out blocks of some joint.
    pub ties_some_block: bool,
    /// It loses on held-out blocks of some joint.
    pub loses_some_block: bool,
    /// Per joint, the friction model's blocked CV RMSE over its training RMSE.
    pub friction_cv_to_train: [f64; 3],
    /// Per joint, the homework model's, for comparison: a misspecified
    /// model that is as stable.
    pub homework_cv_to_train: [f64; 3],
    /// Per joint, the semi-parametric model does not win on blocks and the
    /// friction model's `friction_cv_to_train` is at most
    /// [`STABLE_RATIO`]: the mean does not overfit (which does not make it
    /// unbiased; [`ResidualFloor`] tells what its residual is).
    pub mean_is_stable: [bool; 3],
    /// `mean_is_stable` on some joint.
    pub mean_is_stable_somewhere: bool,
    /// Per joint, it loses on blocks, does not beat its own mean there, and
    /// the friction model itself loses to the best parametric model: it
    /// inherits the mean's extrapolation error.
    pub inherits_mean_error: [bool; 3],
    /// `inherits_mean_error` on some joint.
    pub inherits_mean_error_somewhere: bool,
    /// Per joint, it does not win on blocks but wins on random folds: it
    /// interpolates but cannot extrapolate.
    pub wins_only_random: [bool; 3],
    /// `wins_only_random` on some joint.
    pub wins_only_random_somewhere: bool,
}

impl SemiParametricFacts {
    /// The facts for `models` (which hold every [`InverseModel`]).
    pub fn of(models: &[ModelScore]) -> SemiParametricFacts {
        let semi = &models[index_of(models, InverseModel::SemiParametric)];
        let mean = &models[index_of(models, InverseModel::Friction)];
        let best_of = |j: usize, key: fn(&ModelScore) -> [f64; 3]| -> usize {
            (0..models.len())
                .filter(|&i| models[i].model.is_parametric())
                .min_by(|&a, &b| key(&models[a])[j].total_cmp(&key(&models[b])[j]))
                .unwrap_or(0)
        };
        let best_parametric: [usize; 3] = std::array::from_fn(|j| best_of(j, |m| m.cv_rmse));
        let best_parametric_random: [usize; 3] =
            std::array::from_fn(|j| best_of(j, |m| m.cv_rmse_random));
        let blocks: [Outcome; 3] = std::array::from_fn(|j| {
            Outcome::of(semi.cv_rmse[j], models[best_parametric[j]].cv_rmse[j])
        });
        let random: [Outcome; 3] = std::array::from_fn(|j| {
            Outcome::of(
                semi.cv_rmse_random[j],
                models[best_parametric_random[j]].cv_rmse_random[j],
            )
        });
        let is = |o: Outcome| blocks.map(|b| b == o);
        let friction_cv_to_train: [f64; 3] =
            std::array::from_fn(|j| mean.cv_rmse[j] / mean.train_rmse[j]);
        let mean_is_stable: [bool; 3] = std::array::from_fn(|j| {
            blocks[j] != Outcome::Wins && mean.cv_rmse[j] <= mean.train_rmse[j] * STABLE_RATIO
        });
        let inherits_mean_error: [bool; 3] = std::array::from_fn(|j| {
            blocks[j] == Outcome::Loses
                && Outcome::of(semi.cv_rmse[j], mean.cv_rmse[j]) != Outcome::Wins
                && Outcome::of(mean.cv_rmse[j], models[best_parametric[j]].cv_rmse[j])
                    == Outcome::Loses
        });
        let wins_only_random: [bool; 3] =
            std::array::from_fn(|j| blocks[j] != Outcome::Wins && random[j] == Outcome::Wins);
        let any = |b: &[bool; 3]| b.iter().any(|&x| x);
        SemiParametricFacts {
            best_parametric,
            best_parametric_name: best_parametric.map(|i| models[i].name),
            best_parametric_cv_rmse: std::array::from_fn(|j| models[best_parametric[j]].cv_rmse[j]),
            best_parametric_random,
            best_parametric_random_name: best_parametric_random.map(|i| models[i].name),
            best_parametric_cv_rmse_random: std::array::from_fn(|j| {
                models[best_parametric_random[j]].cv_rmse_random[j]
            }),
            wins_blocks: is(Outcome::Wins),
            ties_blocks: is(Outcome::Ties),
            loses_blocks: is(Outcome::Loses),
            wins_every_block: is(Outcome::Wins).iter().all(|&w| w),
            wins_some_block: any(&is(Outcome::Wins)),
            ties_some_block: any(&is(Outcome::Ties)),
            loses_some_block: any(&is(Outcome::Loses)),
            friction_cv_to_train,
            homework_cv_to_train: std::array::from_fn(|j| {
                let h = &models[index_of(models, InverseModel::Homework)];
                h.cv_rmse[j] / h.train_rmse[j]
            }),
            mean_is_stable,
            mean_is_stable_somewhere: any(&mean_is_stable),
            inherits_mean_error,
            inherits_mean_error_somewhere: any(&inherits_mean_error),
            wins_only_random,
            wins_only_random_somewhere: any(&wins_only_random),
        }
    }
}

/// The largest magnitude of `values`.
pub(super) fn worst_magnitude(values: &[f64; 3]) -> f64 {
    values.iter().fold(0.0_f64, |w, x| w.max(x.abs()))
}

/// Halving the posterior's subset moves every joint by less than
/// [`HALVING_NEGLIGIBLE`] of its spread.
pub(super) fn halving_is_negligible(change: &[f64; 3]) -> bool {
    worst_magnitude(change) < HALVING_NEGLIGIBLE
}

/// A cross-validated R² of the forward model is acceptable (NaN is not).
pub(super) fn predicts_well(r2: f64) -> bool {
    r2 >= crate::spinbot::learning::R2_ACCEPTABLE
}

/// The forward fit's masses and gravity are all positive.
pub(super) fn constants_plausible(fit: &ForwardFit) -> bool {
    fit.m1 > 0.0 && fit.m2 > 0.0 && fit.g > 0.0
}

/// Relative errors of `[m1, m2, g]` all within
/// [`crate::spinbot::learning::G_RELATIVE_TOLERANCE`].
pub(super) fn recovers_truth(relative_error: &[f64; 3]) -> bool {
    worst_magnitude(relative_error) <= crate::spinbot::learning::G_RELATIVE_TOLERANCE
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A score with these blocked, random-fold and training RMSEs on every joint.
    fn scored(model: InverseModel, cv: f64, random: f64, train: f64) -> ModelScore {
        ModelScore {
            model,
            name: model.name(),
            parameters: model.parameters(),
            effective_dof: [model.parameters() as f64; 3],
            cv_rmse: [cv; 3],
            cv_nrmse: [cv; 3],
            cv_r2: [0.9; 3],
            cv_rmse_random: [random; 3],
            cv_nrmse_random: [random; 3],
            cv_r2_random: [0.9; 3],
            train_rmse: [train; 3],
            rank_deficient_folds: 0,
            rank_deficient: false,
            rank_deficient_in_one_fold: false,
            first_rank_deficient_fold: None,
            first_rank_deficient_seconds: None,
            one_sign_joints: [false; 3],
            one_sign_somewhere: false,
        }
    }

    /// Scores of every model in [`InverseModel::ALL`] order, from `(cv, random, train)`.
    fn all(scores: [(f64, f64, f64); 6]) -> Vec<ModelScore> {
        InverseModel::ALL
            .iter()
            .zip(scores)
            .map(|(&m, (cv, r, t))| scored(m, cv, r, t))
            .collect()
    }

    #[test]
    fn outcomes_respect_the_tie_tolerance() {
        assert_eq!(Outcome::of(1.0, 1.0 + 2.0 * TIE_TOLERANCE), Outcome::Wins);
        assert_eq!(Outcome::of(1.0, 1.0 + 0.5 * TIE_TOLERANCE), Outcome::Ties);
        assert_eq!(Outcome::of(1.0 + 0.5 * TIE_TOLERANCE, 1.0), Outcome::Ties);
        assert_eq!(Outcome::of(1.0 + 2.0 * TIE_TOLERANCE, 1.0), Outcome::Loses);
    }

    #[test]
    fn winners_know_their_runner_up_and_the_ties() {
        let models = all([
            (3.0, 3.0, 3.0),
            (2.0, 2.0, 2.0),
            (1.0, 1.0, 1.0),
            (3.0, 3.0, 3.0),
            (1.02, 0.5, 0.4),
            (1.5, 1.0, 1.0),
        ]);
        let w = Winners::of(&models, &[2; 3]);
        assert_eq!(w.best_cv_rmse, [1.0; 3]);
        assert_eq!(w.homework_is_best, [false; 3]);
        assert_eq!(w.homework_ties_best, [false; 3]);
        assert_eq!(w.runner_up, [4; 3]);
        assert_eq!(w.runner_up_ties, [true; 3]);
        let models = all([
            (1.0, 1.0, 1.0),
            (1.2, 1.0, 1.0),
            (1.3, 1.0, 1.0),
            (1.3, 1.0, 1.0),
            (1.3, 1.0, 1.0),
            (1.3, 1.0, 1.0),
        ]);
        let w = Winners::of(&models, &[0; 3]);
        assert_eq!(w.homework_is_best, [true; 3]);
        assert_eq!(w.runner_up, [1; 3]);
        assert_eq!(w.runner_up_ties, [false; 3], "1.2 is beyond the tie");
    }

    #[test]
    fn the_constraints_raise_an_error_from_half_a_percent() {
        let mut models = all([(2.0, 1.0, 1.0); 6]);
        models[3].cv_rmse = [2.0 * 1.33, 2.0 * 1.004, 2.0 * 0.86];
        let c = ConsistentChange::of(&models);
        assert!((c.percent[0] - 33.0).abs() < 1e-9);
        assert!((c.percent[2] + 14.0).abs() < 1e-9);
        assert_eq!(c.raises, [true, false, false]);
    }

    #[test]
    fn a_gaussian_process_beats_the_physics_only_below_every_parametric_model() {
        let mut models = all([(2.0, 1.0, 1.0); 6]);
        models[4].cv_rmse = [1.0, 2.0, 3.0];
        models[4].train_rmse = [0.6, 1.0, 1.6];
        let g = GpFacts::of(&models);
        assert_eq!(g.beats_physical, [true, false, false]);
        assert!(
            !g.overfits,
            "every training error is at least half the CV error"
        );
        models[4].train_rmse[2] = 1.4;
        assert!(GpFacts::of(&models).overfits);
    }

    #[test]
    fn fold_ratios_separate_flexible_from_parametric_models() {
        let mut models = all([(2.0, 1.6, 1.0); 6]);
        models[5].cv_rmse_random = [0.1, 2.0, 2.0];
        let r = FoldRatios::of(&models);
        assert!((r.flexible - 20.0).abs() < 1e-9);
        assert!((r.parametric - 1.25).abs() < 1e-9);
        assert!(r.flexible_flattered_most());
        let r = FoldRatios::of(&all([(2.0, 1.6, 1.0); 6]));
        assert!(!r.flexible_flattered_most(), "equal ratios");
    }

    #[test]
    fn a_semi_parametric_model_that_wins_every_block_needs_no_reason() {
        let models = all([
            (3.0, 3.0, 3.0),
            (2.0, 2.0, 2.0),
            (1.0, 1.0, 0.5),
            (3.0, 3.0, 3.0),
            (2.0, 1.0, 0.5),
            (0.5, 0.5, 0.1),
        ]);
        let s = SemiParametricFacts::of(&models);
        assert!(s.wins_every_block && s.wins_some_block);
        assert!(!s.ties_some_block && !s.loses_some_block);
        assert_eq!(s.best_parametric, [2; 3]);
        assert_eq!(s.best_parametric_name[0], "friction model");
        assert!(!s.mean_is_stable_somewhere);
        assert!(!s.inherits_mean_error_somewhere && !s.wins_only_random_somewhere);
    }

    #[test]
    fn a_semi_parametric_model_on_noise_ties_and_one_that_inherits_its_mean_loses() {
        // The friction model predicts held-out blocks as well as its training data.
        let mut models = all([
            (3.0, 3.0, 3.0),
            (2.0, 2.0, 2.0),
            (1.0, 1.0, 0.99),
            (3.0, 3.0, 3.0),
            (2.0, 1.0, 0.5),
            (1.0, 0.5, 0.9),
        ]);
        let s = SemiParametricFacts::of(&models);
        assert_eq!(s.ties_blocks, [true; 3]);
        assert_eq!(s.mean_is_stable, [true; 3]);
        assert_eq!(
            s.wins_only_random, [true; 3],
            "0.5 against the friction's 1.0"
        );
        assert_eq!(s.best_parametric_random_name[0], "friction model");
        // Joint 1: the friction mean extrapolates badly; the per-joint model is best.
        models[2].cv_rmse[0] = 3.4;
        models[5].cv_rmse[0] = 3.4;
        let s = SemiParametricFacts::of(&models);
        assert_eq!(s.best_parametric[0], 1);
        assert_eq!(s.loses_blocks, [true, false, false]);
        assert_eq!(s.inherits_mean_error, [true, false, false]);
        assert!(!s.mean_is_stable[0], "3.4 is far above the training 0.99");
        assert!(s.ties_some_block && s.loses_some_block && !s.wins_some_block);
    }

    #[test]
    fn the_forward_model_s_facts_have_their_thresholds() {
        let r2 = crate::spinbot::learning::R2_ACCEPTABLE;
        assert!(predicts_well(r2) && !predicts_well(r2 - 0.01) && !predicts_well(f64::NAN));
        let fit = |m1: f64| ForwardFit {
            psi: [0.0; 3],
            m1,
            m2: 1.0,
            g: 9.81,
        };
        assert!(constants_plausible(&fit(0.5)) && !constants_plausible(&fit(-1.6)));
        let tol = crate::spinbot::learning::G_RELATIVE_TOLERANCE;
        assert!(recovers_truth(&[0.0, -0.9 * tol, 0.5 * tol]));
        assert!(!recovers_truth(&[0.0, -1.1 * tol, 0.0]));
        assert!((worst_magnitude(&[0.1, -7.54, 2.0]) - 7.54).abs() < 1e-12);
        assert!(halving_is_negligible(&[0.009, 0.0, 0.001]));
        assert!(!halving_is_negligible(&[0.0, 0.011, 0.0]));
    }
}
