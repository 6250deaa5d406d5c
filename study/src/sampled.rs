//! The sampled-data experiments: the LPV model (thesis section 5.6, table 5.7) and the
//! nonlinear industrial model with friction (section 5.7, tables 5.8–5.10), each under a
//! digital controller at the control rate: decentralized loops, optionally behind a decoupler
//! re-designed from G(s, q) at every cycle; and feedback linearization (section 6.2). Every
//! controller reads the plant through the same loop ([`in_loop`]) and gets the same reference
//! information (the reference's positions, [`PositionOnly`]).

use crate::loops::Designs;
use crate::systems::{Scheme, System, Transfers};
use crate::{
    Actuators, Experiment, LoopSetting, Progress, Row, RunCause, RunFailure, StudyConfig, StudyError, StudyResult,
    actuation, axis_metrics,
};
use flexjoint_runtime::cabinet::{Cabinet, LoopModel};
use flexjoint_runtime::control::{FeedbackLinearization, Law};
use flexjoint_runtime::decouple::{Decoupler, Kind, Realization};
use flexjoint_runtime::dynamics::Drive;
use flexjoint_runtime::feedforward::inverse_dynamics;
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::pid::{AxisController, AxisLoop};
use flexjoint_runtime::plant::{Input, Model, Plant, State};
use flexjoint_runtime::sim::{ControlError, Controller, Integrator, Log, SimConfig, simulate};
use flexjoint_runtime::trajectory::{PositionOnly, Profiled, Reference as _};
use flexjoint_runtime::{EvalError, QuantityKind, RigidDynamics, check_shape, not_evaluated};
use std::rc::Rc;
use std::time::Instant;

/// Every controller of the sampled experiments runs in a loop of the runtime
/// ([`Cabinet`]): in the thesis's loop it reads the positions q and θ (with white noise when
/// set) and the velocities as their filtered difference; in the industrial loop the motor
/// encoders through the observer, one period late, through the current loop. No controller
/// reads the plant's velocities.
pub fn in_loop<C: Controller<2>, R: flexjoint_runtime::ElasticDynamics<2>>(
    inner: C,
    model: LoopModel,
    robot: &R,
    input: Input,
    cfg: &StudyConfig,
) -> Result<Cabinet<C, 2>, StudyError> {
    let m = robot.mass_matrix(&[0.0; 2]);
    Ok(Cabinet::new(
        inner,
        model,
        robot.drive(),
        input,
        cfg.period,
        [m[0][0], m[1][1]],
        &State::zeros(),
    )?)
}

/// The diagnostic plants: what a plant integrates (M, n, U) for a reduced model of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reduced {
    /// The LPV model (5.6): the linearized elastic-joint equations with M evaluated at the
    /// current q — no Coriolis, centrifugal or gravity terms.
    Lpv,
    /// The LTI model the LPV one is compared with (figure 5.33): the same equations with M
    /// frozen at this configuration.
    Lti([f64; 2]),
    /// The robot's dynamics without the gravity torque.
    WithoutGravity,
}

/// `dynamics` reduced as `model` says; it provides M, n and U only.
#[derive(Debug, Clone, Copy)]
pub struct ReducedModel<D> {
    pub dynamics: D,
    pub model: Reduced,
}

impl<D> ReducedModel<D> {
    pub fn new(dynamics: D, model: Reduced) -> Self {
        ReducedModel { dynamics, model }
    }
}

/// What a plant integrates: M, n and U (the diagnostic models give only these).
const PLANT_QUANTITIES: [QuantityKind; 3] = [
    QuantityKind::MassMatrix,
    QuantityKind::NonlinearEffects,
    QuantityKind::PotentialEnergy,
];

impl<D: RigidDynamics<2>> RigidDynamics<2> for ReducedModel<D> {
    fn name(&self) -> &str {
        self.dynamics.name()
    }
    fn joint_names(&self) -> [&str; 2] {
        self.dynamics.joint_names()
    }
    fn provides(&self, quantity: QuantityKind) -> bool {
        PLANT_QUANTITIES.contains(&quantity)
    }
    fn evaluate(&self, quantity: QuantityKind, args: &[&[f64; 2]], out: &mut [f64]) -> Result<(), EvalError> {
        check_shape(quantity, args, out)?;
        let d = &self.dynamics;
        match (quantity, args) {
            (QuantityKind::MassMatrix, [q]) => {
                let at = match &self.model {
                    Reduced::Lti(q0) => q0,
                    Reduced::Lpv | Reduced::WithoutGravity => q,
                };
                out.copy_from_slice(d.mass_matrix(at).as_flattened());
            }
            (QuantityKind::NonlinearEffects, [q, qd]) => {
                let n = match self.model {
                    Reduced::Lpv | Reduced::Lti(_) => [0.0; 2],
                    Reduced::WithoutGravity => {
                        let (n, g) = (d.nonlinear_effects(q, qd), d.gravity_torque(q));
                        [n[0] - g[0], n[1] - g[1]]
                    }
                };
                out.copy_from_slice(&n);
            }
            (QuantityKind::PotentialEnergy, [_]) => out.fill(0.0),
            _ => return Err(not_evaluated(quantity, args, out)),
        }
        Ok(())
    }
    fn solve_mass_matrix(&self, m: &[[f64; 2]; 2], b: &[f64; 2]) -> Option<[f64; 2]> {
        self.dynamics.solve_mass_matrix(m, b)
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
    /// The motor torque limits [N m]: the output is clamped to them, and a clamp conditions
    /// the loops and the decoupler (see [`Realization::realizable`]).
    pub limit: [f64; 2],
    /// The motor torques [N m] added to the decoupler's output at t: the model's feedforward
    /// of the reference (`decentralized_ff` and the decouplers on top of it).
    pub feedforward: Option<Feedforward<'a>>,
    /// The loops' gain schedule over q₂ ([`crate::loops::scheduled_loops`]): re-tuned at
    /// the measured q every cycle.
    pub schedule: Option<Vec<(f64, [AxisLoop; 2])>>,
}

/// The feedforward motor torques τ_m,ff(t) of a reference.
pub type Feedforward<'a> = Rc<dyn Fn(f64) -> [f64; 2] + 'a>;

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
            feedforward: None,
            schedule: None,
        }
    }
}

impl Controller<2> for DecoupledController<'_> {
    fn control(&mut self, t: f64, x: &State<2>) -> Result<[f64; 2], ControlError> {
        if let Some(kind) = self.lpv {
            self.transfers
                .refresh_lpv(kind, &x.q, &mut self.realization)
                .map_err(|source| ControlError::Redesign {
                    q: x.q.to_vec(),
                    source,
                })?;
        }
        if let Some(loops) = self
            .schedule
            .as_deref()
            .and_then(|t| crate::loops::scheduled_loops(t, &x.q))
        {
            self.loops[0].retune(loops[0]);
            self.loops[1].retune(loops[1]);
        }
        let real = &self.realization;
        let (y, yd) = (real.map_output(x.q), real.map_output(x.qd));
        // A planned reference's velocity goes to the loops with the feedforward; a step's
        // reference is not planned (its derivative would kick the loops).
        let planned_move = !matches!(self.reference.profile, flexjoint_runtime::trajectory::Profile::Step);
        let c = if self.feedforward.is_some() && planned_move {
            let planned = self.reference.eval(t);
            let (r, rd) = (real.map_reference(planned[0]), real.map_reference(planned[1]));
            [
                self.loops[0].tracking_output(r[0], rd[0], y[0], yd[0]),
                self.loops[1].tracking_output(r[1], rd[1], y[1], yd[1]),
            ]
        } else {
            let r = real.map_reference(self.reference.value(t));
            [
                self.loops[0].output(r[0], y[0], yd[0]),
                self.loops[1].output(r[1], y[1], yd[1]),
            ]
        };
        // The torques applied, the controller outputs that realize them (`None`: none do) and
        // what the decoupler itself delivered of them.
        let (applied, realized, delivered) = if let Some(ff) = &self.feedforward {
            // The feedforward adds to the decoupler's output; a clamp conditions the loops on
            // the outputs that realize the feedback part of the torques applied. Held over
            // the period: the torque of its middle (the hold's half-period lag).
            let (f, u) = (ff(t + 0.5 * self.period), self.realization.output(c));
            let total = [u[0] + f[0], u[1] + f[1]];
            let applied: [f64; 2] = std::array::from_fn(|i| total[i].clamp(-self.limit[i], self.limit[i]));
            let feedback = [applied[0] - f[0], applied[1] - f[1]];
            let realized = if applied == total {
                Some(c)
            } else {
                self.realization.realizable(feedback)
            };
            (applied, realized, feedback)
        } else {
            // Saturation conditions the decoupler's filters and the PIDs' integrals on the
            // outputs that realize the applied torques (unchanged while no limit acts).
            let flexjoint_runtime::decouple::Saturated { applied, realized } = self.realization.saturate(c, self.limit);
            (applied, realized, applied)
        };
        match realized {
            Some(cr) => {
                self.loops[0].condition(cr[0]);
                self.loops[1].condition(cr[1]);
            }
            None => self.loops.iter_mut().for_each(AxisController::hold),
        }
        self.realization
            .advance_applied(realized.unwrap_or(c), delivered, self.period);
        Ok(applied)
    }
}

/// Whether the LPV decoupler of `kind` is realizable (proper, stable, well posed) on a 9×9
/// grid of configurations over [−π, π]², since the per-cycle refresh does not check: a run
/// of it fails as [`RunCause::NotRealizable`], naming the first configuration that is not.
pub(crate) fn lpv_realizable(kind: Kind, transfers: &Transfers) -> Result<(), RunCause> {
    const POINTS: usize = 9;
    let pi = std::f64::consts::PI;
    let at = |k: usize| -pi + 2.0 * pi * k as f64 / (POINTS - 1) as f64;
    for a in 0..POINTS {
        for b in 0..POINTS {
            let q = [at(a), at(b)];
            Decoupler::design(kind, &transfers.of(Output::Q, &q)).map_err(|source| RunCause::NotRealizable {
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
    setting: Actuators,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), StudyError> {
    let stage = format!("LPV experiment ({})", setting.name());
    let mut plant = Plant::new(
        ReducedModel::new(robot, Reduced::Lpv),
        *robot.drive(),
        Model::Industrial,
    );
    plant.motor_friction = false;
    plant.input = Input::MotorTorque;
    let mut lti_plant = Plant::new(
        ReducedModel::new(robot, Reduced::Lti([0.0; 2])),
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
        progress(&stage, k, System::ALL.len());
        let d = designs.get(Output::Q, system);
        let lpv = system.kind(cfg.static_omega, cfg.svd_omega);
        let failure = |cause: RunCause| RunFailure {
            actuators: setting,
            experiment: Experiment::Lpv,
            output: Output::Q,
            subject: system.into(),
            moved_axis: 0,
            target: 0.0,
            cause,
        };
        if let Some(kind) = lpv
            && let Err(cause) = lpv_realizable(kind, transfers)
        {
            out.failures.push(failure(cause));
            continue;
        }
        let limit = setting.limits(robot.drive());
        let mut frozen = in_loop(
            DecoupledController::new(d.loops, d.decoupler, None, transfers, reference, cfg.period, limit),
            LoopSetting::Thesis.model(cfg),
            robot,
            Input::MotorTorque,
            cfg,
        )?;
        if let Ok(log) = simulate(
            &lti_plant,
            State::zeros(),
            &mut frozen,
            &sim_config(cfg, cfg.lpv_duration),
        ) {
            let (t, y) = split(&log, Output::Q);
            let (t, y) = crate::decimate(&t, &y, cfg.trace_points);
            out.lpv_lti_traces.push(crate::Trace {
                actuators: setting,
                experiment: Experiment::Lpv,
                output: Output::Q,
                system: system.into(),
                moved_axis: 0,
                target: 0.0,
                t,
                y,
            });
        }
        let mut c = in_loop(
            DecoupledController::new(d.loops, d.decoupler, lpv, transfers, reference, cfg.period, limit),
            LoopSetting::Thesis.model(cfg),
            robot,
            Input::MotorTorque,
            cfg,
        )?;
        let log = match simulate(&plant, State::zeros(), &mut c, &sim_config(cfg, cfg.lpv_duration)) {
            Ok(log) => log,
            Err(e) => {
                out.failures.push(failure(e.into()));
                continue;
            }
        };
        let (t, y) = split(&log, Output::Q);
        let u = motor_torques(&log, robot.drive());
        let estimation = c.estimation_rmse();
        for (axis, &lim) in limit.iter().enumerate() {
            let target = reference.to[axis];
            out.rows.push(Row {
                actuators: setting,
                loop_setting: LoopSetting::Thesis,
                estimation_rmse: Some([estimation.0[axis], estimation.1[axis]]),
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
            setting,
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
    progress(&stage, System::ALL.len(), System::ALL.len());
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
    /// clamped to k_r times the motor torque limits. Its outer loop gets the reference's
    /// positions only, as the PIDs do.
    Fl(FeedbackLinearization<R, PositionOnly<Profiled<2>>, 2>, [f64; 2]),
}

impl<'a, R: flexjoint_runtime::ElasticDynamics<2> + 'a> NonlinearController<'a, R> {
    /// The controller of `scheme` for a step of axis `moved` (1 or 2) to `target`, with the
    /// study's designs, in `setting`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        robot: R,
        scheme: Scheme,
        moved: usize,
        target: f64,
        designs: &Designs,
        transfers: &Transfers<'a>,
        cfg: &StudyConfig,
        setting: Actuators,
    ) -> Result<Self, StudyError> {
        let reference = nonlinear_reference(cfg, moved, target);
        Self::tracking(robot, scheme, reference, designs, transfers, cfg, setting)
    }

    /// The controller of `scheme` tracking `reference`.
    pub fn tracking(
        robot: R,
        scheme: Scheme,
        reference: Profiled<2>,
        designs: &Designs,
        transfers: &Transfers<'a>,
        cfg: &StudyConfig,
        setting: Actuators,
    ) -> Result<Self, StudyError> {
        let drive = *robot.drive();
        let limit = setting.limits(&drive);
        let Some((system, lpv)) = scheme.decoupled() else {
            let mut fl = FeedbackLinearization::new(robot, Law::Ejm, &cfg.fl_poles, PositionOnly(reference))?;
            fl.friction_feedforward = true;
            let link_limit = std::array::from_fn(|i| drive.gear_ratio[i] * limit[i]);
            return Ok(NonlinearController::Fl(fl, link_limit));
        };
        let d = designs.get(Output::Q, system);
        let mut c = DecoupledController::new(d.loops, d.decoupler, lpv, transfers, reference, cfg.period, limit);
        if scheme.feedforward() {
            c.schedule = designs.schedule(system).map(crate::loops::Schedule::table);
            c.feedforward = Some(Rc::new(move |t| {
                let tau = inverse_dynamics(&robot, Model::Industrial, &reference.eval(t));
                [tau[0] / drive.gear_ratio[0], tau[1] / drive.gear_ratio[1]]
            }));
        }
        Ok(NonlinearController::Decoupled(c))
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

/// Tables 5.8–5.10: the industrial model (5.1) with friction, a step on axis 1 at t_step,
/// in `setting`. When gravity couples the axes, the decentralized and LPV runs are repeated
/// for the unit step on the same robot without gravity, and the axis-2 step on M(q) alone:
/// the experiments that isolate what gravity and the velocity torques cost.
pub fn run_nonlinear<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    transfers: &Transfers,
    cfg: &StudyConfig,
    setting: Actuators,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), StudyError> {
    let run = Runs {
        loop_setting: LoopSetting::Thesis,
        robot,
        transfers,
        cfg,
        setting,
        designs,
    };
    let StudyResult {
        rows,
        traces,
        costs,
        failures,
        ..
    } = &mut *out;
    run.on(
        robot,
        &Scheme::ALL,
        &[(1, &cfg.targets[..]), (2, &cfg.axis2_targets[..])],
        rows,
        Some(Parts {
            traces,
            costs,
            failures,
        }),
        true,
        progress,
    )?;
    let unit = [cfg.unit_step()];
    if cfg.loops.contains(&LoopSetting::Industrial) {
        let axis2 = cfg.axis2_targets.last().map(|t| vec![*t]).unwrap_or_default();
        let (mut rows, mut traces, mut costs) = (Vec::new(), Vec::new(), Vec::new());
        Runs {
            loop_setting: LoopSetting::Industrial,
            ..run
        }
        .on(
            robot,
            &Scheme::LOOP_COMPARISON,
            &[(1, &unit[..]), (2, &axis2[..])],
            &mut rows,
            // Its failures are kept; its traces and costs are the thesis loop's business.
            Some(Parts {
                traces: &mut traces,
                costs: &mut costs,
                failures: &mut out.industrial_failures,
            }),
            true,
            &mut |_, _, _| {},
        )?;
        out.industrial.extend(rows);
    }
    // The controllers built from the linearized model (feedback linearization has its own).
    let linear = [Scheme::Decentralized, Scheme::LpvSimplified, Scheme::LpvInverted];
    if out.gravity_coupling.iter().any(|g| *g > 1e-9) {
        let mut rows = Vec::new();
        run.on(
            ReducedModel::new(robot, Reduced::WithoutGravity),
            &linear,
            &[(1, &unit[..])],
            &mut rows,
            None,
            true,
            &mut |_, _, _| {},
        )?;
        out.without_gravity.extend(rows);
    }
    // The axis-2 step again on M(q) alone (no Coriolis, centrifugal or gravity torques): what
    // scheduling the decoupler buys when the model it schedules on is the whole plant.
    if let Some(&target) = cfg.axis2_targets.last() {
        let schemes = [
            Scheme::Decentralized,
            Scheme::LpvSimplified,
            Scheme::LpvInverted,
            Scheme::FrozenSimplified,
            Scheme::FrozenInverted,
        ];
        let mut rows = Vec::new();
        run.on(
            ReducedModel::new(robot, Reduced::Lpv),
            &schemes,
            &[(1, &unit[..]), (2, &[target][..])],
            &mut rows,
            None,
            true,
            &mut |_, _, _| {},
        )?;
        out.mass_matrix_only.extend(rows);
    }
    // And the unit step on M(q) alone without motor friction: the decoupler itself.
    let mut rows = Vec::new();
    run.on(
        ReducedModel::new(robot, Reduced::Lpv),
        &linear,
        &[(1, &unit[..])],
        &mut rows,
        None,
        false,
        &mut |_, _, _| {},
    )?;
    out.frictionless.extend(rows);
    Ok(())
}

/// Where a main run's traces, costs and failures go.
struct Parts<'o> {
    traces: &'o mut Vec<crate::Trace>,
    costs: &'o mut Vec<(Scheme, f64)>,
    failures: &'o mut Vec<RunFailure>,
}

/// What every nonlinear run of one setting shares.
struct Runs<'a, 't, R> {
    loop_setting: LoopSetting,
    robot: &'a R,
    transfers: &'a Transfers<'t>,
    cfg: &'a StudyConfig,
    setting: Actuators,
    designs: &'a Designs,
}

impl<R: flexjoint_runtime::ElasticDynamics<2>> Runs<'_, '_, R> {
    /// The runs of `controllers` for each (moved axis, targets) of `steps` on `dynamics` (with
    /// or without motor friction), their rows into `rows`; the main experiment's traces, costs
    /// and failures into `parts`.
    #[allow(clippy::too_many_arguments)]
    fn on<D: RigidDynamics<2>>(
        &self,
        dynamics: D,
        controllers: &[Scheme],
        steps: &[(usize, &[f64])],
        rows: &mut Vec<Row>,
        mut parts: Option<Parts<'_>>,
        friction: bool,
        progress: Progress<'_>,
    ) -> Result<(), StudyError> {
        let mut plant = Plant::new(dynamics, *self.robot.drive(), Model::Industrial);
        plant.motor_friction = friction;
        let stage = format!("nonlinear experiment ({})", self.setting.name());
        let total = controllers.len() * steps.iter().map(|(_, t)| t.len()).sum::<usize>();
        let mut done = 0;
        for &scheme in controllers {
            let realizable = match scheme.decoupled() {
                Some((_, Some(kind))) => lpv_realizable(kind, self.transfers),
                _ => Ok(()),
            };
            for &(moved, targets) in steps {
                for (k, &target) in targets.iter().enumerate() {
                    progress(&stage, done, total);
                    done += 1;
                    if let Err(cause) = &realizable {
                        if let Some(p) = parts.as_mut() {
                            p.failures.push(self.failure(scheme, moved, target, cause.clone()));
                        }
                        continue;
                    }
                    self.one(&mut plant, scheme, moved, target, k == 0, rows, parts.as_mut())?;
                }
            }
        }
        progress(&stage, total, total);
        Ok(())
    }

    /// The failed (or not run) nonlinear run of `scheme` for a step of axis `moved` to `target`.
    fn failure(&self, scheme: Scheme, moved: usize, target: f64, cause: RunCause) -> RunFailure {
        RunFailure {
            actuators: self.setting,
            experiment: Experiment::Nonlinear,
            output: Output::Q,
            subject: scheme.into(),
            moved_axis: moved,
            target,
            cause,
        }
    }

    /// One nonlinear run: `scheme` for a step of axis `moved` to `target`; its rows, and with
    /// `parts` its trace when `first` (the first target of its axis), its cost per cycle when
    /// first on axis 1 in the first setting, or its failure.
    #[allow(clippy::too_many_arguments)]
    fn one<D: RigidDynamics<2>>(
        &self,
        plant: &mut Plant<D, 2>,
        scheme: Scheme,
        moved: usize,
        target: f64,
        first: bool,
        rows: &mut Vec<Row>,
        parts: Option<&mut Parts<'_>>,
    ) -> Result<(), StudyError> {
        let cfg = self.cfg;
        let reference = nonlinear_reference(cfg, moved, target);
        let sc = sim_config(cfg, cfg.nonlinear_duration);
        let make = || {
            let inner = NonlinearController::new(
                self.robot,
                scheme,
                moved,
                target,
                self.designs,
                self.transfers,
                cfg,
                self.setting,
            )?;
            let input = inner.input();
            in_loop(inner, self.loop_setting.model(cfg), self.robot, input, cfg)
        };
        let mut c = make()?;
        plant.input = c.inner.input();
        let log = match simulate(plant, State::zeros(), &mut c, &sc) {
            Ok(log) => log,
            Err(e) => {
                if let Some(p) = parts {
                    p.failures
                        .push(self.failure(scheme, moved, target, RunCause::Simulation(e)));
                }
                return Ok(());
            }
        };
        let (t, y) = split(&log, Output::Q);
        let u = motor_torques(&log, self.robot.drive());
        let estimation = c.estimation_rmse();
        let limit = self.setting.limits(self.robot.drive());
        for (axis, &lim) in limit.iter().enumerate() {
            let r = reference.to[axis];
            rows.push(Row {
                actuators: self.setting,
                loop_setting: self.loop_setting,
                estimation_rmse: Some([estimation.0[axis], estimation.1[axis]]),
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
        let Some(p) = parts else { return Ok(()) };
        if first && moved == 1 && !p.costs.iter().any(|(s, _)| *s == scheme) {
            p.costs.push((scheme, cycle_cost(make, &log)?));
        }
        if first {
            let (t, y) = crate::decimate(&t, &y, cfg.trace_points);
            p.traces.push(crate::Trace {
                actuators: self.setting,
                experiment: Experiment::Nonlinear,
                output: Output::Q,
                system: scheme.into(),
                moved_axis: moved,
                target,
                t,
                y,
            });
        }
        Ok(())
    }
}
