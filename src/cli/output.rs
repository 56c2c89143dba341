//! Standard output and standard error without panics.
//!
//! `println!` panics when stdout is a closed pipe (`pedirl ... | head`) or
//! a full disk (`> /dev/full`), and `eprintln!` likewise for stderr. Every
//! line the command line prints goes through here instead:
//!
//! - stdout ([`outln!`], [`out!`]): a failed write is a [`StdoutError`]
//!   that ends the command like any other error. `main` exits quietly with
//!   status 0 when the reader closed the pipe (the reader asked for no
//!   more, as `head` does; files are written before anything is printed),
//!   and with status 1 and `error: writing to standard output: CAUSE` on
//!   any other failure (a full disk, an I/O error).
//! - stderr ([`noteln!`]): notes, warnings and the final error message are
//!   best effort; when stderr itself cannot be written there is nowhere
//!   left to report to, so the failure is ignored.

use std::fmt;
use std::io::{self, Write};

/// Writing to standard output failed.
#[derive(Debug, thiserror::Error)]
#[error("writing to standard output: {source}")]
pub struct StdoutError {
    /// Cause.
    #[source]
    pub source: io::Error,
}

impl StdoutError {
    /// True when the reader of a pipe went away (`| head`): not a failure
    /// of the command.
    pub fn is_closed_pipe(&self) -> bool {
        self.source.kind() == io::ErrorKind::BrokenPipe
    }
}

/// Writes `args` to stdout and flushes, so a full disk shows up here and
/// not in a silent flush at exit.
pub fn stdout(args: fmt::Arguments<'_>) -> Result<(), StdoutError> {
    let mut out = io::stdout().lock();
    out.write_fmt(args).and_then(|()| out.flush()).map_err(|source| StdoutError { source })
}

/// Writes `args` and a newline to stderr, ignoring failures (see the module
/// documentation).
pub fn stderr_line(args: fmt::Arguments<'_>) {
    let mut err = io::stderr().lock();
    let _ = err.write_fmt(args).and_then(|()| err.write_all(b"\n"));
}

/// The first [`StdoutError`] in `err`'s chain.
pub fn stdout_error(err: &anyhow::Error) -> Option<&StdoutError> {
    err.chain().find_map(|cause| cause.downcast_ref::<StdoutError>())
}

/// `println!` that returns a [`StdoutError`] (with `?`) instead of
/// panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::output::stdout(format_args!("{}\n", format_args!($($arg)*)))?
    };
}

/// `print!` that returns a [`StdoutError`] (with `?`) instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::output::stdout(format_args!($($arg)*))?
    };
}

/// `eprintln!` that never panics.
macro_rules! noteln {
    ($($arg:tt)*) => {
        $crate::cli::output::stderr_line(format_args!($($arg)*))
    };
}
