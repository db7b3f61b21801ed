//! `run --checkpoint` and `run --resume`: runs stopped by SIGTERM or killed (-9) after a
//! checkpoint, resumed (more than once), give tables, summary statistics and recording positions
//! identical to the uninterrupted run's; bad checkpoints are refused with their reason; a full
//! disk stops a run with exit 1 and leaves the last checkpoint and the complete outputs intact.

// A build without the recording runs the tests that need none; what only those use is idle.
#![cfg_attr(not(feature = "recording"), allow(dead_code, unused_imports))]

use crate::common;
use crate::support::*;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The run's arguments, outputs relative to its directory.
fn run_args<'a>(scene: &'a str, duration: &'a str, threads: &'a str, rrd: bool) -> Vec<&'a str> {
    let mut v = vec![
        "run",
        scene,
        "--duration",
        duration,
        "--no-scene-outputs",
        "--tracks",
        "t.csv",
        "--impacts",
        "i.csv",
        "--deaths",
        "d.csv",
        "--threads",
        threads,
        "--json",
        "--yes",
    ];
    if rrd && cfg!(feature = "recording") {
        v.extend(["--rrd", "r.rrd"]);
    }
    v
}

/// The binary with `args` in `dir`, its response maps cached in `cache`.
fn command(dir: &Path, cache: &Path, args: &[&str]) -> Command {
    let mut c = bin();
    c.current_dir(dir)
        .args(args)
        .env("LEIDENFROST_CACHE", cache);
    c
}

/// The summary's statistics: everything but its wall-clock times and where its map came from.
fn statistics(stdout: &[u8]) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(stdout).expect("one JSON object");
    for k in [
        "wall_seconds",
        "realtime_factor",
        "chain_wall_seconds",
        "map_from_cache",
        "interrupted",
    ] {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

/// Waits until the run in `dir` has written `bytes` more of its tracks table (under any name)
/// than `before`, or until `file` exists if given and it is the checkpoint; then signals it.
fn wait_for_tracks(child: &mut Child, dir: &Path, more: u64) {
    let size = || -> u64 {
        std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains("t.csv"))
            .filter_map(|e| e.metadata().ok())
            .map(|m| m.len())
            .max()
            .unwrap_or(0)
    };
    let start_size = size();
    let start = Instant::now();
    while size() < start_size + more {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended too soon"
        );
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the run never got going"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: a signal to our own child process.
    unsafe {
        libc::kill(child.id() as i32, sig);
    }
}

/// The uninterrupted run of `args` in a directory of its own: the directory and its stdout.
fn whole_run(name: &str, args: &[&str], cache: &Path) -> (PathBuf, Vec<u8>) {
    let d = fresh_dir(name);
    let o = command(&d, cache, args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (d, o.stdout)
}

/// The same run with `--checkpoint ck`, stopped by SIGTERM (exit 143) after each of
/// `stops` further bytes of tracks and resumed from the checkpoint each time; the directory and
/// the last stdout. With `kill9`, every second stop is a `kill -9` after a checkpoint instead.
fn stopped_run(
    name: &str,
    args: &[&str],
    cache: &Path,
    stops: &[u64],
    extra: &[&str],
    kill9: bool,
) -> (PathBuf, Vec<u8>) {
    let d = fresh_dir(name);
    let mut resume = false;
    for (k, &more) in stops.iter().enumerate() {
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["--checkpoint", "ck"]);
        a.extend(extra);
        if resume {
            a.extend(["--resume", "ck"]);
        }
        let mut child = command(&d, cache, &a)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        wait_for_tracks(&mut child, &d, more);
        if kill9 && k % 2 == 1 {
            // After a checkpoint written by this process.
            let ck = d.join("ck");
            let before = std::fs::metadata(&ck).and_then(|m| m.modified()).ok();
            let start = Instant::now();
            while std::fs::metadata(&ck).and_then(|m| m.modified()).ok() == before {
                assert!(
                    child.try_wait().unwrap().is_none(),
                    "the run ended too soon"
                );
                assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint");
                std::thread::sleep(Duration::from_millis(5));
            }
            signal(&child, libc::SIGKILL);
            let status = child.wait().unwrap();
            assert_eq!(status.code(), None, "killed");
        } else {
            signal(&child, libc::SIGTERM);
            let o = child.wait_with_output().unwrap();
            assert_eq!(
                o.status.code(),
                Some(143),
                "stop {k}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        resume = true;
    }
    let mut a: Vec<&str> = args.to_vec();
    a.extend(["--resume", "ck", "--checkpoint", "ck"]);
    a.extend(extra);
    let o = command(&d, cache, &a).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (d, o.stdout)
}

/// The tables and the summary's statistics of both runs agree byte for byte, and no temporary
/// file is left.
fn same_tables(whole: &(PathBuf, Vec<u8>), resumed: &(PathBuf, Vec<u8>)) {
    for t in ["t.csv", "i.csv", "d.csv"] {
        let (a, b) = (
            std::fs::read(whole.0.join(t)).unwrap(),
            std::fs::read(resumed.0.join(t)).unwrap(),
        );
        assert!(a.len() > 20 || t == "d.csv", "{t} has rows");
        assert!(a == b, "{t}: {} bytes vs {} resumed", a.len(), b.len());
    }
    assert_eq!(statistics(&whole.1), statistics(&resumed.1));
    let left: Vec<String> = listing(&resumed.0)
        .into_iter()
        .filter(|n| n.contains(".partial"))
        .collect();
    assert!(left.is_empty(), "temporaries left: {left:?}");
}

/// The recording's segments each pass `rerun rrd verify`, share one recording id, and together
/// hold the uninterrupted recording's positions at the same times.
#[cfg(feature = "recording")]
fn same_recording(whole: &Path, resumed: &Path) {
    use leidenfrost::output::recording::inspect::RecordingFile;
    let one = RecordingFile::read(&whole.join("r.rrd")).unwrap();
    let mut segments: Vec<PathBuf> = listing(resumed)
        .into_iter()
        .filter(|n| n.starts_with("r.") && n.ends_with(".rrd"))
        .map(|n| resumed.join(n))
        .collect();
    segments.sort_by_key(|p| {
        let n = p.file_name().unwrap().to_string_lossy().into_owned();
        n.trim_start_matches("r.")
            .trim_end_matches("rrd")
            .trim_end_matches('.')
            .parse::<u32>()
            .unwrap_or(1)
    });
    assert!(segments.len() >= 2, "segments: {segments:?}");
    let mut ids = std::collections::BTreeSet::new();
    let mut points = Vec::new();
    for p in &segments {
        common::verify(p);
        let f = RecordingFile::read(p).unwrap();
        ids.extend(f.recording_ids().iter().cloned());
        points.extend(f.points_2d("top/spheres"));
    }
    assert_eq!(ids.len(), 1, "one recording id over the segments: {ids:?}");
    let whole_points = one.points_2d("top/spheres");
    if points.len() != whole_points.len() {
        let ta: Vec<f64> = points.iter().map(|p| p.0).collect();
        let tb: Vec<f64> = whole_points.iter().map(|p| p.0).collect();
        let k = ta
            .iter()
            .zip(&tb)
            .position(|(a, b)| a != b)
            .unwrap_or(ta.len().min(tb.len()));
        eprintln!(
            "DEBUG first difference at {k}: {:?} vs {:?}",
            &ta[k.saturating_sub(2)..(k + 3).min(ta.len())],
            &tb[k.saturating_sub(2)..(k + 3).min(tb.len())]
        );
    }
    assert_eq!(points.len(), whole_points.len(), "frames");
    assert!(points == whole_points, "positions differ");
}

fn scratch_cache() -> PathBuf {
    temp_file("checkpoint-cache")
}

/// Fig. 1a at chain detail, stopped by SIGTERM twice and resumed, on 1 and 2 threads.
#[test]
fn fig1a_at_chain_detail_stopped_twice_resumes_byte_identical() {
    let cache = scratch_cache();
    for threads in ["1", "2"] {
        let args = run_args(FIG1A, "12", threads, true);
        let whole = whole_run(&format!("fig1a-whole-{threads}"), &args, &cache);
        let resumed = stopped_run(
            &format!("fig1a-stopped-{threads}"),
            &args,
            &cache,
            &[30_000, 30_000],
            &[],
            false,
        );
        same_tables(&whole, &resumed);
        #[cfg(feature = "recording")]
        same_recording(&whole.0, &resumed.0);
    }
}

/// The crowd at map detail: stopped by SIGTERM, killed (-9) right after a periodic checkpoint,
/// stopped again, and resumed to its end each time, on 1 and 2 threads.
#[test]
fn a_crowd_at_map_detail_stopped_and_killed_resumes_byte_identical() {
    let cache = scratch_cache();
    let mut wholes = Vec::new();
    for threads in ["1", "2"] {
        let args = run_args(CROWD, "1.5", threads, true);
        let whole = whole_run(&format!("crowd-whole-{threads}"), &args, &cache);
        wholes.push(whole.clone());
        let resumed = stopped_run(
            &format!("crowd-stopped-{threads}"),
            &args,
            &cache,
            &[200_000, 200_000, 200_000],
            &["--checkpoint-every", "0.2"],
            true,
        );
        same_tables(&whole, &resumed);
        #[cfg(feature = "recording")]
        same_recording(&whole.0, &resumed.0);
    }
    // On 2 threads the tables are written on threads of their own: the same bytes.
    same_tables(&wholes[0], &wholes[1]);
}

/// lifetime.toml's ageing crowd (mass boiled off, fractures, deaths), shortened: killed after
/// a checkpoint and stopped, resumed, on 2 threads; its deaths table and survival figure too.
#[test]
fn the_lifetime_scene_with_deaths_resumes_byte_identical() {
    let cache = scratch_cache();
    let d = fresh_dir("lifetime-scene");
    // Faster ageing, so that spheres die within the test's seconds.
    let text = std::fs::read_to_string(LIFETIME).unwrap().replace(
        "fracture_mean_impacts = 1000.0",
        "fracture_mean_impacts = 60.0",
    );
    let scene = d.join("lifetime.toml");
    std::fs::write(&scene, text).unwrap();
    let mut args = run_args(s(&scene), "8", "2", false);
    args.extend(["--survival-plot", "s.png"]);
    let whole = whole_run("lifetime-whole", &args, &cache);
    let resumed = stopped_run(
        "lifetime-stopped",
        &args,
        &cache,
        &[40_000, 40_000],
        &["--checkpoint-every", "0.5"],
        true,
    );
    same_tables(&whole, &resumed);
    let deaths = std::fs::read_to_string(whole.0.join("d.csv")).unwrap();
    assert!(deaths.lines().count() > 3, "spheres die: {deaths}");
    assert!(
        std::fs::read(whole.0.join("s.png")).unwrap()
            == std::fs::read(resumed.0.join("s.png")).unwrap(),
        "the survival figure is the same"
    );
}

/// A 2-D dish scene (side view, a curved plate) stopped twice and resumed.
#[test]
fn a_two_dimensional_dish_resumes_byte_identical() {
    let cache = scratch_cache();
    let d = fresh_dir("dish-scene");
    let scene = d.join("dish.toml");
    std::fs::write(
        &scene,
        r#"
        duration = 30.0
        dimensions = 2
        fidelity = "map"
        [plate]
        shape = "dish"
        radius = 0.1
        radius_of_curvature = 0.5
        [spawn]
        count = 8
        region = [-0.08, 0.08, 0.0, 0.0]
        drop_height = [0.01, 0.03]
        "#,
    )
    .unwrap();
    let args = run_args(s(&scene), "6", "1", true);
    let whole = whole_run("dish-whole", &args, &cache);
    let resumed = stopped_run("dish-stopped", &args, &cache, &[20_000, 20_000], &[], false);
    same_tables(&whole, &resumed);
    #[cfg(feature = "recording")]
    same_recording(&whole.0, &resumed.0);
}

/// A fig1a run stopped once (SIGTERM) with its checkpoint and tables, in its directory.
fn stopped_once(name: &str) -> (PathBuf, Vec<&'static str>) {
    let args = run_args(FIG1A, "12", "1", false);
    let d = fresh_dir(name);
    let mut a = args.clone();
    a.extend(["--checkpoint", "ck"]);
    let mut child = command(&d, &scratch_cache(), &a)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_tracks(&mut child, &d, 20_000);
    signal(&child, libc::SIGTERM);
    assert_eq!(child.wait().unwrap().code(), Some(143));
    assert!(d.join("ck").is_file());
    (d, args)
}

/// `args` with `--resume ck`, run in `d`: refused (exit 2); its stderr.
fn refused_resume(d: &Path, args: &[&str], extra: &[&str]) -> String {
    let mut a = args.to_vec();
    a.extend(["--resume", "ck"]);
    a.extend(extra);
    let o = command(d, &scratch_cache(), &a).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// Corrupted, truncated, foreign, other-format and stale checkpoints, and one of a run with
/// other physics flags or other tables: each refused with exit 2 and its reason, before any
/// work (the tables are left as they were).
#[test]
fn bad_checkpoints_are_refused_with_their_reason() {
    let (d, args) = stopped_once("refusals");
    let ck = std::fs::read(d.join("ck")).unwrap();
    let tables = std::fs::read(d.join("t.csv")).unwrap();
    let put = |bytes: &[u8]| std::fs::write(d.join("ck"), bytes).unwrap();

    let mut corrupted = ck.clone();
    let k = corrupted.len() - 100;
    corrupted[k] ^= 0x40;
    put(&corrupted);
    let err = refused_resume(&d, &args, &[]);
    assert!(
        err.contains("corrupted") && err.contains("SHA-256"),
        "{err}"
    );

    put(&ck[..ck.len() / 2]);
    let err = refused_resume(&d, &args, &[]);
    assert!(err.contains("truncated"), "{err}");
    put(&ck[..10]);
    let err = refused_resume(&d, &args, &[]);
    assert!(err.contains("truncated"), "{err}");

    put(b"duration = 1.0\n");
    let err = refused_resume(&d, &args, &[]);
    assert!(err.contains("not a leidenfrost checkpoint"), "{err}");

    let mut other_format = ck.clone();
    other_format[b"LEIDENFROST-CHECKPOINT\n".len()] = 9;
    put(&other_format);
    let err = refused_resume(&d, &args, &[]);
    assert!(err.contains("format 9"), "{err}");

    put(&ck);
    // Another scene: the crowd's checkpoint is not fig1a's.
    let mut foreign = args.clone();
    foreign[1] = CROWD;
    let err = refused_resume(&d, &foreign, &[]);
    assert!(err.contains("another scene"), "{err}");
    // Flags that change the physics.
    let err = refused_resume(&d, &args, &["--fidelity", "map"]);
    assert!(err.contains("fidelity"), "{err}");
    // A duration shorter than the checkpoint's time.
    let mut short = args.clone();
    short[3] = "0.001";
    let err = refused_resume(&d, &short, &[]);
    assert!(err.contains("past this run's duration"), "{err}");
    // Other tables than the checkpoint's run wrote.
    let fewer: Vec<&str> = args
        .iter()
        .copied()
        .filter(|a| !["--deaths", "d.csv"].contains(a))
        .collect();
    let err = refused_resume(&d, &fewer, &[]);
    assert!(err.contains("deaths table"), "{err}");

    // Stale outputs: a table changed or cut since the checkpoint.
    let mut changed = tables.clone();
    changed[40] ^= 0x01;
    std::fs::write(d.join("t.csv"), &changed).unwrap();
    let err = refused_resume(&d, &args, &[]);
    assert!(
        err.contains("--tracks") && err.contains("changed since"),
        "{err}"
    );
    std::fs::write(d.join("t.csv"), &tables[..tables.len() / 2]).unwrap();
    let err = refused_resume(&d, &args, &[]);
    assert!(err.contains("fewer than"), "{err}");
    std::fs::remove_file(d.join("i.csv")).unwrap();
    std::fs::write(d.join("t.csv"), &tables).unwrap();
    let err = refused_resume(&d, &args, &[]);
    assert!(
        err.contains("--impacts") && err.contains("cannot be opened"),
        "{err}"
    );
    // Nothing was touched by the refusals.
    assert!(std::fs::read(d.join("t.csv")).unwrap() == tables);
    assert!(std::fs::read(d.join("ck")).unwrap() == ck);
}

/// Runs as root only: a tmpfs of `kib` KiB mounted at `dir` (removed by the guard).
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, kib: u32) -> Option<Tmpfs> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            eprintln!("SKIPPED: the full-disk test mounts a tmpfs, which needs root");
            return None;
        }
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs"])
            .arg(dir)
            .status()
            .unwrap()
            .success();
        assert!(ok, "mount -t tmpfs failed (as root)");
        Some(Tmpfs(dir.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// A disk that fills mid-run: exit 1 naming the file and the disk, the last checkpoint and the
/// tables as it left them intact (a copy elsewhere resumes to the uninterrupted run's tables),
/// no temporary file left.
#[test]
fn a_full_disk_stops_the_run_with_exit_1_and_the_last_checkpoint_intact() {
    // On 1 thread the tables are written on the stepping thread, on 2 on threads of their own.
    for threads in ["1", "2"] {
        full_disk(threads);
    }
}

fn full_disk(threads: &str) {
    let d = fresh_dir(&format!("full-disk-{threads}"));
    let Some(_fs) = Tmpfs::mount(&d, 320) else {
        return;
    };
    let cache = scratch_cache();
    let args = run_args(FIG1A, "12", threads, false);
    let mut a = args.clone();
    a.extend(["--checkpoint", "ck", "--checkpoint-every", "0.5"]);
    let o = command(&d, &cache, &a).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert!(
        err.contains(".csv") || err.contains("ck"),
        "names the file: {err}"
    );
    let left: Vec<String> = listing(&d)
        .into_iter()
        .filter(|n| n.contains(".partial"))
        .collect();
    assert!(left.is_empty(), "temporaries left: {left:?}");
    // What it left resumes, elsewhere, to the uninterrupted run.
    let copy = fresh_dir(&format!("full-disk-copy-{threads}"));
    for n in ["ck", "t.csv", "i.csv", "d.csv"] {
        std::fs::copy(d.join(n), copy.join(n)).unwrap();
    }
    let mut r = args.clone();
    r.extend(["--resume", "ck"]);
    let o = command(&copy, &cache, &r).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = whole_run(&format!("full-disk-whole-{threads}"), &args, &cache);
    same_tables(&whole, &(copy, o.stdout));
}

/// An ensemble plan of two fig1a members at chain detail.
fn chain_plan(dir: &Path) -> PathBuf {
    let p = dir.join("plan.toml");
    std::fs::write(
        &p,
        format!(
            "scene = \"{FIG1A}\"\nseed = 3\n[set]\nduration = 8.0\nfidelity = \"chain\"\n\
             [[members]]\n\"kicks.fraction\" = 0.2\n[[members]]\n\"kicks.fraction\" = 0.3\n"
        ),
    )
    .unwrap();
    p
}

/// An ensemble whose members are stopped mid-run (SIGTERM, then `kill -9` after a periodic
/// checkpoint) resumes them from their checkpoints: its members' tables and the merged table
/// are those of an ensemble run without stops.
#[test]
fn ensemble_members_resume_from_their_checkpoints() {
    let d = fresh_dir("ensemble-resume");
    let plan = chain_plan(&d);
    let (whole, stopped) = (d.join("whole"), d.join("stopped"));
    let ensemble = |out: &Path| {
        let mut c = bin();
        c.args([
            "ensemble",
            s(&plan),
            "--out",
            s(out),
            "--threads",
            "1",
            "--yes",
        ])
        .args(["--checkpoint-every", "1"])
        .env("LEIDENFROST_CACHE", scratch_cache());
        c
    };
    let o = ensemble(&whole).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let work = stopped.join("members/.00000.resume");
    for (k, kill9) in [(0, false), (1, true)] {
        let mut child = ensemble(&stopped)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let before = std::fs::metadata(work.join("tracks.csv")).map_or(0, |m| m.len());
        while std::fs::metadata(work.join("tracks.csv")).map_or(0, |m| m.len()) < before + 100_000 {
            assert!(
                child.try_wait().unwrap().is_none(),
                "stop {k}: ended too soon"
            );
            assert!(
                start.elapsed() < Duration::from_secs(120),
                "never got going"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        if kill9 {
            let ck = work.join("checkpoint");
            let seen = std::fs::metadata(&ck).and_then(|m| m.modified()).ok();
            while std::fs::metadata(&ck).and_then(|m| m.modified()).ok() == seen {
                assert!(child.try_wait().unwrap().is_none(), "no checkpoint");
                std::thread::sleep(Duration::from_millis(5));
            }
            signal(&child, libc::SIGKILL);
            child.wait().unwrap();
        } else {
            signal(&child, libc::SIGTERM);
            assert_eq!(child.wait().unwrap().code(), Some(143));
        }
        assert!(
            work.join("checkpoint").is_file(),
            "stop {k}: its checkpoint"
        );
    }
    let o = ensemble(&stopped).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !err.contains("starts again"),
        "resumed, not started again: {err}"
    );
    for id in ["00000", "00001"] {
        for t in ["tracks.csv", "impacts.csv", "deaths.csv", "summary.json"] {
            let (a, b) = (
                std::fs::read(whole.join("members").join(id).join(t)).unwrap(),
                std::fs::read(stopped.join("members").join(id).join(t)).unwrap(),
            );
            assert!(a == b, "member {id}: {t} differs");
        }
    }
    for out in [&whole, &stopped] {
        let o = bin().args(["merge", s(out)]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // Byte for byte but for the members' wall-clock times.
    let without_wall = |out: &Path| -> Vec<Vec<String>> {
        let text = std::fs::read_to_string(out.join("merged.csv")).unwrap();
        let rows: Vec<Vec<String>> = text
            .lines()
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        let wall = rows[0].iter().position(|c| c == "wall_seconds").unwrap();
        rows.into_iter()
            .map(|mut r| {
                r.remove(wall);
                r
            })
            .collect()
    };
    assert_eq!(
        without_wall(&whole),
        without_wall(&stopped),
        "the merged tables agree"
    );
    assert_eq!(listing(&stopped.join("members")), ["00000", "00001"]);
}
