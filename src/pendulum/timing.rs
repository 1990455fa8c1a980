//! The fastest timing of a path under the torque limits: time-optimal path
//! parameterization by reachability analysis.
//!
//! A DMP rollout at `τ = 1` fixes a path `q(s)`, `s ∈ [0, S]`, with
//! `q'(s) = q̇` and `q''(s) = q̈` of the rollout at sample `s / Δt`. Any
//! timing `s(t)` moves along it with `q̇ = q' ṡ` and `q̈ = q' s̈ + q'' ṡ²`, and
//! the torque that follows it exactly is
//!
//! `u(s) = a(s) s̈ + b(s) ṡ² + c(s) ṡ + g(s)`, with `a = M q'`,
//! `b = M q'' + C(q, q') q'`, `c = F q'`, `g = G(q)`
//!
//! (`C` is linear in its velocity argument, so `C(q, q' ṡ) q' ṡ = ṡ² C(q, q') q'`).
//! The uniform slowdown of [`super::feasible`] fixes `ṡ = τ` everywhere; the
//! fastest timing moves as fast as the limits allow at each `s`. With
//! `x = ṡ²` and `s̈` constant over each stage `[s_i, s_{i+1}]`
//! (`x_{i+1} = x_i + 2 Δs s̈_i`), the limits at `s_i` give, for each `x`, an
//! interval of admissible `s̈`. A backward pass finds for every stage the
//! largest `x_i` from which the path can still come to rest at its end (its
//! controllable set `[0, k_i]`); a forward pass from rest then takes at each
//! stage the largest `s̈` that keeps `x_{i+1}` controllable. This is the
//! reachability formulation of time-optimal path parameterization with one
//! change: viscous friction adds `c √x`, which is not linear in `x`, so each
//! stage's set is found by bisection on `x` rather than by a linear program.
//! The forward pass checks the assumption this rests on (that the set is an
//! interval from 0) and reports a stage where it fails.
//!
//! The limits are imposed at the stage boundaries only, and the feedback of
//! the tracking controller adds torque the path does not see; the caller
//! verifies a timing by simulating the arm (see [`super::homework`]).
//!
//! # References
//!
//! * J. E. Bobrow, S. Dubowsky and J. S. Gibson, "Time-optimal control of
//!   robotic manipulators along specified paths", International Journal of
//!   Robotics Research 4(3), 1985 (the phase-plane formulation).
//! * H. Pham and Q.-C. Pham, "A new approach to time-optimal path
//!   parameterization based on reachability analysis", IEEE Transactions on
//!   Robotics 34(3), 2018 (the backward and forward passes).

use nalgebra::Vector2;

use super::{DoubleLink, PendulumError};
use crate::course::spline::CubicSpline;
use crate::dmp::Rollout;

/// Relative width at which the bisection on `x` per stage stops: far below
/// the forward pass's [`ROUND_OFF`] slack.
const X_TOLERANCE: f64 = 1e-12;

/// Most bisection steps on `x` per stage: enough to shrink any bracket of
/// `f64` to [`X_TOLERANCE`] of its upper end.
const BISECTION_STEPS: usize = 120;

/// Relative slack of the forward pass on the backward pass's bounds: far
/// above `f64`'s round-off in the roots, far below any torque it changes.
const ROUND_OFF: f64 = 1e-9;

/// The coefficients of `u(s) = a s̈ + b ṡ² + c ṡ + g` at each sample of a path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathTorque {
    /// `M(q) q'` per sample, N m s².
    a: Vec<[f64; 2]>,
    /// `M(q) q'' + C(q, q') q'` per sample, N m s².
    b: Vec<[f64; 2]>,
    /// `F q'` per sample, N m s.
    c: Vec<[f64; 2]>,
    /// `G(q)` per sample, N m.
    g: Vec<[f64; 2]>,
    /// The path parameter's step `Δs`, the rollout's `Δt`, s.
    ds: f64,
}

/// A path through the positions of a `τ = 1` rollout: per joint the C²
/// cubic spline through `(s_k, q_k)` with `s_k = kΔt`, so that the
/// positions, slopes `q'` and curvatures `q''` any timing plays are those of
/// one curve (the rollout's own `q̇` and `q̈` agree with its positions only
/// to first order in `Δt`).
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    joints: [CubicSpline; 2],
    /// The DMP phase at each sample.
    z: Vec<f64>,
    /// `Δs`, the rollout's `Δt`, s.
    ds: f64,
}

impl Path {
    /// The path of `rollout`'s positions.
    pub fn of(rollout: &Rollout) -> Result<Self, PendulumError> {
        let s: Vec<f64> = (0..rollout.t.len())
            .map(|k| k as f64 * rollout.dt)
            .collect();
        let spline = |j: usize| {
            CubicSpline::not_a_knot(&s, &rollout.q[j])
                .map_err(|_| PendulumError::NonFinite("the path"))
        };
        Ok(Self {
            joints: [spline(0)?, spline(1)?],
            z: rollout.z.clone(),
            ds: rollout.dt,
        })
    }

    /// Samples of the path.
    pub fn len(&self) -> usize {
        self.z.len()
    }

    /// Whether the path has no samples.
    pub fn is_empty(&self) -> bool {
        self.z.is_empty()
    }

    /// `Δs`, s.
    pub fn ds(&self) -> f64 {
        self.ds
    }

    /// The path's end, `S = (n − 1) Δs`, s.
    pub fn end(&self) -> f64 {
        (self.len() - 1) as f64 * self.ds
    }

    /// `q`, `q'` and `q''` at `s` (clamped to `[0, S]`).
    pub fn at(&self, s: f64) -> [Vector2<f64>; 3] {
        let s = s.clamp(0.0, self.end());
        std::array::from_fn(|order| {
            Vector2::from_fn(|j, _| {
                self.joints[j]
                    .derivative(s, order as u32)
                    .expect("s is clamped to the path")
            })
        })
    }

    /// The DMP phase at `s`, linearly interpolated.
    fn phase(&self, s: f64) -> f64 {
        let u = (s / self.ds).clamp(0.0, (self.len() - 1) as f64);
        let k = (u.floor() as usize).min(self.len() - 2);
        self.z[k] + (u - k as f64) * (self.z[k + 1] - self.z[k])
    }
}

impl PathTorque {
    /// The coefficients along `path` on `arm`, at its samples.
    pub fn of(arm: &DoubleLink, path: &Path) -> Self {
        let n = path.len();
        let pair = |v: Vector2<f64>| [v[0], v[1]];
        let mut out = Self {
            a: Vec::with_capacity(n),
            b: Vec::with_capacity(n),
            c: Vec::with_capacity(n),
            g: Vec::with_capacity(n),
            ds: path.ds,
        };
        for k in 0..n {
            let [q, dq, ddq] = path.at(k as f64 * path.ds);
            let m = arm.mass_matrix(&q);
            out.a.push(pair(m * dq));
            out.b
                .push(pair(m * ddq + arm.coriolis_matrix(&q, &dq) * dq));
            out.c.push(pair(-arm.friction_torque(&dq)));
            out.g.push(pair(arm.gravity_torque(&q)));
        }
        out
    }

    /// Samples of the path.
    pub fn len(&self) -> usize {
        self.a.len()
    }

    /// Whether the path has no samples.
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }

    /// `u_j` at sample `i` for `ṡ² = x` and `s̈ = acc`, N m.
    pub fn torque(&self, i: usize, x: f64, acc: f64) -> [f64; 2] {
        let v = x.sqrt();
        std::array::from_fn(|j| {
            self.a[i][j] * acc + self.b[i][j] * x + self.c[i][j] * v + self.g[i][j]
        })
    }

    /// The speeds `ṡ_{i+1} = u ≥ 0`, at most `top`, that stage `i` can
    /// reach from `ṡ_i² = x` within each end's `limit` (per sample), with
    /// `s̈ = (u² − x) / 2Δs` constant over it.
    ///
    /// Both ends' torques are quadratics in `u`: at `s_i`,
    /// `(a_i / 2Δs) u² + (b_i x + c_i √x + g_i − a_i x / 2Δs)`, and at
    /// `s_{i+1}`, `(a_{i+1} / 2Δs + b_{i+1}) u² + c_{i+1} u + (g_{i+1} − a_{i+1} x / 2Δs)`,
    /// so the set is a union of intervals found in closed form.
    fn next_speeds(&self, i: usize, x: f64, top: f64, limit: &[[f64; 2]]) -> Intervals {
        let two_ds = 2.0 * self.ds;
        let v = x.sqrt();
        let mut set = Intervals::of(&[(0.0, top)]);
        #[allow(clippy::needless_range_loop)] // `j` indexes five per-joint arrays
        for j in 0..2 {
            let (a0, a1) = (self.a[i][j], self.a[i + 1][j]);
            let here = [
                a0 / two_ds,
                0.0,
                self.b[i][j] * x + self.c[i][j] * v + self.g[i][j] - a0 * x / two_ds,
            ];
            let there = [
                a1 / two_ds + self.b[i + 1][j],
                self.c[i + 1][j],
                self.g[i + 1][j] - a1 * x / two_ds,
            ];
            for (p, at) in [(here, i), (there, i + 1)] {
                set = set.within(&p, limit[at][j]);
                if set.is_empty() {
                    return set;
                }
            }
        }
        set
    }
}

/// Most intervals a set of [`PathTorque::next_speeds`] holds: each of its
/// four constraints `|p(u)| ≤ L` (a band between two level sets of a
/// quadratic) is at most two intervals, and each intersection adds at most
/// one piece to the set, so five at most.
const MAX_PIECES: usize = 5;

/// A finite union of closed intervals, in increasing order, without
/// allocating (the backward pass builds millions of them).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Intervals {
    pieces: [(f64, f64); MAX_PIECES],
    len: usize,
}

impl Intervals {
    fn of(pieces: &[(f64, f64)]) -> Self {
        let mut out = Self {
            pieces: [(0.0, 0.0); MAX_PIECES],
            len: pieces.len(),
        };
        out.pieces[..pieces.len()].copy_from_slice(pieces);
        out
    }

    fn as_slice(&self) -> &[(f64, f64)] {
        &self.pieces[..self.len]
    }

    fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The largest point of the set.
    fn max(&self) -> Option<f64> {
        self.as_slice().last().map(|r| r.1)
    }

    /// The points `u` of the set with `|p0 u² + p1 u + p2| ≤ limit`.
    fn within(&self, p: &[f64; 3], limit: f64) -> Self {
        let below = at_most(p[0], p[1], p[2] - limit);
        let above = at_most(-p[0], -p[1], -p[2] - limit);
        self.meet(&below).meet(&above)
    }

    /// The intersection, in increasing order (both operands are).
    fn meet(&self, other: &Self) -> Self {
        let mut out = Self::of(&[]);
        for &(a, b) in self.as_slice() {
            for &(c, d) in other.as_slice() {
                let (lo, hi) = (a.max(c), b.min(d));
                if lo <= hi && out.len < MAX_PIECES {
                    out.pieces[out.len] = (lo, hi);
                    out.len += 1;
                }
            }
        }
        out
    }
}

/// `{u : α u² + β u + γ ≤ 0}` as intervals (unbounded ends are infinite).
/// The roots are computed without cancellation: `q = −(β + sign(β) √D) / 2`,
/// then `u = q / α` and `u = γ / q`.
fn at_most(alpha: f64, beta: f64, gamma: f64) -> Intervals {
    let all = Intervals::of(&[(f64::NEG_INFINITY, f64::INFINITY)]);
    let none = Intervals::of(&[]);
    if alpha == 0.0 {
        return match beta {
            0.0 if gamma <= 0.0 => all,
            0.0 => none,
            b if b > 0.0 => Intervals::of(&[(f64::NEG_INFINITY, -gamma / b)]),
            b => Intervals::of(&[(-gamma / b, f64::INFINITY)]),
        };
    }
    let disc = beta * beta - 4.0 * alpha * gamma;
    if disc < 0.0 {
        return if alpha > 0.0 { none } else { all };
    }
    let sign = if beta < 0.0 { -1.0 } else { 1.0 };
    let q = -0.5 * (beta + sign * disc.sqrt());
    let (r1, r2) = if q == 0.0 {
        (0.0, 0.0)
    } else {
        (q / alpha, gamma / q)
    };
    let (lo, hi) = (r1.min(r2), r1.max(r2));
    if alpha > 0.0 {
        Intervals::of(&[(lo, hi)])
    } else {
        Intervals::of(&[(f64::NEG_INFINITY, lo), (hi, f64::INFINITY)])
    }
}

/// A timing of a path: the path speed at each sample and the constant path
/// acceleration over each stage.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// `ṡ_i`, the path speed at sample `i` (1 is the demonstration's speed).
    pub speed: Vec<f64>,
    /// `s̈_i` over stage `[s_i, s_{i+1}]`, 1/s.
    pub acceleration: Vec<f64>,
    /// `t_i`, when the timing reaches sample `i`, s.
    pub time: Vec<f64>,
    /// The path parameter's step, s.
    pub ds: f64,
}

/// The fastest timing of the path from rest to rest with `|u_j| ≤ limit[i][j]`
/// at every sample `i` and `ṡ ≤ max_speed`.
///
/// Errors: [`PendulumError::NoTiming`] with the path time of the first
/// sample where no admissible motion exists (gravity alone beyond the limit
/// there, or a controllable set that is not an interval).
pub fn time_optimal(
    path: &PathTorque,
    limit: &[[f64; 2]],
    max_speed: f64,
) -> Result<Timing, PendulumError> {
    crate::error::ParameterError::positive("max_speed", max_speed)?;
    let n = path.len();
    if n < 2 {
        return Err(crate::error::ShapeError {
            what: "path samples",
            expected: 2,
            found: n,
        }
        .into());
    }
    let stuck = |i: usize| PendulumError::NoTiming(i as f64 * path.ds);
    let cap = max_speed * max_speed;
    if limit.len() != n {
        return Err(crate::error::ShapeError {
            what: "torque limits along the path",
            expected: n,
            found: limit.len(),
        }
        .into());
    }
    if (0..2).any(|j| path.g[n - 1][j].abs() > limit[n - 1][j]) {
        return Err(stuck(n - 1));
    }
    let reaches =
        |i: usize, x: f64, next: f64| !path.next_speeds(i, x, next.sqrt(), limit).is_empty();
    // Backward: the largest controllable x at each sample; the path ends at rest.
    let mut reach = vec![0.0; n];
    for i in (0..n - 1).rev() {
        let next = reach[i + 1];
        reach[i] = if reaches(i, cap, next) {
            cap
        } else if !reaches(i, 0.0, next) {
            return Err(stuck(i));
        } else {
            let (mut lo, mut hi) = (0.0, cap);
            for _ in 0..BISECTION_STEPS {
                if hi - lo <= X_TOLERANCE * hi {
                    break;
                }
                let mid = 0.5 * (lo + hi);
                if reaches(i, mid, next) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
    }
    // Forward: from rest, the fastest step that stays controllable. A
    // point of `reach` lies on the boundary of its stage's set, which the
    // roots of the next stage locate only to round-off: the step may end
    // [`ROUND_OFF`] beyond it, and is then brought back to it.
    let mut x = vec![0.0; n];
    for i in 0..n - 1 {
        let u = path
            .next_speeds(i, x[i], reach[i + 1].sqrt() * (1.0 + ROUND_OFF), limit)
            .max()
            .ok_or_else(|| stuck(i))?;
        x[i + 1] = (u * u).min(reach[i + 1]);
    }
    let acceleration: Vec<f64> = x
        .windows(2)
        .map(|w| (w[1] - w[0]) / (2.0 * path.ds))
        .collect();
    let speed: Vec<f64> = x.iter().map(|v| v.sqrt()).collect();
    let mut time = vec![0.0; n];
    for i in 0..n - 1 {
        // Constant s̈ over the stage: Δt = 2 Δs / (ṡ_i + ṡ_{i+1}).
        let both = speed[i] + speed[i + 1];
        if both <= 0.0 {
            return Err(stuck(i));
        }
        time[i + 1] = time[i] + 2.0 * path.ds / both;
    }
    Ok(Timing {
        speed,
        acceleration,
        time,
        ds: path.ds,
    })
}

impl Timing {
    /// The time from the path's start to its end, s.
    pub fn duration(&self) -> f64 {
        *self.time.last().expect("a timing has samples")
    }

    /// `s`, `ṡ` and `s̈` at time `t` (the path's end, at rest, from the
    /// duration on); `stage` is a hint, the stage of an earlier `t`, and is
    /// advanced to `t`'s.
    pub fn position(&self, t: f64, stage: &mut usize) -> [f64; 3] {
        let n = self.time.len();
        let end = (n - 1) as f64 * self.ds;
        while *stage + 1 < n - 1 && self.time[*stage + 1] <= t {
            *stage += 1;
        }
        if t >= self.duration() {
            return [end, 0.0, 0.0];
        }
        let h = t - self.time[*stage];
        let acc = self.acceleration[*stage];
        let s = *stage as f64 * self.ds + self.speed[*stage] * h + 0.5 * acc * h * h;
        [s.min(end), (self.speed[*stage] + acc * h).max(0.0), acc]
    }

    /// The path played with this timing, sampled every `dt` from rest to
    /// rest and then held at its end for `hold` more samples: the positions
    /// `q(s(t))`, velocities `q' ṡ` and accelerations `q' s̈ + q'' ṡ²`, and
    /// the DMP phase at `s(t)`. `path` is the one the timing was computed for.
    pub fn reference(&self, path: &Path, dt: f64, hold: usize) -> Rollout {
        let samples = (self.duration() / dt).ceil() as usize + 1 + hold;
        let mut out = Rollout {
            dt,
            t: Vec::with_capacity(samples),
            z: Vec::with_capacity(samples),
            q: (0..2).map(|_| Vec::with_capacity(samples)).collect(),
            qd: (0..2).map(|_| Vec::with_capacity(samples)).collect(),
            qdd: (0..2).map(|_| Vec::with_capacity(samples)).collect(),
        };
        let mut stage = 0;
        for m in 0..samples {
            let t = m as f64 * dt;
            let [s, sd, sdd] = self.position(t, &mut stage);
            let [q, dq, ddq] = path.at(s);
            out.t.push(dt + t);
            out.z.push(path.phase(s));
            for j in 0..2 {
                out.q[j].push(q[j]);
                out.qd[j].push(dq[j] * sd);
                out.qdd[j].push(dq[j] * sdd + ddq[j] * sd * sd);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// A one-joint-like path: joint 1 moves with `q' = 1`, `q'' = 0`, no
    /// gravity, no friction, unit inertia; joint 2 does not move.
    fn straight(n: usize, ds: f64) -> PathTorque {
        PathTorque {
            a: vec![[1.0, 0.0]; n],
            b: vec![[0.0; 2]; n],
            c: vec![[0.0; 2]; n],
            g: vec![[0.0; 2]; n],
            ds,
        }
    }

    #[test]
    fn a_free_straight_path_is_bang_bang() {
        // u = s̈ with |u| ≤ 1 over a length L from rest to rest: accelerate
        // at 1 to the middle, brake at 1: T = 2 √L.
        let (n, ds) = (2001, 1e-3);
        let length = (n - 1) as f64 * ds;
        let timing = time_optimal(&straight(n, ds), &vec![[1.0; 2]; n], 100.0).unwrap();
        assert_abs_diff_eq!(timing.duration(), 2.0 * length.sqrt(), epsilon = 1e-9);
        // The peak speed is reached at the middle, √L.
        let peak = timing.speed.iter().copied().fold(0.0, f64::max);
        assert_abs_diff_eq!(peak, length.sqrt(), epsilon = 1e-9);
        assert_eq!(timing.speed[0], 0.0);
        assert_eq!(*timing.speed.last().unwrap(), 0.0);
    }

    #[test]
    fn the_speed_cap_makes_the_middle_uniform() {
        // With ṡ ≤ 0.5 the path accelerates for 0.5 s, cruises, and brakes:
        // T = L / 0.5 + 0.5.
        let (n, ds) = (2001, 1e-3);
        let length = (n - 1) as f64 * ds;
        let timing = time_optimal(&straight(n, ds), &vec![[1.0; 2]; n], 0.5).unwrap();
        assert_abs_diff_eq!(timing.duration(), length / 0.5 + 0.5, epsilon = 1e-9);
    }

    #[test]
    fn every_sample_keeps_the_limit_and_friction_slows_the_path() {
        // With friction c = 0.5 the cruise speed is set by c ṡ ≤ limit where
        // s̈ = 0; every torque at the samples stays within the limit.
        let (n, ds) = (501, 1e-3);
        let mut path = straight(n, ds);
        path.c = vec![[0.5, 0.0]; n];
        path.g = vec![[0.2, 0.0]; n];
        let limit = [1.0, 1.0];
        let timing = time_optimal(&path, &vec![limit; n], 100.0).unwrap();
        for i in 0..n - 1 {
            let x = timing.speed[i].powi(2);
            let u = path.torque(i, x, timing.acceleration[i]);
            assert!(u[0].abs() <= limit[0] * (1.0 + 1e-9), "stage {i}: {u:?}");
        }
        let free = time_optimal(&straight(n, ds), &vec![limit; n], 100.0).unwrap();
        assert!(timing.duration() > free.duration());
    }

    #[test]
    fn gravity_beyond_the_limit_has_no_timing() {
        let mut path = straight(11, 0.1);
        path.g[4] = [0.0, 1.5];
        let e = time_optimal(&path, &[[1.0; 2]; 11], 1.0).unwrap_err();
        assert_eq!(e, PendulumError::NoTiming(0.4));
    }

    #[test]
    fn the_reference_replays_the_path_with_the_timing() {
        // A path along q1 = s, played bang-bang with |s̈| ≤ 1: the reference
        // ends at the path's end, at rest, and its velocity is q' ṡ.
        let (n, dt) = (101, 0.01);
        let rollout = Rollout {
            dt,
            t: (0..n).map(|k| (k + 1) as f64 * dt).collect(),
            z: vec![1.0; n],
            q: vec![(0..n).map(|k| k as f64 * dt).collect(), vec![0.0; n]],
            qd: vec![vec![1.0; n], vec![0.0; n]],
            qdd: vec![vec![0.0; n], vec![0.0; n]],
        };
        let path = Path::of(&rollout).unwrap();
        let [q, dq, ddq] = path.at(0.37);
        assert_abs_diff_eq!(q[0], 0.37, epsilon = 1e-12);
        assert_abs_diff_eq!(dq[0], 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(ddq[0], 0.0, epsilon = 1e-9);
        let timing = time_optimal(&straight(n, dt), &vec![[1.0; 2]; n], 100.0).unwrap();
        let r = timing.reference(&path, 1e-3, 10);
        assert_abs_diff_eq!(*r.q[0].last().unwrap(), 1.0, epsilon = 1e-12);
        assert_eq!(*r.qd[0].last().unwrap(), 0.0);
        // At the middle (t = T/2 = 1 s) the speed peaks at 1 and s = 0.5.
        let mid = 1000;
        assert_abs_diff_eq!(r.q[0][mid], 0.5, epsilon = 1e-6);
        assert_abs_diff_eq!(r.qd[0][mid], 1.0, epsilon = 1e-3);
        assert_abs_diff_eq!(r.qdd[0][mid - 10], 1.0, epsilon = 1e-9);
    }
}
