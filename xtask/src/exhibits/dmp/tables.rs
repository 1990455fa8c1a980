//! The DMP chapter's tables: the spring–damper per τ (`dmp-stability`,
//! Problem 2.2 b), how each goal variant ends (`dmp-goals`, d) and how each
//! time scaling ends (`dmp-tau`, e). One row per entry of the report, so a
//! new variant is a new row.

use super::{goal_label, reproduction_label, settle_text};
use crate::exhibits::prose::{Notation, Place, number};
use crate::exhibits::table::{Align, Table};
use rlbook::dmp::{DmpResults, RolloutSummary};

/// A number in a table cell.
fn cell(x: f64, notation: Notation) -> String {
    number(x, notation, Place::Text)
}

/// Every table of the chapter, in chapter order.
pub(super) fn tables(report: &DmpResults) -> Vec<Table> {
    vec![stability(report), goals(report), taus(report)]
}

fn stability(report: &DmpResults) -> Table {
    let mut t = Table::new("dmp-stability");
    for heading in [
        "$\\tau$",
        "$K_P$ [s⁻²]",
        "$K_D$ [s⁻¹]",
        "$\\lambda_1$ [s⁻¹]",
        "$\\lambda_2$ [s⁻¹]",
        "$\\zeta$",
        "Euler step eigenvalue",
    ] {
        t = t.column(heading, Align::Left);
    }
    for s in &report.stability {
        t.push(vec![
            cell(s.tau, Notation::Decimals(1)),
            cell(s.spring_damper.stiffness, Notation::Decimals(2)),
            cell(s.spring_damper.damping, Notation::Decimals(1)),
            cell(s.eigenvalues[0].re, Notation::Decimals(2)),
            cell(s.eigenvalues[1].re, Notation::Decimals(2)),
            cell(s.damping_ratio, Notation::Decimals(3)),
            cell(s.euler_spectral_radius, Notation::Decimals(4)),
        ]);
    }
    t
}

/// The cells both rollout tables share: the final distance to the goal and
/// when each joint settles.
fn ending(r: &RolloutSummary) -> impl Iterator<Item = String> + '_ {
    std::iter::once(cell(r.final_distance, Notation::Scientific(1))).chain(settle_text(r))
}

/// "joint j settled": the columns of the time each joint settles within
/// [`rlbook::dmp::SETTLE_FRACTION`] of the start-to-goal distance (the
/// chapter defines the word).
fn settle_headings() -> [String; 2] {
    std::array::from_fn(|j| format!("joint {} settled", j + 1))
}

fn goals(report: &DmpResults) -> Table {
    let mut t = Table::new("dmp-goals");
    for heading in [
        "goal $g$",
        "$\\Delta g$ [rad]",
        "final distance $\\lVert q(T) - g \\rVert$ [rad]",
    ] {
        t = t.column(heading, Align::Left);
    }
    for heading in settle_headings() {
        t = t.column(&heading, Align::Left);
    }
    let shift = |v: &[f64]| {
        let cells: Vec<String> = v.iter().map(|x| cell(*x, Notation::Decimals(1))).collect();
        format!("[{}]", cells.join(", "))
    };
    let rep = &report.reproduction;
    t.push(
        [reproduction_label(rep), "0".to_string()]
            .into_iter()
            .chain(ending(rep))
            .collect(),
    );
    for g in &report.goal_variants {
        t.push(
            [goal_label(&g.summary.goal), shift(&g.goal_shift)]
                .into_iter()
                .chain(ending(&g.summary))
                .collect(),
        );
    }
    t
}

fn taus(report: &DmpResults) -> Table {
    let mut t = Table::new("dmp-tau");
    for heading in [
        "$\\tau$",
        "phase at the end",
        "final distance $\\lVert q(T) - g \\rVert$ [rad]",
    ] {
        t = t.column(heading, Align::Left);
    }
    for heading in settle_headings() {
        t = t.column(&heading, Align::Left);
    }
    t = t.column("peak $\\lvert\\ddot q_1\\rvert$ [rad/s²]", Align::Left);
    let rollouts =
        std::iter::once(&report.reproduction).chain(report.tau_variants.iter().map(|v| &v.summary));
    for r in rollouts {
        let mut row = vec![
            cell(r.tau, Notation::Decimals(1)),
            cell(r.final_phase, Notation::Decimals(3)),
        ];
        row.extend(ending(r));
        row.push(cell(r.peak_acceleration[0], Notation::Significant(3)));
        t.push(row);
    }
    t
}
