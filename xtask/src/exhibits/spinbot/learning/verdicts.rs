//! The sentences that judge the learned model (Problem 2.1 e–f), each chosen
//! from the numbers: are the masses plausible, is the fit accurate, what do
//! the residuals say, and how would a richer model do.

use crate::exhibits::spinbot::FORCE_SYMBOLS;
use rlbook::spinbot::data::SpinbotParameters;
use rlbook::spinbot::learning::{
    AGREEMENT_STANDARD_ERRORS, EXTENDED_PARAMETERS, ExtendedModel, R2_ACCEPTABLE, ResidualKind,
};

/// "u₁", "u₁ and u₃", "u₁, u₂ and u₃" for the joints `pick` selects.
pub(super) fn joint_list(pick: impl Fn(usize) -> bool) -> String {
    let picked: Vec<&str> = (0..3)
        .filter(|&j| pick(j))
        .map(|j| FORCE_SYMBOLS[j])
        .collect();
    and_list(&picked)
}

/// "a", "a and b", "a, b and c".
pub(super) fn and_list<S: AsRef<str>>(items: &[S]) -> String {
    match items {
        [] => String::new(),
        [one] => one.as_ref().to_owned(),
        [init @ .., last] => {
            let init: Vec<&str> = init.iter().map(AsRef::as_ref).collect();
            format!("{} and {}", init.join(", "), last.as_ref())
        }
    }
}

pub(super) fn judge_plausibility(
    p: &SpinbotParameters,
    gravity: bool,
    m2_consistent: bool,
    g_uncertain: bool,
) -> String {
    let mut problems = Vec::new();
    if p.m1 <= 0.0 || p.m1.is_nan() {
        problems.push("$m_1 = \\theta_1 - \\theta_2$ comes out negative".to_owned());
    }
    if p.m2 <= 0.0 || p.m2.is_nan() {
        problems.push("$m_2 = \\theta_2$ comes out negative".to_owned());
    }
    if !gravity {
        problems.push("$g = \\theta_3/\\theta_1$ is far from Earth's gravity".to_owned());
    }
    if !m2_consistent {
        problems.push(format!(
            "the $u_2$ and $u_3$ equations, fitted alone, disagree on $m_2$ by more than \
             {AGREEMENT_STANDARD_ERRORS} standard errors"
        ));
    }
    let mut verdict = if problems.is_empty() {
        "Yes: the masses follow from $\\theta$ ($m_2 = \\theta_2$, $m_1 = \\theta_1 - \\theta_2$, $g = \\theta_3/\\theta_1$), both are positive, \
         the two equations that carry $m_2$ agree on it, and $g$ matches Earth's gravity within the \
         tolerance, so the learned inverse dynamics are physically plausible."
            .to_owned()
    } else {
        let last = problems.pop().unwrap_or_default();
        let listed = if problems.is_empty() {
            last
        } else {
            format!("{}, and {last}", problems.join(", "))
        };
        format!(
            "Algebraically yes ($m_2 = \\theta_2$, $m_1 = \\theta_1 - \\theta_2$, $g = \\theta_3/\\theta_1$), physically no: {listed}. \
             The learned numbers fit the data but cannot be the robot's constants, so the \
             model's structure does not match the robot that produced the data."
        )
    };
    if g_uncertain {
        verdict.push_str(
            " Moreover $g$ is poorly determined: its standard error exceeds the tolerance, since \
             only the variation of $\\ddot q_1$ separates $(m_1 + m_2)\\ddot q_1$ from $(m_1 + m_2) g$.",
        );
    }
    verdict
}

pub(super) fn judge_truth(
    truth: Option<&SpinbotParameters>,
    p: &SpinbotParameters,
    se: [f64; 3],
) -> String {
    let Some(t) = truth else {
        return String::new();
    };
    // Deviation from the truth in standard errors.
    let z = [
        (p.m1 - t.m1) / se[0],
        (p.m2 - t.m2) / se[1],
        (p.g - t.g) / se[2],
    ];
    if z.iter().all(|z| z.abs() <= AGREEMENT_STANDARD_ERRORS) {
        format!(
            "The data were simulated, so the true constants are known: every recovered value \
             lies within {AGREEMENT_STANDARD_ERRORS} standard errors of the truth, a deviation \
             the sensor noise explains."
        )
    } else {
        format!(
            "The data were simulated, so the true constants are known: at least one recovered \
             value lies more than {AGREEMENT_STANDARD_ERRORS} standard errors from the truth, a \
             bias beyond what the noise explains."
        )
    }
}

pub(super) fn judge_accuracy(r2: &[f64; 3], kinds: &[ResidualKind; 3], acceptable: bool) -> String {
    let percent = 100.0 * R2_ACCEPTABLE;
    let poor = joint_list(|j| r2[j] < R2_ACCEPTABLE || r2[j].is_nan());
    let systematic = joint_list(|j| kinds[j] == ResidualKind::Systematic);
    let differenced = joint_list(|j| kinds[j] == ResidualKind::Differenced);
    let mut verdict = if acceptable {
        format!(
            "The accuracy is acceptable: the predictions follow the measurements on every joint \
             and the model explains at least {percent:.0} % of each signal's variance."
        )
    } else {
        format!(
            "The accuracy is not acceptable for model-based control: the model explains less \
             than {percent:.0} % of the variance of {poor}."
        )
    };
    if systematic.is_empty() && differenced.is_empty() {
        verdict.push_str(" The residuals are uncorrelated in time, as sensor noise would be.");
    }
    if !systematic.is_empty() {
        verdict.push_str(&format!(
            " The residuals of {systematic} are positively correlated in time: {} error remains \
             that is not sensor noise.",
            if acceptable {
                "a small systematic"
            } else {
                "a systematic"
            }
        ));
    }
    if !differenced.is_empty() {
        verdict.push_str(&format!(
            " The residuals of {differenced} alternate in sign from sample to sample, the \
             signature of noise in accelerations obtained by differencing velocities."
        ));
    }
    verdict
}

pub(super) fn suggest_improvement(
    kinds: &[ResidualKind; 3],
    acceptable: bool,
    m2_consistent: bool,
    extended_improves: Option<[bool; 3]>,
) -> String {
    let mut advice: Vec<String> = Vec::new();
    if !m2_consistent {
        advice.push(
            "Since $u_2$ and $u_3$ disagree on $m_2$, the equations do not describe this robot: fix the \
             structure first."
                .to_owned(),
        );
    }
    let improves = extended_improves.unwrap_or([false; 3]);
    let better = joint_list(|j| improves[j]);
    if !better.is_empty() {
        advice.push(format!(
            "Add the missing physics as features: a rotational inertia $I_2 \\ddot q_2$ about joint 2 \
             (link and motor, independent of $q_3$) and viscous and Coulomb friction \
             $b_j\\dot q_j + f_{{cj}}\\operatorname{{sign}}\\dot q_j$ on every joint keep the problem linear in \
             {EXTENDED_PARAMETERS} parameters and remove most of the error of {better}; what \
             remains can be learned by a non-parametric regressor (Gaussian process, LWPR) on \
             the residual."
        ));
    }
    let unexplained = joint_list(|j| kinds[j] == ResidualKind::Systematic && !improves[j]);
    if !unexplained.is_empty() {
        advice.push(format!(
            "The systematic residual of {unexplained} is not removed by inertia and friction \
             features: check the time alignment of the logged signals (a finite-difference \
             acceleration belongs to the interval after its sample, not to the sample), look \
             for other unmodelled effects, or learn the residual non-parametrically."
        ));
    }
    let differenced = joint_list(|j| kinds[j] == ResidualKind::Differenced);
    if !differenced.is_empty() {
        advice.push(format!(
            "For {differenced}, low-pass filter the differentiated accelerations (or estimate \
             $\\ddot q$ with a smoothing filter) and weight each equation by its noise (weighted least \
             squares)."
        ));
    }
    if advice.is_empty() {
        advice.push(if acceptable {
            "Nothing in the residuals asks for new features; longer and more exciting \
             trajectories (larger, more varied $\\ddot q_1$ and $\\dot q_2$) would shrink the parameters' \
             uncertainty further."
                .to_owned()
        } else {
            "The residuals look like white noise: reduce the noise (better sensors, filtering, \
             weighted least squares) and collect longer, more exciting trajectories."
                .to_owned()
        });
    }
    advice.join(" ")
}

/// How the extended model compares with the homework's, from the joints it
/// improves, the residuals still correlated in time (beyond `threshold`)
/// and whether its constants are plausible where the homework's
/// (`basic_plausible`) are or are not.
pub(super) fn extended_verdict(e: &ExtendedModel, threshold: f64, basic_plausible: bool) -> String {
    let better = joint_list(|j| e.improves[j]);
    let still_structured = joint_list(|j| {
        ResidualKind::classify(e.residual_autocorrelation[j], threshold) == ResidualKind::Systematic
    });
    let mut verdict = if better.is_empty() {
        "The extra features change the fit little: the homework's features already capture \
         what the data can show."
            .to_owned()
    } else {
        format!(
            "The extra features pay off: they remove at least half of the unexplained variance \
             of {better}."
        )
    };
    if !still_structured.is_empty() {
        verdict.push_str(&format!(
            " The residuals of {still_structured} are still positively correlated in time."
        ));
    }
    verdict.push_str(match (basic_plausible, e.plausible) {
        (false, true) => {
            " With them the recovered masses are positive and g is close to Earth's gravity: \
             the constants become physically plausible."
        }
        (true, false) => " With them, though, the recovered constants are no longer plausible.",
        _ => "",
    });
    verdict
}
