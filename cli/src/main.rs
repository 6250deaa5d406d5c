//! `flexjoint`: load, generate, evaluate and study elastic-joint robots.

use clap::{Args, Parser, Subcommand};
use flexjoint_codegen::{RobotModel, resolve_robot};
use std::path::PathBuf;
use std::process::ExitCode;

mod check;

#[derive(Parser)]
#[command(
    name = "flexjoint",
    version,
    about = "Dynamics generation, simulation and decoupling control of elastic-joint robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Which robot: a description folder, a built-in name, or a bare URDF.
#[derive(Args, Debug, Clone)]
#[group(required = true, multiple = false)]
pub struct RobotArg {
    /// A robot description folder (robot.urdf + transmissions.toml) or a built-in name (scara2, ...).
    #[arg(long)]
    robot: Option<String>,
    /// A URDF file alone (a rigid robot: no transmission table).
    #[arg(long)]
    urdf: Option<PathBuf>,
}

impl RobotArg {
    pub fn load(&self) -> Result<RobotModel, String> {
        match (&self.robot, &self.urdf) {
            (Some(r), _) => RobotModel::load_dir(&resolve_robot(r)?).map_err(|e| e.to_string()),
            (None, Some(u)) => RobotModel::load(u, None).map_err(|e| e.to_string()),
            (None, None) => Err("give --robot or --urdf".into()),
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Load and validate a robot description, then print a summary.
    Check {
        #[command(flatten)]
        robot: RobotArg,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { robot } => robot.load().map(|m| print!("{}", check::summary(&m))),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
