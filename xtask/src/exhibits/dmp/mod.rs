//! The DMP chapter's exhibits and judging sentences (Problem 2.2 b–e): the
//! figures of the reproduction, the new goals and the new time scales
//! ([`figures`]), the tables of the spring–damper and of how each variant
//! ends ([`tables`]), and the sentences that interpret them ([`verdicts`]),
//! all from [`rlbook::dmp::homework`]'s results.

mod figures;
mod tables;
mod verdicts;

use super::Exhibits;
use crate::exhibits::prose::{Notation, Place, number, vector};
use rlbook::course::imitation::Demonstration;
use rlbook::dmp::{DmpResults, RolloutSummary, SETTLE_FRACTION};
use serde_json::{Value, json};

/// [`SETTLE_FRACTION`] as the prose writes it, in percent ("1").
pub fn settle_percent() -> String {
    number(100.0 * SETTLE_FRACTION, Notation::Shortest, Place::Text)
}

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
            Some(s) => format!("{s:.2} s"),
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

/// The chapter's words under its results key: the verdicts, and each
/// rollout's legend text and settling times, laid over the serialized
/// results ([`super::overlay`]; a variant's summary is flattened into it).
pub fn prose(report: &DmpResults, demo: &Demonstration) -> Value {
    let rollout = |r: &RolloutSummary, label: String| json!({ "label": label, "settle_text": settle_text(r) });
    json!({
        "stability_verdict": verdicts::stability_verdict(&report.stability),
        "reproduction_verdict": verdicts::reproduction_verdict(&report.reproduction, demo),
        "goal_interpretation": verdicts::goal_interpretation(&report.goal_variants),
        "tau_interpretation": verdicts::tau_interpretation(
            &report.tau_variants,
            &report.reproduction,
            report.parameters.duration,
            demo.dt,
        ),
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
    fn the_sentences_judge_the_homework_s_rollouts() {
        let demo = single_demo();
        let report = rlbook::dmp::homework(&demo).unwrap();
        let words = prose(&report, &demo);
        let text = |key: &str| words[key].as_str().unwrap().to_string();
        assert!(text("stability_verdict").contains("critically damped"));
        assert!(text("reproduction_verdict").contains("closely"));
        assert!(text("goal_interpretation").starts_with("Both rollouts reach"));
        // The slow rollout covers half its path: it settles nowhere.
        assert_eq!(
            words["tau_variants"][0]["settle_text"],
            json!(["not within the horizon", "not within the horizon"])
        );
        assert_eq!(words["goal_variants"][1]["label"], "g = [0.8, 0.5]");
    }
}
