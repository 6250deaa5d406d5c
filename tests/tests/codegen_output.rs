//! The generated source: snapshots, determinism, panic-freedom, and a standalone crate
//! for a robot folder that did not exist at build time, built no_std and run.

use flexjoint_cli::robot::builtin_descriptions_dir;
use flexjoint_codegen::emit::EmitOptions;
use flexjoint_codegen::{RobotModel, generate, scaffold};
use std::path::Path;
use std::process::Command;

fn model(name: &str) -> RobotModel {
    RobotModel::load_dir(&builtin_descriptions_dir().join(name)).unwrap()
}

fn source(name: &str) -> String {
    generate::robots_file(&[model(name)], &EmitOptions::default()).unwrap()
}

#[test]
fn snapshot_scara2() {
    insta::assert_snapshot!("scara2", source("scara2"));
}

#[test]
fn snapshot_rr_vertical() {
    insta::assert_snapshot!("rr_vertical", source("rr_vertical"));
}

#[test]
fn generation_is_deterministic() {
    for name in ["scara2", "scara4", "ur5"] {
        assert_eq!(source(name), source(name), "{name}: two generations differ");
    }
}

#[test]
fn emitted_code_has_no_panicking_constructs() {
    for name in ["scara2", "rr_vertical", "scara4", "ur5"] {
        let src = source(name);
        for bad in [
            ".unwrap(",
            ".expect(",
            "panic!",
            "unreachable!",
            "Vec<",
            "vec!",
            "Box<",
            "String",
        ] {
            assert!(!src.contains(bad), "{name}: generated code contains `{bad}`");
        }
        // The only indexing is into the fixed scratch array of split functions.
        for (k, line) in src.lines().enumerate() {
            if let Some(pos) = line.find('[') {
                let before = &line[..pos];
                let ok =
                    before.ends_with("w") || !before.chars().last().is_some_and(|c| c.is_alphanumeric() || c == '_');
                assert!(ok, "{name}:{}: indexing other than into `w`: {line}", k + 1);
            }
        }
    }
}

fn cargo(dir: &Path, target: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO"))
        .args(args)
        .current_dir(dir)
        .env("CARGO_TARGET_DIR", target)
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs")
}

#[test]
fn a_new_robot_folder_becomes_a_no_std_crate_that_matches_the_reference() {
    let tmp = tempfile::tempdir().unwrap();
    // A robot that is not built in: rr_vertical with a heavier forearm, in its own folder,
    // its joint names holding what rustc rejects raw in comments (bidi controls), control
    // characters and a comment end (they reach the crate as literals and doc comments).
    let desc = tmp.path().join("descriptions").join("my_arm");
    std::fs::create_dir_all(&desc).unwrap();
    let src = builtin_descriptions_dir().join("rr_vertical");
    let hostile = [
        ("shoulder", "shoulder\u{202e}\t*/x"),
        ("elbow", "elbow\u{2066}\n\u{85}"),
    ];
    let mut urdf = std::fs::read_to_string(src.join("robot.urdf"))
        .unwrap()
        .replace(r#"<mass value="2.5"/>"#, r#"<mass value="3.25"/>"#);
    let mut table = std::fs::read_to_string(src.join("transmissions.toml")).unwrap();
    for (plain, name) in hostile {
        let xml: String = name
            .chars()
            .map(|c| {
                if c.is_ascii_graphic() {
                    c.to_string()
                } else {
                    format!("&#x{:x};", c as u32)
                }
            })
            .collect();
        urdf = urdf.replace(&format!("name=\"{plain}\""), &format!("name=\"{xml}\""));
        let key: String = name.chars().map(|c| format!("\\u{:04X}", c as u32)).collect();
        table = table.replace(&format!("[joints.{plain}]"), &format!("[joints.\"{key}\"]"));
    }
    std::fs::write(desc.join("robot.urdf"), urdf).unwrap();
    std::fs::write(desc.join("transmissions.toml"), table).unwrap();
    let m = RobotModel::load_dir(&desc).unwrap();
    assert_eq!(m.name, "my_arm");
    assert_eq!(m.joint_names(), hostile.map(|(_, n)| n));

    let support = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../generated")
        .canonicalize()
        .unwrap();
    let files = scaffold::standalone_crate(&m, &scaffold::Support::Path(support), None).unwrap();
    let krate = tmp.path().join("my_arm_dynamics");
    let write = |force| -> Result<(), flexjoint_cli::output::OutputError> {
        let mut dir = flexjoint_cli::output::OutputDir::create(&krate, force, &[])?;
        for (rel, text) in &files {
            dir.write(&rel.to_string_lossy(), text.as_bytes())?;
        }
        dir.commit()
    };
    write(false).unwrap();
    // A second write without force must refuse and keep the crate.
    let err = write(false).unwrap_err().to_string();
    assert!(err.contains("is not empty; pass --force"), "{err}");

    // An example that prints M and g at a fixed state.
    std::fs::create_dir_all(krate.join("examples")).unwrap();
    std::fs::write(
        krate.join("examples/print.rs"),
        "use my_arm_dynamics::{ElasticDynamics, Robot};\nfn main() { let q = [0.4, -0.9]; let m = my_arm_dynamics::mass_matrix(&q); let g = my_arm_dynamics::gravity_torque(&q); let tau = Robot.elastic_law_state(&q, &[0.3, -0.2], &[0.41, -0.88], &[0.1, 0.0], |_, _| [2.0, -1.0]).unwrap().tau; println!(\"{:?} {:?} {:?} {:?} {:?} {:?} {:?}\", m[0][0], m[0][1], m[1][1], g[0], g[1], tau[0], tau[1]); }\n",
    )
    .unwrap();
    let target = tmp.path().join("target");
    let out = cargo(&krate, &target, &["build", "--offline", "--no-default-features"]);
    assert!(
        out.status.success(),
        "no_std build failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = cargo(&krate, &target, &["run", "--offline", "--quiet", "--example", "print"]);
    assert!(
        out.status.success(),
        "run failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();

    let mut cd = flexjoint_runtime::crba::CrbaData::new(&m);
    let mut rd = flexjoint_runtime::rnea::RneaData::new(&m);
    let q = [0.4, -0.9];
    let mm = flexjoint_runtime::crba::crba(&m, &mut cd, &q).clone();
    let g = flexjoint_runtime::rnea::rnea(&m, &mut rd, &q, &[0.0; 2], &[0.0; 2]).to_vec();
    // The law through the crate's own re-exports, against the run-time backend of the model.
    use flexjoint_generated::ElasticDynamics;
    let rt = flexjoint_runtime::program::InterpretedElastic::<2>::new(&m).unwrap();
    let tau = rt
        .elastic_law_state(&q, &[0.3, -0.2], &[0.41, -0.88], &[0.1, 0.0], |_, _| [2.0, -1.0])
        .unwrap()
        .tau;
    let want = [mm[(0, 0)], mm[(0, 1)], mm[(1, 1)], g[0], g[1], tau[0], tau[1]];
    assert_eq!(printed.len(), want.len());
    for (a, b) in printed.iter().zip(want) {
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{printed:?} vs {want:?}");
    }
    // The heavier forearm shows: this is not rr_vertical's code.
    let builtin = flexjoint_generated::rr_vertical::mass_matrix(&q);
    assert!((builtin[1][1] - printed[2]).abs() > 1e-3);
}
