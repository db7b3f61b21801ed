//! Grids of sample points for sweeps, calibrations and response maps.

use crate::error::{Error, Result};
use serde::Serialize;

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

/// A share of a list of independent jobs: those whose index mod `count` is `index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Shard {
    /// K, in [0, count) [-].
    pub index: usize,
    /// N, at least 1 [-].
    pub count: usize,
}

impl Shard {
    /// Everything, in one shard.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `K/N` (0 <= K < N <= 100000); `field` names the flag in errors.
    pub fn parse(text: &str, field: &str) -> Result<Shard> {
        let bad = || Error::invalid(field, text, "K/N with integers 0 <= K < N <= 100000");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count || count > 100_000 {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The shard of a Slurm array task, from `SLURM_ARRAY_TASK_ID` less `SLURM_ARRAY_TASK_MIN`
    /// (0 if unset) and `SLURM_ARRAY_TASK_COUNT`, when the id and the count are set: an array
    /// `--array=0-3` (or `1-4`) is the shards 0/4..3/4.
    pub fn from_slurm_env() -> Result<Option<Shard>> {
        let var = |k: &str| std::env::var(k).ok().filter(|v| !v.trim().is_empty());
        let (Some(id), Some(count)) = (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT"))
        else {
            return Ok(None);
        };
        let field = "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT";
        let min = var("SLURM_ARRAY_TASK_MIN").unwrap_or_else(|| "0".into());
        let (Ok(id), Ok(min)) = (id.trim().parse::<i64>(), min.trim().parse::<i64>()) else {
            return Err(Error::invalid(field, format!("{id}/{count}"), "integers"));
        };
        Shard::parse(&format!("{}/{count}", id - min), field).map(Some)
    }

    /// Whether job `i` is this shard's.
    pub fn holds(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition() {
        assert_eq!(
            Shard::parse("1/3", "--shard").unwrap(),
            Shard { index: 1, count: 3 }
        );
        for bad in ["3/2", "0/0", "2/2", "a/3", "1", "-1/2", "1/200000"] {
            let e = Shard::parse(bad, "--shard").unwrap_err();
            assert!(e.is_bad_input(), "{bad}");
            assert!(e.to_string().contains("K/N"), "{e}");
        }
        let s = [0, 1, 2].map(|k| Shard { index: k, count: 3 });
        for i in 0..20 {
            assert_eq!(s.iter().filter(|s| s.holds(i)).count(), 1);
        }
    }
}
