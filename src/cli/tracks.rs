//! Tracks against video: `tracks` (statistics of tracks, filmed or simulated), `render` (the
//! top-down video a camera would film) and `calibrate-kicks` (the kick model fitted to a video).

use super::shared::{CacheDirFlag, CameraArgs, JsonFlag, YesFlag, arena_of};
use super::{names, print};
use clap::Args;
use leidenfrost::error::{Error, Result, check_count, check_range};
use leidenfrost::material::Sphere;
use leidenfrost::output::camera::{FrameSampler, TrackpyWriter};
use leidenfrost::output::files::Outputs;
use leidenfrost::output::plot;
use leidenfrost::output::recording::{self, Recorder};
use leidenfrost::output::video::{Images, Look, Renderer, subframes};
use leidenfrost::tracks::read::{Format, Units, read_tracks};
use leidenfrost::tracks::{Arena, StatsOptions, TrackStats, Tracks};
use leidenfrost::world::calibrate::{self, KickSearch};
use leidenfrost::world::scene::{self, Fidelity, Scene};
use leidenfrost::world::sim::{self, Observer, RunOptions};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Two numbers written `a,b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair(pub f64, pub f64);

impl std::fmt::Display for Pair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{}", self.0, self.1)
    }
}

impl std::str::FromStr for Pair {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        match parts.as_slice() {
            [a, b] => match (a.parse::<f64>(), b.parse::<f64>()) {
                (Ok(a), Ok(b)) if a.is_finite() && b.is_finite() => Ok(Pair(a, b)),
                _ => Err(format!("two finite numbers a,b, not {s:?}")),
            },
            _ => Err(format!("two numbers written a,b, not {s:?}")),
        }
    }
}

/// The bundled Fig. 1a scene, the default of `calibrate-kicks`.
const FIG1A: &str = include_str!("../../scenes/fig1a.toml");

#[derive(Args)]
pub struct TracksArgs {
    /// Tracks files: trackpy's CSV (columns frame, particle, x, y in pixels; others ignored)
    /// or `leidenfrost run --tracks` CSV (t, id, x, y, ... in seconds and metres). The first is
    /// the reference the others are compared with.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Metres per pixel of trackpy files.
    #[arg(long)]
    metres_per_pixel: Option<f64>,
    /// Frames per second of trackpy files (for native files: the frame rate to bin their times
    /// to; default their median time step).
    #[arg(long)]
    fps: Option<f64>,
    /// The pixel (column,row) of the plate's centre in trackpy files (default 0,0; `render`
    /// and `run --tracks-format trackpy` put it at the image centre, e.g. 511.5,511.5).
    #[arg(long, allow_hyphen_values = true)]
    origin_px: Option<Pair>,
    /// The video's size in pixels, WIDTH,HEIGHT: the native (simulated) files are seen
    /// through its field of view (--metres-per-pixel, the plate's centre at --origin-px, by
    /// default the image centre), so that their statistics select what the camera selects.
    #[arg(long, requires = "metres_per_pixel")]
    view_px: Option<Pair>,
    /// The scene the tracks come from: its plate bounds g(r)'s edge correction and the wall
    /// time, its sphere sets the diameter. Left out: the data's bounding box, no wall.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Sphere diameter [m] (contacts, wall, g(r) scale); default the scene's or the paper's.
    #[arg(long)]
    diameter: Option<f64>,
    /// Longest lag of the MSD and VACF [frames], at least 1 (default half the longest track;
    /// trackpy's emsd default is 100); at most 5e7 MSD values (lags summed over particles).
    #[arg(long)]
    max_lag: Option<usize>,
    /// Subtract the drift first (trackpy's compute_drift).
    #[arg(long)]
    subtract_drift: bool,
    /// Largest distance of g(r) [m] (default 5 diameters).
    #[arg(long)]
    pair_cutoff: Option<f64>,
    /// Bin width of g(r) [m] (default a tenth of a diameter), at least --pair-cutoff / 1e5.
    #[arg(long)]
    pair_bin: Option<f64>,
    /// Wavenumber of F_s(k, t) [1/m], repeatable (default 2 pi / diameter).
    #[arg(long = "wavenumber")]
    wavenumbers: Vec<f64>,
    /// Contact distance of the clusters [m] (default 1.1 diameters).
    #[arg(long)]
    cluster_distance: Option<f64>,
    /// Most frames of the structure statistics (S(k), psi_6 and g_6, clusters, number
    /// fluctuations, C_vv, polar order), evenly spaced [-]: their cost is linear in it, S(k)'s the
    /// largest (fewer for speed, more for smoother curves).
    #[arg(long, default_value_t = StatsOptions::new(1.0, Arena::BoundingBox).structure_frames)]
    structure_frames: usize,
    /// Draw the statistics of every file overlaid (MSD, VACF, speeds, g(r), F_s, alpha_2, van
    /// Hove, velocity components, S(k), g_6, clusters, number fluctuations, C_vv, free times)
    /// to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write every curve of every file to this CSV (file, statistic, parameter, x, y; SI).
    #[arg(long)]
    csv: Option<PathBuf>,
    #[command(flatten)]
    json: JsonFlag,
}

/// The statistics options and units of a `tracks`-like command.
fn stats_setup(
    scene: Option<&Path>,
    diameter: Option<f64>,
    max_lag: Option<usize>,
) -> Result<(StatsOptions, Option<Scene>)> {
    let sc = scene.map(scene::load_scene).transpose()?;
    let d = diameter
        .or(sc.as_ref().map(|s| s.sphere.diameter))
        .unwrap_or(Sphere::default().diameter);
    check_range("--diameter", d, 1e-6, 10.0)?;
    let arena = sc.as_ref().map_or(Arena::BoundingBox, arena_of);
    let mut opts = StatsOptions::new(d, arena);
    opts.max_lag = max_lag;
    opts.validate()?;
    Ok((opts, sc))
}

#[allow(
    clippy::too_many_lines,
    reason = "flags checked before any file, then each file's statistics, then figure, table and report, in that order"
)]
pub fn tracks(a: TracksArgs) -> Result<()> {
    let start = Instant::now();
    let mut out = Outputs::with_inputs(a.files.iter().chain(&a.scene).map(PathBuf::as_path));
    if let Some(p) = &a.plot {
        out.check("--plot", p)?;
    }
    if let Some(p) = &a.csv {
        out.check("--csv", p)?;
    }
    let view_px = match a.view_px {
        Some(Pair(w, h)) => {
            for (flag, v) in [("--view-px width", w), ("--view-px height", h)] {
                check_range(flag, v, 1.0, 1e6)?;
                if v.fract() != 0.0 {
                    return Err(leidenfrost::error::Error::invalid(
                        flag,
                        v,
                        "a whole number of pixels",
                    ));
                }
            }
            Some((w as u32, h as u32))
        }
        None => None,
    };
    let units = Units::of_camera(
        a.metres_per_pixel,
        a.fps,
        a.origin_px.map(|p| (p.0, p.1)),
        view_px,
    );
    // Every flag is checked before any file (the scene, the tracks) is read; the defaults that
    // follow from the scene's diameter are checked once it is read.
    let given = StatsOptions {
        max_lag: a.max_lag,
        pair_cutoff: a.pair_cutoff,
        pair_bin: a.pair_bin,
        wavenumbers: a.wavenumbers.clone(),
        cluster_distance: a.cluster_distance,
        structure_frames: a.structure_frames,
        ..StatsOptions::new(Sphere::default().diameter, Arena::BoundingBox)
    };
    given.validate_given()?;
    units.validate()?;
    if let Some(d) = a.diameter {
        check_range("--diameter", d, 1e-6, 10.0)?;
    }
    let (mut opts, _) = stats_setup(a.scene.as_deref(), a.diameter, a.max_lag)?;
    opts.subtract_drift = a.subtract_drift;
    opts.pair_cutoff = a.pair_cutoff;
    opts.pair_bin = a.pair_bin;
    opts.wavenumbers = a.wavenumbers.clone();
    opts.cluster_distance = a.cluster_distance;
    opts.structure_frames = a.structure_frames;
    opts.validate()?;
    let view = calibrate::View::of_units(view_px, &units);
    let mut sets: Vec<(String, Format, TrackStats)> = Vec::new();
    for f in &a.files {
        let name = f.display().to_string();
        let (data, format) = read_tracks(f, &units)?;
        let data = match &view {
            Some(v) if matches!(format, Format::Native) => v.observe(data),
            _ => data,
        };
        let stats = data.stats(&opts, &name)?;
        sets.push((name, format, stats));
    }
    if let Some(path) = &a.plot {
        let labelled: Vec<(&str, &TrackStats)> =
            sets.iter().map(|(n, _, s)| (n.as_str(), s)).collect();
        out.write(path, |tmp| plot::track_stats(tmp, &labelled, opts.diameter))?;
    }
    if let Some(path) = &a.csv {
        out.write(path, |tmp| write_curves(tmp, &sets))?;
    }
    out.commit()?;
    let comparisons: Vec<serde_json::Value> = sets
        .iter()
        .skip(1)
        .map(|(name, _, s)| {
            json!({ "reference": sets[0].0, "file": name, "distance": sets[0].2.distance(s) })
        })
        .collect();
    let value = json!({
        "datasets": sets.iter().map(|(n, f, s)| json!({"file": n, "format": f, "stats": s})).collect::<Vec<_>>(),
        "comparisons": comparisons,
        "wall_seconds": start.elapsed().as_secs_f64(),
    });
    print(a.json.json, value, || {
        let mut s = String::new();
        for (n, _, st) in &sets {
            s += &format!(
                "{n}: {} particles, {} frames ({:.2} s at {:.1} fps)\n  MSD exponent {} at {:.3}-{:.3} s, {} at {:.2}-{:.2} s; D_eff {} m^2/s\n  VACF persistence {} s, Green-Kubo D {:.3e} m^2/s\n  speed mean {:.3} median {:.3} p95 {:.3} max {:.3} m/s; contacts {:.3} /sphere/s; wall fraction {}\n",
                st.particles,
                st.frames,
                st.duration,
                1.0 / st.frame_interval,
                fmt_opt(st.msd.short_exponent),
                st.msd.short_range[0],
                st.msd.short_range[1],
                fmt_opt(st.msd.long_exponent),
                st.msd.long_range[0],
                st.msd.long_range[1],
                fmt_opt(st.msd.diffusion_coefficient),
                fmt_opt(st.vacf.persistence_time),
                st.vacf.green_kubo_diffusion,
                st.speed.mean,
                st.speed.median,
                st.speed.p95,
                st.speed.max,
                st.contact_rate,
                fmt_opt(st.wall_fraction),
            );
            let (d, x) = (&st.displacements, &st.structure);
            let tau = d.self_scattering.relaxation_time.first().copied().flatten();
            let a2 = d
                .non_gaussian
                .alpha2
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(f64::NAN, f64::max);
            s += &format!(
                "  F_s relaxation {} s at k {:.1} /m; alpha_2 peak {}; velocity kurtosis {:.2}, {:.2}\n  hexatic {} (local {}); mean cluster {:.2} spheres; number-fluctuation exponent {}; polar order {}\n  free time mean {} s, free path mean {} m\n",
                fmt_opt(tau),
                d.self_scattering
                    .wavenumbers
                    .first()
                    .copied()
                    .unwrap_or(f64::NAN),
                fmt_opt(a2.is_finite().then_some(a2)),
                st.velocity_components.kurtosis[0],
                st.velocity_components.kurtosis[1],
                fmt_num(x.hexatic.global),
                fmt_num(x.hexatic.local_mean),
                x.clusters.mean_size,
                fmt_opt(x.number_fluctuations.exponent),
                fmt_num(x.velocity.polar_order),
                fmt_opt(
                    st.collisions
                        .mean_free_time
                        .is_finite()
                        .then_some(st.collisions.mean_free_time)
                ),
                fmt_opt(
                    st.collisions
                        .mean_free_path
                        .is_finite()
                        .then_some(st.collisions.mean_free_path)
                ),
            );
        }
        for (n, _, st) in sets.iter().skip(1) {
            let d = sets[0].2.distance(st);
            s += &format!(
                "{n} against {}: speed KS {}, ln-MSD RMS {}, VACF RMS {}, g(r) RMS {}\n  F_s RMS {}, alpha_2 RMS {}, S(k) RMS {}, hexatic {}, g_6 RMS {}, cluster size {}, C_vv RMS {}, polar {}, free time {}\n",
                sets[0].0,
                fmt_num(d.speed_ks),
                fmt_num(d.msd_log_rms),
                fmt_num(d.vacf_rms),
                fmt_num(d.pair_correlation_rms),
                fmt_num(d.self_scattering_rms),
                fmt_num(d.non_gaussian_rms),
                fmt_num(d.structure_factor_rms),
                fmt_num(d.hexatic_difference),
                fmt_num(d.g6_rms),
                fmt_num(d.cluster_size_relative),
                fmt_num(d.velocity_correlation_rms),
                fmt_num(d.polar_order_difference),
                fmt_num(d.free_time_relative)
            );
        }
        s.trim_end().to_string()
    })?;
    Ok(())
}

/// Every curve of every dataset, one row per point: file, statistic, parameter, x, y.
fn write_curves(path: &Path, sets: &[(String, Format, TrackStats)]) -> Result<()> {
    let fail = |e: csv::Error| leidenfrost::Error::output(path, e);
    let mut w = csv::Writer::from_path(path).map_err(fail)?;
    w.write_record(["file", "statistic", "parameter", "x", "y"])
        .map_err(fail)?;
    for (name, _, st) in sets {
        for c in st.curves() {
            let p = if c.parameter.is_nan() {
                String::new()
            } else {
                c.parameter.to_string()
            };
            for (x, y) in c.x.iter().zip(&c.y) {
                w.write_record([
                    name.as_str(),
                    c.statistic,
                    &p,
                    &x.to_string(),
                    &y.to_string(),
                ])
                .map_err(fail)?;
            }
        }
    }
    w.flush().map_err(|e| leidenfrost::Error::output(path, e))
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("-".into(), fmt_num)
}

/// A statistic to three decimals, or `-` where it is undefined (NaN: e.g. psi_6 of spheres with
/// no neighbour within the rule's reach, or a distance between two such statistics).
fn fmt_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "-".into()
    }
}

#[derive(Args)]
pub struct RenderArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// The video: a path ending in .mp4 (H.264), or a new directory for a PNG sequence with
    /// video.json.
    #[arg(long)]
    out: PathBuf,
    /// Write the ground truth (each sphere's position at each frame's middle instant) in
    /// trackpy's format: frame, particle, x, y in pixels.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// Also write a rerun recording of the run with the rendered video in its top-down view,
    /// one frame reference per frame on the run's timeline (needs an .mp4 `--out`).
    #[arg(long)]
    rrd: Option<PathBuf>,
    #[command(flatten)]
    camera: CameraArgs,
    /// Simulated time [s] (overrides the scene's `duration`).
    #[arg(long)]
    duration: Option<f64>,
    /// Normal-response model (overrides the scene's).
    #[arg(long, value_parser = names::<Fidelity>(&Fidelity::NAMES))]
    fidelity: Option<Fidelity>,
    /// Localisation noise: standard deviation of each drawn disc's offset, per frame [px].
    #[arg(long, default_value_t = 0.0)]
    jitter_px: f64,
    /// Standard deviation of the noise added to each pixel [grey levels of 255].
    #[arg(long, default_value_t = 0.0)]
    pixel_noise: f64,
    /// Motion blur: the share of the frame interval the shutter is open, in [0, 1].
    #[arg(long, default_value_t = 0.0)]
    blur: f64,
    /// Seed of the noises.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads for the world's step (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    cache_dir: CacheDirFlag,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

#[allow(
    clippy::too_many_lines,
    reason = "flags checked before the scene, then the run through the camera with its sinks, in that order"
)]
pub fn render(a: RenderArgs) -> Result<()> {
    // The flags first, then the scene they concern.
    check_range("--jitter-px", a.jitter_px, 0.0, 1e3)?;
    check_range("--pixel-noise", a.pixel_noise, 0.0, 255.0)?;
    check_range("--blur", a.blur, 0.0, 1.0)?;
    sim::check_threads(a.threads.unwrap_or(0))?;
    if let Some(d) = a.duration {
        scene::check_duration(d)?;
    }
    let sc = scene::load_scene(&a.scene)?;
    let camera = a.camera.camera(&sc.plate)?;
    let mp4 = a.out.extension().is_some_and(|e| e == "mp4");
    let mut out = Outputs::with_inputs([a.scene.as_path()]);
    if mp4 {
        out.check("--out", &a.out)?;
    } else {
        out.check_new_dir("--out", &a.out)?;
    }
    if let Some(t) = &a.truth {
        out.check("--truth", t)?;
    }
    if let Some(r) = &a.rrd {
        if !recording::AVAILABLE {
            return Err(Error::invalid("--rrd", r.display(), recording::ABSENT));
        }
        if !mp4 {
            return Err(Error::invalid(
                "--rrd",
                r.display(),
                "a recording of a rendered MP4: an --out ending in .mp4",
            ));
        }
        out.check("--rrd", r)?;
    }
    let duration = a.duration.unwrap_or(sc.duration);
    let frames = (duration * camera.fps).floor() as u64 + 1;
    let cache_dir = a.cache_dir.dir()?;
    {
        use leidenfrost::world::cost;
        let fidelity = a.fidelity.unwrap_or(sc.fidelity);
        super::confirm(
            "the render (the run, its response maps, and --duration x --fps frames of --width x \
             --height)",
            cost::run(&sc, fidelity, duration, Some(&cache_dir))
                + cost::frames(
                    frames,
                    u64::from(camera.width) * u64::from(camera.height),
                    subframes(a.blur),
                    mp4,
                ),
            a.yes.yes,
        )?;
    }
    let tmp = out.reserve(&a.out);
    let images = Images::create(&tmp, mp4, &camera, frames, "--out", &a.out)?;
    let sub = subframes(a.blur);
    let truth = match &a.truth {
        Some(t) => Some(TrackpyWriter::create(&out.reserve(t), camera, sub)?),
        None => None,
    };
    let look = Look {
        radius: sc.sphere.radius(),
        jitter_px: a.jitter_px,
        pixel_noise: a.pixel_noise,
        seed: a.seed,
    };
    let renderer = Renderer::new(camera, look, sub, images, truth);
    let mut sampler = FrameSampler::new(camera, sub, a.blur, renderer);
    let opts = RunOptions {
        fidelity: a.fidelity,
        duration: Some(duration),
        interrupt: Some(super::progress::interrupt_flag()),
        threads: a.threads.unwrap_or(0),
        cache_dir: Some(cache_dir),
    };
    let mut recorder = match &a.rrd {
        Some(path) => Some(Recorder::staged(
            &mut out,
            path,
            &sc.plate,
            &vec![sc.sphere.radius(); sc.sphere_count()],
            super::run::TRAIL_SECONDS,
        )?),
        None => None,
    };
    let summary = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut sampler];
        if let Some(rec) = recorder.as_mut() {
            observers.insert(0, rec);
        }
        sim::run(&sc, &opts, &mut observers)?
    };
    if summary.interrupted {
        // Outputs whole or absent: a video cut short is not kept (an MP4 has no place to say
        // it is partial). Dropped, `out` removes the temporaries; the exit code is 128 + the
        // signal.
        super::say::err!(
            "render interrupted at t = {:.3} s of {duration} s: no output written",
            summary.duration
        );
        if a.json.json {
            print(
                true,
                json!({ "interrupted": true, "duration": summary.duration, "out": null }),
                String::new,
            )?;
        }
        return Ok(());
    }
    use leidenfrost::output::camera::FrameSink;
    sampler.sink.finish()?;
    let written = sampler.sink.frames;
    // The video the render wrote, under its own run: frame k is the scene at k / fps.
    let film = match recorder {
        Some(mut rec) => {
            let filming = recording::video::Filming {
                metres_per_pixel: camera.metres_per_pixel,
                origin_px: camera.origin_px(),
                offset: 0.0,
            };
            let film = rec.filmed_video("--out", &tmp, &filming)?;
            rec.finish()?;
            Some(film)
        }
        None => None,
    };
    out.commit()?;
    let value = json!({
        "out": a.out,
        "format": if mp4 { "mp4" } else { "png" },
        "frames": written,
        "width": camera.width,
        "height": camera.height,
        "fps": camera.fps,
        "metres_per_pixel": camera.metres_per_pixel,
        "origin_px": camera.origin_px(),
        "truth": a.truth,
        "rrd": a.rrd,
        "video": film,
        "run": summary,
    });
    print(a.json.json, value, || {
        format!(
            "{} frames of {}x{} px at {} fps ({} m per pixel, plate centre at pixel {:?}) to {}",
            written,
            camera.width,
            camera.height,
            camera.fps,
            camera.metres_per_pixel,
            camera.origin_px(),
            a.out.display()
        )
    })?;
    Ok(())
}

#[derive(Args)]
pub struct CalibrateKicksArgs {
    /// The filmed tracks: trackpy's CSV (frame, particle, x, y in pixels) or a `run --tracks`
    /// CSV.
    #[arg(long)]
    video_tracks: PathBuf,
    /// Metres per pixel of the video.
    #[arg(long)]
    metres_per_pixel: Option<f64>,
    /// Frames per second of the video.
    #[arg(long)]
    fps: Option<f64>,
    /// Width of the video [px]: with --height and --metres-per-pixel, the camera's field of
    /// view, through which the simulated spheres are seen too (left out: the whole plate).
    #[arg(long, requires_all = ["height", "metres_per_pixel"])]
    width: Option<u32>,
    /// Height of the video [px] (with --width).
    #[arg(long, requires = "width")]
    height: Option<u32>,
    /// The pixel (column,row) that films the plate's centre (default: the image centre with
    /// --width and --height, as `render` puts it; else 0,0).
    #[arg(long, allow_hyphen_values = true)]
    origin_px: Option<Pair>,
    /// The scene to fit the kicks of (default: the bundled fig1a.toml, run at map detail; a
    /// scene given here runs at its own fidelity unless --fidelity says otherwise).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Simulated time of each evaluation [s].
    #[arg(long, default_value_t = KickSearch::default().duration)]
    duration: f64,
    /// Grid points per parameter.
    #[arg(long, default_value_t = KickSearch::default().grid)]
    grid: usize,
    /// Nelder-Mead iterations after the grid.
    #[arg(long, default_value_t = KickSearch::default().iterations)]
    iterations: usize,
    /// Fits with further seeds: the answer is the mean of all fits, its uncertainty their
    /// spread.
    #[arg(long, default_value_t = KickSearch::default().repeats)]
    repeats: usize,
    /// Seed of the first fit (the further fits use the next ones).
    #[arg(long, default_value_t = KickSearch::default().seed)]
    seed: u64,
    /// Range of kicks.fraction searched, as min,max.
    #[arg(long, allow_hyphen_values = true, default_value_t = Pair(KickSearch::default().fraction_range[0], KickSearch::default().fraction_range[1]))]
    fraction_range: Pair,
    /// Range of kicks.retention searched, as min,max.
    #[arg(long, allow_hyphen_values = true, default_value_t = Pair(KickSearch::default().retention_range[0], KickSearch::default().retention_range[1]))]
    retention_range: Pair,
    /// Longest lag of the MSD [frames] (default half the longest track).
    #[arg(long)]
    max_lag: Option<usize>,
    /// Normal-response model of the evaluations (default: the fidelity of the scene given with
    /// --scene, e.g. `chain` for scenes/fig1a.toml; `map` for the bundled fig1a.toml used
    /// without --scene).
    #[arg(long, value_parser = names::<Fidelity>(&Fidelity::NAMES))]
    fidelity: Option<Fidelity>,
    #[command(flatten)]
    cache_dir: CacheDirFlag,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

#[allow(
    clippy::too_many_lines,
    reason = "flags and estimate before any run, then the fit and its goodness report, in that order"
)]
pub fn calibrate_kicks(a: CalibrateKicksArgs) -> Result<()> {
    let start = Instant::now();
    let sc = match &a.scene {
        Some(p) => scene::load_scene(p)?,
        None => {
            let mut s = scene::parse_scene(FIG1A, "fig1a.toml (bundled)")?;
            s.fidelity = Fidelity::Map;
            s
        }
    };
    let size = a.width.zip(a.height);
    let units = Units::of_camera(
        a.metres_per_pixel,
        a.fps,
        a.origin_px.map(|p| (p.0, p.1)),
        size,
    );
    // Every flag is checked before the video's tracks are read.
    units.validate()?;
    let view = calibrate::View::of_units(size, &units);
    if view.is_some()
        && let Some((w, h)) = size
    {
        check_count("--width", w as u64, 1, 1 << 20)?;
        check_count("--height", h as u64, 1, 1 << 20)?;
    }
    let (mut stats, _) = stats_setup(None, Some(sc.sphere.diameter), a.max_lag)?;
    let mut search = KickSearch {
        fraction_range: [a.fraction_range.0, a.fraction_range.1],
        retention_range: [a.retention_range.0, a.retention_range.1],
        grid: a.grid,
        iterations: a.iterations,
        duration: a.duration,
        seed: a.seed,
        repeats: a.repeats,
        fps: KickSearch::default().fps,
        view,
    };
    search.validate()?;
    let cache_dir = a.cache_dir.dir()?;
    {
        // Before any work: each evaluation is a run of the scene for --duration.
        let fidelity = a.fidelity.unwrap_or(sc.fidelity);
        super::confirm(
            &format!(
                "the calibration (about {} evaluations of --grid, --iterations and --repeats, \
                 each a {} run of --duration at fidelity {})",
                search.evaluations(),
                leidenfrost::world::cost::human(leidenfrost::world::cost::stepping(
                    &sc, fidelity, a.duration
                )),
                fidelity.name()
            ),
            leidenfrost::world::cost::runs(
                [(&sc, fidelity, a.duration, search.evaluations() as f64)],
                Some(&cache_dir),
            ),
            a.yes.yes,
        )?;
    }
    let (video_tracks, _): (Tracks, Format) = read_tracks(&a.video_tracks, &units)?;
    stats.arena = Arena::BoundingBox;
    let name = a.video_tracks.display().to_string();
    let video = video_tracks.stats(&stats, &name)?;
    // The same longest lag for the simulations as for the video.
    stats.max_lag = Some(video.msd.max_lag);
    search.fps = 1.0 / video_tracks.frame_interval;
    let opts = RunOptions {
        fidelity: a.fidelity,
        interrupt: None,
        threads: 0,
        cache_dir: Some(cache_dir),
        duration: None,
    };
    let fit = calibrate::calibrate_kicks(&sc, &video, &search, &opts, &stats)?;
    if let Some(w) = &fit.goodness.warning {
        super::say::err!("warning: {w}");
    }
    let value = json!({
        "video_tracks": name,
        "fit": fit,
        "wall_seconds": start.elapsed().as_secs_f64(),
    });
    print(a.json.json, value, || {
        let g = &fit.goodness;
        format!(
            "kicks.fraction = {:.4} +- {:.4}, kicks.retention = {:.4} +- {:.4} (objective {:.4}: \
             speed KS {:.3}, ln-MSD RMS {:.3}, VACF RMS {:.3}; persistence {}) after {} runs\n\
             goodness ({} seeds of {:.1} s{}): the video's distance / the seed-to-seed scatter: \
             objective {:.2}x, speed KS {:.2}x, ln-MSD {:.2}x, VACF {:.2}x, g(r) {:.2}x: {}",
            fit.fraction,
            fit.fraction_uncertainty,
            fit.retention,
            fit.retention_uncertainty,
            fit.objective,
            fit.distance.speed_ks,
            fit.distance.msd_log_rms,
            fit.distance.vacf_rms,
            fit.distance
                .persistence_time_relative
                .map_or("-".into(), |p| format!("{:.1} % apart", 100.0 * p)),
            fit.evaluations,
            g.seeds,
            g.duration,
            if fit.view.is_some() {
                ", through the video's view"
            } else {
                ", whole plate"
            },
            g.objective.ratio,
            g.speed_ks.ratio,
            g.msd_log_rms.ratio,
            g.vacf_rms.ratio,
            g.pair_correlation_rms.ratio,
            if g.matches {
                "matches"
            } else {
                "DOES NOT MATCH (see the warning)"
            }
        )
    })?;
    Ok(())
}
