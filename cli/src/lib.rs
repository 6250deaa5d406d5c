//! Library part of the `flexjoint` command (shared with its fuzz targets).

pub mod args;
pub mod numbers;

/// Built-in generated code must have been generated from this very description.
pub fn check_current(model: &flexjoint_codegen::RobotModel, generated_fingerprint: u64) -> Result<(), String> {
    if generated_fingerprint == flexjoint_codegen::generate::model_fingerprint(model) {
        Ok(())
    } else {
        Err(format!(
            "the built-in generated code of '{}' was made from another version of this description; rebuild, or use --backend symbolic where offered",
            model.name
        ))
    }
}
