//! The DMP figures of Problem 2.2 c–e: `dmp-q1/2` (demonstration and
//! reproduction, with the reproduction's error in a panel under it),
//! `dmp-goal-q1/2` (the new goals) and `dmp-tau-q1/2` (the new time scales,
//! beside the reproduction at τ = 1).

use super::goal_label;
use crate::exhibits::plot::{Figure, Panel, Style};
use crate::exhibits::prose::subscript;
use rlbook::course::imitation::Demonstration;
use rlbook::dmp::{Dmp, GOAL_VARIANTS, Rollout, TAU_VARIANTS};

/// Label of the horizontal axis of every DMP figure.
pub(super) const TIME_LABEL: &str = "t [s]";
/// Unit of the joint angles.
pub(super) const ANGLE_UNIT: &str = "[rad]";

pub(super) fn figures(
    demo: &Demonstration,
    dmp: &Dmp,
    reproduction: &Rollout,
    goal_runs: &[Rollout],
    tau_runs: &[Rollout],
) -> Vec<Figure> {
    let dof = dmp.n_dof();
    let n = demo.t.len();
    // The demonstration is drawn solid in the first colour, rollouts dashed
    // in the next ones, goals as grey references.
    let with_demo = |id: String, title: String, j: usize| {
        Figure::new(
            &id,
            &title,
            TIME_LABEL,
            &format!("q{} {ANGLE_UNIT}", subscript(j + 1)),
            demo.t.clone(),
        )
        .line(
            "demonstration",
            demo.q[j].clone(),
            "demonstration",
            Style::solid(0),
        )
    };
    let mut out = Vec::new();
    for j in 0..dof {
        let error = reproduction.q[j]
            .iter()
            .zip(&demo.q[j])
            .map(|(r, d)| r - d)
            .collect();
        let error_label = "reproduction − demonstration";
        out.push(
            with_demo(
                format!("dmp-q{}", j + 1),
                format!("Joint {}: demonstration and DMP reproduction", j + 1),
                j,
            )
            .line(
                "reproduction",
                reproduction.q[j].clone(),
                "DMP reproduction",
                Style::dashed(1),
            )
            .data("error", error)
            .panel(
                Panel::new(&format!("error {ANGLE_UNIT}"))
                    .level(0.0, None, Style::reference())
                    .draw("error", Some(error_label), Style::solid(2)),
            ),
        );
    }
    for j in 0..dof {
        let mut fig = with_demo(
            format!("dmp-goal-q{}", j + 1),
            format!("Joint {}: conditioning on the final position", j + 1),
            j,
        );
        for (i, (goal, run)) in GOAL_VARIANTS.iter().zip(goal_runs).enumerate() {
            fig = fig.line(
                &format!("rollout_g_{}_{}", goal[0], goal[1]),
                run.q[j].clone(),
                &goal_label(goal),
                Style::dashed(i + 1),
            );
        }
        for goal in GOAL_VARIANTS {
            fig = fig.line(
                &format!("goal_g_{}_{}", goal[0], goal[1]),
                vec![goal[j]; n],
                "goals",
                Style::reference(),
            );
        }
        out.push(fig);
    }
    for j in 0..dof {
        let mut fig = with_demo(
            format!("dmp-tau-q{}", j + 1),
            format!("Joint {}: temporal modulation", j + 1),
            j,
        )
        .line(
            &format!("rollout_tau_{}", dmp.tau()),
            reproduction.q[j].clone(),
            &format!("τ = {} (reproduction)", dmp.tau()),
            Style::dashed(1),
        );
        for (i, (tau, run)) in TAU_VARIANTS.iter().zip(tau_runs).enumerate() {
            fig = fig.line(
                &format!("rollout_tau_{tau}"),
                run.q[j].clone(),
                &format!("τ = {tau}"),
                Style::dashed(i + 2),
            );
        }
        out.push(fig.line("goal", vec![dmp.goal()[j]; n], "goal", Style::reference()));
    }
    out
}
