//! The fixed sets of values of command-line flags, as typed choices (`clap::ValueEnum`),
//! each mapped to the runtime's own enum (the runtime does not depend on clap).

use clap::ValueEnum;
use flexjoint_runtime::control::Law;
use flexjoint_runtime::decouple::{Kind, Variant};
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::plant::Model;

/// A feedback-linearization law (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LawChoice {
    /// (3.8) on the elastic model (2.36): q⁽⁴⁾ = v.
    Elastic,
    /// (3.24) corrected, direct elastic-damped model (2.50): q⁽⁴⁾ = v.
    DirectDamped,
    /// (3.30) corrected, relative elastic-damped model (2.44): q⁽³⁾ = v.
    RelativeDamped,
    /// The industrial model (5.1), smooth part: q⁽³⁾ = v.
    Ejm,
}

impl From<LawChoice> for Law {
    fn from(l: LawChoice) -> Law {
        match l {
            LawChoice::Elastic => Law::Elastic,
            LawChoice::DirectDamped => Law::DirectDamped,
            LawChoice::RelativeDamped => Law::RelativeDamped,
            LawChoice::Ejm => Law::Ejm,
        }
    }
}

/// A plant model (docs/model.md §1–3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlantChoice {
    /// (2.25), rigid joints.
    Rigid,
    /// (2.36), elastic joints.
    Elastic,
    /// (2.44), damping on θ̇ − q̇.
    RelativeDamped,
    /// (2.50), damping on q̇ and θ̇.
    DirectDamped,
    /// (5.1), the complete industrial model with saturated motor friction.
    #[value(alias = "industrial")]
    Ejm,
}

impl From<PlantChoice> for Model {
    fn from(p: PlantChoice) -> Model {
        match p {
            PlantChoice::Rigid => Model::Rigid,
            PlantChoice::Elastic => Model::Elastic,
            PlantChoice::RelativeDamped => Model::RelativeDamped,
            PlantChoice::DirectDamped => Model::DirectDamped,
            PlantChoice::Ejm => Model::Industrial,
        }
    }
}

/// The controller of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerChoice {
    /// Feedback linearization with a pole-placed outer loop.
    Fl,
    /// A joint PD on the motor side.
    Pd,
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

/// Which output of the linearized model (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputChoice {
    /// Link positions q.
    Q,
    /// Link velocities q̇ (s·G_q).
    Qd,
    /// Motor positions θ, link side.
    Theta,
    /// Motor velocities θ̇ (s·G_θ).
    Thetad,
}

impl From<OutputChoice> for Output {
    fn from(o: OutputChoice) -> Output {
        match o {
            OutputChoice::Q => Output::Q,
            OutputChoice::Qd => Output::Qd,
            OutputChoice::Theta => Output::Theta,
            OutputChoice::Thetad => Output::Thetad,
        }
    }
}

/// A decoupler of chapter 4 (docs/decouplers.md), or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DecouplerChoice {
    None,
    /// (4.10)/(4.15) at ω₀ = `STATIC_OMEGA0` (1 rad/s).
    Static,
    /// (4.25)–(4.31) at ω₀ = `SVD_OMEGA0` (10 rad/s).
    Svd,
    /// (4.36).
    Ideal,
    /// (4.41).
    Simplified,
    /// [[−G22/G21, 1], [1, −G11/G12]].
    Simplified2,
    /// [[−G22/G21, −G12/G11], [1, 1]].
    Simplified3,
    /// [[1, 1], [−G21/G22, −G11/G12]].
    Simplified4,
    /// (4.58)–(4.61).
    Inverted,
}

impl DecouplerChoice {
    pub fn kind(self) -> Option<Kind> {
        Some(match self {
            DecouplerChoice::None => return None,
            DecouplerChoice::Static => Kind::Static {
                omega0: flexjoint_runtime::decouple::STATIC_OMEGA0,
            },
            DecouplerChoice::Svd => Kind::Svd {
                omega0: flexjoint_runtime::decouple::SVD_OMEGA0,
            },
            DecouplerChoice::Ideal => Kind::Ideal,
            DecouplerChoice::Simplified => Kind::Simplified(Variant::V1),
            DecouplerChoice::Simplified2 => Kind::Simplified(Variant::V2),
            DecouplerChoice::Simplified3 => Kind::Simplified(Variant::V3),
            DecouplerChoice::Simplified4 => Kind::Simplified(Variant::V4),
            DecouplerChoice::Inverted => Kind::Inverted,
        })
    }

    /// The name it was given on the command line.
    pub fn name(self) -> String {
        self.to_possible_value()
            .map_or_else(String::new, |v| v.get_name().to_string())
    }
}

/// A parameter group of the robustness study (`--vary`, `--range`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ParameterChoice {
    /// Each link's mass (default ±10 %).
    Mass,
    /// Each link's centre of mass, the vector scaled (±10 %).
    Com,
    /// Each link's inertia tensor about its centre of mass, scaled (±10 %).
    Inertia,
    /// Joint stiffness K (±20 %).
    Stiffness,
    /// Dampings D_ml, D_l, d_m, each drawn (±30 %).
    Damping,
    /// Rotor inertia I_m (±10 %).
    RotorInertia,
    /// Motor friction f_max and ω_f, each drawn (±50 %).
    Friction,
    /// The payload at the last link's centre of mass (0…2× --payload).
    Payload,
}

impl From<ParameterChoice> for flexjoint_study::robustness::Parameter {
    fn from(p: ParameterChoice) -> Self {
        use flexjoint_study::robustness::Parameter as P;
        match p {
            ParameterChoice::Mass => P::Mass,
            ParameterChoice::Com => P::Com,
            ParameterChoice::Inertia => P::Inertia,
            ParameterChoice::Stiffness => P::Stiffness,
            ParameterChoice::Damping => P::Damping,
            ParameterChoice::RotorInertia => P::RotorInertia,
            ParameterChoice::Friction => P::Friction,
            ParameterChoice::Payload => P::Payload,
        }
    }
}

/// How the robustness study draws a deviation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum DistributionChoice {
    /// Uniform over ± the range.
    #[default]
    Uniform,
    /// Normal with the uniform's standard deviation (range/√3), truncated at twice the range.
    Normal,
}

impl From<DistributionChoice> for flexjoint_study::robustness::Distribution {
    fn from(d: DistributionChoice) -> Self {
        use flexjoint_study::robustness::Distribution as D;
        match d {
            DistributionChoice::Uniform => D::Uniform,
            DistributionChoice::Normal => D::Normal,
        }
    }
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
