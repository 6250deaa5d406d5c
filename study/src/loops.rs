//! Each system's decentralized loops, tuned at q₀ = 0 on the diagonal of its own open loop.
//! Joint position q: PID; motor position θ: cascade position/velocity loops (a single PID on θ
//! cannot meet 1.5 % / 0.1 s: the motor drags the slower link through the spring); link and
//! motor velocities: PID. Velocity outputs use the decoupler of their position output
//! (G_q̇ = s G_q: the ratios are the same), so their diagonals are s times the position ones.

use crate::systems::{self, System, Transfers};
use crate::{OUTPUTS, StudyConfig, StudyError};
use flexjoint_runtime::decouple::Decoupler;
use flexjoint_runtime::lti::{Margins, Output, Poly, Rational, Tf2, margins, open_loop, times_s};
use flexjoint_runtime::pid::AxisLoop;
use flexjoint_runtime::tune::{Grid, Spec, Tuned, TunedCascade, best_of, candidates, discrete_step, tune_cascade};
pub use flexjoint_runtime::tune::{SETPOINT_WEIGHTS, SHAPES};

/// The position output whose transfer matrix a velocity output's decoupler is designed on.
pub fn base_output(out: Output) -> Output {
    match out {
        Output::Qd => Output::Q,
        Output::Thetad => Output::Theta,
        o => o,
    }
}

/// One tuned axis, for the report.
#[derive(Debug, Clone, PartialEq)]
pub struct TuningRow {
    pub output: Output,
    pub system: System,
    /// 1-based.
    pub axis: usize,
    pub design: AxisLoop,
    pub spec: Spec,
    /// What the continuous design achieves on the diagonal it was tuned on.
    pub achieved: Tuned,
    pub meets: bool,
    /// The inner velocity loop of a cascade: its spec, achievement and whether it meets it.
    pub velocity: Option<(Spec, Tuned, bool)>,
    /// Margins of the loop (a cascade: of its outer, position loop), sampling delay included.
    pub margins: Margins,
    /// Margins of a cascade's inner velocity loop.
    pub velocity_margins: Option<Margins>,
    /// The loop as it runs (see [`flexjoint_runtime::tune::discrete_step`]): overshoot % and settling
    /// time, `None` when it diverges; `meets` requires it to meet `spec` too.
    pub discrete: Option<(f64, f64)>,
    /// The same for a cascade's inner velocity loop.
    pub velocity_discrete: Option<(f64, f64)>,
    /// The margins in the industrial loop ([`industrial_margins`]): the loop (a cascade: its
    /// outer loop) and a cascade's inner velocity loop; `None` until computed.
    pub industrial_margins: Option<(Margins, Option<Margins>)>,
}

/// What the industrial loop adds to a loop's open loop (docs/loop.md): the computation delay
/// of `delay` seconds as its first-order Padé factor (1 − sT/2)/(1 + sT/2), and the current
/// loop ω_c/(s + ω_c) (nothing for ω_c = ∞).
pub fn industrial_factor(delay: f64, current_bandwidth: Option<f64>) -> Rational {
    let t = delay / 2.0;
    let pade = Rational::new(Poly::new(&[-t, 1.0]), Poly::new(&[t, 1.0]));
    match current_bandwidth.filter(|w| w.is_finite()) {
        Some(w) => open_loop(&pade, &Rational::new(Poly::new(&[w]), Poly::new(&[1.0, w]))),
        None => pade,
    }
}

/// The margins of axis `i`'s loop of `design` with `factor` in its open loop, computed as the
/// design's own are (the sampling delay included): (the loop or a cascade's outer loop, a
/// cascade's inner velocity loop).
pub fn industrial_margins(design: &Design, i: usize, factor: &Rational, period: f64) -> (Margins, Option<Margins>) {
    let d = open_loop(&with_sampling_delay(&design.diagonal[i], period), factor);
    match design.loops[i] {
        AxisLoop::Pid(g) => (margins(&open_loop(&g.transfer(), &d)), None),
        AxisLoop::Cascade { kp, velocity } => {
            let gv = times_s(&d);
            let inner = velocity.closed_loop(&gv);
            let outer = Rational::new(inner.num, inner.den.times_s());
            (
                margins(&open_loop(&Rational::constant(kp), &outer)),
                Some(margins(&open_loop(&velocity.transfer(), &gv))),
            )
        }
    }
}

/// Whether a discrete loop's figures meet `spec`.
pub fn discrete_meets(d: Option<(f64, f64)>, spec: Spec) -> bool {
    d.is_some_and(|(os, st)| os <= spec.overshoot_percent && st <= spec.settling_time)
}

/// How many of the fastest designs meeting the spec in the continuous loop are tried in the
/// discrete one.
const DISCRETE_TRIES: usize = 40;

/// One system's design for one output.
#[derive(Debug, Clone)]
pub struct Design {
    pub output: Output,
    pub system: System,
    /// G of the base output at q₀ and the decoupler designed on it.
    pub g: Tf2,
    pub decoupler: Decoupler,
    pub diagonal: [Rational; 2],
    pub loops: [AxisLoop; 2],
    pub rows: [TuningRow; 2],
}

/// All designs of the study: every output × system, made together by [`design_all`].
#[derive(Debug, Clone)]
pub struct Designs {
    /// In the order of [`OUTPUTS`] × [`System::ALL`].
    all: Vec<Design>,
    /// The q loops of the original and simplified systems tuned at every pose of
    /// [`schedule_poses`] (the production baseline's gain scheduling): filled by the study
    /// ([`schedules`]) for the controllers with feedforward; without them those run on the
    /// loops tuned at q₀.
    pub schedules: Vec<Schedule>,
}

/// How many poses the production baseline's loops are scheduled over.
pub const SCHEDULE_POSES: usize = 7;

/// The poses of the gain schedule: q₂ at [`SCHEDULE_POSES`] equal steps over [−π, π], q₁ = 0
/// (the inertia of the pair depends on q₂ alone; six distinct poses, as the source's
/// appendix says of Comau's "tuned on 6 different poses").
pub fn schedule_poses() -> Vec<f64> {
    let pi = std::f64::consts::PI;
    (0..SCHEDULE_POSES)
        .map(|k| -pi + 2.0 * pi * k as f64 / (SCHEDULE_POSES - 1) as f64)
        .collect()
}

/// One system's q loops tuned at each pose of the schedule (docs/loop.md, "Gain scheduling").
#[derive(Debug, Clone)]
pub struct Schedule {
    pub system: System,
    /// (q₂, the tuning rows of the two axes there).
    pub poses: Vec<(f64, [TuningRow; 2])>,
    /// The q₂ of the poses without a design — the decoupler not realizable there or no PID
    /// of the grid stabilizing an axis (a link above its joint: negative gravity stiffness,
    /// docs/model.md §4): the schedule interpolates between the poses around them.
    pub without_design: Vec<f64>,
}

impl Schedule {
    /// The (q₂, loops) table a controller interpolates.
    pub fn table(&self) -> Vec<(f64, [AxisLoop; 2])> {
        self.poses
            .iter()
            .map(|(q2, rows)| (*q2, [rows[0].design, rows[1].design]))
            .collect()
    }
}

/// The loops of a schedule `table` at q: each PID gain interpolated linearly in q₂ (wrapped
/// into [−π, π]) between the two poses around it; a cascade takes the nearer pose's.
pub fn scheduled_loops(table: &[(f64, [AxisLoop; 2])], q: &[f64; 2]) -> Option<[AxisLoop; 2]> {
    let pi = std::f64::consts::PI;
    let q2 = (q[1] + pi).rem_euclid(2.0 * pi) - pi;
    let k = table
        .windows(2)
        .position(|w| q2 <= w[1].0)
        .unwrap_or(table.len().checked_sub(2)?);
    let (a, b) = (table.get(k)?, table.get(k + 1).unwrap_or(table.get(k)?));
    let s = if b.0 > a.0 {
        ((q2 - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    Some(std::array::from_fn(|i| match (a.1[i], b.1[i]) {
        (AxisLoop::Pid(x), AxisLoop::Pid(y)) => {
            let l = |u: f64, v: f64| u + s * (v - u);
            AxisLoop::Pid(flexjoint_runtime::pid::PidGains {
                kp: l(x.kp, y.kp),
                ki: l(x.ki, y.ki),
                kd: l(x.kd, y.kd),
                tau: l(x.tau, y.tau),
                b: l(x.b, y.b),
            })
        }
        (x, y) => {
            if s < 0.5 {
                x
            } else {
                y
            }
        }
    }))
}

impl Designs {
    pub fn get(&self, output: Output, system: System) -> &Design {
        let k = OUTPUTS.iter().position(|o| *o == output).unwrap_or(0) * System::ALL.len()
            + System::ALL.iter().position(|s| *s == system).unwrap_or(0);
        &self.all[k]
    }

    pub fn all(&self) -> &[Design] {
        &self.all
    }

    /// The gain schedule of `system`'s q loops: the original's for the original and the
    /// inverted system (both are tuned on G_ii), the simplified's own.
    pub fn schedule(&self, system: System) -> Option<&Schedule> {
        let own = match system {
            System::Inverted => System::Original,
            s => s,
        };
        self.schedules.iter().find(|s| s.system == own)
    }

    pub fn tuning_rows(&self) -> Vec<TuningRow> {
        self.all.iter().flat_map(|d| d.rows.iter().cloned()).collect()
    }
}

/// The candidates of one search: each design with whether it meets the spec.
type Candidates = Vec<(Tuned, bool)>;

/// Searches already made: systems share diagonals (original, ideal and inverted all see G_ii;
/// the motor-velocity loops are the cascade's inner loops).
#[derive(Default)]
struct Cache {
    pid: Vec<(Rational, Spec, Candidates)>,
    cascade: Vec<(Rational, TunedCascade)>,
}

impl Cache {
    fn candidates(&mut self, g: &Rational, spec: Spec, cap: f64, grid: Grid) -> &[(Tuned, bool)] {
        let k = match self.pid.iter().position(|(r, sp, _)| r == g && *sp == spec) {
            Some(k) => k,
            None => {
                let (all, _) = candidates(g, spec, cap, grid);
                self.pid.push((*g, spec, all));
                self.pid.len() - 1
            }
        };
        &self.pid[k].2
    }
}

/// Of the continuous designs `all` (tuned with the sampling delay), the best whose discrete
/// loop on `raw` at `period` meets the spec too (else the best effort, `false`).
pub fn best_discrete_pid(raw: &Rational, all: &[(Tuned, bool)], spec: Spec, period: f64) -> Option<(Tuned, bool)> {
    let window = 3.0 * spec.settling_time;
    let run = |t: &Tuned| discrete_step(raw, AxisLoop::Pid(t.gains), period, window);
    best_of(all, spec, DISCRETE_TRIES, |t| discrete_meets(run(t), spec))
}

/// The half-sample delay of the zero-order hold, as a first-order Padé factor (1 − sh/2)/(1 + sh/2)
/// of one full period (ZOH plus the backward-Euler derivative): the continuous tuning then
/// accounts for the discrete controller's phase lag.
pub fn with_sampling_delay(g: &Rational, period: f64) -> Rational {
    let h = period / 2.0;
    Rational::new(g.num.mul(&Poly::new(&[-h, 1.0])), g.den.mul(&Poly::new(&[h, 1.0])))
}

/// Designs every output × system at q₀ = 0.
pub fn design_all(transfers: &Transfers, cfg: &StudyConfig) -> Result<Designs, StudyError> {
    let mut all = Vec::new();
    let mut cache = Cache::default();
    for out in OUTPUTS {
        let base = base_output(out);
        let g = transfers.of(base, &[0.0, 0.0]);
        for system in System::ALL {
            all.push(design_one(out, system, &g, cfg, &mut cache)?);
        }
    }
    Ok(Designs {
        all,
        schedules: Vec::new(),
    })
}

/// The gain schedules of the original and simplified systems' q loops (see [`Schedule`]);
/// the pose q₂ = π is q₂ = −π's, tuned once.
pub fn schedules(transfers: &Transfers, cfg: &StudyConfig) -> Result<Vec<Schedule>, StudyError> {
    use rayon::prelude::*;
    let poses = schedule_poses();
    // Distinct poses (π is −π), each tuned on its own thread.
    let distinct = &poses[..poses.len() - 1];
    let mut out = Vec::new();
    for system in [System::Original, System::Simplified] {
        let gs: Vec<Tf2> = distinct.iter().map(|&q2| transfers.of(Output::Q, &[0.0, q2])).collect();
        let tuned: Vec<Result<[TuningRow; 2], StudyError>> = gs
            .par_iter()
            .map(|g| Ok(design_one(Output::Q, system, g, cfg, &mut Cache::default())?.rows))
            .collect();
        let (mut at, mut without_design) = (Vec::new(), Vec::new());
        let mut unstable = None;
        for (&q2, rows) in distinct.iter().zip(tuned) {
            match rows {
                Ok(rows) => at.push((q2, rows)),
                Err(
                    e @ (StudyError::NoStableDesign { .. }
                    | StudyError::OpenLoopUnstable { .. }
                    | StudyError::Decoupler { .. }),
                ) => {
                    without_design.push(q2);
                    unstable.get_or_insert(e);
                }
                Err(e) => return Err(e),
            }
        }
        if at.is_empty() {
            return Err(unstable.unwrap_or(StudyError::NoTransferMatrix));
        }
        // π is −π: the first pose again, when it has a design.
        if let (Some(&last), Some(first)) = (poses.last(), at.first().cloned())
            && first.0 == poses[0]
        {
            at.push((last, first.1));
        } else if let Some(&last) = poses.last()
            && without_design.first() == Some(&poses[0])
        {
            without_design.push(last);
        }
        out.push(Schedule {
            system,
            poses: at,
            without_design,
        });
    }
    Ok(out)
}

fn design_one(
    out: Output,
    system: System,
    g: &Tf2,
    cfg: &StudyConfig,
    cache: &mut Cache,
) -> Result<Design, StudyError> {
    let decoupler =
        systems::decoupler(system, g, cfg.static_omega, cfg.svd_omega).map_err(|source| StudyError::Decoupler {
            system,
            output: out,
            source,
        })?;
    let velocity = out != base_output(out);
    let diagonal = systems::diagonal(system, &decoupler, g).map(|r| if velocity { times_s(&r) } else { r });
    let specs = &cfg.specs;
    let cap = cfg.max_crossover();
    let period = cfg.period;
    let mut tune_axis = |i: usize| -> Result<TuningRow, StudyError> {
        let d = &with_sampling_delay(&diagonal[i], period);
        let raw = &diagonal[i];
        let mut pid = |spec: Spec| -> Result<TuningRow, StudyError> {
            let all = cache.candidates(d, spec, cap, cfg.tuning);
            let (achieved, meets) = best_discrete_pid(raw, all, spec, period).ok_or_else(|| {
                // Say why when the axis's open loop is unstable (a gravity-loaded pair).
                let roots = raw.den.roots();
                let scale = roots.iter().map(|r| r.norm()).fold(1.0, f64::max);
                match roots
                    .iter()
                    .map(|r| r.re)
                    .filter(|re| *re > 1e-9 * scale)
                    .reduce(f64::max)
                {
                    Some(pole) => StudyError::OpenLoopUnstable {
                        system,
                        output: out,
                        axis: i + 1,
                        pole,
                    },
                    None => StudyError::NoStableDesign {
                        system,
                        output: out,
                        axis: i + 1,
                    },
                }
            })?;
            let discrete = discrete_step(raw, AxisLoop::Pid(achieved.gains), period, 3.0 * spec.settling_time);
            Ok(TuningRow {
                output: out,
                system,
                axis: i + 1,
                design: AxisLoop::Pid(achieved.gains),
                spec,
                achieved,
                meets,
                velocity: None,
                margins: margins(&open_loop(&achieved.gains.transfer(), d)),
                velocity_margins: None,
                discrete,
                velocity_discrete: None,
                industrial_margins: None,
            })
        };
        match out {
            Output::Q => pid(specs.joint),
            Output::Qd => pid(specs.link_velocity),
            Output::Thetad => pid(specs.motor_velocity),
            Output::Theta => {
                let c = match cache.cascade.iter().find(|(r, _)| r == d) {
                    Some((_, c)) => *c,
                    None => {
                        // Accepted only when the discrete loops (position and velocity) meet their specs.
                        let runs = |design: AxisLoop| {
                            let AxisLoop::Cascade { velocity, .. } = design else {
                                return false;
                            };
                            let window = |s: Spec| 3.0 * s.settling_time;
                            discrete_meets(discrete_step(raw, design, period, window(specs.motor)), specs.motor)
                                && discrete_meets(
                                    discrete_step(
                                        &times_s(raw),
                                        AxisLoop::Pid(velocity),
                                        period,
                                        window(specs.motor_velocity),
                                    ),
                                    specs.motor_velocity,
                                )
                        };
                        let c = tune_cascade(d, specs.motor_velocity, specs.motor, cap, cfg.tuning, runs).map_err(
                            |source| StudyError::Tuning {
                                system,
                                output: out,
                                axis: i + 1,
                                source,
                            },
                        )?;
                        cache.cascade.push((*d, c));
                        c
                    }
                };
                let gv = times_s(d);
                let inner = c.velocity.gains.closed_loop(&gv);
                let outer = Rational::new(inner.num, inner.den.times_s());
                let discrete = discrete_step(raw, c.design, period, 3.0 * specs.motor.settling_time);
                let velocity_discrete = discrete_step(
                    &times_s(raw),
                    AxisLoop::Pid(c.velocity.gains),
                    period,
                    3.0 * specs.motor_velocity.settling_time,
                );
                Ok(TuningRow {
                    output: out,
                    system,
                    axis: i + 1,
                    design: c.design,
                    spec: specs.motor,
                    achieved: c.position,
                    meets: c.position_meets && discrete_meets(discrete, specs.motor),
                    velocity: Some((
                        specs.motor_velocity,
                        c.velocity,
                        c.velocity_meets && discrete_meets(velocity_discrete, specs.motor_velocity),
                    )),
                    discrete,
                    velocity_discrete,
                    margins: margins(&open_loop(&Rational::constant(c.position.gains.kp), &outer)),
                    velocity_margins: Some(margins(&open_loop(&c.velocity.gains.transfer(), &gv))),
                    industrial_margins: None,
                })
            }
        }
    };
    let mut rows = [tune_axis(0)?, tune_axis(1)?];
    if system == System::Svd && out != Output::Theta {
        equal_bandwidth(&mut rows, &diagonal, cfg.period, cfg.tuning);
    }
    Ok(Design {
        output: out,
        system,
        g: *g,
        decoupler,
        diagonal,
        loops: [rows[0].design, rows[1].design],
        rows,
    })
}

/// SVD's two loops act on rotated channels whose gains differ by σ₁/σ₂; tuned one by one they
/// settle at different speeds, and a joint step, which drives both channels, is shaped by the
/// slower. Equal bandwidth: the faster channel's design is kept and the slower channel runs
/// the faster one's PID scaled by |d_fast(jω_c)| / |d_slow(jω_c)| (≈ σ_fast/σ_slow) when
/// that meets its spec, else is re-tuned at the same crossover ω_c (the PID shape of the
/// grid that meets its spec and settles first). PID outputs only; the θ cascade keeps its
/// per-channel design.
fn equal_bandwidth(rows: &mut [TuningRow; 2], diagonal: &[Rational; 2], period: f64, grid: Grid) {
    let (AxisLoop::Pid(_), AxisLoop::Pid(_)) = (rows[0].design, rows[1].design) else {
        return;
    };
    let fast = if rows[0].achieved.settling_time <= rows[1].achieved.settling_time {
        0
    } else {
        1
    };
    let slow = 1 - fast;
    let reference = rows[fast].achieved;
    let s = flexjoint_runtime::lti::C64::new(0.0, reference.crossover);
    let (df, ds) = (
        with_sampling_delay(&diagonal[fast], period),
        with_sampling_delay(&diagonal[slow], period),
    );
    let spec = rows[slow].spec;
    // First choice: the slower channel's own PID at the faster one's crossover, meeting its spec.
    let (all, _) = flexjoint_runtime::tune::candidates(&ds, spec, reference.crossover, grid);
    let same_crossover = all
        .into_iter()
        .filter(|(t, meets)| *meets && t.crossover == reference.crossover)
        .min_by(|a, b| a.0.settling_time.total_cmp(&b.0.settling_time));
    let k = df.eval(s).norm() / ds.eval(s).norm();
    let scaled = || {
        let g = reference.gains;
        let gains = flexjoint_runtime::pid::PidGains {
            kp: k * g.kp,
            ki: k * g.ki,
            kd: k * g.kd,
            tau: g.tau,
            b: g.b,
        };
        flexjoint_runtime::tune::evaluate(&ds, gains, spec, reference.crossover)
    };
    // The scaled PID first: the same shape and weight as the faster channel's, so the two
    // channels' closed loops nearly coincide; else the slower channel's own PID at ω_c.
    let scaled = (k.is_finite() && k > 0.0).then(scaled).flatten();
    let chosen = match (scaled, same_crossover) {
        (Some(s), _) if s.1 => Some(s),
        (_, Some(c)) => Some(c),
        (s, None) => s,
    };
    if let Some((achieved, meets)) = chosen {
        let gains = achieved.gains;
        let row = &mut rows[slow];
        row.design = AxisLoop::Pid(gains);
        row.achieved = achieved;
        row.discrete = discrete_step(&diagonal[slow], row.design, period, 3.0 * spec.settling_time);
        row.meets = meets && discrete_meets(row.discrete, spec);
        row.margins = margins(&open_loop(&gains.transfer(), &ds));
    }
}
