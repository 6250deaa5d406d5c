//! One dispatch from a loaded description to the code that runs it: the compiled generated
//! code when the description is a built-in robot as it was built (name and fingerprint), the
//! run-time backend (the same derivation, executed) for anything else.

use crate::CliError;
use flexjoint_codegen::RobotModel;
use flexjoint_codegen::model::URDF_FILE;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::program::{Interpreted, InterpretedElastic};
use std::path::{Path, PathBuf};

/// Which backend a command may use (`--backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum BackendChoice {
    /// Compiled code for a built-in robot as built, the run-time backend otherwise.
    #[default]
    Auto,
    /// Only the compiled generated code (a built-in robot, unchanged since the build).
    #[value(alias = "generated")]
    Compiled,
    /// The run-time backend, even for a built-in robot (same results to round-off).
    Runtime,
}

/// The backend a command ran on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    Compiled,
    Runtime,
}

impl Backend {
    /// As it appears in JSON (`"backend"`) and on stderr.
    pub fn as_str(self) -> &'static str {
        match self {
            Backend::Compiled => "compiled",
            Backend::Runtime => "runtime",
        }
    }
}

pub use flexjoint_runtime::program::MAX_RUNTIME_JOINTS;

/// The model a joint-pair command (`study`, `tf`, `analyze`) runs on: `None` for the robot
/// itself (the command selects the pair), or, for a robot with more joints than the run-time
/// backend is compiled for, its 2-joint model with the other joints locked at `q`
/// ([`RobotModel::with_joints_locked`]: the same M, g and elastic model of the pair).
pub fn pair_model(model: &RobotModel, pair: &flexjoint_runtime::pair::JointPair) -> Option<RobotModel> {
    if model.dof() <= MAX_RUNTIME_JOINTS {
        return None;
    }
    let reduced = model.with_joints_locked(&pair.joints(), pair.q0())?;
    let pair = (pair.joints()[0], pair.joints()[1]);
    crate::console::note(&format!(
        "note: '{}' has {} joints, more than the {MAX_RUNTIME_JOINTS} the run-time backend is compiled for: joints {} and {} run as a 2-joint model with the others locked at --q",
        crate::console::escape(&model.name),
        model.dof(),
        pair.0 + 1,
        pair.1 + 1
    ));
    Some(reduced)
}

/// What a command does with a robot, whichever backend and joint count.
pub trait RobotCommand {
    type Output;
    /// With a transmission table.
    fn elastic<R: ElasticDynamics<N>, const N: usize>(
        self,
        robot: &R,
        backend: Backend,
    ) -> Result<Self::Output, CliError>;
    /// With a table, on a robot that threads may share (the compiled code): commands that
    /// run in parallel override this; by default it is [`RobotCommand::elastic`].
    fn elastic_shared<R: ElasticDynamics<N> + Sync, const N: usize>(
        self,
        robot: &R,
        backend: Backend,
    ) -> Result<Self::Output, CliError>
    where
        Self: Sized,
    {
        self.elastic(robot, backend)
    }
    /// Without one (a bare URDF); commands that need the table refuse here.
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, backend: Backend) -> Result<Self::Output, CliError>;
    /// The compiled code of a built-in robot, by value: a command that keeps the robot (the
    /// Python bindings) overrides this; by default it is [`RobotCommand::elastic_shared`].
    fn compiled<R: ElasticDynamics<N> + Sync + Send + 'static, const N: usize>(
        self,
        robot: R,
    ) -> Result<Self::Output, CliError>
    where
        Self: Sized,
    {
        self.elastic_shared(&robot, Backend::Compiled)
    }
    /// The run-time backend with a table, by value; by default [`RobotCommand::elastic`].
    fn elastic_owned<R: ElasticDynamics<N> + Send + 'static, const N: usize>(
        self,
        robot: R,
    ) -> Result<Self::Output, CliError>
    where
        Self: Sized,
    {
        self.elastic(&robot, Backend::Runtime)
    }
    /// The run-time backend without one, by value; by default [`RobotCommand::rigid`].
    fn rigid_owned<R: RigidDynamics<N> + Send + 'static, const N: usize>(
        self,
        robot: R,
    ) -> Result<Self::Output, CliError>
    where
        Self: Sized,
    {
        self.rigid(&robot, Backend::Runtime)
    }
}

/// Runs `cmd` on `model` and says on stderr which backend it used.
pub fn dispatch<C: RobotCommand>(model: &RobotModel, choice: BackendChoice, cmd: C) -> Result<C::Output, CliError> {
    let fingerprint = flexjoint_codegen::generate::model_fingerprint(model);
    if choice != BackendChoice::Runtime {
        macro_rules! one {
            ($robot:ident, $n:expr) => {
                if model.name == stringify!($robot) {
                    if fingerprint == flexjoint_generated::$robot::MODEL_FINGERPRINT {
                        crate::console::note(&format!(
                            "backend: compiled code of the built-in robot '{}'",
                            model.name
                        ));
                        return cmd.compiled(flexjoint_generated::$robot::Robot);
                    } else if choice == BackendChoice::Compiled {
                        return Err(CliError::StaleCompiledCode(model.name.clone()));
                    }
                }
            };
        }
        flexjoint_generated::for_each_builtin_robot!(one);
        if choice == BackendChoice::Compiled {
            return Err(CliError::NotBuiltIn(model.name.clone()));
        }
    }
    let started = std::time::Instant::now();
    macro_rules! sizes {
        ($($n:literal)*) => {
            match model.dof() {
                $($n => {
                    let out = if model.transmissions.is_some() {
                        let robot = InterpretedElastic::<$n>::new(model)?;
                        announce(model, started);
                        cmd.elastic_owned(robot)
                    } else {
                        let robot = Interpreted::<$n>::new(model)?;
                        announce(model, started);
                        cmd.rigid_owned(robot)
                    };
                    return out;
                })*
                joints => Err(CliError::TooManyJoints {
                    robot: model.name.clone(),
                    joints,
                    max: MAX_RUNTIME_JOINTS,
                }),
            }
        };
    }
    sizes!(1 2 3 4 5 6 7 8 9 10 11 12)
}

fn announce(model: &RobotModel, started: std::time::Instant) {
    crate::console::note(&format!(
        "backend: runtime (derived from {} in {:.2} s)",
        model.urdf_path.display(),
        started.elapsed().as_secs_f64()
    ));
}

/// The built-in descriptions folder of this source tree (`robot-descriptions/`),
/// or `$FLEXJOINT_DESCRIPTIONS` when set.
pub fn builtin_descriptions_dir() -> PathBuf {
    match std::env::var_os("FLEXJOINT_DESCRIPTIONS") {
        Some(p) => PathBuf::from(p),
        None => {
            let p = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join("robot-descriptions");
            p.canonicalize().unwrap_or(p)
        }
    }
}

/// Resolves `--robot`: an existing folder, else a built-in robot's name.
pub fn resolve_robot(arg: &str) -> Result<PathBuf, CliError> {
    let p = Path::new(arg);
    if p.is_dir() {
        return Ok(p.to_path_buf());
    }
    let dir = builtin_descriptions_dir();
    let candidate = dir.join(arg);
    if !arg.contains(['/', '\\']) && candidate.join(URDF_FILE).is_file() {
        return Ok(candidate);
    }
    let mut known: Vec<String> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter(|e| e.path().join(URDF_FILE).is_file())
                .filter_map(|e| e.file_name().into_string().ok())
                .collect()
        })
        .unwrap_or_default();
    known.sort();
    Err(CliError::UnknownRobot {
        name: arg.into(),
        known,
    })
}
