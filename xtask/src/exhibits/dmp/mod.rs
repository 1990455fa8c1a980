//! The DMP chapter's exhibits (Problem 2.2 b–e): the figures of the
//! reproduction, the new goals and the new time scales ([`figures`]), the
//! tables of the spring–damper and of how each variant ends ([`tables`]),
//! the data of the page's explorer ([`explorer`]),
//! and each rollout's legend text and settling times, all from
//! [`rlbook::dmp::homework`]'s results. The sentences that interpret them
//! are the chapter's, chosen by the facts of [`DmpResults`].

pub mod explorer;
mod figures;
mod tables;

use super::Exhibits;
use crate::exhibits::prose::{Notation, Place, number, vector};
use rlbook::course::imitation::Demonstration;
use rlbook::dmp::{DmpResults, RolloutSummary};
use serde_json::{Value, json};

/// A goal variant's legend text, e.g. `g = [0, 0.2]`.
pub fn goal_label(goal: &[f64]) -> String {
    format!("g = {}", vector(goal))
}

/// The reproduction's legend text: its goal is the demonstrated one.
pub fn reproduction_label(rep: &RolloutSummary) -> String {
    format!("demonstrated goal {}", goal_label(&rep.goal))
}

/// A time scaling's legend text, e.g. `τ = 1.5`.
pub fn tau_label(rollout: &RolloutSummary) -> String {
    format!("τ = {}", rollout.tau)
}

/// When each joint settles, for prose and tables: `"2.94 s"`, or `"not
/// within the horizon"` where it does not.
pub fn settle_text(rollout: &RolloutSummary) -> Vec<String> {
    rollout
        .settle_time
        .iter()
        .map(|s| match s {
            Some(s) => format!("{} s", number(*s, Notation::Decimals(2), Place::Text)),
            None => "not within the horizon".to_string(),
        })
        .collect()
}

/// The figures and tables of the chapter, in chapter order.
pub fn exhibits(report: &DmpResults, demo: &Demonstration) -> Exhibits {
    let runs = &report.runs;
    Exhibits {
        figures: figures::figures(demo, &runs.dmp, &runs.reproduction, &runs.goals, &runs.taus),
        tables: tables::tables(report),
        ..Exhibits::default()
    }
}

/// Each rollout's legend text and settling times under the chapter's
/// results key, laid over the serialized results ([`super::overlay`]; a
/// variant's summary is flattened into it).
pub fn prose(report: &DmpResults) -> Value {
    let rollout = |r: &RolloutSummary, label: String| json!({ "label": label, "settle_text": settle_text(r) });
    json!({
        "reproduction": rollout(&report.reproduction, reproduction_label(&report.reproduction)),
        "goal_variants": report.goal_variants.iter()
            .map(|v| rollout(&v.summary, goal_label(&v.summary.goal)))
            .collect::<Vec<_>>(),
        "tau_variants": report.tau_variants.iter()
            .map(|v| rollout(&v.summary, tau_label(&v.summary)))
            .collect::<Vec<_>>(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rlbook::course::imitation::single_demo;

    #[test]
    fn the_rollouts_are_labelled_with_their_goals_and_settling_times() {
        let demo = single_demo();
        let report = rlbook::dmp::homework(&demo).unwrap();
        let words = prose(&report);
        assert_eq!(words["reproduction"]["settle_text"][1], "2.82 s");
        // The slow rollout covers half its path: it settles nowhere.
        assert_eq!(
            words["tau_variants"][0]["settle_text"],
            json!(["not within the horizon", "not within the horizon"])
        );
        assert_eq!(words["goal_variants"][1]["label"], "g = [0.8, 0.5]");
    }
}
