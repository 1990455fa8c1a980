//! The series of the DMP figures `dmp-q1/2` (with the reproduction's error
//! under it), `dmp-goal-q1/2` and `dmp-tau-q1/2` (Problem 2.2 c–e, the
//! latter with the reproduction at τ = 1 beside the new τ), one CSV-like
//! table per figure.

use super::{FigureData, GOAL_VARIANTS, Line, LineKind, TAU_VARIANTS};
use crate::course::imitation::Demonstration;
use crate::dmp::{Dmp, Rollout};
use crate::report::prose::vector;

pub(super) fn figures(
    demo: &Demonstration,
    dmp: &Dmp,
    reproduction: &Rollout,
    goal_runs: &[Rollout],
    tau_runs: &[Rollout],
) -> Vec<FigureData> {
    let dof = dmp.n_dof();
    let n = demo.t.len();
    let line = |name: String, label: String, kind, values: Vec<f64>| Line {
        name,
        label,
        kind,
        values,
    };
    let demo_line = |j: usize| {
        line(
            "demonstration".into(),
            "demonstration".into(),
            LineKind::Demonstration,
            demo.q[j].clone(),
        )
    };
    let figure = |id: String, title: String, j: usize, lines: Vec<Line>| FigureData {
        id,
        title,
        x_label: "t [s]".into(),
        y_label: format!("q{} [rad]", crate::report::prose::subscript(j + 1)),
        t: demo.t.clone(),
        lines,
    };
    let mut out = Vec::new();
    for j in 0..dof {
        out.push(figure(
            format!("dmp-q{}", j + 1),
            format!("Joint {}: demonstration and DMP reproduction", j + 1),
            j,
            vec![
                demo_line(j),
                line(
                    "reproduction".into(),
                    "DMP reproduction".into(),
                    LineKind::Rollout,
                    reproduction.q[j].clone(),
                ),
                line(
                    "error".into(),
                    "reproduction − demonstration".into(),
                    LineKind::Error,
                    reproduction.q[j]
                        .iter()
                        .zip(&demo.q[j])
                        .map(|(r, d)| r - d)
                        .collect(),
                ),
            ],
        ));
    }
    for j in 0..dof {
        let mut lines = vec![demo_line(j)];
        for (goal, run) in GOAL_VARIANTS.iter().zip(goal_runs) {
            lines.push(line(
                format!("rollout_g_{}_{}", goal[0], goal[1]),
                format!("g = {}", vector(goal)),
                LineKind::Rollout,
                run.q[j].clone(),
            ));
        }
        for goal in GOAL_VARIANTS {
            lines.push(line(
                format!("goal_g_{}_{}", goal[0], goal[1]),
                "goals".into(),
                LineKind::Goal,
                vec![goal[j]; n],
            ));
        }
        out.push(figure(
            format!("dmp-goal-q{}", j + 1),
            format!("Joint {}: conditioning on the final position", j + 1),
            j,
            lines,
        ));
    }
    for j in 0..dof {
        let mut lines = vec![
            demo_line(j),
            line(
                format!("rollout_tau_{}", dmp.tau()),
                format!("τ = {} (reproduction)", dmp.tau()),
                LineKind::Rollout,
                reproduction.q[j].clone(),
            ),
        ];
        for (tau, run) in TAU_VARIANTS.iter().zip(tau_runs) {
            lines.push(line(
                format!("rollout_tau_{tau}"),
                format!("τ = {tau}"),
                LineKind::Rollout,
                run.q[j].clone(),
            ));
        }
        lines.push(line(
            "goal".into(),
            "goal".into(),
            LineKind::Goal,
            vec![dmp.goal()[j]; n],
        ));
        out.push(figure(
            format!("dmp-tau-q{}", j + 1),
            format!("Joint {}: temporal modulation", j + 1),
            j,
            lines,
        ));
    }
    out
}
