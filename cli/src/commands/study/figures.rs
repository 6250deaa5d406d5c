//! The study's figures built from its results.

use super::plots::{Figure, Panel, Series};
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::trajectory::Profile;
use flexjoint_study::findings::profile_name;
use flexjoint_study::frequency::{self, Mat2};
use flexjoint_study::{
    Actuators, Experiment, OUTPUTS, Scheme, StudyConfig, StudyResult, Subject, System, Trace, num, output_name,
};

/// Magnitudes more than `span` dB under the figure's peak (all panels) are not drawn (an
/// exactly cancelled entry is round-off, which would otherwise fill its panel with noise); the
/// floor is drawn as a grey dashed line over the frequencies where a curve went under it, and
/// a panel left without data is dropped by [`Figure::new`], which says so in the caption.
fn clamp_floor(panels: &mut [Panel], span: f64) {
    let peak = panels
        .iter()
        .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)))
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let floor = peak - span;
    for p in panels.iter_mut() {
        let (mut under, mut kept) = ((f64::INFINITY, f64::NEG_INFINITY), false);
        for q in p.series.iter_mut().flat_map(|s| s.points.iter_mut()) {
            if q.1 < floor {
                under = (under.0.min(q.0), under.1.max(q.0));
                q.1 = f64::NAN;
            } else if q.1.is_finite() {
                kept = true;
            }
        }
        if kept && under.0 <= under.1 {
            p.series.push(Series {
                name: format!("floor: peak − {span} dB"),
                points: vec![(under.0, floor), (under.1, floor)],
                color: 7,
                dashed: true,
            });
        }
    }
}

fn bode(
    name: &str,
    title: &str,
    guide: &str,
    omegas: &[f64],
    curves: &[(String, &[Mat2], usize, bool)],
    magnitude: bool,
) -> Figure {
    let mut panels = Vec::new();
    let data: Vec<_> = curves.iter().map(|(_, m, _, _)| frequency::bode(m)).collect();
    for i in 0..2 {
        for j in 0..2 {
            let series: Vec<Series> = curves
                .iter()
                .zip(&data)
                .map(|((label, _, color, dashed), b)| {
                    let e = &b[i][j];
                    // A cancelled entry is drawn absent, and named so.
                    let cancelled = e.cancelled;
                    let ys: Vec<f64> = if cancelled {
                        Vec::new()
                    } else if magnitude {
                        e.magnitude_db.clone()
                    } else {
                        e.phase_deg.clone()
                    };
                    Series {
                        name: if cancelled {
                            format!("{label}: cancelled")
                        } else {
                            label.clone()
                        },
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
                categories: Vec::new(),
                series,
            });
        }
    }
    if magnitude {
        clamp_floor(&mut panels, 200.0);
    }
    let mut f = Figure::new(name, title, guide, panels);
    if magnitude {
        f.guide.push("Bode magnitudes more than 200 dB under the figure's peak (round-off of a cancelled entry) are not drawn; the grey dashed line marks that floor where a curve reaches it.".into());
    }
    f
}

/// (label, points, palette index).
fn step_panel_series(title: &str, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        x_label: "t [s]".into(),
        y_label: y_label.into(),
        log_x: false,
        categories: Vec::new(),
        series,
    }
}

/// Two panels (axis 1, axis 2), one curve per (name, title) of `systems` whose trace `pick` finds.
fn step_figure<'a>(
    name: String,
    title: String,
    guide: &str,
    y_label: &str,
    subjects: &[Subject],
    pick: impl Fn(Subject) -> Option<&'a Trace>,
    zoom: Option<f64>,
) -> Figure {
    let mut panels: Vec<Panel> = (0..2)
        .map(|axis| {
            let curves = subjects
                .iter()
                .enumerate()
                .filter_map(|(k, s)| {
                    pick(*s).map(|t| Series {
                        name: s.title().to_string(),
                        points: t.t.iter().copied().zip(t.y.iter().map(|y| y[axis])).collect(),
                        color: k,
                        // Inverted reproduces ideal, a frozen decoupler its LPV twin: dashed on top.
                        dashed: matches!(
                            s,
                            Subject::System(System::Inverted)
                                | Subject::Scheme(Scheme::FrozenSimplified | Scheme::FrozenInverted)
                        ),
                    })
                })
                .collect();
            step_panel_series(&format!("axis {}", axis + 1), y_label, curves)
        })
        .collect();
    // A second row: the transient after the step at `zoom`, the first quarter of the rest.
    if let Some(t0) = zoom {
        let end = panels
            .iter()
            .flat_map(|p| p.series.iter().flat_map(|s| s.points.last().map(|q| q.0)))
            .fold(t0, f64::max);
        let (lo, hi) = (t0 - 0.02 * (end - t0), t0 + 0.25 * (end - t0));
        let zoomed: Vec<Panel> = panels
            .iter()
            .map(|p| Panel {
                title: format!("{}, transient ({} to {} s)", p.title, num(lo.max(0.0)), num(hi)),
                series: p
                    .series
                    .iter()
                    .map(|s| Series {
                        points: s.points.iter().copied().filter(|q| q.0 >= lo && q.0 <= hi).collect(),
                        ..s.clone()
                    })
                    .collect(),
                ..p.clone()
            })
            .collect();
        panels.extend(zoomed);
    }
    Figure::new(name, title, guide, panels)
}

/// An output's axis label, with its unit.
fn output_label(out: Output) -> &'static str {
    match out {
        Output::Q => "q [rad]",
        Output::Theta => "θ, link side [rad]",
        Output::Qd => "q̇ [rad/s]",
        Output::Thetad => "θ̇, link side [rad/s]",
    }
}

/// Every figure of the study, in report order: (section, figure).
pub fn all(r: &StudyResult, cfg: &StudyConfig) -> Vec<(&'static str, Figure)> {
    let mut v = frequency_figures(r);
    for a in r.settings() {
        v.extend(time_figures(r, cfg, a));
    }
    v
}

/// The figures of one actuator setting's runs (names end in `_ideal` or `_limited`).
fn time_figures(r: &StudyResult, cfg: &StudyConfig, a: Actuators) -> Vec<(&'static str, Figure)> {
    let mut v = Vec::new();
    let systems: Vec<Subject> = System::ALL.map(Subject::from).to_vec();
    let traces: Vec<&Trace> = r.traces.iter().filter(|t| t.actuators == a).collect();
    let (suffix, setting) = (a.name(), a.title());
    for out in OUTPUTS {
        for moved in 1..=2 {
            let pick = |sys: Subject| {
                traces.iter().copied().find(|t| {
                    t.experiment == Experiment::Lti && t.output == out && t.system == sys && t.moved_axis == moved
                })
            };
            v.push((
                "lti",
                step_figure(
                    format!("step_lti_{}_axis{moved}_{suffix}", output_name(out)),
                    format!(
                        "LTI, {setting}: unit step of axis {moved}'s {} reference, the other held at 0",
                        output_name(out)
                    ),
                    "Each system's response to a unit step of one axis: both axes over the run, then the first quarter zoomed. The held axis is the coupling: a flat line at 0 is perfect decoupling (ideal, inverted and simplified reach round-off while no torque limit acts); static and SVD decouple near their design frequency only.",
                    output_label(out),
                    &systems,
                    pick,
                    Some(0.0),
                ),
            ));
        }
    }
    let pick = |e: Experiment, moved: usize| {
        let traces = &traces;
        move |sys: Subject| {
            traces
                .iter()
                .copied()
                .find(|t| t.experiment == e && t.system == sys && t.moved_axis == moved)
        }
    };
    v.push((
        "lpv",
        step_figure(
            format!("step_lpv_{suffix}"),
            format!("LPV model, {setting}: axis 1 and then axis 2 step"),
            "Axis 1 steps at the start and axis 2 later, on the linear model with M(q) re-evaluated along the move; every decoupler is re-designed each cycle. Look at each axis while the other moves: the LPV decouplers keep it near its target, the original loops let it swing.",
            "q [rad]",
            &systems,
            pick(Experiment::Lpv, 0),
            None,
        ),
    ));
    let lpv_lti: Vec<&Trace> = r.lpv_lti_traces.iter().filter(|t| t.actuators == a).collect();
    if !lpv_lti.is_empty() {
        let mut panels = Vec::new();
        for system in System::ALL {
            let lpv = pick(Experiment::Lpv, 0)(system.into());
            let lti = lpv_lti.iter().find(|t| t.system == Subject::System(system));
            let (Some(lpv), Some(lti)) = (lpv, lti) else { continue };
            for axis in 0..2 {
                let curve = |t: &Trace, name: &str, color: usize, dashed: bool| Series {
                    name: name.into(),
                    points: t.t.iter().copied().zip(t.y.iter().map(|y| y[axis])).collect(),
                    color,
                    dashed,
                };
                panels.push(Panel {
                    title: format!("{}, axis {}", system.title(), axis + 1),
                    x_label: "t [s]".into(),
                    y_label: "q [rad]".into(),
                    log_x: false,
                    categories: Vec::new(),
                    series: vec![curve(lpv, "LPV", 0, false), curve(lti, "LTI at q = 0", 1, true)],
                });
            }
        }
        v.push((
            "lpv",
            Figure::new(
                format!("step_lpv_vs_lti_{suffix}"),
                format!("LPV model vs the LTI model at q = 0, {setting} (fig. 5.33)"),
                "The same steps and controllers on the LPV model (solid) and on the model frozen at q = 0 (dashed), per system and axis: where they part, the configuration's change of M(q) matters.",
                panels,
            ),
        ));
    }
    let tracking: Vec<_> = r.tracking_traces.iter().filter(|x| x.trace.actuators == a).collect();
    let profiles = tracking.iter().map(|x| x.profile).fold(Vec::new(), |mut v, p| {
        if !v.contains(&p) {
            v.push(p);
        }
        v
    });
    for profile in profiles {
        let runs: Vec<_> = tracking.iter().filter(|x| x.profile == profile).collect();
        let panels = (0..2)
            .map(|axis| {
                let mut series: Vec<Series> = runs
                    .iter()
                    .enumerate()
                    .map(|(c, x)| Series {
                        name: x.trace.system.title().into(),
                        points: x
                            .trace
                            .t
                            .iter()
                            .copied()
                            .zip(x.trace.y.iter().map(|y| y[axis]))
                            .collect(),
                        color: c,
                        dashed: false,
                    })
                    .collect();
                if let Some(x) = runs.first() {
                    series.push(Series {
                        name: "reference".into(),
                        points: x.trace.t.iter().map(|t| (*t, x.reference.value(*t)[axis])).collect(),
                        color: 7,
                        dashed: true,
                    });
                }
                step_panel_series(&format!("axis {}", axis + 1), "q [rad]", series)
            })
            .collect();
        v.push((
            "tracking",
            Figure::new(
                format!(
                    "tracking_nonlinear_{}_{suffix}",
                    match profile {
                        Profile::Step => "step",
                        Profile::Ramp { .. } => "ramp",
                        Profile::Sine { .. } => "sine",
                        Profile::PointToPoint { .. } => "move",
                    }
                ),
                format!("Nonlinear model, {setting}: {} on axis 1", profile_name(profile)),
                "Axis 1 follows the reference (grey dashed) while axis 2 is held at 0: the lag of axis 1 is the loops' tracking error, the motion of axis 2 the coupling that remains.",
                panels,
            ),
        ));
    }
    let controllers: Vec<Subject> = Scheme::ALL.map(Subject::from).to_vec();
    v.push((
        "nonlinear",
        step_figure(
            format!("step_nonlinear_{suffix}"),
            format!("Nonlinear industrial model with friction, {setting}: unit step on axis 1"),
            "The full model with gravity, Coriolis terms and motor friction: axis 1 steps, axis 2 is held; the second row zooms on the transient. The held axis's excursion is what decoupling removes; feedback linearization cancels the model exactly.",
            "q [rad]",
            &controllers,
            pick(Experiment::Nonlinear, 1),
            Some(cfg.nonlinear_step),
        ),
    ));
    if let Some(t) = traces
        .iter()
        .find(|t| t.experiment == Experiment::Nonlinear && t.moved_axis == 2)
    {
        v.push((
            "nonlinear",
            step_figure(
                format!("step_nonlinear_axis2_{suffix}"),
                format!(
                    "Nonlinear industrial model with friction, {setting}: step of axis 2 to {} rad (M(q) changes along the run)",
                    t.target
                ),
                "Axis 2's step changes M(q) along the run, so a decoupler frozen at q = 0 (dashed) drifts from its LPV twin: the gap is what scheduling buys.",
                "q [rad]",
                &controllers,
                pick(Experiment::Nonlinear, 2),
                Some(cfg.nonlinear_step),
            ),
        ));
    }
    v
}

/// The frequency-domain figures (at q = 0 and along the LPV path), the same in every setting.
fn frequency_figures(r: &StudyResult) -> Vec<(&'static str, Figure)> {
    let mut v = Vec::new();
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
                        "The four entries of the pair's transfer matrix from motor torque to link position: the off-diagonal entries (1, 2) and (2, 1) are the coupling the decouplers remove; the resonance is the joints' elasticity.",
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
                            "G (dashed) against the decoupled system G·D (solid), entry by entry: the off-diagonal entries of G·D show how much coupling is left at each frequency.",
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
            |name: &str, title: &str, guide: &str, data: &[(System, Vec<[f64; 2]>)], labels: [&str; 2], log_y: bool| {
                Figure::new(
                    name,
                    title,
                    guide,
                    (0..2)
                        .map(|e| Panel {
                            title: labels[e].into(),
                            x_label: "ω [rad/s]".into(),
                            y_label: if log_y { "log10 ζ".into() } else { "|λ|".into() },
                            log_x: true,
                            categories: Vec::new(),
                            series: data
                                .iter()
                                .enumerate()
                                .map(|(k, (s, vals))| Series {
                                    name: s.title().into(),
                                    points: f
                                        .omegas
                                        .iter()
                                        .zip(vals)
                                        .map(|(w, x)| (*w, if log_y { x[e].max(1e-6).log10() } else { x[e] }))
                                        .collect(),
                                    color: k,
                                    dashed: false,
                                })
                                .collect(),
                        })
                        .collect(),
                )
            };
        v.push((
            "frequency",
            metric_fig(
                "rga",
                "RGA of each system's matrix at q = 0",
                "|λ11| = 1 and |λ12| = 0 mean no interaction at that frequency; the original system's RGA departs from that around the resonance, where one loop's action reaches the other axis.",
                &f.rga,
                ["|λ11|", "|λ12|"],
                false,
            ),
        ));
        v.push((
            "frequency",
            Figure::new(
                "rga_number",
                "RGA-number (5.29) at q = 0",
                "One number per frequency for the interaction left: 0 (drawn at the 1e-6 clip) is none. Compare each system with the original (blue).",
                vec![Panel {
                    title: "‖Λ − I‖_sum (Skogestad; twice (5.29)), clipped at 1e-6".into(),
                    x_label: "ω [rad/s]".into(),
                    y_label: "log10 ‖Λ − I‖_sum".into(),
                    log_x: true,
                    categories: Vec::new(),
                    series: f
                        .rga_number
                        .iter()
                        .enumerate()
                        .map(|(k, (s, vals))| Series {
                            name: s.title().into(),
                            points: f
                                .omegas
                                .iter()
                                .zip(vals)
                                .map(|(w, x)| (*w, x.max(1e-6).log10()))
                                .collect(),
                            color: k,
                            dashed: matches!(s, System::Inverted),
                        })
                        .collect(),
                }],
            ),
        ));
        let variants: Vec<(String, &[Mat2], usize, bool)> = f
            .variants
            .iter()
            .enumerate()
            .filter_map(|(k, (v, m))| m.as_ref().ok().map(|m| (format!("{v:?}"), m.as_slice(), k, k > 0)))
            .collect();
        if !variants.is_empty() {
            v.push((
                "frequency",
                bode(
                    "bode_simplified_variants",
                    "Simplified decoupler variants (4.43)–(4.45) at q = 0: G D",
                    "The decoupled system of each variant of the simplified decoupler; an entry a variant cancels exactly is not drawn for it.",
                    &f.omegas,
                    &variants,
                    true,
                ),
            ));
        }
        v.push((
            "frequency",
            metric_fig(
                "gershgorin",
                "Gershgorin ratios ζ_i (row i's off-diagonal magnitude over its diagonal) at q = 0",
                "Below 0 (ζ < 1) a row's diagonal dominates and its loop can be designed alone; the lower the curve, the weaker the coupling.",
                &f.gershgorin,
                ["log10 ζ1 (clipped at 1e-6)", "log10 ζ2 (clipped at 1e-6)"],
                true,
            ),
        ));
    }
    if let Some(l) = &r.lpv_frequency {
        let mut sets: Vec<(String, &Vec<Vec<Mat2>>, String)> = vec![("lpv_bode_g".into(), &l.g, "G_q(jω, q)".into())];
        for (system, data) in &l.systems {
            sets.push((
                format!("lpv_bode_{}", system.name()),
                data,
                format!("{} LPV decoupled G_q D(q)", system.title()),
            ));
        }
        for (name, data, what) in &sets {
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
                    &format!("{what}: magnitude along the LPV trajectory"),
                    "One curve per configuration along the LPV run: where the curves spread, the transfer matrix depends on q and a decoupler designed at one configuration mismatches the others.",
                    &l.omegas,
                    &curves,
                    true,
                ),
            ));
        }
    }
    v
}
