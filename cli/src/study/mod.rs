//! `flexjoint study`: the thesis's chapter 5 end to end, written as tables, figures and a report.

mod figures;
mod plots;
mod report;
mod tables;

use flexjoint_cli::CliError;
use flexjoint_cli::console;
use flexjoint_cli::output::OutputDir;
use flexjoint_codegen::RobotModel;
use flexjoint_runtime::study::{self, StudyConfig, StudyResult};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::Path;
use std::time::Instant;

/// Runs the study for a built-in 2-axis robot with its generated closed forms.
fn run_builtin(model: &RobotModel, cfg: &StudyConfig, progress: study::Progress<'_>) -> Result<StudyResult, String> {
    model.require_transmissions()?;
    if model.dof() != 2 {
        return Err(format!(
            "robot '{}' has {} joints: the decoupling study needs a 2-axis robot (scara2, rr_vertical)",
            model.name,
            model.dof()
        ));
    }
    let mut result = None;
    macro_rules! one {
        ($robot:ident, 2) => {
            if model.name == stringify!($robot) {
                flexjoint_cli::check_current(model, flexjoint_generated::$robot::MODEL_FINGERPRINT)?;
                let transfers = flexjoint_runtime::transfers!(flexjoint_generated::$robot);
                result = Some(study::run(
                    &flexjoint_generated::$robot::Robot,
                    transfers,
                    cfg,
                    progress,
                )?);
            }
        };
        ($robot:ident, $n:literal) => {};
    }
    flexjoint_generated::for_each_builtin_robot!(one);
    result.ok_or_else(|| {
        format!(
            "robot '{}' has no built-in generated code: add its folder to robot-descriptions/ and rebuild",
            model.name
        )
    })
}

/// Runs the study and writes it to `out` (see [`OutputDir`]: staged beside it, moved into
/// place at the end, locked against a concurrent study).
pub fn study(model: &RobotModel, out: &Path, force: bool, quick: bool, period: Option<f64>) -> Result<(), CliError> {
    let mut cfg = if quick {
        StudyConfig::quick()
    } else {
        StudyConfig::thesis()
    };
    if let Some(p) = period {
        if !(p.is_finite() && p > 0.0 && p <= 0.1) {
            return Err(format!("--period {p}: a control period in (0, 0.1] s").into());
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
            .map_err(|e| e.to_string())?
            .progress_chars("=> "),
    );
    let mut progress = |stage: &str, done: usize, total: usize| {
        bar.set_message(stage.to_string());
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let result = run_builtin(model, &cfg, &mut progress)?;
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
