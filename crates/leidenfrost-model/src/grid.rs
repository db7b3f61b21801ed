//! Grids of sample points for sweeps, calibrations and response maps.

use crate::error::{Error, Result};

/// `n` values from `from` to `to`, evenly spaced on a log scale. Callers check their own
/// inputs first, so a refusal here names the grid generically.
pub fn log_space(from: f64, to: f64, n: usize) -> Result<Vec<f64>> {
    if !(from > 0.0 && to > from && from.is_finite() && to.is_finite()) {
        return Err(Error::invalid(
            "log grid from/to",
            format!("{from}..{to}"),
            "0 < from < to, finite",
        ));
    }
    if n < 2 {
        return Err(Error::invalid("log grid points", n, "at least 2"));
    }
    let (a, b) = (from.ln(), to.ln());
    Ok((0..n)
        .map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp())
        .collect())
}

/// `n >= 2` values from `from` to `to`, evenly spaced.
pub fn lin_space(from: f64, to: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| from + (to - from) * i as f64 / (n.max(2) - 1) as f64)
        .collect()
}
