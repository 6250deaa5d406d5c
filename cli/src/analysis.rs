//! `flexjoint tf` (closed-form transfer functions) and `flexjoint analyze` (interaction metrics).

use flexjoint_cli::choices::DecouplerChoice;
use flexjoint_cli::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use flexjoint_cli::{CliError, numbers};
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::decouple::Decoupler;
use flexjoint_runtime::lti::{C64, Output, Tf2};
use flexjoint_runtime::metrics::{gershgorin, log_grid, rga, rga_number};
use nalgebra::DMatrix;
use serde_json::{Value, json};

/// `tf` and `analyze`: the closed form of one pair at one configuration.
struct TransferCommand<'a> {
    q: &'a [f64],
    pair: (usize, usize),
    theta: bool,
}

impl RobotCommand for TransferCommand<'_> {
    type Output = (flexjoint_generated::TransferCoefficients, Backend);
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, b: Backend) -> Result<Self::Output, CliError> {
        let q: [f64; N] = std::array::from_fn(|k| self.q[k]);
        let (i, j) = self.pair;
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
    flexjoint_cli::warn_outside_limits(model, "--q", &q);
    let pair = match pair {
        None => (0, 1),
        Some(p) => numbers::pair(p, n)?,
    };
    let theta = matches!(output, Output::Theta | Output::Thetad);
    let (c, b) = match flexjoint_cli::robot::pair_model(model, pair, &q) {
        None => dispatch(model, backend, TransferCommand { q: &q, pair, theta })?,
        Some(reduced) => dispatch(
            &reduced,
            backend,
            TransferCommand {
                q: &[q[pair.0], q[pair.1]],
                pair: (0, 1),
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
fn cplx(c: C64) -> Value {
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

/// Metrics of G·D (Uᵀ G V for SVD) over a log grid: the JSON value and the CSV text.
pub fn analyze(
    tf: &Tf2,
    decoupler: DecouplerChoice,
    min: f64,
    max: f64,
    points: usize,
) -> Result<(Value, String), CliError> {
    let design = match decoupler.kind() {
        None => Decoupler::None,
        Some(kind) => Decoupler::design(kind, tf).map_err(|source| CliError::Decoupler {
            name: decoupler.name(),
            source,
        })?,
    };
    let grid = log_grid(min, max, points)?;
    let mut rows = Vec::new();
    let mut csv_rows = Vec::new();
    for w in grid {
        let m = design.decoupled(tf, C64::new(0.0, w));
        let g = DMatrix::from_fn(2, 2, |i, j| m[i][j]);
        let l = rga(&g).map_err(|source| CliError::Rga { omega: w, source })?;
        let (radii, ratios) = gershgorin(&g);
        let num = rga_number(&l);
        // A decoupled entry of exactly zero makes a Gershgorin ratio infinite; anything
        // non-finite is refused, in the CSV as in the JSON, naming the frequency.
        let finite = g.iter().all(|c| c.re.is_finite() && c.im.is_finite())
            && l.iter().all(|c| c.re.is_finite() && c.im.is_finite())
            && radii.iter().chain(&ratios).all(|x: &f64| x.is_finite())
            && num.is_finite();
        if !finite {
            return Err(CliError::NonFiniteMetric {
                omega: w,
                g: g.iter().map(|c| [c.re, c.im]).collect(),
            });
        }
        csv_rows.push(
            [
                w,
                l[(0, 0)].norm(),
                l[(0, 1)].norm(),
                l[(1, 0)].norm(),
                l[(1, 1)].norm(),
                num,
                radii[0],
                radii[1],
                ratios[0],
                ratios[1],
            ]
            .map(flexjoint_runtime::csv::Cell::Num)
            .to_vec(),
        );
        rows.push(json!({
            "omega": w,
            "rga": (0..2).map(|i| (0..2).map(|j| cplx(l[(i, j)])).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "rga_number": num,
            "gershgorin_radius": radii,
            "gershgorin_ratio": ratios,
        }));
    }
    let text = flexjoint_runtime::csv::to_string(
        &[
            "omega",
            "rga11_abs",
            "rga12_abs",
            "rga21_abs",
            "rga22_abs",
            "rga_number",
            "radius1",
            "radius2",
            "ratio1",
            "ratio2",
        ],
        csv_rows,
    );
    Ok((json!({"decoupler": decoupler.name(), "points": rows}), text))
}
