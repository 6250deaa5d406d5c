//! Standard output and error without panics: a closed pipe ends the command quietly
//! (status 141, as a Unix tool killed by SIGPIPE), a full disk is an error message.

use std::io::{self, Write};

/// Writes `text` to stdout and flushes it.
pub fn print(text: &str) -> Result<(), crate::CliError> {
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(crate::CliError::from_stdout)
}

/// A line on stderr (a note, a warning, progress); a closed stderr is ignored.
pub fn note(text: &str) {
    let _ = writeln!(io::stderr().lock(), "{text}");
}

/// A JSON value on stdout: compact on one line, or indented with `pretty`.
pub fn json(v: &serde_json::Value, pretty: bool) -> Result<(), crate::CliError> {
    let text = if pretty {
        serde_json::to_string_pretty(v)?
    } else {
        serde_json::to_string(v)?
    };
    print(&format!("{text}\n"))
}
