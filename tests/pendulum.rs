//! The simulated double-link pendulum and the DMPs driving it:
//! the integrator's order, the equilibrium, the controller and the limits.

use approx::{abs_diff_eq, assert_abs_diff_eq};
use nalgebra::Vector2;
use rlbook::course::imitation::single_demo;
use rlbook::dmp::{Dmp, DmpConfig, Rollout};
use rlbook::pendulum::{
    ControlSettings, DoubleLink, Gains, PendulumError, State, energy_drift, homework, track,
};

/// A gentle reference the motors can follow, starting at rest: `q1 = −π + 0.2 (1 − cos(πt))`,
/// `q2 = 0.3 (1 − cos(πt))`, with exact derivatives, on the DMP grid.
fn gentle_reference(n: usize) -> Rollout {
    let dt = 0.002;
    let t: Vec<f64> = (0..n).map(|k| dt + k as f64 * dt).collect();
    let w = std::f64::consts::PI;
    let map = |f: &dyn Fn(f64) -> f64| t.iter().map(|&s| f(s - dt)).collect::<Vec<_>>();
    Rollout {
        dt,
        z: vec![1.0; n],
        q: vec![
            map(&|s| -w + 0.2 * (1.0 - (w * s).cos())),
            map(&|s| 0.3 * (1.0 - (w * s).cos())),
        ],
        qd: vec![
            map(&|s| 0.2 * w * (w * s).sin()),
            map(&|s| 0.3 * w * (w * s).sin()),
        ],
        qdd: vec![
            map(&|s| 0.2 * w * w * (w * s).cos()),
            map(&|s| 0.3 * w * w * (w * s).cos()),
        ],
        t,
    }
}

fn worst_rmse(run: &rlbook::pendulum::Tracking) -> f64 {
    (0..2)
        .map(|j| {
            let n = run.t.len() as f64;
            let ss: f64 = run.q_ref[j]
                .iter()
                .zip(&run.q[j])
                .map(|(r, q)| (r - q) * (r - q))
                .sum();
            (ss / n).sqrt()
        })
        .fold(0.0, f64::max)
}

fn settings(omega: f64, limit_torque: bool) -> ControlSettings {
    ControlSettings {
        gains: Gains::critically_damped(omega),
        limit_torque,
        ..ControlSettings::REPORT
    }
}

#[test]
fn energy_drift_has_the_order_of_rk4() {
    let arm = DoubleLink::COURSE;
    let start = State::from_course([-2.0, 1.0, 1.2, -2.0]);
    let (h, duration) = (0.01, 2.0);
    let coarse = energy_drift(&arm, &start, h, duration).unwrap();
    let fine = energy_drift(&arm, &start, h / 2.0, duration).unwrap();
    let order = (coarse / fine).log2();
    assert!((3.5..4.7).contains(&order), "observed order {order}");
    // At the environment's step the drift is at rounding level.
    let sim = energy_drift(&arm, &start, DoubleLink::STEP, 0.5).unwrap();
    assert!(sim < 1e-9, "drift {sim:e}");
    // With friction the energy must fall: the check measures something real.
    let mut s = start;
    for _ in 0..2000 {
        s = arm.rk4_step(&s, &Vector2::zeros(), 1e-3).unwrap();
    }
    assert!(arm.energy(&s) < arm.energy(&start) - 1.0);
}

#[test]
fn hanging_is_a_stable_equilibrium() {
    let arm = DoubleLink::COURSE;
    let zero = Vector2::zeros();
    let rest = arm
        .simulate(&State::HANGING, &zero, DoubleLink::STEP, 10_000)
        .unwrap();
    assert_abs_diff_eq!(rest.q, State::HANGING.q, epsilon = 1e-12);
    assert_abs_diff_eq!(rest.qd, Vector2::zeros(), epsilon = 1e-12);
    // Upright is an equilibrium too, but a perturbed hanging arm returns
    // (friction), a perturbed upright one falls.
    let nudge = State::from_course([-std::f64::consts::PI + 0.1, 0.0, -0.1, 0.0]);
    let back = arm.simulate(&nudge, &zero, 1e-3, 10_000).unwrap();
    assert_abs_diff_eq!(back.q, State::HANGING.q, epsilon = 1e-3);
    let up = State::from_course([0.01, 0.0, 0.0, 0.0]);
    let fallen = arm.simulate(&up, &zero, 1e-3, 3_000).unwrap();
    assert!(fallen.q[0].abs() > 1.0);
}

#[test]
fn computed_torque_tracks_a_feasible_reference_and_gains_shrink_the_error() {
    let arm = DoubleLink::COURSE;
    let reference = gentle_reference(1000);
    let errors: Vec<f64> = [5.0, 20.0, 80.0]
        .iter()
        .map(|&w| {
            let run = track(&arm, &reference, &settings(w, true)).unwrap();
            // Within the motors' reach: the limit is never touched.
            assert!(run.tau_demanded.iter().flatten().all(|t| t.abs() < 20.0));
            worst_rmse(&run)
        })
        .collect();
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    eprintln!("gentle reference, RMSE at ω = 5, 20, 80: {errors:?}");
    assert!(errors[2] < 1e-4, "{errors:?}");
}

#[test]
fn dmp_tracking_error_shrinks_with_the_gains_when_torque_is_unlimited() {
    let arm = DoubleLink::COURSE;
    let dmp = Dmp::imitate(&single_demo(), &DmpConfig::HOMEWORK).unwrap();
    let reference = dmp.open_loop(1499).unwrap();
    let low = track(&arm, &reference, &settings(10.0, false)).unwrap();
    let high = track(&arm, &reference, &settings(40.0, false)).unwrap();
    assert!(worst_rmse(&high) < 0.7 * worst_rmse(&low));
}

#[test]
fn torque_limits_are_respected() {
    let arm = DoubleLink::COURSE;
    let dmp = Dmp::imitate(&single_demo(), &DmpConfig::HOMEWORK).unwrap();
    let reference = dmp.open_loop(1499).unwrap();
    let run = track(&arm, &reference, &ControlSettings::REPORT).unwrap();
    assert!(run.tau_applied.iter().flatten().all(|t| t.abs() <= 20.0));
    // The limit is active: the controller asks for more than the motors give.
    assert!(run.tau_demanded.iter().flatten().any(|t| t.abs() > 20.0));
    for j in 0..2 {
        for (d, a) in run.tau_demanded[j].iter().zip(&run.tau_applied[j]) {
            assert_eq!(*a, d.clamp(-20.0, 20.0));
        }
    }
}

#[test]
fn bad_input_is_an_error() {
    let arm = DoubleLink::COURSE;
    let mut one_joint = gentle_reference(10);
    one_joint.q.pop();
    assert!(matches!(
        track(&arm, &one_joint, &ControlSettings::REPORT),
        Err(PendulumError::DimensionMismatch { .. })
    ));
    let odd_step = ControlSettings {
        sim_step: 3e-4,
        ..ControlSettings::REPORT
    };
    assert!(matches!(
        track(&arm, &gentle_reference(10), &odd_step),
        Err(PendulumError::InvalidParameter { .. })
    ));
    let mut nan = gentle_reference(10);
    nan.qdd[1][4] = f64::NAN;
    assert!(track(&arm, &nan, &ControlSettings::REPORT).is_err());
}

#[test]
fn homework_report_is_consistent() {
    let r = homework(&single_demo()).unwrap();
    assert_eq!(r.variants.len(), 5);
    assert!(r.hanging_acceleration < 1e-12);
    assert!((3.5..4.7).contains(&r.energy.observed_order));
    assert!(r.energy.drift_at_sim_step < 1e-9);
    // The controller runs on the DMP's grid, and the report simulates one
    // step per control step.
    assert_eq!(r.control.control_dt, 0.002);
    assert_eq!(r.control.substeps, 1);
    // The report's step moves the arm by far less than anything shown.
    assert!(
        r.step_check.max_position_difference < 1e-5,
        "{:?}",
        r.step_check
    );
    assert!(r.energy.drift_at_report_step < 1e-6);
    assert_eq!(r.series.len(), 5);
    for (v, s) in r.variants.iter().zip(&r.series) {
        assert_eq!(v.name, s.name);
        assert_eq!(s.q.len(), 2);
        assert_eq!(s.q[0].len(), r.t.len());
        assert!(s.tau_applied.iter().flatten().all(|t| t.abs() <= 20.0));
        assert!(v.peak_applied_torque.iter().all(|&t| t <= 20.0));
        assert!(v.saturated_fraction_any >= v.saturated_fraction[0].max(v.saturated_fraction[1]));
        assert!(v.saturated_fraction_any <= 1.0);
        // The controller alone tracks; the limit is what breaks it.
        assert!(v.unlimited_rmse[0] < 0.02 && v.unlimited_rmse[1] < 0.02);
        if v.limit_hit {
            assert!(v.unlimited_peak_torque[0].max(v.unlimited_peak_torque[1]) > 20.0);
        }
    }
    // The slow variant needs less torque than the plain one, the fast one more.
    let peak = |i: usize| r.variants[i].unlimited_peak_torque[0];
    assert!(peak(3) < peak(0) && peak(0) < peak(4));
    let rows = &r.gain_study;
    assert!(
        rows.windows(2)
            .all(|w| w[1].rmse_unlimited[1] < w[0].rmse_unlimited[1])
    );
}

#[test]
fn slowed_variants_stay_within_the_limit_and_are_tracked() {
    let r = homework(&single_demo()).unwrap();
    assert_eq!(r.feasible.len(), r.variants.len());
    let limit = DoubleLink::COURSE.torque_limit;
    let plain = &r.feasible[0];
    for (f, v) in r.feasible.iter().zip(&r.variants) {
        assert_eq!(f.name, v.name);
        if !f.feasible {
            // Only gravity can make a path infeasible at every speed.
            assert!(f.gravity_peak_torque[0] > limit[0] * 0.95, "{f:?}");
            continue;
        }
        let tau = f.tau.unwrap();
        // Slower than the homework ran it, and within the limits by simulation.
        assert!(tau < v.tau, "{} at τ = {tau}", f.name);
        assert!(f.peak_torque[0] <= limit[0] && f.peak_torque[1] <= limit[1]);
        // The feed-forward profile predicts the simulated peak within 1 %.
        for ((p, s), l) in f.predicted_peak_torque.iter().zip(f.peak_torque).zip(limit) {
            assert!(
                abs_diff_eq!(*p, s, epsilon = 0.01 * l),
                "{}: {p} vs {s}",
                f.name
            );
        }
        // Gravity does not slow down: it stays below the peak.
        assert!(f.gravity_peak_torque[0] <= f.peak_torque[0]);
        assert!(f.rmse[0].max(f.rmse[1]) < 1e-3, "{f:?}");
        // Long enough to finish: the arm has settled at the goal before the end.
        assert!(f.settle_time.iter().all(|s| *s < f.horizon), "{f:?}");
        // Long enough to play the whole slowed movement.
        assert!(f.horizon >= r.n_samples as f64 * r.control.control_dt / tau);
    }
    // The τ variants replay the plain path: same feasible τ.
    for f in &r.feasible[3..] {
        assert_eq!(f.path_of, "plain");
        assert_eq!(f.tau, plain.tau);
    }
}

#[test]
fn the_budget_sums_to_the_limit_and_a_stronger_motor_needs_less_slowing() {
    let r = homework(&single_demo()).unwrap();
    for f in r.feasible.iter().filter(|f| f.feasible) {
        let l = f.limits.as_ref().expect("a feasible path has its study");
        let b = &l.budget;
        assert_abs_diff_eq!(b.gravity + b.friction + b.inertia, b.total, epsilon = 1e-9);
        // The bisection ends on the limit at the binding instant.
        assert_abs_diff_eq!(b.total.abs(), b.limit, epsilon = 1e-6 * b.limit);
        assert_eq!(b.friction_binds, b.friction.abs() >= b.inertia.abs());
        // Removing a part can only make the path faster.
        for without in [l.slowdown_without_friction, l.slowdown_without_inertia] {
            assert!(without.unwrap() <= l.slowdown * (1.0 + 1e-9), "{l:?}");
        }
        // A weaker motor needs more slowing, a stronger one less.
        let [weaker, stronger] = [l.changed_limits[0], l.changed_limits[1]];
        assert!(weaker.limit < b.limit && stronger.limit > b.limit);
        assert!(weaker.slowdown.is_none_or(|s| s > l.slowdown), "{l:?}");
        assert!(stronger.slowdown.unwrap() < l.slowdown, "{l:?}");
        // The curve falls with the limit wherever it is defined.
        let defined: Vec<f64> = l.curve.iter().filter_map(|p| p.slowdown).collect();
        assert!(defined.windows(2).all(|w| w[1] <= w[0]), "{defined:?}");
        // A margin for feedback exists exactly when gravity leaves it.
        assert_eq!(
            l.margin_possible,
            l.largest_margin_percent >= l.feedback_margin_percent
        );
    }
}

#[test]
fn the_time_optimal_timing_is_sooner_than_the_uniform_slowdown_within_the_limit() {
    let r = homework(&single_demo()).unwrap();
    let limit = DoubleLink::COURSE.torque_limit;
    assert_eq!(r.time_optimal.len(), r.variants.len());
    for (t, f) in r.time_optimal.iter().zip(&r.feasible) {
        assert_eq!((&t.name, &t.path_of), (&f.name, &f.path_of));
        assert_eq!(t.feasible, f.feasible, "{t:?}");
        if !t.feasible {
            continue;
        }
        assert!(t.horizon < f.horizon, "{} vs {}", t.horizon, f.horizon);
        assert_abs_diff_eq!(t.speedup, f.horizon / t.horizon, epsilon = 1e-12);
        // Within the limit by simulation (no clipping ever acts) and on the path.
        assert!(
            t.peak_torque[0] <= limit[0] && t.peak_torque[1] <= limit[1],
            "{t:?}"
        );
        assert!(t.rmse[0].max(t.rmse[1]) <= 0.05, "{t:?}");
        assert!(t.lowest_limit[0] > 0.0 && t.lowest_limit[0] <= limit[0]);
        // From rest to rest, never faster than the fastest τ searched (the
        // homework's fastest variant).
        assert_eq!((t.speed[0], *t.speed.last().unwrap()), (0.0, 0.0));
        let fastest = rlbook::dmp::TAU_VARIANTS[1];
        assert!(t.speed.iter().all(|s| (0.0..=fastest).contains(s)));
    }
    assert!(r.time_optimal_summary.all_feasible && r.time_optimal_summary.all_sooner);
}

#[test]
fn a_timed_path_passes_through_the_rollouts_positions() {
    use rlbook::pendulum::timing::{Path, PathTorque, time_optimal};
    let dmp = Dmp::imitate(&single_demo(), &DmpConfig::HOMEWORK).unwrap();
    let unit = dmp.open_loop(single_demo().t.len()).unwrap();
    let path = Path::of(&unit).unwrap();
    for k in (0..unit.t.len()).step_by(97) {
        let [q, _, _] = path.at(k as f64 * unit.dt);
        assert_abs_diff_eq!(q[0], unit.q[0][k], epsilon = 1e-12);
        assert_abs_diff_eq!(q[1], unit.q[1][k], epsilon = 1e-12);
    }
    // The fastest timing's torque at each sample stays within the limit.
    let arm = DoubleLink::COURSE;
    let torque = PathTorque::of(&arm, &path);
    let limits = vec![arm.torque_limit; path.len()];
    let timing = time_optimal(&torque, &limits, 1.0).unwrap();
    for i in 0..path.len() - 1 {
        let u = torque.torque(i, timing.speed[i].powi(2), timing.acceleration[i]);
        let next = torque.torque(i + 1, timing.speed[i + 1].powi(2), timing.acceleration[i]);
        for (j, l) in arm.torque_limit.iter().enumerate() {
            assert!(u[j].abs() <= l * (1.0 + 1e-9) && next[j].abs() <= l * (1.0 + 1e-9));
        }
    }
    // Played at the demonstration's speed cap it cannot beat the demonstration.
    assert!(timing.duration() >= path.end());
}
