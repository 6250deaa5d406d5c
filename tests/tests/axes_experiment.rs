//! The n-axis LTI decoupling experiment (issue 26 acceptance): on the whole arm linearized at
//! q₀ (gravity compensated), ideal actuators, one axis stepped while the others hold; with
//! ideal, inverted and simplified n×n decoupling every stationary axis stays within 1e-6 of
//! the moved axis's RMSE, and without a decoupler it does not.

use flexjoint_runtime::decouple::axes::AxesDecoupler;
use flexjoint_runtime::decouple::{Kind, Variant};
use flexjoint_runtime::experiment::{join_axes, step_response};
use flexjoint_runtime::lti::{Output, StateSpace};
use flexjoint_runtime::pid::AxisLoop;
use flexjoint_runtime::program::InterpretedElastic;
use flexjoint_runtime::trajectory::Profiled;
use flexjoint_runtime::tune::{Spec, tune};

fn rmse(y: &[[f64; 6]], axis: usize, r: f64) -> f64 {
    (y.iter().map(|v| (v[axis] - r).powi(2)).sum::<f64>() / y.len() as f64).sqrt()
}

/// Every axis stepped in turn under `d`: the largest stationary-axis RMSE over the moved
/// axis's, and the moved axes' final values.
fn coupling(ss: &StateSpace, d: &AxesDecoupler, loops: [AxisLoop; 6]) -> (f64, Vec<f64>) {
    let sampled = join_axes(ss, d, Output::Q).sample(1e-3);
    let mut worst = 0.0f64;
    let mut finals = Vec::new();
    for moved in 0..6 {
        let mut reference = Profiled::steps([f64::INFINITY; 6], [0.0; 6]);
        reference.at[moved] = 0.0;
        reference.to[moved] = 0.1;
        let run = step_response(&sampled, loops, None, &reference, 4.0, [f64::INFINITY; 6], None);
        let own = rmse(&run.y, moved, 0.1);
        for axis in (0..6).filter(|&a| a != moved) {
            worst = worst.max(rmse(&run.y, axis, 0.0) / own);
        }
        finals.push(run.y.last().unwrap()[moved]);
    }
    (worst, finals)
}

fn check(name: &str, ss: &StateSpace) {
    let spec = Spec {
        overshoot_percent: 5.0,
        settling_time: 1.5,
    };
    // Each axis's PID tuned on the axis alone (the others held): the simplified system's
    // diagonal, and the loops every system runs here.
    let loops: [AxisLoop; 6] = std::array::from_fn(|i| {
        let g = ss.axis_alone_transfer(i).unwrap();
        AxisLoop::Pid(
            tune(&g, spec)
                .unwrap_or_else(|e| panic!("{name} axis {}: {e}", i + 1))
                .gains,
        )
    });
    let (none, _) = coupling(ss, &AxesDecoupler::none(6), loops);
    eprintln!("{name}: no decoupler: stationary/moved RMSE up to {none:e}");
    assert!(none > 1e-3, "{name}: the arm is coupled without a decoupler: {none:e}");
    for kind in [Kind::Ideal, Kind::Inverted, Kind::Simplified(Variant::V1)] {
        let d = AxesDecoupler::design(kind, ss, Output::Q).unwrap_or_else(|e| panic!("{name} {kind:?}: {e}"));
        let (worst, finals) = coupling(ss, &d, loops);
        eprintln!("{name}: {kind:?}: stationary/moved RMSE up to {worst:e}, finals {finals:.4?}");
        assert!(
            worst <= 1e-6,
            "{name} {kind:?}: a stationary axis moved {worst:e} of the moved one"
        );
        assert!(
            finals.iter().all(|f| (f - 0.1).abs() < 2e-3),
            "{name} {kind:?}: the moved axes do not reach the step: {finals:?}"
        );
    }
}

#[test]
fn ideal_inverted_and_simplified_hold_every_stationary_axis_of_a_six_axis_arm() {
    let q0 = [0.3, -0.8, 1.1, 0.2, -0.4, 0.9];
    let ur5 = flexjoint_generated::ur5::Robot;
    check(
        "ur5",
        &StateSpace::of_robot(&ur5, &q0)
            .unwrap()
            .with_gravity_compensation()
            .unwrap(),
    );
    let dir = tempfile::tempdir().unwrap();
    flexjoint_tests::write_six_joint_arm(dir.path());
    let model = flexjoint_codegen::RobotModel::load_dir(dir.path()).unwrap();
    let six = InterpretedElastic::<6>::new(&model).unwrap();
    check(
        "six",
        &StateSpace::of_robot(&six, &q0)
            .unwrap()
            .with_gravity_compensation()
            .unwrap(),
    );
}
