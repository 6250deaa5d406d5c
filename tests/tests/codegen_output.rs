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
fn snapshot_scara4() {
    insta::assert_snapshot!("scara4", source("scara4"));
}

#[test]
fn snapshot_ur5() {
    insta::assert_snapshot!("ur5", source("ur5"));
}

#[test]
fn snapshot_panda() {
    insta::assert_snapshot!("panda", source("panda"));
}

/// `generate --c-api`'s two files for a robot: the Rust entry points and the C header.
fn c_interface(name: &str) -> String {
    let options = scaffold::CrateOptions {
        support: scaffold::Support::Vendored,
        package: None,
        member: false,
        description: name.into(),
        c_api: true,
    };
    let files = scaffold::standalone_crate(&model(name), &options).unwrap();
    let file = |rel: &str| {
        files
            .iter()
            .find(|(p, _)| p == Path::new(rel))
            .map(|(_, t)| t.clone())
            .unwrap_or_else(|| panic!("no {rel}"))
    };
    format!(
        "// src/c_api.rs\n{}\n/* include/{name}.h */\n{}",
        file("src/c_api.rs"),
        file(&format!("include/{name}.h"))
    )
}

#[test]
fn snapshot_c_interface_scara2() {
    insta::assert_snapshot!("c_api_scara2", c_interface("scara2"));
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
        // Indexing only with constant indices (into the scratch array of split functions,
        // the laws' stages' carry, the matrices a pair's transfer reads its block from):
        // every `[` after a name, `)` or `]` holds digits only.
        for (k, line) in src.lines().enumerate() {
            // Code only: not a comment, nor the text of a string literal.
            let code: String = if line.trim_start().starts_with("//") {
                String::new()
            } else {
                line.split('"').step_by(2).collect::<Vec<_>>().join("\"\"")
            };
            for (pos, _) in code.match_indices('[') {
                let indexes = code[..pos]
                    .chars()
                    .last()
                    .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ')' || c == ']');
                let constant = code[pos + 1..]
                    .split(']')
                    .next()
                    .is_some_and(|i| !i.is_empty() && i.chars().all(|c| c.is_ascii_digit()));
                assert!(
                    !indexes || constant,
                    "{name}:{}: indexing with a non-constant index: {line}",
                    k + 1
                );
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

    let options = scaffold::CrateOptions {
        c_api: false,
        support: scaffold::Support::Vendored,
        package: None,
        member: false,
        description: desc.display().to_string(),
    };
    let files = scaffold::standalone_crate(&m, &options).unwrap();
    let krate = tmp.path().join("my_arm_dynamics");
    let write = |force| -> Result<(), flexjoint_cli::output::OutputError> {
        let mut dir = flexjoint_cli::output::OutputDir::create(&krate, force, &[])?;
        for (rel, text) in &files {
            dir.write(&rel.to_string_lossy(), text.as_bytes())?;
        }
        dir.commit()
    };
    write(false).unwrap();
    // Self-contained: no dependency path, nothing naming this checkout, the interface vendored.
    let checkout = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .canonicalize()
        .unwrap();
    for (rel, text) in &files {
        assert!(
            !text.contains(&checkout.display().to_string()),
            "{}: names the checkout",
            rel.display()
        );
    }
    let manifest = std::fs::read_to_string(krate.join("Cargo.toml")).unwrap();
    assert!(
        !manifest.contains("path =") && !manifest.contains("flexjoint-generated"),
        "{manifest}"
    );
    assert!(krate.join("src/support/mod.rs").is_file());
    // A second write without force must refuse and keep the crate.
    let err = write(false).unwrap_err().to_string();
    assert!(err.contains("is not empty; pass --force"), "{err}");

    // An example that prints M (m12 through the one entry point `evaluate`) and g at a fixed state.
    std::fs::create_dir_all(krate.join("examples")).unwrap();
    std::fs::write(
        krate.join("examples/print.rs"),
        "use my_arm_dynamics::{ElasticDynamics, QuantityKind, RigidDynamics, Robot};\nfn main() { let q = [0.4, -0.9]; let m = my_arm_dynamics::mass_matrix(&q); let mut e = [0.0; 4]; Robot.evaluate(QuantityKind::MassMatrix, &[&q], &mut e).unwrap(); let g = my_arm_dynamics::gravity_torque(&q); let tau = Robot.elastic_law_state(&q, &[0.3, -0.2], &[0.41, -0.88], &[0.1, 0.0], |_, _| [2.0, -1.0]).unwrap().tau; println!(\"{:?} {:?} {:?} {:?} {:?} {:?} {:?}\", m[0][0], e[1], m[1][1], g[0], g[1], tau[0], tau[1]); }\n",
    )
    .unwrap();
    let target = tmp.path().join("target");
    let out = cargo(&krate, &target, &["build", "--offline", "--no-default-features"]);
    assert!(
        out.status.success(),
        "no_std build failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Every public item documented (the crate warns on missing docs): no warning at all.
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("warning"),
        "the generated crate builds with warnings:\n{stderr}"
    );
    // The crate's documentation example (no unwrap) compiles and runs.
    let out = cargo(&krate, &target, &["test", "--offline", "--quiet", "--doc"]);
    assert!(
        out.status.success(),
        "doctest failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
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

/// Copies a folder tree (files only).
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
}

/// The generated crate as a controller team ships it: written to one folder, copied to
/// another that has no path to this checkout, made a member of a fresh workspace beside a
/// binary that calls M(q) and a law (built in release) and a `no_std` library with its own
/// panic handler (built for the host); the binary's numbers are the run-time backend's, bit
/// for bit.
#[test]
fn a_generated_crate_ships_into_another_workspace() {
    let tmp = tempfile::tempdir().unwrap();
    let m = model("rr_vertical");
    let options = scaffold::CrateOptions {
        c_api: false,
        support: scaffold::Support::Vendored,
        package: Some("arm-dynamics"),
        member: true,
        description: "../robot-descriptions/rr_vertical".into(),
    };
    let files = scaffold::standalone_crate(&m, &options).unwrap();
    let first = tmp.path().join("generated-here");
    let mut dir = flexjoint_cli::output::OutputDir::create(&first, false, &[]).unwrap();
    for (rel, text) in &files {
        dir.write(&rel.to_string_lossy(), text.as_bytes()).unwrap();
    }
    dir.commit().unwrap();
    let ws = tmp.path().join("elsewhere").join("controller");
    copy_tree(&first, &ws.join("arm-dynamics"));
    std::fs::remove_dir_all(&first).unwrap();
    let manifest = std::fs::read_to_string(ws.join("arm-dynamics/Cargo.toml")).unwrap();
    assert!(
        !manifest.contains("[workspace]"),
        "--member: no workspace table of its own"
    );
    std::fs::write(
        ws.join("Cargo.toml"),
        "[workspace]\nmembers = [\"arm-dynamics\", \"app\", \"probe\"]\nresolver = \"2\"\n\n[profile.dev]\npanic = \"abort\"\n[profile.release]\npanic = \"abort\"\n",
    )
    .unwrap();
    std::fs::create_dir_all(ws.join("app/src")).unwrap();
    std::fs::write(
        ws.join("app/Cargo.toml"),
        "[package]\nname = \"app\"\nversion = \"0.1.0\"\nedition = \"2021\"\n\n[dependencies]\narm-dynamics = { path = \"../arm-dynamics\" }\n",
    )
    .unwrap();
    std::fs::write(
        ws.join("app/src/main.rs"),
        r#"use arm_dynamics::{ElasticDynamics, RigidDynamics, Robot};
fn main() {
    let q = [0.4, -0.9];
    let m = Robot.mass_matrix(&q);
    let g = Robot.gravity_torque(&q);
    match Robot.ejm_law_state(&q, &[0.3, -0.2], &[0.41, -0.88], &[0.1, 0.0], |_, _| [2.0, -1.0], true) {
        Ok(out) => println!("{:?} {:?} {:?} {:?} {:?} {:?} {:?}", m[0][0], m[0][1], m[1][1], g[0], g[1], out.tau[0], out.tau[1]),
        Err(e) => eprintln!("{e}"),
    }
}
"#,
    )
    .unwrap();
    std::fs::create_dir_all(ws.join("probe/src")).unwrap();
    std::fs::write(
        ws.join("probe/Cargo.toml"),
        "[package]\nname = \"probe\"\nversion = \"0.1.0\"\nedition = \"2021\"\n\n[lib]\ncrate-type = [\"cdylib\"]\n\n[dependencies]\narm-dynamics = { path = \"../arm-dynamics\", default-features = false }\n",
    )
    .unwrap();
    std::fs::write(
        ws.join("probe/src/lib.rs"),
        r#"#![no_std]
use arm_dynamics::{ElasticDynamics, RigidDynamics, Robot};
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
/// M₁₁ and the EJM law's τ₁ at q, without std.
#[no_mangle]
pub extern "C" fn probe(q0: f64, q1: f64) -> f64 {
    let q = [q0, q1];
    let tau = Robot.ejm_law_state(&q, &[0.0; 2], &q, &[0.0; 2], |_, _| [1.0, 1.0], true).map_or(f64::NAN, |o| o.tau[0]);
    Robot.mass_matrix(&q)[0][0] + tau
}
"#,
    )
    .unwrap();
    let target = tmp.path().join("target");
    let out = cargo(&ws, &target, &["build", "--offline", "--release", "-p", "probe"]);
    assert!(
        out.status.success(),
        "no_std build with a panic handler failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = cargo(&ws, &target, &["run", "--offline", "--release", "--quiet", "-p", "app"]);
    assert!(
        out.status.success(),
        "release run failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    use flexjoint_generated::{ElasticDynamics, RigidDynamics};
    let rt = flexjoint_runtime::program::InterpretedElastic::<2>::new(&m).unwrap();
    let q = [0.4, -0.9];
    let (mm, g) = (rt.mass_matrix(&q), rt.gravity_torque(&q));
    let tau = rt
        .ejm_law_state(&q, &[0.3, -0.2], &[0.41, -0.88], &[0.1, 0.0], |_, _| [2.0, -1.0], true)
        .unwrap()
        .tau;
    let want = [mm[0][0], mm[0][1], mm[1][1], g[0], g[1], tau[0], tau[1]];
    assert_eq!(printed.len(), want.len(), "{printed:?}");
    for (a, b) in printed.iter().zip(want) {
        assert_eq!(a.to_bits(), b.to_bits(), "{printed:?} vs the run-time backend {want:?}");
    }
}
