//! flexjoint-study: the decoupling study of the thesis's chapter 5, end to end on a 2-axis robot: decentralized
//! loops tuned on each system's own diagonal, the LTI, LPV and nonlinear experiments, and the
//! tidy records every table and figure is made from.

pub mod error;
pub mod frequency;
pub mod loops;
pub mod lti;
pub mod robustness;
pub mod sampled;
pub mod systems;
pub mod tracking;

pub use error::{RunCause, RunFailure, StudyError};
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::metrics::{StepMetrics, step_metrics};
use flexjoint_runtime::tune::Spec;
pub use systems::{Scheme, Subject, System, Transfers};

/// The specifications each loop is tuned to (thesis section 5.4; the velocity loops' are ours).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Specs {
    /// Joint position q: overshoot ≤ 5 %, 2 % settling ≤ 3 s (Comau's, section 5.4.1).
    pub joint: Spec,
    /// Motor position θ: ≤ 1.5 %, ≤ 0.1 s (section 5.4.2).
    pub motor: Spec,
    /// Link velocity q̇ loops: ≤ 5 %, ≤ 1 s.
    pub link_velocity: Spec,
    /// Motor velocity θ̇ loops, also the inner loop of the motor-position cascade: ≤ 15 %,
    /// ≤ 0.15 s (a velocity loop tolerates more overshoot; it must be fast for the 0.1 s spec).
    pub motor_velocity: Spec,
}

impl Specs {
    pub fn thesis() -> Self {
        let spec = |overshoot_percent, settling_time| Spec {
            overshoot_percent,
            settling_time,
        };
        Specs {
            joint: spec(5.0, 3.0),
            motor: spec(1.5, 0.1),
            link_velocity: spec(5.0, 1.0),
            motor_velocity: spec(15.0, 0.15),
        }
    }
}

/// Whether the actuators saturate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Actuators {
    /// Every motor torque is clamped to the drive's limit (the URDF's effort / k_r, or the
    /// table's `torque_max`), with anti-windup.
    Limited,
    /// No limit: the thesis's idealized setting.
    Ideal,
}

impl Actuators {
    /// The other setting (the study repeats its headline runs in it).
    pub fn other(self) -> Self {
        match self {
            Actuators::Limited => Actuators::Ideal,
            Actuators::Ideal => Actuators::Limited,
        }
    }
}

/// Settings of the whole study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyConfig {
    /// Motor torque limits on (every experiment) or off.
    pub actuators: Actuators,
    /// Control period [s] (1 ms: 1 kHz).
    pub period: f64,
    /// Step sizes (the thesis: 1…5 rad or rad/s).
    pub targets: Vec<f64>,
    /// ω₀ of the static and SVD decouplers [rad/s] (the seed: 1 and 10).
    pub static_omega: f64,
    pub svd_omega: f64,
    pub specs: Specs,
    /// LTI run length per output (q, θ, q̇, θ̇) [s]; the step is at t = 0.
    pub lti_duration: [f64; 4],
    /// LPV experiment: (time, target) of axis 1 and axis 2, and the run length.
    pub lpv_steps: [(f64, f64); 2],
    pub lpv_duration: f64,
    /// Nonlinear experiment: step time on axis 1 and run length.
    pub nonlinear_step: f64,
    pub nonlinear_duration: f64,
    /// Targets [rad] of the nonlinear experiment's step on axis 2 (axis 1 at rest), where
    /// M(q) changes along the run and scheduling the decoupler matters.
    pub axis2_targets: Vec<f64>,
    /// Poles of the feedback-linearization error dynamics (three: the EJM law has relative degree 3).
    pub fl_poles: [f64; 3],
    /// Ramp and sine references run on the LTI and nonlinear models (axis 1 tracks).
    pub tracking: Vec<flexjoint_runtime::trajectory::Profile>,
    /// Their amplitude [rad].
    pub tracking_amplitude: f64,
    /// RK4 substeps per control period for the sampled (LPV, nonlinear) runs.
    pub substeps: usize,
    /// Points kept per trace for the figures.
    pub trace_points: usize,
}

/// The control periods a study accepts [s]: 10 µs (100 kHz) to 0.1 s.
pub const MIN_PERIOD: f64 = 1e-5;
pub const MAX_PERIOD: f64 = 0.1;
/// The most control periods of one run (its samples are kept: 2e6 × a few arrays of two f64).
pub const MAX_RUN_PERIODS: usize = 2_000_000;

impl StudyConfig {
    /// Checks the sizes the settings imply before anything is allocated: the period's range
    /// and every run's number of periods.
    pub fn validate(&self) -> Result<(), StudyError> {
        if !(MIN_PERIOD..=MAX_PERIOD).contains(&self.period) {
            return Err(StudyError::Period { period: self.period });
        }
        let runs = [
            ("LTI q", self.lti_duration[0]),
            ("LTI θ", self.lti_duration[1]),
            ("LTI q̇", self.lti_duration[2]),
            ("LTI θ̇", self.lti_duration[3]),
            ("LPV", self.lpv_duration),
            ("nonlinear", self.nonlinear_duration),
        ];
        for (run, duration) in runs {
            let periods = duration / self.period;
            if !(periods.is_finite() && periods >= 0.0 && periods <= MAX_RUN_PERIODS as f64) {
                return Err(StudyError::RunTooLong {
                    run,
                    duration,
                    period: self.period,
                    periods,
                });
            }
        }
        Ok(())
    }

    /// The thesis's settings (chapter 5).
    pub fn thesis() -> Self {
        StudyConfig {
            actuators: Actuators::Limited,
            period: 1e-3,
            targets: vec![1.0, 2.0, 3.0, 4.0, 5.0],
            static_omega: 1.0,
            svd_omega: 10.0,
            specs: Specs::thesis(),
            lti_duration: [10.0, 1.0, 3.0, 1.0],
            lpv_steps: [(6.0, 1.0), (12.0, 2.0)],
            lpv_duration: 18.0,
            nonlinear_step: 5.0,
            nonlinear_duration: 20.0,
            axis2_targets: vec![0.5, 1.0, 1.5, 2.0, 2.5],
            fl_poles: [-10.0, -10.0, -10.0],
            tracking: vec![
                flexjoint_runtime::trajectory::Profile::Ramp { duration: 2.0 },
                flexjoint_runtime::trajectory::Profile::Sine { period: 4.0 },
            ],
            tracking_amplitude: 1.0,
            substeps: 4,
            trace_points: 1500,
        }
    }

    /// A shortened study (unit steps, shorter runs) for tests and quick looks.
    pub fn quick() -> Self {
        StudyConfig {
            targets: vec![1.0],
            lti_duration: [6.0, 0.6, 2.0, 0.6],
            lpv_steps: [(1.0, 1.0), (5.0, 2.0)],
            lpv_duration: 9.0,
            nonlinear_step: 1.0,
            nonlinear_duration: 6.0,
            axis2_targets: vec![1.5],
            trace_points: 600,
            ..Self::thesis()
        }
    }

    /// The crossover ceiling of every tuned loop: a tenth of the sampling frequency.
    pub fn max_crossover(&self) -> f64 {
        0.1 * 2.0 * std::f64::consts::PI / self.period
    }

    /// The motor torque limits [N m] the runs apply: the drive's, or ∞ for ideal actuators.
    pub fn motor_limits(&self, drive: &flexjoint_runtime::dynamics::Drive<2>) -> [f64; 2] {
        match self.actuators {
            Actuators::Limited => drive.motor_torque_limit,
            Actuators::Ideal => [f64::INFINITY; 2],
        }
    }

    pub fn lti_duration_of(&self, out: Output) -> f64 {
        self.lti_duration[output_index(out)]
    }
}

pub const OUTPUTS: [Output; 4] = [Output::Q, Output::Theta, Output::Qd, Output::Thetad];

fn output_index(out: Output) -> usize {
    match out {
        Output::Q => 0,
        Output::Theta => 1,
        Output::Qd => 2,
        Output::Thetad => 3,
    }
}

/// The name in `metrics.csv`.
pub fn output_name(out: Output) -> &'static str {
    match out {
        Output::Q => "q",
        Output::Theta => "theta",
        Output::Qd => "qd",
        Output::Thetad => "thetad",
    }
}

/// Which experiment a record belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Experiment {
    Lti,
    Lpv,
    Nonlinear,
}

impl Experiment {
    pub fn name(self) -> &'static str {
        match self {
            Experiment::Lti => "lti",
            Experiment::Lpv => "lpv",
            Experiment::Nonlinear => "nonlinear",
        }
    }

    /// The name in prose.
    pub fn title(self) -> &'static str {
        match self {
            Experiment::Lti => "LTI",
            Experiment::Lpv => "LPV",
            Experiment::Nonlinear => "nonlinear",
        }
    }
}

/// One row of `metrics.csv`: one axis of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub experiment: Experiment,
    pub output: Output,
    /// System (LTI, LPV) or controller (nonlinear) name.
    pub system: Subject,
    /// 1-based axis whose reference steps (LPV: the axis this row's window belongs to).
    pub moved_axis: usize,
    pub target: f64,
    /// 1-based axis measured.
    pub axis: usize,
    /// Its reference after the step.
    pub reference: f64,
    pub metrics: StepMetrics,
    /// This axis's motor torque over the same window.
    pub actuation: Actuation,
}

/// What one axis's actuator delivered over a run's window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// max |τ_m| [N m] at the motor shaft.
    pub peak_motor_torque: f64,
    /// The limit applied [N m] (∞: none).
    pub motor_torque_limit: f64,
    /// Fraction of the samples at the limit.
    pub saturated_fraction: f64,
}

/// [`Actuation`] of `axis` from `t0` on, `u` the motor torques per sample.
pub fn actuation(t: &[f64], u: &[[f64; 2]], axis: usize, limit: f64, t0: f64) -> Actuation {
    let window = || t.iter().zip(u).filter(|(ti, _)| **ti >= t0).map(|(_, v)| v[axis].abs());
    let samples = window().count().max(1);
    // Motor torques come back from link-side logs as τ / k_r: an ulp below the clamp counts.
    let at_limit = window()
        .filter(|v| limit.is_finite() && *v >= limit * (1.0 - 1e-12))
        .count();
    Actuation {
        peak_motor_torque: window().fold(0.0, f64::max),
        motor_torque_limit: limit,
        saturated_fraction: at_limit as f64 / samples as f64,
    }
}

/// A response for the figures (decimated).
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub experiment: Experiment,
    pub output: Output,
    pub system: Subject,
    pub moved_axis: usize,
    pub target: f64,
    pub t: Vec<f64>,
    pub y: Vec<[f64; 2]>,
}

/// Metrics of one axis against `reference` from `t0` on. A zero-reference axis uses a band of
/// 2 % of `step` (the other axis's step), as the thesis's tables do for the stationary axis.
pub fn axis_metrics(t: &[f64], y: &[[f64; 2]], axis: usize, reference: f64, step: f64, t0: f64) -> StepMetrics {
    let v: Vec<f64> = y.iter().map(|p| p[axis]).collect();
    let band = if reference == 0.0 { 0.02 * step.abs() } else { 0.02 };
    step_metrics(t, &v, reference, t0, band)
}

/// Keeps about `points` samples (every k-th) of a response.
pub fn decimate(t: &[f64], y: &[[f64; 2]], points: usize) -> (Vec<f64>, Vec<[f64; 2]>) {
    let k = t.len().div_ceil(points.max(2)).max(1);
    let idx: Vec<usize> = (0..t.len())
        .step_by(k)
        .chain(std::iter::once(t.len().saturating_sub(1)))
        .collect();
    let mut idx = idx;
    idx.dedup();
    (
        idx.iter().filter_map(|&i| t.get(i).copied()).collect(),
        idx.iter().filter_map(|&i| y.get(i).copied()).collect(),
    )
}

/// `points` configurations at equal arc length along the path `y` (its ends included).
pub fn along_path(y: &[[f64; 2]], points: usize) -> Vec<[f64; 2]> {
    let mut arc = vec![0.0];
    for w in y.windows(2) {
        let d = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        arc.push(arc.last().copied().unwrap_or(0.0) + d);
    }
    let total = arc.last().copied().unwrap_or(0.0);
    (0..points)
        .filter_map(|k| {
            let s = total * k as f64 / (points.max(2) - 1) as f64;
            let i = arc
                .iter()
                .position(|a| *a >= s - 1e-12)
                .unwrap_or(arc.len().saturating_sub(1));
            y.get(i).copied()
        })
        .collect()
}

/// Everything the study measured.
#[derive(Debug, Clone, Default)]
pub struct StudyResult {
    pub rows: Vec<Row>,
    pub traces: Vec<Trace>,
    pub tuning: Vec<loops::TuningRow>,
    /// (controller, ns per control cycle, measured by replaying its nonlinear run).
    pub costs: Vec<(Scheme, f64)>,
    pub frequency: Option<frequency::FrequencyData>,
    pub lpv_frequency: Option<frequency::LpvFrequency>,
    /// |g_i(q) − g_i(0)| [N m] when the other axis alone moves to `GRAVITY_PROBE` rad: the
    /// coupling through gravity, which the linearized model behind the decouplers leaves out.
    pub gravity_coupling: [f64; 2],
    /// Nonlinear unit-step rows of the linear controllers on the robot without gravity
    /// (only when gravity couples the axes).
    pub without_gravity: Vec<Row>,
    /// The nonlinear axis-2 step repeated on M(q) alone (no velocity or gravity torques).
    pub mass_matrix_only: Vec<Row>,
    /// Runs that diverged or failed (a result, not an abort): what, when and why.
    pub failures: Vec<RunFailure>,
    /// The designs every experiment ran (for the robustness study's nominal controllers).
    pub designs: Option<loops::Designs>,
    /// The unit steps again in the other actuator setting ([`Actuators::other`]): every LTI
    /// output, and the nonlinear step on axis 1 of the thesis's schemes.
    pub other_actuators: Option<OtherActuators>,
    /// The LPV experiment's runs on the LTI model at q₀, decouplers frozen there (fig. 5.33).
    pub lpv_lti_traces: Vec<Trace>,
    /// Ramp and sine tracking runs, and the nonlinear ones' responses.
    pub tracking: Vec<tracking::TrackingRow>,
    pub tracking_traces: Vec<tracking::TrackingTrace>,
}

/// The unit steps in the other actuator setting.
#[derive(Debug, Clone)]
pub struct OtherActuators {
    pub actuators: Actuators,
    pub rows: Vec<Row>,
    pub traces: Vec<Trace>,
}

/// One headline of an experiment: how much the best decoupled system (or controller) cuts the
/// stationary axis's RMSE against the uncompensated loops, for the unit step of axis 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyNumber {
    pub experiment: Experiment,
    /// The uncompensated loops (the original system, or the decentralized controller).
    pub baseline: Subject,
    pub best: Subject,
    /// baseline RMSE / best RMSE: above 1 when the best helps.
    pub cut: f64,
    pub baseline_rmse: f64,
    pub best_rmse: f64,
    /// The best's cost per control cycle [ns] (measured on the nonlinear run).
    pub cost_ns: Option<f64>,
}

/// The displacement [rad] at which `gravity_coupling` is measured.
pub const GRAVITY_PROBE: f64 = 0.5;

/// What scheduling a decoupler buys on the nonlinear step of axis 2 (its largest target),
/// where M(q) changes along the run: the stationary axis 1's RMSE with the decoupler re-designed every cycle
/// (LPV) and frozen at q₀ = 0, on the full model and on M(q) alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scheduling {
    pub system: System,
    pub target: f64,
    pub lpv: f64,
    pub frozen: f64,
    /// The same on M(q) alone (no Coriolis, centrifugal or gravity torques).
    pub lpv_mass_matrix_only: Option<f64>,
    pub frozen_mass_matrix_only: Option<f64>,
}

impl Scheduling {
    /// frozen / LPV: above 1 when scheduling helps.
    pub fn gain(&self) -> f64 {
        self.frozen / self.lpv
    }

    pub fn gain_mass_matrix_only(&self) -> Option<f64> {
        Some(self.frozen_mass_matrix_only? / self.lpv_mass_matrix_only?)
    }
}

impl StudyResult {
    /// The rows of the runs in `setting` (all of them for the study's own setting, the unit
    /// steps of [`StudyResult::other_actuators`] for the other).
    pub fn rows_with(&self, cfg: &StudyConfig, setting: Actuators) -> &[Row] {
        match &self.other_actuators {
            _ if cfg.actuators == setting => &self.rows,
            Some(o) if o.actuators == setting => &o.rows,
            _ => &[],
        }
    }

    /// The traces of the runs in `setting`, likewise.
    pub fn traces_with(&self, cfg: &StudyConfig, setting: Actuators) -> &[Trace] {
        match &self.other_actuators {
            _ if cfg.actuators == setting => &self.traces,
            Some(o) if o.actuators == setting => &o.traces,
            _ => &[],
        }
    }

    /// Per system, the largest |q_LPV(t) − q_LTI(t)| [rad] between the LPV experiment and its
    /// run on the LTI model at q₀ (figure 5.33), over both axes.
    pub fn lpv_vs_lti(&self) -> Vec<(System, f64)> {
        self.lpv_lti_traces
            .iter()
            .filter_map(|lti| {
                let Subject::System(system) = lti.system else {
                    return None;
                };
                let lpv = self
                    .traces
                    .iter()
                    .find(|t| t.experiment == Experiment::Lpv && t.system == lti.system)?;
                let dev = lpv
                    .y
                    .iter()
                    .zip(&lti.y)
                    .flat_map(|(a, b)| [(a[0] - b[0]).abs(), (a[1] - b[1]).abs()])
                    .fold(0.0, f64::max);
                Some((system, dev))
            })
            .collect()
    }

    /// The key numbers of the LTI (output q) and nonlinear experiments, in the study's own
    /// actuator setting.
    pub fn key_numbers(&self, cfg: &StudyConfig) -> Vec<KeyNumber> {
        let t1 = cfg.targets.first().copied().unwrap_or(1.0);
        let mut out = Vec::new();
        let systems = System::ALL.map(Subject::from);
        let schemes = Scheme::THESIS.map(Subject::from);
        let cases: [(Experiment, &[Subject], f64, usize); 2] = [
            (Experiment::Lti, &systems, t1, 2),
            (Experiment::Nonlinear, &schemes, t1, 2),
        ];
        for (experiment, subjects, target, axis) in cases {
            let rmse = |s: Subject| {
                self.find(experiment, Output::Q, s, 1, target, axis)
                    .map(|r| r.metrics.rmse)
            };
            let Some(base) = rmse(subjects[0]) else { continue };
            let best = subjects[1..]
                .iter()
                .filter_map(|s| Some((*s, rmse(*s)?)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((best, best_rmse)) = best {
                let cost_ns = match best {
                    Subject::Scheme(c) => self.costs.iter().find(|(x, _)| *x == c).map(|(_, ns)| *ns),
                    Subject::System(_) => None,
                };
                out.push(KeyNumber {
                    experiment,
                    baseline: subjects[0],
                    best,
                    cut: base / best_rmse,
                    baseline_rmse: base,
                    best_rmse,
                    cost_ns,
                });
            }
        }
        out
    }

    /// [`Scheduling`] for simplified and inverted at the largest axis-2 target that ran.
    pub fn scheduling(&self) -> Vec<Scheduling> {
        let Some(target) = self
            .rows
            .iter()
            .filter(|r| r.experiment == Experiment::Nonlinear && r.moved_axis == 2)
            .map(|r| r.target)
            .max_by(f64::total_cmp)
        else {
            return Vec::new();
        };
        let rmse = |rows: &[Row], s: Scheme| {
            rows.iter()
                .find(|r| {
                    r.experiment == Experiment::Nonlinear
                        && r.system == Subject::Scheme(s)
                        && r.moved_axis == 2
                        && r.target == target
                        && r.axis == 1
                })
                .map(|r| r.metrics.rmse)
        };
        [
            (System::Simplified, Scheme::LpvSimplified, Scheme::FrozenSimplified),
            (System::Inverted, Scheme::LpvInverted, Scheme::FrozenInverted),
        ]
        .into_iter()
        .filter_map(|(system, lpv, frozen)| {
            Some(Scheduling {
                system,
                target,
                lpv: rmse(&self.rows, lpv)?,
                frozen: rmse(&self.rows, frozen)?,
                lpv_mass_matrix_only: rmse(&self.mass_matrix_only, lpv),
                frozen_mass_matrix_only: rmse(&self.mass_matrix_only, frozen),
            })
        })
        .collect()
    }

    /// Keeps a response for the figures, decimated to about `points` samples.
    #[allow(clippy::too_many_arguments)]
    pub fn push_trace(
        &mut self,
        experiment: Experiment,
        output: Output,
        system: Subject,
        moved_axis: usize,
        target: f64,
        t: &[f64],
        y: &[[f64; 2]],
        points: usize,
    ) {
        let (t, y) = decimate(t, y, points);
        self.traces.push(Trace {
            experiment,
            output,
            system,
            moved_axis,
            target,
            t,
            y,
        });
    }

    /// The rows of one experiment, output, system, moved axis, target and axis.
    pub fn find(
        &self,
        experiment: Experiment,
        output: Output,
        system: impl Into<Subject>,
        moved_axis: usize,
        target: f64,
        axis: usize,
    ) -> Option<&Row> {
        find_row(&self.rows, experiment, output, system, moved_axis, target, axis)
    }
}

/// The row of one experiment, output, system, moved axis, target and axis among `rows`.
pub fn find_row(
    rows: &[Row],
    experiment: Experiment,
    output: Output,
    system: impl Into<Subject>,
    moved_axis: usize,
    target: f64,
    axis: usize,
) -> Option<&Row> {
    let system = system.into();
    rows.iter().find(|r| {
        r.experiment == experiment
            && r.output == output
            && r.system == system
            && r.moved_axis == moved_axis
            && r.target == target
            && r.axis == axis
    })
}

/// Progress of a long study: (stage, done, total).
pub type Progress<'a> = &'a mut dyn FnMut(&str, usize, usize);

/// Runs the whole study on a 2-axis robot (compiled, run-time, or a joint pair of a larger
/// one): its dynamics and its closed-form transfer matrices are all it needs.
pub fn run<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    cfg: &StudyConfig,
    progress: Progress<'_>,
) -> Result<StudyResult, StudyError> {
    cfg.validate()?;
    let transfers = Transfers::new(robot)?;
    let mut out = StudyResult::default();
    let g0 = robot.gravity_torque(&[0.0, 0.0]);
    out.gravity_coupling = std::array::from_fn(|i| {
        let mut q = [0.0; 2];
        q[1 - i] = GRAVITY_PROBE;
        (robot.gravity_torque(&q)[i] - g0[i]).abs()
    });
    progress("tuning the loops", 0, 1);
    let designs = loops::design_all(&transfers, cfg)?;
    progress("tuning the loops", 1, 1);
    out.tuning = designs.tuning_rows();
    lti::run(robot, cfg, &designs, &mut out, progress)?;
    out.frequency = Some(frequency::at_rest(&transfers, &designs)?);
    sampled::run_lpv(robot, &transfers, cfg, &designs, &mut out, progress)?;
    // Configurations along the original system's LPV run, for the LPV Bode figures: six
    // points at equal arc length of the path q(t).
    if let Some(tr) = out
        .traces
        .iter()
        .find(|t| t.experiment == Experiment::Lpv && t.system == Subject::System(System::Original))
    {
        let picks = along_path(&tr.y, 6);
        out.lpv_frequency = Some(frequency::along(&transfers, &picks, cfg.static_omega, cfg.svd_omega)?);
    }
    sampled::run_nonlinear(robot, &transfers, cfg, &designs, &mut out, progress)?;
    progress("ramps, sines, limits", 0, 1);
    tracking::run(robot, &transfers, cfg, &designs, &mut out)?;
    // The unit steps in the other actuator setting, so that the report can show both.
    let other = StudyConfig {
        actuators: cfg.actuators.other(),
        targets: cfg.targets.iter().take(1).copied().collect(),
        ..cfg.clone()
    };
    let mut scratch = StudyResult::default();
    let quiet: Progress<'_> = &mut |_, _, _| {};
    lti::run(robot, &other, &designs, &mut scratch, quiet)?;
    sampled::run_nonlinear_steps(robot, &Scheme::THESIS, 1, &transfers, &other, &designs, &mut scratch)?;
    progress("ramps, sines, limits", 1, 1);
    out.other_actuators = Some(OtherActuators {
        actuators: other.actuators,
        rows: scratch.rows,
        traces: scratch.traces,
    });
    out.designs = Some(designs);
    Ok(out)
}
