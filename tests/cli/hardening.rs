//! Nothing lost, nothing clobbered: signals, broken pipes, bounded input, cost estimates,
//! strict arrays, stale temporary files. Each test is one class of hostile input.

// A build without the recording runs the tests that need none; what only those use is idle.
#![cfg_attr(not(feature = "recording"), allow(dead_code, unused_imports))]

use crate::common;

use crate::support::*;
use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Starts `run` on fig1a for 60 s with every output, waits until it is well into the run,
/// sends `signal`, and returns the exit status and the directory.
#[cfg(feature = "recording")]
fn signalled_run(name: &str, signal: i32) -> (std::process::ExitStatus, PathBuf, String) {
    let d = fresh_dir(name);
    let mut child = bin()
        .current_dir(&d)
        .args([
            "run",
            FIG1A,
            "--duration",
            "60",
            "--no-scene-outputs",
            "--rrd",
            "r.rrd",
            "--tracks",
            "t.csv",
            "--impacts",
            "i.csv",
            "--plot",
            "p.png",
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The run is under way once its temporary tracks table has grown past its header.
    let start = Instant::now();
    loop {
        let grown = std::fs::read_dir(&d).unwrap().flatten().any(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with(".t.csv.") && e.metadata().is_ok_and(|m| m.len() > 10_000)
        });
        if grown {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended too soon"
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    unsafe {
        libc::kill(child.id() as i32, signal);
    }
    let status = child.wait().unwrap();
    let mut stdout = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    (status, d, stdout)
}

#[cfg(feature = "recording")]
#[test]
fn sigterm_and_sighup_end_a_run_with_complete_outputs_marked_interrupted() {
    for (signal, code) in [(libc::SIGTERM, 143), (libc::SIGHUP, 129)] {
        let (status, d, stdout) = signalled_run(&format!("sig{signal}"), signal);
        assert_eq!(status.code(), Some(code), "signal {signal}");
        // Every output whole, no temporary left.
        assert_eq!(
            listing(&d),
            ["i.csv", "p.png", "r.rrd", "t.csv"],
            "signal {signal}"
        );
        let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        assert_eq!(summary["interrupted"], true);
        let t = summary["duration"].as_f64().unwrap();
        assert!(t > 0.0 && t < 60.0, "{t}");
        let tracks = std::fs::read_to_string(d.join("t.csv")).unwrap();
        assert!(tracks.starts_with("t,id,x,y,z,vx,vy,vz\n") && tracks.lines().count() > 10);
        common::verify(&d.join("r.rrd"));
        let rec =
            leidenfrost::output::recording::inspect::RecordingFile::read(&d.join("r.rrd")).unwrap();
        assert!(
            rec.entity_paths().iter().any(|p| p == "/run/status"),
            "the recording says it is partial: {:?}",
            rec.entity_paths()
        );
    }
}

#[test]
fn a_signal_to_a_command_that_cannot_stop_early_removes_its_temporaries() {
    let d = fresh_dir("sweep-term");
    let mut child = bin()
        .current_dir(&d)
        .args([
            "sweep", "--points", "400", "--out", "c.csv", "--plot", "p.png",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    unsafe {
        libc::kill(child.id() as i32, libc::SIGTERM);
    }
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143));
    assert!(listing(&d).is_empty(), "{:?}", listing(&d));
}

#[test]
fn a_closed_pipe_ends_quietly_without_a_panic() {
    let mut child = bin()
        .args(["sweep", "--points", "30"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader is gone before anything is printed
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        out.status.signal() == Some(libc::SIGPIPE) || out.status.code() == Some(0),
        "{:?}",
        out.status
    );
}

#[cfg(feature = "recording")]
#[test]
fn leftovers_of_a_killed_run_are_removed_by_the_next_run_of_the_same_outputs() {
    let d = fresh_dir("stale");
    // A dead process's temporaries (pid 1 never runs leidenfrost; 999999 is beyond pid_max).
    let stale = [
        ".t.csv.999999-0.partial.csv",
        "..r.rrd.999999-0.partial.rrd.999999-1.partial.rrd",
    ];
    for s in stale {
        std::fs::write(d.join(s), "junk").unwrap();
    }
    std::fs::write(d.join("keep.csv"), "mine").unwrap();
    let o = run_in(
        &d,
        &[
            "run",
            FIG1A,
            "--duration",
            "0.2",
            "--no-scene-outputs",
            "--tracks",
            "t.csv",
            "--rrd",
            "r.rrd",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(listing(&d), ["keep.csv", "r.rrd", "t.csv"]);
}

#[test]
fn unbounded_and_ragged_inputs_are_refused_with_the_line() {
    let d = fresh_dir("inputs");
    // /dev/zero as a scene: refused after 16 MiB, not read until memory runs out.
    let e = refused_in(&d, &["run", "/dev/zero"]);
    assert!(e.contains("at most 16777216 bytes"), "{e}");
    std::fs::write(d.join("ragged.csv"), "t_in,t_out\n0,0.01\n0.2,0.21,9\n").unwrap();
    let e = refused_in(&d, &["analyze", "--contacts", "ragged.csv"]);
    assert!(
        e.contains("ragged.csv line 3") && e.contains("2 fields"),
        "{e}"
    );
    std::fs::write(d.join("huge.csv"), "t_in,t_out\n0,0.01\n1e300,1e301\n").unwrap();
    let e = refused_in(&d, &["analyze", "--contacts", "huge.csv"]);
    assert!(
        e.contains("huge.csv line 3, column t_in") && e.contains("1e9"),
        "{e}"
    );
    // One flight of 1e5 s sampled every ms would be 1e8 rows: refused, naming the flag.
    std::fs::write(d.join("long.csv"), "t_in,t_out\n0,0.01\n100000,100000.01\n").unwrap();
    let e = refused_in(
        &d,
        &[
            "analyze",
            "--contacts",
            "long.csv",
            "--trajectory",
            "tr.csv",
        ],
    );
    assert!(e.contains("--trajectory-interval"), "{e}");
    assert_eq!(listing(&d), ["huge.csv", "long.csv", "ragged.csv"]);
}

#[test]
fn line_numbers_of_a_large_contacts_file_are_right_at_its_end() {
    // The counter is incremental (was quadratic): a bad row after 200 000 good ones, and blank
    // lines on the way, is still named by its line.
    let d = fresh_dir("lines");
    let mut text = String::from("t_in,t_out\n");
    for i in 0..200_000 {
        text += &format!("{}.0,{}.005\n", i, i);
        if i % 50_000 == 0 {
            text += "\n";
        }
    }
    text += "1.0,1.1\n";
    std::fs::write(d.join("c.csv"), &text).unwrap();
    let e = refused_in(&d, &["analyze", "--contacts", "c.csv"]);
    assert!(
        e.contains(&format!("c.csv line {}", text.lines().count())),
        "{e}"
    );
}

#[test]
fn work_of_hours_is_refused_unless_confirmed() {
    let d = fresh_dir("cost");
    let e = refused_in(&d, &["bounce", "--bounces", "10000000"]);
    assert!(e.contains("estimated") && e.contains("--yes"), "{e}");
    std::fs::write(
        d.join("long.toml"),
        "duration = 1e5\nworld_step = 1e-6\n[[spheres]]\nposition = [0, 0, 0.03]\n[output]\ntracks = \"t.csv\"\n",
    )
    .unwrap();
    let e = refused_in(&d, &["run", "long.toml"]);
    // 1e11 world steps: days (the world step's fixed cost counted, issue 19).
    assert!(
        e.contains("estimated") && (e.contains("h:") || e.contains("days:")),
        "{e}"
    );
    assert_eq!(
        listing(&d),
        ["long.toml"],
        "nothing written before the refusal"
    );
    // Confirmed, the same estimate lets the work start (stopped here by a short duration).
    let o = run_in(
        &d,
        &[
            "run",
            "long.toml",
            "--duration",
            "0.001",
            "--yes",
            "--no-scene-outputs",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn arrays_of_the_wrong_length_and_starts_beyond_the_model_are_refused_by_key() {
    use leidenfrost::world::scene::parse_scene;
    let cases = [
        (
            "[[spheres]]\nposition = [0, 0, 0.03, 99]\n",
            "line 2: spheres[0].position",
            "exactly 3",
        ),
        (
            "[[spheres]]\nposition = [0, 0]\n",
            "line 2: spheres[0].position",
            "length 3",
        ),
        (
            "[[spheres]]\nposition = [0, 0, 0.03]\nvelocity = [0, 0, 0, 1]\n",
            "line 3: spheres[0].velocity",
            "exactly 3",
        ),
        (
            "[spawn]\ncount = 2\nregion = [-0.1, 0.1, -0.1, 0.1, 5]\ndrop_height = [0.01, 0.02]\n",
            "line 3: spawn.region",
            "exactly 4",
        ),
        (
            "[model]\nmap_speed_range = [0.1, 1, 2]\n[[spheres]]\nposition = [0, 0, 0.03]\n",
            "line 2: model.map_speed_range",
            "exactly 2",
        ),
        (
            "seed = 9223372036854775808\n[[spheres]]\nposition = [0, 0, 0.03]\n",
            "line 1: seed",
            "2^63 - 1",
        ),
        (
            "[[spheres]]\nposition = [0, 0, 0.03]\nvelocity = [0, 0, -60]\n",
            "line 3: spheres[0].velocity",
            "50 m/s",
        ),
        (
            "gravity = 20.0\n[[spheres]]\nposition = [0, 0, 90]\n",
            "line 3: spheres[0].position",
            "50 m/s",
        ),
    ];
    for (text, key, range) in cases {
        let e = parse_scene(text, "bad.toml").unwrap_err().to_string();
        assert!(
            e.contains(&format!("bad.toml {key}")) && e.contains(range),
            "{text}\n{e}"
        );
    }
    // At the bounds: accepted.
    parse_scene(
        "seed = 9223372036854775807\n[[spheres]]\nposition = [0, 0, 0.03]\nvelocity = [0, 0, -49]\n",
        "ok.toml",
    )
    .unwrap();
}
#[path = "hostile/ensembles.rs"]
mod ensembles;
#[path = "hostile/inputs.rs"]
mod inputs;
#[path = "hostile/outputs.rs"]
mod outputs;
#[path = "hostile/writes.rs"]
mod writes;
