//! `leidenfrost`: the command line. Parses the arguments, calls the library, writes the
//! outputs and prints. Exit codes: 0 success, 2 bad input (a flag or scene value out of range,
//! a flag the command would ignore, an unstable time step), 1 a failure at run time (I/O, a
//! simulation that left the model's range, an internal fault); 128 + the signal for a run
//! stopped by SIGINT (130), SIGTERM (143) or SIGHUP (129), whose outputs are complete and say
//! they are partial; 141 when stdout is a closed pipe.

mod cli;

use clap::FromArgMatches;
use std::process::ExitCode;

fn main() -> ExitCode {
    cli::progress::install_signals();
    let matches = cli::command().get_matches();
    let parsed = match cli::Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => e.exit(),
    };
    cli::progress::install();
    let sub = matches
        .subcommand()
        .map(|(_, m)| m.clone())
        .unwrap_or_default();
    match cli::dispatch(parsed.command, &sub) {
        // An interrupted run completed its outputs, marked partial: 128 + the signal.
        Ok(()) => match cli::progress::interrupted_by() {
            Some(sig) => ExitCode::from((128 + sig) as u8),
            None => ExitCode::SUCCESS,
        },
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}
