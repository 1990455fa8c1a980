//! The words about a simulated file's ground truth (the section after
//! 2.1 f): what each declared effect is, the sentences that explain the
//! homework model's errors from them, the extended model's check against
//! the truth, and the table of the split (`spinbot-bias`), from
//! [`rlbook::spinbot::learning::TruthExplanation`].

use super::verdicts::and_list;
use crate::exhibits::prose::{self, signed_significant, significant};
use crate::exhibits::spinbot::FORCE_UNITS;
use crate::exhibits::table::{Align, Table};
use rlbook::spinbot::learning::{
    AGREEMENT_STANDARD_ERRORS, EXTENDED_NAMES, ExtendedModel, OmittedEffect, TruthExplanation,
};

/// What each effect a `# truth` header can declare is, by its key: its
/// Markdown name and the TeX of the term it adds to its joint's force.
const EFFECT_WORDS: [(&str, &str, &str); 7] = [
    (
        "I2",
        "the rotational inertia $I_2$ about joint 2",
        "I_2\\ddot q_2",
    ),
    ("b1", "viscous friction $b_1$ in joint 1", "b_1\\dot q_1"),
    ("b2", "viscous friction $b_2$ in joint 2", "b_2\\dot q_2"),
    ("b3", "viscous friction $b_3$ in joint 3", "b_3\\dot q_3"),
    (
        "fc1",
        "Coulomb friction $f_{c1}$ in joint 1",
        "f_{c1}\\operatorname{sign}\\dot q_1",
    ),
    (
        "fc2",
        "Coulomb friction $f_{c2}$ in joint 2",
        "f_{c2}\\operatorname{sign}\\dot q_2",
    ),
    (
        "fc3",
        "Coulomb friction $f_{c3}$ in joint 3",
        "f_{c3}\\operatorname{sign}\\dot q_3",
    ),
];

/// An effect's Markdown name and TeX term, by its key (empty for a key the
/// header format does not know).
pub fn effect_words(key: &str) -> (&'static str, &'static str) {
    EFFECT_WORDS
        .iter()
        .find(|(k, ..)| *k == key)
        .map_or(("", ""), |&(_, name, term)| (name, term))
}

/// The extended model's inertial parameters (the homework's θ and I2), in TeX.
const INERTIAL_TEX: [&str; 4] = ["m_1 + m_2", "m_2", "(m_1 + m_2)\\,g", "I_2"];

/// The feature that multiplies m2 in u2 and in u3, in TeX.
const M2_FEATURES: [&str; 2] = [
    "2\\dot q_3\\dot q_2 q_3 + q_3^2\\ddot q_2",
    "\\ddot q_3 - q_3\\dot q_2^2",
];

/// A signed number with 2 significant digits: `+0.56`, `−0.21`.
fn signed(x: f64) -> String {
    signed_significant(x, 2)
}

/// `x` with as many decimals as two significant digits of `scale` need,
/// signed, and `0` when it rounds to zero: the table's columns line up with
/// their standard errors.
fn at_scale(x: f64, scale: f64) -> String {
    let decimals = if scale > 0.0 && scale.is_finite() {
        (1 - scale.log10().floor() as i32).max(0) as usize
    } else {
        3
    };
    let text = prose::signed(x, decimals);
    if text.chars().all(|c| c == '0' || c == '.') {
        "0".to_owned()
    } else {
        text
    }
}

/// A number and its unit that do not break across lines in a table cell.
fn unit_cell(number: &str, unit: &str) -> String {
    format!("{number}\u{a0}{}", unit.replace(' ', "\u{a0}"))
}

/// The sentences that explain the homework model's failure from the truth;
/// without truth, the sentence that says so.
pub(super) fn judge_explanation(explanation: Option<&TruthExplanation>) -> String {
    let Some(x) = explanation else {
        return "This data file declares no ground truth (it has no `# truth` line, as the \
                course's recording has none), so nothing here can say which unmodelled effect \
                biases which parameter, or by how much. Only the fits themselves give evidence: \
                the disagreement of $u_2$ and $u_3$ on $m_2$ in e, and what the extended model's \
                extra features take up in f."
            .to_owned();
    };
    let t = &x.truth;
    let mut s = Vec::new();
    if x.effects.is_empty() {
        s.push(format!(
            "The file declares the robot's constants ($m_1$ = {} kg, $m_2$ = {} kg, \
             $g$ = {} m/s²) and no effect beyond the homework's model, so the model's structure \
             is right and its errors are those of the data: {} kg, {} kg and {} m/s², or {}, {} \
             and {} standard errors.",
            significant(t.m1, 2),
            significant(t.m2, 2),
            significant(t.g, 3),
            signed(x.error[0]),
            signed(x.error[1]),
            signed(x.error[2]),
            signed(x.error_in_std_errors[0]),
            signed(x.error_in_std_errors[1]),
            signed(x.error_in_std_errors[2]),
        ));
        return s.join(" ");
    }
    // The largest contribution to each constant's error.
    let top = |i: usize| {
        x.effects
            .iter()
            .max_by(|a, b| a.bias[i].abs().total_cmp(&b.bias[i].abs()))
            .filter(|e| e.bias_in_std_errors[i].abs() > 1.0)
    };
    // Only u2 and u3 hold m2: `side` 0 is u2, 1 is u3.
    if let Some((e, side)) = top(1).and_then(|e| Some((e, e.joint.checked_sub(2)?))) {
        let other = ["$u_3$", "$u_2$"][side];
        let m2_sentence = format!(
            "The largest error of $m_2$ comes from {}: its term ${}$ (RMS {} {}, {} % of the \
             RMS of $u_{}$) enters only the $u_{}$ equation, where the one feature that can \
             take it up is $m_2$'s, ${}$. Fitted to $u_{}$ alone, $m_2$ would come out {} kg \
             off; the stacked fit shares $m_2$ with {}, which this term does not touch, and \
             keeps {} kg of it.",
            effect_words(e.key).0,
            effect_words(e.key).1,
            significant(e.rms, 2),
            FORCE_UNITS[e.joint - 1],
            significant(100.0 * e.share_of_rms, 2),
            e.joint,
            e.joint,
            M2_FEATURES[side],
            e.joint,
            signed(e.m2_single_bias[side]),
            other,
            signed(e.bias[1]),
        );
        let negative = x.truth.m1 + x.error[0] < 0.0;
        s.push(format!(
            "{m2_sentence} Because $\\theta_1 = m_1 + m_2$ is fitted from $u_1$ alone, \
             $m_1 = \\theta_1 - \\theta_2$ takes the same error with the opposite sign: {} kg of \
             the {} kg by which $m_1$ misses its true {} kg{}",
            signed(-e.bias[1]),
            signed(x.error[0]),
            significant(t.m1, 2),
            if negative {
                ", which is why it comes out negative."
            } else {
                "."
            }
        ));
    }
    // Only the effects on joint 1 enter u1, which alone holds θ1 and θ3.
    let on_joint_1: Vec<&OmittedEffect> = x.effects.iter().filter(|e| e.joint == 1).collect();
    if !on_joint_1.is_empty() && (x.error_in_std_errors[2].abs() > 1.0 || top(2).is_some()) {
        let list = |part: &dyn Fn(&OmittedEffect) -> String| {
            and_list(&on_joint_1.iter().map(|e| part(e)).collect::<Vec<_>>())
        };
        let shift: f64 = on_joint_1.iter().map(|e| e.theta_bias[0]).sum();
        s.push(format!(
            "The error of $g = \\theta_3/\\theta_1$, {} m/s² ({} standard errors), comes from \
             the effects on joint 1 ({} m/s²), the only ones that enter $u_1$, which alone \
             holds $\\theta_1$ and $\\theta_3$. Over the logged samples their terms have the \
             means {}, which the constant feature of $(m_1 + m_2)\\,g$ takes up, and their \
             correlation with $\\ddot q_1$ shifts $m_1 + m_2$ by {} kg.",
            signed(x.error[2]),
            signed(x.error_in_std_errors[2]),
            list(&|e| format!("${}$: {}", effect_words(e.key).1, signed(e.bias[2]))),
            list(&|e| format!("{} N", signed(e.mean))),
            signed(shift),
        ));
    }
    let beyond: Vec<&str> = ["$m_1$", "$m_2$", "$g$"]
        .into_iter()
        .zip(x.rest_in_std_errors)
        .filter(|(_, z)| z.abs() > AGREEMENT_STANDARD_ERRORS)
        .map(|(name, _)| name)
        .collect();
    s.push(format!(
        "What the declared effects leave unexplained, {} kg, {} kg and {} m/s², is {}: the \
         sensor noise, the noise of the differentiated accelerations and the pairing of each \
         force with the mean acceleration of the following sample period.",
        signed(x.rest[0]),
        signed(x.rest[1]),
        signed(x.rest[2]),
        if beyond.is_empty() {
            format!("within {AGREEMENT_STANDARD_ERRORS} standard errors")
        } else {
            format!(
                "more than {AGREEMENT_STANDARD_ERRORS} standard errors for {}, so something besides the declared \
                 effects and the noise is at work",
                beyond.join(" and ")
            )
        }
    ));
    // One paragraph per constant's story.
    s.join("\n\n")
}

/// The extended model's check against the truth, as a sentence: all its
/// parameters near their true values (the inertial ones and the friction
/// with their worst relative errors), or the ones that are not.
pub(super) fn extended_truth_verdict(e: &ExtendedModel) -> Option<String> {
    let (Some(values), Some(relative_error), Some(deviation)) =
        (&e.truth, &e.truth_relative_error, &e.truth_deviation)
    else {
        return None;
    };
    Some(extended_check_sentence(values, relative_error, deviation))
}

fn extended_check_sentence(
    values: &[f64],
    relative_error: &[Option<f64>],
    deviation: &[f64],
) -> String {
    let worst_z = deviation.iter().fold(0.0_f64, |w, z| w.max(z.abs()));
    let worst_relative = |range: std::ops::Range<usize>| {
        relative_error[range]
            .iter()
            .flatten()
            .fold(0.0_f64, |w, e| w.max(e.abs()))
    };
    let far: Vec<&str> = EXTENDED_NAMES
        .iter()
        .zip(deviation)
        .filter(|(_, z)| z.abs() > AGREEMENT_STANDARD_ERRORS)
        .map(|(name, _)| *name)
        .collect();
    if far.is_empty() {
        // The inertial parameters (the homework's θ and I2) and the friction
        // the robot has, with their worst relative errors.
        let present: Vec<usize> = (0..values.len()).filter(|&i| values[i] != 0.0).collect();
        let inertial: Vec<String> = present
            .iter()
            .filter(|&&i| i < INERTIAL_TEX.len())
            .map(|&i| format!("${}$", INERTIAL_TEX[i]))
            .collect();
        let has_friction = present.iter().any(|&i| i >= INERTIAL_TEX.len());
        let mut v = format!(
            "The data were simulated, so the extended model can be checked against the truth: \
             it recovers all {} parameters within {} standard errors of their true values, the \
             inertial ones ({}) within {} %",
            values.len(),
            significant(worst_z.max(0.1), 2),
            and_list(&inertial),
            significant(100.0 * worst_relative(0..INERTIAL_TEX.len()), 2),
        );
        v.push_str(&if has_friction {
            format!(
                " and the friction within {} %.",
                significant(100.0 * worst_relative(INERTIAL_TEX.len()..values.len()), 2)
            )
        } else {
            "; the friction terms, which this robot does not have, come out near zero.".to_owned()
        });
        v.push_str(
            " With the missing physics as features, least squares finds the robot's constants.",
        );
        v
    } else {
        format!(
            "The data were simulated, so the extended model can be checked against the truth: \
             {} lie more than {AGREEMENT_STANDARD_ERRORS} standard errors from their true values, so even these \
             features miss part of the robot's physics or the noise of the logged signals \
             biases them.",
            and_list(&far.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>())
        )
    }
}

/// The explanation as a table: one row per declared effect, its size and
/// the error it causes in m1, m2, g and the single-equation m2, then the
/// sum, the rest, the total and the standard errors. Without rows when
/// there is no explanation.
pub(super) fn bias_table(
    x: Option<&TruthExplanation>,
    std_error: [f64; 3],
    m2_se: [f64; 2],
) -> Table {
    let mut table = Table::new("spinbot-bias")
        .column("term", Align::Left)
        .column("true size", Align::Right);
    for heading in [
        "$\\Delta m_1$",
        "$\\Delta m_2$",
        "$\\Delta g$",
        "$\\Delta m_2$, $u_2$ alone",
        "$\\Delta m_2$, $u_3$ alone",
    ] {
        table = table.column(heading, Align::Right);
    }
    let Some(x) = x else {
        return table;
    };
    let row = |label: String, size: String, v: [f64; 3], single: [f64; 2]| {
        vec![
            label,
            size,
            at_scale(v[0], std_error[0]),
            at_scale(v[1], std_error[1]),
            at_scale(v[2], std_error[2]),
            at_scale(single[0], m2_se[0]),
            at_scale(single[1], m2_se[1]),
        ]
    };
    for e in &x.effects {
        table.push(row(
            format!("${}$", effect_words(e.key).1),
            unit_cell(&e.value.to_string(), e.unit),
            e.bias,
            e.m2_single_bias,
        ));
    }
    let single_sum: [f64; 2] = std::array::from_fn(|i| x.m2_single_error[i] - x.m2_single_rest[i]);
    table.push(row(
        "sum".to_owned(),
        String::new(),
        x.effects_sum,
        single_sum,
    ));
    table.push(row(
        "rest".to_owned(),
        String::new(),
        x.rest,
        x.m2_single_rest,
    ));
    table.push(row(
        "**learned − true**".to_owned(),
        String::new(),
        x.error,
        x.m2_single_error,
    ));
    table.push(vec![
        "standard error".to_owned(),
        String::new(),
        significant(std_error[0], 2),
        significant(std_error[1], 2),
        significant(std_error[2], 2),
        significant(m2_se[0], 2),
        significant(m2_se[1], 2),
    ]);
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_written_to_their_standard_errors_scale() {
        assert_eq!(at_scale(-0.5463, 0.064), "−0.546");
        assert_eq!(at_scale(0.0049, 0.064), "+0.005");
        assert_eq!(at_scale(3e-17, 0.064), "0");
        assert_eq!(at_scale(-0.0004, 0.064), "0");
        assert_eq!(at_scale(-0.1221, 0.19), "−0.12");
        assert_eq!(signed(0.546), "+0.55");
        assert_eq!(signed(-0.61), "−0.61");
        assert_eq!(
            unit_cell("0.3", "N m s/rad"),
            "0.3\u{a0}N\u{a0}m\u{a0}s/rad"
        );
    }
}
