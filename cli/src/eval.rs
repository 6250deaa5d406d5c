//! `flexjoint eval`: every rigid quantity at one state, as JSON, from one of three backends.

use flexjoint_cli::CliError;
use flexjoint_codegen::RobotModel;
use flexjoint_codegen::dynamics::{RigidDynamics as Symbolic, joint_env};
use flexjoint_generated::RigidDynamics;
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

fn generated<R: RigidDynamics<N> + Default, const N: usize>(s: &State) -> Value {
    let a = |v: &[f64]| -> [f64; N] { std::array::from_fn(|k| v[k]) };
    let (q, qd, qdd, q3) = (a(&s.q), a(&s.qd), a(&s.qdd), a(&s.q3));
    let m2 = |m: [[f64; N]; N]| mat(m.iter().map(|r| r.to_vec()));
    let chr = R::default().christoffel(&q);
    json!({
        "M": m2(R::default().mass_matrix(&q)),
        "g": R::default().gravity_torque(&q).to_vec(),
        "C": m2(R::default().coriolis_matrix(&q, &qd)),
        "christoffel": Value::from(chr.iter().map(|p| m2(*p)).collect::<Vec<_>>()),
        "n": R::default().nonlinear_effects(&q, &qd).to_vec(),
        "M_dot": m2(R::default().mass_matrix_dot(&q, &qd)),
        "M_ddot": m2(R::default().mass_matrix_ddot(&q, &qd, &qdd)),
        "n_dot": R::default().nonlinear_effects_dot(&q, &qd, &qdd).to_vec(),
        "n_ddot": R::default().nonlinear_effects_ddot(&q, &qd, &qdd, &q3).to_vec(),
    })
}

fn try_generated(model: &RobotModel, s: &State) -> Result<Value, String> {
    macro_rules! dispatch {
        ($robot:ident, $n:expr) => {
            if model.name == stringify!($robot) {
                flexjoint_cli::check_current(model, flexjoint_generated::$robot::MODEL_FINGERPRINT)?;
                return Ok(generated::<flexjoint_generated::$robot::Robot, $n>(s));
            }
        };
    }
    flexjoint_generated::for_each_builtin_robot!(dispatch);
    Err(format!(
        "robot '{}' has no built-in generated code; use --backend symbolic (or numeric)",
        model.name
    ))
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

pub fn run(model: &RobotModel, backend: &str, s: &State) -> Result<Value, CliError> {
    let mut v = match backend {
        "generated" => try_generated(model, s)?,
        "symbolic" => symbolic(model, s)?,
        "numeric" => numeric(model, s),
        other => return Err(format!("unknown backend '{other}' (generated, symbolic, numeric)").into()),
    };
    v["joints"] = json!(model.joint_names());
    Ok(v)
}
