//! `flexjoint eval`: every rigid quantity of the table at one state, from one of four
//! backends, in the output convention of `crate::format`.

use crate::args::RobotArg;
use crate::format::{Format, FormatArgs, emit};
use crate::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use crate::{CliError, numbers};
use clap::Args;
use flexjoint_codegen::RobotModel;
use flexjoint_codegen::dynamics::{Layout, QuantityKind, RigidDynamics as Symbolic, joint_env};
use flexjoint_generated::{ElasticDynamics, EvalError, RigidDynamics};
use flexjoint_runtime::dynamics::Numeric;
use serde_json::{Value, json};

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

/// The flags of `eval`.
#[derive(Args, Debug, Clone)]
pub struct EvalArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Joint positions, comma-separated (rad or m), model order.
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Joint velocities (default zero).
    #[arg(long, allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Joint accelerations (default zero).
    #[arg(long, allow_hyphen_values = true)]
    pub qdd: Option<String>,
    /// Joint jerks (default zero).
    #[arg(long, allow_hyphen_values = true)]
    pub q3: Option<String>,
    /// Joint snaps q⁽⁴⁾, for d²/dt² [M q̈ + n] (default zero).
    #[arg(long, allow_hyphen_values = true)]
    pub q4: Option<String>,
    /// The vector v of C(q, q̇) v (default zero).
    #[arg(long, allow_hyphen_values = true)]
    pub v: Option<String>,
    /// auto (compiled code for an unchanged built-in robot, else runtime), compiled (alias
    /// generated), runtime (the derived programs, any description), symbolic (the expression
    /// interpreter, slow) or numeric (RNEA/CRBA: M, g, n and U only, the other quantities
    /// are left out of the output; no joint limit).
    #[arg(long, value_enum, default_value_t = EvalBackend::Auto)]
    pub backend: EvalBackend,
    #[command(flatten)]
    pub format: FormatArgs,
}

/// The unit of a joint-space input of order `k` (0: position).
fn joint_unit(k: usize) -> String {
    match k {
        0 => "rad (m for prismatic)".into(),
        1 => "rad/s (m/s for prismatic)".into(),
        k => format!("rad/s{} (m/s{} for prismatic)", power(k), power(k)),
    }
}

fn power(k: usize) -> &'static str {
    ["", "", "²", "³", "⁴"].get(k).copied().unwrap_or("ⁿ")
}

pub fn run(a: &EvalArgs) -> Result<(), CliError> {
    let format = a.format.resolve(Format::Json)?;
    let model = a.robot.load()?;
    let n = model.dof();
    let vec = |name: &str, v: &Option<String>| match v {
        None => Ok(vec![0.0; n]),
        Some(text) => numbers::list(name, text, n),
    };
    let q_values = numbers::list("--q", &a.q, n)?;
    crate::warn_outside_limits(&model, "--q", &q_values);
    let state = State {
        q: q_values,
        qd: vec("--qd", &a.qd)?,
        qdd: vec("--qdd", &a.qdd)?,
        q3: vec("--q3", &a.q3)?,
        q4: vec("--q4", &a.q4)?,
        v: vec("--v", &a.v)?,
    };
    let mut v = evaluate(&model, a.backend, &state)?;
    let inputs = [
        ("--q", Some(&a.q)),
        ("--qd", a.qd.as_ref()),
        ("--qdd", a.qdd.as_ref()),
        ("--q3", a.q3.as_ref()),
        ("--q4", a.q4.as_ref()),
        ("--v", a.v.as_ref()),
    ]
    .iter()
    .filter_map(|(f, v)| v.map(|v| format!("{f} {v}")))
    .collect::<Vec<_>>()
    .join(" ");
    crate::reject_non_finite(&v, &inputs)?;
    v["inputs"] = json!({
        "robot": model.name, "q": state.q, "qd": state.qd, "qdd": state.qdd, "q3": state.q3,
        "q4": state.q4, "v": state.v,
    });
    let mut units = serde_json::Map::new();
    for (k, name) in ["q", "qd", "qdd", "q3", "q4"].into_iter().enumerate() {
        units.insert(name.into(), joint_unit(k).into());
    }
    units.insert("v".into(), joint_unit(1).into());
    for kind in QuantityKind::ALL {
        if v.get(kind.symbol()).is_some() {
            units.insert(kind.symbol().into(), kind.unit().into());
        }
    }
    v["units"] = Value::Object(units);
    emit(&v, format, a.format.pretty)
}

/// The state of an evaluation; missing orders are zero.
pub struct State {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub q3: Vec<f64>,
    pub q4: Vec<f64>,
    /// The v of C(q, q̇) v.
    pub v: Vec<f64>,
}

impl State {
    /// The joint vectors a quantity takes, by their names in the table.
    fn arguments(&self, kind: QuantityKind) -> Option<Vec<&[f64]>> {
        let orders = [
            ("q", &self.q),
            ("qd", &self.qd),
            ("qdd", &self.qdd),
            ("qddd", &self.q3),
            ("qdddd", &self.q4),
            ("v", &self.v),
        ];
        kind.arg_names()
            .iter()
            .map(|a| orders.iter().find(|(n, _)| n == a).map(|(_, v)| v.as_slice()))
            .collect()
    }
}

/// `values` shaped by the quantity's layout (rows of a matrix, planes of c_ijk).
fn shaped(kind: QuantityKind, n: usize, values: &[f64]) -> Value {
    let rows = |v: &[f64]| Value::from(v.chunks(n.max(1)).map(Value::from).collect::<Vec<_>>());
    match kind.layout() {
        Layout::Scalar => values.first().copied().map_or(Value::Null, Value::from),
        Layout::Vector => Value::from(values),
        Layout::Matrix => rows(values),
        Layout::Tensor3 => Value::from(values.chunks((n * n).max(1)).map(rows).collect::<Vec<_>>()),
    }
}

/// Every quantity of the table the state determines, keyed by its symbol: from `evaluate`;
/// a quantity the backend does not compute is left out.
fn table(
    n: usize,
    s: &State,
    evaluate: impl Fn(QuantityKind, &[&[f64]], &mut [f64]) -> Result<(), EvalError>,
) -> Value {
    let mut v = serde_json::Map::new();
    for kind in QuantityKind::ALL {
        let Some(args) = s.arguments(kind) else { continue };
        let mut out = vec![0.0; kind.outputs(n)];
        if evaluate(kind, &args, &mut out).is_ok() {
            v.insert(kind.symbol().into(), shaped(kind, n, &out));
        }
    }
    Value::Object(v)
}

/// `eval` on the compiled or the run-time backend.
struct EvalCommand<'a>(&'a State);

impl RobotCommand for EvalCommand<'_> {
    type Output = (Value, Backend);
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, b: Backend) -> Result<Self::Output, CliError> {
        self.rigid(robot, b)
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, b: Backend) -> Result<Self::Output, CliError> {
        let v = table(N, self.0, |kind, args, out| {
            let arrays: Vec<[f64; N]> = args.iter().map(|a| std::array::from_fn(|k| a[k])).collect();
            let refs: Vec<&[f64; N]> = arrays.iter().collect();
            robot.evaluate(kind, &refs, out)
        });
        Ok((v, b))
    }
}

/// The symbolic expressions, evaluated by the expression pool (no lowering).
fn symbolic(model: &RobotModel, s: &State) -> Result<Value, CliError> {
    let d = Symbolic::derive(model)?;
    let quantities = d.quantities();
    // Each quantity's arguments bind the joint symbols by order (C v's v is its order 2).
    Ok(table(model.dof(), s, |kind, args, out| {
        let q = quantities
            .iter()
            .find(|q| q.kind == kind)
            .ok_or(EvalError::Unavailable(kind))?;
        out.copy_from_slice(&d.pool.eval(&q.roots, &joint_env(args)));
        Ok(())
    }))
}

/// Every quantity at `s` on `backend`, with the backend's name and the joint names.
pub fn evaluate(model: &RobotModel, backend: EvalBackend, s: &State) -> Result<Value, CliError> {
    let (mut v, name) = match backend {
        EvalBackend::Auto => {
            let (v, b) = dispatch(model, BackendChoice::Auto, EvalCommand(s))?;
            (v, b.as_str())
        }
        EvalBackend::Compiled => (dispatch(model, BackendChoice::Compiled, EvalCommand(s))?.0, "compiled"),
        EvalBackend::Runtime => (dispatch(model, BackendChoice::Runtime, EvalCommand(s))?.0, "runtime"),
        EvalBackend::Symbolic => (symbolic(model, s)?, "symbolic"),
        // The numeric reference computes M (CRBA), g and n (RNEA) and U; the rest is left out.
        EvalBackend::Numeric => {
            let numeric = Numeric::new(model.clone());
            (
                table(model.dof(), s, |k, a, o| numeric.evaluate_slices(k, a, o)),
                "numeric",
            )
        }
    };
    v["backend"] = json!(name);
    v["joints"] = json!(model.joint_names());
    Ok(v)
}
