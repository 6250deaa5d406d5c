//! `robot!("dir")`: flexjoint's generated dynamics inside your own crate.
//!
//! ```ignore
//! flexjoint_macros::robot!("robot-descriptions/my_arm");
//! let m = my_arm::mass_matrix(&[0.0; 2]);
//! ```
//! The path is relative to the calling crate's `CARGO_MANIFEST_DIR`; the crate must also
//! depend on `flexjoint-generated` (the traits). The module is rebuilt when the URDF or the
//! table changes (they are tracked through `include_bytes!`).

use flexjoint_codegen::emit::EmitOptions;
use flexjoint_codegen::{RobotModel, generate};
use proc_macro::TokenStream;
use quote::quote;
use std::path::PathBuf;

/// Expands to `pub mod <folder name> { … }` with the robot's generated dynamics.
#[proc_macro]
pub fn robot(input: TokenStream) -> TokenStream {
    let lit = syn::parse_macro_input!(input as syn::LitStr);
    match expand(&lit.value()) {
        Ok(t) => t.into(),
        Err(e) => syn::Error::new(lit.span(), e).to_compile_error().into(),
    }
}

fn expand(rel: &str) -> Result<proc_macro2::TokenStream, String> {
    let base = std::env::var_os("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .unwrap_or_default();
    let dir = base.join(rel);
    let model = RobotModel::load_dir(&dir).map_err(|e| e.to_string())?;
    let opts = EmitOptions {
        support: quote!(::flexjoint_generated),
        ..EmitOptions::default()
    };
    let (module, _) = generate::robot_module(&model, &opts).map_err(|e| e.to_string())?;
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
