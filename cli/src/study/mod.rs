//! `flexjoint study`: the thesis's chapter 5 end to end, written as tables, figures and a report.

mod figures;
mod plots;
mod report;
mod tables;

use crate::output::write_new;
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
                result = Some(study::run::<flexjoint_generated::$robot::Robot>(
                    transfers, cfg, progress,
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

/// The output folder must be new or empty, unless `force` (checked before the study runs;
/// nothing is created until it has succeeded, so a failed study leaves nothing behind).
fn check_out(out: &Path, force: bool) -> Result<(), String> {
    if out.exists() {
        if !out.is_dir() {
            return Err(format!("{} exists and is not a folder", out.display()));
        }
        let non_empty = std::fs::read_dir(out)
            .map_err(|e| format!("{}: {e}", out.display()))?
            .next()
            .is_some();
        if non_empty && !force {
            return Err(format!(
                "{} is not empty; pass --force to write into it (files of the same name are replaced)",
                out.display()
            ));
        }
    }
    Ok(())
}

fn create_out(out: &Path) -> Result<(), String> {
    for sub in ["tables", "figures"] {
        let d = out.join(sub);
        std::fs::create_dir_all(&d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    Ok(())
}

pub fn study(model: &RobotModel, out: &Path, force: bool, quick: bool, period: Option<f64>) -> Result<(), String> {
    let mut cfg = if quick {
        StudyConfig::quick()
    } else {
        StudyConfig::thesis()
    };
    if let Some(p) = period {
        if !(p.is_finite() && p > 0.0 && p <= 0.1) {
            return Err(format!("--period {p}: a control period in (0, 0.1] s"));
        }
        cfg.period = p;
    }
    check_out(out, force)?;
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
    create_out(out)?;
    let tables = tables::all(&result, &cfg.targets);
    let figures = figures::all(&result);
    bar.set_message("figures");
    bar.set_length(figures.len() as u64);
    let mut svgs = Vec::with_capacity(figures.len());
    for (k, (section, f)) in figures.iter().enumerate() {
        bar.set_position(k as u64);
        let svg = plots::svg(f)?;
        write_new(&out.join("figures").join(format!("{}.svg", f.name)), &svg, true)?;
        // Through a temporary sibling and a rename, like every other file written (the name
        // keeps its .png ending: the encoder is chosen by it).
        let png = out.join("figures").join(format!("{}.png", f.name));
        let tmp = out
            .join("figures")
            .join(format!(".{}.tmp-{}.png", f.name, std::process::id()));
        plots::png(f, &tmp).inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })?;
        std::fs::rename(&tmp, &png).map_err(|e| format!("{}: {e}", png.display()))?;
        svgs.push((*section, f.name.clone(), f.title.clone(), svg));
    }
    bar.finish_and_clear();
    for t in &tables {
        write_new(&out.join("tables").join(format!("{}.csv", t.name)), &t.csv(), true)?;
    }
    write_new(&out.join("metrics.csv"), &tables::metrics_csv(&result), true)?;
    let findings = report::findings(&result, &cfg);
    let total = start.elapsed().as_secs_f64();
    let html = report::html(model, &cfg, &result, &tables, &svgs, &findings, compute, total);
    write_new(&out.join("report.html"), &html, true)?;
    for t in &tables {
        println!("{}", t.markdown());
    }
    println!("**Findings**\n");
    for f in &findings {
        println!("- {f}");
    }
    println!(
        "\nwrote {} ({} tables, {} figures as SVG and PNG, metrics.csv, report.html) in {total:.1} s",
        out.display(),
        tables.len(),
        svgs.len()
    );
    Ok(())
}
