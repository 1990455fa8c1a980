//! The chapter's tables of Problem 2.1: the learned θ, the fit per joint,
//! and the split of the homework model's errors by the effects the data
//! declare.

use super::truth;
use crate::exhibits::prose::{Notation, Place, number, significant};
use crate::exhibits::spinbot::{FORCE_SYMBOLS, FORCE_UNITS};
use crate::exhibits::table::{Align, Table};
use rlbook::spinbot::learning::{PARAMETERS, SpinbotResults, THETA_UNITS, theta_of};

/// What each entry of θ stands for, in TeX.
const THETA_LATEX: [&str; PARAMETERS] = ["m_1 + m_2", "m_2", "(m_1 + m_2)\\,g"];

/// The learned θ (2.1 d), with standard errors and, when the data declare
/// it, the true value: table `spinbot-theta`.
pub fn theta_table(report: &SpinbotResults) -> Table {
    let truth = report.truth.as_ref().map(theta_of);
    let mut table = Table::new("spinbot-theta")
        .column("parameter", Align::Left)
        .column("meaning", Align::Left)
        .column("learned value", Align::Right)
        .column("standard error", Align::Right);
    if truth.is_some() {
        table = table.column("true value", Align::Right);
    }
    for i in 0..PARAMETERS {
        let unit = THETA_UNITS[i];
        let mut row = vec![
            format!("$\\theta_{}$", i + 1),
            format!("${}$", THETA_LATEX[i]),
            format!("{}\u{a0}{unit}", significant(report.theta[i], 5)),
            format!("{}\u{a0}{unit}", significant(report.theta_std_error[i], 2)),
        ];
        if let Some(t) = &truth {
            row.push(format!("{}\u{a0}{unit}", significant(t[i], 5)));
        }
        table.push(row);
    }
    table
}

/// The `spinbot-fit` cell of a joint whose signal is constant over the log.
const R2_UNDEFINED: &str = "undefined";

/// How well the model fits each joint (2.1 f): table `spinbot-fit`.
pub fn fit_table(report: &SpinbotResults) -> Table {
    let mut t = Table::new("spinbot-fit")
        .column("joint", Align::Left)
        .column("RMSE", Align::Right)
        .column("$R^2$", Align::Right)
        .column("lag-1 autocorrelation of the residual", Align::Right);
    let cell = |x: f64, notation| number(x, notation, Place::Text);
    for j in 0..3 {
        t.push(vec![
            FORCE_SYMBOLS[j].to_string(),
            format!(
                "{}\u{a0}{}",
                cell(report.rmse[j], Notation::Decimals(3)),
                FORCE_UNITS[j]
            ),
            if report.r2_defined[j] {
                cell(report.r2[j], Notation::Decimals(4))
            } else {
                R2_UNDEFINED.to_string()
            },
            cell(report.residual_autocorrelation[j], Notation::Decimals(2)),
        ]);
    }
    t
}

/// The split of the homework model's errors by the truth's effects (the
/// section after 2.1 f): table `spinbot-bias`, without rows when the data
/// declare no truth.
pub fn bias_table(report: &SpinbotResults) -> Table {
    truth::bias_table(
        report.explanation.as_ref(),
        [report.m1_std_error, report.m2_std_error, report.g_std_error],
        [report.m2_from_u2_std_error, report.m2_from_u3_std_error],
    )
}
