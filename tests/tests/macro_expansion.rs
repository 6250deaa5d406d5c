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

flexjoint_macros::robot!("../robot-descriptions/scara2", name = "renamed_scara2");
flexjoint_macros::robot!("../robot-descriptions/scara2", rigid, name = "rigid_scara2");

#[test]
fn the_macro_takes_a_name_and_the_rigid_model() {
    let q = [0.3, -0.7];
    assert_eq!(
        renamed_scara2::mass_matrix(&q),
        flexjoint_generated::scara2::mass_matrix(&q)
    );
    assert_eq!(RigidDynamics::<2>::name(&renamed_scara2::Robot), "renamed_scara2");
    assert_eq!(
        rigid_scara2::mass_matrix(&q),
        flexjoint_generated::scara2::mass_matrix(&q)
    );
    // The elastic module has the table; the rigid one has none (and no ElasticDynamics).
    assert_eq!(
        renamed_scara2::DRIVE.stiffness,
        flexjoint_generated::scara2::DRIVE.stiffness
    );
}

/// The expansion (`flexjoint_codegen::inline`, what the macro calls) formatted is the module
/// `flexjoint generate --support-dependency …` writes, byte for byte, plus the lines that
/// track the description's files.
#[test]
fn the_expansion_is_the_generated_crates_module() {
    use flexjoint_codegen::inline::{RobotMacro, expand};
    use flexjoint_codegen::{emit, scaffold};
    let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let m = RobotMacro {
        folder: "../robot-descriptions/rr_vertical".into(),
        rigid: false,
        name: None,
    };
    let expanded = emit::format_file(expand(manifest, &m).unwrap()).unwrap();
    let model = flexjoint_codegen::RobotModel::load_dir(&manifest.join(&m.folder)).unwrap();
    let options = scaffold::CrateOptions {
        c_api: false,
        support: scaffold::Support::Version("0.1".into()),
        package: None,
        member: false,
        description: m.folder.clone(),
    };
    let files = scaffold::standalone_crate(&model, &options).unwrap();
    let lib = &files.iter().find(|(p, _)| p.ends_with("src/lib.rs")).unwrap().1;
    let module_start = lib.find("/// Dynamics of `rr_vertical`").unwrap();
    let module = lib[module_start..].trim_end();
    assert!(
        expanded.starts_with(module),
        "the expansion differs from the generated crate's module"
    );
    // The rest: one `const _: &[u8] = include_bytes!("…");` per file read, nothing else.
    let rest: String = expanded[module.len()..].split_whitespace().collect();
    let urdf = manifest.join(&m.folder).join("robot.urdf");
    let table = manifest.join(&m.folder).join("transmissions.toml");
    let want: String = [urdf, table]
        .iter()
        .map(|p| format!("const_:&[u8]=include_bytes!({:?});", p.display().to_string()))
        .collect::<String>()
        .split_whitespace()
        .collect();
    assert_eq!(
        rest, want,
        "the URDF and the table are tracked, nothing else follows the module"
    );
}

#[test]
fn the_macro_says_what_is_missing() {
    use flexjoint_codegen::inline::{RobotMacro, expand};
    let dir = tempfile::tempdir().unwrap();
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../robot-descriptions/scara2");
    std::fs::create_dir_all(dir.path().join("arm")).unwrap();
    std::fs::copy(src.join("robot.urdf"), dir.path().join("arm/robot.urdf")).unwrap();
    let m = RobotMacro {
        folder: "arm".into(),
        rigid: false,
        name: None,
    };
    // No Cargo.toml: not checked; no table: the elastic form says how to ask for the rigid one.
    let e = expand(dir.path(), &m).unwrap_err().to_string();
    assert!(
        e.contains("transmissions.toml not found") && e.contains("robot!(\"arm\", rigid)"),
        "{e}"
    );
    // A manifest without flexjoint-generated: the dependency to add.
    std::fs::write(
        dir.path().join("Cargo.toml"),
        "[package]\nname = \"x\"\n[dependencies]\nserde = \"1\"\n",
    )
    .unwrap();
    let e = expand(
        dir.path(),
        &RobotMacro {
            rigid: true,
            ..m.clone()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("does not depend on flexjoint-generated") && e.contains("[dependencies]"),
        "{e}"
    );
    std::fs::write(
        dir.path().join("Cargo.toml"),
        "[package]\nname = \"x\"\n[dependencies]\nfg = { package = \"flexjoint-generated\", version = \"0.1\" }\n",
    )
    .unwrap();
    assert!(expand(dir.path(), &RobotMacro { rigid: true, ..m }).is_ok());
}
