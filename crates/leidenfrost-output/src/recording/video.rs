//! A filmed video (MP4) in the recording, under the tracks in the top-down view: rerun's
//! `AssetVideo`, logged once (static) at [`FILM`], and one `VideoFrameReference` per frame of
//! the video on the `sim_time` timeline.
//!
//! Placement: the camera's pixel (column i, row j) is centred at (i, j) (trackpy's convention,
//! [`crate::camera`]); the plate point (x, y) [m] is at column cx + x / mpp and row cy - y / mpp
//! about the origin pixel (cx, cy). The top-down view holds (x, -y), so pixel (i, j) lies at
//! ((i - cx) mpp, (j - cy) mpp) there: a scale of mpp and a shift. rerun draws pixel (i, j) over
//! [i, i + 1] x [j, j + 1], its centre at i + 1/2: hence the half pixel in the shift.
//!
//! Timing: the MP4's presentation timestamps (read by rerun's own demuxer) are the video's time
//! s; frame s is shown at sim_time s + offset. The video's bytes travel inside the `.rrd`, so
//! the recording grows by the MP4's size.

//!
//! The placement and the report are plain data, in the lean build too (where
//! [`super::Recorder`] cannot exist); logging needs the `recording` feature.

use serde::Serialize;
#[cfg(feature = "recording")]
use {
    super::{Recorder, TIMELINE},
    crate::rerun::components::VideoTimestamp,
    crate::rerun::{AssetVideo, TimeColumn, Transform3D, VideoFrameReference},
    leidenfrost_model::error::{Error, Result, check_range},
    std::path::Path,
};

/// Entity of the filmed video in the top-down view.
pub const FILM: &str = "top/film";

/// Where a video's pixels lie on the plate and when its frames happen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filming {
    /// Size of a pixel on the plate [m].
    pub metres_per_pixel: f64,
    /// The pixel (column, row) of the plate's centre, trackpy's convention [px].
    pub origin_px: (f64, f64),
    /// Simulated time at which the video's time is zero [s].
    pub offset: f64,
}

/// What [`Recorder::filmed_video`] logged.
#[derive(Debug, Clone, Serialize)]
pub struct FilmLogged {
    /// Frame references logged: one per frame of the video [-].
    pub frames: usize,
    /// Simulated time of the first and of the last frame [s].
    pub sim_time_range: [f64; 2],
    /// Bytes of the MP4 carried in the recording [B].
    pub bytes: usize,
}

impl Filming {
    /// The pixel-to-top-view transform: (translation [m], scale [m per px]).
    pub fn placement(&self) -> ([f64; 2], f64) {
        let m = self.metres_per_pixel;
        let (cx, cy) = self.origin_px;
        ([-(cx + 0.5) * m, -(cy + 0.5) * m], m)
    }
}

#[cfg(feature = "recording")]
impl Recorder {
    /// Logs the MP4 at `path` (flag `flag`, for messages) as [`FILM`], placed and timed by
    /// `filming` (see the module's documentation).
    pub fn filmed_video(
        &mut self,
        flag: &str,
        path: &Path,
        filming: &Filming,
    ) -> Result<FilmLogged> {
        check_range("--metres-per-pixel", filming.metres_per_pixel, 1e-9, 1.0)?;
        check_range("--video-offset", filming.offset, -1e6, 1e6)?;
        let (cx, cy) = filming.origin_px;
        check_range("origin_px", cx, -1e7, 1e7)?;
        check_range("origin_px", cy, -1e7, 1e7)?;
        let video = AssetVideo::from_file_path(path).map_err(|e| Error::input(path, e))?;
        let bytes = std::fs::metadata(path).map_or(0, |m| m.len() as usize);
        let stamps = video.read_frame_timestamps_nanos().map_err(|e| {
            Error::input(
                path,
                std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!(
                        "{flag}: not a readable MP4 video (H.264 or another codec rerun reads): {e}"
                    ),
                ),
            )
        })?;
        if stamps.is_empty() {
            return Err(Error::invalid(
                flag,
                path.display(),
                "an MP4 with at least one video frame",
            ));
        }
        let ([tx, ty], scale) = filming.placement();
        let rec = self.stream();
        self.check(rec.log_static(FILM, &video))?;
        self.check(rec.log_static(
            FILM,
            &Transform3D::from_translation_scale([tx as f32, ty as f32, 0.0], scale as f32),
        ))?;
        // Under the plate's outline, the tracks and the spheres.
        self.check(rec.log_static(
            FILM,
            &VideoFrameReference::update_fields().with_draw_order(-20.0),
        ))?;
        let sim_time = |ns: i64| ns as f64 * 1e-9 + filming.offset;
        let times = TimeColumn::new_duration_secs(TIMELINE, stamps.iter().map(|&ns| sim_time(ns)));
        let columns = self.check(
            VideoFrameReference::update_fields()
                .with_many_timestamp(stamps.iter().map(|&ns| VideoTimestamp::from_nanos(ns)))
                .columns_of_unit_batches(),
        )?;
        self.check(rec.send_columns(FILM, [times], columns))?;
        Ok(FilmLogged {
            frames: stamps.len(),
            sim_time_range: [sim_time(stamps[0]), sim_time(stamps[stamps.len() - 1])],
            bytes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pixel_centre_lands_where_the_camera_puts_its_plate_point() {
        let f = Filming {
            metres_per_pixel: 1e-4,
            origin_px: (499.5, 399.5),
            offset: 0.0,
        };
        let ([tx, ty], s) = f.placement();
        // The plate point (x, y) seen at pixel (i, j), drawn at (i + 1/2, j + 1/2) in image space,
        // must be at (x, -y) in the top-down view.
        let cam = crate::camera::Camera {
            fps: 100.0,
            width: 1000,
            height: 800,
            metres_per_pixel: 1e-4,
        };
        for (x, y) in [(0.0, 0.0), (0.02, -0.013), (-0.049, 0.0399)] {
            let (i, j) = cam.pixel(x, y);
            let (u, v) = (tx + s * (i + 0.5), ty + s * (j + 0.5));
            assert!(
                (u - x).abs() < 1e-12 && (v + y).abs() < 1e-12,
                "{u} {v} for {x} {y}"
            );
        }
    }
}
