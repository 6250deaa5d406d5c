//! `robot!("dir")`: flexjoint's generated dynamics inside your own crate.
//!
//! ```ignore
//! flexjoint_macros::robot!("robot-descriptions/my_arm");            // elastic: URDF + table
//! flexjoint_macros::robot!("robot-descriptions/my_arm", rigid);     // the URDF alone
//! flexjoint_macros::robot!("robot-descriptions/my_arm", name = "arm");
//! let m = my_arm::mass_matrix(&[0.0; 2]);
//! ```
//! The path is relative to the calling crate's `CARGO_MANIFEST_DIR`; the crate must also
//! depend on `flexjoint-generated` (the traits; a missing dependency is a compile error that
//! says so). Every file the expansion reads is tracked, so it is rebuilt when the URDF or
//! the table changes, and the elastic form fails to compile when the table disappears. The
//! expansion is the module `flexjoint generate --support-dependency …` writes into its
//! src/lib.rs, byte for byte once formatted (`flexjoint_codegen::inline`).

use flexjoint_codegen::inline::{RobotMacro, expand};
use proc_macro::TokenStream;
use std::path::PathBuf;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitStr, Token};

struct Args(RobotMacro, proc_macro2::Span);

impl Parse for Args {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let folder: LitStr = input.parse()?;
        let mut m = RobotMacro {
            folder: folder.value(),
            rigid: false,
            name: None,
        };
        while input.parse::<Token![,]>().is_ok() && !input.is_empty() {
            let key: Ident = input.parse()?;
            match key.to_string().as_str() {
                "rigid" => m.rigid = true,
                "elastic" => m.rigid = false,
                "name" => {
                    input.parse::<Token![=]>()?;
                    m.name = Some(input.parse::<LitStr>()?.value());
                }
                other => {
                    return Err(syn::Error::new(
                        key.span(),
                        format!("robot!: unknown argument `{other}` (expected rigid, elastic or name = \"…\")"),
                    ));
                }
            }
        }
        Ok(Args(m, folder.span()))
    }
}

/// Expands to `pub mod <folder name> { … }` with the robot's generated dynamics.
#[proc_macro]
pub fn robot(input: TokenStream) -> TokenStream {
    let Args(m, span) = syn::parse_macro_input!(input as Args);
    let base = std::env::var_os("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .unwrap_or_default();
    match expand(&base, &m) {
        Ok(t) => t.into(),
        Err(e) => syn::Error::new(span, e.to_string()).to_compile_error().into(),
    }
}
