//! One study session, the study's one entry point: the experiments on a joint pair (or the
//! designs alone), the robustness study, and everything the study concludes from them — the
//! thesis comparison, the findings with their verdicts, the key numbers — as data that the
//! CLI renders and nothing else computes.

use crate::axes::{self, AxesConfig, AxesResult};
use crate::findings::{Finding, Findings, KeyNumber, ThesisFinding};
use crate::robustness::{RobustnessConfig, RobustnessError, RobustnessResult};
use crate::thesis::Comparison;
use crate::{Progress, StudyConfig, StudyError, StudyResult, Transfers, findings, loops, robustness, thesis};
use flexjoint_model::RobotModel;
use flexjoint_runtime::ElasticDynamics;
use flexjoint_runtime::pair::{JointPair, PairError, PairRobot};

/// What a session runs.
#[derive(Debug, Clone, Copy)]
pub struct SessionConfig<'a> {
    pub study: &'a StudyConfig,
    /// The experiments (false: the designs only, what the robustness study needs).
    pub experiments: bool,
    /// The robustness study, when given with samples > 0.
    pub robustness: Option<&'a RobustnessConfig>,
}

/// Why a session stopped.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error(transparent)]
    Pair(#[from] PairError),
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Robustness(#[from] RobustnessError),
    #[error("q₀ has {given} values for {joints} joints")]
    Configuration { given: usize, joints: usize },
}

/// The experiments' results with what the study concludes from them.
#[derive(Debug, Clone)]
pub struct StudyReport {
    pub result: StudyResult,
    /// The thesis's tables beside the measured values.
    pub comparison: Vec<Comparison>,
    /// The thesis's claims, each with its verdict in both actuator settings.
    pub thesis_findings: Vec<ThesisFinding>,
    /// The reproduction checks and the study's own findings.
    pub findings: Findings,
    pub key_numbers: Vec<KeyNumber>,
}

/// Everything a session computed.
#[derive(Debug, Clone)]
pub struct Session {
    /// The experiments and their conclusions (`None` when only the designs were made).
    pub study: Option<StudyReport>,
    pub robustness: Option<RobustnessResult>,
    /// The robustness study's findings (empty without it).
    pub robustness_findings: Vec<Finding>,
}

/// The session on `robot` seen through `pair` (the robustness plants are the pair of
/// `model`), on this thread.
pub fn run<R: ElasticDynamics<N>, const N: usize>(
    robot: &R,
    model: &RobotModel,
    pair: &JointPair,
    cfg: SessionConfig<'_>,
    progress: Progress<'_>,
) -> Result<Session, SessionError> {
    let view = PairRobot::of(robot, pair.clone())?;
    session(&view, cfg, progress, |d, rc| {
        robustness::run(&view, model, pair, d, cfg.study, rc)
    })
}

/// [`run`] with the robustness samples spread over rayon's threads: the same result.
pub fn run_parallel<R: ElasticDynamics<N> + Sync, const N: usize>(
    robot: &R,
    model: &RobotModel,
    pair: &JointPair,
    cfg: SessionConfig<'_>,
    progress: Progress<'_>,
) -> Result<Session, SessionError> {
    let view = PairRobot::of(robot, pair.clone())?;
    session(&view, cfg, progress, |d, rc| {
        robustness::run_parallel(&view, model, pair, d, cfg.study, rc)
    })
}

fn session<R: ElasticDynamics<2>>(
    view: &R,
    cfg: SessionConfig<'_>,
    progress: Progress<'_>,
    robust: impl Fn(&loops::Designs, &RobustnessConfig) -> Result<RobustnessResult, RobustnessError>,
) -> Result<Session, SessionError> {
    let (result, designs) = if cfg.experiments {
        let r = crate::run(view, cfg.study, progress)?;
        let d = r.designs.clone();
        (Some(r), d)
    } else {
        progress("designs", 0, 1);
        (None, Some(loops::design_all(&Transfers::new(view)?, cfg.study)?))
    };
    let robustness = match (cfg.robustness, designs) {
        (Some(rc), Some(d)) if rc.samples > 0 => {
            progress("robustness", 0, 1);
            Some(robust(&d, rc)?)
        }
        _ => None,
    };
    let study = result.map(|result| StudyReport {
        comparison: thesis::comparison(&result),
        thesis_findings: findings::thesis_findings(&result, cfg.study, robustness.as_ref()),
        findings: findings::findings(&result, cfg.study),
        key_numbers: findings::key_numbers(&result, cfg.study),
        result,
    });
    Ok(Session {
        study,
        robustness_findings: robustness
            .as_ref()
            .map(findings::robustness_findings)
            .unwrap_or_default(),
        robustness,
    })
}

/// The nominal designs the robustness samples run with (what each worker of a distributed
/// sweep computes once): the same as [`run`]'s with `experiments: false`.
pub fn robustness_designs<R: ElasticDynamics<N>, const N: usize>(
    robot: &R,
    pair: &JointPair,
    cfg: &StudyConfig,
) -> Result<loops::Designs, SessionError> {
    let view = PairRobot::of(robot, pair.clone())?;
    Ok(loops::design_all(&Transfers::new(&view)?, cfg)?)
}

/// One robustness sample with the nominal `designs` ([`robustness::sample`]).
pub fn robustness_sample<R: ElasticDynamics<N>, const N: usize>(
    robot: &R,
    model: &RobotModel,
    pair: &JointPair,
    designs: &loops::Designs,
    cfg: &StudyConfig,
    rcfg: &RobustnessConfig,
    sample: usize,
) -> Result<(Vec<robustness::RobustRow>, Vec<robustness::Perturbed>), SessionError> {
    let view = PairRobot::of(robot, pair.clone())?;
    Ok(robustness::sample(&view, model, pair, designs, cfg, rcfg, sample)?)
}

/// The n-axis study on every axis of `robot` at `q0` (docs/study.md, "All n axes").
pub fn run_axes<R: ElasticDynamics<N>, const N: usize>(
    robot: &R,
    q0: &[f64],
    cfg: &AxesConfig,
    progress: Progress<'_>,
) -> Result<AxesResult, SessionError> {
    let q0: [f64; N] = q0.try_into().map_err(|_| SessionError::Configuration {
        given: q0.len(),
        joints: N,
    })?;
    Ok(axes::run(robot, &q0, cfg, progress)?)
}
