//! The self-contained HTML report, rendered from the study crate's typed results, findings
//! and thesis comparison (nothing is computed here).

use super::tables::{Table, num};
use flexjoint_codegen::RobotModel;
use flexjoint_study::findings::{Finding, KeyNumber, ThesisFinding};
use flexjoint_study::thesis::Comparison;
use flexjoint_study::{Experiment, StudyConfig, StudyResult};
use serde_json::json;

/// A finding as one line of text: its statement, with its verdict when it states a claim.
pub fn finding_text(f: &Finding) -> String {
    match f.verdict {
        Some(v) => format!("[{}] {}", v.name(), f.statement),
        None => f.statement.clone(),
    }
}

fn finding_json(f: &Finding) -> serde_json::Value {
    json!({"verdict": f.verdict.map(|v| v.name()), "text": f.statement})
}

/// A figure as the report links it: the file stem, its title and caption, its pixel size.
pub struct Drawn {
    pub section: &'static str,
    pub name: String,
    pub title: String,
    pub guide: Vec<String>,
    pub caption: String,
    pub size: (u32, u32),
    /// Whether a PNG was written beside the SVG.
    pub png: bool,
}

/// What the report is made from.
pub struct Report<'a> {
    pub model: &'a RobotModel,
    pub cfg: &'a StudyConfig,
    pub result: &'a StudyResult,
    pub tables: &'a [Table],
    pub figures: &'a [Drawn],
    pub findings: &'a flexjoint_study::findings::Findings,
    pub key: &'a [KeyNumber],
    pub thesis: &'a [ThesisFinding],
    pub comparison: &'a [Comparison],
    pub robustness: &'a [Finding],
    pub compute: f64,
    pub total: f64,
    /// `--quick`: the report says it is a smoke run.
    pub smoke: bool,
}

/// The report's template (tera): the summary page and the detail pages.
const TEMPLATE: &str = include_str!("report.html.tera");

/// A detail page: its file, title, one-line summary (the summary page's list), intro,
/// findings, tables shown, tables folded (summary line, tables), the figures of `section`.
struct Page {
    file: &'static str,
    title: &'static str,
    summary: String,
    intro: String,
    findings: Vec<serde_json::Value>,
    tables: Vec<String>,
    folded: (&'static str, Vec<String>),
    section: &'static str,
}

impl Page {
    fn new(file: &'static str, title: &'static str, section: &'static str, summary: String, intro: String) -> Self {
        Page {
            file,
            title,
            summary,
            intro,
            findings: Vec::new(),
            tables: Vec::new(),
            folded: ("", Vec::new()),
            section,
        }
    }
}

fn figures_of(figures: &[Drawn], section: &str) -> Vec<serde_json::Value> {
    figures
        .iter()
        .filter(|f| f.section == section)
        .map(|f| json!({"name": f.name, "title": f.title, "caption": f.caption, "width": f.size.0, "height": f.size.1, "png": f.png}))
        .collect()
}

/// The report's pages as (file name, HTML): `report.html`, the summary (settings, key
/// numbers, the thesis comparison, the findings, links), and one page per experiment with
/// its tables and figures (linked files, not inline). Every value is escaped by tera except
/// the tables' HTML, which is built escaped.
pub fn html(rep: &Report<'_>) -> Result<Vec<(String, String)>, tera::Error> {
    let (cfg, r, tables) = (rep.cfg, rep.result, rep.tables);
    let html_of = |prefix: &str| -> Vec<String> {
        tables
            .iter()
            .filter(|t| t.name.starts_with(prefix))
            .map(|t| t.html())
            .collect()
    };
    let t1 = cfg.unit_step();
    let key: Vec<_> = rep
        .key
        .iter()
        .map(|k| {
            let small = |v: f64| if v.abs() < 1e-9 { "< 1e-9".to_string() } else { num(v) };
            json!({
                "experiment": k.experiment.title(),
                "actuators": k.actuators.name(),
                "target": num(k.target),
                "unit": k.target == t1,
                "baseline": k.baseline.title(),
                "baseline_rmse": small(k.baseline_rmse),
                "best_rmse": small(k.best_rmse),
                "best": k.best.title(),
                "cut": if k.best_rmse.abs() < 1e-9 { "round-off".to_string() } else { num(k.cut) },
                "thesis": match (k.thesis_cut, k.thesis_best) {
                    (Some(c), Some(b)) if c > 1e6 => format!("round-off ({})", b.title()),
                    (Some(c), Some(b)) => format!("{} ({})", num(c), b.title()),
                    _ => String::new(),
                },
                "goal": match k.goal_met {
                    Some(true) => "met",
                    Some(false) => "MISSED",
                    None => "",
                },
                "cost": k.cost_ns.map_or(String::new(), num),
            })
        })
        .collect();
    let thesis: Vec<_> = rep
        .thesis
        .iter()
        .map(|t| {
            json!({"says": t.thesis_says, "ideal": t.ideal.name(), "limited": t.limited.name(), "measured": t.measured, "cause": t.measured_cause})
        })
        .collect();
    let opt = |v: Option<f64>| {
        v.map_or(
            "-".to_string(),
            |x| if x.abs() < 1e-9 { "< 1e-9".into() } else { num(x) },
        )
    };
    let unit_cells: Vec<_> = rep
        .comparison
        .iter()
        .filter(|c| {
            let v = &c.thesis;
            v.moved_axis == 1
                && v.axis == 2
                && v.target == t1
                && v.output == flexjoint_runtime::lti::Output::Q
                && matches!(
                    (v.experiment, v.metric),
                    (Experiment::Lti, flexjoint_study::thesis::Metric::Rmse)
                        | (Experiment::Nonlinear, flexjoint_study::thesis::Metric::Rmse)
                        | (Experiment::Nonlinear, flexjoint_study::thesis::Metric::Overshoot)
                )
        })
        .map(|c| {
            json!({
                "table": c.thesis.table, "experiment": c.thesis.experiment.title(), "metric": c.thesis.metric.name(),
                "system": c.thesis.system.title(), "thesis": opt(c.thesis.value), "ideal": opt(c.ideal),
                "limited": opt(c.limited), "ratio": c.ratio_ideal().map_or(String::new(), num),
            })
        })
        .collect();
    let count = |section: &str| rep.figures.iter().filter(|f| f.section == section).count();
    let meeting = r.tuning.iter().filter(|row| row.meets).count();
    let mut loops = Page::new(
        "report-loops.html",
        "Decentralized loops",
        "",
        format!(
            "{} loops tuned per system; {meeting} meet their spec in the discrete loop that runs",
            r.tuning.len()
        ),
        "Each system's loops are tuned at q = 0 on the diagonal of its own open loop: G_ii for the original, ideal and inverted systems, the decoupled diagonal for static, SVD and simplified. Joint position: PID; motor position: cascade position (P) and velocity (PID) loops; velocities: PID; every PID with the derivative on the measurement and the reference weighted by b. A loop meets its specification only when the discrete loop that runs does (and phase margin ≥ 45°, gain margin ≥ 6 dB). Every gain is in tables/tuning.csv.".into(),
    );
    loops.tables = vec![super::tables::tuning_compact(r, cfg).html()];
    let mut lti = Page::new(
        "report-lti.html",
        "LTI experiments",
        "lti",
        format!(
            "the model linearized at q = 0, a step on one axis with the other held: the unit step's tables, every step size folded, {} figures",
            count("lti")
        ),
        "The model linearized at q = 0 (thesis 5.3–5.4): a step on one axis, the other held at 0; plant and decoupler are discretized exactly together, so the decouplers' cancellation is kept while no torque limit acts. Shown: the unit step; steps of 1…5 differ only through saturation (folded below, and in the CSV files). Overshoot is absolute (max|y| − |y_ref|), < 1e-9 where there is none; the held axis's settling band is 2 % of the other axis's step, '-' when it never leaves it.".into(),
    );
    lti.tables = super::tables::lti_unit_step(r, t1).iter().map(|t| t.html()).collect();
    lti.folded = ("Every step size (Tables 5.1–5.6, A.1–A.6)", html_of("lti_"));
    let frequency = Page::new(
        "report-frequency.html",
        "Frequency analysis",
        "frequency",
        format!(
            "Bode diagrams of G and of every decoupled system, the RGA, RGA-number and Gershgorin ratios at q = 0 ({} figures)",
            count("frequency")
        ),
        "Bode diagrams of G_q and of each decoupled system at q = 0, the simplified variants, and three interaction measures of every system's matrix against frequency: the RGA, the RGA-number and the Gershgorin ratios.".into(),
    );
    let mut lpv = Page::new(
        "report-lpv.html",
        "LPV model",
        "lpv",
        format!(
            "M(q) re-evaluated along the move, every decoupler re-designed each cycle: Table 5.7 and {} figures",
            count("lpv")
        ),
        "The linear elastic model with M(q) re-evaluated at the current q; every decoupler re-designed from the closed form G(s, q) every control cycle (checked realizable on a 9 × 9 grid of configurations first), and the same runs on the LTI model at q = 0 with the decouplers frozen there. Each axis is measured from its own step; axis 1's window includes axis 2's step.".into(),
    );
    lpv.tables = html_of("lpv");
    let mut nonlinear = Page::new(
        "report-nonlinear.html",
        "Nonlinear industrial model",
        "nonlinear",
        format!(
            "the full model with friction: Tables 5.8–5.10, the step of axis 2, the controllers' cost, {} figures",
            count("nonlinear")
        ),
        format!(
            "The full model (5.1) with Coriolis, centrifugal, gravity and saturated motor friction; PIDs tuned at q = 0; LPV decouplers re-designed every cycle; and, beyond the thesis (its section 6.2), the feedback-linearization law for this model with friction feedforward and error poles {:?}. The step of axis 2 (targets {} rad) moves M(q); there the simplified and inverted decouplers also run frozen at q = 0.",
            cfg.fl_poles,
            cfg.axis2_targets.iter().map(|t| num(*t)).collect::<Vec<_>>().join(", ")
        ),
    );
    nonlinear.tables = html_of("nonlinear_");
    nonlinear.tables.extend(html_of("controller_cost"));
    let mut pages = vec![loops, lti, frequency, lpv, nonlinear];
    if !r.tracking.is_empty() {
        let mut tracking = Page::new(
            "report-tracking.html",
            "Ramp and sine references",
            "tracking",
            format!(
                "beyond the thesis's steps: axis 1 tracks a ramp and a sine, axis 2 is held ({} figures)",
                count("tracking")
            ),
            "Beyond the thesis's steps: axis 1 tracks a ramp and a sine, axis 2 is held at 0, on the LTI and the nonlinear model.".into(),
        );
        tracking.tables = html_of("tracking");
        pages.push(tracking);
    }
    let on_loop: Vec<&Finding> = rep
        .findings
        .items
        .iter()
        .filter(|f| f.topic == flexjoint_study::findings::Topic::IndustrialLoop)
        .collect();
    if !on_loop.is_empty() {
        let mut industrial = Page::new(
            "report-industrial.html",
            "On the industrial loop",
            "industrial",
            format!(
                "motor encoders, observer, delay, current loop: the controllers ranked there, with and without feedforward ({} findings)",
                on_loop.len()
            ),
            format!(
                "The controller cabinet's loop (docs/loop.md): the controllers read the motor encoders only ({} counts per motor revolution by default, half a count of noise) through a per-joint observer on the linearized elastic joint (poles from {} rad/s), act one control period late, and their torque passes a first-order current loop ({} Hz by default). The baseline a production controller runs is the decentralized loops, gain-scheduled over seven poses of q₂, with the model's inverse-dynamics feedforward of the planned move (Decentralized + FF); the LPV decouplers run on top of it. Every run is in tables/tracking.csv (column loop); each part of the loop alone in tables/loop_parts.csv.",
                num(flexjoint_codegen::table::DEFAULT_ENCODER_COUNTS),
                num(cfg.industrial_loop.observer_bandwidth),
                num(flexjoint_codegen::table::DEFAULT_CURRENT_BANDWIDTH_HZ)
            ),
        );
        industrial.findings = on_loop.into_iter().map(finding_json).collect();
        industrial.tables = html_of("loop_parts");
        industrial.tables.extend(html_of("industrial_steps"));
        industrial.tables.extend(html_of("schedule"));
        pages.push(industrial);
    }
    if !rep.robustness.is_empty() {
        let mut robustness = Page::new(
            "report-robustness.html",
            "Robustness under parameter error",
            "robustness",
            format!(
                "the nominal designs on perturbed plants: verdicts with their intervals, {} figures",
                count("robustness")
            ),
            "The controllers and decouplers designed on the nominal model run on plants whose link masses, centres of mass, inertias, stiffnesses, dampings, rotor inertias, frictions and payload are drawn around the nominal ones (thesis §5.5 and §6.2). Every run is in robustness.csv, every drawn value in robustness_samples.csv, the sweeps in robustness_sensitivity.csv.".into(),
        );
        robustness.findings = rep.robustness.iter().map(finding_json).collect();
        pages.push(robustness);
    }
    let page_list: Vec<_> = pages
        .iter()
        .map(|p| json!({"file": p.file, "title": p.title, "summary": p.summary}))
        .collect();
    let mut t = tera::Tera::default();
    t.autoescape_on(vec!["report.html"]);
    t.add_raw_template("report.html", TEMPLATE)?;
    let mut ctx = tera::Context::new();
    ctx.insert("robot", &rep.model.name);
    ctx.insert("pages", &page_list);
    let mut main = ctx.clone();
    main.insert("main", &true);
    main.insert("page_title", &format!("flexjoint study: {}", rep.model.name));
    main.insert("smoke", &rep.smoke);
    main.insert("period_ms", &num(cfg.period * 1e3));
    main.insert("velocity_filter_ms", &num(cfg.velocity_filter * 1e3));
    main.insert(
        "targets",
        &cfg.targets.iter().map(|t| num(*t)).collect::<Vec<_>>().join(", "),
    );
    main.insert("static_omega", &num(cfg.static_omega));
    main.insert("svd_omega", &num(cfg.svd_omega));
    main.insert(
        "actuators",
        &r.settings()
            .iter()
            .map(|a| a.title())
            .collect::<Vec<_>>()
            .join(" and with "),
    );
    main.insert("goal_rmse", &num(flexjoint_study::findings::NONLINEAR_GOAL.0));
    main.insert("goal_overshoot", &num(flexjoint_study::findings::NONLINEAR_GOAL.1));
    main.insert("compute", &format!("{:.1}", rep.compute));
    main.insert("total", &format!("{:.1}", rep.total));
    main.insert("key", &key);
    main.insert("key_steps", &cfg.targets.len());
    main.insert("thesis", &thesis);
    main.insert("unit_cells", &unit_cells);
    main.insert("comparison_cells", &rep.comparison.len());
    let checks = &rep.findings.checks;
    let holds = |f: &&Finding| f.verdict.map(|v| v.name()) == Some("holds");
    main.insert(
        "checks_line",
        &format!(
            "Structural checks: {} of {} hold.",
            checks.iter().filter(holds).count(),
            checks.len()
        ),
    );
    main.insert(
        "failed_checks",
        &checks
            .iter()
            .filter(|f| !holds(f))
            .map(finding_json)
            .collect::<Vec<_>>(),
    );
    main.insert("checks", &checks.iter().map(finding_json).collect::<Vec<_>>());
    main.insert(
        "findings",
        &rep.findings.items.iter().map(finding_json).collect::<Vec<_>>(),
    );
    main.insert("rows", &r.rows.len());
    let mut csv_files: Vec<String> = tables.iter().map(|t| t.name.clone()).collect();
    csv_files.extend(["thesis_comparison".to_string(), "thesis_findings".to_string()]);
    main.insert("csv_files", &csv_files);
    let mut out = vec![("report.html".to_string(), t.render("report.html", &main)?)];
    for p in &pages {
        let mut c = ctx.clone();
        c.insert("main", &false);
        c.insert("page_title", &format!("{}: {}", rep.model.name, p.title));
        c.insert("title", p.title);
        c.insert("intro", &[&p.intro]);
        c.insert("findings", &p.findings);
        c.insert("tables", &p.tables);
        c.insert("folded_summary", p.folded.0);
        c.insert("folded", &p.folded.1);
        c.insert("figures", &figures_of(rep.figures, p.section));
        // Each kind of figure is explained once, before the figures.
        let mut guides: Vec<&str> = Vec::new();
        for g in rep
            .figures
            .iter()
            .filter(|f| f.section == p.section)
            .flat_map(|f| &f.guide)
        {
            if !g.is_empty() && !guides.contains(&g.as_str()) {
                guides.push(g);
            }
        }
        c.insert("guides", &guides);
        out.push((p.file.to_string(), t.render("report.html", &c)?));
    }
    Ok(out)
}
