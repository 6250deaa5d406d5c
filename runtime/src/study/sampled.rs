//! The sampled-data experiments: the LPV model (thesis section 5.6, table 5.7) and the
//! nonlinear industrial model with friction (section 5.7, tables 5.8–5.10), each under a
//! digital controller at the control rate: decentralized loops, optionally behind a decoupler
//! re-designed from G(s, q) at every cycle; and feedback linearization (section 6.2).

use super::loops::Designs;
use super::systems::{System, Transfers};
use super::{Experiment, Progress, Row, StudyConfig, StudyResult, axis_metrics};
use crate::control::{FeedbackLinearization, Law};
use crate::decouple::{Decoupler, Kind, Realization};
use crate::dynamics::{Dynamics, Generated};
use crate::lti::Output;
use crate::pid::{AxisController, AxisLoop};
use crate::plant::{Input, Model, Plant, State};
use crate::sim::{Controller, Integrator, Log, SimConfig, simulate};
use crate::trajectory::Step;
use std::time::Instant;

/// The LPV model (5.6): the linearized elastic-joint equations with M evaluated at the
/// current q — no Coriolis, centrifugal or gravity terms.
#[derive(Debug, Clone, Copy)]
pub struct LpvModel<D>(pub D);

impl<D: Dynamics<2>> Dynamics<2> for LpvModel<D> {
    fn mass_matrix(&self, q: &[f64; 2]) -> [[f64; 2]; 2] {
        self.0.mass_matrix(q)
    }
    fn nonlinear_effects(&self, _q: &[f64; 2], _qd: &[f64; 2]) -> [f64; 2] {
        [0.0; 2]
    }
    fn potential_energy(&self, _q: &[f64; 2]) -> f64 {
        0.0
    }
    fn solve(&self, m: &[[f64; 2]; 2], b: &[f64; 2]) -> Option<[f64; 2]> {
        self.0.solve(m, b)
    }
}

/// Steps of the joint references: axis i to `to[i]` at `at[i]` (never for ∞).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steps {
    pub at: [f64; 2],
    pub to: [f64; 2],
}

impl Steps {
    pub fn eval(&self, t: f64) -> [f64; 2] {
        std::array::from_fn(|i| if t >= self.at[i] { self.to[i] } else { 0.0 })
    }
}

/// The study's digital controller: two decentralized loops on q, behind a decoupler that is
/// constant or, for an LPV kind, re-designed from the closed form G_q(s, q) every cycle. Its
/// output is the motor torque τ_m.
#[derive(Clone)]
pub struct DecoupledController<'a> {
    pub loops: [AxisController; 2],
    pub realization: Realization,
    pub lpv: Option<Kind>,
    pub transfers: Transfers<'a>,
    pub reference: Steps,
    pub period: f64,
}

impl<'a> DecoupledController<'a> {
    pub fn new(
        loops: [AxisLoop; 2],
        decoupler: Decoupler,
        lpv: Option<Kind>,
        transfers: &Transfers<'a>,
        reference: Steps,
        period: f64,
    ) -> Self {
        DecoupledController {
            loops: loops.map(|l| AxisController::new(l, period, f64::INFINITY)),
            realization: Realization::new(decoupler),
            lpv,
            transfers: *transfers,
            reference,
            period,
        }
    }
}

impl Controller<2> for DecoupledController<'_> {
    fn control(&mut self, t: f64, x: &State<2>) -> Result<[f64; 2], String> {
        if let Some(kind) = self.lpv {
            let g = self.transfers.of(Output::Q, &x.q);
            let d = Decoupler::formulas(kind, &g).map_err(|e| format!("LPV redesign at q = {:?}: {e}", x.q))?;
            self.realization.refresh(d);
        }
        let real = &self.realization;
        let (r, y, yd) = (
            real.map_reference(self.reference.eval(t)),
            real.map_output(x.q),
            real.map_output(x.qd),
        );
        let c = [
            self.loops[0].step(r[0], y[0], yd[0]),
            self.loops[1].step(r[1], y[1], yd[1]),
        ];
        let u = self.realization.output(c);
        self.realization.advance(c, self.period);
        Ok(u)
    }
}

/// Checks the LPV decoupler of `kind` is realizable (proper, stable, well posed) on a grid of
/// configurations, since the per-cycle refresh does not check. Errors name the configuration.
pub fn check_lpv_grid(kind: Kind, transfers: &Transfers, points: usize) -> Result<(), String> {
    let pi = std::f64::consts::PI;
    for a in 0..points {
        for b in 0..points {
            let q = [
                -pi + 2.0 * pi * a as f64 / (points - 1) as f64,
                -pi + 2.0 * pi * b as f64 / (points - 1) as f64,
            ];
            Decoupler::design(kind, &transfers.of(Output::Q, &q))
                .map_err(|e| format!("the LPV {kind:?} decoupler is not realizable at q = {q:?}: {e}"))?;
        }
    }
    Ok(())
}

fn sim_config(cfg: &StudyConfig, t_end: f64) -> SimConfig {
    SimConfig {
        t_end,
        period: cfg.period,
        integrator: Integrator::Rk4 { substeps: cfg.substeps },
        bound: 1e6,
        log_every: 1,
    }
}

fn split(log: &Log<2>, out: Output) -> (Vec<f64>, Vec<[f64; 2]>) {
    let y = log
        .x
        .iter()
        .map(|x| match out {
            Output::Q => x.q,
            Output::Qd => x.qd,
            Output::Theta => x.theta,
            Output::Thetad => x.thetad,
        })
        .collect();
    (log.t.clone(), y)
}

/// Table 5.7: axis 1 to 1 rad at 6 s, axis 2 to 2 rad at 12 s, on the LPV model.
pub fn run_lpv<R: crate::ElasticDynamics<2>>(
    robot: &R,
    transfers: &Transfers,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), String> {
    let mut plant = Plant::new(LpvModel(Generated::new(robot)), *robot.drive(), Model::Industrial);
    plant.motor_friction = false;
    plant.input = Input::MotorTorque;
    let reference = Steps {
        at: [cfg.lpv_steps[0].0, cfg.lpv_steps[1].0],
        to: [cfg.lpv_steps[0].1, cfg.lpv_steps[1].1],
    };
    for (k, system) in System::ALL.into_iter().enumerate() {
        progress("LPV experiment", k, System::ALL.len());
        let d = designs.get(Output::Q, system).ok_or("no q design")?;
        let lpv = system
            .is_dynamic()
            .then(|| system.kind(cfg.static_omega, cfg.svd_omega))
            .flatten();
        if let Some(kind) = lpv {
            check_lpv_grid(kind, transfers, 9)?;
        }
        let mut c = DecoupledController::new(d.loops, d.decoupler, lpv, transfers, reference, cfg.period);
        let log = match simulate(&plant, State::zeros(), &mut c, &sim_config(cfg, cfg.lpv_duration)) {
            Ok(log) => log,
            Err(e) => {
                out.failures
                    .push(format!("LPV experiment, {} system: {e}", system.title()));
                continue;
            }
        };
        let (t, y) = split(&log, Output::Q);
        for axis in 0..2 {
            let target = reference.to[axis];
            out.rows.push(Row {
                experiment: Experiment::Lpv,
                output: Output::Q,
                system: system.name(),
                moved_axis: axis + 1,
                target,
                axis: axis + 1,
                reference: target,
                metrics: axis_metrics(&t, &y, axis, target, target, reference.at[axis]),
            });
        }
        out.push_trace(
            Experiment::Lpv,
            Output::Q,
            system.name(),
            0,
            0.0,
            &t,
            &y,
            cfg.trace_points,
        );
    }
    progress("LPV experiment", System::ALL.len(), System::ALL.len());
    Ok(())
}

/// The nonlinear controllers of tables 5.8–5.10, plus feedback linearization.
pub const NONLINEAR: [&str; 4] = ["decentralized", "lpv_simplified", "lpv_inverted", "fl"];

/// The column title of a nonlinear controller.
pub fn controller_title(name: &str) -> &'static str {
    match name {
        "decentralized" => "Decentralized",
        "lpv_simplified" => "LPV Simplified",
        "lpv_inverted" => "LPV Inverted",
        "fl" => "Feedback linearization",
        _ => "?",
    }
}

/// The nonlinear experiment's reference: axis 1 steps to `target` at the step time.
pub fn nonlinear_reference(cfg: &StudyConfig, target: f64) -> Steps {
    Steps {
        at: [cfg.nonlinear_step, f64::INFINITY],
        to: [target, 0.0],
    }
}

/// One controller of the nonlinear experiment, by its name in [`NONLINEAR`].
// Inline: one value per run, and nothing allocated.
#[allow(clippy::large_enum_variant)]
pub enum NonlinearController<'a, R> {
    /// Decentralized PIDs, alone or behind an LPV decoupler; outputs τ_m.
    Decoupled(DecoupledController<'a>),
    /// The EJM feedback-linearization law with friction feedforward; outputs τ (link side).
    Fl(FeedbackLinearization<R, Step<2>, 2>),
}

impl<'a, R: crate::ElasticDynamics<2>> NonlinearController<'a, R> {
    /// The controller `name` for a step of axis 1 to `target`, with the study's designs.
    pub fn new(
        robot: R,
        name: &str,
        target: f64,
        designs: &Designs,
        transfers: &Transfers<'a>,
        cfg: &StudyConfig,
    ) -> Result<Self, String> {
        if name == "fl" {
            let step = Step {
                from: [0.0; 2],
                to: [target, 0.0],
                t0: cfg.nonlinear_step,
            };
            let mut fl = FeedbackLinearization::new(robot, Law::Ejm, &cfg.fl_poles, step)?;
            fl.friction_feedforward = true;
            return Ok(NonlinearController::Fl(fl));
        }
        let (system, lpv) = decoupled_controller(name);
        let d = designs.get(Output::Q, system).ok_or("no q design")?;
        Ok(NonlinearController::Decoupled(DecoupledController::new(
            d.loops,
            d.decoupler,
            lpv,
            transfers,
            nonlinear_reference(cfg, target),
            cfg.period,
        )))
    }

    /// What the plant's input is for this controller's output.
    pub fn input(&self) -> Input {
        match self {
            NonlinearController::Decoupled(_) => Input::MotorTorque,
            NonlinearController::Fl(_) => Input::LinkTorque,
        }
    }
}

impl<R: crate::ElasticDynamics<2>> Controller<2> for NonlinearController<'_, R> {
    fn control(&mut self, t: f64, x: &State<2>) -> Result<[f64; 2], String> {
        match self {
            NonlinearController::Decoupled(c) => c.control(t, x),
            NonlinearController::Fl(c) => c.control(t, x),
        }
    }
}

/// The system whose tuned q loops a decoupled nonlinear controller runs, and its LPV kind.
pub fn decoupled_controller(name: &str) -> (System, Option<Kind>) {
    match name {
        "lpv_simplified" => (System::Simplified, Some(Kind::Simplified(crate::decouple::Variant::V1))),
        "lpv_inverted" => (System::Inverted, Some(Kind::Inverted)),
        _ => (System::Original, None),
    }
}

/// Nanoseconds per control cycle: the controller replayed on its run's states (best of 3).
fn cycle_cost<C: Controller<2>>(make: impl Fn() -> Result<C, String>, log: &Log<2>) -> Result<f64, String> {
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let mut c = make()?;
        let start = Instant::now();
        for (t, x) in log.t.iter().zip(&log.x) {
            let _ = std::hint::black_box(c.control(*t, std::hint::black_box(x)));
        }
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / log.t.len().max(1) as f64);
    }
    Ok(best)
}

/// The robot's dynamics without the gravity torque (a diagnostic plant).
#[derive(Debug, Clone, Copy)]
pub struct WithoutGravity<R>(pub Generated<R>);

impl<R: crate::RigidDynamics<2>> Dynamics<2> for WithoutGravity<R> {
    fn mass_matrix(&self, q: &[f64; 2]) -> [[f64; 2]; 2] {
        self.0.0.mass_matrix(q)
    }
    fn nonlinear_effects(&self, q: &[f64; 2], qd: &[f64; 2]) -> [f64; 2] {
        let (n, g) = (self.0.0.nonlinear_effects(q, qd), self.0.0.gravity_torque(q));
        [n[0] - g[0], n[1] - g[1]]
    }
    fn potential_energy(&self, _q: &[f64; 2]) -> f64 {
        0.0
    }
    fn solve(&self, m: &[[f64; 2]; 2], b: &[f64; 2]) -> Option<[f64; 2]> {
        self.0.0.solve_mass_matrix(m, b)
    }
}

/// Tables 5.8–5.10: the industrial model (5.1) with friction, a step on axis 1 at t_step.
/// When gravity couples the axes, the decentralized and LPV runs are repeated for the unit
/// step on the same robot without gravity, so that the report can show what gravity costs.
pub fn run_nonlinear<R: crate::ElasticDynamics<2>>(
    robot: &R,
    transfers: &Transfers,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), String> {
    run_nonlinear_on(
        robot,
        Generated::new(robot),
        &NONLINEAR,
        transfers,
        cfg,
        designs,
        out,
        progress,
    )?;
    if out.gravity_coupling.iter().any(|g| *g > 1e-9) {
        let mut scratch = StudyResult::default();
        let one = StudyConfig {
            targets: cfg.targets.iter().take(1).copied().collect(),
            ..cfg.clone()
        };
        let linear = ["decentralized", "lpv_simplified", "lpv_inverted"];
        run_nonlinear_on(
            robot,
            WithoutGravity(Generated::new(robot)),
            &linear,
            transfers,
            &one,
            designs,
            &mut scratch,
            &mut |_, _, _| {},
        )?;
        out.without_gravity = scratch.rows;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn run_nonlinear_on<R: crate::ElasticDynamics<2>, D: Dynamics<2>>(
    robot: &R,
    dynamics: D,
    controllers: &[&'static str],
    transfers: &Transfers,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), String> {
    let mut plant = Plant::new(dynamics, *robot.drive(), Model::Industrial);
    plant.motor_friction = true;
    for &name in controllers.iter().filter(|n| **n != "fl") {
        if let (_, Some(kind)) = decoupled_controller(name) {
            check_lpv_grid(kind, transfers, 9)?;
        }
    }
    let total = controllers.len() * cfg.targets.len();
    let mut done = 0;
    for &name in controllers {
        for (k, &target) in cfg.targets.iter().enumerate() {
            progress("nonlinear experiment", done, total);
            done += 1;
            let reference = nonlinear_reference(cfg, target);
            let sc = sim_config(cfg, cfg.nonlinear_duration);
            let fail = |e: String| format!("nonlinear experiment, {}, target {target}: {e}", controller_title(name));
            let make = || NonlinearController::new(robot, name, target, designs, transfers, cfg);
            let mut c = make().map_err(fail)?;
            plant.input = c.input();
            let log = match simulate(&plant, State::zeros(), &mut c, &sc) {
                Ok(log) => log,
                Err(e) => {
                    out.failures.push(fail(e.to_string()));
                    continue;
                }
            };
            let cost = if k == 0 {
                Some(cycle_cost(make, &log).map_err(fail)?)
            } else {
                None
            };
            if let Some(ns) = cost {
                out.costs.push((name, ns));
            }
            let (t, y) = split(&log, Output::Q);
            for axis in 0..2 {
                let r = reference.to[axis];
                out.rows.push(Row {
                    experiment: Experiment::Nonlinear,
                    output: Output::Q,
                    system: name,
                    moved_axis: 1,
                    target,
                    axis: axis + 1,
                    reference: r,
                    metrics: axis_metrics(&t, &y, axis, r, target, cfg.nonlinear_step),
                });
            }
            if k == 0 {
                out.push_trace(
                    Experiment::Nonlinear,
                    Output::Q,
                    name,
                    1,
                    target,
                    &t,
                    &y,
                    cfg.trace_points,
                );
            }
        }
    }
    progress("nonlinear experiment", total, total);
    Ok(())
}
