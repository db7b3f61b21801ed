//! `leidenfrost`: the command line. Parses the arguments, calls the library, writes the
//! outputs and prints. Exit codes: 0 success, 2 bad input (a flag or scene value out of range,
//! a flag the command would ignore, an unstable time step), 1 a failure at run time (I/O, a
//! simulation that left the model's range, an internal fault, stdout or stderr that cannot be
//! written); 128 + the signal for a run stopped by SIGINT (130), SIGTERM (143) or SIGHUP (129),
//! whose outputs are complete and say they are partial (or, stopped before its first step,
//! absent); 141 when stdout is a closed pipe.

// Every print goes through `cli::say` (checked, never a panic on a full or closed stream).
#![deny(clippy::print_stdout, clippy::print_stderr)]

mod cli;

use clap::FromArgMatches;
use cli::say::err;
use leidenfrost::error::Error;
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    cli::progress::install_signals();
    let code = match cli::command().try_get_matches() {
        Err(e) => clap_message(&e),
        Ok(matches) => match cli::Cli::from_arg_matches(&matches) {
            Err(e) => clap_message(&e),
            Ok(parsed) => {
                cli::progress::install();
                let sub = matches
                    .subcommand()
                    .map(|(_, m)| m.clone())
                    .unwrap_or_default();
                outcome(cli::dispatch(parsed.command, &sub))
            }
        },
    };
    // A line that could not be written to stderr (a warning, a progress line, the error
    // itself) is a failure of its own, unless a signal already sets the code.
    if cli::say::stderr_failed() && code < 128 {
        return ExitCode::from(1);
    }
    ExitCode::from(code)
}

/// The exit code of a finished command, its error printed.
fn outcome(result: leidenfrost::error::Result<()>) -> u8 {
    let signal = cli::progress::interrupted_by();
    match result {
        // An interrupted run completed its outputs, marked partial: 128 + the signal.
        Ok(()) => signal.map_or(0, |sig| (128 + sig) as u8),
        // Stopped by the signal before there was anything to write (the response map's
        // build): nothing written.
        Err(Error::Interrupted(what)) if signal.is_some() => {
            err!("interrupted during {what}: nothing was written");
            signal.map_or(1, |sig| (128 + sig) as u8)
        }
        Err(e) => {
            err!("error: {e}");
            if e.is_bad_input() { 2 } else { 1 }
        }
    }
}

/// Prints clap's message (help and version to stdout, usage errors to stderr) and returns its
/// exit code; a message that cannot be written is exit 1 (said on stderr if it was the help).
fn clap_message(e: &clap::Error) -> u8 {
    let written = e.print().and_then(|()| {
        if e.use_stderr() {
            std::io::stderr().flush()
        } else {
            std::io::stdout().flush()
        }
    });
    match written {
        Ok(()) => e.exit_code() as u8,
        Err(io) => {
            if e.use_stderr() {
                cli::say::note_stderr_failed();
            } else {
                err!("error: writing stdout: {io}");
            }
            1
        }
    }
}
