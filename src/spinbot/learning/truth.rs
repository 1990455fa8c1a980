//! What a simulated file's ground truth explains about the homework model's
//! errors (the section after 2.1 f).
//!
//! The robot's forces are the homework's model plus the terms it leaves out,
//! `U = Φ θ + Σ_e d_e + ε`: `d_e` stacks one omitted term (`I2 q̈2` in the rows
//! of u2, `b_j q̇_j` or `fc_j sign(q̇_j)` in those of u_j) evaluated on the
//! logged samples, `ε` the sensor noise, the noise of the differentiated
//! accelerations and the sampling. Least squares is linear in `U`, so
//! `θ̂ − θ = Σ_e Φ⁺ d_e + Φ⁺ ε` exactly: the bias an effect causes is the
//! homework model fitted to that effect alone
//! ([`LeastSquaresFit::coefficients_of`]). The single-equation fits of m2
//! split the same way. What the declared effects do not explain is the rest,
//! to be compared with the standard errors.

use nalgebra::DVector;
use serde::Serialize;

use super::{
    AGREEMENT_STANDARD_ERRORS, EXTENDED_PARAMETERS, LeastSquaresFit, and_list, fit_one, sign,
    theta_of,
};
use crate::report::prose::{self, signed_significant, significant};
use crate::report::table::{Align, Table};
use crate::spinbot::data::{SpinbotData, SpinbotParameters, Truth};
use crate::stats::{mean, rms};

/// One effect of the robot that the homework's model leaves out, and the
/// error it causes in the homework's fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OmittedEffect {
    /// Its key in the `# truth` header (`I2`, `b1` … `b3`, `fc1` … `fc3`).
    pub key: &'static str,
    /// The joint whose equation holds the term, 1 to 3.
    pub joint: usize,
    /// What it is, in Markdown with inline TeX.
    pub name: &'static str,
    /// The term it adds to u_j, in TeX.
    pub term: &'static str,
    /// Its true size, in `unit`.
    pub value: f64,
    /// Unit of `value`.
    pub unit: &'static str,
    /// Root mean square of the term over the logged samples, in u_j's unit.
    pub rms: f64,
    /// `rms` relative to the root mean square of the logged u_j.
    pub share_of_rms: f64,
    /// Mean of the term over the logged samples, in u_j's unit.
    pub mean: f64,
    /// `Φ⁺ d_e`: its contribution to `θ̂ − θ`, in kg for `m1 + m2` and `m2`, in N for `(m1 + m2) g`.
    pub theta_bias: [f64; 3],
    /// Its contribution to the errors of m1, m2 (kg) and g (m/s², to first order).
    pub bias: [f64; 3],
    /// `bias` in standard errors of the learned m1, m2, g.
    pub bias_in_std_errors: [f64; 3],
    /// Its contribution to the errors of m2 fitted to u2 alone and to u3 alone, kg.
    pub m2_single_bias: [f64; 2],
}

/// The homework model's errors on a file with ground truth, split by cause.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthExplanation {
    /// The declared constants.
    pub truth: SpinbotParameters,
    /// Every effect the file declares, in header order.
    pub effects: Vec<OmittedEffect>,
    /// Learned minus true m1, m2 (kg) and g (m/s²).
    pub error: [f64; 3],
    /// `error` in standard errors.
    pub error_in_std_errors: [f64; 3],
    /// The effects' contributions summed.
    pub effects_sum: [f64; 3],
    /// `error − effects_sum`: sensor noise, the differentiated accelerations,
    /// the sampling (and, for g, the second-order terms).
    pub rest: [f64; 3],
    /// `rest` in standard errors.
    pub rest_in_std_errors: [f64; 3],
    /// Learned minus true m2 of the fits to u2 alone and to u3 alone, kg.
    pub m2_single_error: [f64; 2],
    /// Their part the effects do not explain, kg.
    pub m2_single_rest: [f64; 2],
}

/// What the homework's fit gave, as the explanation needs it.
pub(super) struct Learned<'a> {
    /// The stacked features Φ of the homework's model.
    pub phi: &'a nalgebra::DMatrix<f64>,
    /// The least-squares fit of Φ θ ≈ U.
    pub fit: &'a LeastSquaresFit,
    /// Recovered m1, m2, g.
    pub constants: SpinbotParameters,
    /// Their standard errors.
    pub std_error: [f64; 3],
    /// m2 fitted to u2 alone and to u3 alone.
    pub m2_single: [f64; 2],
}

/// The kinds of omitted effect.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Inertia,
    Viscous,
    Coulomb,
}

/// Every effect a `# truth` header can declare: key, joint (0-based), kind,
/// Markdown name, TeX term, unit.
const EFFECTS: [(&str, usize, Kind, &str, &str, &str); 7] = [
    (
        "I2",
        1,
        Kind::Inertia,
        "the rotational inertia $I_2$ about joint 2",
        "I_2\\ddot q_2",
        "kg m²",
    ),
    (
        "b1",
        0,
        Kind::Viscous,
        "viscous friction $b_1$ in joint 1",
        "b_1\\dot q_1",
        "N s/m",
    ),
    (
        "b2",
        1,
        Kind::Viscous,
        "viscous friction $b_2$ in joint 2",
        "b_2\\dot q_2",
        "N m s/rad",
    ),
    (
        "b3",
        2,
        Kind::Viscous,
        "viscous friction $b_3$ in joint 3",
        "b_3\\dot q_3",
        "N s/m",
    ),
    (
        "fc1",
        0,
        Kind::Coulomb,
        "Coulomb friction $f_{c1}$ in joint 1",
        "f_{c1}\\operatorname{sign}\\dot q_1",
        "N",
    ),
    (
        "fc2",
        1,
        Kind::Coulomb,
        "Coulomb friction $f_{c2}$ in joint 2",
        "f_{c2}\\operatorname{sign}\\dot q_2",
        "N m",
    ),
    (
        "fc3",
        2,
        Kind::Coulomb,
        "Coulomb friction $f_{c3}$ in joint 3",
        "f_{c3}\\operatorname{sign}\\dot q_3",
        "N",
    ),
];

/// The units of u1, u2, u3.
const FORCE_UNITS: [&str; 3] = ["N", "N m", "N"];

/// The extended model's inertial parameters (the homework's θ and I2), in TeX.
const INERTIAL_TEX: [&str; 4] = ["m_1 + m_2", "m_2", "(m_1 + m_2)\\,g", "I_2"];

/// The feature that multiplies m2 in u2 and in u3, in TeX.
const M2_FEATURES: [&str; 2] = [
    "2\\dot q_3\\dot q_2 q_3 + q_3^2\\ddot q_2",
    "\\ddot q_3 - q_3\\dot q_2^2",
];

/// The true parameters of the extended model ([`super::EXTENDED_NAMES`]);
/// an effect the file does not declare is zero.
pub(super) fn extended_truth(truth: &Truth) -> [f64; EXTENDED_PARAMETERS] {
    let theta = theta_of(&truth.parameters);
    let mut values = [0.0; EXTENDED_PARAMETERS];
    values[..3].copy_from_slice(theta.as_slice());
    for (slot, (key, ..)) in EFFECTS.iter().enumerate() {
        values[3 + slot] = truth.value(key).unwrap_or(0.0);
    }
    values
}

/// Errors of m1, m2 and g (to first order) caused by an error `d` of θ
/// around the true θ of `p`: `m1 = θ1 − θ2`, `m2 = θ2`,
/// `g = θ3 / θ1 ≈ g + (δθ3 − g δθ1) / θ1`.
fn constants_error(p: &SpinbotParameters, d: &DVector<f64>) -> [f64; 3] {
    let theta1 = p.m1 + p.m2;
    [d[0] - d[1], d[1], (d[2] - p.g * d[0]) / theta1]
}

/// Splits the homework model's errors on `data` by the effects `truth` declares.
pub(super) fn explain(
    truth: &Truth,
    data: &SpinbotData,
    learned: &Learned<'_>,
) -> TruthExplanation {
    let n = data.len();
    let p = truth.parameters;
    let column = |j: usize| -> Vec<f64> {
        learned
            .phi
            .view((j * n, 1), (n, 1))
            .iter()
            .copied()
            .collect()
    };
    let m2_features = [column(1), column(2)];
    let mut effects = Vec::new();
    for &(key, joint, kind, name, term, unit) in &EFFECTS {
        let Some(value) = truth.value(key) else {
            continue;
        };
        let term_values: Vec<f64> = (0..n)
            .map(|k| {
                value
                    * match kind {
                        Kind::Inertia => data.qdd()[joint][k],
                        Kind::Viscous => data.qd()[joint][k],
                        Kind::Coulomb => sign(data.qd()[joint][k]),
                    }
            })
            .collect();
        let mut d = DVector::zeros(3 * n);
        d.rows_mut(joint * n, n).copy_from_slice(&term_values);
        let theta_bias = learned.fit.coefficients_of(&d);
        let bias = constants_error(&p, &theta_bias);
        let m2_single_bias = std::array::from_fn(|i| {
            if joint == i + 1 {
                fit_one(&m2_features[i], &term_values).0
            } else {
                0.0
            }
        });
        let term_rms = rms(term_values.iter().copied());
        effects.push(OmittedEffect {
            key,
            joint: joint + 1,
            name,
            term,
            value,
            unit,
            rms: term_rms,
            share_of_rms: term_rms / rms(data.u()[joint].iter().copied()),
            mean: mean(&term_values),
            theta_bias: [theta_bias[0], theta_bias[1], theta_bias[2]],
            bias,
            bias_in_std_errors: std::array::from_fn(|i| bias[i] / learned.std_error[i]),
            m2_single_bias,
        });
    }
    let c = &learned.constants;
    let error = [c.m1 - p.m1, c.m2 - p.m2, c.g - p.g];
    let effects_sum: [f64; 3] =
        std::array::from_fn(|i| effects.iter().map(|e| e.bias[i]).sum::<f64>());
    let rest: [f64; 3] = std::array::from_fn(|i| error[i] - effects_sum[i]);
    let m2_single_error = learned.m2_single.map(|m| m - p.m2);
    let m2_single_rest = std::array::from_fn(|i| {
        m2_single_error[i] - effects.iter().map(|e| e.m2_single_bias[i]).sum::<f64>()
    });
    TruthExplanation {
        truth: p,
        error,
        error_in_std_errors: std::array::from_fn(|i| error[i] / learned.std_error[i]),
        effects_sum,
        rest,
        rest_in_std_errors: std::array::from_fn(|i| rest[i] / learned.std_error[i]),
        m2_single_error,
        m2_single_rest,
        effects,
    }
}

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
            e.name,
            e.term,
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
            list(&|e| format!("${}$: {}", e.term, signed(e.bias[2]))),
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

/// The extended model's parameters against the truth: relative errors
/// (`None` where the truth is zero) and deviations in standard errors.
pub(super) struct ExtendedCheck {
    pub truth: Vec<f64>,
    pub relative_error: Vec<Option<f64>>,
    pub deviation: Vec<f64>,
    pub verdict: String,
}

/// How far the extended model's `theta` (standard errors `se`) lies from the truth.
pub(super) fn check_extended(truth: &Truth, theta: &[f64], se: &[f64]) -> ExtendedCheck {
    let values = extended_truth(truth);
    let relative_error: Vec<Option<f64>> = values
        .iter()
        .zip(theta)
        .map(|(t, v)| (*t != 0.0).then(|| (v - t) / t))
        .collect();
    let deviation: Vec<f64> = values
        .iter()
        .zip(theta)
        .zip(se)
        .map(|((t, v), s)| (v - t) / s)
        .collect();
    let worst_z = deviation.iter().fold(0.0_f64, |w, z| w.max(z.abs()));
    let worst_relative = |range: std::ops::Range<usize>| {
        relative_error[range]
            .iter()
            .flatten()
            .fold(0.0_f64, |w, e| w.max(e.abs()))
    };
    let far: Vec<&str> = super::EXTENDED_NAMES
        .iter()
        .zip(&deviation)
        .filter(|(_, z)| z.abs() > AGREEMENT_STANDARD_ERRORS)
        .map(|(name, _)| *name)
        .collect();
    let verdict = if far.is_empty() {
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
    };
    ExtendedCheck {
        truth: values.to_vec(),
        relative_error,
        deviation,
        verdict,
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
            format!("${}$", e.term),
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
