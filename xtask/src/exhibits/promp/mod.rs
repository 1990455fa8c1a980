//! The ProMP chapter's exhibits and judging sentences (Problem 2.2 f–i):
//! the basis, the three fits and the conditioning as figures, the fits'
//! table ([`figures`]), and the sentences that judge them ([`verdicts`]),
//! all from [`rlbook::promp::homework`]'s results.

mod figures;
mod verdicts;

use super::Exhibits;
use rlbook::promp::{FitSummary, ProMpResults};
use serde_json::{Value, json};

/// The figures and the table of the chapter, in chapter order.
pub fn exhibits(report: &ProMpResults) -> Exhibits {
    figures::exhibits(report)
}

/// The chapter's words under its results key ([`super::overlay`]): each
/// fit's verdict, the comparison of the basis sizes, and the conditioning's
/// analysis with the side of the prior mean the via point lies on.
pub fn prose(report: &ProMpResults) -> Value {
    let fit = |f: &FitSummary| json!({ "verdict": verdicts::fit_verdict(f.rmse, f.spread) });
    let c = &report.conditioning;
    json!({
        "n30": fit(&report.n30),
        "n20": fit(&report.n20),
        "n10": fit(&report.n10),
        "h_analysis": verdicts::h_analysis(
            &[&report.n30, &report.n20, &report.n10],
            report.demo_half_period,
            report.demo_std_max,
        ),
        "conditioning": {
            "prior_side": if c.prior_z >= 0.0 { "above" } else { "below" },
            "verdict": verdicts::conditioning_verdict(
                c.prior_z,
                c.prior_std_at_via.powi(2) / c.var,
                c.std_ratio_at_start,
                c.min_std_ratio_far,
                c.samples_max_dev_at_via / c.cond_std_at_via,
            ),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rlbook::course::imitation::multi_demos;
    use rlbook::course::numpy::RandomState;

    #[test]
    fn the_sentences_judge_the_homework_s_fits_and_conditioning() {
        let mut rng = RandomState::new(0);
        let report =
            rlbook::promp::homework(&multi_demos(), &mut || rng.standard_normal()).unwrap();
        let words = prose(&report);
        assert_eq!(words["conditioning"]["prior_side"], "above");
        let verdict = words["conditioning"]["verdict"].as_str().unwrap();
        assert!(
            verdict.contains("within one prior standard deviation"),
            "{verdict}"
        );
        assert!(
            words["n10"]["verdict"]
                .as_str()
                .unwrap()
                .starts_with("is too coarse")
        );
        assert!(
            words["n30"]["verdict"]
                .as_str()
                .unwrap()
                .starts_with("reproduces")
        );
    }
}
