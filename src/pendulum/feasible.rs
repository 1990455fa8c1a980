//! How slowly the arm must move to follow a DMP within its torque limits.
//!
//! Slowing a DMP by the temporal scaling `τ` replays the same path in time
//! `t/τ`: along it `q̇` scales with `τ` and `q̈` with `τ²`. The torque that
//! follows the reference exactly (computed torque with zero error) at the
//! phase of sample `k` of the `τ = 1` rollout is therefore
//!
//! `u_k(τ) = τ² (M(q_k) q̈_k + C(q_k, q̇_k) q̇_k) + τ F q̇_k + G(q_k)`:
//!
//! inertial and Coriolis torques fall with `τ²`, friction with `τ`, gravity
//! not at all. [`feasible_tau`] finds by bisection the largest `τ` whose
//! profile stays within given limits; the caller then verifies it by
//! simulating the arm and, if the feedback pushed the torque over the
//! limit, searches again with the overshoot taken off ([`super::homework`]).

use nalgebra::Vector2;
use serde::Serialize;

use super::{DoubleLink, State};
use crate::dmp::Rollout;

/// Time the arm is simulated after the slowed DMP's horizon `T/τ`, s. The
/// DMP's own motion is slowed with it (at `τ = 1` the plain rollout settles
/// within 1 % of its goal after 2.94 s of its 3 s, so at any `τ` within
/// `T/τ`); what remains is the arm's tracking transient, which does not
/// scale with `τ`: ten time constants of the error dynamics at `ω` = 20 rad/s.
pub const SETTLE_SECONDS: f64 = 0.5;

/// Bisection steps on `τ`: `2^{−40}` of the bracket, far below any digit shown.
const BISECTION_STEPS: usize = 40;

/// Smallest `τ` searched for a run that is simulated: 100 times slower than
/// the demonstration (the run lasts `T/τ`).
pub const TAU_MIN: f64 = 0.01;

/// The torque profile of a `τ = 1` rollout, split by how each part scales.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueProfile {
    /// `M(q) q̈ + C(q, q̇) q̇` per sample (scales with `τ²`), N m.
    pub inertial: Vec<[f64; 2]>,
    /// `F q̇` per sample (scales with `τ`), N m.
    pub friction: Vec<[f64; 2]>,
    /// `G(q)` per sample (does not scale), N m.
    pub gravity: Vec<[f64; 2]>,
}

impl TorqueProfile {
    /// The profile of `reference` on `arm`.
    pub fn of(arm: &DoubleLink, reference: &Rollout) -> Self {
        let n = reference.t.len();
        let at = |v: &Vec<Vec<f64>>, k: usize| Vector2::new(v[0][k], v[1][k]);
        let mut profile = Self {
            inertial: Vec::with_capacity(n),
            friction: Vec::with_capacity(n),
            gravity: Vec::with_capacity(n),
        };
        for k in 0..n {
            let s = State {
                q: at(&reference.q, k),
                qd: at(&reference.qd, k),
            };
            let inertial = arm.mass_matrix(&s.q) * at(&reference.qdd, k)
                + arm.coriolis_matrix(&s.q, &s.qd) * s.qd;
            let friction = -arm.friction_torque(&s.qd);
            let gravity = arm.gravity_torque(&s.q);
            profile.inertial.push([inertial[0], inertial[1]]);
            profile.friction.push([friction[0], friction[1]]);
            profile.gravity.push([gravity[0], gravity[1]]);
        }
        profile
    }

    /// `max_k |u_k(τ)|` per joint.
    pub fn peak(&self, tau: f64) -> [f64; 2] {
        let mut peak = [0.0_f64; 2];
        for k in 0..self.inertial.len() {
            for (j, p) in peak.iter_mut().enumerate() {
                *p = p.max(self.at(tau, k, j).abs());
            }
        }
        peak
    }

    /// The largest of `max_k |u_k(τ)| / limit_j` over the joints.
    pub fn load(&self, tau: f64, limit: &[f64; 2]) -> f64 {
        let p = self.peak(tau);
        (p[0] / limit[0]).max(p[1] / limit[1])
    }
}

/// Which part of the torque decides how slowly a path must run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BindingTerm {
    /// Viscous friction `F q̇`, which falls only with `τ`.
    Friction,
    /// Inertial and Coriolis torques, which fall with `τ²`.
    Inertia,
}

/// The torque at the instant that sets `τ`: the sample and joint where
/// `|u_{j,k}(τ)| / limit_j` is largest, split by how each part scales.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TorqueBudget {
    /// The sample's time in the `τ = 1` rollout, s (`t_k`).
    pub phase_time: f64,
    /// The joint, 0-based.
    pub joint: usize,
    /// `G_j(q_k)`, N m.
    pub gravity: f64,
    /// `τ (F q̇_k)_j`, N m.
    pub friction: f64,
    /// `τ² (M q̈_k + C q̇_k)_j`, N m.
    pub inertia: f64,
    /// Their sum, N m.
    pub total: f64,
    /// The joint's limit the search held it to, N m.
    pub limit: f64,
    /// The larger of the two parts that fall with `τ`.
    pub binding: BindingTerm,
    /// `binding` is friction.
    pub friction_binds: bool,
}

impl TorqueProfile {
    /// The budget at the instant where the torque at `tau` comes closest to
    /// `limit` (relative to each joint's limit); `t` are the samples' times.
    pub fn budget(&self, tau: f64, limit: &[f64; 2], t: &[f64]) -> TorqueBudget {
        let mut best = (f64::NEG_INFINITY, 0, 0);
        for k in 0..self.inertial.len() {
            for (j, l) in limit.iter().enumerate() {
                let load = self.at(tau, k, j).abs() / l;
                if load > best.0 {
                    best = (load, k, j);
                }
            }
        }
        let (_, k, j) = best;
        let friction = tau * self.friction[k][j];
        let inertia = tau * tau * self.inertial[k][j];
        let binding = if friction.abs() >= inertia.abs() {
            BindingTerm::Friction
        } else {
            BindingTerm::Inertia
        };
        TorqueBudget {
            phase_time: t[k],
            joint: j,
            gravity: self.gravity[k][j],
            friction,
            inertia,
            total: self.at(tau, k, j),
            limit: limit[j],
            binding,
            friction_binds: binding == BindingTerm::Friction,
        }
    }

    /// `u_{j,k}(τ)`, N m.
    fn at(&self, tau: f64, k: usize, j: usize) -> f64 {
        tau * tau * self.inertial[k][j] + tau * self.friction[k][j] + self.gravity[k][j]
    }

    /// The same profile with one part removed: what `τ` the path would need
    /// if that part were absent (a counterfactual that shows which part
    /// matters).
    pub fn without(&self, term: BindingTerm) -> Self {
        let zero = |v: &Vec<[f64; 2]>| vec![[0.0; 2]; v.len()];
        match term {
            BindingTerm::Friction => Self {
                friction: zero(&self.friction),
                ..self.clone()
            },
            BindingTerm::Inertia => Self {
                inertial: zero(&self.inertial),
                ..self.clone()
            },
        }
    }
}

/// Why no `τ` makes a motion feasible.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Infeasible {
    /// The gravity torque alone along the path, per joint, N m: no slowing
    /// reduces it.
    pub gravity_peak: [f64; 2],
}

/// The largest `τ` in `[tau_min, tau_max]` at which the feed-forward torque
/// stays within `limit`, by bisection on [`TorqueProfile::load`] (the load
/// grows with `τ` wherever the motion is not dominated by gravity, so the
/// feasible set is an interval from 0).
///
/// `Ok(tau_max)` if the motion is feasible even there; `Err` if not even
/// `tau_min` is (gravity alone, or friction at the slowest speed, is too much).
pub fn feasible_tau(
    profile: &TorqueProfile,
    limit: &[f64; 2],
    [tau_min, tau_max]: [f64; 2],
) -> Result<f64, Infeasible> {
    let target = 1.0;
    if profile.load(tau_max, limit) <= target {
        return Ok(tau_max);
    }
    if profile.load(tau_min, limit) > target {
        return Err(Infeasible {
            gravity_peak: profile.peak(0.0),
        });
    }
    let (mut lo, mut hi) = (tau_min, tau_max);
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if profile.load(mid, limit) <= target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// A profile with one sample: `u(τ) = 100 τ² + 10 τ + 5` on joint 1.
    fn one_sample() -> TorqueProfile {
        TorqueProfile {
            inertial: vec![[100.0, 0.0]],
            friction: vec![[10.0, 0.0]],
            gravity: vec![[5.0, 0.0]],
        }
    }

    #[test]
    fn bisection_finds_the_root_of_the_quadratic() {
        // 100 τ² + 10 τ + 5 = 20: τ = (−10 + √(100 + 6000)) / 200.
        let tau = feasible_tau(&one_sample(), &[20.0, 20.0], [TAU_MIN, 1.0]).unwrap();
        let exact = (-10.0 + (100.0f64 + 400.0 * 15.0).sqrt()) / 200.0;
        assert_abs_diff_eq!(tau, exact, epsilon = 1e-9);
    }

    #[test]
    fn the_budget_splits_the_binding_sample_and_names_the_larger_scaled_part() {
        // Two samples; the second binds: 100 τ² + 10 τ + 5 vs 1 τ² + 1 τ + 1.
        let mut p = one_sample();
        p.inertial.insert(0, [1.0, 0.0]);
        p.friction.insert(0, [1.0, 0.0]);
        p.gravity.insert(0, [1.0, 0.0]);
        let b = p.budget(0.1, &[20.0, 20.0], &[0.5, 0.7]);
        assert_eq!((b.phase_time, b.joint), (0.7, 0));
        assert_abs_diff_eq!(b.inertia, 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(b.friction, 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(b.total, 7.0, epsilon = 1e-12);
        // At τ = 0.05 friction (0.5) outweighs inertia (0.25).
        let slow = p.budget(0.05, &[20.0, 20.0], &[0.5, 0.7]);
        assert!(slow.friction_binds && slow.binding == BindingTerm::Friction);
        assert!(!p.budget(0.2, &[20.0, 20.0], &[0.5, 0.7]).friction_binds);
        // Without friction, the same limit allows a faster τ.
        let limit = [5.5, 5.5];
        let with = feasible_tau(&p, &limit, [1e-4, 1.0]).unwrap();
        let without = feasible_tau(&p.without(BindingTerm::Friction), &limit, [1e-4, 1.0]).unwrap();
        assert!(without > with, "{without} vs {with}");
        assert_abs_diff_eq!(without, (0.5f64 / 100.0).sqrt(), epsilon = 1e-9);
    }

    #[test]
    fn gravity_beyond_the_limit_cannot_be_slowed_away() {
        let mut p = one_sample();
        p.gravity[0][0] = 25.0;
        let e = feasible_tau(&p, &[20.0, 20.0], [TAU_MIN, 1.0]).unwrap_err();
        assert_eq!(e.gravity_peak, [25.0, 0.0]);
        // A motion feasible at τ_max keeps it.
        assert_eq!(
            feasible_tau(&one_sample(), &[200.0, 200.0], [TAU_MIN, 1.0]),
            Ok(1.0)
        );
    }
}
