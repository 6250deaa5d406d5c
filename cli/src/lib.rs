//! Library part of the `flexjoint` command (shared with its fuzz targets and tests).

pub mod args;
pub mod choices;
pub mod commands;
pub mod console;
pub mod format;
pub mod numbers;
pub mod output;
pub mod robot;
pub mod zip;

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
    /// A decoupled entry of exactly zero makes a Gershgorin ratio infinite.
    #[error("ω = {omega:e} rad/s: a metric of G·D is not finite (±∞ or NaN); G(jω) is {g:?}")]
    NonFiniteMetric { omega: f64, g: Vec<[f64; 2]> },
    #[error(transparent)]
    Flag(#[from] numbers::FlagError),
    #[error(transparent)]
    Backend(#[from] flexjoint_runtime::program::BackendError),
    #[error(transparent)]
    Study(#[from] flexjoint_study::StudyError),
    #[error(transparent)]
    Robustness(#[from] flexjoint_study::robustness::RobustnessError),
    #[error(transparent)]
    Pair(#[from] flexjoint_runtime::pair::PairError),
    #[error(transparent)]
    Session(#[from] flexjoint_study::session::SessionError),
    #[error(transparent)]
    Poles(#[from] flexjoint_runtime::outer::PoleError),
    #[error(transparent)]
    Law(#[from] flexjoint_generated::LawError),
    #[error(transparent)]
    Lti(#[from] flexjoint_runtime::lti::LtiError),
    #[error(transparent)]
    Grid(#[from] flexjoint_runtime::metrics::GridError),
    #[error("ω = {omega:e} rad/s: {source}")]
    Rga {
        omega: f64,
        source: flexjoint_runtime::metrics::SingularGain,
    },
    #[error("decoupler '{name}': {source}")]
    Decoupler {
        name: String,
        source: flexjoint_runtime::decouple::DesignError,
    },
    #[error(
        "robot '{name}' is neither a folder nor a built-in robot (built-in: {})",
        known.join(", ")
    )]
    UnknownRobot { name: String, known: Vec<String> },
    #[error("robot '{robot}' has no transmission table (transmissions.toml, or --table with --urdf): {needs}")]
    NoTable { robot: String, needs: &'static str },
    #[error("robot '{robot}' has no closed-form transfer matrix for joints ({}, {})", joints[0], joints[1])]
    NoClosedForm { robot: String, joints: [usize; 2] },
    #[error(
        "robot '{robot}' has {joints} joints; the run-time backend handles up to {max} (study, tf and analyze run on any joint pair with --pair; eval has --backend numeric)"
    )]
    TooManyJoints { robot: String, joints: usize, max: usize },
    #[error("robot '{0}' has no compiled code (it is not a built-in robot); use --backend runtime or auto")]
    NotBuiltIn(String),
    #[error(
        "the built-in generated code of '{0}' was made from another version of this description; rebuild, or use --backend runtime"
    )]
    StaleCompiledCode(String),
    #[error(
        "{}: the crate is not what the description produces now ({}); regenerate with --force",
        folder.display(),
        files.iter().map(|f| crate::console::escape(f)).collect::<Vec<_>>().join(", ")
    )]
    GeneratedCrateDiffers {
        folder: std::path::PathBuf,
        files: Vec<String>,
    },
    #[error("{}: {source}", path.display())]
    Write {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Simulation(#[from] flexjoint_runtime::sim::SimError),
    #[error("writing the log: {0}")]
    Log(std::io::Error),
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Generate(#[from] flexjoint_codegen::GenerateError),
    #[error("figure {figure}: {message}")]
    Figure { figure: String, message: String },
    #[error("report.html: {0}")]
    Report(String),
    /// Flags that do not fit together or do not fit the robot, said in words.
    #[error("{0}")]
    Usage(String),
}

impl From<flexjoint_codegen::ModelError> for CliError {
    fn from(e: flexjoint_codegen::ModelError) -> Self {
        CliError::Model(Box::new(e))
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

/// Warns on stderr for each entry of `q` (the flag `flag`) outside its joint's URDF limits:
/// the dynamics hold there, but the robot cannot go.
pub fn warn_outside_limits(model: &flexjoint_codegen::RobotModel, flag: &str, q: &[f64]) {
    for (j, v) in model.driven_joints().zip(q) {
        if let Some((lo, hi)) = j.limits
            && !(lo..=hi).contains(v)
        {
            console::note(&format!(
                "warning: {flag}: joint '{}' = {v} is outside its URDF limits [{lo}, {hi}]",
                j.name
            ));
        }
    }
}
