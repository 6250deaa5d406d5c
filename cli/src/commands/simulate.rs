//! `flexjoint simulate`: a closed loop from rest, its log written as CSV.

use super::fl::{no_table, vector};
use crate::args::RobotArg;
use crate::choices::{ControllerChoice, IntegratorChoice, ReferenceChoice};
use crate::console::note;
use crate::numbers::FlagError;
use crate::output::AtomicFile;
use crate::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use crate::{CliError, numbers};
use clap::Args;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::control::{FeedbackLinearization, Law, MotorPd};
use flexjoint_runtime::plant::{Model, Plant, State};
use flexjoint_runtime::sim::{ControlError, CsvRecorder, Integrator, RunError, SimConfig, simulate_into};
use flexjoint_runtime::trajectory::{PointToPoint, Reference, Step, SumOfSines};
use std::path::PathBuf;

/// The flags of `simulate`.
#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// The plant model.
    #[arg(long, value_enum)]
    pub plant: Model,
    /// The controller.
    #[arg(long, value_enum, default_value_t = ControllerChoice::Fl)]
    pub controller: ControllerChoice,
    /// The law for --controller fl (default: the plant's own).
    #[arg(long, value_enum)]
    pub law: Option<Law>,
    /// Constant link-side torques τ [N m] per joint for --controller open-loop (the CSV's
    /// tau columns), from t = 0 (default zeros).
    #[arg(long, allow_hyphen_values = true)]
    pub torque: Option<String>,
    /// The reference.
    #[arg(long, value_enum, default_value_t = ReferenceChoice::Poly)]
    pub reference: ReferenceChoice,
    /// Target (step, poly) or amplitude (sine) per joint, default 0.5.
    #[arg(long, allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Move duration (poly) or period (sine) [s], > 0.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true, value_parser = crate::numbers::positive)]
    pub duration: f64,
    /// End time [s], > 0; at most 1e8 control periods per run (the log is streamed to --out).
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true, value_parser = crate::numbers::positive)]
    pub t_end: f64,
    /// Control period [s], > 0 (zero-order hold; default 0.001: 1 kHz), as in `study`.
    #[arg(long, conflicts_with = "rate", allow_hyphen_values = true, value_parser = crate::numbers::positive)]
    pub period: Option<f64>,
    /// Control rate [Hz], > 0, the other way to give --period.
    #[arg(long, allow_hyphen_values = true, value_parser = crate::numbers::positive)]
    pub rate: Option<f64>,
    /// Outer-loop poles, r negative reals (default −30 each).
    #[arg(long, allow_hyphen_values = true)]
    pub poles: Option<String>,
    /// PD position gains per joint [N m/rad, link side] (default 0.05 K).
    #[arg(long, allow_hyphen_values = true)]
    pub kp: Option<String>,
    /// PD velocity gains per joint [N m s/rad, link side] (default critically damped with B).
    #[arg(long, allow_hyphen_values = true)]
    pub kd: Option<String>,
    /// The integrator.
    #[arg(long, value_enum, default_value_t = IntegratorChoice::Rk4)]
    pub integrator: IntegratorChoice,
    /// The CSV log [t, q, q̇, θ, θ̇, τ per joint, SI units]; `-` writes it to stdout.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
}

/// The run's settings, as the closed loop reads them (the rate resolved from --period or --rate).
pub struct SimArgs {
    pub plant: Model,
    pub controller: ControllerChoice,
    pub law: Option<Law>,
    pub reference: ReferenceChoice,
    pub target: Option<String>,
    pub duration: f64,
    pub t_end: f64,
    pub rate: f64,
    pub poles: Option<String>,
    pub kp: Option<String>,
    pub kd: Option<String>,
    pub torque: Option<String>,
    pub integrator: IntegratorChoice,
}

fn reference<const N: usize>(a: &SimArgs, start: [f64; N]) -> Result<Box<dyn Reference<N>>, FlagError> {
    let target = vector::<N>("--target", &a.target, [0.5; N])?;
    Ok(match a.reference {
        ReferenceChoice::Step => Box::new(Step {
            from: start,
            to: target,
            t0: 0.0,
        }),
        ReferenceChoice::Poly => Box::new(PointToPoint {
            from: start,
            to: target,
            t0: 0.0,
            duration: a.duration,
        }),
        ReferenceChoice::Sine => Box::new(SumOfSines {
            offset: start,
            terms: vec![(target, 2.0 * std::f64::consts::PI / a.duration, 0.0)],
        }),
    })
}

struct Boxed<const N: usize>(Box<dyn Reference<N>>);
impl<const N: usize> Reference<N> for Boxed<N> {
    fn eval(&self, t: f64) -> [[f64; N]; 5] {
        self.0.eval(t)
    }
}

fn sim_run<R: ElasticDynamics<N>, const N: usize>(
    robot: &R,
    (a, out): (&SimArgs, &mut dyn std::io::Write),
) -> Result<usize, CliError> {
    let model = a.plant;
    let plant = Plant::new(robot, *robot.drive(), model);
    let x0 = State::<N>::zeros();
    let refr = Boxed(reference::<N>(a, x0.q)?);
    if !(a.rate > 0.0 && a.rate.is_finite()) {
        return Err(CliError::Usage(format!("--rate {} Hz: must be positive", a.rate)));
    }
    let gains = |flag: &str, v: &[f64; N]| -> Result<(), FlagError> {
        match v.iter().find(|g| **g < 0.0) {
            Some(g) => Err(FlagError::OutOfRange {
                flag: flag.into(),
                word: g.to_string(),
                bound: "must be ≥ 0 (a negative gain destabilizes the loop)",
            }),
            None => Ok(()),
        }
    };
    let integrator = match a.integrator {
        IntegratorChoice::Rk4 => Integrator::Rk4 { substeps: 4 },
        IntegratorChoice::Dopri45 => Integrator::Dopri45(Default::default()),
    };
    let cfg = SimConfig {
        t_end: a.t_end,
        period: 1.0 / a.rate,
        integrator,
        ..SimConfig::default()
    };
    let mut rec = CsvRecorder::new::<N>(out).map_err(CliError::Log)?;
    let run = match a.controller {
        ControllerChoice::Fl => {
            let law = match a.law {
                Some(l) => l,
                None => match model {
                    Model::Elastic => Law::Elastic,
                    Model::DirectDamped => Law::DirectDamped,
                    Model::RelativeDamped => Law::RelativeDamped,
                    Model::Industrial => Law::Ejm,
                    Model::Rigid => {
                        return Err(CliError::Usage(
                            "feedback linearization needs an elastic plant; use --controller pd".into(),
                        ));
                    }
                },
            };
            let r = law.relative_degree();
            let poles = match &a.poles {
                Some(p) => numbers::list_of(
                    "--poles",
                    p,
                    r,
                    &format!("one per order of the law's relative degree, {r}"),
                )?,
                None => vec![-30.0; r],
            };
            let mut c = FeedbackLinearization::<_, _, N>::new(robot, law, &poles, refr)?;
            simulate_into(&plant, x0, &mut c, &cfg, &mut rec)
        }
        ControllerChoice::Pd => {
            let kp = vector::<N>("--kp", &a.kp, robot.drive().stiffness.map(|k| 0.05 * k))?;
            let kd = vector::<N>(
                "--kd",
                &a.kd,
                std::array::from_fn(|i| {
                    2.0 * (0.05 * robot.drive().stiffness[i] * robot.drive().rotor_inertia[i]).sqrt()
                }),
            )?;
            gains("--kp", &kp)?;
            gains("--kd", &kd)?;
            let mut c = MotorPd {
                kp,
                kd,
                reference: refr,
            };
            simulate_into(&plant, x0, &mut c, &cfg, &mut rec)
        }
        ControllerChoice::OpenLoop => {
            let tau = vector::<N>("--torque", &a.torque, [0.0; N])?;
            let mut c = |_: f64, _: &State<N>| -> Result<[f64; N], ControlError> { Ok(tau) };
            simulate_into(&plant, x0, &mut c, &cfg, &mut rec)
        }
    };
    match run {
        Ok(()) => Ok(rec.rows),
        Err(RunError::Sim(e)) => Err(e.into()),
        Err(RunError::Record(e)) => Err(CliError::Log(e)),
    }
}

/// `simulate` on whatever backend runs the robot; the log streams into the writer.
struct SimCommand<'a>(&'a SimArgs, &'a mut dyn std::io::Write);

impl RobotCommand for SimCommand<'_> {
    type Output = usize;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Self::Output, CliError> {
        sim_run(robot, (self.0, self.1))
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Self::Output, CliError> {
        Err(no_table(robot.name()))
    }
}

/// Runs the closed loop and streams its log as CSV into `out`; returns the number of samples.
pub fn sim(
    model: &RobotModel,
    backend: BackendChoice,
    a: &SimArgs,
    out: &mut dyn std::io::Write,
) -> Result<usize, CliError> {
    dispatch(model, backend, SimCommand(a, out))
}

pub fn run(a: &SimulateArgs) -> Result<(), CliError> {
    let model = a.robot.load()?;
    let rate = match (a.period, a.rate) {
        (Some(p), _) => 1.0 / p,
        (None, Some(r)) => r,
        (None, None) => 1000.0,
    };
    // The run's length in periods, checked before the log file is created.
    let periods = a.t_end * rate;
    if periods.is_nan() || periods > flexjoint_runtime::sim::MAX_STEPS {
        let given = match (a.period, a.rate) {
            (Some(p), _) => format!("--period {p} s"),
            _ => format!("--rate {rate} Hz"),
        };
        return Err(CliError::Usage(format!(
            "--t-end {} s at {given} is {periods:e} control periods; at most {:e} per run",
            a.t_end,
            flexjoint_runtime::sim::MAX_STEPS
        )));
    }
    let args = SimArgs {
        plant: a.plant,
        controller: a.controller,
        law: a.law,
        reference: a.reference,
        target: a.target.clone(),
        duration: a.duration,
        t_end: a.t_end,
        rate,
        poles: a.poles.clone(),
        kp: a.kp.clone(),
        kd: a.kd.clone(),
        torque: a.torque.clone(),
        integrator: a.integrator,
    };
    if a.torque.is_some() && a.controller != ControllerChoice::OpenLoop {
        return Err(CliError::Usage(
            "--torque gives the open loop's torques: use it with --controller open-loop".into(),
        ));
    }
    let out = &a.out;
    if out.as_os_str() == "-" {
        let stdout = std::io::stdout();
        let mut w = std::io::BufWriter::new(stdout.lock());
        let n = sim(&model, a.backend, &args, &mut w).map_err(|e| match e {
            CliError::Log(e) => CliError::from_stdout(e),
            e => e,
        })?;
        std::io::Write::flush(&mut w).map_err(CliError::from_stdout)?;
        note(&format!("wrote {n} samples to stdout"));
        return Ok(());
    }
    // Checked (and the temporary created) before the run, so a refusal costs nothing.
    let mut file = AtomicFile::create(out, a.force)?;
    let samples = {
        let mut w = std::io::BufWriter::new(&mut file);
        let n = sim(&model, a.backend, &args, &mut w)?;
        std::io::Write::flush(&mut w).map_err(|source| CliError::Write {
            path: out.clone(),
            source,
        })?;
        n
    };
    file.commit()?;
    note(&format!("wrote {} ({samples} samples)", out.display()));
    Ok(())
}
