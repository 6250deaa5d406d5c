//! `flexjoint study`: the thesis's chapter 5 end to end, written as tables, figures and a report.

mod figures;
mod plots;
mod report;
mod robust;
mod tables;

use flexjoint_cli::CliError;
use flexjoint_cli::console;
use flexjoint_cli::output::OutputDir;
use flexjoint_cli::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::pair::PairRobot;
use flexjoint_study::loops::{Designs, design_all};
use flexjoint_study::robustness::{self, PairPlant, RobustnessConfig, RobustnessError, RobustnessResult};
use flexjoint_study::{Actuators, StudyConfig, StudyResult, Transfers};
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
    model: &'a RobotModel,
    selection: &'a Selection,
    cfg: &'a StudyConfig,
    progress: flexjoint_study::Progress<'a>,
    /// The study's experiments (false: the designs only, for `flexjoint robustness`).
    experiments: bool,
    /// The robustness study, when asked for (samples > 0).
    robustness: Option<&'a RobustnessConfig>,
}

/// What a study command computed.
struct Results {
    study: Option<StudyResult>,
    robustness: Option<RobustnessResult>,
}

/// The robustness study's runner: on this thread or on rayon's.
type Robust<'r, P, const N: usize> = &'r dyn Fn(
    &P,
    &RobotModel,
    &PairPlant<N>,
    &Designs,
    &StudyConfig,
    &RobustnessConfig,
) -> Result<RobustnessResult, RobustnessError>;

impl StudyCommand<'_> {
    fn run<'r, R: ElasticDynamics<N>, const N: usize>(
        self,
        robot: &'r R,
        robust: Robust<'_, PairRobot<'r, R, N>, N>,
    ) -> Result<Results, CliError> {
        let q0: [f64; N] = std::array::from_fn(|k| self.selection.q0.get(k).copied().unwrap_or(0.0));
        let (i, j) = self.selection.pair;
        let pair = PairRobot::new(robot, i, j, q0)?;
        let (result, designs) = if self.experiments {
            let r = flexjoint_study::run(&pair, self.cfg, self.progress)?;
            let d = r.designs.clone();
            (Some(r), d)
        } else {
            (self.progress)("designs", 0, 1);
            let d = design_all(&Transfers::new(&pair).map_err(CliError::Study)?, self.cfg)?;
            (None, Some(d))
        };
        let robustness = match (self.robustness, designs) {
            (Some(rc), Some(d)) if rc.samples > 0 => {
                (self.progress)("robustness", 0, 1);
                let plant = PairPlant { pair: [i, j], q0 };
                Some(robust(&pair, self.model, &plant, &d, self.cfg, rc).map_err(CliError::Robustness)?)
            }
            _ => None,
        };
        Ok(Results {
            study: result,
            robustness,
        })
    }
}

impl RobotCommand for StudyCommand<'_> {
    type Output = Results;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Results, CliError> {
        self.run(robot, &|p, m, plant, d, c, rc| robustness::run(p, m, plant, d, c, rc))
    }
    fn elastic_shared<R: ElasticDynamics<N> + Sync, const N: usize>(
        self,
        robot: &R,
        _: Backend,
    ) -> Result<Results, CliError> {
        self.run(robot, &|p, m, plant, d, c, rc| {
            robustness::run_parallel(p, m, plant, d, c, rc)
        })
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Results, CliError> {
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
        Some(t) => flexjoint_cli::numbers::list("--q", t, n)?,
        None => vec![0.0; n],
    };
    flexjoint_cli::warn_outside_limits(model, "--q", &q0);
    Ok(Selection { pair, q0 })
}

/// Runs the study and writes it to `out` (see [`OutputDir`]: staged beside it, moved into
/// place at the end, locked against a concurrent study).
pub struct StudyRun<'a> {
    pub out: &'a Path,
    pub force: bool,
    pub quick: bool,
    pub period: Option<f64>,
    pub actuators: Vec<Actuators>,
    pub pair: Option<&'a str>,
    pub q0: Option<&'a str>,
    pub backend: BackendChoice,
    pub robustness: RobustnessConfig,
    /// The study's experiments too (false: `flexjoint robustness`, the designs only).
    pub experiments: bool,
}

pub fn study(model: &RobotModel, a: &StudyRun<'_>) -> Result<(), CliError> {
    let (out, force, quick, period) = (a.out, a.force, a.quick, a.period);
    if !a.experiments && a.robustness.samples == 0 {
        return Err(CliError::Usage(
            "--samples 0: the robustness study has no sample to run (give --samples N, N ≥ 1)".into(),
        ));
    }
    let selection = selection(model, a.pair, a.q0)?;
    let mut cfg = if quick {
        StudyConfig::quick()
    } else {
        StudyConfig::thesis()
    };
    cfg.actuators = a.actuators.clone();
    if let Some(p) = period {
        cfg.period = p;
    }
    // Every size the settings imply, checked before anything is allocated or written.
    cfg.validate()?;
    // A robot with more joints than the run-time backend takes runs as its pair's model.
    let reduced = flexjoint_cli::robot::pair_model(model, selection.pair, &selection.q0);
    let run_selection = Selection {
        pair: (0, 1),
        q0: vec![selection.q0[selection.pair.0], selection.q0[selection.pair.1]],
    };
    let (run_model, run_selection) = match &reduced {
        Some(m) => (m, &run_selection),
        None => (model, &selection),
    };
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
    // On a terminal a bar; elsewhere (a CI log, a pipe) one plain line per stage.
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let mut stage_shown = String::new();
    let mut progress = |stage: &str, done: usize, total: usize| {
        if !terminal && stage != stage_shown {
            flexjoint_cli::console::note(&format!("{stage} ({:.1} s)", start.elapsed().as_secs_f64()));
            stage_shown = stage.to_string();
        }
        bar.set_message(stage.to_string());
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    progress("loading", 0, 1);
    let results = dispatch(
        run_model,
        a.backend,
        StudyCommand {
            model: run_model,
            selection: run_selection,
            cfg: &cfg,
            progress: &mut progress,
            experiments: a.experiments,
            robustness: Some(&a.robustness),
        },
    )?;
    let compute = start.elapsed().as_secs_f64();
    let robust_figures = results.robustness.as_ref().map(robust::figures).unwrap_or_default();
    let robust_findings = results
        .robustness
        .as_ref()
        .map(flexjoint_study::findings::robustness_findings)
        .unwrap_or_default();
    if let Some(r) = &results.robustness {
        dir.write("robustness.csv", robust::runs_csv(r).as_bytes())?;
        dir.write("robustness_samples.csv", robust::samples_csv(r).as_bytes())?;
        dir.write("robustness_sensitivity.csv", robust::sensitivity_csv(r).as_bytes())?;
    }
    let Some(result) = results.study else {
        // `flexjoint robustness`: its tables, figures and findings only.
        let Some(r) = &results.robustness else {
            bar.finish_and_clear();
            return Err(CliError::Usage(
                "--samples 0: the robustness study has no sample to run (give --samples N, N ≥ 1)".into(),
            ));
        };
        write_figures(&mut dir, &bar, robust_figures.iter().map(|f| ("robustness", f)))?;
        bar.finish_and_clear();
        dir.commit()?;
        let mut text = String::from("**Robustness**\n\n");
        for f in &robust_findings {
            text += &format!("- {}\n", report::finding_text(f));
        }
        text += &format!(
            "\nwrote {} (robustness.csv, robustness_samples.csv, robustness_sensitivity.csv, {} figures; {} samples) in {:.1} s\n",
            out.display(),
            robust_figures.len(),
            r.config.samples,
            start.elapsed().as_secs_f64()
        );
        return console::print(&text);
    };
    let tables = tables::all(&result, &cfg);
    let figures = figures::all(&result, &cfg);
    let svgs = write_figures(
        &mut dir,
        &bar,
        figures
            .iter()
            .map(|(s, f)| (*s, f))
            .chain(robust_figures.iter().map(|f| ("robustness", f))),
    )?;
    bar.finish_and_clear();
    let comparison = flexjoint_study::thesis::comparison(&result);
    let thesis_findings = flexjoint_study::findings::thesis_findings(&result, &cfg, results.robustness.as_ref());
    dir.write(
        "tables/thesis_comparison.csv",
        tables::thesis_comparison_csv(&comparison).as_bytes(),
    )?;
    dir.write(
        "tables/thesis_findings.csv",
        tables::thesis_findings_csv(&thesis_findings).as_bytes(),
    )?;
    for t in &tables {
        dir.write(&format!("tables/{}.csv", t.name), t.csv().as_bytes())?;
    }
    let robot = if model.dof() > 2 {
        format!(
            "{} joints {}-{}",
            model.name,
            selection.pair.0 + 1,
            selection.pair.1 + 1
        )
    } else {
        model.name.clone()
    };
    dir.write("metrics.csv", tables::metrics_csv(&result, &robot).as_bytes())?;
    let findings = flexjoint_study::findings::findings(&result, &cfg);
    let key = flexjoint_study::findings::key_numbers(&result, &cfg);
    let total = start.elapsed().as_secs_f64();
    let html = report::html(&report::Report {
        model,
        cfg: &cfg,
        result: &result,
        tables: &tables,
        svgs: &svgs,
        findings: &findings,
        key: &key,
        thesis: &thesis_findings,
        comparison: &comparison,
        robustness: &robust_findings,
        compute,
        total,
    })
    .map_err(|e| CliError::Report(e.to_string()))?;
    dir.write("report.html", html.as_bytes())?;
    dir.commit()?;
    let mut text = String::new();
    for t in &tables {
        text += &format!("{}\n", t.markdown());
    }
    text += "**Against the thesis**\n\n";
    for t in &thesis_findings {
        text += &format!(
            "- {}: ideal {}, limited {}. {}{}\n",
            t.finding,
            t.ideal.name(),
            t.limited.name(),
            t.measured,
            if t.measured_cause.is_empty() {
                String::new()
            } else {
                format!(" Cause: {}", t.measured_cause)
            }
        );
    }
    text += "\n**Findings**\n\n";
    for f in findings.checks.iter().chain(&findings.items) {
        text += &format!("- {}\n", report::finding_text(f));
    }
    if !robust_findings.is_empty() {
        text += "\n**Robustness**\n\n";
        for f in &robust_findings {
            text += &format!("- {}\n", report::finding_text(f));
        }
    }
    text += &format!(
        "\nwrote {} ({} tables, {} figures as SVG and PNG, metrics.csv, report.html) in {total:.1} s\n",
        out.display(),
        tables.len() + 2,
        svgs.len()
    );
    console::print(&text)
}

/// Writes each figure as SVG and PNG; the SVGs with their section, name and title, for the report.
fn write_figures<'f>(
    dir: &mut OutputDir,
    bar: &ProgressBar,
    figures: impl Iterator<Item = (&'static str, &'f plots::Figure)>,
) -> Result<Vec<(&'static str, String, String, String)>, CliError> {
    let figures: Vec<_> = figures.collect();
    bar.set_message("figures");
    bar.set_length(figures.len() as u64);
    let mut svgs = Vec::with_capacity(figures.len());
    for (k, (section, f)) in figures.into_iter().enumerate() {
        bar.set_position(k as u64);
        let svg = plots::svg(f)?;
        dir.write(&format!("figures/{}.svg", f.name), svg.as_bytes())?;
        dir.write(&format!("figures/{}.png", f.name), &plots::png(f, &svg)?)?;
        svgs.push((section, f.name.clone(), f.title.clone(), svg));
    }
    Ok(svgs)
}
