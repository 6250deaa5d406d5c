//! What the numbers say, as data: the study's findings (each a statement, the numbers behind
//! it and, where it makes a claim, its verdict), the key numbers of every step size beside
//! the thesis's, and the thesis's own findings with the study's verdict in each actuator
//! setting and the measured cause of every difference. The command line renders these; it
//! computes nothing. The criteria are in docs/study.md, "Verdicts".

use crate::records::{Experiment, Row};
use crate::robustness::{Outcome, RobustnessResult};
use crate::systems::{Scheme, Subject, System};
use crate::thesis::{self, Metric};
use crate::verdict::Verdict;
use crate::{Actuators, GRAVITY_PROBE, LoopSetting, StudyConfig, StudyResult, output_name};
use flexjoint_runtime::lti::Output;

/// A number as shown: four significant figures without trailing zeros (3, 1.875, 0.0019,
/// 1252), scientific with two below 1e-3 and from 1e5 on.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        format!("{v}")
    } else if v == 0.0 {
        "0".into()
    } else if v.abs() < 1e-3 || v.abs() >= 1e5 {
        format!("{v:.1e}")
    } else {
        let decimals = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        let text = format!("{v:.decimals$}");
        let text = if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        };
        if text == "-0" { "0".into() } else { text }
    }
}

/// A number behind a finding, with its unit ("" for a ratio).
#[derive(Debug, Clone, PartialEq)]
pub struct Number {
    pub label: String,
    pub value: f64,
    pub unit: &'static str,
}

fn n(label: impl Into<String>, value: f64, unit: &'static str) -> Number {
    Number {
        label: label.into(),
        value,
        unit,
    }
}

/// What a finding is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    FailedRun,
    Saturation,
    LtiStructure,
    NonlinearGoal,
    Scheduling,
    LpvVsLti,
    Tracking,
    SimplifiedVariants,
    Margins,
    Specifications,
    Robustness,
    IndustrialLoop,
}

impl Topic {
    pub fn name(self) -> &'static str {
        match self {
            Topic::FailedRun => "failed_run",
            Topic::Saturation => "saturation",
            Topic::LtiStructure => "lti_structure",
            Topic::NonlinearGoal => "nonlinear_goal",
            Topic::Scheduling => "scheduling",
            Topic::LpvVsLti => "lpv_vs_lti",
            Topic::Tracking => "tracking",
            Topic::SimplifiedVariants => "simplified_variants",
            Topic::Margins => "margins",
            Topic::Specifications => "specifications",
            Topic::Robustness => "robustness",
            Topic::IndustrialLoop => "industrial_loop",
        }
    }
}

/// One finding: a statement, the numbers behind it, and its verdict when it states a claim
/// (`None`: a measured fact).
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub topic: Topic,
    /// The actuator setting it holds in (`None`: both, or neither).
    pub actuators: Option<Actuators>,
    pub statement: String,
    pub numbers: Vec<Number>,
    pub verdict: Option<Verdict>,
}

/// The study's findings: the structural checks (the acceptance relations) and the rest.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Findings {
    pub checks: Vec<Finding>,
    pub items: Vec<Finding>,
}

/// The row of the stationary axis 2 for a step of axis 1 to `target`.
fn stationary(r: &StudyResult, a: Actuators, e: Experiment, s: impl Into<Subject>, target: f64) -> Option<&Row> {
    r.find(a, e, Output::Q, s, 1, target, 2)
}

/// The nonlinear experiment's goal for the LPV decouplers at the unit step: the stationary
/// axis's RMSE cut at least 5× and its overshoot at least 10× (the thesis finds ≈ 9× / 40×).
pub const NONLINEAR_GOAL: (f64, f64) = (5.0, 10.0);

/// The LTI dynamic decouplers' bound: stationary-axis RMSE ≤ 1e-6 of the moved axis's.
pub const LTI_CANCEL_BOUND: f64 = 1e-6;

pub fn findings(r: &StudyResult, cfg: &StudyConfig) -> Findings {
    let mut f = Findings::default();
    let t1 = cfg.unit_step();
    for x in &r.failures {
        f.items.push(Finding {
            topic: Topic::FailedRun,
            actuators: Some(x.actuators),
            statement: format!("Failed run (its table cells read n/a): {x}."),
            numbers: Vec::new(),
            verdict: None,
        });
    }
    for x in &r.industrial_failures {
        f.items.push(Finding {
            topic: Topic::IndustrialLoop,
            actuators: Some(x.actuators),
            statement: format!("Failed run in the industrial loop: {x}."),
            numbers: Vec::new(),
            verdict: None,
        });
    }
    for a in r.settings() {
        f.checks.extend(lti_structure(r, a, t1));
    }
    if r.settings().contains(&Actuators::Limited) {
        f.items.push(saturation(r));
    }
    for a in r.settings() {
        f.items.extend(nonlinear_goal(r, a, t1));
        f.items.extend(scheduling(r, a));
        f.items.extend(tracking(r, cfg, a));
        f.items.extend(industrial_loop(r, cfg, a));
    }
    f.items.extend(delay_margins(r, cfg));
    f.items.extend(scheduling_cause(r));
    f.items.extend(variants(r));
    f.items.push(margins(r));
    f.items.push(specifications(r));
    f
}

/// LTI: ideal, simplified and inverted hold the stationary axis (per setting), and inverted
/// reproduces ideal.
fn lti_structure(r: &StudyResult, a: Actuators, t1: f64) -> Vec<Finding> {
    let dynamic = [System::Ideal, System::Simplified, System::Inverted];
    let mut worst = 0.0f64;
    let mut worst_vs_original = (0.0f64, System::Ideal, Output::Q, 1usize);
    for out in crate::OUTPUTS {
        for s in dynamic {
            for moved in 1..=2 {
                let other = 3 - moved;
                let row = |sys: System, axis| r.find(a, Experiment::Lti, out, sys, moved, t1, axis);
                if let (Some(m), Some(c)) = (row(s, moved), row(s, other)) {
                    worst = worst.max(c.metrics.rmse / m.metrics.rmse);
                }
                if let (Some(c), Some(o)) = (row(s, other), row(System::Original, other)) {
                    let ratio = c.metrics.rmse / o.metrics.rmse;
                    if ratio > worst_vs_original.0 {
                        worst_vs_original = (ratio, s, out, moved);
                    }
                }
            }
        }
    }
    let mut v = Vec::new();
    match a {
        Actuators::Ideal => {
            v.push(Finding {
                topic: Topic::LtiStructure,
                actuators: Some(a),
                statement: format!(
                    "LTI, every output, unit steps of either axis, {}: ideal, simplified and inverted decoupling hold the stationary axis at ≤ {} of the moved axis's RMSE (required ≤ 1e-6).",
                    a.title(),
                    num(worst)
                ),
                numbers: vec![n("worst stationary/moved RMSE", worst, "")],
                verdict: Some(if worst <= LTI_CANCEL_BOUND { Verdict::Holds } else { Verdict::Fails }),
            });
            v.push(inverted_equals_ideal(r, a));
        }
        Actuators::Limited => {
            // The expectation: no dynamic decoupler leaves the stationary axis worse than the
            // original loops; where it does, the stationary axis's motor saturating is the cause.
            let (ratio, s, out, moved) = worst_vs_original;
            let other = 3 - moved;
            let sat = r
                .find(a, Experiment::Lti, out, s, moved, t1, other)
                .map_or(0.0, |x| x.actuation.saturated_fraction);
            let demand = r
                .find(Actuators::Ideal, Experiment::Lti, out, s, moved, t1, other)
                .map(|x| x.actuation.peak_motor_torque);
            let limit = r
                .find(a, Experiment::Lti, out, s, moved, t1, other)
                .map(|x| x.actuation.motor_torque_limit);
            let cause = match (demand, limit) {
                (Some(d), Some(l)) if sat > 0.0 => format!(
                    " The stationary axis's motor saturates {} % of the window: unlimited, the {} decoupler asks it for {} N m at the step, against its limit of {} N m, and the torque it cannot deliver reaches the stationary axis.",
                    num(100.0 * sat),
                    s.title(),
                    num(d),
                    num(l)
                ),
                _ => String::new(),
            };
            v.push(Finding {
                topic: Topic::LtiStructure,
                actuators: Some(a),
                statement: format!(
                    "LTI, unit steps, {}: the worst stationary-axis RMSE of a dynamic decoupler relative to the original loops' is {} ({}, {}, step of axis {moved}); the stationary axis is held at ≤ {} of the moved axis's RMSE.{cause}",
                    a.title(),
                    num(ratio),
                    s.title(),
                    output_name(out),
                    num(worst)
                ),
                numbers: vec![
                    n("worst stationary RMSE / original's", ratio, ""),
                    n("worst stationary/moved RMSE", worst, ""),
                    n("stationary motor saturated", sat, "fraction of the window"),
                ],
                verdict: Some(if ratio <= 1.0 + 1e-9 { Verdict::Holds } else { Verdict::Fails }),
            });
        }
    }
    v
}

fn inverted_equals_ideal(r: &StudyResult, a: Actuators) -> Finding {
    let mut dev = 0.0f64;
    let lti = |s: System| {
        r.traces
            .iter()
            .filter(move |t| t.actuators == a && t.experiment == Experiment::Lti && t.system == Subject::System(s))
    };
    for t in lti(System::Ideal) {
        if let Some(u) = lti(System::Inverted).find(|u| u.output == t.output && u.moved_axis == t.moved_axis) {
            let k = t.moved_axis - 1;
            let scale = t.y.iter().map(|v| v[k].abs()).fold(1e-300, f64::max);
            for (p, q) in t.y.iter().zip(&u.y) {
                dev = dev.max((p[k] - q[k]).abs() / scale);
            }
        }
    }
    Finding {
        topic: Topic::LtiStructure,
        actuators: Some(a),
        statement: format!(
            "LTI, every output, {}: inverted decoupling reproduces ideal decoupling's moved-axis response to {} of its peak (both run the original system's tuning; (4.67)).",
            a.title(),
            num(dev)
        ),
        numbers: vec![n("largest difference / peak", dev, "")],
        verdict: Some(if dev <= 1e-6 { Verdict::Holds } else { Verdict::Fails }),
    }
}

/// Where the actuators saturated, and what ideal ones would have asked.
fn saturation(r: &StudyResult) -> Finding {
    let limited: Vec<&Row> = r.rows.iter().filter(|x| x.actuators == Actuators::Limited).collect();
    let mut per: Vec<(Experiment, usize, usize, usize)> = Vec::new();
    let mut seen: Vec<(Experiment, Output, Subject, usize, u64)> = Vec::new();
    for x in &limited {
        let key = (x.experiment, x.output, x.system, x.moved_axis, x.target.to_bits());
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let run: Vec<&&Row> = limited
            .iter()
            .filter(|y| (y.experiment, y.output, y.system, y.moved_axis, y.target.to_bits()) == key)
            .collect();
        let sat = run.iter().any(|y| y.actuation.saturated_fraction > 0.0);
        let unsettled = run
            .iter()
            .any(|y| y.metrics.settling_time.is_some_and(f64::is_infinite));
        match per.iter_mut().find(|p| p.0 == x.experiment) {
            Some(p) => {
                p.1 += usize::from(sat);
                p.2 += usize::from(unsettled);
                p.3 += 1;
            }
            None => per.push((x.experiment, usize::from(sat), usize::from(unsettled), 1)),
        }
    }
    let limits: Vec<f64> = [1, 2]
        .iter()
        .filter_map(|ax| {
            limited
                .iter()
                .find(|x| x.axis == *ax)
                .map(|x| x.actuation.motor_torque_limit)
        })
        .collect();
    let demand = r
        .rows
        .iter()
        .filter(|x| x.actuators == Actuators::Ideal)
        .max_by(|a, b| a.actuation.peak_motor_torque.total_cmp(&b.actuation.peak_motor_torque));
    let counts: Vec<String> = per
        .iter()
        .map(|(e, s, u, t)| format!("{} {s} of {t} saturate, {u} do not settle in their window", e.title()))
        .collect();
    let mut numbers: Vec<Number> = limits
        .iter()
        .enumerate()
        .map(|(k, l)| n(format!("motor {} torque limit", k + 1), *l, "N m"))
        .collect();
    for (e, s, u, t) in &per {
        numbers.push(n(format!("{} runs saturating", e.title()), *s as f64, "runs"));
        numbers.push(n(format!("{} runs not settling", e.title()), *u as f64, "runs"));
        numbers.push(n(format!("{} runs", e.title()), *t as f64, "runs"));
    }
    let demand_text = demand.map_or(String::new(), |w| {
        numbers.push(n("largest unlimited demand", w.actuation.peak_motor_torque, "N m"));
        format!(
            " Unlimited, the runs ask up to {} N m of motor {} ({} {} {}, step of axis {} to {}).",
            num(w.actuation.peak_motor_torque),
            w.axis,
            w.experiment.title(),
            output_name(w.output),
            w.system.title(),
            w.moved_axis,
            num(w.target)
        )
    });
    Finding {
        topic: Topic::Saturation,
        actuators: Some(Actuators::Limited),
        statement: format!(
            "Limited actuators: motor torque limits {} N m (the URDF's effort / k_r, or the table's torque_max). Runs: {}.{demand_text} Every decoupler and PID is conditioned on the torques applied (docs/study.md, \"Saturation\").",
            limits.iter().map(|l| num(*l)).collect::<Vec<_>>().join(" and "),
            counts.join("; ")
        ),
        numbers,
        verdict: None,
    }
}

/// Nonlinear unit step on axis 1: the LPV decouplers against the goal, FL measured.
fn nonlinear_goal(r: &StudyResult, a: Actuators, t1: f64) -> Vec<Finding> {
    let Some(base) = stationary(r, a, Experiment::Nonlinear, Scheme::Decentralized, t1) else {
        return Vec::new();
    };
    let (rd, od) = (base.metrics.rmse, base.metrics.overshoot);
    let mut v = Vec::new();
    for c in [
        Scheme::LpvSimplified,
        Scheme::LpvInverted,
        Scheme::FeedbackLinearization,
    ] {
        let Some(row) = stationary(r, a, Experiment::Nonlinear, c, t1) else {
            continue;
        };
        let (kr, ko) = (rd / row.metrics.rmse, od / row.metrics.overshoot);
        let sat = [1, 2]
            .iter()
            .filter_map(|ax| r.find(a, Experiment::Nonlinear, Output::Q, c, 1, t1, *ax))
            .map(|x| x.actuation.saturated_fraction)
            .fold(0.0, f64::max);
        let goal = c != Scheme::FeedbackLinearization;
        let met = kr >= NONLINEAR_GOAL.0 && ko >= NONLINEAR_GOAL.1;
        let mut cause = String::new();
        if goal && !met {
            if sat > 0.0 {
                cause = format!(
                    " A motor is at its limit {} % of the window; with ideal actuators the cut is {}.",
                    num(100.0 * sat),
                    ideal_cut(r, c, t1).unwrap_or_else(|| "not measured".into())
                );
            } else if r.gravity_coupling[1] > 1e-9 {
                let free = |s: Scheme| {
                    r.without_gravity
                        .iter()
                        .find(|x| x.actuators == a && x.system == Subject::Scheme(s) && x.axis == 2 && x.target == t1)
                        .map(|x| x.metrics.rmse)
                };
                if let (Some(x), Some(y)) = (free(Scheme::Decentralized), free(c)) {
                    cause = format!(
                        " Gravity couples the axes (axis 2's gravity torque changes by {} N m when axis 1 moves {GRAVITY_PROBE} rad) and the linearized model carries gravity only as its stiffness ∂g/∂q at the design pose, not the torque the loops' integrators hold: on the same robot without gravity the RMSE cut is {}×.",
                        num(r.gravity_coupling[1]),
                        num(x / y)
                    );
                }
            }
        }
        v.push(Finding {
            topic: Topic::NonlinearGoal,
            actuators: Some(a),
            statement: format!(
                "Nonlinear, unit step on axis 1, {}, {}: stationary-axis RMSE {} → {} rad ({}), overshoot {} → {} rad ({}){}.{cause}",
                c.title(),
                a.title(),
                num(rd),
                num(row.metrics.rmse),
                ratio_text(kr),
                num(od),
                num(row.metrics.overshoot),
                ratio_text(ko),
                if goal {
                    format!(
                        "; goal ≥ {}× and ≥ {}×: {}",
                        NONLINEAR_GOAL.0,
                        NONLINEAR_GOAL.1,
                        if met { "met" } else { "MISSED" }
                    )
                } else {
                    String::new()
                }
            ),
            numbers: vec![
                n("RMSE cut", kr, ""),
                n("overshoot cut", ko, ""),
                n("saturated", sat, "fraction of the window"),
            ],
            verdict: goal.then_some(if met { Verdict::Holds } else { Verdict::Fails }),
        });
    }
    v
}

fn ideal_cut(r: &StudyResult, c: Scheme, t1: f64) -> Option<String> {
    let a = Actuators::Ideal;
    let b = stationary(r, a, Experiment::Nonlinear, Scheme::Decentralized, t1)?;
    let x = stationary(r, a, Experiment::Nonlinear, c, t1)?;
    Some(format!(
        "{}× in RMSE and {}× in overshoot",
        num(b.metrics.rmse / x.metrics.rmse),
        num(b.metrics.overshoot / x.metrics.overshoot)
    ))
}

/// Why scheduling wins on M(q) alone and not on the full model, said once for every run where
/// it does (frozen / LPV ≥ 2 on M(q) alone, < 2 on the full model).
fn scheduling_cause(r: &StudyResult) -> Option<Finding> {
    let runs: Vec<String> = r
        .settings()
        .into_iter()
        .flat_map(|a| r.scheduling(a).into_iter().map(move |s| (a, s)))
        .filter(|(_, s)| s.gain_mass_matrix_only().is_some_and(|g| g >= 2.0) && s.gain() < 2.0)
        .map(|(a, s)| format!("{} at {} rad, {}", s.system.title(), num(s.target), a.name()))
        .collect();
    (!runs.is_empty()).then(|| Finding {
        topic: Topic::Scheduling,
        actuators: None,
        statement: format!(
            "Where scheduling wins on M(q) alone but not on the full model ({}), the two runs differ only by the velocity and gravity torques: what the scheduled decoupler cannot handle is that coupling, which the linearized model it is designed from has no term for (the velocity torques) or only as its slope ∂g/∂q at each pose (gravity).",
            runs.join("; ")
        ),
        numbers: Vec::new(),
        verdict: None,
    })
}

/// "k× lower" for a cut, "k× higher" for an increase.
pub fn ratio_text(k: f64) -> String {
    if k >= 1.0 {
        format!("{}× lower", num(k))
    } else {
        format!("{}× higher", num(1.0 / k))
    }
}

fn scheduling(r: &StudyResult, a: Actuators) -> Vec<Finding> {
    r.scheduling(a)
        .into_iter()
        .map(|s| {
            let only = s.gain_mass_matrix_only();
            Finding {
                topic: Topic::Scheduling,
                actuators: Some(a),
                statement: format!(
                    "Nonlinear, step of axis 2 to {} rad (M(q) changes along the run), {}, {}: stationary-axis RMSE {} rad re-designed every cycle, {} rad frozen at q = 0 (frozen / LPV = {}: scheduling {}){}.",
                    num(s.target),
                    s.system.title(),
                    a.title(),
                    num(s.lpv),
                    num(s.frozen),
                    num(s.gain()),
                    if s.gain() >= 2.0 {
                        "wins clearly"
                    } else if s.gain() > 1.0 {
                        "helps a little"
                    } else {
                        "does not help"
                    },
                    only.map_or(String::new(), |g| format!("; on M(q) alone frozen / LPV is {}", num(g)))
                ),
                numbers: vec![
                    n("LPV RMSE", s.lpv, "rad"),
                    n("frozen RMSE", s.frozen, "rad"),
                    n("frozen / LPV", s.gain(), ""),
                ],
                verdict: None,
            }
        })
        .collect()
}

fn tracking(r: &StudyResult, cfg: &StudyConfig, a: Actuators) -> Vec<Finding> {
    let mut v = Vec::new();
    for experiment in [Experiment::Lti, Experiment::Nonlinear] {
        let mut profiles = Vec::new();
        for x in r
            .tracking
            .iter()
            .filter(|x| x.actuators == a && x.experiment == experiment && x.loop_setting == LoopSetting::Thesis)
        {
            if !profiles.contains(&x.profile) {
                profiles.push(x.profile);
            }
        }
        for profile in profiles {
            let of = |axis: usize| {
                r.tracking
                    .iter()
                    .filter(|x| {
                        x.actuators == a
                            && x.experiment == experiment
                            && x.profile == profile
                            && x.axis == axis
                            && x.loop_setting == LoopSetting::Thesis
                    })
                    .map(|x| (x.system, x.rmse))
                    .collect::<Vec<_>>()
            };
            let text = |xs: &[(Subject, f64)]| {
                xs.iter()
                    .map(|(s, e)| format!("{} {}", s.title(), num(*e)))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let (moved, still) = (of(1), of(2));
            v.push(Finding {
                topic: Topic::Tracking,
                actuators: Some(a),
                statement: format!(
                    "{} tracking, {}, {} of {} rad on axis 1: tracking-error RMSE [rad] {}; axis 2 (held at 0) {}.",
                    experiment.title(),
                    a.title(),
                    profile_name(profile),
                    num(cfg.tracking_amplitude),
                    text(&moved),
                    text(&still)
                ),
                numbers: moved
                    .iter()
                    .map(|(s, e)| n(format!("{} axis 1", s.title()), *e, "rad"))
                    .chain(still.iter().map(|(s, e)| n(format!("{} axis 2", s.title()), *e, "rad")))
                    .collect(),
                verdict: None,
            });
        }
    }
    v
}

/// Two figures closer than this factor are a tie in a ranking (as the n-axis study's).
pub const TIE: f64 = 1.1;

/// On the industrial loop (docs/loop.md), the 7th-order move of axis 1 on the nonlinear
/// model: the controllers ranked there, whether decoupling adds to feedforward, and what
/// changed from the thesis's loop with the part of the loop that causes it.
fn industrial_loop(r: &StudyResult, cfg: &StudyConfig, a: Actuators) -> Vec<Finding> {
    use crate::tracking::Part;
    use flexjoint_runtime::trajectory::Profile;
    let is_move = |p: Profile| matches!(p, Profile::PointToPoint { .. });
    let Some(profile) = r.tracking.iter().map(|x| x.profile).find(|p| is_move(*p)) else {
        return Vec::new();
    };
    let rmse = |l: LoopSetting, s: Scheme, axis: usize| {
        r.tracking
            .iter()
            .find(|x| {
                x.actuators == a
                    && x.experiment == Experiment::Nonlinear
                    && x.profile == profile
                    && x.loop_setting == l
                    && x.system == Subject::Scheme(s)
                    && x.axis == axis
            })
            .map(|x| x.rmse)
    };
    if rmse(LoopSetting::Industrial, Scheme::DecentralizedFf, 1).is_none() {
        return Vec::new();
    }
    let what = format!(
        "{}, {} of {} rad on axis 1 (axis 2 held)",
        a.title(),
        profile_name(profile),
        num(cfg.tracking_amplitude)
    );
    let mut v = Vec::new();
    // The ranking in the industrial loop, by the held axis's RMSE (the coupling left).
    let mut ranked: Vec<(Scheme, f64, f64)> = Scheme::LOOP_COMPARISON
        .iter()
        .filter_map(|&s| {
            Some((
                s,
                rmse(LoopSetting::Industrial, s, 2)?,
                rmse(LoopSetting::Industrial, s, 1)?,
            ))
        })
        .collect();
    ranked.sort_by(|x, y| x.1.total_cmp(&y.1));
    let missing: Vec<&str> = Scheme::LOOP_COMPARISON
        .iter()
        .filter(|s| !ranked.iter().any(|x| x.0 == **s))
        .map(|s| s.title())
        .collect();
    let order = ranked
        .windows(2)
        .map(|w| if w[1].1 <= TIE * w[0].1 { " ≈ " } else { " < " })
        .zip(ranked.iter().skip(1))
        .fold(
            ranked.first().map(|x| x.0.title().to_string()).unwrap_or_default(),
            |acc, (sep, x)| acc + sep + x.0.title(),
        );
    let list = ranked
        .iter()
        .map(|(s, c, t)| format!("{} {} (axis 1: {})", s.title(), num(*c), num(*t)))
        .collect::<Vec<_>>()
        .join(", ");
    v.push(Finding {
        topic: Topic::IndustrialLoop,
        actuators: Some(a),
        statement: format!(
            "Industrial loop, {what}: the held axis's RMSE [rad] ranks {order} (ties within ×{}): {list}.{}",
            num(TIE),
            if missing.is_empty() {
                String::new()
            } else {
                format!(" No result (the run failed): {}.", missing.join(", "))
            }
        ),
        numbers: ranked
            .iter()
            .flat_map(|(s, c, t)| {
                [
                    n(format!("{} axis 2", s.title()), *c, "rad"),
                    n(format!("{} axis 1", s.title()), *t, "rad"),
                ]
            })
            .collect(),
        verdict: None,
    });
    // Does decoupling add to feedforward? The held axis's RMSE with an LPV decoupler on top
    // of the feedforward against the feedforward alone, in each loop.
    for l in [LoopSetting::Thesis, LoopSetting::Industrial] {
        let Some(base) = rmse(l, Scheme::DecentralizedFf, 2) else {
            continue;
        };
        let on_top: Vec<(Scheme, f64)> = [Scheme::LpvSimplifiedFf, Scheme::LpvInvertedFf]
            .into_iter()
            .filter_map(|s| Some((s, rmse(l, s, 2)?)))
            .collect();
        let Some(best) = on_top.iter().copied().min_by(|x, y| x.1.total_cmp(&y.1)) else {
            continue;
        };
        let gain = base / best.1;
        let verdict = if gain > TIE {
            Verdict::Holds
        } else if gain < 1.0 / TIE {
            Verdict::Fails
        } else {
            Verdict::Inconclusive
        };
        v.push(Finding {
            topic: Topic::IndustrialLoop,
            actuators: Some(a),
            statement: format!(
                "Decoupling adds to feedforward in the {}, {what}: the held axis's RMSE is {} rad with the feedforward alone, {} rad with {} on top (×{} lower{}).",
                l.title(),
                num(base),
                num(best.1),
                best.0.title(),
                num(gain),
                if verdict == Verdict::Inconclusive {
                    format!("; within the tie factor {}, so inconclusive", num(TIE))
                } else {
                    String::new()
                }
            ),
            numbers: std::iter::once(n("Decentralized + FF axis 2", base, "rad"))
                .chain(on_top.iter().map(|(s, e)| n(format!("{} axis 2", s.title()), *e, "rad")))
                .collect(),
            verdict: Some(verdict),
        });
    }
    // What changed from the thesis's loop, and the part of the loop that causes it: each part
    // alone on the thesis's loop, on the feedforward baseline's two axes.
    for axis in [1, 2] {
        let (Some(thesis), Some(industrial)) = (
            rmse(LoopSetting::Thesis, Scheme::DecentralizedFf, axis),
            rmse(LoopSetting::Industrial, Scheme::DecentralizedFf, axis),
        ) else {
            continue;
        };
        let parts: Vec<(Part, f64)> = Part::ALL
            .into_iter()
            .filter_map(|p| {
                r.loop_parts
                    .iter()
                    .find(|x| {
                        x.actuators == a
                            && x.part == p
                            && x.system == Subject::Scheme(Scheme::DecentralizedFf)
                            && x.axis == axis
                    })
                    .map(|x| (p, x.rmse))
            })
            .collect();
        let Some(cause) = parts.iter().copied().max_by(|x, y| x.1.total_cmp(&y.1)) else {
            continue;
        };
        v.push(Finding {
            topic: Topic::IndustrialLoop,
            actuators: Some(a),
            statement: format!(
                "From the thesis's loop to the industrial one, {what}: Decentralized + FF axis {axis} RMSE {} → {} rad (×{}). Each part of the loop alone on the thesis's loop gives {}: the {} accounts for {} % of the industrial loop's RMSE.",
                num(thesis),
                num(industrial),
                num(industrial / thesis),
                parts
                    .iter()
                    .map(|(p, e)| format!("{} {} rad", p.title(), num(*e)))
                    .collect::<Vec<_>>()
                    .join(", "),
                cause.0.title(),
                num((100.0 * cause.1 / industrial).round()),
            ),
            numbers: [
                n(format!("thesis loop axis {axis}"), thesis, "rad"),
                n(format!("industrial loop axis {axis}"), industrial, "rad"),
            ]
            .into_iter()
            .chain(parts.iter().map(|(p, e)| n(format!("{} alone axis {axis}", p.title()), *e, "rad")))
            .collect(),
            verdict: None,
        });
    }
    v
}

/// The phase margin the industrial loop's delay and current loop take from each tuned loop
/// (tables/tuning.csv): the range over every loop, and the q loops the nonlinear runs use.
fn delay_margins(r: &StudyResult, cfg: &StudyConfig) -> Option<Finding> {
    let lost: Vec<(&crate::loops::TuningRow, f64, f64)> = r
        .tuning
        .iter()
        .filter_map(|row| {
            let (m, _) = row.industrial_margins?;
            let lost = row.margins.phase_deg - m.phase_deg;
            lost.is_finite().then_some((row, lost, m.phase_deg))
        })
        .collect();
    let (lo, hi) = lost
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x.1), b.max(x.1)));
    let q_loops: Vec<String> = lost
        .iter()
        .filter(|(row, ..)| row.output == Output::Q && row.system == System::Original)
        .map(|(row, l, m)| format!("axis {} {}° (left {}°)", row.axis, num(*l), num(*m)))
        .collect();
    if lost.is_empty() {
        return None;
    }
    let lm = cfg.industrial_loop;
    Some(Finding {
        topic: Topic::IndustrialLoop,
        actuators: None,
        statement: format!(
            "The industrial loop's {} period{} of computation delay and its current loop take {}° to {}° of phase margin from the {} tuned loops (tables/tuning.csv, phase_margin_lost_deg); the original system's q loops lose {}.",
            lm.delay,
            if lm.delay == 1 { "" } else { "s" },
            num(lo),
            num(hi),
            lost.len(),
            q_loops.join(", ")
        ),
        numbers: vec![
            n("least phase margin lost", lo, "deg"),
            n("most phase margin lost", hi, "deg"),
        ],
        verdict: None,
    })
}

/// The name of a reference profile in prose.
pub fn profile_name(p: flexjoint_runtime::trajectory::Profile) -> String {
    use flexjoint_runtime::trajectory::Profile;
    match p {
        Profile::Step => "step".into(),
        Profile::Ramp { duration } => format!("ramp over {} s", num(duration)),
        Profile::Sine { period } => format!("sine of period {} s", num(period)),
        Profile::PointToPoint { duration } => format!("7th-order move over {} s", num(duration)),
    }
}

fn variants(r: &StudyResult) -> Option<Finding> {
    let f = r.frequency.as_ref()?;
    let parts: Vec<String> = f
        .variants
        .iter()
        .map(|(variant, m)| match m {
            Ok(_) => format!("{variant:?} realizable"),
            Err(e) => format!("{variant:?} not realizable ({e})"),
        })
        .collect();
    Some(Finding {
        topic: Topic::SimplifiedVariants,
        actuators: None,
        statement: format!(
            "Simplified decoupler variants (4.43)–(4.45) at q = 0: {}; every realizable one makes G D diagonal, with different diagonals; the study runs V1 (4.41).",
            parts.join("; ")
        ),
        numbers: Vec::new(),
        verdict: None,
    })
}

fn loop_name(t: &crate::loops::TuningRow) -> String {
    format!("{} {} axis {}", output_name(t.output), t.system.name(), t.axis)
}

fn margins(r: &StudyResult) -> Finding {
    let (mut pm, mut gm) = ((f64::INFINITY, String::new()), (f64::INFINITY, String::new()));
    for t in &r.tuning {
        let name = loop_name(t);
        for (m, which) in std::iter::once((t.margins, name.clone()))
            .chain(t.velocity_margins.map(|m| (m, format!("{name} (inner loop)"))))
        {
            if m.phase_deg < pm.0 {
                pm = (m.phase_deg, which.clone());
            }
            if m.gain_db < gm.0 {
                gm = (m.gain_db, which);
            }
        }
    }
    Finding {
        topic: Topic::Margins,
        actuators: None,
        statement: format!(
            "Stability margins of the tuned loops (sampling delay included): the smallest phase margin is {}° ({}), the smallest gain margin {} dB ({}).",
            num(pm.0),
            pm.1,
            num(gm.0),
            gm.1
        ),
        numbers: vec![
            n("smallest phase margin", pm.0, "°"),
            n("smallest gain margin", gm.0, "dB"),
        ],
        verdict: None,
    }
}

/// Whether the loops meet their specifications, said for the loop it was checked in.
fn specifications(r: &StudyResult) -> Finding {
    let mut unmet = Vec::new();
    let mut loops = 0;
    for t in &r.tuning {
        loops += 1 + usize::from(t.velocity.is_some());
        if !t.meets {
            unmet.push(loop_name(t));
        }
        if let Some((_, _, false)) = t.velocity {
            unmet.push(format!("{}, inner velocity loop", loop_name(t)));
        }
    }
    let met = loops - unmet.len();
    Finding {
        topic: Topic::Specifications,
        actuators: None,
        statement: format!(
            "{met} of {loops} tuned loops meet their specification in the loop they were checked in: the continuous design with the sampling delay and the discrete loop, linear and unsaturated, at q = 0{}. Saturation and the nonlinear plant are not part of that check (see the saturation finding for the runs that saturate or do not settle).",
            if unmet.is_empty() {
                String::new()
            } else {
                format!("; not met: {}", unmet.join(", "))
            }
        ),
        numbers: vec![
            n("loops meeting the spec", met as f64, "loops"),
            n("loops", loops as f64, "loops"),
        ],
        verdict: Some(if unmet.is_empty() {
            Verdict::Holds
        } else {
            Verdict::Fails
        }),
    }
}

// ---------------------------------------------------------------- key numbers

/// One headline: how much the best decoupled system (or controller) cuts the stationary
/// axis against the uncompensated loops for a step of axis 1, beside the thesis's figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyNumber {
    pub actuators: Actuators,
    pub experiment: Experiment,
    pub target: f64,
    /// The uncompensated loops (the original system, or the decentralized controller).
    pub baseline: Subject,
    pub best: Subject,
    pub baseline_rmse: f64,
    pub best_rmse: f64,
    /// baseline RMSE / best RMSE (above 1: the best helps), and the same for the overshoot.
    pub cut: f64,
    pub overshoot_cut: f64,
    /// The thesis's cut at the same step by its best subject (Tables 5.1 and 5.8).
    pub thesis_cut: Option<f64>,
    pub thesis_best: Option<Subject>,
    /// Whether the goal ([`NONLINEAR_GOAL`]) is met (the nonlinear experiment only).
    pub goal_met: Option<bool>,
    /// The best's cost per control cycle [ns] (measured on the nonlinear run).
    pub cost_ns: Option<f64>,
}

/// Key numbers of the LTI (output q) and nonlinear experiments for every setting and step size.
pub fn key_numbers(r: &StudyResult, cfg: &StudyConfig) -> Vec<KeyNumber> {
    let values = thesis::values();
    let mut out = Vec::new();
    let systems = System::ALL.map(Subject::from);
    let schemes = [
        Scheme::Decentralized,
        Scheme::LpvSimplified,
        Scheme::LpvInverted,
        Scheme::FeedbackLinearization,
    ]
    .map(Subject::from);
    for a in r.settings() {
        let cases: [(Experiment, &[Subject]); 2] = [(Experiment::Lti, &systems), (Experiment::Nonlinear, &schemes)];
        for (experiment, subjects) in cases {
            for &target in &cfg.targets {
                let metrics = |s: Subject| stationary(r, a, experiment, s, target).map(|x| x.metrics);
                let Some(base) = metrics(subjects[0]) else { continue };
                let Some((best, bm)) = subjects[1..]
                    .iter()
                    .filter_map(|s| Some((*s, metrics(*s)?)))
                    .min_by(|x, y| x.1.rmse.total_cmp(&y.1.rmse))
                else {
                    continue;
                };
                let thesis_rmse =
                    |s: Subject| thesis::value(&values, experiment, Output::Q, Metric::Rmse, s, 1, target, 2);
                let thesis_best = subjects[1..]
                    .iter()
                    .filter_map(|s| Some((*s, thesis_rmse(*s)?)))
                    .min_by(|x, y| x.1.total_cmp(&y.1));
                let thesis_cut = match (thesis_rmse(subjects[0]), thesis_best) {
                    (Some(b), Some((_, x))) if x > 0.0 => Some(b / x),
                    _ => None,
                };
                let cut = base.rmse / bm.rmse;
                let overshoot_cut = base.overshoot / bm.overshoot;
                out.push(KeyNumber {
                    actuators: a,
                    experiment,
                    target,
                    baseline: subjects[0],
                    best,
                    baseline_rmse: base.rmse,
                    best_rmse: bm.rmse,
                    cut,
                    overshoot_cut,
                    thesis_cut,
                    thesis_best: thesis_best.map(|(s, _)| s),
                    goal_met: (experiment == Experiment::Nonlinear && target == cfg.unit_step())
                        .then_some(cut >= NONLINEAR_GOAL.0 && overshoot_cut >= NONLINEAR_GOAL.1),
                    cost_ns: match best {
                        Subject::Scheme(c) => r.costs.iter().find(|(x, _)| *x == c).map(|(_, ns)| *ns),
                        Subject::System(_) => None,
                    },
                });
            }
        }
    }
    out
}

// ---------------------------------------------------------------- the thesis's findings

/// How far a thesis finding reproduces in one setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reproduction {
    Reproduced,
    Partly,
    NotReproduced,
    /// A statistic whose interval cannot tell (robustness at few samples).
    Inconclusive,
    /// The experiment behind it did not run (a setting, `--quick`'s single step size, or no
    /// robustness samples).
    NotMeasured,
}

impl Reproduction {
    pub fn name(self) -> &'static str {
        match self {
            Reproduction::Reproduced => "reproduced",
            Reproduction::Partly => "partly",
            Reproduction::NotReproduced => "not_reproduced",
            Reproduction::Inconclusive => "inconclusive",
            Reproduction::NotMeasured => "not_measured",
        }
    }
}

/// One of the thesis's findings beside the study's verdicts.
#[derive(Debug, Clone, PartialEq)]
pub struct ThesisFinding {
    /// A stable identifier (`lti_dynamic_decouplers_cancel`, …).
    pub finding: &'static str,
    pub thesis_says: &'static str,
    pub ideal: Reproduction,
    pub limited: Reproduction,
    /// What the study measured, in both settings.
    pub measured: String,
    /// For each difference, the cause the experiment that isolates it measured.
    pub measured_cause: String,
}

/// A measurement in one setting: the verdict and what it rests on.
struct Measured {
    verdict: Reproduction,
    text: String,
}

fn not_measured(a: Actuators) -> Measured {
    Measured {
        verdict: Reproduction::NotMeasured,
        text: format!("{}: not run", a.title()),
    }
}

/// Builds a finding from a measurement per setting and a cause (given both measurements).
fn thesis_finding(
    finding: &'static str,
    thesis_says: &'static str,
    r: &StudyResult,
    measure: impl Fn(Actuators) -> Option<Measured>,
    cause: impl Fn(&Measured, &Measured) -> String,
) -> ThesisFinding {
    let ran = r.settings();
    let get = |a: Actuators| {
        if ran.contains(&a) {
            measure(a).unwrap_or_else(|| not_measured(a))
        } else {
            not_measured(a)
        }
    };
    let (ideal, limited) = (get(Actuators::Ideal), get(Actuators::Limited));
    ThesisFinding {
        finding,
        thesis_says,
        measured: format!("{}; {}", ideal.text, limited.text),
        measured_cause: cause(&ideal, &limited),
        ideal: ideal.verdict,
        limited: limited.verdict,
    }
}

/// The thesis's findings (chapter 5 and its conclusions), each with the study's verdict in
/// both actuator settings. `robust` supplies the robustness study's test, when it ran.
pub fn thesis_findings(r: &StudyResult, cfg: &StudyConfig, robust: Option<&RobustnessResult>) -> Vec<ThesisFinding> {
    let t1 = cfg.unit_step();
    let values = thesis::values();
    let mut v = Vec::new();
    // 1. LTI dynamic decouplers cancel the coupling.
    v.push(thesis_finding(
        "lti_dynamic_decouplers_cancel",
        "On the LTI model the ideal, simplified and inverted decouplers cancel the coupling: the stationary axis stays at round-off (Tables 5.1–5.6: 1e-16 to 1e-10 rad).",
        r,
        |a| {
            let mut worst = 0.0f64;
            let mut found = false;
            for out in crate::OUTPUTS {
                for s in [System::Ideal, System::Simplified, System::Inverted] {
                    for moved in 1..=2 {
                        let row = |axis| r.find(a, Experiment::Lti, out, s, moved, t1, axis);
                        if let (Some(m), Some(c)) = (row(moved), row(3 - moved)) {
                            worst = worst.max(c.metrics.rmse / m.metrics.rmse);
                            found = true;
                        }
                    }
                }
            }
            found.then(|| Measured {
                verdict: if worst <= LTI_CANCEL_BOUND {
                    Reproduced
                } else if worst <= 0.1 {
                    Partly
                } else {
                    NotReproduced
                },
                text: format!("{}: stationary/moved RMSE ≤ {}", a.title(), num(worst)),
            })
        },
        |_, l| match l.verdict {
            Reproduced | NotMeasured => String::new(),
            _ => saturation_cause(r, t1),
        },
    ));
    // 2. Static is worse; 3. SVD is better (Tables 5.1–5.2, stationary axis).
    for (id, says, system, worse) in [
        (
            "static_decoupler_worsens_coupling",
            "The static decoupler exacerbates the coupling (Table 5.1, unit steps: stationary-axis RMSE 0.0250 vs 0.0141 original for a step of axis 2, 0.0767 vs 0.0525 for axis 1).",
            System::Static,
            true,
        ),
        (
            "svd_decoupler_reduces_coupling",
            "The SVD decoupler reduces the coupling (Table 5.1, unit steps: stationary-axis RMSE 0.0041 vs 0.0141 original for a step of axis 2, 0.0004 vs 0.0525 for axis 1).",
            System::Svd,
            false,
        ),
    ] {
        v.push(thesis_finding(
            id,
            says,
            r,
            |a| {
                let ratios: Vec<(usize, f64)> = (1..=2)
                    .filter_map(|moved| {
                        let other = 3 - moved;
                        let d = r.find(a, Experiment::Lti, Output::Q, system, moved, t1, other)?;
                        let o = r.find(a, Experiment::Lti, Output::Q, System::Original, moved, t1, other)?;
                        Some((moved, d.metrics.rmse / o.metrics.rmse))
                    })
                    .collect();
                (!ratios.is_empty()).then(|| {
                    let agree = ratios
                        .iter()
                        .filter(|(_, k)| if worse { *k > 1.0 } else { *k < 1.0 })
                        .count();
                    Measured {
                        verdict: match agree {
                            k if k == ratios.len() => Reproduced,
                            0 => NotReproduced,
                            _ => Partly,
                        },
                        text: format!(
                            "{}: stationary RMSE / original's {}",
                            a.title(),
                            ratios
                                .iter()
                                .map(|(m, k)| format!("{} (step of axis {m})", num(*k)))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    }
                })
            },
            |i, _| {
                if i.verdict == Reproduced {
                    return String::new();
                }
                let mut parts = gershgorin_cause(r, system);
                if system == System::Svd {
                    parts.extend(svd_mismatch_cause(r, cfg));
                }
                parts.join(" ")
            },
        ));
    }
    // 4. Simplified is the best trade-off under model error.
    v.push(thesis_finding(
        "simplified_best_tradeoff_under_model_error",
        "The ideal decoupler is very sensitive to model error; the simplified one is the best trade-off (§5.5).",
        r,
        |a| {
            let Some(rb) = robust else {
                return Some(Measured {
                    verdict: Reproduction::NotMeasured,
                    text: format!("{}: no robustness samples", a.title()),
                });
            };
            let c = rb.claim.iter().find(|c| c.actuators == a)?;
            Some(Measured {
                verdict: match c.verdict {
                    Verdict::Holds => Reproduced,
                    Verdict::Fails => NotReproduced,
                    Verdict::Inconclusive => Reproduction::Inconclusive,
                },
                text: match c.log_ratio_median {
                    Some(i) => format!(
                        "{}: median degradation ratio simplified / ideal {} [95 % {}, {}] over {} samples",
                        a.title(),
                        num(f64::exp(i.estimate)),
                        num(f64::exp(i.low)),
                        num(f64::exp(i.high)),
                        i.n
                    ),
                    None => format!("{}: too few samples for an interval", a.title()),
                },
            })
        },
        |i, l| {
            if [i.verdict, l.verdict].iter().all(|x| *x == Reproduced || *x == NotMeasured) {
                String::new()
            } else {
                "The paired ratio compares each decoupler's stationary-axis RMSE with its own on the nominal plant, sample by sample; where the interval contains 1 more samples are needed to tell (--samples)."
                    .into()
            }
        },
    ));
    // 5. LPV ≈ LTI near q₀ (figure 5.33).
    v.push(thesis_finding(
        "lpv_model_close_to_lti_model",
        "The LPV model's responses are close to the LTI model's near q₀ (figure 5.33).",
        r,
        |a| {
            let dev = r.lpv_vs_lti(a);
            let step = cfg.lpv_steps[1].1.abs().max(cfg.lpv_steps[0].1.abs());
            let worst = dev.iter().map(|x| x.1).fold(f64::NAN, f64::max);
            (!dev.is_empty()).then(|| Measured {
                verdict: if worst <= 0.02 * step {
                    Reproduced
                } else if worst <= 0.1 * step {
                    Partly
                } else {
                    NotReproduced
                },
                text: format!(
                    "{}: largest |q_LPV − q_LTI| {} rad ({} of the {} rad step)",
                    a.title(),
                    num(worst),
                    num(worst / step),
                    num(step)
                ),
            })
        },
        |i, l| {
            if i.verdict == Reproduced && l.verdict == Reproduced {
                String::new()
            } else {
                lpv_cause(r)
            }
        },
    ));
    // 6. Nonlinear: LPV simplified / inverted cut ≈ 9× / 7× (RMSE), 41× / 40× (overshoot).
    let thesis_cut = |s: Scheme, m: Metric| {
        let b = thesis::value(
            &values,
            Experiment::Nonlinear,
            Output::Q,
            m,
            Scheme::Decentralized.into(),
            1,
            1.0,
            2,
        )?;
        let x = thesis::value(&values, Experiment::Nonlinear, Output::Q, m, s.into(), 1, 1.0, 2)?;
        Some(b / x)
    };
    v.push(thesis_finding(
        "nonlinear_lpv_decouplers_cut_coupling",
        "On the nonlinear plant the LPV simplified and inverted decouplers cut the stationary axis's RMSE about 9× and 7× and its overshoot about 41× and 40× (Tables 5.8–5.9, unit step).",
        r,
        |a| {
            let base = stationary(r, a, Experiment::Nonlinear, Scheme::Decentralized, t1)?;
            let mut verdicts = Vec::new();
            let mut parts = Vec::new();
            for s in [Scheme::LpvSimplified, Scheme::LpvInverted] {
                let x = stationary(r, a, Experiment::Nonlinear, s, t1)?;
                let (kr, ko) = (base.metrics.rmse / x.metrics.rmse, base.metrics.overshoot / x.metrics.overshoot);
                let (tr, to) = (thesis_cut(s, Metric::Rmse)?, thesis_cut(s, Metric::Overshoot)?);
                verdicts.push(if kr >= tr / 2.0 && ko >= to / 2.0 {
                    Reproduced
                } else if kr >= 2.0 && ko >= 2.0 {
                    Partly
                } else {
                    NotReproduced
                });
                parts.push(format!("{} {}× / {}×", s.title(), num(kr), num(ko)));
            }
            Some(Measured {
                verdict: combine(&verdicts),
                text: format!("{}: RMSE / overshoot cut {}", a.title(), parts.join(", ")),
            })
        },
        |i, l| nonlinear_cause(r, t1, i, l),
    ));
    // 7. Uncompensated coupling grows with the step, decoupled stays flat (Table 5.8).
    v.push(thesis_finding(
        "coupling_grows_with_step_decoupled_flat",
        "Uncompensated, the stationary axis's RMSE grows with the step (0.0797 → 0.1989 rad from 1 to 5 rad, Table 5.8) while the LPV-decoupled ones stay nearly flat (0.0091 → 0.0054 simplified, 0.0112 → 0.0167 inverted).",
        r,
        |a| {
            let (lo, hi) = (cfg.targets.first()?, cfg.targets.last()?);
            if lo == hi {
                return None;
            }
            let growth = |s: Scheme| {
                Some(
                    stationary(r, a, Experiment::Nonlinear, s, *hi)?.metrics.rmse
                        / stationary(r, a, Experiment::Nonlinear, s, *lo)?.metrics.rmse,
                )
            };
            let gd = growth(Scheme::Decentralized)?;
            let (gs, gi) = (growth(Scheme::LpvSimplified)?, growth(Scheme::LpvInverted)?);
            let flatter = [gs, gi].iter().filter(|g| **g < gd).count();
            Some(Measured {
                verdict: match flatter {
                    2 => Reproduced,
                    1 => Partly,
                    _ => NotReproduced,
                },
                text: format!(
                    "{}: RMSE at {} rad / at {} rad: decentralized {}, LPV simplified {}, LPV inverted {}",
                    a.title(),
                    num(*hi),
                    num(*lo),
                    num(gd),
                    num(gs),
                    num(gi)
                ),
            })
        },
        |i, l| {
            if i.verdict == NotMeasured && l.verdict == NotMeasured {
                return "Needs more than one step size (the full study, not --quick).".into();
            }
            if l.verdict == Reproduced || l.verdict == NotMeasured {
                return String::new();
            }
            let sat = (Scheme::ALL.iter())
                .filter_map(|s| {
                    let hi = cfg.targets.last()?;
                    stationary(r, Actuators::Limited, Experiment::Nonlinear, *s, *hi)
                        .map(|x| (*s, x.actuation.saturated_fraction))
                })
                .map(|(s, f)| format!("{} {} %", s.title(), num(100.0 * f)))
                .collect::<Vec<_>>();
            format!(
                "With limited actuators the larger steps saturate the stationary axis's motor (fraction of the window at the largest step: {}), and the torque the decoupler cannot deliver grows with the step; with ideal actuators the same runs show the thesis's trend as measured above.",
                sat.join(", ")
            )
        },
    ));
    // 8. Simplified slightly better than inverted on the nonlinear plant.
    v.push(thesis_finding(
        "simplified_beats_inverted_on_nonlinear_plant",
        "On the nonlinear plant the simplified decoupler is slightly better than the inverted one (Table 5.8: 0.0091 vs 0.0112 rad at the unit step, and at every step).",
        r,
        |a| {
            let ratios: Vec<f64> = cfg
                .targets
                .iter()
                .filter_map(|t| {
                    Some(
                        stationary(r, a, Experiment::Nonlinear, Scheme::LpvSimplified, *t)?.metrics.rmse
                            / stationary(r, a, Experiment::Nonlinear, Scheme::LpvInverted, *t)?.metrics.rmse,
                    )
                })
                .collect();
            let better = ratios.iter().filter(|k| **k <= 1.0).count();
            (!ratios.is_empty()).then(|| Measured {
                verdict: match better {
                    k if k == ratios.len() => Reproduced,
                    0 => NotReproduced,
                    _ => Partly,
                },
                text: format!(
                    "{}: simplified / inverted stationary RMSE {}",
                    a.title(),
                    ratios.iter().map(|k| num(*k)).collect::<Vec<_>>().join(", ")
                ),
            })
        },
        |i, l| simplified_vs_inverted_cause(r, t1, i, l),
    ));
    // 9. FL is too costly.
    v.push(thesis_finding(
        "feedback_linearization_too_costly",
        "Feedback linearization is computationally heavy compared with linear decoupling (§5.7: \"a computationally heavy nonlinear law\").",
        r,
        |a| {
            let cost = |s: Scheme| r.costs.iter().find(|(x, _)| *x == s).map(|(_, ns)| *ns);
            let fl = cost(Scheme::FeedbackLinearization)?;
            let lpv = cost(Scheme::LpvSimplified)?.max(cost(Scheme::LpvInverted)?);
            let share = fl * 1e-9 / cfg.period;
            Some(Measured {
                verdict: if fl > lpv && share > 0.1 {
                    Reproduced
                } else if fl > lpv {
                    Partly
                } else {
                    NotReproduced
                },
                text: format!(
                    "{}: FL {} ns per cycle, the LPV decouplers up to {} ns ({} % of the {} ms period for FL)",
                    a.title(),
                    num(fl),
                    num(lpv),
                    num(100.0 * share),
                    num(cfg.period * 1e3)
                ),
            })
        },
        |i, _| match i.verdict {
            Reproduced | NotMeasured => String::new(),
            Partly => "Measured by replaying each controller, sensor included, on its own nonlinear run (best of 3, this machine): the generated law costs more than a decoupler cycle but a small share of the control period.".into(),
            _ => "Measured by replaying each controller, sensor included, on its own nonlinear run (best of 3, this machine): the generated, allocation-free law is cheaper than re-designing an LPV decoupler from G(s, q) and running its realization every cycle.".into(),
        },
    ));
    v
}

use Reproduction::{NotMeasured, NotReproduced, Partly, Reproduced};

fn combine(v: &[Reproduction]) -> Reproduction {
    if v.iter().all(|x| *x == Reproduced) {
        Reproduced
    } else if v.iter().all(|x| *x == NotReproduced) {
        NotReproduced
    } else {
        Partly
    }
}

/// Why the limited LTI runs do not cancel: the stationary axis's motor saturating.
fn saturation_cause(r: &StudyResult, t1: f64) -> String {
    let mut parts = Vec::new();
    for s in [System::Ideal, System::Simplified, System::Inverted] {
        for moved in 1..=2 {
            let other = 3 - moved;
            let lim = r.find(Actuators::Limited, Experiment::Lti, Output::Q, s, moved, t1, other);
            let ideal = r.find(Actuators::Ideal, Experiment::Lti, Output::Q, s, moved, t1, other);
            if let (Some(l), Some(i)) = (lim, ideal)
                && l.actuation.saturated_fraction > 0.0
            {
                {
                    parts.push(format!(
                        "{}, step of axis {moved}: the stationary motor saturates {} % of the window (unlimited it would need {} N m, its limit is {} N m)",
                        s.title(),
                        num(100.0 * l.actuation.saturated_fraction),
                        num(i.actuation.peak_motor_torque),
                        num(l.actuation.motor_torque_limit)
                    ));
                }
            }
        }
    }
    if parts.is_empty() {
        "With limited actuators the moved axis's motor saturates; the conditioned decouplers keep the cancellation as far as the stationary axis's motor can deliver it.".into()
    } else {
        format!(
            "The ideal-actuator runs isolate saturation: they cancel. With limits, {}; the torque it cannot deliver reaches the stationary axis.",
            parts.join("; ")
        )
    }
}

/// The Gershgorin ratio of the decoupled system at each loop's crossover against G's.
fn gershgorin_cause(r: &StudyResult, s: System) -> Vec<String> {
    let Some(f) = &r.frequency else { return Vec::new() };
    let zeta = |sys: System, i: usize, w: f64| {
        let k = f
            .omegas
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 / w).ln().abs().total_cmp(&(b.1 / w).ln().abs()))?
            .0;
        f.gershgorin.iter().find(|(x, _)| *x == sys).map(|(_, z)| z[k][i])
    };
    r.tuning
        .iter()
        .filter(|t| t.output == Output::Q && t.system == s)
        .filter_map(|t| {
            let (j, w) = (t.axis, t.achieved.crossover);
            let i = 3 - j;
            let (zd, zo) = (zeta(s, i - 1, w)?, zeta(System::Original, i - 1, w)?);
            Some(format!(
                "A step on axis {j} reaches axis {i} through row {i}, whose Gershgorin ratio at loop {j}'s crossover ({} rad/s) is ζ{i} = {} against {} for G ({} interaction).",
                num(w),
                num(zd),
                num(zo),
                if zd > zo { "more" } else { "less" }
            ))
        })
        .collect()
}

/// SVD: the coupling that the rotation of two unequal channel responses leaves by itself.
/// With Uᵀ G V diagonal, a unit step of axis 1 moves axis 2 by U₂₁U₁₁(y₁ − y₂)(t), y_k the
/// channels' closed-loop step responses: computed from the designs, against the run.
fn svd_mismatch_cause(r: &StudyResult, cfg: &StudyConfig) -> Option<String> {
    use flexjoint_runtime::decouple::Decoupler;
    let d = r.designs.as_ref()?.get(Output::Q, System::Svd);
    let Decoupler::Svd { post, .. } = d.decoupler else {
        return None;
    };
    let window = cfg.lti_duration_of(Output::Q);
    let step = |k: usize| flexjoint_runtime::tune::closed_loop_step(&d.loops[k].closed_loop(&d.diagonal[k]), window);
    let ((t1, y1), (t2, y2)) = (step(0)?, step(1)?);
    // y₂ at t₁'s samples (linear interpolation; both grids start at 0).
    let at = |t: f64| {
        let k = t2.partition_point(|x| *x <= t).clamp(1, t2.len() - 1);
        let (a, b) = (t2[k - 1], t2[k]);
        let w = if b > a {
            ((t - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        y2[k - 1] + w * (y2[k] - y2[k - 1])
    };
    // U = postᵀ: U₂₁ U₁₁ = post[0][1] · post[0][0].
    let k = post[0][1] * post[0][0];
    let inside: Vec<f64> = t1
        .iter()
        .zip(&y1)
        .filter(|(t, _)| **t <= window)
        .map(|(t, y)| k * (y - at(*t)))
        .collect();
    let predicted = (inside.iter().map(|y| y * y).sum::<f64>() / inside.len().max(1) as f64).sqrt();
    let measured = stationary(r, Actuators::Ideal, Experiment::Lti, System::Svd, cfg.unit_step())?
        .metrics
        .rmse;
    Some(format!(
        "The SVD channels' closed loops differ (tuned on σ₁ and σ₂ of G(jω₀)): their rotated mismatch alone, U₂₁U₁₁(y₁ − y₂), gives a stationary-axis RMSE of {} rad for the unit step of axis 1, against {} rad measured (ideal actuators), {} % of it; the rest is Uᵀ G V's off-diagonal away from ω₀.",
        num(predicted),
        num(measured),
        num(100.0 * predicted / measured)
    ))
}

/// How far the inertial coupling moves from q₀ along the LPV run.
fn lpv_cause(r: &StudyResult) -> String {
    match r.lpv_coupling {
        Some((k0, k)) => format!(
            "The run leaves q₀ (axis 2 steps to 2 rad): along it the inertial coupling κ = m₁₂/√(m₁₁m₂₂) goes from {} at q₀ to {}, and the LTI model keeps M(q₀) and the decouplers designed there.",
            num(k0),
            num(k)
        ),
        None => String::new(),
    }
}

/// Which step of the chain full model → M(q) alone → without friction removes the most.
fn largest_drop(full: f64, only: f64, frictionless: f64) -> &'static str {
    let (velocity, friction, rest) = (full - only, only - frictionless, frictionless);
    if velocity >= friction && velocity >= rest {
        "the velocity and gravity torques"
    } else if friction >= rest {
        "the motor friction"
    } else {
        "the sampled, re-designed decoupler itself"
    }
}

/// The isolation chain of one scheme's stationary RMSE at the unit step in `a`: the full
/// model, M(q) alone, M(q) alone without friction.
fn chain(r: &StudyResult, a: Actuators, s: Scheme, t1: f64) -> Option<(f64, f64, f64)> {
    let of = |rows: &[Row]| {
        rows.iter()
            .find(|x| {
                x.actuators == a && x.system == Subject::Scheme(s) && x.moved_axis == 1 && x.axis == 2 && x.target == t1
            })
            .map(|x| x.metrics.rmse)
    };
    Some((
        stationary(r, a, Experiment::Nonlinear, s, t1)?.metrics.rmse,
        of(&r.mass_matrix_only)?,
        of(&r.frictionless)?,
    ))
}

fn chain_text(r: &StudyResult, a: Actuators, t1: f64) -> Option<String> {
    let parts: Vec<String> = [Scheme::LpvSimplified, Scheme::LpvInverted]
        .iter()
        .filter_map(|s| {
            let (f, m, z) = chain(r, a, *s, t1)?;
            Some(format!(
                "{} {} → {} → {} rad (most from {})",
                s.title(),
                num(f),
                num(m),
                num(z),
                largest_drop(f, m, z)
            ))
        })
        .collect();
    (!parts.is_empty()).then(|| {
        format!(
            "{}: the decoupled stationary RMSE on the full model → on M(q) alone (no Coriolis, centrifugal or gravity torques) → on M(q) alone without motor friction: {}.",
            a.title(),
            parts.join("; ")
        )
    })
}

/// What isolates the nonlinear cut's difference from the thesis: saturation (ideal vs
/// limited) and the chain full model → M(q) alone → without friction.
fn nonlinear_cause(r: &StudyResult, t1: f64, i: &Measured, l: &Measured) -> String {
    let mut parts = Vec::new();
    if let Some(d) = stationary(r, Actuators::Ideal, Experiment::Nonlinear, Scheme::Decentralized, t1) {
        parts.push(format!(
            "The uncompensated coupling here is {} rad (the thesis's robot: 0.0797 rad), so the same residual makes a smaller cut.",
            num(d.metrics.rmse)
        ));
    }
    for (a, m) in [(Actuators::Ideal, i), (Actuators::Limited, l)] {
        if m.verdict != Reproduced && m.verdict != NotMeasured {
            parts.extend(chain_text(r, a, t1));
        }
    }
    if l.verdict != Reproduced && l.verdict != NotMeasured {
        parts.push("With limited actuators the compensating torque also saturates (the saturation finding); the ideal-actuator runs isolate that.".into());
    }
    parts.join(" ")
}

fn simplified_vs_inverted_cause(r: &StudyResult, t1: f64, i: &Measured, l: &Measured) -> String {
    let mut parts = Vec::new();
    for (a, m) in [(Actuators::Ideal, i), (Actuators::Limited, l)] {
        if m.verdict == Reproduced || m.verdict == NotMeasured {
            continue;
        }
        if let (Some(s), Some(v)) = (
            chain(r, a, Scheme::LpvSimplified, t1),
            chain(r, a, Scheme::LpvInverted, t1),
        ) {
            parts.push(format!(
                "{}: simplified vs inverted on the full model {} vs {} rad, on M(q) alone {} vs {}, without friction {} vs {}: {}.",
                a.title(),
                num(s.0),
                num(v.0),
                num(s.1),
                num(v.1),
                num(s.2),
                num(v.2),
                if s.2 / v.2 < 0.5 * s.0 / v.0 {
                    "the gap comes mostly from the motor friction, which neither decoupler sees and each structure's loops reject differently (simplified runs its own loops, tuned on det G / G_jj; inverted the original system's)"
                } else if s.2 > v.2 {
                    "the gap is already there on the plant the decouplers are designed for: it is the structures themselves (simplified's own loops, tuned on det G / G_jj, against the original's that inverted runs)"
                } else {
                    "on the plant the decouplers are designed for simplified is at least as good, so the gap comes from the torques the linearized model lacks"
                }
            ));
        }
    }
    parts.join(" ")
}

// ---------------------------------------------------------------- robustness

/// The robustness study's findings: degradation per subject with its intervals and
/// outcomes, the thesis's claim, the least-degraded decoupler; each per setting.
pub fn robustness_findings(rb: &RobustnessResult) -> Vec<Finding> {
    let c = &rb.config;
    let varied: Vec<String> = c
        .ranges
        .iter()
        .map(|(p, r)| format!("{} ±{} %", p.name(), num(100.0 * r)))
        .collect();
    let mut v = vec![Finding {
        topic: Topic::Robustness,
        actuators: None,
        statement: format!(
            "Robustness: {} perturbed plants and the nominal one (seed {}, {:?} draws of {}; payload {} kg, noise σ {} on every position a controller reads, disturbance {} N m), controllers and decouplers designed on the nominal model. Degradation = a sample's stationary-axis RMSE / the same controller's on the nominal plant (taken at least at {} of the nominal moved axis's, the decoupling bound, so that exact cancellation is not a division by round-off); intervals are 95 % bootstrap intervals of the median and the 90th percentile. Outcome: ok, missed_spec (not settled in the window, or stationary RMSE above {} of the step) or diverged.",
            c.samples,
            c.seed,
            c.distribution,
            varied.join(", "),
            num(c.payload),
            num(c.noise),
            num(c.disturbance),
            num(crate::robustness::DEGRADATION_FLOOR),
            num(crate::robustness::STATIONARY_RMSE_LIMIT)
        ),
        numbers: vec![n("samples", c.samples as f64, "plants")],
        verdict: None,
    }];
    for a in Actuators::ALL {
        for e in [Experiment::Lti, Experiment::Nonlinear] {
            let rows: Vec<_> = rb
                .summary
                .iter()
                .filter(|s| s.actuators == a && s.experiment == e)
                .collect();
            if rows.is_empty() {
                continue;
            }
            let iv = |i: Option<crate::stats::Interval>| match i {
                Some(i) => format!("{} [{}, {}]", num(i.estimate), num(i.low), num(i.high)),
                None => "n/a (too few samples)".into(),
            };
            let parts: Vec<String> = rows
                .iter()
                .map(|s| {
                    format!(
                        "{}: median {}, 90 % {}; ok {}, missed {}, diverged {} of {}",
                        s.subject.title(),
                        iv(s.degradation_median),
                        iv(s.degradation_p90),
                        s.count(Outcome::Ok),
                        s.count(Outcome::MissedSpec),
                        s.count(Outcome::Diverged),
                        s.runs
                    )
                })
                .collect();
            v.push(Finding {
                topic: Topic::Robustness,
                actuators: Some(a),
                statement: format!(
                    "Robustness, {} ({}), degradation of the stationary axis — {}.",
                    e.title(),
                    a.title(),
                    parts.join("; ")
                ),
                numbers: rows
                    .iter()
                    .flat_map(|s| {
                        [
                            n(
                                format!("{} median degradation", s.subject.title()),
                                s.degradation_median.map_or(f64::NAN, |i| i.estimate),
                                "",
                            ),
                            n(
                                format!("{} diverged", s.subject.title()),
                                s.count(Outcome::Diverged) as f64,
                                "runs",
                            ),
                            n(
                                format!("{} missed spec", s.subject.title()),
                                s.count(Outcome::MissedSpec) as f64,
                                "runs",
                            ),
                        ]
                    })
                    .collect(),
                verdict: None,
            });
        }
    }
    for l in &rb.least_degraded {
        v.push(Finding {
            topic: Topic::Robustness,
            actuators: Some(l.actuators),
            statement: match (l.best, l.verdict) {
                (Some(s), Verdict::Holds) => format!(
                    "Robustness ({}): {} degrades least (its 90th-percentile interval lies below every other decoupler's).",
                    l.actuators.title(),
                    s.title()
                ),
                (Some(s), _) => format!(
                    "Robustness ({}): which decoupler degrades least is inconclusive at {} samples ({} has the lowest 90th percentile, but its interval overlaps another's).",
                    l.actuators.title(),
                    rb.config.samples,
                    s.title()
                ),
                (None, _) => format!(
                    "Robustness ({}): which decoupler degrades least is inconclusive at {} samples: too few for a 95 % interval (it needs {}).",
                    l.actuators.title(),
                    rb.config.samples,
                    crate::stats::MIN_VALUES
                ),
            },
            numbers: Vec::new(),
            verdict: Some(l.verdict),
        });
    }
    for t in &rb.claim {
        let text = match (t.verdict, t.log_ratio_median) {
            (Verdict::Holds, Some(i)) => format!(
                "holds: simplified degrades less than ideal (median ratio {} [95 % {}, {}], {} samples)",
                num(f64::exp(i.estimate)),
                num(f64::exp(i.low)),
                num(f64::exp(i.high)),
                i.n
            ),
            (Verdict::Fails, Some(i)) => format!(
                "does not hold: simplified degrades more than ideal (median ratio {} [95 % {}, {}], {} samples)",
                num(f64::exp(i.estimate)),
                num(f64::exp(i.low)),
                num(f64::exp(i.high)),
                i.n
            ),
            (_, Some(i)) => format!(
                "inconclusive at {} samples: the median ratio simplified / ideal is {} and its 95 % interval [{}, {}] contains 1",
                i.n,
                num(f64::exp(i.estimate)),
                num(f64::exp(i.low)),
                num(f64::exp(i.high))
            ),
            (_, None) => format!(
                "inconclusive at {} samples: too few for a 95 % interval (it needs {})",
                rb.config.samples,
                crate::stats::MIN_VALUES
            ),
        };
        v.push(Finding {
            topic: Topic::Robustness,
            actuators: Some(t.actuators),
            statement: format!(
                "The thesis's claim (§5.5: ideal decoupling is very sensitive to model error, simplified the best trade-off), {}, {text}.",
                t.actuators.title()
            ),
            numbers: t
                .log_ratio_median
                .map(|i| vec![n("median degradation ratio simplified / ideal", f64::exp(i.estimate), "")])
                .unwrap_or_default(),
            verdict: Some(t.verdict),
        });
    }
    v
}
