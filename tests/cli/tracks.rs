//! Tracks against video: trackpy's format in and out, the rendered video, the kick calibration.

// A build without the recording runs the tests that need none; what only those use is idle.
#![cfg_attr(not(feature = "recording"), allow(dead_code, unused_imports))]

use crate::common;

use crate::support::*;
use leidenfrost::tracks::read::{Units, read_tracks};
use leidenfrost::tracks::{Arena, StatsOptions};
use leidenfrost::world::calibrate::{KickSearch, calibrate_kicks, simulated_stats};
use leidenfrost::world::scene::{Kicks, parse_scene};
use leidenfrost::world::sim::RunOptions;
use std::path::Path;

#[test]
fn trackpy_output_of_run_gives_the_statistics_of_the_native_tracks() {
    let d = fresh_dir("roundtrip");
    let (native, trackpy) = (d.join("native.csv"), d.join("trackpy.csv"));
    let common = [
        "run",
        FIG1A,
        "--no-scene-outputs",
        "--duration",
        "3",
        "--json",
    ];
    ok_json(&[&common[..], &["--tracks", s(&native)]].concat());
    let run = ok_json(
        &[
            &common[..],
            &[
                "--tracks",
                s(&trackpy),
                "--tracks-format",
                "trackpy",
                "--fps",
                "120",
            ],
        ]
        .concat(),
    );
    assert_eq!(run["spheres"], 5);
    let text = std::fs::read_to_string(&trackpy).unwrap();
    assert!(text.starts_with("frame,particle,x,y\n"), "{}", &text[..40]);
    // The camera fits the plate (half-side 15 cm, 5 % margin) in 1024 px.
    let mpp = 2.0 * 0.15 * 1.05 / 1024.0;
    let a = ok_json(&["tracks", s(&native), "--json"]);
    let b = ok_json(&[
        "tracks",
        s(&trackpy),
        "--metres-per-pixel",
        &mpp.to_string(),
        "--fps",
        "120",
        "--json",
    ]);
    let (sa, sb) = (&a["datasets"][0]["stats"], &b["datasets"][0]["stats"]);
    assert_eq!(a["datasets"][0]["format"], "native");
    assert_eq!(b["datasets"][0]["format"], "trackpy");
    assert_eq!(sa["rows"], sb["rows"]);
    assert_eq!(sa["frames"], 361);
    for key in [
        ["msd", "diffusion_coefficient"],
        ["vacf", "green_kubo_diffusion"],
        ["vacf", "persistence_time"],
        ["speed", "mean"],
        ["speed", "p95"],
    ] {
        let (x, y) = (
            sa[key[0]][key[1]].as_f64().unwrap(),
            sb[key[0]][key[1]].as_f64().unwrap(),
        );
        assert!((x / y - 1.0).abs() < 1e-9, "{key:?}: {x} vs {y}");
    }
    for (x, y) in sa["msd"]["msd"]
        .as_array()
        .unwrap()
        .iter()
        .zip(sb["msd"]["msd"].as_array().unwrap())
    {
        let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
        assert!((x / y - 1.0).abs() < 1e-9, "{x} vs {y}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Checks `frames` of `width` against the truth table: every sphere in it whose disc (radius
/// `radius_px`) touches no other is a bright disc at its truth position within `tolerance` px.
fn discs_where_the_truth_says(
    frames: &[Vec<u8>],
    width: usize,
    truth: &Path,
    radius_px: f64,
    tolerance: f64,
) {
    let (t, _) = read_tracks(
        truth,
        &Units {
            metres_per_pixel: Some(1.0),
            fps: Some(1.0),
            origin_px: (0.0, 0.0),
        },
    )
    .unwrap();
    let by_frame = t.by_frame();
    assert_eq!(by_frame.len(), frames.len(), "a truth row set per frame");
    let mut checked = 0;
    for f in &by_frame {
        let blobs =
            leidenfrost::output::video::blob_centroids(&frames[f.frame as usize], width, 100, 5);
        for (k, &(x, y)) in f.points.iter().enumerate() {
            // Two spheres side by side from above make one blob: leave those out.
            let alone = f.points.iter().enumerate().all(|(j, p)| {
                j == k || ((p.0 - x).powi(2) + (p.1 - y).powi(2)).sqrt() > 2.0 * radius_px + 2.0
            });
            if !alone {
                continue;
            }
            checked += 1;
            // Pixels read back as metres with an origin of 0: x = column, y = -row.
            let (col, row) = (x, -y);
            let nearest = blobs
                .iter()
                .map(|b| ((b.0 - col).powi(2) + (b.1 - row).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < tolerance,
                "frame {}: disc at ({col}, {row}) off by {nearest} px",
                f.frame
            );
        }
    }
    assert!(checked > 4 * frames.len(), "only {checked} discs checked");
}

#[test]
fn a_rendered_video_decodes_with_the_discs_where_the_truth_puts_them() {
    let d = fresh_dir("render");
    let (truth, pngs) = (d.join("truth.csv"), d.join("frames"));
    let camera = [
        "--fps",
        "60",
        "--width",
        "192",
        "--height",
        "192",
        "--duration",
        "0.5",
    ];
    let v = ok_json(
        &[
            &[
                "render",
                FIG1A,
                "--out",
                s(&pngs),
                "--truth",
                s(&truth),
                "--json",
            ][..],
            &camera[..],
        ]
        .concat(),
    );
    assert_eq!(v["frames"], 31);
    let (info, frames) = leidenfrost::output::video::read_png_sequence(&pngs).unwrap();
    assert_eq!(
        (info.frames, info.width, info.height, info.fps),
        (31, 192, 192, 60.0)
    );
    assert_eq!(frames.len(), 31);
    assert!(frames.iter().all(|f| f.len() == 192 * 192));
    // The plate (15 cm half-side, 5 % margin) in 192 px: the paper's sphere is 4.5 px in radius.
    let r_px = 0.5 * 1.49e-2 / (2.0 * 0.15 * 1.05 / 192.0);
    discs_where_the_truth_says(&frames, 192, &truth, r_px, 0.5);

    #[cfg(feature = "h264")]
    {
        let (mp4, truth) = (d.join("video.mp4"), d.join("truth-mp4.csv"));
        ok_json(
            &[
                &[
                    "render",
                    FIG1A,
                    "--out",
                    s(&mp4),
                    "--truth",
                    s(&truth),
                    "--json",
                ][..],
                &camera[..],
            ]
            .concat(),
        );
        let (info, frames) = leidenfrost::output::video::read_mp4(&mp4).unwrap();
        assert_eq!((info.frames, info.width, info.height), (31, 192, 192));
        assert!((info.fps - 60.0).abs() < 1e-9, "fps {}", info.fps);
        assert_eq!(frames.len(), 31);
        discs_where_the_truth_says(&frames, 192, &truth, r_px, 1.0);
    }
    // Motion blur and noise still leave the discs where the truth says, within a pixel.
    let (blurred, truth) = (d.join("blurred"), d.join("truth-blur.csv"));
    ok_json(
        &[
            &[
                "render",
                FIG1A,
                "--out",
                s(&blurred),
                "--truth",
                s(&truth),
                "--blur",
                "0.5",
                "--pixel-noise",
                "3",
                "--json",
            ][..],
            &camera[..],
        ]
        .concat(),
    );
    let (_, frames) = leidenfrost::output::video::read_png_sequence(&blurred).unwrap();
    discs_where_the_truth_says(&frames, 192, &truth, r_px, 1.0);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_tracks_files_are_refused_naming_line_and_column_and_nothing_is_written() {
    let d = fresh_dir("bad");
    let plot = d.join("stats.png");
    let cases: [(&str, &[&str]); 6] = [
        (
            "frame,particle,x\n0,0,1\n0,1,2\n",
            &["line 1", "column y is missing"],
        ),
        (
            "frame,particle,x,y\n0,0,1,2\n1,0,one,2\n",
            &["line 3, column x", "\"one\""],
        ),
        (
            "frame,particle,x,y\n0,0,1,2\n-3,0,1,2\n",
            &["line 3, column frame", ">= 0"],
        ),
        (
            "frame,particle,x,y\n4,0,1,2\n4,1,3,2\n",
            &["column frame", "two frames"],
        ),
        (
            "frame,particle,x,y\n0,0,1,2\n1,0,3,2\n",
            &["column particle", "two particles"],
        ),
        (
            "frame,particle,x,y\n0,0,1,2\n0,1,1,2\n1,0,1,2\n1,1,1,2\n",
            &["columns x, y", "same point"],
        ),
    ];
    for (k, (text, needles)) in cases.iter().enumerate() {
        let f = d.join(format!("bad{k}.csv"));
        std::fs::write(&f, text).unwrap();
        let out = run(&[
            "tracks",
            s(&f),
            "--metres-per-pixel",
            "1e-3",
            "--fps",
            "100",
            "--plot",
            s(&plot),
        ]);
        assert_eq!(out.status.code(), Some(2), "{text:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        for n in needles.iter() {
            assert!(err.contains(n), "{text:?}: {err:?} lacks {n:?}");
        }
        assert!(!plot.exists(), "{text:?} left the plot");
    }
    // Positions in pixels without a scale are refused too.
    let f = d.join("bad0.csv");
    std::fs::write(&f, "frame,particle,x,y\n0,0,1,2\n").unwrap();
    let out = run(&["tracks", s(&f)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("metres per pixel"));
    let names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with("bad"))
        .collect();
    assert!(names.is_empty(), "left behind: {names:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_kick_calibration_recovers_known_kicks_from_another_seed() {
    // A crowd of 12 spheres on a walled hot plate at map detail, filmed at 60 fps for 40 s with
    // known kicks; the calibration starts from another seed.
    let scene = parse_scene(
        r#"
duration = 40.0
fidelity = "map"
[plate]
radius = 0.25
rim_height = 0.1
[model]
map_points = 60
[spawn]
count = 12
region = [-0.2, 0.2, -0.2, 0.2]
drop_height = [0.01, 0.04]
"#,
        "calibration.toml",
    )
    .unwrap();
    let truth = Kicks {
        fraction: 0.3,
        retention: 0.6,
    };
    let opts = RunOptions {
        cache_dir: Some(std::env::temp_dir().join("leidenfrost-tracks-cache")),
        ..RunOptions::default()
    };
    let mut stats = StatsOptions::new(scene.sphere.diameter, Arena::BoundingBox);
    stats.max_lag = Some(600);
    let video = simulated_stats(&scene, &opts, &stats, truth, 7, 40.0, 60.0).unwrap();
    let search = KickSearch {
        grid: 4,
        iterations: 15,
        duration: 40.0,
        seed: 1,
        repeats: 2,
        fps: 60.0,
        fraction_range: [0.05, 0.8],
        retention_range: [0.0, 0.95],
        view: None,
    };
    let fit = calibrate_kicks(&scene, &video, &search, &opts, &stats).unwrap();
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(fit.fraction, truth.fraction) < 0.1 && rel(fit.retention, truth.retention) < 0.1,
        "fit {:.4}, {:.4} against {}, {} ({fit:?})",
        fit.fraction,
        fit.retention,
        truth.fraction,
        truth.retention
    );
    assert!(fit.fraction_std.is_finite() && fit.retention_std.is_finite());
    assert!(fit.distance.speed_ks < 0.1, "{:?}", fit.distance);
    // The model made the video: its distances are those between seeds.
    assert!(
        fit.goodness.matches && fit.goodness.warning.is_none(),
        "{:#?}",
        fit.goodness
    );
    assert!(fit.fraction_uncertainty > fit.fraction_std && fit.retention_uncertainty > 0.0);
}

#[test]
fn a_video_the_kick_model_cannot_match_is_reported_and_warned_of() {
    // Brownian tracks: velocities by finite differences anticorrelated from one frame to the
    // next (VACF -1/2 at lag 1), which flights between bounces, each ballistic for ~0.1 s,
    // never give. The fit finds its nearest kicks but must say that they do not match.
    use leidenfrost::tracks::{Track, Tracks};
    let (particles, frames, fps) = (12usize, 1200usize, 60.0);
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    // A Gaussian from a xorshift generator (Box-Muller): the test needs no generator crate.
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut gauss = move || {
        let (u, v) = (uniform(), uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let step = 0.004; // m per frame per component: speeds ~0.3 m/s, as the kicks give
    let tracks = Tracks {
        frame_interval: 1.0 / fps,
        tracks: (0..particles)
            .map(|p| {
                let (mut x, mut y) = (-0.15 + 0.1 * (p % 4) as f64, -0.1 + 0.1 * (p / 4) as f64);
                let (mut xs, mut ys) = (Vec::new(), Vec::new());
                for _ in 0..frames {
                    xs.push(x);
                    ys.push(y);
                    x += step * gauss();
                    y += step * gauss();
                }
                Track {
                    id: p as i64,
                    frames: (0..frames as i64).collect(),
                    x: xs,
                    y: ys,
                }
            })
            .collect(),
    };
    let scene = parse_scene(
        r#"
duration = 20.0
fidelity = "map"
[plate]
radius = 0.25
rim_height = 0.1
[model]
map_points = 60
[spawn]
count = 12
region = [-0.2, 0.2, -0.2, 0.2]
drop_height = [0.01, 0.04]
"#,
        "calibration.toml",
    )
    .unwrap();
    let opts = RunOptions {
        cache_dir: Some(std::env::temp_dir().join("leidenfrost-tracks-cache")),
        ..RunOptions::default()
    };
    let mut stats = StatsOptions::new(scene.sphere.diameter, Arena::BoundingBox);
    stats.max_lag = Some(300);
    let video = tracks.stats(&stats, "brownian").unwrap();
    let search = KickSearch {
        grid: 3,
        iterations: 4,
        duration: 20.0,
        seed: 1,
        repeats: 1,
        fps,
        fraction_range: [0.05, 0.8],
        retention_range: [0.0, 0.95],
        view: None,
    };
    let fit = calibrate_kicks(&scene, &video, &search, &opts, &stats).unwrap();
    let g = &fit.goodness;
    assert!(!g.matches, "{g:#?}");
    assert!(g.vacf_rms.ratio > 2.0, "{g:#?}");
    let warning = g.warning.as_deref().expect("a warning");
    assert!(warning.contains("VACF RMS"), "{warning}");
    assert_eq!(g.seeds, 3, "at least three seeds at the answer");
}

/// The frame references of the filmed video in the recording at `path`.
#[cfg(all(feature = "recording", feature = "h264"))]
fn film_frames(path: &Path) -> u64 {
    let file = leidenfrost::output::recording::inspect::RecordingFile::read(path).unwrap();
    file.video_frames(leidenfrost::output::recording::video::FILM)
        .len() as u64
}

#[allow(
    clippy::too_many_lines,
    reason = "one scenario told in order: render a video, track it, record it beside the run, read the recording back"
)]
#[cfg(feature = "recording")]
#[test]
fn filmed_tracks_go_into_the_recording_beside_the_simulated_ones() {
    let d = fresh_dir("rrd");
    let (truth, frames, rrd) = (d.join("truth.csv"), d.join("frames"), d.join("run.rrd"));
    let camera = [
        "--fps",
        "60",
        "--width",
        "192",
        "--height",
        "192",
        "--duration",
        "0.5",
    ];
    ok_json(
        &[
            &[
                "render",
                FIG1A,
                "--out",
                s(&frames),
                "--truth",
                s(&truth),
                "--json",
            ][..],
            &camera[..],
        ]
        .concat(),
    );
    // The "filmed" tracks are the rendered truth: same camera, same time axis.
    ok_json(
        &[
            &[
                "run",
                FIG1A,
                "--no-scene-outputs",
                "--rrd",
                s(&rrd),
                "--video-tracks",
                s(&truth),
                "--json",
            ][..],
            &camera[..],
        ]
        .concat(),
    );
    common::verify(&rrd);
    // The rendered MP4 itself under them: one frame reference per frame of the video.
    #[cfg(feature = "h264")]
    {
        let (mp4, filmed) = (d.join("video.mp4"), d.join("filmed.rrd"));
        let own = d.join("rendered.rrd");
        let rendered = ok_json(
            &[
                &[
                    "render",
                    FIG1A,
                    "--out",
                    s(&mp4),
                    "--rrd",
                    s(&own),
                    "--json",
                ][..],
                &camera[..],
            ]
            .concat(),
        );
        // render's own recording: its run with the video it wrote, a reference per frame.
        assert_eq!(
            rendered["video"]["frames"], rendered["frames"],
            "{rendered}"
        );
        assert_eq!(Some(film_frames(&own)), rendered["frames"].as_u64());
        common::verify(&own);
        // A recording of a PNG sequence is refused before the run, naming the flag.
        let e = refused(&[
            "render",
            FIG1A,
            "--out",
            s(&d.join("pngs")),
            "--rrd",
            s(&own),
        ]);
        assert!(e.contains("--rrd") && e.contains(".mp4"), "{e}");
        let ran = ok_json(
            &[
                &[
                    "run",
                    FIG1A,
                    "--no-scene-outputs",
                    "--rrd",
                    s(&filmed),
                    "--video-tracks",
                    s(&truth),
                    "--video",
                    s(&mp4),
                    "--json",
                ][..],
                &camera[..],
            ]
            .concat(),
        );
        assert_eq!(ran["video"]["frames"], rendered["frames"], "{ran}");
        assert_eq!(Some(film_frames(&filmed)), rendered["frames"].as_u64());
        common::verify(&filmed);
    }
    // Without the recording, the video tracks have nowhere to go.
    let refused = run(&[
        "run",
        FIG1A,
        "--no-scene-outputs",
        "--video-tracks",
        s(&truth),
    ]);
    assert_eq!(refused.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&d);
}

/// A few spheres far apart have no neighbours for psi_6: the statistics that need them are
/// printed as undefined (`-`), never as NaN, and the JSON has null there, not a number.
#[test]
fn statistics_without_neighbours_print_no_nan() {
    let dir = fresh_dir("no-neighbours");
    let t = dir.join("t.csv");
    crate::support::ok_stdout(&[
        "run",
        FIG1A,
        "--duration",
        "1",
        "--no-scene-outputs",
        "--tracks",
        s(&t),
    ]);
    let text = crate::support::ok_stdout(&["tracks", s(&t), s(&t)]);
    assert!(!text.contains("NaN"), "{text}");
    assert!(text.contains("(local -)"), "{text}");
    let json = ok_json(&["tracks", s(&t), "--json"]);
    let local = &json["datasets"][0]["stats"]["structure"]["hexatic"]["local_mean"];
    assert!(local.is_null(), "{local}");
}
