//! `flexjoint fl`: one feedback-linearization law evaluated at a measured state.

use crate::args::RobotArg;
use crate::format::{Format, FormatArgs, choice, emit};
use crate::numbers::FlagError;
use crate::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use crate::{CliError, numbers};
use clap::Args;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::control::Law;
use flexjoint_runtime::plant::State;
use serde_json::{Value, json};

/// The flags of `fl`.
#[derive(Args, Debug, Clone)]
pub struct FlArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// The law.
    #[arg(long, value_enum)]
    pub law: Law,
    /// Joint positions q, comma-separated, model order [rad or m].
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Joint velocities q̇ [rad/s or m/s] (default zero).
    #[arg(long, allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Motor angles θ, link side [rad] (default θ = q).
    #[arg(long, allow_hyphen_values = true)]
    pub theta: Option<String>,
    /// Motor velocities θ̇, link side [rad/s] (default zero).
    #[arg(long, allow_hyphen_values = true)]
    pub thetad: Option<String>,
    /// The new input v: q⁽⁴⁾ [rad/s⁴] for the elastic and direct-damped laws, q⁽³⁾ [rad/s³] for the others.
    #[arg(long, allow_hyphen_values = true)]
    pub v: String,
    /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    #[command(flatten)]
    pub format: FormatArgs,
}

pub(super) fn vector<const N: usize>(flag: &str, v: &Option<String>, default: [f64; N]) -> Result<[f64; N], FlagError> {
    match v {
        None => Ok(default),
        Some(t) => numbers::list(flag, t, N).map(|v| std::array::from_fn(|i| v[i])),
    }
}

fn fl_run<R: ElasticDynamics<N>, const N: usize>(robot: &R, a: &FlArgs) -> Result<serde_json::Value, CliError> {
    let law = a.law;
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
    crate::reject_non_finite(&v, &inputs)?;
    Ok(v)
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

pub(super) fn no_table(robot: &str) -> CliError {
    CliError::NoTable {
        robot: robot.into(),
        needs: "this command needs one",
    }
}

/// The law's output on whatever backend runs `model`.
pub fn fl(model: &RobotModel, backend: BackendChoice, a: &FlArgs) -> Result<serde_json::Value, CliError> {
    dispatch(model, backend, FlCommand(a))
}

pub fn run(a: &FlArgs) -> Result<(), CliError> {
    let format = a.format.resolve(Format::Json)?;
    let model = a.robot.load()?;
    let n = model.dof();
    let q = numbers::list("--q", &a.q, n)?;
    crate::warn_outside_limits(&model, "--q", &q);
    let mut out = fl(&model, a.backend, a)?;
    let given = |flag: &str, v: &Option<String>, default: &[f64]| -> Result<Value, CliError> {
        Ok(match v {
            Some(t) => numbers::list(flag, t, n)?,
            None => default.to_vec(),
        }
        .into())
    };
    out["inputs"] = json!({
        "robot": model.name, "law": choice(&a.law), "q": q, "qd": given("--qd", &a.qd, &vec![0.0; n])?,
        "theta": given("--theta", &a.theta, &q)?, "thetad": given("--thetad", &a.thetad, &vec![0.0; n])?,
        "v": numbers::list("--v", &a.v, n)?,
    });
    let v_unit = match a.law.relative_degree() {
        4 => "rad/s⁴ (m/s⁴ for prismatic)",
        _ => "rad/s³ (m/s³ for prismatic)",
    };
    out["units"] = json!({
        "tau": "N m (N for prismatic), link side", "qdd": "rad/s² (m/s² for prismatic)",
        "q3": "rad/s³ (m/s³ for prismatic)", "q": "rad (m for prismatic)", "qd": "rad/s (m/s for prismatic)",
        "theta": "rad, link side", "thetad": "rad/s, link side", "v": v_unit,
    });
    emit(&out, format, a.format.pretty)
}
