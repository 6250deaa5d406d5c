//! Ramp and sine references (beyond the thesis's steps): axis 1 tracks, axis 2 is held at 0,
//! on the LTI model (every system, output q) and the nonlinear model (the thesis's schemes).

use crate::loops::Designs;
use crate::sampled::{NonlinearController, in_loop, motor_torques, sim_config, split};
use crate::systems::{Scheme, Subject, System, Transfers};
use crate::{Actuators, Experiment, LoopSetting, StudyConfig, StudyError, StudyResult, Trace, decimate};
use flexjoint_runtime::cabinet::LoopModel;
use flexjoint_runtime::lti::{Output, StateSpace};
use flexjoint_runtime::plant::{Model, Plant, State};
use flexjoint_runtime::sim::simulate;
use flexjoint_runtime::trajectory::{Profile, Profiled};

/// One axis of one tracking run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingRow {
    pub actuators: Actuators,
    /// The loop the run was in (LTI runs: the thesis's).
    pub loop_setting: LoopSetting,
    /// RMS error of the estimated q [rad] and q̇ [rad/s] of this axis (sampled runs).
    pub estimation_rmse: Option<[f64; 2]>,
    pub experiment: Experiment,
    pub system: Subject,
    pub profile: Profile,
    /// 1-based; axis 1 tracks, axis 2 is held at 0.
    pub axis: usize,
    /// RMSE of r − q from the start of the reference on [rad].
    pub rmse: f64,
    /// max |r − q| over the same window [rad].
    pub max_error: f64,
    /// max |τ_m| of this axis [N m].
    pub peak_motor_torque: f64,
}

/// One part of the industrial loop (docs/loop.md), alone on the thesis's loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    /// Motor encoders (with their noise) and the observer instead of the link states.
    Sensing,
    /// One control period of computation delay.
    Delay,
    /// The first-order current loop.
    CurrentLoop,
}

impl Part {
    pub const ALL: [Part; 3] = [Part::Sensing, Part::Delay, Part::CurrentLoop];

    pub fn name(self) -> &'static str {
        match self {
            Part::Sensing => "encoders_observer",
            Part::Delay => "delay",
            Part::CurrentLoop => "current_loop",
        }
    }

    pub fn title(self) -> &'static str {
        match self {
            Part::Sensing => "motor encoders and observer",
            Part::Delay => "computation delay",
            Part::CurrentLoop => "current loop",
        }
    }

    /// The thesis's loop with this part of `industrial`.
    pub fn model(self, thesis: LoopModel, industrial: LoopModel) -> LoopModel {
        match self {
            Part::Sensing => LoopModel {
                sensing: industrial.sensing,
                observer_bandwidth: industrial.observer_bandwidth,
                ..thesis
            },
            Part::Delay => LoopModel {
                delay: industrial.delay,
                ..thesis
            },
            Part::CurrentLoop => LoopModel {
                current_loop: industrial.current_loop,
                ..thesis
            },
        }
    }
}

/// One axis of a 7th-order move with one part of the industrial loop.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopPart {
    pub actuators: Actuators,
    pub part: Part,
    pub system: Subject,
    /// 1-based; axis 1 moves.
    pub axis: usize,
    pub rmse: f64,
    pub max_error: f64,
}

/// The RMS estimation errors of q and q̇ per axis of a run ([`Cabinet::estimation_rmse`]).
///
/// [`Cabinet::estimation_rmse`]: flexjoint_runtime::cabinet::Cabinet::estimation_rmse
type Estimation = ([f64; 2], [f64; 2]);

/// A nonlinear run's times, q, motor torques and estimation errors.
type Run = (Vec<f64>, Vec<[f64; 2]>, Vec<[f64; 2]>, Estimation);

/// A tracking run's response, for the figures.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingTrace {
    pub loop_setting: LoopSetting,
    pub profile: Profile,
    pub reference: Profiled<2>,
    pub trace: Trace,
}

#[allow(clippy::too_many_arguments)]
fn rows(
    actuators: Actuators,
    (loop_setting, estimation): (LoopSetting, Option<Estimation>),
    experiment: Experiment,
    system: Subject,
    reference: &Profiled<2>,
    (t, y, u): (&[f64], &[[f64; 2]], &[[f64; 2]]),
    out: &mut Vec<TrackingRow>,
) {
    for axis in 0..2 {
        let errors: Vec<f64> = t
            .iter()
            .zip(y)
            .filter(|(ti, _)| **ti >= reference.at[0])
            .map(|(ti, yi)| reference.value(*ti)[axis] - yi[axis])
            .collect();
        let n = errors.len().max(1) as f64;
        out.push(TrackingRow {
            actuators,
            loop_setting,
            estimation_rmse: estimation.map(|(q, qd)| [q[axis], qd[axis]]),
            experiment,
            system,
            profile: reference.profile,
            axis: axis + 1,
            rmse: (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            max_error: errors.iter().fold(0.0, |m, e| m.max(e.abs())),
            peak_motor_torque: u.iter().fold(0.0, |m, v| m.max(v[axis].abs())),
        });
    }
}

/// Every tracking run of `cfg.tracking` (ramp and sine of `cfg.tracking_amplitude` on axis 1),
/// in `setting`. Every controller gets the reference's positions only.
pub fn run<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    transfers: &Transfers,
    cfg: &StudyConfig,
    setting: Actuators,
    designs: &Designs,
    out: &mut StudyResult,
) -> Result<(), StudyError> {
    let limit = setting.limits(robot.drive());
    let ss = StateSpace::of_robot(robot, &[0.0, 0.0])?;
    let mut plant = Plant::new(robot, *robot.drive(), Model::Industrial);
    plant.motor_friction = true;
    for &profile in &cfg.tracking {
        // LTI: from t = 0, every system.
        let reference = Profiled {
            at: [0.0, f64::INFINITY],
            to: [cfg.tracking_amplitude, 0.0],
            profile,
        };
        for system in System::ALL {
            let d = designs.get(Output::Q, system);
            let (sampled, post) = crate::lti::sampled_loop(&ss, d, Output::Q, cfg.period)?;
            let t_end = cfg.lti_duration_of(Output::Q);
            if let Ok(r) = crate::lti::tracking_run(&sampled, d, post, &reference, t_end, limit) {
                rows(
                    setting,
                    (LoopSetting::Thesis, None),
                    Experiment::Lti,
                    system.into(),
                    &reference,
                    (&r.t, &r.y, &r.u),
                    &mut out.tracking,
                );
            }
        }
        // Nonlinear: from the step time, the thesis's schemes and those on top of the
        // feedforward, in every loop setting.
        let reference = Profiled {
            at: [cfg.nonlinear_step, f64::INFINITY],
            ..reference
        };
        // One nonlinear run of `scheme` on this reference in `model`'s loop: its q, motor
        // torques and estimation errors, `None` when the simulation failed.
        let mut run = |scheme: Scheme, model: LoopModel| -> Result<Option<Run>, StudyError> {
            // An LPV decoupler not realizable in the workspace is not run (as in the steps).
            if let Some((_, Some(kind))) = scheme.decoupled()
                && crate::sampled::lpv_realizable(kind, transfers).is_err()
            {
                return Ok(None);
            }
            let inner = NonlinearController::tracking(robot, scheme, reference, designs, transfers, cfg, setting)?;
            plant.input = inner.input();
            let mut c = in_loop(inner, model, robot, plant.input, cfg)?;
            let Ok(log) = simulate(&plant, State::zeros(), &mut c, &sim_config(cfg, cfg.nonlinear_duration)) else {
                return Ok(None);
            };
            let (t, y) = split(&log, Output::Q);
            Ok(Some((t, y, motor_torques(&log, robot.drive()), c.estimation_rmse())))
        };
        for &loop_setting in &cfg.loops {
            for scheme in Scheme::LOOP_COMPARISON {
                let Some((t, y, u, estimation)) = run(scheme, loop_setting.model(cfg))? else {
                    continue;
                };
                rows(
                    setting,
                    (loop_setting, Some(estimation)),
                    Experiment::Nonlinear,
                    scheme.into(),
                    &reference,
                    (&t, &y, &u),
                    &mut out.tracking,
                );
                let (t, y) = decimate(&t, &y, cfg.trace_points);
                out.tracking_traces.push(TrackingTrace {
                    loop_setting,
                    profile,
                    reference,
                    trace: Trace {
                        actuators: setting,
                        experiment: Experiment::Nonlinear,
                        output: Output::Q,
                        system: scheme.into(),
                        moved_axis: 1,
                        target: cfg.tracking_amplitude,
                        t,
                        y,
                    },
                });
            }
        }
        if matches!(profile, Profile::PointToPoint { .. }) && cfg.loops.contains(&LoopSetting::Industrial) {
            for part in Part::ALL {
                let model = part.model(LoopSetting::Thesis.model(cfg), LoopSetting::Industrial.model(cfg));
                for scheme in Scheme::LOOP_COMPARISON {
                    let Some((t, y, u, _)) = run(scheme, model)? else {
                        continue;
                    };
                    let mut one = Vec::new();
                    rows(
                        setting,
                        (LoopSetting::Industrial, None),
                        Experiment::Nonlinear,
                        scheme.into(),
                        &reference,
                        (&t, &y, &u),
                        &mut one,
                    );
                    out.loop_parts.extend(one.into_iter().map(|r| LoopPart {
                        actuators: setting,
                        part,
                        system: r.system,
                        axis: r.axis,
                        rmse: r.rmse,
                        max_error: r.max_error,
                    }));
                }
            }
        }
    }
    Ok(())
}
