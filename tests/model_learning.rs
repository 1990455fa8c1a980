//! Problem 2.1: least squares against independent computations, the
//! standard errors against per-block closed forms and a Monte-Carlo over
//! noise draws, the shipped simulation's failure of the homework model and
//! its explanation from the truth, the extended model's recovery of the
//! truth, and every parser error's message. Tests that need the course's
//! file are ignored by default; `RLBOOK_COURSE_DATA=path/to/spinbotdata.txt
//! cargo test -- --include-ignored` runs them.

mod common;

use approx::{abs_diff_eq, relative_eq};
use common::course_data;
use nalgebra::DVector;
use rlbook::course::numpy::RandomState;
use rlbook::spinbot::data::SpinbotData;
use rlbook::spinbot::learning::{
    EXTENDED_NAMES, ModelError, R2_ACCEPTABLE, SpinbotResults, homework, joint_rows, least_squares,
    stacked_system,
};
use rlbook::spinbot::sim::{SimConfig, Unmodelled, simulate, simulate_data};

const SHIPPED_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/spinbotdata.txt");

fn shipped_data() -> SpinbotData {
    let text = std::fs::read_to_string(SHIPPED_FILE).expect("data/spinbotdata.txt is committed");
    SpinbotData::parse(&text, SHIPPED_FILE).expect("the shipped file parses")
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn assert_relative(actual: f64, expected: f64, tolerance: f64, what: &str) {
    assert!(
        relative_eq!(actual, expected, max_relative = tolerance),
        "{what}: {actual} vs {expected} (relative {:e})",
        (actual - expected).abs() / expected.abs()
    );
}

/// The homework's features of sample k: (q̈1, f2, f3) with
/// `f2 = 2 q̇3 q̇2 q3 + q3² q̈2`, `f3 = q̈3 − q3 q̇2²`.
fn features(d: &SpinbotData, k: usize) -> [f64; 3] {
    let (q, qd, qdd) = (d.q(), d.qd(), d.qdd());
    [
        qdd[0][k],
        2.0 * qd[2][k] * qd[1][k] * q[2][k] + q[2][k] * q[2][k] * qdd[1][k],
        qdd[2][k] - q[2][k] * qd[1][k] * qd[1][k],
    ]
}

/// θ̂, its standard errors and those of m1, m2, g, by per-block closed forms
/// written without Φ, SVD or nalgebra.
///
/// The u1 block alone holds θ1 and θ3: the simple regression of u1 on q̈1,
/// with `Cov = σ1² (XᵀX)⁻¹` for `X = [q̈1, 1]` written out for 2 × 2 and
/// `σ1² = SSE1 / (n − 2)`. θ2 is the one-parameter fit of u2 and u3 on f2 and
/// f3 together, `θ2 = (Σ f2 u2 + Σ f3 u3) / (S2 + S3)` with `S_j = Σ f_j²`;
/// each block's leverages sum to `S_j / (S2 + S3)`, so
/// `σ_j² = SSE_j / (n − S_j / (S2 + S3))` and the sandwich gives
/// `Var θ2 = (σ2² S2 + σ3² S3) / (S2 + S3)²`, uncorrelated with θ1 and θ3.
struct ClosedForm {
    theta: [f64; 3],
    theta_se: [f64; 3],
    sigma: [f64; 3],
    /// Standard errors of m1, m2, g (delta method).
    constants_se: [f64; 3],
}

fn closed_form(d: &SpinbotData) -> ClosedForm {
    let n = d.len();
    let u = d.u();
    let f: Vec<[f64; 3]> = (0..n).map(|k| features(d, k)).collect();
    let a: Vec<f64> = f.iter().map(|x| x[0]).collect();
    let (ma, mb) = (mean(&a), mean(&u[0]));
    let sab: f64 = a.iter().zip(&u[0]).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let saa: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let slope = sab / saa;
    let intercept = mb - slope * ma;
    let (s2, s3): (f64, f64) = (
        f.iter().map(|x| x[1] * x[1]).sum(),
        f.iter().map(|x| x[2] * x[2]).sum(),
    );
    let fu: f64 = (0..n).map(|k| f[k][1] * u[1][k] + f[k][2] * u[2][k]).sum();
    let theta2 = fu / (s2 + s3);
    let sse = |j: usize, predict: &dyn Fn(usize) -> f64| -> f64 {
        (0..n).map(|k| (u[j][k] - predict(k)).powi(2)).sum()
    };
    let sigma2 = [
        sse(0, &|k| slope * f[k][0] + intercept) / (n as f64 - 2.0),
        sse(1, &|k| theta2 * f[k][1]) / (n as f64 - s2 / (s2 + s3)),
        sse(2, &|k| theta2 * f[k][2]) / (n as f64 - s3 / (s2 + s3)),
    ];
    // (XᵀX)⁻¹ for X = [q̈1, 1]: [[n, −Σa], [−Σa, Σa²]] / (n Σa² − (Σa)²) = … / (n saa).
    let var1 = sigma2[0] * n as f64 / (n as f64 * saa);
    let sum_a: f64 = a.iter().sum();
    let sum_aa: f64 = a.iter().map(|x| x * x).sum();
    let var3 = sigma2[0] * sum_aa / (n as f64 * saa);
    let cov13 = -sigma2[0] * sum_a / (n as f64 * saa);
    let var2 = (sigma2[1] * s2 + sigma2[2] * s3) / (s2 + s3).powi(2);
    // g = θ3/θ1: ∂g/∂θ1 = −θ3/θ1², ∂g/∂θ3 = 1/θ1.
    let (d1, d3) = (-intercept / slope.powi(2), 1.0 / slope);
    let var_g = d1 * d1 * var1 + 2.0 * d1 * d3 * cov13 + d3 * d3 * var3;
    ClosedForm {
        theta: [slope, theta2, intercept],
        theta_se: [var1.sqrt(), var2.sqrt(), var3.sqrt()],
        sigma: sigma2.map(f64::sqrt),
        constants_se: [(var1 + var2).sqrt(), var2.sqrt(), var_g.sqrt()],
    }
}

/// The report's θ̂ and standard errors agree with [`closed_form`].
fn assert_matches_closed_form(report: &SpinbotResults, data: &SpinbotData) {
    let c = closed_form(data);
    for i in 0..3 {
        assert_relative(report.theta[i], c.theta[i], 1e-9, &format!("θ{}", i + 1));
        assert_relative(
            report.theta_std_error[i],
            c.theta_se[i],
            1e-9,
            &format!("se θ{}", i + 1),
        );
        assert_relative(report.residual_std[i], c.sigma[i], 1e-9, "σ_j");
    }
    let reported = [report.m1_std_error, report.m2_std_error, report.g_std_error];
    for (i, name) in ["m1", "m2", "g"].iter().enumerate() {
        assert_relative(reported[i], c.constants_se[i], 1e-9, &format!("se {name}"));
    }
}

#[test]
fn shipped_standard_errors_match_per_block_closed_forms() {
    let data = shipped_data();
    assert_matches_closed_form(&homework(&data).unwrap(), &data);
}

#[test]
#[ignore = "needs the course's spinbotdata.txt: set RLBOOK_COURSE_DATA"]
fn course_standard_errors_match_per_block_closed_forms_and_g_is_well_determined() {
    let data = course_data();
    let report = homework(&data).unwrap();
    assert_matches_closed_form(&report, &data);
    // One variance per equation: u1's residual (0.23 N) alone sets the
    // error of g, about 0.10 m/s², not the 3.6 m/s² a variance pooled with
    // u2's 12 N m would give.
    assert!(
        (0.09..0.12).contains(&report.g_std_error),
        "{}",
        report.g_std_error
    );
    // So g is well determined: its standard error is within the tolerance.
    assert!(
        report.g_std_error
            <= rlbook::spinbot::learning::G_RELATIVE_TOLERANCE
                * rlbook::spinbot::learning::STANDARD_GRAVITY
    );
}

/// Monte-Carlo check of the per-equation covariance: on the shipped
/// trajectory's features, forces `u = Φ θ + ε` with independent noise of a
/// different standard deviation per equation. Over 2000 draws the standard
/// deviation of θ̂ must match the mean reported standard error within 5 %
/// (the Monte-Carlo error of a standard deviation from 2000 draws is 1.6 %),
/// while the pooled σ̂² (ΦᵀΦ)⁻¹ misses θ1's by far more.
#[test]
fn standard_errors_match_a_monte_carlo_over_noise_draws() {
    let data = shipped_data();
    let n = data.len();
    let (phi, _) = stacked_system(&data);
    let theta = DVector::from_row_slice(&[1.6, 1.2, 15.7]);
    let exact = &phi * &theta;
    let sigma = [0.1, 2.0, 0.5];
    let mut rng = RandomState::new(11);
    let draws = 2000;
    let (mut sum, mut sum_sq) = (DVector::zeros(3), DVector::zeros(3));
    let (mut se_grouped, mut se_pooled) = (DVector::zeros(3), DVector::zeros(3));
    for _ in 0..draws {
        let u = DVector::from_fn(3 * n, |r, _| {
            exact[r] + sigma[r / n] * rng.standard_normal()
        });
        let fit = least_squares(&phi, &u).unwrap();
        sum += &fit.theta;
        sum_sq += fit.theta.component_mul(&fit.theta);
        let grouped = fit.grouped_covariance(&joint_rows(n));
        se_grouped += DVector::from_vec(grouped.std_errors());
        se_pooled += fit.covariance.diagonal().map(f64::sqrt);
        // σ̂_j estimates each equation's noise.
        for (variance, sigma) in grouped.variance.iter().zip(sigma) {
            assert!(relative_eq!(variance.sqrt(), sigma, max_relative = 0.35));
        }
    }
    let draws = draws as f64;
    for i in 0..3 {
        let mean = sum[i] / draws;
        let empirical = (sum_sq[i] / draws - mean * mean).sqrt() * (draws / (draws - 1.0)).sqrt();
        let reported = se_grouped[i] / draws;
        assert!(
            relative_eq!(reported, empirical, max_relative = 0.05),
            "θ{}: reported {reported} vs Monte-Carlo {empirical}",
            i + 1
        );
        if i == 0 {
            let pooled = se_pooled[i] / draws;
            assert!(pooled > 3.0 * empirical, "pooled {pooled} vs {empirical}");
        }
    }
}

/// The shipped robot has the effects the homework's model lacks, and the
/// model fails on it as on the course's file: m1 negative, u2 and u3
/// disagreeing on m2, u2 and u3 badly predicted (R² of u2 negative), u1 well,
/// g still within the tolerance, every residual correlated in time.
#[test]
fn shipped_data_show_the_failure_of_the_course_file() {
    let r = homework(&shipped_data()).unwrap();
    assert!(
        r.m1 < -3.0 * r.m1_std_error,
        "m1 = {} ± {}",
        r.m1,
        r.m1_std_error
    );
    assert!(!r.masses_plausible && !r.m2_consistent && !r.model_plausible);
    assert!(r.gravity_plausible, "g = {}", r.g);
    assert!(r.m2_from_u2 > 2.0 * r.m2_from_u3);
    assert!(!r.accuracy_acceptable);
    assert!(r.r2[0] > R2_ACCEPTABLE && r.r2[1] < 0.0 && r.r2[2] < R2_ACCEPTABLE);
    assert!(
        r.residual_autocorrelation
            .iter()
            .all(|&rho| rho > r.autocorrelation_threshold),
        "{:?}",
        r.residual_autocorrelation
    );
}

/// The results keys a grader reads agree between the shipped simulation and
/// the course's recording.
#[test]
#[ignore = "needs the course's spinbotdata.txt: set RLBOOK_COURSE_DATA"]
fn verdicts_agree_between_shipped_and_course_data() {
    let (shipped, course) = (
        homework(&shipped_data()).unwrap(),
        homework(&course_data()).unwrap(),
    );
    // Not the masses: the simulation's m1 lies 3.1 standard errors below
    // zero, the recording's 1.5 (within the noise); both models are
    // implausible by the two equations' disagreement on m2.
    let verdicts = |r: &SpinbotResults| {
        (
            r.model_plausible,
            r.m2_inconsistent,
            r.accuracy_acceptable,
            r.gravity_plausible,
            r.m2_consistent,
            r.r2.map(|r2| r2 >= R2_ACCEPTABLE),
        )
    };
    assert_eq!(verdicts(&shipped), verdicts(&course));
    assert_eq!(shipped.residual_kinds(), course.residual_kinds());
}

#[test]
#[ignore = "needs the course's spinbotdata.txt: set RLBOOK_COURSE_DATA"]
fn course_theta_matches_closed_form_and_its_verdicts_are_the_known_ones() {
    let data = course_data();
    let report = homework(&data).unwrap();
    assert_eq!(
        (
            report.samples,
            report.phi_rows,
            report.phi_cols,
            report.u_rows
        ),
        (100, 300, 3, 300)
    );
    let c = closed_form(&data);
    assert_relative(report.m2, c.theta[1], 1e-9, "m2");
    assert_relative(report.m1, c.theta[0] - c.theta[1], 1e-8, "m1");
    assert_relative(report.g, c.theta[2] / c.theta[0], 1e-9, "g");

    // Per-joint RMSE and R² recomputed from the series the figures plot.
    for j in 0..3 {
        let measured = &data.u()[j];
        let predicted = &report.prediction[j];
        let r: Vec<f64> = measured.iter().zip(predicted).map(|(m, p)| m - p).collect();
        let rmse = (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
        let m = mean(measured);
        let total: f64 = measured.iter().map(|x| (x - m).powi(2)).sum();
        let r2 = 1.0 - r.iter().map(|x| x * x).sum::<f64>() / total;
        assert_relative(report.rmse[j], rmse, 1e-12, "rmse");
        assert!(
            abs_diff_eq!(report.r2[j], r2, epsilon = 1e-12),
            "R² of joint {j}"
        );
        assert_eq!(data.time()[1], 0.002);
    }

    // What the course's file shows, verdict by verdict: m1 comes out
    // negative but within its noise, the two fits of m2 disagree, g is
    // within the tolerance of 9.81 m/s², u1 is predicted well and u2 (R²
    // below zero) and u3 not, so the accuracy is not acceptable.
    assert!(report.masses_plausible && report.m1_negative_within_noise);
    assert!(report.m2_inconsistent && !report.model_plausible && report.gravity_plausible);
    assert!(report.r2[0] >= R2_ACCEPTABLE && report.r2[1] < 0.0 && report.r2[2] < R2_ACCEPTABLE);
    assert!(!report.accuracy_acceptable);
    // What the course's file actually shows: m1 comes out negative and the
    // two equations holding m2 disagree, so the model is judged implausible.
    assert!(report.m1 < 0.0 && !report.m2_consistent && !report.model_plausible);
    assert!(report.truth.is_none() && report.truth_relative_error.is_none());
    // With joint-2 inertia and friction features the masses are positive
    // and the stacked m2 agrees with the u3 equation's, but u2 alone still
    // asks for another m2: these features do not reconcile the two.
    let extended = report.extended.as_ref().unwrap();
    assert!(extended.m1 > 0.0 && extended.improves[1], "{extended:?}");
    assert!(
        !extended.m2_consistent && !extended.plausible,
        "{extended:?}"
    );
    assert!(abs_diff_eq!(extended.m2, report.m2_from_u3, epsilon = 0.01));
    // Without truth nothing is explained.
    assert!(report.explanation.is_none());
    assert!(extended.truth.is_none() && extended.truth_deviation.is_none());
}

/// The extended model recovers the shipped robot's parameters. Measured
/// relative errors: 0.008 % (m1 + m2), 0.008 % (m2), 0.07 % ((m1 + m2) g),
/// 0.08 % (I2), 3.3–3.8 % (viscous), 4.4–11 % (Coulomb); every one within
/// 0.92 standard errors. Bounds with margin: 0.5 % for the inertial
/// parameters, 1 % for m1 and g, 25 % for the friction, and 3 standard
/// errors for all.
#[test]
fn extended_model_recovers_the_shipped_robots_parameters() {
    let data = shipped_data();
    let truth = *data.truth().expect("the shipped file declares its truth");
    let report = homework(&data).unwrap();
    let e = report.extended.as_ref().expect("identifiable");
    let p = truth.parameters;
    let expected = [
        p.m1 + p.m2,
        p.m2,
        (p.m1 + p.m2) * p.g,
        truth.inertia2.unwrap(),
        truth.viscous[0].unwrap(),
        truth.viscous[1].unwrap(),
        truth.viscous[2].unwrap(),
        truth.coulomb[0].unwrap(),
        truth.coulomb[1].unwrap(),
        truth.coulomb[2].unwrap(),
    ];
    assert_eq!(e.theta.len(), EXTENDED_NAMES.len());
    for (i, name) in EXTENDED_NAMES.iter().enumerate() {
        let bound = if i < 4 { 0.005 } else { 0.25 };
        assert_relative(e.theta[i], expected[i], bound, name);
        let z = (e.theta[i] - expected[i]) / e.theta_std_error[i];
        assert!(z.abs() <= 3.0, "{name}: {} standard errors off", z);
    }
    assert_relative(e.m1, p.m1, 0.01, "m1");
    assert_relative(e.g, p.g, 0.01, "g");
    assert!(abs_diff_eq!(e.m1, p.m1, epsilon = 3.0 * e.m1_std_error));
    assert!(abs_diff_eq!(e.g, p.g, epsilon = 3.0 * e.g_std_error));
    // The simulation's robot has exactly these effects: each equation alone
    // finds the same m2.
    assert!(e.m2_consistent && e.plausible);
    let (from_u2, from_u3) = (e.m2_from_u2.unwrap(), e.m2_from_u3.unwrap());
    assert!((from_u2.0 - p.m2).abs() <= 3.0 * from_u2.1, "{from_u2:?}");
    assert!((from_u3.0 - p.m2).abs() <= 3.0 * from_u3.1, "{from_u3:?}");
    let deviation = e.truth_deviation.as_ref().unwrap();
    assert!(deviation.len() == 10 && deviation.iter().all(|z| z.abs() <= 3.0));
}

/// The homework's own robot ([`SimConfig::ideal`]): the homework's model is
/// right, so its constants lie within 3 standard errors and 1 % of the truth
/// (noise on u and on the differenced accelerations; the forward difference
/// pairs each force with the mean acceleration of the following 2 ms).
#[test]
fn homework_model_recovers_the_ideal_robot() {
    let data = simulate_data(&SimConfig::ideal()).unwrap();
    let truth = data.truth().unwrap().parameters;
    let report = homework(&data).unwrap();
    let checks = [
        ("m1", report.m1, report.m1_std_error, truth.m1),
        ("m2", report.m2, report.m2_std_error, truth.m2),
        ("g", report.g, report.g_std_error, truth.g),
    ];
    for (name, value, se, true_value) in checks {
        assert!(
            abs_diff_eq!(value, true_value, epsilon = 3.0 * se),
            "{name} = {value} ± {se}, truth {true_value}"
        );
        assert_relative(value, true_value, 0.01, name);
    }
    assert!(report.model_plausible && report.accuracy_acceptable);
    assert!(report.truth.is_some());
    // No declared effect: nothing to split.
    let x = report.explanation.as_ref().unwrap();
    assert!(x.effects.is_empty());
    // The friction the robot does not have is zero in the truth.
    let e = report.extended.as_ref().unwrap();
    assert!(e.truth.as_ref().unwrap()[4..].iter().all(|&v| v == 0.0));
}

/// The explanation splits the homework model's errors exactly, and each
/// effect's share agrees with an independent computation: the homework's
/// model fitted to a simulation with only that effect on, minus its fit to
/// the ideal robot (same seed, so the same noise). Their trajectories differ
/// slightly (the controller reacts to the effect), so they agree to a
/// quarter of a standard error (measured: 0.16 at most, for I2 on m2).
#[test]
fn explanation_splits_the_errors_by_effect() {
    let full = SimConfig::default();
    let report = homework(&simulate_data(&full).unwrap()).unwrap();
    let x = report.explanation.as_ref().unwrap();
    let se = [report.m1_std_error, report.m2_std_error, report.g_std_error];
    assert_eq!(x.effects.len(), 7);
    for i in 0..3 {
        let sum: f64 = x.effects.iter().map(|e| e.bias[i]).sum::<f64>() + x.rest[i];
        assert!(
            abs_diff_eq!(sum, x.error[i], epsilon = 1e-12),
            "constant {i}"
        );
        assert!(
            x.rest_in_std_errors[i].abs() < 3.0,
            "rest {i}: {:?}",
            x.rest
        );
    }
    let ideal = homework(&simulate_data(&SimConfig::ideal()).unwrap()).unwrap();
    for e in &x.effects {
        let j = e.joint - 1;
        let mut only = Unmodelled::NONE;
        match e.key {
            "I2" => only.inertia2 = full.unmodelled.inertia2,
            k if k.starts_with('b') => only.viscous[j] = full.unmodelled.viscous[j],
            _ => only.coulomb[j] = full.unmodelled.coulomb[j],
        }
        let config = SimConfig {
            unmodelled: only,
            ..full.clone()
        };
        let r = homework(&simulate_data(&config).unwrap()).unwrap();
        let alone = [r.m1 - ideal.m1, r.m2 - ideal.m2, r.g - ideal.g];
        for i in 0..3 {
            assert!(
                abs_diff_eq!(e.bias[i], alone[i], epsilon = 0.25 * se[i]),
                "{} on constant {i}: {} vs {}",
                e.key,
                e.bias[i],
                alone[i]
            );
        }
    }
    // I2 is the cause of m1 < 0: it biases m2 up (through u2 only) and m1 down.
    let i2 = &x.effects[0];
    assert_eq!(i2.key, "I2");
    assert!(i2.bias[1] > 0.5 * x.error[1] && -i2.bias[1] < report.m1 + 0.0);
    assert!(i2.m2_single_bias[0] > 2.0 && i2.m2_single_bias[1] == 0.0);
}

/// A file without a `# truth` line gets no explanation, only the sentence
/// that says so, and the shipped file must not be mistaken for one.
#[test]
fn data_without_truth_are_not_explained() {
    let d = shipped_data();
    let bare = SpinbotData::new(
        d.q().clone(),
        d.qd().clone(),
        d.qdd().clone(),
        d.u().clone(),
        None,
    )
    .unwrap();
    let report = homework(&bare).unwrap();
    assert!(report.explanation.is_none());
    assert!(report.extended.unwrap().truth.is_none());
    assert!(homework(&d).unwrap().explanation.is_some());
}

#[test]
fn shipped_file_is_exactly_what_the_simulator_makes() {
    let committed =
        std::fs::read_to_string(SHIPPED_FILE).expect("data/spinbotdata.txt is committed");
    let fresh = simulate(&SimConfig::default()).unwrap();
    assert!(
        committed == fresh,
        "data/spinbotdata.txt is stale: regenerate it with \
         `cargo xtask simulate-spinbot`"
    );
}

#[test]
fn unexcited_data_are_not_identifiable() {
    // q̈1 constant: (m1 + m2) q̈1 and (m1 + m2) g cannot be told apart.
    let row = |v: f64| format!("{v} {v} {v}\n");
    let mut text = String::new();
    for (r, v) in [
        0.0, 0.1, 0.5, 0.2, 1.0, 0.3, 2.0, 4.0, -1.0, 35.0, 1.5, -0.5,
    ]
    .iter()
    .enumerate()
    {
        text.push_str(&if r == 1 {
            "0.1 0.2 0.3\n".to_owned()
        } else {
            row(*v)
        });
    }
    let data = SpinbotData::parse(&text, "flat.txt").unwrap();
    let error = homework(&data).unwrap_err();
    assert!(matches!(error, ModelError::NotIdentifiable { .. }));
    assert!(
        error
            .to_string()
            .contains("does not excite every parameter"),
        "{error}"
    );
}

/// The first `n` samples of `data`, its truth kept.
fn first_samples(data: &SpinbotData, n: usize) -> SpinbotData {
    let cut = |series: &[Vec<f64>; 3]| series.clone().map(|s| s[..n].to_vec());
    SpinbotData::new(
        cut(data.q()),
        cut(data.qd()),
        cut(data.qdd()),
        cut(data.u()),
        data.truth().cloned(),
    )
    .unwrap()
}

#[test]
fn short_logs_fit_the_homework_model_and_say_when_the_extended_one_cannot_be() {
    let data = shipped_data();
    for n in [5, 10, 20, 30] {
        let short = first_samples(&data, n);
        let report = homework(&short).unwrap_or_else(|e| panic!("{n} samples: {e}"));
        assert_eq!(report.samples, n);
        assert!(report.theta.iter().all(|t| t.is_finite()), "{n} samples");
        let one_way: Vec<bool> = short
            .qd()
            .iter()
            .map(|qd| qd.iter().all(|&v| v.signum() == qd[0].signum()))
            .collect();
        assert_eq!(report.moves_one_way.to_vec(), one_way, "{n} samples");
        assert_eq!(report.extended_fitted, report.extended.is_some());
        assert_eq!(
            report.extended_improves_any,
            report.extended.as_ref().is_some_and(|e| e.improves_any)
        );
        // While joint 1 moves one way, sign(q̇1) is the constant column of
        // (m1 + m2) g in the rows of u1: the extended model is not identified.
        if report.moves_one_way[0] {
            assert!(!report.extended_fitted, "{n} samples");
            assert!(!report.extended_improves_any);
        }
    }
    let full = homework(&data).unwrap();
    assert_eq!(full.moves_one_way, [false; 3]);
    assert!(full.extended_fitted && full.extended_improves_any);
    // The shipped file's first 30 samples are such a log.
    assert!(!homework(&first_samples(&data, 30)).unwrap().extended_fitted);
}

/// A valid 12 × 2 matrix, one row per line.
fn rows() -> Vec<String> {
    (0..12).map(|r| format!("{r}.0 {r}.5")).collect()
}

fn parse_error(text: &str) -> String {
    SpinbotData::parse(text, "bad.txt").unwrap_err().to_string()
}

#[test]
fn parser_errors_name_file_line_column_and_problem() {
    assert_eq!(parse_error(""), "bad.txt:1:1: no data: the file is empty");
    assert_eq!(
        parse_error("# only\n\n# comments\n"),
        "bad.txt:3:1: no data: the file's 3 line(s) are all blank or comments (2 comment line(s))"
    );

    let eleven = rows()[..11].join("\n");
    assert_eq!(
        parse_error(&eleven),
        "bad.txt:12:1: expected 12 rows (q1..q3, qd1..qd3, qdd1..qdd3, u1..u3), found 11"
    );
    let fourteen = format!("{}\n  1 2\n3 4\n", rows().join("\n"));
    assert_eq!(
        parse_error(&fourteen),
        "bad.txt:13:3: expected 12 rows (q1..q3, qd1..qd3, qdd1..qdd3, u1..u3), found 14"
    );

    let mut short = rows();
    short[4] = "4.0".to_owned();
    assert_eq!(
        parse_error(&format!("# header\n{}", short.join("\n"))),
        "bad.txt:6:4: row 5 (qd2) has 1 values, expected 2 as in row 1 (q1)"
    );
    let mut long = rows();
    long[9] = "9.0 9.5  9.9 10".to_owned();
    assert_eq!(
        parse_error(&long.join("\n")),
        "bad.txt:10:10: row 10 (u1) has 4 values, expected 2 as in row 1 (q1)"
    );

    let mut word = rows();
    word[2] = "2.0 2.5x".to_owned();
    assert_eq!(
        parse_error(&word.join("\n")),
        "bad.txt:3:5: `2.5x` is not a number"
    );
    for (token, column) in [("NaN", 5), ("-inf", 5), ("1e400", 5)] {
        let mut bad = rows();
        bad[7] = format!("7.0 {token}");
        assert_eq!(
            parse_error(&bad.join("\n")),
            format!("bad.txt:8:{column}: `{token}` is NaN or infinite; every value must be finite")
        );
    }

    // A comment after values is named as such, on any row.
    for row in [0, 3] {
        let mut commented = rows();
        commented[row] = format!("{row}.0 {row}.5  # a note");
        assert_eq!(
            parse_error(&commented.join("\n")),
            format!(
                "bad.txt:{}:10: `#` after values: a comment must be a line of its own (a line \
                 whose first non-blank character is `#`)",
                row + 1
            )
        );
    }
    // Stray NUL bytes after the twelve rows are named, not counted as a row.
    let nul = format!("{}\n\0\0\0", rows().join("\n"));
    let err = parse_error(&nul);
    assert!(
        err.starts_with("bad.txt:13:1: `[U+0000][U+0000][U+0000]` is not a number")
            && err.contains("U+0000 is"),
        "{err}"
    );

    let mut fortran = rows();
    fortran[0] = "1.0D-03 -2.5d+01".to_owned();
    let data = SpinbotData::parse(&fortran.join("\n"), "f.txt").unwrap();
    assert_eq!(data.q()[0], vec![1e-3, -25.0]);
}

#[test]
fn truth_header_errors_and_round_trip() {
    let body = rows().join("\n");
    let with = |header: &str| format!("# a comment\n{header}\n{body}");
    let data =
        SpinbotData::parse(&with("# truth m1=2 m2=1.5 g=9.81 noise_u=0.1"), "t.txt").unwrap();
    let truth = data.truth().unwrap();
    assert_eq!(
        (truth.parameters.m1, truth.parameters.m2, truth.parameters.g),
        (2.0, 1.5, 9.81)
    );
    assert_eq!((truth.noise_q, truth.noise_u), (None, Some(0.1)));
    // "# truthful" is an ordinary comment.
    assert!(
        SpinbotData::parse(&with("# truthful remark"), "t.txt")
            .unwrap()
            .truth()
            .is_none()
    );

    let cases = [
        // A missing key is the line's problem: the column of its `#`.
        (
            "# truth m1=2 g=9.81",
            3,
            "bad `# truth` header: `m2` is missing",
        ),
        // Every other problem points at its pair.
        (
            "# truth m1=2 m2=1 g=9.81 mass=3",
            28,
            "bad `# truth` header: unknown key `mass` (known: m1, m2, g, I2, b1, b2, b3, fc1, \
             fc2, fc3, noise_q, noise_qd, noise_u)",
        ),
        (
            "# truth m1=2 m1=3 m2=1 g=9.81",
            16,
            "bad `# truth` header: `m1` given twice",
        ),
        (
            "# truth m1=2 m2 g=9.81",
            16,
            "bad `# truth` header: `m2` is not key=value",
        ),
        (
            "# truth m1=two m2=1 g=9.81",
            11,
            "bad `# truth` header: m1: `two` is not a number",
        ),
        (
            "# truth m1=2 m2=1 g=9.81 I2=-0.2",
            28,
            "bad `# truth` header: `I2=-0.2`: I2 is an inertia and must be positive",
        ),
        (
            "# truth m1=2 m2=1 g=9.81 fc2=-1",
            28,
            "bad `# truth` header: `fc2=-1`: fc2 is a friction torque and cannot be negative",
        ),
    ];
    for (header, column, message) in cases {
        assert_eq!(
            SpinbotData::parse(&with(&format!("  {header}")), "t.txt")
                .unwrap_err()
                .to_string(),
            format!("t.txt:2:{column}: {message}")
        );
    }
    let twice = format!("# truth m1=2 m2=1 g=9.81\n# truth m1=2 m2=1 g=9.81\n{body}");
    assert_eq!(
        parse_error(&twice),
        "bad.txt:2:1: bad `# truth` header: a second `# truth` line"
    );
}
