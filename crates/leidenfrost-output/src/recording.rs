//! Rerun recordings (`.rrd`) of whole many-sphere runs, on a `sim_time` timeline [s].
//!
//! A recording grows with spheres x frames and its entity paths do not grow with the sphere
//! count: every frame logs the spheres' positions once per view as one batch (instance index =
//! sphere id), and what does not change (colours, radii, labels, the plate) is logged once,
//! statically. Trails are not re-sent: the default blueprint shows the last 0.42 s of the
//! positions logged at `top/tracks` (a visible time range), as in Fig. 1a. Entities, with
//! lengths in metres and z up (the plate surface is z = 0 at its centre):
//!
//! - `world/plate` (static): a thin box under a flat plate, or a grid of a dish's spherical cap;
//!   `world/plate/rim` (static) the rim wall's outline. Reddish on a hot plate, grey on a cold one.
//! - `world/spheres`: every sphere's centre, with its colour and label (static) and its radius
//!   (from t = 0, and again as spheres shrink in an ageing run).
//! - `top/plate` (static), `top/spheres` and `top/tracks`: the same seen from above, for a 2-D
//!   view (its y axis points down, so these hold (x, -y)); `top/tracks` is drawn small and, in
//!   the default blueprint, over the last `trail_seconds`.
//! - `top/video` (optional): filmed tracks, white, on the same time axis and trail.
//! - `plots/height`: the height of the bottom above z = 0 of spheres 0 to 9, one series each.
//! - `plots/impact_energy`: the kinetic energy change of every impact [μJ], at its start, in
//!   its sphere's colour.
//! - `plots/gap/{id}` [μm] and `plots/pressure/{id}` [kPa]: chain detail of the traced spheres.
//!
//! The default blueprint (3-D view, top-down view with trails, plots) travels in the same file.
//! The stream is encoded into a file this module owns and checks ([`CheckedSink`]): the first
//! write error (a full disk) is kept, ends the recording at its next block of frames, and is
//! returned by [`Recorder::finish`], which writes the footer, flushes and checks before the
//! file is renamed into place. [`Recorder::create`] writes to a temporary path beside the target
//! (named as [`crate::files`] names its temporary files) and renames it in `finish`;
//! [`Recorder::staged`] writes to the temporary file of an [`Outputs`] target, renamed with the
//! command's other outputs. Either way a file at the target path is always complete, and a
//! recorder dropped without `finish` removes its file. A [`Recorder`] is a world [`Observer`]:
//! it records the run it observes.

use crate::files::Outputs;
pub use crate::palette::sphere_color;
use crate::rerun;
use leidenfrost_model::error::{Error, Result, check_range};
use leidenfrost_world::plate::Plate;
use leidenfrost_world::sim::{ChainSample, ImpactRow, Observer};
use rerun::external::re_log_encoding::{CrateVersion, Encoder, EncodingOptions};
use rerun::log::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};
use rerun::{
    Boxes3D, Color, FillMode, LineStrips2D, LineStrips3D, Points2D, Points3D, Radius,
    RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines, SeriesPoints, TimeColumn,
    ViewCoordinates,
};
use std::collections::BTreeSet;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

mod blueprint;
mod geometry;
pub mod inspect;
pub mod video;

/// Name of the recording's timeline [s].
pub const TIMELINE: &str = "sim_time";

/// Whether this build can write rerun recordings (the `recording` feature).
pub const AVAILABLE: bool = true;

/// What the CLI says of a recording asked of a build without one (never, in this build).
pub const ABSENT: &str = "";

/// Width of plate lines on screen [UI points].
const LINE_RADIUS: f32 = 1.0;
/// Radius of a trail's dots on screen [UI points].
const TRAIL_RADIUS: f32 = 1.5;
/// Spheres whose height is plotted (ids 0 to this less one).
pub const HEIGHT_PLOTTED: usize = 10;
/// Most frames sent as one chunk per entity. A file sink keeps every chunk's metadata (~0.6 kB)
/// in memory until it writes the footer, so chunks of many frames keep a long run's memory
/// flat (rerun's batcher, left to itself, cuts a chunk every 200 ms of wall time).
const FRAME_BLOCK: usize = 256;
/// Most sphere positions buffered before the frames go out (bounds the buffer for big crowds).
const FRAME_BLOCK_POINTS: usize = 200_000;
/// Impacts buffered before they are sent as one chunk.
const IMPACT_BATCH: usize = 4096;

/// The encoder of a recording's file and the first error writing it, shared by the stream's
/// sink and the [`Recorder`].
#[derive(Default)]
struct Encoded {
    /// `None` once closed.
    encoder: Option<Encoder<BufWriter<std::fs::File>>>,
    /// The first write or encoding error; nothing more is written after it.
    error: Option<String>,
}

fn lock(shared: &Mutex<Encoded>) -> MutexGuard<'_, Encoded> {
    shared.lock().unwrap_or_else(|p| p.into_inner())
}

/// A file sink whose write errors are kept and reported (rerun's own file sink logs them and
/// goes on): every message is encoded into the file as rerun's file sink encodes it (the same
/// header, compression and footer), on the stream's forwarding thread.
struct CheckedSink(Arc<Mutex<Encoded>>);

impl LogSink for CheckedSink {
    fn send(&self, msg: LogMsg) {
        let mut g = lock(&self.0);
        if g.error.is_some() {
            return;
        }
        if let Some(Err(e)) = g.encoder.as_mut().map(|enc| enc.append(&msg)) {
            g.error = Some(e.to_string());
        }
    }

    fn flush_blocking(
        &self,
        _timeout: std::time::Duration,
    ) -> std::result::Result<(), SinkFlushError> {
        let mut g = lock(&self.0);
        if let Some(Err(e)) = g.encoder.as_mut().map(|enc| enc.flush_blocking()) {
            g.error.get_or_insert(e.to_string());
        }
        match &g.error {
            Some(e) => Err(SinkFlushError::failed(e.clone())),
            None => Ok(()),
        }
    }
}

/// Records a run to an `.rrd` file; see the module docs for what goes where.
pub struct Recorder {
    /// The open stream; `None` once finished.
    stream: Option<RecordingStream>,
    /// The encoder behind the stream and its first error.
    encoded: Arc<Mutex<Encoded>>,
    /// The file being written.
    temporary: PathBuf,
    /// Where the file is renamed once complete (`None`: an [`Outputs`] renames it).
    path: Option<PathBuf>,
    /// Sphere radii [m].
    radii: Vec<f64>,
    /// How long a trail reaches back [s].
    trail_seconds: f64,
    /// Frames not yet sent: their times [s], positions (frame-major, sphere id inside), top-down
    /// positions and heights of the plotted spheres.
    frame_times: Vec<f64>,
    positions: Vec<[f32; 3]>,
    top: Vec<[f32; 2]>,
    heights: Vec<f64>,
    /// Impacts not yet sent: (t [s], energy change [μJ], colour).
    impacts: Vec<(f64, f64, Color)>,
    /// Traced spheres whose plot styles are logged.
    traced: BTreeSet<usize>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("temporary", &self.temporary)
            .field("spheres", &self.radii.len())
            .field("trail_seconds", &self.trail_seconds)
            .finish_non_exhaustive()
    }
}

fn color(id: usize) -> Color {
    let [r, g, b] = sphere_color(id);
    Color::from_rgb(r, g, b)
}

/// A rerun error as this crate's I/O error on `path`.
fn rerun_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::io(path, std::io::Error::other(e.to_string()))
}

impl Recorder {
    /// Creates `path` (an `.rrd` file; written beside it first, see the module docs), logs the
    /// plate statically and gives each sphere (radii [m]) its colour. Trails reach back
    /// `trail_seconds` [s] (0.42 in the paper's Fig. 1a).
    pub fn create(
        path: &Path,
        plate: &Plate,
        radii: &[f64],
        trail_seconds: f64,
    ) -> Result<Recorder> {
        if path.file_name().is_none() {
            return Err(Error::invalid(
                "recording path",
                path.display(),
                "a file path",
            ));
        }
        Self::open(
            Target::Beside(path.to_path_buf()),
            plate,
            radii,
            trail_seconds,
            None,
        )
    }

    /// As [`Recorder::create`], for the output `path` of `out` (checked there): written into
    /// its temporary file, which `out` renames with the command's other outputs (after
    /// [`Recorder::finish`] has closed and checked it) or removes.
    pub fn staged(
        out: &mut Outputs,
        path: &Path,
        plate: &Plate,
        radii: &[f64],
        trail_seconds: f64,
    ) -> Result<Recorder> {
        Self::open(Target::Staged(out, path), plate, radii, trail_seconds, None)
    }

    /// As [`Recorder::staged`], a further segment of the recording `recording_id` (a resumed
    /// run's, from `t0` [s] on, with the spheres' radii then): `rerun` opens the segments of one
    /// id as one recording.
    pub fn segment(
        out: &mut Outputs,
        path: &Path,
        plate: &Plate,
        radii: &[f64],
        trail_seconds: f64,
        recording_id: &str,
        t0: f64,
    ) -> Result<Recorder> {
        Self::open(
            Target::Staged(out, path),
            plate,
            radii,
            trail_seconds,
            Some((recording_id, t0)),
        )
    }

    /// The recording's id (shared by its segments).
    pub fn recording_id(&self) -> String {
        self.stream()
            .store_info()
            .map(|i| i.recording_id().to_string())
            .unwrap_or_default()
    }

    fn open(
        target: Target<'_>,
        plate: &Plate,
        radii: &[f64],
        trail_seconds: f64,
        segment: Option<(&str, f64)>,
    ) -> Result<Recorder> {
        check_range("plate radius", plate.radius, 1e-6, 1e3)?;
        check_range("rim height", plate.rim_height, 0.0, 1e3)?;
        if let Some(rc) = plate.curvature_radius()
            && !(rc.is_finite() && rc > plate.radius)
        {
            return Err(Error::invalid(
                "dish radius of curvature",
                rc,
                &format!("finite and above the plate radius {} m", plate.radius),
            ));
        }
        for r in radii {
            check_range("sphere radius", *r, 1e-9, 1e3)?;
        }
        check_range("trail seconds", trail_seconds, 0.0, 1e6)?;
        let (temporary, path) = match target {
            Target::Beside(path) => (crate::files::temporary_path(&path), Some(path)),
            Target::Staged(out, path) => (out.reserve(path), None),
        };
        let file = std::fs::File::create(&temporary).map_err(|e| Error::io(&temporary, e))?;
        let encoded = Arc::new(Mutex::new(Encoded::default()));
        // From here on, dropping the recorder removes the file.
        let mut recorder = Recorder {
            stream: None,
            encoded: encoded.clone(),
            temporary,
            path,
            radii: radii.to_vec(),
            trail_seconds,
            frame_times: Vec::new(),
            positions: Vec::new(),
            top: Vec::new(),
            heights: Vec::new(),
            impacts: Vec::new(),
            traced: BTreeSet::new(),
        };
        // What rerun's file sink writes: the local version's header, compressed messages.
        let encoder = Encoder::new_eager(
            CrateVersion::LOCAL,
            EncodingOptions::PROTOBUF_COMPRESSED,
            BufWriter::with_capacity(1 << 20, file),
        )
        .map_err(|e| rerun_error(&recorder.temporary, e))?;
        lock(&encoded).encoder = Some(encoder);
        let sinks: Vec<Box<dyn LogSink>> = vec![Box::new(CheckedSink(encoded))];
        let mut builder = RecordingStreamBuilder::new("leidenfrost").enabled(true);
        if let Some((id, _)) = segment {
            builder = builder.recording_id(id.to_string());
        }
        recorder.stream = Some(
            builder
                .set_sinks(sinks)
                .map_err(|e| rerun_error(&recorder.temporary, e))?,
        );
        recorder.log_statics(plate)?;
        let radii = recorder.radii.clone();
        recorder.log_radii(segment.map_or(0.0, |s| s.1), &radii)?;
        let sent = blueprint::send(recorder.stream(), trail_seconds);
        recorder.check(sent)?;
        Ok(recorder)
    }

    /// The open stream.
    fn stream(&self) -> &RecordingStream {
        self.stream
            .as_ref()
            .expect("the stream is open until finish")
    }

    /// Maps a rerun result to this crate's.
    fn check<T>(&self, r: std::result::Result<T, impl std::fmt::Display>) -> Result<T> {
        r.map_err(|e| rerun_error(&self.temporary, e))
    }

    /// at the centre), one per radius given to [`Recorder::create`], as one batch per view.
    pub fn frame(&mut self, t: f64, centres: &[[f64; 3]]) -> Result<()> {
        if centres.len() != self.radii.len() {
            return Err(Error::invalid(
                "number of sphere centres",
                centres.len(),
                &format!("{} (one per sphere)", self.radii.len()),
            ));
        }
        if !t.is_finite() {
            return Err(Error::invalid("frame time", t, "finite"));
        }
        self.frame_times.push(t);
        self.positions
            .extend(centres.iter().map(|c| c.map(|v| v as f32)));
        self.top
            .extend(centres.iter().map(|c| [c[0] as f32, -(c[1] as f32)]));
        self.heights.extend(
            centres
                .iter()
                .zip(&self.radii)
                .take(HEIGHT_PLOTTED)
                .map(|(c, r)| c[2] - r),
        );
        if self.frame_times.len() >= FRAME_BLOCK || self.positions.len() >= FRAME_BLOCK_POINTS {
            self.send_frames()?;
        }
        Ok(())
    }

    /// The first error writing the file, if there was one (a full disk): the recording ends
    /// there.
    fn written(&self) -> Result<()> {
        match &lock(&self.encoded).error {
            Some(e) => Err(rerun_error(&self.temporary, e)),
            None => Ok(()),
        }
    }

    /// Sends the buffered frames, one chunk per entity.
    fn send_frames(&mut self) -> Result<()> {
        self.written()?;
        if self.frame_times.is_empty() {
            return Ok(());
        }
        let frames = self.frame_times.len();
        let n = self.radii.len();
        let plotted = n.min(HEIGHT_PLOTTED);
        let rec = self.stream();
        let times = TimeColumn::new_duration_secs(TIMELINE, self.frame_times.iter().copied());
        let rows = |k: usize| std::iter::repeat_n(k, frames);
        let world = self.check(
            Points3D::update_fields()
                .with_positions(self.positions.iter().copied())
                .columns(rows(n)),
        )?;
        let top = self.check(
            Points2D::update_fields()
                .with_positions(self.top.iter().copied())
                .columns(rows(n)),
        )?;
        let tracks = self.check(
            Points2D::update_fields()
                .with_positions(self.top.iter().copied())
                .columns(rows(n)),
        )?;
        let heights =
            self.check(Scalars::new(self.heights.iter().copied()).columns(rows(plotted)))?;
        let sent = rec
            .send_columns("world/spheres", [times.clone()], world)
            .and_then(|()| rec.send_columns("top/spheres", [times.clone()], top))
            .and_then(|()| rec.send_columns("top/tracks", [times.clone()], tracks))
            .and_then(|()| rec.send_columns("plots/height", [times], heights));
        self.check(sent)?;
        self.frame_times.clear();
        self.positions.clear();
        self.top.clear();
        self.heights.clear();
        Ok(())
    }

    /// Every sphere's radius [m] from time `t` [s] on (spheres that shrink; the radii given to
    /// [`Recorder::create`] hold from t = 0).
    pub fn sphere_radii(&mut self, t: f64, radii: &[f64]) -> Result<()> {
        if radii.len() != self.radii.len() {
            return Err(Error::invalid(
                "number of sphere radii",
                radii.len(),
                &format!("{} (one per sphere)", self.radii.len()),
            ));
        }
        if !t.is_finite() {
            return Err(Error::invalid("radii time", t, "finite"));
        }
        for r in radii {
            check_range("sphere radius", *r, 1e-9, 1e3)?;
        }
        // The buffered frames' heights were taken with the old radii: send them first.
        self.send_frames()?;
        self.radii.copy_from_slice(radii);
        self.log_radii(t, radii)
    }

    /// Radii are temporal (never static), so that they can change as spheres shrink.
    fn log_radii(&self, t: f64, radii: &[f64]) -> Result<()> {
        let rec = self.stream();
        rec.set_duration_secs(TIMELINE, t);
        let radii: Vec<f32> = radii.iter().map(|r| *r as f32).collect();
        let logged = rec
            .log(
                "world/spheres",
                &Points3D::update_fields().with_radii(radii.iter().copied()),
            )
            .and_then(|()| {
                rec.log(
                    "top/spheres",
                    &Points2D::update_fields().with_radii(radii.iter().copied()),
                )
            });
        self.check(logged)
    }

    /// Filmed tracks (positions in metres on the plate, frames at their frame interval), shown
    /// as `top/video` in the top-down view, in white, on the same `sim_time` axis: frame k at
    /// k times the interval.
    pub fn video_tracks(&mut self, tracks: &leidenfrost_tracks::Tracks) -> Result<()> {
        let frames = tracks.by_frame();
        let rec = self.stream();
        let radius = self.radii.first().copied().unwrap_or(0.005) as f32;
        self.check(
            rec.log_static(
                "top/video",
                &Points2D::update_fields()
                    .with_colors([Color::from_rgb(245, 245, 245)])
                    .with_radii([radius]),
            ),
        )?;
        // Blocks of frames per chunk: one chunk per frame would cost ~1 kB each.
        for block in frames.chunks(120) {
            let times = TimeColumn::new_duration_secs(
                TIMELINE,
                block.iter().map(|f| f.frame as f64 * tracks.frame_interval),
            );
            let positions: Vec<[f32; 2]> = block
                .iter()
                .flat_map(|f| f.points.iter().map(|&(x, y)| [x as f32, -(y as f32)]))
                .collect();
            let lengths: Vec<usize> = block.iter().map(|f| f.points.len()).collect();
            let columns = self.check(
                Points2D::update_fields()
                    .with_positions(positions)
                    .columns(lengths),
            )?;
            self.check(rec.send_columns("top/video", [times], columns))?;
        }
        Ok(())
    }

    /// One impact of sphere `id` starting at `t` [s] with its kinetic energy change [J]
    /// (positive when injected), as a point of `plots/impact_energy` [μJ] in the sphere's
    /// colour (sent in batches).
    pub fn impact(&mut self, t: f64, id: usize, energy_change: f64) -> Result<()> {
        self.check_id(id)?;
        if !t.is_finite() {
            return Err(Error::invalid("impact time", t, "finite"));
        }
        self.impacts.push((t, energy_change * 1e6, color(id)));
        if self.impacts.len() >= IMPACT_BATCH {
            self.send_impacts()?;
        }
        Ok(())
    }

    /// Sends the buffered impacts as one chunk.
    fn send_impacts(&mut self) -> Result<()> {
        self.written()?;
        if self.impacts.is_empty() {
            return Ok(());
        }
        let impacts = std::mem::take(&mut self.impacts);
        let rec = self.stream();
        let times = TimeColumn::new_duration_secs(TIMELINE, impacts.iter().map(|i| i.0));
        let values =
            self.check(Scalars::new(impacts.iter().map(|i| i.1)).columns_of_unit_batches())?;
        let colours = self.check(
            SeriesPoints::update_fields()
                .with_colors(impacts.iter().map(|i| i.2))
                .columns_of_unit_batches(),
        )?;
        let sent = rec.send_columns("plots/impact_energy", [times], values.chain(colours));
        self.check(sent)
    }

    /// Chain detail of sphere `id`: (t [s], gap [m], pressure [Pa]) samples, as
    /// `plots/gap/{id}` [μm] and `plots/pressure/{id}` [kPa]. Samples with a non-finite time
    /// are left out.
    pub fn chain_trace(&mut self, id: usize, samples: &[(f64, f64, f64)]) -> Result<()> {
        self.check_id(id)?;
        let samples: Vec<&(f64, f64, f64)> = samples.iter().filter(|s| s.0.is_finite()).collect();
        if samples.is_empty() {
            return Ok(());
        }
        if self.traced.insert(id) {
            let name = format!("sphere {id}");
            let lines = |unit: &str| {
                SeriesLines::new()
                    .with_colors([color(id)])
                    .with_names([format!("{name} [{unit}]")])
            };
            let rec = self.stream();
            let styled = rec
                .log_static(format!("plots/gap/{id}"), &lines("μm"))
                .and_then(|()| rec.log_static(format!("plots/pressure/{id}"), &lines("kPa")));
            self.check(styled)?;
        }
        let rec = self.stream();
        let times = || TimeColumn::new_duration_secs(TIMELINE, samples.iter().map(|s| s.0));
        for (entity, values) in [
            (
                format!("plots/gap/{id}"),
                samples.iter().map(|s| s.1 * 1e6).collect::<Vec<f64>>(),
            ),
            (
                format!("plots/pressure/{id}"),
                samples.iter().map(|s| s.2 * 1e-3).collect(),
            ),
        ] {
            let columns = self.check(Scalars::new(values).columns_of_unit_batches())?;
            self.check(rec.send_columns(entity, [times()], columns))?;
        }
        Ok(())
    }

    fn check_id(&self, id: usize) -> Result<()> {
        if id < self.radii.len() {
            Ok(())
        } else {
            Err(Error::invalid(
                "sphere id",
                id,
                &format!("0 to {}", self.radii.len().saturating_sub(1)),
            ))
        }
    }

    /// Marks the recording as partial: a text entry at `run/status`, at simulated time `t` [s],
    /// saying the run was interrupted there (the file itself stays complete and valid).
    pub fn mark_interrupted(&mut self, t: f64) -> Result<()> {
        self.send_frames()?;
        self.send_impacts()?;
        let rec = self.stream();
        rec.set_duration_secs(TIMELINE, t);
        rec.log(
            "run/status",
            &rerun::TextLog::new(format!("interrupted at t = {t:.6} s: the run is partial"))
                .with_level(rerun::TextLogLevel::WARN),
        )
        .map_err(|e| rerun_error(&self.temporary, e))
    }

    /// Flushes and closes the recording: every message written, the footer too, the file
    /// flushed, each write checked; then moves it to its path ([`Recorder::create`]) or leaves
    /// it to its [`Outputs`] ([`Recorder::staged`]). The file is complete afterwards; on an
    /// error it is removed.
    pub fn finish(mut self) -> Result<()> {
        self.send_frames()?;
        self.send_impacts()?;
        let stream = self.stream.take().expect("the stream is open until finish");
        let flushed = stream.flush_blocking();
        // Dropping the last handle sends what is left to the sink and joins its threads.
        drop(stream);
        flushed.map_err(|e| rerun_error(&self.temporary, e))?;
        let closed = {
            let mut g = lock(&self.encoded);
            match (g.error.take(), g.encoder.take()) {
                (Some(e), _) => Err(e),
                (None, None) => Err("the recording was closed twice".to_string()),
                (None, Some(mut enc)) => enc
                    .finish()
                    .and_then(|()| enc.into_inner())
                    .map_err(|e| e.to_string())
                    .and_then(|w| w.into_inner().map_err(|e| e.error().to_string()))
                    .and_then(|mut f| f.flush().map_err(|e| e.to_string())),
            }
        };
        // Drop removes the file.
        closed.map_err(|e| rerun_error(&self.temporary, e))?;
        match self.path.take() {
            Some(path) => std::fs::rename(&self.temporary, &path).map_err(|e| Error::io(&path, e)),
            None => {
                // Renamed by its `Outputs` at the commit: not removed now.
                self.temporary = PathBuf::new();
                Ok(())
            }
        }
    }
}

/// Where a recorder's file goes.
enum Target<'a> {
    /// A temporary file beside this path, renamed to it by [`Recorder::finish`].
    Beside(PathBuf),
    /// The temporary file of this output of an [`Outputs`].
    Staged(&'a mut Outputs, &'a Path),
}

/// The recorder as a world observer: frames at every track sample, impacts, chain traces.
impl Observer for Recorder {
    fn positions(&mut self, t: f64, centres: &[[f64; 3]]) -> Result<()> {
        self.frame(t, centres)
    }

    fn impact(&mut self, row: &ImpactRow) -> Result<()> {
        Recorder::impact(self, row.t, row.id, row.energy_change)
    }

    fn chain_trace(&mut self, id: usize, samples: &[ChainSample]) -> Result<()> {
        Recorder::chain_trace(self, id, samples)
    }

    fn radii(&mut self, t: f64, radii: &[f64]) -> Result<()> {
        self.sphere_radii(t, radii)
    }
}

impl Drop for Recorder {
    /// Without [`Recorder::finish`] (an error or a panic), closes the stream and removes the
    /// file, so no partial recording is left behind.
    fn drop(&mut self) {
        drop(self.stream.take());
        // Closed without its footer: the file goes.
        drop(lock(&self.encoded).encoder.take().map(Encoder::into_inner));
        if !self.temporary.as_os_str().is_empty() && self.temporary.exists() {
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::geometry::dish_grid;
    use super::*;

    #[test]
    fn colors_are_distinct() {
        let colors: Vec<[u8; 3]> = (0..40).map(sphere_color).collect();
        for (i, a) in colors.iter().enumerate() {
            for b in &colors[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }

    #[test]
    fn dish_grid_lies_on_the_cap_within_the_radius() {
        let (rc, radius) = (0.8f64, 0.1);
        let plate = Plate {
            shape: leidenfrost_world::plate::PlateShape::Dish,
            radius_of_curvature: rc,
            radius,
            ..Plate::default()
        };
        for strip in dish_grid(&plate) {
            for p in strip {
                let rho2 = (p[0] as f64).powi(2) + (p[1] as f64).powi(2);
                assert!(rho2.sqrt() <= radius * (1.0 + 1e-6));
                // On the cap, written independently: z = R_c - sqrt(R_c^2 - rho^2).
                assert!((p[2] as f64 - (rc - (rc * rc - rho2).sqrt())).abs() < 1e-6);
            }
        }
    }
}
