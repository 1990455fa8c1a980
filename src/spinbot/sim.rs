//! Our own Spinbot 2000, simulated to make the data file the project ships.
//!
//! Problem 2.1 learns from 100 samples logged at 500 Hz while a PD controller
//! with gravity compensation moves the robot. The course's file may not be
//! redistributed, so this module produces an equivalent one with known ground
//! truth. The simulated robot is a real one, not the homework's idealization:
//! besides the two point masses it has the effects the homework's model leaves
//! out ([`Unmodelled`]): a rotational inertia about joint 2 that does not move
//! with q3 (the arm's own and the reflected inertia of joint 2's geared motor),
//! and viscous and Coulomb friction in every joint. Its forward dynamics are
//! integrated by classical fourth-order Runge–Kutta with a small internal
//! step, the controller runs at 500 Hz with zero-order hold, and the sensor
//! noise comes from NumPy's legacy generator with a fixed seed.
//! [`SimConfig::ideal`] is the same experiment on the homework's robot.
//! [`simulate`] returns the whole file text that
//! [`SpinbotData::parse`](crate::spinbot::data::SpinbotData::parse) reads.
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

use crate::course::numpy::RandomState;
use crate::spinbot::data::{SAMPLE_PERIOD, SpinbotData, SpinbotParameters, Truth};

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

/// The effects of the real Spinbot that the homework's model leaves out.
///
/// With them the robot's inverse dynamics are the homework's plus
///
/// `u1 += b1 q̇1 + F1(q̇1)`, `u2 += I2 q̈2 + b2 q̇2 + F2(q̇2)`, `u3 += b3 q̇3 + F3(q̇3)`,
///
/// with Coulomb friction `F_j(v) = fc_j tanh(v / v_c)`: the force of dry
/// friction, `fc_j sign(v)`, made continuous over a band `v_c` around rest (a
/// standard regularization; a discontinuous force would spoil the
/// integrator's order, and a real contact's friction also builds up over a
/// small velocity range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unmodelled {
    /// Rotational inertia about joint 2 that does not move with q3, kg m².
    pub inertia2: f64,
    /// Viscous friction coefficient per joint, N s/m, N m s/rad, N s/m.
    pub viscous: [f64; 3],
    /// Coulomb friction force/torque per joint, N, N m, N.
    pub coulomb: [f64; 3],
    /// Velocity band `v_c` of the Coulomb friction, m/s or rad/s: at
    /// `|q̇| = v_c` it has reached 76 % of its full value.
    pub coulomb_velocity: f64,
}

impl Unmodelled {
    /// None of the effects: the homework's point-mass robot.
    pub const NONE: Self = Self {
        inertia2: 0.0,
        viscous: [0.0; 3],
        coulomb: [0.0; 3],
        coulomb_velocity: 1e-3,
    };

    /// Viscous plus Coulomb friction per joint at velocity `qd`, N or N m.
    pub fn friction(&self, qd: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|j| {
            self.viscous[j] * qd[j] + self.coulomb[j] * (qd[j] / self.coulomb_velocity).tanh()
        })
    }
}

/// Everything the simulated experiment depends on.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// The robot's true constants (written to the `# truth` header).
    pub parameters: SpinbotParameters,
    /// The robot's effects beyond the homework's model (written to the header).
    pub unmodelled: Unmodelled,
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
    /// Reference per joint; the robot starts on it, at `q_ref(0)` with velocity `q̇_ref(0)`.
    pub reference: [Sinusoid; 3],
}

/// Closed-loop natural frequency of every joint's PD loop, rad/s: fast
/// against the references (a few Hz), slow against the 500 Hz controller
/// (`ω Δt` = 0.12).
const CLOSED_LOOP_FREQUENCY: f64 = 60.0;

/// Closed-loop damping ratio of every joint's PD loop.
const CLOSED_LOOP_DAMPING: f64 = 0.7;

impl Default for SimConfig {
    /// 100 samples at 500 Hz (0.2 s) of a light Spinbot: m1 = 0.4 kg (the
    /// carriage of q1 with the arm: everything that moves with q1 but not
    /// with q3), m2 = 1.2 kg (the end effector with its gripper), under
    /// g = 9.81 m/s².
    ///
    /// The robot is a real one ([`Unmodelled`]). Joint 2 has
    /// I2 = 0.75 kg m² that does not move with q3: the arm's own inertia
    /// about the axis (0.2 kg over 0.8 m, m L²/3 ≈ 0.04 kg m²) and, above
    /// all, the reflected inertia of its motor, a rotor of 7 × 10⁻⁵ kg m²
    /// behind a 100:1 gearbox (N² I_rotor = 0.7 kg m²). At q3 = 0.5 m that is
    /// 2.5 times the inertia m2 q3² of the end effector, the size the
    /// course's file suggests (its extended fit finds I2 ≈ 0.76 kg m²). The
    /// linear axes have the friction of belt-driven carriages on
    /// ball-bearing guides, viscous 2 N s/m and Coulomb 1.5 N; the gearbox
    /// of joint 2 adds 0.3 N m s/rad and 0.4 N m. The Coulomb friction
    /// builds up over 1 mm/s (1 mrad/s).
    ///
    /// The references excite every joint within the 0.2 s, and the log
    /// starts with the robot on them: q1 swings ±3 cm at 4 Hz (accelerations
    /// of ±22 m/s², so (m1 + m2) q̈1 and (m1 + m2) g can be told apart),
    /// q2 0.3 rad at 2 Hz (q̇2 from 3.8 to −3 rad/s, so the centrifugal and
    /// Coriolis terms matter; the window is the first 0.4 of its period, a
    /// swing out and its braking, so q̈2 keeps one sign), q3 ±6 cm at 3 Hz
    /// around 0.5 m. Each joint moves both ways, so viscous and Coulomb
    /// friction can be told apart from each other and from gravity. The
    /// gains place each joint's closed-loop poles at
    /// `CLOSED_LOOP_FREQUENCY` with damping `CLOSED_LOOP_DAMPING` for its
    /// inertia at q3 = 0.5 m. The noise is that of good encoders (0.1 mm,
    /// 0.1 mrad), velocity estimates (1 mm/s) and force sensors (0.1 N).
    /// 20 Runge–Kutta steps of 0.1 ms per period (the course's simulation
    /// step) make integration errors negligible against the noise.
    fn default() -> Self {
        let parameters = SpinbotParameters {
            m1: 0.4,
            m2: 1.2,
            g: 9.81,
        };
        let unmodelled = Unmodelled {
            inertia2: 0.75,
            viscous: [2.0, 0.3, 2.0],
            coulomb: [1.5, 0.4, 1.5],
            coulomb_velocity: 1e-3,
        };
        let q3 = 0.5;
        let inertia = [
            parameters.m1 + parameters.m2,
            unmodelled.inertia2 + parameters.m2 * q3 * q3,
            parameters.m2,
        ];
        let (omega, zeta) = (CLOSED_LOOP_FREQUENCY, CLOSED_LOOP_DAMPING);
        Self {
            parameters,
            unmodelled,
            noise: SensorNoise {
                q: 1e-4,
                qd: 1e-3,
                u: 0.1,
            },
            seed: 2017,
            samples: 100,
            substeps: 20,
            kp: inertia.map(|m| m * omega * omega),
            kd: inertia.map(|m| 2.0 * zeta * m * omega),
            reference: [
                Sinusoid {
                    offset: 0.0,
                    amplitude: 0.03,
                    frequency: 4.0,
                    phase: 0.0,
                },
                Sinusoid {
                    offset: 0.0,
                    amplitude: 0.3,
                    frequency: 2.0,
                    phase: 0.0,
                },
                Sinusoid {
                    offset: q3,
                    amplitude: 0.06,
                    frequency: 3.0,
                    phase: TAU / 4.0,
                },
            ],
        }
    }
}

impl SimConfig {
    /// The same experiment on the homework's robot: point masses, no
    /// friction ([`Unmodelled::NONE`]). Its data satisfy the homework's
    /// model up to noise and sampling.
    pub fn ideal() -> Self {
        Self {
            unmodelled: Unmodelled::NONE,
            ..Self::default()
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

/// The real robot's inverse dynamics: the homework's ([`inverse_dynamics`])
/// plus the [`Unmodelled`] effects, `I2 q̈2` on joint 2 and friction on every joint.
pub fn robot_inverse_dynamics(
    p: &SpinbotParameters,
    e: &Unmodelled,
    q: [f64; 3],
    qd: [f64; 3],
    qdd: [f64; 3],
) -> [f64; 3] {
    let mut u = inverse_dynamics(p, q, qd, qdd);
    let friction = e.friction(qd);
    for j in 0..3 {
        u[j] += friction[j];
    }
    u[1] += e.inertia2 * qdd[1];
    u
}

/// The forward dynamics `q̈ = FD(q, q̇, u)`, [`robot_inverse_dynamics`] solved
/// for q̈, with `F = b q̇ + F_c(q̇)` the friction:
///
/// `q̈1 = (u1 − F1) / (m1 + m2) − g`,
/// `q̈2 = (u2 − F2 − 2 m2 q̇3 q̇2 q3) / (I2 + m2 q3²)`,
/// `q̈3 = (u3 − F3) / m2 + q3 q̇2²`. Without I2, joint 2's inertia `m2 q3²`
/// vanishes at `q3 = 0`, which the references keep well away from.
pub fn forward_dynamics(
    p: &SpinbotParameters,
    e: &Unmodelled,
    q: [f64; 3],
    qd: [f64; 3],
    u: [f64; 3],
) -> [f64; 3] {
    let (q3, qd2, qd3) = (q[2], qd[1], qd[2]);
    let friction = e.friction(qd);
    [
        (u[0] - friction[0]) / (p.m1 + p.m2) - p.g,
        (u[1] - friction[1] - 2.0 * p.m2 * qd3 * qd2 * q3) / (e.inertia2 + p.m2 * q3 * q3),
        (u[2] - friction[2]) / p.m2 + q3 * qd2 * qd2,
    ]
}

/// State `[q, q̇]` of the plant.
type State = [[f64; 3]; 2];

/// One classical Runge–Kutta step of length `h` of `q̈ = FD(q, q̇, u)` with `u` held.
fn rk4_step(p: &SpinbotParameters, e: &Unmodelled, [q, qd]: State, u: [f64; 3], h: f64) -> State {
    let derivative = |[q, qd]: State| -> State { [qd, forward_dynamics(p, e, q, qd, u)] };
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
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// `samples` or `substeps` is zero.
    #[error("samples and substeps must both be at least 1")]
    NothingToSimulate,
    /// A constant no robot can have (a mass, gravity, the inertia or the
    /// Coulomb band not positive; friction or noise negative).
    #[error("cannot simulate this robot: {problem}")]
    Unphysical {
        /// Which constant, with its value.
        problem: String,
    },
    /// The state became NaN or infinite during control period `sample`
    /// (e.g. q3 reached 0, where joint 2 has no inertia, or unstable gains).
    #[error(
        "the simulation diverged in control period {sample} (t = {} s): the state is not finite; \
         keep q3 away from 0 and the gains stable at 500 Hz",
        *sample as f64 * SAMPLE_PERIOD
    )]
    Diverged {
        /// Control period in which it happened.
        sample: usize,
    },
}

impl SimConfig {
    /// The `# truth` header of the experiment: the constants, every effect the
    /// robot has (a zero effect is left out, as the file format reads an absent
    /// one), and the noise.
    pub fn truth(&self) -> Truth {
        let present = |v: f64| (v != 0.0).then_some(v);
        let e = &self.unmodelled;
        Truth {
            parameters: self.parameters,
            inertia2: present(e.inertia2),
            viscous: e.viscous.map(present),
            coulomb: e.coulomb.map(present),
            noise_q: Some(self.noise.q),
            noise_qd: Some(self.noise.qd),
            noise_u: Some(self.noise.u),
        }
    }

    /// The first constant that no robot can have: one its `# truth` header
    /// could not declare, or a Coulomb band that is not positive.
    fn unphysical(&self) -> Option<String> {
        let v_c = self.unmodelled.coulomb_velocity;
        self.truth().problem().or_else(|| {
            (v_c.is_nan() || v_c <= 0.0)
                .then(|| format!("coulomb_velocity={v_c}: the Coulomb band must be positive"))
        })
    }
}

/// The logged experiment as samples (see the [module docs](self) for what is logged).
pub fn simulate_data(config: &SimConfig) -> Result<SpinbotData, SimError> {
    let p = &config.parameters;
    let n = config.samples;
    if n == 0 || config.substeps == 0 {
        return Err(SimError::NothingToSimulate);
    }
    if let Some(problem) = config.unphysical() {
        return Err(SimError::Unphysical { problem });
    }
    let h = SAMPLE_PERIOD / config.substeps as f64;
    let mut rng = RandomState::new(config.seed);
    let mut noise =
        |sigma: f64| -> [f64; 3] { std::array::from_fn(|_| sigma * rng.standard_normal()) };

    let reference = |t: f64| config.reference.map(|r| r.at(t));
    // The log starts mid-motion: the robot is on its reference at t = 0.
    let mut x: State = [
        reference(0.0).map(|(q, _)| q),
        reference(0.0).map(|(_, v)| v),
    ];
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
            x = rk4_step(p, &config.unmodelled, x, u, h);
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
    // Finite states give finite logs; `new` re-checks the lengths and values.
    SpinbotData::new(
        series(&q_log),
        series(&qd_log),
        qdd,
        series(&u_log),
        Some(config.truth()),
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
    // To a millionth: the gains' products come out with rounding noise (134.39999999999998).
    let gain = |k: f64| format!("{}", (k * 1e6).round() / 1e6);
    let (kp, kd) = (config.kp.map(gain), config.kd.map(gain));
    let (p, e) = (&config.parameters, &config.unmodelled);
    let mut comments = vec![
        "Spinbot 2000, simulated by rlbook::spinbot::sim (not the course's recording).".to_owned(),
        "Rows: q1 [m], q2 [rad], q3 [m], qd1..qd3, qdd1..qdd3, u1 [N], u2 [N m], u3 [N];"
            .to_owned(),
        format!(
            "columns: {} samples at 500 Hz, sample k at t = k/500 s.",
            config.samples
        ),
        format!(
            "Point masses m1 = {} kg at joint 2 (all that moves with q1 but not with q3) and \
             m2 = {} kg at E; g = {} m/s^2.",
            p.m1, p.m2, p.g
        ),
    ];
    if *e == Unmodelled::NONE {
        comments.push(
            "The robot is the homework's: no inertia or friction beyond its model.".to_owned(),
        );
    } else {
        let per_joint = |v: [f64; 3]| v.map(|x| format!("{x}")).join(", ");
        comments.extend([
            "Effects of the real robot that the homework's model leaves out (sizes also in # truth):"
                .to_owned(),
            format!(
                "  I2 = {} kg m^2: rotational inertia about joint 2 that does not move with q3 \
                 (the arm's own, the reflected inertia of the geared motor); u2 += I2 qdd2.",
                e.inertia2
            ),
            format!(
                "  viscous friction b = [{}] N s/m, N m s/rad, N s/m; u_j += b_j qd_j.",
                per_joint(e.viscous)
            ),
            format!(
                "  Coulomb friction fc = [{}] N, N m, N; u_j += fc_j tanh(qd_j / {}) \
                 (dry friction, continuous over {} m/s or rad/s).",
                per_joint(e.coulomb),
                e.coulomb_velocity,
                e.coulomb_velocity
            ),
        ]);
    }
    comments.extend([
        format!(
            "PD control with gravity compensation (m1 + m2) g at 500 Hz (zero-order hold), \
             Kp = [{}], Kd = [{}];",
            kp.join(", "),
            kd.join(", ")
        ),
        format!(
            "plant integrated by classical RK4, {} steps per period; noise seed {}.",
            config.substeps, config.seed
        ),
        "q, qd, u: true value plus Gaussian noise (std below); qdd = (qd[k+1] - qd[k]) / dt of the noisy qd.".to_owned(),
    ]);
    let comment_refs: Vec<&str> = comments.iter().map(String::as_str).collect();
    Ok(data.to_text(&comment_refs))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::{abs_diff_eq, assert_abs_diff_eq};

    #[test]
    fn bad_configs_give_errors() {
        let zero = SimConfig {
            samples: 0,
            ..SimConfig::default()
        };
        assert_eq!(simulate(&zero), Err(SimError::NothingToSimulate));
        // q3 ≡ 0 on the homework's robot: joint 2 has no inertia at all.
        let mut through_zero = SimConfig::ideal();
        through_zero.reference[2].offset = 0.0;
        through_zero.reference[2].amplitude = 0.0;
        match simulate(&through_zero) {
            Err(e @ SimError::Diverged { .. }) => assert!(e.to_string().contains("diverged")),
            other => panic!("expected divergence, got {other:?}"),
        }
        // The real robot's own inertia I2 keeps joint 2 finite there.
        through_zero.unmodelled = SimConfig::default().unmodelled;
        assert!(simulate(&through_zero).is_ok());

        let mut negative = SimConfig::default();
        negative.unmodelled.viscous[1] = -0.3;
        assert_eq!(
            simulate(&negative).unwrap_err().to_string(),
            "cannot simulate this robot: b2=-0.3: b2 is a friction coefficient and cannot be \
             negative"
        );
        let mut massless = SimConfig::default();
        massless.parameters.m2 = 0.0;
        assert_eq!(
            simulate(&massless).unwrap_err().to_string(),
            "cannot simulate this robot: m2=0: m2 is a mass and must be positive"
        );
    }

    #[test]
    fn forward_dynamics_inverts_inverse_dynamics() {
        let config = SimConfig::default();
        let (q, qd, qdd) = ([0.1, 0.3, 0.45], [-0.2, 4.0, 0.7], [3.0, -20.0, 11.0]);
        for e in [Unmodelled::NONE, config.unmodelled] {
            let p = &config.parameters;
            let u = robot_inverse_dynamics(p, &e, q, qd, qdd);
            let back = forward_dynamics(p, &e, q, qd, u);
            for j in 0..3 {
                assert!(abs_diff_eq!(back[j], qdd[j], epsilon = 1e-12), "joint {j}");
            }
        }
        // Without the effects the robot is the homework's.
        let p = &config.parameters;
        let homework = inverse_dynamics(p, q, qd, qdd);
        let robot = robot_inverse_dynamics(p, &Unmodelled::NONE, q, qd, qdd);
        for j in 0..3 {
            assert!(
                abs_diff_eq!(homework[j], robot[j], epsilon = 1e-12),
                "joint {j}"
            );
        }
        // The effects' terms, one by one.
        let e = config.unmodelled;
        let real = robot_inverse_dynamics(p, &e, q, qd, qdd);
        let coulomb = |j: usize| e.coulomb[j] * (qd[j] / e.coulomb_velocity).tanh();
        let expected = [
            homework[0] + e.viscous[0] * qd[0] + coulomb(0),
            homework[1] + e.inertia2 * qdd[1] + e.viscous[1] * qd[1] + coulomb(1),
            homework[2] + e.viscous[2] * qd[2] + coulomb(2),
        ];
        for j in 0..3 {
            assert!(
                abs_diff_eq!(real[j], expected[j], epsilon = 1e-12),
                "joint {j}"
            );
        }
    }

    #[test]
    fn rk4_is_fourth_order() {
        // Joint 1 under constant u is a parabola, which RK4 integrates exactly;
        // joints 2 and 3 couple nonlinearly: halving h must cut the error ~16×.
        let p = SimConfig::default().parameters;
        let x0: State = [[0.0, 0.0, 0.5], [0.1, 3.0, -0.5]];
        let u = [40.0, 2.0, 5.0];
        let run = |e: &Unmodelled, steps: usize| {
            let mut x = x0;
            for _ in 0..steps {
                x = rk4_step(&p, e, x, u, 0.02 / steps as f64);
            }
            x
        };
        let none = &Unmodelled::NONE;
        let reference = run(none, 4096);
        let err = |steps: usize| (run(none, steps)[0][1] - reference[0][1]).abs();
        let ratio = err(8) / err(16);
        assert!((12.0..20.0).contains(&ratio), "error ratio {ratio}");
        let t: f64 = 0.02;
        let exact_q1 = 0.1 * t + 0.5 * (u[0] / (p.m1 + p.m2) - p.g) * t * t;
        assert_abs_diff_eq!(run(none, 3)[0][0], exact_q1, epsilon = 1e-15);
        // With friction and I2, away from a velocity reversal, still fourth order.
        let real = &SimConfig::default().unmodelled;
        let reference = run(real, 4096);
        let err = |steps: usize| (run(real, steps)[0][1] - reference[0][1]).abs();
        let ratio = err(8) / err(16);
        assert!(
            (12.0..20.0).contains(&ratio),
            "error ratio with friction {ratio}"
        );
    }

    /// Largest |u_k − model(q_k, q̇_k, q̈_k)| per joint over the noise-free log.
    fn worst_mismatch(config: &SimConfig) -> [f64; 3] {
        let config = SimConfig {
            noise: SensorNoise {
                q: 0.0,
                qd: 0.0,
                u: 0.0,
            },
            ..config.clone()
        };
        let data = simulate_data(&config).unwrap();
        let (p, e) = (&config.parameters, &config.unmodelled);
        let mut worst = [0.0_f64; 3];
        for k in 0..data.len() {
            let at = |s: &[Vec<f64>; 3]| [s[0][k], s[1][k], s[2][k]];
            let u = robot_inverse_dynamics(p, e, at(data.q()), at(data.qd()), at(data.qdd()));
            for j in 0..3 {
                worst[j] = worst[j].max((u[j] - data.u()[j][k]).abs());
            }
        }
        // q3 stays well away from 0, every joint moves both ways.
        assert!(data.q()[2].iter().all(|&q3| q3 > 0.3));
        for j in 0..3 {
            let (lo, hi) = data.qdd()[j]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            assert!(hi - lo > 10.0, "joint {j} barely accelerates: {lo}..{hi}");
            let qd = &data.qd()[j];
            assert!(qd.iter().any(|&v| v > 0.1) && qd.iter().any(|&v| v < -0.1));
        }
        let range = |u: &[f64]| {
            u.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
                - u.iter().fold(f64::INFINITY, |a, &b| a.min(b))
        };
        std::array::from_fn(|j| worst[j] / range(&data.u()[j]))
    }

    #[test]
    fn noise_free_simulation_satisfies_the_robots_model_up_to_discretization() {
        // Without noise, u_k = ID(q_k, q̇_k, q̈_k) holds exactly for joint 1 of
        // the homework's robot (constant acceleration under constant u), and
        // to O(Δt) elsewhere: pairing u_k with the mean acceleration of the
        // following period while the state is taken at the sample. Relative to
        // each signal's range, measured 0.91 % (u2) and 0.20 % (u3) on the
        // homework's robot; on the real one 3.8 %, 0.45 % and 3.0 %, the extra
        // on u1 and u3 being Coulomb friction that reverses between two
        // samples (at most 2 fc_j, 4 % of those ranges).
        let ideal = worst_mismatch(&SimConfig::ideal());
        assert!(ideal[0] < 1e-9, "{ideal:?}");
        assert!(ideal[1] < 0.015 && ideal[2] < 0.005, "{ideal:?}");
        let real = worst_mismatch(&SimConfig::default());
        assert!(
            real[0] < 0.05 && real[1] < 0.01 && real[2] < 0.04,
            "{real:?}"
        );
    }

    #[test]
    fn file_text_parses_back_with_its_truth() {
        let config = SimConfig::default();
        let text = simulate(&config).unwrap();
        let data = SpinbotData::parse(&text, "sim").unwrap();
        assert_eq!(data, simulate_data(&config).unwrap());
        let truth = data.truth().unwrap();
        assert_eq!(*truth, config.truth());
        assert_eq!(truth.parameters.m1, 0.4);
        assert_eq!(truth.inertia2, Some(0.75));
        assert_eq!(truth.coulomb, [Some(1.5), Some(0.4), Some(1.5)]);
        assert_eq!(data.len(), 100);
        // Every effect is described in the comments, with its size.
        for needle in [
            "I2 = 0.75 kg m^2",
            "b = [2, 0.3, 2]",
            "fc = [1.5, 0.4, 1.5]",
        ] {
            assert!(text.contains(needle), "{needle} missing from the header");
        }
        // The homework's robot declares no effect.
        let ideal = SimConfig::ideal().truth();
        assert_eq!((ideal.inertia2, ideal.viscous), (None, [None; 3]));
        assert!(
            simulate(&SimConfig::ideal())
                .unwrap()
                .contains("no inertia or friction")
        );
    }
}
