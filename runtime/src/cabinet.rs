//! The loop between a controller and the arm (docs/loop.md): what the controller reads —
//! link states, or motor encoders and an observer — and how its output reaches the motor —
//! after a computation delay, through a first-order current loop. One implementation for
//! every controller and experiment: [`Cabinet`] wraps any [`Controller`].

use crate::dynamics::Drive;
use crate::lti::zoh;
use crate::plant::{Input, State};
use crate::sim::{ControlError, Controller};
use flexjoint_generated::elastic::motor_friction;
use nalgebra::{DMatrix, SMatrix, SVector};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution as _, Normal};

/// The most control periods of computation delay a loop accepts.
pub const MAX_DELAY: usize = 1000;

/// What the controller measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sensing {
    /// The link and motor positions q, θ (white noise of σ `noise` [rad] on each), the
    /// velocities as their filtered difference (the thesis's setting).
    Link { noise: f64 },
    /// The motor encoders only: θ quantized to the drive's counts per motor revolution, after
    /// white noise of σ `noise` counts; q, q̇, θ, θ̇ from a per-joint observer.
    Motor { noise: f64 },
}

/// The loop's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopModel {
    pub sensing: Sensing,
    /// Control periods between a measurement and the torque computed from it (0: the same
    /// sample, the thesis's setting).
    pub delay: usize,
    /// The torque follows its reference through the drive's first-order current loop of
    /// bandwidth ω_c; `false`: at once.
    pub current_loop: bool,
    /// Time constant [s] of the filtered difference (link sensing).
    pub velocity_filter: f64,
    /// The slowest observer pole [rad/s] (motor sensing); the five poles of each joint's
    /// observer are this times 1, 1.25, 1.5, 1.75 and 2.
    pub observer_bandwidth: f64,
    /// Seed of the measurement noise.
    pub seed: u64,
}

impl LoopModel {
    /// Exact link states, no delay, instant torque: the thesis's loop.
    pub fn thesis(velocity_filter: f64) -> Self {
        LoopModel {
            sensing: Sensing::Link { noise: 0.0 },
            delay: 0,
            current_loop: false,
            velocity_filter,
            observer_bandwidth: DEFAULT_OBSERVER_BANDWIDTH,
            seed: 0,
        }
    }

    /// A controller cabinet's loop: motor encoders with half a count of noise, the observer,
    /// one period of delay, the current loop.
    pub fn industrial(velocity_filter: f64) -> Self {
        LoopModel {
            sensing: Sensing::Motor { noise: 0.5 },
            delay: 1,
            current_loop: true,
            ..Self::thesis(velocity_filter)
        }
    }
}

/// The observer's slowest pole by default [rad/s].
pub const DEFAULT_OBSERVER_BANDWIDTH: f64 = 150.0;

/// Why a loop cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoopError {
    #[error("computation delay of {delay} periods: at most {MAX_DELAY}")]
    Delay { delay: usize },
    #[error("{what} = {value}: must be positive and finite")]
    Setting { what: &'static str, value: f64 },
    #[error("joint {joint}: the observer's poles could not be placed (placed {placed:e} from the target)")]
    Observer { joint: usize, placed: f64 },
}

type Mat5 = SMatrix<f64, 5, 5>;
type Vec5 = SVector<f64, 5>;

/// One joint's observer on the linearized elastic joint with a load torque d:
/// z = [q, q̇, θ, θ̇, d], m q̈ = K(θ−q) + D_ml(θ̇−q̇) − D_l q̇ + d,
/// B θ̈ = τ − f(θ̇) − K(θ−q) − D_ml(θ̇−q̇) − D_m θ̇, ḋ = 0; measured θ. Sampled exactly (ZOH on τ),
/// corrected each sample: ẑ⁻ = Φ ẑ + Γ τ, ẑ = ẑ⁻ + L (θ_meas − θ̂⁻).
#[derive(Debug, Clone, PartialEq)]
pub struct JointObserver {
    pub phi: Mat5,
    pub gamma: Vec5,
    pub gain: Vec5,
    pub z: Vec5,
}

/// Builds joint `i`'s observer (see [`JointObserver`]).
pub fn joint_observer<const N: usize>(
    drive: &Drive<N>,
    i: usize,
    m: f64,
    period: f64,
    poles: [f64; 5],
) -> Result<JointObserver, LoopError> {
    let (k, b) = (drive.stiffness[i], drive.rotor_inertia[i]);
    let (dml, dl, dm) = (
        drive.transmission_damping[i],
        drive.link_damping[i],
        drive.motor_damping[i],
    );
    let rows = [
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [-k / m, -(dml + dl) / m, k / m, dml / m, 1.0 / m],
        [0.0, 0.0, 0.0, 1.0, 0.0],
        [k / b, dml / b, -k / b, -(dml + dm) / b, 0.0],
        [0.0; 5],
    ];
    let a = DMatrix::from_fn(5, 5, |r, c| rows[r][c]);
    let bu = DMatrix::from_column_slice(5, 1, &[0.0, 0.0, 0.0, 1.0 / b, 0.0]);
    let (phi, gamma) = zoh(&a, &bu, period);
    let phi = Mat5::from_fn(|r, c| phi[(r, c)]);
    let gamma = Vec5::from_fn(|r, _| gamma[(r, 0)]);
    let gain = place(&phi, period, poles).ok_or(LoopError::Observer {
        joint: i + 1,
        placed: f64::INFINITY,
    })?;
    // The error of the corrected estimate evolves as e⁺ = (I − L C) Φ e: its eigenvalues
    // must be the targets (checked through the characteristic polynomial's coefficients).
    let closed = (Mat5::identity() - gain * c_row().transpose()) * phi;
    let target = char_poly(&poles.map(|p| f64::exp(p * period)));
    let got = char_poly_of(&closed);
    let placed = target.iter().zip(&got).fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    if placed.is_nan() || placed > 1e-6 {
        return Err(LoopError::Observer { joint: i + 1, placed });
    }
    Ok(JointObserver {
        phi,
        gamma,
        gain,
        z: Vec5::zeros(),
    })
}

/// The measured output θ: C = [0 0 1 0 0].
fn c_row() -> Vec5 {
    Vec5::new(0.0, 0.0, 1.0, 0.0, 0.0)
}

/// The coefficients c₀…c₄ of Π(z − zᵢ) = z⁵ + c₄ z⁴ + … + c₀.
fn char_poly(roots: &[f64; 5]) -> [f64; 5] {
    let mut p = [0.0; 6];
    p[0] = 1.0;
    for (deg, r) in roots.iter().enumerate() {
        for j in (1..=deg + 1).rev() {
            p[j] -= r * p[j - 1];
        }
    }
    // p[0] z⁵ + p[1] z⁴ + … + p[5]; return c₀…c₄.
    [p[5], p[4], p[3], p[2], p[1]]
}

/// The characteristic polynomial of a 5×5 matrix by the Faddeev–LeVerrier recursion.
fn char_poly_of(a: &Mat5) -> [f64; 5] {
    let mut c = [0.0; 6];
    c[5] = 1.0;
    let mut m = Mat5::zeros();
    for k in 1..=5 {
        m = a * m + Mat5::identity() * c[6 - k];
        c[5 - k] = -(a * m).trace() / k as f64;
    }
    [c[0], c[1], c[2], c[3], c[4]]
}

/// L placing the eigenvalues of (I − L C) Φ = Φ − L (C Φ) at e^{pᵢ h}: Ackermann's formula on
/// the pair (Φ, CΦ), written in the δ form Φ = I + h Δ (the eigenvalues (zᵢ − 1)/h of
/// Δ − (L/h) CΦ), whose observability matrix is as well scaled as the continuous one.
fn place(phi: &Mat5, h: f64, poles: [f64; 5]) -> Option<Vec5> {
    let delta = (phi - Mat5::identity()) / h;
    let ct = (c_row().transpose() * phi).transpose();
    // Rows CΦ Δᵏ, k = 0…4.
    let mut obs = Mat5::zeros();
    let mut row = ct.transpose();
    for k in 0..5 {
        obs.set_row(k, &row);
        row *= delta;
    }
    let lambda = poles.map(|p| (f64::exp(p * h) - 1.0) / h);
    let c = char_poly(&lambda);
    let mut alpha = Mat5::identity();
    let mut power = Mat5::identity();
    alpha *= c[0];
    for ck in c.iter().skip(1) {
        power *= delta;
        alpha += power * *ck;
    }
    power *= delta;
    alpha += power;
    let e5 = Vec5::new(0.0, 0.0, 0.0, 0.0, 1.0);
    let lu = obs.lu();
    let x = lu.solve(&e5)?;
    Some(alpha * x * h)
}

impl JointObserver {
    /// The estimate after measuring θ at a sample, `tau` the link torque applied since the
    /// previous one (`None` at the first sample: no prediction).
    fn update(&mut self, tau: Option<f64>, theta: f64) {
        if let Some(tau) = tau {
            self.z = self.phi * self.z + self.gamma * tau;
        }
        let innovation = theta - self.z[2];
        self.z += self.gain * innovation;
    }
}

/// The observer poles of a slowest pole ω [rad/s].
pub fn observer_poles(omega: f64) -> [f64; 5] {
    [1.0, 1.25, 1.5, 1.75, 2.0].map(|f| -f * omega)
}

/// How the controller's state is estimated from the measurements.
#[derive(Debug, Clone)]
enum Estimator<const N: usize> {
    /// Positions as measured; velocities τ v̇ + v = ẏ by backward Euler,
    /// v_k = (τ v_{k−1} + (y_k − y_{k−1})) / (τ + h), starting at rest.
    FilteredDifference {
        tau: f64,
        last: Option<([f64; N], [f64; N])>,
        velocity: ([f64; N], [f64; N]),
    },
    /// One [`JointObserver`] per joint.
    Observer(Box<[JointObserver; N]>),
}

/// A controller in a [`LoopModel`]: it reads the estimate, its output is delayed and passed
/// through the current loop. Also records the estimation error of q and q̇.
pub struct Cabinet<C, const N: usize> {
    pub inner: C,
    pub model: LoopModel,
    period: f64,
    drive: Drive<N>,
    input: Input,
    estimator: Estimator<N>,
    noise: Option<(Normal<f64>, ChaCha8Rng)>,
    /// Outputs computed and not yet applied, oldest first (a ring of `delay` entries).
    pending: Vec<[f64; N]>,
    next: usize,
    /// The current loop's torque at the end of the last period (in the controller's units).
    torque: [f64; N],
    /// The link torque applied over the last period (the observer's input).
    applied_link: Option<[f64; N]>,
    squared_error: ([f64; N], [f64; N]),
    samples: usize,
    last: Option<State<N>>,
}

impl<C: Controller<N>, const N: usize> Cabinet<C, N> {
    /// `inner` in `model` on a plant with `drive` whose input is `input`, at `period`; the
    /// observer starts at `estimate` and is designed with link inertias `link_inertia`
    /// (diag M at the design pose).
    pub fn new(
        inner: C,
        model: LoopModel,
        drive: &Drive<N>,
        input: Input,
        period: f64,
        link_inertia: [f64; N],
        estimate: &State<N>,
    ) -> Result<Self, LoopError> {
        if model.delay > MAX_DELAY {
            return Err(LoopError::Delay { delay: model.delay });
        }
        let positive = |what, value: f64| {
            if value > 0.0 && value.is_finite() {
                Ok(())
            } else {
                Err(LoopError::Setting { what, value })
            }
        };
        positive("control period", period)?;
        let (estimator, sigma) = match model.sensing {
            Sensing::Link { noise } => {
                positive("velocity filter time constant", model.velocity_filter)?;
                (
                    Estimator::FilteredDifference {
                        tau: model.velocity_filter,
                        last: None,
                        velocity: ([0.0; N], [0.0; N]),
                    },
                    noise,
                )
            }
            Sensing::Motor { noise } => {
                positive("observer bandwidth", model.observer_bandwidth)?;
                let poles = observer_poles(model.observer_bandwidth);
                let mut observers = Vec::with_capacity(N);
                for (i, m) in link_inertia.iter().enumerate() {
                    positive("link inertia M_ii", *m)?;
                    let mut o = joint_observer(drive, i, *m, period, poles)?;
                    o.z = Vec5::new(
                        estimate.q[i],
                        estimate.qd[i],
                        estimate.theta[i],
                        estimate.thetad[i],
                        0.0,
                    );
                    observers.push(o);
                }
                let observers: Box<[JointObserver; N]> = observers
                    .into_boxed_slice()
                    .try_into()
                    .unwrap_or_else(|_| unreachable!("one observer per joint"));
                (Estimator::Observer(observers), noise)
            }
        };
        let noise = (sigma > 0.0)
            .then(|| Normal::new(0.0, sigma).ok())
            .flatten()
            .map(|n| (n, ChaCha8Rng::seed_from_u64(model.seed)));
        Ok(Cabinet {
            inner,
            model,
            period,
            drive: *drive,
            input,
            estimator,
            noise,
            pending: vec![[0.0; N]; model.delay],
            next: 0,
            torque: [0.0; N],
            applied_link: None,
            squared_error: ([0.0; N], [0.0; N]),
            samples: 0,
            last: None,
        })
    }

    /// The measurement noise drawn from `rng` instead of the model's seed (a Monte-Carlo
    /// sample's own stream).
    pub fn with_rng(mut self, rng: ChaCha8Rng) -> Self {
        if let Some((_, r)) = &mut self.noise {
            *r = rng;
        }
        self
    }

    /// The link-side resolution of joint i's encoder [rad]: 2π / (counts · k_r).
    pub fn resolution(&self, i: usize) -> f64 {
        2.0 * std::f64::consts::PI / (self.drive.encoder_counts[i] * self.drive.gear_ratio[i])
    }

    /// What the controller reads of the true state `x` (and, for motor sensing, the
    /// quantized θ it was estimated from).
    pub fn estimate(&mut self, x: &State<N>) -> (State<N>, [f64; N]) {
        match &mut self.estimator {
            Estimator::FilteredDifference { tau, last, velocity } => {
                let mut m = *x;
                if let Some((n, rng)) = &mut self.noise {
                    for v in m.q.iter_mut().chain(m.theta.iter_mut()) {
                        *v += n.sample(rng);
                    }
                }
                if let Some((q, theta)) = last {
                    let (tau, h) = (*tau, self.period);
                    for i in 0..N {
                        velocity.0[i] = (tau * velocity.0[i] + (m.q[i] - q[i])) / (tau + h);
                        velocity.1[i] = (tau * velocity.1[i] + (m.theta[i] - theta[i])) / (tau + h);
                    }
                }
                *last = Some((m.q, m.theta));
                m.qd = velocity.0;
                m.thetad = velocity.1;
                (m, m.theta)
            }
            Estimator::Observer(observers) => {
                let mut measured = [0.0; N];
                let mut out = State::zeros();
                for (i, o) in observers.iter_mut().enumerate() {
                    let step = 2.0 * std::f64::consts::PI / (self.drive.encoder_counts[i] * self.drive.gear_ratio[i]);
                    let noise = self.noise.as_mut().map_or(0.0, |(n, rng)| n.sample(rng));
                    let counts = (x.theta[i] / step + noise).round();
                    measured[i] = counts * step;
                    let tau = self.applied_link.map(|t| {
                        let d = &self.drive;
                        let friction = d.gear_ratio[i]
                            * motor_friction(d.friction_max[i], d.friction_speed[i], d.gear_ratio[i] * o.z[3]);
                        t[i] - friction
                    });
                    o.update(tau, measured[i]);
                    (out.q[i], out.qd[i], out.theta[i], out.thetad[i]) = (o.z[0], o.z[1], o.z[2], o.z[3]);
                }
                (out, measured)
            }
        }
    }

    /// The link torque of a controller output u.
    fn link_torque(&self, u: &[f64; N]) -> [f64; N] {
        let d = &self.drive;
        std::array::from_fn(|i| match self.input {
            Input::LinkTorque => u[i],
            Input::MotorTorque => d.gear_ratio[i] * u[i],
            Input::Current => d.gear_ratio[i] * d.torque_constant[i] * u[i],
        })
    }

    /// What the controller read at the last sample.
    pub fn last_estimate(&self) -> Option<State<N>> {
        self.last
    }

    /// The RMS estimation errors of q and q̇ over the samples so far [rad, rad/s].
    pub fn estimation_rmse(&self) -> ([f64; N], [f64; N]) {
        let n = self.samples.max(1) as f64;
        let f = |s: &[f64; N]| std::array::from_fn(|i| (s[i] / n).sqrt());
        (f(&self.squared_error.0), f(&self.squared_error.1))
    }

    /// The output computed `delay` samples ago (this one's, without delay).
    fn delayed(&mut self, u: [f64; N]) -> [f64; N] {
        if self.pending.is_empty() {
            return u;
        }
        let out = std::mem::replace(&mut self.pending[self.next], u);
        self.next = (self.next + 1) % self.pending.len();
        out
    }

    /// What the plant receives over the coming period for the current reference r: r itself
    /// without a current loop; with one, the period's mean of τ(s) = r + (τ₀ − r) e^{−ω_c s}
    /// (the torque impulse exact; docs/loop.md).
    fn current_loop(&mut self, r: [f64; N]) -> [f64; N] {
        if !self.model.current_loop {
            return r;
        }
        std::array::from_fn(|i| {
            let wh = self.drive.current_bandwidth[i] * self.period;
            if !wh.is_finite() {
                self.torque[i] = r[i];
                return r[i];
            }
            let e = f64::exp(-wh);
            let start = self.torque[i] - r[i];
            self.torque[i] = r[i] + start * e;
            r[i] + start * (1.0 - e) / wh
        })
    }
}

impl<C: Controller<N>, const N: usize> Controller<N> for Cabinet<C, N> {
    fn control(&mut self, t: f64, x: &State<N>) -> Result<[f64; N], ControlError> {
        let (estimate, _) = self.estimate(x);
        for i in 0..N {
            self.squared_error.0[i] += (estimate.q[i] - x.q[i]).powi(2);
            self.squared_error.1[i] += (estimate.qd[i] - x.qd[i]).powi(2);
        }
        self.samples += 1;
        self.last = Some(estimate);
        let u = self.inner.control(t, &estimate)?;
        let reference = self.delayed(u);
        let applied = self.current_loop(reference);
        self.applied_link = Some(self.link_torque(&applied));
        Ok(applied)
    }
}
