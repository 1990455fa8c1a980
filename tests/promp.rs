//! ProMP (Problem 2.2 f–i): basis, fit, conditioning and sampling on the
//! course's 45 demonstrations (their agreement with the course's own file is
//! checked in `imitation_reference.rs`).

use approx::{abs_diff_eq, assert_abs_diff_eq, assert_relative_eq};
use nalgebra::{DMatrix, DVector};
use rlbook::course::imitation::{DemoSet, multi_demos};
use rlbook::course::numpy::RandomState;
use rlbook::promp::{At, ProMp, ProMpBasis, ProMpError, fit_weights, homework};

fn rmse(promp_basis: &ProMpBasis, weights: &DMatrix<f64>, demos: &DemoSet) -> (f64, f64) {
    let fitted = promp_basis.phi() * weights;
    let n_t = demos.t.len() as f64;
    let mut total = 0.0;
    let mut worst: f64 = 0.0;
    for (i, q) in demos.q.iter().enumerate() {
        let sq: f64 = q
            .iter()
            .enumerate()
            .map(|(k, y)| (fitted[(k, i)] - y).powi(2))
            .sum();
        total += sq;
        worst = worst.max((sq / n_t).sqrt());
    }
    ((total / (n_t * demos.q.len() as f64)).sqrt(), worst)
}

#[test]
fn basis_rows_sum_to_one_and_centres_are_numpy_linspace() {
    let demos = multi_demos();
    for n in [30, 20, 10] {
        let basis = ProMpBasis::homework(&demos.t, n).unwrap();
        assert_eq!(basis.phi().shape(), (1499, n));
        for row in basis.phi().row_iter() {
            assert_abs_diff_eq!(row.sum(), 1.0, epsilon = 1e-14);
            assert!(row.iter().all(|&p| (0.0..=1.0).contains(&p)));
        }
        let c = basis.centres();
        let t_end = demos.t[1498];
        assert_eq!(c[0], -2.0 * 0.2);
        assert_eq!(c[n - 1], t_end + 2.0 * 0.2);
        let step = (t_end + 0.8) / (n - 1) as f64;
        assert!(
            c.windows(2)
                .all(|w| abs_diff_eq!(w[1] - w[0], step, epsilon = 1e-14))
        );
    }
    // Off the grid, even where every exponential underflows, rows still sum to one.
    let basis = ProMpBasis::homework(&demos.t, 30).unwrap();
    for t in [-1.0, 1.2345, 50.0] {
        let row = basis.row_at(t);
        assert!(abs_diff_eq!(row.sum(), 1.0, epsilon = 1e-14), "t = {t}");
    }
    // Far right, the last function carries everything.
    assert_abs_diff_eq!(basis.row_at(50.0)[29], 1.0, epsilon = 1e-12);
}

#[test]
fn basis_value_matches_the_formula() {
    let t = [0.0, 1.0, 2.0];
    let basis = ProMpBasis::new(&t, 3, 0.5).unwrap();
    // centres linspace(-1, 3, 3) = [-1, 1, 3]; at t = 1 the raw values are
    // [e^-8, 1, e^-8] with 2b² = 0.5.
    let e = (-8.0f64).exp();
    let row = basis.row(1).unwrap();
    assert_abs_diff_eq!(row[1], 1.0 / (1.0 + 2.0 * e), epsilon = 1e-15);
    assert_abs_diff_eq!(row[0], e / (1.0 + 2.0 * e), epsilon = 1e-15);
    assert_eq!(basis.row(3), None);
}

/// Measured (QR solver, `cargo test --test promp -- --nocapture`):
/// N = 30: RMSE 7.07e-3, worst demo 1.13e-2; N = 20: 4.24e-2, 1.11e-1;
/// N = 10: 0.530, 0.555 rad. The bounds sit just above these; N = 10 must
/// also stay bad (it cannot represent the 2 Hz oscillation).
#[test]
fn fit_reproduces_demos_within_measured_bounds() {
    let demos = multi_demos();
    let bounds = [(30, 7.5e-3, 1.2e-2), (20, 4.5e-2, 0.12), (10, 0.56, 0.58)];
    let mut previous = 0.0;
    for (n, rmse_bound, worst_bound) in bounds {
        let basis = ProMpBasis::homework(&demos.t, n).unwrap();
        let w = fit_weights(&basis, &demos).unwrap();
        let (rmse, worst) = rmse(&basis, &w, &demos);
        println!("N = {n}: RMSE {rmse:.3e}, worst demo {worst:.3e}");
        assert!(rmse < rmse_bound, "N = {n}: RMSE {rmse}");
        assert!(worst < worst_bound, "N = {n}: worst {worst}");
        assert!(rmse > previous, "fewer basis functions must fit worse");
        previous = rmse;
    }
    assert!(previous > 0.4, "N = 10 should not follow the oscillation");
}

#[test]
fn qr_weights_are_least_squares_optimal_and_match_svd() {
    let demos = multi_demos();
    let basis = ProMpBasis::homework(&demos.t, 30).unwrap();
    let phi = basis.phi();
    let y = DMatrix::from_fn(1499, 45, |k, i| demos.q[i][k]);
    let w = fit_weights(&basis, &demos).unwrap();
    // Optimality: the residual is orthogonal to the columns of Φ.
    let grad = phi.transpose() * (phi * &w - &y);
    println!("max |Φᵀ r| (QR) = {:e}", grad.amax());
    assert!(grad.amax() < 1e-9, "{}", grad.amax());
    // An SVD solve (cutoff far below σ_min = 1.3e-5) gives the same trajectories.
    let w_svd = phi.clone().svd(true, true).solve(&y, 1e-12).unwrap();
    let traj_diff = (phi * &w_svd - phi * &w).amax();
    println!("QR vs SVD: trajectories {traj_diff:e}");
    assert!(traj_diff < 1e-9);
    // QR finds the weights the SVD finds (|w| up to 5e3, agreement 5e-8); the
    // normal equations (cond(ΦᵀΦ) ≈ 4e11) miss them by 0.08 although their
    // trajectories still agree to 5e-7. This is why the module uses QR.
    let weight_diff = (&w_svd - &w).amax();
    assert!(weight_diff < 1e-6, "{weight_diff}");
    let ptp = phi.transpose() * phi;
    let w_ne = ptp.cholesky().unwrap().solve(&(phi.transpose() * &y));
    let ne_diff = (&w_ne - &w_svd).amax();
    let ne_traj = (phi * &w_ne - phi * &w_svd).amax();
    println!("normal equations vs SVD: weights {ne_diff:e}, trajectories {ne_traj:e}");
    assert!(ne_diff > 1e-3 && ne_traj < 1e-5);
}

#[test]
fn gaussian_over_weights_is_sample_mean_and_ddof1_covariance() {
    let t: Vec<f64> = (0..5).map(|k| k as f64).collect();
    let basis = ProMpBasis::new(&t, 2, 1.0).unwrap();
    let w = DMatrix::from_column_slice(2, 3, &[1.0, 0.0, 2.0, 1.0, 3.0, 5.0]);
    let p = ProMp::from_weights(basis, &w).unwrap();
    assert_abs_diff_eq!(p.mean(), &DVector::from_element(2, 2.0), epsilon = 1e-15);
    // deviations (-1,-2), (0,-1), (1,3): Σ = [[2, 5], [5, 14]] / 2
    let expected = DMatrix::from_row_slice(2, 2, &[1.0, 2.5, 2.5, 7.0]);
    assert_abs_diff_eq!(p.cov(), &expected, epsilon = 1e-15);
}

#[test]
fn std_trajectory_is_the_diagonal_of_phi_sigma_phi_t() {
    let demos = multi_demos();
    let p = ProMp::imitate(ProMpBasis::homework(&demos.t, 10).unwrap(), &demos).unwrap();
    let std = p.std_trajectory();
    for k in [0, 700, 1150, 1498] {
        let phi = p.basis().row(k).unwrap();
        let var = (phi.transpose() * p.cov() * &phi)[(0, 0)];
        assert_abs_diff_eq!(std[k], var.sqrt(), epsilon = 1e-12);
    }
}

#[test]
fn conditioning_hits_the_via_point_with_the_expected_variance() {
    let demos = multi_demos();
    let prior = ProMp::imitate(ProMpBasis::homework(&demos.t, 30).unwrap(), &demos).unwrap();
    let (y_star, var) = (3.0, 2e-4);
    let cond = prior
        .condition_position(At::Index(1150), y_star, var)
        .unwrap();
    let (m0, s0) = prior.marginal(At::Index(1150)).unwrap();
    let (m1, s1) = cond.marginal(At::Index(1150)).unwrap();
    let v0 = s0 * s0;
    // Scalar Gaussian update at the via point.
    let expected_mean = m0 + v0 / (v0 + var) * (y_star - m0);
    let expected_var = v0 * var / (v0 + var);
    println!(
        "via: mean {m1} (expected {expected_mean}), var {} (expected {expected_var})",
        s1 * s1
    );
    assert_abs_diff_eq!(m1, expected_mean, epsilon = 1e-6);
    assert_relative_eq!(s1 * s1, expected_var, max_relative = 1e-6);
    // The conditioned covariance is symmetric to the last bit and PSD up to round-off.
    assert_eq!(cond.cov(), &cond.cov().transpose());
    let eig = cond.cov().clone().symmetric_eigenvalues();
    assert!(eig.min() > -1e-14 * eig.max(), "{}", eig.min());
    // Conditioning by time on the grid point is the same as by index.
    let by_time = prior
        .condition_position(At::Time(demos.t[1150]), y_star, var)
        .unwrap();
    assert_abs_diff_eq!(
        by_time.mean(),
        cond.mean(),
        epsilon = 1e-9 * cond.mean().amax()
    );
    // An uninformative observation changes nothing.
    let vague = prior
        .condition_position(At::Index(1150), y_star, 1e30)
        .unwrap();
    assert_abs_diff_eq!(vague.mean(), prior.mean(), epsilon = 1e-9);
}

#[test]
fn conditioning_twice_equals_once_with_half_the_variance() {
    let t: Vec<f64> = (0..50).map(|k| k as f64 * 0.02).collect();
    let basis = ProMpBasis::new(&t, 6, 0.15).unwrap();
    let a = DMatrix::from_fn(6, 6, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
    let cov = &a * a.transpose() + DMatrix::identity(6, 6) * 0.1;
    let p = ProMp::new(basis, DVector::from_fn(6, |i, _| i as f64), cov).unwrap();
    let twice = p
        .condition_position(At::Index(20), 1.5, 0.01)
        .unwrap()
        .condition_position(At::Index(20), 1.5, 0.01)
        .unwrap();
    let once = p.condition_position(At::Index(20), 1.5, 0.005).unwrap();
    assert_abs_diff_eq!(twice.mean(), once.mean(), epsilon = 1e-10);
    assert_abs_diff_eq!(twice.cov(), once.cov(), epsilon = 1e-10);
}

#[test]
fn sampling_works_on_a_singular_covariance() {
    let t: Vec<f64> = (0..20).map(|k| k as f64 * 0.05).collect();
    let basis = ProMpBasis::new(&t, 4, 0.2).unwrap();
    // Rank one, with round-off that makes the zero eigenvalues ±1e-17.
    let v = DVector::from_column_slice(&[1.0, -2.0, 0.5, 3.0]) / 3.0;
    let cov = &v * v.transpose();
    assert!(cov.clone().cholesky().is_none(), "v vᵀ must be singular");
    let mean = DVector::from_element(4, 1.0);
    let p = ProMp::new(basis, mean.clone(), cov).unwrap();
    let mut rs = RandomState::new(3);
    let samples = p.sample(200, &mut || rs.standard_normal()).unwrap();
    assert_eq!(samples.len(), 200);
    let mut spread: f64 = 0.0;
    for w in &samples {
        let d = w - &mean;
        // Every sample lies on the line μ + s v.
        let s = d.dot(&v) / v.norm_squared();
        assert_abs_diff_eq!(d, &v * s, epsilon = 1e-12);
        spread = spread.max(s.abs());
    }
    assert!(spread > 1.0, "samples should spread along v");
    // And the homework's conditioned covariance (a negative eigenvalue of
    // about -3e-9 from round-off) samples finite trajectories.
    let demos = multi_demos();
    let prior = ProMp::imitate(ProMpBasis::homework(&demos.t, 30).unwrap(), &demos).unwrap();
    let cond = prior
        .condition_position(At::Index(1150), 3.0, 2e-4)
        .unwrap();
    let trajectories = cond
        .sample_trajectories(10, &mut || rs.standard_normal())
        .unwrap();
    assert!(trajectories.iter().flatten().all(|y| y.is_finite()));
}

#[test]
fn sample_moments_approach_the_target() {
    let t: Vec<f64> = (0..10).map(|k| k as f64 * 0.1).collect();
    let basis = ProMpBasis::new(&t, 3, 0.3).unwrap();
    let mean = DVector::from_column_slice(&[1.0, -0.5, 2.0]);
    let cov = DMatrix::from_row_slice(3, 3, &[2.0, 0.6, -0.3, 0.6, 1.0, 0.2, -0.3, 0.2, 0.5]);
    let p = ProMp::new(basis, mean.clone(), cov.clone()).unwrap();
    let mut rs = RandomState::new(42);
    let n = 40_000;
    let samples = p.sample(n, &mut || rs.standard_normal()).unwrap();
    let m = samples.iter().fold(DVector::zeros(3), |a, w| a + w) / n as f64;
    let c = samples.iter().fold(DMatrix::zeros(3, 3), |a, w| {
        a + (w - &m) * (w - &m).transpose()
    }) / (n - 1) as f64;
    println!(
        "mean error {:e}, cov error {:e}",
        (&m - &mean).amax(),
        (&c - &cov).amax()
    );
    // Standard errors: sqrt(2/n) ≈ 7e-3 for the mean, ≈ 1.4e-2 for Σ_11; 4σ bounds.
    assert_abs_diff_eq!(m, mean, epsilon = 0.03);
    assert_abs_diff_eq!(c, cov, epsilon = 0.06);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let demos = multi_demos();
    let basis = ProMpBasis::homework(&demos.t, 10).unwrap();
    let one = DemoSet {
        q: vec![demos.q[0].clone()],
        ..demos.clone()
    };
    assert_eq!(
        ProMp::imitate(basis.clone(), &one),
        Err(ProMpError::TooFewDemos(1))
    );
    let mut short = demos.clone();
    short.q[3].pop();
    assert!(matches!(
        ProMp::imitate(basis.clone(), &short),
        Err(ProMpError::DemoLength { demo: 3, .. })
    ));
    let mut shifted = demos.clone();
    shifted.t[5] += 0.001;
    assert_eq!(
        ProMp::imitate(basis.clone(), &shifted),
        Err(ProMpError::GridMismatch { index: 5 })
    );
    let p = ProMp::imitate(basis.clone(), &demos).unwrap();
    assert!(matches!(
        p.condition_position(At::Index(1499), 3.0, 2e-4),
        Err(ProMpError::IndexOutOfRange { .. })
    ));
    assert_eq!(
        p.condition_position(At::Index(0), 3.0, -1.0),
        Err(ProMpError::BadVariance(-1.0))
    );
    assert!(p.condition_position(At::Time(f64::NAN), 3.0, 1.0).is_err());
    let not_psd = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    let small = ProMpBasis::new(&[0.0, 1.0], 2, 0.5).unwrap();
    assert!(matches!(
        ProMp::new(small.clone(), DVector::zeros(2), not_psd),
        Err(ProMpError::NotPositiveSemidefinite { .. })
    ));
    let zero = ProMp::new(small, DVector::zeros(2), DMatrix::zeros(2, 2)).unwrap();
    assert_eq!(
        zero.condition_position(At::Index(0), 1.0, 0.0),
        Err(ProMpError::DegenerateConditioning)
    );
    assert!(
        ProMpError::RankDeficient
            .to_string()
            .contains("rank deficient")
    );
}

#[test]
fn homework_report_is_consistent() {
    let demos = multi_demos();
    let mut rs = RandomState::new(0);
    let r = homework(&demos, &mut || rs.standard_normal()).unwrap();
    assert_eq!(r.basis.phi.len(), 30);
    assert!(r.basis.phi.iter().all(|c| c.len() == 1499));
    assert!(r.basis.max_row_sum_error < 1e-14);
    assert_eq!([r.n30.n_basis, r.n20.n_basis, r.n10.n_basis], [30, 20, 10]);
    assert!(r.n30.rmse < r.n20.rmse && r.n20.rmse < r.n10.rmse);
    // The demonstrations turn about every quarter second (2 Hz).
    assert!(
        abs_diff_eq!(r.demo_half_period, 0.25, epsilon = 0.02),
        "{}",
        r.demo_half_period
    );
    let c = &r.conditioning;
    // Index 1150 of the grid is t = 2.302 s.
    assert_abs_diff_eq!(c.t, 2.302, epsilon = 1e-12);
    // The posterior at the via point is surer than the prior and than the
    // observation (variance 2e-4) each alone.
    assert!(c.cond_std_at_via < c.prior_std_at_via);
    assert!(c.cond_std_at_via < 2e-4f64.sqrt());
    assert_abs_diff_eq!(c.cond_mean_at_via, 3.0, epsilon = 3.0 * c.cond_std_at_via);
    assert_eq!(c.samples.len(), 10);
    assert!(c.samples_max_dev_at_via < 4.0 * c.cond_std_at_via);
    assert!(
        c.cond_std
            .iter()
            .zip(&c.prior_std)
            .all(|(a, b)| *a <= b + 1e-9)
    );
    assert_eq!(c.n_samples, 10);
    // The via point lies above the prior mean, within one prior std.
    assert!(c.prior_z > 0.0 && c.prior_z <= 1.0, "z = {}", c.prior_z);
    // The conditioned covariance's negative eigenvalues are round-off.
    assert!(c.cond_min_eigenvalue.abs() < c.eigenvalue_roundoff_level);
    // Weights differ between solvers far more than trajectories do.
    let (wg, tg) = (
        r.n30.normal_equations_weight_gap.unwrap(),
        r.n30.normal_equations_trajectory_gap.unwrap(),
    );
    assert!(wg > 1e-3 && tg < 1e-5, "{wg} {tg}");
    // N = 30 keeps the movement's path length; N = 10 loses much of it.
    println!(
        "travel ratios {} {} {}",
        r.n30.travel_ratio, r.n20.travel_ratio, r.n10.travel_ratio
    );
    assert_abs_diff_eq!(r.n30.travel_ratio, 1.0, epsilon = 0.05);
    assert!(r.n10.travel_ratio < 0.8);
    // N = 10 errs by a quarter or more of the demonstrations' spread.
    assert!(r.n10.rmse / r.n10.spread >= 0.25);
}

#[test]
fn the_homework_s_facts_judge_its_fits_and_its_conditioning() {
    let mut rng = RandomState::new(0);
    let r = homework(&multi_demos(), &mut || rng.standard_normal()).unwrap();
    assert!(r.rmse_grows_steadily);
    // N = 30 reproduces the demonstrations, N = 20 only follows them, and
    // N = 10 is too coarse, with every shortcoming.
    assert!(r.n30.reproduces_closely && !r.n30.too_coarse && !r.n30.has_shortcoming);
    assert!(!r.n20.reproduces_closely && !r.n20.too_coarse && !r.n20.has_shortcoming);
    assert!(r.n10.too_coarse && !r.n10.reproduces_closely);
    assert!(r.n30.centres_resolve_oscillation && r.n20.centres_resolve_oscillation);
    assert!(!r.n10.centres_resolve_oscillation);
    assert!(r.n10.flattens_movement && r.n10.band_width_off && r.n10.has_shortcoming);
    let c = &r.conditioning;
    assert!(c.via_above_prior_mean && c.via_is_likely && c.via_is_plausible);
    assert!(c.observation_decides);
    assert!(c.narrows_far_from_via);
    assert!(c.samples_pass_via);
    assert_eq!(c.sample_sigmas, 3.0);
    // The full update at the via point is the scalar Gaussian product.
    assert!(c.cond_std_matches_formula);
    let relative =
        (c.cond_std_at_via - c.expected_cond_std_at_via).abs() / c.expected_cond_std_at_via;
    assert!(relative < 1e-7, "{relative}");
}
