//! The n-axis study (docs/study.md, "All n axes"): the whole arm linearized at q₀ with its
//! gravity compensated, each axis's loop tuned on the axis alone, the n×n decouplers, and
//! every axis stepped in turn while the others hold — on the LTI model and on the nonlinear
//! industrial model — plus a coordinated move of all axes. What it finds (the stationary
//! axes' coupling by moved axis, which decoupler holds them best) is data the CLI renders.

use crate::config::Actuators;
use crate::loops::{best_discrete_pid, with_sampling_delay};
use crate::records::{Experiment, Row, actuation, axis_metrics};
use crate::systems::{Scheme, Subject, System};
use crate::{Progress, RunCause, RunFailure, StudyConfig, StudyError};
use flexjoint_runtime::ElasticDynamics;
use flexjoint_runtime::decouple::axes::AxesDecoupler;
use flexjoint_runtime::decouple::{DesignError, STATIC_OMEGA0, SVD_OMEGA0, direction_scale};
use flexjoint_runtime::experiment::{join_axes, post_map, step_response};
use flexjoint_runtime::integrate::rk4_step;
use flexjoint_runtime::lti::{C64, Output, StateSpace, zoh};
use flexjoint_runtime::metrics::{self, log_grid, rga, rga_number};
use flexjoint_runtime::pid::{AxisController, AxisLoop, PidGains};
use flexjoint_runtime::plant::{Input, Model, Plant, State};
use flexjoint_runtime::sim::{ControlError, Integrator, SimConfig, simulate};
use flexjoint_runtime::trajectory::Profiled;
use flexjoint_runtime::tune::{Spec, Tuned, candidates};
use nalgebra::{DMatrix, DVector};

/// What the n-axis study runs.
#[derive(Debug, Clone, PartialEq)]
pub struct AxesConfig {
    pub actuators: Vec<Actuators>,
    /// Control period [s].
    pub period: f64,
    /// The step of the moved axis [rad or m], from q₀.
    pub step: f64,
    /// Run lengths [s]: the LTI and the nonlinear experiments (the step at t = 0).
    pub lti_duration: f64,
    pub nonlinear_duration: f64,
    /// Every axis's loop spec (the thesis's joint spec).
    pub spec: Spec,
    /// RK4 substeps per control period of the nonlinear runs.
    pub substeps: usize,
    /// The coupling figures tie when within this factor (see [`HoldsBest`]).
    pub tie: f64,
    /// Run LPV inverted too (its re-design every cycle, a 4n(n+1)-state realization, costs
    /// ≈ 2 s per 3 s run on ur5; `--quick` leaves it out).
    pub lpv_inverted: bool,
    /// The tuner's grid (the 2×2 study's).
    pub tuning: flexjoint_runtime::tune::Grid,
}

impl AxesConfig {
    /// From the 2×2 study's settings: its period, actuators and joint spec; 0.5 rad steps
    /// (where the nonlinear model departs from its linearization without leaving q₀'s
    /// neighbourhood), 6 s runs (twice the 3 s settling spec).
    pub fn of(cfg: &StudyConfig, quick: bool) -> Self {
        AxesConfig {
            actuators: cfg.actuators.clone(),
            period: cfg.period,
            step: 0.5,
            lti_duration: if quick { 3.0 } else { 6.0 },
            nonlinear_duration: if quick { 3.0 } else { 6.0 },
            spec: cfg.specs.joint,
            substeps: cfg.substeps,
            tie: 1.1,
            lpv_inverted: !quick,
            tuning: cfg.tuning,
        }
    }
}

/// Axis `axis`'s loop, tuned on the axis alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisTuning {
    pub axis: usize,
    pub gains: PidGains,
    pub achieved: Tuned,
    /// The discrete loop meets the spec (else the best effort runs).
    pub meets: bool,
}

/// One system's n×n decoupler: designed, or why it is not realizable at q₀.
#[derive(Debug, Clone, PartialEq)]
pub struct AxesDesign {
    pub system: System,
    pub outcome: Result<AxesDesigned, DesignError>,
}

/// A realizable design and the loops it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct AxesDesigned {
    pub decoupler: AxesDecoupler,
    /// Per axis: the factor the axis-alone PID is scaled by so that its crossover on this
    /// system's own diagonal (G D)_ii is the design's.
    pub loop_scale: Vec<f64>,
    pub loops: Vec<AxisLoop>,
}

/// The stationary axes' coupling of one system in one experiment: `ratio[m][a]` is axis
/// a's RMSE over moved axis m's (NaN on the diagonal and where the run failed).
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingMap {
    pub actuators: Actuators,
    pub experiment: Experiment,
    /// A system (the decoupler designed at q₀) or, nonlinear only, an LPV scheme.
    pub subject: Subject,
    pub ratio: Vec<Vec<f64>>,
}

impl CouplingMap {
    /// The mean and the largest stationary-axis ratio over every moved axis (`None` when a
    /// run failed).
    pub fn summary(&self) -> Option<(f64, f64)> {
        let cells: Vec<f64> = self
            .ratio
            .iter()
            .enumerate()
            .flat_map(|(m, row)| row.iter().enumerate().filter(move |(a, _)| *a != m).map(|(_, v)| *v))
            .collect();
        if cells.is_empty() || cells.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mean = cells.iter().sum::<f64>() / cells.len() as f64;
        Some((mean, cells.iter().copied().fold(0.0, f64::max)))
    }
}

/// Which system holds the stationary axes best in one experiment: ranked by the mean
/// stationary/moved RMSE ratio. `winner` is `None` (inconclusive) when the first two are
/// within `tie` of each other, both at round-off, or no system ran every step.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldsBest {
    pub actuators: Actuators,
    pub experiment: Experiment,
    /// (subject, mean ratio, largest ratio), best first; those with a failed run left out.
    pub ranking: Vec<(Subject, f64, f64)>,
    pub winner: Option<Subject>,
    /// Why there is no winner.
    pub undecided: Option<Undecided>,
    /// Mean ratio of the original (undecoupled) system, for scale.
    pub original: Option<f64>,
}

/// The n×n interaction metrics (5.25)–(5.37) of one system at q₀: at each frequency the
/// RGA-number ‖Λ − I‖_sum of the loops' plant (G, or G D) and its largest Gershgorin ratio
/// max_i Σ_{j≠i} |·_ij| / |·_ii| (row bands).
#[derive(Debug, Clone, PartialEq)]
pub struct Interaction {
    pub system: System,
    pub omega: Vec<f64>,
    pub rga_number: Vec<f64>,
    pub gershgorin: Vec<f64>,
}

/// Below this stationary/moved RMSE ratio a decoupler cancels the coupling to round-off:
/// two such are not ranked (their difference is the arithmetic's, not the design's).
pub const ROUND_OFF: f64 = 1e-9;

/// Why [`HoldsBest`] names no winner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Undecided {
    /// The first two are within the tie factor of each other.
    WithinTie,
    /// The first two both cancel the coupling to round-off (≤ [`ROUND_OFF`]).
    RoundOff,
    /// No decoupler ran every step.
    NoneRan,
}

/// Everything the n-axis study measured and concluded.
#[derive(Debug, Clone, PartialEq)]
pub struct AxesResult {
    pub joints: usize,
    pub q0: Vec<f64>,
    pub config: AxesConfig,
    pub tuning: Vec<AxisTuning>,
    pub designs: Vec<AxesDesign>,
    pub rows: Vec<Row>,
    pub failures: Vec<RunFailure>,
    pub coupling: Vec<CouplingMap>,
    pub holds_best: Vec<HoldsBest>,
    /// |λ| of the linearized arm's fastest mode [rad/s], and the RK4 substeps per control
    /// period it asks of the nonlinear runs.
    pub fastest_mode: f64,
    pub substeps: usize,
    /// Per realizable system, over 0.1…1000 rad/s.
    pub interaction: Vec<Interaction>,
}

/// Moved axis 0 in `metrics.csv`: every axis moved at once (the coordinated move).
pub const ALL_AXES: usize = 0;

/// Runs the n-axis study on `robot` at `q0`.
pub fn run<R: ElasticDynamics<N>, const N: usize>(
    robot: &R,
    q0: &[f64; N],
    cfg: &AxesConfig,
    progress: Progress<'_>,
) -> Result<AxesResult, StudyError> {
    let ss = StateSpace::of_robot(robot, q0)?.with_gravity_compensation()?;
    // RK4 is stable to |λ| h ≈ 2.8: the substeps keep the fastest mode of the linearized arm
    // (a wrist's transmission damping over its link inertia, 6e4 rad/s on ur5) at 2.5.
    let fastest = flexjoint_runtime::decouple::axes::eigenvalues(ss.a.clone())
        .map(|e| e.iter().map(|p| p.norm()).fold(0.0, f64::max))
        .unwrap_or_else(|| ss.a.row_iter().map(|r| r.abs().sum()).fold(0.0, f64::max));
    let substeps = cfg.substeps.max((cfg.period * fastest / 2.5).ceil() as usize);
    progress("tuning the axes", 0, 1);
    let tuning = (0..N).map(|i| tune_axis(&ss, i, cfg)).collect::<Result<Vec<_>, _>>()?;
    progress("tuning the axes", 1, 1);
    let designs: Vec<AxesDesign> = System::ALL
        .iter()
        .map(|&system| AxesDesign {
            system,
            outcome: design(system, &ss, &tuning),
        })
        .collect();
    let mut out = AxesResult {
        joints: N,
        q0: q0.to_vec(),
        config: cfg.clone(),
        tuning,
        designs,
        rows: Vec::new(),
        failures: Vec::new(),
        coupling: Vec::new(),
        holds_best: Vec::new(),
        fastest_mode: fastest,
        substeps,
        interaction: Vec::new(),
    };
    out.interaction = interaction(&ss, &out.designs)?;
    let total = cfg.actuators.len() * (2 * System::ALL.len() + 1 + usize::from(cfg.lpv_inverted));
    let mut done = 0;
    for &setting in &cfg.actuators {
        let limit: [f64; N] = match setting {
            Actuators::Limited => robot.drive().motor_torque_limit,
            Actuators::Ideal => [f64::INFINITY; N],
        };
        // The LTI model's torques are deviations from the equilibrium torque K_r⁻¹ g(q₀):
        // clamped at the smaller of the two margins it leaves, so that the whole torque stays
        // within the limit on either side.
        let g0 = robot.gravity_torque(q0);
        let lti_limit: [f64; N] =
            std::array::from_fn(|i| (limit[i] - (g0[i] / robot.drive().gear_ratio[i]).abs()).max(0.0));
        for experiment in [Experiment::Lti, Experiment::Nonlinear] {
            // Every realizable system; on the nonlinear model also the LPV schemes, the
            // simplified and inverted decouplers re-designed at the measured q every cycle.
            let designed: Vec<(Subject, AxesDesigned, bool)> = out
                .designs
                .iter()
                .filter_map(|d| d.outcome.as_ref().ok().map(|ok| (d.system, ok)))
                .flat_map(|(system, ok)| {
                    let lpv = match (experiment, system) {
                        (Experiment::Nonlinear, System::Simplified) => Some(Scheme::LpvSimplified),
                        (Experiment::Nonlinear, System::Inverted) if cfg.lpv_inverted => Some(Scheme::LpvInverted),
                        _ => None,
                    };
                    std::iter::once((Subject::System(system), ok.clone(), false))
                        .chain(lpv.map(|s| (Subject::Scheme(s), ok.clone(), true)))
                })
                .collect();
            for (subject, designed, lpv) in &designed {
                progress(
                    &format!("{} axes, {} ({})", N, experiment.title(), setting.name()),
                    done,
                    total,
                );
                done += 1;
                let mut ratio = vec![vec![f64::NAN; N]; N];
                for moved in (0..N).map(Some).chain([None]) {
                    let mut reference = Profiled::steps([f64::INFINITY; N], *q0);
                    for (i, at) in reference.at.iter_mut().enumerate() {
                        if moved.is_none_or(|m| m == i) {
                            *at = 0.0;
                            reference.to[i] = q0[i] + cfg.step;
                        }
                    }
                    let run = match experiment {
                        Experiment::Nonlinear => nonlinear(robot, designed, *lpv, &reference, q0, cfg, limit, substeps),
                        _ => lti(&ss, designed, &reference, q0, cfg, lti_limit),
                    };
                    let moved_axis = moved.map_or(ALL_AXES, |m| m + 1);
                    let (t, y, u) = match run {
                        Ok(r) => r,
                        Err(cause) => {
                            out.failures.push(RunFailure {
                                actuators: setting,
                                experiment,
                                output: Output::Q,
                                subject: *subject,
                                moved_axis,
                                target: cfg.step,
                                cause,
                            });
                            continue;
                        }
                    };
                    // Deviations from q₀: the metrics of the 2×2 study's steps from 0.
                    let dy: Vec<[f64; N]> = y.iter().map(|v| std::array::from_fn(|i| v[i] - q0[i])).collect();
                    let mut rmse = [0.0; N];
                    for axis in 0..N {
                        let reference = if moved.is_none_or(|m| m == axis) { cfg.step } else { 0.0 };
                        let metrics = axis_metrics(&t, &dy, axis, reference, cfg.step, 0.0);
                        rmse[axis] = metrics.rmse;
                        out.rows.push(Row {
                            loop_setting: crate::LoopSetting::Thesis,
                            estimation_rmse: None,
                            actuators: setting,
                            experiment,
                            output: Output::Q,
                            system: *subject,
                            moved_axis,
                            target: cfg.step,
                            axis: axis + 1,
                            reference,
                            metrics,
                            actuation: match experiment {
                                Experiment::Nonlinear => actuation(&t, &u, axis, limit[axis], 0.0),
                                _ => actuation(&t, &u, axis, lti_limit[axis], 0.0),
                            },
                        });
                    }
                    if let Some(m) = moved {
                        for a in (0..N).filter(|&a| a != m) {
                            ratio[m][a] = rmse[a] / rmse[m];
                        }
                    }
                }
                out.coupling.push(CouplingMap {
                    actuators: setting,
                    experiment,
                    subject: *subject,
                    ratio,
                });
            }
            out.holds_best
                .push(holds_best(&out.coupling, setting, experiment, cfg.tie));
        }
    }
    progress("done", total, total);
    Ok(out)
}

fn interaction(ss: &StateSpace, designs: &[AxesDesign]) -> Result<Vec<Interaction>, StudyError> {
    let omega = log_grid(0.1, 1e3, 41)?;
    let mut out = Vec::new();
    for d in designs {
        let Ok(ok) = &d.outcome else { continue };
        let (mut numbers, mut gershgorin) = (Vec::new(), Vec::new());
        for &w in &omega {
            let s = C64::new(0.0, w);
            let gd = ss
                .freq_response(Output::Q, w)
                .ok()
                .and_then(|g| ok.decoupler.decoupled(&g, s));
            let (r, z) = match gd {
                Some(gd) => (
                    rga(&gd).map_or(f64::NAN, |l| rga_number(&l)),
                    metrics::gershgorin(&gd).1.into_iter().fold(0.0, f64::max),
                ),
                None => (f64::NAN, f64::NAN),
            };
            numbers.push(r);
            gershgorin.push(z);
        }
        out.push(Interaction {
            system: d.system,
            omega: omega.clone(),
            rga_number: numbers,
            gershgorin,
        });
    }
    Ok(out)
}

fn holds_best(maps: &[CouplingMap], setting: Actuators, experiment: Experiment, tie: f64) -> HoldsBest {
    let of = |m: &CouplingMap| m.actuators == setting && m.experiment == experiment;
    let original = Subject::System(System::Original);
    let mut ranking: Vec<(Subject, f64, f64)> = maps
        .iter()
        .filter(|m| of(m) && m.subject != original)
        .filter_map(|m| m.summary().map(|(mean, worst)| (m.subject, mean, worst)))
        .collect();
    ranking.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (winner, undecided) = match ranking.as_slice() {
        [] => (None, Some(Undecided::NoneRan)),
        [first] => (Some(first.0), None),
        [first, second, ..] if second.1 <= ROUND_OFF => (None, Some(Undecided::RoundOff)),
        [first, second, ..] if second.1 > tie * first.1 => (Some(first.0), None),
        _ => (None, Some(Undecided::WithinTie)),
    };
    HoldsBest {
        actuators: setting,
        experiment,
        winner,
        undecided,
        original: maps
            .iter()
            .find(|m| of(m) && m.subject == original)
            .and_then(|m| m.summary().map(|s| s.0)),
        ranking,
    }
}

/// Axis `i`'s PID tuned on the axis alone with the sampling delay, accepted on the
/// discrete loop that runs (the 2×2 study's tuner).
fn tune_axis(ss: &StateSpace, i: usize, cfg: &AxesConfig) -> Result<AxisTuning, StudyError> {
    let raw = ss.axis_alone_transfer(i)?;
    let delayed = with_sampling_delay(&raw, cfg.period);
    let cap = 0.1 * 2.0 * std::f64::consts::PI / cfg.period;
    let (all, _) = candidates(&delayed, cfg.spec, cap, cfg.tuning);
    let (achieved, meets) =
        best_discrete_pid(&raw, &all, cfg.spec, cfg.period).ok_or(StudyError::NoStableAxisDesign { axis: i + 1 })?;
    Ok(AxisTuning {
        axis: i + 1,
        gains: achieved.gains,
        achieved,
        meets,
    })
}

fn scaled(g: PidGains, k: f64) -> PidGains {
    PidGains {
        kp: k * g.kp,
        ki: k * g.ki,
        kd: k * g.kd,
        ..g
    }
}

/// The system's decoupler at q₀ and its loops: the axis-alone PIDs, each scaled so that
/// |C (G D)_ii| = 1 at the design's crossover ω_c (the loop then crosses over where it
/// was tuned; for the simplified system (G D)_ii is the axis alone and the factor is 1).
fn design(system: System, ss: &StateSpace, tuning: &[AxisTuning]) -> Result<AxesDesigned, DesignError> {
    let n = ss.n;
    let decoupler = match system.kind(STATIC_OMEGA0, SVD_OMEGA0) {
        None => AxesDecoupler::none(n),
        Some(kind) => AxesDecoupler::design(kind, ss, Output::Q)?,
    };
    let mut loop_scale = Vec::with_capacity(n);
    for t in tuning {
        let i = t.axis - 1;
        let w = t.achieved.crossover;
        let s = C64::new(0.0, w);
        let alone = ss.axis_alone_transfer(i).map(|g| g.eval(s).norm()).unwrap_or(f64::NAN);
        let own = ss
            .freq_response(Output::Q, w)
            .ok()
            .and_then(|g| decoupler.decoupled(&g, s))
            .map_or(f64::NAN, |gd| gd[(i, i)].norm());
        let k = alone / own;
        loop_scale.push(if k.is_finite() && k > 0.0 { k } else { 1.0 });
    }
    let loops = tuning
        .iter()
        .zip(&loop_scale)
        .map(|(t, k)| AxisLoop::Pid(scaled(t.gains, *k)))
        .collect();
    Ok(AxesDesigned {
        decoupler,
        loop_scale,
        loops,
    })
}

type Run<const N: usize> = (Vec<f64>, Vec<[f64; N]>, Vec<[f64; N]>);

fn loops_of<const N: usize>(d: &AxesDesigned) -> [AxisLoop; N] {
    std::array::from_fn(|i| d.loops[i])
}

fn post_of<const N: usize>(d: &AxesDesigned) -> Option<[[f64; N]; N]> {
    d.decoupler
        .post
        .as_ref()
        .map(|p| std::array::from_fn(|i| std::array::from_fn(|j| p[(i, j)])))
}

/// The LTI experiment: deviations from q₀ on the linearized, gravity-compensated arm.
fn lti<const N: usize>(
    ss: &StateSpace,
    d: &AxesDesigned,
    reference: &Profiled<N>,
    q0: &[f64; N],
    cfg: &AxesConfig,
    limit: [f64; N],
) -> Result<Run<N>, RunCause> {
    let sampled = join_axes(ss, &d.decoupler, Output::Q).sample(cfg.period);
    let deviation = Profiled {
        at: reference.at,
        to: std::array::from_fn(|i| reference.to[i] - q0[i]),
        profile: reference.profile,
    };
    let r = step_response(
        &sampled,
        loops_of(d),
        post_of(d),
        &deviation,
        cfg.lti_duration,
        limit,
        None,
    );
    if let Some(i) = r.y.iter().position(|v| v.iter().any(|x| x.is_nan() || x.abs() > 1e6)) {
        return Err(RunCause::Diverged {
            time: r.t[i],
            y: r.y[i].to_vec(),
        });
    }
    let y = r.y.iter().map(|v| std::array::from_fn(|i| v[i] + q0[i])).collect();
    Ok((r.t, y, r.u))
}

/// The nonlinear experiment on the industrial model (5.1) with motor friction: the loops
/// read the link positions, the motors add K_r⁻¹ g(q) of the measured q, and the decoupler
/// runs sampled — designed at q₀ (exact ZOH of its own block), or with `lpv` re-designed at
/// the measured q every cycle (5.38)–(5.40), its state kept and advanced by RK4 over the
/// period. A clamped torque scales a decoupler's command vector to the largest α ≤ 1 that
/// fits (its direction kept), or conditions the loops and the decoupler on the command that
/// realizes the clamped torques, c_r = U_c⁻¹(u_applied − U_ξ ξ).
#[allow(clippy::too_many_arguments)]
fn nonlinear<R: ElasticDynamics<N>, const N: usize>(
    robot: &R,
    d: &AxesDesigned,
    lpv: bool,
    reference: &Profiled<N>,
    q0: &[f64; N],
    cfg: &AxesConfig,
    limit: [f64; N],
    substeps: usize,
) -> Result<Run<N>, RunCause> {
    let drive = *robot.drive();
    let mut plant = Plant::new(robot, drive, Model::Industrial);
    plant.input = Input::MotorTorque;
    let g0 = robot.gravity_torque(q0);
    let x0 = State {
        q: *q0,
        qd: [0.0; N],
        theta: std::array::from_fn(|i| q0[i] + g0[i] / drive.stiffness[i]),
        thetad: [0.0; N],
    };
    let mut blk = d.decoupler.block.clone();
    let k = blk.order();
    let inputs = DMatrix::from_fn(k, 2 * N, |r, c| if c < N { blk.b[(r, c)] } else { blk.bw[(r, c - N)] });
    let (phi, gamma) = zoh(&blk.a, &inputs, cfg.period);
    let post = post_of::<N>(d);
    let map = |v: [f64; N]| post_map(post.as_ref(), v);
    let mut ctrl: [AxisController; N] =
        std::array::from_fn(|i| AxisController::new(d.loops[i], cfg.period, f64::INFINITY));
    let mut xi = DVector::<f64>::zeros(k);
    let mut torques: Vec<[f64; N]> = Vec::new();
    let kind = d.decoupler.kind;
    let poles = d.decoupler.error_poles.clone();
    let mut controller = |t: f64, x: &State<N>| -> Result<[f64; N], ControlError> {
        if let (true, Some(kind)) = (lpv, kind) {
            let q = x.q.to_vec();
            let ss = StateSpace::of_robot(robot, &x.q)
                .and_then(|s| s.with_gravity_compensation())
                .map_err(|source| ControlError::Linearization { q: q.clone(), source })?;
            blk = AxesDecoupler::formulas(kind, &ss, Output::Q, Some(&poles))
                .map_err(|source| ControlError::Redesign { q, source })?
                .block;
        }
        let (r, y) = (map(reference.value(t)), map(x.q));
        let c = DVector::from_fn(N, |i, _| ctrl[i].output(r[i], y[i], 0.0));
        let state_part = &blk.ux * &xi;
        let u = &state_part + &blk.uc * &c;
        let g = robot.gravity_torque(&x.q);
        let comp: [f64; N] = std::array::from_fn(|i| g[i] / drive.gear_ratio[i]);
        let wanted: [f64; N] = std::array::from_fn(|i| u[i] + comp[i]);
        let clamped = (0..N).any(|i| wanted[i].abs() > limit[i]);
        // Clamped: a decoupler keeps the command's direction (the largest α ≤ 1 that fits,
        // as the LTI runs and the 2×2 study's Realization::saturate), else the command that
        // realizes the clamped torques.
        let fc = &blk.uc * &c;
        let alpha = (clamped && d.decoupler.kind.is_some())
            .then(|| {
                direction_scale(
                    std::array::from_fn(|i| comp[i] + state_part[i]),
                    std::array::from_fn(|i| fc[i]),
                    limit,
                )
            })
            .flatten();
        let c_r = match (clamped, alpha, blk.uc.clone().try_inverse()) {
            (true, Some(a), _) => &c * a,
            (true, None, Some(inv)) => {
                inv * DVector::from_fn(N, |i, _| wanted[i].clamp(-limit[i], limit[i]) - comp[i] - state_part[i])
            }
            _ => c,
        };
        let uc_cr = &blk.uc * &c_r;
        let applied: [f64; N] =
            std::array::from_fn(|i| (comp[i] + state_part[i] + uc_cr[i]).clamp(-limit[i], limit[i]));
        for (a, v) in ctrl.iter_mut().zip(c_r.iter()) {
            a.condition(*v);
        }
        let realized = &state_part + &uc_cr;
        let w = DVector::from_fn(N, |i, _| applied[i] - comp[i] - realized[i]);
        if lpv {
            let drive_in = &blk.b * &c_r + &blk.bw * &w;
            let h = cfg.period / substeps as f64;
            let mut f = |s: &DVector<f64>| -> Result<DVector<f64>, ControlError> { Ok(&blk.a * s + &drive_in) };
            for _ in 0..substeps {
                xi = rk4_step(&mut f, &xi, h)?;
            }
        } else {
            let mut input = DVector::<f64>::zeros(2 * N);
            input.rows_mut(0, N).copy_from(&c_r);
            input.rows_mut(N, N).copy_from(&w);
            xi = &phi * &xi + &gamma * input;
        }
        torques.push(applied);
        Ok(applied)
    };
    let sim = SimConfig {
        t_end: cfg.nonlinear_duration,
        period: cfg.period,
        integrator: Integrator::Rk4 { substeps },
        ..SimConfig::default()
    };
    let log = simulate(&plant, x0, &mut controller, &sim)?;
    let y = log.x.iter().map(|s| s.q).collect();
    Ok((log.t, y, torques))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(system: System, value: f64) -> CouplingMap {
        CouplingMap {
            actuators: Actuators::Ideal,
            experiment: Experiment::Nonlinear,
            subject: system.into(),
            ratio: vec![vec![f64::NAN, value], vec![value, f64::NAN]],
        }
    }

    fn best(values: &[(System, f64)]) -> HoldsBest {
        let maps: Vec<CouplingMap> = values.iter().map(|(s, v)| map(*s, *v)).collect();
        holds_best(&maps, Actuators::Ideal, Experiment::Nonlinear, 1.1)
    }

    #[test]
    fn a_winner_needs_a_margin_above_the_tie_and_above_round_off() {
        let b = best(&[
            (System::Original, 0.01),
            (System::Ideal, 0.003),
            (System::Simplified, 0.002),
        ]);
        assert_eq!(b.winner, Some(System::Simplified.into()));
        assert_eq!(b.original, Some(0.01));
        assert_eq!(b.ranking[1].0, System::Ideal.into());
        let b = best(&[(System::Ideal, 0.00205), (System::Simplified, 0.002)]);
        assert_eq!((b.winner, b.undecided), (None, Some(Undecided::WithinTie)));
        let b = best(&[(System::Ideal, 1e-11), (System::Simplified, 6e-12)]);
        assert_eq!((b.winner, b.undecided), (None, Some(Undecided::RoundOff)));
        let b = best(&[(System::Original, 0.01)]);
        assert_eq!((b.winner, b.undecided), (None, Some(Undecided::NoneRan)));
        // A failed run (NaN) leaves its subject out of the ranking.
        let b = best(&[(System::Ideal, f64::NAN), (System::Simplified, 0.002)]);
        assert_eq!(b.winner, Some(System::Simplified.into()));
        assert_eq!(b.ranking.len(), 1);
    }
}
