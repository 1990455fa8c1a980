//! Everything Problem 2.2 b–e computes, in one pure function.
//!
//! [`homework`] trains the DMP on the single demonstration, rolls out the
//! reproduction, the goal variants `[0, 0.2]` and `[0.8, 0.5]` and the time
//! scalings `τ = 0.5, 1.5`, and measures them: the spring–damper's
//! eigenvalues per τ, each rollout's end, errors and settling, and how the
//! variants relate to the reproduction (superposition, time scaling). The
//! rollouts themselves come with the results, for the figures.

use crate::stats::{max_abs, rms};
use nalgebra::DMatrix;
use serde::Serialize;

use super::{COURSE_START, Damping, Dmp, DmpConfig, DmpError, Eigenvalue, Rollout, SpringDamper};
use crate::course::imitation::Demonstration;
use crate::error::ShapeError;

/// Goals of Problem 2.2 d.
pub const GOAL_VARIANTS: [[f64; 2]; 2] = [[0.0, 0.2], [0.8, 0.5]];
/// Temporal scalings of Problem 2.2 e.
pub const TAU_VARIANTS: [f64; 2] = [0.5, 1.5];
/// The settling band: 1 % of each joint's start-to-goal distance.
pub const SETTLE_FRACTION: f64 = 0.01;

/// The report of Problem 2.2 a–e (serialized under the chapter's key, e.g. `dmp`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DmpResults {
    /// The trained DMP's parameters.
    pub parameters: DmpParameters,
    /// `weights[j][i]`: weight `w_i` of joint `j` (`N` per joint).
    pub weights: Vec<Vec<f64>>,
    /// How well the least-squares problem is posed and solved.
    pub training: TrainingSummary,
    /// The spring–damper for `τ = 1, 0.5, 1.5`, in this order.
    pub stability: Vec<StabilitySummary>,
    /// The reproduction with the demonstrated goal and `τ = 1`.
    pub reproduction: RolloutSummary,
    /// Goals `[0, 0.2]` then `[0.8, 0.5]`.
    pub goal_variants: Vec<GoalVariant>,
    /// `τ = 0.5` then `τ = 1.5`.
    pub tau_variants: Vec<TauVariant>,
    /// What the sheet's basis layout would have done instead of the code's.
    pub sheet: SheetLayout,
    /// The trained DMP and its rollouts, for the figures (not serialized).
    #[serde(skip)]
    pub runs: DmpRuns,
}

/// The trained DMP and the rollouts [`homework`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct DmpRuns {
    /// The DMP trained on the demonstration.
    pub dmp: Dmp,
    /// The reproduction with the demonstrated goal and `τ = 1`.
    pub reproduction: Rollout,
    /// One rollout per goal of [`GOAL_VARIANTS`].
    pub goals: Vec<Rollout>,
    /// One rollout per time scale of [`TAU_VARIANTS`].
    pub taus: Vec<Rollout>,
}

/// The homework sheet puts the DMP centres "equally distributed in the
/// phase z"; the course's code (and this book) spaces them equally in time,
/// `c_i = exp(−α_z T i/(N − 1))`. Counting where the centres fall shows why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SheetLayout {
    /// Centres in the first half of the horizon with the code's layout.
    pub time_spaced_first_half: usize,
    /// Centres in the first half with centres equally spaced in `z` between
    /// the phase at the horizon and 1.
    pub phase_spaced_first_half: usize,
    /// Standard deviation of the code's Gaussian `exp(−h (z − c)²)` in units
    /// of the spacing of its centres, `√0.65`: the sheet writes the same
    /// Gaussian as `exp(−0.5 (z − c)² / h)`, with `h` the variance.
    pub width_over_spacing: f64,
}

/// Where the centres fall under the code's and the sheet's layouts.
fn sheet_layout(dmp: &Dmp, duration: f64) -> SheetLayout {
    let half = (-dmp.alpha_z() * duration / 2.0).exp();
    let centres = dmp.basis().centres();
    let n = centres.len();
    let (z_end, z_start) = (centres[n - 1], centres[0]);
    let phase_spaced = (0..n).map(|i| z_start + (z_end - z_start) * i as f64 / (n - 1) as f64);
    let spacing = centres[0] - centres[1];
    SheetLayout {
        time_spaced_first_half: centres.iter().filter(|&&c| c > half).count(),
        phase_spaced_first_half: phase_spaced.filter(|&c| c > half).count(),
        width_over_spacing: (0.5 / dmp.basis().widths()[0]).sqrt() / spacing,
    }
}

/// Parameters of the trained DMP.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DmpParameters {
    /// `α`.
    pub alpha: f64,
    /// `β`.
    pub beta: f64,
    /// `α_z = 3 / T`, 1/s.
    pub alpha_z: f64,
    /// `τ` of the training.
    pub tau: f64,
    /// `N`.
    pub n_basis: usize,
    /// `Δt`, s.
    pub dt: f64,
    /// Samples per rollout (1499).
    pub n_steps: usize,
    /// Horizon `T = n_steps Δt − Δt`, s.
    pub duration: f64,
    /// Rollout start `[−π, 0]`, rad.
    pub start: Vec<f64>,
    /// Demonstrated goal (last demonstrated position), rad.
    pub goal: Vec<f64>,
    /// Basis centres `c_i`.
    pub centres: Vec<f64>,
    /// Basis widths `h_i`.
    pub widths: Vec<f64>,
    /// Euler phase at the last sample, `(1 − α_z Δt)^(n_steps−1)`.
    pub final_phase: f64,
    /// Continuous phase at the horizon, `exp(−α_z T)`.
    pub final_phase_exact: f64,
    /// The settling band as a fraction of the start-to-goal distance (0.01).
    pub settle_fraction: f64,
}

/// The least-squares fit of the forcing term.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrainingSummary {
    /// Condition number of `Ψ` (largest over smallest singular value).
    pub psi_condition: f64,
    /// Condition number of the normal matrix `ΨᵀΨ` (the square of the above).
    pub normal_condition: f64,
    /// RMS of the forcing targets `f` per joint.
    pub target_rms: Vec<f64>,
    /// RMS of the residual `Ψ w − f` per joint.
    pub residual_rms: Vec<f64>,
}

/// The spring–damper left when the forcing term has faded, for one `τ`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilitySummary {
    /// `τ`.
    pub tau: f64,
    /// `K = τ²αβ` (1/s²) and `D = τα` (1/s).
    pub spring_damper: SpringDamper,
    /// Roots of `λ² + Dλ + K`, 1/s.
    pub eigenvalues: [Eigenvalue; 2],
    /// `ω_n = √K`, rad/s.
    pub natural_frequency: f64,
    /// `ζ = D / (2√K)`.
    pub damping_ratio: f64,
    /// Classification of `ζ`.
    pub damping: Damping,
    /// Time constant `1 / |max Re λ|`, s.
    pub time_constant: f64,
    /// Eigenvalues of one Euler step of the rollout.
    pub euler_eigenvalues: [Eigenvalue; 2],
    /// Their largest modulus (< 1: the discrete rollout converges).
    pub euler_spectral_radius: f64,
}

/// Measurements of one rollout against its goal and the demonstration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RolloutSummary {
    /// Identifier, e.g. `reproduction`, `g_0_0.2`, `tau_1.5`.
    pub name: String,
    /// The goal it was attracted to, rad.
    pub goal: Vec<f64>,
    /// Its `τ`.
    pub tau: f64,
    /// Position at the last sample, rad.
    pub final_position: Vec<f64>,
    /// `q(T) − g` per joint, rad.
    pub final_error: Vec<f64>,
    /// `‖q(T) − g‖`, rad.
    pub final_distance: f64,
    /// RMS of `q − q_demo` per joint over all samples, rad.
    pub rmse: Vec<f64>,
    /// `max |q − q_demo|` per joint, rad.
    pub max_error: Vec<f64>,
    /// Seconds from the start after which joint `j` stays within 1 % of its
    /// start-to-goal distance of its goal until the horizon ends;
    /// `null` when it is outside that band at the last sample.
    pub settle_time: Vec<Option<f64>>,
    /// `max |q̈|` per joint, rad/s².
    pub peak_acceleration: Vec<f64>,
    /// Phase at the last sample.
    pub final_phase: f64,
    /// Forcing term at the last sample, `f_w(z_T) = ψ(z_T)ᵀ w`, per joint.
    pub final_forcing: Vec<f64>,
    /// `f_w(z_T) / (αβ)`: where that forcing term would hold the joint at
    /// rest, relative to `g` (Eq. (1) with `ÿ = ẏ = 0`), rad.
    pub forcing_offset: Vec<f64>,
}

/// A goal variant (Problem 2.2 d) and how it relates to the reproduction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalVariant {
    /// The common measurements (fields appear at this level).
    #[serde(flatten)]
    pub summary: RolloutSummary,
    /// `Δg = g_new − g_demo` per joint, rad.
    pub goal_shift: Vec<f64>,
    /// `max |q_new − q_rep − s_Δg|` over samples and joints, rad, where
    /// `s_Δg` is the spring–damper's rollout (f = 0) from 0 towards `Δg`:
    /// zero up to rounding because Eq. (1) is linear in `(y, g)`.
    pub superposition_residual: f64,
    /// Seconds until `q_new − q_rep` stays within 1 % of `Δg`, per joint.
    pub shift_settle_time: Vec<Option<f64>>,
}

/// A time-scaling variant (Problem 2.2 e) against the reproduction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TauVariant {
    /// The common measurements (fields appear at this level).
    #[serde(flatten)]
    pub summary: RolloutSummary,
    /// RMS of `q_τ(t) − q_rep(τ t)` per joint (`q_rep` linearly
    /// interpolated), over `0 ≤ t ≤ compared_until`, rad.
    pub time_scaling_rmse: Vec<f64>,
    /// Last time (since the start) with `τ t` inside the horizon, s.
    pub compared_until: f64,
    /// `settle_time / settle_time(reproduction)` per joint (≈ 1/τ), if both exist.
    pub settle_ratio: Vec<Option<f64>>,
    /// `peak_acceleration / peak_acceleration(reproduction)` per joint (≈ τ² when the whole movement fits).
    pub acceleration_ratio: Vec<f64>,
}

/// Problem 2.2 c–e on the course's single demonstration (two joints).
pub fn homework(demo: &Demonstration) -> Result<DmpResults, DmpError> {
    let config = DmpConfig::HOMEWORK;
    let dmp = Dmp::imitate(demo, &config)?;
    if dmp.n_dof() != COURSE_START.len() {
        return Err(ShapeError {
            what: "demonstration joints",
            expected: COURSE_START.len(),
            found: dmp.n_dof(),
        }
        .into());
    }
    let n = demo.t.len();
    let roll = |d: &Dmp| d.rollout(&COURSE_START, n);

    let reproduction_run = roll(&dmp)?;
    let reproduction = summarize("reproduction", &dmp, &reproduction_run, demo);

    let mut goal_runs = Vec::new();
    let mut goal_variants = Vec::new();
    for goal in GOAL_VARIANTS {
        let variant = dmp.with_goal(&goal)?;
        let run = roll(&variant)?;
        let name = format!("g_{}_{}", goal[0], goal[1]);
        let summary = summarize(&name, &variant, &run, demo);
        goal_variants.push(goal_variant(summary, &dmp, &run, &reproduction_run)?);
        goal_runs.push(run);
    }

    let mut tau_runs = Vec::new();
    let mut tau_variants = Vec::new();
    for tau in TAU_VARIANTS {
        let variant = dmp.with_tau(tau)?;
        let run = roll(&variant)?;
        let summary = summarize(&format!("tau_{tau}"), &variant, &run, demo);
        tau_variants.push(tau_variant(summary, &run, &reproduction_run, &reproduction));
        tau_runs.push(run);
    }

    let stability: Vec<StabilitySummary> = [config.tau, TAU_VARIANTS[0], TAU_VARIANTS[1]]
        .iter()
        .map(|&tau| stability_summary(&dmp, tau))
        .collect();

    let final_phase = reproduction_run.z[n - 1];
    let duration = n as f64 * demo.dt - demo.dt;
    Ok(DmpResults {
        parameters: DmpParameters {
            alpha: dmp.alpha(),
            beta: dmp.beta(),
            alpha_z: dmp.alpha_z(),
            tau: dmp.tau(),
            n_basis: dmp.basis().len(),
            dt: dmp.dt(),
            n_steps: n,
            duration,
            start: COURSE_START.to_vec(),
            goal: dmp.goal().to_vec(),
            centres: dmp.basis().centres().to_vec(),
            widths: dmp.basis().widths().to_vec(),
            final_phase,
            final_phase_exact: (-dmp.alpha_z() * duration).exp(),
            settle_fraction: SETTLE_FRACTION,
        },
        weights: dmp
            .weights()
            .column_iter()
            .map(|c| c.iter().copied().collect())
            .collect(),
        training: training_summary(&dmp, demo)?,
        stability,
        goal_variants,
        tau_variants,
        reproduction,
        sheet: sheet_layout(&dmp, duration),
        runs: DmpRuns {
            dmp,
            reproduction: reproduction_run,
            goals: goal_runs,
            taus: tau_runs,
        },
    })
}

/// Seconds from `t[0]` after which `|q − goal|` stays within
/// `SETTLE_FRACTION · |goal − start|` up to the last sample; `None` when the
/// last sample is outside that band.
pub fn settle_time(t: &[f64], q: &[f64], start: f64, goal: f64) -> Option<f64> {
    let band = SETTLE_FRACTION * (goal - start).abs();
    match q.iter().rposition(|&y| (y - goal).abs() > band) {
        None => t.first().map(|_| 0.0),
        Some(k) if k + 1 < q.len() => Some(t[k + 1] - t[0]),
        Some(_) => None,
    }
}

fn summarize(name: &str, dmp: &Dmp, run: &Rollout, demo: &Demonstration) -> RolloutSummary {
    let last = run.t.len() - 1;
    let final_position: Vec<f64> = run.q.iter().map(|q| q[last]).collect();
    let final_error: Vec<f64> = final_position
        .iter()
        .zip(dmp.goal())
        .map(|(q, g)| q - g)
        .collect();
    let final_distance = final_error.iter().map(|e| e * e).sum::<f64>().sqrt();
    let final_forcing = dmp.forcing(run.z[last]);
    let errors: Vec<Vec<f64>> = run
        .q
        .iter()
        .zip(&demo.q)
        .map(|(q, d)| q.iter().zip(d).map(|(a, b)| a - b).collect())
        .collect();
    let settle_time: Vec<Option<f64>> = (0..dmp.n_dof())
        .map(|j| settle_time(&run.t, &run.q[j], run.q[j][0], dmp.goal()[j]))
        .collect();
    RolloutSummary {
        name: name.to_string(),
        goal: dmp.goal().to_vec(),
        tau: dmp.tau(),
        final_position,
        final_error,
        final_distance,
        rmse: errors.iter().map(|e| rms(e.iter().copied())).collect(),
        max_error: errors.iter().map(max_abs).collect(),
        settle_time,
        peak_acceleration: run.qdd.iter().map(max_abs).collect(),
        final_phase: run.z[last],
        forcing_offset: final_forcing
            .iter()
            .map(|f| f / (dmp.alpha() * dmp.beta()))
            .collect(),
        final_forcing,
    }
}

fn goal_variant(
    summary: RolloutSummary,
    trained: &Dmp,
    run: &Rollout,
    reproduction: &Rollout,
) -> Result<GoalVariant, DmpError> {
    let goal_shift: Vec<f64> = summary
        .goal
        .iter()
        .zip(trained.goal())
        .map(|(new, old)| new - old)
        .collect();
    // The spring–damper alone (f = 0) from rest at 0 towards Δg.
    let spring = trained
        .with_weights(DMatrix::zeros(trained.basis().len(), trained.n_dof()))?
        .with_goal(&goal_shift)?
        .rollout(&vec![0.0; trained.n_dof()], run.t.len())?;
    let mut residual: f64 = 0.0;
    let mut shift_settle_time = Vec::new();
    for (j, &dg) in goal_shift.iter().enumerate() {
        let shift: Vec<f64> = run.q[j]
            .iter()
            .zip(&reproduction.q[j])
            .map(|(a, b)| a - b)
            .collect();
        for (d, s) in shift.iter().zip(&spring.q[j]) {
            residual = residual.max((d - s).abs());
        }
        shift_settle_time.push(settle_time(&run.t, &shift, 0.0, dg));
    }
    Ok(GoalVariant {
        summary,
        goal_shift,
        superposition_residual: residual,
        shift_settle_time,
    })
}

fn tau_variant(
    summary: RolloutSummary,
    run: &Rollout,
    reproduction: &Rollout,
    reproduction_summary: &RolloutSummary,
) -> TauVariant {
    let tau = summary.tau;
    let (t0, horizon) = (run.t[0], run.t[run.t.len() - 1] - run.t[0]);
    let dt = run.dt;
    let mut compared_until: f64 = 0.0;
    let mut sq = vec![0.0; run.q.len()];
    let mut count = 0usize;
    for (k, &t) in run.t.iter().enumerate() {
        let s = tau * (t - t0);
        if s > horizon {
            break;
        }
        compared_until = t - t0;
        count += 1;
        // q_rep at time s by linear interpolation on its grid.
        let x = s / dt;
        let i = (x.floor() as usize).min(run.t.len() - 2);
        let w = x - i as f64;
        for (j, acc) in sq.iter_mut().enumerate() {
            let rep = (1.0 - w) * reproduction.q[j][i] + w * reproduction.q[j][i + 1];
            *acc += (run.q[j][k] - rep).powi(2);
        }
    }
    let time_scaling_rmse = sq.iter().map(|s| (s / count as f64).sqrt()).collect();
    let settle_ratio = summary
        .settle_time
        .iter()
        .zip(&reproduction_summary.settle_time)
        .map(|(a, b)| match (a, b) {
            (Some(a), Some(b)) if *b > 0.0 => Some(a / b),
            _ => None,
        })
        .collect();
    let acceleration_ratio = summary
        .peak_acceleration
        .iter()
        .zip(&reproduction_summary.peak_acceleration)
        .map(|(a, b)| a / b)
        .collect();
    TauVariant {
        summary,
        time_scaling_rmse,
        compared_until,
        settle_ratio,
        acceleration_ratio,
    }
}

fn stability_summary(dmp: &Dmp, tau: f64) -> StabilitySummary {
    let sd = SpringDamper::of_dmp(dmp.alpha(), dmp.beta(), tau);
    let eigenvalues = sd.eigenvalues();
    let slowest = eigenvalues
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    StabilitySummary {
        tau,
        spring_damper: sd,
        eigenvalues,
        natural_frequency: sd.natural_frequency(),
        damping_ratio: sd.damping_ratio(),
        damping: sd.damping_kind(),
        time_constant: 1.0 / slowest.abs(),
        euler_eigenvalues: sd.euler_eigenvalues(dmp.dt()),
        euler_spectral_radius: sd.euler_spectral_radius(dmp.dt()),
    }
}

fn training_summary(dmp: &Dmp, demo: &Demonstration) -> Result<TrainingSummary, DmpError> {
    let psi = dmp.basis().psi_matrix(&dmp.phase(demo.t.len()));
    let targets = dmp.forcing_targets(demo)?;
    let residual = &psi * dmp.weights() - &targets;
    let sv = crate::linalg::singular_values(psi.clone(), "the DMP feature matrix Ψ")
        .map_err(DmpError::Numerics)?;
    let psi_condition = sv.max() / sv.min();
    let column_rms = |m: &DMatrix<f64>| {
        m.column_iter()
            .map(|c| (c.norm_squared() / c.len() as f64).sqrt())
            .collect()
    };
    Ok(TrainingSummary {
        psi_condition,
        normal_condition: psi_condition * psi_condition,
        target_rms: column_rms(&targets),
        residual_rms: column_rms(&residual),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settle_time_is_the_last_entry_into_the_band() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        // start 0, goal 1: band 0.01.
        assert_eq!(
            settle_time(&t, &[0.0, 0.5, 1.0, 1.02, 1.005], 0.0, 1.0),
            Some(4.0)
        );
        assert_eq!(
            settle_time(&t, &[0.0, 0.995, 1.0, 1.0, 1.0], 0.0, 1.0),
            Some(1.0)
        );
        assert_eq!(settle_time(&t, &[0.0, 0.5, 1.0, 1.0, 0.9], 0.0, 1.0), None);
    }
}
