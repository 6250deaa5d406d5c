//! What stops a closed-loop run: the controller's, the plant's and the integrator's
//! failures, located in time.

use crate::decouple::DesignError;
use crate::plant::{PlantError, State};
use flexjoint_generated::LawError;

/// The most control periods one run may take (t_end / period): 1e8, a day at 1 kHz.
pub const MAX_STEPS: f64 = 1e8;

/// Why a controller could not give its output at a sample.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error(transparent)]
    Law(#[from] LawError),
    /// An LPV decoupler's per-cycle redesign failed at this configuration.
    #[error("LPV redesign at q = {q:?}: {source}")]
    Redesign { q: Vec<f64>, source: DesignError },
    /// An n-axis LPV decoupler could not linearize the arm at this configuration.
    #[error("LPV linearization at q = {q:?}: {source}")]
    Linearization { q: Vec<f64>, source: crate::lti::LtiError },
}

/// What stopped a run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Failure {
    #[error("invalid timing: period {period} s, t_end {t_end} s")]
    InvalidTiming { period: f64, t_end: f64 },
    #[error("t_end {t_end} s at a period of {period} s is {steps:e} control periods; at most {MAX_STEPS:e} per run")]
    TooManyPeriods { t_end: f64, period: f64, steps: f64 },
    #[error("{name} is not finite ({value})")]
    NonFiniteState { name: String, value: f64 },
    #[error("the state left the bound {bound} (diverging)")]
    Diverging { bound: f64 },
    #[error("the controller's output u[{}] is not finite ({value})", index + 1)]
    NonFiniteControl { index: usize, value: f64 },
    #[error(transparent)]
    Control(#[from] ControlError),
    #[error("{source} (inside the period from this sample: q = {q:?}, largest state entry {max_abs:.3e})")]
    Plant {
        source: PlantError,
        q: Vec<f64>,
        max_abs: f64,
    },
    #[error("more than {max_steps} steps: the system is too stiff or diverging")]
    TooManySteps { max_steps: usize },
    #[error("the state became non-finite")]
    NonFiniteStep,
    #[error("step size underflow ({step:e} s)")]
    StepUnderflow { step: f64 },
}

impl Failure {
    /// The plant's right-hand side failed inside the period starting at sample state `x`.
    pub fn plant<const N: usize>(source: PlantError, x: &State<N>) -> Self {
        Failure::Plant {
            source,
            q: x.q.to_vec(),
            max_abs: x.max_abs(),
        }
    }
}

/// A failed run, located in time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("t = {time:.6} s: {failure}")]
pub struct SimError {
    pub time: f64,
    pub failure: Failure,
}
