//! The command line's grammar (clap), separate from its execution so that it can be fuzzed.

use crate::CliError;
use crate::choices::{
    ActuatorChoice, ControllerChoice, DecouplerChoice, DistributionChoice, IntegratorChoice, LawChoice, OutputChoice,
    ParameterChoice, PlantChoice, ReferenceChoice,
};
pub use crate::robot::BackendChoice;
use crate::robot::resolve_robot;
use clap::{Args, Parser, Subcommand};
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
    /// Pretty-print JSON output (default: compact, one line).
    #[arg(long, global = true)]
    pub pretty: bool,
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

/// The backends of `eval`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum EvalBackend {
    #[default]
    Auto,
    #[value(alias = "generated")]
    Compiled,
    Runtime,
    Symbolic,
    Numeric,
}

/// The flags of `study` and `robustness`.
#[derive(Args, Debug, Clone)]
pub struct StudyArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Output folder (refused when not empty, unless --force; default study-out, or
    /// robustness-out for `robustness`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into a non-empty output folder (files of the same name are replaced).
    #[arg(long)]
    pub force: bool,
    /// A shortened study: unit steps, shorter runs and fewer robustness samples (seconds, for a quick look).
    #[arg(long)]
    pub quick: bool,
    /// Control period [s], 1e-5 to 0.1 (default 0.001: 1 kHz).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::numbers::study_period)]
    pub period: Option<f64>,
    /// The actuator settings every experiment runs in: ideal (no torque limits, the thesis's
    /// setting), limited (every motor torque clamped to the URDF's effort / k_r, or the
    /// table's torque_max [N m]) or both.
    #[arg(long, value_enum, default_value_t = ActuatorChoice::Both)]
    pub actuators: ActuatorChoice,
    /// The same as --actuators ideal.
    #[arg(long, conflicts_with = "actuators")]
    pub no_limits: bool,
    /// The two joints studied, 1-based (default 1,2); the others are locked at --q0.
    #[arg(long)]
    pub pair: Option<String>,
    /// The configuration q where the other joints are locked, all joints, comma-separated
    /// [rad or m] (default zeros).
    #[arg(long = "q", visible_alias = "q0", allow_hyphen_values = true)]
    pub q0: Option<String>,
    /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime
    /// (the run-time backend runs the robustness samples on one thread).
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    #[command(flatten)]
    pub robustness: RobustnessFlags,
}

/// The robustness study's flags (`study` and `robustness`).
#[derive(Args, Debug, Clone)]
pub struct RobustnessFlags {
    /// Perturbed plant samples, on top of the nominal one, 0 to 100 000 (default 200, with
    /// --quick 4; 0 skips the robustness study).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::numbers::samples)]
    pub samples: Option<usize>,
    /// Seed of the random draws (the same seed gives the same samples on any thread count).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The parameter groups varied, comma-separated (default all).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub vary: Vec<ParameterChoice>,
    /// Relative half-ranges overriding the defaults, e.g. `stiffness=0.5,mass=0.05` (a
    /// factor 1 ± range; payload: 0…(1+range)× --payload).
    #[arg(long, value_delimiter = ',', value_parser = parse_range)]
    pub range: Vec<(ParameterChoice, f64)>,
    /// How deviations are drawn.
    #[arg(long, value_enum, default_value_t = DistributionChoice::Uniform)]
    pub distribution: DistributionChoice,
    /// Nominal payload [kg], ≥ 0, at the last link's centre of mass (default 0: none).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = crate::numbers::non_negative)]
    pub payload: f64,
    /// Link-side torque step [N m], ≥ 0, on the stationary axis, halfway through the nonlinear runs' window after the step (default 0: none).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = crate::numbers::non_negative)]
    pub disturbance: f64,
    /// Standard deviation [rad, or m for a prismatic joint], ≥ 0, of white noise on every position measurement (q and θ) (default 0: none).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = crate::numbers::non_negative)]
    pub noise: f64,
    /// Points of each one-at-a-time sensitivity sweep over −range…+range, 0 to 1001 (default 5, with --quick 0; 0: none).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::numbers::sweep_points)]
    pub sweep_points: Option<usize>,
}

fn parse_range(text: &str) -> Result<(ParameterChoice, f64), crate::numbers::FlagError> {
    use clap::ValueEnum;
    let fail = |reason: String| crate::numbers::FlagError::Range {
        text: text.into(),
        reason,
    };
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| fail("expected PARAMETER=RANGE, e.g. stiffness=0.5".into()))?;
    let p = ParameterChoice::from_str(name.trim(), true)
        .map_err(|e| fail(format!("`{}`: {e}", crate::console::escape(name))))?;
    let r: f64 = value
        .trim()
        .parse()
        .map_err(|_| fail(format!("`{}` is not a number", crate::console::escape(value))))?;
    let ok = if p == ParameterChoice::Payload {
        (0.0..=1.0).contains(&r)
    } else {
        (0.0..1.0).contains(&r)
    };
    if !ok {
        return Err(fail(format!(
            "the range of {} must be in {} (a factor 1 ± range; payload: 0…(1 + range)× --payload)",
            p.to_possible_value()
                .map_or(String::new(), |v| v.get_name().to_string()),
            if p == ParameterChoice::Payload {
                "[0, 1]"
            } else {
                "[0, 1)"
            }
        )));
    }
    Ok((p, r))
}

impl RobustnessFlags {
    /// The runtime's configuration: `quick` shortens the defaults.
    pub fn config(&self, quick: bool) -> flexjoint_study::robustness::RobustnessConfig {
        use flexjoint_study::robustness::{Parameter, RobustnessConfig};
        let varied: Vec<Parameter> = if self.vary.is_empty() {
            Parameter::ALL.to_vec()
        } else {
            self.vary.iter().map(|p| Parameter::from(*p)).collect()
        };
        let ranges = varied
            .into_iter()
            .map(|p| {
                let r = self
                    .range
                    .iter()
                    .rev()
                    .find(|(q, _)| Parameter::from(*q) == p)
                    .map_or(p.default_range(), |(_, r)| *r);
                (p, r)
            })
            .collect();
        RobustnessConfig {
            samples: self.samples.unwrap_or(if quick { 4 } else { 200 }),
            seed: self.seed,
            ranges,
            distribution: self.distribution.into(),
            payload: self.payload,
            disturbance: self.disturbance,
            noise: self.noise,
            sweep_points: self.sweep_points.unwrap_or(if quick { 0 } else { 5 }),
        }
    }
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

#[derive(Subcommand)]
pub enum Command {
    /// Load and validate a robot description, then print a summary.
    Check {
        #[command(flatten)]
        robot: RobotArg,
    },
    /// Write a standalone crate with the robot's generated dynamics.
    Generate {
        #[command(flatten)]
        robot: RobotArg,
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
    #[command(allow_negative_numbers = true)]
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
        /// auto (compiled code for an unchanged built-in robot, else runtime), compiled (alias
        /// generated), runtime (the derived programs, any description), symbolic (the expression
        /// interpreter, slow) or numeric (RNEA/CRBA: M, g, n only; no joint limit).
        #[arg(long, value_enum, default_value_t = EvalBackend::Auto)]
        backend: EvalBackend,
    },
    /// Evaluate a feedback-linearization law at a measured state (JSON: tau, qdd, q3).
    #[command(allow_negative_numbers = true)]
    Fl {
        #[command(flatten)]
        robot: RobotArg,
        /// The law.
        #[arg(long, value_enum)]
        law: LawChoice,
        /// Joint positions q, comma-separated, model order [rad or m].
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Joint velocities q̇ [rad/s or m/s] (default zero).
        #[arg(long, allow_hyphen_values = true)]
        qd: Option<String>,
        /// Motor angles θ, link side [rad] (default θ = q).
        #[arg(long, allow_hyphen_values = true)]
        theta: Option<String>,
        /// Motor velocities θ̇, link side [rad/s] (default zero).
        #[arg(long, allow_hyphen_values = true)]
        thetad: Option<String>,
        /// The new input v: q⁽⁴⁾ [rad/s⁴] for the elastic and direct-damped laws, q⁽³⁾ [rad/s³] for the others.
        #[arg(long, allow_hyphen_values = true)]
        v: String,
        /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
        #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
        backend: BackendChoice,
    },
    /// Closed-form 2×2 transfer functions at q0 (JSON: den, num, freq).
    #[command(allow_negative_numbers = true)]
    Tf {
        #[command(flatten)]
        robot: RobotArg,
        /// The configuration q, all joints, comma-separated, model order [rad or m] (the pair's
        /// others are locked there).
        #[arg(long = "q", visible_alias = "q0", allow_hyphen_values = true)]
        q0: String,
        /// Two joints, 1-based (default 1,2).
        #[arg(long)]
        pair: Option<String>,
        /// The output of G(s).
        #[arg(long, value_enum, default_value_t = OutputChoice::Q)]
        output: OutputChoice,
        /// Frequencies [rad/s] for G(jω), each ≥ 0, comma-separated, at most 10 000
        /// (default one per decade, 0.01 to 10 000).
        #[arg(long, allow_hyphen_values = true)]
        omega: Option<String>,
        /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
        #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
        backend: BackendChoice,
    },
    /// Interaction metrics (RGA, RGA-number, Gershgorin) of G·D over a frequency grid.
    #[command(allow_negative_numbers = true)]
    Analyze {
        #[command(flatten)]
        robot: RobotArg,
        /// The configuration q, all joints, comma-separated, model order [rad or m] (the pair's
        /// others are locked there).
        #[arg(long = "q", visible_alias = "q0", allow_hyphen_values = true)]
        q0: String,
        /// Two joints, 1-based (default 1,2).
        #[arg(long)]
        pair: Option<String>,
        /// The output of G(s).
        #[arg(long, value_enum, default_value_t = OutputChoice::Q)]
        output: OutputChoice,
        /// The decoupler D; metrics are of G·D (Uᵀ G V for SVD).
        #[arg(long, value_enum, default_value_t = DecouplerChoice::None)]
        decoupler: DecouplerChoice,
        /// Lowest frequency of the grid [rad/s], > 0.
        #[arg(long, default_value_t = 1e-2, allow_hyphen_values = true, value_parser = crate::numbers::frequency)]
        omega_min: f64,
        /// Highest frequency of the grid [rad/s], above --omega-min.
        #[arg(long, default_value_t = 1e4, allow_hyphen_values = true, value_parser = crate::numbers::frequency)]
        omega_max: f64,
        /// Points of the log-spaced frequency grid, 2 to 100 000.
        #[arg(long, default_value_t = 61, allow_hyphen_values = true, value_parser = crate::numbers::grid_points)]
        points: usize,
        /// CSV instead of JSON (the RGA entries as magnitudes |λ_ij|, the JSON has them complex).
        #[arg(long)]
        csv: bool,
        /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
        #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
        backend: BackendChoice,
    },
    /// The decoupling study of the thesis's chapter 5: tables, figures and report.html (and
    /// the robustness study, `--samples`).
    #[command(allow_negative_numbers = true)]
    Study(StudyArgs),
    /// The robustness study alone: the nominal design, then plants with perturbed parameters
    /// (Monte Carlo and one-at-a-time sweeps); CSV tables, figures and findings
    /// (default --out robustness-out).
    #[command(allow_negative_numbers = true)]
    Robustness(StudyArgs),
    /// Time every generated function, the laws, the decouplers and the numeric reference (build with --release).
    #[command(allow_negative_numbers = true)]
    Bench {
        #[command(flatten)]
        robot: RobotArg,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Total time budget [s], in (0, 3600].
        #[arg(long, default_value_t = 10.0, allow_hyphen_values = true, value_parser = crate::numbers::bench_seconds)]
        seconds: f64,
        /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
        #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
        backend: BackendChoice,
    },
    /// Simulate a closed loop from rest at q = 0 and write the log as CSV.
    #[command(allow_negative_numbers = true)]
    Simulate {
        #[command(flatten)]
        robot: RobotArg,
        /// The plant model.
        #[arg(long, value_enum)]
        plant: PlantChoice,
        /// The controller.
        #[arg(long, value_enum, default_value_t = ControllerChoice::Fl)]
        controller: ControllerChoice,
        /// The law for --controller fl (default: the plant's own).
        #[arg(long, value_enum)]
        law: Option<LawChoice>,
        /// The reference.
        #[arg(long, value_enum, default_value_t = ReferenceChoice::Poly)]
        reference: ReferenceChoice,
        /// Target (step, poly) or amplitude (sine) per joint, default 0.5.
        #[arg(long, allow_hyphen_values = true)]
        target: Option<String>,
        /// Move duration (poly) or period (sine) [s], > 0.
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true, value_parser = crate::numbers::positive)]
        duration: f64,
        /// End time [s], > 0; at most 1e8 control periods per run (the log is streamed to --out).
        #[arg(long, default_value_t = 2.0, allow_hyphen_values = true, value_parser = crate::numbers::positive)]
        t_end: f64,
        /// Control period [s], > 0 (zero-order hold; default 0.001: 1 kHz), as in `study`.
        #[arg(long, conflicts_with = "rate", allow_hyphen_values = true, value_parser = crate::numbers::positive)]
        period: Option<f64>,
        /// Control rate [Hz], > 0, the other way to give --period.
        #[arg(long, allow_hyphen_values = true, value_parser = crate::numbers::positive)]
        rate: Option<f64>,
        /// Outer-loop poles, r negative reals (default −30 each).
        #[arg(long, allow_hyphen_values = true)]
        poles: Option<String>,
        /// PD position gains per joint [N m/rad, link side] (default 0.05 K).
        #[arg(long, allow_hyphen_values = true)]
        kp: Option<String>,
        /// PD velocity gains per joint [N m s/rad, link side] (default critically damped with B).
        #[arg(long, allow_hyphen_values = true)]
        kd: Option<String>,
        /// The integrator.
        #[arg(long, value_enum, default_value_t = IntegratorChoice::Rk4)]
        integrator: IntegratorChoice,
        /// The CSV log [t, q, q̇, θ, θ̇, τ per joint, SI units]; `-` writes it to stdout.
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing --out file.
        #[arg(long)]
        force: bool,
        /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
        #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
        backend: BackendChoice,
    },
}
