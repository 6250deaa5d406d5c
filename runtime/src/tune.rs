//! Deterministic tuning of decentralized loops to step-response specifications: a PID
//! per axis, or cascade position/velocity loops; designs keep the margins of [`margins`].

use crate::lti::{C64, Poly, Rational, Siso, margins, open_loop, robust, times_s, zoh};
use crate::metrics::step_metrics;
use crate::pid::{AxisLoop, PidGains};
use nalgebra::{DMatrix, DVector};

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

/// The setpoint weights b the search tries with every (ω_c, shape) (see [`PidGains`]): b
/// leaves the loop gain, stability and margins as they are and shapes only the response to
/// the reference. With the derivative on the measurement, b = 1 overshoots the thesis's 5 %
/// on every scara2 q loop; a smaller b trades rise time for overshoot.
pub const SETPOINT_WEIGHTS: [f64; 4] = [1.0, 0.8, 0.6, 0.4];

/// Unit-step response of the closed loop `closed` (y/r) over six time constants of the
/// slowest closed-loop pole, at least `min_t_end` and at most ten times it (so that a slow
/// tail cannot hide beyond the window), 1500 samples; `None` if the loop is unstable or
/// blows up.
pub fn closed_loop_step(closed: &Rational, min_t_end: f64) -> Option<(Vec<f64>, Vec<f64>)> {
    closed_loop_steps(&closed.den, &[closed.num], min_t_end).map(|(t, mut ys)| (t, ys.remove(0)))
}

/// [`closed_loop_step`] of several numerators over one denominator: the realizations share
/// A and B (they depend on the denominator only), so one discretization and one state
/// trajectory serve every output. `None` if the loop is unstable or an output blows up.
pub fn closed_loop_steps(den: &Poly, nums: &[Poly], min_t_end: f64) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
    // A factor sᵏ common to the denominator and every numerator cancels (as in Rational::new),
    // for all of them at once so that they keep one denominator.
    let zeros = |p: &Poly| p.coeffs().iter().rev().take_while(|c| **c == 0.0).count();
    let k = nums.iter().map(zeros).fold(zeros(den), usize::min).min(den.degree());
    let cut = |p: &Poly| Poly::new(&p.coeffs()[..p.coeffs().len().saturating_sub(k)]);
    let den = cut(den);
    let roots = den.roots();
    let scale = roots.iter().map(|r| r.norm()).fold(1.0, f64::max);
    if roots.iter().any(|r| r.re >= -1e-9 * scale) {
        return None;
    }
    let slowest = roots.iter().map(|r| -r.re).fold(f64::INFINITY, f64::min);
    let t_end = min_t_end.max(6.0 / slowest).min(10.0 * min_t_end);
    let dt = t_end / 1500.0;
    // Exact discretization of the (frequency-scaled) realization: exp([A B; 0 0] dt) = [Φ Γ; 0 1],
    // so stiff loops cost no more than slow ones.
    let outputs: Vec<_> = nums
        .iter()
        .map(|num| Siso::with_denominator(&cut(num), &den).matrices())
        .collect();
    let (a, b, _, _) = outputs.first()?;
    if outputs.iter().any(|o| o.0 != *a || o.1 != *b) {
        return None;
    }
    let n = a.nrows();
    let (phi, gamma) = zoh(a, &DMatrix::from_column_slice(n, 1, b.as_slice()), dt);
    let gamma = gamma.column(0).clone_owned();
    let steps = 1500;
    let mut t = Vec::with_capacity(steps + 1);
    let mut ys = vec![Vec::with_capacity(steps + 1); nums.len()];
    let mut x = DVector::<f64>::zeros(n);
    for k in 0..=steps {
        t.push(k as f64 * dt);
        for ((_, _, c, d), y) in outputs.iter().zip(ys.iter_mut()) {
            let v = (c * &x)[0] + d;
            if !v.is_finite() || v.abs() > 1e6 {
                return None;
            }
            y.push(v);
        }
        x = &phi * &x + &gamma;
    }
    Some((t, ys))
}

/// The loop as it runs: the plant `g` (no delay factor: the hold is the delay) sampled
/// exactly with a zero-order hold at `period`, closed by the discrete [`crate::pid::AxisController`] of
/// `design`, a unit step at t = 0 over [0, t_end]. What it achieves (overshoot %, 2 %
/// settling time, ∞ when it does not settle), `None` when it diverges.
pub fn discrete_step(g: &Rational, design: AxisLoop, period: f64, t_end: f64) -> Option<(f64, f64)> {
    if !g.is_proper() || g.num.degree() >= g.den.degree() {
        return None;
    }
    let (a, b, c, d) = Siso::new(g).matrices();
    let n = a.nrows();
    let bm = DMatrix::from_column_slice(n, 1, b.as_slice());
    let (phi, gamma) = zoh(&a, &bm, period);
    let gamma = gamma.column(0).clone_owned();
    let mut ctrl = crate::pid::AxisController::new(design, period, f64::INFINITY);
    let steps = (t_end / period).round() as usize;
    let (mut t, mut y) = (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1));
    let mut x = DVector::<f64>::zeros(n);
    let mut u = 0.0;
    for k in 0..=steps {
        let yk = (&c * &x)[0] + d * u;
        // The measured velocity ẏ = C(Ax + Bu) (a strictly proper plant: no u term in y).
        let yd = (&c * (&a * &x + &b * u))[0];
        if !(yk.is_finite() && yk.abs() <= 1e6) {
            return None;
        }
        t.push(k as f64 * period);
        y.push(yk);
        u = ctrl.step(1.0, yk, yd);
        x = &phi * &x + &gamma * u;
    }
    let m = step_metrics(&t, &y, 1.0, 0.0, 0.02);
    Some((
        100.0 * m.overshoot.max(0.0),
        m.settling_time.map_or(f64::INFINITY, |v| v.max(0.0)),
    ))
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
pub const SHAPES: [(f64, f64); 17] = [
    (0.0, 1.0),
    (0.0, 2.0),
    (0.0, 4.0),
    (0.0, 8.0),
    (0.0, 16.0),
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

/// The search's grid: `crossovers` log-spaced crossovers over five decades from 0.02 rad/s,
/// each with every PID shape and setpoint weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub crossovers: usize,
    pub shapes: &'static [(f64, f64)],
    pub weights: &'static [f64],
}

impl Grid {
    /// The study's grid: 56 crossovers (11 per decade) × 17 shapes × 4 weights.
    pub const FULL: Grid = Grid {
        crossovers: 56,
        shapes: &SHAPES,
        weights: &SETPOINT_WEIGHTS,
    };
    /// A smoke run's grid (`study --quick`): 16 crossovers (3 per decade) × 5 shapes × 2
    /// weights, 1/27 of the candidates; loops may then miss a spec the full grid meets.
    pub const COARSE: Grid = Grid {
        crossovers: 16,
        shapes: &[(0.0, 2.0), (0.0, 8.0), (0.5, 4.0), (1.0, 8.0), (2.0, 16.0)],
        weights: &[1.0, 0.6],
    };

    /// The same crossovers with a proportional gain only.
    fn proportional(self) -> Grid {
        Grid {
            shapes: &PROPORTIONAL,
            weights: &[1.0],
            ..self
        }
    }

    fn omegas(self) -> impl Iterator<Item = f64> {
        let last = self.crossovers.saturating_sub(1).max(1) as f64;
        (0..self.crossovers).map(move |k| 0.02 * 10f64.powf(k as f64 * 5.0 / last))
    }
}

/// Tunes a PID on G(s) (input → output of one loop) to `spec`, deterministically: for a
/// grid of crossovers ω_c and derivative/integral shapes, Kp sets |C(jω_c) G(jω_c)| = 1; of
/// the stable designs meeting the spec, the one settling first wins.
pub fn tune(g: &Rational, spec: Spec) -> Result<Tuned, TuningError> {
    tune_below(g, spec, f64::INFINITY)
}

/// [`tune`] with the crossover kept at or below `max_crossover` [rad/s] (a discrete loop at
/// period h should stay well under the sampling frequency 2π/h).
pub fn tune_below(g: &Rational, spec: Spec, max_crossover: f64) -> Result<Tuned, TuningError> {
    search(g, spec, max_crossover, Grid::FULL).into_result(spec)
}

/// The outcome of a tuning search: the best design meeting the spec, else the one that
/// violates it least (by the larger of overshoot/spec and settling/spec).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Search {
    pub meeting: Option<Tuned>,
    pub least_bad: Option<Tuned>,
    any_gain: bool,
}

impl Search {
    /// The design to run with and whether it meets the spec.
    pub fn best_effort(&self) -> Option<(Tuned, bool)> {
        self.meeting.map(|t| (t, true)).or(self.least_bad.map(|t| (t, false)))
    }

    fn into_result(self, spec: Spec) -> Result<Tuned, TuningError> {
        match (self.meeting, self.least_bad) {
            (Some(b), _) => Ok(b),
            (None, Some(t)) => Err(TuningError::Unmeetable {
                spec,
                best_overshoot_percent: t.overshoot_percent,
                best_settling_time: t.settling_time.is_finite().then_some(t.settling_time),
            }),
            (None, None) if !self.any_gain => Err(TuningError::NoGain),
            (None, None) => Err(TuningError::Unmeetable {
                spec,
                best_overshoot_percent: f64::INFINITY,
                best_settling_time: None,
            }),
        }
    }
}

/// PID shapes of the search, or none (a proportional gain only: the cascade's position
/// loop, whose reference is not weighted).
const PROPORTIONAL: [(f64, f64); 1] = [(0.0, f64::INFINITY)];

/// The deterministic search behind [`tune`] over `grid`; its shapes are (ω_c T_d, ω_c T_i)
/// pairs, T_i = ∞ for no integral action, each tried with the grid's setpoint weights. A
/// design that never settles has settling time ∞.
pub fn search(g: &Rational, spec: Spec, max_crossover: f64, grid: Grid) -> Search {
    let (all, any_gain) = candidates(g, spec, max_crossover, grid);
    let mut out = Search {
        meeting: None,
        least_bad: None,
        any_gain,
    };
    let mut least_violation = f64::INFINITY;
    for (cand, meets) in all {
        if meets {
            if out.meeting.is_none_or(|b| cand.settling_time < b.settling_time - 1e-12) {
                out.meeting = Some(cand);
            }
        } else {
            let v = violation(&cand, spec);
            // ≤ with a first candidate too: a design that never settles is still reported.
            if v < least_violation || out.least_bad.is_none() {
                least_violation = v;
                out.least_bad = Some(cand);
            }
        }
    }
    out
}

/// The fastest candidate meeting `spec` and `accept`, among the `tries` fastest meeting
/// `spec`; else the candidate that violates `spec` least, flagged `false`.
pub fn best_of(
    all: &[(Tuned, bool)],
    spec: Spec,
    tries: usize,
    mut accept: impl FnMut(&Tuned) -> bool,
) -> Option<(Tuned, bool)> {
    let mut meeting: Vec<&Tuned> = all.iter().filter(|c| c.1).map(|c| &c.0).collect();
    meeting.sort_by(|a, b| a.settling_time.total_cmp(&b.settling_time));
    if let Some(t) = meeting.into_iter().take(tries).find(|t| accept(t)) {
        return Some((*t, true));
    }
    all.iter()
        .map(|c| c.0)
        .min_by(|a, b| violation(a, spec).total_cmp(&violation(b, spec)))
        .map(|t| (t, false))
}

/// How far a design is from `spec`: the larger of overshoot/spec and settling/spec.
fn violation(t: &Tuned, spec: Spec) -> f64 {
    (t.overshoot_percent / spec.overshoot_percent.max(1e-9)).max(t.settling_time / spec.settling_time)
}

/// What `gains` achieve on `g` (its exact closed-loop unit step) and whether that meets
/// `spec` with the margins of [`robust`]; `None` when the loop is unstable. `crossover` is
/// recorded as the design's.
pub fn evaluate(g: &Rational, gains: PidGains, spec: Spec, crossover: f64) -> Option<(Tuned, bool)> {
    evaluate_weighted(g, gains, &[gains.b], spec, crossover).pop()
}

/// [`evaluate`] for each setpoint weight of `weights` (`gains.b` ignored). The response is
/// linear in b, y_b = b y_P + y_I with y_P, y_I the steps of Kp G/(1 + C G) and
/// (Ki/s) G/(1 + C G), so two responses serve every weight. Empty when the loop is unstable.
pub fn evaluate_weighted(
    g: &Rational,
    gains: PidGains,
    weights: &[f64],
    spec: Spec,
    crossover: f64,
) -> Vec<(Tuned, bool)> {
    let min_t_end = 2.0 * spec.settling_time;
    let (den, nums) = gains.reference_paths(g);
    let Some((t, ys)) = closed_loop_steps(&den, &nums, min_t_end) else {
        return Vec::new();
    };
    let (yp, yi) = (&ys[0], &ys[1]);
    let c = gains.transfer();
    let mut robust_loop = None;
    let mut out = Vec::with_capacity(weights.len());
    for &b in weights {
        let y: Vec<f64> = yp.iter().zip(yi).map(|(p, i)| b * p + i).collect();
        if y.iter().any(|v| !v.is_finite() || v.abs() > 1e6) {
            continue;
        }
        let m = step_metrics(&t, &y, 1.0, 0.0, 0.02);
        let os = 100.0 * m.overshoot.max(0.0);
        let st = m.settling_time.map_or(f64::INFINITY, |v| v.max(0.0));
        let cand = Tuned {
            gains: PidGains { b, ..gains },
            overshoot_percent: os,
            settling_time: st,
            crossover,
        };
        // A design meets the spec with usable robustness only (margins computed for those
        // alone, once: b does not change the loop).
        let meets = os <= spec.overshoot_percent
            && st <= spec.settling_time
            && *robust_loop.get_or_insert_with(|| robust(&margins(&open_loop(&c, g))));
        out.push((cand, meets));
    }
    out
}

/// Every stable candidate of `grid` (crossovers × shapes × setpoint weights) with whether
/// it meets `spec`; and whether any had gain.
pub fn candidates(g: &Rational, spec: Spec, max_crossover: f64, grid: Grid) -> (Vec<(Tuned, bool)>, bool) {
    let mut all = Vec::new();
    let mut any_gain = false;
    let sign = dc_sign(g);
    let weights = grid.weights;
    for wc in grid.omegas().filter(|w| *w <= max_crossover) {
        for &(td_ratio, ti_ratio) in grid.shapes {
            let td = td_ratio / wc;
            let ki_rel = 1.0 / (ti_ratio / wc);
            let tau = if td > 0.0 { td / 10.0 } else { 0.0 };
            let shape = PidGains {
                kp: 1.0,
                ki: ki_rel,
                kd: td,
                tau,
                b: 1.0,
            };
            let s = C64::new(0.0, wc);
            let mag = (shape.transfer().eval(s) * g.eval(s)).norm();
            if !(mag.is_finite() && mag > 0.0) {
                continue;
            }
            any_gain = true;
            // A negative plant gain needs a negative controller gain.
            let kp = sign / mag;
            let gains = PidGains {
                kp,
                ki: kp * ki_rel,
                kd: kp * td,
                tau,
                b: 1.0,
            };
            all.extend(evaluate_weighted(g, gains, weights, spec, wc));
        }
    }
    (all, any_gain)
}
/// A tuned cascade: the velocity loop and the position loop around it, each with what it achieves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TunedCascade {
    pub design: AxisLoop,
    pub velocity: Tuned,
    pub velocity_meets: bool,
    pub position: Tuned,
    pub position_meets: bool,
}

/// Tunes cascade loops on the position plant `g`: velocity PIDs on s·G meeting `velocity_spec`
/// (the fastest first), each with the position gain K_p on T_v(s)/s that meets `position_spec`
/// soonest; the pair meeting both (and `accept`ed: the caller's check of the loop as it runs)
/// and settling first wins. When a spec cannot be met the least-violating design is kept and
/// flagged.
pub fn tune_cascade(
    g: &Rational,
    velocity_spec: Spec,
    position_spec: Spec,
    max_crossover: f64,
    grid: Grid,
    mut accept: impl FnMut(AxisLoop) -> bool,
) -> Result<TunedCascade, TuningError> {
    let gv = times_s(g);
    // The velocity designs to try: the fastest ones meeting their spec (else the least violating).
    let (mut inner, any_gain) = candidates(&gv, velocity_spec, max_crossover, grid);
    if !any_gain || inner.is_empty() {
        return Err(TuningError::NoGain);
    }
    inner.sort_by(|a, b| {
        b.1.cmp(&a.1).then(
            violation(&a.0, velocity_spec)
                .total_cmp(&violation(&b.0, velocity_spec))
                .then(a.0.settling_time.total_cmp(&b.0.settling_time)),
        )
    });
    let mut best: Option<(TunedCascade, f64)> = None;
    for (velocity, velocity_meets) in inner.into_iter().take(CASCADE_INNER_TRIES) {
        let closed = velocity.gains.closed_loop(&gv);
        let outer = Rational::new(closed.num, closed.den.times_s());
        let Some((position, position_meets)) =
            search(&outer, position_spec, max_crossover, grid.proportional()).best_effort()
        else {
            continue;
        };
        let design = AxisLoop::Cascade {
            kp: position.gains.kp,
            velocity: velocity.gains,
        };
        // Meeting both specs (and `accept`) first, then the position loop's settling (or violation).
        let score = match (position_meets, velocity_meets) {
            (true, true) if accept(design) => position.settling_time / position_spec.settling_time,
            (true, true) => 1e2 + position.settling_time / position_spec.settling_time,
            (true, false) => 1e3 + violation(&velocity, velocity_spec),
            (false, _) => 1e6 + violation(&position, position_spec),
        };
        if best.as_ref().is_none_or(|(_, s)| score < *s) {
            best = Some((
                TunedCascade {
                    design,
                    velocity,
                    velocity_meets,
                    position,
                    position_meets,
                },
                score,
            ));
        }
    }
    best.map(|b| b.0).ok_or(TuningError::NoGain)
}

/// How many velocity-loop designs the cascade search tries an outer loop on.
const CASCADE_INNER_TRIES: usize = 24;
