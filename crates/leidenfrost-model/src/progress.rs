//! Progress of long work (sweeps, calibrations, sequences, maps, runs), reported to whatever a
//! front end installs: the command line draws bars, a library user sees nothing by default.

use std::sync::OnceLock;

/// One piece of work in progress, as a front end shows it.
pub trait Progress: Send + Sync {
    /// `n` more steps are done.
    fn inc(&self, n: u64);
    /// `pos` steps are done.
    fn set_position(&self, pos: u64);
    /// The work is over (done or abandoned).
    fn finish(&self);
}

/// Makes a [`Progress`] for each piece of work.
pub trait Reporter: Send + Sync {
    /// Work of `len` steps, described by `what`.
    fn start(&self, len: u64, what: &str) -> Box<dyn Progress>;
}

static REPORTER: OnceLock<Box<dyn Reporter>> = OnceLock::new();

/// Installs the process's reporter; returns false (and changes nothing) if one was installed.
pub fn install(reporter: Box<dyn Reporter>) -> bool {
    REPORTER.set(reporter).is_ok()
}

/// Progress of work of `len` steps described by `what`; silent unless a reporter is installed.
/// Finished when dropped.
pub fn start(len: u64, what: &str) -> Bar {
    Bar(REPORTER.get().map(|r| r.start(len, what)))
}

/// A handle on work in progress (see [`start`]).
pub struct Bar(Option<Box<dyn Progress>>);

impl Bar {
    /// `n` more steps are done.
    pub fn inc(&self, n: u64) {
        if let Some(p) = &self.0 {
            p.inc(n);
        }
    }

    /// `pos` steps are done.
    pub fn set_position(&self, pos: u64) {
        if let Some(p) = &self.0 {
            p.set_position(pos);
        }
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some(p) = &self.0 {
            p.finish();
        }
    }
}
