//! The self-contained HTML report, rendered from the study crate's typed results, findings
//! and thesis comparison (nothing is computed here).

use super::tables::{Table, esc, num};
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

/// What the report is made from.
pub struct Report<'a> {
    pub model: &'a RobotModel,
    pub cfg: &'a StudyConfig,
    pub result: &'a StudyResult,
    pub tables: &'a [Table],
    pub svgs: &'a [(&'a str, String, String, String)],
    pub findings: &'a flexjoint_study::findings::Findings,
    pub key: &'a [KeyNumber],
    pub thesis: &'a [ThesisFinding],
    pub comparison: &'a [Comparison],
    pub robustness: &'a [Finding],
    pub compute: f64,
    pub total: f64,
}

/// The report's template (tera): sections, key numbers, table of contents.
const TEMPLATE: &str = include_str!("report.html.tera");

/// The HTML of each of a section's figures: its SVG inline and a caption that adds the file.
fn figure_html(section_figures: &[&(&str, String, String, String)]) -> Vec<String> {
    section_figures
        .iter()
        .map(|(_, name, title, svg)| {
            let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
            format!(
                "<figure id=\"{n}\" title=\"{t}\">{body}<figcaption>Figure <code>{n}</code>: <a href=\"figures/{n}.svg\">SVG</a>, <a href=\"figures/{n}.png\">PNG</a></figcaption></figure>",
                n = esc(name),
                t = esc(title).replace('"', "&quot;")
            )
        })
        .collect()
}

/// The report, rendered from [`TEMPLATE`]: every value is escaped by tera except the tables'
/// and figures' HTML, which is built escaped.
pub fn html(rep: &Report<'_>) -> Result<String, tera::Error> {
    let (cfg, r, tables) = (rep.cfg, rep.result, rep.tables);
    let html_of = |prefix: &str| -> Vec<String> {
        tables
            .iter()
            .filter(|t| t.name.starts_with(prefix))
            .map(|t| t.html())
            .collect()
    };
    let t1 = cfg.unit_step();
    let unit: Vec<String> = super::tables::lti_unit_step(r, t1).iter().map(|t| t.html()).collect();
    let mut figures = serde_json::Map::new();
    for section in ["lti", "frequency", "lpv", "nonlinear", "robustness"] {
        let of: Vec<_> = rep.svgs.iter().filter(|f| f.0 == section).collect();
        figures.insert(section.into(), json!(figure_html(&of)));
    }
    let key: Vec<_> = rep
        .key
        .iter()
        .map(|k| {
            let small = |v: f64| if v.abs() < 1e-9 { "< 1e-9".to_string() } else { num(v) };
            json!({
                "experiment": k.experiment.title(),
                "actuators": k.actuators.name(),
                "target": num(k.target),
                "baseline": k.baseline.title(),
                "baseline_rmse": small(k.baseline_rmse),
                "best_rmse": small(k.best_rmse),
                "best": k.best.title(),
                "cut": if k.best_rmse.abs() < 1e-9 { "round-off".to_string() } else { format!("{}×", num(k.cut)) },
                "thesis": match (k.thesis_cut, k.thesis_best) {
                    (Some(c), Some(b)) if c > 1e6 => format!("round-off ({})", b.title()),
                    (Some(c), Some(b)) => format!("{}× ({})", num(c), b.title()),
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
    let tuning = super::tables::tuning_compact(r, cfg).html();
    let mut ctx = tera::Context::new();
    ctx.insert("robot", &rep.model.name);
    ctx.insert("period_ms", &num(cfg.period * 1e3));
    ctx.insert("velocity_filter_ms", &num(cfg.velocity_filter * 1e3));
    ctx.insert(
        "targets",
        &cfg.targets.iter().map(|t| num(*t)).collect::<Vec<_>>().join(", "),
    );
    ctx.insert("static_omega", &num(cfg.static_omega));
    ctx.insert("svd_omega", &num(cfg.svd_omega));
    ctx.insert(
        "actuators",
        &r.settings()
            .iter()
            .map(|a| a.title())
            .collect::<Vec<_>>()
            .join(" and with "),
    );
    ctx.insert("goal_rmse", &num(flexjoint_study::findings::NONLINEAR_GOAL.0));
    ctx.insert("goal_overshoot", &num(flexjoint_study::findings::NONLINEAR_GOAL.1));
    ctx.insert("compute", &format!("{:.1}", rep.compute));
    ctx.insert("total", &format!("{:.1}", rep.total));
    ctx.insert("key", &key);
    ctx.insert("thesis", &thesis);
    ctx.insert("unit_cells", &unit_cells);
    ctx.insert("comparison_cells", &rep.comparison.len());
    ctx.insert(
        "checks",
        &rep.findings.checks.iter().map(finding_json).collect::<Vec<_>>(),
    );
    ctx.insert(
        "findings",
        &rep.findings.items.iter().map(finding_json).collect::<Vec<_>>(),
    );
    ctx.insert("tuning", &tuning);
    ctx.insert("lti_unit", &unit);
    ctx.insert("lti_full", &html_of("lti_"));
    ctx.insert("lpv", &html_of("lpv"));
    let mut nonlinear = html_of("nonlinear_");
    nonlinear.extend(html_of("controller_cost"));
    ctx.insert("nonlinear", &nonlinear);
    ctx.insert("tracking", &html_of("tracking").concat());
    ctx.insert(
        "robustness",
        &rep.robustness.iter().map(finding_json).collect::<Vec<_>>(),
    );
    ctx.insert("figures", &figures);
    ctx.insert("fl_poles", &format!("{:?}", cfg.fl_poles));
    ctx.insert(
        "axis2_targets",
        &cfg.axis2_targets.iter().map(|t| num(*t)).collect::<Vec<_>>().join(", "),
    );
    ctx.insert("rows", &r.rows.len());
    let mut csv_files: Vec<String> = tables.iter().map(|t| t.name.clone()).collect();
    csv_files.extend(["thesis_comparison".to_string(), "thesis_findings".to_string()]);
    ctx.insert("csv_files", &csv_files);
    let mut t = tera::Tera::default();
    t.autoescape_on(vec!["report.html"]);
    t.add_raw_template("report.html", TEMPLATE)?;
    t.render("report.html", &ctx)
}
