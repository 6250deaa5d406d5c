//! `flexjoint simulate`: a closed loop from rest, its log written as CSV (or JSON, Markdown),
//! the torques clamped to the actuators' limits as in the study.

use super::fl::{no_table, vector};
use crate::args::RobotArg;
use crate::choices::{ControllerChoice, IntegratorChoice, ReferenceChoice};
use crate::console::note;
use crate::format::{Format, FormatArgs, choice, short, with_unit};
use crate::numbers::FlagError;
use crate::output::AtomicFile;
use crate::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use crate::{CliError, numbers};
use clap::Args;
use flexjoint_codegen::RobotModel;
use flexjoint_codegen::model::JointKind;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::control::{FeedbackLinearization, Law, MotorPd};
use flexjoint_runtime::plant::{Model, Plant, State};
use flexjoint_runtime::sim::{
    ControlError, Controller, CsvRecorder, Integrator, Limited, Recorder, RunError, SimConfig, log_columns,
    simulate_into,
};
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
    /// The log [t, q, q̇, θ, θ̇, τ per joint, SI units, τ link side]; `-` writes it to stdout.
    /// As CSV its header carries the units (`t_s`, `q1_rad`, `qd1_rad_s`, `tau1_Nm`; m, m_s
    /// and N for a prismatic joint).
    #[arg(long)]
    pub out: PathBuf,
    /// Apply no torque limits (default: each link-side torque clamped to k_r times the
    /// drive's motor torque limit, the URDF's effort or the table's torque_max, as the
    /// study's limited actuators).
    #[arg(long)]
    pub no_limits: bool,
    /// The log's format: csv (default), json (`samples`, one record per sample) or table.
    #[command(flatten)]
    pub format: FormatArgs,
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
    /// Clamp the torques to the actuators' limits.
    pub limits: bool,
    pub format: Format,
}

/// The log's columns with their units, for a robot whose joints are `kinds`.
pub fn columns(kinds: &[JointKind]) -> Vec<(String, &'static str)> {
    let names = log_columns(kinds.len());
    let units = |revolute: bool| -> [&'static str; 5] {
        if revolute {
            ["rad", "rad/s", "rad", "rad/s", "N m"]
        } else {
            ["m", "m/s", "m", "m/s", "N"]
        }
    };
    let mut unit = vec!["s"];
    for k in 0..5 {
        unit.extend(kinds.iter().map(|j| units(j.is_revolute())[k]));
    }
    names.into_iter().zip(unit).collect()
}

/// A unit as a CSV header suffix: `N m` → `Nm`, `rad/s` → `rad_s`.
fn suffix(unit: &str) -> String {
    unit.replace(' ', "").replace('/', "_")
}

/// Streams the log in the chosen format.
enum LogWriter<'w> {
    Csv(Box<CsvRecorder<&'w mut dyn std::io::Write>>),
    Records {
        out: &'w mut dyn std::io::Write,
        names: Vec<(String, &'static str)>,
        format: Format,
        rows: usize,
    },
}

impl<'w> LogWriter<'w> {
    fn new(
        out: &'w mut dyn std::io::Write,
        a: &SimArgs,
        names: Vec<(String, &'static str)>,
        inputs: &serde_json::Value,
    ) -> std::io::Result<Self> {
        match a.format {
            Format::Csv => {
                let header: Vec<String> = names.iter().map(|(n, u)| format!("{n}_{}", suffix(u))).collect();
                let header: Vec<&str> = header.iter().map(String::as_str).collect();
                Ok(LogWriter::Csv(Box::new(CsvRecorder::new(out, &header)?)))
            }
            Format::Json => {
                let mut units: serde_json::Map<String, serde_json::Value> = names
                    .iter()
                    .map(|(n, u)| (format!("samples.{n}"), (*u).into()))
                    .collect();
                for (input, unit) in [
                    ("target", "rad (m for prismatic)"),
                    ("duration", "s"),
                    ("t_end", "s"),
                    ("period", "s"),
                ] {
                    units.insert(input.into(), unit.into());
                }
                let head = serde_json::json!({"inputs": inputs, "units": units});
                let text = crate::console::json_text(&head, false).map_err(|e| std::io::Error::other(e.to_string()))?;
                // The head's closing brace is replaced by the samples, streamed.
                write!(out, "{},\"samples\":[", &text[..text.len() - 1])?;
                Ok(LogWriter::Records {
                    out,
                    names,
                    format: a.format,
                    rows: 0,
                })
            }
            Format::Table => {
                let header: Vec<String> = names.iter().map(|(n, u)| with_unit(n, u)).collect();
                writeln!(out, "| {} |\n|{}", header.join(" | "), "---|".repeat(names.len()))?;
                Ok(LogWriter::Records {
                    out,
                    names,
                    format: a.format,
                    rows: 0,
                })
            }
        }
    }

    fn rows(&self) -> usize {
        match self {
            LogWriter::Csv(c) => c.rows,
            LogWriter::Records { rows, .. } => *rows,
        }
    }

    fn finish(self) -> std::io::Result<()> {
        match self {
            LogWriter::Records {
                out,
                format: Format::Json,
                ..
            } => writeln!(out, "]}}"),
            _ => Ok(()),
        }
    }
}

impl<const N: usize> Recorder<N> for LogWriter<'_> {
    type Error = std::io::Error;
    fn record(&mut self, t: f64, x: &State<N>, tau: &[f64; N]) -> std::io::Result<()> {
        let (out, names, format, rows) = match self {
            LogWriter::Csv(c) => return c.record(t, x, tau),
            LogWriter::Records {
                out,
                names,
                format,
                rows,
            } => (out, names, format, rows),
        };
        let values = std::iter::once(t).chain([&x.q, &x.qd, &x.theta, &x.thetad, tau].into_iter().flatten().copied());
        if *format == Format::Json {
            let record: serde_json::Map<String, serde_json::Value> = names
                .iter()
                .zip(values)
                .map(|((n, _), v)| (n.clone(), v.into()))
                .collect();
            let sep = if *rows == 0 { "" } else { "," };
            write!(out, "{sep}{}", serde_json::Value::Object(record))?;
        } else {
            let cells: Vec<String> = values.map(short).collect();
            writeln!(out, "| {} |", cells.join(" | "))?;
        }
        *rows += 1;
        Ok(())
    }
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
    (a, out, names, inputs): (
        &SimArgs,
        &mut dyn std::io::Write,
        Vec<(String, &'static str)>,
        &serde_json::Value,
    ),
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
    let mut rec = LogWriter::new(out, a, names, inputs).map_err(CliError::Log)?;
    let d = robot.drive();
    let limit: [f64; N] = if a.limits {
        std::array::from_fn(|i| d.gear_ratio[i] * d.motor_torque_limit[i])
    } else {
        [f64::INFINITY; N]
    };
    let (run, clamped) = match a.controller {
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
            let c = FeedbackLinearization::<_, _, N>::new(robot, law, &poles, refr)?;
            limited(&plant, c, limit, &cfg, &mut rec)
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
            let c = MotorPd {
                kp,
                kd,
                reference: refr,
            };
            limited(&plant, c, limit, &cfg, &mut rec)
        }
        ControllerChoice::OpenLoop => {
            let tau = vector::<N>("--torque", &a.torque, [0.0; N])?;
            let c = |_: f64, _: &State<N>| -> Result<[f64; N], ControlError> { Ok(tau) };
            limited(&plant, c, limit, &cfg, &mut rec)
        }
    };
    if clamped > 0 {
        note(&format!(
            "torques clamped to the actuators' limits in {clamped} control periods (--no-limits to disable)"
        ));
    }
    match run {
        Ok(()) => {
            let rows = rec.rows();
            rec.finish().map_err(CliError::Log)?;
            Ok(rows)
        }
        Err(RunError::Sim(e)) => Err(e.into()),
        Err(RunError::Record(e)) => Err(CliError::Log(e)),
    }
}

/// Runs `c` from rest with its torques clamped to ±`limit`; the run and the periods clamped.
fn limited<D: RigidDynamics<N>, C: Controller<N>, const N: usize>(
    plant: &Plant<D, N>,
    c: C,
    limit: [f64; N],
    cfg: &SimConfig,
    rec: &mut LogWriter,
) -> (Result<(), RunError<std::io::Error>>, usize) {
    let mut l = Limited {
        inner: c,
        limit,
        clamped: 0,
    };
    let run = simulate_into(plant, State::zeros(), &mut l, cfg, rec);
    (run, l.clamped)
}

/// `simulate` on whatever backend runs the robot; the log streams into the writer.
struct SimCommand<'a> {
    args: &'a SimArgs,
    out: &'a mut dyn std::io::Write,
    names: Vec<(String, &'static str)>,
    inputs: serde_json::Value,
}

impl RobotCommand for SimCommand<'_> {
    type Output = usize;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, b: Backend) -> Result<Self::Output, CliError> {
        let mut inputs = self.inputs;
        inputs["backend"] = b.as_str().into();
        sim_run(robot, (self.args, self.out, self.names, &inputs))
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Self::Output, CliError> {
        Err(no_table(robot.name()))
    }
}

/// Runs the closed loop and streams its log in `a.format` into `out`; returns the number of
/// samples.
pub fn sim(
    model: &RobotModel,
    backend: BackendChoice,
    a: &SimArgs,
    out: &mut dyn std::io::Write,
) -> Result<usize, CliError> {
    let kinds: Vec<JointKind> = model.driven_joints().map(|j| j.kind).collect();
    let target = a
        .target
        .as_deref()
        .map(|t| numbers::list("--target", t, model.dof()))
        .transpose()?;
    let inputs = crate::format::inputs([
        ("robot", Some(model.name.clone().into())),
        ("plant", Some(choice(&a.plant))),
        ("controller", Some(choice(&a.controller))),
        ("law", a.law.as_ref().map(choice)),
        ("reference", Some(choice(&a.reference))),
        ("target", target.map(Into::into)),
        ("duration", Some(a.duration.into())),
        ("t_end", Some(a.t_end.into())),
        ("period", Some((1.0 / a.rate).into())),
        ("integrator", Some(choice(&a.integrator))),
        ("limits", Some(a.limits.into())),
    ]);
    dispatch(
        model,
        backend,
        SimCommand {
            args: a,
            out,
            names: columns(&kinds),
            inputs,
        },
    )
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
    let format = a.format.resolve(Format::Csv)?;
    if a.format.pretty {
        return Err(CliError::Usage(
            "--pretty: simulate streams its log, one compact record per sample".into(),
        ));
    }
    let args = SimArgs {
        limits: !a.no_limits,
        format,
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
