//! `--shard K/N --parts DIR` for the studies that are grids of independent impacts (`sweep`,
//! `calibrate-kappa`): a shard runs its share of the impacts and writes them as one part file;
//! the same command with `--parts DIR` and no `--shard` reads every part and finishes as one
//! unsharded run would, to the byte.

use clap::Args;
use leidenfrost::chain::{ImpactResult, Numerics};
use leidenfrost::error::{Error, Result};
use leidenfrost::grid::Shard;
use leidenfrost::output::files::Outputs;
use leidenfrost::studies::{self, ImpactRuns};
use leidenfrost::world::ensemble::sha256_hex;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Args, Clone)]
pub struct ShardArgs {
    /// Run only the impacts whose index mod N is K and write them to --parts DIR as one part
    /// file (nothing else is written); then the same command with --parts DIR and without
    /// --shard merges the N parts into the result of one unsharded run.
    #[arg(long, value_name = "K/N", requires = "parts")]
    pub shard: Option<String>,
    /// Directory of the part files: written with --shard, read (all N parts) without it.
    #[arg(long, value_name = "DIR")]
    pub parts: Option<PathBuf>,
}

/// One part file.
#[derive(Serialize, Deserialize)]
struct Part {
    command: String,
    version: String,
    /// SHA-256 of the command, the impacts' parameters and the numerics: parts of another
    /// grid are refused.
    fingerprint: String,
    shard: [usize; 2],
    impacts: usize,
    results: Vec<(usize, ImpactResult)>,
}

fn fingerprint(command: &str, runs: &ImpactRuns, num: &Numerics) -> String {
    let text = serde_json::to_string(&(command, runs, num)).expect("serialises");
    sha256_hex(text.as_bytes())
}

fn part_path(dir: &Path, command: &str, s: Shard) -> PathBuf {
    dir.join(format!("{command}.part-{}-of-{}.json", s.index, s.count))
}

impl ShardArgs {
    /// How many shards the work is split into (1 unless --shard); malformed: 1, refused later.
    pub fn share(&self) -> usize {
        self.shard
            .as_deref()
            .and_then(|s| Shard::parse(s, "--shard").ok())
            .map_or(1, |s| s.count)
    }

    /// The part files of `command` this invocation reads (with --parts and without --shard),
    /// which its outputs must not overwrite.
    pub fn inputs(&self, command: &str) -> Vec<PathBuf> {
        let (None, Some(dir)) = (&self.shard, &self.parts) else {
            return Vec::new();
        };
        let prefix = format!("{command}.part-");
        std::fs::read_dir(dir)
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
            .unwrap_or_default()
    }

    /// Whether this invocation only writes a part.
    pub fn is_shard(&self) -> bool {
        self.shard.is_some()
    }

    /// The results of every impact of `runs`: computed here, or read from the parts; `None` when
    /// this invocation was a shard and wrote its part.
    pub fn execute(
        &self,
        command: &str,
        num: &Numerics,
        runs: &ImpactRuns,
    ) -> Result<Option<Vec<ImpactResult>>> {
        let what = format!("{command}: impacts");
        match (&self.shard, &self.parts) {
            (Some(s), Some(dir)) => {
                let shard = Shard::parse(s, "--shard")?;
                if !dir.is_dir() {
                    return Err(Error::invalid(
                        "--parts",
                        dir.display(),
                        "an existing directory",
                    ));
                }
                let path = part_path(dir, command, shard);
                let mut out = Outputs::new();
                out.check("--parts", &path)?;
                let results = studies::run_shard(&what, num, runs, shard)?;
                let part = Part {
                    command: command.into(),
                    version: env!("CARGO_PKG_VERSION").into(),
                    fingerprint: fingerprint(command, runs, num),
                    shard: [shard.index, shard.count],
                    impacts: runs.len(),
                    results,
                };
                out.write(&path, |tmp| {
                    let text = serde_json::to_string(&part).expect("serialises");
                    std::fs::write(tmp, text).map_err(|e| Error::io(tmp, e))
                })?;
                out.commit()?;
                super::say::err!(
                    "shard {shard}: {} of {} impacts written to {}",
                    part.results.len(),
                    runs.len(),
                    path.display()
                );
                Ok(None)
            }
            (None, Some(dir)) => Ok(Some(read_parts(dir, command, num, runs)?)),
            (None, None) => Ok(Some(studies::run_impacts(&what, num, runs)?)),
            (Some(_), None) => unreachable!("clap requires --parts with --shard"),
        }
    }
}

/// Every part of `command` in `dir`, checked against this invocation's grid and assembled.
fn read_parts(
    dir: &Path,
    command: &str,
    num: &Numerics,
    runs: &ImpactRuns,
) -> Result<Vec<ImpactResult>> {
    let bad = |why: String| Error::invalid("--parts", dir.display(), &why);
    let prefix = format!("{command}.part-");
    let entries = std::fs::read_dir(dir).map_err(|e| Error::input(dir, e))?;
    let mut paths: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .map(|n| n.to_string_lossy())
                .is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".json"))
        })
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(bad(format!(
            "a directory holding {command}'s part files ({prefix}K-of-N.json)"
        )));
    }
    let want = fingerprint(command, runs, num);
    let mut slots: Vec<Option<ImpactResult>> = vec![None; runs.len()];
    let mut count = None;
    let mut seen = Vec::new();
    for p in &paths {
        let text = leidenfrost::error::read_text_limited(p, leidenfrost::error::MAX_TABLE_INPUT)?;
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
