//! The command line's grammar (clap), separate from its execution so that it can be fuzzed.

use crate::CliError;
pub use crate::commands::Command;
pub use crate::robot::BackendChoice;
use crate::robot::resolve_robot;
use clap::{Args, Parser};
use flexjoint_codegen::RobotModel;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "flexjoint",
    version,
    about = "Dynamics generation, simulation and decoupling control of elastic-joint robots"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Loads `--robot`: a description folder or a built-in robot's name. The model's warnings
/// go to stderr.
pub fn load_robot(name: &str) -> Result<RobotModel, CliError> {
    Ok(warn(RobotModel::load_dir(&resolve_robot(name)?)?))
}

fn warn(m: RobotModel) -> RobotModel {
    for w in &m.warnings {
        crate::console::note(&format!("warning: {w}"));
    }
    m
}

/// Which robot: a description folder, a built-in name, or a URDF file (with a table).
#[derive(Args, Debug, Clone)]
pub struct RobotArg {
    /// A robot description folder (robot.urdf and, for elastic models, transmissions.toml) or
    /// the name of a built-in robot (scara2, rr_vertical, scara4, ur5, panda).
    #[arg(long, conflicts_with = "urdf")]
    pub robot: Option<String>,
    /// A URDF file (without --table: a rigid robot).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// The transmission table (TOML) for --urdf.
    #[arg(long, requires = "urdf")]
    pub table: Option<PathBuf>,
}

impl RobotArg {
    /// The robot given, or the built-in `default` when none is.
    pub fn load_or(&self, default: Option<&str>) -> Result<RobotModel, CliError> {
        match (&self.robot, &self.urdf, default) {
            (Some(r), _, _) => load_robot(r),
            (None, Some(u), _) => Ok(warn(RobotModel::load(u, self.table.as_deref())?)),
            (None, None, Some(d)) => load_robot(d),
            (None, None, None) => Err(CliError::Usage(
                "give --robot DIR|NAME or --urdf FILE [--table FILE]".into(),
            )),
        }
    }

    pub fn load(&self) -> Result<RobotModel, CliError> {
        self.load_or(None)
    }
}
