//! Terminal output that never panics and never lets a name rewrite the terminal.
//!
//! `println!`/`eprintln!` panic when the reader of the pipe has gone (`crepuscular scenes |
//! true`, `render 2>&1 | head -1`). Here stdout lines report a closed pipe as [`ReaderGone`],
//! which `main` turns into a quiet exit 0 (as `ls | head` ends); stderr messages are
//! diagnostics beside the real outputs (files), so a failure to write them is ignored and the
//! work goes on. Control characters (ANSI escapes, carriage returns) and bidirectional
//! overrides in anything shown are escaped, so a scene name or path cannot forge output.
//!
//! No paper: command-line plumbing.

use std::fmt;
use std::io::{self, Write};
use std::path::Path;

/// The reader of stdout closed the pipe: stop quietly, exit 0.
#[derive(Debug)]
pub struct ReaderGone;

impl fmt::Display for ReaderGone {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("stdout was closed by its reader")
    }
}

impl std::error::Error for ReaderGone {}

/// Input that cannot be used, found only once the adapter or window system is known (a
/// viewer window larger than the adapter's textures): exit status 2, as for a usage error.
#[derive(Debug)]
pub struct BadInput(pub String);

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Writes one line to stdout; a closed pipe is [`ReaderGone`], any other failure an error.
pub fn out_line(args: fmt::Arguments<'_>) -> anyhow::Result<()> {
    let mut stdout = io::stdout().lock();
    match stdout.write_fmt(args).and_then(|()| stdout.write_all(b"\n")).and_then(|()| stdout.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Err(ReaderGone.into()),
        Err(e) => Err(anyhow::Error::new(e).context("writing to stdout")),
    }
}

/// Writes one message line to stderr, control characters escaped (newlines kept); errors,
/// a closed pipe included, are ignored.
pub fn note_line(args: fmt::Arguments<'_>) {
    let line = escape_keeping_newlines(&args.to_string());
    let mut stderr = io::stderr().lock();
    let _ = stderr.write_all(line.as_bytes()).and_then(|()| stderr.write_all(b"\n"));
}

/// `println!` that reports a closed pipe instead of panicking (evaluates to `anyhow::Result<()>`).
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => { $crate::console::out_line(format_args!($($t)*)) };
}

/// `eprintln!` that never panics and escapes control characters.
#[macro_export]
macro_rules! note {
    ($($t:tt)*) => { $crate::console::note_line(format_args!($($t)*)) };
}

/// Whether `c` could change what the terminal shows beyond one printable character.
fn is_unsafe(c: char) -> bool {
    c.is_control() || matches!(c, '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

fn escape_with(s: &str, keep: impl Fn(char) -> bool) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if is_unsafe(c) && !keep(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// `s` with control characters and bidirectional overrides escaped (`\u{1b}`, `\n`, …).
pub fn shown(s: &str) -> String {
    escape_with(s, |_| false)
}

/// A path for a message, escaped like [`shown`].
pub fn shown_path(p: &Path) -> String {
    shown(&p.to_string_lossy())
}

/// Escapes like [`shown`] but keeps line breaks and tabs (for whole messages).
pub fn escape_keeping_newlines(s: &str) -> String {
    escape_with(s, |c| c == '\n' || c == '\t')
}

/// The error and its causes, `: `-separated, each cause left out when the message so far
/// already says it (the library's output errors show their I/O error, which is also their
/// source: the OS error would otherwise appear twice).
pub fn error_message(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.is_empty() {
            text = part;
        } else if !text.contains(&part) {
            text.push_str(": ");
            text.push_str(&part);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_terminal_controls() {
        assert_eq!(shown("a\u{1b}[2Jb"), "a\\u{1b}[2Jb");
        assert_eq!(shown("x\ry\n"), "x\\ry\\n");
        assert_eq!(shown("evil\u{202e}txt"), "evil\\u{202e}txt");
        assert_eq!(shown("drägon"), "drägon");
        assert_eq!(escape_keeping_newlines("a\n\u{7}b"), "a\n\\u{7}b");
    }
}
