//! Replays every input kept under tests/fuzz-regressions/ through the fuzz targets' code:
//! each must give a result or an error, never a panic.

use clap::Parser;
use std::path::{Path, PathBuf};

fn inputs(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz-regressions")
        .join(target);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no inputs in {}", dir.display());
    v
}

#[test]
fn loader_inputs() {
    for p in inputs("loader") {
        let data = std::fs::read(&p).unwrap();
        let text = String::from_utf8_lossy(&data);
        let (urdf, table) = match text.split_once('\0') {
            Some((u, t)) => (u.to_string(), Some(t.to_string())),
            None => (text.to_string(), None),
        };
        let r = flexjoint_codegen::RobotModel::from_sources(
            Path::new("fuzz.urdf"),
            &urdf,
            table.as_deref().map(|t| (Path::new("fuzz.toml"), t)),
        );
        if let Ok(model) = r
            && model.dof() <= 3
            && let Ok(d) = flexjoint_codegen::dynamics::RigidDynamics::derive(&model)
        {
            let q = vec![0.3; model.dof()];
            let orders: [&[f64]; 1] = [&q];
            let g = d
                .pool
                .eval(&d.gravity_torque, &flexjoint_codegen::dynamics::joint_env(&orders));
            assert!(g.iter().all(|v| v.is_finite()), "{}: g = {g:?}", p.display());
        }
    }
}

#[test]
fn table_inputs() {
    let urdf =
        std::fs::read_to_string(flexjoint_cli::robot::builtin_descriptions_dir().join("scara2/robot.urdf")).unwrap();
    for p in inputs("table") {
        let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).into_owned();
        let r = flexjoint_codegen::RobotModel::from_sources(
            Path::new("robot.urdf"),
            &urdf,
            Some((Path::new("fuzz.toml"), &text)),
        );
        if let Ok(model) = r {
            for t in model.transmissions.iter().flatten() {
                assert!(t.reflected_rotor_inertia().is_finite(), "{}", p.display());
            }
        }
    }
}

#[test]
fn cli_args_inputs() {
    for p in inputs("cli_args") {
        let data = std::fs::read(&p).unwrap();
        let text = String::from_utf8_lossy(&data);
        let args: Vec<&str> = std::iter::once("flexjoint").chain(text.split('\0')).collect();
        let _ = flexjoint_cli::args::Cli::try_parse_from(&args);
        for n in 0..4 {
            let _ = flexjoint_cli::numbers::list("--q", &text, n);
        }
        let _ = flexjoint_codegen::scaffold::Support::parse(&text);
    }
}
