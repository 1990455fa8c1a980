//! The residual floor: the RMS residual that noise in the logged inputs
//! leaves in a model with the right structure and the right constants.
//!
//! The inverse models regress the logged forces on logged positions,
//! velocities and accelerations, all noisy; least squares assumes the noise
//! is in the target only, but here it is mostly in an input (an
//! errors-in-variables problem). Linearized about the logged state, input
//! noise `ε` moves the model's force by `J ε`, with `J` the Jacobian of the
//! rigid-body and viscous inverse dynamics: for the accelerations it is the
//! mass matrix `diag(m1 + m2, I2 + m2 q3², m2)`, and the velocities and
//! positions enter through the Coriolis, centrifugal and viscous terms
//! (Coulomb friction's jump has no derivative and is left out). With noise
//! independent between channels the residual's variance at a sample is
//! `Σ_i J_i² σ_i² + σ_u²`; its mean over the samples is the floor's square.
//! The correlation of `q̈_k = (q̇_{k+1} − q̇_k)/Δt` with `q̇_k`, through their
//! shared `ε_q̇`, is neglected: it adds `−2 J_q̈ J_q̇ σ_q̇²/Δt`, below a percent
//! of the acceleration term wherever the viscous and Coriolis coefficients
//! are small against `m/Δt`.
//!
//! The noise levels are the ones the data declare (the simulator's `# truth`
//! header), else estimated from the log: the standard deviation of white
//! noise on a smooth series from its third differences,
//! `σ̂² = mean((Δ³x)²)/20` (the third difference of white noise has variance
//! `C(6,3) σ² = 20 σ²`, that of a smooth signal falls as `Δt⁶`). When the log's
//! accelerations are the forward differences of its velocities, their noise
//! is `√2 σ_q̇/Δt`, not white, and follows from the velocities'.

use super::*;

/// `Σ_j C(3, j)²`: the variance of the third difference of unit white noise.
const THIRD_DIFFERENCE_VARIANCE: f64 = 20.0;

/// The log's accelerations count as forward differences of its velocities
/// when they agree to this fraction of the accelerations' largest magnitude:
/// far above the rounding of a file written to 17 digits, far below the
/// noise of any log whose accelerations were measured otherwise.
const DIFFERENCED_TOLERANCE: f64 = 1e-9;

/// The floor explains a measured residual when the two agree within this
/// relative distance: about the sampling scatter of an RMS over 100
/// correlated samples, plus the few percent of the unmodelled Coulomb band.
pub const FLOOR_TOLERANCE: f64 = 0.15;

/// The standard deviation of white noise on a smooth series, from its third
/// differences (NaN for fewer than four values).
pub fn difference_noise(x: &[f64]) -> f64 {
    if x.len() < 4 {
        return f64::NAN;
    }
    let third = x.windows(4).map(|w| w[3] - 3.0 * w[2] + 3.0 * w[1] - w[0]);
    stats::rms(third) / THIRD_DIFFERENCE_VARIANCE.sqrt()
}

/// Whether the log's accelerations are the forward differences of its
/// velocities, `q̈_k = (q̇_{k+1} − q̇_k)/Δt` for every sample but the last.
pub fn accelerations_are_differenced(data: &SpinbotData) -> bool {
    let dt = crate::spinbot::data::SAMPLE_PERIOD;
    (0..3).all(|j| {
        let (qd, qdd) = (&data.qd()[j], &data.qdd()[j]);
        let scale = qdd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        qd.windows(2)
            .zip(qdd)
            .all(|(w, a)| ((w[1] - w[0]) / dt - a).abs() <= DIFFERENCED_TOLERANCE * scale)
    })
}

/// The constants the floor's Jacobian needs: `u1 = a1 q̈1 + b1 q̇1`,
/// `u2 = m2' (2 q̇3 q̇2 q3 + q3² q̈2) + I2 q̈2 + b2 q̇2`,
/// `u3 = m2'' (q̈3 − q3 q̇2²) + b3 q̇3` (plus terms without derivative).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RigidBody {
    /// `m1 + m2`, kg.
    pub a1: f64,
    /// `m2` in joint 2's equation, kg.
    pub m2_joint2: f64,
    /// `m2` in joint 3's equation, kg.
    pub m2_joint3: f64,
    /// The inertia about joint 2 that does not move with q3, kg m².
    pub inertia2: f64,
    /// Viscous friction per joint.
    pub viscous: [f64; 3],
}

impl RigidBody {
    /// From the data's declared truth (absent effects are 0).
    pub fn of_truth(t: &crate::spinbot::data::Truth) -> Self {
        let p = t.parameters;
        Self {
            a1: p.m1 + p.m2,
            m2_joint2: p.m2,
            m2_joint3: p.m2,
            inertia2: t.inertia2.unwrap_or(0.0),
            viscous: t.viscous.map(|b| b.unwrap_or(0.0)),
        }
    }

    /// From the friction model's θ ([`InverseModel::Friction`]'s layout).
    fn of_friction(theta: &DVector<f64>) -> Self {
        Self {
            a1: theta[0],
            m2_joint2: theta[2],
            m2_joint3: theta[3],
            inertia2: theta[4],
            viscous: [theta[5], theta[6], theta[7]],
        }
    }

    /// Per joint `j`, the squared partial derivatives of `u_j` with respect
    /// to `[q, q̇, q̈]` (three each) at a state, weighted by the variances
    /// `var` in that order, and summed.
    fn noise_variance(
        &self,
        q: [f64; 3],
        qd: [f64; 3],
        qdd: [f64; 3],
        var: &[[f64; 3]; 3],
    ) -> [f64; 3] {
        let (q3, qd2, qd3) = (q[2], qd[1], qd[2]);
        let (m2, m3) = (self.m2_joint2, self.m2_joint3);
        // Rows: ∂u_j/∂q, ∂u_j/∂q̇, ∂u_j/∂q̈.
        let jac: [[[f64; 3]; 3]; 3] = [
            [[0.0; 3], [self.viscous[0], 0.0, 0.0], [self.a1, 0.0, 0.0]],
            [
                [0.0, 0.0, m2 * (2.0 * qd3 * qd2 + 2.0 * q3 * qdd[1])],
                [
                    0.0,
                    2.0 * m2 * qd3 * q3 + self.viscous[1],
                    2.0 * m2 * qd2 * q3,
                ],
                [0.0, m2 * q3 * q3 + self.inertia2, 0.0],
            ],
            [
                [0.0, 0.0, -m3 * qd2 * qd2],
                [0.0, -2.0 * m3 * q3 * qd2, self.viscous[2]],
                [0.0, 0.0, m3],
            ],
        ];
        std::array::from_fn(|j| {
            (0..3)
                .map(|kind| {
                    (0..3)
                        .map(|i| jac[j][kind][i].powi(2) * var[kind][i])
                        .sum::<f64>()
                })
                .sum()
        })
    }
}

/// The residual floor of the data and the friction model's residuals beside
/// it, under `spinbot.comparison.floor`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResidualFloor {
    /// The noise levels are the data's declared ones (else estimated).
    pub declared: bool,
    /// The log's accelerations are forward differences of its velocities.
    pub differenced: bool,
    /// The constants are the declared truth (else the friction model's fit).
    pub truth_constants: bool,
    /// The output (force) noise is known: declared (0 in the prediction otherwise).
    pub output_noise_known: bool,
    /// The constants used.
    pub constants: RigidBody,
    /// Noise per joint on q, q̇ and q̈ used in the prediction.
    pub noise_q: [f64; 3],
    pub noise_qd: [f64; 3],
    pub noise_qdd: [f64; 3],
    /// Noise per joint on u used (0 when unknown).
    pub noise_u: [f64; 3],
    /// The velocity noise estimated from the log ([`difference_noise`]),
    /// beside the declared one where there is one.
    pub estimated_qd: [f64; 3],
    /// Relative error of `estimated_qd` against the declared noise; null
    /// without a declaration.
    pub estimate_error: Option<[f64; 3]>,
    /// Per joint, the predicted RMS residual [N, N m, N].
    pub predicted: [f64; 3],
    /// Per joint, the part of it from the accelerations' noise alone.
    pub from_accelerations: [f64; 3],
    /// Per joint, the friction model's RMSE on its training samples.
    pub measured_train: [f64; 3],
    /// Per joint, its blocked CV RMSE.
    pub measured_cv: [f64; 3],
    /// Per joint, `measured_train / predicted`.
    pub ratio: [f64; 3],
    /// Per joint, the two agree within [`FLOOR_TOLERANCE`].
    pub explains: [bool; 3],
    /// `explains` on every joint.
    pub explains_every_joint: bool,
    /// [`FLOOR_TOLERANCE`] in percent.
    pub tolerance_percent: f64,
    /// Per joint, the measured residual exceeds the prediction by more than
    /// the tolerance.
    pub above: [bool; 3],
    /// Per joint, the prediction exceeds the measured residual by more than
    /// the tolerance (an estimate too high, or a model that fits noise).
    pub below: [bool; 3],
    /// `above` on some joint.
    pub above_somewhere: bool,
    /// `below` on some joint.
    pub below_somewhere: bool,
}

/// The residual floor of `data`, with the friction model fitted on all
/// samples (`friction`) and its scores (`scores`).
pub(super) fn residual_floor(
    data: &SpinbotData,
    friction: &FittedInverse,
    scores: &ModelScore,
) -> ResidualFloor {
    let dt = crate::spinbot::data::SAMPLE_PERIOD;
    let truth = data.truth();
    let declared_qd = truth.and_then(|t| t.noise_qd);
    let declared = declared_qd.is_some();
    let differenced = accelerations_are_differenced(data);
    let estimated_qd: [f64; 3] = std::array::from_fn(|j| difference_noise(&data.qd()[j]));
    let noise_q: [f64; 3] = match truth.and_then(|t| t.noise_q) {
        Some(s) => [s; 3],
        None => std::array::from_fn(|j| difference_noise(&data.q()[j])),
    };
    let noise_qd: [f64; 3] = declared_qd.map_or(estimated_qd, |s| [s; 3]);
    let noise_qdd: [f64; 3] = if differenced {
        noise_qd.map(|s| std::f64::consts::SQRT_2 * s / dt)
    } else {
        std::array::from_fn(|j| difference_noise(&data.qdd()[j]))
    };
    let declared_u = truth.and_then(|t| t.noise_u);
    let noise_u = [declared_u.unwrap_or(0.0); 3];
    let constants = match (truth, friction) {
        (Some(t), _) => RigidBody::of_truth(t),
        (None, FittedInverse::Linear { theta, .. }) => RigidBody::of_friction(theta),
        (None, FittedInverse::Gp { .. }) => unreachable!("the friction model is linear"),
    };
    let var = |with_states: bool| -> [[f64; 3]; 3] {
        let states = if with_states { 1.0 } else { 0.0 };
        [
            noise_q.map(|s| states * s * s),
            noise_qd.map(|s| states * s * s),
            noise_qdd.map(|s| s * s),
        ]
    };
    let floor = |with_states: bool, output: [f64; 3]| -> [f64; 3] {
        let n = data.len();
        let mut sum = [0.0; 3];
        for k in 0..n {
            let (q, qd, qdd) = sample(data, k);
            let v = constants.noise_variance(q, qd, qdd, &var(with_states));
            for j in 0..3 {
                sum[j] += v[j];
            }
        }
        std::array::from_fn(|j| (sum[j] / n as f64 + output[j] * output[j]).sqrt())
    };
    let predicted = floor(true, noise_u);
    let from_accelerations = floor(false, [0.0; 3]);
    let measured_train = scores.train_rmse;
    let ratio: [f64; 3] = std::array::from_fn(|j| measured_train[j] / predicted[j]);
    let explains =
        ratio.map(|r| (1.0 / (1.0 + FLOOR_TOLERANCE)..=1.0 + FLOOR_TOLERANCE).contains(&r));
    let above = ratio.map(|r| r > 1.0 + FLOOR_TOLERANCE);
    let below = ratio.map(|r| r < 1.0 / (1.0 + FLOOR_TOLERANCE));
    ResidualFloor {
        declared,
        differenced,
        truth_constants: truth.is_some(),
        output_noise_known: declared_u.is_some(),
        constants,
        noise_q,
        noise_qd,
        noise_qdd,
        noise_u,
        estimated_qd,
        estimate_error: declared_qd.map(|s| estimated_qd.map(|e| e / s - 1.0)),
        predicted,
        from_accelerations,
        measured_train,
        measured_cv: scores.cv_rmse,
        ratio,
        explains,
        explains_every_joint: explains.iter().all(|&e| e),
        tolerance_percent: 100.0 * FLOOR_TOLERANCE,
        above,
        below,
        above_somewhere: above.iter().any(|&b| b),
        below_somewhere: below.iter().any(|&b| b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spinbot::sim::{SimConfig, simulate_data};

    #[test]
    fn third_differences_estimate_the_noise_of_a_smooth_series() {
        // A 2 Hz sinusoid at 500 Hz plus white noise of σ = 0.01.
        let mut rng = crate::course::numpy::RandomState::new(5);
        let dt = crate::spinbot::data::SAMPLE_PERIOD;
        let x: Vec<f64> = (0..20_000)
            .map(|k| {
                (std::f64::consts::TAU * 2.0 * k as f64 * dt).sin() + 0.01 * rng.standard_normal()
            })
            .collect();
        let s = difference_noise(&x);
        assert!((s / 0.01 - 1.0).abs() < 0.03, "{s}");
        // Without noise the estimate is the signal's leak: the third
        // difference of sin(ω t) has amplitude (2 sin(ω Δt / 2))³.
        let omega = std::f64::consts::TAU * 2.0;
        let clean: Vec<f64> = (0..2000).map(|k| (omega * k as f64 * dt).sin()).collect();
        let leak =
            (2.0 * (omega * dt / 2.0).sin()).powi(3) / (2.0 * THIRD_DIFFERENCE_VARIANCE).sqrt();
        assert!((difference_noise(&clean) / leak - 1.0).abs() < 1e-2);
        assert!(leak < 1e-3 * 0.01, "far below the noise above");
        assert!(difference_noise(&[1.0, 2.0, 3.0]).is_nan());
    }

    #[test]
    fn the_simulated_log_s_velocity_noise_is_recovered_and_its_accelerations_are_differences() {
        let config = SimConfig::default();
        let data = simulate_data(&config).unwrap();
        assert!(accelerations_are_differenced(&data));
        for j in 0..3 {
            let s = difference_noise(&data.qd()[j]);
            assert!(
                (s / config.noise.qd - 1.0).abs() < FLOOR_TOLERANCE,
                "joint {j}: {s}"
            );
        }
        // Accelerations that are not differences are told apart.
        let mut qdd = data.qdd().clone();
        qdd[1][10] += 1e-3;
        let other = SpinbotData::new(
            data.q().clone(),
            data.qd().clone(),
            qdd,
            data.u().clone(),
            None,
        )
        .unwrap();
        assert!(!accelerations_are_differenced(&other));
    }

    #[test]
    fn the_mass_matrix_carries_the_acceleration_noise() {
        // At rest the only derivatives are the masses and the viscous terms.
        let body = RigidBody {
            a1: 1.6,
            m2_joint2: 1.2,
            m2_joint3: 1.2,
            inertia2: 0.75,
            viscous: [2.0, 0.3, 2.0],
        };
        let var = [[0.0; 3], [1e-6; 3], [0.5; 3]];
        let v = body.noise_variance([0.0, 0.0, 0.5], [0.0; 3], [0.0; 3], &var);
        let expected = [
            1.6_f64.powi(2) * 0.5 + 4.0 * 1e-6,
            (0.75 + 1.2 * 0.25_f64).powi(2) * 0.5 + 0.09 * 1e-6,
            1.2_f64.powi(2) * 0.5 + 4.0 * 1e-6,
        ];
        for j in 0..3 {
            assert!(
                (v[j] - expected[j]).abs() < 1e-12,
                "joint {j}: {} vs {}",
                v[j],
                expected[j]
            );
        }
    }
}
