//! `flexjoint check`: summaries of good robots, clear non-zero exits for bad ones.

mod common;
use common::flexjoint;

#[test]
fn check_builtin_robot_prints_summary() {
    let (ok, out, err) = flexjoint(&["check", "--robot", "scara2"]);
    assert!(ok, "{err}");
    assert!(out.starts_with("inputs: robot scara2\n"), "{out}");
    assert!(out.contains("| joint_count | 2 | 1 |"), "{out}");
    assert!(out.contains("| 2 | joint2 | revolute | driven | joint1 |"), "{out}");
    assert!(out.contains("link2, payload"), "{out}");
}

#[test]
fn check_bare_urdf_is_a_rigid_model() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.urdf");
    std::fs::write(&p, r#"<robot name="r"><link name="b"/><joint name="j" type="continuous"><parent link="b"/><child link="c"/></joint><link name="c"/></robot>"#).unwrap();
    let (ok, out, err) = flexjoint(&["check", "--urdf", p.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(
        out.contains("| joint_count | 1 | 1 |") && !out.contains("transmissions"),
        "{out}"
    );
}

#[test]
fn bad_input_exits_non_zero_with_the_message() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.urdf");
    std::fs::write(&p, r#"<robot name="r"><link name="b"/><joint name="j" type="floating"><parent link="b"/><child link="c"/></joint><link name="c"/></robot>"#).unwrap();
    let (ok, _, err) = flexjoint(&["check", "--urdf", p.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("joint 'j': unsupported joint type `floating`"), "{err}");

    let (ok, _, err) = flexjoint(&["check", "--robot", "no_such_robot"]);
    assert!(!ok);
    assert!(err.contains("robot 'no_such_robot' is neither a folder nor a built-in robot (built-in: panda, rr_vertical, scara2, scara4, ur5)"), "{err}");
}
