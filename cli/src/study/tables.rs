//! The study's tables (like the thesis's 5.1–5.10 and A.1–A.6) and the tidy metrics file.

use flexjoint_runtime::lti::Output;
use flexjoint_runtime::metrics::StepMetrics;
use flexjoint_runtime::pid::AxisLoop;
use flexjoint_runtime::study::{Experiment, OUTPUTS, Scheme, StudyResult, System, output_name};
use flexjoint_runtime::trajectory::Profile;
use std::fmt::Write;

/// A table: cells as shown (markdown, HTML) and as written (CSV, full precision).
#[derive(Debug, Clone)]
pub struct Table {
    pub name: String,
    pub title: String,
    pub header: Vec<String>,
    pub shown: Vec<Vec<String>>,
    pub raw: Vec<Vec<String>>,
}

impl Table {
    fn new(name: &str, title: &str, header: &[&str]) -> Self {
        Table {
            name: name.into(),
            title: title.into(),
            header: header.iter().map(|s| s.to_string()).collect(),
            shown: Vec::new(),
            raw: Vec::new(),
        }
    }

    fn push(&mut self, cells: Vec<(String, String)>) {
        self.shown.push(cells.iter().map(|c| c.0.clone()).collect());
        self.raw.push(cells.into_iter().map(|c| c.1).collect());
    }

    pub fn markdown(&self) -> String {
        let mut s = format!(
            "**{}**\n\n| {} |\n|{}\n",
            self.title,
            self.header.join(" | "),
            "---|".repeat(self.header.len())
        );
        for r in &self.shown {
            let _ = writeln!(s, "| {} |", r.join(" | "));
        }
        s
    }

    pub fn csv(&self) -> String {
        let mut s = self.header.iter().map(|h| csv_cell(h)).collect::<Vec<_>>().join(",");
        s.push('\n');
        for r in &self.raw {
            s.push_str(&r.iter().map(|c| csv_cell(c)).collect::<Vec<_>>().join(","));
            s.push('\n');
        }
        s
    }

    pub fn html(&self) -> String {
        let mut s = format!("<table><caption>{}</caption><thead><tr>", esc(&self.title));
        for h in &self.header {
            let _ = write!(s, "<th>{}</th>", esc(h));
        }
        s.push_str("</tr></thead><tbody>");
        for r in &self.shown {
            s.push_str("<tr>");
            for c in r {
                let _ = write!(s, "<td>{}</td>", esc(c));
            }
            s.push_str("</tr>");
        }
        s.push_str("</tbody></table>");
        s
    }
}

fn csv_cell(c: &str) -> String {
    if c.contains([',', '"', '\n']) {
        format!("\"{}\"", c.replace('"', "\"\""))
    } else {
        c.to_string()
    }
}

pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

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

fn cell(v: f64) -> (String, String) {
    (num(v), csv_num(v))
}

/// A number for the CSV files: 12 significant digits (0.7999999999999998 is 0.8), exponent
/// notation below 1e-4 and from 1e15 on; `inf`, `-inf`, `NaN` as such.
pub fn csv_num(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    let r: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    if r != 0.0 && (r.abs() < 1e-4 || r.abs() >= 1e15) {
        format!("{r:e}")
    } else {
        r.to_string()
    }
}

fn csv_opt(v: Option<f64>) -> String {
    v.map_or(String::new(), csv_num)
}

fn settling(m: &StepMetrics) -> (String, String) {
    match m.settling_time {
        Some(t) if t.is_infinite() => ("not settled".into(), "inf".into()),
        Some(t) => (format!("{t:.4}"), csv_num(t)),
        None => ("-".into(), String::new()),
    }
}

#[derive(Clone, Copy)]
enum Metric {
    Rmse,
    Overshoot,
    Settling,
}

impl Metric {
    const ALL: [Metric; 3] = [Metric::Rmse, Metric::Overshoot, Metric::Settling];
    fn name(self) -> &'static str {
        match self {
            Metric::Rmse => "rmse",
            Metric::Overshoot => "overshoot",
            Metric::Settling => "settling",
        }
    }
    fn title(self) -> &'static str {
        match self {
            Metric::Rmse => "RMSE",
            Metric::Overshoot => "absolute overshoot",
            Metric::Settling => "settling time [s]",
        }
    }
    fn of(self, m: &StepMetrics) -> (String, String) {
        match self {
            Metric::Rmse => cell(m.rmse),
            Metric::Overshoot => cell(m.overshoot),
            Metric::Settling => settling(m),
        }
    }
}

fn unit(out: Output) -> &'static str {
    match out {
        Output::Q | Output::Theta => "rad",
        Output::Qd | Output::Thetad => "rad/s",
    }
}

fn output_title(out: Output) -> &'static str {
    match out {
        Output::Q => "joint position q",
        Output::Theta => "motor position θ",
        Output::Qd => "link velocity q̇",
        Output::Thetad => "motor velocity θ̇",
    }
}

/// Every table of the study, in report order.
pub fn all(r: &StudyResult, targets: &[f64], axis2_targets: &[f64]) -> Vec<Table> {
    let mut v = vec![tuning(r)];
    for out in OUTPUTS {
        for m in Metric::ALL {
            v.push(lti(r, targets, out, m));
        }
    }
    v.push(lpv(r));
    for m in Metric::ALL {
        v.push(nonlinear(r, 1, targets, m));
    }
    for m in Metric::ALL {
        v.push(nonlinear(r, 2, axis2_targets, m));
    }
    v.push(costs(r));
    if !r.tracking.is_empty() {
        v.push(tracking(r));
    }
    v
}

/// The name of a reference profile in the tables.
pub fn profile_name(p: Profile) -> String {
    match p {
        Profile::Step => "step".into(),
        Profile::Ramp { duration } => format!("ramp over {} s", num(duration)),
        Profile::Sine { period } => format!("sine of period {} s", num(period)),
    }
}

fn tracking(r: &StudyResult) -> Table {
    let mut t = Table::new(
        "tracking",
        "Ramp and sine references on axis 1 (axis 2 held at 0): the tracking error r − q of each axis from the start of the reference, and the largest motor torque",
        &[
            "experiment",
            "system",
            "reference",
            "axis",
            "rmse [rad]",
            "max |error| [rad]",
            "peak motor torque [N m]",
        ],
    );
    for x in &r.tracking {
        t.push(vec![
            (x.experiment.title().into(), x.experiment.name().into()),
            (x.system.title().into(), x.system.name().into()),
            (profile_name(x.profile), profile_name(x.profile)),
            (x.axis.to_string(), x.axis.to_string()),
            (num(x.rmse), csv_num(x.rmse)),
            (num(x.max_error), csv_num(x.max_error)),
            (num(x.peak_motor_torque), csv_num(x.peak_motor_torque)),
        ]);
    }
    t
}

/// The tuning table as the report shows it: what each loop achieves against its spec.
pub fn tuning_compact(r: &StudyResult) -> Table {
    let mut t = Table::new(
        "tuning",
        "Tuned loops: the spec, the continuous design and the discrete loop that runs (overshoot % / 2 % settling s), margins",
        &[
            "loop",
            "structure",
            "b",
            "spec",
            "design",
            "discrete",
            "PM [°]",
            "GM [dB]",
            "meets",
        ],
    );
    let pair = |os: f64, st: f64| format!("{} % / {} s", num(os), num(st));
    for row in &r.tuning {
        let name = format!("{} {} axis {}", output_name(row.output), row.system.name(), row.axis);
        let (structure, b) = match row.design {
            AxisLoop::Pid(g) => ("PID", num(g.b)),
            AxisLoop::Cascade { velocity, .. } => ("cascade", num(velocity.b)),
        };
        let discrete = row.discrete.map_or("diverges".to_string(), |(os, st)| pair(os, st));
        let txt = |s: String| (s.clone(), s);
        t.push(vec![
            txt(name.clone()),
            txt(structure.into()),
            txt(b),
            txt(pair(row.spec.overshoot_percent, row.spec.settling_time)),
            txt(pair(row.achieved.overshoot_percent, row.achieved.settling_time)),
            txt(discrete),
            txt(num(row.margins.phase_deg)),
            txt(num(row.margins.gain_db)),
            txt(if row.meets { "yes" } else { "NO" }.into()),
        ]);
        if let (Some((spec, achieved, meets)), Some(m)) = (row.velocity, row.velocity_margins) {
            let discrete = row
                .velocity_discrete
                .map_or("diverges".to_string(), |(os, st)| pair(os, st));
            t.push(vec![
                txt(format!("{name}, inner velocity")),
                txt("PID".into()),
                txt(match row.design {
                    AxisLoop::Cascade { velocity, .. } => num(velocity.b),
                    AxisLoop::Pid(_) => String::new(),
                }),
                txt(pair(spec.overshoot_percent, spec.settling_time)),
                txt(pair(achieved.overshoot_percent, achieved.settling_time)),
                txt(discrete),
                txt(num(m.phase_deg)),
                txt(num(m.gain_db)),
                txt(if meets { "yes" } else { "NO" }.into()),
            ]);
        }
    }
    t
}

fn tuning(r: &StudyResult) -> Table {
    let mut t = Table::new(
        "tuning",
        "Decentralized loops tuned at q = 0 on each system's diagonal: the design (continuous loop with the sampling delay) and the loop as it runs (the diagonal sampled with a zero-order hold at the control rate, the discrete controller); `meets` requires both figures within the spec and phase margin ≥ 45°, gain margin ≥ 6 dB. A cascade's velocity loop has its own row (inner velocity). b is the proportional setpoint weight: u = kp (b r − y) + ki ∫(r − y) − kd ẏ (the derivative acts on the measurement).",
        &[
            "output",
            "system",
            "axis",
            "structure",
            "kp",
            "ki",
            "kd",
            "tau",
            "b",
            "position_kp",
            "spec_overshoot_pct",
            "spec_settling_s",
            "design_overshoot_pct",
            "design_settling_s",
            "discrete_overshoot_pct",
            "discrete_settling_s",
            "phase_margin_deg",
            "gain_margin_db",
            "meets",
        ],
    );
    let empty = || (String::new(), String::new());
    let txt = |s: &str| (s.to_string(), s.to_string());
    let flag = |b: bool| txt(if b { "true" } else { "false" });
    #[allow(clippy::too_many_arguments)]
    let mut push = |row: &flexjoint_runtime::study::loops::TuningRow,
                    structure: &str,
                    g: flexjoint_runtime::pid::PidGains,
                    position_kp: Option<f64>,
                    spec: flexjoint_runtime::tune::Spec,
                    design: flexjoint_runtime::tune::Tuned,
                    discrete: Option<(f64, f64)>,
                    margins: Option<flexjoint_runtime::lti::Margins>,
                    meets: bool| {
        t.push(vec![
            txt(output_name(row.output)),
            txt(row.system.name()),
            txt(&row.axis.to_string()),
            txt(structure),
            cell(g.kp),
            cell(g.ki),
            cell(g.kd),
            cell(g.tau),
            cell(1.0),
            position_kp.map_or_else(empty, cell),
            cell(spec.overshoot_percent),
            cell(spec.settling_time),
            cell(design.overshoot_percent),
            cell(design.settling_time),
            discrete.map_or_else(empty, |d| cell(d.0)),
            discrete.map_or_else(empty, |d| cell(d.1)),
            margins.map_or_else(empty, |m| cell(m.phase_deg)),
            margins.map_or_else(empty, |m| cell(m.gain_db)),
            flag(meets),
        ]);
    };
    for row in &r.tuning {
        match row.design {
            AxisLoop::Pid(g) => push(
                row,
                "PID",
                g,
                None,
                row.spec,
                row.achieved,
                row.discrete,
                Some(row.margins),
                row.meets,
            ),
            AxisLoop::Cascade { kp, velocity } => {
                let zero = flexjoint_runtime::pid::PidGains {
                    kp,
                    ki: 0.0,
                    kd: 0.0,
                    tau: 0.0,
                    b: 1.0,
                };
                push(
                    row,
                    "cascade position P",
                    zero,
                    Some(kp),
                    row.spec,
                    row.achieved,
                    row.discrete,
                    Some(row.margins),
                    row.meets,
                );
                if let Some((spec, achieved, meets)) = row.velocity {
                    push(
                        row,
                        "inner velocity",
                        velocity,
                        None,
                        spec,
                        achieved,
                        row.velocity_discrete,
                        row.velocity_margins,
                        meets,
                    );
                }
            }
        }
    }
    t
}

/// The LTI tables of the unit step `t1` alone (what the report shows; the other step sizes
/// differ only through saturation).
pub fn lti_unit_step(r: &StudyResult, t1: f64) -> Vec<Table> {
    OUTPUTS
        .iter()
        .flat_map(|&out| Metric::ALL.into_iter().map(move |m| lti(r, &[t1], out, m)))
        .collect()
}

fn lti(r: &StudyResult, targets: &[f64], out: Output, m: Metric) -> Table {
    let mut header = vec!["n", "Target"];
    header.extend(System::ALL.iter().map(|s| s.title()));
    let mut t = Table::new(
        &format!("lti_{}_{}", output_name(out), m.name()),
        &format!(
            "LTI {} response: {} with steps of 1 axis (target [{}]) per output n",
            output_title(out),
            m.title(),
            unit(out)
        ),
        &header,
    );
    for moved in 1..=2 {
        for &target in targets {
            for axis in 1..=2 {
                let reference = if axis == moved { target } else { 0.0 };
                let mut cells = vec![(axis.to_string(), axis.to_string()), cell(reference)];
                for s in System::ALL {
                    cells.push(match r.find(Experiment::Lti, out, s, moved, target, axis) {
                        Some(row) => m.of(&row.metrics),
                        None => ("n/a".into(), String::new()),
                    });
                }
                t.push(cells);
            }
        }
    }
    t
}

fn lpv(r: &StudyResult) -> Table {
    let mut header = vec!["Metric", "n", "T."];
    header.extend(System::ALL.iter().map(|s| s.title()));
    let mut t = Table::new(
        "lpv",
        "LPV model q response: RMSE, overshoot and settling time (axis 1 steps first, then axis 2; each axis measured from its own step)",
        &header,
    );
    for m in Metric::ALL {
        for axis in 1..=2 {
            let row0 = r
                .rows
                .iter()
                .find(|x| x.experiment == Experiment::Lpv && x.axis == axis);
            let target = row0.map_or(0.0, |x| x.target);
            let mut cells = vec![
                (m.title().into(), m.title().into()),
                (axis.to_string(), axis.to_string()),
                cell(target),
            ];
            for s in System::ALL {
                cells.push(match r.find(Experiment::Lpv, Output::Q, s, axis, target, axis) {
                    Some(row) => m.of(&row.metrics),
                    None => ("n/a".into(), String::new()),
                });
            }
            t.push(cells);
        }
    }
    t
}

/// The nonlinear experiment for a step of axis `moved`: tables 5.8–5.10 for axis 1 (with the
/// cost row), and the same for axis 2 (`nonlinear_axis2_*`), where M(q) changes along the run.
fn nonlinear(r: &StudyResult, moved: usize, targets: &[f64], m: Metric) -> Table {
    let mut header = vec!["n", "Target"];
    header.extend(Scheme::ALL.iter().map(|c| c.title()));
    let mut t = Table::new(
        &if moved == 1 {
            format!("nonlinear_{}", m.name())
        } else {
            format!("nonlinear_axis{moved}_{}", m.name())
        },
        &format!(
            "Nonlinear industrial model (5.1) with friction, step on axis {moved}: joint position q {}",
            m.title()
        ),
        &header,
    );
    for &target in targets {
        for axis in 1..=2 {
            let reference = if axis == moved { target } else { 0.0 };
            let mut cells = vec![(axis.to_string(), axis.to_string()), cell(reference)];
            for c in Scheme::ALL {
                cells.push(match r.find(Experiment::Nonlinear, Output::Q, c, moved, target, axis) {
                    Some(row) => m.of(&row.metrics),
                    None => ("n/a".into(), String::new()),
                });
            }
            t.push(cells);
        }
    }
    t
}

fn costs(r: &StudyResult) -> Table {
    let mut t = Table::new(
        "controller_cost",
        "Controller cost per control cycle (measured: each controller replayed on its own nonlinear run, best of 3)",
        &["controller", "ns per cycle"],
    );
    for (scheme, ns) in &r.costs {
        t.push(vec![
            (scheme.title().into(), scheme.name().into()),
            (format!("{ns:.0}"), csv_num(*ns)),
        ]);
    }
    t
}

/// The tidy file: one row per axis of every run of the robot `robot`.
pub fn metrics_csv(r: &StudyResult, robot: &str) -> String {
    let mut s = String::from(
        "experiment,output,system,moved_axis,target,axis,reference,rmse,overshoot,settling_time,peak_motor_torque,motor_torque_limit,saturated_fraction,overshoot_pct,rise_time,peak_time,t_window,robot\n",
    );
    for row in &r.rows {
        let (a, m) = (&row.actuation, &row.metrics);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{robot}",
            row.experiment.name(),
            output_name(row.output),
            row.system.name(),
            row.moved_axis,
            csv_num(row.target),
            row.axis,
            csv_num(row.reference),
            csv_num(m.rmse),
            csv_num(m.overshoot),
            csv_opt(m.settling_time),
            csv_num(a.peak_motor_torque),
            // An empty cell: no limit.
            csv_opt(Some(a.motor_torque_limit).filter(|l| l.is_finite())),
            csv_num(a.saturated_fraction),
            csv_opt(m.overshoot_pct),
            csv_opt(m.rise_time),
            csv_opt(m.peak_time),
            csv_num(m.window),
        );
    }
    s
}
