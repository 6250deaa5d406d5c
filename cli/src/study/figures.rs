//! The study's figures built from its results.

use super::plots::{Figure, Panel, Series};
use flexjoint_runtime::lti::C64;
use flexjoint_runtime::study::frequency::Mat2;
use flexjoint_runtime::study::{Experiment, OUTPUTS, Scheme, StudyResult, Subject, System, Trace, output_name};

fn db(c: C64) -> f64 {
    20.0 * c.norm().max(1e-300).log10()
}

/// Phase in degrees, unwrapped along the frequency grid.
fn phase(v: &[C64]) -> Vec<f64> {
    flexjoint_runtime::lti::unwrap_degrees(v.iter().map(|c| c.arg().to_degrees()))
}

/// Magnitudes more than `span` dB under the figure's peak (all panels) are drawn at that
/// floor: an exactly cancelled entry is round-off, which would otherwise fill its panel with noise.
fn clamp_floor(panels: &mut [Panel], span: f64) {
    let peak = panels
        .iter()
        .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)))
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    for p in panels.iter_mut() {
        let mut all_under = true;
        for q in p.series.iter_mut().flat_map(|s| s.points.iter_mut()) {
            all_under &= q.1 < peak - span;
            q.1 = q.1.max(peak - span);
        }
        if all_under {
            p.title = format!("{}: cancelled (all under the peak − {span} dB)", p.title);
        }
    }
}

fn entry(m: &[Mat2], i: usize, j: usize) -> Vec<C64> {
    m.iter().map(|g| g[i][j]).collect()
}

fn bode(name: &str, title: &str, omegas: &[f64], curves: &[(String, &[Mat2], usize, bool)], magnitude: bool) -> Figure {
    let mut panels = Vec::new();
    for i in 0..2 {
        for j in 0..2 {
            let series: Vec<Series> = curves
                .iter()
                .map(|(label, m, color, dashed)| {
                    let e = entry(m, i, j);
                    let ys: Vec<f64> = if magnitude {
                        e.iter().map(|c| db(*c)).collect()
                    } else {
                        phase(&e)
                    };
                    Series {
                        name: label.clone(),
                        points: omegas.iter().copied().zip(ys).collect(),
                        color: *color,
                        dashed: *dashed,
                    }
                })
                .collect();
            panels.push(Panel {
                title: format!("entry ({}, {})", i + 1, j + 1),
                x_label: "ω [rad/s]".into(),
                y_label: if magnitude {
                    "|·| [dB]".into()
                } else {
                    "phase [deg]".into()
                },
                log_x: true,
                series,
            });
        }
    }
    let mut title = title.to_string();
    if magnitude {
        clamp_floor(&mut panels, 200.0);
        title.push_str(" (floor: peak − 200 dB)");
    }
    Figure {
        name: name.into(),
        title,
        rows: 2,
        cols: 2,
        panels,
    }
}

/// (label, points, palette index).
type Curve = (String, Vec<(f64, f64)>, usize);

fn step_panel(title: &str, y_label: &str, curves: Vec<Curve>) -> Panel {
    Panel {
        title: title.into(),
        x_label: "t [s]".into(),
        y_label: y_label.into(),
        log_x: false,
        series: curves
            .into_iter()
            .map(|(name, points, color)| Series {
                name,
                points,
                color,
                dashed: false,
            })
            .collect(),
    }
}

/// Two panels (axis 1, axis 2), one curve per (name, title) of `systems` whose trace `pick` finds.
fn step_figure<'a>(
    name: String,
    title: String,
    y_label: &str,
    subjects: &[Subject],
    pick: impl Fn(Subject) -> Option<&'a Trace>,
) -> Figure {
    let panels = (0..2)
        .map(|axis| {
            let curves = subjects
                .iter()
                .enumerate()
                .filter_map(|(k, s)| {
                    pick(*s).map(|t| {
                        (
                            s.title().to_string(),
                            t.t.iter().copied().zip(t.y.iter().map(|y| y[axis])).collect(),
                            k,
                        )
                    })
                })
                .collect();
            step_panel(&format!("axis {}", axis + 1), y_label, curves)
        })
        .collect();
    Figure {
        name,
        title,
        rows: 1,
        cols: 2,
        panels,
    }
}

/// Every figure of the study, in report order: (section, figure).
pub fn all(r: &StudyResult) -> Vec<(&'static str, Figure)> {
    let mut v = Vec::new();
    let systems: Vec<Subject> = System::ALL.map(Subject::from).to_vec();
    for out in OUTPUTS {
        for moved in 1..=2 {
            let pick = |sys: Subject| {
                r.traces.iter().find(|t| {
                    t.experiment == Experiment::Lti && t.output == out && t.system == sys && t.moved_axis == moved
                })
            };
            v.push((
                "lti",
                step_figure(
                    format!("step_lti_{}_axis{moved}", output_name(out)),
                    format!(
                        "LTI: unit step of axis {moved}'s {} reference, the other held at 0",
                        output_name(out)
                    ),
                    output_name(out),
                    &systems,
                    pick,
                ),
            ));
        }
    }
    if let Some(f) = &r.frequency {
        let g = f
            .systems
            .iter()
            .find(|(s, _)| *s == System::Original)
            .map(|(_, m)| m.as_slice());
        if let Some(g) = g {
            for mag in [true, false] {
                v.push((
                    "frequency",
                    bode(
                        &format!("bode_original_{}", if mag { "magnitude" } else { "phase" }),
                        &format!("G_q(jω) at q = 0: {}", if mag { "magnitude" } else { "phase" }),
                        &f.omegas,
                        &[("G".into(), g, 0, false)],
                        mag,
                    ),
                ));
            }
            for (k, (s, m)) in f
                .systems
                .iter()
                .enumerate()
                .filter(|(_, (s, _))| *s != System::Original)
            {
                for mag in [true, false] {
                    v.push((
                        "frequency",
                        bode(
                            &format!("bode_{}_{}", s.name(), if mag { "magnitude" } else { "phase" }),
                            &format!(
                                "{} decoupling at q = 0: G vs the decoupled system ({})",
                                s.title(),
                                if mag { "magnitude" } else { "phase" }
                            ),
                            &f.omegas,
                            &[
                                ("G".into(), g, 0, true),
                                (format!("{} decoupled", s.title()), m.as_slice(), k, false),
                            ],
                            mag,
                        ),
                    ));
                }
            }
        }
        let metric_fig =
            |name: &str, title: &str, data: &[(System, Vec<[f64; 2]>)], labels: [&str; 2], log_y: bool| Figure {
                name: name.into(),
                title: title.into(),
                rows: 1,
                cols: 2,
                panels: (0..2)
                    .map(|e| Panel {
                        title: labels[e].into(),
                        x_label: "ω [rad/s]".into(),
                        y_label: if log_y { "log10".into() } else { "".into() },
                        log_x: true,
                        series: data
                            .iter()
                            .enumerate()
                            .map(|(k, (s, vals))| Series {
                                name: s.title().into(),
                                points: f
                                    .omegas
                                    .iter()
                                    .zip(vals)
                                    .map(|(w, x)| (*w, if log_y { x[e].max(1e-16).log10() } else { x[e] }))
                                    .collect(),
                                color: k,
                                dashed: false,
                            })
                            .collect(),
                    })
                    .collect(),
            };
        v.push((
            "frequency",
            metric_fig(
                "rga",
                "RGA of each system's matrix at q = 0",
                &f.rga,
                ["|λ11|", "|λ12|"],
                false,
            ),
        ));
        v.push((
            "frequency",
            metric_fig(
                "gershgorin",
                "Gershgorin ratios ζ_i = Σ_{j≠i}|G_ij| / |G_ii| at q = 0",
                &f.gershgorin,
                ["log10 ζ1", "log10 ζ2"],
                true,
            ),
        ));
    }
    if let Some(l) = &r.lpv_frequency {
        for (name, data, what) in [
            ("lpv_bode_g", &l.g, "G_q(jω, q)"),
            ("lpv_bode_simplified", &l.simplified, "G_q D_simplified(q)"),
        ] {
            let curves: Vec<(String, &[Mat2], usize, bool)> = data
                .iter()
                .zip(&l.configurations)
                .enumerate()
                .map(|(k, (m, q))| (format!("q = ({:.2}, {:.2})", q[0], q[1]), m.as_slice(), k, false))
                .collect();
            v.push((
                "lpv",
                bode(
                    name,
                    &format!("{what} magnitude along the LPV trajectory"),
                    &l.omegas,
                    &curves,
                    true,
                ),
            ));
        }
    }
    let pick = |e: Experiment, moved: usize| {
        move |sys: Subject| {
            r.traces
                .iter()
                .find(|t| t.experiment == e && t.system == sys && t.moved_axis == moved)
        }
    };
    v.push((
        "lpv",
        step_figure(
            "step_lpv".into(),
            "LPV model: axis 1 and then axis 2 step".into(),
            "q [rad]",
            &systems,
            pick(Experiment::Lpv, 0),
        ),
    ));
    let controllers: Vec<Subject> = Scheme::ALL.map(Subject::from).to_vec();
    v.push((
        "nonlinear",
        step_figure(
            "step_nonlinear".into(),
            "Nonlinear industrial model with friction: unit step on axis 1".into(),
            "q [rad]",
            &controllers,
            pick(Experiment::Nonlinear, 1),
        ),
    ));
    if let Some(t) = r
        .traces
        .iter()
        .find(|t| t.experiment == Experiment::Nonlinear && t.moved_axis == 2)
    {
        v.push((
            "nonlinear",
            step_figure(
                "step_nonlinear_axis2".into(),
                format!(
                    "Nonlinear industrial model with friction: step of axis 2 to {} rad (M(q) changes along the run)",
                    t.target
                ),
                "q [rad]",
                &controllers,
                pick(Experiment::Nonlinear, 2),
            ),
        ));
    }
    v
}
