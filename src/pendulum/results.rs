//! Everything the chapter "the DMPs drive the real pendulum" reports.
//!
//! [`homework`] trains the DMP of Problem 2.2 c on the single demonstration,
//! rolls out the five variants of 2.2 c–e, tracks each on the simulated arm
//! with and without the torque limit, checks the integrator on the energy of
//! the frictionless arm and on the hanging equilibrium, runs a small gain
//! study, and measures each: errors, torques, saturation, and the slowdown
//! each path needs to stay within the limits.

use crate::stats::{max_abs, rms};
use nalgebra::Vector2;
use serde::Serialize;

use super::control::{ControlSettings, Gains, Tracking, track};
use super::feasible::{SETTLE_SECONDS, TorqueProfile, feasible_tau};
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
    /// The report's integration step against the environment's.
    pub step_check: StepCheck,
    /// Per variant, the slowest-needed `τ` at which the arm follows it
    /// within the torque limits, verified by simulation.
    pub feasible: Vec<FeasibleRun>,
    /// Time simulated after each slowed horizon `T/τ`, s ([`SETTLE_SECONDS`]).
    pub feasible_settle_seconds: f64,
    /// The plain variant's feasible run; its series are the figure's data.
    pub feasible_series: Option<FeasibleSeries>,
    /// One entry per variant, in the order of [`VARIANTS`].
    pub variants: Vec<VariantResults>,
    /// The time series of each variant, in the same order (the figures'
    /// data, not results).
    #[serde(skip)]
    pub series: Vec<VariantSeries>,
    /// How many variants hit the torque limit.
    pub n_limit_hit: usize,
    /// How many variants are tracked within 0.01 rad RMSE on both joints under the limit.
    pub n_tracked: usize,
    /// Samples per run (the DMP grid's 1499).
    pub n_samples: usize,
    /// Sample times of every series, s.
    #[serde(skip)]
    pub t: Vec<f64>,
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

fn rmse(run: &Tracking) -> [f64; 2] {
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
    let n = limited.t.len() as f64;
    let clipped = |j: usize, k: usize| limited.tau_demanded[j][k].abs() > arm.torque_limit[j];
    let saturated_fraction =
        per_joint(|j| (0..limited.t.len()).filter(|&k| clipped(j, k)).count() as f64 / n);
    let saturated_fraction_any = (0..limited.t.len())
        .filter(|&k| clipped(0, k) || clipped(1, k))
        .count() as f64
        / n;
    let v = VariantResults {
        name: name.to_string(),
        goal: dmp.goal().to_vec(),
        tau,
        rmse: rmse(&limited),
        max_error: per_joint(|j| {
            limited.q_ref[j]
                .iter()
                .zip(&limited.q[j])
                .fold(0.0, |m, (r, q)| m.max((r - q).abs()))
        }),
        peak_demanded_torque: per_joint(|j| max_abs(&limited.tau_demanded[j])),
        peak_applied_torque: per_joint(|j| max_abs(&limited.tau_applied[j])),
        limit_hit: saturated_fraction_any > 0.0,
        saturated_fraction,
        saturated_fraction_any,
        unlimited_rmse: rmse(&unlimited),
        unlimited_peak_torque: per_joint(|j| max_abs(&unlimited.tau_applied[j])),
    };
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
fn peak_per_joint(v: &[Vec<f64>]) -> [f64; 2] {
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
    let mut dmp = trained.with_tau(1.0)?;
    if let Some(g) = goal {
        dmp = dmp.with_goal(&g)?;
    }
    let dt = dmp.dt();
    let unit = dmp.open_loop(n_steps)?;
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
    };
    let mut allowed = limit;
    for attempt in 1..=MAX_VERIFICATION_RUNS {
        let Ok(tau) = feasible_tau(&profile, &allowed, FEASIBLE_TAU_MAX) else {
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
            let (path_name, run, series) = paths
                .iter()
                .find(|(g, _, _)| *g == goal)
                .map(|(g, r, s)| {
                    let owner = VARIANTS
                        .iter()
                        .find(|(_, vg, vt)| vg == g && *vt == 1.0)
                        .map_or(name, |o| o.0);
                    (owner, r, s)
                })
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
                path_of: path_name.to_string(),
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
    let worst = |r: [f64; 2]| r[0].max(r[1]);
    Ok(StepCheck {
        reference_step: ControlSettings::REFERENCE.sim_step,
        step: ControlSettings::REPORT.sim_step,
        speedup: ControlSettings::REPORT.sim_step / ControlSettings::REFERENCE.sim_step,
        max_position_difference: max_diff(&coarse.q, &fine.q),
        max_torque_difference: max_diff(&coarse.tau_applied, &fine.tau_applied),
        rmse_difference: (worst(rmse(coarse)) - worst(rmse(&fine))).abs(),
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
    let arm = *arm;

    let hanging = arm.acceleration(&State::HANGING, &Vector2::zeros())?;
    let n_limit_hit = variants.iter().filter(|v| v.limit_hit).count();
    let n_tracked = variants
        .iter()
        .filter(|v| v.rmse[0].max(v.rmse[1]) < TRACKED_RMSE)
        .count();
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
        step_check: step?,
        feasible,
        feasible_settle_seconds: SETTLE_SECONDS,
        feasible_series,
        n_limit_hit,
        n_tracked,
        n_samples: plain_ref.t.len(),
        t: plain_ref.t.clone(),
        variants,
        series,
    })
}
