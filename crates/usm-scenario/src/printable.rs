//! Text from the user's files and arguments, made safe to print on a terminal: a scenario's
//! `name = "pa\u001b[31mRED\u0007per\r\nfake: line"` must not colour the terminal, ring its
//! bell or forge a line of output.

use std::borrow::Cow;

/// `text` with every control character (C0, DEL, C1: `char::is_control`) written as its Rust
/// escape (`\n`, `\r`, `\t`, `\u{1b}`, `\u{7}`): for a value quoted inside a line of output,
/// such as a scenario's name. Text without one is returned as it is.
pub fn printable(text: &str) -> Cow<'_, str> {
    escaped(text, |_| true)
}

/// `text` with every control character but the line feed and the tab escaped as
/// [`printable`] escapes it: for whole lines of output, whose own line breaks stay.
pub fn printable_lines(text: &str) -> Cow<'_, str> {
    escaped(text, |c| c != '\n' && c != '\t')
}

fn escaped(text: &str, escape: impl Fn(char) -> bool) -> Cow<'_, str> {
    let needs = |c: char| c.is_control() && escape(c);
    if !text.chars().any(needs) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if needs(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_and_the_rest_kept() {
        let name = "pa\u{1b}[31mRED\u{7}per\r\nfake: line\u{9b}é";
        assert_eq!(
            printable(name),
            "pa\\u{1b}[31mRED\\u{7}per\\r\\nfake: line\\u{9b}é"
        );
        assert_eq!(printable_lines("a\u{1b}b\nc\td\r"), "a\\u{1b}b\nc\td\\r");
        assert!(matches!(printable("plain é"), Cow::Borrowed(_)));
    }
}
