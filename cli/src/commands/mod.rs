//! The subcommands: each module owns its flags (a clap `Args` struct), its run function and
//! its output. Adding a subcommand is a module here and its line in [`Command`] (see
//! docs/architecture.md).

pub mod analyze;
pub mod bench;
pub mod check;
pub mod eval;
pub mod fl;
pub mod fmu;
pub mod generate;
pub mod simulate;
pub mod study;
pub mod tf;

use crate::CliError;
use clap::Subcommand;

#[derive(Subcommand)]
pub enum Command {
    /// Load and validate a robot description, then print a summary (default --format table).
    Check(check::CheckArgs),
    /// Write a standalone crate with the robot's generated dynamics.
    Generate(generate::GenerateArgs),
    /// Evaluate M, g, C, Christoffel symbols, n and their time derivatives at one state
    /// (default --format json).
    #[command(allow_negative_numbers = true)]
    Eval(eval::EvalArgs),
    /// Evaluate a feedback-linearization law at a measured state: tau, qdd, q3 (default
    /// --format json).
    #[command(allow_negative_numbers = true)]
    Fl(fl::FlArgs),
    /// Closed-form 2×2 transfer functions at q0: den, num, freq (default --format json).
    #[command(allow_negative_numbers = true)]
    Tf(tf::TfArgs),
    /// Interaction metrics (RGA, RGA-number, Gershgorin) of G·D over a frequency grid
    /// (default --format json).
    #[command(allow_negative_numbers = true)]
    Analyze(analyze::AnalyzeArgs),
    /// The decoupling study of the thesis's chapter 5: tables, figures and report.html (and
    /// the robustness study, `--samples`).
    #[command(allow_negative_numbers = true)]
    Study(study::StudyArgs),
    /// The robustness study alone: the nominal design, then plants with perturbed parameters
    /// (Monte Carlo and one-at-a-time sweeps); CSV tables, figures and findings
    /// (default --out robustness-out).
    #[command(allow_negative_numbers = true)]
    Robustness(study::StudyArgs),
    /// Time every generated function, the laws, the decouplers and the numeric reference
    /// (build with --release; default --format table).
    #[command(allow_negative_numbers = true)]
    Bench(bench::BenchArgs),
    /// Write an FMI 2.0 co-simulation FMU of the robot's plant (torques in, link and motor
    /// states out) for Simulink, OpenModelica, Dymola or fmpy.
    Fmu(fmu::FmuArgs),
    /// Simulate a closed loop from rest at q = 0 and write the log (default --format csv),
    /// the torques within the actuators' limits.
    #[command(allow_negative_numbers = true)]
    Simulate(simulate::SimulateArgs),
}

impl Command {
    /// Runs the subcommand.
    pub fn run(&self) -> Result<(), CliError> {
        match self {
            Command::Check(a) => check::run(a),
            Command::Generate(a) => generate::run(a),
            Command::Eval(a) => eval::run(a),
            Command::Fl(a) => fl::run(a),
            Command::Tf(a) => tf::run(a),
            Command::Analyze(a) => analyze::run(a),
            Command::Study(a) => study::run(a, true),
            Command::Robustness(a) => study::run(a, false),
            Command::Bench(a) => bench::run(a),
            Command::Simulate(a) => simulate::run(a),
            Command::Fmu(a) => fmu::run(a),
        }
    }
}
