//! Ensembles under hostile use (issue 19): concurrent runs of the same or overlapping shards
//! (class 8), plans and member files accepted though wrong (class 10), plan errors that must
//! name their line and key (class 11), and a property test over random plans.

use super::*;
use proptest::prelude::*;
use serde_json::Value;

fn ids(v: &Value, key: &str) -> Vec<u64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} in {v}"))
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect()
}

/// Writes a plan over fig1a: `body` after the `scene` line.
fn plan(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, format!("scene = \"{FIG1A}\"\n{body}")).unwrap();
    p
}

/// `n` quick members (fig1a at restitution detail for `duration` s), one kick fraction each.
fn quick(dir: &Path, n: usize, duration: f64) -> PathBuf {
    let fractions: Vec<String> = (0..n)
        .map(|i| format!("{}", 0.1 + 0.05 * i as f64))
        .collect();
    plan(
        dir,
        "quick.toml",
        &format!(
            "[set]\nduration = {duration}\nfidelity = \"restitution\"\n[grid]\n\"kicks.fraction\" \
             = [{}]\n",
            fractions.join(", ")
        ),
    )
}

/// Members of `[[members]]`: the durations given, at chain detail where `chain`, else
/// restitution (chain members are slow: seconds of wall time per simulated second).
fn timed(dir: &Path, members: &[(f64, bool)]) -> PathBuf {
    let mut body = String::new();
    for (d, chain) in members {
        body += &format!(
            "[[members]]\nduration = {d}\nfidelity = \"{}\"\n",
            if *chain { "chain" } else { "restitution" }
        );
    }
    plan(dir, "timed.toml", &body)
}

/// `out/members` listed.
fn members(out: &Path) -> Vec<String> {
    listing(&out.join("members"))
}

fn numbered(n: usize) -> Vec<String> {
    (0..n).map(|i| format!("{i:05}")).collect()
}

/// Waits until `cond` holds (at most 60 s), the child still running.
fn wait_for(child: &mut std::process::Child, what: &str, cond: impl Fn() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(child.try_wait().unwrap().is_none(), "ended before {what}");
        assert!(start.elapsed() < Duration::from_secs(60), "never {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn partial_of(out: &Path, id: usize) -> bool {
    let prefix = format!(".{id:05}.");
    std::fs::read_dir(out.join("members"))
        .into_iter()
        .flatten()
        .flatten()
        .any(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with(&prefix) && (n.ends_with(".partial") || n.ends_with(".resume"))
        })
}

/// Whether member `id` is under way: its tracks table in its resume directory has rows.
fn running(out: &Path, id: usize) -> bool {
    let t = out.join(format!("members/.{id:05}.resume/tracks.csv"));
    std::fs::metadata(t).is_ok_and(|m| m.len() > 1000)
}

fn spawn_json(args: &[&str]) -> std::process::Child {
    bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn finish(child: std::process::Child) -> (Option<i32>, Value, String) {
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let v = serde_json::from_slice(&o.stdout).unwrap_or(Value::Null);
    (o.status.code(), v, err)
}

/// Every member of the plan run by exactly one of the processes, whose reports say so.
fn each_once(reports: &[Value], n: usize) {
    let mut ran: Vec<u64> = reports.iter().flat_map(|r| ids(r, "ran")).collect();
    ran.sort();
    assert_eq!(ran, (0..n as u64).collect::<Vec<_>>(), "{reports:?}");
    for r in reports {
        assert_eq!(r["interrupted"], false, "{r}");
        assert!(ids(r, "pending").is_empty(), "{r}");
    }
}

#[test]
fn concurrent_runs_of_the_same_or_overlapping_shards_run_each_member_once() {
    let d = fresh_dir("ens-race");
    let p = quick(&d, 8, 10.0);
    // Two processes started at once on the same shard (all members), three times over.
    for round in 0..3 {
        let out = d.join(format!("same{round}"));
        let args = [
            "ensemble",
            s(&p),
            "--out",
            s(&out),
            "--json",
            "--threads",
            "1",
        ];
        let (a, b) = (spawn_json(&args), spawn_json(&args));
        let (ca, ra, ea) = finish(a);
        let (cb, rb, eb) = finish(b);
        assert_eq!((ca, cb), (Some(0), Some(0)), "{ea}\n{eb}");
        each_once(&[ra.clone(), rb.clone()], 8);
        // Each report accounts for every member: run, complete before, or run by the other.
        for r in [&ra, &rb] {
            let n = ids(r, "ran").len() + ids(r, "skipped").len() + ids(r, "run_elsewhere").len();
            assert_eq!(n, 8, "{r}");
        }
        assert_eq!(members(&out), numbered(8), "nothing but the members");
        ok_json(&["merge", s(&out), "--json"]);
    }
    // Overlapping and different shards at once: 0/2, 1/2 and the whole plan.
    let out = d.join("shards");
    let procs: Vec<_> = [Some("0/2"), Some("1/2"), None]
        .iter()
        .map(|sh| {
            let mut args = vec!["ensemble", s(&p), "--out", s(&out), "--json"];
            if let Some(sh) = sh {
                args.extend(["--shard", sh]);
            }
            spawn_json(&args)
        })
        .collect();
    let reports: Vec<Value> = procs
        .into_iter()
        .map(|c| {
            let (code, v, err) = finish(c);
            assert_eq!(code, Some(0), "{err}");
            v
        })
        .collect();
    each_once(&reports, 8);
    assert!(ids(&reports[0], "ran").iter().all(|i| i % 2 == 0));
    assert!(ids(&reports[1], "ran").iter().all(|i| i % 2 == 1));
    assert_eq!(members(&out), numbered(8));
    let merged = ok_json(&["merge", s(&out), "--json"]);
    assert_eq!(merged["members"].as_array().unwrap().len(), 8);
}

#[test]
fn a_member_held_by_a_killed_process_is_taken_over_and_its_leftovers_removed() {
    let d = fresh_dir("ens-takeover");
    // Member 0 slow (live chain impacts), member 1 quick.
    let p = timed(&d, &[(20.0, true), (0.5, false)]);
    let out = d.join("out");
    let args = [
        "ensemble",
        s(&p),
        "--out",
        s(&out),
        "--json",
        "--threads",
        "1",
    ];
    let mut a = spawn_json(&args);
    wait_for(&mut a, "member 0 started", || partial_of(&out, 0));
    let mut b = spawn_json(&args);
    // B leaves member 0 to A, runs member 1, then waits for member 0.
    wait_for(&mut b, "member 1 complete", || {
        out.join("members/00001").exists()
    });
    std::thread::sleep(Duration::from_millis(300));
    assert!(b.try_wait().unwrap().is_none(), "B waits for member 0");
    a.kill().unwrap();
    a.wait().unwrap();
    // A's lock went with it: B takes member 0 over (removing A's partial) and runs it.
    // Stop B once it is running member 0 itself; it reports the member pending.
    // (A's member 0 waits in its resume directory, without a checkpoint: A was killed.)
    let b_pid = b.id().to_string();
    wait_for(&mut b, "B took member 0 over", || {
        std::fs::read_to_string(out.join("members/.00000.lock")).is_ok_and(|p| p == b_pid)
            && running(&out, 0)
    });
    unsafe {
        libc::kill(b.id() as i32, libc::SIGTERM);
    }
    let (code, v, err) = finish(b);
    assert_eq!(code, Some(143), "{err}");
    assert_eq!(v["interrupted"], true, "{v}");
    assert_eq!(ids(&v, "ran"), [1]);
    assert_eq!(ids(&v, "pending"), [0]);
    // Member 0 waits with its checkpoint (unless the signal came before its first step).
    let resume = out.join("members/.00000.resume");
    let left: Vec<String> = members(&out)
        .into_iter()
        .filter(|n| n != ".00000.resume")
        .collect();
    assert_eq!(left, ["00001"], "no partial, no lock left");
    assert!(!resume.exists() || resume.join("checkpoint").is_file());

    // A dead process's lock and partials (pid 999999 is beyond pid_max; our own pid stands
    // for a pid reused by an unrelated live process): all removed by the next run of member 0.
    let m = out.join("members");
    let me = std::process::id();
    std::fs::write(m.join(".00000.lock"), "999999").unwrap();
    for dead in [
        ".00000.999999-0.partial".to_string(),
        format!(".00000.{me}-7.partial"),
    ] {
        std::fs::create_dir(m.join(&dead)).unwrap();
        std::fs::write(m.join(&dead).join("tracks.csv"), "t,id\n1,").unwrap();
    }
    // Member 0 shortened: a new plan, the same member 1.
    let p2 = timed(&d, &[(0.3, false), (0.5, false)]);
    let v = ok_json(&["ensemble", s(&p2), "--out", s(&out), "--json"]);
    assert_eq!((ids(&v, "ran"), ids(&v, "skipped")), (vec![0], vec![1]));
    assert_eq!(members(&out), ["00000", "00001"]);
}

#[test]
fn an_interrupted_ensemble_says_so_in_its_json_and_leaves_the_member_to_resume() {
    for (signal, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
        let d = fresh_dir(&format!("ens-int{signal}"));
        let p = timed(&d, &[(0.3, false), (20.0, true), (0.3, false)]);
        let out = d.join("out");
        let mut c = spawn_json(&["ensemble", s(&p), "--out", s(&out), "--json"]);
        wait_for(&mut c, "member 1 under way", || running(&out, 1));
        unsafe {
            libc::kill(c.id() as i32, signal);
        }
        let (got, v, err) = finish(c);
        assert_eq!(got, Some(code), "{err}");
        assert_eq!(v["interrupted"], true, "{v}");
        assert_eq!(ids(&v, "ran"), [0]);
        assert_eq!(ids(&v, "pending"), [1, 2]);
        // Member 1 stopped with its checkpoint, to go on from (not a member yet).
        assert_eq!(members(&out), [".00001.resume", "00000"]);
        assert!(out.join("members/.00001.resume/checkpoint").is_file());
    }
}

#[test]
fn a_key_written_twice_in_either_spelling_is_refused_naming_it() {
    let d = fresh_dir("ens-dup");
    let out = d.join("out");
    let set = "[set]\nduration = 0.2\nfidelity = \"restitution\"\n";
    // (plan body, the key named, its line)
    let cases = [
        (
            format!("{set}\"kicks.fraction\" = 0.1\n[set.kicks]\nfraction = 0.2\n"),
            "kicks.fraction",
            "line 7",
        ),
        (
            format!("{set}[grid]\n\"kicks.fraction\" = [0.1]\n[grid.kicks]\nfraction = [0.2]\n"),
            "kicks.fraction",
            "line 8",
        ),
        (
            format!("{set}\"kicks.fraction\" = 0.1\n[grid]\n\"kicks.fraction\" = [0.1, 0.2]\n"),
            "kicks.fraction",
            "line 7",
        ),
        (
            format!(
                "{set}[[members]]\n\"plate.radius\" = 0.1\n[[members]]\n\"plate.radius\" = 0.2\n\
                 plate = {{ radius = 0.3 }}\n"
            ),
            "plate.radius",
            "line 9",
        ),
        (
            format!("{set}kicks = 0.3\n[grid]\n\"kicks.fraction\" = [0.1]\n"),
            "kicks.fraction",
            "line 5",
        ),
        (
            format!("{set}\"kicks..fraction\" = 0.1\n"),
            "kicks..fraction",
            "line 5",
        ),
    ];
    for (i, (body, key, line)) in cases.iter().enumerate() {
        let p = plan(&d, &format!("dup{i}.toml"), body);
        let e = refused(&["ensemble", s(&p), "--out", s(&out)]);
        // Named at one of its lines, the other line in the reason.
        assert!(
            e.contains(&format!("dup{i}.toml line"))
                && e.contains(&format!(": {key} = "))
                && e.contains(line),
            "case {i}: {e}"
        );
        let e = refused(&["ensemble", s(&p), "--out", s(&out), "--list"]);
        assert!(e.contains(key), "{e}");
    }
    assert!(!out.exists());
}

#[test]
fn a_member_missing_or_changed_file_is_not_complete_for_ensemble_nor_merge() {
    let d = fresh_dir("ens-complete");
    let p = quick(&d, 2, 0.5);
    let out = d.join("out");
    ok_json(&["ensemble", s(&p), "--out", s(&out), "--json"]);
    let m1 = out.join("members/00001");
    type Change = fn(&Path);
    let changes: [(&str, &str, Change); 6] = [
        ("summary.json", "summary.json", |f| {
            std::fs::remove_file(f).unwrap()
        }),
        ("tracks.csv", "tracks.csv", |f| {
            let t = std::fs::read(f).unwrap();
            std::fs::write(f, &t[..t.len() / 2]).unwrap();
        }),
        ("impacts.csv", "impacts.csv", |f| {
            std::fs::remove_file(f).unwrap()
        }),
        ("scene.toml", "scene.toml", |f| {
            let t = std::fs::read_to_string(f).unwrap();
            std::fs::write(f, t.replace("duration = 0.5", "duration = 0.6")).unwrap();
        }),
        ("summary.json", "impacts", |f| {
            let mut v: Value = serde_json::from_slice(&std::fs::read(f).unwrap()).unwrap();
            v["impacts"] = Value::String("NaN".into());
            std::fs::write(f, v.to_string()).unwrap();
        }),
        ("summary.json", "tracks.speed_mean", |f| {
            let mut v: Value = serde_json::from_slice(&std::fs::read(f).unwrap()).unwrap();
            v["tracks"]["speed_mean"] = Value::String("fast".into());
            std::fs::write(f, v.to_string()).unwrap();
        }),
    ];
    for (file, named, change) in changes {
        let f = m1.join(file);
        let kept = std::fs::read(&f).unwrap();
        change(&f);
        // The same verdict from both commands: not complete, named by file (and field).
        let listed = ok_json(&["ensemble", s(&p), "--out", s(&out), "--list", "--json"]);
        assert_eq!(listed["complete"], 1, "{file}: {listed}");
        assert_eq!(listed["members"][1]["status"], "corrupt");
        let e = refused(&["ensemble", s(&p), "--out", s(&out)]);
        assert!(e.contains(file) && e.contains(named), "{e}");
        let e = refused(&["merge", s(&out)]);
        assert!(
            e.contains("corrupt member") && e.contains(file) && e.contains(named),
            "{e}"
        );
        assert!(!out.join("merged.csv").exists(), "merge wrote nothing");
        std::fs::write(&f, kept).unwrap();
    }
    ok_json(&["merge", s(&out), "--json"]);
}

#[test]
fn ensemble_files_are_read_with_a_size_limit() {
    let d = fresh_dir("ens-limit");
    let p = quick(&d, 1, 0.3);
    let out = d.join("out");
    ok_json(&["ensemble", s(&p), "--out", s(&out), "--json"]);
    let m0 = out.join("members/00000");
    // A summary that is /dev/zero, a manifest of 17 MB, a plan.json beyond its limit (sparse).
    let summary = m0.join("summary.json");
    let kept = std::fs::read(&summary).unwrap();
    std::fs::remove_file(&summary).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &summary).unwrap();
    let t = Instant::now();
    let e = refused(&["merge", s(&out)]);
    assert!(e.contains("summary.json") && e.contains("at most"), "{e}");
    assert!(t.elapsed() < Duration::from_secs(20));
    std::fs::remove_file(&summary).unwrap();
    std::fs::write(&summary, kept).unwrap();
    let manifest = m0.join("member.json");
    let kept = std::fs::read(&manifest).unwrap();
    let mut big = kept.clone();
    big.extend(std::iter::repeat_n(b' ', 17 << 20));
    std::fs::write(&manifest, big).unwrap();
    let e = refused(&["merge", s(&out)]);
    assert!(e.contains("member.json") && e.contains("at most"), "{e}");
    let e = refused(&["ensemble", s(&p), "--out", s(&out)]);
    assert!(e.contains("member.json") && e.contains("at most"), "{e}");
    std::fs::write(&manifest, kept).unwrap();
    let plan_json = out.join("plan.json");
    let f = std::fs::OpenOptions::new()
        .append(true)
        .open(&plan_json)
        .unwrap();
    f.set_len(200 << 20).unwrap();
    let e = refused(&["merge", s(&out)]);
    assert!(e.contains("plan.json") && e.contains("at most"), "{e}");
}

#[test]
fn plan_errors_name_their_line_and_key() {
    let d = fresh_dir("ens-lines");
    let out = d.join("out");
    let set = "[set]\nduration = 0.2\nfidelity = \"restitution\"\n";
    // (plan body, what the message must hold)
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            format!("{set}[grid]\n\"kicks.fraction\" = = [0.1]\n"),
            vec!["line 6"],
        ),
        (format!("seed = 1\nseed = 2\n{set}"), vec!["line 3", "seed"]),
        (
            format!("{set}[grid]\n\"kicks.fraction\" = [0.1, 70.0]\n"),
            vec!["line 6: kicks.fraction", "70"],
        ),
        (
            format!(
                "{set}[[members]]\n\"plate.radius\" = 0.1\n[[members]]\n\"plate.radius\" = -1\n"
            ),
            vec!["line 8: plate.radius"],
        ),
        (
            format!("members = [1, 2]\n{set}"),
            vec!["line 2: members", "entry 0"],
        ),
        (format!("replicates = 0\n{set}"), vec!["line 2: replicates"]),
        (
            format!("{set}[grid]\nworld_step = 0.001\n"),
            vec!["line 6: world_step", "array"],
        ),
        (
            "scene = \"nope.toml\"\n".to_string(),
            vec!["line 1: scene", "nope.toml"],
        ),
    ];
    for (i, (body, want)) in cases.iter().enumerate() {
        let p = d.join(format!("p{i}.toml"));
        let text = if body.starts_with("scene =") {
            body.clone()
        } else {
            format!("scene = \"{FIG1A}\"\n{body}")
        };
        std::fs::write(&p, text).unwrap();
        let e = refused(&["ensemble", s(&p), "--out", s(&out), "--list"]);
        assert!(e.contains(&format!("p{i}.toml")), "case {i}: {e}");
        for w in want {
            assert!(e.contains(w), "case {i}: {w:?} in {e}");
        }
    }
}

// The property test over plan files.

/// A value for a plan key: in range, at a bound, beyond it, of the wrong type.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Float(f64, f64, f64),
    Int(i64, i64, i64),
    Enum(&'static [&'static str]),
    /// Not a scene key.
    Unknown,
}

/// (dotted scene key, kind). Durations are short so that members that run are quick.
const SCENE_KEYS: &[(&str, Kind)] = &[
    ("duration", Kind::Float(0.0, 1e5, 0.02)),
    ("world_step", Kind::Float(1e-6, 1e-2, 1e-3)),
    ("seed", Kind::Int(0, i64::MAX, 7)),
    (
        "fidelity",
        Kind::Enum(&["restitution", "map", "chain", "auto"]),
    ),
    ("kicks.fraction", Kind::Float(0.0, 10.0, 0.2)),
    ("kicks.retention", Kind::Float(0.0, 1.0, 0.8)),
    ("plate.radius", Kind::Float(0.02, 10.0, 0.15)),
    ("sphere.diameter", Kind::Float(1e-6, 10.0, 1.49e-2)),
    ("model.restitution", Kind::Float(0.0, 1.5, 0.92)),
    ("kicks.fractoin", Kind::Unknown),
    ("plate.radius.x", Kind::Unknown),
];

fn scalar(kind: Kind, v: usize) -> String {
    match kind {
        Kind::Float(lo, hi, typical) => match v {
            0 => format!("{typical:e}"),
            1 => format!("{lo:e}"),
            2 => format!("{hi:e}"),
            3 => format!("{:e}", lo - lo.abs().max(1e-300) * 1e-9),
            4 => format!("{:e}", hi * (1.0 + 1e-9)),
            5 => "nan".into(),
            6 => "-inf".into(),
            _ => "\"fast\"".into(),
        },
        Kind::Int(lo, hi, typical) => match v {
            0 => typical.to_string(),
            1 => lo.to_string(),
            2 => hi.to_string(),
            3 => (lo as i128 - 1).to_string(),
            4 => "1.5".into(),
            _ => "\"three\"".into(),
        },
        Kind::Enum(names) => match v {
            0..=3 => format!("\"{}\"", names[v % names.len()]),
            4 => "\"warp\"".into(),
            _ => "3".into(),
        },
        Kind::Unknown => "0.1".into(),
    }
}

#[derive(Clone, Debug)]
struct PlanCase {
    /// `seed` and `replicates`: a variant each (0: left out).
    seed: usize,
    replicates: usize,
    /// `[set]` keys: (key index, value variant, written as a table).
    set: Vec<(usize, usize, bool)>,
    /// 0: no points, 1: a grid, 2: a members list, 3: both.
    points: usize,
    /// Grid axes or members entries: (key index, values' variants, as a table).
    axes: Vec<(usize, Vec<usize>, bool)>,
    /// A huge grid axis of this many values (0: none).
    huge: usize,
}

fn plan_case() -> impl Strategy<Value = PlanCase> {
    // Mostly values in range, so that many plans are valid and run; the rest hostile.
    let variant = || prop_oneof![12 => 0usize..3, 1 => 3usize..8];
    let key =
        || prop_oneof![10 => 0..SCENE_KEYS.len() - 2, 1 => SCENE_KEYS.len() - 2..SCENE_KEYS.len()];
    (
        prop_oneof![8 => Just(0usize), 1 => 1usize..6],
        prop_oneof![8 => Just(0usize), 4 => 1usize..3, 1 => 3usize..8],
        prop::collection::vec((key(), variant(), any::<bool>()), 0..3),
        prop_oneof![1 => Just(0usize), 5 => Just(1), 5 => Just(2), 1 => Just(3)],
        prop::collection::vec(
            (
                key(),
                prop_oneof![1 => prop::collection::vec(variant(), 0..1), 9 => prop::collection::vec(variant(), 1..4)],
                any::<bool>(),
            ),
            0..3,
        ),
        prop_oneof![12 => Just(0usize), 1 => Just(60), 1 => Just(100_001)],
    )
        .prop_map(|(seed, replicates, set, points, axes, huge)| PlanCase {
            seed,
            replicates,
            set,
            points,
            axes,
            huge,
        })
}

/// A key's line: `"a.b" = v` at the top of its table, or in a sub-table `[T.a]` (then `b = v`).
fn key_lines(table: &str, entries: &[(&str, String, bool)]) -> String {
    let mut top = String::new();
    let mut subs = String::new();
    for (key, value, as_table) in entries {
        match key.rsplit_once('.') {
            Some((head, leaf)) if *as_table => {
                subs += &format!("[{table}.{head}]\n{leaf} = {value}\n")
            }
            _ => top += &format!("\"{key}\" = {value}\n"),
        }
    }
    format!("[{table}]\n{top}{subs}")
}

impl PlanCase {
    /// The plan's text (its base scene is `base.toml` beside it) and the keys it writes.
    fn text(&self) -> (String, Vec<String>) {
        let mut t = String::from("scene = \"base.toml\"\n");
        let mut written: Vec<String> = ["scene", "seed", "replicates", "set", "grid", "members"]
            .map(String::from)
            .to_vec();
        t += &match self.seed {
            0 => String::new(),
            1 => "seed = 0\n".into(),
            2 => "seed = 9223372036854775807\n".into(),
            3 => "seed = -1\n".into(),
            4 => "seed = \"x\"\n".into(),
            _ => "seed = 5\n".into(),
        };
        t += &match self.replicates {
            0 => String::new(),
            1 => "replicates = 2\n".into(),
            2 => "replicates = 3\n".into(),
            3 => "replicates = 10000\n".into(),
            4 => "replicates = 10001\n".into(),
            5 => "replicates = 0\n".into(),
            6 => "replicates = 1.5\n".into(),
            _ => "replicates = -3\n".into(),
        };
        let set: Vec<(&str, String, bool)> = self
            .set
            .iter()
            .map(|&(k, v, tab)| (SCENE_KEYS[k].0, scalar(SCENE_KEYS[k].1, v), tab))
            .collect();
        written.extend(set.iter().map(|(k, _, _)| k.to_string()));
        if !set.is_empty() {
            // Two keys of one sub-table in one plan would write its header twice (a TOML
            // error of its own): keep the first of each.
            t += &dedup_tables("set", &set);
        }
        let mut axes: Vec<(&str, Vec<String>, bool)> = self
            .axes
            .iter()
            .map(|(k, vs, tab)| {
                (
                    SCENE_KEYS[*k].0,
                    vs.iter().map(|&v| scalar(SCENE_KEYS[*k].1, v)).collect(),
                    *tab,
                )
            })
            .collect();
        if self.huge > 0 {
            let n = self.huge;
            axes.push((
                "kicks.retention",
                (0..n)
                    .map(|i| format!("{:e}", i as f64 / n as f64))
                    .collect(),
                false,
            ));
        }
        written.extend(axes.iter().map(|(k, _, _)| k.to_string()));
        if self.points & 1 == 1 {
            let grid: Vec<(&str, String, bool)> = axes
                .iter()
                .map(|(k, vs, tab)| (*k, format!("[{}]", vs.join(", ")), *tab))
                .collect();
            t += &if grid.is_empty() {
                "[grid]\n".to_string()
            } else {
                dedup_tables("grid", &grid)
            };
        }
        if self.points & 2 == 2 {
            for (k, vs, _) in &axes {
                for v in vs.iter().take(3) {
                    t += &format!("[[members]]\n\"{k}\" = {v}\n");
                }
            }
            if axes.is_empty() {
                t += "members = []\n";
            }
        }
        // A TOML error names the key as written on its line: the last part of a table's key.
        let leaves: Vec<String> = written
            .iter()
            .filter_map(|k| k.rsplit_once('.').map(|(_, leaf)| leaf.to_string()))
            .collect();
        written.extend(leaves);
        (t, written)
    }
}

/// [`key_lines`] with at most one key per sub-table (TOML forbids a table header twice).
fn dedup_tables(table: &str, entries: &[(&str, String, bool)]) -> String {
    let mut heads = std::collections::HashSet::new();
    let kept: Vec<(&str, String, bool)> = entries
        .iter()
        .map(|(k, v, tab)| {
            let head = k.rsplit_once('.').map(|(h, _)| h.to_string());
            let tab = *tab && head.is_some_and(|h| heads.insert(h));
            (*k, v.clone(), tab)
        })
        .collect();
    key_lines(table, &kept)
}

static PLANS_RAN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
static PLANS_CHECKED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

const BASE: &str = "duration = 0.05\nfidelity = \"restitution\"\n[plate]\nrim_height = 0.05\n\
                    [[spheres]]\nposition = [0.0, 0.0, 0.02]\n";

fn check_plan(dir: &Path, case: &PlanCase, n: usize) -> Result<(), TestCaseError> {
    use leidenfrost::world::ensemble::load_plan;
    use leidenfrost::world::sim::{RunOptions, run_collected};
    PLANS_CHECKED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let (text, written) = case.text();
    let p = dir.join("plan.toml");
    std::fs::write(&p, &text).unwrap();
    let verdict = match load_plan(&p) {
        Err(e) => {
            let msg = e.to_string();
            if std::env::var_os("PLAN_PROPS_DEBUG").is_some() {
                eprintln!("refused: {msg}");
            }
            prop_assert!(e.is_bad_input(), "not bad input: {msg}\n{text}");
            prop_assert!(
                msg.contains("plan.toml line ") || msg.contains("base.toml line "),
                "no file and line named: {msg}\n{text}"
            );
            prop_assert!(
                written.iter().any(|k| msg.contains(k.as_str())),
                "names none of the keys written: {msg}\n{text}"
            );
            2
        }
        Ok(plan) => {
            prop_assert!(!plan.members.is_empty() && plan.members.len() <= 100_000);
            prop_assert_eq!(plan.members.len() % plan.points, 0);
            for (i, m) in plan.members.iter().enumerate() {
                prop_assert_eq!(m.id, i);
            }
            let m = &plan.members[n % plan.members.len()];
            let opts = RunOptions {
                fidelity: Some(leidenfrost::world::scene::Fidelity::Restitution),
                duration: Some(m.scene.duration.min(0.02)),
                threads: 1,
                interrupt: None,
                cache_dir: None,
            };
            match run_collected(&m.scene, &opts) {
                Ok(out) => {
                    let s = out.summary;
                    prop_assert!(
                        s.mean_bounce_height.is_finite() && s.mean_horizontal_speed.is_finite(),
                        "non-finite summary {s:?}\n{text}"
                    );
                }
                Err(e) => prop_assert!(e.is_bad_input(), "run failed: {e}\n{text}"),
            }
            PLANS_RAN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            0
        }
    };
    // Every fourth case through the binary as well: the same verdict, never a panic or an
    // abort; a valid plan's first member run and merged; the plan and its scene untouched.
    if n.is_multiple_of(4) {
        let out = dir.join(format!("out{n}"));
        let o = run(&["ensemble", s(&p), "--out", s(&out), "--list", "--json"]);
        let err = String::from_utf8_lossy(&o.stderr);
        prop_assert_eq!(o.status.code(), Some(verdict), "{}\n{}", err, text);
        if verdict == 0 {
            let listed: Value = serde_json::from_slice(&o.stdout).unwrap();
            let count = listed["members"].as_array().unwrap().len();
            let first_quick = !text.contains("duration");
            if first_quick && count <= 1000 {
                let shard = format!("0/{count}");
                let o = run(&["ensemble", s(&p), "--out", s(&out), "--shard", &shard]);
                let err = String::from_utf8_lossy(&o.stderr);
                prop_assert!(
                    matches!(o.status.code(), Some(0 | 2)),
                    "{:?}: {}\n{}",
                    o.status,
                    err,
                    text
                );
                if o.status.success() {
                    let o = run(&["merge", s(&out), "--json"]);
                    prop_assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                }
            }
        }
        prop_assert_eq!(std::fs::read_to_string(&p).unwrap(), text.clone());
        prop_assert_eq!(
            std::fs::read_to_string(dir.join("base.toml")).unwrap(),
            BASE
        );
    }
    Ok(())
}

#[test]
fn hostile_plans_are_refused_by_line_and_key_or_expanded_and_run_to_finite_results() {
    let d = fresh_dir("ens-props");
    std::fs::write(d.join("base.toml"), BASE).unwrap();
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(160);
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    });
    let n = std::sync::atomic::AtomicUsize::new(0);
    let result = runner.run(&plan_case(), |c| {
        let i = n.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        match std::panic::catch_unwind(|| check_plan(&d, &c, i)) {
            Ok(r) => r,
            Err(_) => Err(TestCaseError::fail(format!("panicked on\n{}", c.text().0))),
        }
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (ran, checked) = (
        PLANS_RAN.load(std::sync::atomic::Ordering::Relaxed),
        PLANS_CHECKED.load(std::sync::atomic::Ordering::Relaxed),
    );
    eprintln!("{ran} of {checked} hostile plans expanded and ran; the rest were refused");
    assert!(
        ran * 10 >= checked && ran * 10 <= checked * 9,
        "{ran} of {checked} ran"
    );
}
