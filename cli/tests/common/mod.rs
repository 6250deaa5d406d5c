//! Shared by the CLI tests: run the built `flexjoint` binary.

use std::process::Command;

/// (success, stdout, stderr) of `flexjoint args…`.
#[allow(dead_code)]
pub fn flexjoint(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_flexjoint"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// The same, run in `dir` (exit status kept: a signal or 141 matters to some tests).
#[allow(dead_code)]
pub fn flexjoint_in(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flexjoint"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("runs")
}

/// A copy of a built-in description in `dir/name` (a user's own folder).
#[allow(dead_code)]
pub fn copy_description(builtin: &str, dir: &std::path::Path, name: &str) -> std::path::PathBuf {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../robot-descriptions")
        .join(builtin);
    let dst = dir.join(name);
    std::fs::create_dir_all(&dst).unwrap();
    for f in ["robot.urdf", "transmissions.toml"] {
        std::fs::copy(src.join(f), dst.join(f)).unwrap();
    }
    dst
}

/// Every entry below `dir`, relative, sorted (files and folders).
#[allow(dead_code)]
pub fn tree(dir: &std::path::Path) -> Vec<String> {
    fn walk(base: &std::path::Path, d: &std::path::Path, out: &mut Vec<String>) {
        let Ok(rd) = std::fs::read_dir(d) else { return };
        for e in rd.flatten() {
            let p = e.path();
            out.push(p.strip_prefix(base).unwrap().display().to_string());
            if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
                walk(base, &p, out);
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

/// What `flexjoint generate` writes into its folder (its manifest included), as `tree` lists it.
#[allow(dead_code)]
pub const GENERATED_CRATE: [&str; 11] = [
    ".flexjoint-manifest",
    "Cargo.toml",
    "README.md",
    "src",
    "src/lib.rs",
    "src/support",
    "src/support/decoupler.rs",
    "src/support/elastic.rs",
    "src/support/mod.rs",
    "src/support/quantity.rs",
    "src/support/stages.rs",
];

/// A Python interpreter that imports `module`: `$FLEXJOINT_TEST_PYTHON`, else `python3`.
/// `None` (the test is skipped, saying why) when there is none, unless
/// `$FLEXJOINT_REQUIRE_CLIENTS` is set (CI sets it: there a missing client fails the test).
#[allow(dead_code)]
pub fn python_with(module: &str) -> Option<std::path::PathBuf> {
    let python = std::env::var_os("FLEXJOINT_TEST_PYTHON").map_or_else(|| "python3".into(), std::path::PathBuf::from);
    let found = Command::new(&python)
        .args(["-c", &format!("import {module}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if found {
        return Some(python);
    }
    skip(&format!(
        "{} cannot import {module} (set FLEXJOINT_TEST_PYTHON to a Python that can: .ci/run makes one)",
        python.display()
    ));
    None
}

/// Says why a test that needs a real client skips; fails instead where
/// `$FLEXJOINT_REQUIRE_CLIENTS` is set (CI: there every client is installed).
#[allow(dead_code)]
pub fn skip(why: &str) {
    assert!(std::env::var_os("FLEXJOINT_REQUIRE_CLIENTS").is_none(), "{why}");
    eprintln!("skipped: {why}");
}
