//! Rerun recordings: written through the public API, then checked by the rerun CLI
//! (`rerun rrd verify`): `LEIDENFROST_RERUN`, `rerun` on PATH, or installed by
//! `.ci/install-rerun-cli` (the workspace's testkit crate).

use crate::common::verify;
use leidenfrost_output::recording::Recorder;
use leidenfrost_output::recording::inspect::RecordingFile;
use leidenfrost_world::plate::{Plate, PlateShape};
use std::path::{Path, PathBuf};

/// A fresh, empty directory for test `name`.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "leidenfrost-recording-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary directory created");
    dir
}

/// The names of the files in `dir`.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("directory readable")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

const RADII: [f64; 3] = [0.005, 0.006, 0.0045];

fn flat_plate() -> Plate {
    Plate {
        shape: PlateShape::Flat,
        radius: 0.1,
        rim_height: 0.01,
        hot: true,
        ..Plate::default()
    }
}

fn dish_plate() -> Plate {
    Plate {
        shape: PlateShape::Dish,
        radius_of_curvature: 0.8,
        radius: 0.12,
        rim_height: 0.0,
        hot: false,
    }
}

/// Where sphere `id` (radius `r` [m]) is at time `t` [s]: circling and bouncing.
fn centre(id: usize, r: f64, t: f64) -> [f64; 3] {
    let phase = t * (3.0 + id as f64) + id as f64;
    let bounce = (t * 8.0 + id as f64).sin().abs();
    [0.03 * phase.cos(), 0.03 * phase.sin(), r + 0.02 * bounce]
}

/// Records spheres of `radii` bouncing for `frames` frames `dt` [s] apart, with a few impacts
/// and a chain trace of sphere 1.
fn record_spheres(path: &Path, plate: &Plate, radii: &[f64], frames: usize, dt: f64) {
    let mut rec = Recorder::create(path, plate, radii, 0.42).expect("recorder created");
    for frame in 0..frames {
        let t = frame as f64 * dt;
        let centres: Vec<[f64; 3]> = radii
            .iter()
            .enumerate()
            .map(|(id, r)| centre(id, *r, t))
            .collect();
        rec.frame(t, &centres).expect("frame recorded");
        if frame % 15 == 7 {
            for id in 0..radii.len() {
                rec.impact(t, id, (id as f64 - 1.0) * 3e-6)
                    .expect("impact recorded");
            }
        }
    }
    let samples: Vec<(f64, f64, f64)> = (0..400)
        .map(|i| {
            let t = 0.1 + i as f64 * 1e-5;
            let s = (i as f64 * 0.05).sin();
            (t, 20e-6 * s, 5e3 * (1.0 - s))
        })
        .collect();
    rec.chain_trace(1, &samples).expect("chain trace recorded");
    rec.finish().expect("recording finished");
}

/// Records 3 spheres bouncing for 50 frames at 120 Hz.
fn record(path: &Path, plate: &Plate) {
    record_spheres(path, plate, &RADII, 50, 1.0 / 120.0);
}

#[test]
fn flat_plate_recording_verifies() {
    let dir = temp_dir("flat");
    let path = dir.join("run.rrd");
    record(&path, &flat_plate());
    let len = std::fs::metadata(&path).expect("recording exists").len();
    assert!(len > 0, "recording is empty");
    verify(&path);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn dish_recording_verifies() {
    let dir = temp_dir("dish");
    let path = dir.join("run.rrd");
    record(&path, &dish_plate());
    assert!(std::fs::metadata(&path).expect("recording exists").len() > 0);
    verify(&path);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn finish_leaves_no_temporary_file() {
    let dir = temp_dir("finish");
    let path = dir.join("run.rrd");
    record(&path, &flat_plate());
    assert_eq!(listing(&dir), ["run.rrd"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unfinished_recording_leaves_nothing() {
    let dir = temp_dir("unfinished");
    let path = dir.join("run.rrd");
    {
        let mut rec = Recorder::create(&path, &flat_plate(), &RADII, 0.42).expect("created");
        rec.frame(0.0, &[[0.0, 0.0, 0.01]; 3])
            .expect("frame recorded");
        assert!(!path.exists(), "no file at the target path before finish");
    }
    assert!(listing(&dir).is_empty(), "left behind: {:?}", listing(&dir));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_is_rejected() {
    let dir = temp_dir("bad");
    let path = dir.join("run.rrd");
    let mut rec = Recorder::create(&path, &flat_plate(), &RADII, 0.42).expect("created");
    assert!(rec.frame(0.0, &[[0.0, 0.0, 0.01]; 2]).is_err());
    assert!(rec.impact(0.0, 3, 1e-6).is_err());
    assert!(rec.chain_trace(7, &[(0.0, 0.0, 0.0)]).is_err());
    drop(rec);
    let dish_too_deep = Plate {
        radius_of_curvature: 0.05,
        ..dish_plate()
    };
    assert!(Recorder::create(&path, &dish_too_deep, &RADII, 0.42).is_err());
    assert!(Recorder::create(&path, &flat_plate(), &[0.0], 0.42).is_err());
    assert!(listing(&dir).is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn entity_paths_do_not_depend_on_the_sphere_count() {
    let dir = temp_dir("paths");
    let mut paths = Vec::new();
    for n in [3, 200] {
        let radii: Vec<f64> = (0..n).map(|i| 0.004 + 1e-5 * i as f64).collect();
        let path = dir.join(format!("n{n}.rrd"));
        record_spheres(&path, &flat_plate(), &radii, 30, 1.0 / 120.0);
        paths.push(RecordingFile::read(&path).expect("decoded").entity_paths());
    }
    assert_eq!(paths[0], paths[1], "3 spheres against 200");
    let expected = [
        "/__properties",
        "/plots/gap/1",
        "/plots/height",
        "/plots/impact_energy",
        "/plots/pressure/1",
        "/top/plate",
        "/top/spheres",
        "/top/tracks",
        "/world",
        "/world/plate",
        "/world/plate/rim",
        "/world/spheres",
    ];
    let found: Vec<&str> = paths[0].iter().map(String::as_str).collect();
    assert_eq!(found, expected);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn trail_at_t_holds_the_positions_of_the_last_0_42_s_only() {
    let dir = temp_dir("trail");
    let path = dir.join("run.rrd");
    // 100 Hz, so that t - 0.42 s falls exactly on a frame at t = 1 s (frame 58 is left out).
    let dt = 0.01;
    let frames = 150;
    record_spheres(&path, &flat_plate(), &RADII, frames, dt);
    let file = RecordingFile::read(&path).expect("decoded");
    assert!(
        file.trail("top/spheres").is_none(),
        "spheres are drawn at the cursor only"
    );
    assert!(
        file.trail("top/video").is_some(),
        "filmed tracks get the trail too"
    );
    for t in [1.0, 1.234, 0.2, 1.49] {
        let shown = file.trail_at("top/tracks", t);
        // The frames in (t - 0.42, t], counted on the frame index.
        let expected: Vec<usize> = (0..frames)
            .filter(|&k| {
                let tk = k as f64 * dt;
                tk > t - 0.42 + 1e-12 && tk <= t + 1e-12
            })
            .collect();
        assert_eq!(
            shown.len(),
            expected.len(),
            "frames shown at t = {t}: {:?}",
            shown.iter().map(|r| r.0).collect::<Vec<f64>>()
        );
        for ((time, points), k) in shown.iter().zip(&expected) {
            let tk = *k as f64 * dt;
            assert!((time - tk).abs() < 1e-9, "frame {k} at {time} s");
            assert_eq!(points.len(), RADII.len(), "one point per sphere");
            for (id, p) in points.iter().enumerate() {
                let c = centre(id, RADII[id], tk);
                // Top-down: (x, -y), as f32.
                assert!((p[0] as f64 - c[0]).abs() < 1e-6 && (p[1] as f64 + c[1]).abs() < 1e-6);
            }
        }
    }
    assert_eq!(file.trail_at("top/tracks", 1.0).len(), 42);
    std::fs::remove_dir_all(&dir).ok();
}

/// Writes an H.264 MP4 of `frames` frames of 64 x 48 px at `fps`: a bright square moving right.
#[cfg(feature = "h264")]
fn write_mp4(path: &Path, frames: u64, fps: f64) {
    use leidenfrost_output::camera::Camera;
    use leidenfrost_output::video::{ImageSink, Mp4Writer};
    let camera = Camera {
        fps,
        width: 64,
        height: 48,
        metres_per_pixel: 1e-3,
    };
    let mut mp4 = Mp4Writer::create(path, &camera, frames).expect("mp4 created");
    for k in 0..frames as usize {
        let mut grey = vec![16u8; 64 * 48];
        for row in 20..28 {
            for col in (k % 50)..(k % 50 + 8) {
                grey[row * 64 + col] = 235;
            }
        }
        mp4.frame(&grey).expect("frame encoded");
    }
    mp4.finish().expect("mp4 finished");
}

#[cfg(feature = "h264")]
#[test]
fn a_filmed_video_is_one_frame_reference_per_frame_on_the_run_timeline() {
    use leidenfrost_output::recording::video::{FILM, Filming};
    let dir = temp_dir("film");
    let (mp4, path) = (dir.join("filmed.mp4"), dir.join("run.rrd"));
    let (frames, fps, offset) = (37u64, 25.0, 0.3);
    write_mp4(&mp4, frames, fps);
    let mut rec = Recorder::create(&path, &flat_plate(), &RADII, 0.42).expect("recorder created");
    let filming = Filming {
        metres_per_pixel: 1e-3,
        origin_px: (31.5, 23.5),
        offset,
    };
    let logged = rec
        .filmed_video("--video", &mp4, &filming)
        .expect("video logged");
    assert_eq!(logged.frames as u64, frames);
    for k in 0..10 {
        let t = k as f64 / fps;
        rec.frame(t, &[[0.0, 0.0, 0.01]; 3]).expect("frame");
    }
    rec.finish().expect("recording finished");
    verify(&path);
    let file = RecordingFile::read(&path).expect("decoded");
    let refs = file.video_frames(FILM);
    assert_eq!(
        refs.len() as u64,
        frames,
        "one frame reference per video frame"
    );
    for (k, (sim_time, stamp)) in refs.iter().enumerate() {
        let video_time = k as f64 / fps;
        assert!(
            (*stamp as f64 * 1e-9 - video_time).abs() < 1e-6,
            "frame {k}: the MP4's timestamp {stamp} ns, not {video_time} s"
        );
        assert!(
            (sim_time - (video_time + offset)).abs() < 1e-6,
            "frame {k} at sim_time {sim_time}, not {}",
            video_time + offset
        );
    }
    // Not an MP4: a clear error naming the flag, and no recording left behind.
    let bogus = dir.join("bogus.mp4");
    std::fs::write(&bogus, b"not a video").unwrap();
    let target = dir.join("bad.rrd");
    let mut rec = Recorder::create(&target, &flat_plate(), &RADII, 0.42).expect("created");
    let err = rec
        .filmed_video("--video", &bogus, &filming)
        .expect_err("a file that is no MP4 is refused");
    assert!(err.to_string().contains("--video"), "{err}");
    drop(rec);
    assert!(!target.exists());
    std::fs::remove_dir_all(&dir).ok();
}
