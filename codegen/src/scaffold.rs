//! A standalone generated crate (Cargo.toml, src/lib.rs, README.md) from tera templates.

use crate::emit::{self, EmitOptions};
use crate::generate;
use crate::model::RobotModel;
use std::path::{Path, PathBuf};

const CARGO_TOML: &str = include_str!("../templates/Cargo.toml.tera");
const LIB_RS: &str = include_str!("../templates/lib.rs.tera");
const README: &str = include_str!("../templates/README.md.tera");

/// Files of a standalone crate, relative path → contents.
pub fn standalone_crate(model: &RobotModel, support_dependency: &str) -> Result<Vec<(PathBuf, String)>, String> {
    let opts = EmitOptions {
        support: quote::quote!(::flexjoint_generated),
        ..EmitOptions::default()
    };
    let (tokens, stats) = generate::robot_module(model, &opts)?;
    let module = emit::format_file(tokens);
    let crate_name = format!("{}-dynamics", model.name.replace('_', "-"));
    let mut ctx = tera::Context::new();
    ctx.insert("robot", &model.name);
    ctx.insert("crate_name", &crate_name);
    ctx.insert("crate_name_ident", &crate_name.replace('-', "_"));
    ctx.insert("dof", &model.dof());
    ctx.insert("joints", &model.joint_names().join(", "));
    ctx.insert(
        "source",
        &model.urdf_path.parent().unwrap_or(Path::new(".")).display().to_string(),
    );
    ctx.insert("support_dependency", support_dependency);
    ctx.insert("module", &module);
    let names: Vec<&str> = stats.functions.iter().map(|f| f.0.as_str()).collect();
    ctx.insert("functions", &names);
    let render =
        |name: &str, t: &str| tera::Tera::one_off(t, &ctx, false).map_err(|e| format!("template {name}: {e:?}"));
    Ok(vec![
        (PathBuf::from("Cargo.toml"), render("Cargo.toml", CARGO_TOML)?),
        (PathBuf::from("src/lib.rs"), render("lib.rs", LIB_RS)?),
        (PathBuf::from("README.md"), render("README.md", README)?),
    ])
}
