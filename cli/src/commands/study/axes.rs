//! `flexjoint study` on every axis of an arm (no `--pair`): the n-axis study's tables, heat
//! maps and report. Everything here renders `flexjoint_study::axes`'s result.

use super::tables::{Table, cell, esc, metrics_csv, txt};
use crate::CliError;
use crate::console;
use crate::output::OutputDir;
use flexjoint_codegen::RobotModel;
use flexjoint_runtime::csv::Cell;
use flexjoint_study::axes::{AxesResult, CouplingMap, HoldsBest, ROUND_OFF, Undecided};
use flexjoint_study::{Actuators, Experiment, num};
use std::fmt::Write as _;

fn table(name: &str, title: &str, header: &[&str], rows: Vec<Vec<(String, Cell)>>) -> Table {
    let mut t = Table::new(name, title, header);
    rows.into_iter().for_each(|r| t.push(r));
    t
}

/// The tables of the n-axis study.
pub fn tables(r: &AxesResult) -> Vec<Table> {
    let tuning = table(
        "axes_tuning",
        "Each axis's PID, tuned on the axis alone (the others held)",
        &[
            "axis",
            "kp",
            "ki",
            "kd",
            "overshoot_pct",
            "settling_time",
            "crossover",
            "meets",
        ],
        r.tuning
            .iter()
            .map(|t| {
                vec![
                    cell(t.axis as f64),
                    cell(t.gains.kp),
                    cell(t.gains.ki),
                    cell(t.gains.kd),
                    cell(t.achieved.overshoot_percent),
                    cell(t.achieved.settling_time),
                    cell(t.achieved.crossover),
                    txt(if t.meets { "yes" } else { "no" }),
                ]
            })
            .collect(),
    );
    let designs = table(
        "axes_designs",
        "The n×n decouplers at q₀ (gravity compensated)",
        &["system", "realizable", "loop scale per axis", "why not"],
        r.designs
            .iter()
            .map(|d| match &d.outcome {
                Ok(ok) => vec![
                    txt(d.system.title()),
                    txt("yes"),
                    txt(&ok.loop_scale.iter().map(|k| num(*k)).collect::<Vec<_>>().join(" ")),
                    txt(""),
                ],
                Err(e) => vec![txt(d.system.title()), txt("no"), txt(""), txt(&e.to_string())],
            })
            .collect(),
    );
    let best = table(
        "axes_holds_best",
        "Which decoupler holds the stationary axes best (mean and largest stationary/moved RMSE)",
        &[
            "actuators",
            "experiment",
            "rank",
            "system",
            "mean_ratio",
            "largest_ratio",
        ],
        r.holds_best
            .iter()
            .flat_map(|h| {
                h.ranking.iter().enumerate().map(move |(k, (s, mean, worst))| {
                    vec![
                        txt(h.actuators.name()),
                        txt(h.experiment.name()),
                        cell((k + 1) as f64),
                        txt(s.title()),
                        cell(*mean),
                        cell(*worst),
                    ]
                })
            })
            .collect(),
    );
    let coupling = table(
        "axes_coupling",
        "Stationary-axis RMSE over the moved axis's, by moved axis",
        &["actuators", "experiment", "system", "moved_axis", "axis", "ratio"],
        r.coupling
            .iter()
            .flat_map(|m| {
                m.ratio.iter().enumerate().flat_map(move |(mv, row)| {
                    row.iter()
                        .enumerate()
                        .filter(move |(a, _)| *a != mv)
                        .map(move |(a, v)| {
                            vec![
                                txt(m.actuators.name()),
                                txt(m.experiment.name()),
                                txt(m.subject.name()),
                                cell((mv + 1) as f64),
                                cell((a + 1) as f64),
                                cell(*v),
                            ]
                        })
                })
            })
            .collect(),
    );
    let interaction = table(
        "axes_interaction",
        "Interaction of the loops' plant (G, or G D) at q₀: RGA-number and largest Gershgorin ratio",
        &["system", "omega", "rga_number", "gershgorin_ratio_max"],
        r.interaction
            .iter()
            .flat_map(|i| {
                i.omega.iter().enumerate().map(move |(k, w)| {
                    vec![
                        txt(i.system.name()),
                        cell(*w),
                        cell(i.rga_number[k]),
                        cell(i.gershgorin[k]),
                    ]
                })
            })
            .collect(),
    );
    vec![tuning, designs, best, coupling, interaction]
}

/// Tables written as CSV only (one line per cell of every map or frequency).
const LONG: [&str; 2] = ["axes_coupling", "axes_interaction"];

/// What a holds-best record says, in one sentence.
pub fn holds_best_text(h: &HoldsBest, joints: usize) -> String {
    let setting = format!("{}, {}", h.experiment.title(), h.actuators.title());
    let scale = match (h.original, h.ranking.first()) {
        (Some(o), Some(first)) if first.1 >= o => {
            format!(
                "; without a decoupler {} — no decoupler does better than none here",
                num(o)
            )
        }
        (Some(o), _) => format!("; without a decoupler {}", num(o)),
        (None, _) => String::new(),
    };
    if let (Some(Undecided::RoundOff), [first, second, ..]) = (h.undecided, h.ranking.as_slice()) {
        return format!(
            "{setting}: inconclusive — {} ({}) and {} ({}) both cancel the coupling to round-off (≤ {}){}.",
            first.0.title(),
            num(first.1),
            second.0.title(),
            num(second.1),
            num(ROUND_OFF),
            scale
        );
    }
    match (h.winner, h.ranking.as_slice()) {
        (Some(w), [first, rest @ ..]) => format!(
            "{setting}: **{}** holds the other {} axes best — their RMSE is {} of the moved axis's on average (largest {}){}{}.",
            w.title(),
            joints - 1,
            num(first.1),
            num(first.2),
            rest.first()
                .map_or(String::new(), |s| format!("; next {} at {}", s.0.title(), num(s.1))),
            scale
        ),
        (None, [first, second, ..]) => format!(
            "{setting}: inconclusive — {} ({}) and {} ({}) are within a factor {} of each other{}.",
            first.0.title(),
            num(first.1),
            second.0.title(),
            num(second.1),
            num(1.1),
            scale
        ),
        _ => format!("{setting}: no decoupler ran every step{scale}."),
    }
}

/// log10 of a ratio mapped to a colour: 1e-12 (or less) light, 1 dark.
fn colour(v: f64) -> String {
    if !v.is_finite() {
        return "#dddddd".into();
    }
    let x = ((v.max(1e-12).log10() + 12.0) / 12.0).clamp(0.0, 1.0);
    // From pale yellow to dark blue.
    let lerp = |a: f64, b: f64| (a + (b - a) * x).round() as u8;
    format!(
        "#{:02x}{:02x}{:02x}",
        lerp(255.0, 8.0),
        lerp(247.0, 48.0),
        lerp(188.0, 107.0)
    )
}

/// A heat map per system of one experiment: rows the moved axis, columns the axis measured.
pub fn heat_map(r: &AxesResult, setting: Actuators, experiment: Experiment) -> String {
    let n = r.joints;
    let cell = 26.0;
    let (panel_w, panel_h) = (cell * n as f64 + 70.0, cell * n as f64 + 70.0);
    let maps: Vec<&CouplingMap> = r
        .coupling
        .iter()
        .filter(|m| m.actuators == setting && m.experiment == experiment)
        .collect();
    let cols = 3;
    let rows = maps.len().div_ceil(cols).max(1);
    let (w, h) = (panel_w * cols as f64, panel_h * rows as f64 + 40.0);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"100%\" role=\"img\" \
         font-family=\"sans-serif\" font-size=\"13\"><title>Stationary-axis RMSE over the moved axis's, {}, {}</title>",
        esc(experiment.title()),
        esc(setting.title())
    );
    for (k, m) in maps.iter().enumerate() {
        let (x0, y0) = (panel_w * (k % cols) as f64 + 40.0, panel_h * (k / cols) as f64 + 30.0);
        let mean = m
            .summary()
            .map_or("a run failed".to_string(), |(mean, _)| format!("mean {}", num(mean)));
        let _ = write!(
            s,
            "<text x=\"{x0}\" y=\"{}\"><tspan font-weight=\"bold\">{}</tspan> · {}</text>",
            y0 - 12.0,
            esc(m.subject.title()),
            esc(&mean)
        );
        for (mv, row) in m.ratio.iter().enumerate() {
            let _ = write!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
                x0 - 4.0,
                y0 + cell * mv as f64 + 17.0,
                mv + 1
            );
            for (a, v) in row.iter().enumerate() {
                let label = if a == mv { "moved".to_string() } else { num(*v) };
                let _ = write!(
                    s,
                    "<rect x=\"{}\" y=\"{}\" width=\"{cell}\" height=\"{cell}\" fill=\"{}\" stroke=\"#fff\"><title>moved {}, axis {}: {}</title></rect>",
                    x0 + cell * a as f64,
                    y0 + cell * mv as f64,
                    if a == mv { "#ffffff".into() } else { colour(*v) },
                    mv + 1,
                    a + 1,
                    esc(&label)
                );
            }
        }
        for a in 0..n {
            let _ = write!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                x0 + cell * a as f64 + cell / 2.0,
                y0 + cell * n as f64 + 14.0,
                a + 1
            );
        }
    }
    let _ = write!(
        s,
        "<text x=\"10\" y=\"{}\">rows: moved axis · columns: axis measured · colour: log₁₀ of the ratio, 1e-12 (pale) to 1 (dark), grey where the run failed; hover for the value</text></svg>",
        h - 10.0
    );
    s
}

/// RGA-number (top) and largest Gershgorin ratio (below) against ω, log-log, per system:
/// one column 700 units wide, so that its 13-unit text stays ≥ 12 px in an 800 px window.
pub fn interaction_plot(r: &AxesResult) -> String {
    const COLOURS: [&str; 6] = ["#0072b2", "#d55e00", "#009e73", "#e69f00", "#cc79a7", "#56b4e9"];
    let (pw, ph, left, top0, gap) = (440.0, 240.0, 56.0, 30.0, 90.0);
    let width = left + pw + 200.0;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {width} {}\" width=\"{width}\" style=\"max-width:100%;height:auto\" role=\"img\" font-family=\"sans-serif\" \
         font-size=\"13\"><title>RGA-number and Gershgorin ratio of each system at q₀</title>",
        2.0 * (ph + gap) + top0
    );
    let decade = |v: f64| v.max(1e-12).log10();
    for (p, (title, pick)) in [("RGA-number ‖Λ − I‖_sum", 0usize), ("largest Gershgorin ratio", 1usize)]
        .into_iter()
        .enumerate()
    {
        let (x0, top) = (left, top0 + p as f64 * (ph + gap));
        let series = |i: &flexjoint_study::axes::Interaction| -> Vec<f64> {
            if pick == 0 {
                i.rga_number.clone()
            } else {
                i.gershgorin.clone()
            }
        };
        let values: Vec<f64> = r
            .interaction
            .iter()
            .flat_map(series)
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let lo = values
            .iter()
            .copied()
            .map(decade)
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(-12.0);
        let hi = values
            .iter()
            .copied()
            .map(decade)
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil()
            .max(lo + 1.0);
        let _ = write!(
            s,
            "<text x=\"{x0}\" y=\"{}\" font-weight=\"bold\">{}</text><rect x=\"{x0}\" y=\"{top}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#999\"/>",
            top - 10.0,
            esc(title)
        );
        let wx = |w: f64| x0 + (w.log10() + 1.0) / 4.0 * pw;
        let vy = |v: f64| top + ph - (decade(v) - lo) / (hi - lo) * ph;
        // At most about eight labelled decades.
        let every = ((hi - lo) / 8.0).ceil().max(1.0) as usize;
        for d in ((lo as i32)..=(hi as i32)).step_by(every) {
            let y = top + ph - (d as f64 - lo) / (hi - lo) * ph;
            let _ = write!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">1e{d}</text>",
                x0 - 4.0,
                y + 4.0
            );
        }
        for d in -1..=3 {
            let _ = write!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">1e{d}</text>",
                wx(10f64.powi(d)),
                top + ph + 16.0
            );
        }
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">ω [rad/s]</text>",
            x0 + pw / 2.0,
            top + ph + 34.0
        );
        for (k, i) in r.interaction.iter().enumerate() {
            let pts: Vec<String> = i
                .omega
                .iter()
                .zip(series(i))
                .filter(|(_, v)| v.is_finite() && *v > 0.0)
                .map(|(w, v)| format!("{:.1},{:.1}", wx(*w), vy(v)))
                .collect();
            let _ = write!(
                s,
                "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" points=\"{}\"/>",
                COLOURS[k % COLOURS.len()],
                pts.join(" ")
            );
        }
    }
    for (k, i) in r.interaction.iter().enumerate() {
        let (x, y) = (left + pw + 14.0, top0 + 18.0 * k as f64 + 10.0);
        let _ = write!(
            s,
            "<line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{}\" stroke-width=\"2\"/><text x=\"{}\" y=\"{}\">{}</text>",
            x + 20.0,
            COLOURS[k % COLOURS.len()],
            x + 26.0,
            y + 4.0,
            esc(i.system.title())
        );
    }
    s.push_str("</svg>");
    s
}

/// Writes the n-axis study into `dir` and returns the console text.
pub fn write(dir: &mut OutputDir, model: &RobotModel, r: &AxesResult, seconds: f64) -> Result<String, CliError> {
    let tables = tables(r);
    for t in &tables {
        dir.write(&format!("tables/{}.csv", t.name), t.csv().as_bytes())?;
    }
    dir.write("metrics.csv", metrics_csv(&r.rows, &model.name).as_bytes())?;
    let settings: Vec<Actuators> = r.config.actuators.clone();
    let mut maps = Vec::new();
    for &a in &settings {
        for e in [Experiment::Lti, Experiment::Nonlinear] {
            let svg = heat_map(r, a, e);
            let name = format!("axes_coupling_{}_{}", e.name(), a.name());
            dir.write(&format!("figures/{name}.svg"), svg.as_bytes())?;
            maps.push((a, e, svg));
        }
    }
    let interaction = interaction_plot(r);
    dir.write("figures/axes_interaction.svg", interaction.as_bytes())?;
    let sentences: Vec<String> = r.holds_best.iter().map(|h| holds_best_text(h, r.joints)).collect();
    let q0 = r.q0.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ");
    let mut html = format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width\">\
         <title>flexjoint n-axis study: {name}</title><style>body{{font-family:sans-serif;max-width:70em;margin:auto;padding:0 1em}}\
         table{{border-collapse:collapse;margin:1em 0;font-size:90%}}td,th{{border:1px solid #ccc;padding:2px 6px}}\
         caption{{text-align:left;font-weight:bold}}</style></head><body>\
         <h1>All {n} axes of {name}</h1><p>Linearized at q₀ = ({q0}) with gravity compensated; every axis stepped \
         by {step} rad in turn while the others hold, on the LTI model and on the nonlinear industrial model, then all \
         axes at once (moved axis 0 in metrics.csv). {runs} rows, {failures} failed runs, {seconds:.1} s.</p><h2>Findings</h2><ul>",
        name = esc(&model.name),
        n = r.joints,
        step = num(r.config.step),
        runs = r.rows.len(),
        failures = r.failures.len(),
    );
    for s in &sentences {
        let _ = write!(html, "<li>{}</li>", esc(s).replace("**", ""));
    }
    html.push_str("</ul><h2>Coupling by moved axis</h2>");
    for (a, e, svg) in &maps {
        let _ = write!(html, "<h3>{}, {}</h3>{svg}", esc(e.title()), esc(a.title()));
    }
    let _ = write!(
        html,
        "<h2>Interaction at q₀</h2><p>The n×n RGA-number and the largest Gershgorin ratio of the plant each system's loops see (G, or G D), linearized at q₀.</p>{interaction}"
    );
    html.push_str("<h2>Tables</h2>");
    for t in tables.iter().filter(|t| !LONG.contains(&t.name.as_str())) {
        html.push_str(&t.html());
    }
    if !r.failures.is_empty() {
        html.push_str("<h2>Failed runs</h2><ul>");
        for f in &r.failures {
            let _ = write!(html, "<li>{}</li>", esc(&f.to_string()));
        }
        html.push_str("</ul>");
    }
    html.push_str("</body></html>\n");
    dir.write("report.html", html.as_bytes())?;
    let mut out = String::new();
    for t in tables.iter().filter(|t| !LONG.contains(&t.name.as_str())) {
        out += &format!("{}\n", t.markdown());
    }
    out += "**Findings**\n\n";
    for s in &sentences {
        out += &format!("- {s}\n");
    }
    for f in &r.failures {
        out += &format!("- failed: {}\n", console::escape(&f.to_string()));
    }
    Ok(out)
}
