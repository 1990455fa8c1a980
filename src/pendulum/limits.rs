//! What the torque limit does to each path: the budget at the instant that
//! sets the uniform slowdown, how that slowdown depends on the limit and on
//! a margin left for feedback, and the fastest timing under the limit
//! ([`super::timing`]) rolled out on the simulated arm.
//!
//! The uniform slowdown of [`super::feasible`] answers "how slowly must the
//! whole movement run"; the budget says which part of the torque forces
//! that answer, and the time-optimal timing answers the question a
//! roboticist asks instead: how fast can the arm follow the same path if
//! it may slow down only where the motors need it to.

use serde::Serialize;

use super::control::{ControlSettings, track};
use super::feasible::{BindingTerm, SETTLE_SECONDS, TorqueBudget, TorqueProfile, feasible_tau};
use super::results::{peak_per_joint, rmse};
use super::timing::{Path, PathTorque, time_optimal};
use super::{DoubleLink, PendulumError};
use crate::dmp::Rollout;

/// The share of each motor's limit left for feedback in
/// [`LimitStudy::margin_slowdown`]: the computed-torque controller's PD
/// term needs torque beyond the feed-forward to correct disturbances, and a
/// tenth of the motor is a common allowance.
pub const FEEDBACK_MARGIN: f64 = 0.1;

/// Relative changes of the limit the chapter quotes the slowdown at: a
/// motor 1 % weaker and one 5 % stronger.
pub const LIMIT_CHANGES: [f64; 2] = [-0.01, 0.05];

/// The range of limits (N m, the same on both joints) of the slowdown's
/// curve, and its step.
pub const LIMIT_SWEEP: [f64; 3] = [18.0, 25.0, 0.1];

/// Smallest `τ` of the predicted (not simulated) slowdowns: 10⁴ times
/// slower than the demonstration, beyond which a path counts as infeasible.
pub const PREDICTED_TAU_MIN: f64 = 1e-4;

/// A torque limit and the slowdown `1/τ` of the path at it (`None`: no `τ`
/// down to [`PREDICTED_TAU_MIN`] keeps the path within it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LimitPoint {
    /// The limit on both joints, N m.
    pub limit: f64,
    /// Times slower than the demonstration (`1/τ`).
    pub slowdown: Option<f64>,
    /// Whether some `τ` suffices (`slowdown` is not null).
    pub feasible: bool,
}

impl LimitPoint {
    fn at(profile: &TorqueProfile, limit: [f64; 2], tau_max: f64) -> Self {
        let slowdown = predicted_slowdown(profile, limit, tau_max);
        Self {
            limit: limit[0],
            slowdown,
            feasible: slowdown.is_some(),
        }
    }
}

/// What sets a path's uniform slowdown.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitStudy {
    /// The torque at the binding instant, split by part.
    pub budget: TorqueBudget,
    /// The binding instant's share of the limit taken by gravity, %.
    pub gravity_percent: f64,
    /// What gravity leaves of the limit at the binding instant, N m: all
    /// that friction and inertia may use there.
    pub headroom: f64,
    /// `1/τ`: times slower than the demonstration.
    pub slowdown: f64,
    /// `1/τ` if the path had no friction (gravity and inertia alone).
    pub slowdown_without_friction: Option<f64>,
    /// `1/τ` if the path had no inertial or Coriolis torque.
    pub slowdown_without_inertia: Option<f64>,
    /// The slowdown at the limits of [`LIMIT_CHANGES`].
    pub changed_limits: Vec<LimitPoint>,
    /// [`FEEDBACK_MARGIN`] in percent.
    pub feedback_margin_percent: f64,
    /// `1/τ` with the feed-forward held to `1 − FEEDBACK_MARGIN` of the limit.
    pub margin_slowdown: Option<f64>,
    /// Whether any slowing leaves that margin.
    pub margin_possible: bool,
    /// The largest share of both limits any slowing leaves free, %
    /// (`1 − max_j max_k |G_j| / limit_j`).
    pub largest_margin_percent: f64,
    /// The slowdown over [`LIMIT_SWEEP`] (the figure's data).
    #[serde(skip)]
    pub curve: Vec<LimitPoint>,
}

/// `1/τ` of `profile` within `limit` on both joints, searched down to
/// [`PREDICTED_TAU_MIN`].
fn predicted_slowdown(profile: &TorqueProfile, limit: [f64; 2], tau_max: f64) -> Option<f64> {
    feasible_tau(profile, &limit, [PREDICTED_TAU_MIN, tau_max])
        .ok()
        .map(|tau| 1.0 / tau)
}

impl LimitStudy {
    /// The study of a path whose profile is feasible at `tau` within
    /// `allowed` (the limit the verified search held it to); `limit` is the
    /// arm's, `t` the profile's sample times, `tau_max` the fastest `τ` searched.
    pub fn of(
        profile: &TorqueProfile,
        tau: f64,
        allowed: &[f64; 2],
        limit: &[f64; 2],
        t: &[f64],
        tau_max: f64,
    ) -> Self {
        let budget = profile.budget(tau, allowed, t);
        let scaled = |f: f64| [limit[0] * f, limit[1] * f];
        let gravity = profile.peak(0.0);
        let gravity_share = (gravity[0] / limit[0]).max(gravity[1] / limit[1]);
        let margin_slowdown = predicted_slowdown(profile, scaled(1.0 - FEEDBACK_MARGIN), tau_max);
        let [from, to, step] = LIMIT_SWEEP;
        let points = ((to - from) / step).round() as usize + 1;
        let curve = (0..points)
            .map(|i| LimitPoint::at(profile, [from + i as f64 * step; 2], tau_max))
            .collect();
        Self {
            gravity_percent: 100.0 * budget.gravity.abs() / budget.limit,
            headroom: budget.limit - budget.gravity.abs(),
            budget,
            slowdown: 1.0 / tau,
            slowdown_without_friction: predicted_slowdown(
                &profile.without(BindingTerm::Friction),
                *allowed,
                tau_max,
            ),
            slowdown_without_inertia: predicted_slowdown(
                &profile.without(BindingTerm::Inertia),
                *allowed,
                tau_max,
            ),
            changed_limits: LIMIT_CHANGES
                .iter()
                .map(|c| LimitPoint::at(profile, scaled(1.0 + c), tau_max))
                .collect(),
            feedback_margin_percent: 100.0 * FEEDBACK_MARGIN,
            margin_possible: margin_slowdown.is_some(),
            margin_slowdown,
            largest_margin_percent: 100.0 * (1.0 - gravity_share),
            curve,
        }
    }
}

/// A path played with its fastest timing under the limit and tracked on the arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeOptimalRun {
    /// The variant's name.
    pub name: String,
    /// The variant whose path this is (`slow` and `fast` replay `plain`'s).
    pub path_of: String,
    /// Whether a timing within the limit exists and was verified.
    pub feasible: bool,
    /// The motion from rest to rest, s.
    pub duration: f64,
    /// The simulated run, s: `duration` plus [`SETTLE_SECONDS`], as the
    /// uniform slowdown's [`super::FeasibleRun::horizon`].
    pub horizon: f64,
    /// The uniform slowdown's horizon, s.
    pub uniform_horizon: f64,
    /// `uniform_horizon / horizon`: how many times sooner the arm is done.
    pub speedup: f64,
    /// Peak torque per joint of the unlimited computed-torque run, N m
    /// (within the limit, so it is the limited run too).
    pub peak_torque: [f64; 2],
    /// Tracking RMSE per joint, rad.
    pub rmse: [f64; 2],
    /// The lowest limit the timing was computed for, per joint, N m (the
    /// arm's, less the overshoots of earlier verification runs where they arose).
    pub lowest_limit: [f64; 2],
    /// The share of the path's samples where the limit was lowered, %.
    pub lowered_percent: f64,
    /// Simulations run to verify the timing.
    pub verification_runs: usize,
    /// The slowest path speed between the start and the end, as a share of
    /// the demonstration's, and the path time (s) where it is reached.
    pub slowest: [f64; 2],
    /// The fastest path speed, as a share of the demonstration's.
    pub fastest: f64,
    /// The share of the motion's control samples at which some joint's
    /// torque is within [`AT_LIMIT`] of its limit, %.
    pub at_limit_percent: f64,
    /// Path speed `ṡ` at each path sample (the figure's data).
    #[serde(skip)]
    pub speed: Vec<f64>,
    /// Applied torques of the run per joint, N m, and their times, s (the
    /// figure's data, thinned).
    #[serde(skip)]
    pub torque: Vec<Vec<f64>>,
    /// Times of [`TimeOptimalRun::torque`], s.
    #[serde(skip)]
    pub torque_t: Vec<f64>,
}

/// Verification runs of a timing: a run whose torque overshoots the limit
/// (the feedback's share, which grows with the speed the zero-order hold
/// of each control period must follow) takes the overshoot off the limit
/// along the stretch of path where it arose, and is timed again.
const MAX_TIMING_RUNS: usize = 8;

/// How many times its overshoot the limit is lowered by: lowering by the
/// overshoot alone leaves a remainder that shrinks only geometrically
/// from run to run; twice converges within a few runs and costs the timing
/// as much torque again on the stretches concerned.
pub const OVERSHOOT_CORRECTION: f64 = 2.0;

/// A torque within this share of its limit counts as at the limit: 1 %.
pub const AT_LIMIT: f64 = 0.01;

/// Most samples of a run's torque the figure keeps.
const TORQUE_FIGURE_SAMPLES: usize = 2000;

/// The fastest timing of the path `unit` (a `τ = 1` rollout) within the
/// arm's limit and `ṡ ≤ max_speed`, verified on the arm: tracked without
/// clipping, its torque must stay within the limit.
///
/// An overshoot at a control sample is the feedback answering the
/// tracking error of the time before it; the limit is lowered by the
/// overshoot on the path covered in the error dynamics' time constant
/// `1/ω` before the sample, and the timing recomputed.
pub fn time_optimal_run(
    arm: &DoubleLink,
    unit: &Rollout,
    settings: &ControlSettings,
    max_speed: f64,
) -> Result<TimeOptimalRun, PendulumError> {
    let curve = Path::of(unit)?;
    let path = PathTorque::of(arm, &curve);
    let limit = arm.torque_limit;
    let dt = unit.dt;
    let hold = (SETTLE_SECONDS / dt).round() as usize;
    let window = (1.0 / (settings.gains.kp.sqrt() * dt)).ceil() as usize;
    let n = curve.len();
    let mut allowed = vec![limit; n];
    let mut run = TimeOptimalRun {
        name: String::new(),
        path_of: String::new(),
        feasible: false,
        duration: f64::NAN,
        horizon: f64::NAN,
        uniform_horizon: f64::NAN,
        speedup: f64::NAN,
        peak_torque: [f64::NAN; 2],
        rmse: [f64::NAN; 2],
        lowest_limit: limit,
        lowered_percent: 0.0,
        verification_runs: 0,
        slowest: [f64::NAN; 2],
        fastest: f64::NAN,
        at_limit_percent: f64::NAN,
        speed: Vec::new(),
        torque: Vec::new(),
        torque_t: Vec::new(),
    };
    for attempt in 1..=MAX_TIMING_RUNS {
        let timing = match time_optimal(&path, &allowed, max_speed) {
            Ok(t) => t,
            Err(PendulumError::NoTiming(_)) => break,
            Err(e) => return Err(e),
        };
        let reference = timing.reference(&curve, dt, hold);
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
        run.lowest_limit =
            std::array::from_fn(|j| allowed.iter().map(|l| l[j]).fold(f64::INFINITY, f64::min));
        run.lowered_percent =
            100.0 * allowed.iter().filter(|l| *l != &limit).count() as f64 / n as f64;
        if peak[0] > limit[0] || peak[1] > limit[1] {
            let mut stage = 0;
            let sample_at: Vec<usize> = (0..tracked.t.len())
                .map(|m| {
                    let s = timing.position(m as f64 * dt, &mut stage)[0];
                    ((s / curve.ds()).round() as usize).min(n - 1)
                })
                .collect();
            let mut lower = vec![[0.0_f64; 2]; n];
            for m in 0..tracked.t.len() {
                for j in 0..2 {
                    let over = tracked.tau_applied[j][m].abs() - limit[j];
                    if over > 0.0 {
                        for l in &mut lower[sample_at[m.saturating_sub(window)]..=sample_at[m]] {
                            l[j] = l[j].max(over);
                        }
                    }
                }
            }
            for (a, l) in allowed.iter_mut().zip(&lower) {
                a[0] -= OVERSHOOT_CORRECTION * l[0];
                a[1] -= OVERSHOOT_CORRECTION * l[1];
            }
            continue;
        }
        let interior = 1..n - 1;
        let (k, slowest) = interior
            .map(|k| (k, timing.speed[k]))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        let stride = tracked.t.len().div_ceil(TORQUE_FIGURE_SAMPLES);
        run.feasible = true;
        run.duration = timing.duration();
        run.horizon = run.duration + hold as f64 * dt;
        run.rmse = rmse(&tracked);
        run.slowest = [slowest, k as f64 * dt];
        run.fastest = timing.speed.iter().copied().fold(0.0, f64::max);
        let motion = tracked.t.len() - hold;
        let near = |m: usize| {
            (0..2).any(|j| tracked.tau_applied[j][m].abs() >= (1.0 - AT_LIMIT) * limit[j])
        };
        run.at_limit_percent =
            100.0 * (0..motion).filter(|&m| near(m)).count() as f64 / motion as f64;
        run.torque = tracked
            .tau_applied
            .iter()
            .map(|v| v.iter().step_by(stride).copied().collect())
            .collect();
        run.torque_t = tracked.t.iter().step_by(stride).map(|t| t - dt).collect();
        run.speed = timing.speed;
        return Ok(run);
    }
    Ok(run)
}

/// What the time-optimal runs of the paths show.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeOptimalSummary {
    /// Whether every path has a verified timing.
    pub all_feasible: bool,
    /// Whether every verified timing ends sooner than its uniform slowdown.
    pub all_sooner: bool,
    /// Smallest and largest `speedup` over the paths with a timing.
    pub speedup_range: [f64; 2],
    /// Largest peak torque over joints and paths, N m.
    pub peak_torque: f64,
    /// Largest tracking RMSE over joints and paths, rad.
    pub worst_rmse: f64,
    /// Most verification runs a path needed.
    pub most_verification_runs: usize,
    /// Smallest lowered limit over joints and paths, N m.
    pub lowest_limit: f64,
}

impl TimeOptimalSummary {
    /// The summary of the paths among `runs` (their own variant's, not the
    /// replays).
    pub fn of(runs: &[TimeOptimalRun]) -> Self {
        let paths: Vec<&TimeOptimalRun> = runs.iter().filter(|r| r.path_of == r.name).collect();
        let ok: Vec<&TimeOptimalRun> = paths.iter().copied().filter(|r| r.feasible).collect();
        let fold = |f: &dyn Fn(&TimeOptimalRun) -> f64, init: f64, pick: fn(f64, f64) -> f64| {
            ok.iter().map(|r| f(r)).fold(init, pick)
        };
        Self {
            all_feasible: !paths.is_empty() && ok.len() == paths.len(),
            all_sooner: !ok.is_empty() && ok.iter().all(|r| r.horizon < r.uniform_horizon),
            speedup_range: [
                fold(&|r| r.speedup, f64::INFINITY, f64::min),
                fold(&|r| r.speedup, f64::NEG_INFINITY, f64::max),
            ],
            peak_torque: fold(&|r| r.peak_torque[0].max(r.peak_torque[1]), 0.0, f64::max),
            worst_rmse: fold(&|r| r.rmse[0].max(r.rmse[1]), 0.0, f64::max),
            most_verification_runs: ok.iter().map(|r| r.verification_runs).max().unwrap_or(0),
            lowest_limit: fold(
                &|r| r.lowest_limit[0].min(r.lowest_limit[1]),
                f64::INFINITY,
                f64::min,
            ),
        }
    }
}
