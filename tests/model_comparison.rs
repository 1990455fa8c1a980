//! The model comparison: cross-validation of exactly representable data,
//! the constrained fit's constraints and optimality, GP interpolation, the
//! forward model's recovery of the simulator's constants, and the course
//! file's friction model against the homework model (ignored by default:
//! it needs the course's file, named by `RLBOOK_COURSE_DATA`).

mod common;

use approx::{abs_diff_eq, assert_abs_diff_eq, relative_eq};
use nalgebra::DMatrix;
use rlbook::spinbot::comparison::{
    FOLDS, GaussianProcess, GpHyper, InverseModel, TIE_TOLERANCE, consistent_fit, cross_validate,
    evaluate, fit_forward, forward_model, random_folds,
};
use rlbook::spinbot::data::{SpinbotData, SpinbotParameters};
use rlbook::spinbot::sim::{SimConfig, inverse_dynamics, simulate_data};

/// The simulated trajectory with forces replaced by the exact inverse
/// dynamics of `p` at the logged (q, q̇, q̈): data the linear models can
/// represent without error.
fn exact_data(p: &SpinbotParameters) -> SpinbotData {
    let sim = simulate_data(&SimConfig::default()).unwrap();
    let n = sim.len();
    let mut u: [Vec<f64>; 3] = Default::default();
    for k in 0..n {
        let at = |s: &[Vec<f64>; 3]| [s[0][k], s[1][k], s[2][k]];
        let f = inverse_dynamics(p, at(sim.q()), at(sim.qd()), at(sim.qdd()));
        for j in 0..3 {
            u[j].push(f[j]);
        }
    }
    SpinbotData::new(
        sim.q().clone(),
        sim.qd().clone(),
        sim.qdd().clone(),
        u,
        None,
    )
    .unwrap()
}

fn spread(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt()
}

#[test]
fn cross_validation_of_exactly_representable_data_has_no_error() {
    let p = SpinbotParameters {
        m1: 2.0,
        m2: 1.0,
        g: 9.81,
    };
    let data = exact_data(&p);
    for model in [
        InverseModel::Homework,
        InverseModel::PerJoint,
        InverseModel::Friction,
        InverseModel::Consistent,
    ] {
        let cv = cross_validate(model, &data, FOLDS).unwrap();
        for j in 0..3 {
            let relative = cv.rmse[j] / spread(&data.u()[j]);
            assert!(
                relative < 1e-9,
                "{}: u{} relative CV RMSE {relative:e}",
                model.name(),
                j + 1
            );
        }
    }
    // A model that cannot represent the data has a clearly non-zero error:
    // the check above can fail.
    let wrong = exact_data(&SpinbotParameters {
        m1: 2.0,
        m2: 1.0,
        g: -9.81,
    });
    let cv = cross_validate(InverseModel::Consistent, &wrong, FOLDS).unwrap();
    assert!(cv.rmse[0] / spread(&wrong.u()[0]) > 1e-3);
}

#[test]
fn constrained_fit_equals_the_unconstrained_one_when_that_is_feasible() {
    // The homework's robot: its unconstrained fit has positive constants.
    let fit = consistent_fit(&simulate_data(&SimConfig::ideal()).unwrap()).unwrap();
    assert_eq!(fit.active, [false; 3]);
    assert!(fit.clipping_matches, "nothing to clip");
    // The simulator declares its constants, and the fit is compared with them.
    let truth = fit.truth.unwrap();
    assert!(
        fit.truth_known && fit.truth_worst_error_percent.unwrap() < 2.0,
        "{truth:?}"
    );
    for i in 0..3 {
        let scale = fit.unconstrained_theta[i].abs();
        assert!(
            abs_diff_eq!(
                fit.theta[i],
                fit.unconstrained_theta[i],
                epsilon = 1e-9 * scale
            ),
            "θ{}: {} vs {}",
            i + 1,
            fit.theta[i],
            fit.unconstrained_theta[i]
        );
    }
}

#[test]
fn constrained_fit_satisfies_its_constraints_and_is_optimal() {
    // Exact data of a "robot" with m1 < 0: the unconstrained fit recovers it,
    // so m1 ≥ 0 must bind.
    let data = exact_data(&SpinbotParameters {
        m1: -0.5,
        m2: 1.0,
        g: 9.81,
    });
    let fit = consistent_fit(&data).unwrap();
    let free = fit.unconstrained_theta;
    assert!(
        abs_diff_eq!(free[0] - free[1], -0.5, epsilon = 1e-9),
        "unconstrained m1 = {}",
        free[0] - free[1]
    );
    assert!(fit.m1 >= 0.0 && fit.m2 >= 0.0 && fit.g >= 0.0, "{fit:?}");
    assert_eq!(fit.active, [true, false, false]);
    assert_eq!(fit.m1, 0.0);
    // The columns of Φ T are correlated, so holding m1 at 0 moves the
    // optimum of the others: clipping the unconstrained fit is not the
    // constrained solution, and the chapter says so from these facts.
    assert!(
        fit.coherence > 0.1 && !fit.gram_is_diagonal,
        "{}",
        fit.coherence
    );
    assert!(!fit.clipping_matches, "clipped {:?}", fit.clipped);
    assert_eq!(fit.clipped[0], 0.0);
    // No feasible neighbour fits better: the squared error at θ(p) for p ≥ 0.
    let sse = |m1: f64, m2: f64, mg: f64| -> f64 {
        let n = data.len();
        (0..n)
            .map(|k| {
                let (q3, qd2, qd3) = (data.q()[2][k], data.qd()[1][k], data.qd()[2][k]);
                let qdd = [data.qdd()[0][k], data.qdd()[1][k], data.qdd()[2][k]];
                let u = [
                    (m1 + m2) * qdd[0] + mg,
                    m2 * (2.0 * qd3 * qd2 * q3 + q3 * q3 * qdd[1]),
                    m2 * (qdd[2] - q3 * qd2 * qd2),
                ];
                (0..3).map(|j| (u[j] - data.u()[j][k]).powi(2)).sum::<f64>()
            })
            .sum()
    };
    let best = sse(fit.m1, fit.m2, fit.theta[2]);
    for (dm1, dm2, dmg) in [
        (1e-3, 0.0, 0.0),
        (0.0, 1e-3, 0.0),
        (0.0, -1e-3, 0.0),
        (0.0, 0.0, 1e-2),
        (0.0, 0.0, -1e-2),
        (1e-3, -1e-3, 1e-2),
    ] {
        assert!(sse(fit.m1 + dm1, fit.m2 + dm2, fit.theta[2] + dmg) > best);
    }
}

#[test]
fn gaussian_process_interpolates_noise_free_training_data() {
    let data = simulate_data(&SimConfig::default()).unwrap();
    let n = data.len();
    let x = DMatrix::from_fn(n, 9, |k, c| match c {
        0..=2 => data.q()[c][k],
        3..=5 => data.qd()[c - 3][k],
        _ => data.qdd()[c - 6][k],
    });
    for j in 0..3 {
        let y = &data.u()[j];
        let hyper = |noise_variance| GpHyper {
            lengthscales: vec![1.0; 9],
            signal_variance: 1.0,
            noise_variance,
        };
        let gp = GaussianProcess::fit(&x, y, hyper(1e-12), n).unwrap();
        let worst = (0..n)
            .map(|k| {
                let row: Vec<f64> = x.row(k).iter().copied().collect();
                (gp.predict(&row) - y[k]).abs()
            })
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-5 * spread(y),
            "u{}: worst training error {worst:e}",
            j + 1
        );
        // With a large noise ratio it smooths instead: the check can fail.
        let smooth = GaussianProcess::fit(&x, y, hyper(1.0), n).unwrap();
        let row: Vec<f64> = x.row(0).iter().copied().collect();
        assert!((smooth.predict(&row) - y[0]).abs() > 1e-3 * spread(y));
    }
}

#[test]
fn forward_model_recovers_the_simulated_constants() {
    // The homework's robot: the forward model has no terms for friction or I2.
    let config = SimConfig::ideal();
    let data = simulate_data(&config).unwrap();
    let all: Vec<usize> = (0..data.len()).collect();
    let fit = fit_forward(&data, &all).unwrap();
    let p = config.parameters;
    for (got, truth, name) in [
        (fit.m1, p.m1, "m1"),
        (fit.m2, p.m2, "m2"),
        (fit.g, p.g, "g"),
    ] {
        assert!(
            relative_eq!(got, truth, max_relative = 0.01),
            "{name}: {got} vs the simulator's {truth}"
        );
    }
    // On exact data (forces from the inverse dynamics) the recovery is exact.
    let exact = exact_data(&p);
    let fit = fit_forward(&exact, &all).unwrap();
    assert_abs_diff_eq!(fit.m1, p.m1, epsilon = 1e-9);
    assert_abs_diff_eq!(fit.m2, p.m2, epsilon = 1e-9);
    assert_abs_diff_eq!(fit.g, p.g, epsilon = 1e-9);
}

#[test]
fn report_lists_the_homework_model_first_and_judges_every_joint() {
    let data = simulate_data(&SimConfig::ideal()).unwrap();
    let r = evaluate(&data).unwrap();
    assert_eq!(r.models.len(), InverseModel::ALL.len());
    assert_eq!(r.models[0].model, InverseModel::Homework);
    let json = serde_json::to_value(&r.models).unwrap();
    assert_eq!(json[0]["name"], "homework model");
    let semi = &json[5];
    assert_eq!(semi["name"], "semi-parametric model");
    assert_eq!(semi["cv_rmse"].as_array().unwrap().len(), 3);
    assert_eq!(semi["cv_rmse_random"].as_array().unwrap().len(), 3);
    // A winner per joint, and the homework model's error against it.
    for j in 0..3 {
        assert!(r.comparison.best[j] < r.models.len());
        assert!(r.comparison.improvement_factor[j] >= 1.0);
    }
    // Cross-validated error is never below the training error of a least-squares model.
    for m in &r.models[..3] {
        for j in 0..3 {
            assert!(m.cv_rmse[j] >= m.train_rmse[j], "{} u{}", m.name, j + 1);
        }
    }
    // Every hyper-parameter fit is reported, on all samples and per fold
    // kind, fold and joint, and each converged by a tolerance.
    let gp = &r.comparison.gp;
    assert_eq!(gp.fits.len(), 2 * 3 * (1 + 2 * FOLDS));
    assert!(
        gp.all_converged && gp.unconverged == 0,
        "{:?}",
        gp.first_unconverged
    );
    assert!(
        gp.fits
            .iter()
            .all(|f| f.convergence.iterations <= gp.max_iterations)
    );
    // A linear model's effective dof is its rank; the constrained fit loses
    // one per active bound; a GP's lies between 0 and its samples.
    for m in &r.models[..3] {
        assert_eq!(m.effective_dof, [m.parameters as f64; 3], "{}", m.name);
    }
    let active = r
        .comparison
        .consistent
        .active
        .iter()
        .filter(|&&a| a)
        .count();
    assert_eq!(r.models[3].effective_dof[0], (3 - active) as f64);
    for j in 0..3 {
        let dof = r.models[4].effective_dof[j];
        assert!(
            dof > 0.0 && dof < gp.posterior_samples as f64,
            "u{}: {dof}",
            j + 1
        );
        assert!(r.models[5].effective_dof[j] > r.models[2].effective_dof[j]);
    }
    let forward = forward_model(&data).unwrap();
    let rel = forward.truth_relative_error.unwrap();
    assert!(rel.iter().all(|e| e.abs() < 0.01), "{rel:?}");
    assert!(forward.cv_r2.iter().all(|&r2| r2 > 0.99));
    assert!(forward.held_out.iter().all(|a| a.len() == data.len()));
}

#[test]
fn the_forward_model_names_a_sample_where_q3_squared_is_zero() {
    let data = simulate_data(&SimConfig::default()).unwrap();
    for (q3, says) in [
        (0.0, "q3 is 0 at sample 37"),
        (-0.0, "q3 is 0 at sample 37"),
        (1e-200, "q3 = 1e-200 at sample 37"),
    ] {
        let mut q = data.q().clone();
        q[2][36] = q3;
        let bad = SpinbotData::new(
            q,
            data.qd().clone(),
            data.qdd().clone(),
            data.u().clone(),
            None,
        )
        .unwrap();
        let e = forward_model(&bad).unwrap_err().to_string();
        assert!(
            e.contains(says) && e.ends_with("the forward model divides by q3²"),
            "{e}"
        );
        // The inverse models multiply by q3 and still run.
        assert!(evaluate(&bad).is_ok());
    }
}

#[test]
#[ignore = "needs the course's spinbotdata.txt: set RLBOOK_COURSE_DATA"]
fn on_the_course_file_friction_beats_the_homework_model_on_u2() {
    let data = common::course_data();
    let homework = cross_validate(InverseModel::Homework, &data, FOLDS).unwrap();
    let friction = cross_validate(InverseModel::Friction, &data, FOLDS).unwrap();
    assert!(
        friction.rmse[1] < 0.5 * homework.rmse[1],
        "u2: friction {} vs homework {}",
        friction.rmse[1],
        homework.rmse[1]
    );
    // The homework model's m1 is negative on these data, so the constraint binds.
    let fit = consistent_fit(&data).unwrap();
    assert!(fit.active[0] && fit.m1 == 0.0 && fit.m2 > 0.0 && fit.g > 0.0);
    assert!(!fit.truth_known && !fit.clipping_matches);
    // In the first fold q̇1 keeps one sign over the training samples: its
    // Coulomb column is the constant one of gravity, and the fit says where.
    let friction = &evaluate(&data).unwrap().models[2];
    assert_eq!(friction.first_rank_deficient_fold, Some(1));
    assert_eq!(friction.one_sign_joints, [true, false, false]);
}

#[test]
fn the_declared_noise_predicts_the_friction_model_s_residual_on_the_simulated_robot() {
    // The simulator's robot is the friction model's structure (up to the
    // Coulomb band), so its residual is the input noise: the floor from the
    // declared noise and the true constants explains it on every joint.
    let data = simulate_data(&SimConfig::default()).unwrap();
    let floor = evaluate(&data).unwrap().comparison.floor;
    assert!(floor.declared && floor.differenced && floor.truth_constants);
    assert!(floor.explains_every_joint, "{floor:?}");
    for j in 0..3 {
        // The accelerations' noise carries nearly all of it.
        assert!(floor.from_accelerations[j] > 0.95 * floor.predicted[j]);
        assert!(floor.estimate_error.unwrap()[j].abs() < 0.15);
    }
    // The residual is differenced white noise, correlated at lag 1 only
    // (−1/2 for an MA(1)): the h-block gap is the two samples beyond which
    // it is white.
    let gap = evaluate(&data).unwrap().comparison.gap;
    assert_eq!(
        (gap.lags, gap.samples, gap.capped),
        ([2; 3], 2, false),
        "{gap:?}"
    );
    assert!(gap.lag_one.iter().all(|&r| r < -gap.band), "{gap:?}");
    // Without the velocity noise the floor drops to the force sensors' noise,
    // and the residual with it: the prediction is not a constant.
    let mut quiet = SimConfig::default();
    quiet.noise.qd = 0.0;
    let floor = evaluate(&simulate_data(&quiet).unwrap())
        .unwrap()
        .comparison
        .floor;
    for j in 0..3 {
        assert!(
            floor.predicted[j] < 0.3 && floor.measured_train[j] < 0.5,
            "{floor:?}"
        );
    }
}

#[test]
#[ignore = "needs the course's spinbotdata.txt: set RLBOOK_COURSE_DATA"]
fn on_the_course_file_the_floor_is_estimated_from_the_log() {
    let data = common::course_data();
    let floor = evaluate(&data).unwrap().comparison.floor;
    // Its accelerations are not differences of its velocities, and it declares no noise.
    assert!(!floor.declared && !floor.differenced && !floor.output_noise_known);
    for j in 0..3 {
        let ratio = floor.ratio[j];
        assert!(ratio > 0.5 && ratio < 2.0, "u{}: {ratio}", j + 1);
        assert!(floor.noise_qdd[j] > 0.0 && floor.noise_qd[j] > 0.0);
    }
}

#[test]
fn random_folds_partition_the_samples_and_are_not_blocks() {
    let f = random_folds(103, FOLDS).unwrap();
    let mut all: Vec<usize> = f.iter().flatten().copied().collect();
    all.sort_unstable();
    assert_eq!(all, (0..103).collect::<Vec<_>>());
    // A shuffled fold is not one contiguous run of samples.
    assert!(
        f.iter()
            .all(|fold| fold[fold.len() - 1] - fold[0] + 1 > fold.len())
    );
    assert_eq!(f, random_folds(103, FOLDS).unwrap(), "seeded");
}

#[test]
fn on_data_of_the_homework_model_the_semi_parametric_model_adds_nothing_on_blocks() {
    // Forces of exactly the homework's physics plus white noise: no
    // systematic residual exists, so the GP on the friction model's residuals cannot improve the
    // held-out blocks by more than the tie tolerance.
    let p = SpinbotParameters {
        m1: 2.0,
        m2: 1.0,
        g: 9.81,
    };
    let exact = exact_data(&p);
    let mut rng = rlbook::course::numpy::RandomState::new(3);
    let u: [Vec<f64>; 3] = std::array::from_fn(|j| {
        exact.u()[j]
            .iter()
            .map(|v| v + 0.1 * rng.standard_normal())
            .collect()
    });
    let data = SpinbotData::new(
        exact.q().clone(),
        exact.qd().clone(),
        exact.qdd().clone(),
        u,
        None,
    )
    .unwrap();
    let r = evaluate(&data).unwrap();
    let semi = &r.models[5];
    let best_parametric = |j: usize| {
        r.models
            .iter()
            .filter(|m| m.model.is_parametric())
            .map(|m| m.cv_rmse[j])
            .fold(f64::INFINITY, f64::min)
    };
    for j in 0..3 {
        assert!(
            semi.cv_rmse[j] > best_parametric(j) / (1.0 + TIE_TOLERANCE),
            "u{}: {} vs {}",
            j + 1,
            semi.cv_rmse[j],
            best_parametric(j)
        );
    }
}
