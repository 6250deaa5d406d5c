//! `flexjoint fl` (one law evaluation) and `flexjoint simulate` (a closed loop to CSV).

use flexjoint_cli::choices::{ControllerChoice, IntegratorChoice, LawChoice, PlantChoice, ReferenceChoice};
use flexjoint_cli::numbers::FlagError;
use flexjoint_cli::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use flexjoint_cli::{CliError, numbers};
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::control::{FeedbackLinearization, Law, MotorPd};
use flexjoint_runtime::dynamics::Generated;
use flexjoint_runtime::plant::{Model, Plant, State};
use flexjoint_runtime::sim::{CsvRecorder, Integrator, RunError, SimConfig, simulate_into};
use flexjoint_runtime::trajectory::{PointToPoint, Reference, Step, SumOfSines};
use serde_json::json;

pub struct FlArgs {
    pub law: LawChoice,
    pub q: String,
    pub qd: Option<String>,
    pub theta: Option<String>,
    pub thetad: Option<String>,
    pub v: String,
}

pub struct SimArgs {
    pub plant: PlantChoice,
    pub controller: ControllerChoice,
    pub law: Option<LawChoice>,
    pub reference: ReferenceChoice,
    pub target: Option<String>,
    pub duration: f64,
    pub t_end: f64,
    pub rate: f64,
    pub poles: Option<String>,
    pub kp: Option<String>,
    pub kd: Option<String>,
    pub integrator: IntegratorChoice,
}

fn vector<const N: usize>(flag: &str, v: &Option<String>, default: [f64; N]) -> Result<[f64; N], FlagError> {
    match v {
        None => Ok(default),
        Some(t) => numbers::list(flag, t, N).map(|v| std::array::from_fn(|i| v[i])),
    }
}

fn fl_run<R: ElasticDynamics<N>, const N: usize>(robot: &R, a: &FlArgs) -> Result<serde_json::Value, CliError> {
    let law = Law::from(a.law);
    let q = vector::<N>("--q", &Some(a.q.clone()), [0.0; N])?;
    let x = State {
        q,
        qd: vector("--qd", &a.qd, [0.0; N])?,
        theta: vector("--theta", &a.theta, q)?,
        thetad: vector("--thetad", &a.thetad, [0.0; N])?,
    };
    let v = vector::<N>("--v", &Some(a.v.clone()), [0.0; N])?;
    let out = law.torque(robot, &x, |_, _| v, false)?;
    let v = json!({"tau": out.tau.to_vec(), "qdd": out.qdd.to_vec(), "q3": out.q3.to_vec()});
    let inputs = format!(
        "--q {} --qd {} --theta {} --thetad {} --v {}",
        a.q,
        a.qd.as_deref().unwrap_or("0"),
        a.theta.as_deref().unwrap_or("q"),
        a.thetad.as_deref().unwrap_or("0"),
        a.v
    );
    flexjoint_cli::reject_non_finite(&v, &inputs)?;
    Ok(v)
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
    let model = Model::from(a.plant);
    let plant = Plant::new(Generated::new(robot), *robot.drive(), model);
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
                Some(l) => Law::from(l),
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
    };
    match run {
        Ok(()) => Ok(rec.rows),
        Err(RunError::Sim(e)) => Err(e.into()),
        Err(RunError::Record(e)) => Err(CliError::Log(e)),
    }
}

/// `fl` on whatever backend runs the robot.
struct FlCommand<'a>(&'a FlArgs);

impl RobotCommand for FlCommand<'_> {
    type Output = serde_json::Value;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(
        self,
        robot: &R,
        backend: Backend,
    ) -> Result<Self::Output, CliError> {
        let mut v = fl_run(robot, self.0)?;
        v["backend"] = backend.as_str().into();
        Ok(v)
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Self::Output, CliError> {
        Err(no_table(robot.name()))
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

fn no_table(robot: &str) -> CliError {
    CliError::NoTable {
        robot: robot.into(),
        needs: "this command needs one",
    }
}

pub fn fl(model: &RobotModel, backend: BackendChoice, a: &FlArgs) -> Result<serde_json::Value, CliError> {
    dispatch(model, backend, FlCommand(a))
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
