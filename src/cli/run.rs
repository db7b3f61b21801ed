//! `run`: a many-sphere scene in the rapier world.

use super::tracks::CameraArgs;
use super::{names, print};
use clap::{Args, ValueEnum};
use leidenfrost::analysis::tracks::read::{Units, read_tracks};
use leidenfrost::error::{Result, check_count};
use leidenfrost::output::camera::{FrameSampler, FrameSink, TrackpyWriter};
use leidenfrost::output::files::Outputs;
use leidenfrost::output::plot;
use leidenfrost::output::recording::Recorder;
use leidenfrost::world::response::MapSource;
use leidenfrost::world::scene::{self, Fidelity};
use leidenfrost::world::sim::{self, Collector, MAX_THREADS, RunOptions};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct RunArgs {
    /// Scene file (TOML; see scenes/README.md for the schema).
    scene: PathBuf,
    /// Simulated time [s] (overrides the scene's `duration`).
    #[arg(long)]
    duration: Option<f64>,
    /// Normal-response model: `chain` (live chain model), `map` (the chain's response
    /// tabulated over impact speed, cached on disk), `restitution` (constant coefficient),
    /// `auto` (map, with the live chain for spheres whose gap is recorded). Overrides the scene.
    #[arg(long, value_parser = names::<Fidelity>(&Fidelity::NAMES))]
    fidelity: Option<Fidelity>,
    /// Write a rerun recording of the whole run (.rrd).
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// Write the tracks as CSV: t, id, x, y, z, vx, vy, vz at the scene's track interval
    /// (`--tracks-format native`), or trackpy's frame, particle, x, y in the camera's pixels at
    /// its frame rate (`--tracks-format trackpy`).
    #[arg(long)]
    tracks: Option<PathBuf>,
    /// Format of --tracks: `native` (seconds, metres) or `trackpy` (frames, pixels of the
    /// camera of --fps, --width, --height, --metres-per-pixel; pandas.read_csv reads it
    /// straight into trackpy.emsd).
    #[arg(long, value_enum, default_value_t = TracksFormat::Native)]
    tracks_format: TracksFormat,
    #[command(flatten)]
    camera: CameraArgs,
    /// Filmed tracks to show beside the simulated ones in the recording (trackpy's CSV, in the
    /// pixels of the camera flags, whose frame rate is the video's), on the same time axis.
    #[arg(long, requires = "rrd")]
    video_tracks: Option<PathBuf>,
    /// Write the impacts (t, id, v_in, v_out, energy_change, contact_time, mass) as CSV.
    #[arg(long)]
    impacts: Option<PathBuf>,
    /// Draw the top-down tracks of the last 0.42 s (Fig. 1a) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Worker threads for the contacts (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Ignore the output paths written in the scene file.
    #[arg(long)]
    no_scene_outputs: bool,
    /// Directory of the response maps' cache (default: $LEIDENFROST_CACHE, else
    /// $XDG_CACHE_HOME/leidenfrost, else ~/.cache/leidenfrost).
    #[arg(long)]
    cache_dir: Option<PathBuf>,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

/// Trail shown behind each sphere in the recording and the tracks figure [s] (Fig. 1a).
const TRAIL_SECONDS: f64 = 0.42;

/// Formats of the tracks table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TracksFormat {
    /// t, id, x, y, z, vx, vy, vz in seconds and metres, at the scene's track interval.
    Native,
    /// trackpy's frame, particle, x, y in the camera's pixels, at its frame rate.
    Trackpy,
}

/// Where response maps are cached unless `--cache-dir` says: `$LEIDENFROST_CACHE`, else
/// `$XDG_CACHE_HOME/leidenfrost`, else `~/.cache/leidenfrost`, else a folder in the system's
/// temporary directory.
pub fn default_cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("LEIDENFROST_CACHE") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("leidenfrost");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".cache").join("leidenfrost");
    }
    std::env::temp_dir().join("leidenfrost-cache")
}

pub fn run(a: RunArgs, m: &clap::ArgMatches) -> Result<()> {
    let sc = scene::load_scene(&a.scene)?;
    if a.tracks_format == TracksFormat::Native && a.video_tracks.is_none() {
        super::refuse_given(
            m,
            &["fps", "width", "height", "metres_per_pixel"],
            "they set the camera of --tracks-format trackpy and --video-tracks",
        )?;
    }
    let camera = a.camera.camera(&sc.plate)?;
    let from_scene = |p: &Option<String>| {
        if a.no_scene_outputs {
            None
        } else {
            p.as_ref().map(PathBuf::from)
        }
    };
    let rrd = a.rrd.clone().or_else(|| from_scene(&sc.output.rrd));
    let tracks_path = a.tracks.clone().or_else(|| from_scene(&sc.output.tracks));
    let impacts_path = a.impacts.clone().or_else(|| from_scene(&sc.output.impacts));
    let plot_path = a.plot.clone().or_else(|| from_scene(&sc.output.plot));
    let threads = a.threads.unwrap_or(0);
    check_count("--threads", threads as u64, 0, MAX_THREADS)?;
    let mut out =
        Outputs::with_inputs(std::iter::once(a.scene.as_path()).chain(a.video_tracks.as_deref()));
    for (flag, key, p) in [
        ("--rrd", "output.rrd", &rrd),
        ("--tracks", "output.tracks", &tracks_path),
        ("--impacts", "output.impacts", &impacts_path),
        ("--plot", "output.plot", &plot_path),
    ] {
        if let Some(p) = p {
            let given = [&a.rrd, &a.tracks, &a.impacts, &a.plot]
                .iter()
                .any(|g| g.as_deref() == Some(p.as_path()));
            out.check(if given { flag } else { key }, p)?;
        }
    }
    let n = sc.sphere_count();
    let video = match &a.video_tracks {
        Some(p) => Some(
            read_tracks(
                p,
                &Units {
                    metres_per_pixel: Some(camera.metres_per_pixel),
                    fps: Some(camera.fps),
                    origin_px: camera.origin_px(),
                },
            )?
            .0,
        ),
        None => None,
    };
    let mut recorder = match &rrd {
        Some(path) => {
            let radii = vec![sc.sphere.radius(); n];
            let tmp = out.reserve(path);
            let mut rec = Recorder::create(&tmp, &sc.plate, &radii, TRAIL_SECONDS)?;
            if let Some(v) = &video {
                rec.video_tracks(v)?;
            }
            Some(rec)
        }
        None => None,
    };
    // trackpy's table is written as the run goes, at the camera's frames.
    let mut trackpy = match (&tracks_path, a.tracks_format) {
        (Some(path), TracksFormat::Trackpy) => Some(FrameSampler::new(
            camera,
            1,
            0.0,
            TrackpyWriter::create(&out.reserve(path), camera, 1)?,
        )),
        _ => None,
    };
    let opts = RunOptions {
        fidelity: a.fidelity,
        duration: a.duration,
        interrupt: Some(super::progress::interrupt_flag()),
        threads,
        cache_dir: Some(a.cache_dir.clone().unwrap_or_else(default_cache_dir)),
    };
    let mut collector = Collector::default();
    let summary = match (recorder.as_mut(), trackpy.as_mut()) {
        (Some(rec), Some(tp)) => sim::run(&sc, &opts, &mut (&mut collector, (rec, tp))),
        (Some(rec), None) => sim::run(&sc, &opts, &mut (&mut collector, rec)),
        (None, Some(tp)) => sim::run(&sc, &opts, &mut (&mut collector, tp)),
        (None, None) => sim::run(&sc, &opts, &mut collector),
    };
    if let Some(tp) = trackpy.as_mut() {
        tp.sink.finish()?;
    }
    // Close the recording whatever happened, so it is complete up to where the run got.
    let closed = recorder.map(Recorder::finish);
    let s = summary?;
    if let Some(MapSource::Rebuilt(why)) = &s.map_source {
        eprintln!("warning: the response map was rebuilt: {why}");
    }
    if let Some(c) = closed {
        c?;
    }
    if let (Some(path), TracksFormat::Native) = (&tracks_path, a.tracks_format) {
        out.csv(path, &collector.tracks)?;
    }
    if let Some(path) = &impacts_path {
        out.csv(path, &collector.impacts)?;
    }
    if let Some(path) = &plot_path {
        write_tracks_plot(&mut out, path, &collector, &sc, n, s.duration)?;
    }
    out.commit()?;
    print(
        a.json,
        serde_json::to_value(&s).expect("summary serialises"),
        || {
            format!(
                "{} spheres, {:.3} s simulated{} in {:.2} s wall ({:.2}x real time), fidelity {:?} \
             (chain/map/restitution spheres: {:?})\n{} impacts, mean bounce height {:.4} m, \
             horizontal speed mean {:.3} m/s, max {:.3} m/s; {} at rest, {} lost",
                s.spheres,
                s.duration,
                if s.interrupted { " (interrupted)" } else { "" },
                s.wall_seconds,
                s.realtime_factor,
                s.fidelity,
                s.levels,
                s.impacts,
                s.mean_bounce_height,
                s.mean_horizontal_speed,
                s.max_horizontal_speed,
                s.resting,
                s.lost
            )
        },
    );
    Ok(())
}

/// Fig. 1a: the tracks of the last 0.42 s before `t_end` [s].
fn write_tracks_plot(
    out: &mut Outputs,
    path: &Path,
    collector: &Collector,
    sc: &scene::Scene,
    n: usize,
    t_end: f64,
) -> Result<()> {
    let mut per: Vec<(usize, Vec<(f64, f64)>)> = (0..n).map(|i| (i, Vec::new())).collect();
    for row in collector
        .tracks
        .iter()
        .filter(|r| r.t >= t_end - TRAIL_SECONDS)
    {
        per[row.id].1.push((row.x, row.y));
    }
    let title = format!("tracks of the last {TRAIL_SECONDS} s (t = {t_end:.2} s)");
    out.write(path, |tmp| plot::tracks(tmp, &per, &sc.plate, &title))
}
