//! Library part of the `flexjoint` command (shared with its fuzz targets and tests).

pub mod args;
pub mod choices;
pub mod console;
pub mod numbers;
pub mod output;
pub mod robot;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Model(Box<flexjoint_codegen::ModelError>),
    #[error(transparent)]
    Output(#[from] output::OutputError),
    #[error(transparent)]
    Derive(#[from] flexjoint_codegen::dynamics::DeriveError),
    #[error("stdout: {0}")]
    Stdout(std::io::Error),
    /// The reader of stdout went away: not an error to report, the command just stops.
    #[error("stdout is closed")]
    BrokenPipe,
    #[error("{at} is not finite (±∞ or NaN): the result overflows f64 arithmetic at {inputs}")]
    NonFinite { at: String, inputs: String },
    #[error("{0}")]
    Message(String),
}

impl From<flexjoint_codegen::ModelError> for CliError {
    fn from(e: flexjoint_codegen::ModelError) -> Self {
        CliError::Model(Box::new(e))
    }
}

impl From<String> for CliError {
    fn from(s: String) -> Self {
        CliError::Message(s)
    }
}

impl CliError {
    pub fn from_stdout(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            CliError::BrokenPipe
        } else {
            CliError::Stdout(e)
        }
    }
}

/// Refuses a JSON result holding a non-finite number. serde_json turns ±∞ and NaN into
/// `null`, so a `null` inside a numeric array is one; a whole quantity that is `null`
/// (not computed by a backend) is not. `inputs` names what was given, for the message.
pub fn reject_non_finite(v: &serde_json::Value, inputs: &str) -> Result<(), CliError> {
    fn walk(v: &serde_json::Value, path: &mut String, inside_array: bool) -> Option<String> {
        match v {
            serde_json::Value::Null if inside_array => Some(path.clone()),
            serde_json::Value::Array(items) => items.iter().enumerate().find_map(|(k, x)| {
                let len = path.len();
                path.push_str(&format!("[{k}]"));
                let found = walk(x, path, true);
                path.truncate(len);
                found
            }),
            serde_json::Value::Object(map) => map.iter().find_map(|(key, x)| {
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(key);
                let found = walk(x, path, inside_array);
                path.truncate(len);
                found
            }),
            _ => None,
        }
    }
    match walk(v, &mut String::new(), false) {
        None => Ok(()),
        Some(at) => Err(CliError::NonFinite {
            at,
            inputs: inputs.to_string(),
        }),
    }
}
