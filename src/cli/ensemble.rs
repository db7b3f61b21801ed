//! `ensemble` and `merge`: a plan's members run shard by shard into one directory, each member
//! whole or not at all, then merged into one table.
//!
//! Layout of an ensemble directory:
//!
//! - `plan.json`: the plan as expanded (members, their parameters, seeds and scene hashes).
//! - `members/NNNNN/`: one complete member: `scene.toml` (the member's scene), `tracks.csv`,
//!   `impacts.csv`, `deaths.csv`, `summary.json` (the run's summary and track statistics, with
//!   nothing that depends on the machine) and, written last, `member.json` (the manifest row:
//!   member, parameters, seed, scene hash, crate version, status, wall time).
//! - `members/.NNNNN.<pid>-<n>.partial`: a member being run, renamed to `NNNNN` when complete;
//!   one left by a killed run is removed when the member is run again (`Outputs::check_new_dir`).

use super::print;
use leidenfrost::analysis::tracks::StatsOptions;
use leidenfrost::error::{Error, Result, check_count};
use leidenfrost::output::files::Outputs;
use leidenfrost::output::table::CsvStream;
use leidenfrost::world::ensemble::{self, Member, Plan, Shard};
use leidenfrost::world::sim::{
    self, DeathRow, ImpactRow, MAX_THREADS, Observer, RunOptions, TrackRow, TrackSampler,
};
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Version written into every member's manifest; `merge` refuses a mix.
const VERSION: &str = env!("CARGO_PKG_VERSION");

#[derive(clap::Args)]
pub struct EnsembleArgs {
    /// Plan file (TOML): `scene`, `[set]`, `[grid]` or `[[members]]`, `replicates`, `seed`;
    /// see scenes/README.md.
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
    /// Directory of the response maps' cache (as for `run`).
    #[arg(long)]
    cache_dir: Option<PathBuf>,
    /// Run even if the work is estimated above an hour of wall time (otherwise refused).
    #[arg(long)]
    yes: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// What a member directory holds when complete.
#[derive(Debug, PartialEq)]
enum Status {
    Complete(Value),
    Pending,
    /// Run from another scene than the plan's member (the plan changed).
    Foreign(String),
    Corrupt(String),
}

impl Status {
    fn name(&self) -> &'static str {
        match self {
            Status::Complete(_) => "complete",
            Status::Pending => "pending",
            Status::Foreign(_) => "foreign",
            Status::Corrupt(_) => "corrupt",
        }
    }
}

fn members_dir(out: &Path) -> PathBuf {
    out.join("members")
}

/// The status of `member` in the ensemble directory `out`.
fn status(out: &Path, member: &Member) -> Status {
    let dir = members_dir(out).join(ensemble::member_dir_name(member.id));
    if !dir.exists() {
        return Status::Pending;
    }
    let manifest = dir.join("member.json");
    let m = match read_json(&manifest) {
        Ok(m) => m,
        Err(why) => return Status::Corrupt(why),
    };
    match m.get("scene_sha256").and_then(Value::as_str) {
        Some(h) if h == member.scene_sha256 => {}
        Some(h) => {
            return Status::Foreign(format!(
                "{} was run from a scene with SHA-256 {h}, the plan's member {} has {}",
                dir.display(),
                member.id,
                member.scene_sha256
            ));
        }
        None => return Status::Corrupt(format!("{}: no scene_sha256", manifest.display())),
    }
    if m.get("status").and_then(Value::as_str) != Some("complete") {
        return Status::Corrupt(format!(
            "{}: status is not \"complete\"",
            manifest.display()
        ));
    }
    Status::Complete(m)
}

fn read_json(path: &Path) -> std::result::Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    match serde_json::from_str::<Value>(&text) {
        Ok(v @ Value::Object(_)) => Ok(v),
        Ok(_) => Err(format!("{}: not a JSON object", path.display())),
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}

fn params_json(m: &Member) -> Value {
    Value::Object(
        m.params
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::to_value(v).unwrap_or(Value::Null)))
            .collect(),
    )
}

/// `plan.json`: the expanded plan, the reference `merge` checks members against.
fn plan_json(plan: &Plan) -> Value {
    json!({
        "plan": plan.path.display().to_string(),
        "scene": plan.scene_path.display().to_string(),
        "version": VERSION,
        "axes": plan.axes,
        "points": plan.points,
        "members": plan.members.iter().map(member_json).collect::<Vec<_>>(),
    })
}

/// A member as `plan.json` and its manifest (`member.json`) describe it.
fn member_json(m: &Member) -> Value {
    json!({
        "member": m.id,
        "point": m.point,
        "replicate": m.replicate,
        "params": params_json(m),
        "seed": m.seed,
        "scene_sha256": m.scene_sha256,
    })
}

pub fn ensemble(a: EnsembleArgs) -> Result<()> {
    let plan = ensemble::load_plan(&a.plan)?;
    let threads = a.threads.unwrap_or(0);
    check_count("--threads", threads as u64, 0, MAX_THREADS)?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s, "--shard")?,
        None => Shard::from_slurm_env()?.unwrap_or(Shard::ALL),
    };
    leidenfrost::output::files::check_directory("--out", &a.out)?;
    let statuses: Vec<Status> = plan.members.iter().map(|m| status(&a.out, m)).collect();
    if a.list {
        return list(&a, &plan, &statuses);
    }
    let cache_dir = super::run::cache_dir(a.cache_dir.as_deref())?;
    // Each member's stepping, and each response map to build once.
    let estimate = leidenfrost::world::cost::runs(
        plan.members
            .iter()
            .zip(&statuses)
            .filter(|(m, s)| shard.holds(m.id) && !matches!(s, Status::Complete(_)))
            .map(|(m, _)| (&m.scene, m.scene.fidelity, m.scene.duration, 1.0)),
        Some(&cache_dir),
    );
    super::confirm("the shard's members", estimate, a.yes)?;
    // The expanded plan goes to DIR/plan.json: never over the plan or its scene.
    let plan_path = a.out.join("plan.json");
    let mut plan_out = Outputs::with_inputs([a.plan.as_path(), plan.scene_path.as_path()]);
    if a.out.is_dir() {
        // (A directory still to be created holds no input.)
        plan_out.check("--out", &plan_path)?;
    }
    // Refuse before any work: a member of another plan or a corrupt one would be overwritten
    // or merged wrongly.
    for (m, s) in plan.members.iter().zip(&statuses) {
        if !shard.holds(m.id) {
            continue;
        }
        match s {
            Status::Foreign(why) => {
                return Err(Error::invalid(
                    "--out",
                    a.out.display(),
                    &format!(
                        "a directory of this plan's members ({why}; the plan changed: use a \
                         new --out directory)"
                    ),
                ));
            }
            Status::Corrupt(why) => {
                return Err(Error::invalid(
                    "--out",
                    a.out.display(),
                    &format!(
                        "a directory of complete members ({why}; remove that member's directory \
                         to have it run again)"
                    ),
                ));
            }
            _ => {}
        }
    }
    let members = members_dir(&a.out);
    std::fs::create_dir_all(&members).map_err(|e| Error::io(&members, e))?;
    plan_out.write(&plan_path, |tmp| write_json(tmp, &plan_json(&plan)))?;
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
    let (mut ran, mut skipped) = (Vec::new(), Vec::new());
    for (m, s) in plan.members.iter().zip(&statuses) {
        if !shard.holds(m.id) {
            continue;
        }
        if matches!(s, Status::Complete(_)) {
            skipped.push(m.id);
            continue;
        }
        let target = members.join(ensemble::member_dir_name(m.id));
        let mut out = Outputs::new();
        // Also removes what a killed run of this member left (its process is gone).
        out.check_new_dir("member directory", &target)?;
        let tmp = out.reserve(&target);
        std::fs::create_dir(&tmp).map_err(|e| Error::io(&tmp, e))?;
        let t0 = Instant::now();
        let done = run_member(m, &tmp, &opts)?;
        if !done {
            // Interrupted (the exit code says so): the member is incomplete, and `out`, dropped,
            // removes it.
            super::say::err!(
                "interrupted during member {}: {} members run, {} were complete; run the same \
                 command again to resume",
                m.id,
                ran.len(),
                skipped.len()
            );
            break;
        }
        let mut manifest = member_json(m);
        manifest["version"] = json!(VERSION);
        manifest["status"] = json!("complete");
        manifest["wall_seconds"] = json!(t0.elapsed().as_secs_f64());
        write_json(&tmp.join("member.json"), &manifest)?;
        out.commit()?;
        ran.push(m.id);
        super::say::err!(
            "member {} complete ({:.2} s)",
            m.id,
            t0.elapsed().as_secs_f64()
        );
    }
    let wall = started.elapsed().as_secs_f64();
    print(
        a.json,
        json!({
            "shard": shard,
            "members": plan.members.len(),
            "ran": ran,
            "skipped": skipped,
            "wall_seconds": wall,
        }),
        || {
            format!(
                "shard {shard} of {} members: ran {} ({:?}), skipped {} complete, in {wall:.2} s",
                plan.members.len(),
                ran.len(),
                ran,
                skipped.len()
            )
        },
    )?;
    Ok(())
}

fn write_json(path: &Path, v: &Value) -> Result<()> {
    let text = serde_json::to_string_pretty(v).expect("JSON serialises") + "\n";
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}

/// Runs `m` into `dir`; false if the run was interrupted.
fn run_member(m: &Member, dir: &Path, opts: &RunOptions) -> Result<bool> {
    std::fs::write(dir.join("scene.toml"), &m.scene_text)
        .map_err(|e| Error::io(dir.join("scene.toml"), e))?;
    let mut tracks = CsvStream::<TrackRow>::create(&dir.join("tracks.csv"))?;
    let mut impacts = CsvStream::<ImpactRow>::create(&dir.join("impacts.csv"))?;
    let mut deaths = CsvStream::<DeathRow>::create(&dir.join("deaths.csv"))?;
    let mut sampler = TrackSampler::new(1.0 / m.scene.output.track_interval);
    let summary = {
        let mut observers: Vec<&mut dyn Observer> =
            vec![&mut tracks, &mut impacts, &mut deaths, &mut sampler];
        match sim::run(&m.scene, opts, &mut observers) {
            // Stopped in the response map's build: interrupted before its first step.
            Err(Error::Interrupted(_)) => return Ok(false),
            r => r?,
        }
    };
    tracks.finish()?;
    impacts.finish()?;
    deaths.finish()?;
    if summary.interrupted {
        return Ok(false);
    }
    let mut s = serde_json::to_value(&summary).expect("summary serialises");
    if let Value::Object(o) = &mut s {
        // Machine-dependent: kept in member.json only, so that outputs are reproducible.
        o.remove("wall_seconds");
        o.remove("realtime_factor");
        o.remove("chain_wall_seconds");
        let stats = sampler.into_tracks().stats(
            &StatsOptions::new(m.scene.sphere.diameter, super::tracks::arena_of(&m.scene)),
            "the member's tracks",
        );
        o.insert(
            "tracks".into(),
            match stats {
                Ok(t) => json!({
                    "msd_diffusion": t.msd.diffusion_coefficient,
                    "msd_short_exponent": t.msd.short_exponent,
                    "msd_long_exponent": t.msd.long_exponent,
                    "persistence_time": t.vacf.persistence_time,
                    "green_kubo_diffusion": t.vacf.green_kubo_diffusion,
                    "speed_mean": t.speed.mean,
                    "speed_median": t.speed.median,
                    "speed_p95": t.speed.p95,
                    "contact_rate": t.contact_rate,
                    "wall_fraction": t.wall_fraction,
                }),
                Err(_) => Value::Null,
            },
        );
    }
    write_json(&dir.join("summary.json"), &s)?;
    Ok(true)
}

fn list(a: &EnsembleArgs, plan: &Plan, statuses: &[Status]) -> Result<()> {
    let rows: Vec<Value> = plan
        .members
        .iter()
        .zip(statuses)
        .map(|(m, s)| {
            json!({
                "member": m.id,
                "point": m.point,
                "replicate": m.replicate,
                "params": params_json(m),
                "seed": m.seed,
                "status": s.name(),
            })
        })
        .collect();
    let done = statuses
        .iter()
        .filter(|s| matches!(s, Status::Complete(_)))
        .count();
    print(a.json, json!({ "members": rows, "complete": done }), || {
        let mut t = format!("member point replicate status   {}\n", plan.axes.join(" "));
        for (m, s) in plan.members.iter().zip(statuses) {
            let vals: Vec<String> = m.params.iter().map(|(_, v)| cell(v)).collect();
            t += &format!(
                "{:6} {:5} {:9} {:8} {}\n",
                m.id,
                m.point,
                m.replicate,
                s.name(),
                vals.join(" ")
            );
        }
        t + &format!("{done} of {} complete", plan.members.len())
    })?;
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
    /// Print one JSON object (members and points) instead of text.
    #[arg(long)]
    json: bool,
}

/// The summary fields merged, in column order; `tracks.*` from the track statistics.
const SUMMARY_COLUMNS: [&str; 11] = [
    "spheres",
    "duration",
    "impacts",
    "mean_bounce_height",
    "mean_horizontal_speed",
    "max_horizontal_speed",
    "resting",
    "lost",
    "fractured",
    "boiled_away",
    "steps",
];

const TRACK_COLUMNS: [&str; 10] = [
    "msd_diffusion",
    "msd_short_exponent",
    "msd_long_exponent",
    "persistence_time",
    "green_kubo_diffusion",
    "speed_mean",
    "speed_median",
    "speed_p95",
    "contact_rate",
    "wall_fraction",
];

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
    let plan = read_json(&a.dir.join("plan.json"))
        .map_err(|why| bad(format!("an ensemble directory with its plan.json ({why})")))?;
    let planned: Vec<&Value> = plan
        .get("members")
        .and_then(Value::as_array)
        .map(|v| v.iter().collect())
        .ok_or_else(|| bad("a plan.json listing its members".into()))?;
    let axes: Vec<String> = plan
        .get("axes")
        .and_then(Value::as_array)
        .map(|v| {
            v.iter()
                .filter_map(|a| a.as_str().map(String::from))
                .collect()
        })
        .ok_or_else(|| bad("a plan.json naming its axes".into()))?;
    let members = members_dir(&a.dir);
    // Every entry of members/ must be one of the plan's members or a partial one.
    let mut found = BTreeMap::new();
    if let Ok(entries) = std::fs::read_dir(&members) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.ends_with(".partial") {
                continue;
            }
            let id = name
                .parse::<usize>()
                .ok()
                .filter(|&id| id < planned.len() && ensemble::member_dir_name(id) == name)
                .ok_or_else(|| {
                    bad(format!(
                        "members of its plan only ({} is not one of the plan's {} members)",
                        e.path().display(),
                        planned.len()
                    ))
                })?;
            found.insert(id, e.path());
        }
    }
    let mut rows: Vec<(usize, Row)> = Vec::new();
    let mut versions = BTreeMap::<String, usize>::new();
    for (&id, dir) in &found {
        let manifest = read_json(&dir.join("member.json"))
            .map_err(|why| bad(format!("complete members (corrupt member: {why})")))?;
        let want = planned[id].get("scene_sha256");
        if manifest.get("scene_sha256") != want || want.is_none() {
            return Err(bad(format!(
                "members of its plan only (foreign member: {} was run from another scene than \
                 the plan's member {id})",
                dir.display()
            )));
        }
        if manifest.get("status").and_then(Value::as_str) != Some("complete") {
            return Err(bad(format!(
                "complete members (corrupt member: {} is not marked complete)",
                dir.display()
            )));
        }
        let summary = read_json(&dir.join("summary.json"))
            .map_err(|why| bad(format!("complete members (corrupt member: {why})")))?;
        let version = manifest
            .get("version")
            .and_then(Value::as_str)
            .unwrap_or("?")
            .to_string();
        *versions.entry(version.clone()).or_default() += 1;
        let mut row = Row::new();
        for k in ["member", "point", "replicate"] {
            row.push((k.into(), manifest.get(k).cloned().unwrap_or(Value::Null)));
        }
        let params = manifest.get("params").cloned().unwrap_or(Value::Null);
        for k in &axes {
            row.push((k.clone(), params.get(k).cloned().unwrap_or(Value::Null)));
        }
        row.push(("version".into(), Value::String(version)));
        row.push((
            "wall_seconds".into(),
            manifest.get("wall_seconds").cloned().unwrap_or(Value::Null),
        ));
        for k in SUMMARY_COLUMNS {
            row.push((k.into(), summary.get(k).cloned().unwrap_or(Value::Null)));
        }
        let tracks = summary.get("tracks").cloned().unwrap_or(Value::Null);
        for k in TRACK_COLUMNS {
            row.push((
                format!("tracks.{k}"),
                tracks.get(k).cloned().unwrap_or(Value::Null),
            ));
        }
        rows.push((id, row));
    }
    if versions.len() > 1 && !a.allow_mixed_versions {
        return Err(bad(format!(
            "members of one crate version (found {versions:?}; --allow-mixed-versions merges \
             them anyway)"
        )));
    }
    let missing: Vec<usize> = (0..planned.len())
        .filter(|i| !found.contains_key(i))
        .collect();
    if !missing.is_empty() {
        super::say::err!(
            "warning: {} of {} members are not complete and not merged: {:?}",
            missing.len(),
            planned.len(),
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
    let mut points: BTreeMap<u64, Vec<&Row>> = BTreeMap::new();
    for (_, r) in &rows {
        let p = get(r, "point").as_u64().unwrap_or(0);
        points.entry(p).or_default().push(r);
    }
    let point_rows: Vec<Row> = points
        .iter()
        .map(|(p, rs)| {
            let mut row = Row::new();
            row.push(("point".into(), json!(p)));
            for k in &point_axes {
                row.push(((*k).clone(), get(rs[0], k).clone()));
            }
            row.push(("members".into(), json!(rs.len())));
            for k in &numeric {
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
        .collect();
    let member_rows: Vec<Row> = rows.into_iter().map(|(_, r)| r).collect();
    let member_header = member_header(&axes);
    let point_header = point_header(&point_axes, &numeric);
    out.write(&table, |tmp| write_table(tmp, &member_header, &member_rows))?;
    out.write(&points_table, |tmp| {
        write_table(tmp, &point_header, &point_rows)
    })?;
    out.commit()?;
    print(
        a.json,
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
                planned.len(),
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
