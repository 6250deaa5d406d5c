//! The study's tables rendered (like the thesis's 5.1–5.10 and A.1–A.6, in every actuator
//! setting), the tidy metrics file and the thesis comparison files. Rendering only: every
//! number is the study crate's.

use flexjoint_runtime::csv::Cell;
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::metrics::StepMetrics;
use flexjoint_runtime::pid::{AxisLoop, PidGains};
use flexjoint_study::findings::{ThesisFinding, profile_name};
use flexjoint_study::loops::TuningRow;
use flexjoint_study::thesis::Comparison;
use flexjoint_study::{Actuators, Experiment, OUTPUTS, Scheme, StudyConfig, StudyResult, System, output_name};
use std::fmt::Write;

pub use flexjoint_study::num;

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
    pub(super) fn new(name: &str, title: &str, header: &[&str]) -> Self {
        Table {
            name: name.into(),
            title: title.into(),
            header: header.iter().map(|s| s.to_string()).collect(),
            shown: Vec::new(),
            raw: Vec::new(),
        }
    }

    pub(super) fn push(&mut self, cells: Vec<(String, Cell)>) {
        self.shown.push(cells.iter().map(|c| c.0.clone()).collect());
        self.raw.push(cells.into_iter().map(|c| c.1).collect());
    }

    pub fn markdown(&self) -> String {
        let cell = |c: &str| c.replace('|', "\\|");
        let mut s = format!(
            "**{}**\n\n| {} |\n|{}\n",
            self.title,
            self.header.iter().map(|h| cell(h)).collect::<Vec<_>>().join(" | "),
            "---|".repeat(self.header.len())
        );
        for r in &self.shown {
            let _ = writeln!(s, "| {} |", r.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | "));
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
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

pub(super) fn cell(v: f64) -> (String, Cell) {
    (num(v), Cell::Num(v))
}

/// A quantity that is round-off when tiny (a cancelled stationary axis): shown as "< 1e-9"
/// rather than signed noise, written exactly.
fn small(v: f64) -> (String, Cell) {
    if v.abs() < 1e-9 {
        ("< 1e-9".into(), Cell::Num(v))
    } else {
        cell(v)
    }
}

/// A text cell, shown and written the same.
pub(super) fn txt(s: &str) -> (String, Cell) {
    (s.to_string(), Cell::from(s))
}

fn setting(a: Actuators) -> (String, Cell) {
    txt(a.name())
}

fn settling(m: &StepMetrics) -> (String, Cell) {
    match m.settling_time {
        Some(t) if t.is_infinite() => ("not settled".into(), Cell::Num(t)),
        Some(t) => (num(t), Cell::Num(t)),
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
    fn title(self, unit: &str) -> String {
        match self {
            Metric::Rmse => format!("RMSE [{unit}]"),
            Metric::Overshoot => format!("absolute overshoot [{unit}]"),
            Metric::Settling => "settling time [s]".into(),
        }
    }
    /// The unit of its values for an output of unit `unit`.
    fn unit(self, unit: &'static str) -> &'static str {
        match self {
            Metric::Settling => "s",
            _ => unit,
        }
    }
    fn of(self, m: &StepMetrics) -> (String, Cell) {
        match self {
            Metric::Rmse => small(m.rmse),
            // Below 1e-9 (a held axis at round-off, or a moved axis that stays under its
            // target: negative) there is no overshoot to show; the CSV keeps the value.
            Metric::Overshoot if m.overshoot < 1e-9 => ("< 1e-9".into(), Cell::Num(m.overshoot)),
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
pub fn all(r: &StudyResult, cfg: &StudyConfig) -> Vec<Table> {
    let mut v = vec![tuning(r, cfg)];
    for out in OUTPUTS {
        for m in Metric::ALL {
            v.push(lti(r, &cfg.targets, out, m));
        }
    }
    v.push(lpv(r));
    for m in Metric::ALL {
        v.push(nonlinear(r, 1, &cfg.targets, m));
    }
    for m in Metric::ALL {
        v.push(nonlinear(r, 2, &cfg.axis2_targets, m));
    }
    v.push(costs(r));
    if !r.tracking.is_empty() {
        v.push(tracking(r));
    }
    if !r.loop_parts.is_empty() {
        v.push(loop_parts(r));
    }
    v.extend(schedule(r));
    if !r.industrial.is_empty() {
        v.push(industrial_steps(r));
    }
    v
}

/// `schedule`: the production baseline's q loops tuned at every pose of the gain schedule.
fn schedule(r: &StudyResult) -> Option<Table> {
    let schedules = &r.designs.as_ref()?.schedules;
    let mut t = Table::new(
        "schedule",
        "Gain schedule of the q loops (docs/loop.md): each system's PIDs tuned on G(s, q) at q₁ = 0 and each q₂, interpolated linearly in q₂ by the _ff controllers",
        &[
            "system",
            "q2 [rad]",
            "axis",
            "kp",
            "ki",
            "kd",
            "tau [s]",
            "b",
            "discrete overshoot [%]",
            "discrete settling [s]",
            "phase margin [deg]",
            "meets",
        ],
    );
    for s in schedules {
        // Every pose in q₂ order; one without a stable design says so with empty gains.
        let mut poses: Vec<(f64, Option<&[TuningRow; 2]>)> = (s.poses.iter().map(|(q2, rows)| (*q2, Some(rows))))
            .chain(s.without_design.iter().map(|q2| (*q2, None)))
            .collect();
        poses.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (q2, rows) in poses {
            let Some(rows) = rows else {
                for axis in 1..=2usize {
                    let mut row = vec![txt(s.system.name()), cell(q2), (axis.to_string(), axis.into())];
                    row.extend((0..8).map(|_| (String::new(), Cell::Empty)));
                    row.push(("false".into(), Cell::Bool(false)));
                    t.push(row);
                }
                continue;
            };
            for row in rows {
                let AxisLoop::Pid(g) = row.design else { continue };
                let empty = || (String::new(), Cell::Empty);
                t.push(vec![
                    txt(s.system.name()),
                    cell(q2),
                    (row.axis.to_string(), row.axis.into()),
                    cell(g.kp),
                    cell(g.ki),
                    cell(g.kd),
                    cell(g.tau),
                    cell(g.b),
                    row.discrete.map_or_else(empty, |d| cell(d.0)),
                    row.discrete.map_or_else(empty, |d| cell(d.1)),
                    cell(row.margins.phase_deg),
                    (row.meets.to_string(), Cell::Bool(row.meets)),
                ]);
            }
        }
    }
    Some(t)
}

/// `loop_parts`: the 7th-order move with one part of the industrial loop at a time.
fn loop_parts(r: &StudyResult) -> Table {
    let mut t = Table::new(
        "loop_parts",
        "The industrial loop taken apart (docs/loop.md): the 7th-order move of axis 1 on the nonlinear model, each part of the industrial loop alone on the thesis's loop; the tracking error r − q of each axis",
        &[
            "actuators",
            "part",
            "controller",
            "axis",
            "rmse [rad]",
            "max |error| [rad]",
        ],
    );
    for x in &r.loop_parts {
        t.push(vec![
            setting(x.actuators),
            (x.part.title().into(), x.part.name().into()),
            (x.system.title().into(), x.system.name().into()),
            (x.axis.to_string(), x.axis.into()),
            small(x.rmse),
            small(x.max_error),
        ]);
    }
    t
}

/// `industrial_steps`: the nonlinear steps of the loop comparison in the industrial loop.
fn industrial_steps(r: &StudyResult) -> Table {
    let mut t = Table::new(
        "industrial_steps",
        "Nonlinear steps in the industrial loop (motor encoders and observer, one period of delay, current loop): RMSE, overshoot and settling of each axis, and the estimation error of q",
        &[
            "actuators",
            "controller",
            "moved axis",
            "target [rad]",
            "axis",
            "rmse [rad]",
            "overshoot [rad]",
            "settling [s]",
            "estimation rmse q [rad]",
        ],
    );
    for x in &r.industrial {
        let m = &x.metrics;
        t.push(vec![
            setting(x.actuators),
            (x.system.title().into(), x.system.name().into()),
            (x.moved_axis.to_string(), x.moved_axis.into()),
            cell(x.target),
            (x.axis.to_string(), x.axis.into()),
            small(m.rmse),
            small(m.overshoot),
            m.settling_time.map_or_else(|| txt("-"), cell),
            x.estimation_rmse.map_or_else(|| txt(""), |e| small(e[0])),
        ]);
    }
    t
}

fn tracking(r: &StudyResult) -> Table {
    let mut t = Table::new(
        "tracking",
        "Ramp, sine and 7th-order move references on axis 1 (axis 2 held at 0): the tracking error r − q of each axis from the start of the reference, the largest motor torque, and the controller's estimation error of q and q̇ (docs/loop.md)",
        &[
            "actuators",
            "loop",
            "experiment",
            "system",
            "reference",
            "axis",
            "rmse [rad]",
            "max |error| [rad]",
            "peak motor torque [N m]",
            "estimation rmse q [rad]",
            "estimation rmse q̇ [rad/s]",
        ],
    );
    for x in &r.tracking {
        let est = |k: usize| match x.estimation_rmse {
            Some(e) => small(e[k]),
            None => txt(""),
        };
        t.push(vec![
            setting(x.actuators),
            (x.loop_setting.title().into(), x.loop_setting.name().into()),
            (x.experiment.title().into(), x.experiment.name().into()),
            (x.system.title().into(), x.system.name().into()),
            txt(&profile_name(x.profile)),
            (x.axis.to_string(), x.axis.into()),
            small(x.rmse),
            small(x.max_error),
            cell(x.peak_motor_torque),
            est(0),
            est(1),
        ]);
    }
    t
}

fn loop_name(row: &TuningRow) -> String {
    format!("{} {} axis {}", output_name(row.output), row.system.name(), row.axis)
}

/// What the LTI unit step of a loop's own axis achieved in `a`: stepinfo overshoot % and
/// settling time (∞: not settled).
fn run_of(r: &StudyResult, a: Actuators, row: &TuningRow, t1: f64) -> Option<(f64, f64)> {
    let x = r.find(a, Experiment::Lti, row.output, row.system, row.axis, t1, row.axis)?;
    Some((
        x.metrics.overshoot_pct.unwrap_or(0.0),
        x.metrics.settling_time.unwrap_or(0.0),
    ))
}

/// The tuning table as the report shows it: what each loop achieves against its spec, in
/// the linear loop it was tuned in and in each setting's LTI unit-step run.
pub fn tuning_compact(r: &StudyResult, cfg: &StudyConfig) -> Table {
    let settings = r.settings();
    let mut header = vec![
        "loop",
        "structure",
        "b",
        "spec [% / s]",
        "design [% / s]",
        "discrete [% / s]",
        "PM [°]",
        "GM [dB]",
        "meets (linear)",
    ];
    let run_heads: Vec<String> = settings.iter().map(|a| format!("run, {} [% / s]", a.name())).collect();
    header.extend(run_heads.iter().map(String::as_str));
    let mut t = Table::new(
        "tuning",
        "Tuned loops: the spec, the continuous design and the discrete loop that runs (overshoot % / 2 % settling s), margins; then the LTI unit step of the loop's own axis in each actuator setting",
        &header,
    );
    let pair = |os: f64, st: f64| {
        if st.is_infinite() {
            format!("{} / not settled", num(os))
        } else {
            format!("{} / {}", num(os), num(st))
        }
    };
    let t1 = cfg.unit_step();
    for row in &r.tuning {
        let (structure, b) = match row.design {
            AxisLoop::Pid(g) => ("PID", num(g.b)),
            AxisLoop::Cascade { velocity, .. } => ("cascade", num(velocity.b)),
        };
        let discrete = row.discrete.map_or("diverges".to_string(), |(os, st)| pair(os, st));
        let t_ = |s: String| (s.clone(), Cell::Text(s));
        let mut cells = vec![
            t_(loop_name(row)),
            t_(structure.into()),
            t_(b),
            t_(pair(row.spec.overshoot_percent, row.spec.settling_time)),
            t_(pair(row.achieved.overshoot_percent, row.achieved.settling_time)),
            t_(discrete),
            t_(num(row.margins.phase_deg)),
            t_(num(row.margins.gain_db)),
            t_(if row.meets { "yes" } else { "NO" }.into()),
        ];
        for a in &settings {
            cells.push(t_(run_of(r, *a, row, t1).map_or("n/a".into(), |(os, st)| pair(os, st))));
        }
        t.push(cells);
    }
    t
}

/// `tables/tuning.csv`: every loop (a cascade's inner velocity loop in its own row) with its
/// gains, spec, design and discrete figures, once per actuator setting with that setting's
/// LTI unit-step run of the loop's axis.
fn tuning(r: &StudyResult, cfg: &StudyConfig) -> Table {
    let mut t = Table::new(
        "tuning",
        "Decentralized loops tuned at q = 0 on each system's diagonal: the design (continuous loop with the sampling delay) and the loop as it runs (the diagonal sampled with a zero-order hold at the control rate, the discrete controller); `meets_linear` requires both figures within the spec and phase margin ≥ 45°, gain margin ≥ 6 dB; `run_*` is the LTI unit step of the loop's own axis in the row's actuator setting (the position loop's), `meets_run` whether it meets the spec there. A cascade's velocity loop has its own row (inner velocity). b is the proportional setpoint weight: u = kp (b r − y) + ki ∫(r − y) − kd ẏ (the derivative acts on the measurement).",
        &[
            "actuators",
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
            "meets_linear",
            "run_overshoot_pct",
            "run_settling_s",
            "meets_run",
            "industrial_phase_margin_deg",
            "industrial_gain_margin_db",
            "phase_margin_lost_deg",
        ],
    );
    let empty = || (String::new(), Cell::Empty);
    let flag = |b: bool| (b.to_string(), Cell::Bool(b));
    let t1 = cfg.unit_step();
    for a in r.settings() {
        for row in &r.tuning {
            let run = run_of(r, a, row, t1);
            let meets_run = run.map(|(os, st)| os <= row.spec.overshoot_percent && st <= row.spec.settling_time);
            #[allow(clippy::type_complexity)]
            let lines: Vec<(
                &str,
                PidGains,
                Option<f64>,
                flexjoint_runtime::tune::Spec,
                flexjoint_runtime::tune::Tuned,
                Option<(f64, f64)>,
                Option<flexjoint_runtime::lti::Margins>,
                bool,
                bool,
                Option<flexjoint_runtime::lti::Margins>,
            )> = match row.design {
                AxisLoop::Pid(g) => vec![(
                    "PID",
                    g,
                    None,
                    row.spec,
                    row.achieved,
                    row.discrete,
                    Some(row.margins),
                    row.meets,
                    true,
                    row.industrial_margins.map(|m| m.0),
                )],
                AxisLoop::Cascade { kp, velocity } => {
                    let outer = PidGains {
                        kp,
                        ki: 0.0,
                        kd: 0.0,
                        tau: 0.0,
                        b: velocity.b,
                    };
                    let mut v = vec![(
                        "cascade position P",
                        outer,
                        Some(kp),
                        row.spec,
                        row.achieved,
                        row.discrete,
                        Some(row.margins),
                        row.meets,
                        true,
                        row.industrial_margins.map(|m| m.0),
                    )];
                    if let Some((spec, achieved, meets)) = row.velocity {
                        v.push((
                            "inner velocity",
                            velocity,
                            None,
                            spec,
                            achieved,
                            row.velocity_discrete,
                            row.velocity_margins,
                            meets,
                            false,
                            row.industrial_margins.and_then(|m| m.1),
                        ));
                    }
                    v
                }
            };
            for (structure, g, position_kp, spec, design, discrete, margins, meets, outer, industrial) in lines {
                let lost = margins.zip(industrial).map(|(m, i)| m.phase_deg - i.phase_deg);
                t.push(vec![
                    setting(a),
                    txt(output_name(row.output)),
                    txt(row.system.name()),
                    (row.axis.to_string(), row.axis.into()),
                    txt(structure),
                    cell(g.kp),
                    cell(g.ki),
                    cell(g.kd),
                    cell(g.tau),
                    cell(g.b),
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
                    run.filter(|_| outer).map_or_else(empty, |d| cell(d.0)),
                    run.filter(|_| outer).map_or_else(empty, |d| cell(d.1)),
                    meets_run.filter(|_| outer).map_or_else(empty, flag),
                    industrial.map_or_else(empty, |m| cell(m.phase_deg)),
                    industrial.map_or_else(empty, |m| cell(m.gain_db)),
                    lost.map_or_else(empty, cell),
                ]);
            }
        }
    }
    t
}

/// The LTI tables of the unit step alone, in `a` (what the report shows).
pub fn lti_unit_step(r: &StudyResult, t1: f64) -> Vec<Table> {
    OUTPUTS
        .iter()
        .flat_map(|&out| Metric::ALL.into_iter().map(move |m| lti(r, &[t1], out, m)))
        .collect()
}

fn lti(r: &StudyResult, targets: &[f64], out: Output, m: Metric) -> Table {
    let mut header = vec![
        "actuators".to_string(),
        "axis n".into(),
        format!("target [{}]", unit(out)),
    ];
    header.extend(
        System::ALL
            .iter()
            .map(|s| format!("{} [{}]", s.title(), m.unit(unit(out)))),
    );
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = Table::new(
        &format!("lti_{}_{}", output_name(out), m.name()),
        &format!(
            "LTI {} response: {} with steps of one axis, the other held at 0, per axis n (Tables 5.1–5.6, A.1–A.6)",
            output_title(out),
            m.title(unit(out))
        ),
        &header,
    );
    for a in r.settings() {
        for moved in [2, 1] {
            for &target in targets {
                for axis in 1..=2 {
                    let reference = if axis == moved { target } else { 0.0 };
                    let mut cells = vec![setting(a), (axis.to_string(), axis.into()), cell(reference)];
                    for s in System::ALL {
                        cells.push(match r.find(a, Experiment::Lti, out, s, moved, target, axis) {
                            Some(row) => m.of(&row.metrics),
                            None => ("n/a".into(), Cell::Empty),
                        });
                    }
                    t.push(cells);
                }
            }
        }
    }
    t
}

fn lpv(r: &StudyResult) -> Table {
    let mut header = vec![
        "actuators".to_string(),
        "metric".into(),
        "axis n".into(),
        "target [rad]".into(),
    ];
    header.extend(
        System::ALL
            .iter()
            .map(|s| format!("{} [rad; s for settling]", s.title())),
    );
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = Table::new(
        "lpv",
        "LPV model q response (Table 5.7): RMSE [rad], absolute overshoot [rad] and settling time [s] (axis 1 steps first, then axis 2; each axis measured from its own step)",
        &header,
    );
    for a in r.settings() {
        for m in Metric::ALL {
            for axis in 1..=2 {
                let row0 = r
                    .rows
                    .iter()
                    .find(|x| x.actuators == a && x.experiment == Experiment::Lpv && x.axis == axis);
                let target = row0.map_or(0.0, |x| x.target);
                let mut cells = vec![
                    setting(a),
                    (m.title("rad"), m.name().into()),
                    (axis.to_string(), axis.into()),
                    cell(target),
                ];
                for s in System::ALL {
                    cells.push(match r.find(a, Experiment::Lpv, Output::Q, s, axis, target, axis) {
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

/// The nonlinear experiment for a step of axis `moved`: tables 5.8–5.10 for axis 1, and the
/// same for axis 2 (`nonlinear_axis2_*`), where M(q) changes along the run.
fn nonlinear(r: &StudyResult, moved: usize, targets: &[f64], m: Metric) -> Table {
    let mut header = vec!["actuators".to_string(), "axis n".into(), "target [rad]".into()];
    header.extend(Scheme::ALL.iter().map(|c| format!("{} [{}]", c.title(), m.unit("rad"))));
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = Table::new(
        &if moved == 1 {
            format!("nonlinear_{}", m.name())
        } else {
            format!("nonlinear_axis{moved}_{}", m.name())
        },
        &format!(
            "Nonlinear industrial model (5.1) with friction, step on axis {moved}: joint position q {}{}",
            m.title("rad"),
            if moved == 1 { " (Tables 5.8–5.10)" } else { "" }
        ),
        &header,
    );
    for a in r.settings() {
        for &target in targets {
            for axis in 1..=2 {
                let reference = if axis == moved { target } else { 0.0 };
                let mut cells = vec![setting(a), (axis.to_string(), axis.into()), cell(reference)];
                for c in Scheme::ALL {
                    cells.push(
                        match r.find(a, Experiment::Nonlinear, Output::Q, c, moved, target, axis) {
                            Some(row) => m.of(&row.metrics),
                            None => ("n/a".into(), Cell::Empty),
                        },
                    );
                }
                t.push(cells);
            }
        }
    }
    t
}

fn costs(r: &StudyResult) -> Table {
    let mut t = Table::new(
        "controller_cost",
        "Controller cost per control cycle (measured: each controller, sensor included, replayed on its own nonlinear run, best of 3)",
        &["controller", "cost per cycle [ns]"],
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
/// `metrics.csv`: one line per axis of every run (the 2×2 and the n-axis study alike).
pub fn metrics_csv(rows: &[flexjoint_study::records::Row], robot: &str) -> String {
    let header = [
        "actuators",
        "loop",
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
        "estimation_rmse_q",
        "estimation_rmse_qd",
        "robot",
    ];
    let rows = rows.iter().map(|row| {
        let (a, m) = (&row.actuation, &row.metrics);
        vec![
            row.actuators.name().into(),
            row.loop_setting.name().into(),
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
            row.estimation_rmse.map(|e| e[0]).into(),
            row.estimation_rmse.map(|e| e[1]).into(),
            robot.into(),
        ]
    });
    flexjoint_runtime::csv::to_string(&header, rows)
}

/// `tables/thesis_comparison.csv`: every cell of the thesis's tables the study produced.
pub fn thesis_comparison_csv(c: &[Comparison]) -> String {
    let header = [
        "table",
        "experiment",
        "output",
        "metric",
        "system",
        "moved_axis",
        "target",
        "axis",
        "thesis",
        "flexjoint_ideal",
        "flexjoint_limited",
        "ratio_ideal",
    ];
    let rows = c.iter().map(|x| {
        let v = &x.thesis;
        vec![
            v.table.as_str().into(),
            v.experiment.name().into(),
            output_name(v.output).into(),
            v.metric.name().into(),
            v.system.name().into(),
            v.moved_axis.into(),
            v.target.into(),
            v.axis.into(),
            v.value.into(),
            x.ideal.into(),
            x.limited.into(),
            x.ratio_ideal().into(),
        ]
    });
    flexjoint_runtime::csv::to_string(&header, rows)
}

/// `tables/thesis_findings.csv`: each finding the thesis states, with the study's verdicts.
pub fn thesis_findings_csv(f: &[ThesisFinding]) -> String {
    let rows = f.iter().map(|x| {
        vec![
            x.finding.into(),
            x.thesis_says.into(),
            x.ideal.name().into(),
            x.limited.name().into(),
            format!(
                "{}{}",
                x.measured,
                if x.measured_cause.is_empty() {
                    String::new()
                } else {
                    format!(". {}", x.measured_cause)
                }
            )
            .into(),
        ]
    });
    flexjoint_runtime::csv::to_string(
        &[
            "finding",
            "thesis_says",
            "verdict_ideal",
            "verdict_limited",
            "measured_cause",
        ],
        rows,
    )
}
