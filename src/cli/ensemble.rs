//! `ensemble` and `merge`: a plan's members run shard by shard into one directory, each member
//! whole or not at all, then merged into one table.
//!
//! Layout of an ensemble directory:
//!
//! - `plan.json`: the plan as expanded (members, their parameters, seeds and scene hashes).
//! - `members/NNNNN/`: one complete member: `scene.toml` (the member's scene), `tracks.csv`,
//!   `impacts.csv`, `deaths.csv`, `summary.json` (the run's summary and track statistics, with
//!   nothing that depends on the machine) and, written last, `member.json` (the manifest row:
//!   member, parameters, seed, scene hash, crate version, status, wall time, and the size and
//!   SHA-256 of every other file: what makes the member complete, `ensemble::member_state`).
//! - `members/.NNNNN.lock`: the lock of a member being run, held by the one process running it
//!   (so that concurrent runs of the same or overlapping shards run each member once) and removed
//!   by it; one left by a killed process is not held and is taken over by the next run.
//! - `members/.NNNNN.resume`: a member being run, renamed to `NNNNN` when complete. A signal
//!   stops it with its `checkpoint` (and `--checkpoint-every` writes one as it goes): the next
//!   run of the member goes on from there, bit for bit as an uninterrupted one, or starts it
//!   again if the checkpoint cannot be resumed (said on stderr).

use super::print;
use super::shared::{CacheDirFlag, JsonFlag, YesFlag};
use leidenfrost::error::{Error, Result};
use leidenfrost::output::checkpoint;
use leidenfrost::output::files::Outputs;
use leidenfrost::output::table::CsvStream;
use leidenfrost::tracks::StatsOptions;
use leidenfrost::world::ensemble::{
    self, MEMBER_FILES, Manifest, Member, MemberState, Plan, PlanFile, PlanRecord, SUMMARY_COLUMNS,
    Shard, TRACK_COLUMNS, TrackColumns,
};
use leidenfrost::world::sim::{
    self, DeathRow, ImpactRow, Observer, RunOptions, TrackRow, TrackSampler,
};
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// Version written into every member's manifest; `merge` refuses a mix.
const VERSION: &str = env!("CARGO_PKG_VERSION");

#[derive(clap::Args)]
pub struct EnsembleArgs {
    /// Plan file (TOML): `scene`, `[set]`, `[grid]` or `[[members]]`, `replicates`, `seed`;
    /// see docs/reference/scenes.md.
    plan: PathBuf,
    /// Ensemble directory (created if missing); members go to DIR/members/NNNNN.
    #[arg(long)]
    out: PathBuf,
    /// Run only the members whose id mod N is K. Left out: from SLURM_ARRAY_TASK_ID and
    /// SLURM_ARRAY_TASK_COUNT when both are set (an array job of N tasks numbered 0..N-1),
    /// else every member.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Print the members and their status in DIR; run nothing.
    #[arg(long)]
    list: bool,
    /// Worker threads of each member's run (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Simulated time between checkpoints of each member's run [s] (default: a checkpoint only
    /// when a signal stops it); a stopped member resumes from its last one.
    #[arg(long)]
    checkpoint_every: Option<f64>,
    #[command(flatten)]
    cache_dir: CacheDirFlag,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

/// The name of a member's state in `--list`.
fn state_name(s: &MemberState) -> &'static str {
    match s {
        MemberState::Complete(_) => "complete",
        MemberState::Pending => "pending",
        MemberState::Foreign(_) => "foreign",
        MemberState::Corrupt(_) => "corrupt",
    }
}

fn members_dir(out: &Path) -> PathBuf {
    out.join("members")
}

/// The state of `member` in the ensemble directory `out`.
fn status(out: &Path, member: &Member) -> MemberState {
    ensemble::member_state(&members_dir(out), member.id, &member.scene_sha256)
}

/// Holds a member's lock file, `members/.NNNNN.lock`, locked (`flock` on Unix) by the one
/// process that runs the member; removed, still locked, when dropped. A process that dies
/// releases the lock with it, so a lock file left behind is not held: the next run of the member
/// takes it over (and removes it when done).
struct MemberLock {
    path: PathBuf,
    _file: std::fs::File,
}

impl Drop for MemberLock {
    fn drop(&mut self) {
        // Removed while still held: a process that opened it meanwhile sees, once it holds the
        // lock, that the path names another file (or none) and opens the path again.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// A member's lock: held by this process, or by another one (its process id, as it wrote it).
enum Lock {
    Held(MemberLock),
    Busy(String),
}

/// Takes the lock of member `id` in `members` without waiting.
fn lock_member(members: &Path, id: usize) -> Result<Lock> {
    use std::io::Write;
    let path = members.join(format!(".{}.lock", ensemble::member_dir_name(id)));
    loop {
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| Error::io(&path, e))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&path).unwrap_or_default();
                return Ok(Lock::Busy(holder.trim().to_string()));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(&path, e)),
        }
        // Its last holder may have removed the file between our open and our lock: then this
        // lock is of a file nobody else will open; take the one at the path now.
        if same_file(&file, &path) {
            file.set_len(0).map_err(|e| Error::io(&path, e))?;
            write!(file, "{}", std::process::id()).map_err(|e| Error::io(&path, e))?;
            return Ok(Lock::Held(MemberLock { path, _file: file }));
        }
    }
}

/// Whether the open `file` is the file now at `path`.
fn same_file(file: &std::fs::File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        // A file open here cannot be removed by another process.
        let _ = file;
        path.exists()
    }
}

/// Removes what killed runs of member `id` left in `members` (`.NNNNN.<pid>-<n>.partial`),
/// whatever their process: called with the member's lock held, so no live run is writing one.
fn remove_partials(members: &Path, id: usize) {
    let prefix = format!(".{}.", ensemble::member_dir_name(id));
    let Ok(entries) = std::fs::read_dir(members) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(&prefix) && name.contains(".partial") {
            let p = e.path();
            if p.is_dir() {
                let _ = std::fs::remove_dir_all(&p);
            } else {
                let _ = std::fs::remove_file(&p);
            }
        }
    }
}

/// Whether `name` (an entry of `members/`) is a member's lock or partial directory.
fn is_bookkeeping(name: &str) -> bool {
    name.starts_with('.')
        && (name.ends_with(".partial") || name.ends_with(".lock") || name.ends_with(".resume"))
}

/// A member's tables and track sampler, written in its resume directory as it runs.
struct MemberOutputs {
    tracks: CsvStream<TrackRow>,
    impacts: CsvStream<ImpactRow>,
    deaths: CsvStream<DeathRow>,
    sampler: TrackSampler,
}

impl MemberOutputs {
    /// The member's outputs from its start.
    fn create(m: &Member, dir: &Path) -> Result<MemberOutputs> {
        Ok(MemberOutputs {
            tracks: CsvStream::create_marked(&dir.join("tracks.csv"))?,
            impacts: CsvStream::create_marked(&dir.join("impacts.csv"))?,
            deaths: CsvStream::create_marked(&dir.join("deaths.csv"))?,
            sampler: TrackSampler::new(1.0 / m.scene.output.track_interval),
        })
    }
}

/// The member's outputs and checkpoint as a stopped run of it left them in `dir`, if it left a
/// checkpoint at `path`; an error if they cannot be resumed.
fn resume_member(
    m: &Member,
    dir: &Path,
    path: &Path,
    opts: &RunOptions,
) -> Result<Option<(MemberOutputs, (checkpoint::Description, sim::Snapshot))>> {
    if !path.exists() {
        return Ok(None);
    }
    let tables = [("tracks", true), ("impacts", true), ("deaths", true)];
    let (d, snapshot) =
        super::resume::read(path, &m.scene, opts.fidelity, m.scene.duration, &tables)?;
    let table = |kind: &str| {
        d.tables
            .iter()
            .find(|t| t.kind == kind)
            .ok_or_else(|| Error::Internal(format!("no {kind} table in the checkpoint")))
    };
    let sampler = serde_json::from_value(d.figures["sampler"].clone())
        .map_err(|e| Error::Internal(format!("the checkpoint's track sampler: {e}")))?;
    let outputs = MemberOutputs {
        tracks: CsvStream::resume(&dir.join("tracks.csv"), "tracks.csv", table("tracks")?)?,
        impacts: CsvStream::resume(&dir.join("impacts.csv"), "impacts.csv", table("impacts")?)?,
        deaths: CsvStream::resume(&dir.join("deaths.csv"), "deaths.csv", table("deaths")?)?,
        sampler,
    };
    Ok(Some((outputs, (d, snapshot))))
}

impl super::resume::Outputs for MemberOutputs {
    fn mark_tables(&mut self) -> Result<Vec<checkpoint::TableMark>> {
        Ok(vec![
            self.tracks.mark("tracks")?,
            self.impacts.mark("impacts")?,
            self.deaths.mark("deaths")?,
        ])
    }

    fn cut_tables(&mut self, marks: &[checkpoint::TableMark]) {
        for m in marks {
            match m.kind.as_str() {
                "tracks" => self.tracks.cut_to(m),
                "impacts" => self.impacts.cut_to(m),
                "deaths" => self.deaths.cut_to(m),
                _ => {}
            }
        }
    }

    fn figures(&self) -> Value {
        json!({ "sampler": self.sampler })
    }

    fn cut_recording(
        &mut self,
        _t: f64,
        _radii: &[f64],
        _last: bool,
    ) -> Result<Option<checkpoint::RecordingMark>> {
        Ok(None)
    }

    fn observers(&mut self) -> Vec<&mut dyn Observer> {
        vec![
            &mut self.tracks,
            &mut self.impacts,
            &mut self.deaths,
            &mut self.sampler,
        ]
    }
}

/// A member's checkpoint, in its resume directory.
const MEMBER_CHECKPOINT: &str = "checkpoint";

/// How members run: the world's options and the checkpoints' interval [s].
struct MemberOptions {
    run: RunOptions,
    checkpoint_every: Option<f64>,
}

/// What a run of a shard did, for its report.
#[derive(Default)]
struct Report {
    /// Members this process ran.
    ran: Vec<usize>,
    /// Members complete before it started.
    skipped: Vec<usize>,
    /// Members another process (running the same members at the same time) completed.
    elsewhere: Vec<usize>,
    /// Whether a signal stopped it.
    interrupted: bool,
}

#[allow(
    clippy::too_many_lines,
    reason = "the command's order is its contract: flags, plan, listing, shard, members under their locks, report"
)]
pub fn ensemble(a: EnsembleArgs) -> Result<()> {
    let threads = a.threads.unwrap_or(0);
    sim::check_threads(threads)?;
    if let Some(e) = a.checkpoint_every
        && !(e.is_finite() && e > 0.0 && e <= 1e9)
    {
        return Err(Error::invalid(
            "--checkpoint-every",
            e,
            "a simulated time > 0 and at most 1e9 s",
        ));
    }
    let plan = ensemble::load_plan(&a.plan)?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s, "--shard")?,
        None => Shard::from_slurm_env()?.unwrap_or(Shard::ALL),
    };
    leidenfrost::output::files::check_directory("--out", &a.out)?;
    if a.list {
        let statuses: Vec<MemberState> = plan.members.iter().map(|m| status(&a.out, m)).collect();
        return list(&a, &plan, &statuses);
    }
    let cache_dir = a.cache_dir.dir()?;
    let mine: Vec<&Member> = plan.members.iter().filter(|m| shard.holds(m.id)).collect();
    let statuses: Vec<MemberState> = mine.iter().map(|m| status(&a.out, m)).collect();
    // Each member's stepping, and each response map to build once.
    let estimate = leidenfrost::world::cost::runs(
        mine.iter()
            .zip(&statuses)
            .filter(|(_, s)| !matches!(s, MemberState::Complete(_)))
            .map(|(m, _)| (&m.scene, m.scene.fidelity, m.scene.duration, 1.0)),
        Some(&cache_dir),
    );
    super::confirm("the shard's members", estimate, a.yes.yes)?;
    // The expanded plan goes to DIR/plan.json: never over the plan or its scene.
    let plan_path = a.out.join("plan.json");
    let mut plan_out = Outputs::with_inputs([a.plan.as_path(), plan.scene_path.as_path()]);
    if a.out.is_dir() {
        // (A directory still to be created holds no input.)
        plan_out.check("--out", &plan_path)?;
    }
    // Refuse before any work: a member of another plan or a corrupt one would be overwritten
    // or merged wrongly.
    for s in &statuses {
        refuse_unusable(&a.out, s)?;
    }
    let plan_text = PlanFile::of(&plan, VERSION).to_text();
    if plan_text.len() as u64 > ensemble::MAX_PLAN_JSON {
        return Err(Error::invalid(
            &a.plan.display().to_string(),
            format!("a plan.json of {} bytes", plan_text.len()),
            &format!(
                "a plan whose expansion (DIR/plan.json, which merge reads back) is at most {} \
                 bytes: fewer members or shorter values",
                ensemble::MAX_PLAN_JSON
            ),
        ));
    }
    let members = members_dir(&a.out);
    std::fs::create_dir_all(&members).map_err(|e| Error::io(&members, e))?;
    plan_out.write(&plan_path, |tmp| {
        std::fs::write(tmp, &plan_text).map_err(|e| Error::io(tmp, e))
    })?;
    plan_out.commit()?;
    let interrupt = super::progress::interrupt_flag();
    let opts = RunOptions {
        fidelity: None,
        duration: None,
        interrupt: Some(interrupt.clone()),
        threads,
        cache_dir: Some(cache_dir),
    };
    let started = Instant::now();
    let opts = MemberOptions {
        run: opts,
        checkpoint_every: a.checkpoint_every,
    };
    let report = run_members(&a.out, &members, &mine, &statuses, &opts, &interrupt)?;
    let wall = started.elapsed().as_secs_f64();
    let done: std::collections::BTreeSet<usize> = report
        .ran
        .iter()
        .chain(&report.skipped)
        .chain(&report.elsewhere)
        .copied()
        .collect();
    let pending: Vec<usize> = mine
        .iter()
        .map(|m| m.id)
        .filter(|id| !done.contains(id))
        .collect();
    if report.interrupted {
        super::say::err!(
            "interrupted: {} members run, {} were complete, {} not complete {:?}; run the same \
             command again to resume",
            report.ran.len(),
            report.skipped.len() + report.elsewhere.len(),
            pending.len(),
            pending
        );
    }
    let Report {
        ran,
        skipped,
        elsewhere,
        interrupted,
    } = report;
    print(
        a.json.json,
        json!({
            "shard": shard,
            "members": plan.members.len(),
            "ran": ran,
            "skipped": skipped,
            "run_elsewhere": elsewhere,
            "pending": pending,
            "interrupted": interrupted,
            "wall_seconds": wall,
        }),
        || {
            let mut t = format!(
                "shard {shard} of {} members: ran {} ({:?}), skipped {} complete",
                plan.members.len(),
                ran.len(),
                ran,
                skipped.len()
            );
            if !elsewhere.is_empty() {
                t += &format!(
                    ", {} run by another process ({elsewhere:?})",
                    elsewhere.len()
                );
            }
            if interrupted {
                t += &format!(
                    ", interrupted with {} not complete ({pending:?})",
                    pending.len()
                );
            }
            t + &format!(", in {wall:.2} s")
        },
    )?;
    Ok(())
}

/// Runs the members `mine` (their states `statuses`) of the ensemble directory `out` (its
/// `members` directory) that are not complete, each under its lock; those another process holds
/// are left to it and waited for (then run here if it let them go incomplete). Stops at a
/// signal (`interrupt`).
fn run_members(
    out: &Path,
    members: &Path,
    mine: &[&Member],
    statuses: &[MemberState],
    opts: &MemberOptions,
    interrupt: &std::sync::atomic::AtomicBool,
) -> Result<Report> {
    let mut report = Report::default();
    // Members another process holds: left to it, then waited for.
    let mut busy = Vec::new();
    for (m, s) in mine.iter().zip(statuses) {
        if interrupt.load(Ordering::SeqCst) {
            report.interrupted = true;
            break;
        }
        if matches!(s, MemberState::Complete(_)) {
            report.skipped.push(m.id);
            continue;
        }
        match lock_member(members, m.id)? {
            Lock::Held(lock) => run_locked(out, m, lock, opts, &mut report)?,
            Lock::Busy(holder) => {
                super::say::err!(
                    "member {} is being run by another process ({}); left to it",
                    m.id,
                    if holder.is_empty() {
                        "process id not known yet".to_string()
                    } else {
                        format!("process {holder}")
                    }
                );
                busy.push(*m);
            }
        }
        if report.interrupted {
            break;
        }
    }
    // Wait for the members other processes are running: once one is let go, it is complete
    // (or, if that process died or was stopped, run here).
    if !busy.is_empty() && !report.interrupted {
        super::say::err!(
            "waiting for {} members run by other processes: {:?}",
            busy.len(),
            busy.iter().map(|m| m.id).collect::<Vec<_>>()
        );
    }
    for m in busy {
        if report.interrupted {
            break;
        }
        loop {
            if interrupt.load(Ordering::SeqCst) {
                report.interrupted = true;
                break;
            }
            match lock_member(members, m.id)? {
                Lock::Held(lock) => {
                    run_locked(out, m, lock, opts, &mut report)?;
                    break;
                }
                Lock::Busy(_) => std::thread::sleep(Duration::from_millis(100)),
            }
        }
    }
    Ok(report)
}

/// Refuses a member of another plan or a corrupt one (bad input: the directory is not this
/// plan's, or a member in it was changed).
fn refuse_unusable(out: &Path, s: &MemberState) -> Result<()> {
    match s {
        MemberState::Foreign(why) => Err(Error::invalid(
            "--out",
            out.display(),
            &format!(
                "a directory of this plan's members ({why}; the plan changed: use a new --out \
                 directory)"
            ),
        )),
        MemberState::Corrupt(why) => Err(Error::invalid(
            "--out",
            out.display(),
            &format!(
                "a directory of complete members ({why}; remove that member's directory to have \
                 it run again)"
            ),
        )),
        _ => Ok(()),
    }
}

/// Runs member `m` into `out`, holding its `lock`: unless another process completed it
/// meanwhile (looked at again, under the lock). Interrupted, it leaves nothing and says so in
/// `report`.
fn run_locked(
    out: &Path,
    m: &Member,
    lock: MemberLock,
    opts: &MemberOptions,
    report: &mut Report,
) -> Result<()> {
    let s = status(out, m);
    refuse_unusable(out, &s)?;
    if matches!(s, MemberState::Complete(_)) {
        report.elsewhere.push(m.id);
        return Ok(());
    }
    let members = members_dir(out);
    remove_partials(&members, m.id);
    let target = members.join(ensemble::member_dir_name(m.id));
    let mut staged = Outputs::new();
    staged.check_new_dir("member directory", &target)?;
    // Run in its resume directory, kept with its checkpoint when a signal stops it.
    let tmp = members.join(format!(".{}.resume", ensemble::member_dir_name(m.id)));
    std::fs::create_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
    let t0 = Instant::now();
    let ran = run_member(m, &tmp, opts);
    if !tmp.join(MEMBER_CHECKPOINT).exists() && !matches!(ran, Ok(true)) {
        // Stopped or failed before its first checkpoint: nothing to go on from.
        let _ = std::fs::remove_dir_all(&tmp);
    }
    if !ran? {
        // Interrupted (the exit code says so): the member goes on from its checkpoint.
        super::say::err!(
            "interrupted during member {}; {}",
            m.id,
            if tmp.exists() {
                "its next run resumes from its checkpoint"
            } else {
                "stopped before its first step, it starts again next time"
            }
        );
        report.interrupted = true;
        return Ok(());
    }
    let checkpoint = tmp.join(MEMBER_CHECKPOINT);
    if checkpoint.exists() {
        std::fs::remove_file(&checkpoint).map_err(|e| Error::io(&checkpoint, e))?;
    }
    let mut files = BTreeMap::new();
    for name in MEMBER_FILES {
        let path = tmp.join(name);
        let record = ensemble::file_record(&path).map_err(|e| Error::io(&path, e))?;
        files.insert(name.to_string(), record);
    }
    let manifest = Manifest {
        member: m.id,
        point: m.point,
        replicate: m.replicate,
        params: ensemble::params_of(m),
        seed: m.seed,
        scene_sha256: m.scene_sha256.clone(),
        version: VERSION.to_string(),
        status: "complete".to_string(),
        wall_seconds: t0.elapsed().as_secs_f64(),
        files,
    };
    write_text(&tmp.join("member.json"), &manifest.to_text())?;
    std::fs::rename(&tmp, &target).map_err(|e| Error::io(&target, e))?;
    leidenfrost::output::checkpoint::sync_directory(&target);
    drop(staged);
    drop(lock);
    report.ran.push(m.id);
    super::say::err!(
        "member {} complete ({:.2} s)",
        m.id,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}

/// Runs `m` into `dir`; false if the run was interrupted.
fn run_member(m: &Member, dir: &Path, opts: &MemberOptions) -> Result<bool> {
    std::fs::write(dir.join("scene.toml"), &m.scene_text)
        .map_err(|e| Error::io(dir.join("scene.toml"), e))?;
    let path = dir.join(MEMBER_CHECKPOINT);
    let mut ck = super::resume::Checkpointing {
        path: Some(path.clone()),
        every: opts.checkpoint_every,
        resumed: None,
    };
    let mut outputs = match resume_member(m, dir, &path, &opts.run) {
        Ok(Some((o, resumed))) => {
            super::say::err!(
                "member {}: resumed from its checkpoint at t = {:.3} s",
                m.id,
                resumed.0.t
            );
            ck.resumed = Some(resumed);
            o
        }
        Ok(None) => MemberOutputs::create(m, dir)?,
        Err(e) => {
            super::say::err!(
                "member {}: its checkpoint cannot be resumed ({e}); the member starts again",
                m.id
            );
            MemberOutputs::create(m, dir)?
        }
    };
    let summary = match super::resume::drive(&m.scene, &opts.run, &mut ck, &mut outputs) {
        // Stopped in the response map's build: interrupted before its first step.
        Err(Error::Interrupted(_)) => return Ok(false),
        r => r?,
    };
    let MemberOutputs {
        mut tracks,
        mut impacts,
        mut deaths,
        sampler,
    } = outputs;
    tracks.finish()?;
    impacts.finish()?;
    deaths.finish()?;
    if summary.interrupted {
        return Ok(false);
    }
    let stats = sampler.into_tracks().stats(
        &StatsOptions::new(m.scene.sphere.diameter, super::shared::arena_of(&m.scene)),
        "the member's tracks",
    );
    // Too short a run for track statistics: `tracks` is null.
    let tracks = stats.ok().map(|t| TrackColumns {
        msd_diffusion: t.msd.diffusion_coefficient,
        msd_short_exponent: t.msd.short_exponent,
        msd_long_exponent: t.msd.long_exponent,
        persistence_time: t.vacf.persistence_time,
        green_kubo_diffusion: Some(t.vacf.green_kubo_diffusion),
        speed_mean: Some(t.speed.mean),
        speed_median: Some(t.speed.median),
        speed_p95: Some(t.speed.p95),
        contact_rate: Some(t.contact_rate),
        wall_fraction: t.wall_fraction,
    });
    write_text(
        &dir.join("summary.json"),
        &ensemble::summary_text(&summary, tracks),
    )?;
    Ok(true)
}

fn list(a: &EnsembleArgs, plan: &Plan, statuses: &[MemberState]) -> Result<()> {
    let rows: Vec<Value> = plan
        .members
        .iter()
        .zip(statuses)
        .map(|(m, s)| {
            let mut row = json!({
                "member": m.id,
                "point": m.point,
                "replicate": m.replicate,
                "params": ensemble::params_of(m),
                "seed": m.seed,
                "status": state_name(s),
            });
            if let MemberState::Foreign(why) | MemberState::Corrupt(why) = s {
                row["problem"] = json!(why);
            }
            row
        })
        .collect();
    let done = statuses
        .iter()
        .filter(|s| matches!(s, MemberState::Complete(_)))
        .count();
    print(
        a.json.json,
        json!({ "members": rows, "complete": done }),
        || {
            let mut t = format!("member point replicate status   {}\n", plan.axes.join(" "));
            for (m, s) in plan.members.iter().zip(statuses) {
                let vals: Vec<String> = m.params.iter().map(|(_, v)| cell(v)).collect();
                t += &format!(
                    "{:6} {:5} {:9} {:8} {}\n",
                    m.id,
                    m.point,
                    m.replicate,
                    state_name(s),
                    vals.join(" ")
                );
            }
            t + &format!("{done} of {} complete", plan.members.len())
        },
    )?;
    Ok(())
}

/// A TOML value as a table cell: strings bare, everything else as TOML writes it.
fn cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

#[derive(clap::Args)]
pub struct MergeArgs {
    /// Ensemble directory (of `leidenfrost ensemble --out`).
    dir: PathBuf,
    /// The table of members (default DIR/merged.csv); the per-point table goes beside it,
    /// named with `_points` (DIR/merged_points.csv).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Merge members of different crate versions.
    #[arg(long)]
    allow_mixed_versions: bool,
    #[command(flatten)]
    json: JsonFlag,
}

pub fn merge(a: MergeArgs) -> Result<()> {
    let bad = |why: String| Error::invalid("DIR", a.dir.display(), &why);
    // Outputs first, before any reading: never over the plan or a member's file.
    let table = a.out.clone().unwrap_or_else(|| a.dir.join("merged.csv"));
    let points_table = {
        let stem = table
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        table.with_file_name(format!("{stem}_points.csv"))
    };
    let mut out = Outputs::with_inputs([
        a.dir.join("plan.json").as_path(),
        members_dir(&a.dir).as_path(),
    ]);
    let flag = if a.out.is_some() { "--out" } else { "DIR" };
    out.check(flag, &table)?;
    out.check(&format!("{flag} (points)"), &points_table)?;
    let plan = PlanRecord::read(&a.dir.join("plan.json"))
        .map_err(|why| bad(format!("an ensemble directory with its plan.json ({why})")))?;
    let axes = &plan.axes;
    let planned = plan.scene_sha256.len();
    let (rows, versions) = read_members(&a.dir, &plan, &bad)?;
    if versions.len() > 1 && !a.allow_mixed_versions {
        return Err(bad(format!(
            "members of one crate version (found {versions:?}; --allow-mixed-versions merges \
             them anyway)"
        )));
    }
    let merged: std::collections::BTreeSet<usize> = rows.iter().map(|(id, _)| *id).collect();
    let missing: Vec<usize> = (0..planned).filter(|i| !merged.contains(i)).collect();
    if !missing.is_empty() {
        super::say::err!(
            "warning: {} of {} members are not complete and not merged: {:?}",
            missing.len(),
            planned,
            missing
        );
    }
    // Per parameter point: mean and standard error over its members of every numeric column.
    let numeric: Vec<String> = SUMMARY_COLUMNS
        .iter()
        .map(|s| s.to_string())
        .chain(TRACK_COLUMNS.iter().map(|k| format!("tracks.{k}")))
        .collect();
    let point_axes: Vec<&String> = axes.iter().filter(|k| *k != "seed").collect();
    let point_rows = point_rows(&rows, &point_axes, &numeric);
    let member_rows: Vec<Row> = rows.into_iter().map(|(_, r)| r).collect();
    let member_header = member_header(axes);
    let point_header = point_header(&point_axes, &numeric);
    out.write(&table, |tmp| write_table(tmp, &member_header, &member_rows))?;
    out.write(&points_table, |tmp| {
        write_table(tmp, &point_header, &point_rows)
    })?;
    out.commit()?;
    print(
        a.json.json,
        json!({
            "members": member_rows.iter().map(row_json).collect::<Vec<_>>(),
            "points": point_rows.iter().map(row_json).collect::<Vec<_>>(),
            "missing": missing,
            "table": table.display().to_string(),
            "points_table": points_table.display().to_string(),
        }),
        || {
            format!(
                "merged {} of {} members ({} points) into {} and {}{}",
                member_rows.len(),
                planned,
                point_rows.len(),
                table.display(),
                points_table.display(),
                if missing.is_empty() {
                    String::new()
                } else {
                    format!("; not complete: {missing:?}")
                }
            )
        },
    )?;
    Ok(())
}

/// The rows of the complete members in the ensemble directory `dir` of `plan`, by id, and how
/// many members each crate version ran; a member of another plan, a corrupt one or a stray entry
/// of `members/` is refused (`bad` says why).
fn read_members(
    dir: &Path,
    plan: &PlanRecord,
    bad: &dyn Fn(String) -> Error,
) -> Result<MemberRows> {
    let axes = &plan.axes;
    let planned = plan.scene_sha256.len();
    let members = members_dir(dir);
    // Every entry of members/ must be one of the plan's members, a lock or a partial one.
    let mut found = BTreeMap::new();
    if let Ok(entries) = std::fs::read_dir(&members) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if is_bookkeeping(&name) {
                continue;
            }
            let id = name
                .parse::<usize>()
                .ok()
                .filter(|&id| id < planned && ensemble::member_dir_name(id) == name)
                .ok_or_else(|| {
                    bad(format!(
                        "members of its plan only ({} is not one of the plan's {planned} members)",
                        e.path().display(),
                    ))
                })?;
            found.insert(id, e.path());
        }
    }
    let mut rows: Vec<(usize, Row)> = Vec::new();
    let mut versions = BTreeMap::<String, usize>::new();
    for &id in found.keys() {
        // The same definition of complete as `ensemble`'s: the manifest, the summary's numbers
        // and every file's size and SHA-256.
        let (manifest, summary) = match ensemble::member_state(&members, id, &plan.scene_sha256[id])
        {
            MemberState::Complete(c) => *c,
            MemberState::Foreign(why) => {
                return Err(bad(format!(
                    "members of its plan only (foreign member: {why})"
                )));
            }
            MemberState::Corrupt(why) => {
                return Err(bad(format!("complete members (corrupt member: {why})")));
            }
            // Gone since it was listed (removed meanwhile): not complete.
            MemberState::Pending => continue,
        };
        *versions.entry(manifest.version.clone()).or_default() += 1;
        let mut row = Row::new();
        row.push(("member".into(), json!(manifest.member)));
        row.push(("point".into(), json!(manifest.point)));
        row.push(("replicate".into(), json!(manifest.replicate)));
        for k in axes {
            row.push((
                k.clone(),
                manifest.params.get(k).cloned().unwrap_or(Value::Null),
            ));
        }
        row.push(("version".into(), Value::String(manifest.version)));
        row.push(("wall_seconds".into(), json!(manifest.wall_seconds)));
        row.extend(summary.columns);
        rows.push((id, row));
    }
    Ok((rows, versions))
}

/// Per parameter point of `rows`: its `point_axes` values, its members, and the mean and
/// standard error over its members of every `numeric` column.
fn point_rows(rows: &[(usize, Row)], point_axes: &[&String], numeric: &[String]) -> Vec<Row> {
    let mut points: BTreeMap<u64, Vec<&Row>> = BTreeMap::new();
    for (_, r) in rows {
        let p = get(r, "point").as_u64().unwrap_or(0);
        points.entry(p).or_default().push(r);
    }
    points
        .iter()
        .map(|(p, rs)| {
            let mut row = Row::new();
            row.push(("point".into(), json!(p)));
            for k in point_axes {
                row.push(((*k).clone(), get(rs[0], k).clone()));
            }
            row.push(("members".into(), json!(rs.len())));
            for k in numeric {
                let v: Vec<f64> = rs.iter().filter_map(|r| get(r, k).as_f64()).collect();
                let n = v.len() as f64;
                let mean = (!v.is_empty()).then(|| v.iter().sum::<f64>() / n);
                let se = mean.filter(|_| v.len() > 1).map(|m| {
                    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
                });
                row.push((format!("{k}_mean"), json!(mean)));
                row.push((format!("{k}_se"), json!(se)));
            }
            row
        })
        .collect()
}

/// The complete members' rows, by id, and how many members each crate version ran.
type MemberRows = (Vec<(usize, Row)>, BTreeMap<String, usize>);

/// One table row: column names and values, in column order.
type Row = Vec<(String, Value)>;

fn get<'a>(row: &'a Row, key: &str) -> &'a Value {
    row.iter()
        .find(|(k, _)| k == key)
        .map_or(&Value::Null, |(_, v)| v)
}

fn row_json(row: &Row) -> Value {
    Value::Object(row.iter().cloned().collect::<Map<String, Value>>())
}

fn member_header(axes: &[String]) -> Vec<String> {
    ["member", "point", "replicate"]
        .iter()
        .map(|s| s.to_string())
        .chain(axes.iter().cloned())
        .chain(["version".to_string(), "wall_seconds".to_string()])
        .chain(SUMMARY_COLUMNS.iter().map(|s| s.to_string()))
        .chain(TRACK_COLUMNS.iter().map(|k| format!("tracks.{k}")))
        .collect()
}

fn point_header(axes: &[&String], numeric: &[String]) -> Vec<String> {
    ["point".to_string()]
        .into_iter()
        .chain(axes.iter().map(|s| s.to_string()))
        .chain(["members".to_string()])
        .chain(
            numeric
                .iter()
                .flat_map(|k| [format!("{k}_mean"), format!("{k}_se")]),
        )
        .collect()
}

/// Writes `rows` as CSV under `header` (also when there are no rows); JSON null is an empty
/// cell, strings are bare.
fn write_table(path: &Path, header: &[String], rows: &[Row]) -> Result<()> {
    let io = |e: csv::Error| Error::io(path, std::io::Error::other(e.to_string()));
    let mut w = csv::Writer::from_path(path).map_err(io)?;
    w.write_record(header).map_err(io)?;
    for r in rows {
        w.write_record(header.iter().map(|k| match get(r, k) {
            Value::Null => String::new(),
            Value::String(s) => s.clone(),
            other => other.to_string(),
        }))
        .map_err(io)?;
    }
    w.flush().map_err(|e| Error::io(path, e))
}
