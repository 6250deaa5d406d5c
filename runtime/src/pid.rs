//! Decentralized control: a discrete PID per axis (filtered derivative, output saturation,
//! anti-windup) and the axis loops built from it; their tuning is in [`crate::tune`].

use crate::lti::{Poly, Rational, feedback, times_s};

/// Gains of u = Kp e + Ki ∫e + Kd ė_f, with ė_f the derivative filtered by 1/(1 + s Td/N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// Derivative filter time constant τ = Td / N [s].
    pub tau: f64,
}

impl PidGains {
    /// C(s) = [Kd s² + Kp s (1 + τs) + Ki (1 + τs)] / [s (1 + τs)].
    pub fn transfer(&self) -> Rational {
        let (kp, ki, kd, t) = (self.kp, self.ki, self.kd, self.tau);
        let num = Poly::new(&[kd + kp * t, kp + ki * t, ki]);
        let den = Poly::new(&[t, 1.0, 0.0]);
        Rational::new(num, den)
    }
}

/// A discrete PID (backward-Euler filtered derivative, clamping anti-windup).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    pub gains: PidGains,
    /// Output limits (symmetric), ∞ for none.
    pub limit: f64,
    pub period: f64,
    integral: f64,
    d_state: f64,
    last_error: Option<f64>,
}

impl Pid {
    /// A controller at rest: the error before the first sample is taken as zero, so a step
    /// at the first sample passes the (filtered) derivative kick, as in the continuous design.
    pub fn new(gains: PidGains, period: f64, limit: f64) -> Self {
        Pid {
            gains,
            limit,
            period,
            integral: 0.0,
            d_state: 0.0,
            last_error: Some(0.0),
        }
    }

    /// u for the error e = reference − measurement at this sample.
    pub fn step(&mut self, e: f64) -> f64 {
        let g = &self.gains;
        let h = self.period;
        let de = match self.last_error {
            Some(prev) => (e - prev) / h,
            None => 0.0,
        };
        self.last_error = Some(e);
        // Filtered derivative: τ ḋ + d = ė, backward Euler.
        self.d_state = (g.tau * self.d_state + h * de) / (g.tau + h);
        let unsat = g.kp * e + g.ki * (self.integral + e * h) + g.kd * self.d_state;
        let u = unsat.clamp(-self.limit, self.limit);
        // Integrate only while not pushing further into saturation.
        if u == unsat || (unsat > u) != (e > 0.0) {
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
            AxisLoop::Pid(p) => feedback(&p.transfer(), g),
            AxisLoop::Cascade { kp, velocity } => {
                let inner = feedback(&velocity.transfer(), &times_s(g));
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

    /// The command for reference r, measurement y and its velocity yd (unused by a PID).
    pub fn step(&mut self, r: f64, y: f64, yd: f64) -> f64 {
        match self.design {
            AxisLoop::Pid(_) => self.pid.step(r - y),
            AxisLoop::Cascade { kp, .. } => self.pid.step(kp * (r - y) - yd),
        }
    }
}
