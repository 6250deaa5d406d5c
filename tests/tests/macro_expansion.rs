//! `flexjoint_macros::robot!` expands to the same dynamics as the build-time crate.

use flexjoint_generated::RigidDynamics;
use flexjoint_tests::{Rng, flat, rel_err};

flexjoint_macros::robot!("../robot-descriptions/rr_vertical");
flexjoint_macros::robot!("../robot-descriptions/scara4");

#[test]
fn macro_module_matches_build_time_module() {
    let mut rng = Rng::new(5);
    for _ in 0..50 {
        let q: [f64; 2] = rng.array(-3.0, 3.0);
        let qd: [f64; 2] = rng.array(-2.0, 2.0);
        assert_eq!(
            rr_vertical::mass_matrix(&q),
            flexjoint_generated::rr_vertical::mass_matrix(&q)
        );
        assert_eq!(
            rr_vertical::nonlinear_effects(&q, &qd),
            flexjoint_generated::rr_vertical::nonlinear_effects(&q, &qd)
        );
        let q4: [f64; 4] = rng.array(-1.0, 1.0);
        let a = flat(&RigidDynamics::<4>::mass_matrix(&scara4::Robot, &q4));
        let b = flat(&flexjoint_generated::scara4::mass_matrix(&q4));
        assert_eq!(rel_err(&a, &b), 0.0);
    }
    assert_eq!(
        RigidDynamics::<2>::joint_names(&rr_vertical::Robot),
        ["shoulder", "elbow"]
    );
}
