//! Standard output and error without panics: a closed pipe ends the command quietly
//! (status 141, as a Unix tool killed by SIGPIPE), a full disk is an error message. User
//! text reaches the terminal escaped: no control or bidirectional-text character is written
//! raw (see `flexjoint_model::text`).

use flexjoint_codegen::text::{escape_line, is_unsafe_for_display};
use std::borrow::Cow;
use std::io::{self, Write};

/// User text for one line of a message: control and bidi characters escaped.
pub fn escape(s: &str) -> String {
    escape_line(s).into_owned()
}

/// Text for the terminal: line ends and tabs kept (they are the layout), every other
/// control or bidi character escaped.
fn terminal(text: &str) -> Cow<'_, str> {
    if !text.chars().any(|c| c != '\n' && c != '\t' && is_unsafe_for_display(c)) {
        return Cow::Borrowed(text);
    }
    Cow::Owned(
        text.split('\n')
            .map(|line| line.split('\t').map(|p| escape_line(p)).collect::<Vec<_>>().join("\t"))
            .collect::<Vec<_>>()
            .join("\n"),
    )
}

/// Writes `text` to stdout and flushes it.
pub fn print(text: &str) -> Result<(), crate::CliError> {
    if capturing() {
        // A library caller (the Python bindings) gets the command's results as data.
        return Ok(());
    }
    let mut out = io::stdout().lock();
    out.write_all(terminal(text).as_bytes())
        .and_then(|()| out.flush())
        .map_err(crate::CliError::from_stdout)
}

/// Where notes go instead of stderr while [`with_notes`] runs (the Python bindings).
type Sink = Box<dyn FnMut(&str) + Send>;
static SINK: std::sync::Mutex<Option<Sink>> = std::sync::Mutex::new(None);

/// A line on stderr (a note, a warning, progress); a closed stderr is ignored.
pub fn note(text: &str) {
    // Taken out while it runs: a note from inside the sink goes to stderr, not into a deadlock.
    let sink = SINK.lock().unwrap_or_else(|p| p.into_inner()).take();
    if let Some(mut sink) = sink {
        sink(text);
        *SINK.lock().unwrap_or_else(|p| p.into_inner()) = Some(sink);
        return;
    }
    let _ = writeln!(io::stderr().lock(), "{}", terminal(text));
}

/// Whether notes go to a sink (then the study reports every stage, as off a terminal).
pub fn capturing() -> bool {
    SINK.lock().unwrap_or_else(|p| p.into_inner()).is_some()
}

/// Runs `f` with every note handed to `sink` instead of printed.
pub fn with_notes<T>(sink: impl FnMut(&str) + Send + 'static, f: impl FnOnce() -> T) -> T {
    /// Puts stderr back however `f` ends (a panic included).
    struct Restore;
    impl Drop for Restore {
        fn drop(&mut self) {
            *SINK.lock().unwrap_or_else(|p| p.into_inner()) = None;
        }
    }
    *SINK.lock().unwrap_or_else(|p| p.into_inner()) = Some(Box::new(sink));
    let _restore = Restore;
    f()
}

/// Runs `f` with the notes kept instead of printed, and returns them (a library caller
/// shows them its own way: Python warnings).
pub fn capture_notes<T>(f: impl FnOnce() -> T) -> (T, Vec<String>) {
    let lines = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let kept = lines.clone();
    let out = with_notes(
        move |t| kept.lock().unwrap_or_else(|p| p.into_inner()).push(t.to_string()),
        f,
    );
    let lines = std::mem::take(&mut *lines.lock().unwrap_or_else(|p| p.into_inner()));
    (out, lines)
}

/// An error on stderr, on one line whatever the names in it hold.
pub fn error(e: &dyn std::fmt::Display) {
    note(&format!("error: {}", escape(&e.to_string())));
}

/// JSON text with the characters serde_json leaves raw inside strings (DEL, C1, bidi
/// controls, line separators) written as `\uXXXX`: the same value, safe on a terminal.
pub fn json_text(v: &serde_json::Value, pretty: bool) -> Result<String, crate::CliError> {
    let text = if pretty {
        serde_json::to_string_pretty(v)?
    } else {
        serde_json::to_string(v)?
    };
    // serde_json escapes every C0 control inside strings, so a raw line end or tab is the
    // layout of --pretty; what else is unsafe can only be inside a string.
    let inside_string = |c: char| !matches!(c, '\n' | '\t' | '\r') && is_unsafe_for_display(c);
    if !text.chars().any(inside_string) {
        return Ok(text);
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if inside_string(c) {
            let mut units = [0u16; 2];
            for u in c.encode_utf16(&mut units) {
                out += &format!("\\u{u:04x}");
            }
        } else {
            out.push(c);
        }
    }
    Ok(out)
}

/// A JSON value on stdout: compact on one line, or indented with `pretty`.
pub fn json(v: &serde_json::Value, pretty: bool) -> Result<(), crate::CliError> {
    print(&format!("{}\n", json_text(v, pretty)?))
}

#[cfg(test)]
mod tests {
    #[test]
    fn json_stays_the_same_value_without_raw_controls() {
        let v = serde_json::json!({"name": "a\u{202e}b\u{7f}\u{1f600}", "n": 1});
        for pretty in [false, true] {
            let text = super::json_text(&v, pretty).unwrap();
            assert!(
                !text
                    .chars()
                    .any(|c| c != '\n' && flexjoint_codegen::text::is_unsafe_for_display(c))
            );
            assert_eq!(serde_json::from_str::<serde_json::Value>(&text).unwrap(), v);
        }
        assert_eq!(super::terminal("a\tb\nc\u{1b}"), "a\tb\nc\\u{1b}");
    }

    #[test]
    fn captured_notes_are_returned_and_stderr_comes_back_after_a_panic() {
        use super::{capture_notes, capturing, note, with_notes};
        let ((), lines) = capture_notes(|| {
            note("one");
            note("two");
            assert!(capturing());
        });
        // (A note another test prints meanwhile would be captured too.)
        let at = |t: &str| lines.iter().position(|l| l == t);
        assert!(at("one").is_some() && at("one") < at("two"), "{lines:?}");
        assert!(!capturing());
        let unwound = std::panic::catch_unwind(|| with_notes(|_| {}, || panic!("inside")));
        assert!(unwound.is_err());
        assert!(!capturing(), "a panic inside leaves no sink behind");
    }
}
