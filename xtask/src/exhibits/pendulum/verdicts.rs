//! The sentences of the pendulum chapter that judge its numbers: each
//! variant's run, the gain study, the slowed runs within the torque limits,
//! and the whole chapter's verdict, chosen by thresholds stated here from
//! [`rlbook::pendulum::homework`]'s measurements.

use super::label;
use crate::exhibits::prose::{Sci, factor};
use rlbook::pendulum::{FeasibleRun, GainStudyRow, PendulumResults, TRACKED_RMSE, VariantResults};

/// One variant's run under the torque limit.
pub(super) fn variant_verdict(v: &VariantResults, limit: f64) -> String {
    let worst = v.rmse[0].max(v.rmse[1]);
    // What the movement itself needs is the unlimited run's torque; the
    // demanded torque under saturation is inflated by the error it caused.
    let needed = v.unlimited_peak_torque[0].max(v.unlimited_peak_torque[1]);
    if !v.limit_hit && worst < TRACKED_RMSE {
        format!(
            "Feasible: the torque stays within ±{limit:.0} N m (peak {needed:.1} N m) and the arm \
             follows the DMP within {} rad RMSE.",
            Sci(worst, 1)
        )
    } else if worst < TRACKED_RMSE {
        format!(
            "Feasible but at the limit: the motors saturate for {:.0} % of the time, yet the arm \
             stays within {} rad RMSE of the DMP.",
            100.0 * v.saturated_fraction_any,
            Sci(worst, 1)
        )
    } else {
        format!(
            "Not feasible: following this DMP takes up to {needed:.0} N m where the motors give \
             {limit:.0}; they saturate for {:.0} % of the time and the arm misses the reference \
             by up to {:.2} rad (RMSE {worst:.2} rad), while with unlimited torque the same \
             controller tracks within {} rad.",
            100.0 * v.saturated_fraction_any,
            v.max_error[0].max(v.max_error[1]),
            Sci(v.unlimited_rmse[0].max(v.unlimited_rmse[1]), 1)
        )
    }
}

/// The gain study.
pub(super) fn gain_verdict(rows: &[GainStudyRow]) -> String {
    let worst = |r: [f64; 2]| r[0].max(r[1]);
    let falls = |joint: Option<usize>| {
        let err = |r: &GainStudyRow| joint.map_or(worst(r.rmse_unlimited), |j| r.rmse_unlimited[j]);
        rows.windows(2).all(|w| err(&w[1]) < err(&w[0]))
    };
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    let span = format!(
        "from {} to {} rad between $\\omega$ = {} and {} rad/s",
        Sci(worst(first.rmse_unlimited), 1),
        Sci(worst(last.rmse_unlimited), 1),
        first.omega,
        last.omega
    );
    let head = if falls(Some(0)) && falls(Some(1)) {
        format!(
            "Without the limit, every increase of the gains shrinks the tracking error of both \
             joints (the worse joint's {span}), as the exactly linearized error dynamics promise."
        )
    } else if falls(None) {
        format!(
            "Without the limit, every increase of the gains shrinks the worse joint's error \
             ({span}), though not every step helps both joints."
        )
    } else {
        "Without the limit, higher gains do not always shrink the tracking error here, which \
         points at the discretization (zero-order hold) rather than the model."
            .to_string()
    };
    let best_limited = rows
        .iter()
        .map(|r| worst(r.rmse_limited))
        .fold(f64::INFINITY, f64::min);
    let tail = if best_limited > 10.0 * TRACKED_RMSE {
        format!(
            " With the limit, no gain rescues the movement: the best RMSE is {best_limited:.2} \
             rad, so the motors, not the controller, set the error."
        )
    } else {
        format!(
            " With the limit, high enough gains bring the RMSE down to {} rad.",
            Sci(best_limited, 1)
        )
    };
    format!("{head}{tail}")
}

/// The slowed runs: which paths fit the limit, by how much slower.
pub(super) fn feasible_verdict(runs: &[FeasibleRun], limit: f64) -> String {
    let own: Vec<&FeasibleRun> = runs.iter().filter(|r| r.path_of == r.name).collect();
    let failed: Vec<String> = own
        .iter()
        .filter(|r| !r.feasible)
        .map(|r| label(&r.name))
        .collect();
    let ok: Vec<&FeasibleRun> = own.iter().copied().filter(|r| r.feasible).collect();
    let mut s = String::new();
    if !ok.is_empty() {
        let taus: Vec<f64> = ok.iter().filter_map(|r| r.tau).collect();
        let (lo, hi) = (
            taus.iter().copied().fold(f64::INFINITY, f64::min),
            taus.iter().copied().fold(0.0, f64::max),
        );
        let need = ok
            .iter()
            .map(|r| r.peak_torque_at_unit_tau[0].max(r.peak_torque_at_unit_tau[1]))
            .fold(0.0, f64::max);
        let gravity = ok
            .iter()
            .map(|r| r.gravity_peak_torque[0].max(r.gravity_peak_torque[1]))
            .fold(0.0, f64::max);
        let worst_rmse = ok
            .iter()
            .map(|r| r.rmse[0].max(r.rmse[1]))
            .fold(0.0, f64::max);
        let range = if hi - lo < 0.005 {
            format!("$\\tau$ = {lo:.3}")
        } else {
            format!("$\\tau$ between {lo:.3} and {hi:.3}")
        };
        s.push_str(&format!(
            "Slowed to {range}, {} the simulated arm: at the demonstration's speed the path \
             needs up to {need:.0} N m, and since inertial and Coriolis torques fall with \
             $\\tau^2$ they fit the ±{limit:.0} N m beside gravity, which does not fall and \
             takes up to {gravity:.1} N m of it. Under the limit the arm then tracks each of \
             them within {} rad RMSE.",
            if ok.len() == 1 {
                format!("the {} path can be followed by", label(&ok[0].name))
            } else {
                format!("all {} paths can be followed by", ok.len())
            },
            Sci(worst_rmse, 1)
        ));
    }
    if !failed.is_empty() {
        s.push_str(&format!(
            " No slowing makes {} feasible: gravity alone along the path exceeds the limit.",
            failed.join(" or ")
        ));
    }
    let tau_variants: Vec<String> = runs
        .iter()
        .filter(|r| r.path_of != r.name)
        .filter_map(|r| {
            r.slowdown.map(|f| {
                format!(
                    "$\\tau$ = {} would have to run {} times slower",
                    r.variant_tau,
                    factor(f)
                )
            })
        })
        .collect();
    if !tau_variants.is_empty() {
        s.push_str(&format!(
            " The homework's {}.",
            tau_variants.join(" and the homework's ")
        ));
    }
    s.trim_start().to_string()
}

/// The chapter's overall sentence: how many variants the arm follows.
pub(super) fn verdict(report: &PendulumResults) -> String {
    let (variants, arm) = (&report.variants, &report.arm.arm);
    match (report.n_tracked, report.n_limit_hit) {
        (n, 0) if n == variants.len() => "Every DMP variant is physically feasible on the arm: \
             no torque limit is reached and computed torque follows each reference closely."
            .to_string(),
        (0, _) => format!(
            "None of the {} DMP variants is feasible on the real arm: the homework's rollouts \
             integrate accelerations no ±{:.0} N m motor can produce, and with the limit in \
             place the arm misses the references by up to {:.1} rad.",
            variants.len(),
            arm.torque_limit[0],
            variants
                .iter()
                .flat_map(|v| v.max_error)
                .fold(0.0, f64::max)
        ),
        (n, hit) => format!(
            "{n} of the {} DMP variants are tracked within {TRACKED_RMSE} rad RMSE; {hit} run into \
             the ±{:.0} N m limit.",
            variants.len(),
            arm.torque_limit[0]
        ),
    }
}
