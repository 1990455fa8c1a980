//! Problem 2.2 c–e against the course's reference outputs (checked in
//! under `tests/fixtures/`) and the DMP's defining properties.

mod common;

use approx::{abs_diff_eq, assert_abs_diff_eq, relative_eq};
use common::{assert_close, column, fixture};
use std::f64::consts::PI;

use rlbook::course::imitation::{Demonstration, single_demo};
use rlbook::dmp::{COURSE_START, Dmp, DmpBasis, DmpConfig, homework, phase};

const DT: f64 = 0.002;

/// The single demonstration as the course's generator wrote it,
/// `imitation_single_dmp_grid.txt` (t, q1, q2, qd1, qd2, qdd1, qdd2).
fn reference_demo() -> Demonstration {
    let rows = fixture("imitation_single_dmp_grid.txt");
    let col = |i: usize| column(&rows, i);
    Demonstration {
        dt: DT,
        t: col(0),
        q: vec![col(1), col(2)],
        qd: vec![col(3), col(4)],
        qdd: vec![col(5), col(6)],
    }
}

/// The single demonstration, generated as the course does.
fn demo() -> Demonstration {
    single_demo()
}

fn trained(demo: &Demonstration) -> Dmp {
    Dmp::imitate(demo, &DmpConfig::HOMEWORK).expect("the demonstration trains")
}

#[test]
fn basis_matches_the_course_reference() {
    let rows = fixture("dmp_basis_psi_n50.txt");
    assert_eq!(rows.len(), 1499);
    let ts = 1499.0 * DT - DT;
    let alpha_z = 3.0 / ts;
    let z = phase(alpha_z, 1.0, DT, rows.len());
    let basis = DmpBasis::new(50, alpha_z, ts).unwrap();
    let psi = basis.psi_matrix(&z);
    assert!(rows.iter().all(|row| row.len() == 52));
    assert_close("phase", &column(&rows, 1), &z, 1e-12);
    for i in 0..50 {
        let ours: Vec<f64> = psi.column(i).iter().copied().collect();
        assert_close(
            &format!("psi_{}", i + 1),
            &column(&rows, 2 + i),
            &ours,
            1e-12,
        );
    }
}

/// Training on the generated demonstration and on the course's file gives
/// the same DMP and the same report.
#[test]
fn generated_and_reference_demonstrations_give_the_same_dmp() {
    let file = reference_demo();
    let ours = single_demo();
    let (a, b) = (trained(&ours), trained(&file));
    assert_eq!(a.goal(), b.goal());
    // Weights reach 1e3; the inputs differ by rounding in their 17th digit.
    assert_abs_diff_eq!(
        a.weights(),
        b.weights(),
        epsilon = 1e-6 * a.weights().amax()
    );
    let (ra, rb) = (homework(&ours).unwrap(), homework(&file).unwrap());
    let runs = |r: &rlbook::dmp::DmpResults| {
        let mut all = vec![r.runs.reproduction.clone()];
        all.extend(r.runs.goals.iter().cloned());
        all.extend(r.runs.taus.iter().cloned());
        all
    };
    for (x, y) in runs(&ra).iter().zip(&runs(&rb)) {
        for (qx, qy) in x.q.iter().zip(&y.q) {
            assert!(abs_diff_eq!(qx.as_slice(), qy.as_slice(), epsilon = 1e-9));
        }
    }
    assert_eq!(ra.goal_variants.len(), rb.goal_variants.len());
    for (x, y) in ra.goal_variants.iter().zip(&rb.goal_variants) {
        assert_eq!(x.summary.settle_time.len(), y.summary.settle_time.len());
        for (a, b) in x.summary.settle_time.iter().zip(&y.summary.settle_time) {
            assert!(abs_diff_eq!(a.unwrap(), b.unwrap(), epsilon = 1e-9));
        }
    }
}

#[test]
fn reproduction_follows_the_demonstration() {
    let demo = demo();
    let dmp = trained(&demo);
    assert_eq!(dmp.goal(), &[0.3, -0.8]);
    let run = dmp.rollout(&COURSE_START, 1499).unwrap();
    assert_eq!(run.q[0].len(), 1499);
    // Measured: max |error| 3.49e-3 rad (joint 1), 4.24e-5 rad (joint 2);
    // RMSE 6.57e-4 and 7.61e-6 rad; final distance to the goal 2.38e-4 rad.
    let bounds_max = [3.6e-3, 4.5e-5];
    let bounds_rms = [7.0e-4, 8.0e-6];
    for j in 0..2 {
        let err: Vec<f64> = run.q[j]
            .iter()
            .zip(&demo.q[j])
            .map(|(a, b)| a - b)
            .collect();
        let max = err.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        let rms = (err.iter().map(|e| e * e).sum::<f64>() / err.len() as f64).sqrt();
        assert!(max < bounds_max[j], "joint {j}: max error {max:e}");
        assert!(rms < bounds_rms[j], "joint {j}: rmse {rms:e}");
    }
    let report = homework(&demo).unwrap();
    assert!(report.reproduction.final_distance < 2.5e-4);
    // The least-squares problem is as well posed as the course says.
    let cond = report.training.normal_condition;
    assert!((2.0e4..3.0e4).contains(&cond), "cond(ΨᵀΨ) = {cond:e}");
}

#[test]
fn goal_variants_end_near_their_goals_with_the_same_shape() {
    let demo = demo();
    let report = homework(&demo).unwrap();
    assert_eq!(report.goal_variants.len(), 2);
    for (v, goal) in report.goal_variants.iter().zip([[0.0, 0.2], [0.8, 0.5]]) {
        assert_eq!(v.summary.goal, goal);
        // Measured: 2.38e-4 rad, the reproduction's own end error.
        assert!(v.summary.final_distance < 2.5e-4, "{}", v.summary.name);
        assert!(v.summary.settle_time.iter().all(Option::is_some));
        // Linearity in (y, g): the shift is the spring–damper's step response.
        assert!(v.superposition_residual < 1e-12);
        // Critically damped step, ω = 12.5/s: (1 + ωt) e^{−ωt} = 0.01 at
        // t = 0.531 s; the Euler rollout gets there at 0.526 s.
        for t in &v.shift_settle_time {
            let t = t.unwrap();
            assert!(
                abs_diff_eq!(t, 0.531, epsilon = 0.01),
                "shift settles after {t}"
            );
        }
    }
}

#[test]
fn tau_scales_the_duration() {
    let demo = demo();
    let dmp = trained(&demo);
    let rep = dmp.rollout(&COURSE_START, 1499).unwrap();
    // τ = 1.5: sample 2m of the fast rollout is at τ t = 3m steps of the reproduction.
    let fast = dmp
        .with_tau(1.5)
        .unwrap()
        .rollout(&COURSE_START, 1499)
        .unwrap();
    // τ = 0.5: sample 2m of the slow rollout is at τ t = m steps.
    let slow = dmp
        .with_tau(0.5)
        .unwrap()
        .rollout(&COURSE_START, 1499)
        .unwrap();
    let mut worst_fast: f64 = 0.0;
    let mut worst_slow: f64 = 0.0;
    for j in 0..2 {
        for m in 0..=1498 / 3 {
            worst_fast = worst_fast.max((fast.q[j][2 * m] - rep.q[j][3 * m]).abs());
        }
        for m in 0..=1498 / 2 {
            worst_slow = worst_slow.max((slow.q[j][2 * m] - rep.q[j][m]).abs());
        }
    }
    // Measured: 8.68e-3 and 6.71e-3 rad on a path spanning 4 rad: the Euler
    // scheme's departure from the exact y_τ(t) = y_1(τt) (it halves with Δt,
    // see `time_scaling_error_is_first_order`).
    assert!(worst_fast < 9.5e-3, "τ = 1.5 departs by {worst_fast:e}");
    assert!(worst_slow < 7.5e-3, "τ = 0.5 departs by {worst_slow:e}");

    let report = homework(&demo).unwrap();
    let [slow_v, fast_v] = &report.tau_variants[..] else {
        panic!("two τ variants")
    };
    // The slow rollout has covered half the path: not at the goal.
    assert!(slow_v.summary.settle_time.iter().all(Option::is_none));
    assert!(slow_v.summary.final_distance > 0.4);
    let z_end = (1.0 - dmp.alpha_z() * 0.5 * DT).powi(1498);
    assert_abs_diff_eq!(slow_v.summary.final_phase, z_end, epsilon = 1e-13);
    // Joint 2 of the fast rollout settles after 1/τ of the reproduction's time.
    let ratio = fast_v.settle_ratio[1].unwrap();
    assert_abs_diff_eq!(ratio, 1.0 / 1.5, epsilon = 0.01);
    assert_abs_diff_eq!(fast_v.compared_until, 2.996 / 1.5, epsilon = DT);
    // Accelerations scale with τ².
    for (r, tau) in [
        (&slow_v.acceleration_ratio, 0.5),
        (&fast_v.acceleration_ratio, 1.5),
    ] {
        for a in r {
            assert!(
                relative_eq!(
                    *a,
                    tau * tau,
                    max_relative = rlbook::dmp::TAU_SQUARED_TOLERANCE
                ),
                "τ = {tau}: {a}"
            );
        }
    }
    // The chapter's fact says so.
    assert!(slow_v.acceleration_scales_as_tau_squared && fast_v.acceleration_scales_as_tau_squared);
}

/// The departure from `y_τ(t) = y_1(τt)` is the Euler scheme's first-order
/// error: the same weights rolled out with half the step depart half as much.
/// (The basis depends on the horizon only through `α_z T = 3`, so the same
/// weights mean the same forcing term on both grids.)
#[test]
fn time_scaling_error_is_first_order() {
    let demo = demo();
    let weights = trained(&demo).weights().clone();
    let departure = |dt: f64, n: usize| {
        let dmp = Dmp::new(&DmpConfig::HOMEWORK, dt, n, &COURSE_START, &[0.3, -0.8])
            .unwrap()
            .with_weights(weights.clone())
            .unwrap();
        let rep = dmp.rollout(&COURSE_START, n).unwrap();
        let fast = dmp
            .with_tau(1.5)
            .unwrap()
            .rollout(&COURSE_START, n)
            .unwrap();
        (0..=(n - 1) / 3)
            .map(|m| (fast.q[0][2 * m] - rep.q[0][3 * m]).abs())
            .fold(0.0f64, f64::max)
    };
    let coarse = departure(DT, 1499);
    let fine = departure(DT / 2.0, 2997);
    let order = (coarse / fine).log2();
    assert!(
        abs_diff_eq!(order, 1.0, epsilon = 0.1),
        "{coarse:e} -> {fine:e}: order {order}"
    );
}

#[test]
fn variants_do_not_leak_into_each_other() {
    let demo = demo();
    let dmp = trained(&demo);
    let run = |d: &Dmp| d.rollout(&COURSE_START, 1499).unwrap();
    let goals = [[0.0, 0.2], [0.8, 0.5]];
    let taus = [0.5, 1.5];
    // Goals first, then τ (the course's order, where the alias leaked the goal).
    let goals_first: Vec<_> = goals
        .iter()
        .map(|g| run(&dmp.with_goal(g).unwrap()))
        .chain(taus.iter().map(|&t| run(&dmp.with_tau(t).unwrap())))
        .collect();
    // τ first, then goals.
    let mut taus_first: Vec<_> = taus
        .iter()
        .map(|&t| run(&dmp.with_tau(t).unwrap()))
        .collect();
    taus_first.splice(0..0, goals.iter().map(|g| run(&dmp.with_goal(g).unwrap())));
    assert_eq!(goals_first, taus_first);
    // The τ variants keep the demonstrated goal; the goal variants keep τ = 1.
    let report = homework(&demo).unwrap();
    for v in &report.tau_variants {
        assert_eq!(v.summary.goal, vec![0.3, -0.8]);
    }
    for v in &report.goal_variants {
        assert_eq!(v.summary.tau, 1.0);
    }
    // Undoing a variant gives back the trained DMP and its rollout.
    let undone = dmp.with_goal(&[0.8, 0.5]).unwrap().with_tau(1.5).unwrap();
    let undone = undone
        .with_goal(&[0.3, -0.8])
        .unwrap()
        .with_tau(1.0)
        .unwrap();
    assert_eq!(undone, dmp);
    assert_eq!(run(&undone), run(&dmp));
    assert_eq!(homework(&demo).unwrap(), report);
}

#[test]
fn stability_of_the_spring_damper() {
    let demo = demo();
    let report = homework(&demo).unwrap();
    let taus: Vec<f64> = report.stability.iter().map(|s| s.tau).collect();
    assert_eq!(taus, [1.0, 0.5, 1.5]);
    for s in &report.stability {
        // α² = 4αβ: a double root at −ατ/2.
        for l in s.eigenvalues {
            assert_eq!((l.re, l.im), (-12.5 * s.tau, 0.0));
        }
        assert_eq!(s.damping_ratio, 1.0);
        assert!(s.euler_spectral_radius < 1.0);
        assert_eq!(s.damping, rlbook::dmp::Damping::Critical);
    }
}

#[test]
fn rollout_starts_where_the_course_starts() {
    let demo = demo();
    let dmp = trained(&demo);
    let run = dmp.rollout(&COURSE_START, 1499).unwrap();
    assert_eq!((run.q[0][0], run.q[1][0]), (-PI, 0.0));
    assert_eq!((run.qd[0][0], run.qd[1][0]), (0.0, 0.0));
    assert_eq!(run.t, demo.t);
    // open_loop starts from the demonstration's first sample instead.
    let open = dmp.open_loop(1499).unwrap();
    assert_eq!(open.q[1][0], demo.q[1][0]);
}
