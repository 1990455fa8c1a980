//! What a simulated file's ground truth explains about the homework model's
//! errors (the section after 2.1 f).
//!
//! The robot's forces are the homework's model plus the terms it leaves out,
//! `U = Φ θ + Σ_e d_e + ε`: `d_e` stacks one omitted term (`I2 q̈2` in the rows
//! of u2, `b_j q̇_j` or `fc_j sign(q̇_j)` in those of u_j) evaluated on the
//! logged samples, `ε` the sensor noise, the noise of the differentiated
//! accelerations and the sampling. Least squares is linear in `U`, so
//! `θ̂ − θ = Σ_e Φ⁺ d_e + Φ⁺ ε` exactly: the bias an effect causes is the
//! homework model fitted to that effect alone
//! ([`LeastSquaresFit::coefficients_of`]). The single-equation fits of m2
//! split the same way. What the declared effects do not explain is the rest,
//! to be compared with the standard errors.

use nalgebra::DVector;
use serde::Serialize;

use super::{EXTENDED_PARAMETERS, LeastSquaresFit, fit_one, sign, theta_of};
use crate::spinbot::data::{SpinbotData, SpinbotParameters, Truth};
use crate::stats::{mean, rms};

/// One effect of the robot that the homework's model leaves out, and the
/// error it causes in the homework's fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OmittedEffect {
    /// Its key in the `# truth` header (`I2`, `b1` … `b3`, `fc1` … `fc3`).
    pub key: &'static str,
    /// The joint whose equation holds the term, 1 to 3.
    pub joint: usize,
    /// Its true size, in `unit`.
    pub value: f64,
    /// Unit of `value`.
    pub unit: &'static str,
    /// Root mean square of the term over the logged samples, in u_j's unit.
    pub rms: f64,
    /// `rms` relative to the root mean square of the logged u_j.
    pub share_of_rms: f64,
    /// Mean of the term over the logged samples, in u_j's unit.
    pub mean: f64,
    /// `Φ⁺ d_e`: its contribution to `θ̂ − θ`, in kg for `m1 + m2` and `m2`, in N for `(m1 + m2) g`.
    pub theta_bias: [f64; 3],
    /// Its contribution to the errors of m1, m2 (kg) and g (m/s², to first order).
    pub bias: [f64; 3],
    /// `bias` in standard errors of the learned m1, m2, g.
    pub bias_in_std_errors: [f64; 3],
    /// Its contribution to the errors of m2 fitted to u2 alone and to u3 alone, kg.
    pub m2_single_bias: [f64; 2],
}

/// The homework model's errors on a file with ground truth, split by cause.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthExplanation {
    /// The declared constants.
    pub truth: SpinbotParameters,
    /// Every effect the file declares, in header order.
    pub effects: Vec<OmittedEffect>,
    /// Learned minus true m1, m2 (kg) and g (m/s²).
    pub error: [f64; 3],
    /// `error` in standard errors.
    pub error_in_std_errors: [f64; 3],
    /// The effects' contributions summed.
    pub effects_sum: [f64; 3],
    /// `error − effects_sum`: sensor noise, the differentiated accelerations,
    /// the sampling (and, for g, the second-order terms).
    pub rest: [f64; 3],
    /// `rest` in standard errors.
    pub rest_in_std_errors: [f64; 3],
    /// Learned minus true m2 of the fits to u2 alone and to u3 alone, kg.
    pub m2_single_error: [f64; 2],
    /// Their part the effects do not explain, kg.
    pub m2_single_rest: [f64; 2],
}

/// What the homework's fit gave, as the explanation needs it.
pub(super) struct Learned<'a> {
    /// The stacked features Φ of the homework's model.
    pub phi: &'a nalgebra::DMatrix<f64>,
    /// The least-squares fit of Φ θ ≈ U.
    pub fit: &'a LeastSquaresFit,
    /// Recovered m1, m2, g.
    pub constants: SpinbotParameters,
    /// Their standard errors.
    pub std_error: [f64; 3],
    /// m2 fitted to u2 alone and to u3 alone.
    pub m2_single: [f64; 2],
}

/// The kinds of omitted effect.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Inertia,
    Viscous,
    Coulomb,
}

/// Every effect a `# truth` header can declare: key, joint (0-based), kind,
/// unit.
const EFFECTS: [(&str, usize, Kind, &str); 7] = [
    ("I2", 1, Kind::Inertia, "kg m²"),
    ("b1", 0, Kind::Viscous, "N s/m"),
    ("b2", 1, Kind::Viscous, "N m s/rad"),
    ("b3", 2, Kind::Viscous, "N s/m"),
    ("fc1", 0, Kind::Coulomb, "N"),
    ("fc2", 1, Kind::Coulomb, "N m"),
    ("fc3", 2, Kind::Coulomb, "N"),
];

/// The true parameters of the extended model ([`super::EXTENDED_NAMES`]);
/// an effect the file does not declare is zero.
pub(super) fn extended_truth(truth: &Truth) -> [f64; EXTENDED_PARAMETERS] {
    let theta = theta_of(&truth.parameters);
    let mut values = [0.0; EXTENDED_PARAMETERS];
    values[..3].copy_from_slice(theta.as_slice());
    for (slot, (key, ..)) in EFFECTS.iter().enumerate() {
        values[3 + slot] = truth.value(key).unwrap_or(0.0);
    }
    values
}

/// Errors of m1, m2 and g (to first order) caused by an error `d` of θ
/// around the true θ of `p`: `m1 = θ1 − θ2`, `m2 = θ2`,
/// `g = θ3 / θ1 ≈ g + (δθ3 − g δθ1) / θ1`.
fn constants_error(p: &SpinbotParameters, d: &DVector<f64>) -> [f64; 3] {
    let theta1 = p.m1 + p.m2;
    [d[0] - d[1], d[1], (d[2] - p.g * d[0]) / theta1]
}

/// Splits the homework model's errors on `data` by the effects `truth` declares.
pub(super) fn explain(
    truth: &Truth,
    data: &SpinbotData,
    learned: &Learned<'_>,
) -> TruthExplanation {
    let n = data.len();
    let p = truth.parameters;
    let column = |j: usize| -> Vec<f64> {
        learned
            .phi
            .view((j * n, 1), (n, 1))
            .iter()
            .copied()
            .collect()
    };
    let m2_features = [column(1), column(2)];
    let mut effects = Vec::new();
    for &(key, joint, kind, unit) in &EFFECTS {
        let Some(value) = truth.value(key) else {
            continue;
        };
        let term_values: Vec<f64> = (0..n)
            .map(|k| {
                value
                    * match kind {
                        Kind::Inertia => data.qdd()[joint][k],
                        Kind::Viscous => data.qd()[joint][k],
                        Kind::Coulomb => sign(data.qd()[joint][k]),
                    }
            })
            .collect();
        let mut d = DVector::zeros(3 * n);
        d.rows_mut(joint * n, n).copy_from_slice(&term_values);
        let theta_bias = learned.fit.coefficients_of(&d);
        let bias = constants_error(&p, &theta_bias);
        let m2_single_bias = std::array::from_fn(|i| {
            if joint == i + 1 {
                fit_one(&m2_features[i], &term_values).0
            } else {
                0.0
            }
        });
        let term_rms = rms(term_values.iter().copied());
        effects.push(OmittedEffect {
            key,
            joint: joint + 1,
            value,
            unit,
            rms: term_rms,
            share_of_rms: term_rms / rms(data.u()[joint].iter().copied()),
            mean: mean(&term_values),
            theta_bias: [theta_bias[0], theta_bias[1], theta_bias[2]],
            bias,
            bias_in_std_errors: std::array::from_fn(|i| bias[i] / learned.std_error[i]),
            m2_single_bias,
        });
    }
    let c = &learned.constants;
    let error = [c.m1 - p.m1, c.m2 - p.m2, c.g - p.g];
    let effects_sum: [f64; 3] =
        std::array::from_fn(|i| effects.iter().map(|e| e.bias[i]).sum::<f64>());
    let rest: [f64; 3] = std::array::from_fn(|i| error[i] - effects_sum[i]);
    let m2_single_error = learned.m2_single.map(|m| m - p.m2);
    let m2_single_rest = std::array::from_fn(|i| {
        m2_single_error[i] - effects.iter().map(|e| e.m2_single_bias[i]).sum::<f64>()
    });
    TruthExplanation {
        truth: p,
        error,
        error_in_std_errors: std::array::from_fn(|i| error[i] / learned.std_error[i]),
        effects_sum,
        rest,
        rest_in_std_errors: std::array::from_fn(|i| rest[i] / learned.std_error[i]),
        m2_single_error,
        m2_single_rest,
        effects,
    }
}

/// The extended model's parameters against the truth: relative errors
/// (`None` where the truth is zero) and deviations in standard errors.
pub(super) struct ExtendedCheck {
    pub truth: Vec<f64>,
    pub relative_error: Vec<Option<f64>>,
    pub deviation: Vec<f64>,
}

/// How far the extended model's `theta` (standard errors `se`) lies from the truth.
pub(super) fn check_extended(truth: &Truth, theta: &[f64], se: &[f64]) -> ExtendedCheck {
    let values = extended_truth(truth);
    let relative_error: Vec<Option<f64>> = values
        .iter()
        .zip(theta)
        .map(|(t, v)| (*t != 0.0).then(|| (v - t) / t))
        .collect();
    let deviation: Vec<f64> = values
        .iter()
        .zip(theta)
        .zip(se)
        .map(|((t, v), s)| (v - t) / s)
        .collect();
    ExtendedCheck {
        truth: values.to_vec(),
        relative_error,
        deviation,
    }
}
