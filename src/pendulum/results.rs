//! Everything the chapter "the DMPs drive the real pendulum" reports.
//!
//! [`homework`] trains the DMP of Problem 2.2 c on the single demonstration,
//! rolls out the five variants of 2.2 c–e, tracks each on the simulated arm
//! with and without the torque limit, checks the integrator on the energy of
//! the frictionless arm and on the hanging equilibrium, runs a small gain
//! study, and measures each: errors, torques, saturation, and the slowdown
//! each path needs to stay within the limits. It also states the facts the
//! chapter's sentences choose their wording by (which variants are tracked,
//! whether higher gains help, which paths some slowing makes feasible), each
//! against a threshold named here.

use crate::stats::{max_abs, rms};
use nalgebra::Vector2;
use serde::Serialize;

use super::control::{ControlSettings, Gains, Tracking, track};
use super::feasible::{SETTLE_SECONDS, TAU_MIN, TorqueProfile, feasible_tau};
use super::limits::{
    FEEDBACK_MARGIN, LIMIT_CHANGES, LIMIT_SWEEP, LimitStudy, OVERSHOOT_CORRECTION, TimeOptimalRun,
    TimeOptimalSummary, time_optimal_run,
};
use super::{DoubleLink, PendulumError, State};
use crate::course::imitation::Demonstration;
use crate::dmp::{Dmp, DmpConfig, GOAL_VARIANTS, TAU_VARIANTS};

/// The variants in report order: `(name, goal, τ)`; `None` keeps the
/// demonstrated goal. Names are file-name safe (`pendulum-anim-<name>.svg`).
pub const VARIANTS: [(&str, Option<[f64; 2]>, f64); 5] = [
    ("plain", None, 1.0),
    ("goal-a", Some(GOAL_VARIANTS[0]), 1.0),
    ("goal-b", Some(GOAL_VARIANTS[1]), 1.0),
    ("slow", None, TAU_VARIANTS[0]),
    ("fast", None, TAU_VARIANTS[1]),
];

/// Natural frequencies (rad/s) of the gain study, critically damped.
const GAIN_STUDY_OMEGAS: [f64; 4] = [5.0, 10.0, 20.0, 40.0];
/// Tracking RMSE (rad, worst joint) below which a run counts as "tracked".
pub const TRACKED_RMSE: f64 = 0.01;
/// Best RMSE under the torque limit (rad, worse joint) of the gain study
/// above which no gain rescues the movement: ten times [`TRACKED_RMSE`],
/// so the motors, not the controller, set the error.
pub const LIMIT_BOUND_RMSE: f64 = 10.0 * TRACKED_RMSE;
/// Feasible `τ` of the paths that differ by less than this (half the last
/// of the three decimals the chapter shows) are stated as one value.
pub const NARROW_TAU_RANGE: f64 = 0.005;

/// The report, serialized under `pendulum`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PendulumResults {
    /// The simulated arm's constants.
    pub arm: ArmConstants,
    /// Controller and integration settings.
    pub control: ControlSummary,
    /// The integrator's energy check on the frictionless, unforced arm.
    pub energy: EnergyCheck,
    /// Largest `|q̈|` (rad/s²) at the hanging state with zero torque (0: an equilibrium).
    pub hanging_acceleration: f64,
    /// The plain variant tracked with increasing gains, torques limited and not.
    pub gain_study: Vec<GainStudyRow>,
    /// What the gain study shows.
    pub gain_summary: GainStudySummary,
    /// The report's integration step against the environment's.
    pub step_check: StepCheck,
    /// Per variant, the slowest-needed `τ` at which the arm follows it
    /// within the torque limits, verified by simulation.
    pub feasible: Vec<FeasibleRun>,
    /// What the slowed runs of the paths show.
    pub feasible_summary: FeasibleSummary,
    /// Time simulated after each slowed horizon `T/τ`, s ([`SETTLE_SECONDS`]).
    pub feasible_settle_seconds: f64,
    /// The plain variant's feasible run; its series are the figure's data.
    pub feasible_series: Option<FeasibleSeries>,
    /// Per variant, the fastest timing of its path within the torque
    /// limits, verified by simulation.
    pub time_optimal: Vec<TimeOptimalRun>,
    /// What the time-optimal runs of the paths show.
    pub time_optimal_summary: TimeOptimalSummary,
    /// The fastest path speed a time-optimal timing may reach (the
    /// fastest `τ` the uniform search allows).
    pub time_optimal_max_speed: f64,
    /// How many times its overshoot a verification run lowers the limit by.
    pub time_optimal_correction: f64,
    /// [`super::limits::AT_LIMIT`] in percent.
    pub time_optimal_at_limit_percent: f64,
    /// The range of limits of the slowdown's curve, N m.
    pub limit_sweep: [f64; 2],
    /// The changes of the limit the slowdown is quoted at, in percent
    /// (their magnitudes: a weaker and a stronger motor).
    pub limit_changes_percent: [f64; 2],
    /// The share of each motor left for feedback, %, and its complement.
    pub feedback_margin_percent: f64,
    /// `100 − feedback_margin_percent`, %.
    pub feedback_margin_complement_percent: f64,
    /// One entry per variant, in the order of [`VARIANTS`].
    pub variants: Vec<VariantResults>,
    /// The time series of each variant, in the same order (the figures'
    /// data, not results).
    #[serde(skip)]
    pub series: Vec<VariantSeries>,
    /// How the variants fare under the limit, counted.
    #[serde(flatten)]
    pub tally: VariantTally,
    /// Samples per run (the DMP grid's 1499).
    pub n_samples: usize,
    /// Sample times of every series, s.
    #[serde(skip)]
    pub t: Vec<f64>,
}

/// How many variants the arm follows under the torque limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantTally {
    /// How many variants were run.
    pub n_variants: usize,
    /// How many variants hit the torque limit.
    pub n_limit_hit: usize,
    /// How many variants are tracked ([`VariantResults::is_tracked`]).
    pub n_tracked: usize,
    /// The RMSE bound of a tracked run, rad ([`TRACKED_RMSE`]).
    pub tracked_rmse: f64,
    /// Whether every variant is tracked and none hits the limit.
    pub all_tracked_without_limit: bool,
    /// Whether no variant is tracked.
    pub none_tracked: bool,
    /// Largest `|q_ref − q|` under the limit of any variant and joint, rad.
    pub worst_max_error: f64,
}

impl VariantTally {
    /// The tally of `variants`.
    pub fn of(variants: &[VariantResults]) -> Self {
        let n_variants = variants.len();
        let n_limit_hit = variants.iter().filter(|v| v.limit_hit).count();
        let n_tracked = variants.iter().filter(|v| v.is_tracked).count();
        Self {
            n_variants,
            n_limit_hit,
            n_tracked,
            tracked_rmse: TRACKED_RMSE,
            all_tracked_without_limit: n_tracked == n_variants && n_limit_hit == 0,
            none_tracked: n_tracked == 0,
            worst_max_error: variants
                .iter()
                .flat_map(|v| v.max_error)
                .fold(0.0, f64::max),
        }
    }
}

/// What the gain study shows about the plain variant's tracking error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainStudySummary {
    /// The natural frequency of the study's first and last row, rad/s.
    pub omega_range: [f64; 2],
    /// The worse joint's RMSE without the limit at those two rows, rad.
    pub worst_rmse_range: [f64; 2],
    /// Whether each row's higher gains lower both joints' RMSE without the limit.
    pub every_step_helps_both_joints: bool,
    /// Whether each row's higher gains lower the worse joint's RMSE without the limit.
    pub every_step_helps_worse_joint: bool,
    /// Lowest RMSE (worse joint) of any row under the limit, rad.
    pub best_limited_rmse: f64,
    /// Whether even that is above [`LIMIT_BOUND_RMSE`]: no gain rescues
    /// the movement under the limit.
    pub limit_sets_error: bool,
}

impl GainStudySummary {
    /// The summary of `rows`, in order of increasing gains (NaN, serialized
    /// as null, for the ends of an empty study).
    pub fn of(rows: &[GainStudyRow]) -> Self {
        let falls =
            |err: &dyn Fn(&GainStudyRow) -> f64| rows.windows(2).all(|w| err(&w[1]) < err(&w[0]));
        let ends = |f: &dyn Fn(&GainStudyRow) -> f64| {
            [rows.first(), rows.last()].map(|r| r.map_or(f64::NAN, f))
        };
        let best_limited_rmse = rows
            .iter()
            .map(|r| worse(r.rmse_limited))
            .fold(f64::INFINITY, f64::min);
        Self {
            omega_range: ends(&|r| r.omega),
            worst_rmse_range: ends(&|r| worse(r.rmse_unlimited)),
            every_step_helps_both_joints: falls(&|r| r.rmse_unlimited[0])
                && falls(&|r| r.rmse_unlimited[1]),
            every_step_helps_worse_joint: falls(&|r| worse(r.rmse_unlimited)),
            best_limited_rmse,
            limit_sets_error: best_limited_rmse > LIMIT_BOUND_RMSE,
        }
    }
}

/// What the slowed runs show about the paths: the variants with a path of
/// their own ([`FeasibleRun::path_of`] is their name), not the `τ` variants
/// that replay one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeasibleSummary {
    /// How many paths some `τ` makes feasible.
    pub n_feasible_paths: usize,
    /// Whether at least one is.
    pub any_path_feasible: bool,
    /// Whether every path is.
    pub all_paths_feasible: bool,
    /// Whether exactly one is.
    pub single_path_feasible: bool,
    /// Smallest and largest feasible `τ` of the feasible paths (NaN,
    /// serialized as null, when none is).
    pub tau_range: [f64; 2],
    /// Whether the two differ by less than [`NARROW_TAU_RANGE`].
    pub tau_range_is_narrow: bool,
    /// Largest torque over joints and feasible paths that the path needs at
    /// the demonstration's speed (`τ = 1`), N m.
    pub peak_torque_at_unit_tau: f64,
    /// Largest gravity torque over joints and feasible paths, N m.
    pub gravity_peak_torque: f64,
    /// Largest tracking RMSE over joints and feasible paths at their `τ`, rad.
    pub worst_rmse: f64,
    /// Whether friction, not inertia, sets `τ` on every feasible path.
    pub friction_binds_every_path: bool,
    /// Whether inertia, not friction, sets `τ` on every feasible path.
    pub inertia_binds_every_path: bool,
    /// Whether some slowing leaves the feedback margin on every feasible path.
    pub margin_possible_every_path: bool,
    /// Whether no slowing leaves it on any feasible path.
    pub margin_possible_on_no_path: bool,
    /// The largest share of the motors any slowing leaves free, over the
    /// feasible paths, %.
    pub largest_margin_percent: f64,
}

impl FeasibleSummary {
    /// The summary of the paths among `runs`.
    pub fn of(runs: &[FeasibleRun]) -> Self {
        let paths: Vec<&FeasibleRun> = runs.iter().filter(|r| r.path_of == r.name).collect();
        let ok: Vec<&FeasibleRun> = paths.iter().copied().filter(|r| r.feasible).collect();
        let largest = |f: &dyn Fn(&FeasibleRun) -> [f64; 2]| {
            ok.iter().map(|r| worse(f(r))).fold(0.0, f64::max)
        };
        let taus: Vec<f64> = ok.iter().filter_map(|r| r.tau).collect();
        let tau_range = if taus.is_empty() {
            [f64::NAN; 2]
        } else {
            [
                taus.iter().copied().fold(f64::INFINITY, f64::min),
                taus.iter().copied().fold(0.0, f64::max),
            ]
        };
        Self {
            n_feasible_paths: ok.len(),
            any_path_feasible: !ok.is_empty(),
            all_paths_feasible: ok.len() == paths.len(),
            single_path_feasible: ok.len() == 1,
            tau_range,
            tau_range_is_narrow: tau_range[1] - tau_range[0] < NARROW_TAU_RANGE,
            peak_torque_at_unit_tau: largest(&|r| r.peak_torque_at_unit_tau),
            gravity_peak_torque: largest(&|r| r.gravity_peak_torque),
            worst_rmse: largest(&|r| r.rmse),
            friction_binds_every_path: !ok.is_empty()
                && ok
                    .iter()
                    .all(|r| r.limits.as_ref().is_some_and(|l| l.budget.friction_binds)),
            inertia_binds_every_path: !ok.is_empty()
                && ok
                    .iter()
                    .all(|r| r.limits.as_ref().is_some_and(|l| !l.budget.friction_binds)),
            margin_possible_every_path: ok
                .iter()
                .all(|r| r.limits.as_ref().is_some_and(|l| l.margin_possible)),
            margin_possible_on_no_path: !ok
                .iter()
                .any(|r| r.limits.as_ref().is_some_and(|l| l.margin_possible)),
            largest_margin_percent: ok
                .iter()
                .filter_map(|r| r.limits.as_ref().map(|l| l.largest_margin_percent))
                .fold(0.0, f64::max),
        }
    }
}

/// The environment's constants as simulated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmConstants {
    /// Lengths, masses, inertias, gravity, friction and torque limits.
    #[serde(flatten)]
    pub arm: DoubleLink,
    /// Static gravity torque at the shoulder with the arm stretched horizontally, N m.
    pub horizontal_gravity_torque: f64,
}

/// Controller and integrator settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControlSummary {
    /// Error gains.
    pub gains: Gains,
    /// Natural frequency `ω = √K_P`, rad/s.
    pub omega: f64,
    /// Control period (the DMP's Δt), s.
    pub control_dt: f64,
    /// Integration step, s.
    pub sim_step: f64,
    /// Integration steps per control period.
    pub substeps: usize,
    /// Its global order.
    pub order: u32,
}

/// Energy drift of the frictionless unforced arm, `max_t |E(t) − E(0)|`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyCheck {
    /// Start state `[q1, qd1, q2, qd2]`.
    pub start: [f64; 4],
    /// Simulated duration, s.
    pub duration: f64,
    /// Initial energy, J.
    pub energy: f64,
    /// Two coarse steps `h` and `h/2`, s.
    pub coarse_steps: [f64; 2],
    /// Their drifts, J.
    pub coarse_drift: [f64; 2],
    /// `log2(drift(h) / drift(h/2))`, the observed order (4 for RK4).
    pub observed_order: f64,
    /// Drift at the environment's step 1e-4 s, J.
    pub drift_at_sim_step: f64,
    /// Drift at the report's step ([`super::REPORT_STEP`]), J.
    pub drift_at_report_step: f64,
}

/// How far the report's integration step moves the arm from the
/// environment's: the plain variant under the torque limit, simulated at both.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepCheck {
    /// The environment's step, s.
    pub reference_step: f64,
    /// The report's step, s.
    pub step: f64,
    /// How many times fewer steps the report takes.
    pub speedup: f64,
    /// `max_k |q_k(step) − q_k(reference)|` over both joints, rad.
    pub max_position_difference: f64,
    /// The same for the applied torque, N m.
    pub max_torque_difference: f64,
    /// Difference of the tracking RMSE of the worse joint, rad.
    pub rmse_difference: f64,
}

/// One DMP variant slowed down until the arm can follow it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeasibleRun {
    /// The variant's name ([`VARIANTS`]).
    pub name: String,
    /// Its own `τ` in the homework.
    pub variant_tau: f64,
    /// Whether any `τ` makes it feasible (false: gravity alone exceeds the limit).
    pub feasible: bool,
    /// The largest `τ` at which it stays within the limits (verified by
    /// simulation), or null.
    pub tau: Option<f64>,
    /// `variant_tau / tau`: how many times slower than the homework runs it.
    pub slowdown: Option<f64>,
    /// Rollout horizon, s: `T / τ` plus [`SETTLE_SECONDS`].
    pub horizon: f64,
    /// Rollout samples.
    pub horizon_samples: usize,
    /// The feed-forward profile's peak per joint at `tau`, N m.
    pub predicted_peak_torque: [f64; 2],
    /// Peak torque per joint of the unlimited computed-torque run at `tau`, N m.
    pub peak_torque: [f64; 2],
    /// Peak torque per joint at `τ = 1` from the profile (what the demonstration's speed needs), N m.
    pub peak_torque_at_unit_tau: [f64; 2],
    /// The gravity part's peak per joint, N m (does not fall with `τ`).
    pub gravity_peak_torque: [f64; 2],
    /// Tracking RMSE per joint at `tau`, rad (the limit never acts: the
    /// unlimited run stays within it, so it is the limited run too).
    pub rmse: [f64; 2],
    /// Per joint, seconds after which the arm stays within 1 % of the
    /// start-to-goal distance of the goal ([`crate::dmp::settle_time`]);
    /// NaN (null) if it has not settled by the end of the horizon.
    pub settle_time: [f64; 2],
    /// Simulations run to verify `tau` (each after the first took the
    /// previous run's overshoot off the limit).
    pub verification_runs: usize,
    /// The variant whose path this is (`slow` and `fast` replay `plain`'s).
    pub path_of: String,
    /// What sets `tau`, when the path is feasible.
    pub limits: Option<LimitStudy>,
}

/// The figure data of a feasible run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeasibleSeries {
    /// The variant's name.
    pub name: String,
    /// Sample times, s.
    #[serde(skip)]
    pub t: Vec<f64>,
    /// Reference positions per joint, rad.
    #[serde(skip)]
    pub q_ref: Vec<Vec<f64>>,
    /// Achieved positions per joint (limited run), rad.
    #[serde(skip)]
    pub q: Vec<Vec<f64>>,
    /// Applied torques per joint (limited run), N m.
    #[serde(skip)]
    pub tau_applied: Vec<Vec<f64>>,
}

/// One row of the gain study (plain variant).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainStudyRow {
    /// Natural frequency, rad/s (`K_P = ω²`, `K_D = 2ω`).
    pub omega: f64,
    /// Tracking RMSE per joint without torque limit, rad.
    pub rmse_unlimited: [f64; 2],
    /// Tracking RMSE per joint with the arm's torque limit, rad.
    pub rmse_limited: [f64; 2],
}

/// One DMP variant driven on the simulated arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantResults {
    /// File-safe identifier (`plain`, `goal-a`, `goal-b`, `slow`, `fast`).
    pub name: String,
    /// Goal of the DMP, rad.
    pub goal: Vec<f64>,
    /// Its `τ`.
    pub tau: f64,
    /// RMS of `q_ref − q` per joint, with the torque limit, rad.
    pub rmse: [f64; 2],
    /// `max |q_ref − q|` per joint, with the limit, rad.
    pub max_error: [f64; 2],
    /// Largest torque the controller asked for, per joint, N m.
    pub peak_demanded_torque: [f64; 2],
    /// Largest torque applied, per joint (≤ the limit), N m.
    pub peak_applied_torque: [f64; 2],
    /// Whether the demanded torque exceeded the limit at any control step.
    pub limit_hit: bool,
    /// Fraction of control steps on which joint `j`'s torque was clipped.
    pub saturated_fraction: [f64; 2],
    /// Fraction of control steps on which either joint was clipped.
    pub saturated_fraction_any: f64,
    /// RMSE per joint with unlimited torque (the controller alone), rad.
    pub unlimited_rmse: [f64; 2],
    /// Largest torque per joint of the unlimited run, N m.
    pub unlimited_peak_torque: [f64; 2],
    /// The worse joint's RMSE under the limit, rad.
    pub worst_rmse: f64,
    /// The worse joint's `max |q_ref − q|` under the limit, rad.
    pub worst_max_error: f64,
    /// The worse joint's RMSE with unlimited torque, rad.
    pub worst_unlimited_rmse: f64,
    /// What the movement itself needs: the unlimited run's peak torque over
    /// both joints, N m (under the limit the demanded torque is inflated by
    /// the error the clipping caused).
    pub needed_torque: f64,
    /// [`VariantResults::saturated_fraction_any`] in percent.
    pub saturated_percent: f64,
    /// Whether the arm follows the DMP under the limit: `worst_rmse` below
    /// [`TRACKED_RMSE`].
    pub is_tracked: bool,
}

/// The time series of one variant (the figures' data), on [`PendulumResults::t`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantSeries {
    /// The variant's [`VariantResults::name`].
    pub name: String,
    /// Reference positions per joint (the DMP rollout), rad.
    pub q_ref: Vec<Vec<f64>>,
    /// Achieved positions per joint, with the limit, rad.
    pub q: Vec<Vec<f64>>,
    /// Applied torques per joint, with the limit, N m.
    pub tau_applied: Vec<Vec<f64>>,
    /// Demanded torques per joint, with the limit, N m.
    pub tau_demanded: Vec<Vec<f64>>,
}

fn per_joint(f: impl Fn(usize) -> f64) -> [f64; 2] {
    [f(0), f(1)]
}

/// The worse (larger) of a value's two joints.
fn worse(v: [f64; 2]) -> f64 {
    v[0].max(v[1])
}

/// RMS of `q_ref − q` per joint, rad.
pub(super) fn rmse(run: &Tracking) -> [f64; 2] {
    per_joint(|j| rms(run.q_ref[j].iter().zip(&run.q[j]).map(|(r, q)| r - q)))
}

/// `max_t |E(t) − E(0)|` for `duration` seconds of free, frictionless motion.
pub fn energy_drift(
    arm: &DoubleLink,
    start: &State,
    h: f64,
    duration: f64,
) -> Result<f64, PendulumError> {
    let free = arm.frictionless();
    let e0 = free.energy(start);
    let n = (duration / h).round() as usize;
    let mut s = *start;
    let mut drift: f64 = 0.0;
    for _ in 0..n {
        s = free.rk4_step(&s, &Vector2::zeros(), h)?;
        drift = drift.max((free.energy(&s) - e0).abs());
    }
    Ok(drift)
}

fn energy_check(arm: &DoubleLink) -> Result<EnergyCheck, PendulumError> {
    // A large swing (links at 60° and 90° from the hanging pose), released at rest.
    let start = [-std::f64::consts::PI + 1.0, 0.0, 1.5, 0.0];
    let (duration, h) = (3.0, 0.01);
    let s = State::from_course(start);
    let coarse = [h, h / 2.0];
    let coarse_drift = [
        energy_drift(arm, &s, coarse[0], duration)?,
        energy_drift(arm, &s, coarse[1], duration)?,
    ];
    Ok(EnergyCheck {
        start,
        duration,
        energy: arm.frictionless().energy(&s),
        coarse_steps: coarse,
        coarse_drift,
        observed_order: (coarse_drift[0] / coarse_drift[1]).log2(),
        drift_at_sim_step: energy_drift(arm, &s, DoubleLink::STEP, duration)?,
        drift_at_report_step: energy_drift(arm, &s, super::REPORT_STEP, duration)?,
    })
}

/// A variant's measurements from its runs with and without the torque
/// `limit` (per joint, N m).
fn measure(
    name: &str,
    goal: Vec<f64>,
    tau: f64,
    limited: &Tracking,
    unlimited: &Tracking,
    limit: &[f64; 2],
) -> VariantResults {
    let n = limited.t.len() as f64;
    let clipped = |j: usize, k: usize| limited.tau_demanded[j][k].abs() > limit[j];
    let saturated_fraction =
        per_joint(|j| (0..limited.t.len()).filter(|&k| clipped(j, k)).count() as f64 / n);
    let saturated_fraction_any = (0..limited.t.len())
        .filter(|&k| clipped(0, k) || clipped(1, k))
        .count() as f64
        / n;
    let rmse_limited = rmse(limited);
    let max_error = per_joint(|j| {
        limited.q_ref[j]
            .iter()
            .zip(&limited.q[j])
            .fold(0.0, |m, (r, q)| m.max((r - q).abs()))
    });
    let unlimited_rmse = rmse(unlimited);
    let unlimited_peak_torque = per_joint(|j| max_abs(&unlimited.tau_applied[j]));
    VariantResults {
        name: name.to_string(),
        goal,
        tau,
        rmse: rmse_limited,
        max_error,
        peak_demanded_torque: per_joint(|j| max_abs(&limited.tau_demanded[j])),
        peak_applied_torque: per_joint(|j| max_abs(&limited.tau_applied[j])),
        limit_hit: saturated_fraction_any > 0.0,
        saturated_fraction,
        saturated_fraction_any,
        unlimited_rmse,
        unlimited_peak_torque,
        worst_rmse: worse(rmse_limited),
        worst_max_error: worse(max_error),
        worst_unlimited_rmse: worse(unlimited_rmse),
        needed_torque: worse(unlimited_peak_torque),
        saturated_percent: 100.0 * saturated_fraction_any,
        is_tracked: worse(rmse_limited) < TRACKED_RMSE,
    }
}

fn variant(
    arm: &DoubleLink,
    trained: &Dmp,
    (name, goal, tau): (&str, Option<[f64; 2]>, f64),
    n_steps: usize,
    settings: &ControlSettings,
) -> Result<(VariantResults, VariantSeries), PendulumError> {
    let mut dmp = trained.with_tau(tau)?;
    if let Some(g) = goal {
        dmp = dmp.with_goal(&g)?;
    }
    let reference = dmp.open_loop(n_steps)?;
    let limited = track(arm, &reference, settings)?;
    let unlimited = track(
        arm,
        &reference,
        &ControlSettings {
            limit_torque: false,
            ..*settings
        },
    )?;
    let v = measure(
        name,
        dmp.goal().to_vec(),
        tau,
        &limited,
        &unlimited,
        &arm.torque_limit,
    );
    let series = VariantSeries {
        name: name.to_string(),
        q_ref: limited.q_ref,
        q: limited.q,
        tau_applied: limited.tau_applied,
        tau_demanded: limited.tau_demanded,
    };
    Ok((v, series))
}

/// The plain variant tracked with critically damped gains of natural
/// frequency `omega`, without and with the torque limit.
fn gain_study_row(
    arm: &DoubleLink,
    reference: &crate::dmp::Rollout,
    settings: &ControlSettings,
    omega: f64,
) -> Result<GainStudyRow, PendulumError> {
    let gains = Gains::critically_damped(omega);
    let run = |limit_torque| {
        let s = ControlSettings {
            gains,
            limit_torque,
            ..*settings
        };
        track(arm, reference, &s).map(|r| rmse(&r))
    };
    Ok(GainStudyRow {
        omega,
        rmse_unlimited: run(false)?,
        rmse_limited: run(true)?,
    })
}

/// Fastest `τ` the feasibility search tries: the homework's fastest variant.
const FEASIBLE_TAU_MAX: f64 = TAU_VARIANTS[1];

/// Verification runs per path: a run whose torque overshoots the limit
/// (the feedback's share, which the profile does not see) takes the
/// overshoot off the limit and searches `τ` again.
const MAX_VERIFICATION_RUNS: usize = 4;

/// Largest of `|v|` over a run's samples, per joint.
pub(super) fn peak_per_joint(v: &[Vec<f64>]) -> [f64; 2] {
    per_joint(|j| max_abs(&v[j]))
}

/// Keeps every `stride`-th sample of each series and the last one.
fn every(v: &[f64], stride: usize) -> Vec<f64> {
    let mut out: Vec<f64> = v.iter().step_by(stride).copied().collect();
    if !(v.len() - 1).is_multiple_of(stride) {
        out.extend(v.last());
    }
    out
}

/// Most samples a feasible run's figure series keeps: slowed runs last
/// minutes, and the figure shows their shape, not each 2 ms sample.
pub const FEASIBLE_FIGURE_SAMPLES: usize = 2000;

/// The path of a goal (`None`: the demonstrated one), slowed until the arm
/// follows it within the limits, and the run's series (thinned to at most
/// [`FEASIBLE_FIGURE_SAMPLES`]; `None` if no `τ` is feasible).
fn feasible_path(
    arm: &DoubleLink,
    trained: &Dmp,
    goal: Option<[f64; 2]>,
    n_steps: usize,
    settings: &ControlSettings,
) -> Result<(FeasibleRun, Option<FeasibleSeries>), PendulumError> {
    let (dmp, unit) = unit_path(trained, goal, n_steps)?;
    let dt = dmp.dt();
    let settle_samples = (SETTLE_SECONDS / dt).round() as usize;
    let profile = TorqueProfile::of(arm, &unit);
    let limit = arm.torque_limit;
    let mut run = FeasibleRun {
        name: String::new(),
        variant_tau: 1.0,
        feasible: false,
        tau: None,
        slowdown: None,
        horizon: 0.0,
        horizon_samples: 0,
        predicted_peak_torque: [0.0; 2],
        peak_torque: [0.0; 2],
        peak_torque_at_unit_tau: profile.peak(1.0),
        gravity_peak_torque: profile.peak(0.0),
        rmse: [f64::NAN; 2],
        settle_time: [f64::NAN; 2],
        verification_runs: 0,
        path_of: String::new(),
        limits: None,
    };
    let mut allowed = limit;
    for attempt in 1..=MAX_VERIFICATION_RUNS {
        let Ok(tau) = feasible_tau(&profile, &allowed, [TAU_MIN, FEASIBLE_TAU_MAX]) else {
            break;
        };
        let samples = (n_steps as f64 / tau).ceil() as usize + settle_samples;
        let reference = dmp.with_tau(tau)?.open_loop(samples)?;
        // Unlimited: if it never exceeds the limit, clipping would never
        // act, so it is also the limited run.
        let tracked = track(
            arm,
            &reference,
            &ControlSettings {
                limit_torque: false,
                ..*settings
            },
        )?;
        let peak = peak_per_joint(&tracked.tau_applied);
        run.verification_runs = attempt;
        run.peak_torque = peak;
        run.predicted_peak_torque = profile.peak(tau);
        if peak[0] > limit[0] || peak[1] > limit[1] {
            for j in 0..2 {
                allowed[j] -= (peak[j] - limit[j]).max(0.0);
            }
            continue;
        }
        let n = tracked.t.len();
        run.feasible = true;
        run.tau = Some(tau);
        run.limits = Some(LimitStudy::of(
            &profile,
            tau,
            &allowed,
            &limit,
            &unit.t,
            FEASIBLE_TAU_MAX,
        ));
        run.horizon = samples as f64 * dt;
        run.horizon_samples = samples;
        run.rmse = rmse(&tracked);
        run.settle_time = per_joint(|j| {
            crate::dmp::settle_time(&tracked.t, &tracked.q[j], dmp.start()[j], dmp.goal()[j])
                .unwrap_or(f64::NAN)
        });
        let stride = n.div_ceil(FEASIBLE_FIGURE_SAMPLES);
        let thin = |v: &[Vec<f64>]| v.iter().map(|x| every(x, stride)).collect();
        let series = FeasibleSeries {
            name: String::new(),
            t: every(&tracked.t, stride),
            q_ref: thin(&tracked.q_ref),
            q: thin(&tracked.q),
            tau_applied: thin(&tracked.tau_applied),
        };
        return Ok((run, Some(series)));
    }
    Ok((run, None))
}

/// The DMP of a goal (`None`: the demonstrated one) at `τ = 1` and its
/// rollout: the path the slowed and the time-optimal runs follow.
fn unit_path(
    trained: &Dmp,
    goal: Option<[f64; 2]>,
    n_steps: usize,
) -> Result<(Dmp, crate::dmp::Rollout), PendulumError> {
    let mut dmp = trained.with_tau(1.0)?;
    if let Some(g) = goal {
        dmp = dmp.with_goal(&g)?;
    }
    let unit = dmp.open_loop(n_steps)?;
    Ok((dmp, unit))
}

/// The variant that owns the path of `goal`: the one with that goal at `τ = 1`.
fn path_owner(goal: Option<[f64; 2]>) -> &'static str {
    VARIANTS
        .iter()
        .find(|(_, g, t)| *g == goal && *t == 1.0)
        .map(|o| o.0)
        .expect("every goal has a variant at τ = 1")
}

/// The time-optimal run of every variant: `slow` and `fast` replay the
/// plain path, whose fastest timing does not depend on a DMP's `τ`; each is
/// compared with the same variant's uniform slowdown.
fn time_optimal_runs(
    paths: &[(Option<[f64; 2]>, TimeOptimalRun)],
    feasible: &[FeasibleRun],
) -> Vec<TimeOptimalRun> {
    VARIANTS
        .iter()
        .zip(feasible)
        .map(|(&(name, goal, _), uniform)| {
            let (_, run) = paths
                .iter()
                .find(|(g, _)| *g == goal)
                .expect("every goal has a path");
            let uniform_horizon = if uniform.feasible {
                uniform.horizon
            } else {
                f64::NAN
            };
            TimeOptimalRun {
                name: name.to_string(),
                path_of: path_owner(goal).to_string(),
                uniform_horizon,
                speedup: uniform_horizon / run.horizon,
                ..run.clone()
            }
        })
        .collect()
}

/// The feasible run of every variant: the goal variants' paths are slowed
/// on their own; `slow` and `fast` replay the plain path, so they share its
/// run and differ only in how much slower than their own `τ` it is.
fn feasible_runs(
    paths: Vec<(Option<[f64; 2]>, FeasibleRun, Option<FeasibleSeries>)>,
) -> (Vec<FeasibleRun>, Option<FeasibleSeries>) {
    let mut plain_series = None;
    let runs = VARIANTS
        .iter()
        .map(|&(name, goal, tau)| {
            let (_, run, series) = paths
                .iter()
                .find(|(g, _, _)| *g == goal)
                .expect("every goal has a path");
            if name == VARIANTS[0].0 {
                plain_series = series.as_ref().map(|s| FeasibleSeries {
                    name: name.to_string(),
                    ..s.clone()
                });
            }
            FeasibleRun {
                name: name.to_string(),
                variant_tau: tau,
                slowdown: run.tau.map(|t| tau / t),
                path_of: path_owner(goal).to_string(),
                ..run.clone()
            }
        })
        .collect();
    (runs, plain_series)
}

/// How far the report's step moves the plain variant's limited run from the
/// environment's step.
fn step_check(
    arm: &DoubleLink,
    reference: &crate::dmp::Rollout,
    coarse: &Tracking,
) -> Result<StepCheck, PendulumError> {
    let fine = track(arm, reference, &ControlSettings::REFERENCE)?;
    let max_diff = |a: &[Vec<f64>], b: &[Vec<f64>]| {
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
            .fold(0.0, f64::max)
    };
    Ok(StepCheck {
        reference_step: ControlSettings::REFERENCE.sim_step,
        step: ControlSettings::REPORT.sim_step,
        speedup: ControlSettings::REPORT.sim_step / ControlSettings::REFERENCE.sim_step,
        max_position_difference: max_diff(&coarse.q, &fine.q),
        max_torque_difference: max_diff(&coarse.tau_applied, &fine.tau_applied),
        rmse_difference: (worse(rmse(coarse)) - worse(rmse(&fine))).abs(),
    })
}

/// Drives every DMP variant of Problem 2.2 c–e on the simulated arm, and
/// slows each down until the arm can follow it.
///
/// `demo` is the single demonstration (`imitation::single_demo()`); the DMP
/// is trained on it with the homework's configuration. The simulations are
/// independent and share the process's threads ([`crate::parallel`]).
pub fn homework(demo: &Demonstration) -> Result<PendulumResults, PendulumError> {
    let arm = DoubleLink::COURSE;
    let settings = ControlSettings::REPORT;
    let trained = Dmp::imitate(demo, &DmpConfig::HOMEWORK)?;
    let n_steps = demo.t.len();
    let plain_ref = trained.open_loop(n_steps)?;
    let (arm, trained, plain_ref) = (&arm, &trained, &plain_ref);

    let goals: Vec<Option<[f64; 2]>> = VARIANTS
        .iter()
        .filter(|v| v.2 == 1.0)
        .map(|v| v.1)
        .collect();
    // Every simulation is independent: each task fills its own slot, on the
    // process's one budget of threads.
    let mut variant_runs: Vec<Option<Result<(VariantResults, VariantSeries), PendulumError>>> =
        VARIANTS.iter().map(|_| None).collect();
    let mut gain_runs: Vec<Option<Result<GainStudyRow, PendulumError>>> =
        GAIN_STUDY_OMEGAS.iter().map(|_| None).collect();
    type PathRun = (Option<[f64; 2]>, FeasibleRun, Option<FeasibleSeries>);
    let mut path_runs: Vec<Option<Result<PathRun, PendulumError>>> =
        goals.iter().map(|_| None).collect();
    let mut timed_runs: Vec<Option<Result<TimeOptimalRun, PendulumError>>> =
        goals.iter().map(|_| None).collect();
    let (mut energy, mut step) = (None, None);
    let mut tasks: Vec<crate::parallel::Task<'_>> = Vec::new();
    let mut sizes = Vec::new();
    for (&v, slot) in VARIANTS.iter().zip(variant_runs.iter_mut()) {
        tasks.push(Box::new(move || {
            *slot = Some(variant(arm, trained, v, n_steps, &settings));
        }));
        sizes.push(2);
    }
    for (&omega, slot) in GAIN_STUDY_OMEGAS.iter().zip(gain_runs.iter_mut()) {
        tasks.push(Box::new(move || {
            *slot = Some(gain_study_row(arm, plain_ref, &settings, omega));
        }));
        sizes.push(2);
    }
    for (&goal, slot) in goals.iter().zip(path_runs.iter_mut()) {
        tasks.push(Box::new(move || {
            *slot = Some(
                feasible_path(arm, trained, goal, n_steps, &settings).map(|(r, s)| (goal, r, s)),
            );
        }));
        // The slowed runs are the longest: up to 50 times the homework's.
        sizes.push(20);
    }
    for (&goal, slot) in goals.iter().zip(timed_runs.iter_mut()) {
        tasks.push(Box::new(move || {
            *slot =
                Some(unit_path(trained, goal, n_steps).and_then(|(_, unit)| {
                    time_optimal_run(arm, &unit, &settings, FEASIBLE_TAU_MAX)
                }));
        }));
        sizes.push(4);
    }
    tasks.push(Box::new(|| energy = Some(energy_check(arm))));
    sizes.push(1);
    tasks.push(Box::new(|| {
        step = Some(track(arm, plain_ref, &settings).and_then(|c| step_check(arm, plain_ref, &c)));
    }));
    sizes.push(4);
    crate::parallel::run(tasks, &sizes);
    let filled = "every simulation task fills its slot";
    let variant_runs: Vec<_> = variant_runs.into_iter().map(|r| r.expect(filled)).collect();
    let gain_study: Result<Vec<_>, PendulumError> =
        gain_runs.into_iter().map(|r| r.expect(filled)).collect();
    let path_runs: Vec<_> = path_runs.into_iter().map(|r| r.expect(filled)).collect();
    let (energy, step) = (energy.expect(filled), step.expect(filled));
    let (variants, series): (Vec<_>, Vec<_>) = variant_runs
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let gain_study = gain_study?;
    let paths = path_runs.into_iter().collect::<Result<Vec<_>, _>>()?;
    let (feasible, feasible_series) = feasible_runs(paths);
    let timed = goals
        .iter()
        .zip(timed_runs)
        .map(|(&g, r)| r.expect(filled).map(|r| (g, r)))
        .collect::<Result<Vec<_>, _>>()?;
    let time_optimal = time_optimal_runs(&timed, &feasible);
    let arm = *arm;

    let hanging = arm.acceleration(&State::HANGING, &Vector2::zeros())?;
    let tally = VariantTally::of(&variants);
    let gain_summary = GainStudySummary::of(&gain_study);
    let feasible_summary = FeasibleSummary::of(&feasible);
    let c = arm.com();
    let horizontal_gravity_torque =
        arm.gravity * (arm.mass[0] * c[0] + arm.mass[1] * (arm.length[0] + c[1]));
    Ok(PendulumResults {
        arm: ArmConstants {
            arm,
            horizontal_gravity_torque,
        },
        control: ControlSummary {
            gains: settings.gains,
            omega: settings.gains.kp.sqrt(),
            control_dt: trained.dt(),
            sim_step: settings.sim_step,
            substeps: (trained.dt() / settings.sim_step).round() as usize,
            order: 4,
        },
        energy: energy?,
        hanging_acceleration: hanging.amax(),
        gain_study,
        gain_summary,
        step_check: step?,
        feasible,
        feasible_summary,
        feasible_settle_seconds: SETTLE_SECONDS,
        feasible_series,
        time_optimal_summary: TimeOptimalSummary::of(&time_optimal),
        time_optimal_max_speed: FEASIBLE_TAU_MAX,
        time_optimal_correction: OVERSHOOT_CORRECTION,
        time_optimal_at_limit_percent: 100.0 * super::limits::AT_LIMIT,
        limit_sweep: [LIMIT_SWEEP[0], LIMIT_SWEEP[1]],
        limit_changes_percent: LIMIT_CHANGES.map(|c| 100.0 * c.abs()),
        feedback_margin_percent: 100.0 * FEEDBACK_MARGIN,
        feedback_margin_complement_percent: 100.0 * (1.0 - FEEDBACK_MARGIN),
        time_optimal,
        tally,
        n_samples: plain_ref.t.len(),
        t: plain_ref.t.clone(),
        variants,
        series,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A limit of 20 N m on both joints.
    const LIMIT: [f64; 2] = [20.0; 2];

    /// Two joints over four samples: a constant tracking error `error`, the
    /// demanded torque `demanded` (clipped to the limit when applied), and
    /// the unlimited run's torque `unlimited`.
    fn runs(error: f64, demanded: [[f64; 4]; 2], unlimited: [[f64; 4]; 2]) -> (Tracking, Tracking) {
        let zeros = vec![vec![0.0; 4]; 2];
        let q = vec![vec![error; 4]; 2];
        let rows = |v: [[f64; 4]; 2]| v.iter().map(|r| r.to_vec()).collect::<Vec<_>>();
        let clip = |v: [[f64; 4]; 2]| {
            rows(v)
                .into_iter()
                .zip(LIMIT)
                .map(|(r, l)| r.into_iter().map(|x| x.clamp(-l, l)).collect())
                .collect()
        };
        let limited = Tracking {
            t: vec![0.0, 1.0, 2.0, 3.0],
            q_ref: zeros.clone(),
            q: q.clone(),
            qd: zeros.clone(),
            tau_demanded: rows(demanded),
            tau_applied: clip(demanded),
        };
        let free = Tracking {
            q: vec![vec![error / 2.0; 4]; 2],
            tau_demanded: rows(unlimited),
            tau_applied: rows(unlimited),
            ..limited.clone()
        };
        (limited, free)
    }

    /// A variant whose worse joint's RMSE is `error`, clipped on the share
    /// `clipped` (0, 1/4 or 1/2) of its samples.
    fn variant_with(error: f64, clipped: usize) -> VariantResults {
        let mut demanded = [[1.0; 4], [-2.0; 4]];
        if clipped >= 1 {
            demanded[0][1] = 25.0;
        }
        if clipped >= 2 {
            demanded[1][2] = -21.0;
        }
        let (limited, free) = runs(error, demanded, [[3.0, -30.0, 4.0, 0.0], [25.0; 4]]);
        measure("v", vec![0.0, 0.0], 1.0, &limited, &free, &LIMIT)
    }

    #[test]
    fn a_variant_is_tracked_below_the_rmse_bound_and_measured_on_its_worse_joint() {
        let below = variant_with(0.9 * TRACKED_RMSE, 0);
        assert!(below.is_tracked && !below.limit_hit);
        assert!((below.worst_rmse - 0.9 * TRACKED_RMSE).abs() < 1e-15);
        assert!((below.worst_max_error - 0.9 * TRACKED_RMSE).abs() < 1e-15);
        assert!((below.worst_unlimited_rmse - 0.45 * TRACKED_RMSE).abs() < 1e-15);
        // The unlimited run's peak over both joints, whatever its sign.
        assert_eq!(below.needed_torque, 30.0);
        assert_eq!(below.saturated_percent, 0.0);
        let above = variant_with(1.1 * TRACKED_RMSE, 2);
        assert!(!above.is_tracked && above.limit_hit);
        // Joint 1 is clipped on one sample, joint 2 on another: half the time.
        assert_eq!(above.saturated_fraction, [0.25, 0.25]);
        assert_eq!(above.saturated_percent, 50.0);
    }

    #[test]
    fn the_tally_counts_tracked_variants_and_the_worst_error() {
        let free = VariantTally::of(&[variant_with(0.001, 0), variant_with(0.002, 0)]);
        assert!(free.all_tracked_without_limit && !free.none_tracked);
        assert_eq!(
            (free.n_variants, free.n_tracked, free.n_limit_hit),
            (2, 2, 0)
        );
        assert_eq!(free.tracked_rmse, TRACKED_RMSE);
        // Tracked, but at the limit: not "without the limit".
        let at_limit = VariantTally::of(&[variant_with(0.001, 1), variant_with(0.002, 0)]);
        assert!(!at_limit.all_tracked_without_limit && !at_limit.none_tracked);
        assert_eq!((at_limit.n_tracked, at_limit.n_limit_hit), (2, 1));
        let lost = VariantTally::of(&[variant_with(0.5, 2), variant_with(3.0, 1)]);
        assert!(lost.none_tracked && !lost.all_tracked_without_limit);
        assert_eq!(lost.worst_max_error, 3.0);
    }

    fn row(omega: f64, unlimited: [f64; 2], limited: [f64; 2]) -> GainStudyRow {
        GainStudyRow {
            omega,
            rmse_unlimited: unlimited,
            rmse_limited: limited,
        }
    }

    #[test]
    fn the_gain_summary_says_which_joints_every_step_helps() {
        let limited = [1.5, 1.4];
        let both = GainStudySummary::of(&[
            row(5.0, [8e-3, 4e-3], limited),
            row(10.0, [6e-3, 3e-3], limited),
            row(40.0, [3e-3, 1e-3], limited),
        ]);
        assert!(both.every_step_helps_both_joints && both.every_step_helps_worse_joint);
        assert_eq!(both.omega_range, [5.0, 40.0]);
        assert_eq!(both.worst_rmse_range, [8e-3, 3e-3]);
        // Joint 2 gets worse on the second step; the worse joint still improves.
        let worse_only = GainStudySummary::of(&[
            row(5.0, [8e-3, 4e-3], limited),
            row(10.0, [6e-3, 3e-3], limited),
            row(40.0, [3e-3, 3.5e-3], limited),
        ]);
        assert!(!worse_only.every_step_helps_both_joints);
        assert!(worse_only.every_step_helps_worse_joint);
        let neither = GainStudySummary::of(&[
            row(5.0, [8e-3, 4e-3], limited),
            row(10.0, [9e-3, 3e-3], limited),
        ]);
        assert!(!neither.every_step_helps_both_joints && !neither.every_step_helps_worse_joint);
    }

    #[test]
    fn the_limit_sets_the_error_when_no_gain_brings_it_below_the_bound() {
        let unlimited = [1e-3, 1e-3];
        let summary = |best: f64| {
            GainStudySummary::of(&[
                row(5.0, unlimited, [2.0, best]),
                row(10.0, unlimited, [best, 0.5 * best]),
            ])
        };
        let stuck = summary(1.1 * LIMIT_BOUND_RMSE);
        assert!(stuck.limit_sets_error);
        assert_eq!(stuck.best_limited_rmse, 1.1 * LIMIT_BOUND_RMSE);
        assert!(!summary(0.9 * LIMIT_BOUND_RMSE).limit_sets_error);
    }

    /// A run of variant `name` on the path of `path_of`, feasible at `tau`.
    fn run(name: &str, path_of: &str, tau: Option<f64>, peak: f64) -> FeasibleRun {
        FeasibleRun {
            name: name.to_string(),
            variant_tau: 1.0,
            feasible: tau.is_some(),
            tau,
            slowdown: tau.map(|t| 1.0 / t),
            horizon: 1.0,
            horizon_samples: 10,
            predicted_peak_torque: [0.0; 2],
            peak_torque: [0.0; 2],
            peak_torque_at_unit_tau: [peak, 0.5 * peak],
            gravity_peak_torque: [0.1 * peak, 0.2 * peak],
            rmse: [1e-5, 0.001 / peak],
            settle_time: [0.5; 2],
            verification_runs: 1,
            path_of: path_of.to_string(),
            limits: None,
        }
    }

    #[test]
    fn the_feasible_summary_covers_the_paths_not_their_replays() {
        let s = FeasibleSummary::of(&[
            run("plain", "plain", Some(0.019), 400.0),
            run("goal", "goal", Some(0.061), 100.0),
            // A replay of the plain path: not a path of its own.
            run("fast", "plain", Some(0.5), 5000.0),
        ]);
        assert!(s.any_path_feasible && s.all_paths_feasible && !s.single_path_feasible);
        assert_eq!(s.n_feasible_paths, 2);
        assert_eq!(s.tau_range, [0.019, 0.061]);
        assert!(!s.tau_range_is_narrow);
        assert_eq!(s.peak_torque_at_unit_tau, 400.0);
        assert_eq!(s.gravity_peak_torque, 80.0);
        assert_eq!(s.worst_rmse, 1e-5);
    }

    #[test]
    fn feasible_taus_closer_than_the_narrow_range_are_one_value() {
        let range = |a: f64, b: f64| {
            FeasibleSummary::of(&[run("a", "a", Some(a), 1.0), run("b", "b", Some(b), 1.0)])
                .tau_range_is_narrow
        };
        assert!(range(0.020, 0.020 + 0.9 * NARROW_TAU_RANGE));
        assert!(!range(0.020, 0.020 + 1.1 * NARROW_TAU_RANGE));
    }

    #[test]
    fn paths_no_slowing_makes_feasible_are_counted_out() {
        let one = FeasibleSummary::of(&[
            run("plain", "plain", None, 400.0),
            run("goal", "goal", Some(0.03), 100.0),
        ]);
        assert!(one.any_path_feasible && one.single_path_feasible && !one.all_paths_feasible);
        assert_eq!(one.tau_range, [0.03, 0.03]);
        assert!(one.tau_range_is_narrow);
        assert_eq!(one.peak_torque_at_unit_tau, 100.0);
        let none = FeasibleSummary::of(&[run("plain", "plain", None, 400.0)]);
        assert!(!none.any_path_feasible && !none.all_paths_feasible && !none.single_path_feasible);
        assert!(none.tau_range.iter().all(|t| t.is_nan()));
        assert!(!none.tau_range_is_narrow);
    }
}
