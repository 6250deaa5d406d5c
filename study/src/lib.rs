//! flexjoint-study: the decoupling study of the thesis's chapter 5, end to end on a 2-axis
//! robot (or a joint pair of a larger one): decentralized loops tuned on each system's own
//! diagonal, the LTI, LPV and nonlinear experiments in every actuator setting, the robustness
//! study, and what they mean (findings, verdicts, the thesis's tables side by side) as typed
//! data that the command line renders. The model and equations are in docs/study.md.

pub mod axes;
pub mod config;
pub mod error;
pub mod findings;
pub mod frequency;
pub mod loops;
pub mod lti;
pub mod records;
pub mod robustness;
pub mod sampled;
pub mod session;
pub mod stats;
pub mod systems;
pub mod thesis;
pub mod tracking;
pub mod verdict;

pub use config::{Actuators, LoopSetting, MAX_PERIOD, MAX_RUN_PERIODS, MIN_PERIOD, Specs, StudyConfig};
pub use error::{RunCause, RunFailure, StudyError};
pub use findings::num;
use flexjoint_runtime::lti::Output;
pub use records::{
    Actuation, Experiment, GRAVITY_PROBE, Key, Row, Scheduling, StudyResult, Trace, actuation, along_path,
    axis_metrics, decimate, find_row,
};
pub use systems::{Scheme, Subject, System, Transfers};
pub use verdict::Verdict;

pub const OUTPUTS: [Output; 4] = [Output::Q, Output::Theta, Output::Qd, Output::Thetad];

fn output_index(out: Output) -> usize {
    match out {
        Output::Q => 0,
        Output::Theta => 1,
        Output::Qd => 2,
        Output::Thetad => 3,
    }
}

/// The name in `metrics.csv`.
pub fn output_name(out: Output) -> &'static str {
    match out {
        Output::Q => "q",
        Output::Theta => "theta",
        Output::Qd => "qd",
        Output::Thetad => "thetad",
    }
}

/// Progress of a long study: (stage, done, total).
pub type Progress<'a> = &'a mut dyn FnMut(&str, usize, usize);

/// Runs the whole study on a 2-axis robot (compiled, run-time, or a joint pair of a larger
/// one): its dynamics and its closed-form transfer matrices are all it needs. The designs are
/// made once (they are linear); every experiment then runs in each of `cfg.actuators`.
pub fn run<R: flexjoint_runtime::ElasticDynamics<2>>(
    robot: &R,
    cfg: &StudyConfig,
    progress: Progress<'_>,
) -> Result<StudyResult, StudyError> {
    cfg.validate()?;
    let transfers = Transfers::new(robot)?;
    let mut out = StudyResult::default();
    let g0 = robot.gravity_torque(&[0.0, 0.0]);
    out.gravity_coupling = std::array::from_fn(|i| {
        let mut q = [0.0; 2];
        q[1 - i] = GRAVITY_PROBE;
        (robot.gravity_torque(&q)[i] - g0[i]).abs()
    });
    progress("tuning the loops", 0, 1);
    let mut designs = loops::design_all(&transfers, cfg)?;
    designs.schedules = loops::schedules(&transfers, cfg)?;
    progress("tuning the loops", 1, 1);
    out.tuning = designs.tuning_rows();
    // The margins each loop keeps in the industrial loop (its delay and current loop).
    let lm = cfg.industrial_loop;
    for row in &mut out.tuning {
        if let Some(d) = designs
            .all()
            .iter()
            .find(|d| d.output == row.output && d.system == row.system)
        {
            let i = row.axis - 1;
            let wc = lm.current_loop.then_some(robot.drive().current_bandwidth[i]);
            let factor = loops::industrial_factor(lm.delay as f64 * cfg.period, wc);
            row.industrial_margins = Some(loops::industrial_margins(d, i, &factor, cfg.period));
        }
    }
    out.frequency = Some(frequency::at_rest(&transfers, &designs)?);
    for &setting in &cfg.actuators {
        lti::run(robot, cfg, setting, &designs, &mut out, progress)?;
        sampled::run_lpv(robot, &transfers, cfg, setting, &designs, &mut out, progress)?;
        sampled::run_nonlinear(robot, &transfers, cfg, setting, &designs, &mut out, progress)?;
        progress(&format!("ramps and sines ({})", setting.name()), 0, 1);
        tracking::run(robot, &transfers, cfg, setting, &designs, &mut out)?;
        progress(&format!("ramps and sines ({})", setting.name()), 1, 1);
    }
    // Configurations along the original system's LPV run (the first setting's), for the LPV
    // Bode figures: six points at equal arc length of the path q(t).
    if let Some(tr) = out
        .traces
        .iter()
        .find(|t| t.experiment == Experiment::Lpv && t.system == Subject::System(System::Original))
    {
        let picks = along_path(&tr.y, 6);
        out.lpv_frequency = Some(frequency::along(&transfers, &picks, cfg.static_omega, cfg.svd_omega)?);
        let kappa = |q: &[f64; 2]| {
            let m = robot.mass_matrix(q);
            m[0][1] / (m[0][0] * m[1][1]).sqrt()
        };
        let k0 = kappa(&[0.0, 0.0]);
        let far =
            tr.y.iter()
                .map(kappa)
                .max_by(|a, b| (a - k0).abs().total_cmp(&(b - k0).abs()));
        out.lpv_coupling = far.map(|k| (k0, k));
    }
    out.designs = Some(designs);
    Ok(out)
}
