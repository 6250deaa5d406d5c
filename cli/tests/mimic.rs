//! Mimic joints from the command line: `check` says which joints are driven and how the others
//! follow, and every fixed-base URDF of example-robot-data loads and matches Pinocchio 4.1
//! (`scripts/compare_urdfs_pinocchio.py`: M, g and n by the numeric backend on every file, C
//! too by the run-time backend on those of up to 12 joints, to 1e-10; files with `<mimic>`
//! against Pinocchio's `mimic=True` model and against its full model with the constraint
//! applied by the script). Needs a Python with `pin` and `example-robot-data` (PyPI).

mod common;
use common::{flexjoint, python_with};
use std::path::Path;

fn gripper() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/robots/mimic_gripper")
        .display()
        .to_string()
}

#[test]
fn check_lists_the_driven_joints_and_how_the_others_follow() {
    let (ok, out, err) = flexjoint(&["check", "--robot", &gripper()]);
    assert!(ok, "{err}");
    assert!(
        out.contains("| joint_count | 4 | 1 |") && out.contains("| mimic_joint_count | 4 | 1 |"),
        "{out}"
    );
    assert!(out.contains("| 3 | lift | prismatic | driven | wrist_plate |"), "{out}");
    assert!(
        out.contains("|  | fingertip | revolute | -0.65 · finger + 0.35 | finger_mirror |"),
        "{out}"
    );
    let (ok, out, _) = flexjoint(&["check", "--robot", &gripper(), "--format", "json"]);
    assert!(ok);
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let numbers: Vec<_> = doc["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["number"].clone())
        .collect();
    assert_eq!(
        numbers,
        serde_json::json!([1, 2, null, 3, null, 4, null, null])
            .as_array()
            .unwrap()
            .clone()
    );
    // --q takes the driven joints only.
    let (ok, _, err) = flexjoint(&["eval", "--robot", &gripper(), "--q", "0,0,0,0,0,0,0,0"]);
    assert!(!ok && err.contains("--q"), "{err}");
}

#[test]
fn every_fixed_base_example_robot_data_urdf_matches_pinocchio() {
    // example-robot-data (PyPI) installs its files beside pinocchio, not an importable module.
    let Some(python) = python_with("pinocchio") else { return };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/compare_urdfs_pinocchio.py");
    let urdf = format!("{}/robot.urdf", gripper());
    let out = std::process::Command::new(python)
        .args([
            script.to_str().unwrap(),
            env!("CARGO_BIN_EXE_flexjoint"),
            "2",
            "all",
            &urdf,
        ])
        .output()
        .expect("python runs");
    let report = String::from_utf8_lossy(&out.stdout);
    eprintln!("{report}");
    assert!(
        out.status.success(),
        "{report}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The summary line counts every eligible file; the mimic ones and the test robot are among them.
    assert!(
        report.contains("panda_description/urdf/panda.urdf | 8 | 1 |"),
        "{report}"
    );
    assert!(report.contains("mimic_gripper/robot.urdf | 4 | 4 |"), "{report}");
    let summary = report.lines().last().unwrap_or("");
    let (ok, eligible) = summary
        .split_once(" of ")
        .and_then(|(a, b)| {
            Some((
                a.parse::<usize>().ok()?,
                b.split_whitespace().next()?.parse::<usize>().ok()?,
            ))
        })
        .unwrap_or((0, 1));
    assert!(ok == eligible && eligible >= 60, "{summary}");
}
