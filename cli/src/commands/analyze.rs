//! `flexjoint analyze`: interaction metrics (RGA, RGA-number, Gershgorin) of G·D over a
//! frequency grid.

use super::tf::{cplx, transfer};
use crate::args::RobotArg;
use crate::robot::BackendChoice;
use crate::{CliError, console};
use clap::Args;
use flexjoint_runtime::decouple::{Decoupler, Kind};
use flexjoint_runtime::lti::{C64, Output, Tf2};
use flexjoint_runtime::metrics::{gershgorin, log_grid, rga, rga_number};
use nalgebra::DMatrix;
use serde_json::{Value, json};

/// The flags of `analyze`.
#[derive(Args, Debug, Clone)]
pub struct AnalyzeArgs {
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
    /// The decoupler D (default none); metrics are of G·D (Uᵀ G V for SVD).
    #[arg(long, value_enum)]
    pub decoupler: Option<Kind>,
    /// Lowest frequency of the grid [rad/s], > 0.
    #[arg(long, default_value_t = 1e-2, allow_hyphen_values = true, value_parser = crate::numbers::frequency)]
    pub omega_min: f64,
    /// Highest frequency of the grid [rad/s], above --omega-min.
    #[arg(long, default_value_t = 1e4, allow_hyphen_values = true, value_parser = crate::numbers::frequency)]
    pub omega_max: f64,
    /// Points of the log-spaced frequency grid, 2 to 100 000.
    #[arg(long, default_value_t = 61, allow_hyphen_values = true, value_parser = crate::numbers::grid_points)]
    pub points: usize,
    /// CSV instead of JSON (the RGA entries as magnitudes |λ_ij|, the JSON has them complex).
    #[arg(long)]
    pub csv: bool,
    /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
}

pub fn run(a: &AnalyzeArgs, pretty: bool) -> Result<(), CliError> {
    if a.omega_max <= a.omega_min {
        return Err(CliError::Usage(format!(
            "--omega-max {} rad/s must be above --omega-min {} rad/s",
            a.omega_max, a.omega_min
        )));
    }
    let model = a.robot.load()?;
    let (tf, _) = transfer(&model, a.backend, &a.q0, a.pair.as_deref(), a.output)?;
    let (mut v, text) = analyze(&tf, a.decoupler, a.omega_min, a.omega_max, a.points)?;
    if a.csv {
        return console::print(&text);
    }
    v["inputs"] = json!({
        "robot": model.name, "q": a.q0, "pair": a.pair, "output": format!("{:?}", a.output),
        "decoupler": a.decoupler.map_or("none", Kind::name), "omega_min": a.omega_min, "omega_max": a.omega_max, "points": a.points,
    });
    v["units"] = json!({
        "omega": "rad/s", "rga": "complex {re, im}, dimensionless",
        "rga_number": "‖Λ − I‖_sum (Skogestad), dimensionless", "radii": "output unit per N m", "ratios": "dimensionless",
    });
    console::json(&v, pretty)
}

/// Metrics of G·D (Uᵀ G V for SVD) over a log grid: the JSON value and the CSV text.
pub fn analyze(
    tf: &Tf2,
    decoupler: Option<Kind>,
    min: f64,
    max: f64,
    points: usize,
) -> Result<(Value, String), CliError> {
    let design = match decoupler {
        None => Decoupler::None,
        Some(kind) => Decoupler::design(kind, tf).map_err(|source| CliError::Decoupler {
            name: kind.name().into(),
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
    Ok((
        json!({"decoupler": decoupler.map_or("none", Kind::name), "points": rows}),
        text,
    ))
}
