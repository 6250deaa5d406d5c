//! A standalone generated crate (Cargo.toml, src/lib.rs, src/support/, README.md) from tera
//! templates: by default self-contained, the interface it implements vendored into it.

use crate::GenerateError;
use crate::emit::{self, EmitOptions, one_line};
use crate::generate;
use crate::model::RobotModel;
use std::path::PathBuf;

const CARGO_TOML: &str = include_str!("../templates/Cargo.toml.tera");
const LIB_RS: &str = include_str!("../templates/lib.rs.tera");
const README: &str = include_str!("../templates/README.md.tera");

/// Where the generated crate gets the interface it implements (the traits, the quantity
/// table, the laws: `flexjoint-dynamics`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Support {
    /// Copied into the crate (`src/support/`): the crate builds anywhere with no path back
    /// into a flexjoint checkout; its traits are its own, not flexjoint's.
    Vendored,
    /// A local checkout's `generated/` folder.
    Path(PathBuf),
    /// A registry version requirement, such as `0.1`.
    Version(String),
    /// The body of an inline TOML table, such as `git = "…", branch = "main"`.
    Inline(String),
}

impl Support {
    /// Reads `--support-dependency`: a version requirement or an inline-table body.
    pub fn parse(text: &str) -> Result<Self, GenerateError> {
        let t = text.trim();
        let version_like = !t.is_empty()
            && t.chars()
                .all(|c| c.is_ascii_alphanumeric() || ".^~=<>*, -+".contains(c));
        if t.contains('=') && !t.starts_with(['=', '<', '>', '^', '~']) {
            let probe = format!("dep = {{ {t} }}");
            toml::from_str::<toml::Table>(&probe).map_err(|e| GenerateError::SupportTable {
                text: t.to_string(),
                message: e.message().to_string(),
            })?;
            Ok(Support::Inline(t.to_string()))
        } else if version_like {
            Ok(Support::Version(t.to_string()))
        } else {
            Err(GenerateError::SupportDependency(t.to_string()))
        }
    }

    fn toml_body(&self) -> String {
        match self {
            Support::Vendored => String::new(),
            Support::Path(p) => format!("path = {}", toml_string(&p.display().to_string())),
            Support::Version(v) => format!("version = {}", toml_string(v)),
            Support::Inline(t) => t.clone(),
        }
    }
}

/// A TOML basic string, quoted and escaped.
fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// The package name: `--name`, else `<robot>-dynamics` (underscores as dashes). Cargo's rules
/// plus a Rust library name: an ASCII letter first, then letters, digits, `-` or `_`, at most
/// 64 characters, and the `_` form not a Rust keyword.
pub fn package_name(model: &RobotModel, name: Option<&str>) -> Result<String, GenerateError> {
    let derived;
    let name = match name {
        Some(n) => n,
        None => {
            derived = format!("{}-dynamics", model.name.replace('_', "-").trim_start_matches('-'));
            &derived
        }
    };
    let ok = name.len() <= 64
        && name.starts_with(|c: char| c.is_ascii_alphabetic())
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        && syn::parse_str::<syn::Ident>(&name.replace('-', "_")).is_ok();
    if ok {
        Ok(name.to_string())
    } else {
        Err(GenerateError::PackageName(one_line(name)))
    }
}

/// The interface as `flexjoint-dynamics` has it, vendored into a generated crate.
const SUPPORT: [(&str, &str); 5] = [
    ("src/support/mod.rs", include_str!("../../dynamics/src/lib.rs")),
    (
        "src/support/quantity.rs",
        include_str!("../../dynamics/src/quantity.rs"),
    ),
    ("src/support/elastic.rs", include_str!("../../dynamics/src/elastic.rs")),
    (
        "src/support/decoupler.rs",
        include_str!("../../dynamics/src/decoupler.rs"),
    ),
    ("src/support/stages.rs", include_str!("../../dynamics/src/stages.rs")),
];

/// A vendored file: the crate-level `no_std` left to the crate root, `crate::` paths made
/// relative to the support module, and a header saying where it comes from.
fn vendored(rel: &str, text: &str) -> String {
    let body = text.replace("#![no_std]\n", "");
    let body = if rel.ends_with("mod.rs") {
        body
    } else {
        body.replace("crate::", "super::")
    };
    format!(
        "// Vendored from flexjoint-dynamics {} by `flexjoint generate`: the interface this crate\n// implements. Do not edit; regenerate.\n{body}",
        env!("CARGO_PKG_VERSION")
    )
}

/// Options of a standalone crate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CrateOptions<'a> {
    pub support: Support,
    /// The package name (default `<robot>-dynamics`).
    pub package: Option<&'a str>,
    /// A member of the user's workspace (no `[workspace]` table of its own).
    pub member: bool,
    /// The description folder as the crate's folder sees it (for the regeneration command).
    pub description: String,
    /// Add the C interface (`src/c_api.rs`, `include/<robot>.h`) and build the crate as a
    /// static and a shared library too.
    pub c_api: bool,
}

/// Files of a standalone crate, relative path → contents. Names from the description reach
/// the files only as escaped strings or one-line comment text.
pub fn standalone_crate(model: &RobotModel, o: &CrateOptions<'_>) -> Result<Vec<(PathBuf, String)>, GenerateError> {
    let (support, package) = (&o.support, o.package);
    let crate_name = package_name(model, package)?;
    let vendor = *support == Support::Vendored;
    let opts = EmitOptions {
        support: if vendor {
            quote::quote!(crate::support)
        } else {
            quote::quote!(::flexjoint_generated)
        },
        ..EmitOptions::default()
    };
    let (tokens, stats) = generate::robot_module(model, &opts)?;
    let module = emit::format_file(tokens)?;
    let mut ctx = tera::Context::new();
    ctx.insert("robot", &model.name); // a valid Rust identifier (checked by robot_module)
    ctx.insert("crate_name", &crate_name);
    ctx.insert("crate_name_toml", &toml_string(&crate_name));
    ctx.insert("crate_name_ident", &crate_name.replace('-', "_"));
    ctx.insert(
        "description_toml",
        &toml_string(&format!(
            "Allocation-free dynamics of the robot `{}`, generated by flexjoint",
            model.name
        )),
    );
    ctx.insert("dof", &model.dof());
    // Each name a Markdown code span: nothing in a name can become a link or markup.
    let span = |n: &str| {
        let n = one_line(n);
        if n.contains('`') {
            format!("`` {n} ``")
        } else {
            format!("`{n}`")
        }
    };
    ctx.insert(
        "joints",
        &model
            .joint_names()
            .iter()
            .map(|n| span(n))
            .collect::<Vec<_>>()
            .join(", "),
    );
    // The description as the crate's folder sees it: the same bytes whatever folder the
    // command ran in (what `--check` compares).
    ctx.insert("source", &one_line(&o.description));
    ctx.insert("description", &one_line(&o.description));
    ctx.insert("vendored", &vendor);
    ctx.insert("member", &o.member);
    ctx.insert("support_path", if vendor { "support" } else { "flexjoint_generated" });
    ctx.insert("support_dependency", &support.toml_body());
    ctx.insert("module", &module);
    // Each function with its argument list, from the one quantity table.
    let signatures: Vec<String> = crate::dynamics::QuantityKind::ALL
        .iter()
        .filter(|k| stats.functions.iter().any(|f| f.name == k.name()))
        .map(|k| {
            let args: Vec<&str> = k.arg_names().to_vec();
            format!("`{}({})`: {}", k.name(), args.join(", "), k.doc().trim_end_matches('.'))
        })
        .collect();
    ctx.insert("functions", &signatures);
    ctx.insert("elastic", &model.transmissions.is_some());
    ctx.insert("c_api", &o.c_api);
    ctx.insert("robot_upper", &model.name.to_ascii_uppercase());
    ctx.insert("library", &crate_name.replace('-', "_"));
    let provided: Vec<&str> = stats.functions.iter().map(|f| f.name).collect();
    let render = |name: &'static str, t: &str| {
        tera::Tera::one_off(t, &ctx, false).map_err(|e| GenerateError::Internal {
            what: name,
            message: format!("{e:?}"),
        })
    };
    let cargo_toml = render("Cargo.toml", CARGO_TOML)?;
    toml::from_str::<toml::Table>(&cargo_toml).map_err(|e| GenerateError::Internal {
        what: "the generated Cargo.toml does not parse",
        message: e.message().to_string(),
    })?;
    let mut files = vec![
        (PathBuf::from("Cargo.toml"), cargo_toml),
        (PathBuf::from("src/lib.rs"), render("lib.rs", LIB_RS)?),
        (PathBuf::from("README.md"), render("README.md", README)?),
    ];
    if o.c_api {
        files.push((
            PathBuf::from("src/c_api.rs"),
            crate::c_api::rust_source(model, &provided)?,
        ));
        let header = crate::c_api::header(model, &provided, &crate_name.replace('-', "_"));
        files.push((PathBuf::from(format!("include/{}.h", model.name)), header));
    }
    if vendor {
        files.extend(
            SUPPORT
                .iter()
                .map(|(rel, text)| (PathBuf::from(rel), vendored(rel, text))),
        );
    }
    Ok(files)
}
