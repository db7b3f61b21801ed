//! Errors of the whole project (model, world, outputs). Every variant names what was wrong and,
//! where it applies, the accepted range, so a front end can print it as is.
//!
//! Two kinds, told apart by [`Error::is_bad_input`]: bad input (a parameter out of range, an
//! unstable time step the user chose, an input file that cannot be read), which a command line
//! reports with exit code 2, and
//! failures at run time (I/O, a simulation leaving the model's range of validity, an internal
//! fault), exit code 1.

use thiserror::Error;

/// Everything that can go wrong in a computation or on bad input.
#[derive(Debug, Error)]
pub enum Error {
    /// A parameter outside its physical or numerical range (bad input).
    #[error("invalid {field} = {value}: accepted range is {range}")]
    InvalidParameter {
        /// Name of the parameter as the user spells it (CLI flag or scene key with its line).
        field: String,
        /// The value given, as text.
        value: String,
        /// The accepted range, in words.
        range: String,
    },
    /// A library parameter outside its range, named by its key (`n`, `pair_bin`, `grid`): the
    /// front end names it as its user gave it (the command line as its flag, a scene as its key
    /// and line). Printed as [`Error::InvalidParameter`] is (bad input).
    #[error("invalid {key} = {value}: accepted range is {range}")]
    InvalidKey {
        /// The parameter's key in the library (its flag without `--`, `_` for `-`).
        key: String,
        /// The value given, as text.
        value: String,
        /// The accepted range, in words.
        range: String,
    },
    /// A time step the user gave that is beyond the stepper's stability limit (bad input).
    #[error(
        "time step {field} = {dt:.3e} s is beyond the {stepper} stepper's stability limit of \
         {limit:.3e} s{context}; give {field} below the limit or leave it out to have one chosen"
    )]
    UnstableStep {
        /// Where the step was given (`dt`, `--dt`, `scene.toml line 9: model.dt`).
        field: String,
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
    /// An input file that cannot be read (bad input).
    #[error("cannot read {path}: {source}")]
    Input {
        /// The file involved.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Input/output failure at run time, with the path involved.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// An output (figure, recording, sound) could not be produced.
    #[error("writing {path}: {message}")]
    Output {
        /// The file involved.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A fault of this program rather than of its input; please report it.
    #[error("internal error (please report it): {0}")]
    Internal(String),
    /// Work stopped on request (a signal) before it had a result, named by what it was
    /// (`the response map's build`); nothing of it was kept.
    #[error("{0} was interrupted")]
    Interrupted(String),
}

/// The key an unstable step is named by in the library, before a front end names it as its
/// user gave it ([`Error::named_key`], [`Error::with_step_field`]).
pub(crate) const STEP_KEY: &str = "dt";

/// Shorthand for results of this project.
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

    /// Convenience constructor for [`Error::InvalidKey`].
    pub fn key(key: &str, value: impl ToString, range: &str) -> Self {
        Error::InvalidKey {
            key: key.to_string(),
            value: value.to_string(),
            range: range.to_string(),
        }
    }

    /// The same error with a parameter's key named by `name(key)` (e.g. its flag): an
    /// [`Error::InvalidKey`] becomes an [`Error::InvalidParameter`], and an unstable step the
    /// library names by its key (`dt`) is named `name("dt")`; other errors, and steps already
    /// named where they were given (`model.dt`), are returned unchanged.
    pub fn named_key(self, name: impl FnOnce(&str) -> String) -> Self {
        match self {
            Error::InvalidKey { key, value, range } => Error::InvalidParameter {
                field: name(&key),
                value,
                range,
            },
            Error::UnstableStep {
                field,
                dt,
                limit,
                stepper,
                context,
            } if field == STEP_KEY => Error::UnstableStep {
                field: name(&field),
                dt,
                limit,
                stepper,
                context,
            },
            other => other,
        }
    }

    /// An input file that cannot be read.
    pub fn input(path: impl AsRef<std::path::Path>, source: std::io::Error) -> Self {
        Error::Input {
            path: path.as_ref().display().to_string(),
            source,
        }
    }

    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl AsRef<std::path::Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().display().to_string(),
            source,
        }
    }

    /// An output that could not be written.
    pub fn output(path: impl AsRef<std::path::Path>, message: impl ToString) -> Self {
        Error::Output {
            path: path.as_ref().display().to_string(),
            message: message.to_string(),
        }
    }

    /// Whether this is the user's input at fault (exit code 2) rather than a failure at run
    /// time (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::InvalidParameter { .. }
                | Error::InvalidKey { .. }
                | Error::UnstableStep { .. }
                | Error::Input { .. }
        )
    }

    /// The same error with an unstable step named as `field` (how the caller's user gave it,
    /// e.g. `--dt` or a scene key); other errors are returned unchanged.
    pub fn with_step_field(self, field: &str) -> Self {
        match self {
            Error::UnstableStep {
                dt,
                limit,
                stepper,
                context,
                ..
            } => Error::UnstableStep {
                field: field.to_string(),
                dt,
                limit,
                stepper,
                context,
            },
            other => other,
        }
    }
}

/// The track statistics' errors, with the same words and kind (all bad input).
impl From<leidenfrost_tracks::error::Error> for Error {
    fn from(e: leidenfrost_tracks::error::Error) -> Self {
        use leidenfrost_tracks::error::Error as E;
        match e {
            E::InvalidParameter {
                field,
                value,
                range,
            } => Error::InvalidParameter {
                field,
                value,
                range,
            },
            E::InvalidKey { key, value, range } => Error::InvalidKey { key, value, range },
            E::Input { path, source } => Error::Input { path, source },
        }
    }
}

/// Checks that `value` is finite and inside `[lo, hi]`; names the parameter `key` otherwise
/// (an [`Error::InvalidKey`]: the front end names it as its user gave it).
pub fn check_range(key: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::key(key, value, &format!("[{lo:e}, {hi:e}]")))
    }
}

/// Checks that the count `value` lies in `[lo, hi]`; names the parameter `key` otherwise
/// (an [`Error::InvalidKey`]), with the range written as integers.
pub fn check_count(key: &str, value: u64, lo: u64, hi: u64) -> Result<()> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::key(key, value, &format!("[{lo}, {hi}]")))
    }
}

/// Most bytes read from a scene, plan or other small text input (16 MiB).
pub const MAX_TEXT_INPUT: u64 = 16 << 20;

/// Most bytes read from a table (contacts, tracks: 2 GiB).
pub(crate) const MAX_TABLE_INPUT: u64 = 2 << 30;

/// Reads the file at `path` as bytes, refusing it (bad input) beyond `limit` bytes, so that
/// `/dev/zero` or a mistaken path to a huge file ends with a message, not out of memory.
pub(crate) fn read_limited(path: &std::path::Path, limit: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| Error::input(path, e))?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::input(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(Error::invalid(
            &path.display().to_string(),
            format!("more than {limit} bytes"),
            &format!("an input file of at most {limit} bytes"),
        ));
    }
    Ok(bytes)
}

/// [`read_limited`] as UTF-8 text.
pub fn read_text_limited(path: &std::path::Path, limit: u64) -> Result<String> {
    String::from_utf8(read_limited(path, limit)?).map_err(|e| {
        Error::input(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidData, e.utf8_error()),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integer_ranges_print_as_integers() {
        let e = check_count("n", 2, 3, 100_000).unwrap_err().to_string();
        assert_eq!(e, "invalid n = 2: accepted range is [3, 100000]");
        assert!(check_count("n", 3, 3, 100_000).is_ok());
        assert!(check_count("n", 100_000, 3, 100_000).is_ok());
    }

    #[test]
    fn bad_input_and_runtime_failures_are_told_apart() {
        assert!(Error::invalid("x", 1, "[0, 0]").is_bad_input());
        let step = Error::UnstableStep {
            field: "dt".into(),
            dt: 1.0,
            limit: 0.5,
            stepper: "implicit".into(),
            context: String::new(),
        };
        assert!(step.is_bad_input());
        let named = step.with_step_field("model.dt").to_string();
        assert!(named.contains("model.dt = 1.000e0 s"), "{named}");
        assert!(named.contains("give model.dt below"), "{named}");
        assert!(!named.contains("--dt"), "{named}");
        assert!(!Error::Simulation("x".into()).is_bad_input());
        assert!(!Error::Internal("x".into()).is_bad_input());
        assert!(!Error::io("p", std::io::Error::other("x")).is_bad_input());
    }
}
