//! What the study measured, as tidy records: one [`Row`] per axis of every run, the traces
//! the figures draw, and the whole [`StudyResult`]. Every record carries its actuator setting.

use crate::config::{Actuators, LoopSetting};
use crate::systems::{Scheme, Subject, System};
use crate::{RunFailure, frequency, loops, tracking};
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::metrics::{StepMetrics, step_metrics};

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
    pub actuators: Actuators,
    /// The loop the run was in (LTI runs: the thesis's).
    pub loop_setting: LoopSetting,
    /// RMS error of the estimated q [rad] and q̇ [rad/s] of this axis over the run, for the
    /// sampled runs (the controller's estimate against the plant's state).
    pub estimation_rmse: Option<[f64; 2]>,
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
pub fn actuation<const N: usize>(t: &[f64], u: &[[f64; N]], axis: usize, limit: f64, t0: f64) -> Actuation {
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
    pub actuators: Actuators,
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
pub fn axis_metrics<const N: usize>(
    t: &[f64],
    y: &[[f64; N]],
    axis: usize,
    reference: f64,
    step: f64,
    t0: f64,
) -> StepMetrics {
    let v: Vec<f64> = y.iter().map(|p| p[axis]).collect();
    let band = if reference == 0.0 { 0.02 * step.abs() } else { 0.02 };
    step_metrics(t, &v, reference, t0, band)
}

/// Keeps about `points` samples (every k-th) of a response.
pub fn decimate(t: &[f64], y: &[[f64; 2]], points: usize) -> (Vec<f64>, Vec<[f64; 2]>) {
    let k = t.len().div_ceil(points.max(2)).max(1);
    let mut idx: Vec<usize> = (0..t.len())
        .step_by(k)
        .chain(std::iter::once(t.len().saturating_sub(1)))
        .collect();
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

/// The displacement [rad] at which `gravity_coupling` is measured.
pub const GRAVITY_PROBE: f64 = 0.5;

/// Everything the study measured, in every actuator setting it ran.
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
    /// The nonlinear unit step of axis 1 and the axis-2 step repeated on M(q) alone (no
    /// velocity or gravity torques).
    pub mass_matrix_only: Vec<Row>,
    /// The unit step of axis 1 on M(q) alone and without motor friction: what remains is
    /// the sampled, re-designed decoupler itself.
    pub frictionless: Vec<Row>,
    /// The inertial coupling κ(q) = m₁₂ / √(m₁₁ m₂₂) at q₀ and the farthest from it along the
    /// original system's LPV run.
    pub lpv_coupling: Option<(f64, f64)>,
    /// Runs that diverged or failed (a result, not an abort): what, when and why.
    pub failures: Vec<RunFailure>,
    /// The designs every experiment ran (for the robustness study's nominal controllers).
    pub designs: Option<loops::Designs>,
    /// The LPV experiment's runs on the LTI model at q₀, decouplers frozen there (fig. 5.33).
    pub lpv_lti_traces: Vec<Trace>,
    /// Ramp and sine tracking runs, and the nonlinear ones' responses.
    pub tracking: Vec<tracking::TrackingRow>,
    pub tracking_traces: Vec<tracking::TrackingTrace>,
    /// The nonlinear steps (unit step of axis 1, the largest of axis 2) of the loop
    /// comparison's controllers in the industrial loop (docs/loop.md).
    pub industrial: Vec<Row>,
    /// The runs of `industrial` that failed.
    pub industrial_failures: Vec<RunFailure>,
    /// The industrial loop taken apart on the decentralized loops with feedforward: the
    /// tracking error of the 7th-order move with one part of the loop at a time.
    pub loop_parts: Vec<tracking::LoopPart>,
}

/// What scheduling a decoupler buys on the nonlinear step of axis 2 (its largest target),
/// where M(q) changes along the run: the stationary axis 1's RMSE with the decoupler
/// re-designed every cycle (LPV) and frozen at q₀ = 0, on the full model and on M(q) alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scheduling {
    pub actuators: Actuators,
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

/// Selects one run's axis among records: every field of [`Row`]'s key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Key {
    pub actuators: Actuators,
    pub experiment: Experiment,
    pub output: Output,
    pub system: Subject,
    pub moved_axis: usize,
    pub target: f64,
    pub axis: usize,
}

impl Key {
    pub fn matches(&self, r: &Row) -> bool {
        r.actuators == self.actuators
            && r.experiment == self.experiment
            && r.output == self.output
            && r.system == self.system
            && r.moved_axis == self.moved_axis
            && r.target == self.target
            && r.axis == self.axis
    }
}

/// The row of `key` among `rows`.
pub fn find_row(rows: &[Row], key: Key) -> Option<&Row> {
    rows.iter().find(|r| key.matches(r))
}

impl StudyResult {
    /// The row of one setting, experiment, output, system, moved axis, target and axis.
    #[allow(clippy::too_many_arguments)]
    pub fn find(
        &self,
        actuators: Actuators,
        experiment: Experiment,
        output: Output,
        system: impl Into<Subject>,
        moved_axis: usize,
        target: f64,
        axis: usize,
    ) -> Option<&Row> {
        find_row(
            &self.rows,
            Key {
                actuators,
                experiment,
                output,
                system: system.into(),
                moved_axis,
                target,
                axis,
            },
        )
    }

    /// The settings that ran, in order.
    pub fn settings(&self) -> Vec<Actuators> {
        Actuators::ALL
            .into_iter()
            .filter(|a| self.rows.iter().any(|r| r.actuators == *a))
            .collect()
    }

    /// Per system, the largest |q_LPV(t) − q_LTI(t)| [rad] between the LPV experiment and its
    /// run on the LTI model at q₀ (figure 5.33), over both axes, in `setting`.
    pub fn lpv_vs_lti(&self, setting: Actuators) -> Vec<(System, f64)> {
        self.lpv_lti_traces
            .iter()
            .filter(|t| t.actuators == setting)
            .filter_map(|lti| {
                let Subject::System(system) = lti.system else {
                    return None;
                };
                let lpv = self
                    .traces
                    .iter()
                    .find(|t| t.actuators == setting && t.experiment == Experiment::Lpv && t.system == lti.system)?;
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

    /// [`Scheduling`] for simplified and inverted at the largest axis-2 target that ran.
    pub fn scheduling(&self, setting: Actuators) -> Vec<Scheduling> {
        let Some(target) = self
            .rows
            .iter()
            .filter(|r| r.actuators == setting && r.experiment == Experiment::Nonlinear && r.moved_axis == 2)
            .map(|r| r.target)
            .max_by(f64::total_cmp)
        else {
            return Vec::new();
        };
        let rmse = |rows: &[Row], s: Scheme| {
            rows.iter()
                .find(|r| {
                    r.actuators == setting
                        && r.experiment == Experiment::Nonlinear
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
                actuators: setting,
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
        actuators: Actuators,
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
            actuators,
            experiment,
            output,
            system,
            moved_axis,
            target,
            t,
            y,
        });
    }
}
