//! Robustness under parameter error (thesis §5.5 and the future work of §6.2): the
//! controllers and decouplers designed on the nominal model, as in the study, run on plants
//! whose parameters are drawn at random around the nominal ones.
//!
//! Sample 0 is the nominal plant; samples 1…N are perturbed. Each sample draws from its own
//! ChaCha8 stream (the seed, stream = sample number), every parameter in a fixed order
//! whether it is varied or not, so that the results do not depend on the number of threads
//! and switching one factor off leaves the others' draws unchanged.

use crate::loops::Designs;
use crate::sampled::{NonlinearController, sim_config, split};
use crate::systems::{Scheme, Subject, System, Transfers};
use crate::{Experiment, StudyConfig, StudyError, axis_metrics, lti};
use flexjoint_generated::Drive;
use flexjoint_model::RobotModel;
use flexjoint_runtime::dynamics::{Dynamics, LockedPair, Numeric, drive_of_model};
use flexjoint_runtime::lti::{Output, StateSpace};
use flexjoint_runtime::metrics::StepMetrics;
use flexjoint_runtime::plant::{Disturbance, Model, Plant, State};
use flexjoint_runtime::program::BackendError;
use flexjoint_runtime::sim::{ControlError, Controller, simulate};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution as _, Normal, Uniform};
use rayon::prelude::*;

/// A group of plant parameters perturbed together (each entry with its own draw).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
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

/// One axis of one run of one sample; `metrics` is `None` when the run went unstable or diverged.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustRow {
    pub sample: usize,
    pub experiment: Experiment,
    pub subject: Subject,
    pub moved_axis: usize,
    pub axis: usize,
    pub metrics: Option<StepMetrics>,
}

/// The stationary-axis RMSE (step on axis 1) with one parameter group moved alone.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    pub parameter: Parameter,
    /// Relative deviation of every entry of the group (payload: of its factor).
    pub deviation: f64,
    pub experiment: Experiment,
    pub subject: Subject,
    /// `None` when the run went unstable or diverged.
    pub rmse: Option<f64>,
}

/// Per subject, over the samples: the stationary axis relative to the uncompensated loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SubjectSummary {
    pub experiment: Experiment,
    pub subject: Subject,
    /// Runs that went unstable or diverged, of all samples.
    pub unstable: usize,
    pub runs: usize,
    /// Median and 90th percentile over the stable samples of the stationary-axis RMSE divided
    /// by the same sample's original (LTI) or decentralized (nonlinear) one.
    pub coupling_median: f64,
    pub coupling_p90: f64,
    /// Median moved-axis absolute overshoot over the stable samples.
    pub overshoot_median: f64,
}

/// The thesis's claim (§5.5): the ideal decoupler is very sensitive to model error, the
/// simplified one the best trade-off. Tested on the LTI experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThesisClaim {
    /// Simplified's 90th-percentile coupling is at most ideal's and it is unstable no more often.
    Holds,
    /// Ideal degrades less than simplified on this robot.
    Fails,
    /// Too few stable samples to tell.
    Undecided,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessResult {
    pub config: RobustnessConfig,
    pub rows: Vec<RobustRow>,
    pub perturbed: Vec<Perturbed>,
    pub sweeps: Vec<SweepPoint>,
    pub summary: Vec<SubjectSummary>,
    /// The LTI decoupler (static, SVD, ideal, simplified, inverted) whose 90th-percentile
    /// coupling is lowest.
    pub least_degraded: Option<System>,
    pub claim: ThesisClaim,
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

/// The plant of a sample: the pair `pair` of the (perturbed) model, the other joints locked
/// at `q0` (a 2-axis robot is the pair [0, 1] of itself).
#[derive(Debug, Clone)]
pub struct PairPlant<const N: usize> {
    pub pair: [usize; 2],
    pub q0: [f64; N],
}

impl<const N: usize> PairPlant<N> {
    fn build(&self, model: RobotModel) -> Result<(LockedPair<Numeric, N>, Drive<2>), BackendError> {
        let drive = flexjoint_runtime::pair::pair_drive(&drive_of_model::<N>(&model)?, self.pair);
        let dynamics = LockedPair {
            inner: Numeric::new(model),
            pair: self.pair,
            q0: self.q0,
        };
        Ok((dynamics, drive))
    }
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
    let names: Vec<String> = m.joints.iter().map(|j| j.name.clone()).collect();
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

/// A controller that sees every position measurement with white noise added.
struct Noisy<C> {
    inner: C,
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
}

impl<C: Controller<2>> Controller<2> for Noisy<C> {
    fn control(&mut self, t: f64, x: &State<2>) -> Result<[f64; 2], ControlError> {
        let Some(n) = self.noise else {
            return self.inner.control(t, x);
        };
        let mut y = *x;
        for v in y.q.iter_mut().chain(y.theta.iter_mut()) {
            *v += n.sample(&mut self.rng);
        }
        self.inner.control(t, &y)
    }
}

/// What every run of a sample shares.
struct Context<'a, R> {
    nominal: &'a R,
    designs: &'a Designs,
    cfg: &'a StudyConfig,
    rcfg: &'a RobustnessConfig,
}

/// The LTI runs (unit steps of q on each axis, every system) on the sample's plant at q = 0.
fn lti_runs<D: Dynamics<2>>(
    cx: &Context<'_, impl flexjoint_runtime::ElasticDynamics<2>>,
    dynamics: &D,
    drive: &Drive<2>,
    sample: usize,
    systems: &[System],
    moved_axes: &[usize],
    out: &mut Vec<RobustRow>,
) {
    let ss = StateSpace::of_drive(&dynamics.mass_matrix(&[0.0, 0.0]), drive);
    for &system in systems {
        let d = cx.designs.get(Output::Q, system);
        let looped = ss
            .as_ref()
            .ok()
            .and_then(|ss| lti::sampled_loop(ss, d, Output::Q, cx.cfg.period).ok());
        for &moved in moved_axes {
            let run = looped.as_ref().and_then(|(s, post)| {
                let t_end = cx.cfg.lti_duration_of(Output::Q);
                lti::step_run(s, d, *post, moved, 1.0, t_end, cx.cfg.motor_limits(cx.nominal.drive())).ok()
            });
            for axis in 0..2 {
                let reference = if axis == moved { 1.0 } else { 0.0 };
                out.push(RobustRow {
                    sample,
                    experiment: Experiment::Lti,
                    subject: system.into(),
                    moved_axis: moved + 1,
                    axis: axis + 1,
                    metrics: run
                        .as_ref()
                        .map(|r| axis_metrics(&r.t, &r.y, axis, reference, 1.0, 0.0)),
                });
            }
        }
    }
}

/// The nonlinear runs (unit step on axis 1, the study's window) of every scheme.
fn nonlinear_runs<D: Dynamics<2>, R: flexjoint_runtime::ElasticDynamics<2>>(
    cx: &Context<'_, R>,
    dynamics: &D,
    drive: &Drive<2>,
    sample: usize,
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
    for &scheme in schemes {
        let inner = NonlinearController::new(cx.nominal, scheme, 1, 1.0, cx.designs, &transfers, cfg)?;
        plant.input = inner.input();
        let mut rng = ChaCha8Rng::seed_from_u64(cx.rcfg.seed ^ 0x6e6f_6973_6500_0000);
        rng.set_stream(sample as u64);
        let mut c = Noisy {
            inner,
            rng,
            noise: (cx.rcfg.noise > 0.0)
                .then(|| Normal::new(0.0, cx.rcfg.noise).ok())
                .flatten(),
        };
        let log = simulate(&plant, State::zeros(), &mut c, &sim_config(cfg, cfg.nonlinear_duration)).ok();
        let yt = log.as_ref().map(|l| split(l, Output::Q));
        for axis in 0..2 {
            let reference = if axis == 0 { 1.0 } else { 0.0 };
            out.push(RobustRow {
                sample,
                experiment: Experiment::Nonlinear,
                subject: scheme.into(),
                moved_axis: 1,
                axis: axis + 1,
                metrics: yt
                    .as_ref()
                    .map(|(t, y)| axis_metrics(t, y, axis, reference, 1.0, cfg.nonlinear_step)),
            });
        }
    }
    Ok(())
}

/// Every run of one sample.
fn one_sample<R: flexjoint_runtime::ElasticDynamics<2>, const N: usize>(
    cx: &Context<'_, R>,
    model: &RobotModel,
    plant: &PairPlant<N>,
    sample: usize,
) -> Result<(Vec<RobustRow>, Vec<Perturbed>), RobustnessError> {
    let mut record = Vec::new();
    let mut draws = Draws::new(cx.rcfg.seed, sample, cx.rcfg.distribution);
    let ranges: &[(Parameter, f64)] = if sample == 0 { &[] } else { &cx.rcfg.ranges };
    let m = perturb(model, ranges, cx.rcfg.payload, sample, |_| draws.next(), &mut record);
    let (dynamics, drive) = plant.build(m)?;
    let mut rows = Vec::new();
    lti_runs(cx, &dynamics, &drive, sample, &System::ALL, &[0, 1], &mut rows);
    nonlinear_runs(cx, &dynamics, &drive, sample, &Scheme::THESIS, &mut rows)?;
    Ok((rows, record))
}

/// One sweep point: `parameter` alone at `deviation`.
fn sweep_point<R: flexjoint_runtime::ElasticDynamics<2>, const N: usize>(
    cx: &Context<'_, R>,
    model: &RobotModel,
    plant: &PairPlant<N>,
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
    let (dynamics, drive) = plant.build(m)?;
    let mut rows = Vec::new();
    lti_runs(cx, &dynamics, &drive, 0, &System::ALL, &[0], &mut rows);
    nonlinear_runs(cx, &dynamics, &drive, 0, &Scheme::THESIS, &mut rows)?;
    Ok(rows
        .into_iter()
        .filter(|r| r.axis == 2)
        .map(|r| SweepPoint {
            parameter,
            deviation,
            experiment: r.experiment,
            subject: r.subject,
            rmse: r.metrics.map(|m| m.rmse),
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

/// Runs the robustness study on the pair `plant` of `model`, with the controllers of the
/// nominal `robot` (the study's 2-axis view of it) and its `designs`, on this thread.
pub fn run<R: flexjoint_runtime::ElasticDynamics<2>, const N: usize>(
    robot: &R,
    model: &RobotModel,
    plant: &PairPlant<N>,
    designs: &Designs,
    cfg: &StudyConfig,
    rcfg: &RobustnessConfig,
) -> Result<RobustnessResult, RobustnessError> {
    validate(rcfg)?;
    cfg.validate()?;
    let cx = Context {
        nominal: robot,
        designs,
        cfg,
        rcfg,
    };
    let samples = (0..=rcfg.samples).map(|s| one_sample(&cx, model, plant, s)).collect();
    let sweeps = sweep_points(rcfg)
        .iter()
        .map(|&(p, r, dev)| sweep_point(&cx, model, plant, p, r, dev))
        .collect();
    finish(rcfg, samples, sweeps)
}

/// [`run`] with the samples and sweep points spread over rayon's threads: the same result.
pub fn run_parallel<R: flexjoint_runtime::ElasticDynamics<2> + Sync, const N: usize>(
    robot: &R,
    model: &RobotModel,
    plant: &PairPlant<N>,
    designs: &Designs,
    cfg: &StudyConfig,
    rcfg: &RobustnessConfig,
) -> Result<RobustnessResult, RobustnessError> {
    validate(rcfg)?;
    cfg.validate()?;
    let cx = Context {
        nominal: robot,
        designs,
        cfg,
        rcfg,
    };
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
    let summary = summarize(&rows);
    let (least_degraded, claim) = verdicts(&summary);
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

/// The q-th quantile (0…1) by linear interpolation; NaN for none.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    s[lo] + (s[hi] - s[lo]) * (pos - lo as f64)
}

fn summarize(rows: &[RobustRow]) -> Vec<SubjectSummary> {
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
    let get = |e: Experiment, s: Subject, sample: usize, axis: usize| {
        rows.iter()
            .find(|r| r.experiment == e && r.subject == s && r.sample == sample && r.moved_axis == 1 && r.axis == axis)
            .and_then(|r| r.metrics)
    };
    let samples = rows.iter().map(|r| r.sample).max().map_or(0, |m| m + 1);
    subjects
        .into_iter()
        .map(|(e, s, base)| {
            let mut ratios = Vec::new();
            let mut overshoots = Vec::new();
            let mut unstable = 0;
            for k in 0..samples {
                match (get(e, s, k, 1), get(e, s, k, 2)) {
                    (Some(moved), Some(stationary)) => {
                        overshoots.push(moved.overshoot);
                        if let Some(b) = get(e, base, k, 2) {
                            ratios.push(stationary.rmse / b.rmse);
                        }
                    }
                    _ => unstable += 1,
                }
            }
            SubjectSummary {
                experiment: e,
                subject: s,
                unstable,
                runs: samples,
                coupling_median: quantile(&ratios, 0.5),
                coupling_p90: quantile(&ratios, 0.9),
                overshoot_median: quantile(&overshoots, 0.5),
            }
        })
        .collect()
}

fn verdicts(summary: &[SubjectSummary]) -> (Option<System>, ThesisClaim) {
    let lti = |s: System| {
        summary
            .iter()
            .find(|x| x.experiment == Experiment::Lti && x.subject == Subject::System(s))
    };
    let least = System::ALL
        .iter()
        .filter(|s| **s != System::Original)
        .filter_map(|s| lti(*s).map(|x| (*s, x.coupling_p90)))
        .filter(|(_, p)| p.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(s, _)| s);
    let claim = match (lti(System::Ideal), lti(System::Simplified)) {
        (Some(i), Some(s)) if i.coupling_p90.is_finite() && s.coupling_p90.is_finite() => {
            if s.coupling_p90 <= i.coupling_p90 && s.unstable <= i.unstable {
                ThesisClaim::Holds
            } else {
                ThesisClaim::Fails
            }
        }
        _ => ThesisClaim::Undecided,
    };
    (least, claim)
}
