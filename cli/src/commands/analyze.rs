//! `flexjoint analyze`: interaction metrics (RGA, RGA-number, Gershgorin) of G·D over a
//! frequency grid.

use super::tf::{cplx, output_unit, pair_inputs, transfer};
use crate::CliError;
use crate::args::RobotArg;
use crate::format::{Format, FormatArgs, choice, emit};
use crate::robot::BackendChoice;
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
    /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    #[command(flatten)]
    pub format: FormatArgs,
}

pub fn run(a: &AnalyzeArgs) -> Result<(), CliError> {
    let format = a.format.resolve(Format::Json)?;
    if a.omega_max <= a.omega_min {
        return Err(CliError::Usage(format!(
            "--omega-max {} rad/s must be above --omega-min {} rad/s",
            a.omega_max, a.omega_min
        )));
    }
    let model = a.robot.load()?;
    let (tf, used) = transfer(&model, a.backend, &a.q0, a.pair.as_deref(), a.output)?;
    let mut v = analyze(&tf, a.decoupler, a.omega_min, a.omega_max, a.points)?;
    v["backend"] = used.as_str().into();
    let mut inputs = pair_inputs(&model, &a.q0, a.pair.as_deref(), a.output)?;
    inputs["decoupler"] = a.decoupler.as_ref().map_or("none".into(), choice);
    inputs["omega_min"] = a.omega_min.into();
    inputs["omega_max"] = a.omega_max.into();
    inputs["points"] = a.points.into();
    v["inputs"] = inputs;
    v["units"] = json!({
        "q": "rad (m for prismatic)", "pair": "1 (joint numbers)", "omega_min": "rad/s", "omega_max": "rad/s", "points": "1",
        "points.omega": "rad/s", "points.rga": "1 (complex)", "points.rga_number": "1 (‖Λ − I‖_sum, Skogestad)",
        "points.gershgorin_radius": output_unit(a.output), "points.gershgorin_ratio": "1",
    });
    emit(&v, format, a.format.pretty)
}

/// Metrics of G·D (Uᵀ G V for SVD) over a log grid.
pub fn analyze(tf: &Tf2, decoupler: Option<Kind>, min: f64, max: f64, points: usize) -> Result<Value, CliError> {
    let design = match decoupler {
        None => Decoupler::None,
        Some(kind) => Decoupler::design(kind, tf).map_err(|source| CliError::Decoupler {
            name: kind.name().into(),
            source,
        })?,
    };
    let grid = log_grid(min, max, points)?;
    let mut rows = Vec::new();
    for w in grid {
        let m = design.decoupled(tf, C64::new(0.0, w));
        let g = DMatrix::from_fn(2, 2, |i, j| m[i][j]);
        let l = rga(&g).map_err(|source| CliError::Rga { omega: w, source })?;
        let (radii, ratios) = gershgorin(&g);
        let num = rga_number(&l);
        // A decoupled entry of exactly zero makes a Gershgorin ratio infinite; anything
        // non-finite is refused, naming the frequency.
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
        rows.push(json!({
            "omega": w,
            "rga": (0..2).map(|i| (0..2).map(|j| cplx(l[(i, j)])).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "rga_number": num,
            "gershgorin_radius": radii,
            "gershgorin_ratio": ratios,
        }));
    }
    Ok(json!({"decoupler": decoupler.map_or("none", Kind::name), "points": rows}))
}
