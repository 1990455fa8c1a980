//! Demonstrations exactly as the course's `getImitationData` makes them.
//!
//! Problem 2.2 trains DMPs (c–e) on one demonstration and ProMPs (g–i) on 45.
//! The course generates both with NumPy and SciPy; this module reproduces the
//! time grids ([`crate::course::numpy`]), the not-a-knot cubic splines
//! ([`crate::course::spline`]) and the random draws bit for bit, so the
//! figures are the ones a grader expects.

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

use crate::course::numpy::{DT, RandomState, dmp_time_grid, promp_time_grid};
use crate::course::spline::CubicSpline;
use crate::stats::{max_abs, min_max};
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
/// `middle`, `end` (twice), evaluated on `time` (inside the knots).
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
    let q2 = spline_on(&[0.0, DT, t[n - 2], t[n - 1]], 0.0, &[], -0.8, &t);
    Demonstration::from_positions(DT, t, vec![q1, q2])
}

impl Demonstration {
    /// A demonstration from sampled positions, with the course's velocities
    /// and accelerations: `qd = diff(q) / dt`, `qdd = diff(qd) / dt`, each
    /// with its last value repeated.
    #[must_use]
    pub fn from_positions(dt: f64, t: Vec<f64>, q: Vec<Vec<f64>>) -> Demonstration {
        let qd: Vec<Vec<f64>> = q.iter().map(|v| forward_difference(v, dt)).collect();
        let qdd = qd.iter().map(|v| forward_difference(v, dt)).collect();
        Demonstration { dt, t, q, qd, qdd }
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

/// The numbers the book's chapter "How the demonstrations are made" states,
/// each used there as `{{res imitation.KEY}}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImitationSummary {
    /// Points of either grid (1499).
    pub grid_len: usize,
    /// `(3 - 2 dt) / dt` as NumPy computes it; its ceiling is the DMP grid's length.
    pub dmp_length_quotient: f64,
    /// First grid time, s.
    pub t_first: f64,
    /// Time at index 1150 (the ProMP via point), s.
    pub t_1150: f64,
    /// Spline knots per demonstration (505).
    pub n_knots: usize,
    /// Knots on the sine part (501).
    pub n_sine_knots: usize,
    /// Start of the sine part, s.
    pub sine_start: f64,
    /// End of the sine part, s.
    pub sine_end: f64,
    /// Smallest and largest position of joint 1 in the single demo (the
    /// spline overshoots in the long gaps), rad.
    pub single_q1_min: f64,
    /// See `single_q1_min`.
    pub single_q1_max: f64,
    /// Largest |qd| of joint 1 in the single demo, rad/s.
    pub single_qd1_max_abs: f64,
    /// Largest |qdd| of joint 1 in the single demo, rad/s².
    pub single_qdd1_max_abs: f64,
    /// Number of ProMP demonstrations (45).
    pub n_demos: usize,
    /// Seed of the legacy generator (10).
    pub seed: u32,
    /// The first two frequency normals and the first offset normal.
    pub z_freq_1: f64,
    /// See `z_freq_1`.
    pub z_freq_2: f64,
    /// The 46th normal of the stream: demo 1's offset normal.
    pub z_offset_1: f64,
    /// Demo 1's frequency, Hz, and offset, rad.
    pub freq_1: f64,
    /// See `freq_1`.
    pub offset_1: f64,
    /// Range of the 45 frequencies, Hz.
    pub freq_min: f64,
    /// See `freq_min`.
    pub freq_max: f64,
    /// Range of the 45 offsets, rad.
    pub offset_min: f64,
    /// See `offset_min`.
    pub offset_max: f64,
    /// Range of all ProMP demonstration positions, rad.
    pub promp_q_min: f64,
    /// See `promp_q_min`.
    pub promp_q_max: f64,
    /// Largest error on the grid of the spline through the course's knots
    /// when the values come from the cubic `0.5 - t + 0.25 t³`.
    pub cubic_reproduction_error: f64,
}

/// Computes every number of [`ImitationSummary`].
#[must_use]
pub fn summary() -> ImitationSummary {
    let single = single_demo();
    let (set, draws) = multi_demos_with_draws();
    let t = &single.t;
    let x = knots(t);
    let (single_q1_min, single_q1_max) = min_max(single.q[0].iter().copied());
    let (freq_min, freq_max) = min_max(draws.iter().map(|d| d.freq));
    let (offset_min, offset_max) = min_max(draws.iter().map(|d| d.offset));
    let (promp_q_min, promp_q_max) = min_max(set.q.iter().flatten().copied());
    let cubic = |t: f64| 0.5 - t + 0.25 * t * t * t;
    let y: Vec<f64> = x.iter().map(|&v| cubic(v)).collect();
    let spline = CubicSpline::not_a_knot(&x, &y).expect("the course's knots are valid");
    let cubic_reproduction_error = t
        .iter()
        .map(|&v| (spline.eval(v).expect("inside the knots") - cubic(v)).abs())
        .fold(0.0, f64::max);
    ImitationSummary {
        grid_len: t.len(),
        dmp_length_quotient: (3.0 - DT - DT) / DT,
        t_first: t[0],
        t_1150: t[1150],
        n_knots: x.len(),
        n_sine_knots: SINE_LAST - SINE_FIRST + 1,
        sine_start: t[SINE_FIRST],
        sine_end: t[SINE_LAST],
        single_q1_min,
        single_q1_max,
        single_qd1_max_abs: max_abs(&single.qd[0]),
        single_qdd1_max_abs: max_abs(&single.qdd[0]),
        n_demos: draws.len(),
        seed: SEED,
        z_freq_1: draws[0].z_freq,
        z_freq_2: draws[1].z_freq,
        z_offset_1: draws[0].z_offset,
        freq_1: draws[0].freq,
        offset_1: draws[0].offset,
        freq_min,
        freq_max,
        offset_min,
        offset_max,
        promp_q_min,
        promp_q_max,
        cubic_reproduction_error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn shapes_and_ends() {
        let d = single_demo();
        assert_eq!(d.t.len(), 1499);
        for v in d.q.iter().chain(&d.qd).chain(&d.qdd) {
            assert_eq!(v.len(), 1499);
        }
        assert_eq!(d.q[0][0], -PI);
        assert_abs_diff_eq!(d.q[0][1498], 0.3, epsilon = 1e-15);
        assert_abs_diff_eq!(d.q[1][1498], -0.8, epsilon = 1e-15);
        let set = multi_demos();
        assert_eq!(set.q.len(), N_DEMOS);
        assert!(set.q.iter().all(|q| q.len() == 1499));
        assert_eq!(set.t, d.t);
    }

    #[test]
    fn draws_follow_the_stream_order() {
        let draws = demo_draws();
        let mut rs = RandomState::new(SEED);
        let stream: Vec<f64> = (0..2 * N_DEMOS).map(|_| rs.standard_normal()).collect();
        for (i, d) in draws.iter().enumerate() {
            assert_eq!(d.z_freq, stream[i]);
            assert_eq!(d.z_offset, stream[N_DEMOS + i]);
        }
    }

    #[test]
    fn report_numbers() {
        let r = summary();
        assert_eq!((r.grid_len, r.n_knots, r.n_sine_knots), (1499, 505, 501));
        assert_eq!(r.t_1150, 2.302);
        assert_eq!((r.sine_start, r.sine_end), (1.002, 2.002));
        assert!(r.cubic_reproduction_error < 1e-12);
        assert!(r.single_q1_min < -PI && r.single_q1_max > 1.0);
        assert!(r.freq_min > 1.8 && r.freq_max < 2.2);
    }
}
