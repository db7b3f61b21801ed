//! Part files: a shard's share of a study's independent impacts (`sweep`, `calibrate-kappa`
//! with `--shard K/N --parts DIR`), one JSON file per shard, `COMMAND.part-K-of-N.json`; every
//! part of a split, read back, gives the results one unsharded run computes, to the byte.

use super::ImpactRuns;
use crate::chain::{ImpactResult, Numerics};
use crate::error::{Error, MAX_TABLE_INPUT, Result, read_text_limited};
use crate::grid::Shard;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// One part file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Part {
    /// The study's command (`sweep`, `calibrate-kappa`).
    pub command: String,
    /// Crate version that computed it.
    pub version: String,
    /// SHA-256 of the command, the impacts' parameters and the numerics ([`fingerprint`]):
    /// parts of another grid are refused.
    pub fingerprint: String,
    /// The shard, `[K, N]` [-].
    pub shard: [usize; 2],
    /// Impacts of the whole grid [-].
    pub impacts: usize,
    /// The shard's results, each with its impact's index in the grid.
    pub results: Vec<(usize, ImpactResult)>,
}

impl Part {
    /// The part of `shard` of `command`'s grid `runs`, computed with `num` by crate `version`.
    pub fn new(
        command: &str,
        version: &str,
        num: &Numerics,
        runs: &ImpactRuns,
        shard: Shard,
        results: Vec<(usize, ImpactResult)>,
    ) -> Part {
        Part {
            command: command.into(),
            version: version.into(),
            fingerprint: fingerprint(command, runs, num),
            shard: [shard.index, shard.count],
            impacts: runs.len(),
            results,
        }
    }

    /// The file's text (compact JSON, as part files were always written).
    pub fn to_text(&self) -> String {
        serde_json::to_string(self).expect("a part serialises")
    }
}

/// SHA-256 (hex) of the command, the impacts' parameters and the numerics of a grid.
pub fn fingerprint(command: &str, runs: &ImpactRuns, num: &Numerics) -> String {
    let text = serde_json::to_string(&(command, runs, num)).expect("serialises");
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The part file of `shard` of `command` in `dir`.
pub fn part_path(dir: &Path, command: &str, shard: Shard) -> PathBuf {
    dir.join(format!(
        "{command}.part-{}-of-{}.json",
        shard.index, shard.count
    ))
}

/// The part files of `command` in `dir` (`COMMAND.part-*.json`), sorted; none if `dir` does
/// not read.
pub fn part_files(dir: &Path, command: &str) -> Vec<PathBuf> {
    let prefix = format!("{command}.part-");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| {
                    p.file_name()
                        .map(|n| n.to_string_lossy())
                        .is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".json"))
                })
                .collect()
        })
        .unwrap_or_default();
    paths.sort();
    paths
}

/// Every part of `command` in `dir` (given as `field`, named in errors), checked against the
/// grid `runs` computed with `num` and assembled: the results of every impact, in order.
pub fn read_parts(
    dir: &Path,
    field: &str,
    command: &str,
    num: &Numerics,
    runs: &ImpactRuns,
) -> Result<Vec<ImpactResult>> {
    let bad = |why: String| Error::invalid(field, dir.display(), &why);
    // Unreadable: the error names the directory.
    std::fs::read_dir(dir).map_err(|e| Error::input(dir, e))?;
    let paths = part_files(dir, command);
    if paths.is_empty() {
        return Err(bad(format!(
            "a directory holding {command}'s part files ({command}.part-K-of-N.json)"
        )));
    }
    let want = fingerprint(command, runs, num);
    let mut slots: Vec<Option<ImpactResult>> = vec![None; runs.len()];
    let mut count = None;
    let mut seen = Vec::new();
    for p in &paths {
        let text = read_text_limited(p, MAX_TABLE_INPUT)?;
        let part: Part = serde_json::from_str(&text)
            .map_err(|e| bad(format!("readable part files ({}: {e})", p.display())))?;
        if part.fingerprint != want || part.impacts != runs.len() || part.command != command {
            return Err(bad(format!(
                "parts of this grid ({} was computed with other flags or another version: \
                 give the flags the shards were run with)",
                p.display()
            )));
        }
        let [k, n] = part.shard;
        if *count.get_or_insert(n) != n {
            return Err(bad(format!(
                "parts of one split ({} is a part of {n}, another of {})",
                p.display(),
                count.unwrap_or(0)
            )));
        }
        seen.push(k);
        let shard = Shard { index: k, count: n };
        for (i, r) in part.results {
            if i >= runs.len() || !shard.holds(i) || slots[i].is_some() {
                return Err(bad(format!(
                    "consistent part files ({} holds impact {i} out of place)",
                    p.display()
                )));
            }
            slots[i] = Some(r);
        }
    }
    let n = count.unwrap_or(1);
    let missing: Vec<String> = (0..n)
        .filter(|k| !seen.contains(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!(
            "every part of the split (missing: {}; run those shards first)",
            missing.join(", ")
        )));
    }
    slots
        .into_iter()
        .enumerate()
        .map(|(i, r)| r.ok_or_else(|| bad(format!("every impact (impact {i} is in no part)"))))
        .collect()
}
