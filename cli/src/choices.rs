//! The command line's own choices (`clap::ValueEnum`). The library's closed lists — plants
//! (`plant::Model`), laws (`control::Law`), outputs (`lti::Output`), decouplers
//! (`decouple::Kind`), robustness parameters and distributions — are offered as they are,
//! through the runtime's and the study's `clap` feature; only what exists on the command
//! line alone is here.

use clap::ValueEnum;

/// The controller of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerChoice {
    /// Feedback linearization with a pole-placed outer loop.
    Fl,
    /// A joint PD on the motor side.
    Pd,
    /// No feedback: the constant torques of --torque (the plant's input, link side).
    OpenLoop,
}

/// The reference of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReferenceChoice {
    /// A step at t = 0.
    Step,
    /// A 7th-order point-to-point move over --duration.
    Poly,
    /// A sine of period --duration.
    Sine,
}

/// The integrator of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntegratorChoice {
    /// Fixed-step RK4, 4 steps per control period.
    Rk4,
    /// Adaptive Dormand–Prince 5(4) between samples.
    Dopri45,
}

/// Which actuator settings the study runs (`--actuators`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum ActuatorChoice {
    /// No torque limits: the thesis's setting (what its tables are compared with).
    Ideal,
    /// Every motor torque clamped to its limit (the URDF's effort / k_r, or the table's torque_max).
    Limited,
    /// Both, every experiment in each (one metrics.csv with an `actuators` column).
    #[default]
    Both,
}

/// Which loops the study's loop comparison runs in (`--loop`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum LoopChoice {
    /// Exact link states, no delay, instant torque: the thesis's loop.
    Thesis,
    /// Motor encoders and an observer, one period of delay, the current loop, encoder noise.
    Industrial,
    /// Both (one metrics.csv with a `loop` column).
    #[default]
    Both,
}

impl LoopChoice {
    pub fn settings(self) -> Vec<flexjoint_study::LoopSetting> {
        use flexjoint_study::LoopSetting;
        match self {
            LoopChoice::Thesis => vec![LoopSetting::Thesis],
            LoopChoice::Industrial => vec![LoopSetting::Industrial],
            LoopChoice::Both => LoopSetting::ALL.to_vec(),
        }
    }
}

impl ActuatorChoice {
    pub fn settings(self) -> Vec<flexjoint_study::Actuators> {
        use flexjoint_study::Actuators;
        match self {
            ActuatorChoice::Ideal => vec![Actuators::Ideal],
            ActuatorChoice::Limited => vec![Actuators::Limited],
            ActuatorChoice::Both => Actuators::ALL.to_vec(),
        }
    }
}
