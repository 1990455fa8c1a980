//! The extended model of Problem 2.1 f ("how would you improve the model"):
//! the homework's features plus a rotational inertia about joint 2 and
//! viscous and Coulomb friction in every joint, fitted like the homework's
//! model and measured against it joint by joint.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::*;

/// Number of parameters of the extended model.
pub const EXTENDED_PARAMETERS: usize = 10;

/// Names of the extended model's parameters: the homework's θ, a rotational
/// inertia I2 about joint 2 that does not move with q3 (link, motor), a
/// viscous friction coefficient per joint and a Coulomb friction force or
/// torque per joint.
pub const EXTENDED_NAMES: [&str; EXTENDED_PARAMETERS] = [
    "m1 + m2",
    "m2",
    "(m1 + m2) g",
    "I2",
    "b1",
    "b2",
    "b3",
    "fc1",
    "fc2",
    "fc3",
];

/// `sign(x)`, 0 at 0 (NumPy's `sign`): the direction Coulomb friction opposes.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The stacked system of the extended model (2.1 f, "how would you improve
/// it"): Φ of [`stacked_system`] with seven more columns,
///
/// `u1 = θ1 q̈1 + θ3 + b1 q̇1 + fc1 sign(q̇1)`,
/// `u2 = θ2 (2 q̇3 q̇2 q3 + q3² q̈2) + I2 q̈2 + b2 q̇2 + fc2 sign(q̇2)`,
/// `u3 = θ2 (q̈3 − q3 q̇2²) + b3 q̇3 + fc3 sign(q̇3)`, rows grouped by joint as before.
///
/// Coulomb friction on joint 1 is told apart from gravity only where q̇1
/// changes sign: while it keeps one sign, `fc1 sign(q̇1)` is a constant force
/// like `(m1 + m2) g`.
pub fn extended_system(data: &SpinbotData) -> (DMatrix<f64>, DVector<f64>) {
    let n = data.len();
    let (basic, u) = stacked_system(data);
    let mut phi = basic.resize_horizontally(EXTENDED_PARAMETERS, 0.0);
    for k in 0..n {
        phi[(n + k, 3)] = data.qdd()[1][k];
        for j in 0..3 {
            let qd = data.qd()[j][k];
            phi[(j * n + k, 4 + j)] = qd;
            phi[(j * n + k, 7 + j)] = sign(qd);
        }
    }
    (phi, u)
}

/// The extended model's fit, to show what richer features buy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExtendedModel {
    /// Number of parameters, [`EXTENDED_PARAMETERS`].
    pub parameters: usize,
    /// [`EXTENDED_NAMES`].
    pub theta_names: [&'static str; EXTENDED_PARAMETERS],
    /// Learned parameters (kg, kg, N, kg m², N s/m, N m s/rad, N s/m, N, N m, N).
    pub theta: Vec<f64>,
    /// Their standard errors, with one residual variance per equation.
    pub theta_std_error: Vec<f64>,
    /// RMSE per joint.
    pub rmse: [f64; 3],
    /// R² per joint.
    pub r2: [f64; 3],
    /// Lag-1 autocorrelation of the residuals per joint.
    pub residual_autocorrelation: [f64; 3],
    /// Per joint: the residual is still positively correlated in time
    /// ([`ResidualKind::Systematic`] against the homework's band).
    pub residual_systematic: [bool; 3],
    /// Some joint's residual is still [`ResidualKind::Systematic`].
    pub any_residual_systematic: bool,
    /// m1 = θ1 − θ2 of the extended model, kg.
    pub m1: f64,
    /// m2 = θ2 of the extended model, kg.
    pub m2: f64,
    /// g = θ3 / θ1 of the extended model, m/s².
    pub g: f64,
    /// Standard error of m1 (first-order propagation, as for the homework's model), kg.
    pub m1_std_error: f64,
    /// Standard error of m2, kg.
    pub m2_std_error: f64,
    /// Standard error of g, m/s².
    pub g_std_error: f64,
    /// The true parameters (an effect the file does not declare is 0); null without truth.
    pub truth: Option<Vec<f64>>,
    /// `(θ̂ − θ) / θ` per parameter, null where θ = 0; null without truth.
    pub truth_relative_error: Option<Vec<Option<f64>>>,
    /// `(θ̂ − θ) / se` per parameter; null without truth.
    pub truth_deviation: Option<Vec<f64>>,
    /// How well these recover the truth; null without truth.
    pub truth_recovery: Option<truth::TruthRecovery>,
    /// m2 with its standard error from the u2 equation alone (its four
    /// columns: m2's feature, I2, b2, fc2), kg; null when u2 alone does not
    /// identify them.
    pub m2_from_u2: Option<(f64, f64)>,
    /// The same from the u3 equation alone (m2's feature, b3, fc3), kg.
    pub m2_from_u3: Option<(f64, f64)>,
    /// Both single-equation fits exist and their m2 agree within
    /// [`AGREEMENT_STANDARD_ERRORS`] combined standard errors, the homework
    /// model's check of e).
    pub m2_consistent: bool,
    /// No mass [`below_zero`], g within tolerance and the two equations
    /// agree on m2 ([`Self::m2_consistent`]): the test of e), applied to
    /// these features.
    pub plausible: bool,
    /// Per joint: the extended model at least halves the unexplained
    /// variance 1 − R² ([`improves`]).
    pub improves: [bool; 3],
    /// It improves some joint.
    pub improves_any: bool,
}

/// Share of the homework model's unexplained variance 1 − R² that the
/// extended model must remove on a joint to count as an improvement there.
pub const IMPROVEMENT_SHARE: f64 = 0.5;

/// Below this unexplained variance 1 − R² a joint is fitted up to rounding
/// and has nothing left to improve.
pub const R2_ROUNDING: f64 = 1e-9;

/// Whether the extended model's `extended_r2` on a joint improves on the
/// homework's `basic_r2` there: the joint had something left to explain and
/// at least [`IMPROVEMENT_SHARE`] of it is gone.
pub fn improves(basic_r2: f64, extended_r2: f64) -> bool {
    basic_r2 < 1.0 - R2_ROUNDING && 1.0 - extended_r2 <= IMPROVEMENT_SHARE * (1.0 - basic_r2)
}

/// m2 and its standard error from equation `joint` (1 for u2, 2 for u3) of
/// the extended system alone: its rows, and the columns that are not zero on
/// them (m2's is column 1), fitted by [`least_squares`]. `None` when those
/// rows do not identify their columns.
fn m2_from_equation(phi: &DMatrix<f64>, u: &DVector<f64>, joint: usize) -> Option<(f64, f64)> {
    let n = phi.nrows() / 3;
    let rows = joint * n..(joint + 1) * n;
    let columns: Vec<usize> = (0..phi.ncols())
        .filter(|&c| rows.clone().any(|r| phi[(r, c)] != 0.0))
        .collect();
    let m2_column = columns.iter().position(|&c| c == 1)?;
    let block = DMatrix::from_fn(n, columns.len(), |r, c| phi[(rows.start + r, columns[c])]);
    let fit = least_squares(&block, &u.rows(rows.start, n).into_owned()).ok()?;
    Some((
        fit.theta[m2_column],
        fit.covariance[(m2_column, m2_column)].sqrt(),
    ))
}

/// Fits the extended model; `None` when the data do not identify its ten
/// parameters. `basic_r2` is the homework model's R² per joint and
/// `autocorrelation_threshold` its band of white residuals.
pub(super) fn extended_model(
    data: &SpinbotData,
    basic_r2: &[f64; 3],
    autocorrelation_threshold: f64,
) -> Option<ExtendedModel> {
    let (phi, u) = extended_system(data);
    let fit = least_squares(&phi, &u).ok()?;
    let [rmse, r2, rho] = joint_metrics(data.u(), &fit.residual);
    let improves: [bool; 3] = std::array::from_fn(|j| improves(basic_r2[j], r2[j]));
    let residual_systematic = rho
        .map(|r| ResidualKind::classify(r, autocorrelation_threshold) == ResidualKind::Systematic);
    let grouped = fit.grouped_covariance(&joint_rows(data.len()));
    let theta_std_error = grouped.std_errors();
    let (recovered, recovered_se) = constants_with_std_errors(
        &Vector3::new(fit.theta[0], fit.theta[1], fit.theta[2]),
        &grouped.covariance.fixed_view::<3, 3>(0, 0).into_owned(),
    );
    let m2_from_u2 = m2_from_equation(&phi, &u, 1);
    let m2_from_u3 = m2_from_equation(&phi, &u, 2);
    let m2_consistent = match (m2_from_u2, m2_from_u3) {
        (Some((a, sa)), Some((b, sb))) => {
            (a - b).abs() <= AGREEMENT_STANDARD_ERRORS * (sa * sa + sb * sb).sqrt()
        }
        _ => false,
    };
    let plausible = !below_zero(recovered.m1, recovered_se[0])
        && !below_zero(recovered.m2, recovered_se[1])
        && gravity_plausible(recovered.g)
        && m2_consistent;
    let theta: Vec<f64> = fit.theta.iter().copied().collect();
    let check = data
        .truth()
        .map(|t| truth::check_extended(t, &theta, &theta_std_error));
    Some(ExtendedModel {
        m1: recovered.m1,
        m2: recovered.m2,
        g: recovered.g,
        m1_std_error: recovered_se[0],
        m2_std_error: recovered_se[1],
        g_std_error: recovered_se[2],
        m2_from_u2,
        m2_from_u3,
        m2_consistent,
        plausible,
        parameters: EXTENDED_PARAMETERS,
        theta_names: EXTENDED_NAMES,
        truth: check.as_ref().map(|c| c.truth.clone()),
        truth_relative_error: check.as_ref().map(|c| c.relative_error.clone()),
        truth_recovery: check.as_ref().map(|c| c.recovery.clone()),
        truth_deviation: check.map(|c| c.deviation),
        theta,
        theta_std_error,
        rmse,
        r2,
        residual_autocorrelation: rho,
        residual_systematic,
        any_residual_systematic: residual_systematic.contains(&true),
        improves,
        improves_any: improves.contains(&true),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_improvement_halves_what_is_left_to_explain() {
        assert!(improves(0.8, 0.9));
        assert!(improves(0.8, 0.95));
        assert!(!improves(0.8, 0.85));
        // A joint fitted up to rounding has nothing to improve.
        assert!(!improves(1.0, 1.0));
        assert!(!improves(0.9, f64::NAN));
    }
}
