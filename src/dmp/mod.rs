//! Dynamic Movement Primitives on the double-link pendulum, Problem 2.2 a–e.
//!
//! A [`Dmp`] is the second-order attractor of Eq. (1) driven by the phase of
//! Eq. (2) through the forcing term of Eq. (3). [`Dmp::imitate`] learns its
//! weights from one demonstration by least squares (the course's `dmpTrain`),
//! [`Dmp::acceleration`] is the controller (`dmpCtl`), and [`Dmp::rollout`]
//! integrates it exactly as the course's simulation loop does. Variants with a
//! new goal or time scale are new values ([`Dmp::with_goal`], [`Dmp::with_tau`]),
//! so one experiment cannot leak into the next. [`homework`] computes every
//! number and series the chapter and its figures need.
//!
//! # References
//!
//! * A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor and S. Schaal,
//!   "Dynamical movement primitives: learning attractor models for motor
//!   behaviors", Neural Computation 25(2), 2013.

mod basis;
mod results;
mod stability;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::course::imitation::Demonstration;
use crate::error::{ParameterError, ShapeError};

pub use basis::{DmpBasis, phase};
pub use results::{
    APPROXIMATE_REPRODUCTION, CLOSE_REPRODUCTION, DmpParameters, DmpResults, DmpRuns,
    GOAL_VARIANTS, GoalVariant, ReproductionFit, RolloutSummary, SETTLE_FRACTION,
    SUPERPOSITION_TOLERANCE, SheetLayout, StabilitySummary, TAU_SQUARED_TOLERANCE, TAU_VARIANTS,
    TauVariant, TrainingSummary, homework, power_of_ten_above, settle_time,
};
pub use stability::{Damping, Eigenvalue, SpringDamper};

/// Everything that can be wrong with the input of this module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DmpError {
    /// A scalar parameter is non-finite or outside its range.
    #[error(transparent)]
    InvalidParameter(#[from] ParameterError),
    /// The basis needs at least two functions (widths come from neighbours).
    #[error("a DMP basis needs at least 2 functions, got {0}")]
    TooFewBasisFunctions(usize),
    /// Least squares needs at least as many samples as basis functions.
    #[error("the demonstration has {samples} samples, least squares needs at least {needed}")]
    TooFewSamples {
        /// Samples given.
        samples: usize,
        /// Samples needed.
        needed: usize,
    },
    /// Two things that must have the same length do not.
    #[error(transparent)]
    DimensionMismatch(#[from] ShapeError),
    /// Input data contain NaN or infinity.
    #[error("{0} contains NaN or infinity")]
    NonFiniteData(&'static str),
    /// The feature matrix has (numerically) dependent columns.
    #[error("the DMP feature matrix is rank deficient (min/max |R_ii| = {ratio:e})")]
    RankDeficient {
        /// Smallest over largest |diagonal of R| of its QR factorization.
        ratio: f64,
    },
    /// A decomposition failed (a non-finite entry, or no convergence).
    #[error(transparent)]
    Numerics(crate::linalg::LinalgError),
}

/// The hyper-parameters of a DMP, fixed before training.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DmpConfig {
    /// Damping gain `α` of Eq. (1).
    pub alpha: f64,
    /// Spring gain `β` of Eq. (1) (stiffness `αβ`).
    pub beta: f64,
    /// Temporal scaling `τ` used for training.
    pub tau: f64,
    /// Number of basis functions `N`.
    pub n_basis: usize,
    /// `α_z T`: how many e-folds the phase decays over the horizon `T`;
    /// the homework's `α_z = 3 / T` is `3`.
    pub phase_decay: f64,
}

impl DmpConfig {
    /// Problem 2.2 c: `α = 25`, `β = 6.25`, `α_z = 3/T`, `τ = 1`, `N = 50`.
    pub const HOMEWORK: Self = Self {
        alpha: 25.0,
        beta: 6.25,
        tau: 1.0,
        n_basis: 50,
        phase_decay: 3.0,
    };
}

/// The rollout start of the homework: hanging down, `q = [−π, 0]`, at rest.
pub const COURSE_START: [f64; 2] = [-std::f64::consts::PI, 0.0];

/// `rows` series of `len` zeros, each allocated zeroed on its own.
///
/// `vec![vec![0.0; len]; rows]` would copy the first series into the
/// others: the copy reads the zeroed pages the kernel has not yet backed,
/// so each of them is first mapped to the shared zero page and faults again
/// when written, a fault that flushes the TLB of every core running the
/// process. On the slowed rollouts of `pendulum.feasible` those faults were
/// a third of the pendulum stage's CPU time.
pub(crate) fn zeroed_series(rows: usize, len: usize) -> Vec<Vec<f64>> {
    (0..rows).map(|_| vec![0.0; len]).collect()
}

/// One rollout: `q[j][k]` is joint `j` at time `t[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// Time step, s.
    pub dt: f64,
    /// Sample times `t_k = Δt + kΔt`, s (the course's grid).
    pub t: Vec<f64>,
    /// Phase `z_k` used at step `k`.
    pub z: Vec<f64>,
    /// Positions per joint, rad.
    pub q: Vec<Vec<f64>>,
    /// Velocities per joint, rad/s.
    pub qd: Vec<Vec<f64>>,
    /// Controller accelerations per joint at each sample, rad/s².
    pub qdd: Vec<Vec<f64>>,
}

/// Eq. (1) written as the PD controller of Eq. (5), per joint:
/// `q̈ = K_P (y_des − q) + K_D (ẏ_des − q̇) + u_ff`.
#[derive(Debug, Clone, PartialEq)]
pub struct PdForm {
    /// `K_P = τ² α β`.
    pub kp: f64,
    /// `K_D = τ α`.
    pub kd: f64,
    /// `y_des = g`.
    pub y_des: Vec<f64>,
    /// `ẏ_des = 0`.
    pub yd_des: Vec<f64>,
    /// `u_ff = τ² f_w(z)`.
    pub u_ff: Vec<f64>,
}

impl PdForm {
    /// `q̈_j = K_P (y_des,j − q_j) + K_D (ẏ_des,j − q̇_j) + u_ff,j`.
    pub fn acceleration(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        (0..self.y_des.len())
            .map(|j| {
                self.kp * (self.y_des[j] - q[j]) + self.kd * (self.yd_des[j] - qd[j]) + self.u_ff[j]
            })
            .collect()
    }
}

/// A trained (or hand-set) DMP for several independent joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Dmp {
    alpha: f64,
    beta: f64,
    alpha_z: f64,
    tau: f64,
    dt: f64,
    start: Vec<f64>,
    goal: Vec<f64>,
    /// `N × dof`: column `j` holds joint `j`'s weights.
    weights: DMatrix<f64>,
    basis: DmpBasis,
}

impl Dmp {
    /// A DMP with zero weights (`f_w ≡ 0`) laid out over `n_steps` samples of
    /// `dt` seconds, i.e. a horizon `T = n_steps Δt − Δt` and `α_z = phase_decay / T`.
    pub fn new(
        config: &DmpConfig,
        dt: f64,
        n_steps: usize,
        start: &[f64],
        goal: &[f64],
    ) -> Result<Self, DmpError> {
        ParameterError::positive("alpha", config.alpha)?;
        ParameterError::positive("beta", config.beta)?;
        ParameterError::positive("tau", config.tau)?;
        ParameterError::positive("phase_decay", config.phase_decay)?;
        ParameterError::positive("dt", dt)?;
        if n_steps < 2 {
            return Err(DmpError::TooFewSamples {
                samples: n_steps,
                needed: 2,
            });
        }
        if start.is_empty() {
            return Err(ShapeError {
                what: "start (number of joints)",
                expected: 1,
                found: 0,
            }
            .into());
        }
        same_len("goal", start.len(), goal.len())?;
        finite("start", start)?;
        finite("goal", goal)?;
        // The course's horizon: Ts = nSteps·dt − dt.
        let duration = n_steps as f64 * dt - dt;
        let alpha_z = config.phase_decay / duration;
        let basis = DmpBasis::new(config.n_basis, alpha_z, duration)?;
        Ok(Self {
            alpha: config.alpha,
            beta: config.beta,
            alpha_z,
            tau: config.tau,
            dt,
            start: start.to_vec(),
            goal: goal.to_vec(),
            weights: DMatrix::zeros(config.n_basis, start.len()),
            basis,
        })
    }

    /// Learns the forcing term from a demonstration (the course's `dmpTrain`).
    ///
    /// The goal is the last demonstrated position. Solving Eq. (1) for the
    /// forcing term gives one target per sample and joint,
    /// `f = q̈/τ² − α(β(g − q) − q̇/τ)`, and the weights solve `Ψ w = f` in the
    /// least-squares sense, per joint.
    // ANCHOR: dmp_train
    pub fn imitate(demo: &Demonstration, config: &DmpConfig) -> Result<Self, DmpError> {
        let n = check_demo(demo)?;
        let goal: Vec<f64> = demo.q.iter().map(|qj| qj[n - 1]).collect();
        let start: Vec<f64> = demo.q.iter().map(|qj| qj[0]).collect();
        let untrained = Self::new(config, demo.dt, n, &start, &goal)?;
        let psi = untrained.basis.psi_matrix(&untrained.phase(n));
        let weights = least_squares(psi, untrained.forcing_targets(demo)?)?;
        untrained.with_weights(weights)
    }

    /// The forcing term each demonstrated sample asks for, Eq. (1) solved for
    /// `f_w`: `f = q̈/τ² − α(β(g − q) − q̇/τ)` (`n_samples × dof`).
    pub fn forcing_targets(&self, demo: &Demonstration) -> Result<DMatrix<f64>, DmpError> {
        let n = check_demo(demo)?;
        same_len("demonstration joints", self.n_dof(), demo.q.len())?;
        let (alpha, beta, tau, goal) = (self.alpha, self.beta, self.tau, &self.goal);
        Ok(DMatrix::from_fn(n, self.n_dof(), |k, j| {
            let (q, qd, qdd) = (demo.q[j][k], demo.qd[j][k], demo.qdd[j][k]);
            qdd / (tau * tau) - alpha * (beta * (goal[j] - q) - qd / tau)
        }))
    }
    // ANCHOR_END: dmp_train

    /// The same DMP with other weights (`N × dof`).
    pub fn with_weights(&self, weights: DMatrix<f64>) -> Result<Self, DmpError> {
        same_len("weights (rows)", self.basis.len(), weights.nrows())?;
        same_len("weights (columns)", self.n_dof(), weights.ncols())?;
        finite("weights", weights.as_slice())?;
        Ok(Self {
            weights,
            ..self.clone()
        })
    }

    /// The same DMP attracted to another goal `g` (same weights).
    pub fn with_goal(&self, goal: &[f64]) -> Result<Self, DmpError> {
        same_len("goal", self.n_dof(), goal.len())?;
        finite("goal", goal)?;
        Ok(Self {
            goal: goal.to_vec(),
            ..self.clone()
        })
    }

    /// The same DMP with another temporal scaling `τ` (same weights). The
    /// basis centres do not depend on `τ`; the phase, which does, is computed
    /// afresh from `τ` by every rollout, so nothing of the old `τ` remains.
    pub fn with_tau(&self, tau: f64) -> Result<Self, DmpError> {
        ParameterError::positive("tau", tau)?;
        Ok(Self {
            tau,
            ..self.clone()
        })
    }

    /// Damping gain `α`.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
    /// Spring gain `β`.
    pub fn beta(&self) -> f64 {
        self.beta
    }
    /// Phase decay rate `α_z`, 1/s.
    pub fn alpha_z(&self) -> f64 {
        self.alpha_z
    }
    /// Temporal scaling `τ`.
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// Time step `Δt`, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Start position (the demonstration's first sample), rad.
    pub fn start(&self) -> &[f64] {
        &self.start
    }
    /// Goal `g` per joint, rad.
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }
    /// Weights, `N × dof`.
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.weights
    }
    /// The basis (centres and widths).
    pub fn basis(&self) -> &DmpBasis {
        &self.basis
    }
    /// Number of joints.
    pub fn n_dof(&self) -> usize {
        self.goal.len()
    }

    /// The phase `z_k` for `n_steps` steps of this DMP's `τ` (Eq. (2), Euler).
    pub fn phase(&self, n_steps: usize) -> Vec<f64> {
        phase(self.alpha_z, self.tau, self.dt, n_steps)
    }

    /// The forcing term of Eq. (3) per joint, `f_w(z) = ψ(z)ᵀ w`.
    pub fn forcing(&self, z: f64) -> Vec<f64> {
        let mut psi = DVector::zeros(self.basis.len());
        let mut forcing = DVector::zeros(self.n_dof());
        self.forcing_into(z, &mut psi, &mut forcing);
        forcing.as_slice().to_vec()
    }

    /// [`Dmp::forcing`] into `forcing` (one entry per joint), with `psi` (of
    /// length `N`) as scratch: nothing is allocated. The sum runs over the
    /// window of `ψ` that is not zero.
    fn forcing_into(&self, z: f64, psi: &mut DVector<f64>, forcing: &mut DVector<f64>) {
        let window = self.basis.psi_into(z, psi);
        let psi = &psi.as_slice()[window.clone()];
        for (f, w) in forcing.iter_mut().zip(self.weights.column_iter()) {
            *f = crate::linalg::dot(&w.as_slice()[window.clone()], psi);
        }
    }

    /// The DMP controller of Eq. (1) (the course's `dmpCtl`), per joint:
    ///
    /// `q̈ = τ² (α (β (g − q) − q̇/τ) + f_w(z))`.
    // ANCHOR: dmp_ctl
    pub fn acceleration(&self, z: f64, q: &[f64], qd: &[f64]) -> Result<Vec<f64>, DmpError> {
        same_len("q", self.n_dof(), q.len())?;
        same_len("qd", self.n_dof(), qd.len())?;
        Ok(self.acceleration_with(&self.forcing(z), q, qd))
    }

    fn acceleration_with(&self, forcing: &[f64], q: &[f64], qd: &[f64]) -> Vec<f64> {
        let (alpha, beta, tau) = (self.alpha, self.beta, self.tau);
        (0..self.n_dof())
            .map(|j| {
                tau * tau * (alpha * (beta * (self.goal[j] - q[j]) - qd[j] / tau) + forcing[j])
            })
            .collect()
    }
    // ANCHOR_END: dmp_ctl

    /// Problem 2.2 a: the controller at phase `z` as a PD law, Eq. (5).
    pub fn pd_form(&self, z: f64) -> PdForm {
        let tau2 = self.tau * self.tau;
        PdForm {
            kp: tau2 * self.alpha * self.beta,
            kd: self.tau * self.alpha,
            y_des: self.goal.clone(),
            yd_des: vec![0.0; self.n_dof()],
            u_ff: self.forcing(z).iter().map(|f| tau2 * f).collect(),
        }
    }

    /// The course's rollout: `n_steps` samples from position `y0` at rest,
    /// explicit Euler with the position stepped by the *old* velocity,
    ///
    /// `q̇_{k+1} = q̇_k + Δt q̈_k`, `q_{k+1} = q_k + Δt q̇_k`,
    ///
    /// with `q̈_k` the controller at phase `z_k`.
    // ANCHOR: dmp_rollout
    pub fn rollout(&self, y0: &[f64], n_steps: usize) -> Result<Rollout, DmpError> {
        same_len("y0", self.n_dof(), y0.len())?;
        finite("y0", y0)?;
        if n_steps == 0 {
            return Err(DmpError::TooFewSamples {
                samples: 0,
                needed: 1,
            });
        }
        let (dof, dt) = (self.n_dof(), self.dt);
        let z = self.phase(n_steps);
        let mut q = zeroed_series(dof, n_steps);
        let mut qd = zeroed_series(dof, n_steps);
        let mut qdd = zeroed_series(dof, n_steps);
        let (mut qk, mut qdk) = (y0.to_vec(), vec![0.0; dof]);
        let (mut psi, mut forcing) = (DVector::zeros(self.basis.len()), DVector::zeros(dof));
        for (k, &zk) in z.iter().enumerate() {
            self.forcing_into(zk, &mut psi, &mut forcing);
            let qddk = self.acceleration_with(forcing.as_slice(), &qk, &qdk);
            for j in 0..dof {
                (q[j][k], qd[j][k], qdd[j][k]) = (qk[j], qdk[j], qddk[j]);
                qk[j] += dt * qdk[j];
                qdk[j] += dt * qddk[j];
            }
        }
        let t = (0..n_steps).map(|k| dt + k as f64 * dt).collect();
        Ok(Rollout {
            dt,
            t,
            z,
            q,
            qd,
            qdd,
        })
    }
    // ANCHOR_END: dmp_rollout

    /// [`Dmp::rollout`] from the demonstration's start position.
    pub fn open_loop(&self, n_steps: usize) -> Result<Rollout, DmpError> {
        self.rollout(&self.start, n_steps)
    }

    /// The linear spring–damper left when the forcing term has faded.
    pub fn spring_damper(&self) -> SpringDamper {
        SpringDamper::of_dmp(self.alpha, self.beta, self.tau)
    }
}

/// Solves `A X ≈ B` in the least-squares sense by the crate's one QR
/// kernel ([`crate::linalg::lstsq::qr`]). No ridge: for the homework `Ψ` has
/// full column rank with `cond(Ψ) ≈ 160` (`cond(ΨᵀΨ) ≈ 2.5e4`), so the plain
/// solution is well determined; a rank-deficient `Ψ` is reported instead.
fn least_squares(a: DMatrix<f64>, b: DMatrix<f64>) -> Result<DMatrix<f64>, DmpError> {
    use crate::linalg::lstsq::{self, LeastSquaresError};
    lstsq::qr(a, b, "the DMP feature matrix Ψ", "the DMP forcing targets").map_err(|e| match e {
        LeastSquaresError::TooFewRows { rows, cols } => DmpError::TooFewSamples {
            samples: rows,
            needed: cols,
        },
        LeastSquaresError::RankDeficient { ratio } => DmpError::RankDeficient { ratio },
        LeastSquaresError::Numerics(e) => DmpError::Numerics(e),
    })
}

/// Validates a demonstration; returns its number of samples.
fn check_demo(demo: &Demonstration) -> Result<usize, DmpError> {
    ParameterError::positive("demonstration dt", demo.dt)?;
    let n = demo.t.len();
    let dof = demo.q.len();
    if dof == 0 {
        return Err(ShapeError {
            what: "demonstration joints",
            expected: 1,
            found: 0,
        }
        .into());
    }
    same_len("demonstration qd (joints)", dof, demo.qd.len())?;
    same_len("demonstration qdd (joints)", dof, demo.qdd.len())?;
    for series in [&demo.q, &demo.qd, &demo.qdd] {
        for s in series.iter() {
            same_len("demonstration samples", n, s.len())?;
            finite("demonstration", s)?;
        }
    }
    Ok(n)
}

fn same_len(what: &'static str, expected: usize, found: usize) -> Result<(), DmpError> {
    if expected == found {
        Ok(())
    } else {
        Err(ShapeError {
            what,
            expected,
            found,
        }
        .into())
    }
}

fn finite(what: &'static str, values: &[f64]) -> Result<(), DmpError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(DmpError::NonFiniteData(what))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn smooth_demo(n: usize, dt: f64) -> Demonstration {
        let t: Vec<f64> = (0..n).map(|k| dt + k as f64 * dt).collect();
        let q1: Vec<f64> = t.iter().map(|&s| (2.0 * s).sin() - 1.0).collect();
        let q2: Vec<f64> = t.iter().map(|&s| 0.5 * s * s).collect();
        Demonstration::from_positions(dt, t, vec![q1, q2])
    }

    #[test]
    fn zeroed_series_are_zeros_of_the_asked_shape() {
        let rows = zeroed_series(3, 5);
        assert_eq!(rows.len(), 3);
        assert!(
            rows.iter()
                .all(|r| r.len() == 5 && r.iter().all(|&v| v == 0.0))
        );
        assert!(zeroed_series(0, 5).is_empty());
    }

    #[test]
    fn least_squares_recovers_weights_in_the_span() {
        let config = DmpConfig {
            n_basis: 8,
            ..DmpConfig::HOMEWORK
        };
        let dmp = Dmp::new(&config, 0.01, 200, &[0.0], &[1.0]).unwrap();
        let psi = dmp.basis().psi_matrix(&dmp.phase(200));
        let w = DMatrix::from_fn(8, 2, |i, j| (i as f64 - 3.0) * (j as f64 + 1.0));
        let b = &psi * &w;
        let solved = least_squares(psi, b).unwrap();
        assert_abs_diff_eq!(solved, w, epsilon = 1e-8);
    }

    #[test]
    fn least_squares_reports_rank_deficiency() {
        let a = DMatrix::from_fn(10, 3, |i, j| if j == 2 { i as f64 } else { 1.0 });
        let b = DMatrix::zeros(10, 1);
        assert!(matches!(
            least_squares(a, b),
            Err(DmpError::RankDeficient { .. })
        ));
    }

    #[test]
    fn imitate_fits_forcing_targets_and_keeps_goal() {
        let demo = smooth_demo(400, 0.01);
        let dmp = Dmp::imitate(&demo, &DmpConfig::HOMEWORK).unwrap();
        assert_eq!(dmp.goal(), &[demo.q[0][399], demo.q[1][399]]);
        assert_eq!(dmp.weights().shape(), (50, 2));
        // The untouched original is what the variants start from.
        let moved = dmp.with_goal(&[0.0, 0.0]).unwrap();
        assert_ne!(moved.goal(), dmp.goal());
        assert_eq!(moved.weights(), dmp.weights());
    }

    #[test]
    fn rollout_uses_the_old_velocity_for_the_position() {
        let dmp = Dmp::new(&DmpConfig::HOMEWORK, 0.002, 10, &[0.0], &[1.0]).unwrap();
        let r = dmp.rollout(&[0.0], 3).unwrap();
        // Step 0: q̈ = αβ·1, the position does not move yet.
        assert_eq!(r.q[0][1], 0.0);
        assert_abs_diff_eq!(r.qd[0][1], 0.002 * 156.25, epsilon = 1e-15);
        assert_abs_diff_eq!(r.q[0][2], 0.002 * r.qd[0][1], epsilon = 1e-15);
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let demo = smooth_demo(40, 0.01);
        let mut ragged = demo.clone();
        ragged.qd[1].pop();
        assert!(matches!(
            Dmp::imitate(&ragged, &DmpConfig::HOMEWORK),
            Err(DmpError::DimensionMismatch(_))
        ));
        // 40 samples for 50 weights.
        assert_eq!(
            Dmp::imitate(&demo, &DmpConfig::HOMEWORK),
            Err(DmpError::TooFewSamples {
                samples: 40,
                needed: 50
            })
        );
        let mut nan = smooth_demo(100, 0.01);
        nan.qdd[0][3] = f64::NAN;
        assert!(Dmp::imitate(&nan, &DmpConfig::HOMEWORK).is_err());
        let dmp = Dmp::imitate(&smooth_demo(100, 0.01), &DmpConfig::HOMEWORK).unwrap();
        assert!(dmp.with_goal(&[1.0]).is_err());
        assert!(dmp.with_tau(0.0).is_err());
        assert!(dmp.rollout(&[0.0, 0.0], 0).is_err());
        assert!(dmp.acceleration(0.5, &[0.0], &[0.0, 0.0]).is_err());
        let msg = DmpError::TooFewBasisFunctions(1).to_string();
        assert!(msg.contains("at least 2"));
    }
}
