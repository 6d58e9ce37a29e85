//! Text for people: what came from outside (a drone's dump, a file's value, a mission's name) cut to a
//! readable length and stripped of control characters before it reaches a terminal, a log or a recording.

/// The most characters of foreign text a message quotes ([`clip`]).
pub const QUOTE_CHARS: usize = 200;

/// `text` as a message may quote it: control characters (a terminal's escape codes, newlines) written as
/// Rust escapes, and, beyond [`QUOTE_CHARS`] characters, the first ones followed by the whole size.
pub fn clip(text: &str) -> String {
    let total = text.chars().count();
    let mut out = String::new();
    for c in text.chars().take(QUOTE_CHARS) {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    if total > QUOTE_CHARS {
        out.push_str(&format!("... ({total} characters in all)"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_text_is_cut_with_its_size_and_control_characters_are_escaped() {
        assert_eq!(clip("TRUE"), "TRUE");
        let long = "x".repeat(1 << 20);
        let c = clip(&long);
        assert!(c.starts_with(&"x".repeat(QUOTE_CHARS)), "{c}");
        assert!(c.ends_with("... (1048576 characters in all)"), "{c}");
        assert!(c.len() < 250);
        assert_eq!(clip("a\u{1b}[31mb\nc"), "a\\u{1b}[31mb\\nc");
    }
}
