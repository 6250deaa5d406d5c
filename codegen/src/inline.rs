//! The expansion of `flexjoint_macros::robot!`, here so that it can be tested and compared
//! with `flexjoint generate` (the macro crate only parses its arguments and calls this).
//!
//! The expansion is decided by the URDF, the table (for the elastic model) and the
//! arguments, and every file it reads is tracked (`include_bytes!`), so it cannot go stale:
//! `robot!("dir")` is the elastic model and needs `dir/transmissions.toml` (its removal is a
//! compile error, not a silent rigid model), `robot!("dir", rigid)` the URDF alone (a table
//! appearing changes nothing).

use crate::emit::EmitOptions;
use crate::generate;
use crate::model::{RobotModel, TABLE_FILE, URDF_FILE};
use proc_macro2::TokenStream;
use quote::quote;
use std::path::Path;

/// The macro's arguments.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RobotMacro {
    /// The description folder, relative to the calling crate's manifest.
    pub folder: String,
    /// The URDF alone (no table read).
    pub rigid: bool,
    /// The module (and robot) name instead of the description's.
    pub name: Option<String>,
}

/// Why the macro cannot expand (its text is the compile error).
#[derive(Debug, thiserror::Error)]
pub enum InlineError {
    #[error(transparent)]
    Model(#[from] Box<crate::ModelError>),
    #[error(transparent)]
    Generate(#[from] crate::GenerateError),
    #[error(
        "robot!: {} not found: the elastic model needs the table; for the rigid model alone write robot!(\"{}\", rigid)",
        table.display(),
        folder.escape_debug()
    )]
    MissingTable { table: std::path::PathBuf, folder: String },
    #[error(
        "robot!: {} does not depend on flexjoint-generated, the traits the generated module implements; add to [dependencies]: flexjoint-generated = {{ version = \"{version}\", default-features = false }}",
        manifest.display()
    )]
    MissingDependency {
        manifest: std::path::PathBuf,
        version: &'static str,
    },
}

/// The module the macro emits for a crate whose manifest folder is `manifest_dir`.
pub fn expand(manifest_dir: &Path, m: &RobotMacro) -> Result<TokenStream, InlineError> {
    check_dependency(manifest_dir)?;
    let dir = manifest_dir.join(&m.folder);
    let urdf = dir.join(URDF_FILE);
    let table = dir.join(TABLE_FILE);
    let mut model = if m.rigid {
        RobotModel::load(&urdf, None).map(|mut model| {
            // Named after its folder, as `RobotModel::load_dir` names it.
            if let Some(name) = dir.file_name().and_then(|n| n.to_str()) {
                model.name = name.to_string();
            }
            model
        })
    } else if std::fs::symlink_metadata(&table).is_ok() {
        RobotModel::load_dir(&dir)
    } else {
        return Err(InlineError::MissingTable {
            table,
            folder: m.folder.clone(),
        });
    }
    .map_err(Box::new)?;
    if let Some(name) = &m.name {
        model.name = name.clone();
    }
    let (module, _) = generate::robot_module(&model, &macro_options())?;
    // Stable proc-macros cannot declare tracked files; include_bytes! makes cargo rebuild on change.
    let mut tracked: Vec<String> = vec![model.urdf_path.display().to_string()];
    if let Some(t) = &model.table_path {
        tracked.push(t.display().to_string());
    }
    Ok(quote! {
        #module
        #(const _: &[u8] = include_bytes!(#tracked);)*
    })
}

/// The emission options of the macro: the support items from `flexjoint-generated`, as
/// `flexjoint generate --support-dependency …` has them (so that crate's module is the
/// macro's expansion, formatted).
pub fn macro_options() -> EmitOptions {
    EmitOptions {
        support: quote!(::flexjoint_generated),
        ..EmitOptions::default()
    }
}

/// The calling crate must depend on `flexjoint-generated` (the traits the module
/// implements): said plainly, instead of an unresolved path deep in the expansion. A
/// manifest that cannot be read is not checked.
fn check_dependency(manifest_dir: &Path) -> Result<(), InlineError> {
    let path = manifest_dir.join("Cargo.toml");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let Ok(table) = toml::from_str::<toml::Table>(&text) else {
        return Ok(());
    };
    let names = |deps: Option<&toml::Value>| -> bool {
        deps.and_then(|d| d.as_table()).is_some_and(|d| {
            d.iter().any(|(k, v)| {
                k == "flexjoint-generated" || v.get("package").and_then(|p| p.as_str()) == Some("flexjoint-generated")
            })
        })
    };
    let sections = ["dependencies", "dev-dependencies", "build-dependencies"];
    let direct = sections.iter().any(|s| names(table.get(*s)));
    let by_target = table
        .get("target")
        .and_then(|t| t.as_table())
        .is_some_and(|targets| targets.values().any(|t| sections.iter().any(|s| names(t.get(*s)))));
    if direct || by_target {
        Ok(())
    } else {
        Err(InlineError::MissingDependency {
            manifest: path,
            version: env!("CARGO_PKG_VERSION"),
        })
    }
}
