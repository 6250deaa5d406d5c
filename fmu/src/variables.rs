//! The FMU's variables: one list, from the description and the plant model, that both the
//! model description (`modelDescription.xml`) and the library read, so a value reference
//! means the same variable on both sides.

use flexjoint_model::RobotModel;
use flexjoint_runtime::plant::Model;

/// A table field exposed as a tunable parameter, in the table's own units (docs/fmu.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    Stiffness,
    RotorInertia,
    TransmissionDamping,
    LinkDamping,
    MotorDamping,
    FrictionMax,
    FrictionSpeed,
}

impl Field {
    /// The name in `transmissions.toml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Field::Stiffness => "stiffness",
            Field::RotorInertia => "rotor_inertia",
            Field::TransmissionDamping => "transmission_damping",
            Field::LinkDamping => "link_damping",
            Field::MotorDamping => "motor_damping",
            Field::FrictionMax => "friction_max",
            Field::FrictionSpeed => "friction_speed",
        }
    }

    /// The fields a plant model's equations use (docs/model.md): the others are not exposed.
    pub fn of_plant(plant: Model) -> &'static [Field] {
        use Field::*;
        match plant {
            Model::Rigid => &[],
            Model::Elastic => &[Stiffness, RotorInertia],
            Model::RelativeDamped => &[Stiffness, RotorInertia, TransmissionDamping],
            Model::DirectDamped => &[Stiffness, RotorInertia, LinkDamping, MotorDamping],
            Model::Industrial => &[
                Stiffness,
                RotorInertia,
                TransmissionDamping,
                LinkDamping,
                MotorDamping,
                FrictionMax,
                FrictionSpeed,
            ],
        }
    }

    /// The value in a transmission.
    pub fn get(self, t: &flexjoint_model::Transmission) -> f64 {
        *self.slot(&mut t.clone())
    }

    /// Where the value sits in a transmission.
    pub fn slot(self, t: &mut flexjoint_model::Transmission) -> &mut f64 {
        match self {
            Field::Stiffness => &mut t.stiffness,
            Field::RotorInertia => &mut t.rotor_inertia,
            Field::TransmissionDamping => &mut t.transmission_damping,
            Field::LinkDamping => &mut t.link_damping,
            Field::MotorDamping => &mut t.motor_damping,
            Field::FrictionMax => &mut t.friction_max,
            Field::FrictionSpeed => &mut t.friction_speed,
        }
    }

    fn unit(self, revolute: bool) -> &'static str {
        match (self, revolute) {
            (Field::Stiffness, true) => "N.m/rad",
            (Field::Stiffness, false) => "N/m",
            (Field::TransmissionDamping | Field::LinkDamping, true) => "N.m.s/rad",
            (Field::TransmissionDamping | Field::LinkDamping, false) => "N.s/m",
            // At the motor shaft, which turns whatever the joint.
            (Field::MotorDamping, _) => "N.m.s/rad",
            (Field::RotorInertia, _) => "kg.m2",
            (Field::FrictionMax, _) => "N.m",
            (Field::FrictionSpeed, _) => "rad/s",
        }
    }

    fn meaning(self) -> &'static str {
        match self {
            Field::Stiffness => "joint stiffness K, link side",
            Field::RotorInertia => "rotor inertia I_m at the motor shaft",
            Field::TransmissionDamping => "transmission damping D_ml on the deflection rate",
            Field::LinkDamping => "link damping D_l on the link velocity",
            Field::MotorDamping => "motor damping d_m at the motor shaft",
            Field::FrictionMax => "saturated motor friction f_max at the motor shaft (5.2)",
            Field::FrictionSpeed => "friction saturation speed w_f at the motor shaft (5.2)",
        }
    }
}

/// The per-joint signals, in the order of `flexjoint simulate`'s CSV columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    Q,
    Qd,
    Theta,
    Thetad,
}

impl Signal {
    pub const ALL: [Signal; 4] = [Signal::Q, Signal::Qd, Signal::Theta, Signal::Thetad];

    /// The column name's stem in the CSV (`q`, `qd`, `theta`, `thetad`).
    pub fn as_str(self) -> &'static str {
        match self {
            Signal::Q => "q",
            Signal::Qd => "qd",
            Signal::Theta => "theta",
            Signal::Thetad => "thetad",
        }
    }

    /// Where the signal sits in the state vector [q, q̇, θ, θ̇] of n joints.
    pub fn offset(self, n: usize, joint: usize) -> usize {
        Signal::ALL.iter().position(|s| *s == self).unwrap_or(0) * n + joint
    }

    fn unit(self, revolute: bool) -> &'static str {
        match (self, revolute) {
            (Signal::Q | Signal::Theta, true) => "rad",
            (Signal::Q | Signal::Theta, false) => "m",
            (Signal::Qd | Signal::Thetad, true) => "rad/s",
            (Signal::Qd | Signal::Thetad, false) => "m/s",
        }
    }

    fn meaning(self) -> &'static str {
        match self {
            Signal::Q => "link position q",
            Signal::Qd => "link velocity dq/dt",
            Signal::Theta => "motor position theta, link side",
            Signal::Thetad => "motor velocity dtheta/dt, link side",
        }
    }
}

/// What a variable is to the importer and to the library.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The link-side torque (force) τ of a joint, held over a communication step.
    Torque,
    /// A state signal, an output.
    Output(Signal),
    /// The signal's value at the start time (a fixed parameter).
    Start(Signal),
    /// A table field (a tunable parameter).
    Parameter(Field),
    /// The largest RK4 step inside `fmi2DoStep` [s] (a fixed parameter).
    StepSize,
}

/// One scalar variable of the FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The value reference: the variable's index in the list.
    pub vr: u32,
    pub name: String,
    pub role: Role,
    /// The joint (0-based), `None` for a scalar.
    pub joint: Option<usize>,
    pub unit: &'static str,
    pub description: String,
    /// The start value (inputs, parameters); outputs start from the start parameters.
    pub start: f64,
}

impl Variable {
    /// FMI's causality.
    pub fn causality(&self) -> &'static str {
        match self.role {
            Role::Torque => "input",
            Role::Output(_) => "output",
            Role::Start(_) | Role::Parameter(_) | Role::StepSize => "parameter",
        }
    }

    /// FMI's variability.
    pub fn variability(&self) -> &'static str {
        match self.role {
            Role::Torque | Role::Output(_) => "continuous",
            Role::Start(_) | Role::StepSize => "fixed",
            Role::Parameter(_) => "tunable",
        }
    }
}

/// Every variable of the FMU of `model` with `plant`, value references 0, 1, …: the inputs
/// `tau1…`, the outputs `q1…, qd1…, theta1…, thetad1…` (the CSV's names and units), the
/// start values `q1_start…` (rigid: q and q̇ only, θ ≡ q), the plant's table fields
/// `stiffness1…` with the table's values, and `step_size`.
pub fn variables(model: &RobotModel, plant: Model, step_size: f64) -> Vec<Variable> {
    let driven: Vec<&flexjoint_model::Joint> = model.driven_joints().collect();
    let revolute: Vec<bool> = driven.iter().map(|j| j.kind.is_revolute()).collect();
    let joint_name = |i: usize| driven[i].name.as_str();
    let mut out = Vec::new();
    let mut push = |name: String, role, joint, unit, description: String, start| {
        let vr = out.len() as u32;
        out.push(Variable {
            vr,
            name,
            role,
            joint,
            unit,
            description,
            start,
        });
    };
    for (i, &rev) in revolute.iter().enumerate() {
        let unit = if rev { "N.m" } else { "N" };
        let what = format!("link-side torque tau of joint '{}'", joint_name(i));
        push(format!("tau{}", i + 1), Role::Torque, Some(i), unit, what, 0.0);
    }
    for s in Signal::ALL {
        for (i, &rev) in revolute.iter().enumerate() {
            let what = format!("{} of joint '{}'", s.meaning(), joint_name(i));
            let name = format!("{}{}", s.as_str(), i + 1);
            push(name, Role::Output(s), Some(i), s.unit(rev), what, 0.0);
        }
    }
    let starts: &[Signal] = match plant {
        Model::Rigid => &[Signal::Q, Signal::Qd],
        _ => &Signal::ALL,
    };
    for &s in starts {
        for (i, &rev) in revolute.iter().enumerate() {
            let what = format!("{} of joint '{}' at the start time", s.meaning(), joint_name(i));
            let name = format!("{}{}_start", s.as_str(), i + 1);
            push(name, Role::Start(s), Some(i), s.unit(rev), what, 0.0);
        }
    }
    if let Some(ts) = &model.transmissions {
        for &f in Field::of_plant(plant) {
            for (i, t) in ts.iter().enumerate() {
                let what = format!("{} of joint '{}'", f.meaning(), joint_name(i));
                let name = format!("{}{}", f.as_str(), i + 1);
                push(name, Role::Parameter(f), Some(i), f.unit(revolute[i]), what, f.get(t));
            }
        }
    }
    let what =
        "largest RK4 step inside fmi2DoStep; each communication step is split into equal steps no longer".to_string();
    push("step_size".into(), Role::StepSize, None, "s", what, step_size);
    out
}
