//! `flexjoint eval`: every rigid quantity at one state, as JSON, from one of four backends.

use flexjoint_cli::CliError;
use flexjoint_cli::args::EvalBackend;
use flexjoint_cli::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use flexjoint_codegen::RobotModel;
use flexjoint_codegen::dynamics::{RigidDynamics as Symbolic, joint_env};
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use serde_json::{Value, json};

/// The state of an evaluation; missing orders are zero.
pub struct State {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub q3: Vec<f64>,
}

fn mat(rows: impl IntoIterator<Item = Vec<f64>>) -> Value {
    Value::from(rows.into_iter().map(Value::from).collect::<Vec<_>>())
}

fn derived<R: RigidDynamics<N>, const N: usize>(robot: &R, s: &State) -> Value {
    let a = |v: &[f64]| -> [f64; N] { std::array::from_fn(|k| v[k]) };
    let (q, qd, qdd, q3) = (a(&s.q), a(&s.qd), a(&s.qdd), a(&s.q3));
    let m2 = |m: [[f64; N]; N]| mat(m.iter().map(|r| r.to_vec()));
    let chr = robot.christoffel(&q);
    json!({
        "M": m2(robot.mass_matrix(&q)),
        "g": robot.gravity_torque(&q).to_vec(),
        "C": m2(robot.coriolis_matrix(&q, &qd)),
        "christoffel": Value::from(chr.iter().map(|p| m2(*p)).collect::<Vec<_>>()),
        "n": robot.nonlinear_effects(&q, &qd).to_vec(),
        "M_dot": m2(robot.mass_matrix_dot(&q, &qd)),
        "M_ddot": m2(robot.mass_matrix_ddot(&q, &qd, &qdd)),
        "n_dot": robot.nonlinear_effects_dot(&q, &qd, &qdd).to_vec(),
        "n_ddot": robot.nonlinear_effects_ddot(&q, &qd, &qdd, &q3).to_vec(),
    })
}

/// `eval` on the compiled or the run-time backend.
struct EvalCommand<'a>(&'a State);

impl RobotCommand for EvalCommand<'_> {
    type Output = (Value, Backend);
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, b: Backend) -> Result<Self::Output, CliError> {
        self.rigid(robot, b)
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, b: Backend) -> Result<Self::Output, CliError> {
        Ok((derived(robot, self.0), b))
    }
}

fn symbolic(model: &RobotModel, s: &State) -> Result<Value, CliError> {
    let d = Symbolic::derive(model)?;
    let n = d.dof;
    let orders: [&[f64]; 4] = [&s.q, &s.qd, &s.qdd, &s.q3];
    let env = joint_env(&orders);
    let p = &d.pool;
    let m2 = |m: &Vec<Vec<flexjoint_codegen::sym::Id>>| mat(m.iter().map(|r| p.eval(r, &env)));
    Ok(json!({
        "M": m2(&d.mass_matrix),
        "g": p.eval(&d.gravity_torque, &env),
        "C": m2(&d.coriolis_matrix),
        "christoffel": Value::from((0..n).map(|i| m2(&d.christoffel[i])).collect::<Vec<_>>()),
        "n": p.eval(&d.nonlinear_effects, &env),
        "M_dot": m2(&d.mass_matrix_dot),
        "M_ddot": m2(&d.mass_matrix_ddot),
        "n_dot": p.eval(&d.nonlinear_effects_dot, &env),
        "n_ddot": p.eval(&d.nonlinear_effects_ddot, &env),
    }))
}

/// The numeric reference computes M (CRBA), g and n (RNEA); the other quantities are null.
fn numeric(model: &RobotModel, s: &State) -> Value {
    use flexjoint_runtime::{crba, rnea};
    let n = model.dof();
    let mut cd = crba::CrbaData::new(model);
    let mut rd = rnea::RneaData::new(model);
    let m = crba::crba(model, &mut cd, &s.q).clone();
    let g = rnea::rnea(model, &mut rd, &s.q, &vec![0.0; n], &vec![0.0; n]).to_vec();
    let nl = rnea::rnea(model, &mut rd, &s.q, &s.qd, &vec![0.0; n]).to_vec();
    json!({
        "M": mat((0..n).map(|i| (0..n).map(|j| m[(i, j)]).collect())),
        "g": g, "C": null, "christoffel": null, "n": nl,
        "M_dot": null, "M_ddot": null, "n_dot": null, "n_ddot": null,
    })
}

pub fn run(model: &RobotModel, backend: EvalBackend, s: &State) -> Result<Value, CliError> {
    let (mut v, name) = match backend {
        EvalBackend::Auto => {
            let (v, b) = dispatch(model, BackendChoice::Auto, EvalCommand(s))?;
            (v, b.as_str())
        }
        EvalBackend::Compiled => (dispatch(model, BackendChoice::Compiled, EvalCommand(s))?.0, "compiled"),
        EvalBackend::Runtime => (dispatch(model, BackendChoice::Runtime, EvalCommand(s))?.0, "runtime"),
        EvalBackend::Symbolic => (symbolic(model, s)?, "symbolic"),
        EvalBackend::Numeric => (numeric(model, s), "numeric"),
    };
    v["backend"] = json!(name);
    v["joints"] = json!(model.joint_names());
    Ok(v)
}
