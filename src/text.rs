//! Text for people: what came from outside (a drone's dump, a file's value, a mission's name) cut to a
//! readable length and stripped of control characters before it reaches a terminal, a log or a recording;
//! numbers rounded to what they mean ([`number`]); and the terminal itself, written to without ever
//! panicking ([`crate::outln!`], [`crate::errln!`]).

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

/// A number for people: four significant digits, plain below 1e6 and above 1e-3, in scientific notation
/// otherwise (never a 300-digit decimal), `inf` and `NaN` as they are.
pub fn number(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs();
    if !(1e-3..1e6).contains(&mag) {
        return format!("{v:.3e}");
    }
    let digits = (3 - mag.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

/// How printing to the terminal went: the first failure of stdout, kept so that the command can end with
/// the right exit code once it is done ([`stdout_failure`]). Printing never panics, as `println!` does when
/// stdout is a closed pipe or a full disk; after a failure, what follows is dropped.
static STDOUT_FAILED: std::sync::Mutex<Option<std::io::ErrorKind>> = std::sync::Mutex::new(None);

/// Writes `args` and a newline to stdout, never panicking (use [`crate::outln!`]).
pub fn stdout_line(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let Ok(mut failed) = STDOUT_FAILED.lock() else {
        return;
    };
    if failed.is_some() {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{}", terminal_safe(&args.to_string())) {
        *failed = Some(e.kind());
    }
}

/// `line` as a terminal may show it: every control character but the line breaks and tabs the program
/// itself writes escaped (a file name's `ESC ]0;...BEL` would set the terminal's title, `ESC [31m` its
/// colour). What came from outside is [`clip`]ped where it is quoted, newlines included; this is the last
/// guard for all the rest.
pub fn terminal_safe(line: &str) -> std::borrow::Cow<'_, str> {
    if !line
        .chars()
        .any(|c| c.is_control() && c != '\n' && c != '\t')
    {
        return std::borrow::Cow::Borrowed(line);
    }
    let mut out = String::with_capacity(line.len() + 8);
    for c in line.chars() {
        if c.is_control() && c != '\n' && c != '\t' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}

/// Writes `args` and a newline to stderr; a stderr that is gone is ignored (use [`crate::errln!`]).
pub fn stderr_line(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{}", terminal_safe(&args.to_string()));
}

/// Flushes stdout and says how printing went: `None` when every line was written, else the kind of the
/// first failure (`BrokenPipe` for a reader that went away, `StorageFull` for a full disk).
pub fn stdout_failure() -> Option<std::io::ErrorKind> {
    use std::io::Write;
    let flushed = std::io::stdout().flush();
    let mut failed = STDOUT_FAILED.lock().ok()?;
    if let (None, Err(e)) = (*failed, flushed) {
        *failed = Some(e.kind());
    }
    *failed
}

/// `println!` that never panics: a line to stdout through [`stdout_line`].
#[macro_export]
macro_rules! outln {
    () => {
        $crate::text::stdout_line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::text::stdout_line(format_args!($($arg)*))
    };
}

/// `eprintln!` that never panics: a line to stderr through [`stderr_line`].
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::text::stderr_line(format_args!($($arg)*))
    };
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

    #[test]
    fn numbers_read_as_numbers() {
        assert_eq!(number(5.76635562100953), "5.766");
        assert_eq!(number(1e308), "1.000e308");
        assert_eq!(number(2.5e-7), "2.500e-7");
        assert_eq!(number(-0.25), "-0.25");
        assert_eq!(number(12.0), "12");
        assert_eq!(number(123456.0), "123456");
        assert_eq!(number(f64::NAN), "NaN");
    }
}
