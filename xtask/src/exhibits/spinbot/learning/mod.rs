//! Problem 2.1's exhibits and words: the measured and predicted forces per
//! joint, the tables of θ, of the fit and of the truth's split ([`tables`]),
//! and the sentences that explain the model's errors from a simulated
//! file's truth with the names of its effects ([`truth`]), all from
//! [`rlbook::spinbot::learning::homework`]'s results. The chapter writes
//! the verdicts itself, chosen by the results' facts.

mod tables;
mod truth;

pub use tables::{bias_table, fit_table, theta_table};
pub use truth::effect_words;

use super::measured_vs_predicted;
use crate::exhibits::Exhibits;
use rlbook::spinbot::data::SpinbotData;
use rlbook::spinbot::learning::{OmittedEffect, SpinbotResults};
use serde_json::{Map, Value, json};

/// The figures' titles, one per joint.
const JOINT_TITLES: [&str; 3] = [
    "Force u₁ on the linear axis q₁",
    "Torque u₂ on the rotational axis q₂",
    "Force u₃ on the linear axis q₃",
];
/// The figures' vertical axes, one per joint.
const JOINT_AXES: [&str; 3] = ["u₁ [N]", "u₂ [N m]", "u₃ [N]"];

/// The figures `spinbot-u1` … `spinbot-u3` of the measured forces against
/// the model's, and the tables `spinbot-theta`, `spinbot-fit` and
/// `spinbot-bias`, in chapter order.
pub fn exhibits(report: &SpinbotResults, data: &SpinbotData) -> Exhibits {
    let t = data.time();
    let figures = (0..3)
        .map(|j| {
            measured_vs_predicted(
                &format!("spinbot-u{}", j + 1),
                JOINT_TITLES[j],
                JOINT_AXES[j],
                t.clone(),
                (data.u()[j].clone(), report.prediction[j].clone()),
                "predicted by the model",
            )
        })
        .collect();
    Exhibits {
        figures,
        tables: vec![theta_table(report), fit_table(report), bias_table(report)],
        ..Exhibits::default()
    }
}

/// The names the chapter's sentences use, under its results key
/// ([`super::super::overlay`]): each effect's name and term where the
/// explanation lists it (every declared effect, the cause of m2's and of
/// g's error).
pub fn prose(report: &SpinbotResults) -> Value {
    let Some(x) = &report.explanation else {
        return json!({});
    };
    let named = |e: &OmittedEffect| {
        let (name, term) = effect_words(e.key);
        json!({ "name": name, "term": term })
    };
    let mut words = Map::new();
    words.insert("effects".to_string(), x.effects.iter().map(named).collect());
    if let Some(c) = &x.m2_cause {
        words.insert(
            "m2_cause".to_string(),
            json!({ "effect": named(&c.effect) }),
        );
    }
    if let Some(c) = &x.g_cause {
        let effects: Vec<Value> = c.effects.iter().map(named).collect();
        words.insert("g_cause".to_string(), json!({ "effects": effects }));
    }
    json!({ "explanation": words })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rlbook::spinbot::learning::{TruthRecovery, homework};
    use rlbook::spinbot::sim::{SimConfig, simulate_data};

    /// The data file the book ships.
    fn shipped_data() -> SpinbotData {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/spinbotdata.txt");
        let text = std::fs::read_to_string(path).expect("data/spinbotdata.txt is committed");
        SpinbotData::parse(&text, path).expect("the shipped file parses")
    }

    /// The course's file, named by `RLBOOK_COURSE_DATA` (the tests that
    /// need it are ignored unless asked for).
    fn course_data() -> SpinbotData {
        let path = std::env::var("RLBOOK_COURSE_DATA").expect("set RLBOOK_COURSE_DATA");
        let text = std::fs::read_to_string(&path).expect("the course's file is readable");
        SpinbotData::parse(&text, &path).expect("the course's file parses")
    }

    /// The extended model's recovery of the truth the data declare.
    fn truth_recovery(report: &SpinbotResults) -> &TruthRecovery {
        let extended = report
            .extended
            .as_ref()
            .expect("the extended model is fitted");
        extended
            .truth_recovery
            .as_ref()
            .expect("the data declare their truth")
    }

    #[test]
    fn the_shipped_robot_s_bias_and_the_extended_model_s_recovery_are_facts() {
        let report = homework(&shipped_data()).unwrap();
        assert_eq!(report.agrees_with_truth, Some(false));
        let recovery = truth_recovery(&report);
        assert!(recovery.within_agreement && recovery.has_friction);
        let words = prose(&report);
        // Each declared effect is named where the results list it.
        let x = &words["explanation"];
        assert_eq!(
            x["effects"][0]["name"],
            "the rotational inertia $I_2$ about joint 2"
        );
        assert_eq!(x["effects"][0]["term"], "I_2\\ddot q_2");
        assert_eq!(x["m2_cause"]["effect"], x["effects"][0]);
        assert_eq!(x["g_cause"]["effects"][0]["term"], "b_1\\dot q_1");
    }

    #[test]
    fn the_ideal_robot_is_judged_right_and_lacks_friction() {
        let report = homework(&simulate_data(&SimConfig::ideal()).unwrap()).unwrap();
        assert_eq!(report.agrees_with_truth, Some(true));
        let table = theta_table(&report).to_markdown();
        assert!(
            table.contains("true value") && table.lines().count() == 5,
            "{table}"
        );
        assert!(!report.explanation.as_ref().unwrap().declares_effects);
        let recovery = truth_recovery(&report);
        assert!(!recovery.has_friction);
        assert_eq!(prose(&report)["explanation"]["effects"], json!([]));
    }

    #[test]
    fn the_explanation_names_the_inertia_as_the_cause_of_the_negative_mass() {
        let report = homework(&simulate_data(&SimConfig::default()).unwrap()).unwrap();
        let x = report.explanation.as_ref().unwrap();
        let cause = x.m2_cause.as_ref().unwrap();
        assert_eq!(cause.effect.key, "I2");
        assert!(cause.in_u2 && x.learned_m1_negative);
        assert!(x.rest_within_noise);
        let table = bias_table(&report).to_markdown();
        assert_eq!(table.lines().count(), 2 + 7 + 4, "{table}");
    }

    #[test]
    fn data_without_truth_have_no_explanation_and_no_names() {
        let d = shipped_data();
        let bare = SpinbotData::new(
            d.q().clone(),
            d.qd().clone(),
            d.qdd().clone(),
            d.u().clone(),
            None,
        )
        .unwrap();
        let report = homework(&bare).unwrap();
        assert!(bias_table(&report).rows.is_empty());
        assert_eq!(report.agrees_with_truth, None);
        assert!(report.explanation.is_none());
        assert!(report.extended.as_ref().unwrap().truth_recovery.is_none());
        assert_eq!(prose(&report), json!({}));
    }

    #[test]
    #[ignore = "needs the course's spinbotdata.txt: set RLBOOK_COURSE_DATA"]
    fn the_course_s_model_is_judged_implausible_and_inaccurate() {
        let report = homework(&course_data()).unwrap();
        // m1 = −0.073 ± 0.047 kg: negative, but within the noise; the
        // verdict rests on the two equations' disagreement on m2.
        assert!(!report.model_plausible && report.m1_negative_within_noise);
        assert!(report.masses_plausible && report.m2_inconsistent);
        assert!(!report.g_poorly_determined);
        assert!(!report.accuracy_acceptable);
        assert_eq!(report.agrees_with_truth, None);
        // The extended features do not reconcile the course's robot either:
        // u2 alone gives m2 = 0.99 ± 0.06 kg, u3 alone 1.249 ± 0.002 kg.
        let extended = report.extended.as_ref().unwrap();
        assert!(!extended.m2_consistent && !extended.plausible);
        assert!(!theta_table(&report).to_markdown().contains("true value"));
        assert!(report.explanation.is_none());
        let shipped = homework(&shipped_data()).unwrap();
        assert_eq!(shipped.r2_poor, report.r2_poor);
        assert_eq!(shipped.residual_systematic, report.residual_systematic);
    }
}
