//! `flexjoint tf`: the closed-form 2×2 transfer functions of a joint pair at q₀.

use crate::args::RobotArg;
use crate::format::{Format, FormatArgs, choice, emit};
use crate::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use crate::{CliError, numbers};
use clap::Args;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::lti::{C64, Output, Tf2};
use flexjoint_runtime::pair::JointPair;
use serde_json::{Value, json};

/// The flags of `tf`.
#[derive(Args, Debug, Clone)]
pub struct TfArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// The configuration q, all joints, comma-separated, model order [rad or m] (the pair's
    /// others are locked there).
    #[arg(long = "q", visible_alias = "q0", allow_hyphen_values = true)]
    pub q0: String,
    /// Two joints, 1-based (default 1,2).
    #[arg(long)]
    pub pair: Option<String>,
    /// The output of G(s).
    #[arg(long, value_enum, default_value_t = Output::Q)]
    pub output: Output,
    /// Frequencies [rad/s] for G(jω), each ≥ 0, comma-separated, at most 10 000
    /// (default one per decade, 0.01 to 10 000).
    #[arg(long, allow_hyphen_values = true)]
    pub omega: Option<String>,
    /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    #[command(flatten)]
    pub format: FormatArgs,
}

pub fn run(a: &TfArgs) -> Result<(), CliError> {
    let format = a.format.resolve(Format::Json)?;
    let model = a.robot.load()?;
    let (tf, used) = transfer(&model, a.backend, &a.q0, a.pair.as_deref(), a.output)?;
    let omegas = match &a.omega {
        None => DEFAULT_OMEGAS.to_vec(),
        Some(t) => numbers::free_list("--omega", t, |w| w >= 0.0, "must be ≥ 0 rad/s")?,
    };
    let mut v = tf_json(&tf, &omegas);
    v["backend"] = used.as_str().into();
    crate::reject_non_finite(
        &v,
        &format!("--q {} --omega {}", a.q0, a.omega.as_deref().unwrap_or("")),
    )?;
    v["inputs"] = pair_inputs(&model, &a.q0, a.pair.as_deref(), a.output)?;
    v["inputs"]["omega"] = omegas.into();
    let g = output_unit(a.output);
    v["units"] = json!({
        "q": "rad (m for prismatic)", "pair": "1 (joint numbers)", "omega": "rad/s", "den": "1 (coefficients of s, highest power first)",
        "num": format!("{g} (coefficients of s, highest power first, over den)"),
        "freq.omega": "rad/s", "freq.G": g,
    });
    emit(&v, format, a.format.pretty)
}

/// The unit of G(s) for `output`: the output's unit per N m of motor torque.
pub(super) fn output_unit(output: Output) -> &'static str {
    match output {
        Output::Q | Output::Theta => "rad/(N m)",
        Output::Qd | Output::Thetad => "rad/(s N m)",
    }
}

/// The inputs `tf` and `analyze` share, typed: q, the 1-based pair, the output.
pub(super) fn pair_inputs(model: &RobotModel, q: &str, pair: Option<&str>, output: Output) -> Result<Value, CliError> {
    let n = model.dof();
    let (i, j) = match pair {
        None => (0, 1),
        Some(p) => numbers::pair(p, n)?,
    };
    Ok(json!({
        "robot": model.name, "q": numbers::list("--q", q, n)?, "pair": [i + 1, j + 1], "output": choice(&output),
    }))
}

/// `tf` and `analyze`: the closed form of one pair at one configuration.
struct TransferCommand<'a> {
    pair: &'a JointPair,
    theta: bool,
}

impl RobotCommand for TransferCommand<'_> {
    type Output = (flexjoint_generated::TransferCoefficients, Backend);
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, b: Backend) -> Result<Self::Output, CliError> {
        let q: [f64; N] = std::array::from_fn(|k| self.pair.q0().get(k).copied().unwrap_or(0.0));
        let [i, j] = self.pair.joints();
        let c = robot
            .transfer_pair(&q, i, j, self.theta)
            .ok_or_else(|| CliError::NoClosedForm {
                robot: robot.name().into(),
                joints: [i + 1, j + 1],
            })?;
        Ok((c, b))
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Self::Output, CliError> {
        Err(CliError::NoTable {
            robot: robot.name().into(),
            needs: "transfer functions need one",
        })
    }
}

/// The closed form of the pair (1-based `pair`) at q₀ for `output`.
pub fn transfer(
    model: &RobotModel,
    backend: BackendChoice,
    q0: &str,
    pair: Option<&str>,
    output: Output,
) -> Result<(Tf2, Backend), CliError> {
    let n = model.dof();
    if n < 2 {
        return Err(CliError::Usage(format!(
            "robot '{}' has {n} joint: transfer matrices need two",
            model.name
        )));
    }
    let q = numbers::list("--q", q0, n)?;
    crate::warn_outside_limits(model, "--q", &q);
    let (i, j) = match pair {
        None => (0, 1),
        Some(p) => numbers::pair(p, n)?,
    };
    let pair = JointPair::new(i, j, q)?;
    let theta = matches!(output, Output::Theta | Output::Thetad);
    let (c, b) = match crate::robot::pair_model(model, &pair) {
        None => dispatch(model, backend, TransferCommand { pair: &pair, theta })?,
        Some(reduced) => dispatch(
            &reduced,
            backend,
            TransferCommand {
                pair: &pair.reduced(),
                theta,
            },
        )?,
    };
    let tf = Tf2::from_coefficients(&c);
    Ok((
        if matches!(output, Output::Qd | Output::Thetad) {
            tf.derivative()
        } else {
            tf
        },
        b,
    ))
}

/// The frequencies of `tf` without `--omega` [rad/s]: one per decade over the range the
/// study's figures show.
pub const DEFAULT_OMEGAS: [f64; 7] = [1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4];

/// A complex number in JSON: `{"re": …, "im": …}`.
pub(super) fn cplx(c: C64) -> Value {
    json!({"re": c.re, "im": c.im})
}

pub fn tf_json(tf: &Tf2, omegas: &[f64]) -> Value {
    let freq: Vec<Value> = omegas
        .iter()
        .map(|&w| {
            let g = tf.eval(C64::new(0.0, w));
            json!({"omega": w, "G": g.iter().map(|r| r.iter().map(|c| cplx(*c)).collect::<Vec<_>>()).collect::<Vec<_>>()})
        })
        .collect();
    json!({
        "den": tf.den.coeffs(),
        "num": tf.num.iter().map(|r| r.iter().map(|p| p.coeffs().to_vec()).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "freq": freq,
    })
}
