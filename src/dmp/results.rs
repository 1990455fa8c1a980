//! Everything Problem 2.2 b–e computes, in one pure function.
//!
//! [`homework`] trains the DMP on the single demonstration, rolls out the
//! reproduction, the goal variants `[0, 0.2]` and `[0.8, 0.5]` and the time
//! scalings `τ = 0.5, 1.5`, and measures them: the spring–damper's
//! eigenvalues per τ, each rollout's end, errors and settling, and how the
//! variants relate to the reproduction (superposition, time scaling). It
//! also states the facts the chapter's wording depends on (whether the
//! spring–damper and its Euler rollout are stable, whether the reproduction
//! follows the demonstration closely, whether each rollout settles or traces
//! its whole path), each by a named threshold, with the derived numbers its
//! sentences cite. The rollouts themselves come with the results, for the
//! figures.

use crate::stats::{max_abs, range, rms};
use nalgebra::DMatrix;
use serde::Serialize;

use super::{COURSE_START, Damping, Dmp, DmpConfig, DmpError, Eigenvalue, Rollout, SpringDamper};
use crate::course::imitation::Demonstration;
use crate::error::ShapeError;

/// Goals of Problem 2.2 d.
pub const GOAL_VARIANTS: [[f64; 2]; 2] = [[0.0, 0.2], [0.8, 0.5]];
/// Temporal scalings of Problem 2.2 e.
pub const TAU_VARIANTS: [f64; 2] = [0.5, 1.5];

/// Relative difference up to which a variant's peak-acceleration ratio
/// counts as `τ²`: 2 %, above the Euler rollout's `O(Δt)` departure from
/// the exact scaling (0.6 % at τ = 0.5 and at τ = 1.5) and far below any
/// other cause.
pub const TAU_SQUARED_TOLERANCE: f64 = 0.02;
/// The settling band: 1 % of each joint's start-to-goal distance.
pub const SETTLE_FRACTION: f64 = 0.01;
/// A reproduction follows its demonstration closely when no joint's largest
/// deviation exceeds this fraction of that joint's range of motion.
pub const CLOSE_REPRODUCTION: f64 = 0.01;
/// A reproduction follows its demonstration approximately when no joint's
/// largest deviation exceeds this fraction of its range of motion.
pub const APPROXIMATE_REPRODUCTION: f64 = 0.05;
/// Largest superposition residual, rad, that counts as rounding error: up to
/// it a goal variant is the reproduction plus the spring–damper's step.
pub const SUPERPOSITION_TOLERANCE: f64 = 1e-9;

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
    /// Every `τ`'s spring–damper is asymptotically stable.
    pub all_stable: bool,
    /// Every `τ`'s Euler rollout converges (spectral radius < 1).
    pub euler_stable: bool,
    /// Every `τ` has the nominal `τ`'s kind of damping.
    pub same_damping_for_every_tau: bool,
    /// The largest Euler spectral radius over the `τ`s.
    pub max_euler_spectral_radius: f64,
    /// How closely the reproduction follows the demonstration.
    pub reproduction_fit: ReproductionFit,
    /// Every joint of every goal variant settles at its goal.
    pub all_goals_reached: bool,
    /// The largest `‖q(T) − g‖` over the goal variants, rad.
    pub max_goal_final_distance: f64,
    /// The largest superposition residual over the goal variants, rad.
    pub max_superposition_residual: f64,
    /// Every goal variant is the reproduction plus the spring–damper's step,
    /// up to [`SUPERPOSITION_TOLERANCE`].
    pub goals_superpose: bool,
    /// The power of ten just above [`Self::max_superposition_residual`], rad:
    /// the bound the chapter states for that rounding noise.
    pub superposition_residual_bound: f64,
    /// The last time, s, at which a goal variant's shift `q_new − q_rep`
    /// enters its 1 % band for good, over variants and joints; `null` when
    /// some shift has not settled within the horizon.
    pub goal_shift_settle_time: Option<f64>,
    /// Every goal variant's shift settles within the horizon.
    pub goal_shifts_settle: bool,
    /// The trained DMP and its rollouts, for the figures (not serialized).
    #[serde(skip)]
    pub runs: DmpRuns,
}

/// The reproduction's largest deviations from the demonstration, relative
/// to each joint's range of motion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReproductionFit {
    /// `max |q − q_demo| / range(q_demo)` per joint.
    pub relative_max_error: Vec<f64>,
    /// The joint with the largest relative deviation, numbered from 1.
    pub worst_joint: usize,
    /// That joint's `max |q − q_demo|`, rad.
    pub worst_max_error: f64,
    /// That joint's relative deviation in percent of its range of motion.
    pub worst_percent: f64,
    /// The largest relative deviation is below [`CLOSE_REPRODUCTION`].
    pub follows_closely: bool,
    /// The largest relative deviation is below [`APPROXIMATE_REPRODUCTION`]
    /// (true as well when it follows closely).
    pub follows_approximately: bool,
}

impl ReproductionFit {
    /// The fit of a reproduction whose largest deviation from the
    /// demonstrated positions `demo_q` (per joint) is `max_error`: the worst
    /// joint is the first with the largest relative deviation.
    pub fn of(max_error: &[f64], demo_q: &[Vec<f64>]) -> Self {
        let relative_max_error: Vec<f64> = max_error
            .iter()
            .zip(demo_q)
            .map(|(e, q)| e / range(q))
            .collect();
        let (worst, largest) =
            relative_max_error
                .iter()
                .copied()
                .enumerate()
                .fold(
                    (0, 0.0),
                    |best, (j, r)| if r > best.1 { (j, r) } else { best },
                );
        Self {
            worst_joint: worst + 1,
            worst_max_error: max_error[worst],
            worst_percent: 100.0 * largest,
            follows_closely: largest < CLOSE_REPRODUCTION,
            follows_approximately: largest < APPROXIMATE_REPRODUCTION,
            relative_max_error,
        }
    }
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
    /// The same band in percent (1).
    pub settle_percent: f64,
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
    /// Both eigenvalues have a negative real part.
    pub asymptotically_stable: bool,
    /// `damping` is critical.
    pub critically_damped: bool,
    /// `damping` is underdamped.
    pub underdamped: bool,
    /// `damping` is overdamped.
    pub overdamped: bool,
    /// The Euler rollout converges: `euler_spectral_radius < 1`.
    pub euler_stable: bool,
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
    /// Joint `j` settles within the horizon (`settle_time[j]` is a number).
    pub settles: Vec<bool>,
    /// Every joint settles within the horizon.
    pub reaches_goal: bool,
    /// Joint `j` ends above its goal: `q(T) − g > 0`.
    pub ends_above_goal: Vec<bool>,
    /// `max |q̈|` per joint, rad/s².
    pub peak_acceleration: Vec<f64>,
    /// Phase at the last sample.
    pub final_phase: f64,
    /// Forcing term at the last sample, `f_w(z_T) = ψ(z_T)ᵀ w`, per joint.
    pub final_forcing: Vec<f64>,
    /// `f_w(z_T) / (αβ)`: where that forcing term would hold the joint at
    /// rest, relative to `g` (Eq. (1) with `ÿ = ẏ = 0`), rad.
    pub forcing_offset: Vec<f64>,
    /// The forcing term holds joint `j` above its goal: `forcing_offset > 0`.
    pub forcing_holds_above_goal: Vec<bool>,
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
    /// The residual is rounding error, at most [`SUPERPOSITION_TOLERANCE`].
    pub superposes: bool,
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
    /// The largest of `acceleration_ratio`.
    pub max_acceleration_ratio: f64,
    /// `max_acceleration_ratio` is `τ²` within [`TAU_SQUARED_TOLERANCE`]
    /// (relative): the peak scales as the time scaling says.
    pub acceleration_scales_as_tau_squared: bool,
    /// The largest of `time_scaling_rmse`, rad.
    pub max_time_scaling_rmse: f64,
    /// `τ` is larger than the reproduction's: the phase runs faster.
    pub speeds_up: bool,
    /// `τ t` reaches the horizon `T` before `t` does (by more than half a
    /// step): the rollout traces the whole demonstrated path.
    pub traces_whole_path: bool,
    /// `T / τ`, s: when the whole path has been traced.
    pub duration_over_tau: f64,
    /// `τ T`, s: the reproduction's time the rollout has reached at the horizon.
    pub replayed_until: f64,
    /// `1 / τ`: the expected settling-time ratio.
    pub inverse_tau: f64,
    /// `τ²`: the expected acceleration ratio.
    pub tau_squared: f64,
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
        .map(|&tau| {
            let sd = SpringDamper::of_dmp(dmp.alpha(), dmp.beta(), tau);
            stability_summary(sd, tau, dmp.dt())
        })
        .collect();

    let final_phase = reproduction_run.z[n - 1];
    let duration = n as f64 * demo.dt - demo.dt;
    let nominal_damping = stability[0].damping;
    let max_superposition_residual = goal_variants
        .iter()
        .map(|v| v.superposition_residual)
        .fold(0.0, f64::max);
    let goal_shift_settle_time = goal_variants
        .iter()
        .flat_map(|v| v.shift_settle_time.iter().copied())
        .try_fold(0.0, |m: f64, t| t.map(|t| m.max(t)));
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
            settle_percent: 100.0 * SETTLE_FRACTION,
        },
        weights: dmp
            .weights()
            .column_iter()
            .map(|c| c.iter().copied().collect())
            .collect(),
        training: training_summary(&dmp, demo)?,
        all_stable: stability.iter().all(|s| s.asymptotically_stable),
        euler_stable: stability.iter().all(|s| s.euler_stable),
        same_damping_for_every_tau: stability.iter().all(|s| s.damping == nominal_damping),
        max_euler_spectral_radius: stability
            .iter()
            .map(|s| s.euler_spectral_radius)
            .fold(0.0, f64::max),
        stability,
        reproduction_fit: ReproductionFit::of(&reproduction.max_error, &demo.q),
        all_goals_reached: goal_variants.iter().all(|v| v.summary.reaches_goal),
        max_goal_final_distance: goal_variants
            .iter()
            .map(|v| v.summary.final_distance)
            .fold(0.0, f64::max),
        goals_superpose: superposes(max_superposition_residual),
        superposition_residual_bound: power_of_ten_above(max_superposition_residual),
        max_superposition_residual,
        goal_shifts_settle: goal_shift_settle_time.is_some(),
        goal_shift_settle_time,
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

/// The smallest power of ten at or above `x` (`x` = 0 counts as the
/// smallest positive number): the bound a sentence states for rounding noise.
pub fn power_of_ten_above(x: f64) -> f64 {
    10f64.powf(x.max(f64::MIN_POSITIVE).log10().ceil())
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
    let settles: Vec<bool> = settle_time.iter().map(Option::is_some).collect();
    let forcing_offset: Vec<f64> = final_forcing
        .iter()
        .map(|f| f / (dmp.alpha() * dmp.beta()))
        .collect();
    RolloutSummary {
        name: name.to_string(),
        goal: dmp.goal().to_vec(),
        tau: dmp.tau(),
        final_position,
        ends_above_goal: final_error.iter().map(|e| *e > 0.0).collect(),
        final_error,
        final_distance,
        rmse: errors.iter().map(|e| rms(e.iter().copied())).collect(),
        max_error: errors.iter().map(max_abs).collect(),
        settle_time,
        reaches_goal: settles.iter().all(|&s| s),
        settles,
        peak_acceleration: run.qdd.iter().map(max_abs).collect(),
        final_phase: run.z[last],
        forcing_holds_above_goal: forcing_offset.iter().map(|o| *o > 0.0).collect(),
        forcing_offset,
        final_forcing,
    }
}

/// A superposition residual (rad) is rounding error: at most
/// [`SUPERPOSITION_TOLERANCE`].
fn superposes(residual: f64) -> bool {
    residual <= SUPERPOSITION_TOLERANCE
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
        superposes: superposes(residual),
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
    let time_scaling_rmse: Vec<f64> = sq.iter().map(|s| (s / count as f64).sqrt()).collect();
    let settle_ratio = summary
        .settle_time
        .iter()
        .zip(&reproduction_summary.settle_time)
        .map(|(a, b)| match (a, b) {
            (Some(a), Some(b)) if *b > 0.0 => Some(a / b),
            _ => None,
        })
        .collect();
    let acceleration_ratio: Vec<f64> = summary
        .peak_acceleration
        .iter()
        .zip(&reproduction_summary.peak_acceleration)
        .map(|(a, b)| a / b)
        .collect();
    let max_acceleration_ratio = acceleration_ratio.iter().copied().fold(0.0, f64::max);
    TauVariant {
        speeds_up: tau > reproduction_summary.tau,
        // The last compared time falls short of the horizon (by more than
        // half a step) only when τ t reached it first.
        traces_whole_path: compared_until < horizon - 0.5 * dt,
        duration_over_tau: horizon / tau,
        replayed_until: tau * horizon,
        inverse_tau: 1.0 / tau,
        tau_squared: tau * tau,
        max_acceleration_ratio,
        acceleration_scales_as_tau_squared: (max_acceleration_ratio / (tau * tau) - 1.0).abs()
            <= TAU_SQUARED_TOLERANCE,
        max_time_scaling_rmse: time_scaling_rmse.iter().copied().fold(0.0, f64::max),
        summary,
        time_scaling_rmse,
        compared_until,
        settle_ratio,
        acceleration_ratio,
    }
}

/// The spring–damper `sd` of time scale `tau`, and its Euler rollout with
/// step `dt`.
fn stability_summary(sd: SpringDamper, tau: f64, dt: f64) -> StabilitySummary {
    let eigenvalues = sd.eigenvalues();
    let slowest = eigenvalues
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let damping = sd.damping_kind();
    let euler_spectral_radius = sd.euler_spectral_radius(dt);
    StabilitySummary {
        tau,
        spring_damper: sd,
        eigenvalues,
        natural_frequency: sd.natural_frequency(),
        damping_ratio: sd.damping_ratio(),
        damping,
        time_constant: 1.0 / slowest.abs(),
        euler_eigenvalues: sd.euler_eigenvalues(dt),
        euler_spectral_radius,
        asymptotically_stable: slowest < 0.0,
        critically_damped: damping == Damping::Critical,
        underdamped: damping == Damping::Underdamped,
        overdamped: damping == Damping::Overdamped,
        euler_stable: euler_spectral_radius < 1.0,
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

    #[test]
    fn a_reproduction_is_judged_by_its_worst_joint_relative_to_its_range() {
        // Ranges of motion 1 and 2 rad.
        let demo_q = vec![vec![0.0, 1.0], vec![-1.0, 1.0]];
        let approximate = ReproductionFit::of(&[0.005, 0.03], &demo_q);
        assert_eq!(approximate.relative_max_error, vec![0.005, 0.015]);
        assert_eq!(approximate.worst_joint, 2);
        assert_eq!(approximate.worst_max_error, 0.03);
        assert!((approximate.worst_percent - 1.5).abs() < 1e-12);
        assert!(!approximate.follows_closely && approximate.follows_approximately);
        let close = ReproductionFit::of(&[0.009, 0.01], &demo_q);
        assert_eq!(close.worst_joint, 1);
        assert!(close.follows_closely && close.follows_approximately);
        let visible = ReproductionFit::of(&[0.0, 0.12], &demo_q);
        assert!(!visible.follows_closely && !visible.follows_approximately);
    }

    #[test]
    fn the_spring_damper_s_facts_follow_its_eigenvalues() {
        let critical = stability_summary(SpringDamper::of_dmp(25.0, 6.25, 1.0), 1.0, 0.002);
        assert!(critical.asymptotically_stable && critical.euler_stable);
        assert!(critical.critically_damped && !critical.underdamped && !critical.overdamped);
        // Double root 1 − DΔt/2 leaves the unit circle for Δt > 4/D = 0.16 s.
        let coarse = stability_summary(SpringDamper::of_dmp(25.0, 6.25, 1.0), 1.0, 0.2);
        assert!(coarse.asymptotically_stable && !coarse.euler_stable);
        let under = SpringDamper {
            stiffness: 4.0,
            damping: 1.0,
        };
        let under = stability_summary(under, 1.0, 0.002);
        assert!(under.underdamped && !under.critically_damped && !under.overdamped);
        let over = SpringDamper {
            stiffness: 1.0,
            damping: 5.0,
        };
        assert!(stability_summary(over, 1.0, 0.002).overdamped);
        // Negative damping pushes both eigenvalues into the right half-plane.
        let unstable = SpringDamper {
            stiffness: 1.0,
            damping: -1.0,
        };
        assert!(!stability_summary(unstable, 1.0, 0.002).asymptotically_stable);
    }

    #[test]
    fn rounding_noise_is_bounded_by_the_power_of_ten_above_it() {
        assert_eq!(power_of_ten_above(3.2e-15), 1e-14);
        assert_eq!(power_of_ten_above(0.05), 0.1);
        assert_eq!(power_of_ten_above(1.0), 1.0);
        assert!(power_of_ten_above(0.0) > 0.0);
        assert!(superposes(SUPERPOSITION_TOLERANCE));
        assert!(!superposes(2.0 * SUPERPOSITION_TOLERANCE));
    }

    #[test]
    fn the_homework_s_variants_state_how_they_end() {
        let report = homework(&crate::course::imitation::single_demo()).unwrap();
        assert!(report.all_stable && report.euler_stable && report.same_damping_for_every_tau);
        assert!(report.max_euler_spectral_radius < 1.0);
        assert!(report.reproduction.reaches_goal);
        assert!(report.reproduction_fit.follows_closely);
        assert_eq!(report.reproduction_fit.worst_joint, 1);
        // A new goal only adds the spring–damper's step, which settles.
        assert!(report.all_goals_reached && report.goals_superpose);
        assert!(report.goal_variants.iter().all(|v| v.superposes));
        assert!(report.max_superposition_residual <= report.superposition_residual_bound);
        let shift = report.goal_shift_settle_time.unwrap();
        assert!(report.goal_shifts_settle && shift > 0.0 && shift < 1.0);
        assert_eq!(report.parameters.settle_percent, 1.0);
        // τ = 0.5 covers half the path, τ = 1.5 all of it; only the fast
        // rollout's second joint settles.
        let [slow, fast] = [&report.tau_variants[0], &report.tau_variants[1]];
        assert!(!slow.speeds_up && fast.speeds_up);
        assert!(!slow.traces_whole_path && fast.traces_whole_path);
        assert_eq!(slow.summary.settles, vec![false, false]);
        assert_eq!(fast.summary.settles, vec![false, true]);
        assert!(!slow.summary.reaches_goal && !fast.summary.reaches_goal);
        // The slow rollout is still below the first goal and above the second.
        assert_eq!(slow.summary.ends_above_goal, vec![false, true]);
        for v in [slow, fast] {
            for (above, e) in v.summary.ends_above_goal.iter().zip(&v.summary.final_error) {
                assert_eq!(*above, *e > 0.0);
            }
            assert_eq!(v.tau_squared, v.summary.tau * v.summary.tau);
            assert!(
                (v.replayed_until * v.duration_over_tau - report.parameters.duration.powi(2)).abs()
                    < 1e-9
            );
        }
    }
}
