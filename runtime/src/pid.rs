//! Decentralized control: a discrete two-degree-of-freedom PID per axis (derivative on the
//! measurement, setpoint weight, output saturation, anti-windup) and the axis loops built from
//! it; their tuning is in [`crate::tune`].

use crate::lti::{Poly, Rational, feedback, times_s};

/// Gains of the two-degree-of-freedom PID u = Kp (b r − y) + Ki ∫(r − y) − Kd ẏ_f: the
/// derivative acts on the measurement (filtered by 1/(1 + τs)), so a reference step gives no
/// derivative kick, and the proportional term sees the reference weighted by b. b = 1 keeps
/// the full proportional response of the thesis's PID; b < 1 softens it further. The loop
/// gain (stability, margins) is C(s) whatever b: only the zeros of y/r change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// Derivative filter time constant τ = Td / N [s].
    pub tau: f64,
    /// Setpoint weight of the proportional term.
    pub b: f64,
}

impl PidGains {
    /// The feedback path C(s) = [Kd s² + Kp s (1 + τs) + Ki (1 + τs)] / [s (1 + τs)].
    pub fn transfer(&self) -> Rational {
        let (kp, ki, kd, t) = (self.kp, self.ki, self.kd, self.tau);
        let num = Poly::new(&[kd + kp * t, kp + ki * t, ki]);
        let den = Poly::new(&[t, 1.0, 0.0]);
        Rational::new(num, den)
    }

    /// The closed loop y/r = F G / (1 + C G) on the plant `g`, F = b Kp + Ki/s over C's
    /// denominator s (1 + τs).
    pub fn closed_loop(&self, g: &Rational) -> Rational {
        let (bkp, ki, t) = (self.b * self.kp, self.ki, self.tau);
        let (den, _) = self.reference_paths(g);
        Rational::new(Poly::new(&[bkp * t, bkp + ki * t, ki]).mul(&g.num), den)
    }

    /// The closed-loop denominator C.num G.num + s(1 + τs) G.den, uncancelled, and the
    /// numerators of the reference's proportional path Kp G and integral path (Ki/s) G over
    /// it: y_b = b y_P + y_I.
    pub fn reference_paths(&self, g: &Rational) -> (Poly, [Poly; 2]) {
        let (kp, ki, kd, t) = (self.kp, self.ki, self.kd, self.tau);
        let c_num = Poly::new(&[kd + kp * t, kp + ki * t, ki]);
        let den = c_num.mul(&g.num).add(&Poly::new(&[t, 1.0, 0.0]).mul(&g.den));
        let proportional = Poly::new(&[kp * t, kp, 0.0]).mul(&g.num);
        let integral = Poly::new(&[ki * t, ki]).mul(&g.num);
        (den, [proportional, integral])
    }
}

/// A discrete two-degree-of-freedom PID (backward-Euler filtered derivative of the
/// measurement). Standalone ([`Pid::step`]) it clamps its own output with clamping
/// anti-windup; behind a decoupler and saturating actuators it is conditioned instead
/// ([`Pid::output`] then [`Pid::condition`] with what the actuators realized).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    pub gains: PidGains,
    /// Output limits (symmetric), ∞ for none.
    pub limit: f64,
    pub period: f64,
    integral: f64,
    d_state: f64,
    last_measurement: Option<f64>,
    /// The error and output of the last [`Pid::output`], until [`Pid::condition`].
    pending: Option<(f64, f64)>,
}

impl Pid {
    /// A controller at rest: the measurement's derivative is zero at the first sample.
    pub fn new(gains: PidGains, period: f64, limit: f64) -> Self {
        Pid {
            gains,
            limit,
            period,
            integral: 0.0,
            d_state: 0.0,
            last_measurement: None,
            pending: None,
        }
    }

    /// The output for the reference r and the measurement y at this sample, unclamped; the
    /// integral advances when [`Pid::condition`] says what was realized.
    pub fn output(&mut self, r: f64, y: f64) -> f64 {
        let (e, unsat) = self.unsaturated(r, y);
        self.pending = Some((e, unsat));
        unsat
    }

    /// Advances the integral as if the output had been `realized` (the conditioning technique
    /// of Hanus, Kinnaert and Henrotte, Automatica 23(6), 1987: the reference is replaced by
    /// the realizable one, r_r = r + (realized − c) / (Kp b + Ki h), the output's direct
    /// feedthrough from r). `realized` equal to the output: the plain integral, bit for bit.
    /// Without feedthrough (Kp b + Ki h = 0) the integral holds.
    pub fn condition(&mut self, realized: f64) {
        let Some((e, c)) = self.pending.take() else { return };
        let h = self.period;
        if realized == c {
            self.integral += e * h;
            return;
        }
        let k = self.gains.kp * self.gains.b + self.gains.ki * h;
        if k > 0.0 && k.is_finite() {
            self.integral += (e + (realized - c) / k) * h;
        }
    }

    /// Drops the last output without integrating (a saturation that cannot be conditioned).
    pub fn hold(&mut self) {
        self.pending = None;
    }

    /// The derivative state advanced, and (e, the unclamped output) for r, y.
    fn unsaturated(&mut self, r: f64, y: f64) -> (f64, f64) {
        let g = &self.gains;
        let h = self.period;
        let dy = match self.last_measurement {
            Some(prev) => (y - prev) / h,
            None => 0.0,
        };
        self.last_measurement = Some(y);
        // Filtered derivative of −y: τ ḋ + d = −ẏ, backward Euler.
        self.d_state = (g.tau * self.d_state - h * dy) / (g.tau + h);
        let e = r - y;
        (
            e,
            g.kp * (g.b * r - y) + g.ki * (self.integral + e * h) + g.kd * self.d_state,
        )
    }

    /// u for the reference r and the measurement y at this sample.
    pub fn step(&mut self, r: f64, y: f64) -> f64 {
        self.step_held(r, y, false)
    }

    /// [`Pid::step`]; with `hold` the integral keeps its value (the actuator behind a decoupler
    /// saturated at the last sample: conditional-integration anti-windup).
    pub fn step_held(&mut self, r: f64, y: f64, hold: bool) -> f64 {
        let h = self.period;
        let (e, unsat) = self.unsaturated(r, y);
        let u = unsat.clamp(-self.limit, self.limit);
        // Integrate only while not pushing further into saturation.
        if !hold && (u == unsat || (unsat > u) != (e > 0.0)) {
            self.integral += e * h;
        }
        u
    }
}

/// One axis's decentralized loop: a PID on the error, or cascade position/velocity loops
/// (c = C_v(s)[K_p (r − y) − ẏ], the velocity measured).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisLoop {
    Pid(PidGains),
    Cascade { kp: f64, velocity: PidGains },
}

impl AxisLoop {
    /// The closed loop y/r on the position plant `g` (continuous design).
    pub fn closed_loop(&self, g: &Rational) -> Rational {
        match self {
            AxisLoop::Pid(p) => p.closed_loop(g),
            AxisLoop::Cascade { kp, velocity } => {
                let inner = velocity.closed_loop(&times_s(g));
                feedback(&Rational::constant(*kp), &Rational::new(inner.num, inner.den.times_s()))
            }
        }
    }
}
/// A running axis controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisController {
    pub design: AxisLoop,
    pid: Pid,
}

impl AxisController {
    pub fn new(design: AxisLoop, period: f64, limit: f64) -> Self {
        let g = match design {
            AxisLoop::Pid(g) | AxisLoop::Cascade { velocity: g, .. } => g,
        };
        AxisController {
            design,
            pid: Pid::new(g, period, limit),
        }
    }

    /// New gains, the state kept (a gain-scheduled loop): the integral of the error and the
    /// derivative filter carry over.
    pub fn retune(&mut self, design: AxisLoop) {
        self.design = design;
        self.pid.gains = match design {
            AxisLoop::Pid(g) | AxisLoop::Cascade { velocity: g, .. } => g,
        };
    }

    /// The command for reference r, measurement y and its velocity yd (unused by a PID),
    /// unclamped; the integral waits for [`AxisController::condition`].
    pub fn output(&mut self, r: f64, y: f64, yd: f64) -> f64 {
        match self.design {
            AxisLoop::Pid(_) => self.pid.output(r, y),
            AxisLoop::Cascade { kp, .. } => self.pid.output(kp * (r - y), yd),
        }
    }

    /// The output when the reference's velocity ṙ is known (a planned move, with model
    /// feedforward): a cascade's velocity loop gets ṙ + kp (r − y); a PID acts on the
    /// tracking error r − y, its derivative on ṙ − ẏ (no setpoint weight: nothing is left
    /// for it to soften once the reference is smooth).
    pub fn tracking_output(&mut self, r: f64, rd: f64, y: f64, yd: f64) -> f64 {
        match self.design {
            AxisLoop::Pid(_) => self.pid.output(0.0, y - r),
            AxisLoop::Cascade { kp, .. } => self.pid.output(kp * (r - y) + rd, yd),
        }
    }

    /// What the actuators realized of the last output (see [`Pid::condition`]; a cascade's
    /// outer proportional loop has no state, its velocity PID is conditioned).
    pub fn condition(&mut self, realized: f64) {
        self.pid.condition(realized);
    }

    /// The integral keeps its value (see [`Pid::hold`]).
    pub fn hold(&mut self) {
        self.pid.hold();
    }

    /// [`AxisController::output`] realized as computed (no saturation).
    pub fn step(&mut self, r: f64, y: f64, yd: f64) -> f64 {
        let c = self.output(r, y, yd);
        self.condition(c);
        c
    }
}
