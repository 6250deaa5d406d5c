//! The LTI experiments (thesis sections 5.3–5.4, tables 5.1–5.6 and A.1–A.6): the model
//! linearized at q₀ = 0, a step on one axis with the other held at 0, each system under its
//! own tuned loops; plant and decoupler integrated jointly and discretized exactly.

use super::loops::Designs;
use super::systems::{System, Transfers};
use super::{Experiment, OUTPUTS, Progress, Row, StudyConfig, StudyResult, axis_metrics, output_name};
use crate::decouple::{Decoupler, Realization};
use crate::experiment::{join, step_response};
use crate::lti::StateSpace;

pub fn run<R: crate::ElasticDynamics<2>>(
    robot: &R,
    _transfers: &Transfers,
    cfg: &StudyConfig,
    designs: &Designs,
    out: &mut StudyResult,
    progress: Progress<'_>,
) -> Result<(), String> {
    let q0 = [0.0, 0.0];
    let ss = StateSpace::of_drive(&robot.mass_matrix(&q0), robot.drive())?;
    let total = OUTPUTS.len() * System::ALL.len();
    let mut done = 0;
    for output in OUTPUTS {
        for system in System::ALL {
            progress("LTI experiments", done, total);
            done += 1;
            let d = designs
                .get(output, system)
                .ok_or_else(|| format!("no design for {} on {}", system.title(), output_name(output)))?;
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
                        out.failures.push(format!(
                            "LTI {} with the {} system, step {target} on axis {}: diverged at t = {:.3} s ({:?})",
                            output_name(output),
                            system.title(),
                            moved + 1,
                            t[i],
                            v
                        ));
                        continue;
                    }
                    for axis in 0..2 {
                        let reference = if axis == moved { target } else { 0.0 };
                        out.rows.push(Row {
                            experiment: Experiment::Lti,
                            output,
                            system: system.name(),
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
                            system.name(),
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
