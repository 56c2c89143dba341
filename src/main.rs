//! The `pedirl` command line.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use std::io;

fn main() -> ExitCode {
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(usage) => return usage_exit(&usage),
    };
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of a pipe went away (`pedirl ... | head`): it wanted no
        // more, and everything the command writes to files was written
        // before it printed (docs/robustness.md, "Standard output").
        Err(err) if cli::stdout_error(&err).is_some_and(cli::StdoutError::is_closed_pipe) => ExitCode::SUCCESS,
        Err(err) => {
            cli::stderr_line(format_args!("error: {}", error_chain(&err)));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes joined by ": ", skipping a cause that the
/// error before it already spells out (library errors such as
/// "FILE: {source}" show their source in their own message).
fn error_chain(err: &anyhow::Error) -> String {
    let mut message = err.to_string();
    let mut previous = message.clone();
    for cause in err.chain().skip(1) {
        let text = cause.to_string();
        if !previous.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
        previous = text;
    }
    message
}

/// Prints clap's help, version or usage error (`clap::Error::exit` would
/// ignore a failed write of `--help > /dev/full`) and returns its status; a
/// closed pipe is quiet as in [`main`].
fn usage_exit(usage: &clap::Error) -> ExitCode {
    match usage.print() {
        Ok(()) => ExitCode::from(u8::try_from(usage.exit_code()).unwrap_or(u8::MAX)),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            cli::stderr_line(format_args!("error: {}", cli::StdoutError { source: e }));
            ExitCode::FAILURE
        }
    }
}
