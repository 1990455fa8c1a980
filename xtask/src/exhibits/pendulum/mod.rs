//! The pendulum chapter's exhibits and names: the tracking figures, the
//! stick-figure strip and the animations ([`figures`], [`anim`]), the table
//! of the slowed runs, and the labels of the variants and the integrator's
//! name, from [`rlbook::pendulum::homework`]'s results. The chapter's
//! sentences choose their wording by the facts of those results.

pub mod anim;
mod figures;
mod limits;

pub use figures::feasible_table;

use super::Exhibits;
use crate::exhibits::prose::vector;
use rlbook::pendulum::{PendulumResults, VARIANTS};
use serde_json::{Value, json};

/// The integrator as the chapter names it.
const INTEGRATOR: &str = "classical Runge–Kutta (RK4)";

/// A variant's legend text, by its name in [`VARIANTS`]: its goal, else its
/// `τ`, else the demonstration's own goal and speed.
pub fn label(name: &str) -> String {
    match VARIANTS.iter().find(|v| v.0 == name) {
        Some((_, Some(g), _)) => format!("g = {}", vector(g)),
        Some((_, None, t)) if *t != 1.0 => format!("τ = {t}"),
        _ => "demonstrated goal, τ = 1".to_string(),
    }
}

/// The figures, drawings and table of the chapter, in chapter order.
pub fn exhibits(report: &PendulumResults) -> Exhibits {
    figures::exhibits(report)
}

/// The chapter's names under its results key ([`super::overlay`]).
pub fn prose(report: &PendulumResults) -> Value {
    json!({
        "control": { "integrator": INTEGRATOR },
        "variants": report.variants.iter()
            .map(|v| json!({ "label": label(&v.name) }))
            .collect::<Vec<_>>(),
        "feasible": report.feasible.iter()
            .map(|r| json!({ "label": label(&r.name) }))
            .collect::<Vec<_>>(),
        "time_optimal": report.time_optimal.iter()
            .map(|r| json!({ "label": label(&r.name) }))
            .collect::<Vec<_>>(),
    })
}
