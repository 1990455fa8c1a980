//! The names of a simulated file's ground truth (the section after 2.1 f):
//! what each effect a header can declare is called and the term it adds,
//! and the table of the split of the homework model's errors by them
//! (`spinbot-bias`), from [`rlbook::spinbot::learning::TruthExplanation`].

use crate::exhibits::prose::{self, significant};
use crate::exhibits::table::{Align, Table};
use rlbook::spinbot::learning::TruthExplanation;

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
        assert_eq!(
            unit_cell("0.3", "N m s/rad"),
            "0.3\u{a0}N\u{a0}m\u{a0}s/rad"
        );
    }
}
