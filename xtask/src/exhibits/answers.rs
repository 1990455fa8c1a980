//! The short answers that open every homework question (2.1 a–g, 2.2 a–i).
//!
//! A grader reads the answer box first: the result, its number and its
//! verdict in one to three sentences. The chapters write the parts that do
//! not depend on the data (the definitions, the formulas) and take from here
//! the sentences that judge a result, chosen from the numbers of the
//! reports of [`rlbook::spinbot::learning`], [`rlbook::dmp`] and [`rlbook::promp`].
//! The sentences are Markdown with `$…$` for symbols, so they are typeset
//! like the chapters; minus signs are U+2212.

use serde::Serialize;

use crate::exhibits::prose::fixed;
use rlbook::dmp::DmpResults;
use rlbook::promp::ProMpResults;
use rlbook::spinbot::learning::SpinbotResults;

/// The judging sentences of Problem 2.1's answer boxes (results keys
/// `answers.q_2_1_…`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelLearningAnswers {
    /// 2.1 b: whether the residuals show the dependence between samples.
    pub q_2_1_b: String,
    /// 2.1 e: whether the recovered constants are plausible.
    pub q_2_1_e: String,
    /// 2.1 f: whether the accuracy is acceptable, and how to improve it.
    pub q_2_1_f: String,
}

/// Problem 2.2 a–e's part of the answers: empty, since its answer boxes
/// are written in the chapter under the facts of [`DmpResults`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DmpAnswers {}

/// The judging sentences of Problem 2.2 f–i's answer boxes: none, since
/// the chapter writes them from the facts of the ProMP results. It
/// serializes as an empty object, adding no key to `answers`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProMpAnswers {}

/// The joints' symbols in sentences.
const U: [&str; 3] = ["$u_1$", "$u_2$", "$u_3$"];

/// "a", "a and b", "a, b and c".
fn list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// The answers of Problem 2.1 from its report.
pub fn model_learning(spinbot: &SpinbotResults) -> ModelLearningAnswers {
    ModelLearningAnswers {
        q_2_1_b: dependence(spinbot),
        q_2_1_e: plausibility(spinbot),
        q_2_1_f: accuracy(spinbot),
    }
}

/// The answers of Problem 2.2 a–e from its report: none are sentences of
/// this module.
pub fn dmp(_dmp: &DmpResults) -> DmpAnswers {
    DmpAnswers {}
}

/// The answers of Problem 2.2 f–i from its report: none ([`ProMpAnswers`]).
pub fn promp(_promp: &ProMpResults) -> ProMpAnswers {
    ProMpAnswers {}
}

fn dependence(s: &SpinbotResults) -> String {
    let rho: Vec<String> = s
        .residual_autocorrelation
        .iter()
        .map(|r| fixed(*r, 2))
        .collect();
    let correlated: Vec<String> = (0..3)
        .filter(|&j| s.residual_autocorrelation[j].abs() > s.autocorrelation_threshold)
        .map(|j| U[j].to_string())
        .collect();
    let bound = fixed(s.autocorrelation_threshold, 2);
    if correlated.is_empty() {
        format!(
            "On these data the residuals happen to look independent: their lag-1 \
             autocorrelations, {}, stay within ±{bound}.",
            list(&rho)
        )
    } else {
        format!(
            "The residuals show it: their lag-1 autocorrelations are {} for $u_1, u_2, u_3$, \
             beyond the ±{bound} of independent samples on {}.",
            list(&rho),
            list(&correlated)
        )
    }
}

fn plausibility(s: &SpinbotResults) -> String {
    let mut problems = Vec::new();
    if s.m1 <= 0.0 || s.m1.is_nan() {
        problems.push("$m_1$ is not positive".to_string());
    }
    if s.m2 <= 0.0 || s.m2.is_nan() {
        problems.push("$m_2$ is not positive".to_string());
    }
    if !s.gravity_plausible {
        problems.push(format!(
            "$g$ is more than {} % from Earth's {} m/s²",
            fixed(s.g_tolerance_percent, 0),
            fixed(s.g_reference, 2)
        ));
    }
    if !s.m2_consistent {
        problems.push("the $u_2$ and $u_3$ equations disagree on $m_2$".to_string());
    }
    let verdict = if problems.is_empty() {
        "The model is physically plausible: both masses are positive, the two equations that \
         carry $m_2$ agree on it, and $g$ matches Earth's gravity."
            .to_string()
    } else {
        format!(
            "The model is not physically plausible: {}.",
            list(&problems)
        )
    };
    verdict + &truth_cause(s)
}

/// On data whose robot is known: the omitted effect that moves the masses
/// most, and by how much.
fn truth_cause(s: &SpinbotResults) -> String {
    let Some(explanation) = &s.explanation else {
        return String::new();
    };
    let Some(main) = explanation
        .effects
        .iter()
        .max_by(|a, b| a.bias[1].abs().total_cmp(&b.bias[1].abs()))
    else {
        return String::new();
    };
    let signed = |x: f64| {
        let sign = if x >= 0.0 { "+" } else { "" };
        format!("{sign}{}", fixed(x, 2))
    };
    format!(
        " The simulation's known robot traces this to {}, which alone moves $m_2$ by {} kg and \
         $m_1$ by {} kg.",
        super::spinbot::learning::effect_words(main.key).0,
        signed(main.bias[1]),
        signed(main.bias[0])
    )
}

fn accuracy(s: &SpinbotResults) -> String {
    let r2: Vec<String> = s.r2.iter().map(|r| fixed(*r, 3)).collect();
    let threshold = fixed(s.r2_threshold, 2);
    let verdict = if s.accuracy_acceptable {
        format!(
            "The accuracy is acceptable: $R^2$ is {} for $u_1, u_2, u_3$, at least {threshold} on \
             every joint.",
            list(&r2)
        )
    } else {
        let poor: Vec<String> = (0..3)
            .filter(|&j| s.r2[j] < s.r2_threshold || s.r2[j].is_nan())
            .map(|j| U[j].to_string())
            .collect();
        format!(
            "The accuracy is not acceptable: $R^2$ is {} for $u_1, u_2, u_3$, below {threshold} \
             on {}.",
            list(&r2),
            list(&poor)
        )
    };
    let better = match &s.extended {
        Some(e) if e.improves.iter().any(|&b| b) => {
            let gains: Vec<String> = (0..3)
                .filter(|&j| e.improves[j])
                .map(|j| format!("{} to {}", U[j], fixed(e.r2[j], 3)))
                .collect();
            format!(
                " Adding the missing physics as features (a rotational inertia of joint 2 and \
                 joint friction, still linear) raises $R^2$ of {}.",
                list(&gains)
            )
        }
        _ if s.accuracy_acceptable => " Longer, more exciting trajectories would shrink the \
             parameters' uncertainty further."
            .to_string(),
        _ => " Filtering the differentiated accelerations and weighting each equation by its \
             noise would help; richer features do not."
            .to_string(),
    };
    verdict + &better
}
