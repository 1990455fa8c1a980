//! The forward model q̈ = f(q, q̇, u), linear in 1/(m1 + m2), g and 1/m2:
//! the second kind of learned model Problem 2.1 g asks for.

use super::*;

/// The forward model's parameters `ψ = [1/(m1 + m2), g, 1/m2]`.
pub const FORWARD_NAMES: [&str; 3] = ["1/(m1 + m2)", "g", "1/m2"];

/// The forward model's stacked system: `(Ψ, Y, offset)` (see [`forward_system`]).
pub type ForwardSystem = (DMatrix<f64>, DVector<f64>, DVector<f64>);

/// The forward model's stacked system over the samples `rows`: `Ψ ψ ≈ Y`
/// with the known kinematic terms moved to the left, plus those terms.
///
/// From the dynamics,
/// `q̈1 = (1/(m1+m2)) u1 − g`, `q̈2 + 2 q̇3 q̇2 / q3 = (1/m2) u2 / q3²`,
/// `q̈3 − q3 q̇2² = (1/m2) u3`: linear in ψ, with the Coriolis and centrifugal
/// terms parameter-free. Rows grouped by joint; returns `(Ψ, Y, offset)`
/// with `q̈ = Ψ ψ + offset`.
///
/// A sample where `q3²` is 0 (`q3` is 0, or so small that its square
/// underflows) is an error: the model divides by it. So is a sample whose
/// features overflow.
pub fn forward_system(
    data: &SpinbotData,
    rows: &[usize],
) -> Result<ForwardSystem, ComparisonError> {
    let n = rows.len();
    let mut psi = DMatrix::zeros(3 * n, 3);
    let mut offset = DVector::zeros(3 * n);
    let mut y = DVector::zeros(3 * n);
    for (i, &k) in rows.iter().enumerate() {
        let (q, qd, qdd) = sample(data, k);
        if q[2] * q[2] == 0.0 {
            return Err(ComparisonError::DividesByZero {
                sample: k + 1,
                q3: q[2],
            });
        }
        let u = [data.u()[0][k], data.u()[1][k], data.u()[2][k]];
        let (features, known) = forward_rows(q, qd, u);
        let mut values = features.iter().flatten().chain(&known).chain(&qdd);
        if !values.all(|v| v.is_finite()) {
            return Err(ComparisonError::NonFiniteFeature {
                model: "forward model",
                sample: k + 1,
            });
        }
        for j in 0..3 {
            psi.row_mut(j * n + i).copy_from_slice(&features[j]);
            offset[j * n + i] = known[j];
            y[j * n + i] = qdd[j] - known[j];
        }
    }
    Ok((psi, y, offset))
}

/// Rows of Ψ and the known terms of one sample (see [`forward_system`]).
fn forward_rows(q: [f64; 3], qd: [f64; 3], u: [f64; 3]) -> ([[f64; 3]; 3], [f64; 3]) {
    let (q3, qd2, qd3) = (q[2], qd[1], qd[2]);
    (
        [
            [u[0], -1.0, 0.0],
            [0.0, 0.0, u[1] / (q3 * q3)],
            [0.0, 0.0, u[2]],
        ],
        [0.0, -2.0 * qd3 * qd2 / q3, q3 * qd2 * qd2],
    )
}

/// The forward model fitted by least squares.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ForwardFit {
    /// `ψ̂ = [1/(m1 + m2), g, 1/m2]`.
    pub psi: [f64; 3],
    /// `m1 = 1/ψ1 − 1/ψ3`, kg.
    pub m1: f64,
    /// `m2 = 1/ψ3`, kg.
    pub m2: f64,
    /// `g = ψ2`, m/s².
    pub g: f64,
}

impl ForwardFit {
    /// Predicted `[q̈1, q̈2, q̈3]` at `(q, q̇, u)`.
    pub fn predict(&self, q: [f64; 3], qd: [f64; 3], u: [f64; 3]) -> [f64; 3] {
        let (features, known) = forward_rows(q, qd, u);
        std::array::from_fn(|j| {
            known[j]
                + features[j]
                    .iter()
                    .zip(&self.psi)
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
        })
    }
}

/// Least-squares fit of the forward model on the samples `rows`.
pub fn fit_forward(data: &SpinbotData, rows: &[usize]) -> Result<ForwardFit, ComparisonError> {
    let (psi_matrix, y, _) = forward_system(data, rows)?;
    let (psi, _) = min_norm_least_squares(&psi_matrix, &y, "forward model")?;
    Ok(ForwardFit {
        psi: [psi[0], psi[1], psi[2]],
        m1: 1.0 / psi[0] - 1.0 / psi[2],
        m2: 1.0 / psi[2],
        g: psi[1],
    })
}
