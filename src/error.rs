//! Errors the library reports. Every variant names what was wrong and, where it applies, the
//! accepted range, so the CLI can print it as is and exit with code 2.

use thiserror::Error;

/// Everything that can go wrong in a computation or on bad input.
#[derive(Debug, Error)]
pub enum Error {
    /// A parameter outside its physical or numerical range.
    #[error("invalid {field} = {value}: accepted range is {range}")]
    InvalidParameter {
        /// Name of the parameter as the user spells it (CLI flag or scene key).
        field: String,
        /// The value given, as text.
        value: String,
        /// The accepted range, in words.
        range: String,
    },
    /// A time step beyond the stepper's stability limit.
    #[error(
        "time step dt = {dt:.3e} s is beyond the {stepper} stepper's stability limit of {limit:.3e} s{context}; \
         use --dt below the limit or leave it out to have one chosen"
    )]
    UnstableStep {
        /// The time step asked for [s].
        dt: f64,
        /// The stability limit [s].
        limit: f64,
        /// Which stepper.
        stepper: String,
        /// Where the limit was hit (empty if before the run).
        context: String,
    },
    /// The simulation left the model's range of validity (e.g. the chain folded through itself).
    #[error("simulation failed: {0}")]
    Simulation(String),
    /// Input/output failure, with the path involved.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    #[error("plot {path}: {message}")]
    Plot {
        /// The file involved.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Convenience constructor for [`Error::InvalidParameter`].
    pub fn invalid(field: &str, value: impl ToString, range: &str) -> Self {
        Error::InvalidParameter {
            field: field.to_string(),
            value: value.to_string(),
            range: range.to_string(),
        }
    }

    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl AsRef<std::path::Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().display().to_string(),
            source,
        }
    }
}

/// Checks that `value` is finite and inside `[lo, hi]`; names `field` otherwise.
pub fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::invalid(field, value, &format!("[{lo:e}, {hi:e}]")))
    }
}
