//! A build without the `recording` feature: no rerun, so a cold build takes about a third of the
//! time (docs/dev/build-times.md). [`Recorder`] keeps the recording's API so that callers compile
//! the same way, but it cannot be created: [`Recorder::create`] says that this build has no
//! recording, and the CLI refuses `--rrd` (or skips a scene's `output.rrd`) before any work.

use leidenfrost_model::error::{Error, Result};
use leidenfrost_world::plate::Plate;
use leidenfrost_world::sim::Observer;
use std::convert::Infallible;
use std::path::Path;

/// Whether this build can write rerun recordings.
pub const AVAILABLE: bool = false;

/// What the CLI says of a recording asked of a build without one.
pub const ABSENT: &str = "a build with rerun recordings: this one was built without the \
    `recording` feature (rebuild with default features, e.g. `cargo install --path .`)";

#[path = "recording/video.rs"]
pub mod video;

/// A recorder that cannot exist in this build (its one field is uninhabited).
#[derive(Debug)]
pub struct Recorder {
    never: Infallible,
}

impl Recorder {
    /// Always an error: this build has no recording.
    pub fn create(
        path: &Path,
        _plate: &Plate,
        _radii: &[f64],
        _trail_seconds: f64,
    ) -> Result<Recorder> {
        Err(Error::invalid("--rrd", path.display(), ABSENT))
    }

    /// Always an error: this build has no recording.
    pub fn staged(
        _out: &mut crate::files::Outputs,
        path: &Path,
        plate: &Plate,
        radii: &[f64],
        trail_seconds: f64,
    ) -> Result<Recorder> {
        Self::create(path, plate, radii, trail_seconds)
    }

    /// Always an error: this build has no recording.
    pub fn segment(
        _out: &mut crate::files::Outputs,
        path: &Path,
        plate: &Plate,
        radii: &[f64],
        trail_seconds: f64,
        _recording_id: &str,
        _t0: f64,
    ) -> Result<Recorder> {
        Self::create(path, plate, radii, trail_seconds)
    }

    /// Unreachable: no recorder exists.
    pub fn recording_id(&self) -> String {
        match self.never {}
    }

    /// Unreachable: no recorder exists.
    pub fn video_tracks(&mut self, _tracks: &leidenfrost_tracks::Tracks) -> Result<()> {
        match self.never {}
    }

    /// Unreachable: no recorder exists.
    pub fn filmed_video(
        &mut self,
        _flag: &str,
        _path: &Path,
        _filming: &video::Filming,
    ) -> Result<video::FilmLogged> {
        match self.never {}
    }

    /// Unreachable: no recorder exists.
    pub fn mark_interrupted(&mut self, _t: f64) -> Result<()> {
        match self.never {}
    }

    /// Unreachable: no recorder exists.
    pub fn finish(self) -> Result<()> {
        match self.never {}
    }
}

impl Observer for Recorder {}
