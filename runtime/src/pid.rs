//! Decentralized control: a discrete PID per axis (filtered derivative, output saturation,
//! anti-windup), and a deterministic tuner to step-response specifications.

use crate::decouple::{Rational, Siso};
use crate::linear::{C64, Poly};
use crate::metrics::step_metrics;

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
        Rational { num, den }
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

/// Step-response specifications of one loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spec {
    /// Largest overshoot, percent of the step.
    pub overshoot_percent: f64,
    /// Largest 2 % settling time [s].
    pub settling_time: f64,
}

/// A tuned loop and what it achieves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuned {
    pub gains: PidGains,
    pub overshoot_percent: f64,
    pub settling_time: f64,
    /// Crossover frequency of the design [rad/s].
    pub crossover: f64,
}

/// Why no gains meet a specification.
#[derive(Debug, Clone, PartialEq)]
pub enum TuningError {
    /// No candidate met the specification; the best found (least violation) is reported.
    Unmeetable {
        spec: Spec,
        best_overshoot_percent: f64,
        best_settling_time: Option<f64>,
    },
    /// The plant has a zero or non-finite gain at every candidate crossover.
    NoGain,
}

impl std::fmt::Display for TuningError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TuningError::Unmeetable {
                spec,
                best_overshoot_percent,
                best_settling_time,
            } => write!(
                f,
                "cannot meet overshoot ≤ {} % and settling ≤ {} s: the best stable design reaches {:.2} % and {}",
                spec.overshoot_percent,
                spec.settling_time,
                best_overshoot_percent,
                best_settling_time.map_or("never settles".to_string(), |t| format!("{t:.3} s"))
            ),
            TuningError::NoGain => write!(f, "the plant has no usable gain on the frequency grid"),
        }
    }
}

impl std::error::Error for TuningError {}

/// Closed-loop unit-step response of C G / (1 + C G) over six time constants of the slowest
/// closed-loop pole, at least `min_t_end` and at most ten times it (so that a slow tail
/// cannot hide beyond the window), 1500 samples; `None` if the loop is unstable or blows up.
pub fn closed_loop_step(g: &Rational, c: &Rational, min_t_end: f64) -> Option<(Vec<f64>, Vec<f64>)> {
    let ln = c.num.mul(&g.num);
    let ld = c.den.mul(&g.den);
    let den = ln.add(&ld);
    let roots = den.roots();
    let scale = roots.iter().map(|r| r.norm()).fold(1.0, f64::max);
    if roots.iter().any(|r| r.re >= -1e-9 * scale) {
        return None;
    }
    let slowest = roots.iter().map(|r| -r.re).fold(f64::INFINITY, f64::min);
    let t_end = min_t_end.max(6.0 / slowest).min(10.0 * min_t_end);
    let dt = t_end / 1500.0;
    let mut sys = Siso::new(&Rational { num: ln, den });
    let steps = 1500;
    let (mut t, mut y) = (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1));
    for k in 0..=steps {
        t.push(k as f64 * dt);
        let v = sys.output(1.0);
        if !v.is_finite() || v.abs() > 1e6 {
            return None;
        }
        y.push(v);
        sys.advance(1.0, dt);
    }
    Some((t, y))
}

/// Sign of the low-frequency gain of G with its poles at s = 0 removed: num(0) / (den / sᵏ)(0).
fn dc_sign(g: &Rational) -> f64 {
    let last_nonzero = |p: &Poly| p.coeffs().iter().rev().find(|c| **c != 0.0).copied().unwrap_or(0.0);
    if last_nonzero(&g.num) * last_nonzero(&g.den) < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// (ω_c T_d, ω_c T_i) pairs of the search: derivative and integral action relative to the crossover.
const SHAPES: [(f64, f64); 12] = [
    (0.25, 4.0),
    (0.5, 4.0),
    (1.0, 4.0),
    (0.5, 8.0),
    (1.0, 8.0),
    (2.0, 8.0),
    (1.0, 16.0),
    (2.0, 16.0),
    (4.0, 16.0),
    (2.0, 32.0),
    (4.0, 32.0),
    (8.0, 64.0),
];

/// Tunes a PID on G(s) (input → output of one loop) to `spec`, deterministically: for a
/// grid of crossovers ω_c and derivative/integral shapes, Kp sets |C(jω_c) G(jω_c)| = 1; of
/// the stable designs meeting the spec, the one settling first wins.
pub fn tune(g: &Rational, spec: Spec) -> Result<Tuned, TuningError> {
    let t_end = 2.0 * spec.settling_time;
    let mut best: Option<Tuned> = None;
    let mut least_bad: Option<(f64, f64, Option<f64>)> = None; // (violation, overshoot, settling)
    let mut any_gain = false;
    let omegas: Vec<f64> = (0..56).map(|k| 0.02 * 10f64.powf(k as f64 * 5.0 / 55.0)).collect();
    for &wc in &omegas {
        for (td_ratio, ti_ratio) in SHAPES {
            let td = td_ratio / wc;
            let ti = ti_ratio / wc;
            let shape = PidGains {
                kp: 1.0,
                ki: 1.0 / ti,
                kd: td,
                tau: td / 10.0,
            };
            let s = C64::new(0.0, wc);
            let mag = (shape.transfer().eval(s) * g.eval(s)).norm();
            if !(mag.is_finite() && mag > 0.0) {
                continue;
            }
            any_gain = true;
            let kp = 1.0 / mag;
            // A negative plant gain needs a negative controller gain.
            let sign = dc_sign(g);
            let gains = PidGains {
                kp: sign * kp,
                ki: sign * kp / ti,
                kd: sign * kp * td,
                tau: td / 10.0,
            };
            let Some((t, y)) = closed_loop_step(g, &gains.transfer(), t_end) else {
                continue;
            };
            let m = step_metrics(&t, &y, 1.0, 0.0, 0.02);
            let os = 100.0 * m.overshoot.max(0.0);
            let st = m.settling_time.map(|v| v.max(0.0));
            let meets = os <= spec.overshoot_percent && st.is_some_and(|v| v <= spec.settling_time);
            if meets {
                let cand = Tuned {
                    gains,
                    overshoot_percent: os,
                    settling_time: st.unwrap_or(0.0),
                    crossover: wc,
                };
                if best.is_none_or(|b| cand.settling_time < b.settling_time - 1e-12) {
                    best = Some(cand);
                }
            } else {
                let violation = (os / spec.overshoot_percent.max(1e-9)).max(st.map_or(1e9, |v| v / spec.settling_time));
                if least_bad.is_none_or(|(v, _, _)| violation < v) {
                    least_bad = Some((violation, os, st));
                }
            }
        }
    }
    match (best, least_bad) {
        (Some(b), _) => Ok(b),
        (None, Some((_, os, st))) => Err(TuningError::Unmeetable {
            spec,
            best_overshoot_percent: os,
            best_settling_time: st,
        }),
        (None, None) if !any_gain => Err(TuningError::NoGain),
        (None, None) => Err(TuningError::Unmeetable {
            spec,
            best_overshoot_percent: f64::INFINITY,
            best_settling_time: None,
        }),
    }
}
