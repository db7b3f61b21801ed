//! `run`: a many-sphere scene in the rapier world.

use super::shared::{CacheDirFlag, CameraArgs, JsonFlag, YesFlag};
use super::{names, print};
use clap::{Args, ValueEnum};
use leidenfrost::error::{Error, Result, check_count};
use leidenfrost::output::camera::{FrameSampler, FrameSink, TrackpyWriter};
use leidenfrost::output::files::Outputs;
use leidenfrost::output::plot;
use leidenfrost::output::plot::world::Trails;
use leidenfrost::output::recording::{self, Recorder};
use leidenfrost::output::table::CsvStream;
use leidenfrost::tracks::read::{Units, read_tracks};
use leidenfrost::world::response::MapSource;
use leidenfrost::world::scene::{self, Fidelity};
use leidenfrost::world::sim::{self, DeathRow, ImpactRow, Observer, RunOptions, TrackRow};
use std::path::PathBuf;

#[derive(Args)]
pub struct RunArgs {
    /// Scene file (TOML; see docs/reference/scenes.md for the schema).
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
    /// Worker threads for the world's step (default: all cores). Results do not depend on it.
    /// With more than one, the tables (tracks, impacts, deaths) are also written on threads of
    /// their own.
    #[arg(long)]
    threads: Option<usize>,
    /// Ignore the output paths written in the scene file.
    #[arg(long)]
    no_scene_outputs: bool,
    #[command(flatten)]
    checkpoint: super::resume::CheckpointArgs,
    #[command(flatten)]
    cache_dir: CacheDirFlag,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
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
pub(super) const TRAIL_SECONDS: f64 = 0.42;

/// Formats of the tracks table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TracksFormat {
    /// t, id, x, y, z, vx, vy, vz in seconds and metres, at the scene's track interval.
    Native,
    /// trackpy's frame, particle, x, y in the camera's pixels, at its frame rate.
    Trackpy,
}

#[allow(
    clippy::too_many_lines,
    reason = "the command's order is its contract: flags, scene, checkpoint, outputs checked, run, outputs completed"
)]
pub fn run(a: RunArgs, m: &clap::ArgMatches) -> Result<()> {
    // The flags first, then the files they concern.
    sim::check_threads(a.threads.unwrap_or(0))?;
    if let Some(d) = a.duration {
        scene::check_duration(d)?;
    }
    let sc = scene::load_scene(&a.scene)?;
    if a.tracks_format == TracksFormat::Native && a.video_tracks.is_none() && a.video.is_none() {
        super::refuse_given(
            m,
            &["fps", "width", "height", "metres_per_pixel"],
            "they set the camera of --tracks-format trackpy, --video-tracks and --video",
        )?;
    }
    let camera = a.camera.camera(&sc.plate)?;
    let paths = RunPaths::resolve(&a, &sc)?;
    let duration = a.duration.unwrap_or(sc.duration);
    let mut ck = a.checkpoint.open(
        &sc,
        a.fidelity,
        duration,
        &[
            ("tracks", paths.tracks.is_some()),
            ("impacts", paths.impacts.is_some()),
            ("deaths", paths.deaths.is_some()),
        ],
    )?;
    if ck.active() {
        refuse_with_checkpoints(&a, &paths)?;
    }
    let cache_dir = a.cache_dir.dir()?;
    super::confirm(
        "the run (spheres x duration / world_step, and the response maps to build)",
        leidenfrost::world::cost::run(
            &sc,
            a.fidelity.unwrap_or(sc.fidelity),
            duration,
            Some(&cache_dir),
        ),
        a.yes.yes,
    )?;
    let mut out = Outputs::with_inputs(
        std::iter::once(a.scene.as_path())
            .chain(a.video_tracks.as_deref())
            .chain(a.video.as_deref()),
    );
    paths.check(&a, &mut out)?;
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
    let segments = ck.resumed.as_ref().and_then(|(d, _)| d.recording.clone());
    let recorder = match &paths.rrd {
        Some(path) => {
            let mut rec = open_recorder(&mut out, path, &sc, &ck)?;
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
    // The tables are formatted and written on threads of their own unless one thread was asked
    // for (or the machine has one core).
    let background = a.threads != Some(1) && leidenfrost::world::cost::cores() > 1.0;
    let mut sinks = Sinks::open(
        &paths,
        a.tracks_format,
        camera,
        n,
        &mut out,
        &ck,
        background,
    )?;
    let opts = RunOptions {
        fidelity: a.fidelity,
        duration: a.duration,
        interrupt: Some(super::progress::interrupt_flag()),
        threads: a.threads.unwrap_or(0),
        cache_dir: Some(cache_dir),
    };
    let mut live = Live {
        sinks: &mut sinks,
        out: &mut out,
        segment: paths.rrd.as_ref().map(|p| {
            let done = segments.as_ref().map_or(0, |m| m.segments.len());
            (segment_path(p, done + 1), p.clone())
        }),
        segments: segments.map(|m| m.segments).unwrap_or_default(),
        recorder,
        plate: sc.plate,
    };
    let summary = super::resume::drive(&sc, &opts, &mut ck, &mut live);
    let mut recorder = live.recorder.take();
    sinks.finish()?;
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
    sinks.figures(&paths, &sc, &s, &mut out)?;
    out.commit()?;
    print_summary(a.json.json, &sc, &s, film.as_ref())
}

/// The run's outputs: each the flag's path, else the scene's (unless `--no-scene-outputs`).
struct RunPaths {
    rrd: Option<PathBuf>,
    tracks: Option<PathBuf>,
    impacts: Option<PathBuf>,
    plot: Option<PathBuf>,
    deaths: Option<PathBuf>,
    survival: Option<PathBuf>,
}

impl RunPaths {
    fn resolve(a: &RunArgs, sc: &scene::Scene) -> Result<RunPaths> {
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
        Ok(RunPaths {
            rrd,
            tracks: a.tracks.clone().or_else(|| from_scene(&sc.output.tracks)),
            impacts: a.impacts.clone().or_else(|| from_scene(&sc.output.impacts)),
            plot: a.plot.clone().or_else(|| from_scene(&sc.output.plot)),
            deaths: a.deaths.clone().or_else(|| from_scene(&sc.output.deaths)),
            survival: a
                .survival_plot
                .clone()
                .or_else(|| from_scene(&sc.output.survival_plot)),
        })
    }

    /// Checks every output before the run, named by its flag if given there, else its key.
    fn check(&self, a: &RunArgs, out: &mut Outputs) -> Result<()> {
        for (flag, key, p) in [
            ("--rrd", "output.rrd", &self.rrd),
            ("--tracks", "output.tracks", &self.tracks),
            ("--impacts", "output.impacts", &self.impacts),
            ("--plot", "output.plot", &self.plot),
            ("--deaths", "output.deaths", &self.deaths),
            ("--survival-plot", "output.survival_plot", &self.survival),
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
        Ok(())
    }
}

/// A table at `path`: written under its temporary name, or with checkpoints with its hash kept,
/// or resumed at its target where the checkpoint left it (`kind` and `flag` name it); on a
/// thread of its own if `background`.
fn open_table<T: leidenfrost::output::table::Columns + Clone + Send + 'static>(
    out: &mut Outputs,
    ck: &super::resume::Checkpointing,
    kind: &str,
    flag: &str,
    path: &std::path::Path,
    background: bool,
) -> Result<CsvStream<T>> {
    let table = if let Some(mark) = ck.mark(kind) {
        CsvStream::resume(path, flag, mark)
    } else if ck.active() {
        CsvStream::create_marked(&out.reserve(path))
    } else {
        CsvStream::create(&out.reserve(path))
    }?;
    if background {
        table.in_background()
    } else {
        Ok(table)
    }
}

/// Outputs a checkpointed run does not follow yet, refused with `--checkpoint` or `--resume`.
fn refuse_with_checkpoints(a: &RunArgs, paths: &RunPaths) -> Result<()> {
    let why = "a run without --checkpoint and --resume (its state is not in a checkpoint)";
    if a.tracks_format == TracksFormat::Trackpy && paths.tracks.is_some() {
        return Err(Error::invalid("--tracks-format", "trackpy", why));
    }
    if let Some(v) = &a.video_tracks {
        return Err(Error::invalid("--video-tracks", v.display(), why));
    }
    if let Some(v) = &a.video {
        return Err(Error::invalid("--video", v.display(), why));
    }
    Ok(())
}

/// The recording at `path`: from the start, or resumed its next segment, with the radii of the
/// checkpoint (after a check that the segments before are there, and the removal of what a
/// killed run left of the ones it was writing).
fn open_recorder(
    out: &mut Outputs,
    path: &std::path::Path,
    sc: &scene::Scene,
    ck: &super::resume::Checkpointing,
) -> Result<Recorder> {
    let Some((d, snap)) = &ck.resumed else {
        let radii = vec![sc.sphere.radius(); sc.sphere_count()];
        return Recorder::staged(out, path, &sc.plate, &radii, TRAIL_SECONDS);
    };
    check_segments(path, d.recording.as_ref())?;
    let m = d.recording.as_ref().expect("checked above");
    for k in 2..=m.segments.len() + 3 {
        leidenfrost::output::files::remove_stale(&segment_path(path, k));
    }
    Recorder::segment(
        out,
        &segment_path(path, m.segments.len() + 1),
        &sc.plate,
        snap.radii(),
        TRAIL_SECONDS,
        &m.id,
        snap.t,
    )
}

/// Segment `k` (from 1) of the recording at `path`: `path` itself, then `run.2.rrd`, `run.3.rrd`.
fn segment_path(path: &std::path::Path, k: usize) -> PathBuf {
    if k <= 1 {
        return path.to_path_buf();
    }
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let ext = path
        .extension()
        .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()));
    path.with_file_name(format!("{stem}.{k}{ext}"))
}

/// A resumed run's recording: the checkpoint's run wrote one, and its segments are there.
fn check_segments(
    path: &std::path::Path,
    mark: Option<&leidenfrost::output::checkpoint::RecordingMark>,
) -> Result<()> {
    let Some(m) = mark else {
        return Err(Error::invalid(
            "--rrd",
            path.display(),
            "no recording when resuming a run that wrote none (its start would be missing)",
        ));
    };
    for k in 1..=m.segments.len() {
        let p = segment_path(path, k);
        if !p.is_file() {
            return Err(Error::invalid(
                "--rrd",
                path.display(),
                &format!(
                    "the recording the checkpoint was written with: its segment {} is missing",
                    p.display()
                ),
            ));
        }
    }
    Ok(())
}

/// The run's outputs as a checkpointed run sees them.
struct Live<'a> {
    sinks: &'a mut Sinks,
    out: &'a mut Outputs,
    recorder: Option<Recorder>,
    /// The recording's segment being written and the recording's path.
    segment: Option<(PathBuf, PathBuf)>,
    /// Segments complete, as paths.
    segments: Vec<String>,
    plate: leidenfrost::world::plate::Plate,
}

impl super::resume::Outputs for Live<'_> {
    fn mark_tables(&mut self) -> Result<Vec<leidenfrost::output::checkpoint::TableMark>> {
        let mut marks = Vec::new();
        let s = &mut *self.sinks;
        if let Some((t, p)) = s.tracks.as_mut() {
            marks.push(t.mark("tracks")?);
            self.out.settle(p)?;
        }
        if let Some((t, p)) = s.impacts.as_mut() {
            marks.push(t.mark("impacts")?);
            self.out.settle(p)?;
        }
        if let Some((t, p)) = s.deaths.as_mut() {
            marks.push(t.mark("deaths")?);
            self.out.settle(p)?;
        }
        Ok(marks)
    }

    fn cut_tables(&mut self, marks: &[leidenfrost::output::checkpoint::TableMark]) {
        let s = &mut *self.sinks;
        for m in marks {
            match m.kind.as_str() {
                "tracks" => s.tracks.as_mut().map(|t| t.0.cut_to(m)),
                "impacts" => s.impacts.as_mut().map(|t| t.0.cut_to(m)),
                "deaths" => s.deaths.as_mut().map(|t| t.0.cut_to(m)),
                _ => None,
            };
        }
    }

    fn figures(&self) -> serde_json::Value {
        serde_json::json!({
            "trails": self.sinks.trails,
            "stops": self.sinks.stops.as_ref().map(|s| &s.0),
        })
    }

    fn cut_recording(
        &mut self,
        t: f64,
        radii: &[f64],
        last: bool,
    ) -> Result<Option<leidenfrost::output::checkpoint::RecordingMark>> {
        let (Some(rec), Some((current, base))) = (self.recorder.take(), self.segment.clone())
        else {
            return Ok(None);
        };
        let id = rec.recording_id();
        if !last {
            let k = self.segments.len() + 2;
            let next = segment_path(&base, k);
            self.recorder = Some(Recorder::segment(
                self.out,
                &next,
                &self.plate,
                radii,
                TRAIL_SECONDS,
                &id,
                t,
            )?);
            self.segment = Some((next, base));
        }
        rec.finish()?;
        self.out.settle(&current)?;
        self.segments.push(current.display().to_string());
        Ok(Some(leidenfrost::output::checkpoint::RecordingMark {
            id,
            segments: self.segments.clone(),
        }))
    }

    fn observers(&mut self) -> Vec<&mut dyn Observer> {
        let mut observers = self.sinks.observers();
        if let Some(rec) = self.recorder.as_mut() {
            observers.insert(0, rec);
        }
        observers
    }
}

/// What watches the run besides the recording: the tables written as it goes, and what the
/// figures keep.
struct Sinks {
    trackpy: Option<FrameSampler<TrackpyWriter>>,
    /// The tables, with their targets.
    tracks: Option<(CsvStream<TrackRow>, PathBuf)>,
    impacts: Option<(CsvStream<ImpactRow>, PathBuf)>,
    trails: Option<Trails>,
    deaths: Option<(CsvStream<DeathRow>, PathBuf)>,
    /// At most one per sphere.
    stops: Option<StopTimes>,
}

impl Sinks {
    fn open(
        paths: &RunPaths,
        format: TracksFormat,
        camera: leidenfrost::output::camera::Camera,
        n: usize,
        out: &mut Outputs,
        ck: &super::resume::Checkpointing,
        background: bool,
    ) -> Result<Sinks> {
        // trackpy's table is written as the run goes, at the camera's frames.
        let trackpy = match (&paths.tracks, format) {
            (Some(path), TracksFormat::Trackpy) => Some(FrameSampler::new(
                camera,
                1,
                0.0,
                TrackpyWriter::create(&out.reserve(path), camera, 1)?,
            )),
            _ => None,
        };
        // Tables are written as the run goes; the figure keeps only the last trail.
        let tracks = match (&paths.tracks, format) {
            (Some(path), TracksFormat::Native) => Some((
                open_table(out, ck, "tracks", "--tracks", path, background)?,
                path.clone(),
            )),
            _ => None,
        };
        let impacts = match &paths.impacts {
            Some(path) => Some((
                open_table(out, ck, "impacts", "--impacts", path, background)?,
                path.clone(),
            )),
            None => None,
        };
        let figures = ck.resumed.as_ref().map(|(d, _)| &d.figures);
        let trails = match (&paths.plot, figures.and_then(|f| f.get("trails"))) {
            (None, _) => None,
            (Some(_), Some(t)) if !t.is_null() => {
                Some(serde_json::from_value(t.clone()).map_err(|e| {
                    Error::Internal(format!("the checkpoint's trails do not decode: {e}"))
                })?)
            }
            (Some(_), _) => Some(Trails::new(n, TRAIL_SECONDS)),
        };
        let deaths = match &paths.deaths {
            Some(path) => Some((
                open_table(out, ck, "deaths", "--deaths", path, background)?,
                path.clone(),
            )),
            None => None,
        };
        let stops = match (&paths.survival, figures.and_then(|f| f.get("stops"))) {
            (None, _) => None,
            (Some(_), Some(t)) if !t.is_null() => {
                Some(StopTimes(serde_json::from_value(t.clone()).map_err(
                    |e| Error::Internal(format!("the checkpoint's stop times do not decode: {e}")),
                )?))
            }
            (Some(_), _) => Some(StopTimes(Vec::new())),
        };
        Ok(Sinks {
            trackpy,
            tracks,
            impacts,
            trails,
            deaths,
            stops,
        })
    }

    fn observers(&mut self) -> Vec<&mut dyn Observer> {
        let mut observers: Vec<&mut dyn Observer> = Vec::new();
        if let Some(tp) = self.trackpy.as_mut() {
            observers.push(tp);
        }
        if let Some((t, _)) = self.tracks.as_mut() {
            observers.push(t);
        }
        if let Some((t, _)) = self.impacts.as_mut() {
            observers.push(t);
        }
        if let Some(t) = self.trails.as_mut() {
            observers.push(t);
        }
        if let Some((t, _)) = self.deaths.as_mut() {
            observers.push(t);
        }
        if let Some(t) = self.stops.as_mut() {
            observers.push(t);
        }
        observers
    }

    /// Ends the tables, every one of them even if one fails.
    fn finish(&mut self) -> Result<()> {
        if let Some(tp) = self.trackpy.as_mut() {
            tp.sink.finish()?;
        }
        for table in [
            self.tracks.as_mut().map(|t| t.0.finish()),
            self.impacts.as_mut().map(|t| t.0.finish()),
            self.deaths.as_mut().map(|t| t.0.finish()),
        ]
        .into_iter()
        .flatten()
        {
            table?;
        }
        Ok(())
    }

    /// The tracks (Fig. 1a) and survival (Fig. 1b) figures.
    fn figures(
        &self,
        paths: &RunPaths,
        sc: &scene::Scene,
        s: &sim::RunSummary,
        out: &mut Outputs,
    ) -> Result<()> {
        if let (Some(path), Some(trails)) = (&paths.plot, &self.trails) {
            let title = format!(
                "tracks of the last {TRAIL_SECONDS} s (t = {:.2} s)",
                s.duration
            );
            let per = trails.ending_at(s.duration);
            out.write(path, |tmp| plot::tracks(tmp, &per, &sc.plate, &title))?;
        }
        if let (Some(path), Some(stops)) = (&paths.survival, &self.stops) {
            let n = sc.sphere_count();
            out.write(path, |tmp| {
                plot::world::survival(tmp, n, &stops.0, s.duration)
            })?;
        }
        Ok(())
    }
}

/// The run's summary: one JSON object with `--json`, else two lines of text.
fn print_summary(
    json: bool,
    sc: &scene::Scene,
    s: &sim::RunSummary,
    film: Option<&recording::video::FilmLogged>,
) -> Result<()> {
    let mut value = serde_json::to_value(s).expect("summary serialises");
    if let Some(f) = film {
        value["video"] = serde_json::to_value(f).expect("film serialises");
    }
    print(json, value, || {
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
    })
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
    #[command(flatten)]
    cache_dir: CacheDirFlag,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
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
    let cache = a.cache_dir.dir()?;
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
            a.yes.yes,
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
        a.json.json,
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
