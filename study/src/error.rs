//! Why the study stopped, and the runs that failed inside it (results, not errors).

use crate::systems::{Subject, System};
use crate::{Experiment, output_name};
use flexjoint_runtime::decouple::{DesignError, Kind};
use flexjoint_runtime::lti::{LtiError, Output};
use flexjoint_runtime::metrics::GridError;
use flexjoint_runtime::outer::PoleError;
use flexjoint_runtime::sim::SimError;
use flexjoint_runtime::tune::TuningError;

/// What stops the study: a design it cannot make at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    #[error("the robot has no closed-form transfer matrix for its pair of joints")]
    NoTransferMatrix,
    #[error("the model linearized at q = 0: {0}")]
    Linearization(#[from] LtiError),
    #[error("{} decoupler on G_{} at q = 0: {source}", system.title(), output_name(*output))]
    Decoupler {
        system: System,
        output: Output,
        source: DesignError,
    },
    #[error("tuning axis {axis} of the {} system on {}: {source}", system.title(), output_name(*output))]
    Tuning {
        system: System,
        output: Output,
        axis: usize,
        source: TuningError,
    },
    #[error("tuning axis {axis} of the {} system on {}: no stable design on the frequency grid", system.title(), output_name(*output))]
    NoStableDesign {
        system: System,
        output: Output,
        axis: usize,
    },
    #[error("tuning axis {axis} of the {} system on {}: the loop's plant is unstable here (pole at {pole:.4} rad/s: gravity stiffness with a negative eigenvalue, a link above its joint; for the original system, the other axis open falls) and the thesis's tuning needs a stable one — study the robot without --pair (every axis, gravity compensated)", system.title(), output_name(*output))]
    OpenLoopUnstable {
        system: System,
        output: Output,
        axis: usize,
        /// The right-half-plane pole of the loop's plant with the largest real part.
        pole: f64,
    },
    #[error("tuning axis {axis} of the arm on the axis alone: no stable design on the frequency grid")]
    NoStableAxisDesign { axis: usize },
    #[error("the feedback-linearization controller: {0}")]
    Poles(#[from] PoleError),
    #[error(transparent)]
    Grid(#[from] GridError),
    #[error("the control period {period} s is outside [{min}, {max}] s", min = crate::MIN_PERIOD, max = crate::MAX_PERIOD)]
    Period { period: f64 },
    #[error("the {run} run of {duration} s at a {period} s period is {periods:.0} periods; at most {max} (a longer period or a shorter run)", max = crate::MAX_RUN_PERIODS)]
    RunTooLong {
        run: &'static str,
        duration: f64,
        period: f64,
        periods: f64,
    },
    #[error("the study was given no actuator setting (ideal, limited or both)")]
    NoActuatorSetting,
    #[error("the study was given no loop setting (thesis, industrial or both)")]
    NoLoopSetting,
    #[error(transparent)]
    Loop(#[from] flexjoint_runtime::cabinet::LoopError),
}

/// A run of the study that failed: listed under the findings, its cells `n/a`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}, {} {}, {} {}, {}: {cause}", actuators.title(), experiment.title(), output_name(*output), subject.title(), match subject { Subject::System(_) => "system", Subject::Scheme(_) => "controller" }, step(*experiment, *moved_axis, *target))]
pub struct RunFailure {
    pub actuators: crate::Actuators,
    pub experiment: Experiment,
    pub output: Output,
    pub subject: Subject,
    /// The stepped axis (1-based), 0 when every axis is (the LPV experiment, the n-axis
    /// study's coordinated move).
    pub moved_axis: usize,
    pub target: f64,
    pub cause: RunCause,
}

fn step(experiment: Experiment, moved_axis: usize, target: f64) -> String {
    match (moved_axis, experiment) {
        (0, Experiment::Lpv) => "the two-step reference".to_string(),
        (0, _) => format!("step {target} on every axis at once"),
        (a, _) => format!("step {target} on axis {a}"),
    }
}

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunCause {
    #[error(transparent)]
    Simulation(#[from] SimError),
    /// An output of the exactly discretized LTI loop left ±1e6.
    #[error("diverged at t = {time:.3} s (y = {y:?})")]
    Diverged { time: f64, y: Vec<f64> },
    /// The LPV decoupler the run re-designs every cycle is not realizable somewhere in the
    /// workspace (a right-half-plane zero of G where gravity destabilizes a link): not run.
    #[error("not run: the LPV {kind:?} decoupler is not realizable at q = {q:?}: {source}")]
    NotRealizable {
        kind: Kind,
        q: [f64; 2],
        source: DesignError,
    },
}
