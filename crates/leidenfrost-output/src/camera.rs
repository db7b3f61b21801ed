//! A camera above the plate: what a top-down video of a run would see, frame by frame.
//!
//! Pixels follow trackpy's convention: pixel (column i, row j) is centred at (i, j), columns run
//! right and rows down. The plate's centre is at the image's centre ((W - 1)/2, (H - 1)/2); a
//! point (x, y) [m] of the plate is at column (W - 1)/2 + x / mpp and row (H - 1)/2 - y / mpp
//! (y up on the plate, down in the image).
//!
//! [`FrameSampler`] is a world [`Observer`] that samples the spheres at the camera's frame times
//! (interpolated inside world steps), optionally at several instants across each frame's exposure
//! (motion blur), and hands them to a [`FrameSink`]: a trackpy-format table ([`TrackpyWriter`]) or
//! a renderer ([`crate::video::Renderer`]).

use leidenfrost_model::error::{Error, Result, check_count, check_range};
use leidenfrost_world::plate::Plate;
use leidenfrost_world::sim::{FrameClock, Observer, Step};
use std::path::Path;

/// A top-down camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Frames per second [1/s].
    pub fps: f64,
    /// Image width [px] (even).
    pub width: u32,
    /// Image height [px] (even).
    pub height: u32,
    /// Size of a pixel on the plate [m].
    pub metres_per_pixel: f64,
}

/// Default image side [px].
pub const DEFAULT_SIZE: u32 = 1024;

/// Default frame rate [1/s] (the paper's Supplementary Video 1 was filmed at video rates; 125 fps
/// is a common high-speed setting).
pub const DEFAULT_FPS: f64 = 125.0;

impl Camera {
    /// A camera of `width` x `height` pixels at `fps` whose view holds the whole plate with a 5 %
    /// margin.
    pub fn fitting(plate: &Plate, fps: f64, width: u32, height: u32) -> Camera {
        let span = 2.0 * plate.radius * 1.05;
        Camera {
            fps,
            width,
            height,
            metres_per_pixel: span / width.min(height).max(1) as f64,
        }
    }

    /// Refuses a frame rate outside (0, 1e5] 1/s, a size outside [16, 8192] px or odd, or a pixel
    /// size outside (0, 1] m; `flag` prefixes the names (`--` for the command line).
    pub fn validate(&self, flag: &str) -> Result<()> {
        check_range(&format!("{flag}fps"), self.fps, 1e-3, 1e5)?;
        for (name, v) in [("width", self.width), ("height", self.height)] {
            check_count(&format!("{flag}{name}"), v as u64, 16, 8192)?;
            if v % 2 != 0 {
                return Err(Error::invalid(
                    &format!("{flag}{name}"),
                    v,
                    "an even number of pixels (video chroma is subsampled by 2)",
                ));
            }
        }
        check_range(
            &format!("{flag}metres-per-pixel"),
            self.metres_per_pixel,
            1e-9,
            1.0,
        )
    }

    /// The pixel (column, row) of the plate's centre.
    pub fn origin_px(&self) -> (f64, f64) {
        (
            0.5 * (self.width as f64 - 1.0),
            0.5 * (self.height as f64 - 1.0),
        )
    }

    /// The pixel (column, row) of the plate point (x, y) [m].
    pub fn pixel(&self, x: f64, y: f64) -> (f64, f64) {
        let (ox, oy) = self.origin_px();
        (
            ox + x / self.metres_per_pixel,
            oy - y / self.metres_per_pixel,
        )
    }

    /// Whether the pixel position lies inside the image.
    pub fn sees(&self, col: f64, row: f64) -> bool {
        col >= -0.5
            && row >= -0.5
            && col <= self.width as f64 - 0.5
            && row <= self.height as f64 - 0.5
    }
}

/// Receives the spheres at the camera's sampling instants.
pub trait FrameSink {
    /// Instant `sub` (of `subframes`) of frame `frame`, at time `t` [s]: every sphere in play
    /// with its centre [m].
    fn sample(&mut self, frame: u64, sub: u32, t: f64, spheres: &[(usize, [f64; 3])])
    -> Result<()>;

    /// The run is over.
    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}

/// Samples a run for a camera at the instants of a [`FrameClock`] and hands them to a sink.
pub struct FrameSampler<S> {
    clock: FrameClock,
    buffer: Vec<(usize, [f64; 3])>,
    /// What receives the samples.
    pub sink: S,
}

impl<S: FrameSink> FrameSampler<S> {
    /// A sampler for `camera` with `subframes` instants over `exposure` (a share of the frame
    /// interval, in [0, 1]) per frame.
    pub fn new(camera: Camera, subframes: u32, exposure: f64, sink: S) -> Self {
        FrameSampler {
            clock: FrameClock::new(camera.fps, subframes, exposure),
            buffer: Vec::new(),
            sink,
        }
    }

    /// Frames completed so far.
    pub fn frames(&self) -> u64 {
        self.clock.frames()
    }
}

impl<S: FrameSink> Observer for FrameSampler<S> {
    fn step(&mut self, step: &Step<'_>) -> Result<()> {
        let (buffer, sink) = (&mut self.buffer, &mut self.sink);
        self.clock.take(step.t1, |frame, sub, t| {
            buffer.clear();
            buffer.extend(step.centres_at(t));
            sink.sample(frame, sub, t, buffer)
        })
    }
}

/// Writes trackpy's table, `frame,particle,x,y` with x, y in the camera's pixels, for the
/// spheres inside the image, one row per sphere and frame (the frame's middle instant).
pub struct TrackpyWriter {
    camera: Camera,
    subframes: u32,
    out: csv::Writer<std::io::BufWriter<std::fs::File>>,
    path: std::path::PathBuf,
    /// Rows written [-].
    pub rows: u64,
}

impl TrackpyWriter {
    /// Creates `path` with its header; samples with `subframes` instants per frame keep the
    /// middle one (`subframes` odd).
    pub fn create(path: &Path, camera: Camera, subframes: u32) -> Result<TrackpyWriter> {
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let mut out = csv::Writer::from_writer(std::io::BufWriter::new(file));
        out.write_record(["frame", "particle", "x", "y"])
            .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
        Ok(TrackpyWriter {
            camera,
            subframes: subframes.max(1),
            out,
            path: path.to_path_buf(),
            rows: 0,
        })
    }
}

impl FrameSink for TrackpyWriter {
    fn sample(
        &mut self,
        frame: u64,
        sub: u32,
        _t: f64,
        spheres: &[(usize, [f64; 3])],
    ) -> Result<()> {
        if sub != self.subframes / 2 {
            return Ok(());
        }
        let err = |e: csv::Error| Error::io(&self.path, std::io::Error::other(e.to_string()));
        for &(id, c) in spheres {
            let (col, row) = self.camera.pixel(c[0], c[1]);
            if !self.camera.sees(col, row) {
                continue;
            }
            self.out
                .write_record([
                    frame.to_string(),
                    id.to_string(),
                    col.to_string(),
                    row.to_string(),
                ])
                .map_err(err)?;
            self.rows += 1;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        // Flushes the file too.
        self.out.flush().map_err(|e| Error::io(&self.path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plate_centre_is_the_image_centre_and_y_points_down() {
        let cam = Camera {
            fps: 100.0,
            width: 100,
            height: 80,
            metres_per_pixel: 1e-3,
        };
        assert_eq!(cam.pixel(0.0, 0.0), (49.5, 39.5));
        let (c, r) = cam.pixel(0.01, 0.005);
        assert!((c - 59.5).abs() < 1e-12 && (r - 34.5).abs() < 1e-12);
        assert!(cam.sees(0.0, 0.0) && !cam.sees(-1.0, 0.0) && !cam.sees(0.0, 80.0));
        let fit = Camera::fitting(&Plate::default(), 125.0, 1024, 1024);
        assert!((fit.metres_per_pixel * 1024.0 - 2.0 * 0.15 * 1.05).abs() < 1e-12);
        assert!(fit.validate("--").is_ok());
        let odd = Camera { width: 101, ..cam };
        assert!(
            odd.validate("--")
                .unwrap_err()
                .to_string()
                .contains("--width")
        );
    }
}
