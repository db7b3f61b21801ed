//! Errors of the track statistics: bad input only (an option out of range, a file that cannot be
//! read or parsed). Printed as the model's errors are, and converted into them by the model crate
//! (`From<leidenfrost_tracks::Error> for leidenfrost_model::Error`), so a front end reports them
//! with the same words and exit code (2).

use thiserror::Error;

/// Everything that can go wrong reading tracks or computing their statistics.
#[derive(Debug, Error)]
pub enum Error {
    /// A value outside its accepted range, named as the user gave it (a file's line and column).
    #[error("invalid {field} = {value}: accepted range is {range}")]
    InvalidParameter {
        /// Where the value was given.
        field: String,
        /// The value given, as text.
        value: String,
        /// The accepted range, in words.
        range: String,
    },
    /// An option outside its range, named by its key (`pair_bin`, `max_lag`): the front end
    /// names it as its user gave it.
    #[error("invalid {key} = {value}: accepted range is {range}")]
    InvalidKey {
        /// The option's key (its flag without `--`, `_` for `-`).
        key: String,
        /// The value given, as text.
        value: String,
        /// The accepted range, in words.
        range: String,
    },
    /// An input file that cannot be read.
    #[error("cannot read {path}: {source}")]
    Input {
        /// The file involved.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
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

    /// Convenience constructor for [`Error::InvalidKey`].
    pub fn key(key: &str, value: impl ToString, range: &str) -> Self {
        Error::InvalidKey {
            key: key.to_string(),
            value: value.to_string(),
            range: range.to_string(),
        }
    }

    /// An input file that cannot be read.
    pub fn input(path: impl AsRef<std::path::Path>, source: std::io::Error) -> Self {
        Error::Input {
            path: path.as_ref().display().to_string(),
            source,
        }
    }
}

/// Checks that `value` is finite and inside `[lo, hi]`; names the option `key` otherwise.
pub fn check_range(key: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::key(key, value, &format!("[{lo:e}, {hi:e}]")))
    }
}

/// Checks that the count `value` lies in `[lo, hi]`; names the option `key` otherwise.
pub fn check_count(key: &str, value: u64, lo: u64, hi: u64) -> Result<()> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::key(key, value, &format!("[{lo}, {hi}]")))
    }
}

/// Most bytes read from a tracks table (2 GiB).
pub const MAX_TABLE_INPUT: u64 = 2 << 30;

/// Reads the file at `path` as bytes, refusing it beyond `limit` bytes, so that `/dev/zero` or a
/// mistaken path to a huge file ends with a message, not out of memory.
pub fn read_limited(path: &std::path::Path, limit: u64) -> Result<Vec<u8>> {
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
