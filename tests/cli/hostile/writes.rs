//! Issue 19, classes 3, 5 and 6: write failures of stdout and stderr (exit 1, never a panic),
//! signals during the response map's build (stopped within a second, nothing left), and work
//! estimates that cover the maps and every command whose work grows with its input (checked
//! against measured wall time).

use crate::support::{CROWD, FIG1A, LIFETIME, bin, fresh_dir, listing};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

/// A file that refuses every write with ENOSPC, if this system has one.
fn full() -> Option<File> {
    File::options().write(true).open("/dev/full").ok()
}

/// Runs `args` in `dir` with stdout (`which` = 1) or stderr (2) on /dev/full.
fn onto_full(dir: &Path, args: &[&str], which: u8) -> Option<Output> {
    let f = full()?;
    let mut c = bin();
    c.current_dir(dir).args(args).stdin(Stdio::null());
    if which == 1 {
        c.stdout(f).stderr(Stdio::piped());
    } else {
        c.stdout(Stdio::piped()).stderr(f);
    }
    Some(c.output().unwrap())
}

const TRACKS_CSV: &str = "frame,particle,x,y\n0,0,10,10\n1,0,11,10\n2,0,12,11\n3,0,13,11\n\
                          4,0,14,12\n5,0,15,12\n0,1,50,50\n1,1,50,51\n2,1,51,52\n3,1,52,52\n\
                          4,1,53,53\n5,1,53,54\n";

#[test]
fn write_failures_of_stdout_and_stderr_end_with_exit_1_never_a_panic() {
    let d = fresh_dir("full");
    if full().is_none() {
        eprintln!("skipped: no /dev/full here");
        return;
    }
    std::fs::write(d.join("t.csv"), TRACKS_CSV).unwrap();
    let tracks = [
        "tracks",
        "t.csv",
        "--metres-per-pixel",
        "1e-3",
        "--fps",
        "100",
    ];
    // stdout full: exit 1 and a message naming stdout on stderr, text and JSON alike.
    let stdout_cases: Vec<Vec<&str>> = vec![
        vec!["impact", "--json"],
        vec!["impact"],
        vec!["sweep", "--points", "3", "--json"],
        vec!["sweep", "--points", "3"],
        tracks.to_vec(),
        [&tracks[..], &["--json"]].concat(),
        vec!["--help"],
        vec!["--version"],
        vec!["run", "--help"],
    ];
    for args in &stdout_cases {
        let o = onto_full(&d, args, 1).unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("stdout") && err.contains("No space left"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // stderr full: exit 1 (nothing can say why), whether the error is bad input, a usage error
    // of clap's or a run-time failure, and the result still on stdout where there is one.
    let stderr_cases: [&[&str]; 5] = [
        &["run", "nope.toml"],
        &["impact", "--height", "-1"],
        &["run", "--no-such-flag"],
        &["tracks", "missing.csv"],
        &["bounce", "--bounces", "10000000"],
    ];
    for args in stderr_cases {
        let o = onto_full(&d, args, 2).unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    // A command that has nothing to say on stderr is not failed by it.
    let o = onto_full(&d, &["impact", "--json"], 2).unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("rebound_height"));
    // Outputs are files, written whole even when stdout then fails.
    let o = onto_full(&d, &["impact", "--trace", "tr.csv"], 1).unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(listing(&d), ["t.csv", "tr.csv"]);
}

/// A one-sphere scene at map detail whose map takes minutes to build (`map_points` speeds at
/// `masses` masses).
fn slow_map_scene(dir: &Path, points: usize, masses: usize) -> String {
    let ageing = if masses > 1 {
        format!("[ageing]\nmass_loss = 1.5e-7\nmap_masses = {masses}\n")
    } else {
        String::new()
    };
    let text = format!(
        "duration = 2.0\nfidelity = \"map\"\n[model]\nmap_points = {points}\n{ageing}\
         [[spheres]]\nposition = [0, 0, 0.03]\n"
    );
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    "scene.toml".into()
}

/// Starts `args` in `dir` (the map build under way after `wait`), sends `signal`, and returns
/// the exit code and how long the process took to end after the signal.
fn signal_during_build(dir: &Path, args: &[&str], wait: Duration, signal: i32) -> (i32, Duration) {
    let mut child = bin()
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(wait);
    assert!(
        child.try_wait().unwrap().is_none(),
        "{args:?} ended before the signal"
    );
    let sent = Instant::now();
    unsafe {
        libc::kill(child.id() as i32, signal);
    }
    let status = child.wait().unwrap();
    (status.code().unwrap_or(-1), sent.elapsed())
}

/// Every file in the cache `dir` is a whole map (none partial, none a temporary).
fn cache_whole(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut n = 0;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        assert!(
            name.starts_with("map-") && name.ends_with(".json"),
            "a temporary left in the cache: {name}"
        );
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(e.path()).unwrap()).expect("a whole map");
        assert!(v["points"].as_array().is_some_and(|p| !p.is_empty()));
        n += 1;
    }
    n
}

#[test]
fn a_signal_stops_the_response_map_build_within_a_second_and_leaves_nothing() {
    // The bound is generous (a correctness check on a loaded machine, not a benchmark): the
    // build itself would take minutes.
    let bound = Duration::from_secs(3);
    let wait = Duration::from_millis(1500);
    // (name, arguments, map_points, map_masses, signal, what the directory holds after)
    type Case<'a> = (&'a str, &'a [&'a str], usize, usize, i32, &'a [&'a str]);
    let cases: [Case; 5] = [
        (
            "run-term",
            &["run", "scene.toml", "--tracks", "t.csv", "--plot", "p.png"],
            10_000,
            1,
            libc::SIGTERM,
            &["plan.toml", "scene.toml"],
        ),
        (
            "run-int",
            &["run", "scene.toml", "--rrd", "r.rrd", "--json"],
            400,
            12,
            libc::SIGINT,
            &["plan.toml", "scene.toml"],
        ),
        (
            "map-error-hup",
            &["map-error", "scene.toml", "--out", "e.csv"],
            10_000,
            1,
            libc::SIGHUP,
            &["plan.toml", "scene.toml"],
        ),
        (
            "render-term",
            &[
                "render",
                "scene.toml",
                "--out",
                "frames",
                "--truth",
                "truth.csv",
                "--width",
                "64",
                "--height",
                "64",
            ],
            10_000,
            1,
            libc::SIGTERM,
            &["plan.toml", "scene.toml"],
        ),
        (
            "ensemble-int",
            &["ensemble", "plan.toml", "--out", "ens"],
            10_000,
            1,
            libc::SIGINT,
            &["ens", "plan.toml", "scene.toml"],
        ),
    ];
    for (name, args, points, masses, signal, left) in cases {
        let d = fresh_dir(&format!("mapsig-{name}"));
        slow_map_scene(&d, points, masses);
        std::fs::write(
            d.join("plan.toml"),
            "scene = \"scene.toml\"\nseed = 1\nreplicates = 2\n",
        )
        .unwrap();
        let cache = d.join("cache");
        let mut all: Vec<&str> = args.to_vec();
        all.extend(["--cache-dir", cache.to_str().unwrap()]);
        let (code, took) = signal_during_build(&d, &all, wait, signal);
        assert_eq!(code, 128 + signal, "{name}");
        assert!(took < bound, "{name}: {took:?} after the signal");
        cache_whole(&cache);
        let _ = std::fs::remove_dir_all(&cache);
        assert_eq!(listing(&d), left, "{name}: no output, no temporary");
        if name == "ensemble-int" {
            // The plan is recorded; no member, complete or partial.
            let members = d.join("ens").join("members");
            assert!(
                !members.exists() || listing(&members).is_empty(),
                "{:?}",
                listing(&members)
            );
        }
    }
}

/// The "estimated ..." line a command prints on stderr before its work, if it does within
/// `within`; the process is killed then.
fn announced(dir: &Path, args: &[&str], within: Duration) -> Option<String> {
    let mut child = bin()
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(|l| l.ok()) {
            if line.contains("estimated") {
                let _ = tx.send(line);
                return;
            }
        }
    });
    let line = rx.recv_timeout(within).ok();
    let _ = child.kill();
    let _ = child.wait();
    line
}

/// Seconds in `human`'s words ("40 s", "17 min", "3.5 h").
fn seconds_in(line: &str) -> f64 {
    let words: Vec<&str> = line.split_whitespace().collect();
    let k = words
        .iter()
        .position(|w| *w == "estimated")
        .expect("an estimate");
    let k = if words[k + 1] == "an" { k + 1 } else { k };
    let v: f64 = words[k + 1].parse().unwrap();
    let unit = words[k + 2].trim_end_matches([',', ':', ')']);
    v * match unit {
        "s" => 1.0,
        "min" => 60.0,
        "h" => 3600.0,
        "days" => 86400.0,
        u => panic!("unit {u} in {line}"),
    }
}

#[test]
fn work_of_hours_is_refused_without_yes_maps_included() {
    let d = fresh_dir("estimates-refused");
    // Maps of 10 000 speeds at 64 masses of an N = 801 chain: hours of chain impacts before the
    // first step.
    slow_map_scene(&d, 10_000, 64);
    let slow = std::fs::read_to_string(d.join("scene.toml")).unwrap();
    std::fs::write(
        d.join("scene.toml"),
        slow.replace("[model]\n", "[model]\nn = 801\n"),
    )
    .unwrap();
    std::fs::write(d.join("v.csv"), TRACKS_CSV).unwrap();
    let refused_cases: [&[&str]; 4] = [
        &["run", "scene.toml", "--cache-dir", "cache"],
        &["map-error", "scene.toml", "--cache-dir", "cache"],
        &[
            "render",
            "scene.toml",
            "--out",
            "frames",
            "--cache-dir",
            "cache",
        ],
        // Frames: a day of 125 fps video.
        &[
            "render",
            FIG1A,
            "--fidelity",
            "restitution",
            "--duration",
            "86400",
            "--out",
            "v.mp4",
        ],
    ];
    for args in refused_cases {
        let o = bin().current_dir(&d).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("estimated") && err.contains("--yes"),
            "{args:?}: {err}"
        );
        assert_eq!(
            listing(&d),
            ["scene.toml", "v.csv"],
            "{args:?}: nothing written, no map built"
        );
    }
}

#[test]
fn work_of_minutes_is_announced_maps_included() {
    let d = fresh_dir("estimates");
    std::fs::write(d.join("v.csv"), TRACKS_CSV).unwrap();
    // One sphere for 1e5 s: minutes (it was estimated at 60 s and ran for ten): announced.
    std::fs::write(
        d.join("one.toml"),
        "fidelity = \"restitution\"\n[[spheres]]\nposition = [0, 0, 0.03]\n",
    )
    .unwrap();
    let line = announced(
        &d,
        &["run", "one.toml", "--duration", "1e5"],
        Duration::from_secs(20),
    )
    .expect("announced");
    let s = seconds_in(&line);
    assert!((300.0..3600.0).contains(&s), "{line}");
    // Maps of 10 000 speeds at three masses: minutes before the 2 s run, announced.
    slow_map_scene(&d, 10_000, 3);
    let line = announced(
        &d,
        &["run", "scene.toml", "--cache-dir", "cache2"],
        Duration::from_secs(20),
    )
    .expect("announced");
    assert!(seconds_in(&line) > 30.0, "{line}");
    // The bundled calibration (fig1a at map detail, 60 s per evaluation): announced.
    let line = announced(
        &d,
        &[
            "calibrate-kicks",
            "--video-tracks",
            "v.csv",
            "--metres-per-pixel",
            "1e-3",
            "--fps",
            "100",
            "--cache-dir",
            "cache2",
        ],
        Duration::from_secs(20),
    )
    .expect("announced");
    assert!(line.contains("evaluations"), "{line}");
    // Every evaluation of the fit runs fig1a.toml at its own (chain) detail: half an hour,
    // announced.
    let line = announced(
        &d,
        &[
            "calibrate-kicks",
            "--video-tracks",
            "v.csv",
            "--metres-per-pixel",
            "1e-3",
            "--fps",
            "100",
            "--scene",
            FIG1A,
            "--cache-dir",
            "cache2",
        ],
        Duration::from_secs(20),
    )
    .expect("announced");
    assert!(line.contains("fidelity chain"), "{line}");
}

/// `run ... --json`: its wall time and its CPU time (user and system) [s].
fn measured(dir: &Path, scene: &str, args: &[&str]) -> (f64, f64) {
    use std::io::Read;
    // Reaped below by wait4, which also gives its resource use.
    #[allow(clippy::zombie_processes)]
    let mut child = bin()
        .current_dir(dir)
        .args(["run", scene, "--no-scene-outputs", "--json"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdout = Vec::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_end(&mut stdout)
        .unwrap();
    // The child's own resource use, reaped here (std's Child is not waited on after this).
    let mut status = 0;
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as i32);
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "{args:?}: status {status}"
    );
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    let cpu = secs(usage.ru_utime) + secs(usage.ru_stime);
    let v: serde_json::Value = serde_json::from_slice(&stdout).unwrap();
    (v["wall_seconds"].as_f64().unwrap(), cpu)
}

#[test]
fn estimates_match_measured_time_on_the_bundled_scenes() {
    use leidenfrost::world::cost;
    use leidenfrost::world::scene::{Fidelity, load_scene};
    let d = fresh_dir("estimate-vs-time");
    let cache = d.join("cache");
    let c = cache.to_str().unwrap().to_string();
    // (scene, fidelity, duration): the map builds from a cold cache, then the stepping alone.
    let cases = [
        (FIG1A, Fidelity::Map, 1.0),    // the map: 200 impacts, then 5 spheres
        (LIFETIME, Fidelity::Map, 0.5), // 5 maps of 200 impacts
        (FIG1A, Fidelity::Chain, 0.3),  // live chains
        // 500 spheres, the map cached; a whole second, bounces and collisions (the regime the
        // per-sphere constant stands for: in 0.2 s the run was mostly its start and free fall,
        // 0.04 s on a fast machine, 4.3x under the estimate).
        (CROWD, Fidelity::Map, 1.0),
        (FIG1A, Fidelity::Restitution, 5.0), // world steps alone
    ];
    let mut report = Vec::new();
    for (scene, fidelity, duration) in cases {
        let sc = load_scene(Path::new(scene)).unwrap();
        let estimate = cost::run(&sc, fidelity, duration, Some(&cache));
        let (wall, cpu) = measured(
            &d,
            scene,
            &[
                "--fidelity",
                fidelity.name(),
                "--duration",
                &duration.to_string(),
                "--cache-dir",
                &c,
            ],
        );
        // The estimate is of wall time on an idle machine. On a loaded one (other tests, other
        // builds) the wall time grows but the CPU time does not: the time measured is the
        // smaller of the two (for the parallel map builds, the CPU time is up to `cores` times
        // the idle wall time, which the factor of 4 allows on 2 cores).
        let time = wall.min(cpu);
        let ratio = estimate / time;
        report.push(format!(
            "{} {} {duration} s: estimated {estimate:.2} s, measured {wall:.2} s wall, {cpu:.2} s \
             CPU",
            Path::new(scene).file_name().unwrap().to_string_lossy(),
            fidelity.name()
        ));
        assert!(
            (0.25..=4.0).contains(&ratio),
            "estimate / measured = {ratio:.2}:\n{}",
            report.join("\n")
        );
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn a_map_built_in_slices_is_the_unsliced_one_and_a_set_flag_stops_it_keeping_nothing() {
    use leidenfrost::chain::{ChainParams, ImpactConfig, Numerics, run_impact};
    use leidenfrost::error::Error;
    use leidenfrost::world::response::{MapSet, MapSpec, ResponseMap};
    use std::sync::atomic::AtomicBool;
    // Both policies and steppers: slicing (to look at the stop flag) changes no step.
    for (numerics, hot) in [
        (Numerics::default(), true),
        (Numerics::default(), false),
        (
            Numerics {
                policy: leidenfrost::chain::StepPolicy::Adaptive,
                ..Numerics::default()
            },
            true,
        ),
    ] {
        let spec = MapSpec {
            params: ChainParams::default(),
            hot,
            numerics,
            points: 5,
            speed_range: [0.05, 2.0],
        };
        let map = ResponseMap::build_until(&spec, Some(&AtomicBool::new(false))).unwrap();
        for (p, v) in map.points.iter().zip(spec.speeds().unwrap()) {
            let r = run_impact(&ImpactConfig::from_speed(spec.params, numerics, v, hot))
                .unwrap()
                .result;
            let release = (2.0 * spec.params.gravity * r.rebound_height).sqrt();
            assert_eq!(
                (p.release_speed.to_bits(), p.contact_time.to_bits()),
                (release.to_bits(), r.contact_time.to_bits()),
                "{v} m/s"
            );
        }
    }
    // A set flag: Interrupted, and the cache holds nothing (neither whole nor partial).
    let d = fresh_dir("map-stop");
    let spec = MapSpec {
        params: ChainParams::default(),
        hot: true,
        numerics: Numerics::default(),
        points: 50,
        speed_range: [0.05, 2.0],
    };
    let stop = AtomicBool::new(true);
    let e = ResponseMap::cached_until(&d, &spec, Some(&stop)).unwrap_err();
    assert!(matches!(e, Error::Interrupted(_)), "{e}");
    assert!(!e.is_bad_input());
    let masses = [0.9e-3, 1.75e-3];
    let e = MapSet::load_until(Some(&d), &spec, &masses, Some(&stop)).unwrap_err();
    assert!(e.to_string().contains("interrupted"), "{e}");
    assert!(listing(&d).is_empty(), "{:?}", listing(&d));
    // A temporary of a dead writer (pid 999999) is removed by the next store; the map is kept.
    let stale = d.join(format!(".map-{}.json.999999.1.partial", spec.key()));
    std::fs::write(&stale, "half a map").unwrap();
    let small = MapSpec { points: 4, ..spec };
    ResponseMap::cached(&d, &small).unwrap();
    assert_eq!(
        listing(&d),
        [format!("map-{}.json", small.key())],
        "the stale partial removed"
    );
}
