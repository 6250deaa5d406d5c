//! `flexjoint study`: the thesis's chapter 5 end to end, written as tables, figures and a report.

mod figures;
mod plots;
mod report;
mod tables;

use flexjoint_cli::CliError;
use flexjoint_cli::console;
use flexjoint_cli::output::OutputDir;
use flexjoint_cli::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::pair::PairRobot;
use flexjoint_runtime::study::{self, StudyConfig, StudyResult};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::Path;
use std::time::Instant;

/// What the study runs on: a pair of joints (the robot itself for a 2-axis robot), the
/// others locked at `q0`.
pub struct Selection {
    pub pair: (usize, usize),
    pub q0: Vec<f64>,
}

struct StudyCommand<'a> {
    selection: &'a Selection,
    cfg: &'a StudyConfig,
    progress: study::Progress<'a>,
}

impl RobotCommand for StudyCommand<'_> {
    type Output = StudyResult;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<StudyResult, CliError> {
        let q0: [f64; N] = std::array::from_fn(|k| self.selection.q0.get(k).copied().unwrap_or(0.0));
        let (i, j) = self.selection.pair;
        let pair = PairRobot::new(robot, i, j, q0)?;
        Ok(study::run(&pair, self.cfg, self.progress)?)
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<StudyResult, CliError> {
        Err(CliError::NoTable {
            robot: robot.name().into(),
            needs: "the study needs the elastic model",
        })
    }
}

/// Which joints and where the others are locked, from `--pair` and `--q0`.
pub fn selection(model: &RobotModel, pair: Option<&str>, q0: Option<&str>) -> Result<Selection, CliError> {
    let n = model.dof();
    if n < 2 {
        return Err(CliError::Usage(format!(
            "robot '{}' has {n} joint: the decoupling study needs two",
            model.name
        )));
    }
    let pair = match pair {
        Some(p) => flexjoint_cli::numbers::pair(p, n)?,
        None if n == 2 => (0, 1),
        None => {
            return Err(CliError::Usage(format!(
                "robot '{}' has {n} joints: choose the two to study with --pair I,J (1-based; the others are locked at --q0, default zeros)",
                model.name
            )));
        }
    };
    let q0 = match q0 {
        Some(t) => flexjoint_cli::numbers::list("--q0", t, n)?,
        None => vec![0.0; n],
    };
    Ok(Selection { pair, q0 })
}

/// Runs the study and writes it to `out` (see [`OutputDir`]: staged beside it, moved into
/// place at the end, locked against a concurrent study).
pub struct StudyArgs<'a> {
    pub out: &'a Path,
    pub force: bool,
    pub quick: bool,
    pub period: Option<f64>,
    pub pair: Option<&'a str>,
    pub q0: Option<&'a str>,
    pub backend: BackendChoice,
}

pub fn study(model: &RobotModel, a: &StudyArgs<'_>) -> Result<(), CliError> {
    let (out, force, quick, period) = (a.out, a.force, a.quick, a.period);
    let selection = selection(model, a.pair, a.q0)?;
    let mut cfg = if quick {
        StudyConfig::quick()
    } else {
        StudyConfig::thesis()
    };
    if let Some(p) = period {
        if !(p.is_finite() && p > 0.0 && p <= 0.1) {
            return Err(CliError::Usage(format!("--period {p}: a control period in (0, 0.1] s")));
        }
        cfg.period = p;
    }
    let protect: Vec<&Path> = std::iter::once(&model.urdf_path)
        .chain(&model.table_path)
        .filter_map(|p| p.parent())
        .collect();
    let mut dir = OutputDir::create(out, force, &protect)?;
    let start = Instant::now();
    let bar = ProgressBar::with_draw_target(Some(1), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg:24} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let mut progress = |stage: &str, done: usize, total: usize| {
        bar.set_message(stage.to_string());
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let result = dispatch(
        model,
        a.backend,
        StudyCommand {
            selection: &selection,
            cfg: &cfg,
            progress: &mut progress,
        },
    )?;
    let compute = start.elapsed().as_secs_f64();
    let tables = tables::all(&result, &cfg.targets);
    let figures = figures::all(&result);
    bar.set_message("figures");
    bar.set_length(figures.len() as u64);
    let mut svgs = Vec::with_capacity(figures.len());
    for (k, (section, f)) in figures.iter().enumerate() {
        bar.set_position(k as u64);
        let svg = plots::svg(f)?;
        dir.write(&format!("figures/{}.svg", f.name), svg.as_bytes())?;
        // The PNG encoder writes by path: into the staging folder, like every other file.
        plots::png(f, &dir.stage_path(&format!("figures/{}.png", f.name))?)?;
        svgs.push((*section, f.name.clone(), f.title.clone(), svg));
    }
    bar.finish_and_clear();
    for t in &tables {
        dir.write(&format!("tables/{}.csv", t.name), t.csv().as_bytes())?;
    }
    dir.write("metrics.csv", tables::metrics_csv(&result).as_bytes())?;
    let findings = report::findings(&result, &cfg);
    let total = start.elapsed().as_secs_f64();
    let html = report::html(model, &cfg, &result, &tables, &svgs, &findings, compute, total);
    dir.write("report.html", html.as_bytes())?;
    dir.commit()?;
    let mut text = String::new();
    for t in &tables {
        text += &format!("{}\n", t.markdown());
    }
    text += "**Findings**\n\n";
    for f in &findings {
        text += &format!("- {f}\n");
    }
    text += &format!(
        "\nwrote {} ({} tables, {} figures as SVG and PNG, metrics.csv, report.html) in {total:.1} s\n",
        out.display(),
        tables.len(),
        svgs.len()
    );
    console::print(&text)
}
