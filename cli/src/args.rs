//! The command line's grammar (clap), separate from its execution so that it can be fuzzed.

use crate::CliError;
use clap::{Args, Parser, Subcommand};
use flexjoint_codegen::{RobotModel, resolve_robot};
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

/// Which robot: a description folder, a built-in name, or a bare URDF.
#[derive(Args, Debug, Clone)]
#[group(required = true, multiple = false)]
pub struct RobotArg {
    /// A robot description folder (robot.urdf + transmissions.toml) or a built-in name (scara2, ...).
    #[arg(long)]
    pub robot: Option<String>,
    /// A URDF file alone (a rigid robot: no transmission table).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
}

impl RobotArg {
    pub fn load(&self) -> Result<RobotModel, CliError> {
        match (&self.robot, &self.urdf) {
            (Some(r), _) => load_robot(r),
            (None, Some(u)) => Ok(warn(RobotModel::load(u, None)?)),
            (None, None) => Err(CliError::Message("give --robot or --urdf".into())),
        }
    }
}

#[derive(Subcommand)]
pub enum Command {
    /// Load and validate a robot description, then print a summary.
    Check {
        #[command(flatten)]
        robot: RobotArg,
    },
    /// Write a standalone crate with the robot's generated dynamics.
    Generate {
        /// A robot description folder or a built-in name.
        #[arg(long)]
        robot: String,
        /// Output folder (refused when not empty, unless --force).
        #[arg(long)]
        out: PathBuf,
        /// Write into a non-empty output folder: files flexjoint wrote there before are
        /// replaced or removed, nothing else is touched.
        #[arg(long)]
        force: bool,
        /// How the crate depends on flexjoint-generated: a version (`0.1`) or an inline TOML
        /// table body (`git = "…"`); default: a path to this checkout's generated/.
        #[arg(long)]
        support_dependency: Option<String>,
        /// The package name (default `<robot>-dynamics`).
        #[arg(long)]
        name: Option<String>,
    },
    /// Evaluate M, g, C, Christoffel symbols, n and their time derivatives at one state (JSON).
    Eval {
        #[command(flatten)]
        robot: RobotArg,
        /// Joint positions, comma-separated (rad or m), model order.
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Joint velocities (default zero).
        #[arg(long, allow_hyphen_values = true)]
        qd: Option<String>,
        /// Joint accelerations (default zero).
        #[arg(long, allow_hyphen_values = true)]
        qdd: Option<String>,
        /// Joint jerks (default zero).
        #[arg(long, allow_hyphen_values = true)]
        q3: Option<String>,
        /// generated (built-in robots), symbolic (interpreter, any URDF) or numeric (RNEA/CRBA: M, g, n only).
        #[arg(long)]
        backend: Option<String>,
    },
    /// Evaluate a feedback-linearization law at a measured state (JSON: tau, qdd, q3).
    Fl {
        /// A built-in robot (name or folder).
        #[arg(long)]
        robot: String,
        /// elastic | direct-damped | relative-damped | ejm
        #[arg(long)]
        law: String,
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        #[arg(long, allow_hyphen_values = true)]
        qd: Option<String>,
        /// Motor angles, link side (default θ = q).
        #[arg(long, allow_hyphen_values = true)]
        theta: Option<String>,
        #[arg(long, allow_hyphen_values = true)]
        thetad: Option<String>,
        /// The new input v (q⁽⁴⁾ or q⁽³⁾ to achieve).
        #[arg(long, allow_hyphen_values = true)]
        v: String,
    },
    /// Closed-form 2×2 transfer functions at q0 (JSON: den, num, freq).
    Tf {
        #[arg(long)]
        robot: String,
        /// The configuration, all joints (the pair's others are locked there).
        #[arg(long, allow_hyphen_values = true)]
        q0: String,
        /// Two joints, 1-based (default 1,2).
        #[arg(long)]
        pair: Option<String>,
        /// q | qd | theta | thetad
        #[arg(long, default_value = "q")]
        output: String,
        /// Frequencies [rad/s] for G(jω).
        #[arg(long)]
        omega: Option<String>,
    },
    /// Interaction metrics (RGA, RGA-number, Gershgorin) of G·D over a frequency grid.
    Analyze {
        #[arg(long)]
        robot: String,
        #[arg(long, allow_hyphen_values = true)]
        q0: String,
        #[arg(long)]
        pair: Option<String>,
        #[arg(long, default_value = "q")]
        output: String,
        /// none | static | svd | ideal | simplified | simplified2..4 | inverted
        #[arg(long, default_value = "none")]
        decoupler: String,
        #[arg(long, default_value_t = 1e-2)]
        omega_min: f64,
        #[arg(long, default_value_t = 1e4)]
        omega_max: f64,
        /// Points of the log-spaced frequency grid, 2 to 100 000.
        #[arg(long, default_value_t = 61)]
        points: usize,
        /// CSV instead of JSON.
        #[arg(long)]
        csv: bool,
    },
    /// The decoupling study of the thesis's chapter 5: tables, figures and report.html.
    Study {
        /// A 2-axis robot with a transmission table (built-in name or folder).
        #[arg(long, default_value = "scara2")]
        robot: String,
        /// Output folder (refused when not empty, unless --force).
        #[arg(long, default_value = "study-out")]
        out: PathBuf,
        /// Write into a non-empty output folder (files of the same name are replaced).
        #[arg(long)]
        force: bool,
        /// A shortened study: unit steps and shorter runs (seconds, for a quick look).
        #[arg(long)]
        quick: bool,
        /// Control period [s] (default 0.001: 1 kHz).
        #[arg(long)]
        period: Option<f64>,
    },
    /// Time every generated function, the laws, the decouplers and the numeric reference (build with --release).
    Bench {
        #[arg(long)]
        robot: String,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Total time budget [s], at most 3600.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
    },
    /// Simulate a closed loop from rest at q = 0 and write the log as CSV.
    Simulate {
        #[arg(long)]
        robot: String,
        /// rigid | elastic | relative-damped | direct-damped | ejm
        #[arg(long)]
        plant: String,
        /// fl | pd
        #[arg(long, default_value = "fl")]
        controller: String,
        /// The law for --controller fl (default: the plant's own).
        #[arg(long)]
        law: Option<String>,
        /// step | poly | sine
        #[arg(long, default_value = "poly")]
        reference: String,
        /// Target (step, poly) or amplitude (sine) per joint, default 0.5.
        #[arg(long, allow_hyphen_values = true)]
        target: Option<String>,
        /// Move duration (poly) or period (sine) [s].
        #[arg(long, default_value_t = 1.0)]
        duration: f64,
        /// End time [s]; at most 1e8 control periods per run (the log is streamed to --out).
        #[arg(long, default_value_t = 2.0)]
        t_end: f64,
        /// Control rate [Hz] (zero-order hold).
        #[arg(long, default_value_t = 1000.0)]
        rate: f64,
        /// Outer-loop poles, r negative reals (default −30 each).
        #[arg(long, allow_hyphen_values = true)]
        poles: Option<String>,
        #[arg(long, allow_hyphen_values = true)]
        kp: Option<String>,
        #[arg(long, allow_hyphen_values = true)]
        kd: Option<String>,
        /// rk4 | dopri45
        #[arg(long, default_value = "rk4")]
        integrator: String,
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing --out file.
        #[arg(long)]
        force: bool,
    },
}
