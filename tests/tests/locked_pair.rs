//! A joint pair with the other joints locked, as its own 2-joint model
//! (`RobotModel::with_joints_locked`, what `--pair` runs on robots beyond the run-time
//! backend): its M, inverse dynamics and table against the full robot's numeric CRBA and
//! RNEA with the other joints held at q (velocities and accelerations zero).

use flexjoint_codegen::RobotModel;
use flexjoint_runtime::crba::{CrbaData, crba};
use flexjoint_runtime::rnea::{RneaData, rnea};

fn builtin(name: &str) -> RobotModel {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../robot-descriptions")
        .join(name);
    RobotModel::load_dir(&dir).unwrap()
}

#[test]
fn the_locked_model_has_the_full_robots_pair_dynamics() {
    let mut rng = flexjoint_runtime::sample::XorShift::new(0x9E37_79B9_7F4A_7C15, -2.0, 2.0);
    let mut checked = 0;
    for name in ["ur5", "panda", "scara4", "rr_vertical"] {
        let full = builtin(name);
        let n = full.dof();
        let mut fd = (CrbaData::new(&full), RneaData::new(&full));
        for i in 0..n {
            for j in i + 1..n {
                let q: Vec<f64> = (0..n).map(|_| rng.next_value()).collect();
                let pair = full.with_joints_locked(&[i, j], &q).unwrap();
                assert_eq!(pair.dof(), 2);
                assert_eq!(
                    pair.joint_names(),
                    [full.joints[i].name.as_str(), full.joints[j].name.as_str()]
                );
                let mut pd = (CrbaData::new(&pair), RneaData::new(&pair));
                let qp = [q[i], q[j]];
                let m_full = crba(&full, &mut fd.0, &q).clone();
                let m_pair = crba(&pair, &mut pd.0, &qp).clone();
                let scale = m_full.amax().max(1e-9);
                for (a, b) in [(0, i), (1, j)] {
                    for (c, d) in [(0, i), (1, j)] {
                        let (x, y) = (m_pair[(a, c)], m_full[(b, d)]);
                        assert!(
                            (x - y).abs() <= 1e-12 * scale,
                            "{name} ({i},{j}) M[{a}][{c}]: {x} vs {y}"
                        );
                    }
                }
                // τ = M q̈ + C q̇ + g with only the pair moving.
                let (qd, qdd) = (
                    [rng.next_value(), rng.next_value()],
                    [rng.next_value(), rng.next_value()],
                );
                let spread = |v: [f64; 2]| {
                    let mut w = vec![0.0; n];
                    (w[i], w[j]) = (v[0], v[1]);
                    w
                };
                let t_full = rnea(&full, &mut fd.1, &q, &spread(qd), &spread(qdd)).to_vec();
                let t_pair = rnea(&pair, &mut pd.1, &qp, &qd, &qdd).to_vec();
                let scale = t_full.iter().fold(1e-9_f64, |m, v| m.max(v.abs()));
                for (a, b) in [(0, i), (1, j)] {
                    assert!(
                        (t_pair[a] - t_full[b]).abs() <= 1e-12 * scale,
                        "{name} ({i},{j}) tau[{a}]: {} vs {}",
                        t_pair[a],
                        t_full[b]
                    );
                }
                let (tp, tf) = (
                    pair.transmissions.as_ref().unwrap(),
                    full.transmissions.as_ref().unwrap(),
                );
                assert_eq!(tp, &vec![tf[i], tf[j]]);
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 15 + 21 + 6 + 1);
    // What cannot be a selection is refused.
    let ur5 = builtin("ur5");
    assert!(ur5.with_joints_locked(&[2, 1], &[0.0; 6]).is_none());
    assert!(ur5.with_joints_locked(&[0, 6], &[0.0; 6]).is_none());
    assert!(ur5.with_joints_locked(&[0, 1], &[0.0; 5]).is_none());
    assert!(ur5.with_joints_locked(&[0, 1], &[f64::NAN; 6]).is_none());
}
