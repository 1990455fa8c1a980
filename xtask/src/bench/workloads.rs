//! The sweeps: each computation of the appendix at growing sizes. Least
//! squares (Problem 2.1 d) runs on synthetic Spinbot samples streamed to the
//! solver of [`rlbook::linalg::streaming`] and collected into Φ for the batch
//! SVD; DMP training (2.2 c) runs on a smooth two-joint demonstration with a
//! growing number of basis functions or time steps; the ProMP is fitted to and
//! conditioned on (2.2 g, i) a growing number of sine demonstrations; and the
//! whole report runs on simulated Spinbot logs of growing length, from a copy
//! of the book.

use super::catalogue::{
    DMP_BASIS_STEPS, DMP_TRAIN_BASIS, DMP_TRAIN_STEPS, LS_BATCH, LS_STREAMING, PROMP_BASIS,
    PROMP_CONDITION, PROMP_FIT, REPORT, SPINBOT_JOINTS,
};
use super::file::StageTime;
use super::harness::Bench;
use anyhow::{Context, Result, ensure};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rlbook::course::imitation::{DemoSet, Demonstration};
use rlbook::course::numpy::{RandomState, promp_time_grid};
use rlbook::dmp::{Dmp, DmpConfig};
use rlbook::linalg::streaming::StreamingLeastSquares;
use rlbook::promp::results::{VIA_INDEX, VIA_POSITION, VIA_VARIANCE};
use rlbook::promp::{At, ProMp, ProMpBasis};
use rlbook::spinbot::data::SpinbotParameters;
use rlbook::spinbot::learning::{PARAMETERS, features_transposed, least_squares, theta_of};
use rlbook::stats::median;
use std::path::Path;
use std::time::Duration;

/// Spinbot-like constants the synthetic torques are computed with.
const SYNTHETIC_SPINBOT: SpinbotParameters = SpinbotParameters {
    m1: 2.0,
    m2: 0.75,
    g: 9.81,
};

/// Standard deviation of the noise on the synthetic torques, N or N m.
const SYNTHETIC_NOISE: f64 = 0.01;

/// Largest error of a fitted θ̂, relative to the largest entry of the true θ,
/// for the fit to count as right.
const THETA_TOLERANCE: f64 = 0.05;

/// Synthetic Spinbot samples: random states and the torques of the known
/// inverse dynamics, `u = φᵀ θ + noise` (no simulator: only the features'
/// cost matters here, not realistic trajectories). `q3` stays near 0.5 m so
/// every parameter is excited.
struct SpinbotStream {
    rng: RandomState,
    theta: Vector3<f64>,
    left: usize,
}

impl SpinbotStream {
    fn new(samples: usize) -> Self {
        Self {
            rng: RandomState::new(6),
            theta: theta_of(&SYNTHETIC_SPINBOT),
            left: samples,
        }
    }
}

impl Iterator for SpinbotStream {
    /// `(φᵀ, u)`: the 3 × 3 feature rows of one sample and its 3 torques.
    type Item = (Matrix3<f64>, Vector3<f64>);

    fn next(&mut self) -> Option<Self::Item> {
        self.left = self.left.checked_sub(1)?;
        let mut z = || self.rng.standard_normal();
        let q = [0.1 * z(), z(), 0.5 + 0.1 * z()];
        let qd = [z(), z(), z()];
        let qdd = [z(), z(), z()];
        let phi_t = features_transposed(q, qd, qdd);
        let noise = Vector3::new(z(), z(), z()) * SYNTHETIC_NOISE;
        Some((phi_t, phi_t * self.theta + noise))
    }
}

/// θ̂ must be close to the θ the data were made with, else the bench timed nonsense.
fn check_theta(theta: &DVector<f64>, what: &str) -> Result<()> {
    let truth = theta_of(&SYNTHETIC_SPINBOT);
    let error = (theta - DVector::from_column_slice(truth.as_slice())).amax();
    ensure!(
        error < THETA_TOLERANCE * truth.amax(),
        "{what}: θ̂ = {theta:?} is far from the synthetic θ = {truth:?}"
    );
    Ok(())
}

/// Both least-squares solvers at 10² … 10⁶ samples.
pub(super) fn least_squares_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&[LS_BATCH, LS_STREAMING], share)?;
    for n in [100, 1_000, 10_000, 100_000, 1_000_000] {
        if !bench.fits(&mut sweep, n) {
            continue;
        }
        let samples = n as usize;
        bench.measure(&mut sweep, LS_STREAMING, n, || {
            let rows = SpinbotStream::new(samples).flat_map(|(phi_t, u)| {
                (0..SPINBOT_JOINTS)
                    .map(move |j| ([phi_t[(j, 0)], phi_t[(j, 1)], phi_t[(j, 2)]], u[j]))
            });
            let fit = StreamingLeastSquares::fit(PARAMETERS, rows)?;
            check_theta(&fit.theta, "streaming least squares")
        })?;
        bench.measure(&mut sweep, LS_BATCH, n, || {
            // The same stream, collected into Φ (3n × p) and U first.
            let rows = SPINBOT_JOINTS * samples;
            let mut phi = DMatrix::zeros(rows, PARAMETERS);
            let mut u = DVector::zeros(rows);
            for (k, (phi_t, uk)) in SpinbotStream::new(samples).enumerate() {
                for j in 0..SPINBOT_JOINTS {
                    phi.row_mut(SPINBOT_JOINTS * k + j).copy_from(&phi_t.row(j));
                    u[SPINBOT_JOINTS * k + j] = uk[j];
                }
            }
            let fit = least_squares(&phi, &u)?;
            check_theta(&fit.theta, "batch least squares")
        })?;
    }
    Ok(())
}

/// Duration of the synthetic DMP demonstration, s.
const DEMO_SECONDS: f64 = 3.0;

/// A smooth two-joint demonstration over [`DEMO_SECONDS`] sampled at
/// `steps` points, with the course's forward differences for velocity and
/// acceleration.
fn smooth_demo(steps: usize) -> Demonstration {
    let dt = DEMO_SECONDS / steps as f64;
    let t: Vec<f64> = (0..steps).map(|k| dt + k as f64 * dt).collect();
    // Smoothstep from 0 to 1 over the demonstration.
    let ramp = |s: f64| {
        let x = (s / DEMO_SECONDS).clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    };
    let q1: Vec<f64> = t
        .iter()
        .map(|&s| -std::f64::consts::PI + 3.44 * ramp(s) + 0.5 * (4.0 * s).sin())
        .collect();
    let q2: Vec<f64> = t.iter().map(|&s| -0.8 * ramp(s)).collect();
    Demonstration::from_positions(dt, t, vec![q1, q2])
}

/// DMP training with 10 … 1000 basis functions on [`DMP_BASIS_STEPS`] steps.
pub(super) fn dmp_basis_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&[DMP_TRAIN_BASIS], share)?;
    let demo = smooth_demo(DMP_BASIS_STEPS);
    for n in [10, 20, 50, 100, 200, 500, 1000] {
        if !bench.fits(&mut sweep, n) {
            continue;
        }
        let config = DmpConfig {
            n_basis: n as usize,
            ..DmpConfig::HOMEWORK
        };
        bench.measure(&mut sweep, DMP_TRAIN_BASIS, n, || {
            Ok(Dmp::imitate(&demo, &config)?)
        })?;
    }
    Ok(())
}

/// DMP training of the homework's configuration on 10³ … 10⁶ steps.
pub(super) fn dmp_steps_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&[DMP_TRAIN_STEPS], share)?;
    for steps in [1_000, 3_162, 10_000, 31_623, 100_000, 316_228, 1_000_000] {
        if !bench.fits(&mut sweep, steps) {
            continue;
        }
        // Made before the measurement: the baseline includes the demonstration.
        let demo = smooth_demo(steps as usize);
        bench.measure(&mut sweep, DMP_TRAIN_STEPS, steps, || {
            Ok(Dmp::imitate(&demo, &DmpConfig::HOMEWORK)?)
        })?;
    }
    Ok(())
}

/// `m` one-joint demonstrations on the ProMP grid, `o_i + sin(2π f_i t)`
/// with the course's spread of frequencies and offsets (no spline ends:
/// the fit's cost does not depend on the shape).
fn sine_demos(m: usize) -> DemoSet {
    let t = promp_time_grid();
    let mut rng = RandomState::new(10);
    let q = (0..m)
        .map(|_| {
            let f = 2.0 + 0.05 * rng.standard_normal();
            let o = 1.0 + 0.35 * rng.standard_normal();
            t.iter()
                .map(|&s| o + (2.0 * std::f64::consts::PI * f * s).sin())
                .collect()
        })
        .collect();
    DemoSet {
        dt: rlbook::course::numpy::DT,
        t,
        q,
    }
}

/// Fitting a ProMP to 10 … 10⁴ demonstrations, and conditioning it on the
/// homework's via point.
pub(super) fn promp_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&[PROMP_FIT, PROMP_CONDITION], share)?;
    let basis = ProMpBasis::homework(&promp_time_grid(), PROMP_BASIS)?;
    for m in [10, 32, 100, 316, 1_000, 3_162, 10_000] {
        if !bench.fits(&mut sweep, m) {
            continue;
        }
        let demos = sine_demos(m as usize);
        bench.measure(&mut sweep, PROMP_FIT, m, || {
            Ok(ProMp::imitate(basis.clone(), &demos)?)
        })?;
        let promp = ProMp::imitate(basis.clone(), &demos)?;
        bench.measure(&mut sweep, PROMP_CONDITION, m, || {
            Ok(promp.condition_position(At::Index(VIA_INDEX), VIA_POSITION, VIA_VARIANCE)?)
        })?;
    }
    Ok(())
}

/// Samples of the simulated logs the whole report runs on.
pub(super) const REPORT_SIZES: [u64; 5] = [100, 1_000, 10_000, 100_000, 1_000_000];

/// Where the whole-report sweep keeps its data files and its copy of the book.
const REPORT_BENCH_DIR: &str = "target/bench-report";

/// Entries of `book/` the copy leaves out: the outputs of earlier builds.
/// The whole report (`cargo xtask report`, book included) on simulated
/// Spinbot logs of growing length: the simulator's default experiment run
/// for `n` samples. The book is built from a copy of `book/` beside a link
/// to `src/` (the chapters include library code by relative path), so the
/// real book is never touched.
pub(super) fn report_sweep(bench: &mut Bench, share: f64) -> Result<()> {
    let mut sweep = bench.sweep(&[REPORT], share)?;
    let root = Path::new(REPORT_BENCH_DIR);
    let book = root.join("book");
    if book.exists() {
        std::fs::remove_dir_all(&book).with_context(|| format!("removing {}", book.display()))?;
    }
    crate::book::publish::copy_sources(Path::new("book"), &book)?;
    let src_link = root.join("src");
    if !src_link.exists() {
        std::os::unix::fs::symlink(std::fs::canonicalize("src")?, &src_link)
            .with_context(|| format!("linking {}", src_link.display()))?;
    }
    for n in REPORT_SIZES {
        if !bench.fits(&mut sweep, n) {
            continue;
        }
        let config = rlbook::spinbot::sim::SimConfig {
            samples: n as usize,
            ..Default::default()
        };
        let data = root.join(format!("spinbot-{n}.txt"));
        std::fs::write(&data, rlbook::spinbot::sim::simulate(&config)?)
            .with_context(|| format!("writing {}", data.display()))?;
        let options = crate::report::Options {
            spinbot_data: Some(data.clone()),
            book: Some(book.clone()),
            no_wait: true,
            // The bench times the computations, neither loading nor storing
            // their outputs.
            cache_off: true,
            ..Default::default()
        };
        let workspace = std::env::current_dir().context("the workspace directory")?;
        let mut calls = Vec::new();
        bench.measure(&mut sweep, REPORT, n, || {
            let (run, times) = crate::report::console::recording_timings(|| {
                crate::report::run(&workspace, &options)
            });
            calls.push(times);
            run
        })?;
        bench.report_stages.extend(stage_medians(n, &calls));
        // The log of 10⁶ samples is 300 MB: each goes once measured.
        std::fs::remove_file(&data).with_context(|| format!("removing {}", data.display()))?;
    }
    Ok(())
}

/// Per stage of the report, the median of its times over `calls` (each
/// call's timing lines), in the order the first call printed them.
fn stage_medians(size: u64, calls: &[Vec<(String, Duration)>]) -> Vec<StageTime> {
    let Some(first) = calls.first() else {
        return Vec::new();
    };
    first
        .iter()
        .map(|(stage, _)| {
            let mut times: Vec<f64> = calls
                .iter()
                .flat_map(|c| c.iter().filter(|(s, _)| s == stage))
                .map(|(_, t)| t.as_secs_f64())
                .collect();
            StageTime {
                stage: stage.clone(),
                size,
                seconds: median(&mut times),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_stage_s_time_is_its_median_over_the_calls() {
        let ms = Duration::from_millis;
        let calls = vec![
            vec![("data".to_string(), ms(30)), ("book".to_string(), ms(5))],
            vec![("book".to_string(), ms(7)), ("data".to_string(), ms(10))],
            vec![("data".to_string(), ms(20)), ("book".to_string(), ms(6))],
        ];
        let medians = stage_medians(100, &calls);
        let names: Vec<&str> = medians.iter().map(|m| m.stage.as_str()).collect();
        assert_eq!(names, ["data", "book"]);
        assert!((medians[0].seconds - 0.020).abs() < 1e-12);
        assert!((medians[1].seconds - 0.006).abs() < 1e-12);
        assert!(medians.iter().all(|m| m.size == 100));
        assert!(stage_medians(100, &[]).is_empty());
    }
}
