//! Hand-checkable closed forms (issue 3) through the symbolic interpreter.

use flexjoint_model::RobotModel;
use flexjoint_symbolic::dynamics::{RigidDynamics, joint_env};

/// The built-in descriptions of this source tree.
fn descriptions() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../robot-descriptions")
}

fn derive(name: &str) -> RigidDynamics {
    let m = RobotModel::load_dir(&descriptions().join(name)).unwrap();
    RigidDynamics::derive(&m).unwrap()
}

#[test]
fn scara2_mass_matrix_and_gravity_by_hand() {
    let d = derive("scara2");
    for &(q1, q2) in &[(0.0, 0.0), (0.3, -1.2), (-2.0, 2.4), (1.0, 0.5)] {
        let q = [q1, q2];
        let orders: [&[f64]; 1] = [&q];
        let env = joint_env(&orders);
        let m: Vec<f64> = d
            .pool
            .eval(&[d.mass_matrix[0][0], d.mass_matrix[0][1], d.mass_matrix[1][1]], &env);
        let c2 = f64::cos(q2);
        assert!((m[0] - (2.316 + 1.2 * c2)).abs() < 1e-12, "m11 {}", m[0]);
        assert!((m[1] - (0.376 + 0.6 * c2)).abs() < 1e-12, "m12 {}", m[1]);
        assert!((m[2] - 0.376).abs() < 1e-12, "m22 {}", m[2]);
        let g = d.pool.eval(&d.gravity_torque, &env);
        assert_eq!(g, [0.0, 0.0]);
    }
    // The closed form is exact: m22 is a constant node, m11 an affine function of cos q2.
    assert_eq!(
        d.pool.as_const(d.mass_matrix[1][1]).map(|v| (v * 1e12).round() / 1e12),
        Some(0.376)
    );
}

#[test]
fn rr_vertical_gravity_by_hand() {
    let d = derive("rr_vertical");
    for &(q1, q2) in &[(0.0, 0.0), (0.7, -0.4), (-1.5, 2.0)] {
        let q = [q1, q2];
        let orders: [&[f64]; 1] = [&q];
        let g = d.pool.eval(&d.gravity_torque, &joint_env(&orders));
        let g1 = -9.81 * (2.25 * f64::cos(q1) + 0.5 * f64::cos(q1 + q2));
        let g2 = -9.81 * 0.5 * f64::cos(q1 + q2);
        assert!(
            (g[0] - g1).abs() < 1e-12 && (g[1] - g2).abs() < 1e-12,
            "{g:?} vs {g1}, {g2}"
        );
    }
}
