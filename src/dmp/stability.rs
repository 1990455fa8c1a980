//! The linear spring–damper inside a DMP, Problem 2.2 b.
//!
//! Once the phase has decayed the forcing term vanishes and Eq. (1) becomes
//! `ÿ = τ²αβ (g − y) − τα ẏ`: a linear system whose eigenvalues decide
//! stability and damping, both of the ODE and of the course's Euler rollout.

use serde::Serialize;

/// A complex number `re + i·im`, as serialized into the report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Eigenvalue {
    /// Real part, 1/s (continuous) or dimensionless (discrete).
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Eigenvalue {
    /// Modulus `|λ|`.
    pub fn modulus(&self) -> f64 {
        self.re.hypot(self.im)
    }
}

/// How the spring–damper approaches its equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Damping {
    /// `ζ < 1`: oscillates about the goal.
    Underdamped,
    /// `ζ = 1`: fastest approach without overshoot.
    Critical,
    /// `ζ > 1`: slow, creeping approach.
    Overdamped,
}

/// `ÿ = −K (y − g) − D ẏ`, state `x = (y − g, ẏ)`, `ẋ = A x`,
/// `A = [[0, 1], [−K, −D]]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpringDamper {
    /// Stiffness `K = τ²αβ`, 1/s².
    pub stiffness: f64,
    /// Damping `D = τα`, 1/s.
    pub damping: f64,
}

/// Relative tolerance for calling a discriminant zero (critical damping).
const CRITICAL_TOLERANCE: f64 = 1e-12;

impl SpringDamper {
    /// The spring–damper of Eq. (1) with `f_w = 0`.
    pub fn of_dmp(alpha: f64, beta: f64, tau: f64) -> Self {
        Self {
            stiffness: tau * tau * alpha * beta,
            damping: tau * alpha,
        }
    }

    /// The roots of `λ² + Dλ + K = 0` (trace `−D`, determinant `K` of `A`),
    /// larger real part first.
    pub fn eigenvalues(&self) -> [Eigenvalue; 2] {
        eigenvalues_2x2(-self.damping, self.stiffness)
    }

    /// Natural frequency `ω_n = √K`, rad/s.
    pub fn natural_frequency(&self) -> f64 {
        self.stiffness.sqrt()
    }

    /// Damping ratio `ζ = D / (2√K)`; for a DMP `ζ = α / (2√(αβ))`, independent of `τ`.
    pub fn damping_ratio(&self) -> f64 {
        self.damping / (2.0 * self.natural_frequency())
    }

    /// Classifies `ζ` (critical when `|ζ − 1| ≤ 1e-12`).
    pub fn damping_kind(&self) -> Damping {
        let zeta = self.damping_ratio();
        if (zeta - 1.0).abs() <= CRITICAL_TOLERANCE {
            Damping::Critical
        } else if zeta < 1.0 {
            Damping::Underdamped
        } else {
            Damping::Overdamped
        }
    }

    /// Eigenvalues of one step of the course's Euler scheme,
    /// `(e, ė) ← (e + Δt ė, ė + Δt (−K e − D ė))`, i.e. of
    /// `[[1, Δt], [−KΔt, 1 − DΔt]]` (trace `2 − DΔt`, det `1 − DΔt + KΔt²`).
    pub fn euler_eigenvalues(&self, dt: f64) -> [Eigenvalue; 2] {
        let trace = 2.0 - self.damping * dt;
        let det = 1.0 - self.damping * dt + self.stiffness * dt * dt;
        eigenvalues_2x2(trace, det)
    }

    /// Spectral radius of the Euler step: the rollout converges iff it is < 1.
    pub fn euler_spectral_radius(&self, dt: f64) -> f64 {
        let [a, b] = self.euler_eigenvalues(dt);
        a.modulus().max(b.modulus())
    }
}

/// Eigenvalues of a real 2×2 matrix from its trace and determinant:
/// `λ = (tr ± √(tr² − 4 det)) / 2`. A discriminant within
/// `1e-12 · tr²` of zero is taken as zero (a double root), which is exact for
/// the homework's `α = 25, β = 6.25` (`D² = 4K` in floating point).
fn eigenvalues_2x2(trace: f64, det: f64) -> [Eigenvalue; 2] {
    let half = trace / 2.0;
    let disc = trace * trace - 4.0 * det;
    if disc.abs() <= CRITICAL_TOLERANCE * trace * trace {
        let l = Eigenvalue { re: half, im: 0.0 };
        [l, l]
    } else if disc > 0.0 {
        let s = disc.sqrt() / 2.0;
        // Avoid cancellation in the smaller root: λ₁λ₂ = det.
        let big = half + s.copysign(half);
        let small = if big != 0.0 { det / big } else { half - s };
        let (a, b) = if big >= small {
            (big, small)
        } else {
            (small, big)
        };
        [Eigenvalue { re: a, im: 0.0 }, Eigenvalue { re: b, im: 0.0 }]
    } else {
        let s = (-disc).sqrt() / 2.0;
        [
            Eigenvalue { re: half, im: s },
            Eigenvalue { re: half, im: -s },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn homework_gains_are_critically_damped_for_every_tau() {
        for tau in [0.5, 1.0, 1.5] {
            let sd = SpringDamper::of_dmp(25.0, 6.25, tau);
            assert_eq!(sd.damping_kind(), Damping::Critical);
            let [a, b] = sd.eigenvalues();
            assert_eq!(a, b);
            assert_abs_diff_eq!(a.re, -12.5 * tau, epsilon = 1e-12);
            assert_eq!(a.im, 0.0);
            assert!(sd.euler_spectral_radius(0.002) < 1.0);
        }
    }

    #[test]
    fn eigenvalues_solve_the_characteristic_polynomial() {
        for (k, d) in [(4.0, 1.0), (1.0, 5.0), (1e4, 1e-3), (2.0, 0.0)] {
            let sd = SpringDamper {
                stiffness: k,
                damping: d,
            };
            for l in sd.eigenvalues() {
                // λ² + Dλ + K for complex λ.
                let re = l.re * l.re - l.im * l.im + d * l.re + k;
                let im = 2.0 * l.re * l.im + d * l.im;
                assert!(re.hypot(im) < 1e-9 * k.max(1.0), "{k} {d}: {l:?}");
            }
        }
        let under = SpringDamper {
            stiffness: 4.0,
            damping: 1.0,
        };
        assert_eq!(under.damping_kind(), Damping::Underdamped);
        let over = SpringDamper {
            stiffness: 1.0,
            damping: 5.0,
        };
        assert_eq!(over.damping_kind(), Damping::Overdamped);
    }

    #[test]
    fn too_large_a_step_makes_euler_unstable() {
        let sd = SpringDamper::of_dmp(25.0, 6.25, 1.0);
        // Double root 1 − DΔt/2 leaves the unit circle for Δt > 4/D.
        assert!(sd.euler_spectral_radius(0.1) < 1.0);
        assert!(sd.euler_spectral_radius(0.2) > 1.0);
    }
}
