//! The robustness study rendered: its CSV tables, figures and findings (the numbers and the
//! verdicts are the runtime's, see `flexjoint_study::robustness`).

use super::plots::{Figure, Panel, Series};
use super::tables::num;
use flexjoint_runtime::lti::Output;
use flexjoint_study::robustness::{Parameter, RobustnessResult, ThesisClaim, quantile};
use flexjoint_study::{Experiment, Scheme, Subject, System, output_name};

fn subjects(e: Experiment) -> Vec<Subject> {
    match e {
        Experiment::Nonlinear => Scheme::THESIS.map(Subject::from).to_vec(),
        _ => System::ALL.map(Subject::from).to_vec(),
    }
}

/// `robustness.csv`: one row per axis of every run of every sample.
pub fn runs_csv(r: &RobustnessResult) -> String {
    let header = [
        "sample",
        "experiment",
        "system",
        "moved_axis",
        "axis",
        "rmse",
        "overshoot",
        "settling_time",
        "stable",
    ];
    let rows = r.rows.iter().map(|row| {
        let m = row.metrics;
        vec![
            row.sample.into(),
            row.experiment.name().into(),
            row.subject.name().into(),
            row.moved_axis.into(),
            row.axis.into(),
            m.map(|m| m.rmse).into(),
            m.map(|m| m.overshoot).into(),
            m.and_then(|m| m.settling_time).into(),
            row.metrics.is_some().into(),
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
            p.parameter.name().into(),
            p.deviation.into(),
            p.experiment.name().into(),
            p.subject.name().into(),
            p.rmse.into(),
            p.rmse.is_some().into(),
        ]
    });
    flexjoint_runtime::csv::to_string(
        &[
            "parameter",
            "deviation",
            "experiment",
            "system",
            "stationary_rmse",
            "stable",
        ],
        rows,
    )
}

/// A box (quartiles, named for the legend), its median and whiskers (5 % and 95 %) at x = k.
fn box_series(name: &str, k: usize, values: &[f64]) -> Vec<Series> {
    let (x, w) = (k as f64, 0.3);
    let q = |p| quantile(values, p);
    let (p05, p25, p50, p75, p95) = (q(0.05), q(0.25), q(0.5), q(0.75), q(0.95));
    let line = |name: &str, points: Vec<(f64, f64)>| Series {
        name: name.to_string(),
        points,
        color: k - 1,
        dashed: false,
    };
    vec![
        line(
            name,
            vec![(x - w, p25), (x + w, p25), (x + w, p75), (x - w, p75), (x - w, p25)],
        ),
        line("", vec![(x - w, p50), (x + w, p50)]),
        line("", vec![(x, p05), (x, p25)]),
        line("", vec![(x, p75), (x, p95)]),
    ]
}

/// The stable runs' values of one subject: the stationary axis's RMSE (log10) or the moved
/// axis's overshoot.
fn values(r: &RobustnessResult, e: Experiment, s: Subject, stationary: bool) -> Vec<f64> {
    r.rows
        .iter()
        .filter(|x| {
            x.experiment == e && x.subject == s && x.moved_axis == 1 && x.axis == if stationary { 2 } else { 1 }
        })
        .filter_map(|x| x.metrics)
        .map(|m| {
            if stationary {
                m.rmse.max(1e-300).log10()
            } else {
                m.overshoot
            }
        })
        .collect()
}

pub fn figures(r: &RobustnessResult) -> Vec<Figure> {
    let n = r.config.samples + 1;
    let mut out = Vec::new();
    for stationary in [true, false] {
        let panels = [Experiment::Lti, Experiment::Nonlinear]
            .into_iter()
            .map(|e| Panel {
                title: format!(
                    "{} (unit step on axis 1{})",
                    if e == Experiment::Lti { "LTI" } else { "nonlinear" },
                    if e == Experiment::Lti { ", q" } else { "" }
                ),
                x_label: "system (1 = first in the legend)".into(),
                y_label: if stationary {
                    "log10 stationary-axis RMSE [rad]".into()
                } else {
                    "moved-axis overshoot [rad]".into()
                },
                log_x: false,
                series: subjects(e)
                    .iter()
                    .enumerate()
                    .flat_map(|(k, s)| box_series(s.title(), k + 1, &values(r, e, *s, stationary)))
                    .collect(),
            })
            .collect();
        out.push(Figure {
            name: format!("robustness_{}", if stationary { "coupling" } else { "overshoot" }),
            title: format!(
                "{} over {n} plants (box: quartiles, whiskers: 5–95 %)",
                if stationary {
                    "Stationary-axis RMSE"
                } else {
                    "Moved-axis overshoot"
                }
            ),
            rows: 1,
            cols: 2,
            panels,
        });
    }
    let panels = [Experiment::Lti, Experiment::Nonlinear]
        .into_iter()
        .map(|e| Panel {
            title: if e == Experiment::Lti { "LTI" } else { "nonlinear" }.into(),
            x_label: "system (1 = first in the legend)".into(),
            y_label: "unstable or diverging runs [%]".into(),
            log_x: false,
            series: r
                .summary
                .iter()
                .filter(|x| x.experiment == e)
                .enumerate()
                .map(|(k, x)| Series {
                    name: x.subject.title().into(),
                    points: vec![
                        ((k + 1) as f64, 0.0),
                        ((k + 1) as f64, 100.0 * x.unstable as f64 / x.runs.max(1) as f64),
                    ],
                    color: k,
                    dashed: false,
                })
                .collect(),
        })
        .collect();
    out.push(Figure {
        name: "robustness_unstable".into(),
        title: format!("Unstable or diverging runs over {n} plants"),
        rows: 1,
        cols: 2,
        panels,
    });
    for e in [Experiment::Lti, Experiment::Nonlinear] {
        let groups: Vec<Parameter> = Parameter::ALL
            .into_iter()
            .filter(|p| r.sweeps.iter().any(|s| s.parameter == *p))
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
                series: subjects(e)
                    .iter()
                    .enumerate()
                    .map(|(k, s)| Series {
                        name: s.title().into(),
                        points: r
                            .sweeps
                            .iter()
                            .filter(|x| x.parameter == p && x.experiment == e && x.subject == *s)
                            .filter_map(|x| x.rmse.map(|v| (100.0 * x.deviation, v.max(1e-300).log10())))
                            .collect(),
                        color: k,
                        dashed: false,
                    })
                    .collect(),
            })
            .collect::<Vec<_>>();
        let cols = 2;
        out.push(Figure {
            name: format!("robustness_sensitivity_{}", e.name()),
            title: format!(
                "Sensitivity, {}: each parameter group alone, unit step on axis 1",
                if e == Experiment::Lti { "LTI" } else { "nonlinear" }
            ),
            rows: panels.len().div_ceil(cols),
            cols,
            panels,
        });
    }
    out
}

/// The findings, in words, from the runtime's summary and verdicts.
/// The robustness line of the key numbers: (plants, least degraded decoupler, its coupling).
pub fn key_number(r: &RobustnessResult) -> Option<(usize, String, String)> {
    let best = r.least_degraded?;
    let x = r
        .summary
        .iter()
        .find(|x| x.experiment == Experiment::Lti && x.subject == Subject::System(best))?;
    Some((
        r.config.samples,
        best.title().to_string(),
        format!(
            "LTI stationary-axis RMSE relative to the original loops: median {}, 90th percentile {}; unstable {} of {}",
            num(x.coupling_median),
            num(x.coupling_p90),
            x.unstable,
            x.runs
        ),
    ))
}

pub fn findings(r: &RobustnessResult) -> Vec<String> {
    let c = &r.config;
    let varied: Vec<String> = c
        .ranges
        .iter()
        .filter(|(p, _)| *p != Parameter::Payload || c.payload > 0.0)
        .map(|(p, range)| match p {
            Parameter::Payload => format!("payload {} kg × (1 ± {range})", c.payload),
            _ => format!("{} ±{:.0} %", p.name(), 100.0 * range),
        })
        .collect();
    let mut v = vec![format!(
        "Robustness: {} perturbed plants and the nominal one (seed {}, {:?} draws of {}), controllers and decouplers \
         designed on the nominal model{}{}.",
        c.samples,
        c.seed,
        c.distribution,
        varied.join(", "),
        if c.disturbance > 0.0 {
            format!(", a {} N m link-side torque step on the stationary axis", c.disturbance)
        } else {
            String::new()
        },
        if c.noise > 0.0 {
            format!(", position noise σ = {}", c.noise)
        } else {
            String::new()
        }
    )];
    for e in [Experiment::Lti, Experiment::Nonlinear] {
        let base = if e == Experiment::Lti {
            "original"
        } else {
            "decentralized"
        };
        let parts: Vec<String> = r
            .summary
            .iter()
            .filter(|x| x.experiment == e)
            .map(|x| {
                format!(
                    "{}: median {} (90 % {}), unstable {} of {}",
                    x.subject.title(),
                    num(x.coupling_median),
                    num(x.coupling_p90),
                    x.unstable,
                    x.runs
                )
            })
            .collect();
        v.push(format!(
            "Robustness, {} ({}): stationary-axis RMSE relative to the {base} loops of the same plant — {}.",
            if e == Experiment::Lti { "LTI" } else { "nonlinear" },
            if e == Experiment::Lti {
                format!("{} unit steps", output_name(Output::Q))
            } else {
                "unit step on axis 1".into()
            },
            parts.join("; ")
        ));
    }
    if let Some(s) = r.least_degraded {
        v.push(format!(
            "Robustness: of the decouplers, {} keeps the stationary axis best under parameter error (lowest 90th percentile, LTI).",
            s.title()
        ));
    }
    v.push(match r.claim {
        ThesisClaim::Holds => "The thesis's claim (§5.5: ideal decoupling is very sensitive to model error, simplified the best trade-off) holds on this robot: simplified degrades no more than ideal and goes unstable no more often.".into(),
        ThesisClaim::Fails => "The thesis's claim (§5.5: ideal decoupling is very sensitive to model error, simplified the best trade-off) does NOT hold on this robot: ideal keeps the stationary axis better than simplified under these perturbations.".into(),
        ThesisClaim::Undecided => "The thesis's robustness claim (§5.5) cannot be decided: too few stable samples.".into(),
    });
    v
}
