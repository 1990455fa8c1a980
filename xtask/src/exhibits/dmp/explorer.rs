//! What the page's DMP explorer needs to roll the trained DMP out again in
//! the browser, to the bit of [`rlbook::dmp::Dmp::rollout`]: its gains,
//! phase rate, time grid, basis (centres, widths and the exponent below
//! which a function is left out) and weights, the rollout start, the
//! demonstration it is drawn against, the homework's cases the reset
//! buttons return to, the sliders' ranges, and the look of the book's
//! figures. Written as `dmp-explorer.json` beside the figures; the
//! explorer itself is `book/theme/explorer.js`.

use super::{goal_label, tau_label};
use crate::exhibits::plot::{Look, look};
use crate::exhibits::prose::subscript;
use rlbook::course::imitation::Demonstration;
use rlbook::dmp::{COURSE_START, DmpResults, SETTLE_FRACTION};
use serde::Serialize;

/// The file the explorer's data are written to, under `generated/`.
pub const FILE: &str = "dmp-explorer.json";

/// Room the goal and start sliders leave around the homework's values, rad.
const SLIDER_MARGIN: f64 = 0.5;
/// The range of the τ slider.
const TAU_RANGE: (f64, f64) = (0.25, 2.0);
/// The step of every slider.
const SLIDER_STEP: f64 = 0.01;

/// The explorer's data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DmpExplorer {
    pub alpha: f64,
    pub beta: f64,
    pub alpha_z: f64,
    pub tau: f64,
    pub dt: f64,
    pub n_steps: usize,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub centres: Vec<f64>,
    pub widths: Vec<f64>,
    /// [`rlbook::dmp::DmpBasis::negligible`].
    pub negligible: f64,
    /// `weights[j][i]`: weight `w_i` of joint `j`.
    pub weights: Vec<Vec<f64>>,
    pub settle_fraction: f64,
    /// The demonstration the rollouts are drawn against.
    pub demo: Series,
    /// The homework's cases, for the reset buttons.
    pub cases: Vec<Case>,
    /// Per joint, the goal slider's range.
    pub goal_range: Vec<(f64, f64)>,
    /// Per joint, the start slider's range.
    pub start_range: Vec<(f64, f64)>,
    pub tau_range: (f64, f64),
    pub step: f64,
    pub x_label: String,
    pub y_labels: Vec<String>,
    pub look: Look,
}

/// A time series per joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    pub t: Vec<f64>,
    pub q: Vec<Vec<f64>>,
}

/// One of the homework's rollouts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    pub label: String,
    pub goal: Vec<f64>,
    pub tau: f64,
    pub start: Vec<f64>,
}

/// `[lo, hi]` of `values`, widened by [`SLIDER_MARGIN`] on both sides.
fn around(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    (lo - SLIDER_MARGIN, hi + SLIDER_MARGIN)
}

/// The explorer's data from the chapter's results.
pub fn explorer(report: &DmpResults, demo: &Demonstration) -> DmpExplorer {
    let dmp = &report.runs.dmp;
    let p = &report.parameters;
    let case = |label: String, goal: &[f64], tau: f64| Case {
        label,
        goal: goal.to_vec(),
        tau,
        start: COURSE_START.to_vec(),
    };
    let mut cases = vec![case(
        super::reproduction_label(&report.reproduction),
        &report.reproduction.goal,
        report.reproduction.tau,
    )];
    for v in &report.goal_variants {
        cases.push(case(
            goal_label(&v.summary.goal),
            &v.summary.goal,
            v.summary.tau,
        ));
    }
    for v in &report.tau_variants {
        cases.push(case(tau_label(&v.summary), &v.summary.goal, v.summary.tau));
    }
    let dof = dmp.n_dof();
    DmpExplorer {
        alpha: dmp.alpha(),
        beta: dmp.beta(),
        alpha_z: dmp.alpha_z(),
        tau: dmp.tau(),
        dt: dmp.dt(),
        n_steps: p.n_steps,
        start: COURSE_START.to_vec(),
        goal: dmp.goal().to_vec(),
        centres: dmp.basis().centres().to_vec(),
        widths: dmp.basis().widths().to_vec(),
        negligible: dmp.basis().negligible(),
        weights: report.weights.clone(),
        settle_fraction: SETTLE_FRACTION,
        demo: Series {
            t: demo.t.clone(),
            q: demo.q.clone(),
        },
        goal_range: (0..dof)
            .map(|j| around(cases.iter().map(|c| c.goal[j])))
            .collect(),
        start_range: (0..dof)
            .map(|j| around(std::iter::once(COURSE_START[j])))
            .collect(),
        cases,
        tau_range: TAU_RANGE,
        step: SLIDER_STEP,
        x_label: super::figures::TIME_LABEL.to_string(),
        y_labels: (0..dof)
            .map(|j| format!("q{} {}", subscript(j + 1), super::figures::ANGLE_UNIT))
            .collect(),
        look: look(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rlbook::course::imitation::single_demo;

    #[test]
    fn the_data_hold_the_homeworks_cases_within_the_sliders_and_are_small() {
        let demo = single_demo();
        let report = rlbook::dmp::homework(&demo).unwrap();
        let data = explorer(&report, &demo);
        assert_eq!(data.cases.len(), 5);
        for c in &data.cases {
            for j in 0..2 {
                let (lo, hi) = data.goal_range[j];
                assert!(lo < c.goal[j] && c.goal[j] < hi, "{c:?}");
            }
            assert!(data.tau_range.0 <= c.tau && c.tau <= data.tau_range.1);
        }
        assert_eq!(data.weights[0].len(), data.centres.len());
        let bytes = serde_json::to_vec(&data).unwrap().len();
        assert!(bytes < 200_000, "{bytes} bytes");
    }
}
