//! The sentences that judge the model comparison and the forward model,
//! each chosen from the numbers of [`rlbook::spinbot::comparison`]'s
//! results: which model wins per joint, what the physical constraints, the
//! Gaussian process and the semi-parametric model change, what the fold
//! kinds show, and how well the forward model predicts.

use rlbook::spinbot::comparison::ForwardFit;

pub(super) fn judge_forward(
    cv_r2: &[f64; 3],
    fit: &ForwardFit,
    truth_error: Option<[f64; 3]>,
) -> String {
    let good: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j] >= rlbook::spinbot::learning::R2_ACCEPTABLE)
        .map(|j| ["$\\ddot q_1$", "$\\ddot q_2$", "$\\ddot q_3$"][j])
        .collect();
    let poor: Vec<&str> = (0..3)
        .filter(|&j| cv_r2[j].is_nan() || cv_r2[j] < rlbook::spinbot::learning::R2_ACCEPTABLE)
        .map(|j| ["$\\ddot q_1$", "$\\ddot q_2$", "$\\ddot q_3$"][j])
        .collect();
    let mut s = if poor.is_empty() {
        format!(
            "The forward model predicts the held-out accelerations well on every joint \
             (cross-validated R² ≥ {:.2}).",
            rlbook::spinbot::learning::R2_ACCEPTABLE
        )
    } else if good.is_empty() {
        "The forward model predicts none of the held-out accelerations well.".to_owned()
    } else {
        format!(
            "The forward model predicts {} well but not {}.",
            list(&good),
            list(&poor)
        )
    };
    let plausible = fit.m1 > 0.0 && fit.m2 > 0.0 && fit.g > 0.0;
    s.push_str(if plausible {
        " Its constants are physically plausible."
    } else {
        " Its recovered constants are not all positive, so it inherits the inverse model's \
         structural error."
    });
    if let Some(e) = truth_error {
        let worst = e.iter().fold(0.0_f64, |w, x| w.max(x.abs()));
        s.push_str(&if worst <= rlbook::spinbot::learning::G_RELATIVE_TOLERANCE {
            format!(
                " The data were simulated, and the forward model recovers $m_1$, $m_2$ and $g$ to \
                 within {:.1} % of the truth.",
                100.0 * worst
            )
        } else {
            format!(
                " The data were simulated, and the forward model misses the true $m_1$, $m_2$ and $g$ \
                 by up to {:.0} %: the robot's effects that its features lack bias it.",
                100.0 * worst
            )
        });
    }
    s
}

fn list(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => (*one).to_owned(),
        [init @ .., last] => format!("{} and {}", init.join(", "), last),
    }
}
