//! Computed-torque tracking of a DMP rollout on the simulated pendulum.
//!
//! The controller linearizes the arm by its own model and adds a PD law on
//! the tracking error (`u = M (q̈_ref + K_D ė + K_P e) + C q̇ + G + F q̇`), the
//! torque is clipped to the motor limits and held for one DMP time step
//! while the arm is integrated with RK4 at the environment's step.

use nalgebra::Vector2;

use super::{DoubleLink, PendulumError, State};
use crate::dmp::{Rollout, zeroed_series};
use crate::error::{ParameterError, ShapeError};

/// PD gains on the tracking error, the same for both joints.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Gains {
    /// `K_P`, 1/s².
    pub kp: f64,
    /// `K_D`, 1/s.
    pub kd: f64,
}

impl Gains {
    /// Gains for which the exactly linearized error `ë + K_D ė + K_P e = 0`
    /// is critically damped with natural frequency `ω`: `K_P = ω²`, `K_D = 2ω`.
    pub fn critically_damped(omega: f64) -> Self {
        Self {
            kp: omega * omega,
            kd: 2.0 * omega,
        }
    }
}

/// How the tracking experiment is run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlSettings {
    /// Error gains.
    pub gains: Gains,
    /// Integration step, s (the environment's 1e-4).
    pub sim_step: f64,
    /// Whether the torque is clipped to the arm's limits (an unlimited run
    /// separates what the controller can do from what the motors allow).
    pub limit_torque: bool,
}

impl ControlSettings {
    /// The settings of the report: `ω = 20` rad/s (`K_P = 400`, `K_D = 40`),
    /// RK4 at [`REPORT_STEP`], torques clipped to the arm's `torque_limit`.
    pub const REPORT: Self = Self {
        gains: Gains {
            kp: 400.0,
            kd: 40.0,
        },
        sim_step: REPORT_STEP,
        limit_torque: true,
    };

    /// [`ControlSettings::REPORT`] at the environment's own step
    /// [`DoubleLink::STEP`], the reference the report's step is measured against.
    pub const REFERENCE: Self = Self {
        sim_step: DoubleLink::STEP,
        ..Self::REPORT
    };
}

/// Integration step of the report's simulations, s: the DMP's 2 ms control
/// period, twenty times the environment's 1e-4 s. The torque is held
/// over each control period, so within it the dynamics are smooth and RK4's
/// error is `O(h⁴)`: the report measures how far the plain variant's arm
/// moves from its path at 1e-4 s (`pendulum.step_check`), and the test
/// suite bounds it.
pub const REPORT_STEP: f64 = 2e-3;

/// What happened during one tracking run; sample `k` is at `t[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// Sample times, s (the reference's).
    pub t: Vec<f64>,
    /// Reference positions per joint, rad.
    pub q_ref: Vec<Vec<f64>>,
    /// Achieved positions per joint, rad.
    pub q: Vec<Vec<f64>>,
    /// Achieved velocities per joint, rad/s.
    pub qd: Vec<Vec<f64>>,
    /// Torque the controller asked for, per joint, N m.
    pub tau_demanded: Vec<Vec<f64>>,
    /// Torque applied to the arm (clipped if limited), per joint, N m.
    pub tau_applied: Vec<Vec<f64>>,
}

// ANCHOR: computed_torque
/// The computed-torque law, with `e = q_ref − q`:
///
/// `u = M(q) (q̈_ref + K_D (q̇_ref − q̇) + K_P e) + C(q, q̇) q̇ + G(q) + F q̇`.
///
/// With a perfect model and no clipping, the closed loop is exactly
/// `ë + K_D ė + K_P e = 0`.
pub fn computed_torque(
    arm: &DoubleLink,
    gains: &Gains,
    state: &State,
    q_ref: &Vector2<f64>,
    qd_ref: &Vector2<f64>,
    qdd_ref: &Vector2<f64>,
) -> Vector2<f64> {
    let qdd_cmd = qdd_ref + (qd_ref - state.qd) * gains.kd + (q_ref - state.q) * gains.kp;
    arm.inverse_dynamics(state, &qdd_cmd)
}
// ANCHOR_END: computed_torque

/// Tracks a two-joint DMP rollout: the arm starts at the reference's first
/// position at rest; at every sample the torque is computed, clipped (if the
/// settings say so) and held for the rollout's `Δt` while RK4 integrates
/// `Δt / sim_step` steps.
pub fn track(
    arm: &DoubleLink,
    reference: &Rollout,
    settings: &ControlSettings,
) -> Result<Tracking, PendulumError> {
    ParameterError::positive("sim_step", settings.sim_step)?;
    ParameterError::positive("kp", settings.gains.kp)?;
    ParameterError::positive("kd", settings.gains.kd)?;
    ParameterError::positive("reference dt", reference.dt)?;
    for what in [&reference.q, &reference.qd, &reference.qdd] {
        if what.len() != 2 {
            return Err(ShapeError {
                what: "reference joints",
                expected: 2,
                found: what.len(),
            }
            .into());
        }
        for v in what {
            if v.len() != reference.t.len() {
                return Err(ShapeError {
                    what: "reference samples",
                    expected: reference.t.len(),
                    found: v.len(),
                }
                .into());
            }
            if !v.iter().all(|x| x.is_finite()) {
                return Err(PendulumError::NonFinite("the reference"));
            }
        }
    }
    // Zero-order hold: the control period must be a whole number of steps.
    let ratio = reference.dt / settings.sim_step;
    let substeps = ratio.round();
    if substeps < 1.0 || (ratio - substeps).abs() > 1e-9 * ratio {
        return Err(ParameterError {
            name: "sim_step",
            value: settings.sim_step,
            rule: "a whole fraction of the reference's control period",
        }
        .into());
    }
    let substeps = substeps as usize;
    let n = reference.t.len();
    let at = |v: &Vec<Vec<f64>>, k: usize| Vector2::new(v[0][k], v[1][k]);
    let mut state = State {
        q: at(&reference.q, 0),
        qd: Vector2::zeros(),
    };
    let zeros = || zeroed_series(2, n);
    let mut out = Tracking {
        t: reference.t.clone(),
        q_ref: reference.q.clone(),
        q: zeros(),
        qd: zeros(),
        tau_demanded: zeros(),
        tau_applied: zeros(),
    };
    for k in 0..n {
        let demanded = computed_torque(
            arm,
            &settings.gains,
            &state,
            &at(&reference.q, k),
            &at(&reference.qd, k),
            &at(&reference.qdd, k),
        );
        let applied = if settings.limit_torque {
            arm.clip(&demanded)
        } else {
            demanded
        };
        for j in 0..2 {
            out.q[j][k] = state.q[j];
            out.qd[j][k] = state.qd[j];
            out.tau_demanded[j][k] = demanded[j];
            out.tau_applied[j][k] = applied[j];
        }
        state = arm.simulate(&state, &applied, settings.sim_step, substeps)?;
    }
    Ok(out)
}
