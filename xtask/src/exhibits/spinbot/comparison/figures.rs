//! The comparison's figure and tables: the cross-validated errors of every
//! model per joint (`spinbot-models`, figure and table), their R²
//! (`spinbot-models-r2`), and the forward model's figures and table
//! (`spinbot-forward-1` … `-3`, `spinbot-forward`).

use crate::exhibits::plot::{Figure, Style};
use crate::exhibits::prose::{Notation, Place, fixed, number, significant};
use crate::exhibits::spinbot::{
    ACCELERATION_SYMBOLS, ACCELERATION_UNITS, FORCE_SYMBOLS, FORCE_UNITS, measured_vs_predicted,
};
use crate::exhibits::table::{Align, Table};
use rlbook::spinbot::comparison::{ComparisonResults, ForwardModel, ModelScore};
use rlbook::spinbot::data::SpinbotData;

/// The title of the forward model's figure of joint `j` (1 to 3).
fn forward_title(j: usize) -> String {
    format!("Acceleration of q{j}: logged and predicted by the forward model (held-out folds)")
}
/// Their vertical axes.
const FORWARD_AXES: [&str; 3] = ["q̈₁ [m/s²]", "q̈₂ [rad/s²]", "q̈₃ [m/s²]"];

/// Figures `spinbot-forward-1` … `-3`: the measured accelerations and the
/// held-out predictions.
pub(super) fn forward_figures(forward: &ForwardModel, data: &SpinbotData) -> Vec<Figure> {
    let t = data.time();
    (0..3)
        .map(|j| {
            measured_vs_predicted(
                &format!("spinbot-forward-{}", j + 1),
                &forward_title(j + 1),
                FORWARD_AXES[j],
                t.clone(),
                (data.qdd()[j].clone(), forward.held_out[j].clone()),
                "forward model, held-out fold",
            )
        })
        .collect()
}

/// Table `spinbot-forward`: per joint the cross-validated RMSE and R² of
/// the accelerations and the R² on the training data.
pub(super) fn forward_table(forward: &ForwardModel) -> Table {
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
                cell(forward.cv_rmse[j], Notation::Significant(3)),
                ACCELERATION_UNITS[j]
            ),
            cell(forward.cv_r2[j], Notation::Decimals(3)),
            cell(forward.train_r2[j], Notation::Decimals(3)),
        ]);
    }
    t
}

/// Table `spinbot-floor`: per joint the noise of the logged acceleration,
/// the residual it predicts (all of it, and the accelerations' part), and
/// the friction model's residuals on its training samples and on held-out
/// blocks.
pub(super) fn floor_table(report: &ComparisonResults) -> Table {
    let f = &report.comparison.floor;
    let mut t = Table::new("spinbot-floor")
        .column("joint", Align::Left)
        .column("noise of $\\ddot q_j$", Align::Right)
        .column("predicted floor", Align::Right)
        .column("from $\\ddot q$ alone", Align::Right)
        .column("friction model, training", Align::Right)
        .column("friction model, CV blocks", Align::Right)
        .column("training / predicted", Align::Right);
    let with_unit = |x: f64, unit: &str| format!("{} {unit}", significant(x, 3));
    for j in 0..3 {
        t.push(vec![
            FORCE_SYMBOLS[j].to_string(),
            with_unit(f.noise_qdd[j], ACCELERATION_UNITS[j]),
            with_unit(f.predicted[j], FORCE_UNITS[j]),
            with_unit(f.from_accelerations[j], FORCE_UNITS[j]),
            with_unit(f.measured_train[j], FORCE_UNITS[j]),
            with_unit(f.measured_cv[j], FORCE_UNITS[j]),
            fixed(f.ratio[j], 2),
        ]);
    }
    t
}

/// Figure `spinbot-models`: each model's cross-validated RMSE per joint
/// relative to the signal's spread, on a log scale, models numbered as in
/// the tables.
pub(super) fn scores_figure(models: &[ModelScore]) -> Figure {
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

/// Table `spinbot-models`: per model its parameters and effective degrees
/// of freedom and the cross-validated RMSE per joint on contiguous blocks
/// and on random folds, the best of each column in bold.
pub fn comparison_table(report: &ComparisonResults) -> Table {
    score_table(
        report,
        "spinbot-models",
        "CV RMSE",
        ["[N]", "[N\u{a0}m]", "[N]"],
        |m| m.cv_rmse,
        |m| m.cv_rmse_random,
        |v| significant(v, 3),
        true,
        true,
    )
}

/// Table `spinbot-models-r2`: the cross-validated R² of both fold kinds,
/// same layout without the models' sizes.
pub fn r2_table(report: &ComparisonResults) -> Table {
    score_table(
        report,
        "spinbot-models-r2",
        "CV $R^2$",
        ["", "", ""],
        |m| m.cv_r2,
        |m| m.cv_r2_random,
        |v| fixed(v, 3),
        false,
        false,
    )
}

/// A model's effective degrees of freedom per joint: one number when the
/// joints share them (a linear model's rank), else the three, to one
/// decimal.
fn effective_dof(dof: &[f64; 3]) -> String {
    if dof.iter().all(|&d| d == dof[0] && d.fract() == 0.0) {
        fixed(dof[0], 0)
    } else {
        dof.map(|d| fixed(d, 1)).join(", ")
    }
}

#[allow(clippy::too_many_arguments)]
fn score_table(
    report: &ComparisonResults,
    id: &str,
    what: &str,
    units: [&str; 3],
    blocks: fn(&ModelScore) -> [f64; 3],
    random: fn(&ModelScore) -> [f64; 3],
    show: fn(f64) -> String,
    lowest_best: bool,
    with_sizes: bool,
) -> Table {
    // The models' sizes stand in the RMSE table only: a second table of as
    // many columns would not fit a printed page's column.
    let mut t = Table::new(id)
        .column("#", Align::Right)
        .column("model", Align::Left);
    if with_sizes {
        t = t.column(
            "parameters (effective dof $u_1$, $u_2$, $u_3$)",
            Align::Right,
        );
    }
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
        let mut row = vec![(i + 1).to_string(), m.name.to_string()];
        if with_sizes {
            row.push(format!(
                "{} ({})",
                m.parameters,
                effective_dof(&m.effective_dof)
            ));
        }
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
