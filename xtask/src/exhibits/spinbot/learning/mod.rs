//! Problem 2.1's exhibits and judging sentences: the measured and predicted
//! forces per joint, the tables of θ, of the fit and of the truth's split
//! ([`tables`]), the sentences that judge the learned model ([`verdicts`])
//! and those that explain its errors from a simulated file's truth
//! ([`truth`]), all from [`rlbook::spinbot::learning::homework`]'s results.

mod tables;
mod truth;
mod verdicts;

pub use tables::{bias_table, fit_table, theta_table};
pub use truth::effect_words;

use super::measured_vs_predicted;
use crate::exhibits::Exhibits;
use rlbook::spinbot::data::SpinbotData;
use rlbook::spinbot::learning::{G_RELATIVE_TOLERANCE, STANDARD_GRAVITY, SpinbotResults};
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

/// The chapter's words under its results key ([`super::super::overlay`]):
/// the verdicts of 2.1 e and f, the advice, the comparison with the truth,
/// the extended model's verdicts, and each declared effect's name and term.
pub fn prose(report: &SpinbotResults) -> Value {
    let recovered = rlbook::spinbot::data::SpinbotParameters {
        m1: report.m1,
        m2: report.m2,
        g: report.g,
    };
    let se = [report.m1_std_error, report.m2_std_error, report.g_std_error];
    let kinds = report.residual_kinds();
    let g_uncertain = report.g_std_error > G_RELATIVE_TOLERANCE * STANDARD_GRAVITY;
    let mut words = Map::new();
    let mut put = |key: &str, value: Value| {
        words.insert(key.to_string(), value);
    };
    put(
        "plausibility_verdict",
        json!(verdicts::judge_plausibility(
            &recovered,
            report.gravity_plausible,
            report.m2_consistent,
            g_uncertain,
        )),
    );
    put(
        "truth_verdict",
        json!(verdicts::judge_truth(report.truth.as_ref(), &recovered, se)),
    );
    put(
        "explanation_verdict",
        json!(truth::judge_explanation(report.explanation.as_ref())),
    );
    put(
        "accuracy_verdict",
        json!(verdicts::judge_accuracy(
            &report.r2,
            &kinds,
            report.accuracy_acceptable
        )),
    );
    put(
        "improvement",
        json!(verdicts::suggest_improvement(
            &kinds,
            report.accuracy_acceptable,
            report.m2_consistent,
            report.extended.as_ref().map(|e| e.improves),
        )),
    );
    if let Some(x) = &report.explanation {
        let effects: Vec<Value> = x
            .effects
            .iter()
            .map(|e| {
                let (name, term) = effect_words(e.key);
                json!({ "name": name, "term": term })
            })
            .collect();
        put("explanation", json!({ "effects": effects }));
    }
    if let Some(e) = &report.extended {
        put(
            "extended",
            json!({
                "truth_verdict": truth::extended_truth_verdict(e).unwrap_or_default(),
                "verdict": verdicts::extended_verdict(
                    e,
                    report.autocorrelation_threshold,
                    report.model_plausible,
                ),
            }),
        );
    }
    Value::Object(words)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rlbook::spinbot::learning::{AGREEMENT_STANDARD_ERRORS, homework};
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

    fn text<'a>(words: &'a Value, path: &[&str]) -> &'a str {
        path.iter()
            .fold(words, |v, key| &v[*key])
            .as_str()
            .unwrap_or_else(|| panic!("no sentence at {path:?}: {words}"))
    }

    #[test]
    fn the_shipped_robot_s_bias_and_the_extended_model_s_recovery_are_said() {
        let report = homework(&shipped_data()).unwrap();
        let words = prose(&report);
        assert!(text(&words, &["truth_verdict"]).contains(&format!(
            "more than {AGREEMENT_STANDARD_ERRORS} standard errors"
        )));
        assert!(
            text(&words, &["extended", "truth_verdict"]).contains("recovers all 10 parameters")
        );
        // Each declared effect is named where the results list it.
        let effects = &words["explanation"]["effects"];
        assert_eq!(
            effects[0]["name"],
            "the rotational inertia $I_2$ about joint 2"
        );
        assert_eq!(effects[0]["term"], "I_2\\ddot q_2");
    }

    #[test]
    fn the_ideal_robot_is_judged_right_and_its_missing_friction_is_said() {
        let report = homework(&simulate_data(&SimConfig::ideal()).unwrap()).unwrap();
        let words = prose(&report);
        assert!(text(&words, &["truth_verdict"]).contains(&format!(
            "within {AGREEMENT_STANDARD_ERRORS} standard errors"
        )));
        let table = theta_table(&report).to_markdown();
        assert!(
            table.contains("true value") && table.lines().count() == 5,
            "{table}"
        );
        assert!(
            text(&words, &["explanation_verdict"])
                .contains("no effect beyond the homework's model")
        );
        let extended = text(&words, &["extended", "truth_verdict"]);
        assert!(
            extended.contains("which this robot does not have"),
            "{extended}"
        );
    }

    #[test]
    fn the_explanation_names_the_inertia_as_the_cause_of_the_negative_mass() {
        let report = homework(&simulate_data(&SimConfig::default()).unwrap()).unwrap();
        let words = prose(&report);
        let verdict = text(&words, &["explanation_verdict"]);
        assert!(verdict.contains("The largest error of $m_2$ comes from the rotational inertia"));
        assert!(verdict.contains("which is why it comes out negative"));
        assert!(verdict.contains(&format!(
            "within {AGREEMENT_STANDARD_ERRORS} standard errors"
        )));
        let table = bias_table(&report).to_markdown();
        assert_eq!(table.lines().count(), 2 + 7 + 4, "{table}");
    }

    #[test]
    fn data_without_truth_get_the_sentence_that_says_so() {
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
        let words = prose(&report);
        assert!(bias_table(&report).rows.is_empty());
        assert!(text(&words, &["explanation_verdict"]).contains("declares no ground truth"));
        assert_eq!(text(&words, &["truth_verdict"]), "");
        assert_eq!(text(&words, &["extended", "truth_verdict"]), "");
        assert!(words.get("explanation").is_none());
    }

    #[test]
    #[ignore = "needs the course's spinbotdata.txt: set RLBOOK_COURSE_DATA"]
    fn the_course_s_model_is_judged_implausible_and_inaccurate() {
        let report = homework(&course_data()).unwrap();
        let words = prose(&report);
        let plausibility = text(&words, &["plausibility_verdict"]);
        assert!(!plausibility.starts_with("Yes"));
        assert!(plausibility.contains("$m_1 = \\theta_1 - \\theta_2$ comes out negative"));
        assert!(!plausibility.contains("poorly determined"));
        assert!(!text(&words, &["accuracy_verdict"]).contains("is acceptable"));
        assert_eq!(text(&words, &["truth_verdict"]), "");
        assert!(text(&words, &["extended", "verdict"]).contains("become physically plausible"));
        assert_eq!(text(&words, &["extended", "truth_verdict"]), "");
        assert!(!theta_table(&report).to_markdown().contains("true value"));
        assert!(text(&words, &["explanation_verdict"]).contains("declares no ground truth"));
        let shipped = prose(&homework(&shipped_data()).unwrap());
        assert_eq!(
            text(&shipped, &["accuracy_verdict"]),
            text(&words, &["accuracy_verdict"])
        );
    }
}
