//! `flexjoint study` and `flexjoint robustness`: the thesis's chapter 5 end to end, written
//! as tables, figures and a report.

mod axes;
mod figures;
mod plots;
mod progress;
mod report;
pub mod robust;
mod tables;

use crate::CliError;
use crate::args::RobotArg;
use crate::choices::{ActuatorChoice, LoopChoice};
use crate::console;
use crate::format::{Format, FormatArgs, choice};
use crate::output::OutputDir;
use crate::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use clap::Args;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::pair::JointPair;
use flexjoint_study::axes::{AxesConfig, AxesResult};
use flexjoint_study::robustness::{Distribution, Parameter, RobustnessConfig};
use flexjoint_study::session::{self, Session, SessionConfig};
use flexjoint_study::{Actuators, StudyConfig};
use progress::Stages;
use serde_json::{Value, json};
use std::path::Path;
use std::path::PathBuf;

/// The flags of `study` and `robustness`.
#[derive(Args, Debug, Clone)]
pub struct StudyArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Output folder (refused when not empty, unless --force; default study-out, or
    /// robustness-out for `robustness`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into a non-empty output folder (files of the same name are replaced).
    #[arg(long)]
    pub force: bool,
    /// A smoke run of a few seconds: unit steps, shorter runs, a coarse tuning grid (16
    /// crossovers × 5 PID shapes × 2 weights: loops may miss specs the full grid meets) and 4
    /// robustness samples.
    #[arg(long)]
    pub quick: bool,
    /// Control period [s], 1e-5 to 0.1 (default 0.001: 1 kHz).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::numbers::study_period)]
    pub period: Option<f64>,
    /// The actuator settings every experiment runs in: ideal (no torque limits, the thesis's
    /// setting), limited (every motor torque clamped to the URDF's effort / k_r, or the
    /// table's torque_max [N m]) or both.
    #[arg(long, value_enum, default_value_t = ActuatorChoice::Both)]
    pub actuators: ActuatorChoice,
    /// The same as --actuators ideal.
    #[arg(long, conflicts_with = "actuators")]
    pub no_limits: bool,
    /// The loops the tracking runs and the loop comparison run in: thesis (exact link
    /// states, no delay, instant torque), industrial (motor encoders and an observer, one
    /// period of delay, the current loop; docs/loop.md) or both. The thesis's own tables are
    /// always in its loop.
    #[arg(long = "loop", value_enum, default_value_t = LoopChoice::Both)]
    pub loops: LoopChoice,
    /// The two joints studied, 1-based (default 1,2); the others are locked at --q0.
    #[arg(long)]
    pub pair: Option<String>,
    /// The configuration q where the other joints are locked, all joints, comma-separated
    /// [rad or m] (default zeros).
    #[arg(long = "q", visible_alias = "q0", allow_hyphen_values = true)]
    pub q0: Option<String>,
    /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime
    /// (the run-time backend runs the robustness samples on one thread).
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    #[command(flatten)]
    pub robustness: RobustnessFlags,
    /// The summary on stdout: table (the tables and findings as Markdown), json or csv
    /// (inputs, the files written, the verdicts and findings); without --format nothing is
    /// printed but the last line on stderr (the results are the files in --out).
    #[command(flatten)]
    pub format: FormatArgs,
}

/// The robustness study's flags (`study` and `robustness`).
#[derive(Args, Debug, Clone)]
pub struct RobustnessFlags {
    /// Perturbed plant samples, on top of the nominal one, 0 to 100 000 (default 200, with
    /// --quick 4; 0 skips the robustness study).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::numbers::samples)]
    pub samples: Option<usize>,
    /// Seed of the random draws (the same seed gives the same samples on any thread count).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The parameter groups varied, comma-separated (default all).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub vary: Vec<Parameter>,
    /// Relative half-ranges overriding the defaults, e.g. `stiffness=0.5,mass=0.05` (a
    /// factor 1 ± range; payload: 0…(1+range)× --payload).
    #[arg(long, value_delimiter = ',', value_parser = parse_range)]
    pub range: Vec<(Parameter, f64)>,
    /// How deviations are drawn.
    #[arg(long, value_enum, default_value_t = Distribution::Uniform)]
    pub distribution: Distribution,
    /// Nominal payload [kg], ≥ 0, at the last link's centre of mass (default 0: none).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = crate::numbers::non_negative)]
    pub payload: f64,
    /// Link-side torque step [N m], ≥ 0, on the stationary axis, halfway through the nonlinear runs' window after the step (default 0: none).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = crate::numbers::non_negative)]
    pub disturbance: f64,
    /// Standard deviation [rad, or m for a prismatic joint], ≥ 0, of white noise on every position measurement (q and θ) (default 0: none).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = crate::numbers::non_negative)]
    pub noise: f64,
    /// Points of each one-at-a-time sensitivity sweep over −range…+range, 0 to 1001 (default 5, with --quick 0; 0: none).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::numbers::sweep_points)]
    pub sweep_points: Option<usize>,
}

fn parse_range(text: &str) -> Result<(Parameter, f64), crate::numbers::FlagError> {
    use clap::ValueEnum;
    let fail = |reason: String| crate::numbers::FlagError::Range {
        text: text.into(),
        reason,
    };
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| fail("expected PARAMETER=RANGE, e.g. stiffness=0.5".into()))?;
    let p =
        Parameter::from_str(name.trim(), true).map_err(|e| fail(format!("`{}`: {e}", crate::console::escape(name))))?;
    let r: f64 = value
        .trim()
        .parse()
        .map_err(|_| fail(format!("`{}` is not a number", crate::console::escape(value))))?;
    let ok = if p == Parameter::Payload {
        (0.0..=1.0).contains(&r)
    } else {
        (0.0..1.0).contains(&r)
    };
    if !ok {
        return Err(fail(format!(
            "the range of {} must be in {} (a factor 1 ± range; payload: 0…(1 + range)× --payload)",
            p.to_possible_value()
                .map_or(String::new(), |v| v.get_name().to_string()),
            if p == Parameter::Payload { "[0, 1]" } else { "[0, 1)" }
        )));
    }
    Ok((p, r))
}

impl RobustnessFlags {
    /// The runtime's configuration: `quick` shortens the defaults.
    pub fn config(&self, quick: bool) -> flexjoint_study::robustness::RobustnessConfig {
        use flexjoint_study::robustness::{Parameter, RobustnessConfig};
        let varied: Vec<Parameter> = if self.vary.is_empty() {
            Parameter::ALL.to_vec()
        } else {
            self.vary.clone()
        };
        let ranges = varied
            .into_iter()
            .map(|p| {
                let r = self
                    .range
                    .iter()
                    .rev()
                    .find(|(q, _)| *q == p)
                    .map_or(p.default_range(), |(_, r)| *r);
                (p, r)
            })
            .collect();
        RobustnessConfig {
            samples: self.samples.unwrap_or(if quick { 4 } else { 200 }),
            seed: self.seed,
            ranges,
            distribution: self.distribution,
            payload: self.payload,
            disturbance: self.disturbance,
            noise: self.noise,
            sweep_points: self.sweep_points.unwrap_or(if quick { 0 } else { 5 }),
        }
    }
}

/// `study` (the experiments and the robustness study) or `robustness` (the latter alone).
pub fn run(a: &StudyArgs, experiments: bool) -> Result<(), CliError> {
    let m = a.robot.load_or(Some("scara2"))?;
    let default = if experiments { "study-out" } else { "robustness-out" };
    let out = a.out.clone().unwrap_or_else(|| std::path::PathBuf::from(default));
    let format = match a.format.format {
        None if a.format.pretty => Some(a.format.resolve(Format::Json)?),
        None => None,
        Some(_) => Some(a.format.resolve(Format::Table)?),
    };
    study(&m, &a.run(&out, experiments), format, a.format.pretty)
}

impl StudyArgs {
    /// The run these flags ask for, written to `out`.
    pub fn run<'a>(&'a self, out: &'a Path, experiments: bool) -> StudyRun<'a> {
        let a = self;
        StudyRun {
            out,
            force: a.force,
            quick: a.quick,
            period: a.period,
            actuators: if a.no_limits {
                vec![flexjoint_study::Actuators::Ideal]
            } else {
                a.actuators.settings()
            },
            loops: a.loops.settings(),
            pair: a.pair.as_deref(),
            q0: a.q0.as_deref(),
            backend: a.backend,
            robustness: a.robustness.config(a.quick),
            experiments,
        }
    }
}

struct StudyCommand<'a> {
    model: &'a RobotModel,
    selection: &'a JointPair,
    cfg: SessionConfig<'a>,
    progress: flexjoint_study::Progress<'a>,
}

impl RobotCommand for StudyCommand<'_> {
    type Output = Session;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Session, CliError> {
        Ok(session::run(
            robot,
            self.model,
            self.selection,
            self.cfg,
            self.progress,
        )?)
    }
    fn elastic_shared<R: ElasticDynamics<N> + Sync, const N: usize>(
        self,
        robot: &R,
        _: Backend,
    ) -> Result<Session, CliError> {
        Ok(session::run_parallel(
            robot,
            self.model,
            self.selection,
            self.cfg,
            self.progress,
        )?)
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Session, CliError> {
        Err(CliError::NoTable {
            robot: robot.name().into(),
            needs: "the study needs the elastic model",
        })
    }
}

/// Which joints and where the others are locked, from `--pair` and `--q0`.
pub fn selection(model: &RobotModel, pair: Option<&str>, q0: Option<&str>) -> Result<JointPair, CliError> {
    let n = model.dof();
    if n < 2 {
        return Err(CliError::Usage(format!(
            "robot '{}' has {n} joint: the decoupling study needs two",
            model.name
        )));
    }
    let pair = match pair {
        Some(p) => crate::numbers::pair(p, n)?,
        None if n == 2 => (0, 1),
        None => {
            return Err(CliError::Usage(format!(
                "robot '{}' has {n} joints: choose the two to study with --pair I,J (1-based; the others are locked at --q0, default zeros)",
                model.name
            )));
        }
    };
    let q0 = match q0 {
        Some(t) => crate::numbers::list("--q", t, n)?,
        None => vec![0.0; n],
    };
    crate::warn_outside_limits(model, "--q", &q0);
    Ok(JointPair::new(pair.0, pair.1, q0)?)
}

/// Runs the study and writes it to `out` (see [`OutputDir`]: staged beside it, moved into
/// place at the end, locked against a concurrent study).
pub struct StudyRun<'a> {
    pub out: &'a Path,
    pub force: bool,
    pub quick: bool,
    pub period: Option<f64>,
    pub actuators: Vec<Actuators>,
    pub loops: Vec<flexjoint_study::LoopSetting>,
    pub pair: Option<&'a str>,
    pub q0: Option<&'a str>,
    pub backend: BackendChoice,
    pub robustness: RobustnessConfig,
    /// The study's experiments too (false: `flexjoint robustness`, the designs only).
    pub experiments: bool,
}

/// What the pair study runs with, from its flags: the settings, the pair, and for a robot
/// with more joints than the run-time backend takes, the pair's own model.
pub struct Prepared {
    pub cfg: StudyConfig,
    pub selection: JointPair,
    pub reduced: Option<RobotModel>,
}

/// The settings of a pair study or robustness run (the CLI's and the Python package's).
pub fn prepare(model: &RobotModel, a: &StudyRun<'_>) -> Result<Prepared, CliError> {
    let selection = selection(model, a.pair, a.q0)?;
    let mut cfg = if a.quick {
        StudyConfig::smoke()
    } else {
        StudyConfig::thesis()
    };
    cfg.actuators = a.actuators.clone();
    cfg.loops = a.loops.clone();
    if let Some(p) = a.period {
        cfg.period = p;
    }
    // Every size the settings imply, checked before anything is allocated or written.
    cfg.validate()?;
    // A robot with more joints than the run-time backend takes runs as its pair's model.
    let reduced = crate::robot::pair_model(model, &selection);
    Ok(Prepared {
        cfg,
        selection,
        reduced,
    })
}

/// The summary in `format` (none: the last line only, on stderr).
fn summary(format: Option<Format>, pretty: bool, markdown: &str, doc: &Value, last: &str) -> Result<(), CliError> {
    match format {
        None => {}
        Some(Format::Table) => console::print(markdown)?,
        Some(f) => crate::format::emit(doc, f, pretty)?,
    }
    console::note(last);
    Ok(())
}

/// The inputs of a study run, typed, and their units.
fn inputs_doc(model: &RobotModel, a: &StudyRun<'_>) -> Result<Value, CliError> {
    let n = model.dof();
    let q = match a.q0 {
        Some(t) => crate::numbers::list("--q", t, n)?,
        None => vec![0.0; n],
    };
    let mut v = json!({
        "robot": model.name, "q": q, "quick": a.quick, "backend": choice(&a.backend),
        "actuators": a.actuators.iter().map(|s| s.name()).collect::<Vec<_>>(),
        "loops": a.loops.iter().map(|s| s.name()).collect::<Vec<_>>(),
        "samples": a.robustness.samples, "seed": a.robustness.seed,
    });
    if let Some(p) = a.pair {
        let (i, j) = crate::numbers::pair(p, n)?;
        v["pair"] = json!([i + 1, j + 1]);
    }
    if let Some(p) = a.period {
        v["period"] = p.into();
    }
    Ok(json!({
        "inputs": v,
        "out": a.out.display().to_string(),
        "units": {"q": "rad (m for prismatic)", "samples": "1", "seed": "1", "pair": "1", "period": "s", "seconds": "s"},
    }))
}

pub fn study(model: &RobotModel, a: &StudyRun<'_>, format: Option<Format>, pretty: bool) -> Result<(), CliError> {
    let (out, force) = (a.out, a.force);
    if !a.experiments && a.robustness.samples == 0 {
        return Err(CliError::Usage(
            "--samples 0: the robustness study has no sample to run (give --samples N, N ≥ 1)".into(),
        ));
    }
    if a.experiments && a.pair.is_none() && model.dof() > 2 {
        return study_axes(model, a, format, pretty);
    }
    let Prepared {
        cfg,
        selection,
        reduced,
    } = prepare(model, a)?;
    let run_selection = selection.reduced();
    let (run_model, run_selection) = match &reduced {
        Some(m) => (m, &run_selection),
        None => (model, &selection),
    };
    let protect: Vec<&Path> = std::iter::once(&model.urdf_path)
        .chain(&model.table_path)
        .filter_map(|p| p.parent())
        .collect();
    let mut dir = OutputDir::create(out, force, &protect)?;
    let mut stages = Stages::new();
    let mut progress = |stage: &str, done: usize, total: usize| stages.update(stage, done, total);
    progress("loading", 0, 1);
    let results = dispatch(
        run_model,
        a.backend,
        StudyCommand {
            model: run_model,
            selection: run_selection,
            cfg: SessionConfig {
                study: &cfg,
                experiments: a.experiments,
                robustness: Some(&a.robustness),
            },
            progress: &mut progress,
        },
    )?;
    let compute = stages.start.elapsed().as_secs_f64();
    let mut doc = inputs_doc(model, a)?;
    let robust_figures = results.robustness.as_ref().map(robust::figures).unwrap_or_default();
    let robust_findings = &results.robustness_findings;
    if let Some(r) = &results.robustness {
        dir.write("robustness.csv", robust::runs_csv(r).as_bytes())?;
        dir.write("robustness_samples.csv", robust::samples_csv(r).as_bytes())?;
        dir.write("robustness_sensitivity.csv", robust::sensitivity_csv(r).as_bytes())?;
    }
    let Some(report) = &results.study else {
        // `flexjoint robustness`: its tables, figures and findings only.
        let Some(r) = &results.robustness else {
            return Err(CliError::Usage(
                "--samples 0: the robustness study has no sample to run (give --samples N, N ≥ 1)".into(),
            ));
        };
        write_figures(
            &mut dir,
            &mut stages,
            a.quick,
            robust_figures.iter().map(|f| ("robustness", f)),
        )?;
        let seconds = stages.finish();
        dir.commit()?;
        let mut text = String::from("**Robustness**\n\n");
        for f in robust_findings {
            text += &format!("- {}\n", report::finding_text(f));
        }
        doc["robustness"] = robust_findings.iter().map(report::finding_text).collect();
        doc["seconds"] = seconds.into();
        let last = format!(
            "wrote {} (robustness.csv, robustness_samples.csv, robustness_sensitivity.csv, {} figures; {} samples) in {seconds:.1} s",
            out.display(),
            robust_figures.len(),
            r.config.samples,
        );
        return summary(format, pretty, &text, &doc, &last);
    };
    let result = &report.result;
    let tables = tables::all(result, &cfg);
    let figures = figures::all(result, &cfg);
    let svgs = write_figures(
        &mut dir,
        &mut stages,
        a.quick,
        figures
            .iter()
            .map(|(s, f)| (*s, f))
            .chain(robust_figures.iter().map(|f| ("robustness", f))),
    )?;
    let (comparison, thesis_findings) = (&report.comparison, &report.thesis_findings);
    dir.write(
        "tables/thesis_comparison.csv",
        tables::thesis_comparison_csv(comparison).as_bytes(),
    )?;
    dir.write(
        "tables/thesis_findings.csv",
        tables::thesis_findings_csv(thesis_findings).as_bytes(),
    )?;
    for t in &tables {
        dir.write(&format!("tables/{}.csv", t.name), t.csv().as_bytes())?;
    }
    let robot = if model.dof() > 2 {
        format!(
            "{} joints {}-{}",
            model.name,
            selection.joints()[0] + 1,
            selection.joints()[1] + 1
        )
    } else {
        model.name.clone()
    };
    let every_row: Vec<_> = result.rows.iter().chain(&result.industrial).cloned().collect();
    dir.write("metrics.csv", tables::metrics_csv(&every_row, &robot).as_bytes())?;
    let (findings, key) = (&report.findings, &report.key_numbers);
    stages.update("report", 0, 1);
    let total = stages.start.elapsed().as_secs_f64();
    let pages = report::html(&report::Report {
        model,
        cfg: &cfg,
        result,
        tables: &tables,
        figures: &svgs,
        findings,
        key,
        thesis: thesis_findings,
        comparison,
        robustness: robust_findings,
        compute,
        total,
        smoke: a.quick,
    })
    .map_err(|e| CliError::Report(e.to_string()))?;
    for (file, html) in &pages {
        dir.write(file, html.as_bytes())?;
    }
    let total = stages.finish();
    dir.commit()?;
    let mut text = String::new();
    for t in &tables {
        text += &format!("{}\n", t.markdown());
    }
    text += "**Against the thesis**\n\n";
    for t in thesis_findings {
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
        for f in robust_findings {
            text += &format!("- {}\n", report::finding_text(f));
        }
    }
    doc["thesis_findings"] = thesis_findings
        .iter()
        .map(|t| {
            json!({
                "finding": t.finding, "verdict_ideal": t.ideal.name(), "verdict_limited": t.limited.name(),
                "measured": t.measured, "cause": t.measured_cause,
            })
        })
        .collect();
    doc["findings"] = findings
        .checks
        .iter()
        .chain(&findings.items)
        .map(report::finding_text)
        .collect();
    doc["robustness"] = robust_findings.iter().map(report::finding_text).collect();
    doc["seconds"] = total.into();
    let last = format!(
        "wrote {} ({} tables, {} figures as SVG{}, metrics.csv, report.html and {} detail pages) in {total:.1} s",
        out.display(),
        tables.len() + 2,
        svgs.len(),
        if a.quick { "" } else { " and PNG" },
        pages.len() - 1
    );
    summary(format, pretty, &text, &doc, &last)
}

/// A figure's SVG text and, unless the run is SVG only, its PNG.
type Rendered = (String, Option<Vec<u8>>);

/// Writes each figure as SVG and, unless `svg_only` (the `--quick` smoke run: PNGs cost a
/// fifth of it), PNG; returns what the report links.
fn write_figures<'f>(
    dir: &mut OutputDir,
    stages: &mut Stages,
    svg_only: bool,
    figures: impl Iterator<Item = (&'static str, &'f plots::Figure)>,
) -> Result<Vec<report::Drawn>, CliError> {
    let figures: Vec<_> = figures.collect();
    let total = figures.len();
    stages.update("figures", 0, total);
    // Rendered on every core (each figure on its own), written in order.
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(total.max(1));
    let chunk = total.div_ceil(threads.max(1)).max(1);
    let rendered: Vec<Result<Rendered, CliError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = figures
            .chunks(chunk)
            .map(|part| {
                scope.spawn(move || {
                    part.iter()
                        .map(|(_, f)| {
                            let svg = plots::svg(f)?;
                            let png = if svg_only { None } else { Some(plots::png(f, &svg)?) };
                            Ok((svg, png))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| {
                h.join()
                    .unwrap_or_else(|_| vec![Err(CliError::Report("a figure's renderer panicked".into()))])
            })
            .collect()
    });
    let mut svgs = Vec::with_capacity(total);
    for (k, ((section, f), r)) in figures.into_iter().zip(rendered).enumerate() {
        stages.update("figures", k, total);
        let (svg, png) = r?;
        dir.write(&format!("figures/{}.svg", f.name), svg.as_bytes())?;
        if let Some(png) = &png {
            dir.write(&format!("figures/{}.png", f.name), png)?;
        }
        svgs.push(report::Drawn {
            section,
            name: f.name.clone(),
            title: f.title.clone(),
            guide: f.guide.clone(),
            caption: f.caption.clone(),
            size: plots::size(f),
            png: png.is_some(),
        });
    }
    Ok(svgs)
}

struct AxesCommand<'a> {
    q0: &'a [f64],
    cfg: &'a AxesConfig,
    progress: flexjoint_study::Progress<'a>,
}

impl RobotCommand for AxesCommand<'_> {
    type Output = AxesResult;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<AxesResult, CliError> {
        Ok(session::run_axes(robot, self.q0, self.cfg, self.progress)?)
    }
    fn elastic_shared<R: ElasticDynamics<N> + Sync, const N: usize>(
        self,
        robot: &R,
        b: Backend,
    ) -> Result<AxesResult, CliError> {
        self.elastic(robot, b)
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<AxesResult, CliError> {
        Err(CliError::NoTable {
            robot: robot.name().into(),
            needs: "the study needs the elastic model",
        })
    }
}

/// `study` without `--pair` on an arm of more than two joints: every axis at once
/// (docs/study.md, "All n axes"). The robustness study stays with `--pair`.
fn study_axes(model: &RobotModel, a: &StudyRun<'_>, format: Option<Format>, pretty: bool) -> Result<(), CliError> {
    let n = model.dof();
    let q0 = match a.q0 {
        Some(t) => crate::numbers::list("--q", t, n)?,
        None => vec![0.0; n],
    };
    crate::warn_outside_limits(model, "--q", &q0);
    let mut base = if a.quick {
        StudyConfig::smoke()
    } else {
        StudyConfig::thesis()
    };
    base.actuators = a.actuators.clone();
    if let Some(p) = a.period {
        base.period = p;
    }
    base.validate()?;
    let cfg = AxesConfig::of(&base, a.quick);
    let protect: Vec<&Path> = std::iter::once(&model.urdf_path)
        .chain(&model.table_path)
        .filter_map(|p| p.parent())
        .collect();
    let mut dir = OutputDir::create(a.out, a.force, &protect)?;
    let mut stages = Stages::new();
    let mut progress = |stage: &str, done: usize, total: usize| stages.update(stage, done, total);
    let result = dispatch(
        model,
        a.backend,
        AxesCommand {
            q0: &q0,
            cfg: &cfg,
            progress: &mut progress,
        },
    )?;
    stages.update("figures and report", 0, 1);
    let mut text = axes::write(&mut dir, model, &result, stages.start.elapsed().as_secs_f64())?;
    let seconds = stages.finish();
    dir.commit()?;
    let mut doc = inputs_doc(model, a)?;
    doc["seconds"] = seconds.into();
    text += "\n";
    let last = format!(
        "wrote {} (5 tables, {} heat maps and the interaction figure, metrics.csv, report.html) in {seconds:.1} s; the robustness study runs on a pair (--pair I,J)",
        a.out.display(),
        2 * cfg.actuators.len()
    );
    summary(format, pretty, &text, &doc, &last)
}
