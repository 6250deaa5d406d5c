//! One FMU instance in safe Rust: the description read from `resources/`, the plant on the
//! run-time backend, the variables' values, the FMI state machine and `doStep`'s
//! integration. `ffi.rs` only converts between C and this.

use crate::description::{CONFIG_FILE, Config, MAX_CONFIG_BYTES};
use crate::variables::{Role, Variable, variables};
use flexjoint_generated::Drive;
use flexjoint_model::table::Rule;
use flexjoint_model::{RobotModel, Transmission};
use flexjoint_runtime::integrate::rk4_step;
use flexjoint_runtime::plant::{Model, Plant, PlantError, State};
use flexjoint_runtime::program::{BackendError, Interpreted, MAX_RUNTIME_JOINTS, drive_of_model};
use std::path::{Path, PathBuf};

/// Why a call failed: the message the logger receives with `fmi2Error`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FmuError {
    #[error("{0}")]
    Resources(String),
    #[error(
        "the GUID {given} is not this FMU's ({expected}): the model description and the library's resources disagree"
    )]
    Guid { given: String, expected: String },
    #[error("value reference {0} is not a variable of this FMU")]
    UnknownReference(u32),
    #[error("{name} = {value}: {reason}")]
    BadValue { name: String, value: f64, reason: String },
    #[error("{name} is {what}; it cannot be set {when}")]
    NotSettable {
        name: String,
        what: &'static str,
        when: &'static str,
    },
    #[error("{call} is not allowed {state}")]
    WrongState { call: &'static str, state: &'static str },
    #[error("doStep at t = {given} s, but the FMU is at t = {at} s")]
    WrongTime { given: f64, at: f64 },
    #[error("doStep with communication step {0} s: must be positive and finite")]
    BadStep(f64),
    #[error("t = {t} s: {what}; the FMU is in the error state (fmi2Reset or a saved FMU state restarts it)")]
    Diverged { t: f64, what: StepError },
    #[error("{0}")]
    Backend(#[from] BackendError),
    #[error("{joints} joints; the FMU runs 1 to {MAX_RUNTIME_JOINTS}")]
    TooManyJoints { joints: usize },
    #[error("not supported: {0}")]
    Unsupported(&'static str),
    #[error("this FMU state belongs to another FMU or is corrupt ({0})")]
    BadState(&'static str),
}

/// Why an integration step failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error(transparent)]
    Plant(#[from] PlantError),
    #[error("{name} = {value} (the state is no longer finite: a shorter step_size may help)")]
    NonFinite { name: String, value: f64 },
}

/// The FMI 2.0 states an instance passes through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    Stepping,
    Terminated,
    Error,
}

impl Phase {
    fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "before fmi2EnterInitializationMode",
            Phase::Initialization => "in initialization mode",
            Phase::Stepping => "while stepping",
            Phase::Terminated => "after fmi2Terminate",
            Phase::Error => "in the error state",
        }
    }
}

/// One plant of a fixed joint count, behind the instance's run-time size.
trait Arm {
    /// Advances x = [q, q̇, θ, θ̇] by `substeps` RK4 steps of `h` with the torques held.
    fn advance(&self, x: &mut [f64], tau: &[f64], h: f64, substeps: usize) -> Result<(), StepError>;
    fn set_drive(&mut self, model: &RobotModel) -> Result<(), BackendError>;
}

struct ArmOf<const N: usize> {
    plant: Plant<Interpreted<N>, N>,
}

impl<const N: usize> Arm for ArmOf<N> {
    fn advance(&self, x: &mut [f64], tau: &[f64], h: f64, substeps: usize) -> Result<(), StepError> {
        let part = |k: usize| -> [f64; N] { std::array::from_fn(|i| x[k * N + i]) };
        let mut s = State {
            q: part(0),
            qd: part(1),
            theta: part(2),
            thetad: part(3),
        };
        let u: [f64; N] = std::array::from_fn(|i| tau[i]);
        let mut f = |y: &State<N>| self.plant.derivative(y, &u);
        for _ in 0..substeps {
            s = rk4_step(&mut f, &s, h)?;
            if let Some((name, value)) = s.first_non_finite() {
                return Err(StepError::NonFinite { name, value });
            }
        }
        for (k, p) in [s.q, s.qd, s.theta, s.thetad].iter().enumerate() {
            x[k * N..(k + 1) * N].copy_from_slice(p);
        }
        Ok(())
    }

    fn set_drive(&mut self, model: &RobotModel) -> Result<(), BackendError> {
        self.plant.drive = drive_of_model::<N>(model)?;
        Ok(())
    }
}

fn arm_of<const N: usize>(model: &RobotModel, plant: Model) -> Result<Box<dyn Arm>, BackendError> {
    let dynamics = Interpreted::<N>::new(model)?;
    let drive = match plant {
        // The rigid equations read no drive constant.
        Model::Rigid => Drive {
            gear_ratio: [1.0; N],
            rotor_inertia: [1.0; N],
            stiffness: [1.0; N],
            transmission_damping: [0.0; N],
            link_damping: [0.0; N],
            motor_damping: [0.0; N],
            torque_constant: [1.0; N],
            friction_max: [0.0; N],
            friction_speed: [1.0; N],
            motor_torque_limit: [f64::INFINITY; N],
            current_bandwidth: [f64::INFINITY; N],
            encoder_counts: [flexjoint_model::table::DEFAULT_ENCODER_COUNTS; N],
        },
        _ => drive_of_model::<N>(model)?,
    };
    Ok(Box::new(ArmOf {
        plant: Plant::new(dynamics, drive, plant),
    }))
}

/// A saved FMU state (`fmi2GetFMUstate`): everything `doStep` depends on.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    guid: String,
    phase: Phase,
    time: f64,
    x: Vec<f64>,
    values: Vec<f64>,
}

/// One instance of the FMU.
pub struct Instance {
    pub name: String,
    guid: String,
    model: RobotModel,
    plant: Model,
    vars: Vec<Variable>,
    /// By value reference: inputs and parameters as set, outputs as last computed.
    values: Vec<f64>,
    arm: Box<dyn Arm>,
    /// [q, q̇, θ, θ̇].
    x: Vec<f64>,
    time: f64,
    start_time: f64,
    pub phase: Phase,
}

/// The folder of an `fmuResourceLocation` URI (`file:///…`, `file://localhost/…`, `file:/…`).
pub fn resource_folder(uri: &str) -> Result<PathBuf, FmuError> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| uri.strip_prefix("file:/").map(|r| format!("/{r}")))
        .ok_or_else(|| FmuError::Resources(format!("resource location '{uri}': not a file: URI")))?;
    // Percent-decoding, on bytes (a path need not be UTF-8 once decoded).
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(b) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    use std::os::unix::ffi::OsStringExt;
    Ok(PathBuf::from(std::ffi::OsString::from_vec(out)))
}

impl Instance {
    /// Reads the description and settings in `resources` and builds the plant.
    pub fn new(name: &str, guid: &str, resources: &Path) -> Result<Instance, FmuError> {
        let config_path = resources.join(CONFIG_FILE);
        let bytes = flexjoint_model::model::read_bounded(&config_path, MAX_CONFIG_BYTES)
            .map_err(|e| FmuError::Resources(e.to_string()))?;
        let text = String::from_utf8(bytes)
            .map_err(|_| FmuError::Resources(format!("{}: not UTF-8 text", config_path.display())))?;
        let (config, plant) =
            Config::parse(&config_path.display().to_string(), &text).map_err(|e| FmuError::Resources(e.to_string()))?;
        if guid != config.guid {
            return Err(FmuError::Guid {
                given: guid.into(),
                expected: config.guid,
            });
        }
        // The loader's own `file:line: item: what` errors.
        let mut model = RobotModel::load_dir(resources).map_err(|e| FmuError::Resources(e.to_string()))?;
        model.name = config.robot.clone();
        if plant != Model::Rigid && model.transmissions.is_none() {
            return Err(FmuError::Resources(format!(
                "{}: the {} plant needs transmissions.toml",
                resources.display(),
                plant.as_str()
            )));
        }
        macro_rules! sizes {
            ($($n:literal)*) => {
                match model.dof() {
                    $($n => arm_of::<$n>(&model, plant)?,)*
                    joints => return Err(FmuError::TooManyJoints { joints }),
                }
            };
        }
        let arm = sizes!(1 2 3 4 5 6 7 8 9 10 11 12);
        let vars = variables(&model, plant, config.step_size);
        let values = vars.iter().map(|v| v.start).collect();
        let x = vec![0.0; 4 * model.dof()];
        Ok(Instance {
            name: name.into(),
            guid: config.guid,
            model,
            plant,
            vars,
            values,
            arm,
            x,
            time: 0.0,
            start_time: 0.0,
            phase: Phase::Instantiated,
        })
    }

    fn n(&self) -> usize {
        self.model.dof()
    }

    fn variable(&self, vr: u32) -> Result<&Variable, FmuError> {
        self.vars.get(vr as usize).ok_or(FmuError::UnknownReference(vr))
    }

    fn require(&self, call: &'static str, allowed: &[Phase]) -> Result<(), FmuError> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(FmuError::WrongState {
                call,
                state: self.phase.name(),
            })
        }
    }

    pub fn setup_experiment(&mut self, start_time: f64) -> Result<(), FmuError> {
        self.require("fmi2SetupExperiment", &[Phase::Instantiated])?;
        if !start_time.is_finite() {
            return Err(FmuError::BadValue {
                name: "startTime".into(),
                value: start_time,
                reason: "must be finite".into(),
            });
        }
        self.start_time = start_time;
        Ok(())
    }

    pub fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.require("fmi2EnterInitializationMode", &[Phase::Instantiated])?;
        self.phase = Phase::Initialization;
        self.load_start();
        Ok(())
    }

    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.require("fmi2ExitInitializationMode", &[Phase::Initialization])?;
        self.load_start();
        self.phase = Phase::Stepping;
        Ok(())
    }

    /// The state from the start parameters (rigid: θ = q, θ̇ = q̇).
    fn load_start(&mut self) {
        let n = self.n();
        for v in &self.vars {
            if let (Role::Start(s), Some(i)) = (v.role, v.joint) {
                self.x[s.offset(n, i)] = self.values[v.vr as usize];
            }
        }
        if self.plant == Model::Rigid {
            self.x.copy_within(0..2 * n, 2 * n);
        }
        self.time = self.start_time;
    }

    pub fn terminate(&mut self) -> Result<(), FmuError> {
        self.require("fmi2Terminate", &[Phase::Stepping, Phase::Error])?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// Back to the state after instantiation, with the start values of the description.
    pub fn reset(&mut self) -> Result<(), FmuError> {
        self.values = self.vars.iter().map(|v| v.start).collect();
        self.apply_drive()?;
        self.x.iter_mut().for_each(|x| *x = 0.0);
        self.start_time = 0.0;
        self.time = 0.0;
        self.phase = Phase::Instantiated;
        Ok(())
    }

    pub fn get_real(&self, vr: u32) -> Result<f64, FmuError> {
        let v = self.variable(vr)?;
        Ok(match (v.role, v.joint) {
            (Role::Output(s), Some(i)) => self.x[s.offset(self.n(), i)],
            _ => self.values[vr as usize],
        })
    }

    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<(), FmuError> {
        let v = self.variable(vr)?.clone();
        let refuse = |what, when| FmuError::NotSettable {
            name: v.name.clone(),
            what,
            when,
        };
        let bad = |reason: &str| FmuError::BadValue {
            name: v.name.clone(),
            value,
            reason: reason.into(),
        };
        let before_start = [Phase::Instantiated, Phase::Initialization];
        match v.role {
            Role::Output(_) => return Err(refuse("an output", "by the importer")),
            Role::Start(_) | Role::StepSize if !before_start.contains(&self.phase) => {
                return Err(refuse("a fixed parameter", "after fmi2ExitInitializationMode"));
            }
            Role::Torque | Role::Start(_) if !value.is_finite() => return Err(bad("must be finite")),
            Role::StepSize if !(value > 0.0 && value.is_finite()) => return Err(bad("must be positive and finite")),
            Role::Parameter(f) => {
                let reason = Rule::of_field(f.as_str()).and_then(|r| r.violation(value));
                if let Some(r) = reason {
                    return Err(bad(r));
                }
                let old = self.values[vr as usize];
                self.values[vr as usize] = value;
                if let Err(e) = self.apply_drive() {
                    self.values[vr as usize] = old;
                    self.apply_drive()?;
                    return Err(e);
                }
                return Ok(());
            }
            _ => {}
        }
        if matches!(self.phase, Phase::Terminated | Phase::Error) {
            return Err(FmuError::WrongState {
                call: "fmi2SetReal",
                state: self.phase.name(),
            });
        }
        self.values[vr as usize] = value;
        if self.phase == Phase::Initialization && matches!(v.role, Role::Start(_)) {
            // Outputs read during initialization show the start values as set.
            self.load_start();
        }
        Ok(())
    }

    /// The drive constants from the table fields' current values.
    fn apply_drive(&mut self) -> Result<(), FmuError> {
        if self.plant == Model::Rigid {
            return Ok(());
        }
        let mut ts: Vec<Transmission> = self.model.transmissions.clone().unwrap_or_default();
        for v in &self.vars {
            if let (Role::Parameter(f), Some(i)) = (v.role, v.joint)
                && let Some(t) = ts.get_mut(i)
            {
                *f.slot(t) = self.values[v.vr as usize];
            }
        }
        let mut model = self.model.clone();
        model.transmissions = Some(ts);
        Ok(self.arm.set_drive(&model)?)
    }

    fn step_size(&self) -> f64 {
        let i = self.vars.iter().position(|v| v.role == Role::StepSize).unwrap_or(0);
        self.values[i]
    }

    /// `fmi2DoStep`: from `t` to `t + h`, RK4 in ⌈h / step_size⌉ equal steps, the torques held.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        self.require("fmi2DoStep", &[Phase::Stepping])?;
        if !(h > 0.0 && h.is_finite()) {
            return Err(FmuError::BadStep(h));
        }
        if (t - self.time).abs() > 1e-9 * self.time.abs().max(1.0) {
            return Err(FmuError::WrongTime {
                given: t,
                at: self.time,
            });
        }
        // The same split as `flexjoint simulate` (period / substeps): h = 1 ms at step_size
        // 0.25 ms is 4 steps of exactly 0.25 ms; the tolerance keeps round-off from adding one.
        let substeps = ((h / self.step_size()) * (1.0 - 1e-12)).ceil().max(1.0);
        if substeps > 1e9 {
            return Err(FmuError::BadStep(h));
        }
        let tau: Vec<f64> = (self.vars.iter())
            .filter(|v| v.role == Role::Torque)
            .map(|v| self.values[v.vr as usize])
            .collect();
        let mut x = self.x.clone();
        match self.arm.advance(&mut x, &tau, h / substeps, substeps as usize) {
            Ok(()) => {
                self.x = x;
                self.time = t + h;
                Ok(())
            }
            Err(what) => {
                self.phase = Phase::Error;
                Err(FmuError::Diverged { t, what })
            }
        }
    }

    /// The loader's warnings about the description (logged as fmi2Warning at instantiation).
    pub fn warnings(&self) -> Vec<String> {
        self.model.warnings.iter().map(|w| w.to_string()).collect()
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            guid: self.guid.clone(),
            phase: self.phase,
            time: self.time,
            x: self.x.clone(),
            values: self.values.clone(),
        }
    }

    pub fn restore(&mut self, s: &Snapshot) -> Result<(), FmuError> {
        if s.guid != self.guid || s.x.len() != self.x.len() || s.values.len() != self.values.len() {
            return Err(FmuError::BadState("another model"));
        }
        let old = std::mem::replace(&mut self.values, s.values.clone());
        if let Err(e) = self.apply_drive() {
            self.values = old;
            return Err(e);
        }
        self.phase = s.phase;
        self.time = s.time;
        self.x.clone_from(&s.x);
        Ok(())
    }

    /// The snapshot as bytes: a magic word, the GUID, the phase, then f64s little-endian.
    pub fn serialize(s: &Snapshot) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&(s.guid.len() as u32).to_le_bytes());
        b.extend_from_slice(s.guid.as_bytes());
        b.push(PHASES.iter().position(|p| *p == s.phase).unwrap_or(0) as u8);
        b.extend_from_slice(&(s.x.len() as u32).to_le_bytes());
        b.extend_from_slice(&(s.values.len() as u32).to_le_bytes());
        for v in std::iter::once(&s.time).chain(&s.x).chain(&s.values) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }

    /// The inverse of [`Instance::serialize`], checked against this instance's sizes.
    pub fn deserialize(&self, b: &[u8]) -> Result<Snapshot, FmuError> {
        let mut r = b;
        let mut take = |k: usize| -> Result<&[u8], FmuError> {
            if r.len() < k {
                return Err(FmuError::BadState("too short"));
            }
            let (head, tail) = r.split_at(k);
            r = tail;
            Ok(head)
        };
        let word = |s: &[u8]| u32::from_le_bytes([s[0], s[1], s[2], s[3]]) as usize;
        if take(MAGIC.len())? != MAGIC {
            return Err(FmuError::BadState("not a flexjoint FMU state"));
        }
        let glen = word(take(4)?);
        if glen != self.guid.len() || take(glen)? != self.guid.as_bytes() {
            return Err(FmuError::BadState("another model"));
        }
        let phase = *PHASES.get(take(1)?[0] as usize).ok_or(FmuError::BadState("phase"))?;
        let (nx, nv) = (word(take(4)?), word(take(4)?));
        if nx != self.x.len() || nv != self.values.len() {
            return Err(FmuError::BadState("another model"));
        }
        let mut f = || -> Result<f64, FmuError> {
            let s = take(8)?;
            Ok(f64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]]))
        };
        let time = f()?;
        let x = (0..nx).map(|_| f()).collect::<Result<_, _>>()?;
        let values = (0..nv).map(|_| f()).collect::<Result<_, _>>()?;
        Ok(Snapshot {
            guid: self.guid.clone(),
            phase,
            time,
            x,
            values,
        })
    }
}

const MAGIC: &[u8] = b"flexjoint-fmu-state-1\0";
const PHASES: [Phase; 5] = [
    Phase::Instantiated,
    Phase::Initialization,
    Phase::Stepping,
    Phase::Terminated,
    Phase::Error,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_locations_in_the_uri_forms_importers_pass() {
        for uri in [
            "file:///tmp/a%20b/resources",
            "file://localhost/tmp/a%20b/resources",
            "file:/tmp/a%20b/resources",
        ] {
            assert_eq!(
                resource_folder(uri).unwrap(),
                PathBuf::from("/tmp/a b/resources"),
                "{uri}"
            );
        }
        // A lone or malformed escape stays as written.
        assert_eq!(resource_folder("file:///x%2").unwrap(), PathBuf::from("/x%2"));
        assert_eq!(resource_folder("file:///x%zz").unwrap(), PathBuf::from("/x%zz"));
        assert!(resource_folder("http://host/resources").is_err());
    }
}
