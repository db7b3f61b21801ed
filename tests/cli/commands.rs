//! The command line's contracts: JSON keys, exit code 2 on bad input, no partial files.

// A build without the recording runs the tests that need none; what only those use is idle.
#![cfg_attr(not(feature = "recording"), allow(dead_code, unused_imports))]

use crate::common;

use crate::support::*;
use std::process::Command;

#[test]
fn impact_json_has_the_contract_keys_and_writes_trace_and_plot() {
    let trace = temp_file("trace.csv");
    let plot = temp_file("fig4c.png");
    let v = ok_json(&[
        "impact",
        "--height",
        "0.035",
        "--hot",
        "--json",
        "--trace",
        trace.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    for key in [
        "drop_height",
        "rebound_height",
        "contact_time",
        "mean_force",
        "peak_force",
        "max_gap",
        "gap_frequency",
        "gap_cycles",
        "energy_change",
        "steps",
        "wall_seconds",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["drop_height"], 0.035);
    let csv = std::fs::read_to_string(&trace).unwrap();
    assert!(csv.starts_with("t,gap,pressure,area,centre_height,centre_velocity,plate_force"));
    assert!(csv.lines().count() > 1000);
    assert_eq!(&std::fs::read(&plot).unwrap()[..4], b"\x89PNG");
}

#[test]
fn cold_and_explicit_flags_are_honoured() {
    let v = ok_json(&["impact", "--cold", "--stepper", "explicit", "--json"]);
    assert_eq!(v["hot"], false);
    assert_eq!(v["stepper"], "explicit");
    assert_eq!(v["gap_cycles"], 0);
}

#[test]
fn over_large_step_exits_2_with_a_clear_message() {
    let out = run(&["impact", "--stepper", "explicit", "--dt", "1e-6", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("stability limit"), "{err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn bad_parameters_exit_2_and_leave_no_file() {
    let trace = temp_file("never.csv");
    for args in [
        vec!["impact", "--height", "-1"],
        vec!["impact", "--n", "2"],
        vec!["impact", "--tau", "0"],
        vec!["sweep", "--from", "0.1", "--to", "0.01"],
        vec!["impact", "--height", "nan"],
    ] {
        let mut a = args.clone();
        a.extend(["--json"]);
        if a[0] == "impact" {
            a.extend(["--trace", trace.to_str().unwrap()]);
        }
        let out = run(&a);
        assert_eq!(out.status.code(), Some(2), "{a:?}");
        assert!(!String::from_utf8_lossy(&out.stderr).is_empty());
        assert!(!trace.exists(), "{a:?} left a file");
    }
}

#[test]
fn flags_a_command_would_ignore_are_refused() {
    for (args, flag) in [
        (vec!["converge", "--ns", "11,21", "--n", "101"], "--n"),
        (vec!["tradeoff", "--n", "51"], "--n"),
        (
            vec!["calibrate-kappa", "--kappas", "2", "--kappa", "0.5"],
            "--kappa",
        ),
        (vec!["calibrate-alpha", "--alpha", "2e8"], "--alpha"),
        (
            vec!["impact", "--dt", "1e-6", "--accuracy", "5"],
            "--accuracy",
        ),
        (
            vec!["impact", "--dt", "1e-6", "--policy", "adaptive"],
            "--policy",
        ),
        (
            vec!["impact", "--trace-interval", "1e-5"],
            "--trace-interval",
        ),
        (
            vec!["impact", "--youngs-modulus", "1e5"],
            "--youngs-modulus",
        ),
        (vec!["bounce", "--bounces", "2", "--seed", "3"], "--seed"),
        (
            vec!["bounce", "--bounces", "2", "--alpha-spread", "0.1"],
            "--alpha-spread",
        ),
    ] {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(flag) && err.contains("does not use"),
            "{args:?}: {err}"
        );
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    // Given where they are used, the same flags are honoured.
    let v = ok_json(&["impact", "--dt", "1e-6", "--json"]);
    assert_eq!(v["dt"], 1e-6);
    assert_eq!(v["policy"], "fixed");
    for policy in ["adaptive", "fixed"] {
        let v = ok_json(&["impact", "--policy", policy, "--accuracy", "1e-2", "--json"]);
        assert_eq!(v["policy"], policy);
        assert!(v["rebound_height"].as_f64().unwrap() > 0.0);
    }
    // The level of detail in N: measured first, reported, and used.
    let v = ok_json(&["impact", "--n-auto", "--accuracy", "0.05", "--json"]);
    let chosen = v["n_choice"]["n"].as_u64().unwrap();
    assert!(chosen < 201 && v["n"].as_u64() == Some(chosen), "{v}");
    // The accuracy target is a relative error now: the old steps-per-transit values are out
    // of its range and refused with it.
    let out = run(&["impact", "--accuracy", "10", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--accuracy"));
    let v = ok_json(&["converge", "--ns", "11,21", "--json"]);
    assert_eq!(v["points"].as_array().unwrap().len(), 2);
}

#[test]
fn errors_name_the_flag_and_print_counts_as_integers() {
    let out = run(&["impact", "--n", "2"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--n = 2: accepted range is [3, 100000]"),
        "{err}"
    );
    let out = run(&["impact", "--gravity", "0"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--gravity = 0") && err.contains("fall back"),
        "{err}"
    );
    let out = run(&["run", "/nonexistent/leidenfrost/scene.toml"]);
    assert_eq!(out.status.code(), Some(2), "a missing scene is bad input");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot read /nonexistent/leidenfrost/scene.toml"),
        "{err}"
    );
    // An unstable step given on the command line is named as the flag.
    let out = run(&["impact", "--stepper", "explicit", "--dt", "1e-6"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--dt = 1.000e-6 s") && !err.contains("model.dt"),
        "{err}"
    );
}

#[test]
fn a_failure_while_writing_exits_1_and_leaves_no_file() {
    // The trace is written (to its temporary file), then the figure cannot be encoded (an
    // extension the image writer does not know; a long name no longer fails: any legal name
    // works): the write fails at run time, and neither output appears.
    let dir = temp_file("write-failure");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let trace = dir.join("trace.csv");
    let plot = dir.join("plot.toml");
    let out = run(&[
        "impact",
        "--trace",
        trace.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty());
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sweep_reports_points_and_equilibrium() {
    let out = temp_file("curves.csv");
    let plot = temp_file("fig4d.png");
    let v = ok_json(&[
        "sweep",
        "--from",
        "0.005",
        "--to",
        "0.08",
        "--points",
        "6",
        "--json",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 6);
    for p in points {
        for k in [
            "drop_height",
            "rebound_cold",
            "rebound_hot",
            "energy_loss",
            "energy_injection",
        ] {
            assert!(p[k].is_number(), "{k}");
        }
    }
    let eq = v["equilibrium_height"]
        .as_f64()
        .expect("an equilibrium in 0.5-8 cm");
    assert!((0.005..0.08).contains(&eq));
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 7);
    assert_eq!(&std::fs::read(&plot).unwrap()[..4], b"\x89PNG");
}

#[test]
fn calibrate_kappa_finds_an_optimum_near_the_papers() {
    let v = ok_json(&[
        "calibrate-kappa",
        "--kappa-from",
        "0.2",
        "--kappa-to",
        "1.4",
        "--kappas",
        "7",
        "--heights",
        "6",
        "--json",
    ]);
    let best = v["best_kappa"].as_f64().unwrap();
    assert!((0.4..=0.8).contains(&best), "best kappa {best}");
    assert_eq!(v["curve"].as_array().unwrap().len(), 7);
}

#[test]
fn converge_reports_each_n() {
    let v = ok_json(&["converge", "--ns", "11,51,101", "--json"]);
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 3);
    assert_eq!(pts[2]["n"], 101);
    assert!(pts[2]["energy_injection"].as_f64().unwrap() > 0.0);
}

#[test]
fn bounce_output_feeds_analyze_and_bad_contact_files_name_the_line() {
    let seq = temp_file("seq.csv");
    let v = ok_json(&[
        "bounce",
        "--height",
        "0.02",
        "--cold",
        "--bounces",
        "12",
        "--json",
        "--out",
        seq.to_str().unwrap(),
    ]);
    assert_eq!(v["bounces"].as_array().unwrap().len(), 12);
    let a = ok_json(&["analyze", "--contacts", seq.to_str().unwrap(), "--json"]);
    assert_eq!(a["contacts"], 12);
    let bad = temp_file("bad.csv");
    for (text, needle) in [
        ("t_in,t_out\n0.1,0.2\n0.05,0.06\n", "line 3"),
        ("t_in,t_out\n0.1,0.2\n0.15,0.3\n", "line 3"),
        ("t_in,t_out\n0.1,abc\n", "line 2"),
        ("t_in\n0.1\n", "t_out"),
        ("", "empty"),
    ] {
        std::fs::write(&bad, text).unwrap();
        let out = run(&["analyze", "--contacts", bad.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{text:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{text:?}: {err}");
    }
}

#[cfg(feature = "recording")]
#[test]
fn run_writes_its_outputs_and_refuses_bad_scenes() {
    let scene = temp_file("mini.toml");
    std::fs::write(
        &scene,
        "duration = 0.5\nfidelity = \"chain\"\n[plate]\nradius = 0.1\nrim_height = 0.1\n\
         [output]\ntrace_spheres = [0]\n[[spheres]]\nposition = [0.0, 0.0, 0.02]\n\
         [[spheres]]\nposition = [0.04, 0.0, 0.03]\n",
    )
    .unwrap();
    let (tracks, impacts, rrd, png) = (
        temp_file("t.csv"),
        temp_file("i.csv"),
        temp_file("run.rrd"),
        temp_file("tracks.png"),
    );
    let v = ok_json(&[
        "run",
        scene.to_str().unwrap(),
        "--json",
        "--tracks",
        tracks.to_str().unwrap(),
        "--impacts",
        impacts.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    for key in [
        "spheres",
        "duration",
        "impacts",
        "mean_bounce_height",
        "mean_horizontal_speed",
        "max_horizontal_speed",
        "fidelity",
        "wall_seconds",
        "realtime_factor",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["spheres"], 2);
    let t = std::fs::read_to_string(&tracks).unwrap();
    assert!(t.starts_with("t,id,x,y,z,vx,vy,vz"));
    let i = std::fs::read_to_string(&impacts).unwrap();
    assert!(i.starts_with("t,id,v_in,v_out,energy_change,contact_time,mass"));
    assert!(i.lines().count() > 3);
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
    assert!(std::fs::metadata(&rrd).unwrap().len() > 1000);

    let bad = temp_file("bad.toml");
    for (text, needle) in [
        (
            "duration = 1.0\n[plate]\nradius = 0.1\ncolour = 3\n",
            "line 4",
        ),
        (
            "[plate]\nradius = -1.0\n[[spheres]]\nposition = [0.0, 0.0, 0.01]\n",
            "plate.radius",
        ),
        (
            "dimensions = 4\n[[spheres]]\nposition = [0.0, 0.0, 0.01]\n",
            "dimensions",
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        let never = temp_file("never.csv");
        let out = run(&[
            "run",
            bad.to_str().unwrap(),
            "--tracks",
            never.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{text}: {err}");
        assert!(!never.exists());
    }
}

#[cfg(feature = "recording")]
#[test]
fn ctrl_c_ends_the_run_with_a_complete_recording_and_exit_130() {
    let rrd = temp_file("interrupted.rrd");
    let tracks = temp_file("interrupted.csv");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/fig1a.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_leidenfrost"))
        .env("LEIDENFROST_CACHE", temp_file("cache"))
        .args([
            "run",
            scene,
            "--no-scene-outputs",
            "--json",
            "--duration",
            "1000",
        ])
        .args([
            "--rrd",
            rrd.to_str().unwrap(),
            "--tracks",
            tracks.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    // Complete outputs, and an exit code that tells a scheduler the run was cut short.
    assert_eq!(out.status.code(), Some(130), "exit {:?}", out.status);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["interrupted"], true);
    assert!(v["duration"].as_f64().unwrap() < 1000.0);
    assert!(std::fs::read_to_string(&tracks).unwrap().lines().count() > 10);
    common::verify(&rrd);
}

#[test]
fn streamed_tables_are_the_tables_of_the_whole_run() {
    use leidenfrost::output::table::write_csv;
    use leidenfrost::world::scene::load_scene;
    use leidenfrost::world::sim::{RunOptions, run_collected};
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/fig1a.toml");
    let (tracks, impacts) = (
        temp_file("streamed-tracks.csv"),
        temp_file("streamed-impacts.csv"),
    );
    let out = run(&[
        "run",
        scene,
        "--no-scene-outputs",
        "--duration",
        "2",
        "--tracks",
        tracks.to_str().unwrap(),
        "--impacts",
        impacts.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let whole = run_collected(
        &load_scene(std::path::Path::new(scene)).unwrap(),
        &RunOptions {
            duration: Some(2.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(whole.impacts.len() > 20 && whole.tracks.len() > 1000);
    let (t_ref, i_ref) = (
        temp_file("whole-tracks.csv"),
        temp_file("whole-impacts.csv"),
    );
    write_csv(&t_ref, &whole.tracks).unwrap();
    write_csv(&i_ref, &whole.impacts).unwrap();
    for (a, b) in [(&tracks, &t_ref), (&impacts, &i_ref)] {
        assert!(
            std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
            "{} differs from {}",
            a.display(),
            b.display()
        );
    }
}

/// The stderr of a refusal (exit 2) of `args`.
fn refused(args: &[&str]) -> String {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    err
}

#[test]
fn flags_are_checked_before_any_input_is_read_and_named_as_flags() {
    let missing = "/nonexistent/leidenfrost/tracks.csv";
    let no_scene = "/nonexistent/leidenfrost/scene.toml";
    // A library key (`pair_cutoff`) named as the flag, before the scene or the tracks are read.
    for args in [
        vec!["tracks", missing, "--pair-cutoff", "0"],
        vec!["tracks", missing, "--scene", no_scene, "--pair-cutoff", "0"],
    ] {
        let err = refused(&args);
        assert_eq!(
            err.trim(),
            "error: invalid --pair-cutoff = 0: accepted range is [1e-9, 1e3]",
            "{args:?}"
        );
    }
    // A directory where the tracks file should be: unreadable, and still the flag is named.
    let dir = temp_file("tracks-dir");
    std::fs::create_dir_all(&dir).unwrap();
    let err = refused(&["tracks", dir.to_str().unwrap(), "--pair-cutoff", "-1"]);
    assert!(err.contains("invalid --pair-cutoff = -1"), "{err}");
    let err = refused(&["tracks", missing, "--pair-cutoff", "1", "--pair-bin", "2"]);
    assert!(
        err.contains("invalid --pair-bin = 2: accepted range is [1e-5, 1e0]"),
        "{err}"
    );
    // The flag of a valid cutoff passes: the missing file is the error then.
    let err = refused(&["tracks", missing, "--pair-cutoff", "0.1"]);
    assert!(
        err.contains("cannot read /nonexistent/leidenfrost/tracks.csv"),
        "{err}"
    );

    // --threads: one check and one message for every command that takes it, before its input.
    let plan = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/ensemble.toml");
    let out_dir = temp_file("threads-ensemble");
    let out_mp4 = temp_file("threads.mp4");
    for args in [
        vec!["run", no_scene, "--threads", "5000"],
        vec![
            "render",
            no_scene,
            "--out",
            out_mp4.to_str().unwrap(),
            "--threads",
            "5000",
        ],
        vec![
            "ensemble",
            plan,
            "--out",
            out_dir.to_str().unwrap(),
            "--threads",
            "5000",
        ],
    ] {
        let err = refused(&args);
        assert_eq!(
            err.trim(),
            "error: invalid --threads = 5000: accepted range is [0, 1024]",
            "{args:?}"
        );
    }
    assert!(!out_dir.exists(), "nothing written for a refused flag");
    // The largest accepted count is not refused as a flag (the missing scene is the error).
    let err = refused(&["run", no_scene, "--threads", "1024"]);
    assert!(err.contains("cannot read"), "{err}");

    // --duration before the scene; a scene's own duration is named by its file and line.
    let err = refused(&["run", no_scene, "--duration", "5e-7"]);
    assert!(
        err.contains("invalid --duration = 0.0000005: accepted range is [1e-6, 1e5]"),
        "{err}"
    );
    let scene = temp_file("short.toml");
    std::fs::write(
        &scene,
        "duration = 5e-7\n[[spheres]]\nposition = [0, 0, 0.01]\n",
    )
    .unwrap();
    let err = refused(&["run", scene.to_str().unwrap(), "--no-scene-outputs"]);
    assert!(
        err.contains("short.toml line 1: duration = 0.0000005") && !err.contains("--duration"),
        "{err}"
    );
}
