//! The self-contained HTML report and the findings the numbers support.

use super::tables::{Table, esc, num};
use flexjoint_codegen::RobotModel;
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::study::{Actuators, Experiment, Row, Scheme, StudyConfig, StudyResult, Subject, System};
use std::fmt::Write;

/// The row of one run's axis among `rows`.
fn find(
    rows: &[Row],
    e: Experiment,
    out: Output,
    system: impl Into<Subject>,
    moved: usize,
    target: f64,
    axis: usize,
) -> Option<&Row> {
    let system = system.into();
    rows.iter().find(|r| {
        r.experiment == e
            && r.output == out
            && r.system == system
            && r.moved_axis == moved
            && r.target == target
            && r.axis == axis
    })
}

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
            flexjoint_runtime::study::output_name(w.output),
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
                flexjoint_runtime::study::output_name(w.output),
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
pub fn findings(r: &StudyResult, cfg: &StudyConfig) -> Vec<String> {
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
    for out in flexjoint_runtime::study::OUTPUTS {
        let name = flexjoint_runtime::study::output_name(out);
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
        let saturated = if limited.is_empty() {
            String::new()
        } else {
            format!("; with the limits (saturating) the ratio is {}", num(worst_of(limited)))
        };
        v.push(format!(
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
    v.push(format!(
        "LTI, every output: inverted decoupling reproduces ideal decoupling's moved-axis response to {} of its peak, with the original system's tuning (limits inactive).",
        num(dev)
    ));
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
                        flexjoint_runtime::study::GRAVITY_PROBE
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
            flexjoint_runtime::study::output_name(t.output),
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
            flexjoint_runtime::study::output_name(t.output),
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
    v
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em;color:#222}\
table{border-collapse:collapse;margin:1em 0;font-size:13px}caption{font-weight:bold;text-align:left;padding:4px 0}\
td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f0f0f0}\
figure{margin:1em 0}figure svg{max-width:100%;height:auto}figcaption{font-size:13px;color:#555}";

#[allow(clippy::too_many_arguments)]
pub fn html(
    model: &RobotModel,
    cfg: &StudyConfig,
    r: &StudyResult,
    tables: &[Table],
    svgs: &[(&str, String, String, String)],
    findings: &[String],
    robustness: &[String],
    compute: f64,
    total: f64,
) -> String {
    let mut s = format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>flexjoint study: {}</title><style>{STYLE}</style></head><body>",
        esc(&model.name)
    );
    let _ = write!(
        s,
        "<h1>Decoupling study: {}</h1><p>The thesis's chapter 5 on robot <b>{}</b>: control period {} ms, steps {:?}, \
         static decoupler at ω₀ = {} rad/s, SVD at {} rad/s. Computed in {compute:.1} s ({total:.1} s with figures).</p>",
        esc(&model.name),
        esc(&model.name),
        cfg.period * 1e3,
        cfg.targets,
        cfg.static_omega,
        cfg.svd_omega
    );
    s.push_str("<h2>Findings</h2><ul>");
    for f in findings {
        let _ = write!(s, "<li>{}</li>", esc(f));
    }
    s.push_str("</ul>");
    let table = |s: &mut String, prefix: &str| {
        for t in tables.iter().filter(|t| t.name.starts_with(prefix)) {
            s.push_str(&t.html());
        }
    };
    let figs = |s: &mut String, section: &str| {
        for (sec, name, title, svg) in svgs {
            if *sec == section {
                let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
                let _ = write!(
                    s,
                    "<figure id=\"{}\">{body}<figcaption>{}</figcaption></figure>",
                    esc(name),
                    esc(title)
                );
            }
        }
    };
    s.push_str(
        "<h2>Decentralized loops</h2><p>Each system's loops are tuned at q = 0 on the diagonal of its own open loop: \
         G_ii for the original, ideal and inverted systems, the decoupled diagonal for static, SVD and simplified. Joint \
         position: PID; motor position: cascade position (P) and velocity (PID) loops; velocities: PID. Designs include the \
         sampling delay, crossover ≤ a tenth of the sampling frequency. A design that cannot meet its specification is \
         reported as such and the least-violating one is used.</p>",
    );
    table(&mut s, "tuning");
    s.push_str(
        "<h2>LTI experiments</h2><p>The model linearized at q = 0 (thesis 5.3–5.4). A step on one axis, the other held at 0. \
         Plant and decoupler are integrated together and discretized exactly, so the decouplers' cancellation is kept: \
         ideal, simplified and inverted leave the stationary axis at round-off. Velocity outputs use the position output's \
         decoupler. Overshoot is absolute (max|y| − |y_ref|); the stationary axis's settling band is 2 % of the other \
         axis's step, '-' when it never leaves it.</p>",
    );
    table(&mut s, "lti_");
    figs(&mut s, "lti");
    s.push_str(
        "<h2>Frequency analysis</h2><p>Bode diagrams of G_q and of each decoupled system at q = 0, RGA entries and Gershgorin \
         ratios of every system's matrix versus frequency.</p>",
    );
    figs(&mut s, "frequency");
    s.push_str(
        "<h2>LPV model</h2><p>The linear elastic model with M(q) re-evaluated at the current q; ideal, simplified and inverted \
         decouplers re-designed from the closed form G(s, q) every control cycle (checked realizable on a 9 × 9 grid of \
         configurations first). Each axis is measured from its own step; axis 1's window includes axis 2's step.</p>",
    );
    table(&mut s, "lpv");
    figs(&mut s, "lpv");
    s.push_str(
        "<h2>Nonlinear industrial model</h2><p>The full model (5.1) with Coriolis, centrifugal, gravity and saturated motor \
         friction; PIDs tuned at q = 0; LPV decouplers re-designed every cycle; and, beyond the thesis (its section 6.2), \
         the feedback-linearization law for this model with friction feedforward and error poles ",
    );
    let _ = write!(
        s,
        "{:?}. A step of axis 1 (tables 5.8–5.10) barely moves M(q) on a robot whose M depends on q₂ only; \
         the step of axis 2 (targets {:?} rad) does, and there the simplified and inverted decouplers also run \
         frozen at q = 0 to measure what scheduling buys (repeated on M(q) alone, without Coriolis, centrifugal \
         and gravity torques).</p>",
        cfg.fl_poles, cfg.axis2_targets
    );
    table(&mut s, "nonlinear_");
    table(&mut s, "controller_cost");
    figs(&mut s, "nonlinear");
    if !robustness.is_empty() {
        s.push_str(
            "<h2>Robustness under parameter error</h2><p>The controllers and decouplers designed on the nominal model \
             run on plants whose link masses, centres of mass, inertias, stiffnesses, dampings, rotor inertias, \
             frictions and payload are drawn around the nominal ones (thesis §5.5 and §6.2): the LTI experiment (unit \
             step of q on each axis) and the nonlinear one (unit step on axis 1) per plant, and one-at-a-time sweeps of \
             each parameter group. Every run is in <code>robustness.csv</code>, every drawn value in \
             <code>robustness_samples.csv</code>, the sweeps in <code>robustness_sensitivity.csv</code>.</p><ul>",
        );
        for f in robustness {
            let _ = write!(s, "<li>{}</li>", esc(f));
        }
        s.push_str("</ul>");
        figs(&mut s, "robustness");
    }
    let _ = write!(
        s,
        "<h2>Data</h2><p>Every number above is in <code>metrics.csv</code> ({} rows) and <code>tables/*.csv</code>; \
         figures are in <code>figures/</code> as SVG and PNG.</p></body></html>",
        r.rows.len()
    );
    s
}
