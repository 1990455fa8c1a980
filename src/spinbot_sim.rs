//! Our own Spinbot 2000, simulated to make the data file the project ships.
//!
//! Problem 2.1 learns from 100 samples logged at 500 Hz while a PD controller
//! with gravity compensation moves the robot. The course's file may not be
//! redistributed, so this module produces an equivalent one with known ground
//! truth: the homework's inverse dynamics solved for the accelerations
//! (forward dynamics), the controller running at 500 Hz with zero-order hold,
//! the plant integrated by classical fourth-order Runge–Kutta with a small
//! internal step, and sensor noise from NumPy's legacy generator with a fixed
//! seed. [`simulate`] returns the whole file text that
//! [`SpinbotData::parse`](crate::spinbot_data::SpinbotData::parse) reads.
//!
//! # What is logged
//!
//! At each control tick `t_k = k / 500 s` the robot measures
//! `q̃_k = q(t_k) + ε_q` and `q̃̇_k = q̇(t_k) + ε_q̇`, commands
//! `u_k = G + K_P (q_ref(t_k) − q̃_k) + K_D (q̇_ref(t_k) − q̃̇_k)` with the gravity
//! compensation `G = [(m1 + m2) g, 0, 0]`, and holds `u_k` until `t_{k+1}`.
//! It logs `q̃_k`, `q̃̇_k`, the accelerations as the forward difference
//! `q̃̈_k = (q̃̇_{k+1} − q̃̇_k) / Δt` (as the course differentiates; it is the mean
//! acceleration while `u_k` acts, the one that belongs to `u_k`, plus noise
//! of standard deviation `√2 σ_q̇ / Δt`), and the force sensors' reading
//! `ũ_k = u_k + ε_u`. Noise is drawn per tick in the order
//! `ε_q` (3), `ε_q̇` (3), `ε_u` (3), over `n + 1` ticks.

use std::f64::consts::TAU;
use std::fmt;

use crate::numpy::RandomState;
use crate::spinbot_data::{SAMPLE_PERIOD, SpinbotData, SpinbotParameters, Truth};

/// Standard deviations of the additive Gaussian sensor noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// On positions, m (q1, q3) or rad (q2).
    pub q: f64,
    /// On velocities, m/s or rad/s.
    pub qd: f64,
    /// On forces and torque, N or N m.
    pub u: f64,
}

/// One joint's reference `q_ref(t) = offset + amplitude · sin(2π f t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sinusoid {
    /// Centre, m or rad.
    pub offset: f64,
    /// Amplitude, m or rad.
    pub amplitude: f64,
    /// Frequency f, Hz.
    pub frequency: f64,
    /// Phase, rad.
    pub phase: f64,
}

impl Sinusoid {
    /// `q_ref(t)` and `q̇_ref(t)`.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let omega = TAU * self.frequency;
        let angle = omega * t + self.phase;
        (
            self.offset + self.amplitude * angle.sin(),
            self.amplitude * omega * angle.cos(),
        )
    }
}

/// Everything the simulated experiment depends on.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// The robot's true constants (written to the `# truth` header).
    pub parameters: SpinbotParameters,
    /// Sensor noise (written to the header).
    pub noise: SensorNoise,
    /// Seed of NumPy's legacy `RandomState`.
    pub seed: u32,
    /// Number of logged samples n.
    pub samples: usize,
    /// Runge–Kutta steps per control period.
    pub substeps: usize,
    /// Proportional gains per joint (N/m, N m/rad, N/m).
    pub kp: [f64; 3],
    /// Derivative gains per joint (N s/m, N m s/rad, N s/m).
    pub kd: [f64; 3],
    /// Reference per joint; the robot starts at rest at `q_ref(0)`.
    pub reference: [Sinusoid; 3],
}

impl Default for SimConfig {
    /// 100 samples at 500 Hz (0.2 s) of a 2 kg + 1 kg Spinbot under g = 9.81.
    ///
    /// The references excite every joint within the 0.2 s: q1 swings ±3 cm
    /// at 4 Hz (accelerations of ±19 m/s², so (m1 + m2) q̈1 and (m1 + m2) g
    /// can be told apart), q2 ±0.5 rad at 2 Hz (q̇2 up to 6 rad/s, so the
    /// centrifugal term matters), q3 ±0.1 m at 3 Hz around 0.5 m (well away
    /// from 0, where joint 2's inertia m2 q3² would vanish). The gains place
    /// each joint's closed-loop poles near 60 rad/s with damping 0.7 for the
    /// nominal inertias 3 kg, 0.25 kg m², 1 kg — fast against the references,
    /// slow against the 500 Hz controller. The noise is that of good encoders
    /// (0.1 mm, 0.1 mrad), velocity estimates (1 mm/s) and force sensors
    /// (0.1 N). 20 Runge–Kutta steps of 0.1 ms per period (the course's
    /// simulation step) make integration errors negligible against the noise.
    fn default() -> Self {
        Self {
            parameters: SpinbotParameters {
                m1: 2.0,
                m2: 1.0,
                g: 9.81,
            },
            noise: SensorNoise {
                q: 1e-4,
                qd: 1e-3,
                u: 0.1,
            },
            seed: 2017,
            samples: 100,
            substeps: 20,
            // K_P = M ω², K_D = 2 ζ M ω with M = [3, 0.25, 1], ω = 60 rad/s, ζ = 0.7.
            kp: [10800.0, 900.0, 3600.0],
            kd: [252.0, 21.0, 84.0],
            reference: [
                Sinusoid {
                    offset: 0.0,
                    amplitude: 0.03,
                    frequency: 4.0,
                    phase: 0.0,
                },
                Sinusoid {
                    offset: 0.0,
                    amplitude: 0.5,
                    frequency: 2.0,
                    phase: 0.0,
                },
                Sinusoid {
                    offset: 0.5,
                    amplitude: 0.1,
                    frequency: 3.0,
                    phase: TAU / 4.0,
                },
            ],
        }
    }
}

/// The homework's inverse dynamics `u = ID(q, q̇, q̈)`:
///
/// `u1 = (m1 + m2)(q̈1 + g)`, `u2 = m2 (2 q̇3 q̇2 q3 + q3² q̈2)`, `u3 = m2 (q̈3 − q3 q̇2²)`.
pub fn inverse_dynamics(
    p: &SpinbotParameters,
    q: [f64; 3],
    qd: [f64; 3],
    qdd: [f64; 3],
) -> [f64; 3] {
    let (q3, qd2, qd3) = (q[2], qd[1], qd[2]);
    [
        (p.m1 + p.m2) * (qdd[0] + p.g),
        p.m2 * (2.0 * qd3 * qd2 * q3 + q3 * q3 * qdd[1]),
        p.m2 * (qdd[2] - q3 * qd2 * qd2),
    ]
}

/// The forward dynamics `q̈ = FD(q, q̇, u)`, the inverse dynamics solved for q̈:
///
/// `q̈1 = u1 / (m1 + m2) − g`, `q̈2 = (u2 − 2 m2 q̇3 q̇2 q3) / (m2 q3²)`,
/// `q̈3 = u3 / m2 + q3 q̇2²`. Joint 2's inertia `m2 q3²` vanishes at `q3 = 0`,
/// which the references keep well away from.
pub fn forward_dynamics(p: &SpinbotParameters, q: [f64; 3], qd: [f64; 3], u: [f64; 3]) -> [f64; 3] {
    let (q3, qd2, qd3) = (q[2], qd[1], qd[2]);
    [
        u[0] / (p.m1 + p.m2) - p.g,
        (u[1] - 2.0 * p.m2 * qd3 * qd2 * q3) / (p.m2 * q3 * q3),
        u[2] / p.m2 + q3 * qd2 * qd2,
    ]
}

/// State `[q, q̇]` of the plant.
type State = [[f64; 3]; 2];

/// One classical Runge–Kutta step of length `h` of `q̈ = FD(q, q̇, u)` with `u` held.
fn rk4_step(p: &SpinbotParameters, [q, qd]: State, u: [f64; 3], h: f64) -> State {
    let derivative = |[q, qd]: State| -> State { [qd, forward_dynamics(p, q, qd, u)] };
    let shifted = |[q, qd]: State, [dq, dqd]: State, s: f64| -> State {
        [
            std::array::from_fn(|j| q[j] + s * dq[j]),
            std::array::from_fn(|j| qd[j] + s * dqd[j]),
        ]
    };
    let x = [q, qd];
    let k1 = derivative(x);
    let k2 = derivative(shifted(x, k1, h / 2.0));
    let k3 = derivative(shifted(x, k2, h / 2.0));
    let k4 = derivative(shifted(x, k3, h));
    let mut next = x;
    for (part, out) in next.iter_mut().enumerate() {
        for j in 0..3 {
            out[j] += h / 6.0 * (k1[part][j] + 2.0 * k2[part][j] + 2.0 * k3[part][j] + k4[part][j]);
        }
    }
    next
}

/// Why a configuration cannot be simulated.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// `samples` or `substeps` is zero.
    NothingToSimulate,
    /// The state became NaN or infinite during control period `sample`
    /// (e.g. q3 reached 0, where joint 2 has no inertia, or unstable gains).
    Diverged {
        /// Control period in which it happened.
        sample: usize,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NothingToSimulate => write!(f, "samples and substeps must both be at least 1"),
            Self::Diverged { sample } => write!(
                f,
                "the simulation diverged in control period {sample} (t = {} s): the state is not \
                 finite; keep q3 away from 0 and the gains stable at 500 Hz",
                *sample as f64 * SAMPLE_PERIOD
            ),
        }
    }
}

impl std::error::Error for SimError {}

/// The logged experiment as samples (see the [module docs](self) for what is logged).
pub fn simulate_data(config: &SimConfig) -> Result<SpinbotData, SimError> {
    let p = &config.parameters;
    let n = config.samples;
    if n == 0 || config.substeps == 0 {
        return Err(SimError::NothingToSimulate);
    }
    let h = SAMPLE_PERIOD / config.substeps as f64;
    let mut rng = RandomState::new(config.seed);
    let mut noise =
        |sigma: f64| -> [f64; 3] { std::array::from_fn(|_| sigma * rng.standard_normal()) };

    let reference = |t: f64| config.reference.map(|r| r.at(t));
    let mut x: State = [reference(0.0).map(|(q, _)| q), [0.0; 3]];
    let (mut q_log, mut qd_log, mut u_log) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..=n {
        let t = k as f64 * SAMPLE_PERIOD;
        let (eq, eqd, eu) = (
            noise(config.noise.q),
            noise(config.noise.qd),
            noise(config.noise.u),
        );
        let q_meas: [f64; 3] = std::array::from_fn(|j| x[0][j] + eq[j]);
        let qd_meas: [f64; 3] = std::array::from_fn(|j| x[1][j] + eqd[j]);
        let r = reference(t);
        let gravity_compensation = [(p.m1 + p.m2) * p.g, 0.0, 0.0];
        let u: [f64; 3] = std::array::from_fn(|j| {
            gravity_compensation[j]
                + config.kp[j] * (r[j].0 - q_meas[j])
                + config.kd[j] * (r[j].1 - qd_meas[j])
        });
        q_log.push(q_meas);
        qd_log.push(qd_meas);
        u_log.push(std::array::from_fn::<f64, 3, _>(|j| u[j] + eu[j]));
        for _ in 0..config.substeps {
            x = rk4_step(p, x, u, h);
        }
        if !x.iter().flatten().all(|v| v.is_finite()) {
            return Err(SimError::Diverged { sample: k });
        }
    }
    let series = |log: &[[f64; 3]]| -> [Vec<f64>; 3] {
        std::array::from_fn(|j| log[..n].iter().map(|s| s[j]).collect())
    };
    let qdd: [Vec<f64>; 3] = std::array::from_fn(|j| {
        qd_log
            .windows(2)
            .map(|w| (w[1][j] - w[0][j]) / SAMPLE_PERIOD)
            .collect()
    });
    let truth = Truth {
        parameters: *p,
        noise_q: Some(config.noise.q),
        noise_qd: Some(config.noise.qd),
        noise_u: Some(config.noise.u),
    };
    // Finite states give finite logs; `new` re-checks the lengths and values.
    SpinbotData::new(
        series(&q_log),
        series(&qd_log),
        qdd,
        series(&u_log),
        Some(truth),
    )
    .map_err(|e| SimError::Diverged {
        sample: e.column.saturating_sub(1),
    })
}

/// The whole data file of the simulated experiment, as shipped in
/// `data/spinbotdata.txt`: comment lines saying how it was made, the
/// `# truth` header, and the 12 rows.
pub fn simulate(config: &SimConfig) -> Result<String, SimError> {
    let data = simulate_data(config)?;
    let kp = config.kp.map(|k| format!("{k}"));
    let kd = config.kd.map(|k| format!("{k}"));
    let comments = [
        "Spinbot 2000, simulated by rlbook::spinbot_sim (not the course's recording).".to_owned(),
        "Rows: q1 [m], q2 [rad], q3 [m], qd1..qd3, qdd1..qdd3, u1 [N], u2 [N m], u3 [N];".to_owned(),
        format!(
            "columns: {} samples at 500 Hz, sample k at t = k/500 s.",
            config.samples
        ),
        format!(
            "PD control with gravity compensation at 500 Hz (zero-order hold), Kp = [{}], Kd = [{}];",
            kp.join(", "),
            kd.join(", ")
        ),
        format!(
            "plant integrated by classical RK4, {} steps per period; noise seed {}.",
            config.substeps, config.seed
        ),
        "q, qd, u: true value plus Gaussian noise (std below); qdd = (qd[k+1] - qd[k]) / dt of the noisy qd.".to_owned(),
    ];
    let comment_refs: Vec<&str> = comments.iter().map(String::as_str).collect();
    Ok(data.to_text(&comment_refs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_configs_give_errors() {
        let zero = SimConfig {
            samples: 0,
            ..SimConfig::default()
        };
        assert_eq!(simulate(&zero), Err(SimError::NothingToSimulate));
        let mut through_zero = SimConfig::default();
        // q3 ≡ 0: joint 2 has no inertia at all.
        through_zero.reference[2].offset = 0.0;
        through_zero.reference[2].amplitude = 0.0;
        match simulate(&through_zero) {
            Err(e @ SimError::Diverged { .. }) => assert!(e.to_string().contains("diverged")),
            other => panic!("expected divergence, got {other:?}"),
        }
    }

    #[test]
    fn forward_dynamics_inverts_inverse_dynamics() {
        let p = SimConfig::default().parameters;
        let (q, qd, qdd) = ([0.1, 0.3, 0.45], [-0.2, 4.0, 0.7], [3.0, -20.0, 11.0]);
        let u = inverse_dynamics(&p, q, qd, qdd);
        let back = forward_dynamics(&p, q, qd, u);
        for j in 0..3 {
            assert!((back[j] - qdd[j]).abs() < 1e-12, "joint {j}");
        }
    }

    #[test]
    fn rk4_is_fourth_order() {
        // Joint 1 under constant u is a parabola, which RK4 integrates exactly;
        // joints 2 and 3 couple nonlinearly: halving h must cut the error ~16×.
        let p = SimConfig::default().parameters;
        let x0: State = [[0.0, 0.0, 0.5], [0.1, 3.0, -0.5]];
        let u = [40.0, 2.0, 5.0];
        let run = |steps: usize| {
            let mut x = x0;
            for _ in 0..steps {
                x = rk4_step(&p, x, u, 0.02 / steps as f64);
            }
            x
        };
        let reference = run(4096);
        let err = |steps: usize| (run(steps)[0][1] - reference[0][1]).abs();
        let ratio = err(8) / err(16);
        assert!((12.0..20.0).contains(&ratio), "error ratio {ratio}");
        let t: f64 = 0.02;
        let exact_q1 = 0.1 * t + 0.5 * (u[0] / 3.0 - p.g) * t * t;
        assert!((run(3)[0][0] - exact_q1).abs() < 1e-15);
    }

    #[test]
    fn noise_free_simulation_satisfies_the_model_up_to_discretization() {
        // Without noise, u_k = ID(q_k, q̇_k, q̈_k) holds exactly for joint 1
        // (constant acceleration under constant u) and to O(Δt) for 2 and 3.
        let config = SimConfig {
            noise: SensorNoise {
                q: 0.0,
                qd: 0.0,
                u: 0.0,
            },
            ..SimConfig::default()
        };
        let data = simulate_data(&config).unwrap();
        let p = config.parameters;
        let mut worst = [0.0_f64; 3];
        for k in 0..data.len() {
            let at = |s: &[Vec<f64>; 3]| [s[0][k], s[1][k], s[2][k]];
            let u = inverse_dynamics(&p, at(data.q()), at(data.qd()), at(data.qdd()));
            for j in 0..3 {
                worst[j] = worst[j].max((u[j] - data.u()[j][k]).abs());
            }
        }
        assert!(worst[0] < 1e-9, "{worst:?}");
        // The O(Δt) mismatch of pairing u_k with the mean acceleration of the
        // following period stays below 2 % of each signal's range (measured:
        // 0.6 N m of 179 N m, 1.3 N of 108 N).
        for (j, &err) in worst.iter().enumerate().skip(1) {
            let u = &data.u()[j];
            let range = u.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
                - u.iter().fold(f64::INFINITY, |a, &b| a.min(b));
            assert!(err < 0.02 * range, "joint {j}: {err} of {range}");
        }
        // q3 stays well away from 0, every joint moves.
        assert!(data.q()[2].iter().all(|&q3| q3 > 0.3));
        for j in 0..3 {
            let (lo, hi) = data.qdd()[j]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            assert!(hi - lo > 10.0, "joint {j} barely accelerates: {lo}..{hi}");
        }
    }

    #[test]
    fn file_text_parses_back_with_its_truth() {
        let text = simulate(&SimConfig::default()).unwrap();
        let data = SpinbotData::parse(&text, "sim").unwrap();
        assert_eq!(data, simulate_data(&SimConfig::default()).unwrap());
        assert_eq!(data.truth().unwrap().parameters.m1, 2.0);
        assert_eq!(data.len(), 100);
    }
}
