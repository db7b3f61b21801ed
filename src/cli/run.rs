//! `run`: a many-sphere scene in the rapier world.

use super::tracks::CameraArgs;
use super::{names, print};
use clap::{Args, ValueEnum};
use leidenfrost::analysis::tracks::read::{Units, read_tracks};
use leidenfrost::error::{Error, Result, check_count};
use leidenfrost::output::camera::{FrameSampler, FrameSink, TrackpyWriter};
use leidenfrost::output::files::Outputs;
use leidenfrost::output::plot;
use leidenfrost::output::plot::world::Trails;
use leidenfrost::output::recording::{self, Recorder};
use leidenfrost::output::table::CsvStream;
use leidenfrost::world::response::MapSource;
use leidenfrost::world::scene::{self, Fidelity};
use leidenfrost::world::sim::{
    self, DeathRow, ImpactRow, MAX_THREADS, Observer, RunOptions, TrackRow,
};
use std::path::PathBuf;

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
    /// A filmed video (MP4) to show under the tracks in the recording's top-down view, its
    /// pixels placed on the plate by the camera flags (--metres-per-pixel; the plate's centre
    /// at the image centre of --width x --height).
    #[arg(long, requires = "rrd")]
    video: Option<PathBuf>,
    /// Simulated time at which the video's first frame (its time zero) is shown [s].
    #[arg(
        long,
        requires = "video",
        allow_hyphen_values = true,
        default_value_t = 0.0
    )]
    video_offset: f64,
    /// Write the impacts (t, id, v_in, v_out, energy_change, contact_time, mass) as CSV.
    #[arg(long)]
    impacts: Option<PathBuf>,
    /// Draw the top-down tracks of the last 0.42 s (Fig. 1a) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the spheres that stopped bouncing (t, id, cause, impacts, mass; causes
    /// `fracture`, `boiled_away` and `lost`) as CSV.
    #[arg(long)]
    deaths: Option<PathBuf>,
    /// Draw the number of spheres still bouncing against time (Fig. 1b) to this PNG.
    #[arg(long)]
    survival_plot: Option<PathBuf>,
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
    /// Run even if the work is estimated above an hour of wall time (otherwise refused).
    #[arg(long)]
    yes: bool,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

/// When each sphere stopped bouncing [s], for the survival figure.
struct StopTimes(Vec<f64>);

impl Observer for StopTimes {
    fn death(&mut self, row: &DeathRow) -> Result<()> {
        self.0.push(row.t);
        Ok(())
    }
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

/// The response maps' cache directory, `--cache-dir` (`given`) or [`default_cache_dir`],
/// checked before the work: a directory, or one that can be created.
pub fn cache_dir(given: Option<&std::path::Path>) -> Result<PathBuf> {
    let dir = given.map_or_else(default_cache_dir, std::path::Path::to_path_buf);
    let what = if given.is_some() {
        "--cache-dir"
    } else {
        "the cache directory ($LEIDENFROST_CACHE, $XDG_CACHE_HOME/leidenfrost or ~/.cache/leidenfrost; or give --cache-dir)"
    };
    leidenfrost::output::files::check_directory(what, &dir)?;
    Ok(dir)
}

pub fn run(a: RunArgs, m: &clap::ArgMatches) -> Result<()> {
    let sc = scene::load_scene(&a.scene)?;
    if a.tracks_format == TracksFormat::Native && a.video_tracks.is_none() && a.video.is_none() {
        super::refuse_given(
            m,
            &["fps", "width", "height", "metres_per_pixel"],
            "they set the camera of --tracks-format trackpy, --video-tracks and --video",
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
    let rrd = match a.rrd.clone().or_else(|| from_scene(&sc.output.rrd)) {
        // A build without the recording: refuse the flag, skip the scene's output with a word.
        Some(p) if !recording::AVAILABLE => {
            if a.rrd.is_some() {
                return Err(Error::invalid("--rrd", p.display(), recording::ABSENT));
            }
            super::say::err!(
                "warning: output.rrd ({}) not written: {}",
                p.display(),
                recording::ABSENT
            );
            None
        }
        rrd => rrd,
    };
    let tracks_path = a.tracks.clone().or_else(|| from_scene(&sc.output.tracks));
    let impacts_path = a.impacts.clone().or_else(|| from_scene(&sc.output.impacts));
    let plot_path = a.plot.clone().or_else(|| from_scene(&sc.output.plot));
    let deaths_path = a.deaths.clone().or_else(|| from_scene(&sc.output.deaths));
    let survival_path = a
        .survival_plot
        .clone()
        .or_else(|| from_scene(&sc.output.survival_plot));
    let threads = a.threads.unwrap_or(0);
    check_count("--threads", threads as u64, 0, MAX_THREADS)?;
    let duration = a.duration.unwrap_or(sc.duration);
    if let Some(d) = a.duration {
        leidenfrost::error::check_range("--duration", d, 1e-6, 1e5)?;
    }
    let cache_dir = cache_dir(a.cache_dir.as_deref())?;
    super::confirm(
        "the run (spheres x duration / world_step, and the response maps to build)",
        leidenfrost::world::cost::run(
            &sc,
            a.fidelity.unwrap_or(sc.fidelity),
            duration,
            Some(&cache_dir),
        ),
        a.yes,
    )?;
    let mut out = Outputs::with_inputs(
        std::iter::once(a.scene.as_path())
            .chain(a.video_tracks.as_deref())
            .chain(a.video.as_deref()),
    );
    for (flag, key, p) in [
        ("--rrd", "output.rrd", &rrd),
        ("--tracks", "output.tracks", &tracks_path),
        ("--impacts", "output.impacts", &impacts_path),
        ("--plot", "output.plot", &plot_path),
        ("--deaths", "output.deaths", &deaths_path),
        ("--survival-plot", "output.survival_plot", &survival_path),
    ] {
        if let Some(p) = p {
            let given = [
                &a.rrd,
                &a.tracks,
                &a.impacts,
                &a.plot,
                &a.deaths,
                &a.survival_plot,
            ]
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
    let mut film = None;
    let mut recorder = match &rrd {
        Some(path) => {
            let radii = vec![sc.sphere.radius(); n];
            let mut rec = Recorder::staged(&mut out, path, &sc.plate, &radii, TRAIL_SECONDS)?;
            if let Some(v) = &video {
                rec.video_tracks(v)?;
            }
            if let Some(p) = &a.video {
                let filming = recording::video::Filming {
                    metres_per_pixel: camera.metres_per_pixel,
                    origin_px: camera.origin_px(),
                    offset: a.video_offset,
                };
                film = Some(rec.filmed_video("--video", p, &filming)?);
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
        cache_dir: Some(cache_dir),
    };
    // Tables are written as the run goes; the figure keeps only the last trail.
    let mut track_table = match (&tracks_path, a.tracks_format) {
        (Some(path), TracksFormat::Native) => {
            Some(CsvStream::<TrackRow>::create(&out.reserve(path))?)
        }
        _ => None,
    };
    let mut impact_table = match &impacts_path {
        Some(path) => Some(CsvStream::<ImpactRow>::create(&out.reserve(path))?),
        None => None,
    };
    let mut trails = plot_path.as_ref().map(|_| Trails::new(n, TRAIL_SECONDS));
    let mut death_table = match &deaths_path {
        Some(path) => Some(CsvStream::<DeathRow>::create(&out.reserve(path))?),
        None => None,
    };
    // At most one per sphere.
    let mut stops = survival_path.as_ref().map(|_| StopTimes(Vec::new()));
    let summary = {
        let mut observers: Vec<&mut dyn Observer> = Vec::new();
        if let Some(rec) = recorder.as_mut() {
            observers.push(rec);
        }
        if let Some(tp) = trackpy.as_mut() {
            observers.push(tp);
        }
        if let Some(t) = track_table.as_mut() {
            observers.push(t);
        }
        if let Some(t) = impact_table.as_mut() {
            observers.push(t);
        }
        if let Some(t) = trails.as_mut() {
            observers.push(t);
        }
        if let Some(t) = death_table.as_mut() {
            observers.push(t);
        }
        if let Some(t) = stops.as_mut() {
            observers.push(t);
        }
        sim::run(&sc, &opts, &mut observers)
    };
    if let Some(tp) = trackpy.as_mut() {
        tp.sink.finish()?;
    }
    for table in [
        track_table.as_mut().map(|t| t.finish()),
        impact_table.as_mut().map(|t| t.finish()),
        death_table.as_mut().map(|t| t.finish()),
    ]
    .into_iter()
    .flatten()
    {
        table?;
    }
    if let (Some(rec), Ok(s)) = (recorder.as_mut(), &summary)
        && s.interrupted
    {
        rec.mark_interrupted(s.duration)?;
    }
    // Close the recording whatever happened, so it is complete up to where the run got.
    let closed = recorder.map(Recorder::finish);
    let s = summary?;
    if let Some(MapSource::Rebuilt(why)) = &s.map_source {
        super::say::err!("warning: the response map was rebuilt: {why}");
    }
    if let Some(c) = closed {
        c?;
    }
    if let (Some(path), Some(trails)) = (&plot_path, &trails) {
        let title = format!(
            "tracks of the last {TRAIL_SECONDS} s (t = {:.2} s)",
            s.duration
        );
        let per = trails.ending_at(s.duration);
        out.write(path, |tmp| plot::tracks(tmp, &per, &sc.plate, &title))?;
    }
    if let (Some(path), Some(stops)) = (&survival_path, &stops) {
        out.write(path, |tmp| {
            plot::world::survival(tmp, n, &stops.0, s.duration)
        })?;
    }
    out.commit()?;
    let mut value = serde_json::to_value(&s).expect("summary serialises");
    if let Some(f) = &film {
        value["video"] = serde_json::to_value(f).expect("film serialises");
    }
    print(a.json, value, || {
        format!(
            "{} spheres, {:.3} s simulated{} in {:.2} s wall ({:.2}x real time), fidelity {:?} \
             (chain/map/restitution spheres: {:?})\n{} impacts, mean bounce height {:.4} m, \
             horizontal speed mean {:.3} m/s, max {:.3} m/s; {} at rest, {} lost{}",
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
            s.lost,
            if sc.ageing.is_some() {
                format!(", {} fractured, {} boiled away", s.fractured, s.boiled_away)
            } else {
                String::new()
            }
        )
    })?;
    Ok(())
}

#[derive(Args)]
pub struct MapErrorArgs {
    /// Scene file (TOML): its [model], [sphere], plate temperature and [ageing] set the maps.
    scene: PathBuf,
    /// Impact speeds probed at each mass, spread over the midpoints of the tabulated speeds
    /// between 0.1 and 1.5 m/s [-].
    #[arg(long, default_value_t = 8)]
    speeds: usize,
    /// Write every probe (mass, impact_speed, map and chain release speed and contact time,
    /// relative errors) as CSV.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Directory of the response maps' cache (as for `run`).
    #[arg(long)]
    cache_dir: Option<PathBuf>,
    /// Run even if the work (the maps to build and the probes) is estimated above an hour of
    /// wall time (otherwise refused).
    #[arg(long)]
    yes: bool,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

pub fn map_error(a: MapErrorArgs) -> Result<()> {
    use leidenfrost::world::response::MapSet;
    let sc = scene::load_scene(&a.scene)?;
    check_count("--speeds", a.speeds as u64, 1, 1000)?;
    let mut out = Outputs::with_inputs(std::iter::once(a.scene.as_path()));
    if let Some(p) = &a.out {
        out.check("--out", p)?;
    }
    let spec = sc.map_spec();
    let cache = cache_dir(a.cache_dir.as_deref())?;
    {
        use leidenfrost::world::cost;
        let maps: f64 = cost::maps(&sc, Fidelity::Map, Some(&cache))
            .iter()
            .map(|(_, s)| s)
            .sum();
        // Every tabulated mass and every one halfway: at most `--speeds` probes each.
        let probes = (2 * sc.map_masses().len() - 1) * a.speeds;
        let probe = cost::impact(&spec.params, &spec.numerics, 0.5);
        super::confirm(
            "the maps to build and --speeds probes",
            maps + probes as f64 * probe / cost::cores(),
            a.yes,
        )?;
    }
    // A signal stops the build and the probes (nothing written, exit 128 + the signal).
    let stop = super::progress::interrupt_flag();
    let (maps, _) = MapSet::load_until(Some(&cache), &spec, &sc.map_masses(), Some(&stop))?;
    let points = maps.probe_points(&spec, a.speeds)?;
    let probes = maps.probe_until(&spec, &points, Some(&stop))?;
    let stats = |f: &dyn Fn(&leidenfrost::world::response::MapProbe) -> f64| {
        let mut v: Vec<f64> = probes.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[v.len() - 1])
    };
    let (release_median, release_max) = stats(&|p| p.release_error);
    let (contact_median, contact_max) = stats(&|p| p.contact_error);
    if let Some(p) = &a.out {
        out.csv(p, &probes)?;
    }
    if stop.load(std::sync::atomic::Ordering::SeqCst) {
        return Err(leidenfrost::error::Error::Interrupted("map-error".into()));
    }
    out.commit()?;
    let masses = maps.masses.clone();
    print(
        a.json,
        serde_json::json!({
            "masses": masses,
            "speeds_tabulated": spec.points,
            "probes": probes.len(),
            "release_error_median": release_median,
            "release_error_max": release_max,
            "contact_error_median": contact_median,
            "contact_error_max": contact_max,
        }),
        || {
            format!(
                "maps at {} masses x {} speeds, {} probes against the live chain:\n\
                 release speed error median {:.3} %, max {:.3} %\n\
                 contact time error median {:.3} %, max {:.3} %",
                masses.len(),
                spec.points,
                probes.len(),
                100.0 * release_median,
                100.0 * release_max,
                100.0 * contact_median,
                100.0 * contact_max
            )
        },
    )?;
    Ok(())
}
