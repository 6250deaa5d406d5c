//! The study's tables (like the thesis's 5.1–5.10 and A.1–A.6) and the tidy metrics file.

use flexjoint_runtime::csv::Cell;
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::metrics::StepMetrics;
use flexjoint_runtime::pid::AxisLoop;
use flexjoint_runtime::trajectory::Profile;
use flexjoint_study::{Experiment, OUTPUTS, Scheme, StudyResult, System, output_name};
use std::fmt::Write;

/// A table: cells as shown (markdown, HTML) and as written (CSV, full precision).
#[derive(Debug, Clone)]
pub struct Table {
    pub name: String,
    pub title: String,
    pub header: Vec<String>,
    pub shown: Vec<Vec<String>>,
    pub raw: Vec<Vec<Cell>>,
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

    fn push(&mut self, cells: Vec<(String, Cell)>) {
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
        let header: Vec<&str> = self.header.iter().map(String::as_str).collect();
        flexjoint_runtime::csv::to_string(&header, self.raw.iter().cloned())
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

fn cell(v: f64) -> (String, Cell) {
    (num(v), Cell::Num(v))
}

/// A text cell, shown and written the same.
fn txt(s: &str) -> (String, Cell) {
    (s.to_string(), Cell::from(s))
}

fn settling(m: &StepMetrics) -> (String, Cell) {
    match m.settling_time {
        Some(t) if t.is_infinite() => ("not settled".into(), Cell::Num(t)),
        Some(t) => (format!("{t:.4}"), Cell::Num(t)),
        None => ("-".into(), Cell::Empty),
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
    fn of(self, m: &StepMetrics) -> (String, Cell) {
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
            txt(&profile_name(x.profile)),
            (x.axis.to_string(), x.axis.into()),
            cell(x.rmse),
            cell(x.max_error),
            cell(x.peak_motor_torque),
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
        let txt = |s: String| (s.clone(), Cell::Text(s));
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
    let empty = || (String::new(), Cell::Empty);
    let flag = |b: bool| (if b { "true" } else { "false" }.to_string(), Cell::Bool(b));
    #[allow(clippy::too_many_arguments)]
    let mut push = |row: &flexjoint_study::loops::TuningRow,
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
            (row.axis.to_string(), row.axis.into()),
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
                let mut cells = vec![(axis.to_string(), axis.into()), cell(reference)];
                for s in System::ALL {
                    cells.push(match r.find(Experiment::Lti, out, s, moved, target, axis) {
                        Some(row) => m.of(&row.metrics),
                        None => ("n/a".into(), Cell::Empty),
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
            let mut cells = vec![txt(m.title()), (axis.to_string(), axis.into()), cell(target)];
            for s in System::ALL {
                cells.push(match r.find(Experiment::Lpv, Output::Q, s, axis, target, axis) {
                    Some(row) => m.of(&row.metrics),
                    None => ("n/a".into(), Cell::Empty),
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
            let mut cells = vec![(axis.to_string(), axis.into()), cell(reference)];
            for c in Scheme::ALL {
                cells.push(match r.find(Experiment::Nonlinear, Output::Q, c, moved, target, axis) {
                    Some(row) => m.of(&row.metrics),
                    None => ("n/a".into(), Cell::Empty),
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
            (format!("{ns:.0}"), Cell::Num(*ns)),
        ]);
    }
    t
}

/// The tidy file: one row per axis of every run of the robot `robot`.
pub fn metrics_csv(r: &StudyResult, robot: &str) -> String {
    let header = [
        "experiment",
        "output",
        "system",
        "moved_axis",
        "target",
        "axis",
        "reference",
        "rmse",
        "overshoot",
        "settling_time",
        "peak_motor_torque",
        "motor_torque_limit",
        "saturated_fraction",
        "overshoot_pct",
        "rise_time",
        "peak_time",
        "t_window",
        "robot",
    ];
    let rows = r.rows.iter().map(|row| {
        let (a, m) = (&row.actuation, &row.metrics);
        vec![
            row.experiment.name().into(),
            output_name(row.output).into(),
            row.system.name().into(),
            row.moved_axis.into(),
            row.target.into(),
            row.axis.into(),
            row.reference.into(),
            m.rmse.into(),
            m.overshoot.into(),
            m.settling_time.into(),
            a.peak_motor_torque.into(),
            // An empty cell: no limit.
            Some(a.motor_torque_limit).filter(|l| l.is_finite()).into(),
            a.saturated_fraction.into(),
            m.overshoot_pct.into(),
            m.rise_time.into(),
            m.peak_time.into(),
            m.window.into(),
            robot.into(),
        ]
    });
    flexjoint_runtime::csv::to_string(&header, rows)
}
