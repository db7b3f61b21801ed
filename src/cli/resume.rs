//! `run --checkpoint FILE [--checkpoint-every SECONDS]` and `run --resume FILE`: a run that writes
//! its whole state at simulated-time intervals and when a signal stops it, and a run that goes
//! on from such a state, bit for bit as the uninterrupted run.
//!
//! What a checkpoint promises about the outputs: every table is, at its target, exactly what it
//! was when the checkpoint was taken (synced before the checkpoint is renamed into place), plus
//! possibly rows written after it by a run that then died; the recording's segments up to the
//! checkpoint are complete files. A resumed run checks each table's first bytes against the
//! checkpoint (their length and SHA-256), cuts what follows and appends; it writes the recording
//! on as a further segment of the same recording id.

use clap::Args;
use leidenfrost::error::{Error, Result};
use leidenfrost::output::checkpoint::{self, Checkpoint, Description, RecordingMark, TableMark};
use leidenfrost::world::scene::{Fidelity, Scene};
use leidenfrost::world::sim::{Identity, Observer, RunOptions, RunSummary, Snapshot, World};
use std::path::{Path, PathBuf};

#[derive(Args, Debug, Clone)]
pub struct CheckpointArgs {
    /// Write the run's whole state to this file (atomically: a whole checkpoint or the last
    /// one) when a signal (SIGINT, SIGTERM, SIGHUP) stops it, at the end, and every
    /// --checkpoint-every seconds of simulated time; `run --resume FILE` goes on from it.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Simulated time between checkpoints [s] (default: only at a stop and at the end).
    #[arg(long, requires = "checkpoint")]
    checkpoint_every: Option<f64>,
    /// Go on from this checkpoint of a run of the same scene and flags that change the
    /// physics: its tables continue in place (checked against the checkpoint first), its
    /// recording as a further segment. May be the --checkpoint file.
    #[arg(long)]
    resume: Option<PathBuf>,
}

/// Kinds of the tables a checkpoint follows, as they are named in it, with their flags.
pub const TABLES: [(&str, &str); 3] = [
    ("tracks", "--tracks"),
    ("impacts", "--impacts"),
    ("deaths", "--deaths"),
];

/// A run's checkpointing: where to write checkpoints, how often, and what it resumes.
pub struct Checkpointing {
    /// Where checkpoints go.
    pub path: Option<PathBuf>,
    /// Simulated time between checkpoints [s].
    pub every: Option<f64>,
    /// The checkpoint resumed, and its world's state.
    pub resumed: Option<(Description, Snapshot)>,
}

impl Checkpointing {
    /// Whether the tables must keep their hashes (for checkpoints) and be written in place.
    pub fn active(&self) -> bool {
        self.path.is_some() || self.resumed.is_some()
    }

    /// The resumed checkpoint's mark of table `kind`.
    pub fn mark(&self, kind: &str) -> Option<&TableMark> {
        self.resumed
            .as_ref()
            .and_then(|(d, _)| d.tables.iter().find(|m| m.kind == kind))
    }
}

impl CheckpointArgs {
    /// Reads and checks `--resume` for a run of `scene` (fidelity `fidelity`, duration
    /// `duration` [s]) whose tables are `tables` (kind, given): everything wrong is refused here,
    /// before any work.
    pub fn open(
        &self,
        scene: &Scene,
        fidelity: Option<Fidelity>,
        duration: f64,
        tables: &[(&str, bool)],
    ) -> Result<Checkpointing> {
        if let Some(e) = self.checkpoint_every
            && !(e.is_finite() && e > 0.0 && e <= 1e9)
        {
            return Err(Error::invalid(
                "--checkpoint-every",
                e,
                "a simulated time > 0 and at most 1e9 s",
            ));
        }
        let resumed = match &self.resume {
            None => None,
            Some(path) => Some(read(path, scene, fidelity, duration, tables)?),
        };
        Ok(Checkpointing {
            path: self.checkpoint.clone(),
            every: self.checkpoint_every,
            resumed,
        })
    }
}

/// The checkpoint at `path`, refused (exit 2, with the reason) if it cannot be resumed by this
/// run: not a whole checkpoint of this version ([`checkpoint::read`]), another scene or flags
/// that change the physics, a time past the duration, or other tables than the run's.
pub fn read(
    path: &Path,
    scene: &Scene,
    fidelity: Option<Fidelity>,
    duration: f64,
    tables: &[(&str, bool)],
) -> Result<(Description, Snapshot)> {
    let refuse = |why: String| {
        Error::invalid(
            "--resume",
            path.display(),
            &format!("a checkpoint this run can resume ({why})"),
        )
    };
    let Checkpoint { description, world } = checkpoint::read(path)?;
    let snapshot = Snapshot::from_bytes(&world).map_err(|e| refuse(e.0))?;
    let opts = RunOptions {
        fidelity,
        ..RunOptions::default()
    };
    let identity = Identity::of(scene, &opts)?;
    if let Some(e) = snapshot.mismatch(&identity) {
        return Err(refuse(e.0));
    }
    if description.identity != snapshot.identity {
        return Err(refuse("its description and its state disagree".into()));
    }
    if snapshot.t > duration + 1e-9 {
        return Err(refuse(format!(
            "it stands at t = {} s, past this run's duration of {duration} s",
            snapshot.t
        )));
    }
    if snapshot.t >= duration - 1e-9 {
        return Err(refuse(format!(
            "its run is complete: it stands at the end, t = {} s; a longer --duration extends it",
            snapshot.t
        )));
    }
    for (kind, given) in tables {
        let had = description.tables.iter().any(|m| m.kind == *kind);
        let flag = TABLES.iter().find(|(k, _)| k == kind).map_or("", |t| t.1);
        if had != *given {
            return Err(refuse(if had {
                format!(
                    "its run wrote the {kind} table, which this run does not ({flag} or the \
                     scene's output.{kind}): give it to go on writing it"
                )
            } else {
                format!(
                    "its run wrote no {kind} table; this run asks for one ({flag}), which would \
                     miss the rows before the checkpoint"
                )
            }));
        }
    }
    Ok((description, snapshot))
}

/// What a checkpoint takes of the command line's outputs.
pub trait Outputs {
    /// Flushes and syncs every table, renames those still under temporary names into place,
    /// and returns their marks.
    fn mark_tables(&mut self) -> Result<Vec<TableMark>>;
    /// Cuts every table back to the marks of the last checkpoint (after a failure).
    fn cut_tables(&mut self, marks: &[TableMark]);
    /// What the figures keep, as JSON.
    fn figures(&self) -> serde_json::Value;
    /// Closes the recording's segment at simulated time `t` [s] (spheres of `radii` [m] then),
    /// renames it into place and, unless `last`, opens the next one; the recording's mark.
    fn cut_recording(&mut self, t: f64, radii: &[f64], last: bool)
    -> Result<Option<RecordingMark>>;
    /// The observers of the run.
    fn observers(&mut self) -> Vec<&mut dyn Observer>;
}

/// Runs `scene` (or resumes it) to its end or a stop, writing checkpoints as `ck` asks; the
/// summary covers the whole run.
pub fn drive(
    scene: &Scene,
    opts: &RunOptions,
    ck: &mut Checkpointing,
    outputs: &mut dyn Outputs,
) -> Result<RunSummary> {
    let mut marks: Vec<TableMark> = ck
        .resumed
        .as_ref()
        .map(|(d, _)| d.tables.clone())
        .unwrap_or_default();
    let result = drive_inner(scene, opts, ck, outputs, &mut marks);
    if result.is_err() && ck.active() {
        // The tables as the last checkpoint left them: what is complete stays complete.
        outputs.cut_tables(&marks);
    }
    result
}

fn drive_inner(
    scene: &Scene,
    opts: &RunOptions,
    ck: &mut Checkpointing,
    outputs: &mut dyn Outputs,
    marks: &mut Vec<TableMark>,
) -> Result<RunSummary> {
    let mut world = match ck.resumed.take() {
        Some((_, snapshot)) => World::restore(scene, opts, snapshot)?,
        None => World::new(scene, opts)?,
    };
    let stop = opts.interrupt.as_deref();
    let interrupted = loop {
        let until = ck.every.map_or(f64::INFINITY, |e| world.next_checkpoint(e));
        let stopped = world.run_until(until, &mut outputs.observers(), stop)?;
        if stopped {
            break true;
        }
        if world.is_finished() {
            break false;
        }
        if let Some(path) = &ck.path {
            *marks = save(path, State::of(&world)?, outputs, false)?;
        }
    };
    let Some(path) = &ck.path else {
        return world.finish(&mut outputs.observers(), interrupted);
    };
    let state = State::of(&world)?;
    if interrupted {
        *marks = save(path, state, outputs, true)?;
        // The run goes on from here: no extra final sample where it stopped.
        return world.finish(&mut (), true);
    }
    // At the end: the final sample first, into the last segment of the recording.
    let summary = world.finish(&mut outputs.observers(), false)?;
    *marks = save(path, state, outputs, true)?;
    Ok(summary)
}

/// The world's part of a checkpoint.
struct State {
    bytes: Vec<u8>,
    identity: Identity,
    t: f64,
    complete: bool,
    radii: Vec<f64>,
    /// When the checkpoint began (its cost is reported).
    started: std::time::Instant,
}

impl State {
    fn of(world: &World) -> Result<State> {
        let started = std::time::Instant::now();
        let snapshot = world.snapshot()?;
        Ok(State {
            bytes: snapshot.to_bytes()?,
            identity: snapshot.identity.clone(),
            t: snapshot.t,
            complete: world.is_finished(),
            radii: world.radii().to_vec(),
            started,
        })
    }
}

/// Writes a checkpoint of the world's `state` and the outputs to `path`; the tables' marks.
/// `last`: the run ends or stops here (its recording is closed, not continued).
fn save(
    path: &Path,
    state: State,
    outputs: &mut dyn Outputs,
    last: bool,
) -> Result<Vec<TableMark>> {
    let tables = outputs.mark_tables()?;
    let recording = outputs.cut_recording(state.t, &state.radii, last)?;
    let started = state.started;
    let description = Description {
        tool_version: checkpoint::TOOL_VERSION.to_string(),
        identity: state.identity,
        t: state.t,
        complete: state.complete,
        tables: tables.clone(),
        recording,
        figures: outputs.figures(),
    };
    checkpoint::write(path, &description, &state.bytes)?;
    let size = std::fs::metadata(path).map_or(0, |m| m.len());
    super::say::err!(
        "checkpoint {} at t = {:.3} s: {:.1} kB in {:.3} s",
        path.display(),
        state.t,
        size as f64 / 1e3,
        started.elapsed().as_secs_f64()
    );
    Ok(tables)
}
