//! The robustness study rendered: its CSV tables and figures (the numbers, findings and
//! verdicts are the study crate's, see `flexjoint_study::robustness` and `findings`).

use super::plots::{Figure, Panel, Series};
use flexjoint_study::robustness::{Outcome, Parameter, RobustRow, RobustnessResult};
use flexjoint_study::stats::BoxPlot;
use flexjoint_study::{Actuators, Experiment, Scheme, Subject, System};

fn subjects(e: Experiment) -> Vec<Subject> {
    match e {
        Experiment::Nonlinear => Scheme::THESIS.map(Subject::from).to_vec(),
        _ => System::ALL.map(Subject::from).to_vec(),
    }
}

/// `robustness.csv`: one row per axis of every run of every sample, in every setting.
pub fn runs_csv(r: &RobustnessResult) -> String {
    rows_csv(&r.rows)
}

/// The same table of any rows (one sample's, for a distributed sweep that joins them in
/// sample order: the header once, then each sample's rows without theirs).
pub fn rows_csv(rows: &[RobustRow]) -> String {
    let header = [
        "actuators",
        "sample",
        "experiment",
        "system",
        "moved_axis",
        "axis",
        "rmse",
        "overshoot",
        "settling_time",
        "outcome",
    ];
    let rows = rows.iter().map(|row| {
        let m = row.metrics;
        vec![
            row.actuators.name().into(),
            row.sample.into(),
            row.experiment.name().into(),
            row.subject.name().into(),
            row.moved_axis.into(),
            row.axis.into(),
            m.map(|m| m.rmse).into(),
            m.map(|m| m.overshoot).into(),
            m.and_then(|m| m.settling_time).into(),
            row.outcome.name().into(),
        ]
    });
    flexjoint_runtime::csv::to_string(&header, rows)
}

/// `robustness_samples.csv`: every perturbed value of every sample.
pub fn samples_csv(r: &RobustnessResult) -> String {
    let rows = r.perturbed.iter().map(|p| {
        vec![
            p.sample.into(),
            p.item.as_str().into(),
            p.nominal.into(),
            p.value.into(),
        ]
    });
    flexjoint_runtime::csv::to_string(&["sample", "parameter", "nominal", "value"], rows)
}

/// `robustness_sensitivity.csv`: the one-at-a-time sweeps.
pub fn sensitivity_csv(r: &RobustnessResult) -> String {
    let rows = r.sweeps.iter().map(|p| {
        vec![
            p.actuators.name().into(),
            p.parameter.name().into(),
            p.deviation.into(),
            p.experiment.name().into(),
            p.subject.name().into(),
            p.rmse.into(),
            p.outcome.name().into(),
        ]
    });
    flexjoint_runtime::csv::to_string(
        &[
            "actuators",
            "parameter",
            "deviation",
            "experiment",
            "system",
            "stationary_rmse",
            "outcome",
        ],
        rows,
    )
}

/// A horizontal box (quartiles) on category row k (its name on the y axis), its median and
/// whiskers (5 % and 95 %).
fn box_series(k: usize, b: Option<BoxPlot>) -> Vec<Series> {
    let Some(b) = b else { return Vec::new() };
    let (y, w) = (k as f64, 0.3);
    let line = |points: Vec<(f64, f64)>| Series {
        name: String::new(),
        points,
        color: k - 1,
        dashed: false,
    };
    vec![
        line(vec![
            (b.p25, y - w),
            (b.p25, y + w),
            (b.p75, y + w),
            (b.p75, y - w),
            (b.p25, y - w),
        ]),
        line(vec![(b.p50, y - w), (b.p50, y + w)]),
        line(vec![(b.p05, y), (b.p25, y)]),
        line(vec![(b.p75, y), (b.p95, y)]),
    ]
}

/// The box of each perturbed sample's degradation (log10, as the study measures it), or of
/// the moved axis's overshoot, for one subject in one setting.
fn boxes(r: &RobustnessResult, a: Actuators, e: Experiment, s: Subject, degradation: bool) -> Option<BoxPlot> {
    let summary = r
        .summary
        .iter()
        .find(|x| x.actuators == a && x.experiment == e && x.subject == s)?;
    Some(if degradation {
        summary.degradation_box()
    } else {
        summary.overshoot_box()
    })
}

pub fn figures(r: &RobustnessResult) -> Vec<Figure> {
    let n = r.config.samples;
    let settings: Vec<Actuators> = Actuators::ALL
        .into_iter()
        .filter(|a| r.rows.iter().any(|x| x.actuators == *a))
        .collect();
    let mut out = Vec::new();
    for a in &settings {
        for degradation in [true, false] {
            let panels = [Experiment::Lti, Experiment::Nonlinear]
                .into_iter()
                .map(|e| Panel {
                    title: format!(
                        "{} (unit step on axis 1{})",
                        e.title(),
                        if e == Experiment::Lti { ", q" } else { "" }
                    ),
                    x_label: if degradation {
                        "log10 degradation (RMSE / nominal)".into()
                    } else {
                        "moved-axis overshoot [rad]".into()
                    },
                    y_label: String::new(),
                    log_x: false,
                    categories: subjects(e).iter().map(|s| s.title().to_string()).collect(),
                    series: subjects(e)
                        .iter()
                        .enumerate()
                        .flat_map(|(k, s)| box_series(k + 1, boxes(r, *a, e, *s, degradation)))
                        .collect(),
                })
                .collect();
            out.push(Figure::new(
                format!(
                    "robustness_{}_{}",
                    if degradation { "degradation" } else { "overshoot" },
                    a.name()
                ),
                format!(
                    "{} over {n} perturbed plants, {}",
                    if degradation {
                        "Stationary-axis degradation"
                    } else {
                        "Moved-axis overshoot"
                    },
                    a.title()
                ),
                if degradation {
                    "Per system, how much the stationary axis's RMSE grows on the perturbed plants against the same controller on the nominal one (log10: 0 is no change, 1 is ten times); box: quartiles, whiskers: 5 % and 95 %. A box right of 0 is a controller that model error hurts."
                } else {
                    "Per system, the moved axis's overshoot on the perturbed plants; box: quartiles, whiskers: 5 % and 95 %. A wide box is a response that model error changes."
                },
                panels,
            ));
        }
        // Runs that missed their spec or diverged, as bars; none at all is said in the
        // report's findings (and robustness.csv), not drawn as an empty panel.
        let not_ok = |x: &&flexjoint_study::robustness::SubjectSummary| {
            x.count(Outcome::MissedSpec) + x.count(Outcome::Diverged)
        };
        let any_not_ok = r.summary.iter().filter(|x| x.actuators == *a).any(|x| not_ok(&x) > 0);
        let panels = [Experiment::Lti, Experiment::Nonlinear]
            .into_iter()
            .map(|e| {
                let rows: Vec<_> = r
                    .summary
                    .iter()
                    .filter(|x| x.actuators == *a && x.experiment == e)
                    .collect();
                Panel {
                    title: e.title().into(),
                    x_label: "runs not ok [%]".into(),
                    y_label: String::new(),
                    log_x: false,
                    categories: rows.iter().map(|x| x.subject.title().to_string()).collect(),
                    series: rows
                        .iter()
                        .enumerate()
                        .map(|(k, x)| Series {
                            name: String::new(),
                            points: vec![
                                (0.0, (k + 1) as f64),
                                (100.0 * not_ok(x) as f64 / x.runs.max(1) as f64, (k + 1) as f64),
                            ],
                            color: k,
                            dashed: false,
                        })
                        .collect(),
                }
            })
            .collect();
        if any_not_ok {
            out.push(Figure::new(
                format!("robustness_outcomes_{}", a.name()),
                format!(
                    "Runs that missed their specification or diverged over {n} plants, {}",
                    a.title()
                ),
                "Per system, the share of perturbed plants on which the run missed its specification or diverged (bar length).",
                panels,
            ));
        }
        for e in [Experiment::Lti, Experiment::Nonlinear] {
            let groups: Vec<Parameter> = Parameter::ALL
                .into_iter()
                .filter(|p| r.sweeps.iter().any(|s| s.parameter == *p && s.actuators == *a))
                .collect();
            if groups.is_empty() {
                continue;
            }
            let panels = groups
                .iter()
                .map(|&p| Panel {
                    title: p.name().into(),
                    x_label: "deviation [%]".into(),
                    y_label: "log10 stationary RMSE [rad]".into(),
                    log_x: false,
                    categories: Vec::new(),
                    series: subjects(e)
                        .iter()
                        .enumerate()
                        .map(|(k, s)| Series {
                            name: s.title().into(),
                            points: r
                                .sweeps
                                .iter()
                                .filter(|x| {
                                    x.actuators == *a && x.parameter == p && x.experiment == e && x.subject == *s
                                })
                                .filter_map(|x| x.rmse.map(|v| (100.0 * x.deviation, v.max(1e-300).log10())))
                                .collect(),
                            color: k,
                            dashed: false,
                        })
                        .collect(),
                })
                .collect::<Vec<_>>();
            out.push(Figure::new(
                format!("robustness_sensitivity_{}_{}", e.name(), a.name()),
                format!("Sensitivity, {}, {}: each parameter group alone", e.title(), a.title()),
                "One parameter group varied at a time over its range, unit step on axis 1: the stationary axis's RMSE per system. A steep curve is a parameter the controller depends on.",
                panels,
            ));
        }
    }
    out
}
