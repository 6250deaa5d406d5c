//! Mimic joints (docs/model.md §1): the dynamics in the driven coordinates, M = Gᵀ M_joints G,
//! against the same robot without its `<mimic>` tags (every joint free) with the constraint
//! applied here, by the test: q_joints = G q + b, q̇_joints = G q̇. The compiled code of the
//! test robot (`tests/robots/mimic_gripper`) is also held to the physical identities of C
//! and to finite differences; Pinocchio is the reference of `cli/tests/mimic.rs`.

use flexjoint_codegen::{Coordinate, RobotModel};
use flexjoint_generated::RigidDynamics;
use flexjoint_runtime::dynamics::Numeric;
use flexjoint_tests::{Rng, flat, rel_err};

flexjoint_macros::robot!("robots/mimic_gripper");

const N: usize = 4;
/// Joints of the unconstrained robot.
const J: usize = 8;

fn dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/mimic_gripper")
}

fn constrained() -> RobotModel {
    RobotModel::load_dir(&dir()).unwrap()
}

/// The same URDF with every `<mimic …/>` removed: 8 free joints, nothing projected.
fn unconstrained() -> RobotModel {
    let text = std::fs::read_to_string(dir().join("robot.urdf")).unwrap();
    let free: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("<mimic"))
        .collect::<Vec<_>>()
        .join("\n");
    assert_eq!(
        text.lines().count() - free.lines().count(),
        4,
        "four <mimic> lines removed"
    );
    RobotModel::from_sources(&dir().join("robot.urdf"), &free, None).unwrap()
}

/// The mimic Jacobian and offsets as the URDF writes them, composed here: (G, b).
fn constraint() -> ([[f64; N]; J], [f64; J]) {
    // Joint order yaw, pitch, wrist_plate, lift, lift_follow, finger, finger_mirror, fingertip;
    // coordinates yaw, pitch, lift, finger.
    let mut g = [[0.0; N]; J];
    let mut b = [0.0; J];
    for (joint, coord) in [(0, 0), (1, 1), (3, 2), (5, 3)] {
        g[joint][coord] = 1.0;
    }
    (g[2][1], b[2]) = (-1.0, 0.25); // wrist_plate = −pitch + 0.25
    (g[4][2], b[4]) = (-0.5, 0.01); // lift_follow = −0.5 lift + 0.01
    (g[6][3], b[6]) = (-1.3, 0.1); // finger_mirror = −1.3 finger + 0.1
    // fingertip = 0.5 finger_mirror + 0.3 = −0.65 finger + 0.35
    (g[7][3], b[7]) = (0.5 * -1.3, 0.5 * 0.1 + 0.3);
    (g, b)
}

fn joints_of(q: &[f64; N], with_offset: bool) -> [f64; J] {
    let (g, b) = constraint();
    std::array::from_fn(|j| (0..N).map(|k| g[j][k] * q[k]).sum::<f64>() + if with_offset { b[j] } else { 0.0 })
}

/// Gᵀ m G and Gᵀ v.
fn project(m: &[[f64; J]; J], v: &[f64; J]) -> ([[f64; N]; N], [f64; N]) {
    let (g, _) = constraint();
    let mm = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            let mut s = 0.0;
            for a in 0..J {
                for b in 0..J {
                    s += g[a][r] * m[a][b] * g[b][c];
                }
            }
            s
        })
    });
    let vv = std::array::from_fn(|r| (0..J).map(|a| g[a][r] * v[a]).sum());
    (mm, vv)
}

#[test]
fn the_loader_composes_the_constraint_as_written() {
    let m = constrained();
    assert_eq!(m.dof(), N);
    assert_eq!(m.joints.len(), J);
    assert_eq!(m.joint_names(), ["yaw", "pitch", "lift", "finger"]);
    let (g, b) = constraint();
    for (j, joint) in m.joints.iter().enumerate() {
        let (k, a, off) = joint.coordinate.affine();
        assert_eq!(g[j][k], a, "{}", joint.name);
        assert!((b[j] - off).abs() < 1e-15, "{}", joint.name);
        assert_eq!((0..N).filter(|&c| g[j][c] != 0.0).count(), 1);
    }
    assert!(matches!(m.joints[7].coordinate, Coordinate::Mimic { master: 3, .. }));
}

#[test]
fn numeric_and_compiled_dynamics_equal_the_constrained_free_robot() {
    let free = Numeric::new(unconstrained());
    let numeric = Numeric::new(constrained());
    let compiled = mimic_gripper::Robot;
    let mut rng = Rng::new(11);
    let mut worst = 0.0f64;
    for _ in 0..30 {
        let q: [f64; N] = rng.array(-2.5, 2.5);
        let qd: [f64; N] = rng.array(-2.0, 2.0);
        let (qj, qdj) = (joints_of(&q, true), joints_of(&qd, false));
        let mf: [[f64; J]; J] = RigidDynamics::<J>::mass_matrix(&free, &qj);
        let nf: [f64; J] = RigidDynamics::<J>::nonlinear_effects(&free, &qj, &qdj);
        let gf: [f64; J] = RigidDynamics::<J>::gravity_torque(&free, &qj);
        let (m_ref, n_ref) = project(&mf, &nf);
        let (_, g_ref) = project(&mf, &gf);
        for (what, a, b) in [
            (
                "M numeric",
                flat(&RigidDynamics::<N>::mass_matrix(&numeric, &q)),
                flat(&m_ref),
            ),
            ("M compiled", flat(&compiled.mass_matrix(&q)), flat(&m_ref)),
            (
                "n numeric",
                RigidDynamics::<N>::nonlinear_effects(&numeric, &q, &qd).to_vec(),
                n_ref.to_vec(),
            ),
            (
                "n compiled",
                compiled.nonlinear_effects(&q, &qd).to_vec(),
                n_ref.to_vec(),
            ),
            (
                "g numeric",
                RigidDynamics::<N>::gravity_torque(&numeric, &q).to_vec(),
                g_ref.to_vec(),
            ),
            ("g compiled", compiled.gravity_torque(&q).to_vec(), g_ref.to_vec()),
            (
                "U compiled",
                vec![compiled.potential_energy(&q)],
                vec![RigidDynamics::<J>::potential_energy(&free, &qj)],
            ),
        ] {
            let e = rel_err(&a, &b);
            assert!(e < 1e-12, "{what}: {e:e}");
            worst = worst.max(e);
        }
    }
    eprintln!("worst relative difference to the constrained free robot: {worst:e}");
}

#[test]
fn the_compiled_coriolis_matrix_and_derivatives_hold_their_identities() {
    let r = mimic_gripper::Robot;
    let mut rng = Rng::new(12);
    let h = 1e-6;
    for _ in 0..20 {
        let q: [f64; N] = rng.array(-2.5, 2.5);
        let qd: [f64; N] = rng.array(-2.0, 2.0);
        let step = |s: f64| -> [f64; N] { std::array::from_fn(|i| q[i] + s * h * qd[i]) };
        // Ṁ against central differences of M along q̇.
        let (mp, mm) = (r.mass_matrix(&step(1.0)), r.mass_matrix(&step(-1.0)));
        let md_fd: Vec<f64> = flat(&mp)
            .iter()
            .zip(flat(&mm))
            .map(|(a, b)| (a - b) / (2.0 * h))
            .collect();
        let md = flat(&r.mass_matrix_dot(&q, &qd));
        assert!(rel_err(&md, &md_fd) < 1e-7, "Mdot: {:e}", rel_err(&md, &md_fd));
        // Ṁ − 2C skew-symmetric, and n = C q̇ + g.
        let c = r.coriolis_matrix(&q, &qd);
        let mdm = r.mass_matrix_dot(&q, &qd);
        let scale = flat(&mdm).iter().fold(1.0f64, |a, x| a.max(x.abs()));
        for i in 0..N {
            for j in 0..N {
                let s = (mdm[i][j] - 2.0 * c[i][j]) + (mdm[j][i] - 2.0 * c[j][i]);
                assert!(s.abs() < 1e-12 * scale, "skew ({i},{j}): {s:e}");
            }
        }
        let g = r.gravity_torque(&q);
        let cqd: Vec<f64> = (0..N)
            .map(|i| (0..N).map(|j| c[i][j] * qd[j]).sum::<f64>() + g[i])
            .collect();
        assert!(rel_err(&cqd, &r.nonlinear_effects(&q, &qd)) < 1e-12);
        // ∂g/∂q by central differences, column by column.
        let kg = r.gravity_stiffness(&q);
        for k in 0..N {
            let at = |s: f64| -> [f64; N] { std::array::from_fn(|i| q[i] + if i == k { s * h } else { 0.0 }) };
            let (gp, gm) = (r.gravity_torque(&at(1.0)), r.gravity_torque(&at(-1.0)));
            let fd: Vec<f64> = (0..N).map(|i| (gp[i] - gm[i]) / (2.0 * h)).collect();
            let col: Vec<f64> = kg.iter().map(|row| row[k]).collect();
            assert!(rel_err(&col, &fd) < 1e-7, "dg/dq column {k}: {:e}", rel_err(&col, &fd));
        }
    }
}

#[test]
fn locking_a_master_locks_its_mimics() {
    // Keep pitch and finger (with their mimics), lock yaw and lift (with lift_follow).
    let m = constrained();
    let mut rng = Rng::new(13);
    let full = Numeric::new(m.clone());
    for _ in 0..5 {
        let q: [f64; N] = rng.array(-2.0, 2.0);
        let pair = m.with_joints_locked(&[1, 3], &q).unwrap();
        assert_eq!(pair.joint_names(), ["pitch", "finger"]);
        assert_eq!(
            pair.joints.len(),
            5,
            "pitch, wrist_plate, finger, finger_mirror, fingertip"
        );
        let reduced = Numeric::new(pair);
        let mf: [[f64; N]; N] = RigidDynamics::<N>::mass_matrix(&full, &q);
        let mr: [[f64; 2]; 2] = RigidDynamics::<2>::mass_matrix(&reduced, &[q[1], q[3]]);
        let want = [mf[1][1], mf[1][3], mf[3][1], mf[3][3]];
        assert!(rel_err(mr.as_flattened(), &want) < 1e-12);
        let gf: [f64; N] = RigidDynamics::<N>::gravity_torque(&full, &q);
        let gr: [f64; 2] = RigidDynamics::<2>::gravity_torque(&reduced, &[q[1], q[3]]);
        assert!(rel_err(&gr, &[gf[1], gf[3]]) < 1e-12);
    }
}
