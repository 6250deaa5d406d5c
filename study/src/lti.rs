//! The LTI experiments (thesis sections 5.3–5.4, tables 5.1–5.6 and A.1–A.6): the model
//! linearized at q₀ = 0, a step on one axis with the other held at 0, each system under its
//! own tuned loops; plant and decoupler integrated jointly and discretized exactly, the motor
//! torques clamped to their limits.

use crate::loops::{Design, Designs};
use crate::systems::System;
use crate::{
    Actuators, Experiment, OUTPUTS, Progress, Row, RunCause, RunFailure, StudyConfig, StudyError, StudyResult,
    actuation, axis_metrics,
};
use flexjoint_runtime::decouple::{Decoupler, Realization};
use flexjoint_runtime::experiment::{Response, Sampled, join, step_response};
use flexjoint_runtime::lti::{LtiError, Output, StateSpace};
use flexjoint_runtime::trajectory::Profiled;

/// The SVD decoupler's map Uᵀ of references and outputs into its loops' coordinates.
pub type OutputMap = Option<[[f64; 2]; 2]>;

/// One system's loop on the linearized plant `ss` for `output`, sampled exactly at `period`,
/// with the SVD output map (Uᵀ) when there is one.
pub fn sampled_loop(
    ss: &StateSpace,
    d: &Design,
    output: Output,
    period: f64,
) -> Result<(Sampled, OutputMap), LtiError> {
    let real = Realization::new(d.decoupler);
    let sampled = join(ss, &real, output)?.sample(period);
    let post = match d.decoupler {
        Decoupler::Svd { post, .. } => Some(post),
        _ => None,
    };
    Ok((sampled, post))
}

/// A step of `target` on axis `moved` (0-based) over [0, t_end], the motor torques clamped
/// to ±`limit`: the response, or where it diverged (an output beyond ±1e6).
pub fn step_run(
    sampled: &Sampled,
    d: &Design,
    post: OutputMap,
    moved: usize,
    target: f64,
    t_end: f64,
    limit: [f64; 2],
) -> Result<Response, RunCause> {
    let mut reference = Profiled::steps([f64::INFINITY; 2], [0.0; 2]);
    reference.at[moved] = 0.0;
    reference.to[moved] = target;
    tracking_run(sampled, d, post, &reference, t_end, limit)
}

/// [`step_run`] with the loops reading their outputs with additive noise, one draw per sample.
#[allow(clippy::too_many_arguments)]
pub fn step_run_noisy(
    sampled: &Sampled,
    d: &Design,
    post: OutputMap,
    moved: usize,
    target: f64,
    t_end: f64,
    limit: [f64; 2],
    noise: Option<&mut dyn FnMut() -> [f64; 2]>,
) -> Result<Response, RunCause> {
    let mut reference = Profiled::steps([f64::INFINITY; 2], [0.0; 2]);
    reference.at[moved] = 0.0;
    reference.to[moved] = target;
    checked(step_response(sampled, d.loops, post, &reference, t_end, limit, noise))
}

/// [`step_run`] for any reference.
pub fn tracking_run(
    sampled: &Sampled,
    d: &Design,
    post: OutputMap,
    reference: &Profiled<2>,
    t_end: f64,
    limit: [f64; 2],
) -> Result<Response, RunCause> {
    checked(step_response(sampled, d.loops, post, reference, t_end, limit, None))
}

/// The run, or where it diverged (an output beyond ±1e6).
fn checked(run: Response) -> Result<Response, RunCause> {
    match run.y.iter().position(|v| !(v[0].abs() <= 1e6 && v[1].abs() <= 1e6)) {
        Some(i) => Err(RunCause::Diverged {
            time: run.t[i],
            y: run.y[i].to_vec(),
        }),
        None => Ok(run),
    }
}

/// Every output × system × moved axis × target of the LTI experiment, in `setting`.
pub fn run<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    cfg: &StudyConfig,
    setting: Actuators,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), StudyError> {
    let q0 = [0.0, 0.0];
    let ss = StateSpace::of_robot(robot, &q0)?;
    let limit = setting.limits(robot.drive());
    let stage = format!("LTI experiments ({})", setting.name());
    let total = OUTPUTS.len() * System::ALL.len();
    let mut done = 0;
    for output in OUTPUTS {
        for system in System::ALL {
            progress(&stage, done, total);
            done += 1;
            let d = designs.get(output, system);
            let (sampled, post) = sampled_loop(&ss, d, output, cfg.period)?;
            let t_end = cfg.lti_duration_of(output);
            for moved in 0..2 {
                for (k, &target) in cfg.targets.iter().enumerate() {
                    let run = match step_run(&sampled, d, post, moved, target, t_end, limit) {
                        Ok(run) => run,
                        Err(cause) => {
                            out.failures.push(RunFailure {
                                actuators: setting,
                                experiment: Experiment::Lti,
                                output,
                                subject: system.into(),
                                moved_axis: moved + 1,
                                target,
                                cause,
                            });
                            continue;
                        }
                    };
                    for (axis, &lim) in limit.iter().enumerate() {
                        let reference = if axis == moved { target } else { 0.0 };
                        out.rows.push(Row {
                            loop_setting: crate::LoopSetting::Thesis,
                            estimation_rmse: None,
                            actuators: setting,
                            experiment: Experiment::Lti,
                            output,
                            system: system.into(),
                            moved_axis: moved + 1,
                            target,
                            axis: axis + 1,
                            reference,
                            metrics: axis_metrics(&run.t, &run.y, axis, reference, target, 0.0),
                            actuation: actuation(&run.t, &run.u, axis, lim, 0.0),
                        });
                    }
                    if k == 0 {
                        out.push_trace(
                            setting,
                            Experiment::Lti,
                            output,
                            system.into(),
                            moved + 1,
                            target,
                            &run.t,
                            &run.y,
                            cfg.trace_points,
                        );
                    }
                }
            }
        }
    }
    progress(&stage, total, total);
    Ok(())
}
