//! The model comparison's exhibits and names (beyond Problem 2.1 f and g):
//! the figure and tables of the cross-validated errors, the forward
//! model's figures and table ([`figures`]), and the names of the Gaussian
//! processes' inputs, from [`rlbook::spinbot::comparison`]'s results. The
//! chapter words its verdicts itself, from the facts of those results.

mod figures;

pub use figures::{comparison_table, r2_table};

use crate::exhibits::Exhibits;
use rlbook::spinbot::comparison::{ComparisonResults, ForwardModel};
use rlbook::spinbot::data::SpinbotData;
use serde_json::{Value, json};

/// Names of the Gaussian processes' nine inputs, in TeX, in the order of
/// their lengthscales.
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

/// Figure `spinbot-models` and the tables `spinbot-models`,
/// `spinbot-models-r2` and `spinbot-floor`, in chapter order.
pub fn exhibits(report: &ComparisonResults) -> Exhibits {
    Exhibits {
        figures: vec![figures::scores_figure(&report.models)],
        drawings: Vec::new(),
        tables: vec![
            comparison_table(report),
            r2_table(report),
            figures::floor_table(report),
        ],
    }
}

/// The comparison's names under `spinbot` ([`crate::exhibits::overlay`]):
/// the Gaussian processes' inputs, and per joint the input the residual
/// Gaussian process depends on most (its shortest lengthscale). The chapter
/// words every verdict itself, from the facts of the library's results.
pub fn prose(report: &ComparisonResults) -> Value {
    let c = &report.comparison;
    let main_input = c.gp.residual_lengthscales.clone().map(|l| {
        let i = (0..l.len())
            .min_by(|&a, &b| l[a].total_cmp(&l[b]))
            .unwrap_or(0);
        GP_INPUT_NAMES[i]
    });
    json!({
        "comparison": {
            "gp": {
                "inputs": GP_INPUT_NAMES,
                "residual_main_input": main_input,
            },
        },
    })
}

/// The forward model's figures `spinbot-forward-1` … `-3` and its table
/// `spinbot-forward`.
pub fn forward_exhibits(forward: &ForwardModel, data: &SpinbotData) -> Exhibits {
    Exhibits {
        figures: figures::forward_figures(forward, data),
        drawings: Vec::new(),
        tables: vec![figures::forward_table(forward)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rlbook::spinbot::comparison::{InverseModel, evaluate, forward_model};
    use rlbook::spinbot::data::SpinbotParameters;
    use rlbook::spinbot::sim::{SimConfig, inverse_dynamics, simulate_data};

    #[test]
    fn every_joint_is_judged_and_the_tables_mark_each_column_s_best() {
        let data = simulate_data(&SimConfig::ideal()).unwrap();
        let r = evaluate(&data).unwrap();
        let words = prose(&r);
        let c = &r.comparison;
        for j in 0..3 {
            assert_ne!(c.runner_up[j], c.best[j], "joint {j}");
            assert!(c.runner_up_cv_rmse[j] >= c.best_cv_rmse[j], "joint {j}");
            assert_eq!(c.best_cv_rmse[j], r.models[c.best[j]].cv_rmse[j]);
        }
        assert_eq!(words["comparison"]["gp"]["inputs"][8], "$\\ddot q_3$");
        let table = comparison_table(&r).to_markdown();
        assert_eq!(table.lines().count(), 2 + InverseModel::ALL.len());
        assert_eq!(
            table.matches("**").count(),
            2 * 6,
            "one bold cell per joint and fold kind"
        );
        let forward = forward_model(&data).unwrap();
        assert_eq!(
            forward_exhibits(&forward, &data).figures[2].id,
            "spinbot-forward-3"
        );
        assert!(
            forward.truth_known && forward.recovers_truth,
            "{:?}",
            forward.truth_relative_error
        );
    }

    #[test]
    fn on_the_homework_s_physics_the_semi_parametric_model_does_not_win() {
        // Forces of exactly the homework's physics plus white noise: no
        // systematic residual exists for the Gaussian process to learn.
        let p = SpinbotParameters {
            m1: 2.0,
            m2: 1.0,
            g: 9.81,
        };
        let sim = simulate_data(&SimConfig::default()).unwrap();
        let mut rng = rlbook::course::numpy::RandomState::new(3);
        let mut u: [Vec<f64>; 3] = Default::default();
        for k in 0..sim.len() {
            let at = |s: &[Vec<f64>; 3]| [s[0][k], s[1][k], s[2][k]];
            let f = inverse_dynamics(&p, at(sim.q()), at(sim.qd()), at(sim.qdd()));
            for j in 0..3 {
                u[j].push(f[j]);
            }
        }
        for uj in &mut u {
            for v in uj.iter_mut() {
                *v += 0.1 * rng.standard_normal();
            }
        }
        let data = SpinbotData::new(
            sim.q().clone(),
            sim.qd().clone(),
            sim.qdd().clone(),
            u,
            None,
        )
        .unwrap();
        let semi = evaluate(&data).unwrap().comparison.semi_parametric;
        assert!(!semi.wins_every_block, "{semi:?}");
    }
}
