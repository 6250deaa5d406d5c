//! The LTI experiments (thesis sections 5.3–5.4, tables 5.1–5.6 and A.1–A.6): the model
//! linearized at q₀ = 0, a step on one axis with the other held at 0, each system under its
//! own tuned loops; plant and decoupler integrated jointly and discretized exactly.

use super::loops::Designs;
use super::systems::System;
use super::{
    Experiment, OUTPUTS, Progress, Row, RunCause, RunFailure, StudyConfig, StudyError, StudyResult, axis_metrics,
};
use crate::decouple::{Decoupler, Realization};
use crate::experiment::{join, step_response};
use crate::lti::StateSpace;

pub fn run<R: crate::ElasticDynamics<2>>(
    robot: &R,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), StudyError> {
    let q0 = [0.0, 0.0];
    let ss = StateSpace::of_drive(&robot.mass_matrix(&q0), robot.drive())?;
    let total = OUTPUTS.len() * System::ALL.len();
    let mut done = 0;
    for output in OUTPUTS {
        for system in System::ALL {
            progress("LTI experiments", done, total);
            done += 1;
            let d = designs.get(output, system);
            let real = Realization::new(d.decoupler);
            let sampled = join(&ss, &real, output)?.sample(cfg.period);
            let post = match d.decoupler {
                Decoupler::Svd { post, .. } => Some(post),
                _ => None,
            };
            let t_end = cfg.lti_duration_of(output);
            for moved in 0..2 {
                for (k, &target) in cfg.targets.iter().enumerate() {
                    let (t, y) = step_response(&sampled, d.loops, post, moved, target, 0.0, t_end);
                    if let Some((i, v)) = y
                        .iter()
                        .enumerate()
                        .find(|(_, v)| !(v[0].abs() <= 1e6 && v[1].abs() <= 1e6))
                    {
                        out.failures.push(RunFailure {
                            experiment: Experiment::Lti,
                            output,
                            subject: system.into(),
                            moved_axis: moved + 1,
                            target,
                            cause: RunCause::Diverged { time: t[i], y: *v },
                        });
                        continue;
                    }
                    for axis in 0..2 {
                        let reference = if axis == moved { target } else { 0.0 };
                        out.rows.push(Row {
                            experiment: Experiment::Lti,
                            output,
                            system: system.into(),
                            moved_axis: moved + 1,
                            target,
                            axis: axis + 1,
                            reference,
                            metrics: axis_metrics(&t, &y, axis, reference, target, 0.0),
                        });
                    }
                    if k == 0 {
                        out.push_trace(
                            Experiment::Lti,
                            output,
                            system.into(),
                            moved + 1,
                            target,
                            &t,
                            &y,
                            cfg.trace_points,
                        );
                    }
                }
            }
        }
    }
    progress("LTI experiments", total, total);
    Ok(())
}
