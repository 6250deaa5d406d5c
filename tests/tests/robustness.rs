//! The robustness study: deterministic on any thread count, its nominal sample equal to the
//! study's own run, the ideal decoupler's cross-channel growing with a stiffness error, and
//! diverging runs reported as results.

use flexjoint_cli::robot::builtin_descriptions_dir;
use flexjoint_codegen::RobotModel;
use flexjoint_runtime::pair::JointPair;
use flexjoint_study::loops::{Designs, design_all};
use flexjoint_study::robustness::{self, Outcome, Parameter, RobustRow, RobustnessConfig, RobustnessResult};
use flexjoint_study::{self, Actuators, Experiment, Scheme, StudyConfig, Subject, System, Transfers};
use std::sync::OnceLock;

type R = flexjoint_generated::scara2::Robot;

fn model() -> RobotModel {
    RobotModel::load_dir(&builtin_descriptions_dir().join("scara2")).unwrap()
}

/// scara2 is its own pair.
fn plant() -> JointPair {
    JointPair::new(0, 1, vec![0.0; 2]).unwrap()
}

fn small(samples: usize) -> RobustnessConfig {
    RobustnessConfig {
        samples,
        sweep_points: 0,
        ..RobustnessConfig::default()
    }
}

/// The quick study's designs, made once.
fn designs(cfg: &StudyConfig) -> Designs {
    static QUICK: OnceLock<Designs> = OnceLock::new();
    if *cfg == StudyConfig::quick() {
        QUICK
            .get_or_init(|| design_all(&Transfers::new(&R::default()).unwrap(), cfg).unwrap())
            .clone()
    } else {
        design_all(&Transfers::new(&R::default()).unwrap(), cfg).unwrap()
    }
}

fn run(cfg: &StudyConfig, rcfg: &RobustnessConfig) -> RobustnessResult {
    robustness::run_parallel(&R::default(), &model(), &plant(), &designs(cfg), cfg, rcfg).unwrap()
}

/// A row of the ideal-actuator runs.
fn row(r: &RobustnessResult, sample: usize, e: Experiment, s: Subject, moved: usize, axis: usize) -> &RobustRow {
    r.rows
        .iter()
        .find(|x| {
            x.actuators == Actuators::Ideal
                && x.sample == sample
                && x.experiment == e
                && x.subject == s
                && x.moved_axis == moved
                && x.axis == axis
        })
        .unwrap()
}

#[test]
fn same_seed_same_result_on_one_or_two_threads_and_on_this_one() {
    let cfg = StudyConfig::quick();
    let groups = [
        Parameter::Mass,
        Parameter::Stiffness,
        Parameter::Damping,
        Parameter::Friction,
    ];
    let rcfg = RobustnessConfig {
        samples: 2,
        sweep_points: 2,
        ranges: groups.iter().map(|p| (*p, p.default_range())).collect(),
        noise: 1e-5,
        disturbance: 0.5,
        ..RobustnessConfig::default()
    };
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let one = pool(1).install(|| run(&cfg, &rcfg));
    let two = pool(2).install(|| run(&cfg, &rcfg));
    assert_eq!(one, two);
    let serial = robustness::run(&R::default(), &model(), &plant(), &designs(&cfg), &cfg, &rcfg).unwrap();
    assert_eq!(one, serial);
    // Perturbed samples differ from the nominal one and from each other; every group was drawn.
    let rmse = |s| {
        row(&one, s, Experiment::Lti, System::Ideal.into(), 1, 2)
            .metrics
            .unwrap()
            .rmse
    };
    assert!(rmse(1) != rmse(0) && rmse(2) != rmse(1));
    for p in groups {
        assert!(one.perturbed.iter().any(|x| x.sample == 1 && x.parameter == p), "{p:?}");
    }
    assert!(
        one.perturbed.iter().all(|x| x.sample != 0),
        "sample 0 is the nominal plant"
    );
    // Another seed, other draws.
    let other = run(
        &cfg,
        &RobustnessConfig {
            seed: 2,
            sweep_points: 0,
            ..rcfg.clone()
        },
    );
    assert_ne!(one.perturbed, other.perturbed);
}

#[test]
fn the_nominal_sample_is_the_studys_own_run() {
    // Sample 0 runs on the run-time backend of the nominal model, the study on the compiled
    // code: the same derivation, so the same runs to the bit, in both settings.
    let cfg = StudyConfig::quick();
    let r = run(&cfg, &small(0));
    let s = flexjoint_study::run(&R::default(), &cfg, &mut |_, _, _| {}).unwrap();
    let mut compared = 0;
    for x in &r.rows {
        let y = s
            .find(
                x.actuators,
                x.experiment,
                flexjoint_runtime::lti::Output::Q,
                x.subject,
                x.moved_axis,
                1.0,
                x.axis,
            )
            .unwrap_or_else(|| panic!("{x:?} not in the study"));
        assert_eq!(x.metrics, Some(y.metrics), "{x:?} vs {y:?}");
        compared += 1;
    }
    // Two settings × (six systems × two steps × two axes + four schemes × two axes).
    assert_eq!(compared, 2 * (6 * 2 * 2 + 4 * 2));
}

#[test]
fn a_large_stiffness_error_grows_the_ideal_decouplers_cross_channel() {
    // A linear claim: with ideal actuators (saturation would couple the channels by itself).
    let cfg = StudyConfig {
        actuators: vec![Actuators::Ideal],
        ..StudyConfig::quick()
    };
    let coupling = |range: f64| {
        let r = run(
            &cfg,
            &RobustnessConfig {
                ranges: vec![(Parameter::Stiffness, range)],
                ..small(3)
            },
        );
        // Stationary over moved RMSE of the ideal system, worst over the perturbed samples.
        (1..=3)
            .map(|k| {
                let m = |axis| {
                    row(&r, k, Experiment::Lti, System::Ideal.into(), 1, axis)
                        .metrics
                        .unwrap()
                        .rmse
                };
                m(2) / m(1)
            })
            .fold(0.0f64, f64::max)
    };
    let nominal = {
        let r = run(&cfg, &small(0));
        let m = |axis| {
            row(&r, 0, Experiment::Lti, System::Ideal.into(), 1, axis)
                .metrics
                .unwrap()
                .rmse
        };
        m(2) / m(1)
    };
    let (slight, large) = (coupling(0.01), coupling(0.5));
    assert!(nominal <= 1e-6, "nominal ideal decoupling is exact: {nominal:e}");
    assert!(
        slight > 1e3 * nominal,
        "a 1 % stiffness error already shows: {slight:e} vs {nominal:e}"
    );
    assert!(
        large > 10.0 * slight,
        "and grows with the error: {large:e} vs {slight:e}"
    );
    assert!(large > 1e-3, "a 50 % error gives a visible cross-channel: {large:e}");
}

#[test]
fn diverging_runs_are_reported_and_the_others_go_on() {
    // At 500 Hz the feedback-linearization loop diverges (see the study's own test); the
    // other runs of every sample complete.
    let cfg = StudyConfig {
        period: 2e-3,
        actuators: vec![Actuators::Ideal],
        ..StudyConfig::quick()
    };
    let r = run(&cfg, &small(2));
    let fl = r
        .summary
        .iter()
        .find(|x| x.subject == Subject::Scheme(Scheme::FeedbackLinearization))
        .unwrap();
    assert_eq!((fl.count(Outcome::Diverged), fl.runs), (2, 2));
    for k in 0..3 {
        assert!(
            row(&r, k, Experiment::Nonlinear, Scheme::FeedbackLinearization.into(), 1, 2)
                .metrics
                .is_none()
        );
        assert!(
            row(&r, k, Experiment::Nonlinear, Scheme::LpvSimplified.into(), 1, 2)
                .metrics
                .is_some()
        );
    }
}

#[test]
fn bad_ranges_and_levels_are_refused_naming_them() {
    let cfg = StudyConfig::quick();
    let designs = designs(&cfg);
    for (rcfg, text) in [
        (
            RobustnessConfig {
                ranges: vec![(Parameter::Stiffness, 1.5)],
                ..small(1)
            },
            "the range of stiffness",
        ),
        (
            RobustnessConfig {
                ranges: vec![(Parameter::Mass, 0.1), (Parameter::Mass, 0.2)],
                ..small(1)
            },
            "parameter mass is given twice",
        ),
        (
            RobustnessConfig {
                noise: f64::NAN,
                ..small(1)
            },
            "noise level",
        ),
    ] {
        let e = robustness::run(&R::default(), &model(), &plant(), &designs, &cfg, &rcfg).unwrap_err();
        assert!(e.to_string().contains(text), "{e}");
    }
}
