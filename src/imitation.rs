//! Demonstrations exactly as the course's `getImitationData` makes them.
//!
//! Problem 2.2 trains DMPs (c–e) on one demonstration and ProMPs (g–i) on 45.
//! The course generates both with NumPy and SciPy; this module reproduces the
//! time grids, the not-a-knot cubic splines and the random draws bit for bit
//! (see `COURSE_SEMANTICS.md`), so the figures are the ones a grader expects.

/// One demonstration of a two-joint movement, sampled on a uniform grid.
///
/// `q[j][k]` is joint `j` at time `t[k]`; `qd` and `qdd` are the course's
/// forward differences (last value repeated).
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// Time step in seconds.
    pub dt: f64,
    /// Time of every sample, s.
    pub t: Vec<f64>,
    /// Positions per joint, rad.
    pub q: Vec<Vec<f64>>,
    /// Velocities per joint, rad/s.
    pub qd: Vec<Vec<f64>>,
    /// Accelerations per joint, rad/s².
    pub qdd: Vec<Vec<f64>>,
}

/// Several one-joint demonstrations on one shared uniform grid (the ProMP part).
///
/// `q[i][k]` is demonstration `i` at time `t[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoSet {
    /// Time step in seconds.
    pub dt: f64,
    /// Time of every sample, s.
    pub t: Vec<f64>,
    /// Positions, one vector per demonstration.
    pub q: Vec<Vec<f64>>,
}

use crate::numpy::{DT, RandomState, dmp_time_grid, promp_time_grid};
use crate::spline::CubicSpline;
use serde::Serialize;
use std::f64::consts::PI;

/// Number of demonstrations of the ProMP part.
pub const N_DEMOS: usize = 45;
/// Seed the course passes to `numpy.random.seed`.
pub const SEED: u32 = 10;
/// First and last grid index of the sine part of every demonstration.
const SINE_FIRST: usize = 500;
const SINE_LAST: usize = 1000;

/// The random numbers behind one ProMP demonstration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DemoDraw {
    /// Standard normal of the frequency (from the first `randn(45, 1)`).
    pub z_freq: f64,
    /// Standard normal of the offset (the demo's own `randn(1)`).
    pub z_offset: f64,
    /// Frequency `2 + 0.05 * z_freq`, Hz.
    pub freq: f64,
    /// Offset `1 + 0.35 * z_offset`, rad.
    pub offset: f64,
}

/// The 505 spline knots the course uses on grid `time`:
/// `[0, dt] ++ time[500..=1000] ++ [time[-2], time[-1]]`.
fn knots(time: &[f64]) -> Vec<f64> {
    let n = time.len();
    let mut x = vec![0.0, DT];
    x.extend_from_slice(&time[SINE_FIRST..=SINE_LAST]);
    x.extend_from_slice(&[time[n - 2], time[n - 1]]);
    x
}

/// The not-a-knot cubic through `x` with values `start` (twice),
/// `middle`, `end` (twice), evaluated on `time`.
fn spline_on(x: &[f64], start: f64, middle: &[f64], end: f64, time: &[f64]) -> Vec<f64> {
    let mut y = vec![start, start];
    y.extend_from_slice(middle);
    y.extend_from_slice(&[end, end]);
    CubicSpline::not_a_knot(x, &y)
        .and_then(|s| s.eval_many(time))
        .expect("the course's knots are strictly increasing and cover the grid")
}

/// `sin(2*pi*f*t)` on the sine part of the grid, rounded as the course
/// computes it: `f * t` first, then times `2*pi` (`np.sin(2*pi*aux)` with
/// `aux = f*time`). Multiplying left to right instead moves the ProMP demos
/// by up to 4e-13 from the course's. For the single demo (f = 2) both
/// orders give the same bits, as scaling by 2 is exact.
fn sine_part(time: &[f64], freq: f64) -> Vec<f64> {
    time[SINE_FIRST..=SINE_LAST]
        .iter()
        .map(|&t| (2.0 * PI * (freq * t)).sin())
        .collect()
}

/// `np.diff(v) / dt` with the last value repeated (the course's velocities).
fn forward_difference(v: &[f64], dt: f64) -> Vec<f64> {
    let mut d: Vec<f64> = v.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
    if let Some(&last) = d.last() {
        d.push(last);
    }
    d
}

/// The single demonstration of the DMP part, on the DMP grid.
///
/// Joint 1 rests at `-pi`, follows `sin(2*pi*2*t)` from 1.002 s to 2.002 s
/// and ends at 0.3; joint 2 is the single cubic from 0 to -0.8. Both are
/// not-a-knot splines; `qd` and `qdd` are forward differences.
#[must_use]
pub fn single_demo() -> Demonstration {
    let t = dmp_time_grid();
    let x = knots(&t);
    let n = t.len();
    let q1 = spline_on(&x, -PI, &sine_part(&t, 2.0), 0.3, &t);
    let q2 = CubicSpline::not_a_knot(&[0.0, DT, t[n - 2], t[n - 1]], &[0.0, 0.0, -0.8, -0.8])
        .and_then(|s| s.eval_many(&t))
        .expect("four increasing knots covering the grid");
    let q = vec![q1, q2];
    let qd: Vec<Vec<f64>> = q.iter().map(|v| forward_difference(v, DT)).collect();
    let qdd = qd.iter().map(|v| forward_difference(v, DT)).collect();
    Demonstration {
        dt: DT,
        t,
        q,
        qd,
        qdd,
    }
}

/// The 45 demonstrations of the ProMP part (positions only).
#[must_use]
pub fn multi_demos() -> DemoSet {
    multi_demos_with_draws().0
}

/// The course's random draws after `seed(10)`: all 45 frequency normals
/// first (`randn(45, 1)`), then one offset normal per demonstration inside
/// the loop. One stream of 90 values from the legacy generator.
#[must_use]
pub fn demo_draws() -> Vec<DemoDraw> {
    let mut rs = RandomState::new(SEED);
    let z_freq: Vec<f64> = (0..N_DEMOS).map(|_| rs.standard_normal()).collect();
    z_freq
        .into_iter()
        .map(|z_freq| {
            let z_offset = rs.standard_normal();
            DemoDraw {
                z_freq,
                z_offset,
                freq: 2.0 + 0.05 * z_freq,
                offset: 1.0 + 0.35 * z_offset,
            }
        })
        .collect()
}

/// The ProMP demonstrations together with the draws that made them:
/// demo i is `offset_i + spline_i(t)`, the spline through the same knots as
/// the single demonstration with `sin(2*pi*freq_i*t)` in the middle.
#[must_use]
pub fn multi_demos_with_draws() -> (DemoSet, Vec<DemoDraw>) {
    let t = promp_time_grid();
    let x = knots(&t);
    let draws = demo_draws();
    let q = draws
        .iter()
        .map(|d| {
            spline_on(&x, -PI, &sine_part(&t, d.freq), 0.3, &t)
                .into_iter()
                .map(|v| d.offset + v)
                .collect()
        })
        .collect();
    (DemoSet { dt: DT, t, q }, draws)
}
