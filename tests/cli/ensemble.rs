//! Ensembles: plans expanded in a stable order, shards that merge into the unsharded run byte for
//! byte, members whole or not at all (a killed member is redone, complete ones are not), and
//! bad plans and directories refused with exit 2 and nothing complete lost. The same sharding
//! for the impact grids of `sweep` and `calibrate-kappa`.

use crate::support::*;
use leidenfrost::world::ensemble::load_plan;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A plan over fig1a at restitution detail: `fractions` kick strengths x `replicates`.
fn plan(dir: &Path, duration: f64, fractions: &str, replicates: usize) -> PathBuf {
    let p = dir.join("plan.toml");
    std::fs::write(
        &p,
        format!(
            "scene = \"{FIG1A}\"\nseed = 3\nreplicates = {replicates}\n[set]\nduration = \
             {duration}\nfidelity = \"restitution\"\n[grid]\n\"kicks.fraction\" = [{fractions}]\n"
        ),
    )
    .unwrap();
    p
}

/// Every file under `dir`, relative path -> bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// A member's manifest without its wall time (the one machine-dependent value).
fn manifest_without_wall(bytes: &[u8]) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
    let wall = v.as_object_mut().unwrap().remove("wall_seconds");
    assert!(wall.and_then(|w| w.as_f64()).is_some_and(|w| w > 0.0));
    v
}

#[test]
fn members_are_numbered_replicate_slowest_and_more_replicates_append() {
    let d = fresh_dir("order");
    let two = load_plan(&plan(&d, 1.0, "0.1, 0.2, 0.3", 2)).unwrap();
    let four = load_plan(&plan(&d, 1.0, "0.1, 0.2, 0.3", 4)).unwrap();
    assert_eq!(
        (two.members.len(), four.members.len(), two.points),
        (6, 12, 3)
    );
    for (a, b) in two.members.iter().zip(&four.members) {
        assert_eq!(
            (a.id, a.seed, &a.scene_sha256),
            (b.id, b.seed, &b.scene_sha256)
        );
    }
    for m in &four.members {
        assert_eq!((m.point, m.replicate), (m.id % 3, m.id / 3));
        let fraction = [0.1, 0.2, 0.3][m.point];
        assert_eq!(m.scene.kicks.fraction, fraction);
        assert_eq!(m.scene.seed, m.seed);
        assert_eq!(
            (m.scene.duration, m.scene.fidelity.name()),
            (1.0, "restitution")
        );
    }
    let mut seeds: Vec<u64> = four.members.iter().map(|m| m.seed).collect();
    seeds.sort();
    seeds.dedup();
    assert_eq!(seeds.len(), 12, "every member its own seed");
    assert_eq!(two.axes, ["kicks.fraction", "seed"]);
}

/// The rows of a CSV table without its `wall_seconds` column.
fn without_wall_seconds(table: &[u8]) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_reader(table);
    let col = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "wall_seconds")
        .unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            rec.iter()
                .enumerate()
                .filter(|(i, _)| *i != col)
                .map(|(_, s)| s.to_string())
                .collect()
        })
        .collect()
}

/// The same files with the same bytes, but the members' wall times and merged.csv's
/// wall_seconds column.
fn assert_same_but_wall_times(
    got: &BTreeMap<String, Vec<u8>>,
    reference: &BTreeMap<String, Vec<u8>>,
    case: &str,
) {
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        reference.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in reference {
        if name.ends_with("member.json") {
            assert_eq!(
                manifest_without_wall(&got[name]),
                manifest_without_wall(bytes),
                "{name}"
            );
        } else if name == "merged.csv" {
            assert_eq!(
                without_wall_seconds(&got[name]),
                without_wall_seconds(bytes),
                "{case}"
            );
        } else {
            assert!(got[name] == *bytes, "{case}: {name} differs");
        }
    }
}

#[test]
fn shards_merge_into_the_unsharded_run_byte_for_byte() {
    let d = fresh_dir("shards");
    let plan = plan(&d, 1.0, "0.1, 0.3, 0.5", 2);
    let plan = plan.to_str().unwrap();
    let whole = d.join("whole");
    ok_stdout(&["ensemble", plan, "--out", whole.to_str().unwrap()]);
    ok_stdout(&["merge", whole.to_str().unwrap()]);
    let reference = files(&whole);
    assert_eq!(
        reference
            .keys()
            .filter(|k| k.ends_with("member.json"))
            .count(),
        6
    );
    for n in 1..=3 {
        let out = d.join(format!("split{n}"));
        for k in 0..n {
            let listed = ok_stdout(&[
                "ensemble",
                plan,
                "--out",
                out.to_str().unwrap(),
                "--shard",
                &format!("{k}/{n}"),
                "--json",
            ]);
            let v: serde_json::Value = serde_json::from_str(&listed).unwrap();
            let ran: Vec<u64> = v["ran"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_u64().unwrap())
                .collect();
            assert!(ran.iter().all(|&i| i % n == k), "{ran:?}");
        }
        ok_stdout(&["merge", out.to_str().unwrap()]);
        assert_same_but_wall_times(&files(&out), &reference, &format!("N = {n}"));
    }
    // The merged table: a row per member, its parameters, and statistics that moved.
    let merged = String::from_utf8(reference["merged.csv"].clone()).unwrap();
    let mut r = csv::Reader::from_reader(merged.as_bytes());
    let h = r.headers().unwrap().clone();
    for col in [
        "member",
        "kicks.fraction",
        "seed",
        "impacts",
        "tracks.msd_diffusion",
        "tracks.speed_mean",
    ] {
        assert!(h.iter().any(|x| x == col), "{col} in {h:?}");
    }
    assert_eq!(r.records().count(), 6);
    let points = String::from_utf8(reference["merged_points.csv"].clone()).unwrap();
    let mut r = csv::Reader::from_reader(points.as_bytes());
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|x| x == name).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 3);
    for row in &rows {
        assert_eq!(&row[col("members")], "2");
        let se: f64 = row[col("tracks.speed_mean_se")].parse().unwrap();
        assert!(se > 0.0 && se.is_finite());
    }
    // Stronger kicks, faster spheres.
    let speed = |i: usize| {
        rows[i][col("tracks.speed_mean_mean")]
            .parse::<f64>()
            .unwrap()
    };
    assert!(speed(2) > speed(0), "{} vs {}", speed(2), speed(0));
}

#[test]
fn a_killed_member_is_redone_and_complete_ones_are_not() {
    let d = fresh_dir("killed");
    // Each member long enough to be caught mid-run.
    let plan = plan(&d, 60.0, "0.2, 0.4, 0.6", 1);
    let out = d.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_leidenfrost"))
        .args([
            "ensemble",
            plan.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let members = out.join("members");
    let partial_of_1 = || {
        std::fs::read_dir(&members)
            .into_iter()
            .flatten()
            .flatten()
            .any(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with(".00001.") && (n.ends_with(".partial") || n.ends_with(".resume"))
            })
    };
    let start = Instant::now();
    while !(members.join("00000").exists() && partial_of_1()) {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed: make members longer"
        );
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "member 1 never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!members.join("00001").exists() && partial_of_1());
    let first = std::fs::read(members.join("00000/member.json")).unwrap();
    let listed = ok_stdout(&[
        "ensemble",
        plan.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--list",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&listed).unwrap();
    let status: Vec<&str> = v["members"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["status"].as_str().unwrap())
        .collect();
    assert_eq!(status, ["complete", "pending", "pending"]);
    let again = ok_stdout(&[
        "ensemble",
        plan.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&again).unwrap();
    assert_eq!(v["ran"], serde_json::json!([1, 2]));
    assert_eq!(v["skipped"], serde_json::json!([0]));
    // Member 0 untouched, to the byte (its wall time included); no partial left.
    assert_eq!(
        std::fs::read(members.join("00000/member.json")).unwrap(),
        first
    );
    assert!(!partial_of_1());
    let names: Vec<String> = std::fs::read_dir(&members)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let mut names = names;
    names.sort();
    assert_eq!(names, ["00000", "00001", "00002"]);
}

#[test]
fn bad_plans_and_shards_are_refused_and_nothing_is_written() {
    let d = fresh_dir("bad-plans");
    let write = |name: &str, text: &str| write_plan(&d, name, text);
    let out = d.join("out");
    let out_s = out.to_str().unwrap();
    let base = short_fig1a_plan();
    let unknown = write(
        "unknown.toml",
        &format!("{base}[grid]\n\"kicks.fractoin\" = [0.1, 0.2]\n"),
    );
    let e = refused(&["ensemble", &unknown, "--out", out_s]);
    assert!(
        e.contains("line 6: kicks.fractoin") && e.contains("fractoin"),
        "{e}"
    );
    let empty = write("empty.toml", &format!("{base}[grid]\nseed = []\n"));
    let e = refused(&["ensemble", &empty, "--out", out_s]);
    assert!(e.contains("line 6: seed") && e.contains("non-empty"), "{e}");
    let top = write("top.toml", &format!("replicate = 2\n{base}"));
    let e = refused(&["ensemble", &top, "--out", out_s]);
    assert!(
        e.contains("line 1: replicate") && e.contains("plan's keys"),
        "{e}"
    );
    let in_set = write("set.toml", &format!("{base}sped = 2\n"));
    let e = refused(&["ensemble", &in_set, "--out", out_s]);
    assert!(
        e.contains("line 5: sped") && e.contains("unknown field"),
        "{e}"
    );
    let good = write(
        "good.toml",
        &format!("{base}[grid]\n\"kicks.fraction\" = [0.1, 0.2]\n"),
    );
    for shard in ["3/2", "2/2", "x/2", "1/0"] {
        let e = refused(&["ensemble", &good, "--out", out_s, "--shard", shard]);
        assert!(e.contains("--shard") && e.contains("K/N"), "{e}");
    }
    assert!(!out.exists(), "nothing written on refused input");
}

/// The head of a plan of 0.5 s restitution-level runs of the Fig. 1a scene.
fn short_fig1a_plan() -> String {
    format!("scene = \"{FIG1A}\"\n[set]\nduration = 0.5\nfidelity = \"restitution\"\n")
}

/// Writes `text` to the plan `name` in `d`; returns its path.
fn write_plan(d: &Path, name: &str, text: &str) -> String {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn changed_plans_and_bad_members_are_refused_and_nothing_complete_is_lost() {
    let d = fresh_dir("bad");
    let write = |name: &str, text: &str| write_plan(&d, name, text);
    let out = d.join("out");
    let out_s = out.to_str().unwrap();
    let base = short_fig1a_plan();
    let good = write(
        "good.toml",
        &format!("{base}[grid]\n\"kicks.fraction\" = [0.1, 0.2]\n"),
    );
    ok_stdout(&["ensemble", &good, "--out", out_s]);
    ok_stdout(&["merge", out_s]);
    let complete = files(&out);
    // The plan changed under a complete member: refused, the member kept.
    let changed = write(
        "changed.toml",
        &format!("{base}[grid]\n\"kicks.fraction\" = [0.1, 0.25]\n"),
    );
    let e = refused(&["ensemble", &changed, "--out", out_s]);
    assert!(e.contains("plan changed") && e.contains("00001"), "{e}");
    assert_eq!(files(&out), complete);
    // A foreign member (run from another scene) and a corrupt one: merge refuses, writes nothing.
    let foreign = d.join("foreign");
    ok_stdout(&["ensemble", &changed, "--out", foreign.to_str().unwrap()]);
    let m1 = out.join("members/00001");
    std::fs::rename(&m1, d.join("kept")).unwrap();
    std::fs::rename(foreign.join("members/00001"), &m1).unwrap();
    let e = refused(&["merge", out_s]);
    assert!(e.contains("foreign member") && e.contains("00001"), "{e}");
    std::fs::remove_dir_all(&m1).unwrap();
    std::fs::rename(d.join("kept"), &m1).unwrap();
    let summary = m1.join("summary.json");
    let text = std::fs::read_to_string(&summary).unwrap();
    std::fs::write(&summary, &text[..text.len() / 2]).unwrap();
    let e = refused(&["merge", out_s]);
    assert!(
        e.contains("corrupt member") && e.contains("summary.json"),
        "{e}"
    );
    std::fs::write(&summary, &text).unwrap();
    // A member of another crate version: refused unless asked for.
    let manifest = m1.join("member.json");
    let original = std::fs::read_to_string(&manifest).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
    v["version"] = serde_json::json!("0.0.1");
    std::fs::write(&manifest, v.to_string()).unwrap();
    let e = refused(&["merge", out_s]);
    assert!(
        e.contains("one crate version") && e.contains("0.0.1"),
        "{e}"
    );
    let merged_elsewhere = d.join("mixed.csv");
    ok_stdout(&[
        "merge",
        out_s,
        "--allow-mixed-versions",
        "--out",
        merged_elsewhere.to_str().unwrap(),
    ]);
    let mixed = std::fs::read_to_string(&merged_elsewhere).unwrap();
    assert!(
        mixed.contains(",0.0.1,") && mixed.lines().count() == 3,
        "{mixed}"
    );
    std::fs::remove_file(&merged_elsewhere).unwrap();
    std::fs::remove_file(d.join("mixed_points.csv")).unwrap();
    std::fs::write(&manifest, &original).unwrap();
    std::fs::create_dir(out.join("members/stray")).unwrap();
    let e = refused(&["merge", out_s]);
    assert!(e.contains("stray"), "{e}");
    std::fs::remove_dir(out.join("members/stray")).unwrap();
    assert_eq!(
        files(&out),
        complete,
        "the complete members and merged tables are intact"
    );
    let e = refused(&["merge", d.to_str().unwrap()]);
    assert!(e.contains("plan.json"), "{e}");
}

#[test]
fn sharded_sweep_and_kappa_grids_merge_into_the_unsharded_result() {
    let d = fresh_dir("grids");
    let sweep = ["sweep", "--from", "0.01", "--to", "0.05", "--points", "4"];
    let whole = d.join("whole.csv");
    let mut args = sweep.to_vec();
    args.extend(["--out", whole.to_str().unwrap(), "--json"]);
    let whole_json = ok_stdout(&args);
    for n in 1..=3 {
        let parts = d.join(format!("sweep{n}"));
        std::fs::create_dir(&parts).unwrap();
        for k in 0..n {
            let shard = format!("{k}/{n}");
            let mut args = sweep.to_vec();
            args.extend(["--shard", &shard, "--parts", parts.to_str().unwrap()]);
            ok_stdout(&args);
        }
        let merged = d.join(format!("merged{n}.csv"));
        let mut args = sweep.to_vec();
        args.extend([
            "--parts",
            parts.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(ok_stdout(&args), whole_json, "N = {n}");
        assert_eq!(
            std::fs::read(&merged).unwrap(),
            std::fs::read(&whole).unwrap()
        );
    }
    // A missing part, and parts of other flags, are refused.
    let parts = d.join("sweep3");
    std::fs::remove_file(parts.join("sweep.part-1-of-3.json")).unwrap();
    let mut args = sweep.to_vec();
    args.extend(["--parts", parts.to_str().unwrap()]);
    let e = refused(&args);
    assert!(e.contains("missing: 1/3"), "{e}");
    let e = refused(&[
        "sweep",
        "--points",
        "5",
        "--parts",
        d.join("sweep2").to_str().unwrap(),
    ]);
    assert!(e.contains("other flags"), "{e}");
    let e = refused(&[
        "sweep",
        "--shard",
        "0/2",
        "--parts",
        parts.to_str().unwrap(),
        "--out",
        "x.csv",
    ]);
    assert!(e.contains("--out") && e.contains("part file"), "{e}");
    let kappa = [
        "calibrate-kappa",
        "--kappas",
        "3",
        "--heights",
        "3",
        "--json",
    ];
    let whole = ok_stdout(&kappa);
    let parts = d.join("kappa");
    std::fs::create_dir(&parts).unwrap();
    for k in 0..2 {
        let shard = format!("{k}/2");
        ok_stdout(&[
            "calibrate-kappa",
            "--kappas",
            "3",
            "--heights",
            "3",
            "--shard",
            &shard,
            "--parts",
            parts.to_str().unwrap(),
        ]);
    }
    let mut args = kappa.to_vec();
    args.extend(["--parts", parts.to_str().unwrap()]);
    assert_eq!(ok_stdout(&args), whole);
}

/// Files an older build wrote (tests/data/previous-build, see its README).
const PREVIOUS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/previous-build");

/// Copies the directory `from` to `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// An ensemble directory written by an older build reads as it was: its plan.json and every
/// member's member.json and summary.json, complete for `ensemble` (nothing run again) and
/// merged by `merge` into the tables that build made, byte for byte.
#[test]
fn an_ensemble_written_by_an_older_build_is_complete_and_merges_as_it_did() {
    let d = fresh_dir("previous");
    copy_dir(&Path::new(PREVIOUS).join("ensemble"), &d);
    // Run as the older build was, from the plan's directory (plan.json records the paths given).
    let run = |args: &[&str]| -> serde_json::Value {
        let o = Command::new(env!("CARGO_BIN_EXE_leidenfrost"))
            .args(args)
            .current_dir(&d)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("SLURM_ARRAY_TASK_COUNT")
            .output()
            .expect("the binary runs");
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let out = d.join("out");
    let listed = run(&["ensemble", "plan.toml", "--out", "out", "--list", "--json"]);
    assert_eq!(listed["complete"], 4, "{listed}");
    let before = files(&out);
    let ran = run(&["ensemble", "plan.toml", "--out", "out", "--json"]);
    assert_eq!(ran["ran"], serde_json::json!([]), "{ran}");
    assert_eq!(ran["skipped"], serde_json::json!([0, 1, 2, 3]), "{ran}");
    // The members untouched, and plan.json written again as the older build wrote it.
    assert_eq!(files(&out), before);
    run(&["merge", "out", "--out", "merged-again.csv", "--json"]);
    let merged = d.join("merged-again.csv");
    assert_eq!(
        std::fs::read_to_string(&merged).unwrap(),
        std::fs::read_to_string(out.join("merged.csv")).unwrap()
    );
    assert_eq!(
        std::fs::read_to_string(d.join("merged-again_points.csv")).unwrap(),
        std::fs::read_to_string(out.join("merged_points.csv")).unwrap()
    );
    // Every column has its values: none of the older files' keys went unread.
    let table = std::fs::read_to_string(&merged).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for row in lines {
        for (k, v) in header.iter().zip(row.split(',')) {
            assert!(!v.is_empty(), "column {k} is empty in {row}");
        }
    }
}

/// Sweep parts written by an older build are read back into the unsharded sweep it computed,
/// byte for byte.
#[test]
fn sweep_parts_written_by_an_older_build_merge_into_its_unsharded_table() {
    let d = fresh_dir("previous-parts");
    copy_dir(&Path::new(PREVIOUS).join("parts"), &d);
    let table = d.join("merged.csv");
    ok_stdout(&[
        "sweep",
        "--points",
        "3",
        "--n",
        "51",
        "--parts",
        d.to_str().unwrap(),
        "--out",
        table.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read_to_string(&table).unwrap(),
        std::fs::read_to_string(d.join("sweep.csv")).unwrap()
    );
}

/// The typed files read back and written again are the older build's bytes: plan.json and
/// every member.json.
#[test]
fn older_plan_and_member_files_round_trip_through_their_types_to_the_byte() {
    use leidenfrost::world::ensemble::{Manifest, PlanFile};
    let out = Path::new(PREVIOUS).join("ensemble/out");
    let path = out.join("plan.json");
    let plan = PlanFile::read(&path).unwrap();
    assert_eq!(plan.members.len(), 4);
    assert_eq!(plan.to_text(), std::fs::read_to_string(&path).unwrap());
    for m in 0..4 {
        let path = out.join(format!("members/{m:05}/member.json"));
        let manifest = Manifest::read(&path).unwrap();
        assert_eq!(manifest.member, m);
        assert_eq!(manifest.to_text(), std::fs::read_to_string(&path).unwrap());
    }
}
