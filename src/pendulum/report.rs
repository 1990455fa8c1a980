//! Everything the chapter "the DMPs drive the real pendulum" reports.
//!
//! [`homework`] trains the DMP of Problem 2.2 c on the single demonstration,
//! rolls out the five variants of 2.2 c–e, tracks each on the simulated arm
//! with and without the torque limit, checks the integrator on the energy of
//! the frictionless arm and on the hanging equilibrium, runs a small gain
//! study, and chooses the verdicts from the numbers.

use crate::prose::Sci;
use nalgebra::Vector2;
use serde::Serialize;

use super::control::{ControlSettings, Gains, Tracking, track};
use super::{DoubleLink, PendulumError, State};
use crate::dmp::{Dmp, DmpConfig, GOAL_VARIANTS, TAU_VARIANTS};
use crate::imitation::Demonstration;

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
const TRACKED_RMSE: f64 = 0.01;

/// The report, serialized under `pendulum`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PendulumReport {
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
    /// Sentence on the gain study, chosen from its numbers.
    pub gain_verdict: String,
    /// One entry per variant, in the order of [`VARIANTS`].
    pub variants: Vec<VariantReport>,
    /// The time series of each variant, in the same order (kept out of
    /// `results.json` by the xtask, as they are long).
    pub series: Vec<VariantSeries>,
    /// How many variants hit the torque limit.
    pub n_limit_hit: usize,
    /// How many variants are tracked within 0.01 rad RMSE on both joints under the limit.
    pub n_tracked: usize,
    /// Overall sentence, chosen from the numbers.
    pub verdict: String,
    /// Samples per run (the DMP grid's 1499).
    pub n_samples: usize,
    /// Sample times of every series, s.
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
    /// Integrator name.
    pub integrator: String,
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
}

/// One row of the gain study (plain variant).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainStudyRow {
    /// Natural frequency, rad/s (`K_P = ω²`, `K_D = 2ω`).
    pub omega: f64,
    /// Tracking RMSE per joint without torque limit, rad.
    pub rmse_unlimited: [f64; 2],
    /// Tracking RMSE per joint with the ±20 N m limit, rad.
    pub rmse_limited: [f64; 2],
}

/// One DMP variant driven on the simulated arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantReport {
    /// File-safe identifier (`plain`, `goal-a`, `goal-b`, `slow`, `fast`).
    pub name: String,
    /// Legend text, e.g. `g = [0, 0.2]`.
    pub label: String,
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
    /// Sentence judging this run, chosen from the numbers.
    pub verdict: String,
}

/// The time series of one variant (the figures' data), on [`PendulumReport::t`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantSeries {
    /// The variant's [`VariantReport::name`].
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

fn rms(v: impl ExactSizeIterator<Item = f64>) -> f64 {
    let n = v.len() as f64;
    (v.map(|x| x * x).sum::<f64>() / n).sqrt()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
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
    })
}

fn variant_verdict(v: &VariantReport, limit: f64) -> String {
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

fn variant(
    arm: &DoubleLink,
    trained: &Dmp,
    (name, goal, tau): (&str, Option<[f64; 2]>, f64),
    n_steps: usize,
    settings: &ControlSettings,
) -> Result<(VariantReport, VariantSeries), PendulumError> {
    let mut dmp = trained.with_tau(tau)?;
    if let Some(g) = goal {
        dmp = dmp.with_goal(&g)?;
    }
    let label = match (goal, tau) {
        (Some(g), _) => format!("g = [{}, {}]", g[0], g[1]),
        (None, t) if t != 1.0 => format!("τ = {t}"),
        _ => "demonstrated goal, τ = 1".to_string(),
    };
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
    let mut v = VariantReport {
        name: name.to_string(),
        label,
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
        verdict: String::new(),
    };
    v.verdict = variant_verdict(&v, arm.torque_limit[0].max(arm.torque_limit[1]));
    let series = VariantSeries {
        name: name.to_string(),
        q_ref: limited.q_ref,
        q: limited.q,
        tau_applied: limited.tau_applied,
        tau_demanded: limited.tau_demanded,
    };
    Ok((v, series))
}

fn gain_verdict(rows: &[GainStudyRow]) -> String {
    let worst = |r: [f64; 2]| r[0].max(r[1]);
    let falls = |joint: Option<usize>| {
        let err = |r: &GainStudyRow| joint.map_or(worst(r.rmse_unlimited), |j| r.rmse_unlimited[j]);
        rows.windows(2).all(|w| err(&w[1]) < err(&w[0]))
    };
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    let span = format!(
        "from {} to {} rad between ω = {} and {} rad/s",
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

/// Drives every DMP variant of Problem 2.2 c–e on the simulated arm.
///
/// `demo` is the single demonstration (`imitation::single_demo()`); the DMP
/// is trained on it with the homework's configuration.
pub fn homework(demo: &Demonstration) -> Result<PendulumReport, PendulumError> {
    let arm = DoubleLink::COURSE;
    let settings = ControlSettings::REPORT;
    let trained = Dmp::imitate(demo, &DmpConfig::HOMEWORK)?;
    let n_steps = demo.t.len();

    let (variants, series): (Vec<_>, Vec<_>) = VARIANTS
        .iter()
        .map(|&v| variant(&arm, &trained, v, n_steps, &settings))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let plain_ref = trained.open_loop(n_steps)?;
    let gain_study = GAIN_STUDY_OMEGAS
        .iter()
        .map(|&omega| {
            let gains = Gains::critically_damped(omega);
            let run = |limit_torque| {
                let s = ControlSettings {
                    gains,
                    limit_torque,
                    ..settings
                };
                track(&arm, &plain_ref, &s).map(|r| rmse(&r))
            };
            Ok(GainStudyRow {
                omega,
                rmse_unlimited: run(false)?,
                rmse_limited: run(true)?,
            })
        })
        .collect::<Result<Vec<_>, PendulumError>>()?;

    let hanging = arm.acceleration(&State::HANGING, &Vector2::zeros())?;
    let n_limit_hit = variants.iter().filter(|v| v.limit_hit).count();
    let n_tracked = variants
        .iter()
        .filter(|v| v.rmse[0].max(v.rmse[1]) < TRACKED_RMSE)
        .count();
    let verdict = match (n_tracked, n_limit_hit) {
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
    };
    let c = arm.com();
    let horizontal_gravity_torque =
        arm.gravity * (arm.mass[0] * c[0] + arm.mass[1] * (arm.length[0] + c[1]));
    Ok(PendulumReport {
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
            integrator: "classical Runge–Kutta (RK4)".to_string(),
            order: 4,
        },
        energy: energy_check(&arm)?,
        hanging_acceleration: hanging.amax(),
        gain_verdict: gain_verdict(&gain_study),
        gain_study,
        n_limit_hit,
        n_tracked,
        verdict,
        n_samples: plain_ref.t.len(),
        t: plain_ref.t,
        variants,
        series,
    })
}
