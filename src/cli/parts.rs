//! `--shard K/N --parts DIR` for the studies that are grids of independent impacts (`sweep`,
//! `calibrate-kappa`): a shard runs its share of the impacts and writes them as one part file;
//! the same command with `--parts DIR` and no `--shard` reads every part and finishes as one
//! unsharded run would, to the byte.

use clap::Args;
use leidenfrost::chain::{ImpactResult, Numerics};
use leidenfrost::error::{Error, Result};
use leidenfrost::grid::Shard;
use leidenfrost::output::files::Outputs;
use leidenfrost::studies::parts::{self, Part};
use leidenfrost::studies::{self, ImpactRuns};
use std::path::PathBuf;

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
        parts::part_files(dir, command)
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
                let path = parts::part_path(dir, command, shard);
                let mut out = Outputs::new();
                out.check("--parts", &path)?;
                let results = studies::run_shard(&what, num, runs, shard)?;
                let part = Part::new(
                    command,
                    env!("CARGO_PKG_VERSION"),
                    num,
                    runs,
                    shard,
                    results,
                );
                out.write(&path, |tmp| {
                    std::fs::write(tmp, part.to_text()).map_err(|e| Error::io(tmp, e))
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
            (None, Some(dir)) => Ok(Some(parts::read_parts(dir, "--parts", command, num, runs)?)),
            (None, None) => Ok(Some(studies::run_impacts(&what, num, runs)?)),
            (Some(_), None) => unreachable!("clap requires --parts with --shard"),
        }
    }
}
