//! User text (robot, link, joint and table names; file paths; values) made safe for the
//! media it reaches outside a string literal: a terminal line, a log, a code comment.

use std::borrow::Cow;

/// Characters that change how a line displays rather than what it says: control characters
/// (C0, DEL, C1), the bidirectional-text controls that rustc rejects in comments and that
/// reorder a terminal line, and the Unicode line and paragraph separators.
pub fn is_unsafe_for_display(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{061c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{2028}' | '\u{2029}'
        )
}

/// `s` on one line with every [`is_unsafe_for_display`] character written as an escape
/// (`\n`, `\t`, `\u{202e}`); unchanged (borrowed) when there is none.
pub fn escape_line(s: &str) -> Cow<'_, str> {
    if !s.chars().any(is_unsafe_for_display) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if is_unsafe_for_display(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::escape_line;

    #[test]
    fn escapes_what_changes_the_display_and_nothing_else() {
        assert_eq!(escape_line("joint_1 é ∂"), "joint_1 é ∂");
        assert_eq!(escape_line("a\nb\tc\x1b[31m"), "a\\nb\\tc\\u{1b}[31m");
        assert_eq!(
            escape_line("x\u{202e}y\u{2066}\u{85}\u{7f}"),
            "x\\u{202e}y\\u{2066}\\u{85}\\u{7f}"
        );
        assert!(!escape_line("\u{2028}\u{200f}").chars().any(|c| c as u32 > 0x7e));
    }
}
