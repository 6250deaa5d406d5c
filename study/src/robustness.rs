//! Robustness under parameter error (thesis §5.5 and the future work of §6.2): the
//! controllers and decouplers designed on the nominal model, as in the study, run on plants
//! whose parameters are drawn at random around the nominal ones.
//!
//! Sample 0 is the nominal plant; samples 1…N are perturbed. Each sample draws from its own
//! ChaCha8 stream (the seed, stream = sample number), every parameter in a fixed order
//! whether it is varied or not, so that the results do not depend on the number of threads
//! and switching one factor off leaves the others' draws unchanged.

use crate::loops::Designs;
use crate::sampled::{NonlinearController, in_loop, sim_config, split};
use crate::stats::{Interval, quantile, quantile_interval};
use crate::systems::{Scheme, Subject, System, Transfers};
use crate::verdict::Verdict;
use crate::{Actuators, Experiment, StudyConfig, StudyError, axis_metrics, lti};
use flexjoint_generated::Drive;
use flexjoint_model::RobotModel;
use flexjoint_runtime::RigidDynamics;
use flexjoint_runtime::cabinet::{LoopModel, Sensing};
use flexjoint_runtime::lti::{Output, StateSpace};
use flexjoint_runtime::metrics::StepMetrics;
use flexjoint_runtime::pair::JointPair;
use flexjoint_runtime::plant::{Disturbance, Model, Plant, State};
use flexjoint_runtime::program::BackendError;
use flexjoint_runtime::program::Interpreted;
use flexjoint_runtime::sim::simulate;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution as _, Normal, Uniform};
use rayon::prelude::*;

/// A group of plant parameters perturbed together (each entry with its own draw).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Parameter {
    /// Each link's mass.
    Mass,
    /// Each link's centre of mass (the body-frame vector scaled).
    Com,
    /// Each link's inertia tensor about its centre of mass (scaled).
    Inertia,
    /// K per joint.
    Stiffness,
    /// D_ml, D_l and d_m per joint (each drawn).
    Damping,
    /// I_m per joint.
    RotorInertia,
    /// f_max and ω_f per joint (each drawn).
    Friction,
    /// A point mass at the last link's centre of mass, 0…2× the nominal payload.
    Payload,
}

impl Parameter {
    pub const ALL: [Parameter; 8] = [
        Parameter::Mass,
        Parameter::Com,
        Parameter::Inertia,
        Parameter::Stiffness,
        Parameter::Damping,
        Parameter::RotorInertia,
        Parameter::Friction,
        Parameter::Payload,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Parameter::Mass => "mass",
            Parameter::Com => "com",
            Parameter::Inertia => "inertia",
            Parameter::Stiffness => "stiffness",
            Parameter::Damping => "damping",
            Parameter::RotorInertia => "rotor_inertia",
            Parameter::Friction => "friction",
            Parameter::Payload => "payload",
        }
    }

    /// The default relative half-range: a factor 1 ± range (payload: 0…2× nominal).
    pub fn default_range(self) -> f64 {
        match self {
            Parameter::Mass | Parameter::Com | Parameter::Inertia | Parameter::RotorInertia => 0.1,
            Parameter::Stiffness => 0.2,
            Parameter::Damping => 0.3,
            Parameter::Friction => 0.5,
            Parameter::Payload => 1.0,
        }
    }
}

/// How a factor's deviation is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Distribution {
    /// Uniform on 1 ± range.
    Uniform,
    /// Normal with the uniform's standard deviation (range/√3), truncated to 1 ± 2·range
    /// and floored at 0.05 (no parameter changes sign).
    Normal,
}

/// What is perturbed and how; see the module doc.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessConfig {
    /// Perturbed samples (the nominal one, sample 0, comes on top).
    pub samples: usize,
    pub seed: u64,
    /// The parameter groups varied, with their relative half-ranges.
    pub ranges: Vec<(Parameter, f64)>,
    pub distribution: Distribution,
    /// Nominal payload [kg] at the last link's centre of mass (0: none, then nothing varies).
    pub payload: f64,
    /// Link-side torque step [N m] on the stationary axis in the nonlinear runs, halfway
    /// through the window after the reference step (0: none).
    pub disturbance: f64,
    /// Standard deviation [rad or m] of white noise on every position measurement (q and θ)
    /// a controller sees (0: none).
    pub noise: f64,
    /// Points of each one-at-a-time sensitivity sweep over −range…+range (0: no sweeps).
    pub sweep_points: usize,
}

impl Default for RobustnessConfig {
    fn default() -> Self {
        RobustnessConfig {
            samples: 200,
            seed: 1,
            ranges: Parameter::ALL.iter().map(|p| (*p, p.default_range())).collect(),
            distribution: Distribution::Uniform,
            payload: 0.0,
            disturbance: 0.0,
            noise: 0.0,
            sweep_points: 5,
        }
    }
}

/// One perturbed value of a sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbed {
    pub sample: usize,
    pub parameter: Parameter,
    /// The link or joint it belongs to (`mass:link2`, `stiffness:joint1`, …).
    pub item: String,
    pub nominal: f64,
    pub value: f64,
}

/// How a run ended: the `outcome` column of `robustness.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Outcome {
    /// Settled, and the stationary axis within [`STATIONARY_RMSE_LIMIT`].
    Ok,
    /// Ran to the end but missed the specification: the moved axis did not settle in the
    /// window, or the stationary axis's RMSE is above [`STATIONARY_RMSE_LIMIT`] × the step.
    MissedSpec,
    /// The simulation diverged or failed (no metrics).
    Diverged,
}

impl Outcome {
    pub const ALL: [Outcome; 3] = [Outcome::Ok, Outcome::MissedSpec, Outcome::Diverged];

    pub fn name(self) -> &'static str {
        match self {
            Outcome::Ok => "ok",
            Outcome::MissedSpec => "missed_spec",
            Outcome::Diverged => "diverged",
        }
    }
}

/// The stationary axis's RMSE above which a run misses its specification, per unit of the
/// moved axis's step [rad/rad]: 5 %, the joint loops' overshoot bound.
pub const STATIONARY_RMSE_LIMIT: f64 = 0.05;

/// One axis of one run of one sample; `metrics` is `None` when the run diverged.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustRow {
    pub sample: usize,
    pub actuators: Actuators,
    pub experiment: Experiment,
    pub subject: Subject,
    pub moved_axis: usize,
    pub axis: usize,
    pub metrics: Option<StepMetrics>,
    /// The run's outcome (the same on both of its axes).
    pub outcome: Outcome,
}

/// The outcome of a run from its two axes' metrics (`None`: diverged), `moved` 0-based.
pub fn outcome(metrics: [Option<&StepMetrics>; 2], moved: usize, step: f64) -> Outcome {
    match (metrics[moved], metrics[1 - moved]) {
        (Some(m), Some(s)) => {
            let settled = m.settling_time.is_none_or(f64::is_finite);
            if settled && s.rmse <= STATIONARY_RMSE_LIMIT * step.abs() {
                Outcome::Ok
            } else {
                Outcome::MissedSpec
            }
        }
        _ => Outcome::Diverged,
    }
}

/// The stationary-axis RMSE (step on axis 1) with one parameter group moved alone.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    pub actuators: Actuators,
    pub parameter: Parameter,
    /// Relative deviation of every entry of the group (payload: of its factor).
    pub deviation: f64,
    pub experiment: Experiment,
    pub subject: Subject,
    /// `None` when the run diverged.
    pub rmse: Option<f64>,
    pub outcome: Outcome,
}

/// Per setting, experiment and subject, over the perturbed samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SubjectSummary {
    pub actuators: Actuators,
    pub experiment: Experiment,
    pub subject: Subject,
    /// Runs per outcome, of the perturbed samples (the nominal one excluded).
    pub outcomes: [(Outcome, usize); 3],
    pub runs: usize,
    /// The nominal plant's stationary-axis RMSE [rad] (sample 0).
    pub nominal_rmse: Option<f64>,
    /// Degradation: each perturbed sample's stationary-axis RMSE over the same controller's
    /// nominal one (1 = unchanged), its median and 90th percentile with 95 % bootstrap
    /// intervals, over the samples that did not diverge.
    pub degradation_median: Option<Interval>,
    pub degradation_p90: Option<Interval>,
    /// The level: the stationary-axis RMSE over the same sample's uncompensated loops'
    /// (original or decentralized), median over the samples.
    pub level_median: f64,
    /// Median moved-axis absolute overshoot over the samples that did not diverge.
    pub overshoot_median: f64,
    /// The degradations the statistics are taken over, one per perturbed sample that did not
    /// diverge, in sample order.
    pub degradations: Vec<f64>,
    /// The moved axis's absolute overshoot [rad] of the same samples.
    pub overshoots: Vec<f64>,
}

impl SubjectSummary {
    pub fn count(&self, o: Outcome) -> usize {
        self.outcomes.iter().find(|(x, _)| *x == o).map_or(0, |(_, n)| *n)
    }

    /// The box plot of log₁₀ degradation over the samples (what the robustness figures draw).
    pub fn degradation_box(&self) -> crate::stats::BoxPlot {
        let logs: Vec<f64> = self.degradations.iter().map(|d| d.max(1e-300).log10()).collect();
        crate::stats::BoxPlot::of(&logs)
    }

    /// The box plot of the moved axis's overshoot [rad] over the samples.
    pub fn overshoot_box(&self) -> crate::stats::BoxPlot {
        crate::stats::BoxPlot::of(&self.overshoots)
    }
}

/// The thesis's claim (§5.5): the ideal decoupler is very sensitive to model error, the
/// simplified one the best trade-off; tested on the LTI experiment as the paired ratio of
/// the two decouplers' degradations, sample by sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClaimTest {
    pub actuators: Actuators,
    /// The median over the samples of log(degradation simplified / degradation ideal), with
    /// its 95 % interval: below 0, simplified degrades less.
    pub log_ratio_median: Option<Interval>,
    /// Holds when the interval lies below 0, fails above, inconclusive when it contains 0
    /// (or too few samples).
    pub verdict: Verdict,
}

/// Which LTI decoupler degrades least (lowest 90th-percentile degradation), stated only when
/// its interval lies below every other's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeastDegraded {
    pub actuators: Actuators,
    pub best: Option<System>,
    pub verdict: Verdict,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessResult {
    pub config: RobustnessConfig,
    pub rows: Vec<RobustRow>,
    pub perturbed: Vec<Perturbed>,
    pub sweeps: Vec<SweepPoint>,
    pub summary: Vec<SubjectSummary>,
    pub least_degraded: Vec<LeastDegraded>,
    pub claim: Vec<ClaimTest>,
}

/// Why the robustness study could not run at all (single runs that fail are results).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobustnessError {
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error("robustness: parameter {0} is given twice")]
    Duplicate(&'static str),
    #[error("robustness: the range of {parameter} must be finite and in [0, 1) (payload: [0, 1]); got {range}")]
    Range { parameter: &'static str, range: f64 },
    #[error("robustness: the noise level and the disturbance must be finite and ≥ 0; got {noise} and {disturbance}")]
    Level { noise: f64, disturbance: f64 },
    #[error("robustness: the payload must be finite, ≥ 0 and ≤ 1e12 kg; got {0}")]
    Payload(f64),
    #[error("robustness: {what} {got} is more than the {max} the study accepts")]
    TooMany { what: &'static str, got: usize, max: usize },
}

/// The most perturbed samples of one robustness study (each is about 60 runs and 5 kB of
/// results: 100 000 samples are half a GB and hours of computing).
pub const MAX_SAMPLES: usize = 100_000;
/// The most points of one sensitivity sweep.
pub const MAX_SWEEP_POINTS: usize = 1_001;

/// A sample's plant: the pair of the (perturbed) `model` with the other joints locked at
/// the pair's q₀, as its own 2-joint model (`RobotModel::with_joints_locked`, the same
/// dynamics), run on the run-time backend (the generator's derivation of this very model,
/// several times faster to evaluate than the numeric recursions, and bitwise the compiled
/// code's for an unperturbed built-in robot). A 2-joint model is its own pair.
fn pair_plant(pair: &JointPair, model: RobotModel) -> Result<(Interpreted<2>, Drive<2>), BackendError> {
    let reduced = if model.dof() == 2 {
        model
    } else {
        model
            .with_joints_locked(&pair.joints(), pair.q0())
            .ok_or_else(|| BackendError::JointCount {
                robot: model.name.clone(),
                joints: model.dof(),
                expected: pair.dof(),
            })?
    };
    let drive = flexjoint_runtime::program::emitted_drive::<2>(&reduced)?;
    Ok((Interpreted::<2>::new(&reduced)?, drive))
}

fn validate(cfg: &RobustnessConfig) -> Result<(), RobustnessError> {
    let too_many = |what, got, max| RobustnessError::TooMany { what, got, max };
    if cfg.samples > MAX_SAMPLES {
        return Err(too_many("samples", cfg.samples, MAX_SAMPLES));
    }
    if cfg.sweep_points > MAX_SWEEP_POINTS {
        return Err(too_many("sweep points", cfg.sweep_points, MAX_SWEEP_POINTS));
    }
    if !(cfg.payload.is_finite() && (0.0..=1e12).contains(&cfg.payload)) {
        return Err(RobustnessError::Payload(cfg.payload));
    }
    for (k, (p, r)) in cfg.ranges.iter().enumerate() {
        if cfg.ranges[..k].iter().any(|(q, _)| q == p) {
            return Err(RobustnessError::Duplicate(p.name()));
        }
        let max_ok = if *p == Parameter::Payload { *r <= 1.0 } else { *r < 1.0 };
        if !(r.is_finite() && *r >= 0.0 && max_ok) {
            return Err(RobustnessError::Range {
                parameter: p.name(),
                range: *r,
            });
        }
    }
    let ok = |x: f64| x.is_finite() && x >= 0.0;
    if !(ok(cfg.noise) && ok(cfg.disturbance)) {
        return Err(RobustnessError::Level {
            noise: cfg.noise,
            disturbance: cfg.disturbance,
        });
    }
    Ok(())
}

/// Relative deviations u ∈ [−1, 1] (uniform scale) for one sample, one per entry, in a fixed order.
struct Draws {
    rng: ChaCha8Rng,
    distribution: Distribution,
}

impl Draws {
    fn new(seed: u64, sample: usize, distribution: Distribution) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(sample as u64);
        Draws { rng, distribution }
    }

    fn next(&mut self) -> f64 {
        match self.distribution {
            Distribution::Uniform => Uniform::new_inclusive(-1.0, 1.0).map_or(0.0, |u| u.sample(&mut self.rng)),
            // σ = 1/√3 on the unit scale, as the uniform's; truncated at ±2.
            Distribution::Normal => Normal::new(0.0, 1.0 / 3f64.sqrt())
                .map_or(0.0, |n| n.sample(&mut self.rng))
                .clamp(-2.0, 2.0),
        }
    }
}

/// The factor 1 + range·u, floored at 0.05 (payload: at 0).
fn factor(p: Parameter, range: f64, u: f64) -> f64 {
    let f = 1.0 + range * u;
    if p == Parameter::Payload {
        f.max(0.0)
    } else {
        f.max(0.05)
    }
}

/// A model with every entry of the groups in `ranges` scaled by 1 + range·u, u from
/// `deviation` (called once per entry of every group, in the fixed order of the entries,
/// whether the group is varied or not); each change is recorded (com: the vector's norm,
/// inertia: the tensor's trace).
fn perturb(
    nominal: &RobotModel,
    ranges: &[(Parameter, f64)],
    payload: f64,
    sample: usize,
    mut deviation: impl FnMut(Parameter) -> f64,
    record: &mut Vec<Perturbed>,
) -> RobotModel {
    let mut m = nominal.clone();
    let mut scale = |p: Parameter| {
        let u = deviation(p);
        ranges.iter().find(|(q, _)| *q == p).map(|(_, r)| factor(p, *r, u))
    };
    let mut note = |parameter: Parameter, item: String, nominal: f64, value: f64| {
        if nominal != 0.0 {
            record.push(Perturbed {
                sample,
                parameter,
                item,
                nominal,
                value,
            });
        }
    };
    for j in &mut m.joints {
        let name = j.links.first().cloned().unwrap_or_else(|| j.name.clone());
        let b = &mut j.body;
        if let Some(f) = scale(Parameter::Mass) {
            note(Parameter::Mass, format!("mass:{name}"), b.mass, b.mass * f);
            b.mass *= f;
        }
        if let Some(f) = scale(Parameter::Com) {
            note(Parameter::Com, format!("com:{name}"), b.com.norm(), b.com.norm() * f);
            b.com *= f;
        }
        if let Some(f) = scale(Parameter::Inertia) {
            let tr = b.inertia.trace();
            note(Parameter::Inertia, format!("inertia:{name}"), tr, tr * f);
            b.inertia *= f;
        }
    }
    let names: Vec<String> = m.driven_joints().map(|j| j.name.clone()).collect();
    if let Some(ts) = m.transmissions.as_mut() {
        for (t, name) in ts.iter_mut().zip(&names) {
            let entries: [(Parameter, &str, &mut f64); 7] = [
                (Parameter::Stiffness, "stiffness", &mut t.stiffness),
                (Parameter::Damping, "transmission_damping", &mut t.transmission_damping),
                (Parameter::Damping, "link_damping", &mut t.link_damping),
                (Parameter::Damping, "motor_damping", &mut t.motor_damping),
                (Parameter::RotorInertia, "rotor_inertia", &mut t.rotor_inertia),
                (Parameter::Friction, "friction_max", &mut t.friction_max),
                (Parameter::Friction, "friction_speed", &mut t.friction_speed),
            ];
            for (p, field, v) in entries {
                if let Some(f) = scale(p) {
                    note(p, format!("{field}:{name}"), *v, *v * f);
                    *v *= f;
                }
            }
        }
    }
    if let Some(f) = scale(Parameter::Payload) {
        note(Parameter::Payload, "payload".into(), payload, payload * f);
        if let Some(last) = m.joints.last_mut() {
            last.body.mass += payload * f;
        }
    } else if let Some(last) = m.joints.last_mut() {
        last.body.mass += payload;
    }
    m
}

/// What every run of a sample shares.
struct Context<'a, R> {
    nominal: &'a R,
    designs: &'a Designs,
    cfg: &'a StudyConfig,
    rcfg: &'a RobustnessConfig,
}

/// The noise of one run: seeded by the study's seed, the sample, the run and the setting, so
/// that the draws do not depend on the thread count.
fn noise_rng(seed: u64, sample: usize, run: u64, setting: Actuators) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6e6f_6973_6500_0000 ^ (run << 8) ^ setting as u64);
    rng.set_stream(sample as u64);
    rng
}

/// The LTI runs (unit steps of q on each axis, every system) on the sample's plant at q = 0,
/// the loops reading q with the measurement noise.
#[allow(clippy::too_many_arguments)]
fn lti_runs<D: RigidDynamics<2>>(
    cx: &Context<'_, impl flexjoint_runtime::ElasticDynamics<2>>,
    dynamics: &D,
    drive: &Drive<2>,
    sample: usize,
    setting: Actuators,
    systems: &[System],
    moved_axes: &[usize],
    out: &mut Vec<RobustRow>,
) {
    let ss = StateSpace::of_dynamics(dynamics, drive, &[0.0, 0.0]);
    for (k, &system) in systems.iter().enumerate() {
        let d = cx.designs.get(Output::Q, system);
        let looped = ss
            .as_ref()
            .ok()
            .and_then(|ss| lti::sampled_loop(ss, d, Output::Q, cx.cfg.period).ok());
        for &moved in moved_axes {
            let mut rng = noise_rng(cx.rcfg.seed, sample, (k * 2 + moved) as u64, setting);
            let normal = (cx.rcfg.noise > 0.0)
                .then(|| Normal::new(0.0, cx.rcfg.noise).ok())
                .flatten();
            let mut draw = || normal.map_or([0.0; 2], |n| [n.sample(&mut rng), n.sample(&mut rng)]);
            let noise: Option<&mut dyn FnMut() -> [f64; 2]> = normal.is_some().then_some(&mut draw as _);
            let run = looped.as_ref().and_then(|(s, post)| {
                let t_end = cx.cfg.lti_duration_of(Output::Q);
                lti::step_run_noisy(
                    s,
                    d,
                    *post,
                    moved,
                    1.0,
                    t_end,
                    setting.limits(cx.nominal.drive()),
                    noise,
                )
                .ok()
            });
            let metrics: Vec<Option<StepMetrics>> = (0..2)
                .map(|axis| {
                    let reference = if axis == moved { 1.0 } else { 0.0 };
                    run.as_ref()
                        .map(|r| axis_metrics(&r.t, &r.y, axis, reference, 1.0, 0.0))
                })
                .collect();
            let o = outcome([metrics[0].as_ref(), metrics[1].as_ref()], moved, 1.0);
            for (axis, m) in metrics.into_iter().enumerate() {
                out.push(RobustRow {
                    sample,
                    actuators: setting,
                    experiment: Experiment::Lti,
                    subject: system.into(),
                    moved_axis: moved + 1,
                    axis: axis + 1,
                    metrics: m,
                    outcome: o,
                });
            }
        }
    }
}

/// The nonlinear runs (unit step on axis 1, the study's window) of every scheme, each behind
/// the study's sensor with the measurement noise.
fn nonlinear_runs<D: RigidDynamics<2>, R: flexjoint_runtime::ElasticDynamics<2>>(
    cx: &Context<'_, R>,
    dynamics: &D,
    drive: &Drive<2>,
    sample: usize,
    setting: Actuators,
    schemes: &[Scheme],
    out: &mut Vec<RobustRow>,
) -> Result<(), StudyError> {
    let transfers = Transfers::new(cx.nominal)?;
    let cfg = cx.cfg;
    let mut plant = Plant::new(dynamics, *drive, Model::Industrial);
    plant.motor_friction = true;
    if cx.rcfg.disturbance > 0.0 {
        // Halfway through the window after the step, on a sample instant.
        let at = cfg.nonlinear_step + 0.5 * (cfg.nonlinear_duration - cfg.nonlinear_step);
        plant.disturbance = Some(Disturbance {
            at: (at / cfg.period).round() * cfg.period,
            torque: [0.0, cx.rcfg.disturbance],
        });
    }
    for (k, &scheme) in schemes.iter().enumerate() {
        let inner = NonlinearController::new(cx.nominal, scheme, 1, 1.0, cx.designs, &transfers, cfg, setting)?;
        plant.input = inner.input();
        let rng = noise_rng(cx.rcfg.seed, sample, 100 + k as u64, setting);
        let noisy = LoopModel {
            sensing: Sensing::Link { noise: cx.rcfg.noise },
            ..LoopModel::thesis(cfg.velocity_filter)
        };
        let mut c = in_loop(inner, noisy, cx.nominal, plant.input, cfg)?.with_rng(rng);
        let log = simulate(&plant, State::zeros(), &mut c, &sim_config(cfg, cfg.nonlinear_duration)).ok();
        let yt = log.as_ref().map(|l| split(l, Output::Q));
        let metrics: Vec<Option<StepMetrics>> = (0..2)
            .map(|axis| {
                let reference = if axis == 0 { 1.0 } else { 0.0 };
                yt.as_ref()
                    .map(|(t, y)| axis_metrics(t, y, axis, reference, 1.0, cfg.nonlinear_step))
            })
            .collect();
        let o = outcome([metrics[0].as_ref(), metrics[1].as_ref()], 0, 1.0);
        for (axis, m) in metrics.into_iter().enumerate() {
            out.push(RobustRow {
                sample,
                actuators: setting,
                experiment: Experiment::Nonlinear,
                subject: scheme.into(),
                moved_axis: 1,
                axis: axis + 1,
                metrics: m,
                outcome: o,
            });
        }
    }
    Ok(())
}

/// Every run of one sample, in every setting.
fn one_sample<R: flexjoint_runtime::ElasticDynamics<2>>(
    cx: &Context<'_, R>,
    model: &RobotModel,
    plant: &JointPair,
    sample: usize,
) -> Result<(Vec<RobustRow>, Vec<Perturbed>), RobustnessError> {
    let mut record = Vec::new();
    let mut draws = Draws::new(cx.rcfg.seed, sample, cx.rcfg.distribution);
    let ranges: &[(Parameter, f64)] = if sample == 0 { &[] } else { &cx.rcfg.ranges };
    let m = perturb(model, ranges, cx.rcfg.payload, sample, |_| draws.next(), &mut record);
    let (dynamics, drive) = pair_plant(plant, m)?;
    let mut rows = Vec::new();
    for &setting in &cx.cfg.actuators {
        lti_runs(cx, &dynamics, &drive, sample, setting, &System::ALL, &[0, 1], &mut rows);
        nonlinear_runs(cx, &dynamics, &drive, sample, setting, &Scheme::THESIS, &mut rows)?;
    }
    Ok((rows, record))
}

/// One sweep point: `parameter` alone at `deviation`, in every setting.
fn sweep_point<R: flexjoint_runtime::ElasticDynamics<2>>(
    cx: &Context<'_, R>,
    model: &RobotModel,
    plant: &JointPair,
    parameter: Parameter,
    range: f64,
    deviation: f64,
) -> Result<Vec<SweepPoint>, RobustnessError> {
    let mut record = Vec::new();
    let u = if range > 0.0 { deviation / range } else { 0.0 };
    let m = perturb(
        model,
        &[(parameter, range)],
        cx.rcfg.payload,
        0,
        |p| if p == parameter { u } else { 0.0 },
        &mut record,
    );
    let (dynamics, drive) = pair_plant(plant, m)?;
    let mut rows = Vec::new();
    for &setting in &cx.cfg.actuators {
        lti_runs(cx, &dynamics, &drive, 0, setting, &System::ALL, &[0], &mut rows);
        nonlinear_runs(cx, &dynamics, &drive, 0, setting, &Scheme::THESIS, &mut rows)?;
    }
    Ok(rows
        .into_iter()
        .filter(|r| r.axis == 2)
        .map(|r| SweepPoint {
            actuators: r.actuators,
            parameter,
            deviation,
            experiment: r.experiment,
            subject: r.subject,
            rmse: r.metrics.map(|m| m.rmse),
            outcome: r.outcome,
        })
        .collect())
}

type SampleResult = Result<(Vec<RobustRow>, Vec<Perturbed>), RobustnessError>;
type SweepResult = Result<Vec<SweepPoint>, RobustnessError>;

/// The sensitivity sweeps' points: (group, range, deviation).
fn sweep_points(rcfg: &RobustnessConfig) -> Vec<(Parameter, f64, f64)> {
    let n = rcfg.sweep_points;
    rcfg.ranges
        .iter()
        .filter(|(p, r)| *r > 0.0 && (*p != Parameter::Payload || rcfg.payload > 0.0))
        .flat_map(|&(p, r)| {
            (0..n).map(move |k| {
                (
                    p,
                    r,
                    if n < 2 {
                        0.0
                    } else {
                        -r + 2.0 * r * k as f64 / (n - 1) as f64
                    },
                )
            })
        })
        .collect()
}

/// The settings checked, then what every sample runs with.
fn context<'a, R>(
    robot: &'a R,
    designs: &'a Designs,
    cfg: &'a StudyConfig,
    rcfg: &'a RobustnessConfig,
) -> Result<Context<'a, R>, RobustnessError> {
    validate(rcfg)?;
    cfg.validate()?;
    Ok(Context {
        nominal: robot,
        designs,
        cfg,
        rcfg,
    })
}

/// Runs the robustness study on the pair `plant` of `model`, with the controllers of the
/// nominal `robot` (the study's 2-axis view of it) and its `designs`, on this thread.
pub fn run<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    model: &RobotModel,
    plant: &JointPair,
    designs: &Designs,
    cfg: &StudyConfig,
    rcfg: &RobustnessConfig,
) -> Result<RobustnessResult, RobustnessError> {
    let cx = context(robot, designs, cfg, rcfg)?;
    let samples = (0..=rcfg.samples).map(|s| one_sample(&cx, model, plant, s)).collect();
    let sweeps = sweep_points(rcfg)
        .iter()
        .map(|&(p, r, dev)| sweep_point(&cx, model, plant, p, r, dev))
        .collect();
    finish(rcfg, samples, sweeps)
}

/// One sample of [`run`] (0: the nominal plant), alone: its rows and perturbed values are
/// those `run` gives for it, whatever process computes it (each sample draws from its own
/// stream), so a distributed sweep can map this over the samples and join them in order.
pub fn sample<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    model: &RobotModel,
    plant: &JointPair,
    designs: &Designs,
    cfg: &StudyConfig,
    rcfg: &RobustnessConfig,
    sample: usize,
) -> Result<(Vec<RobustRow>, Vec<Perturbed>), RobustnessError> {
    one_sample(&context(robot, designs, cfg, rcfg)?, model, plant, sample)
}

/// [`run`] with the samples and sweep points spread over rayon's threads: the same result.
pub fn run_parallel<R: flexjoint_runtime::ElasticDynamics<2> + Sync>(
    robot: &R,
    model: &RobotModel,
    plant: &JointPair,
    designs: &Designs,
    cfg: &StudyConfig,
    rcfg: &RobustnessConfig,
) -> Result<RobustnessResult, RobustnessError> {
    let cx = context(robot, designs, cfg, rcfg)?;
    let samples = (0..=rcfg.samples)
        .into_par_iter()
        .map(|s| one_sample(&cx, model, plant, s))
        .collect();
    let sweeps = sweep_points(rcfg)
        .par_iter()
        .map(|&(p, r, dev)| sweep_point(&cx, model, plant, p, r, dev))
        .collect();
    finish(rcfg, samples, sweeps)
}

fn finish(
    rcfg: &RobustnessConfig,
    samples: Vec<SampleResult>,
    swept: Vec<SweepResult>,
) -> Result<RobustnessResult, RobustnessError> {
    let mut rows = Vec::new();
    let mut perturbed = Vec::new();
    for s in samples {
        let (r, p) = s?;
        rows.extend(r);
        perturbed.extend(p);
    }
    let mut sweeps = Vec::new();
    for s in swept {
        sweeps.extend(s?);
    }
    let settings: Vec<Actuators> = Actuators::ALL
        .into_iter()
        .filter(|a| rows.iter().any(|r| r.actuators == *a))
        .collect();
    let summary = summarize(&rows, &settings, rcfg.seed);
    let claim = settings.iter().map(|a| claim_test(&rows, *a, rcfg.seed)).collect();
    let least_degraded = settings.iter().map(|a| least_degraded(&summary, *a)).collect();
    Ok(RobustnessResult {
        config: rcfg.clone(),
        rows,
        perturbed,
        sweeps,
        summary,
        least_degraded,
        claim,
    })
}

/// The stationary-axis RMSE of (setting, experiment, subject) in each sample (step on axis 1,
/// axis 2 stationary), `None` where the run diverged.
fn stationary_rmse(rows: &[RobustRow], a: Actuators, e: Experiment, s: Subject, samples: usize) -> Vec<Option<f64>> {
    let mut v = vec![None; samples];
    for r in rows
        .iter()
        .filter(|r| r.actuators == a && r.experiment == e && r.subject == s && r.moved_axis == 1 && r.axis == 2)
    {
        if let Some(slot) = v.get_mut(r.sample) {
            *slot = r.metrics.map(|m| m.rmse);
        }
    }
    v
}

/// The resolution of a stationary-axis RMSE against the moved axis's: below it the axis is
/// decoupled (the LTI decouplers' bound), and a nominal value below it is taken at it.
pub const DEGRADATION_FLOOR: f64 = 1e-6;

/// The nominal value a degradation divides by: the nominal stationary RMSE, or
/// [`DEGRADATION_FLOOR`] × the nominal moved axis's when it is below (a decoupler that cancels
/// exactly is then measured by the coupling model error brings, in units of that bound).
fn nominal_floor(stationary: Option<f64>, moved: Option<f64>) -> Option<f64> {
    let s = stationary?;
    Some(moved.map_or(s, |m| s.max(DEGRADATION_FLOOR * m)))
}

/// Degradations of one subject: each perturbed sample's stationary RMSE over `nominal`.
fn degradations(rmse: &[Option<f64>], nominal: Option<f64>) -> Vec<f64> {
    let Some(nominal) = nominal.filter(|n| *n > 0.0) else {
        return Vec::new();
    };
    rmse.iter()
        .skip(1)
        .filter_map(|r| r.map(|r| r / nominal))
        .filter(|d| d.is_finite())
        .collect()
}

/// The moved axis's RMSE of (setting, experiment, subject) on the nominal plant.
fn nominal_moved(rows: &[RobustRow], a: Actuators, e: Experiment, s: Subject) -> Option<f64> {
    rows.iter()
        .find(|r| {
            r.sample == 0 && r.actuators == a && r.experiment == e && r.subject == s && r.moved_axis == 1 && r.axis == 1
        })
        .and_then(|r| r.metrics)
        .map(|m| m.rmse)
}

fn summarize(rows: &[RobustRow], settings: &[Actuators], seed: u64) -> Vec<SubjectSummary> {
    let samples = rows.iter().map(|r| r.sample).max().map_or(0, |m| m + 1);
    let subjects: Vec<(Experiment, Subject, Subject)> = System::ALL
        .iter()
        .map(|s| (Experiment::Lti, Subject::from(*s), Subject::from(System::Original)))
        .chain(Scheme::THESIS.iter().map(|c| {
            (
                Experiment::Nonlinear,
                Subject::from(*c),
                Subject::from(Scheme::Decentralized),
            )
        }))
        .collect();
    let mut out = Vec::new();
    for &a in settings {
        for (k, &(e, s, base)) in subjects.iter().enumerate() {
            let rmse = stationary_rmse(rows, a, e, s, samples);
            let base_rmse = stationary_rmse(rows, a, e, base, samples);
            let of_run = |sample: usize| {
                rows.iter().find(|r| {
                    r.actuators == a && r.experiment == e && r.subject == s && r.sample == sample && r.moved_axis == 1
                })
            };
            let mut outcomes = Outcome::ALL.map(|o| (o, 0));
            let mut overshoots = Vec::new();
            for sample in 1..samples {
                if let Some(r) = of_run(sample)
                    && let Some(slot) = outcomes.iter_mut().find(|(o, _)| *o == r.outcome)
                {
                    slot.1 += 1;
                }
                let moved = rows.iter().find(|r| {
                    r.actuators == a
                        && r.experiment == e
                        && r.subject == s
                        && r.sample == sample
                        && r.moved_axis == 1
                        && r.axis == 1
                });
                if let Some(m) = moved.and_then(|r| r.metrics) {
                    overshoots.push(m.overshoot);
                }
            }
            let levels: Vec<f64> = rmse
                .iter()
                .zip(&base_rmse)
                .skip(1)
                .filter_map(|(x, b)| Some(x.as_ref()? / b.as_ref()?))
                .collect();
            let d = degradations(&rmse, nominal_floor(rmse[0], nominal_moved(rows, a, e, s)));
            let seed_k = seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(k as u64 * 2 + a as u64);
            out.push(SubjectSummary {
                actuators: a,
                experiment: e,
                subject: s,
                outcomes,
                runs: samples.saturating_sub(1),
                nominal_rmse: rmse.first().copied().flatten(),
                degradation_median: quantile_interval(&d, 0.5, seed_k),
                degradation_p90: quantile_interval(&d, 0.9, seed_k ^ 1),
                level_median: quantile(&levels, 0.5),
                overshoot_median: quantile(&overshoots, 0.5),
                degradations: d,
                overshoots,
            });
        }
    }
    out
}

/// The paired test of the thesis's claim in setting `a`.
fn claim_test(rows: &[RobustRow], a: Actuators, seed: u64) -> ClaimTest {
    let samples = rows.iter().map(|r| r.sample).max().map_or(0, |m| m + 1);
    let of = |s: System| stationary_rmse(rows, a, Experiment::Lti, s.into(), samples);
    let (ideal, simplified) = (of(System::Ideal), of(System::Simplified));
    let floor = |s: System, v: &[Option<f64>]| {
        nominal_floor(
            v.first().copied().flatten(),
            nominal_moved(rows, a, Experiment::Lti, s.into()),
        )
    };
    let ratios: Vec<f64> = match (floor(System::Ideal, &ideal), floor(System::Simplified, &simplified)) {
        (Some(i0), Some(s0)) => ideal
            .iter()
            .zip(&simplified)
            .skip(1)
            .filter_map(|(i, s)| Some(((s.as_ref()? / s0) / (i.as_ref()? / i0)).ln()))
            .filter(|x| x.is_finite())
            .collect(),
        _ => Vec::new(),
    };
    let interval = quantile_interval(&ratios, 0.5, seed ^ 0xC1A1 ^ a as u64);
    let verdict = match interval {
        Some(i) if i.below(0.0) => Verdict::Holds,
        Some(i) if i.above(0.0) => Verdict::Fails,
        _ => Verdict::Inconclusive,
    };
    ClaimTest {
        actuators: a,
        log_ratio_median: interval,
        verdict,
    }
}

fn least_degraded(summary: &[SubjectSummary], a: Actuators) -> LeastDegraded {
    let p90: Vec<(System, Interval)> = System::ALL
        .iter()
        .filter(|s| **s != System::Original)
        .filter_map(|s| {
            let x = summary
                .iter()
                .find(|x| x.actuators == a && x.experiment == Experiment::Lti && x.subject == Subject::System(*s))?;
            Some((*s, x.degradation_p90?))
        })
        .collect();
    let best = p90.iter().min_by(|x, y| x.1.estimate.total_cmp(&y.1.estimate));
    let verdict = match best {
        Some((s, i)) if p90.iter().filter(|(t, _)| t != s).all(|(_, j)| i.high < j.low) => Verdict::Holds,
        _ => Verdict::Inconclusive,
    };
    LeastDegraded {
        actuators: a,
        best: best.map(|(s, _)| *s),
        verdict,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics(rmse: f64) -> Option<StepMetrics> {
        Some(StepMetrics {
            rmse,
            overshoot: 0.01,
            settling_time: Some(1.0),
            overshoot_pct: Some(1.0),
            rise_time: Some(0.5),
            peak_time: Some(0.7),
            window: 6.0,
        })
    }

    /// LTI rows of ideal and simplified whose stationary RMSE is `stationary(system, sample)`
    /// (the moved axis at 1), for `n` perturbed samples and the nominal one.
    fn rows(n: usize, stationary: impl Fn(System, usize) -> f64) -> Vec<RobustRow> {
        let mut v = Vec::new();
        for sample in 0..=n {
            for s in [System::Ideal, System::Simplified] {
                for (axis, rmse) in [(1, 1.0), (2, stationary(s, sample))] {
                    v.push(RobustRow {
                        sample,
                        actuators: Actuators::Ideal,
                        experiment: Experiment::Lti,
                        subject: s.into(),
                        moved_axis: 1,
                        axis,
                        metrics: metrics(rmse),
                        outcome: Outcome::Ok,
                    });
                }
            }
        }
        v
    }

    /// A deterministic spread of ±20 % around 1 for sample k.
    fn spread(k: usize) -> f64 {
        1.0 + 0.4 * (((k * 7919) % 101) as f64 / 100.0 - 0.5)
    }

    #[test]
    fn a_known_degradation_gets_its_verdict_and_few_samples_are_inconclusive() {
        // Both decouplers exact on the nominal plant (round-off), perturbed: simplified moves
        // three times further than ideal, sample by sample with scatter.
        let known = |s: System, k: usize| match (s, k) {
            (_, 0) => 1e-16,
            (System::Simplified, k) => 3e-3 * spread(k),
            (_, k) => 1e-3 * spread(k + 50),
        };
        let t = claim_test(&rows(60, known), Actuators::Ideal, 1);
        assert_eq!(t.verdict, Verdict::Fails, "{t:?}");
        let i = t.log_ratio_median.unwrap();
        assert!(i.low > 0.0 && (f64::exp(i.estimate) - 3.0).abs() < 0.8, "{i:?}");
        // The reverse, with a 10 % effect, is still clear at 60 samples without scatter of its own.
        let reverse = |s: System, k: usize| match (s, k) {
            (_, 0) => 1e-16,
            (System::Simplified, k) => 0.9e-3 * spread(k),
            (_, k) => 1e-3 * spread(k),
        };
        assert_eq!(
            claim_test(&rows(60, reverse), Actuators::Ideal, 1).verdict,
            Verdict::Holds
        );
        // No effect: the paired ratios scatter ×1.1 and ÷1.1 alike, parity inside the interval.
        let same = |s: System, k: usize| match (s, k) {
            (_, 0) => 1e-16,
            (System::Simplified, k) => 1e-3 * spread(k) * if k % 2 == 0 { 1.1 } else { 1.0 / 1.1 },
            (_, k) => 1e-3 * spread(k),
        };
        assert_eq!(
            claim_test(&rows(60, same), Actuators::Ideal, 1).verdict,
            Verdict::Inconclusive
        );
        // Four perturbed plants (the nominal one and four: `--quick`), even with the strong
        // effect: too few to tell.
        let t = claim_test(&rows(4, known), Actuators::Ideal, 1);
        assert_eq!((t.verdict, t.log_ratio_median), (Verdict::Inconclusive, None));
        // A nominal value at round-off is floored at the decoupling bound, not divided by.
        let s = summarize(&rows(60, known), &[Actuators::Ideal], 1);
        let ideal = s.iter().find(|x| x.subject == Subject::System(System::Ideal)).unwrap();
        let median = ideal.degradation_median.unwrap().estimate;
        assert!((median - 1e-3 / DEGRADATION_FLOOR).abs() < 0.2 * 1e3, "{median}");
        // The per-sample values the report plots are those the statistics use: each sample's
        // stationary RMSE over the floor (moved axis 1 rad, so 1e-6 rad), in sample order.
        let expected: Vec<f64> = (1..=60).map(|k| known(System::Ideal, k) / 1e-6).collect();
        assert_eq!(ideal.degradations.len(), 60);
        for (d, e) in ideal.degradations.iter().zip(&expected) {
            assert!((d / e - 1.0).abs() < 1e-12, "{d} vs {e}");
        }
        assert_eq!(ideal.overshoots, vec![0.01; 60]);
    }

    #[test]
    fn outcomes_follow_the_documented_thresholds() {
        let m = |rmse: f64, settled: Option<f64>| StepMetrics {
            settling_time: settled,
            ..metrics(rmse).unwrap()
        };
        let ok = outcome([Some(&m(0.1, Some(1.0))), Some(&m(0.01, None))], 0, 1.0);
        assert_eq!(ok, Outcome::Ok);
        let far = outcome([Some(&m(0.1, Some(1.0))), Some(&m(0.06, None))], 0, 1.0);
        assert_eq!(far, Outcome::MissedSpec);
        let unsettled = outcome([Some(&m(0.1, Some(f64::INFINITY))), Some(&m(0.0, None))], 0, 1.0);
        assert_eq!(unsettled, Outcome::MissedSpec);
        assert_eq!(outcome([None, Some(&m(0.0, None))], 0, 1.0), Outcome::Diverged);
    }
}
