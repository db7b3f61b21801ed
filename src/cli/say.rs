//! Every line the command line prints goes through here, never through `println!` or
//! `eprintln!` (which panic when the stream cannot be written; clippy's `print_stdout` and
//! `print_stderr` lints, denied in main.rs, keep it so).
//!
//! - stdout ([`out!`]): written, flushed and checked; a failure (`> /dev/full`) is an error the
//!   command returns, so it ends with exit 1 and a message on stderr.
//! - stderr ([`err!`]): written and flushed; a failure (`2> /dev/full`) is remembered, never a
//!   panic, and the process then ends with exit 1 (silently: there is nowhere to say why).
//!
//! A closed pipe is not a write failure here: SIGPIPE keeps its default (main.rs), so
//! `leidenfrost ... | head -1` ends quietly with 141 as before.

use leidenfrost::error::{Error, Result};
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether a write to stderr failed in this process.
static STDERR_FAILED: AtomicBool = AtomicBool::new(false);

/// Writes one line to stdout and flushes it; a failure is [`Error::Output`] naming stdout.
pub fn out_line(args: std::fmt::Arguments) -> Result<()> {
    let mut o = std::io::stdout().lock();
    o.write_fmt(args)
        .and_then(|()| o.write_all(b"\n"))
        .and_then(|()| o.flush())
        .map_err(|e| Error::output("stdout", e))
}

/// Writes one line to stderr and flushes it; a failure is remembered ([`stderr_failed`]).
pub fn err_line(args: std::fmt::Arguments) {
    let mut e = std::io::stderr().lock();
    let written = e
        .write_fmt(args)
        .and_then(|()| e.write_all(b"\n"))
        .and_then(|()| e.flush());
    if written.is_err() {
        note_stderr_failed();
    }
}

/// Records that stderr could not be written (for writers other than [`err_line`]).
pub fn note_stderr_failed() {
    STDERR_FAILED.store(true, Ordering::SeqCst);
}

/// Whether any write to stderr failed: the process then ends with exit 1.
pub fn stderr_failed() -> bool {
    STDERR_FAILED.load(Ordering::SeqCst)
}

/// `println!` that returns a `Result` (stdout checked).
macro_rules! out {
    ($($t:tt)*) => {
        $crate::cli::say::out_line(format_args!($($t)*))
    };
}

/// `eprintln!` that never panics (a failure is remembered for the exit code).
macro_rules! err {
    ($($t:tt)*) => {
        $crate::cli::say::err_line(format_args!($($t)*))
    };
}

pub(crate) use {err, out};
