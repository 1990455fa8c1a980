//! The pendulum chapter's figures, drawings and table: the tracking of
//! every variant per joint (`pendulum-tracking-q1/2`), the plain variant's
//! torques (`pendulum-torques`), the slowed feasible run
//! (`pendulum-feasible`, `pendulum-feasible-torques`), the table of
//! feasible time scalings (`pendulum-feasible`), and the arm drawn as a
//! strip of stick figures (`pendulum-strip`) and animated per variant
//! (`pendulum-anim-NAME`).

use super::{anim, label};
use crate::exhibits::plot::{Figure, Style};
use crate::exhibits::prose::{Notation, Place, Sci, number, subscript};
use crate::exhibits::table::{Align, Table};
use crate::exhibits::{Drawing, Exhibits};
use rlbook::pendulum::{FeasibleSeries, PendulumResults, VariantSeries};

/// Label of the horizontal axis of every pendulum figure over time.
const TIME_LABEL: &str = "t [s]";
/// Label of the vertical axis of the torque figures.
const TORQUE_LABEL: &str = "u [N m]";
/// Label of the vertical axis of the angle figures.
const ANGLE_LABEL: &str = "q [rad]";
/// Stick figures in the strip of the plain variant.
const STRIP_FRAMES: usize = 10;
/// Frame rate of the animations, 1/s.
const ANIMATION_FPS: f64 = 50.0;
/// Legend of the torque limits.
const LIMIT_LABEL: &str = "torque limit";

/// Everything the chapter shows, in chapter order.
pub(super) fn exhibits(report: &PendulumResults) -> Exhibits {
    let mut figures: Vec<Figure> = (0..2).map(|joint| tracking(report, joint)).collect();
    figures.push(torques(
        "pendulum-torques",
        "Applied torques of the plain variant and the torque limits",
        &report.t,
        &report.series[0].tau_applied,
        report.arm.arm.torque_limit[0],
    ));
    if let Some(f) = &report.feasible_series {
        figures.extend(feasible(report, f));
    }
    figures.extend(super::limits::figures(report));
    Exhibits {
        figures,
        drawings: drawings(report),
        tables: vec![
            variants_table(report),
            gains_table(report),
            feasible_table(report),
            super::limits::budget_table(report),
            super::limits::time_optimal_table(report),
        ],
    }
}

/// Figure `pendulum-tracking-qJ`: every variant's arm (solid) and reference
/// (dashed, same colour) for one joint.
fn tracking(report: &PendulumResults, joint: usize) -> Figure {
    let mut fig = Figure::new(
        &format!("pendulum-tracking-q{}", joint + 1),
        &format!(
            "Joint {}: the simulated arm (solid) and its DMP reference (dashed, same colour), ±{} N m",
            joint + 1,
            report.arm.arm.torque_limit[joint]
        ),
        TIME_LABEL,
        &format!("q{} [rad]", subscript(joint + 1)),
        report.t.clone(),
    );
    for (i, (v, s)) in report.variants.iter().zip(&report.series).enumerate() {
        let reference = format!("{}_ref", v.name);
        fig = fig
            .data(&reference, s.q_ref[joint].clone())
            .draw(
                &reference,
                None,
                Style {
                    width: 1,
                    ..Style::dashed(i + 1)
                },
            )
            .line(
                &v.name,
                s.q[joint].clone(),
                &label(&v.name),
                Style::solid(i + 1),
            );
    }
    fig
}

/// Applied torques of both joints against the limits `±limit`.
pub(super) fn torques(id: &str, title: &str, t: &[f64], tau: &[Vec<f64>], limit: f64) -> Figure {
    Figure::new(id, title, TIME_LABEL, TORQUE_LABEL, t.to_vec())
        .line("tau1", tau[0].clone(), "u₁ (shoulder)", Style::solid(1))
        .line("tau2", tau[1].clone(), "u₂ (elbow)", Style::solid(2))
        .level(limit, LIMIT_LABEL, Style::reference())
        .level(-limit, LIMIT_LABEL, Style::reference())
}

/// Figures `pendulum-feasible` and `pendulum-feasible-torques`: the
/// variant slowed to its feasible τ, its tracking and its torques.
fn feasible(report: &PendulumResults, f: &FeasibleSeries) -> Vec<Figure> {
    let limit = report.arm.arm.torque_limit[0];
    let Some(run) = report.feasible.iter().find(|r| r.name == f.name) else {
        return Vec::new();
    };
    let tau = run.tau.map_or("–".to_string(), |t| format!("{t:.3}"));
    let mut fig = Figure::new(
        "pendulum-feasible",
        &format!(
            "The {} slowed to τ = {tau}: the simulated arm (solid) and its DMP reference \
             (dashed), torques limited to ±{limit} N m",
            label(&run.name)
        ),
        TIME_LABEL,
        ANGLE_LABEL,
        f.t.clone(),
    );
    for (j, name) in ["q1", "q2"].iter().enumerate() {
        let reference = format!("{name}_ref");
        fig = fig
            .data(&reference, f.q_ref[j].clone())
            .draw(
                &reference,
                Some(&format!("{name} reference")),
                Style::dashed(j + 1),
            )
            .line(
                name,
                f.q[j].clone(),
                &format!("{name} arm"),
                Style::solid(j + 1),
            );
    }
    let torques = torques(
        "pendulum-feasible-torques",
        &format!(
            "Applied torques of the {} at τ = {tau} and the limits",
            label(&run.name)
        ),
        &f.t,
        &f.tau_applied,
        limit,
    );
    vec![fig, torques]
}

/// The strip of the plain variant and one animation per variant, each with
/// the angles it draws as its data.
fn drawings(report: &PendulumResults) -> Vec<Drawing> {
    let t = &report.t;
    let arm = &report.arm.arm;
    // The drawing's own image is the arm; these lines are its data and
    // what its text alternative states (each joint's range, arm and DMP).
    let angles = |id: &str, title: &str, v: &VariantSeries| {
        Figure::new(id, title, TIME_LABEL, ANGLE_LABEL, t.clone())
            .line(
                "q1",
                v.q[0].clone(),
                "shoulder q₁ of the arm",
                Style::solid(1),
            )
            .line("q2", v.q[1].clone(), "elbow q₂ of the arm", Style::solid(2))
            .line(
                "q1_ref",
                v.q_ref[0].clone(),
                "q₁ of the DMP",
                Style::dashed(1),
            )
            .line(
                "q2_ref",
                v.q_ref[1].clone(),
                "q₂ of the DMP",
                Style::dashed(2),
            )
    };
    let (plain_label, plain) = (label(&report.variants[0].name), &report.series[0]);
    let every = (t[t.len() - 1] - t[0]) / (STRIP_FRAMES - 1) as f64;
    let title = format!("The simulated arm (plain variant, {plain_label}) every {every:.2} s");
    let mut out = vec![Drawing {
        data: angles("pendulum-strip", &title, plain),
        svg: anim::strip_svg(arm, t, &plain.q, Some(&plain.q_ref), STRIP_FRAMES),
        frames: None,
    }];
    for (v, s) in report.variants.iter().zip(&report.series) {
        let id = format!("pendulum-anim-{}", v.name);
        let title = format!("Animation: {} on the simulated arm", label(&v.name));
        let a = anim::animation(arm, t, &s.q, Some(&s.q_ref), ANIMATION_FPS);
        out.push(Drawing {
            data: angles(&id, &title, s),
            svg: a.svg,
            frames: Some(a.frames),
        });
    }
    out
}

/// A number in a table cell.
pub(super) fn cell(x: f64, notation: Notation) -> String {
    number(x, notation, Place::Text)
}

/// Two numbers, one per joint, in one cell.
pub(super) fn pair(v: [f64; 2], notation: Notation) -> String {
    format!("{}, {}", cell(v[0], notation), cell(v[1], notation))
}

/// Table `pendulum-variants`: every variant with and without the limit.
fn variants_table(report: &PendulumResults) -> Table {
    let mut t = Table::new("pendulum-variants");
    for heading in [
        "variant",
        "RMSE $q_1$ [rad]",
        "RMSE $q_2$ [rad]",
        "clipped fraction of steps",
        "peak torque needed $u_1$, $u_2$ [N\u{a0}m]",
        "RMSE without limit $q_1$, $q_2$ [rad]",
    ] {
        t = t.column(heading, Align::Left);
    }
    for v in &report.variants {
        t.push(vec![
            label(&v.name),
            cell(v.rmse[0], Notation::Decimals(2)),
            cell(v.rmse[1], Notation::Decimals(2)),
            cell(v.saturated_fraction_any, Notation::Decimals(2)),
            pair(v.unlimited_peak_torque, Notation::Decimals(0)),
            pair(v.unlimited_rmse, Notation::Scientific(1)),
        ]);
    }
    t
}

/// Table `pendulum-gains`: the plain variant at every gain of the study.
fn gains_table(report: &PendulumResults) -> Table {
    let mut t = Table::new("pendulum-gains")
        .column("$\\omega$ [rad/s]", Align::Left)
        .column("RMSE without limit $q_1$, $q_2$ [rad]", Align::Left)
        .column("RMSE with limit $q_1$, $q_2$ [rad]", Align::Left);
    for g in &report.gain_study {
        t.push(vec![
            cell(g.omega, Notation::Decimals(0)),
            pair(g.rmse_unlimited, Notation::Scientific(1)),
            pair(g.rmse_limited, Notation::Decimals(2)),
        ]);
    }
    t
}

/// Table `pendulum-feasible`: per variant the τ at which the arm follows it
/// within the limits, how much slower that is, and how well it tracks.
pub fn feasible_table(report: &PendulumResults) -> Table {
    let mut t = Table::new("pendulum-feasible")
        .column("variant", Align::Left)
        .column("its $\\tau$", Align::Right)
        .column("feasible $\\tau$", Align::Right)
        .column("times slower", Align::Right)
        .column("horizon [s]", Align::Right)
        .column("peak torque $u_1$, $u_2$ [N\u{a0}m]", Align::Right)
        .column("RMSE $q_1$, $q_2$ [rad]", Align::Right);
    for r in &report.feasible {
        let (tau, slower) = match (r.tau, r.slowdown) {
            (Some(t), Some(s)) => (format!("{t:.3}"), format!("{s:.1}")),
            _ => ("none".to_string(), "–".to_string()),
        };
        let path = if r.path_of == r.name {
            String::new()
        } else {
            format!(" (path of {})", r.path_of)
        };
        t.push(vec![
            format!("{}{path}", label(&r.name)),
            r.variant_tau.to_string(),
            tau,
            slower,
            format!("{:.1}", r.horizon),
            format!("{:.1}, {:.1}", r.peak_torque[0], r.peak_torque[1]),
            format!("{}, {}", Sci(r.rmse[0], 1), Sci(r.rmse[1], 1)),
        ]);
    }
    t
}
