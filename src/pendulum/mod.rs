//! The double-link pendulum of Problem 2.2, simulated for real.
//!
//! The homework's DMP rollouts integrate the DMP's acceleration directly and
//! never ask whether the arm could follow it. This module answers that: it
//! models the course's `DoubleLink` environment as a rigid two-link arm
//! ([`DoubleLink`], the equations `M(q) q̈ + C(q, q̇) q̇ + G(q) = u − F q̇`),
//! integrates it with classical Runge–Kutta ([`DoubleLink::rk4_step`]),
//! tracks each DMP rollout with a computed-torque controller under the
//! course's torque limit (`torque_limit` of [`DoubleLink::COURSE`], [`control`]),
//! and measures the result ([`homework`]).
//!
//! Modelling assumption: each link is a uniform rod of mass `m` and length
//! `l`, its centre of mass at `l/2`, with the course's inertia
//! `I = m (l² + 0.0001) / 12` about that centre (a rod of small square
//! cross-section). Angles follow the course's kinematics: `q1` is measured
//! from the upward vertical (`q1 = −π` hangs down), `q2` relative to link 1.
//!
//! # References
//!
//! * A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor and S. Schaal,
//!   "Dynamical movement primitives: learning attractor models for motor
//!   behaviors", Neural Computation 25(2), 2013 (the DMPs that are tracked).

pub mod control;
pub mod feasible;
pub mod limits;
mod results;
pub mod timing;

use nalgebra::{Matrix2, Vector2};

use crate::error::{ParameterError, ShapeError};

pub use control::{ControlSettings, Gains, REPORT_STEP, Tracking, track};
pub use results::{
    FeasibleRun, FeasibleSeries, FeasibleSummary, GainStudyRow, GainStudySummary, LIMIT_BOUND_RMSE,
    NARROW_TAU_RANGE, PendulumResults, StepCheck, TRACKED_RMSE, VARIANTS, VariantResults,
    VariantSeries, VariantTally, energy_drift, homework,
};

/// Everything that can be wrong with the input of this module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PendulumError {
    /// A scalar parameter is non-finite or outside its range.
    #[error(transparent)]
    InvalidParameter(#[from] ParameterError),
    /// Two things that must have the same length do not.
    #[error(transparent)]
    DimensionMismatch(#[from] ShapeError),
    /// Input data contain NaN or infinity, or the simulation blew up.
    #[error("{0} contains NaN or infinity")]
    NonFinite(&'static str),
    /// The mass matrix is not positive definite (impossible for physical
    /// parameters; reported rather than solved through).
    #[error("the pendulum's mass matrix is not positive definite")]
    SingularMassMatrix,
    /// No timing moves along the path within the torque limits: at this
    /// path time (s of the `τ = 1` rollout) no admissible path acceleration
    /// exists.
    #[error("no timing within the torque limits passes the path's time {0} s")]
    NoTiming(f64),
    /// The DMP reference could not be computed; the DMP's error is the source.
    #[error("DMP reference")]
    Dmp(#[from] crate::dmp::DmpError),
}

/// The state `[q1, q̇1, q2, q̇2]` in the course's order (rad, rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Joint angles `q`, rad.
    pub q: Vector2<f64>,
    /// Joint velocities `q̇`, rad/s.
    pub qd: Vector2<f64>,
}

impl State {
    /// Hanging straight down at rest, `q = [−π, 0]`.
    pub const HANGING: Self = Self {
        q: Vector2::new(-std::f64::consts::PI, 0.0),
        qd: Vector2::new(0.0, 0.0),
    };

    /// From the course's layout `[q1, qd1, q2, qd2]`.
    pub fn from_course(s: [f64; 4]) -> Self {
        Self {
            q: Vector2::new(s[0], s[2]),
            qd: Vector2::new(s[1], s[3]),
        }
    }

    /// To the course's layout `[q1, qd1, q2, qd2]`.
    pub fn to_course(&self) -> [f64; 4] {
        [self.q[0], self.qd[0], self.q[1], self.qd[1]]
    }

    fn is_finite(&self) -> bool {
        self.q.iter().chain(self.qd.iter()).all(|v| v.is_finite())
    }
}

/// The course's `DoubleLink` environment as a rigid two-link arm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DoubleLink {
    /// Link lengths `l_i`, m.
    pub length: [f64; 2],
    /// Link masses `m_i`, kg.
    pub mass: [f64; 2],
    /// Link inertias about their centres of mass, `I_i = m_i (l_i² + 0.0001)/12`, kg m².
    pub inertia: [f64; 2],
    /// Gravity, m/s².
    pub gravity: f64,
    /// Viscous friction `f_i`: joint `i` feels the torque `−f_i q̇_i`, N m s.
    pub friction: [f64; 2],
    /// Symmetric torque limit `|u_i| ≤ u_max,i`, N m.
    pub torque_limit: [f64; 2],
}

impl DoubleLink {
    /// The environment of the course's comparison script: its link lengths
    /// and masses, gravity, joint friction and torque limits.
    pub const COURSE: Self = Self {
        length: [1.0, 1.0],
        mass: [1.0, 1.0],
        inertia: [(1.0 + 0.0001) / 12.0, (1.0 + 0.0001) / 12.0],
        gravity: 9.81,
        friction: [2.5, 2.5],
        torque_limit: [20.0, 20.0],
    };

    /// Integration step of the course's environment, s.
    pub const STEP: f64 = 1e-4;

    /// The same arm without friction (for energy checks).
    pub fn frictionless(&self) -> Self {
        Self {
            friction: [0.0, 0.0],
            ..*self
        }
    }

    /// Distance of each centre of mass from its joint, `l_c,i = l_i / 2`, m.
    fn com(&self) -> [f64; 2] {
        [self.length[0] / 2.0, self.length[1] / 2.0]
    }

    /// The mass matrix
    ///
    /// `M11 = m1 lc1² + I1 + m2 (l1² + lc2² + 2 l1 lc2 cos q2) + I2`,
    /// `M12 = M21 = m2 (lc2² + l1 lc2 cos q2) + I2`, `M22 = m2 lc2² + I2`.
    pub fn mass_matrix(&self, q: &Vector2<f64>) -> Matrix2<f64> {
        let ([m1, m2], [l1, _], [lc1, lc2], [i1, i2]) =
            (self.mass, self.length, self.com(), self.inertia);
        let c2 = q[1].cos();
        let m22 = m2 * lc2 * lc2 + i2;
        let m12 = m22 + m2 * l1 * lc2 * c2;
        let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + 2.0 * l1 * lc2 * c2) + m22;
        Matrix2::new(m11, m12, m12, m22)
    }

    /// The Coriolis and centrifugal matrix, with `h = −m2 l1 lc2 sin q2`,
    ///
    /// `C = [[h q̇2, h (q̇1 + q̇2)], [−h q̇1, 0]]`,
    ///
    /// the Christoffel choice for which `Ṁ − 2C` is skew-symmetric.
    pub fn coriolis_matrix(&self, q: &Vector2<f64>, qd: &Vector2<f64>) -> Matrix2<f64> {
        let h = -self.mass[1] * self.length[0] * self.com()[1] * q[1].sin();
        Matrix2::new(h * qd[1], h * (qd[0] + qd[1]), -h * qd[0], 0.0)
    }

    /// The gravity torques `G = ∂V/∂q` of the potential
    /// `V = g [(m1 lc1 + m2 l1) cos q1 + m2 lc2 cos(q1 + q2)]` (height is `cos`):
    ///
    /// `G1 = −g [(m1 lc1 + m2 l1) sin q1 + m2 lc2 sin(q1 + q2)]`, `G2 = −g m2 lc2 sin(q1 + q2)`.
    pub fn gravity_torque(&self, q: &Vector2<f64>) -> Vector2<f64> {
        let ([m1, m2], [l1, _], [lc1, lc2], g) = (self.mass, self.length, self.com(), self.gravity);
        let s12 = (q[0] + q[1]).sin();
        let g2 = -g * m2 * lc2 * s12;
        Vector2::new(-g * (m1 * lc1 + m2 * l1) * q[0].sin() + g2, g2)
    }

    /// The friction torques `−F q̇`, `F = diag(f1, f2)`.
    pub fn friction_torque(&self, qd: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(-self.friction[0] * qd[0], -self.friction[1] * qd[1])
    }

    /// Clips a torque to the limits, `u_i ∈ [−u_max,i, u_max,i]`.
    pub fn clip(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(
            tau[0].clamp(-self.torque_limit[0], self.torque_limit[0]),
            tau[1].clamp(-self.torque_limit[1], self.torque_limit[1]),
        )
    }

    /// Forward dynamics: `q̈ = M(q)⁻¹ (u − F q̇ − C(q, q̇) q̇ − G(q))`, solved by
    /// Cholesky (M is symmetric positive definite), never by an inverse.
    /// `tau` is applied as given (clip it first if it should respect the limits).
    pub fn acceleration(
        &self,
        state: &State,
        tau: &Vector2<f64>,
    ) -> Result<Vector2<f64>, PendulumError> {
        // M q̈ = u − C q̇ − G − F q̇, solved by Cholesky (M is symmetric positive definite).
        let rhs = tau
            - self.coriolis_matrix(&state.q, &state.qd) * state.qd
            - self.gravity_torque(&state.q)
            + self.friction_torque(&state.qd);
        self.mass_matrix(&state.q)
            .cholesky()
            .map(|m| m.solve(&rhs))
            .filter(|qdd| qdd.iter().all(|v| v.is_finite()))
            .ok_or(PendulumError::SingularMassMatrix)
    }

    /// [`DoubleLink::acceleration`] on plain arrays, for the integrator: the
    /// same equations with each sine and cosine evaluated once and the 2 × 2
    /// system `M q̈ = b` solved by its closed-form Cholesky factor
    /// `M = L Lᵀ`, `L = [[a, 0], [c, d]]`, `a = √M11`, `c = M12 / a`,
    /// `d = √(M22 − c²)` (the integrator calls it four times per step, so it
    /// avoids the general matrix code).
    fn qdd(&self, q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> Result<[f64; 2], PendulumError> {
        let ([m1, m2], [l1, _], [lc1, lc2], [i1, i2], g) = (
            self.mass,
            self.length,
            self.com(),
            self.inertia,
            self.gravity,
        );
        let (s2, c2) = q[1].sin_cos();
        let s1 = q[0].sin();
        let s12 = (q[0] + q[1]).sin();
        let m22 = m2 * lc2 * lc2 + i2;
        let m12 = m22 + m2 * l1 * lc2 * c2;
        let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + 2.0 * l1 * lc2 * c2) + m22;
        // C q̇ with h = −m2 l1 lc2 sin q2 (see `coriolis_matrix`).
        let h = -m2 * l1 * lc2 * s2;
        let cqd = [
            h * qd[1] * qd[0] + h * (qd[0] + qd[1]) * qd[1],
            -h * qd[0] * qd[0],
        ];
        let g2 = -g * m2 * lc2 * s12;
        let grav = [-g * (m1 * lc1 + m2 * l1) * s1 + g2, g2];
        let b: [f64; 2] =
            std::array::from_fn(|j| tau[j] - cqd[j] - grav[j] - self.friction[j] * qd[j]);
        let a = m11.sqrt();
        let c = m12 / a;
        let d = (m22 - c * c).sqrt();
        // Forward substitution L y = b, then back substitution Lᵀ q̈ = y.
        let y0 = b[0] / a;
        let y1 = (b[1] - c * y0) / d;
        let qdd1 = y1 / d;
        let qdd0 = (y0 - c * qdd1) / a;
        if qdd0.is_finite() && qdd1.is_finite() && m11 > 0.0 && m22 - c * c > 0.0 {
            Ok([qdd0, qdd1])
        } else {
            Err(PendulumError::SingularMassMatrix)
        }
    }

    /// Inverse dynamics: `u = M(q) q̈ + C(q, q̇) q̇ + G(q) + F q̇`.
    pub fn inverse_dynamics(&self, state: &State, qdd: &Vector2<f64>) -> Vector2<f64> {
        self.mass_matrix(&state.q) * qdd
            + self.coriolis_matrix(&state.q, &state.qd) * state.qd
            + self.gravity_torque(&state.q)
            - self.friction_torque(&state.qd)
    }

    /// Total mechanical energy `T + V`, J, with
    /// `T = ½ q̇ᵀ M(q) q̇` and `V` as in [`DoubleLink::gravity_torque`].
    pub fn energy(&self, state: &State) -> f64 {
        let ([m1, m2], [l1, _], [lc1, lc2], g) = (self.mass, self.length, self.com(), self.gravity);
        let kinetic = 0.5 * state.qd.dot(&(self.mass_matrix(&state.q) * state.qd));
        let potential = g
            * ((m1 * lc1 + m2 * l1) * state.q[0].cos()
                + m2 * lc2 * (state.q[0] + state.q[1]).cos());
        kinetic + potential
    }

    /// Positions of the elbow and the tip, the course's forward kinematics:
    /// `x1 = l1 [sin q1, cos q1]`, `x2 = x1 + l2 [sin(q1 + q2), cos(q1 + q2)]` (m, `y` up).
    pub fn forward_kinematics(&self, q: &Vector2<f64>) -> [[f64; 2]; 2] {
        let [l1, l2] = self.length;
        let x1 = [l1 * q[0].sin(), l1 * q[0].cos()];
        let x2 = [
            x1[0] + l2 * (q[0] + q[1]).sin(),
            x1[1] + l2 * (q[0] + q[1]).cos(),
        ];
        [x1, x2]
    }

    // ANCHOR: rk4_step
    /// One step of the classical fourth-order Runge–Kutta method for
    /// `ẋ = f(x)`, `x = (q, q̇)`, `f = (q̇, q̈(q, q̇, u))`, with `u` held
    /// constant over the step (zero-order hold):
    ///
    /// `k1 = f(x)`, `k2 = f(x + h/2 k1)`, `k3 = f(x + h/2 k2)`, `k4 = f(x + h k3)`,
    /// `x ← x + h/6 (k1 + 2 k2 + 2 k3 + k4)`. Local error `O(h⁵)`, global `O(h⁴)`.
    pub fn rk4_step(&self, x: &State, tau: &Vector2<f64>, h: f64) -> Result<State, PendulumError> {
        let tau = [tau[0], tau[1]];
        // x = [q1, q2, q̇1, q̇2]; f(x) = [q̇1, q̇2, q̈1, q̈2].
        let f = |x: [f64; 4]| -> Result<[f64; 4], PendulumError> {
            let [a1, a2] = self.qdd([x[0], x[1]], [x[2], x[3]], tau)?;
            Ok([x[2], x[3], a1, a2])
        };
        let along = |x: [f64; 4], k: [f64; 4], a: f64| std::array::from_fn(|i| x[i] + a * k[i]);
        let x0 = [x.q[0], x.q[1], x.qd[0], x.qd[1]];
        let k1 = f(x0)?;
        let k2 = f(along(x0, k1, h / 2.0))?;
        let k3 = f(along(x0, k2, h / 2.0))?;
        let k4 = f(along(x0, k3, h))?;
        let x1: [f64; 4] =
            std::array::from_fn(|i| x0[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
        let next = State {
            q: Vector2::new(x1[0], x1[1]),
            qd: Vector2::new(x1[2], x1[3]),
        };
        if next.is_finite() {
            Ok(next)
        } else {
            Err(PendulumError::NonFinite("the simulated state"))
        }
    }
    // ANCHOR_END: rk4_step

    /// Integrates `n` RK4 steps of length `h` under a constant torque.
    pub fn simulate(
        &self,
        start: &State,
        tau: &Vector2<f64>,
        h: f64,
        n: usize,
    ) -> Result<State, PendulumError> {
        ParameterError::positive("h", h)?;
        if !start.is_finite() {
            return Err(PendulumError::NonFinite("the start state"));
        }
        if !tau.iter().all(|v| v.is_finite()) {
            return Err(PendulumError::NonFinite("the torque"));
        }
        (0..n).try_fold(*start, |s, _| self.rk4_step(&s, tau, h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn mass_matrix_is_the_kinetic_energy_of_the_rods() {
        // Stretched (q2 = 0) and moving with q̇2 = 0, the arm is one rigid body
        // rotating about the shoulder: M11 = I1 + m1 lc1² + I2 + m2 (l1 + lc2)².
        // Link 2 alone about the elbow: M22 = I2 + m2 lc2².
        let arm = DoubleLink::COURSE;
        let m = arm.mass_matrix(&Vector2::new(0.3, 0.0));
        let i = arm.inertia[0];
        assert_abs_diff_eq!(m[(0, 0)], i + 0.25 + i + 2.25, epsilon = 1e-14);
        assert_abs_diff_eq!(m[(1, 1)], 0.25 + i, epsilon = 1e-15);
    }

    #[test]
    fn m_dot_minus_two_c_is_skew_symmetric() {
        let arm = DoubleLink::COURSE;
        let (q, qd) = (Vector2::new(0.4, -1.1), Vector2::new(1.7, -2.3));
        let eps = 1e-6;
        let m_dot =
            (arm.mass_matrix(&(q + qd * eps)) - arm.mass_matrix(&(q - qd * eps))) / (2.0 * eps);
        let n = m_dot - arm.coriolis_matrix(&q, &qd) * 2.0;
        assert_abs_diff_eq!(n, -n.transpose(), epsilon = 1e-8);
    }

    #[test]
    fn inverse_and_forward_dynamics_agree() {
        let arm = DoubleLink::COURSE;
        let s = State::from_course([0.5, -1.0, 2.0, 3.0]);
        let qdd = Vector2::new(4.0, -7.0);
        let tau = arm.inverse_dynamics(&s, &qdd);
        assert_abs_diff_eq!(arm.acceleration(&s, &tau).unwrap(), qdd, epsilon = 1e-12);
        assert_eq!(s.to_course(), [0.5, -1.0, 2.0, 3.0]);
    }

    #[test]
    fn the_integrators_closed_form_agrees_with_the_matrix_equations() {
        let arm = DoubleLink::COURSE;
        let mut rng = crate::course::numpy::RandomState::new(4);
        for _ in 0..100 {
            let mut z = || 3.0 * rng.standard_normal();
            let (q, qd, tau) = ([z(), z()], [z(), z()], [z(), z()]);
            let fast = arm.qdd(q, qd, tau).unwrap();
            let state = State {
                q: Vector2::from(q),
                qd: Vector2::from(qd),
            };
            let slow = arm.acceleration(&state, &Vector2::from(tau)).unwrap();
            let scale = 1.0 + slow.amax();
            assert_abs_diff_eq!(Vector2::from(fast), slow, epsilon = 1e-12 * scale);
        }
    }

    #[test]
    fn kinematics_hangs_down_at_minus_pi() {
        let [x1, x2] = DoubleLink::COURSE.forward_kinematics(&State::HANGING.q);
        assert_abs_diff_eq!(x1.as_slice(), [0.0, -1.0].as_slice(), epsilon = 1e-15);
        assert_abs_diff_eq!(x2.as_slice(), [0.0, -2.0].as_slice(), epsilon = 1e-15);
    }

    #[test]
    fn bad_input_is_an_error() {
        let arm = DoubleLink::COURSE;
        let z = Vector2::zeros();
        assert!(arm.simulate(&State::HANGING, &z, 0.0, 1).is_err());
        let nan = State::from_course([f64::NAN, 0.0, 0.0, 0.0]);
        assert!(arm.simulate(&nan, &z, 1e-3, 1).is_err());
        let broken = DoubleLink {
            mass: [-1.0, -1.0],
            inertia: [-1.0, -1.0],
            ..arm
        };
        assert_eq!(
            broken.acceleration(&State::HANGING, &z),
            Err(PendulumError::SingularMassMatrix)
        );
    }
}
