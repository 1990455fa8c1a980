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
//! to be compared with the standard errors. The facts the chapter's wording
//! is chosen by are computed here too: which effect causes m2's error
//! ([`M2Cause`]) and g's ([`GravityCause`]), where a bias counts as notable
//! ([`NOTABLE_STANDARD_ERRORS`]), the signs of the stated numbers, and how
//! well the extended model recovers the truth ([`TruthRecovery`]).

use nalgebra::DVector;
use serde::Serialize;

use super::{
    AGREEMENT_STANDARD_ERRORS, EXTENDED_PARAMETERS, LeastSquaresFit, fit_one, sign, theta_of,
};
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
    /// `share_of_rms` in percent.
    pub share_of_rms_percent: f64,
    /// `share_of_rms` is finite: the logged u_j is not 0 throughout (nor
    /// so small that its square underflows).
    pub share_of_rms_defined: bool,
    /// `mean` is positive.
    pub mean_positive: bool,
    /// Its contribution to the errors of m1, m2 (kg) and g (m/s², to first order).
    pub bias: [f64; 3],
    /// Which entries of `bias` are positive.
    pub bias_positive: [bool; 3],
    /// `bias` in standard errors of the learned m1, m2, g.
    pub bias_in_std_errors: [f64; 3],
    /// Its contribution to the errors of m2 fitted to u2 alone and to u3 alone, kg.
    pub m2_single_bias: [f64; 2],
}

/// The effect that causes the largest error of m2, where it is notable and
/// lies in an equation that holds m2 (u2 or u3).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct M2Cause {
    /// The effect.
    pub effect: OmittedEffect,
    /// Its term lies in u2 (else in u3).
    pub in_u2: bool,
    /// Its error of m2 fitted to its equation alone, kg.
    pub single_bias: f64,
    /// `single_bias` is positive.
    pub single_bias_positive: bool,
    /// The error it gives m1 = θ1 − θ2 through θ2, the negative of its
    /// error of m2 (θ1 is fitted from u1 alone), kg.
    pub m1_share: f64,
    /// `m1_share` is positive.
    pub m1_share_positive: bool,
}

/// The effects on joint 1, the only ones in u1, which alone holds θ1 and
/// θ3, as the cause of the error of g.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GravityCause {
    /// The effects on joint 1 in header order: one or two, since a header
    /// declares at most b1 and fc1 there.
    pub effects: Vec<OmittedEffect>,
    /// There are two (b1 and fc1).
    pub two_effects: bool,
    /// Their shift of θ1 = m1 + m2 summed, kg.
    pub shift: f64,
    /// `shift` is positive.
    pub shift_positive: bool,
}

/// How many standard errors an effect's bias must exceed to be named as a
/// cause: below one it hides in the noise of the estimate.
pub const NOTABLE_STANDARD_ERRORS: f64 = 1.0;

/// The homework model's errors on a file with ground truth, split by cause.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthExplanation {
    /// The declared constants.
    pub truth: SpinbotParameters,
    /// Every effect the file declares, in header order.
    pub effects: Vec<OmittedEffect>,
    /// The file declares an effect beyond the homework's model.
    pub declares_effects: bool,
    /// The cause of m2's error ([`M2Cause`]); null when no effect in u2 or
    /// u3 causes a notable one.
    pub m2_cause: Option<M2Cause>,
    /// `m2_cause` is there.
    pub explains_m2: bool,
    /// The cause of g's error ([`GravityCause`]); null without an effect on
    /// joint 1, or when g's error and every effect's part of it are within
    /// [`NOTABLE_STANDARD_ERRORS`].
    pub g_cause: Option<GravityCause>,
    /// `g_cause` is there.
    pub explains_g: bool,
    /// The learned m1 is negative.
    pub learned_m1_negative: bool,
    /// Learned minus true m1, m2 (kg) and g (m/s²).
    pub error: [f64; 3],
    /// Which entries of `error` (and of `error_in_std_errors`) are positive.
    pub error_positive: [bool; 3],
    /// `error` in standard errors.
    pub error_in_std_errors: [f64; 3],
    /// The effects' contributions summed.
    pub effects_sum: [f64; 3],
    /// `error − effects_sum`: sensor noise, the differentiated accelerations,
    /// the sampling (and, for g, the second-order terms).
    pub rest: [f64; 3],
    /// Which entries of `rest` are positive.
    pub rest_positive: [bool; 3],
    /// `rest` in standard errors.
    pub rest_in_std_errors: [f64; 3],
    /// Per constant: `rest` exceeds [`AGREEMENT_STANDARD_ERRORS`] standard
    /// errors, more than the noise explains.
    pub rest_beyond_noise: [bool; 3],
    /// No constant's rest does.
    pub rest_within_noise: bool,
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
        let share_of_rms = term_rms / rms(data.u()[joint].iter().copied());
        let term_mean = mean(&term_values);
        effects.push(OmittedEffect {
            key,
            joint: joint + 1,
            value,
            unit,
            rms: term_rms,
            share_of_rms,
            share_of_rms_percent: 100.0 * share_of_rms,
            share_of_rms_defined: share_of_rms.is_finite(),
            mean: term_mean,
            mean_positive: term_mean > 0.0,
            theta_bias: [theta_bias[0], theta_bias[1], theta_bias[2]],
            bias,
            bias_positive: bias.map(|b| b > 0.0),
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
    let error_in_std_errors: [f64; 3] = std::array::from_fn(|i| error[i] / learned.std_error[i]);
    let rest_in_std_errors: [f64; 3] = std::array::from_fn(|i| rest[i] / learned.std_error[i]);
    let rest_beyond_noise = rest_in_std_errors.map(|z| z.abs() > AGREEMENT_STANDARD_ERRORS);
    let m2_cause = m2_cause(&effects);
    let g_cause = g_cause(&effects, error_in_std_errors[2]);
    TruthExplanation {
        truth: p,
        declares_effects: !effects.is_empty(),
        explains_m2: m2_cause.is_some(),
        m2_cause,
        explains_g: g_cause.is_some(),
        g_cause,
        learned_m1_negative: c.m1 < 0.0,
        error,
        error_positive: error.map(|e| e > 0.0),
        error_in_std_errors,
        effects_sum,
        rest,
        rest_positive: rest.map(|r| r > 0.0),
        rest_in_std_errors,
        rest_beyond_noise,
        rest_within_noise: !rest_beyond_noise.contains(&true),
        m2_single_error,
        m2_single_rest,
        effects,
    }
}

/// The effect with the largest contribution to the error of constant `i`
/// (m1, m2, g), in header order among equals.
fn largest(effects: &[OmittedEffect], i: usize) -> Option<&OmittedEffect> {
    effects
        .iter()
        .max_by(|a, b| a.bias[i].abs().total_cmp(&b.bias[i].abs()))
}

/// [`largest`] where its bias exceeds [`NOTABLE_STANDARD_ERRORS`].
fn notable(effects: &[OmittedEffect], i: usize) -> Option<&OmittedEffect> {
    largest(effects, i).filter(|e| e.bias_in_std_errors[i].abs() > NOTABLE_STANDARD_ERRORS)
}

/// The notable cause of m2's error, if it lies in u2 or u3 (the equations
/// that hold m2).
fn m2_cause(effects: &[OmittedEffect]) -> Option<M2Cause> {
    let e = notable(effects, 1)?;
    // Only u2 and u3 hold m2: `side` 0 is u2, 1 is u3.
    let side = e.joint.checked_sub(2)?;
    let single_bias = *e.m2_single_bias.get(side)?;
    let m1_share = -e.bias[1];
    Some(M2Cause {
        effect: e.clone(),
        in_u2: side == 0,
        single_bias,
        single_bias_positive: single_bias > 0.0,
        m1_share,
        m1_share_positive: m1_share > 0.0,
    })
}

/// The effects on joint 1 as the cause of g's error, where there are any
/// and either g's error (`g_error_in_std_errors`) or some effect's part of
/// it is notable.
fn g_cause(effects: &[OmittedEffect], g_error_in_std_errors: f64) -> Option<GravityCause> {
    let on_joint_1: Vec<OmittedEffect> = effects.iter().filter(|e| e.joint == 1).cloned().collect();
    let notable_error = g_error_in_std_errors.abs() > NOTABLE_STANDARD_ERRORS;
    if on_joint_1.is_empty() || !(notable_error || notable(effects, 2).is_some()) {
        return None;
    }
    let shift: f64 = on_joint_1.iter().map(|e| e.theta_bias[0]).sum();
    Some(GravityCause {
        two_effects: on_joint_1.len() == 2,
        effects: on_joint_1,
        shift,
        shift_positive: shift > 0.0,
    })
}

/// The extended model's parameters against the truth: relative errors
/// (`None` where the truth is zero) and deviations in standard errors.
pub(super) struct ExtendedCheck {
    pub truth: Vec<f64>,
    pub relative_error: Vec<Option<f64>>,
    pub deviation: Vec<f64>,
    pub recovery: TruthRecovery,
}

/// The number of the extended model's inertial parameters: the homework's
/// θ and I2, ahead of the friction.
pub const INERTIAL_PARAMETERS: usize = 4;

/// The smallest worst deviation [`TruthRecovery`] states, in standard
/// errors: closer than this, how close no longer matters.
pub const DEVIATION_FLOOR: f64 = 0.1;

/// How well the extended model recovers a simulated robot's parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthRecovery {
    /// Every parameter lies within [`AGREEMENT_STANDARD_ERRORS`] standard
    /// errors of its true value.
    pub within_agreement: bool,
    /// Per parameter: it lies farther than that.
    pub far: Vec<bool>,
    /// The largest deviation in standard errors, at least [`DEVIATION_FLOOR`].
    pub worst_deviation: f64,
    /// Per parameter: the robot has it (its true value is not zero).
    pub declared: Vec<bool>,
    /// The robot has some friction (a friction parameter is declared).
    pub has_friction: bool,
    /// The largest relative error of the declared inertial parameters, %.
    pub worst_inertial_percent: f64,
    /// The largest relative error of the declared friction parameters, %
    /// (0 without friction).
    pub worst_friction_percent: f64,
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
    let worst_percent = |range: std::ops::Range<usize>| {
        100.0
            * relative_error[range]
                .iter()
                .flatten()
                .fold(0.0_f64, |w, e| w.max(e.abs()))
    };
    let far: Vec<bool> = deviation
        .iter()
        .map(|z| z.abs() > AGREEMENT_STANDARD_ERRORS)
        .collect();
    let declared: Vec<bool> = values.iter().map(|t| *t != 0.0).collect();
    let recovery = TruthRecovery {
        within_agreement: !far.contains(&true),
        far,
        worst_deviation: deviation
            .iter()
            .fold(0.0_f64, |w, z| w.max(z.abs()))
            .max(DEVIATION_FLOOR),
        has_friction: declared[INERTIAL_PARAMETERS..].contains(&true),
        declared,
        worst_inertial_percent: worst_percent(0..INERTIAL_PARAMETERS),
        worst_friction_percent: worst_percent(INERTIAL_PARAMETERS..values.len()),
    };
    ExtendedCheck {
        truth: values.to_vec(),
        relative_error,
        deviation,
        recovery,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An effect on `joint` whose biases of m1, m2, g are `bias`, each one
    /// standard error large per unit.
    fn effect(key: &'static str, joint: usize, bias: [f64; 3]) -> OmittedEffect {
        OmittedEffect {
            key,
            joint,
            value: 1.0,
            unit: "N",
            rms: 1.0,
            share_of_rms: 0.1,
            share_of_rms_percent: 10.0,
            share_of_rms_defined: true,
            mean: -0.5,
            mean_positive: false,
            theta_bias: [0.25, bias[1], 0.0],
            bias,
            bias_positive: bias.map(|b| b > 0.0),
            bias_in_std_errors: bias,
            m2_single_bias: if joint == 2 { [2.0, 0.0] } else { [0.0, 2.0] },
        }
    }

    #[test]
    fn m2_s_error_is_traced_to_an_effect_only_beyond_one_standard_error() {
        let below = [effect("I2", 2, [-0.9, 0.9, 0.0])];
        assert!(m2_cause(&below).is_none());
        assert_eq!(largest(&below, 1).map(|e| e.key), Some("I2"));
        let above = [
            effect("b2", 2, [0.0, 0.1, 0.0]),
            effect("I2", 2, [-1.1, 1.1, 0.0]),
        ];
        let cause = m2_cause(&above).unwrap();
        assert_eq!(cause.effect.key, "I2");
        assert!(cause.in_u2 && cause.single_bias_positive && !cause.m1_share_positive);
        assert_eq!(cause.m1_share, -1.1);
        let in_u3 = m2_cause(&[effect("b3", 3, [0.0, -1.5, 0.0])]).unwrap();
        assert!(!in_u3.in_u2 && in_u3.single_bias == 2.0);
        // An effect on joint 1 cannot explain m2, which u1 does not hold.
        assert!(m2_cause(&[effect("b1", 1, [0.0, 1.5, 0.0])]).is_none());
    }

    #[test]
    fn g_s_error_is_traced_to_joint_1_when_it_or_a_part_is_notable() {
        let small = [effect("b1", 1, [0.0, 0.0, 0.5])];
        assert!(g_cause(&small, 0.9).is_none());
        let cause = g_cause(&small, 1.1).unwrap();
        assert!(!cause.two_effects && cause.shift == 0.25 && cause.shift_positive);
        let two = [
            effect("b1", 1, [0.0, 0.0, 1.2]),
            effect("fc1", 1, [0.0, 0.0, 0.1]),
        ];
        let cause = g_cause(&two, 0.0).unwrap();
        assert!(cause.two_effects && cause.shift == 0.5);
        // Without an effect on joint 1 nothing in u1 explains g.
        assert!(g_cause(&[effect("I2", 2, [0.0, 0.0, 2.0])], 5.0).is_none());
    }

    #[test]
    fn the_extended_model_recovers_the_truth_within_the_agreement_band() {
        let truth = Truth {
            parameters: SpinbotParameters {
                m1: 2.0,
                m2: 1.0,
                g: 10.0,
            },
            inertia2: Some(0.5),
            viscous: [None; 3],
            coulomb: [None; 3],
            noise_q: None,
            noise_qd: None,
            noise_u: None,
        };
        let values = extended_truth(&truth);
        let se = [1.0; EXTENDED_PARAMETERS];
        let mut theta = values;
        theta[0] += 0.1 * values[0];
        let check = check_extended(&truth, &theta, &se);
        let r = &check.recovery;
        assert!(r.within_agreement && !r.has_friction);
        assert_eq!(
            r.declared[..INERTIAL_PARAMETERS],
            [true; INERTIAL_PARAMETERS]
        );
        assert!((r.worst_inertial_percent - 10.0).abs() < 1e-9);
        assert!((r.worst_deviation - 0.3).abs() < 1e-9);
        theta[5] = 1.1 * AGREEMENT_STANDARD_ERRORS;
        let r = check_extended(&truth, &theta, &se).recovery;
        assert!(!r.within_agreement && r.far[5] && !r.far[0]);
        // A parameter exactly on the truth still states the floor.
        let r = check_extended(&truth, &values, &se).recovery;
        assert_eq!(r.worst_deviation, DEVIATION_FLOOR);
    }
}
