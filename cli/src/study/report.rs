//! The self-contained HTML report and the findings the numbers support.

use super::tables::{Table, esc, num};
use flexjoint_codegen::RobotModel;
use flexjoint_runtime::lti::Output;
use flexjoint_study::{
    Actuators, Experiment, Row, Scheme, StudyConfig, StudyResult, Subject, System, find_row as find,
};
use serde_json::json;

fn stationary(rows: &[Row], e: Experiment, out: Output, system: impl Into<Subject>, target: f64) -> Option<(f64, f64)> {
    // Step on axis 1, axis 2 stationary.
    find(rows, e, out, system, 1, target, 2).map(|x| (x.metrics.rmse, x.metrics.overshoot))
}

fn setting_name(a: Actuators) -> &'static str {
    match a {
        Actuators::Limited => "with the motor torque limits",
        Actuators::Ideal => "with ideal actuators (no limits)",
    }
}

/// Where the actuators saturated, and what the ideal ones would have asked.
fn actuator_finding(r: &StudyResult, cfg: &StudyConfig) -> String {
    let limited = r.rows_with(cfg, Actuators::Limited);
    let ideal = r.rows_with(cfg, Actuators::Ideal);
    let limits: Vec<f64> = [1, 2]
        .iter()
        .filter_map(|a| {
            r.rows
                .iter()
                .find(|x| x.axis == *a)
                .map(|x| x.actuation.motor_torque_limit)
        })
        .collect();
    let limit_text = if limits.iter().all(|l| l.is_finite()) && !limits.is_empty() {
        format!(
            "motor torque limits {} N m (axes 1, 2: the URDF's effort / k_r, or the table's torque_max)",
            limits.iter().map(|l| num(*l)).collect::<Vec<_>>().join(" and ")
        )
    } else {
        "no motor torque limit on at least one axis (the URDF gives no effort and the table no torque_max)".into()
    };
    let mut runs: Vec<(Experiment, Output, Subject, usize, u64)> = Vec::new();
    let mut per_experiment = std::collections::BTreeMap::<Experiment, (usize, usize)>::new();
    for x in limited {
        let key = (x.experiment, x.output, x.system, x.moved_axis, x.target.to_bits());
        if runs.contains(&key) {
            continue;
        }
        runs.push(key);
        let sat = limited
            .iter()
            .filter(|y| (y.experiment, y.output, y.system, y.moved_axis, y.target.to_bits()) == key)
            .any(|y| y.actuation.saturated_fraction > 0.0);
        let e = per_experiment.entry(x.experiment).or_default();
        e.0 += usize::from(sat);
        e.1 += 1;
    }
    let counts: Vec<String> = per_experiment
        .iter()
        .map(|(e, (k, n))| format!("{} {k} of {n}", e.title()))
        .collect();
    let worst = limited.iter().max_by(|a, b| {
        a.actuation
            .saturated_fraction
            .total_cmp(&b.actuation.saturated_fraction)
    });
    let worst_text = match worst {
        Some(w) if w.actuation.saturated_fraction > 0.0 => format!(
            "; the longest: {} {} {}, step of axis {} to {}, motor {} at its limit {} % of the window",
            w.experiment.title(),
            flexjoint_study::output_name(w.output),
            w.system.title(),
            w.moved_axis,
            num(w.target),
            w.axis,
            num(100.0 * w.actuation.saturated_fraction)
        ),
        _ => String::new(),
    };
    let demand = ideal
        .iter()
        .max_by(|a, b| a.actuation.peak_motor_torque.total_cmp(&b.actuation.peak_motor_torque))
        .map(|w| {
            format!(
                ". Unlimited, the unit steps would ask up to {} N m of motor {} ({} {} {}, step of axis {})",
                num(w.actuation.peak_motor_torque),
                w.axis,
                w.experiment.title(),
                flexjoint_study::output_name(w.output),
                w.system.title(),
                w.moved_axis
            )
        })
        .unwrap_or_default();
    let setting = match cfg.actuators {
        Actuators::Limited => "applied in every run, with anti-windup",
        Actuators::Ideal => "not applied (--no-limits); the unit steps are repeated with them",
    };
    format!(
        "Actuators: {limit_text}, {setting}. Runs that saturated (a motor at its limit at least one sample): {}{worst_text}{demand}. The PIDs act with the derivative on the measurement (no derivative kick on a reference step) and the reference weighted by b in the proportional term, b chosen with the gains from {:?} (tables/tuning.csv).",
        if counts.is_empty() {
            "none".to_string()
        } else {
            counts.join(", ")
        },
        flexjoint_runtime::tune::SETPOINT_WEIGHTS
    )
}

/// "k× lower" for a cut, "k× higher" for an increase.
fn ratio_text(k: f64) -> String {
    if k >= 1.0 {
        format!("{k:.1}× lower")
    } else {
        format!("{:.1}× higher", 1.0 / k)
    }
}

/// Plain statements computed from the results: the acceptance relations and the comparisons
/// with the thesis's findings.
/// The findings of a study: the structural checks folded into one line (with their details),
/// then the statements.
#[derive(Debug, Clone, Default)]
pub struct Findings {
    pub checks: String,
    pub check_details: Vec<String>,
    pub items: Vec<String>,
}

pub fn findings(r: &StudyResult, cfg: &StudyConfig) -> Findings {
    let mut details = Vec::new();
    let mut worst_all = 0.0f64;
    let mut v: Vec<String> = r
        .failures
        .iter()
        .map(|f| format!("FAILED RUN (its table cells read n/a): {f}."))
        .collect();
    let t1 = cfg.targets.first().copied().unwrap_or(1.0);
    v.push(actuator_finding(r, cfg));
    // LTI structural relations on every output, both directions: exact with the limits
    // inactive; what saturation leaves of them.
    let ideal = r.rows_with(cfg, Actuators::Ideal);
    let limited = r.rows_with(cfg, Actuators::Limited);
    for out in flexjoint_study::OUTPUTS {
        let name = flexjoint_study::output_name(out);
        let worst_of = |rows: &[Row]| {
            let mut worst = 0.0f64;
            for s in [System::Ideal, System::Simplified, System::Inverted] {
                for moved in 1..=2 {
                    let other = 3 - moved;
                    if let (Some(m), Some(c)) = (
                        find(rows, Experiment::Lti, out, s, moved, t1, moved),
                        find(rows, Experiment::Lti, out, s, moved, t1, other),
                    ) {
                        worst = worst.max(c.metrics.rmse / m.metrics.rmse);
                    }
                }
            }
            worst
        };
        let worst = worst_of(ideal);
        worst_all = worst_all.max(worst);
        let saturated = if limited.is_empty() {
            String::new()
        } else {
            format!("; with the limits (saturating) the ratio is {}", num(worst_of(limited)))
        };
        details.push(format!(
            "LTI {name}: ideal, simplified and inverted keep the stationary axis at ≤ {} of the moved axis's RMSE with the limits inactive (required ≤ 1e-6): {}{saturated}.",
            num(worst),
            if worst <= 1e-6 { "holds" } else { "FAILS" }
        ));
    }
    // Inverted ≡ ideal on the moved axis (both run with the original's tuning).
    let mut dev = 0.0f64;
    let traces = r.traces_with(cfg, Actuators::Ideal);
    for t in traces
        .iter()
        .filter(|t| t.experiment == Experiment::Lti && t.system == Subject::System(System::Ideal))
    {
        let twin = traces.iter().find(|u| {
            u.experiment == Experiment::Lti
                && u.system == Subject::System(System::Inverted)
                && u.output == t.output
                && u.moved_axis == t.moved_axis
        });
        if let Some(u) = twin {
            let a = t.moved_axis - 1;
            let scale = t.y.iter().map(|v| v[a].abs()).fold(1e-300, f64::max);
            for (p, q) in t.y.iter().zip(&u.y) {
                dev = dev.max((p[a] - q[a]).abs() / scale);
            }
        }
    }
    details.push(format!(
        "LTI, every output: inverted decoupling reproduces ideal decoupling's moved-axis response to {} of its peak, with the original system's tuning (limits inactive).",
        num(dev)
    ));
    let checks = format!(
        "with the limits inactive, ideal, simplified and inverted keep the stationary axis at ≤ {} of the moved axis's RMSE on every LTI output (required ≤ 1e-6): {}; inverted reproduces ideal's moved axis to {} of its peak.",
        num(worst_all),
        if worst_all <= 1e-6 { "holds" } else { "FAILS" },
        num(dev)
    );
    // Static and SVD vs the original, stationary axis, q.
    for s in [System::Static, System::Svd] {
        let mut parts = Vec::new();
        for moved in 1..=2 {
            let other = 3 - moved;
            if let (Some(o), Some(d)) = (
                r.find(Experiment::Lti, Output::Q, System::Original, moved, t1, other),
                r.find(Experiment::Lti, Output::Q, s, moved, t1, other),
            ) {
                let ratio = d.metrics.rmse / o.metrics.rmse;
                parts.push(format!(
                    "step on axis {moved}: stationary-axis RMSE {} vs {} original ({})",
                    num(d.metrics.rmse),
                    num(o.metrics.rmse),
                    if ratio > 1.0 {
                        format!("{:.2}× worse", ratio)
                    } else {
                        format!("{:.2}× lower", 1.0 / ratio)
                    }
                ));
            }
        }
        let thesis = match s {
            System::Static => "the thesis finds the static decoupler worsens coupling",
            _ => "the thesis finds SVD reduces it near ω₀",
        };
        // Why: the interaction where each loop works, its crossover, against the original's.
        let mut why = Vec::new();
        if let Some(f) = &r.frequency {
            let zeta = |sys: System, i: usize, w: f64| {
                let k = f
                    .omegas
                    .iter()
                    .enumerate()
                    .min_by(|a, b| (a.1 / w).ln().abs().total_cmp(&(b.1 / w).ln().abs()))?
                    .0;
                f.gershgorin.iter().find(|(x, _)| *x == sys).map(|(_, z)| z[k][i])
            };
            // A step on axis j disturbs axis i through row i of the matrix: ζ_i near loop j's crossover.
            for t in r.tuning.iter().filter(|t| t.output == Output::Q && t.system == s) {
                let (j, w) = (t.axis, t.achieved.crossover);
                let i = 3 - j;
                if let (Some(zd), Some(zo)) = (zeta(s, i - 1, w), zeta(System::Original, i - 1, w)) {
                    why.push(format!(
                        "a step on axis {j} reaches axis {i} through row {i}, whose Gershgorin ratio at loop {j}'s crossover ({w:.2} rad/s) is ζ{i} = {} against {} for G ({})",
                        num(zd),
                        num(zo),
                        if zd > zo { "more interaction" } else { "less" }
                    ));
                }
            }
        }
        let omega0 = if s == System::Static {
            cfg.static_omega
        } else {
            cfg.svd_omega
        };
        let svd_note = if s == System::Svd {
            " SVD's loops act on the singular directions Uᵀ y, so a step of one joint drives both loops, and loops of \
             unequal speed would leave joint-space coupling where the rotation does not cancel: the two channels are \
             therefore tuned to equal bandwidth (the faster channel's PID, scaled by the channels' gain ratio at its \
             crossover, runs the slower one; the tuning table shows what each achieves in its own coordinates)."
        } else {
            ""
        };
        v.push(format!(
            "{} (q): {}; {thesis}. The constant compensator is matched at ω₀ = {omega0} rad/s only; {}.{svd_note}",
            s.title(),
            parts.join("; "),
            why.join("; ")
        ));
    }
    // Nonlinear acceptance, in both actuator settings.
    for setting in [cfg.actuators, cfg.actuators.other()] {
        let rows = r.rows_with(cfg, setting);
        let Some((rd, od)) = stationary(rows, Experiment::Nonlinear, Output::Q, Scheme::Decentralized, t1) else {
            continue;
        };
        for c in [
            Scheme::LpvSimplified,
            Scheme::LpvInverted,
            Scheme::FeedbackLinearization,
        ] {
            if let Some((rc, oc)) = stationary(rows, Experiment::Nonlinear, Output::Q, c, t1) {
                let (kr, ko) = (rd / rc, od / oc);
                let gravity = r.gravity_coupling[1];
                let saturated = [1, 2]
                    .iter()
                    .filter_map(|a| find(rows, Experiment::Nonlinear, Output::Q, c, 1, t1, *a))
                    .map(|x| x.actuation.saturated_fraction)
                    .fold(0.0, f64::max);
                let saturation = if saturated > 0.0 {
                    format!(
                        ". A motor is at its limit {} % of the window, and clamped torques no longer cancel the coupling",
                        num(100.0 * saturated)
                    )
                } else {
                    String::new()
                };
                let verdict = if c == Scheme::FeedbackLinearization {
                    String::new()
                } else if kr >= 5.0 && ko >= 10.0 {
                    " (target ≥ 5× and ≥ 10×: met)".into()
                } else if saturated > 0.0 {
                    " (target ≥ 5× and ≥ 10×: MISSED)".into()
                } else if gravity > 1e-9 {
                    let free = |scheme: Scheme| {
                        r.without_gravity
                            .iter()
                            .find(|x| x.system == Subject::Scheme(scheme) && x.axis == 2 && x.target == t1)
                            .map(|x| (x.metrics.rmse, x.metrics.overshoot))
                    };
                    let evidence = match (free(Scheme::Decentralized), free(c)) {
                        (Some((a, b)), Some((x, y))) => format!(
                            "; on the same robot without gravity the cut is {:.1}× in RMSE and {:.1}× in overshoot",
                            a / x,
                            b / y
                        ),
                        _ => String::new(),
                    };
                    format!(
                        " (target ≥ 5× and ≥ 10×: MISSED. Gravity couples the axes here — axis 2's gravity torque changes by \
                         {} N m when axis 1 moves {} rad — and the decouplers are built from the linearized model, which \
                         has no gravity term{evidence})",
                        num(gravity),
                        flexjoint_study::GRAVITY_PROBE
                    )
                } else {
                    " (target ≥ 5× and ≥ 10×: MISSED)".into()
                };
                v.push(format!(
                    "Nonlinear, unit step on axis 1, {}, {}: stationary-axis RMSE {} → {} ({}), overshoot {} → {} ({}){verdict}{saturation}; the thesis reports about 9× and 40×.",
                    c.title(),
                    setting_name(setting),
                    num(rd),
                    num(rc),
                    ratio_text(kr),
                    num(od),
                    num(oc),
                    ratio_text(ko),
                ));
            }
        }
    }
    for s in r.scheduling() {
        let only = match s.gain_mass_matrix_only() {
            Some(g) => format!(
                "; on M(q) alone (no Coriolis, centrifugal or gravity torques) frozen / LPV is {}",
                num(g)
            ),
            None => String::new(),
        };
        v.push(format!(
            "Nonlinear, step of axis 2 to {} rad (M(q) changes along the run), {}: stationary-axis RMSE {} with the \
             decoupler re-designed every cycle, {} frozen at q = 0 (frozen / LPV = {}: scheduling {}){only}{why}.",
            s.target,
            s.system.title(),
            num(s.lpv),
            num(s.frozen),
            num(s.gain()),
            if s.gain() >= 2.0 {
                "wins clearly"
            } else if s.gain() > 1.0 {
                "helps a little"
            } else {
                "does not help here"
            },
            why = match s.gain_mass_matrix_only() {
                Some(g) if g >= 2.0 && s.gain() < 2.0 => {
                    ": the runs differ only by those torques, so what the scheduled decoupler cannot handle is the \
                     velocity (and gravity) coupling, which the linearized model it is designed from does not have"
                }
                _ => "",
            }
        ));
    }
    let lti_gap = r.lpv_vs_lti();
    if !lti_gap.is_empty() {
        v.push(format!(
            "LPV vs LTI (figure 5.33): the LPV experiment's steps on the LTI model at q = 0, decouplers frozen there, differ from the LPV runs by at most {} rad ({}); the thesis finds the difference negligible near q₀.",
            num(lti_gap.iter().map(|x| x.1).fold(0.0, f64::max)),
            lti_gap
                .iter()
                .map(|(s, d)| format!("{} {}", s.title(), num(*d)))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    for experiment in [Experiment::Lti, Experiment::Nonlinear] {
        let profiles = r.tracking.iter().map(|x| x.profile).fold(Vec::new(), |mut v, p| {
            if !v.contains(&p) {
                v.push(p);
            }
            v
        });
        for profile in profiles {
            let of = |axis: usize| -> Vec<String> {
                r.tracking
                    .iter()
                    .filter(|x| x.experiment == experiment && x.profile == profile && x.axis == axis)
                    .map(|x| format!("{} {}", x.system.title(), num(x.rmse)))
                    .collect()
            };
            let (moved, still) = (of(1), of(2));
            if moved.is_empty() {
                continue;
            }
            v.push(format!(
                "{} tracking, {} of {} rad on axis 1: tracking-error RMSE {}; axis 2 (held at 0) {}.",
                experiment.title(),
                super::tables::profile_name(profile),
                num(cfg.tracking_amplitude),
                moved.join(", "),
                still.join(", ")
            ));
        }
    }
    if let Some(f) = &r.frequency {
        let parts: Vec<String> = f
            .variants
            .iter()
            .map(|(variant, m)| match m {
                Ok(_) => format!("{variant:?} realizable"),
                Err(e) => format!("{variant:?} not realizable ({e})"),
            })
            .collect();
        v.push(format!(
            "Simplified decoupler variants (4.43)–(4.45) at q = 0: {}; every realizable one makes G D diagonal, with different diagonals (figure bode_simplified_variants); the study runs V1 (4.41).",
            parts.join("; ")
        ));
    }
    let mut unmet = Vec::new();
    for t in &r.tuning {
        let name = format!(
            "{} {} axis {}",
            flexjoint_study::output_name(t.output),
            t.system.name(),
            t.axis
        );
        let discrete = |d: Option<(f64, f64)>| match d {
            Some((os, st)) => format!("{os:.2} % / {st:.3} s"),
            None => "diverges".into(),
        };
        if !t.meets {
            unmet.push(format!(
                "{name}: design {:.2} % / {:.3} s, discrete loop {} against ≤ {} % / ≤ {} s",
                t.achieved.overshoot_percent,
                t.achieved.settling_time,
                discrete(t.discrete),
                t.spec.overshoot_percent,
                t.spec.settling_time
            ));
        }
        if let Some((spec, a, false)) = t.velocity {
            unmet.push(format!(
                "{name}, inner velocity loop: design {:.2} % / {:.3} s, discrete loop {} against ≤ {} % / ≤ {} s",
                a.overshoot_percent,
                a.settling_time,
                discrete(t.velocity_discrete),
                spec.overshoot_percent,
                spec.settling_time
            ));
        }
    }
    let all_margins = r.tuning.iter().flat_map(|t| {
        let name = format!(
            "{} {} axis {}",
            flexjoint_study::output_name(t.output),
            t.system.name(),
            t.axis
        );
        std::iter::once((t.margins, name.clone()))
            .chain(t.velocity_margins.map(|m| (m, format!("{name} (inner loop)"))))
    });
    let (mut pm, mut gm) = ((f64::INFINITY, String::new()), (f64::INFINITY, String::new()));
    for (m, name) in all_margins {
        if m.phase_deg < pm.0 {
            pm = (m.phase_deg, name.clone());
        }
        if m.gain_db < gm.0 {
            gm = (m.gain_db, name);
        }
    }
    v.push(format!(
        "Stability margins of the tuned loops (sampling delay included): the smallest phase margin is {:.1}° ({}), the smallest gain margin {:.1} dB ({}).",
        pm.0, pm.1, gm.0, gm.1
    ));
    if unmet.is_empty() {
        v.push("Every loop meets its specification.".into());
    } else {
        v.push(format!(
            "Specifications not met (the least-violating design is used, and reported in the tuning table): {}.",
            unmet.join("; ")
        ));
    }
    Findings {
        checks,
        check_details: details,
        items: v,
    }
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
#[allow(clippy::too_many_arguments)]
pub fn html(
    model: &RobotModel,
    cfg: &StudyConfig,
    r: &StudyResult,
    tables: &[Table],
    svgs: &[(&str, String, String, String)],
    findings: &Findings,
    robustness: &[String],
    robust_key: Option<(usize, String, String)>,
    compute: f64,
    total: f64,
) -> Result<String, tera::Error> {
    let html_of = |prefix: &str| -> Vec<String> {
        tables
            .iter()
            .filter(|t| t.name.starts_with(prefix))
            .map(|t| t.html())
            .collect()
    };
    let t1 = cfg.targets.first().copied().unwrap_or(1.0);
    let unit: Vec<String> = super::tables::lti_unit_step(r, t1).iter().map(|t| t.html()).collect();
    let mut figures = serde_json::Map::new();
    for section in ["lti", "frequency", "lpv", "nonlinear", "robustness"] {
        let of: Vec<_> = svgs.iter().filter(|f| f.0 == section).collect();
        figures.insert(section.into(), json!(figure_html(&of)));
    }
    let key: Vec<_> = r
        .key_numbers(cfg)
        .iter()
        .map(|k| {
            json!({
                "experiment": k.experiment.title(),
                "baseline": k.baseline.title(),
                "baseline_rmse": num(k.baseline_rmse),
                "best_rmse": num(k.best_rmse),
                "best": k.best.title(),
                "cut": num(k.cut),
                "cost": k.cost_ns.map_or(String::new(), |ns| format!("{} ns", num(ns))),
            })
        })
        .collect();
    let scheduling: Vec<_> = r
        .scheduling()
        .iter()
        .map(|s| {
            json!({"target": num(s.target), "system": s.system.title(), "frozen": num(s.frozen), "lpv": num(s.lpv), "gain": num(s.gain())})
        })
        .collect();
    let tuning = super::tables::tuning_compact(r).html();
    let mut ctx = tera::Context::new();
    ctx.insert("robot", &model.name);
    ctx.insert("period_ms", &num(cfg.period * 1e3));
    ctx.insert(
        "targets",
        &cfg.targets.iter().map(|t| num(*t)).collect::<Vec<_>>().join(", "),
    );
    ctx.insert("static_omega", &num(cfg.static_omega));
    ctx.insert("svd_omega", &num(cfg.svd_omega));
    ctx.insert(
        "actuators",
        match cfg.actuators {
            Actuators::Limited => "motor torques limited (URDF effort / gear ratio, or the table's torque_max)",
            Actuators::Ideal => "ideal actuators (--no-limits)",
        },
    );
    ctx.insert("compute", &format!("{compute:.1}"));
    ctx.insert("total", &format!("{total:.1}"));
    ctx.insert("key", &key);
    ctx.insert("scheduling", &scheduling);
    ctx.insert(
        "robust",
        &robust_key.map(|(samples, best, text)| json!({"samples": samples, "best": best, "text": text})),
    );
    ctx.insert("checks", &findings.checks);
    ctx.insert("check_details", &findings.check_details);
    ctx.insert("findings", &findings.items);
    ctx.insert("tuning", &tuning);
    ctx.insert("lti_unit", &unit);
    ctx.insert("lti_full", &html_of("lti_"));
    ctx.insert("lpv", &html_of("lpv"));
    let mut nonlinear = html_of("nonlinear_");
    nonlinear.extend(html_of("controller_cost"));
    ctx.insert("nonlinear", &nonlinear);
    ctx.insert("tracking", &html_of("tracking").concat());
    ctx.insert("robustness", robustness);
    ctx.insert("figures", &figures);
    ctx.insert("fl_poles", &format!("{:?}", cfg.fl_poles));
    ctx.insert(
        "axis2_targets",
        &cfg.axis2_targets.iter().map(|t| num(*t)).collect::<Vec<_>>().join(", "),
    );
    ctx.insert("rows", &r.rows.len());
    ctx.insert("csv_files", &tables.iter().map(|t| t.name.clone()).collect::<Vec<_>>());
    let mut t = tera::Tera::default();
    t.autoescape_on(vec!["report.html"]);
    t.add_raw_template("report.html", TEMPLATE)?;
    t.render("report.html", &ctx)
}
