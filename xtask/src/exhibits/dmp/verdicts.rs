//! The sentences of the DMP report that judge its numbers (Problem 2.2 b–e).
//!
//! Each function reads measurements from the report and chooses, by
//! thresholds stated in the code, the sentence the chapter inserts; the
//! numbers in the sentences are formatted from the same measurements.

use super::{goal_label, settle_percent};
use crate::exhibits::prose::{Sci, fixed, signed};
use rlbook::course::imitation::Demonstration;
use rlbook::dmp::{Damping, GoalVariant, RolloutSummary, StabilitySummary, TauVariant};
use rlbook::stats::range;

pub(super) fn stability_verdict(stability: &[StabilitySummary]) -> String {
    let nominal = &stability[0];
    let all_stable = stability
        .iter()
        .all(|s| s.eigenvalues.iter().all(|l| l.re < 0.0));
    let euler_stable = stability.iter().all(|s| s.euler_spectral_radius < 1.0);
    let same_damping = stability.iter().all(|s| s.damping == nominal.damping);
    let l = nominal.eigenvalues[0];
    let mut text = if !all_stable {
        "The spring–damper is not asymptotically stable: an eigenvalue has a non-negative real part."
            .to_string()
    } else {
        let kind = match nominal.damping {
            Damping::Critical => format!(
                "critically damped ($\\zeta$ = {}): both eigenvalues coincide at $\\lambda$ = {} s⁻¹ for $\\tau$ = {}, the fastest approach to $g$ without overshoot",
                fixed(nominal.damping_ratio, 3),
                fixed(l.re, 2),
                nominal.tau
            ),
            Damping::Underdamped => format!(
                "underdamped ($\\zeta$ = {}): the eigenvalues $\\lambda$ = {} ± {}i s⁻¹ ($\\tau$ = {}) have negative real parts, so the joint converges to $g$ but overshoots and oscillates about it",
                fixed(nominal.damping_ratio, 3),
                fixed(l.re, 2),
                fixed(l.im.abs(), 2),
                nominal.tau
            ),
            Damping::Overdamped => format!(
                "overdamped ($\\zeta$ = {}): both eigenvalues are real and negative (slowest $\\lambda$ = {} s⁻¹ for $\\tau$ = {}), so the joint creeps to $g$ without overshoot",
                fixed(nominal.damping_ratio, 3),
                fixed(l.re, 2),
                nominal.tau
            ),
        };
        format!(
            "Once the phase has faded, every joint is a stable spring–damper, {kind}; the time constant is {:.3} s.",
            nominal.time_constant
        )
    };
    if same_damping && all_stable {
        text.push_str(
            " Changing $\\tau$ scales both eigenvalues by $\\tau$ but leaves the damping ratio unchanged.",
        );
    }
    let worst = stability
        .iter()
        .map(|s| s.euler_spectral_radius)
        .fold(0.0, f64::max);
    if euler_stable {
        text.push_str(&format!(
            " The Euler rollout is stable too: its spectral radius is at most {worst:.4} < 1."
        ));
    } else {
        text.push_str(&format!(
            " The Euler rollout with this $\\Delta t$ is not: its spectral radius reaches {worst:.4} ≥ 1."
        ));
    }
    text
}

pub(super) fn reproduction_verdict(rep: &RolloutSummary, demo: &Demonstration) -> String {
    let relative: Vec<f64> = rep
        .max_error
        .iter()
        .zip(&demo.q)
        .map(|(e, q)| e / range(q))
        .collect();
    let (j, worst) =
        relative.iter().copied().enumerate().fold(
            (0, 0.0),
            |best, (j, r)| if r > best.1 { (j, r) } else { best },
        );
    let quality = if worst < 0.01 {
        "follows the demonstration closely"
    } else if worst < 0.05 {
        "follows the demonstration approximately"
    } else {
        "deviates visibly from the demonstration"
    };
    format!(
        "The reproduction {quality}: the largest deviation is {} rad on joint {}, {:.2} % of that joint's range of motion, and the rollout ends {} rad from the goal.",
        Sci(rep.max_error[j], 2),
        j + 1,
        100.0 * worst,
        Sci(rep.final_distance, 1)
    )
}

pub(super) fn goal_interpretation(variants: &[GoalVariant]) -> String {
    let band_percent = settle_percent();
    let mut parts = Vec::new();
    let reached: Vec<bool> = variants
        .iter()
        .map(|v| v.summary.settle_time.iter().all(Option::is_some))
        .collect();
    let ends: Vec<String> = variants
        .iter()
        .map(|v| {
            format!(
                "{} rad from {}",
                Sci(v.summary.final_distance, 1),
                goal_label(&v.summary.goal)
            )
        })
        .collect();
    if reached.iter().all(|&r| r) {
        parts.push(format!(
            "Both rollouts reach their new goals: they end {}.",
            ends.join(" and ")
        ));
    } else {
        for (v, r) in variants.iter().zip(&reached) {
            parts.push(if *r {
                format!(
                    "With {} the rollout settles at its goal (it ends {} rad from it).",
                    goal_label(&v.summary.goal),
                    Sci(v.summary.final_distance, 1)
                )
            } else {
                format!(
                    "With {} the rollout is not within {band_percent} % of its goal at the end ({:.2} rad away).",
                    goal_label(&v.summary.goal), v.summary.final_distance
                )
            });
        }
    }
    let residual = variants
        .iter()
        .map(|v| v.superposition_residual)
        .fold(0.0, f64::max);
    let shift_time = variants
        .iter()
        .flat_map(|v| v.shift_settle_time.iter().copied())
        .try_fold(0.0, |m: f64, t| t.map(|t| m.max(t)));
    let linear = residual <= 1e-9;
    // The residual is rounding noise; report the power of ten above it.
    let residual_bound = 10f64.powf(residual.max(f64::MIN_POSITIVE).log10().ceil());
    match (linear, shift_time) {
        (true, Some(ts)) => parts.push(format!(
            "The learned shape is kept but not rescaled: each rollout is the plain reproduction plus the spring–damper's response to the goal step $\\Delta g$ (the two agree to rounding error, below {} rad), and that response is within {band_percent} % of $\\Delta g$ after {ts:.2} s. So the forcing term still draws the demonstrated oscillation with its original amplitude, and the whole movement is shifted by $\\Delta g$ from about {ts:.1} s on; only the very beginning blends from the common start into the shifted path.",
            Sci(residual_bound, 0)
        )),
        (true, None) => parts.push(format!(
            "Each rollout is the plain reproduction plus the spring–damper's response to the goal step $\\Delta g$ (difference at most {} rad), but that response has not settled within the horizon.",
            Sci(residual, 1)
        )),
        (false, _) => parts.push(format!(
            "The rollouts are not the reproduction shifted by the spring–damper's step response (they differ by up to {} rad), so the goal change also altered the shape.",
            Sci(residual, 2)
        )),
    }
    parts.join(" ")
}

pub(super) fn tau_interpretation(
    variants: &[TauVariant],
    rep: &RolloutSummary,
    duration: f64,
    dt: f64,
) -> String {
    let band_percent = settle_percent();
    let mut parts = Vec::new();
    for v in variants {
        let tau = v.summary.tau;
        let worst_scaling = v.time_scaling_rmse.iter().copied().fold(0.0, f64::max);
        let speed = if tau > 1.0 {
            format!("runs the phase {tau} times faster")
        } else {
            format!("slows the phase down to {tau} of its speed")
        };
        parts.push(format!(
            "$\\tau$ = {tau} {speed}, and the rollout follows the reproduction's path at that pace: $q_\\tau(t)$ and $q_{{\\text{{rep}}}}(\\tau t)$ differ by at most {} rad RMS over the first {:.2} s.",
            Sci(worst_scaling, 1),
            v.compared_until
        ));
        // The whole demonstrated path fits into the horizon only when τ t
        // reaches T before t does.
        let finished_path = v.compared_until < duration - 0.5 * dt;
        if finished_path {
            parts.push(format!(
                "It has traced the whole demonstrated path after {:.2} s ($T/\\tau$ = {:.2} s).",
                v.compared_until,
                duration / tau
            ));
        }
        let mut unfinished = Vec::new();
        for (j, settle) in v.summary.settle_time.iter().enumerate() {
            let joint = j + 1;
            match (settle, rep.settle_time[j]) {
                (Some(s), Some(r)) => parts.push(format!(
                    "Joint {joint} is within {band_percent} % of its goal after {s:.2} s instead of {r:.2} s (ratio {:.2}; $1/\\tau$ = {:.2}).",
                    s / r,
                    1.0 / tau
                )),
                (Some(s), None) => parts.push(format!(
                    "Joint {joint} is within {band_percent} % of its goal after {s:.2} s."
                )),
                (None, _) if finished_path => parts.push(format!(
                    "Joint {joint} does not come to rest at its goal: after {:.2} s the phase falls below the smallest value seen in training ({:.4}), where $f_w = \\psi^\\top w$ is only an extrapolation of the fit; at the end ($z$ = {:.3}) $f_w$ = {} rad/s² still holds the joint near $g + f_w/(\\alpha\\beta)$, {} rad from the goal, and it ends {} rad from it.",
                    v.compared_until,
                    rep.final_phase,
                    v.summary.final_phase,
                    fixed(v.summary.final_forcing[j], 2),
                    signed(v.summary.forcing_offset[j], 3),
                    signed(v.summary.final_error[j], 3)
                )),
                (None, _) => unfinished.push(format!(
                    "joint {joint} {} rad",
                    signed(v.summary.final_error[j], 2)
                )),
            }
        }
        if !unfinished.is_empty() {
            parts.push(format!(
                "The movement has not finished when the {duration:.2} s horizon ends: the phase is still {:.2}, the rollout is where the reproduction is after {:.2} s, and it is still away from the goal ({}).",
                v.summary.final_phase,
                tau * duration,
                unfinished.join(", ")
            ));
        }
        let acc = v.acceleration_ratio.iter().copied().fold(0.0, f64::max);
        parts.push(format!(
            "Its peak acceleration is {acc:.2} times the reproduction's ($\\tau^2$ = {:.2}).",
            tau * tau
        ));
    }
    parts.join(" ")
}
