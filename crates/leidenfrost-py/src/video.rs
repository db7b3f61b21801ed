//! Against video: `render` (the top-down video a camera films of a scene, with its ground
//! truth in trackpy's format) and `calibrate_kicks` (the kicks fitted to filmed tracks), as the
//! command line's `render` and `calibrate-kicks` (without their recordings).

use crate::scene::Scene;
use crate::work::{blocking, to_py};
use leidenfrost::error::{Error, Result, check_count, check_range};
use leidenfrost::output::camera::{Camera, FrameSampler, FrameSink, TrackpyWriter};
use leidenfrost::output::files::{Outputs, check_directory, default_cache_dir};
use leidenfrost::output::video::{Images, Look, Renderer, subframes};
use leidenfrost::tracks::Arena;
use leidenfrost::tracks::read::{Units, parse_tracks};
use leidenfrost::world::calibrate::{self, KickSearch, View};
use leidenfrost::world::scene::{self, Fidelity};
use leidenfrost::world::sim::{self, Observer, RunOptions};
use pyo3::prelude::*;
use serde::Deserialize;
use serde_json::json;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The camera's options (the command line's camera flags).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct CameraOptions {
    fps: Option<f64>,
    width: Option<u32>,
    height: Option<u32>,
    metres_per_pixel: Option<f64>,
}

impl CameraOptions {
    /// The camera over `plate`, validated (keys named as the options).
    pub fn camera(&self, plate: &leidenfrost::world::plate::Plate) -> Result<Camera> {
        use leidenfrost::output::camera::{DEFAULT_FPS, DEFAULT_SIZE};
        let mut cam = Camera::fitting(
            plate,
            self.fps.unwrap_or(DEFAULT_FPS),
            self.width.unwrap_or(DEFAULT_SIZE),
            self.height.unwrap_or(DEFAULT_SIZE),
        );
        if let Some(m) = self.metres_per_pixel {
            cam.metres_per_pixel = m;
        }
        cam.validate("")?;
        Ok(cam)
    }
}

/// `render`'s options besides the camera.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RenderOptions {
    #[serde(flatten)]
    camera: CameraOptions,
    duration: Option<f64>,
    fidelity: Option<String>,
    jitter_px: f64,
    pixel_noise: f64,
    blur: f64,
    seed: u64,
    threads: Option<usize>,
    cache_dir: Option<PathBuf>,
}

fn fidelity_of(f: Option<String>) -> Result<Option<Fidelity>> {
    match f {
        Some(f) => Ok(Some(f.parse::<Fidelity>().map_err(|why| {
            Error::invalid(
                "fidelity",
                &f,
                &format!("one of {:?} ({why})", Fidelity::NAMES),
            )
        })?)),
        None => Ok(None),
    }
}

fn cache(dir: Option<PathBuf>) -> Result<PathBuf> {
    let cache = dir.unwrap_or_else(default_cache_dir);
    check_directory("cache_dir", &cache)?;
    Ok(cache)
}

/// Renders `scene` to `out` (an .mp4, or a new directory of PNG frames) and its ground truth
/// to `truth`; returns `render --json`'s object. Interrupted, nothing is left.
#[pyfunction]
#[pyo3(signature = (scene, out, truth, options, progress))]
pub fn render(
    py: Python<'_>,
    scene: PyRef<'_, Scene>,
    out: PathBuf,
    truth: Option<PathBuf>,
    options: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let o: RenderOptions = serde_json::from_str(options)
        .map_err(|e| crate::work::scene_error(py, format!("invalid option: {e}")))?;
    let sc = scene.scene.clone();
    drop(scene);
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let work = move || -> Result<serde_json::Value> {
        check_range("jitter_px", o.jitter_px, 0.0, 1e3)?;
        check_range("pixel_noise", o.pixel_noise, 0.0, 255.0)?;
        check_range("blur", o.blur, 0.0, 1.0)?;
        sim::check_threads(o.threads.unwrap_or(0))?;
        if let Some(d) = o.duration {
            scene::check_duration(d)?;
        }
        let fidelity = fidelity_of(o.fidelity)?;
        let camera = o.camera.camera(&sc.plate)?;
        let mp4 = out.extension().is_some_and(|e| e == "mp4");
        let mut outputs = Outputs::new();
        if mp4 {
            outputs.check("out", &out)?;
        } else {
            outputs.check_new_dir("out", &out)?;
        }
        if let Some(t) = &truth {
            outputs.check("truth", t)?;
        }
        let duration = o.duration.unwrap_or(sc.duration);
        let frames = (duration * camera.fps).floor() as u64 + 1;
        let cache_dir = cache(o.cache_dir)?;
        let tmp = outputs.reserve(&out);
        let images = Images::create(&tmp, mp4, &camera, frames, "out", &out)?;
        let sub = subframes(o.blur);
        let truth_sink = match &truth {
            Some(t) => Some(TrackpyWriter::create(&outputs.reserve(t), camera, sub)?),
            None => None,
        };
        let look = Look {
            radius: sc.sphere.radius(),
            jitter_px: o.jitter_px,
            pixel_noise: o.pixel_noise,
            seed: o.seed,
        };
        let renderer = Renderer::new(camera, look, sub, images, truth_sink);
        let mut sampler = FrameSampler::new(camera, sub, o.blur, renderer);
        let opts = RunOptions {
            fidelity,
            duration: Some(duration),
            interrupt: Some(flag),
            threads: o.threads.unwrap_or(0),
            cache_dir: Some(cache_dir),
        };
        let summary = {
            let mut observers: Vec<&mut dyn Observer> = vec![&mut sampler];
            sim::run(&sc, &opts, &mut observers)?
        };
        if summary.interrupted {
            return Err(Error::Interrupted("the render".into()));
        }
        sampler.sink.finish()?;
        let written = sampler.sink.frames;
        outputs.commit()?;
        Ok(json!({
            "out": out,
            "format": if mp4 { "mp4" } else { "png" },
            "frames": written,
            "width": camera.width,
            "height": camera.height,
            "fps": camera.fps,
            "metres_per_pixel": camera.metres_per_pixel,
            "origin_px": camera.origin_px(),
            "truth": truth,
            "rrd": null,
            "video": null,
            "run": summary,
        }))
    };
    let value = blocking(py, progress, Some(stop), work)?.map_err(|e| to_py(py, e))?;
    Ok(value.to_string())
}

/// `calibrate_kicks`'s options (the command line's flags).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CalibrateOptions {
    metres_per_pixel: Option<f64>,
    fps: Option<f64>,
    width: Option<u32>,
    height: Option<u32>,
    origin_px: Option<(f64, f64)>,
    duration: Option<f64>,
    grid: Option<usize>,
    iterations: Option<usize>,
    repeats: Option<usize>,
    seed: Option<u64>,
    fraction_range: Option<[f64; 2]>,
    retention_range: Option<[f64; 2]>,
    max_lag: Option<usize>,
    fidelity: Option<String>,
    cache_dir: Option<PathBuf>,
}

/// Fits `kicks.fraction` and `kicks.retention` of `scene` to the filmed tracks `video` (a CSV
/// in either format); returns `calibrate-kicks --json`'s object (without its wall time).
#[pyfunction]
#[pyo3(signature = (video, scene, options, progress))]
pub fn calibrate_kicks(
    py: Python<'_>,
    video: (String, Vec<u8>),
    scene: PyRef<'_, Scene>,
    options: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let o: CalibrateOptions = serde_json::from_str(options)
        .map_err(|e| crate::work::scene_error(py, format!("invalid option: {e}")))?;
    let sc = scene.scene.clone();
    drop(scene);
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let work = move || -> Result<serde_json::Value> {
        let size = o.width.zip(o.height);
        let units = Units::of_camera(o.metres_per_pixel, o.fps, o.origin_px, size);
        units.validate()?;
        let view = View::of_units(size, &units);
        if view.is_some()
            && let Some((w, h)) = size
        {
            check_count("width", w as u64, 1, 1 << 20)?;
            check_count("height", h as u64, 1, 1 << 20)?;
        }
        let d = sc.sphere.diameter;
        check_range("diameter", d, 1e-6, 10.0)?;
        let mut stats = leidenfrost::tracks::StatsOptions::new(d, Arena::BoundingBox);
        stats.max_lag = o.max_lag;
        stats.validate()?;
        let base = KickSearch::default();
        let mut search = KickSearch {
            fraction_range: o.fraction_range.unwrap_or(base.fraction_range),
            retention_range: o.retention_range.unwrap_or(base.retention_range),
            grid: o.grid.unwrap_or(base.grid),
            iterations: o.iterations.unwrap_or(base.iterations),
            duration: o.duration.unwrap_or(base.duration),
            seed: o.seed.unwrap_or(base.seed),
            repeats: o.repeats.unwrap_or(base.repeats),
            fps: base.fps,
            view,
        };
        search.validate()?;
        let fidelity = fidelity_of(o.fidelity)?;
        let cache_dir = cache(o.cache_dir)?;
        let (name, bytes) = &video;
        let (video_tracks, _) = parse_tracks(bytes, name, &units)?;
        let stats_video = video_tracks.stats(&stats, name)?;
        stats.max_lag = Some(stats_video.msd.max_lag);
        search.fps = 1.0 / video_tracks.frame_interval;
        let opts = RunOptions {
            fidelity,
            interrupt: Some(flag),
            threads: 0,
            cache_dir: Some(cache_dir),
            duration: None,
        };
        let fit = calibrate::calibrate_kicks(&sc, &stats_video, &search, &opts, &stats)?;
        Ok(json!({ "video_tracks": name, "fit": fit }))
    };
    let value = blocking(py, progress, Some(stop), work)?.map_err(|e| to_py(py, e))?;
    Ok(value.to_string())
}
