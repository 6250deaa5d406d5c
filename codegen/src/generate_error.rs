//! Why the generator refused or failed.

use flexjoint_symbolic::dynamics::DeriveError;
use flexjoint_symbolic::transfer::TransferError;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenerateError {
    #[error(transparent)]
    Derive(#[from] DeriveError),
    #[error("robot name '{0}' is not a valid Rust module name (use letters, digits and _)")]
    ModuleName(String),
    #[error("robot '{robot}', joints {i}, {j}: {source}")]
    Transfer {
        robot: String,
        i: usize,
        j: usize,
        source: TransferError,
    },
    #[error("--support-dependency `{text}` is not the body of a TOML inline table: {message}")]
    SupportTable { text: String, message: String },
    #[error("--support-dependency `{0}`: give a version (0.1) or an inline table body (path = \"…\")")]
    SupportDependency(String),
    #[error(
        "package name `{0}` is not valid (an ASCII letter, then letters, digits, - or _, at most 64, not a Rust keyword); choose one with --name"
    )]
    PackageName(String),
    /// The generator's own output is wrong (a bug, not the user's input).
    #[error("internal error: {what}: {message}")]
    Internal { what: &'static str, message: String },
}
