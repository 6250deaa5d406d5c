//! Ramp and sine references (beyond the thesis's steps): axis 1 tracks, axis 2 is held at 0,
//! on the LTI model (every system, output q) and the nonlinear model (the thesis's schemes).

use crate::loops::Designs;
use crate::sampled::{NonlinearController, Sensed, Sensor, motor_torques, sim_config, split};
use crate::systems::{Scheme, Subject, System, Transfers};
use crate::{Actuators, Experiment, StudyConfig, StudyError, StudyResult, Trace, decimate};
use flexjoint_runtime::lti::{Output, StateSpace};
use flexjoint_runtime::plant::{Model, Plant, State};
use flexjoint_runtime::sim::simulate;
use flexjoint_runtime::trajectory::{Profile, Profiled};

/// One axis of one tracking run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingRow {
    pub actuators: Actuators,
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

/// A tracking run's response, for the figures.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingTrace {
    pub profile: Profile,
    pub reference: Profiled<2>,
    pub trace: Trace,
}

fn rows(
    actuators: Actuators,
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
    let ss = StateSpace::of_drive(&robot.mass_matrix(&[0.0, 0.0]), robot.drive())?;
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
                    Experiment::Lti,
                    system.into(),
                    &reference,
                    (&r.t, &r.y, &r.u),
                    &mut out.tracking,
                );
            }
        }
        // Nonlinear: from the step time, the thesis's schemes.
        let reference = Profiled {
            at: [cfg.nonlinear_step, f64::INFINITY],
            ..reference
        };
        for scheme in Scheme::THESIS {
            let mut c = Sensed {
                inner: NonlinearController::tracking(robot, scheme, reference, designs, transfers, cfg, setting)?,
                sensor: Sensor::exact(cfg),
            };
            plant.input = c.inner.input();
            let Ok(log) = simulate(&plant, State::zeros(), &mut c, &sim_config(cfg, cfg.nonlinear_duration)) else {
                continue;
            };
            let (t, y) = split(&log, Output::Q);
            let u = motor_torques(&log, robot.drive());
            rows(
                setting,
                Experiment::Nonlinear,
                scheme.into(),
                &reference,
                (&t, &y, &u),
                &mut out.tracking,
            );
            let (t, y) = decimate(&t, &y, cfg.trace_points);
            out.tracking_traces.push(TrackingTrace {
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
    Ok(())
}
