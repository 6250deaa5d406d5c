//! The sampled-data experiments: the LPV model (thesis section 5.6, table 5.7) and the
//! nonlinear industrial model with friction (section 5.7, tables 5.8–5.10), each under a
//! digital controller at the control rate: decentralized loops, optionally behind a decoupler
//! re-designed from G(s, q) at every cycle; and feedback linearization (section 6.2).

use crate::loops::Designs;
use crate::systems::{Scheme, System, Transfers};
use crate::{
    Experiment, Progress, Row, RunCause, RunFailure, StudyConfig, StudyError, StudyResult, actuation, axis_metrics,
};
use flexjoint_runtime::control::{FeedbackLinearization, Law};
use flexjoint_runtime::decouple::{Decoupler, Kind, Realization};
use flexjoint_runtime::dynamics::{Drive, Dynamics, Generated};
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::pid::{AxisController, AxisLoop};
use flexjoint_runtime::plant::{Input, Model, Plant, State};
use flexjoint_runtime::sim::{ControlError, Controller, Integrator, Log, SimConfig, simulate};
use flexjoint_runtime::trajectory::Profiled;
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

/// The LTI model the LPV one is compared with (figure 5.33): the same equations with M
/// frozen at `q0`.
#[derive(Debug, Clone, Copy)]
pub struct LtiModel<D> {
    pub dynamics: D,
    pub q0: [f64; 2],
}

impl<D: Dynamics<2>> Dynamics<2> for LtiModel<D> {
    fn mass_matrix(&self, _q: &[f64; 2]) -> [[f64; 2]; 2] {
        self.dynamics.mass_matrix(&self.q0)
    }
    fn nonlinear_effects(&self, _q: &[f64; 2], _qd: &[f64; 2]) -> [f64; 2] {
        [0.0; 2]
    }
    fn potential_energy(&self, _q: &[f64; 2]) -> f64 {
        0.0
    }
    fn solve(&self, m: &[[f64; 2]; 2], b: &[f64; 2]) -> Option<[f64; 2]> {
        self.dynamics.solve(m, b)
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
    pub reference: Profiled<2>,
    pub period: f64,
    /// The motor torque limits [N m]: the output is clamped to them.
    pub limit: [f64; 2],
    /// A torque was clamped at the last sample (the loops' integrals hold).
    saturated: bool,
}

impl<'a> DecoupledController<'a> {
    pub fn new(
        loops: [AxisLoop; 2],
        decoupler: Decoupler,
        lpv: Option<Kind>,
        transfers: &Transfers<'a>,
        reference: Profiled<2>,
        period: f64,
        limit: [f64; 2],
    ) -> Self {
        DecoupledController {
            loops: loops.map(|l| AxisController::new(l, period, f64::INFINITY)),
            realization: Realization::new(decoupler),
            lpv,
            transfers: *transfers,
            reference,
            period,
            limit,
            saturated: false,
        }
    }
}

impl Controller<2> for DecoupledController<'_> {
    fn control(&mut self, t: f64, x: &State<2>) -> Result<[f64; 2], ControlError> {
        if let Some(kind) = self.lpv {
            let g = self.transfers.of(Output::Q, &x.q);
            let d = Decoupler::formulas(kind, &g).map_err(|source| ControlError::Redesign {
                q: x.q.to_vec(),
                source,
            })?;
            self.realization.refresh(d);
        }
        let real = &self.realization;
        let (r, y, yd) = (
            real.map_reference(self.reference.value(t)),
            real.map_output(x.q),
            real.map_output(x.qd),
        );
        let hold = self.saturated;
        let c = [
            self.loops[0].step(r[0], y[0], yd[0], hold),
            self.loops[1].step(r[1], y[1], yd[1], hold),
        ];
        let u = self.realization.output(c);
        let applied: [f64; 2] = std::array::from_fn(|i| u[i].clamp(-self.limit[i], self.limit[i]));
        self.saturated = applied != u;
        self.realization.advance_applied(c, applied, self.period);
        Ok(applied)
    }
}

/// Checks the LPV decoupler of `kind` is realizable (proper, stable, well posed) on a grid of
/// configurations, since the per-cycle refresh does not check. Errors name the configuration.
pub fn check_lpv_grid(kind: Kind, transfers: &Transfers, points: usize) -> Result<(), StudyError> {
    let pi = std::f64::consts::PI;
    for a in 0..points {
        for b in 0..points {
            let q = [
                -pi + 2.0 * pi * a as f64 / (points - 1) as f64,
                -pi + 2.0 * pi * b as f64 / (points - 1) as f64,
            ];
            Decoupler::design(kind, &transfers.of(Output::Q, &q)).map_err(|source| StudyError::LpvDecoupler {
                kind,
                q,
                source,
            })?;
        }
    }
    Ok(())
}

pub(super) fn sim_config(cfg: &StudyConfig, t_end: f64) -> SimConfig {
    SimConfig {
        t_end,
        period: cfg.period,
        integrator: Integrator::Rk4 { substeps: cfg.substeps },
        bound: 1e6,
        log_every: 1,
    }
}

/// The motor torques τ_m = τ / k_r of a run's log.
pub(super) fn motor_torques(log: &Log<2>, drive: &Drive<2>) -> Vec<[f64; 2]> {
    log.tau
        .iter()
        .map(|tau| std::array::from_fn(|i| tau[i] / drive.gear_ratio[i]))
        .collect()
}

pub(super) fn split(log: &Log<2>, out: Output) -> (Vec<f64>, Vec<[f64; 2]>) {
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

/// Table 5.7: axis 1 to 1 rad at 6 s, axis 2 to 2 rad at 12 s, on the LPV model, every
/// decoupler re-designed from G(s, q) every cycle (static and SVD too: D(ρ), (4.15),
/// (4.21)–(4.23)). Each system also runs on the LTI model at q₀ with its decoupler frozen
/// there (figure 5.33), kept in `lpv_lti_traces`.
pub fn run_lpv<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    transfers: &Transfers,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), StudyError> {
    let mut plant = Plant::new(LpvModel(Generated::new(robot)), *robot.drive(), Model::Industrial);
    plant.motor_friction = false;
    plant.input = Input::MotorTorque;
    let mut lti_plant = Plant::new(
        LtiModel {
            dynamics: Generated::new(robot),
            q0: [0.0; 2],
        },
        *robot.drive(),
        Model::Industrial,
    );
    lti_plant.motor_friction = false;
    lti_plant.input = Input::MotorTorque;
    let reference = Profiled::steps(
        [cfg.lpv_steps[0].0, cfg.lpv_steps[1].0],
        [cfg.lpv_steps[0].1, cfg.lpv_steps[1].1],
    );
    for (k, system) in System::ALL.into_iter().enumerate() {
        progress("LPV experiment", k, System::ALL.len());
        let d = designs.get(Output::Q, system);
        let lpv = system.kind(cfg.static_omega, cfg.svd_omega);
        if let Some(kind) = lpv {
            check_lpv_grid(kind, transfers, 9)?;
        }
        let limit = cfg.motor_limits(robot.drive());
        let mut frozen = DecoupledController::new(d.loops, d.decoupler, None, transfers, reference, cfg.period, limit);
        if let Ok(log) = simulate(
            &lti_plant,
            State::zeros(),
            &mut frozen,
            &sim_config(cfg, cfg.lpv_duration),
        ) {
            let (t, y) = split(&log, Output::Q);
            let (t, y) = crate::decimate(&t, &y, cfg.trace_points);
            out.lpv_lti_traces.push(crate::Trace {
                experiment: Experiment::Lpv,
                output: Output::Q,
                system: system.into(),
                moved_axis: 0,
                target: 0.0,
                t,
                y,
            });
        }
        let mut c = DecoupledController::new(d.loops, d.decoupler, lpv, transfers, reference, cfg.period, limit);
        let log = match simulate(&plant, State::zeros(), &mut c, &sim_config(cfg, cfg.lpv_duration)) {
            Ok(log) => log,
            Err(e) => {
                out.failures.push(RunFailure {
                    experiment: Experiment::Lpv,
                    output: Output::Q,
                    subject: system.into(),
                    moved_axis: 0,
                    target: 0.0,
                    cause: e.into(),
                });
                continue;
            }
        };
        let (t, y) = split(&log, Output::Q);
        let u = motor_torques(&log, robot.drive());
        for (axis, &lim) in limit.iter().enumerate() {
            let target = reference.to[axis];
            out.rows.push(Row {
                experiment: Experiment::Lpv,
                output: Output::Q,
                system: system.into(),
                moved_axis: axis + 1,
                target,
                axis: axis + 1,
                reference: target,
                metrics: axis_metrics(&t, &y, axis, target, target, reference.at[axis]),
                actuation: actuation(&t, &u, axis, lim, reference.at[axis]),
            });
        }
        out.push_trace(
            Experiment::Lpv,
            Output::Q,
            system.into(),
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

/// The nonlinear experiment's reference: axis `moved` (1 or 2) steps to `target` at the
/// step time, the other stays at 0.
pub fn nonlinear_reference(cfg: &StudyConfig, moved: usize, target: f64) -> Profiled<2> {
    let mut s = Profiled::steps([f64::INFINITY; 2], [0.0; 2]);
    let i = moved.clamp(1, 2) - 1;
    s.at[i] = cfg.nonlinear_step;
    s.to[i] = target;
    s
}

/// One controller of the nonlinear experiment, running.
// Inline: one value per run, and nothing allocated.
#[allow(clippy::large_enum_variant)]
pub enum NonlinearController<'a, R> {
    /// Decentralized PIDs, alone or behind an LPV decoupler; outputs τ_m.
    Decoupled(DecoupledController<'a>),
    /// The EJM feedback-linearization law with friction feedforward; outputs τ (link side),
    /// clamped to k_r times the motor torque limits.
    Fl(FeedbackLinearization<R, Profiled<2>, 2>, [f64; 2]),
}

impl<'a, R: flexjoint_runtime::ElasticDynamics<2>> NonlinearController<'a, R> {
    /// The controller of `scheme` for a step of axis `moved` (1 or 2) to `target`, with the
    /// study's designs.
    pub fn new(
        robot: R,
        scheme: Scheme,
        moved: usize,
        target: f64,
        designs: &Designs,
        transfers: &Transfers<'a>,
        cfg: &StudyConfig,
    ) -> Result<Self, StudyError> {
        let reference = nonlinear_reference(cfg, moved, target);
        Self::tracking(robot, scheme, reference, designs, transfers, cfg)
    }

    /// The controller of `scheme` tracking `reference`.
    pub fn tracking(
        robot: R,
        scheme: Scheme,
        reference: Profiled<2>,
        designs: &Designs,
        transfers: &Transfers<'a>,
        cfg: &StudyConfig,
    ) -> Result<Self, StudyError> {
        let drive = *robot.drive();
        let limit = cfg.motor_limits(&drive);
        let Some((system, lpv)) = scheme.decoupled() else {
            let mut fl = FeedbackLinearization::new(robot, Law::Ejm, &cfg.fl_poles, reference)?;
            fl.friction_feedforward = true;
            let link_limit = std::array::from_fn(|i| drive.gear_ratio[i] * limit[i]);
            return Ok(NonlinearController::Fl(fl, link_limit));
        };
        let d = designs.get(Output::Q, system);
        Ok(NonlinearController::Decoupled(DecoupledController::new(
            d.loops,
            d.decoupler,
            lpv,
            transfers,
            reference,
            cfg.period,
            limit,
        )))
    }

    /// What the plant's input is for this controller's output.
    pub fn input(&self) -> Input {
        match self {
            NonlinearController::Decoupled(_) => Input::MotorTorque,
            NonlinearController::Fl(..) => Input::LinkTorque,
        }
    }
}

impl<R: flexjoint_runtime::ElasticDynamics<2>> Controller<2> for NonlinearController<'_, R> {
    fn control(&mut self, t: f64, x: &State<2>) -> Result<[f64; 2], ControlError> {
        match self {
            NonlinearController::Decoupled(c) => c.control(t, x),
            NonlinearController::Fl(c, limit) => {
                let tau = c.control(t, x)?;
                Ok(std::array::from_fn(|i| tau[i].clamp(-limit[i], limit[i])))
            }
        }
    }
}

/// Nanoseconds per control cycle: the controller replayed on its run's states (best of 3).
fn cycle_cost<C: Controller<2>>(make: impl Fn() -> Result<C, StudyError>, log: &Log<2>) -> Result<f64, StudyError> {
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

impl<R: flexjoint_runtime::RigidDynamics<2>> Dynamics<2> for WithoutGravity<R> {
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
pub fn run_nonlinear<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    transfers: &Transfers,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), StudyError> {
    run_nonlinear_on(
        robot,
        Generated::new(robot),
        &Scheme::ALL,
        &[(1, &cfg.targets[..]), (2, &cfg.axis2_targets[..])],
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
        let linear = [Scheme::Decentralized, Scheme::LpvSimplified, Scheme::LpvInverted];
        run_nonlinear_on(
            robot,
            WithoutGravity(Generated::new(robot)),
            &linear,
            &[(1, &one.targets[..])],
            transfers,
            &one,
            designs,
            &mut scratch,
            &mut |_, _, _| {},
        )?;
        out.without_gravity = scratch.rows;
    }
    // The axis-2 step again on M(q) alone (no Coriolis, centrifugal or gravity torques): what
    // scheduling the decoupler buys when the model it schedules on is the whole plant.
    if let Some(&target) = cfg.axis2_targets.last() {
        let mut scratch = StudyResult::default();
        let schemes = [
            Scheme::Decentralized,
            Scheme::LpvSimplified,
            Scheme::LpvInverted,
            Scheme::FrozenSimplified,
            Scheme::FrozenInverted,
        ];
        run_nonlinear_on(
            robot,
            LpvModel(Generated::new(robot)),
            &schemes,
            &[(2, &[target][..])],
            transfers,
            cfg,
            designs,
            &mut scratch,
            &mut |_, _, _| {},
        )?;
        out.mass_matrix_only = scratch.rows;
    }
    Ok(())
}

/// The nonlinear steps of `schemes` on axis `moved` to the first of `cfg.targets`, on the
/// robot's own dynamics, quietly.
pub(super) fn run_nonlinear_steps<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    schemes: &[Scheme],
    moved: usize,
    transfers: &Transfers,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
) -> Result<(), StudyError> {
    let first = &cfg.targets[..cfg.targets.len().min(1)];
    run_nonlinear_on(
        robot,
        Generated::new(robot),
        schemes,
        &[(moved, first)],
        transfers,
        cfg,
        designs,
        out,
        &mut |_, _, _| {},
    )
}

#[allow(clippy::too_many_arguments)]
fn run_nonlinear_on<R: flexjoint_runtime::ElasticDynamics<2>, D: Dynamics<2>>(
    robot: &R,
    dynamics: D,
    controllers: &[Scheme],
    steps: &[(usize, &[f64])],
    transfers: &Transfers,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), StudyError> {
    let mut plant = Plant::new(dynamics, *robot.drive(), Model::Industrial);
    plant.motor_friction = true;
    for scheme in controllers {
        if let Some((_, Some(kind))) = scheme.decoupled() {
            check_lpv_grid(kind, transfers, 9)?;
        }
    }
    let total = controllers.len() * steps.iter().map(|(_, t)| t.len()).sum::<usize>();
    let mut done = 0;
    for &scheme in controllers {
        for &(moved, targets) in steps {
            for (k, &target) in targets.iter().enumerate() {
                progress("nonlinear experiment", done, total);
                done += 1;
                nonlinear_run(
                    robot,
                    &mut plant,
                    scheme,
                    moved,
                    target,
                    k == 0,
                    transfers,
                    cfg,
                    designs,
                    out,
                )?;
            }
        }
    }
    progress("nonlinear experiment", total, total);
    Ok(())
}

/// One nonlinear run: `scheme` for a step of axis `moved` to `target`; its rows, its trace
/// when `first` (the first target of its axis), its cost per cycle when first on axis 1, or
/// its failure.
#[allow(clippy::too_many_arguments)]
fn nonlinear_run<R: flexjoint_runtime::ElasticDynamics<2>, D: Dynamics<2>>(
    robot: &R,
    plant: &mut Plant<D, 2>,
    scheme: Scheme,
    moved: usize,
    target: f64,
    first: bool,
    transfers: &Transfers,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
) -> Result<(), StudyError> {
    let reference = nonlinear_reference(cfg, moved, target);
    let sc = sim_config(cfg, cfg.nonlinear_duration);
    let make = || NonlinearController::new(robot, scheme, moved, target, designs, transfers, cfg);
    let mut c = make()?;
    plant.input = c.input();
    let log = match simulate(plant, State::zeros(), &mut c, &sc) {
        Ok(log) => log,
        Err(e) => {
            out.failures.push(RunFailure {
                experiment: Experiment::Nonlinear,
                output: Output::Q,
                subject: scheme.into(),
                moved_axis: moved,
                target,
                cause: RunCause::Simulation(e),
            });
            return Ok(());
        }
    };
    if first && moved == 1 {
        out.costs.push((scheme, cycle_cost(make, &log)?));
    }
    let (t, y) = split(&log, Output::Q);
    let u = motor_torques(&log, robot.drive());
    let limit = cfg.motor_limits(robot.drive());
    for (axis, &lim) in limit.iter().enumerate() {
        let r = reference.to[axis];
        out.rows.push(Row {
            experiment: Experiment::Nonlinear,
            output: Output::Q,
            system: scheme.into(),
            moved_axis: moved,
            target,
            axis: axis + 1,
            reference: r,
            metrics: axis_metrics(&t, &y, axis, r, target, cfg.nonlinear_step),
            actuation: actuation(&t, &u, axis, lim, cfg.nonlinear_step),
        });
    }
    if first {
        out.push_trace(
            Experiment::Nonlinear,
            Output::Q,
            scheme.into(),
            moved,
            target,
            &t,
            &y,
            cfg.trace_points,
        );
    }
    Ok(())
}
