//! Command output: every command writes its text into one [`Out`] buffer, and [`finish`]
//! writes it to standard output once, so that a closed pipe or a full disk ends the program
//! with a clean message and exit status instead of a panic.

use std::fmt::{self, Write as _};
use std::io::{self, ErrorKind, Write};
use std::process::ExitCode;

use miette::{IntoDiagnostic, Result};
use serde_json::Value;

use crate::Exit;

/// The text a command prints, written to standard output at the end.
#[derive(Debug, Default)]
pub struct Out {
    text: String,
    /// JSON indented for reading (a terminal) rather than on one line (a file or a pipe).
    pretty: bool,
}

impl Out {
    /// The output of a command run from `main`: JSON is indented where standard output is a
    /// terminal, and written on one line where it goes to a file or a pipe, where a traverse
    /// report is a third of the size (a reader such as `jq` indents it again).
    pub fn for_stdout() -> Out {
        use std::io::IsTerminal;
        Out {
            text: String::new(),
            pretty: io::stdout().is_terminal(),
        }
    }

    /// Appends one formatted line (see [`outln!`]).
    pub fn line(&mut self, args: fmt::Arguments<'_>) {
        // Writing into a `String` cannot fail (only a broken `Display` impl could make it).
        let _ = self.text.write_fmt(args);
        self.text.push('\n');
    }

    /// Appends text as it is, without a newline.
    pub fn raw(&mut self, text: &str) {
        self.text.push_str(text);
    }

    /// Appends a value as JSON (indented on a terminal, see [`Out::for_stdout`]) and a newline.
    pub fn json(&mut self, v: &Value) -> Result<()> {
        let text = if self.pretty {
            serde_json::to_string_pretty(v)
        } else {
            serde_json::to_string(v)
        }
        .into_diagnostic()?;
        self.raw(&text);
        self.text.push('\n');
        Ok(())
    }

    /// Writes the text so far and then `v` as JSON straight to standard output, as it is
    /// serialised, so that a large report (a 10,000-part model's dense `M`) is never held as
    /// text or as a JSON tree. A reader that went away ends the output quietly, as
    /// [`finish`] does.
    pub fn stream_json<T: serde::Serialize>(&mut self, v: &T) -> Result<()> {
        let text = std::mem::take(&mut self.text);
        let mut w = io::BufWriter::with_capacity(1 << 16, io::stdout().lock());
        let written = w
            .write_all(text.as_bytes())
            .map_err(serde_json::Error::io)
            .and_then(|()| {
                if self.pretty {
                    serde_json::to_writer_pretty(&mut w, v)
                } else {
                    serde_json::to_writer(&mut w, v)
                }
            })
            .and_then(|()| {
                w.write_all(b"\n")
                    .and_then(|()| w.flush())
                    .map_err(serde_json::Error::io)
            });
        match written {
            Err(e) if e.io_error_kind() == Some(ErrorKind::BrokenPipe) => Ok(()),
            r => r.into_diagnostic(),
        }
    }

    /// The text so far.
    #[cfg(test)]
    pub fn as_str(&self) -> &str {
        &self.text
    }
}

/// `outln!(out, "format", args...)`: appends a formatted line to an [`Out`].
macro_rules! outln {
    ($out:expr) => {
        $out.line(format_args!(""))
    };
    ($out:expr, $($arg:tt)+) => {
        $out.line(format_args!($($arg)+))
    };
}
pub(crate) use outln;

/// Writes the text to `w` and flushes it.
fn write_to(text: &str, w: &mut impl Write) -> io::Result<()> {
    w.write_all(text.as_bytes())?;
    w.flush()
}

/// Writes the output to `w`. A reader that went away (`ErrorKind::BrokenPipe`, as in
/// `quasistatic ... | head -1`) is not an error: nothing more is said and the command's own
/// exit status stands. Any other write error (a full disk, a closed descriptor) is returned.
fn end(out: &Out, code: Exit, w: &mut impl Write) -> io::Result<Exit> {
    match write_to(&out.text, w) {
        Err(e) if e.kind() == ErrorKind::BrokenPipe => Ok(code),
        r => r.map(|()| code),
    }
}

/// Writes the output to standard output and returns the process exit status: the command's,
/// or 1 after one line on standard error when the output cannot be written.
pub fn finish(out: &Out, code: Exit) -> ExitCode {
    match end(out, code, &mut io::stdout().lock()) {
        Ok(code) => code.into(),
        Err(e) => {
            error_line(format_args!("cannot write to standard output: {e}"));
            Exit::Error.into()
        }
    }
}

/// Writes one line to standard error; a standard error that cannot be written to is ignored
/// (there is nowhere left to report it, and `eprintln!` would panic).
pub fn error_line(args: fmt::Arguments<'_>) {
    let mut stderr = io::stderr().lock();
    let _ = stderr.write_fmt(args);
    let _ = stderr.write_all(b"\n");
    let _ = stderr.flush();
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that fails with a given error kind.
    struct Failing(ErrorKind);

    impl Write for Failing {
        fn write(&mut self, _: &[u8]) -> io::Result<usize> {
            Err(io::Error::from(self.0))
        }
        fn flush(&mut self) -> io::Result<()> {
            Err(io::Error::from(self.0))
        }
    }

    #[test]
    fn lines_and_json_are_buffered() {
        let mut out = Out::default();
        outln!(out, "a {}", 1);
        outln!(out);
        out.raw("b");
        assert!(out.json(&serde_json::json!({"k": 2})).is_ok());
        // Not a terminal: JSON on one line; on a terminal it is indented.
        assert_eq!(out.as_str(), "a 1\n\nb{\"k\":2}\n");
        let mut pretty = Out {
            pretty: true,
            ..Out::default()
        };
        assert!(pretty.json(&serde_json::json!({"k": 2})).is_ok());
        assert_eq!(pretty.as_str(), "{\n  \"k\": 2\n}\n");
        let mut sink = Vec::new();
        assert_eq!(
            end(&out, Exit::Infeasible, &mut sink).ok(),
            Some(Exit::Infeasible)
        );
        assert_eq!(sink, out.as_str().as_bytes());
    }

    #[test]
    fn a_closed_pipe_keeps_the_status_and_other_errors_are_returned() {
        let mut out = Out::default();
        outln!(out, "x");
        let r = end(&out, Exit::Infeasible, &mut Failing(ErrorKind::BrokenPipe));
        assert_eq!(r.ok(), Some(Exit::Infeasible));
        let r = end(&out, Exit::Success, &mut Failing(ErrorKind::StorageFull));
        assert_eq!(r.map_err(|e| e.kind()), Err(ErrorKind::StorageFull));
    }
}
