//! The pendulum chapter's exhibits of what the torque limit does to each
//! path: the torque budget at the instant that sets the uniform slowdown
//! (table `pendulum-budget`), that slowdown against the limit
//! (`pendulum-limit-sweep`), and the fastest timing under the limit
//! (table and figure `pendulum-time-optimal`, its torques
//! `pendulum-time-optimal-torques`), from [`rlbook::pendulum::limits`].

use super::figures::{cell, pair, torques};
use super::label;
use crate::exhibits::plot::{Figure, Style};
use crate::exhibits::prose::{Notation, Place, number};
use crate::exhibits::table::{Align, Table};
use rlbook::pendulum::limits::{LimitPoint, PREDICTED_TAU_MIN, TimeOptimalRun};
use rlbook::pendulum::{FeasibleRun, PendulumResults};

/// The feasible runs of the paths (not the `τ` variants that replay one).
fn paths(report: &PendulumResults) -> impl Iterator<Item = &FeasibleRun> {
    report
        .feasible
        .iter()
        .filter(|r| r.path_of == r.name && r.feasible)
}

/// The time-optimal runs of the paths that have a verified timing (not the
/// `τ` variants that replay one).
fn timed_paths(report: &PendulumResults) -> impl Iterator<Item = &TimeOptimalRun> {
    report
        .time_optimal
        .iter()
        .filter(|r| r.path_of == r.name && r.feasible)
}

/// A slowdown, or "none" where no `τ` suffices.
fn times(s: Option<f64>) -> String {
    s.map_or("none".to_string(), |s| cell(s, Notation::Decimals(1)))
}

/// Table `pendulum-budget`: per path, the torque at the binding instant
/// split by part (which of friction and inertia takes more the chapter
/// says), and what the slowdown would be without friction or without
/// inertia.
pub fn budget_table(report: &PendulumResults) -> Table {
    let mut t = Table::new("pendulum-budget");
    for heading in [
        "path",
        "binding instant $t$ [s], joint",
        "gravity [N\u{a0}m]",
        "friction [N\u{a0}m]",
        "inertia and Coriolis [N\u{a0}m]",
        "times slower",
        "without friction",
        "without inertia",
    ] {
        t = t.column(heading, Align::Right);
    }
    for r in paths(report) {
        let Some(l) = &r.limits else { continue };
        let b = &l.budget;
        t.push(vec![
            label(&r.name),
            format!(
                "{}, {}",
                cell(b.phase_time, Notation::Decimals(3)),
                b.joint + 1
            ),
            cell(b.gravity, Notation::Decimals(3)),
            cell(b.friction, Notation::Decimals(3)),
            cell(b.inertia, Notation::Decimals(3)),
            cell(l.slowdown, Notation::Decimals(1)),
            times(l.slowdown_without_friction),
            times(l.slowdown_without_inertia),
        ]);
    }
    t
}

/// Table `pendulum-time-optimal`: per path, the fastest timing's run
/// against the uniform slowdown's.
pub fn time_optimal_table(report: &PendulumResults) -> Table {
    let mut t = Table::new("pendulum-time-optimal")
        .column("path", Align::Left)
        .column("motion [s]", Align::Right)
        .column("horizon [s]", Align::Right)
        .column("uniform slowdown's horizon [s]", Align::Right)
        .column("times sooner", Align::Right)
        .column("peak torque $u_1$, $u_2$ [N\u{a0}m]", Align::Right)
        .column("RMSE $q_1$, $q_2$ [rad]", Align::Right);
    for r in timed_paths(report) {
        t.push(vec![
            label(&r.name),
            cell(r.duration, Notation::Decimals(1)),
            cell(r.horizon, Notation::Decimals(1)),
            cell(r.uniform_horizon, Notation::Decimals(1)),
            cell(r.speedup, Notation::Decimals(1)),
            pair(r.peak_torque, Notation::Decimals(2)),
            pair(r.rmse, Notation::Scientific(1)),
        ]);
    }
    t
}

/// Label of the slowdown axis.
const SLOWDOWN_LABEL: &str = "log₁₀(times slower) [–]";

/// Figure `pendulum-limit-sweep`: each path's uniform slowdown against the
/// torque limit; where no `τ` down to [`PREDICTED_TAU_MIN`] suffices the
/// curve stands at that bound.
fn limit_sweep(report: &PendulumResults) -> Option<Figure> {
    let first = paths(report).find_map(|r| r.limits.as_ref())?;
    let x: Vec<f64> = first.curve.iter().map(|p| p.limit).collect();
    let bound = (1.0 / PREDICTED_TAU_MIN).log10();
    let mut fig = Figure::new(
        "pendulum-limit-sweep",
        &format!(
            "How many times slower than the demonstration each path must run, against the \
             torque limit on both joints (the arm's is {} N m)",
            number(
                report.arm.arm.torque_limit[0],
                Notation::Shortest,
                Place::Plain
            )
        ),
        "torque limit [N m]",
        SLOWDOWN_LABEL,
        x,
    )
    .x_name("limit");
    for (i, r) in paths(report).enumerate() {
        let Some(l) = &r.limits else { continue };
        let y = l
            .curve
            .iter()
            .map(|p: &LimitPoint| p.slowdown.map_or(bound, f64::log10))
            .collect();
        fig = fig.line(&r.name, y, &label(&r.name), Style::solid(i + 1));
    }
    Some(fig.level(
        bound,
        &format!(
            "search bound ({} times slower)",
            number(
                1.0 / PREDICTED_TAU_MIN,
                Notation::Scientific(0),
                Place::Plain
            )
        ),
        Style::reference(),
    ))
}

/// Figure `pendulum-time-optimal`: the fastest timing's path speed along
/// each path (solid) and the uniform slowdown's (dashed, same colour).
fn time_optimal(report: &PendulumResults) -> Option<Figure> {
    let runs: Vec<_> = timed_paths(report).collect();
    let first = runs.first()?;
    let dt = report.control.control_dt;
    let s: Vec<f64> = (0..first.speed.len()).map(|k| k as f64 * dt).collect();
    let mut fig = Figure::new(
        "pendulum-time-optimal",
        "Path speed of each path's fastest timing (solid) and of its uniform slowdown (dashed)",
        "path time s [s]",
        "path speed ṡ [–]",
        s,
    )
    .x_name("s");
    for (i, r) in runs.iter().enumerate() {
        fig = fig.line(
            &r.name,
            r.speed.clone(),
            &label(&r.name),
            Style::solid(i + 1),
        );
        if let Some(tau) = report
            .feasible
            .iter()
            .find(|f| f.name == r.name)
            .and_then(|f| f.tau)
        {
            fig = fig.level(
                tau,
                &format!("{} uniform", label(&r.name)),
                Style::dashed(i + 1),
            );
        }
    }
    Some(fig)
}

/// The figures of this part of the chapter, in chapter order.
pub(super) fn figures(report: &PendulumResults) -> Vec<Figure> {
    let mut out: Vec<Figure> = [limit_sweep(report), time_optimal(report)]
        .into_iter()
        .flatten()
        .collect();
    if let Some(r) = report.time_optimal.first().filter(|r| r.feasible) {
        out.push(torques(
            "pendulum-time-optimal-torques",
            &format!(
                "Applied torques of the {} played with its fastest timing, and the limits",
                label(&r.name)
            ),
            &r.torque_t,
            &r.torque,
            report.arm.arm.torque_limit[0],
        ));
    }
    out
}
