//! Shared by the CLI tests: run the built `flexjoint` binary.

use std::process::Command;

/// (success, stdout, stderr) of `flexjoint args…`.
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
