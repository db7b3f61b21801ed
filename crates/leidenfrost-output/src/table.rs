//! CSV tables.

use leidenfrost_model::error::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// Writes `rows` as CSV to `path`, with a header from their field names. Whole-or-nothing
/// outputs go through [`crate::files::Outputs::csv`], which calls this on a temporary file.
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(|e| csv_error(path, e))?;
    for r in rows {
        w.serialize(r).map_err(|e| csv_error(path, e))?;
    }
    w.flush().map_err(|e| Error::io(path, e))
}

fn csv_error(path: &Path, e: csv::Error) -> Error {
    Error::io(path, std::io::Error::other(e.to_string()))
}
