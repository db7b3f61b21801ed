//! What several subcommands share: the argument groups declared once (`--json`, `--yes`,
//! `--cache-dir`, the camera) and the helpers behind them. Every subcommand's module may use
//! this one; none of them uses another subcommand's module.

use clap::Args;
use leidenfrost::error::Result;
use leidenfrost::output::camera::{Camera, DEFAULT_FPS, DEFAULT_SIZE};
use leidenfrost::tracks::Arena;
use leidenfrost::world::plate::Plate;
use leidenfrost::world::scene::Scene;
use std::path::PathBuf;

/// `--json`: the output as one JSON object.
#[derive(Args, Clone, Copy, Debug)]
pub struct JsonFlag {
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `--yes`: the confirmation of long work ([`super::confirm`]).
#[derive(Args, Clone, Copy, Debug)]
pub struct YesFlag {
    /// Run even if the work is estimated above an hour of wall time (otherwise refused).
    #[arg(long)]
    pub yes: bool,
}

/// `--cache-dir`: where the response maps are cached.
#[derive(Args, Clone, Debug)]
pub struct CacheDirFlag {
    /// Directory of the response maps' cache (default: $LEIDENFROST_CACHE, else
    /// $XDG_CACHE_HOME/leidenfrost, else ~/.cache/leidenfrost).
    #[arg(long)]
    pub cache_dir: Option<PathBuf>,
}

impl CacheDirFlag {
    /// The cache directory, checked ([`cache_dir`]).
    pub fn dir(&self) -> Result<PathBuf> {
        cache_dir(self.cache_dir.as_deref())
    }
}

/// The response maps' cache directory, `--cache-dir` (`given`) or
/// [`leidenfrost::output::files::default_cache_dir`],
/// checked before the work: a directory, or one that can be created.
pub fn cache_dir(given: Option<&std::path::Path>) -> Result<PathBuf> {
    let dir = given.map_or_else(
        leidenfrost::output::files::default_cache_dir,
        std::path::Path::to_path_buf,
    );
    let what = if given.is_some() {
        "--cache-dir"
    } else {
        "the cache directory ($LEIDENFROST_CACHE, $XDG_CACHE_HOME/leidenfrost or ~/.cache/leidenfrost; or give --cache-dir)"
    };
    leidenfrost::output::files::check_directory(what, &dir)?;
    Ok(dir)
}

/// The camera's flags, shared by `render`, `run --tracks-format trackpy` and the readers of
/// trackpy files.
#[derive(Args, Clone, Debug)]
pub struct CameraArgs {
    /// Frames per second of the camera (trackpy files: of the video).
    #[arg(long, default_value_t = DEFAULT_FPS)]
    pub fps: f64,
    /// Image width [px] (even).
    #[arg(long, default_value_t = DEFAULT_SIZE)]
    pub width: u32,
    /// Image height [px] (even).
    #[arg(long, default_value_t = DEFAULT_SIZE)]
    pub height: u32,
    /// Size of a pixel on the plate [m]; default: the plate fills the image with a 5 % margin.
    #[arg(long)]
    pub metres_per_pixel: Option<f64>,
}

impl CameraArgs {
    /// The camera over `plate`, validated.
    pub fn camera(&self, plate: &Plate) -> Result<Camera> {
        let mut cam = Camera::fitting(plate, self.fps, self.width, self.height);
        if let Some(m) = self.metres_per_pixel {
            cam.metres_per_pixel = m;
        }
        cam.validate("--")?;
        Ok(cam)
    }
}

/// Where the centres move for the statistics: the plate less a sphere radius.
pub fn arena_of(scene: &Scene) -> Arena {
    scene.arena()
}
