//! Top-down videos of a run, as a camera would film it: each sphere a bright disc on a dark
//! plate (the paper's Fig. 1a), with optional localisation noise, pixel noise and motion blur.
//!
//! Frames go to an MP4 file (H.264, with the `h264` feature, on by default: Cisco's OpenH264
//! compiled from its bundled source, BSD-2-Clause, muxed by `shiguredo_mp4`) or to a directory of
//! PNG images with a `video.json` beside them. H.264 is covered by patents whose royalties
//! Cisco pays only for its own prebuilt library; a build that compiles the source, as this one
//! does, is fine for research use, but whoever distributes such binaries should know it. Build
//! with `--no-default-features` for PNG sequences only.

use crate::camera::{Camera, FrameSink, TrackpyWriter};
use leidenfrost_model::error::{Error, Result};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Grey level of the plate [0-255].
pub const BACKGROUND: f32 = 16.0;
/// Grey level of a sphere [0-255].
pub const FOREGROUND: f32 = 235.0;

/// How the spheres look in the images.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// Sphere radius [m].
    pub radius: f64,
    /// Standard deviation of each drawn disc's offset from the true position, per frame and
    /// sphere (localisation noise) [px].
    pub jitter_px: f64,
    /// Standard deviation of the Gaussian noise added to each pixel [grey levels].
    pub pixel_noise: f64,
    /// Seed of the noises.
    pub seed: u64,
}

/// What a video holds, as written and as read back.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VideoInfo {
    /// Frames [-].
    pub frames: u64,
    /// Width [px].
    pub width: u32,
    /// Height [px].
    pub height: u32,
    /// Frames per second [1/s].
    pub fps: f64,
    /// Size of a pixel on the plate [m] (the camera's, not stored in an MP4).
    pub metres_per_pixel: f64,
}

/// Where frames go.
pub trait ImageSink {
    /// One frame: `width * height` grey levels, row by row.
    fn frame(&mut self, grey: &[u8]) -> Result<()>;
    /// The last frame was given.
    fn finish(&mut self) -> Result<()>;
}

/// Draws the sampled spheres into frames for an [`ImageSink`], and the ground truth (the
/// frames' middle instants) into a trackpy table if asked.
pub struct Renderer<I> {
    camera: Camera,
    look: Look,
    subframes: u32,
    acc: Vec<f32>,
    grey: Vec<u8>,
    jitter: Vec<(f64, f64)>,
    rng: ChaCha8Rng,
    frame: u64,
    images: I,
    truth: Option<TrackpyWriter>,
    /// Frames written [-].
    pub frames: u64,
}

impl<I: ImageSink> Renderer<I> {
    /// A renderer of `subframes` instants per frame (averaged: motion blur) for `camera`.
    pub fn new(
        camera: Camera,
        look: Look,
        subframes: u32,
        images: I,
        truth: Option<TrackpyWriter>,
    ) -> Self {
        let n = (camera.width * camera.height) as usize;
        Renderer {
            camera,
            look,
            subframes: subframes.max(1),
            acc: vec![0.0; n],
            grey: vec![0; n],
            jitter: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(look.seed),
            frame: 0,
            images,
            truth,
            frames: 0,
        }
    }

    /// Adds a disc of radius `r` [px] at (`cx`, `cy`) [px] with weight `w` to the accumulator:
    /// coverage of each pixel by the disc, anti-aliased over one pixel at its edge, shaded as a
    /// lit sphere (full brightness at the centre, 60 % at the rim) so that a locator finds one
    /// maximum per disc.
    fn disc(&mut self, cx: f64, cy: f64, r: f64, w: f32) {
        let (wd, ht) = (self.camera.width as i64, self.camera.height as i64);
        let (x0, x1) = ((cx - r - 1.0).floor() as i64, (cx + r + 1.0).ceil() as i64);
        let (y0, y1) = ((cy - r - 1.0).floor() as i64, (cy + r + 1.0).ceil() as i64);
        for j in y0.max(0)..=y1.min(ht - 1) {
            for i in x0.max(0)..=x1.min(wd - 1) {
                let d = ((i as f64 - cx).powi(2) + (j as f64 - cy).powi(2)).sqrt();
                let cover = (r + 0.5 - d).clamp(0.0, 1.0);
                if cover > 0.0 {
                    let q = (d / r).min(1.0);
                    let shade = 0.6 + 0.4 * (1.0 - q * q).sqrt();
                    self.acc[(j * wd + i) as usize] += w * (cover * shade) as f32;
                }
            }
        }
    }

    /// Hands the frame in the accumulator on, and clears it.
    fn emit(&mut self) -> Result<()> {
        let span = FOREGROUND - BACKGROUND;
        for (g, a) in self.grey.iter_mut().zip(&mut self.acc) {
            let mut v = BACKGROUND + span * a.min(1.0);
            if self.look.pixel_noise > 0.0 {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                v += (self.look.pixel_noise * n) as f32;
            }
            *g = v.round().clamp(0.0, 255.0) as u8;
            *a = 0.0;
        }
        self.images.frame(&self.grey)?;
        self.frames += 1;
        Ok(())
    }

    /// The image sink, once finished.
    pub fn into_images(self) -> I {
        self.images
    }
}

impl<I: ImageSink> FrameSink for Renderer<I> {
    fn sample(
        &mut self,
        frame: u64,
        sub: u32,
        t: f64,
        spheres: &[(usize, [f64; 3])],
    ) -> Result<()> {
        if frame != self.frame {
            self.emit()?;
            self.frame = frame;
        }
        if sub == 0 {
            // One offset per sphere and frame, the same across the exposure.
            self.jitter.clear();
            let s = self.look.jitter_px;
            for _ in spheres {
                let (a, b): (f64, f64) = if s > 0.0 {
                    (
                        StandardNormal.sample(&mut self.rng),
                        StandardNormal.sample(&mut self.rng),
                    )
                } else {
                    (0.0, 0.0)
                };
                self.jitter.push((s * a, s * b));
            }
        }
        let r = self.look.radius / self.camera.metres_per_pixel;
        let w = 1.0 / self.subframes as f32;
        for (k, &(_, c)) in spheres.iter().enumerate() {
            let (col, row) = self.camera.pixel(c[0], c[1]);
            let (dx, dy) = self.jitter.get(k).copied().unwrap_or((0.0, 0.0));
            self.disc(col + dx, row + dy, r, w);
        }
        if let Some(truth) = self.truth.as_mut() {
            truth.sample(frame, sub, t, spheres)?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        // The last frame, if it received every instant.
        self.emit()?;
        if let Some(t) = self.truth.as_mut() {
            t.finish()?;
        }
        self.images.finish()
    }
}

/// A directory of PNG images, `frame_000000.png`, ..., with `video.json` (the [`VideoInfo`]).
pub struct PngSequence {
    dir: PathBuf,
    info: VideoInfo,
}

impl PngSequence {
    /// Creates the directory `dir` (which must not exist) for `camera`'s frames.
    pub fn create(dir: &Path, camera: &Camera) -> Result<PngSequence> {
        std::fs::create_dir(dir).map_err(|e| Error::io(dir, e))?;
        Ok(PngSequence {
            dir: dir.to_path_buf(),
            info: VideoInfo {
                frames: 0,
                width: camera.width,
                height: camera.height,
                fps: camera.fps,
                metres_per_pixel: camera.metres_per_pixel,
            },
        })
    }
}

impl ImageSink for PngSequence {
    fn frame(&mut self, grey: &[u8]) -> Result<()> {
        let path = self.dir.join(format!("frame_{:06}.png", self.info.frames));
        let file = std::fs::File::create(&path).map_err(|e| Error::io(&path, e))?;
        let mut enc = png::Encoder::new(
            std::io::BufWriter::new(file),
            self.info.width,
            self.info.height,
        );
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Eight);
        let err = |e: png::EncodingError| Error::output(&path, e);
        let mut w = enc.write_header().map_err(err)?;
        w.write_image_data(grey).map_err(err)?;
        w.finish().map_err(err)?;
        self.info.frames += 1;
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        let path = self.dir.join("video.json");
        std::fs::write(
            &path,
            serde_json::to_string_pretty(&self.info).expect("info serialises"),
        )
        .map_err(|e| Error::io(&path, e))
    }
}

/// Reads a PNG sequence written by [`PngSequence`]: its info and every frame's grey levels.
pub fn read_png_sequence(dir: &Path) -> Result<(VideoInfo, Vec<Vec<u8>>)> {
    let info_path = dir.join("video.json");
    let text = std::fs::read_to_string(&info_path).map_err(|e| Error::input(&info_path, e))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| Error::output(&info_path, e))?;
    let num = |k: &str| v[k].as_f64().unwrap_or(0.0);
    let info = VideoInfo {
        frames: num("frames") as u64,
        width: num("width") as u32,
        height: num("height") as u32,
        fps: num("fps"),
        metres_per_pixel: num("metres_per_pixel"),
    };
    let mut frames = Vec::new();
    for k in 0..info.frames {
        let path = dir.join(format!("frame_{k:06}.png"));
        let file = std::fs::File::open(&path).map_err(|e| Error::input(&path, e))?;
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .map_err(|e| Error::output(&path, e))?;
        let mut buf = vec![0; reader.output_buffer_size().unwrap_or(0)];
        let out = reader
            .next_frame(&mut buf)
            .map_err(|e| Error::output(&path, e))?;
        buf.truncate(out.buffer_size());
        frames.push(buf);
    }
    Ok((info, frames))
}

#[cfg(feature = "h264")]
pub use h264::{Mp4Writer, read_mp4};

/// Instants per frame for a motion blur over `blur` of the frame interval (odd, so the middle
/// one is the frame's time).
pub fn subframes(blur: f64) -> u32 {
    if blur > 0.0 { 7 } else { 1 }
}

/// A rendered video's sink: an H.264 MP4 file or a sequence of PNG frames.
pub enum Images {
    /// An MP4 file.
    #[cfg(feature = "h264")]
    Mp4(Box<Mp4Writer>),
    /// PNG frames in a directory.
    Png(PngSequence),
}

impl Images {
    /// Creates the sink at `tmp` (the staged path of `out`): an MP4 of `frames` frames when
    /// `mp4`, else a PNG sequence. A build without H.264 refuses an MP4 as bad input of `key`.
    pub fn create(
        tmp: &Path,
        mp4: bool,
        camera: &Camera,
        frames: u64,
        key: &str,
        out: &Path,
    ) -> Result<Images> {
        if mp4 {
            #[cfg(feature = "h264")]
            {
                Ok(Images::Mp4(Box::new(Mp4Writer::create(
                    tmp, camera, frames,
                )?)))
            }
            #[cfg(not(feature = "h264"))]
            {
                let _ = frames;
                Err(Error::invalid(
                    key,
                    out.display(),
                    "a directory for PNG frames: this build has no H.264 (built without the h264 feature)",
                ))
            }
        } else {
            let _ = (frames, key, out);
            Ok(Images::Png(PngSequence::create(tmp, camera)?))
        }
    }
}

impl ImageSink for Images {
    fn frame(&mut self, grey: &[u8]) -> Result<()> {
        match self {
            #[cfg(feature = "h264")]
            Images::Mp4(w) => w.frame(grey),
            Images::Png(p) => p.frame(grey),
        }
    }

    fn finish(&mut self) -> Result<()> {
        match self {
            #[cfg(feature = "h264")]
            Images::Mp4(w) => w.finish(),
            Images::Png(p) => p.finish(),
        }
    }
}

#[cfg(feature = "h264")]
mod h264 {
    //! MP4 files of H.264: OpenH264 (bundled source) and shiguredo_mp4.

    use super::{ImageSink, VideoInfo};
    use crate::camera::Camera;
    use leidenfrost_model::error::{Error, Result};
    use openh264::OpenH264API;
    use openh264::decoder::{Decoder, DecoderConfig, Flush};
    use openh264::encoder::{
        Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod, Level, RateControlMode,
        UsageType,
    };
    use openh264::formats::{YUVSlices, YUVSource};
    use shiguredo_mp4::boxes::{Avc1Box, AvccBox, SampleEntry, VisualSampleEntryFields};
    use shiguredo_mp4::demux::{Input, Mp4FileDemuxer};
    use shiguredo_mp4::mux::{Mp4FileMuxer, Mp4FileMuxerOptions, Sample};
    use shiguredo_mp4::{TrackKind, Uint};
    use std::io::{BufWriter, Seek, SeekFrom, Write};
    use std::num::NonZeroU32;
    use std::path::{Path, PathBuf};

    /// Ticks per frame of the MP4 time scale: a time scale of 1000 fps represents rates to a
    /// thousandth of a frame per second.
    const TICKS_PER_FRAME: u32 = 1000;

    /// Writes frames to an MP4 file: H.264 at constant quality, no frame ever dropped, an IDR
    /// frame every two seconds.
    pub struct Mp4Writer {
        path: PathBuf,
        info: VideoInfo,
        encoder: Encoder,
        muxer: Mp4FileMuxer,
        file: BufWriter<std::fs::File>,
        offset: u64,
        chroma: Vec<u8>,
        entry: Option<SampleEntry>,
        sample: Vec<u8>,
    }

    fn err(path: &Path, e: impl std::fmt::Display) -> Error {
        Error::output(path, e)
    }

    impl Mp4Writer {
        /// Creates `path` for `frames` frames of `camera` (the count sizes the index).
        pub fn create(path: &Path, camera: &Camera, frames: u64) -> Result<Mp4Writer> {
            let config = EncoderConfig::new()
                .usage_type(UsageType::ScreenContentRealTime)
                .rate_control_mode(RateControlMode::Off)
                .skip_frames(false)
                .max_frame_rate(FrameRate::from_hz(camera.fps as f32))
                .level(Level::Level_5_1)
                .intra_frame_period(IntraFramePeriod::from_num_frames(
                    (2.0 * camera.fps).round().max(1.0) as u32,
                ))
                .adaptive_quantization(false)
                .background_detection(false)
                .num_threads(1);
            let encoder = Encoder::with_api_config(OpenH264API::from_source(), config)
                .map_err(|e| err(path, e))?;
            let muxer = Mp4FileMuxer::with_options(Mp4FileMuxerOptions {
                reserved_moov_box_size: shiguredo_mp4::mux::estimate_maximum_moov_box_size(&[
                    frames as usize,
                ]),
                ..Default::default()
            })
            .map_err(|e| err(path, e))?;
            let f = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
            let mut file = BufWriter::new(f);
            let initial = muxer.initial_boxes_bytes();
            file.write_all(initial).map_err(|e| Error::io(path, e))?;
            let offset = initial.len() as u64;
            let (w, h) = (camera.width as usize, camera.height as usize);
            Ok(Mp4Writer {
                path: path.to_path_buf(),
                info: VideoInfo {
                    frames: 0,
                    width: camera.width,
                    height: camera.height,
                    fps: camera.fps,
                    metres_per_pixel: camera.metres_per_pixel,
                },
                encoder,
                muxer,
                file,
                offset,
                chroma: vec![128; w * h / 4],
                entry: None,
                sample: Vec::new(),
            })
        }
    }

    fn strip_start_code(nal: &[u8]) -> &[u8] {
        if nal.starts_with(&[0, 0, 0, 1]) {
            &nal[4..]
        } else if nal.starts_with(&[0, 0, 1]) {
            &nal[3..]
        } else {
            nal
        }
    }

    impl ImageSink for Mp4Writer {
        fn frame(&mut self, grey: &[u8]) -> Result<()> {
            let (w, h) = (self.info.width as usize, self.info.height as usize);
            let yuv = YUVSlices::new(
                (grey, &self.chroma, &self.chroma),
                (w, h),
                (w, w / 2, w / 2),
            );
            let path = self.path.clone();
            let bs = self.encoder.encode(&yuv).map_err(|e| err(&path, e))?;
            let ftype = bs.frame_type();
            if matches!(ftype, FrameType::Skip | FrameType::Invalid) {
                return Err(err(
                    &path,
                    format!("the encoder skipped frame {}", self.info.frames),
                ));
            }
            self.sample.clear();
            let (mut sps, mut pps) = (Vec::new(), Vec::new());
            for l in 0..bs.num_layers() {
                let Some(layer) = bs.layer(l) else { continue };
                for n in 0..layer.nal_count() {
                    let Some(nal) = layer.nal_unit(n) else {
                        continue;
                    };
                    let nal = strip_start_code(nal);
                    match nal.first().map(|b| b & 0x1f) {
                        Some(7) => sps.push(nal.to_vec()),
                        Some(8) => pps.push(nal.to_vec()),
                        _ => {
                            self.sample
                                .extend_from_slice(&(nal.len() as u32).to_be_bytes());
                            self.sample.extend_from_slice(nal);
                        }
                    }
                }
            }
            let new_entry = match (&self.entry, sps.first()) {
                (None, Some(s)) if s.len() >= 4 => {
                    let entry = SampleEntry::Avc1(Avc1Box {
                        visual: VisualSampleEntryFields {
                            data_reference_index:
                                VisualSampleEntryFields::DEFAULT_DATA_REFERENCE_INDEX,
                            width: w as u16,
                            height: h as u16,
                            horizresolution: VisualSampleEntryFields::DEFAULT_HORIZRESOLUTION,
                            vertresolution: VisualSampleEntryFields::DEFAULT_VERTRESOLUTION,
                            frame_count: VisualSampleEntryFields::DEFAULT_FRAME_COUNT,
                            compressorname: VisualSampleEntryFields::NULL_COMPRESSORNAME,
                            depth: VisualSampleEntryFields::DEFAULT_DEPTH,
                        },
                        avcc_box: AvccBox {
                            avc_profile_indication: s[1],
                            profile_compatibility: s[2],
                            avc_level_indication: s[3],
                            length_size_minus_one: Uint::new(3),
                            sps_list: sps.clone(),
                            pps_list: pps.clone(),
                            chroma_format: None,
                            bit_depth_luma_minus8: None,
                            bit_depth_chroma_minus8: None,
                            sps_ext_list: vec![],
                        },
                        unknown_boxes: vec![],
                    });
                    self.entry = Some(entry.clone());
                    Some(entry)
                }
                (None, _) => return Err(err(&path, "the first encoded frame carried no SPS")),
                _ => None,
            };
            self.file
                .write_all(&self.sample)
                .map_err(|e| Error::io(&path, e))?;
            let timescale =
                NonZeroU32::new(((self.info.fps * TICKS_PER_FRAME as f64).round() as u32).max(1))
                    .expect("positive");
            self.muxer
                .append_sample(&Sample {
                    track_kind: TrackKind::Video,
                    sample_entry: new_entry,
                    keyframe: ftype == FrameType::IDR,
                    timescale,
                    duration: TICKS_PER_FRAME,
                    composition_time_offset: None,
                    data_offset: self.offset,
                    data_size: self.sample.len(),
                })
                .map_err(|e| err(&path, e))?;
            self.offset += self.sample.len() as u64;
            self.info.frames += 1;
            Ok(())
        }

        fn finish(&mut self) -> Result<()> {
            let path = self.path.clone();
            let finalized = self.muxer.finalize().map_err(|e| err(&path, e))?;
            // The buffered samples first: the seeks below go to the file itself.
            self.file.flush().map_err(|e| Error::io(&path, e))?;
            let file = self.file.get_mut();
            for (pos, bytes) in finalized.offset_and_bytes_pairs() {
                file.seek(SeekFrom::Start(pos))
                    .and_then(|_| file.write_all(bytes))
                    .map_err(|e| Error::io(&path, e))?;
            }
            self.file.flush().map_err(|e| Error::io(&path, e))
        }
    }

    /// Reads an MP4 of H.264 back: its info (metres per pixel 0: an MP4 does not store it) and
    /// every decoded frame's luma, row by row.
    pub fn read_mp4(path: &Path) -> Result<(VideoInfo, Vec<Vec<u8>>)> {
        let bytes = std::fs::read(path).map_err(|e| Error::input(path, e))?;
        let mut demuxer = Mp4FileDemuxer::new();
        while let Some(req) = demuxer.required_input() {
            let start = (req.position as usize).min(bytes.len());
            let end = match req.size {
                Some(s) => (start + s).min(bytes.len()),
                None => bytes.len(),
            };
            demuxer.handle_input(Input {
                position: req.position,
                data: &bytes[start..end],
            });
        }
        let tracks = demuxer.tracks().map_err(|e| err(path, e))?.to_vec();
        let video = tracks
            .iter()
            .find(|t| t.kind == TrackKind::Video)
            .ok_or_else(|| err(path, "no video track"))?;
        let timescale = video.timescale.get() as f64;
        let cfg = DecoderConfig::new().flush_after_decode(Flush::NoFlush);
        let mut decoder =
            Decoder::with_api_config(OpenH264API::from_source(), cfg).map_err(|e| err(path, e))?;
        let mut frames = Vec::new();
        let (mut width, mut height, mut samples, mut ticks) = (0u32, 0u32, 0u64, 0u64);
        let mut annexb = Vec::new();
        let grab = |yuv: &dyn YUVSource, frames: &mut Vec<Vec<u8>>| {
            let (w, h) = yuv.dimensions();
            let stride = yuv.strides().0;
            let mut luma = Vec::with_capacity(w * h);
            for row in 0..h {
                luma.extend_from_slice(&yuv.y()[row * stride..row * stride + w]);
            }
            frames.push(luma);
        };
        while let Some(s) = demuxer.next_sample().map_err(|e| err(path, e))? {
            if s.track.track_id != video.track_id {
                continue;
            }
            samples += 1;
            ticks += s.duration as u64;
            annexb.clear();
            if let Some(SampleEntry::Avc1(avc1)) = s.sample_entry {
                width = avc1.visual.width as u32;
                height = avc1.visual.height as u32;
                if s.keyframe {
                    for ps in avc1.avcc_box.sps_list.iter().chain(&avc1.avcc_box.pps_list) {
                        annexb.extend_from_slice(&[0, 0, 0, 1]);
                        annexb.extend_from_slice(ps);
                    }
                }
            }
            let end = (s.data_offset as usize + s.data_size).min(bytes.len());
            let mut data = &bytes[(s.data_offset as usize).min(end)..end];
            while data.len() >= 4 {
                let n = u32::from_be_bytes([data[0], data[1], data[2], data[3]]) as usize;
                let n = n.min(data.len() - 4);
                annexb.extend_from_slice(&[0, 0, 0, 1]);
                annexb.extend_from_slice(&data[4..4 + n]);
                data = &data[4 + n..];
            }
            if let Some(yuv) = decoder.decode(&annexb).map_err(|e| err(path, e))? {
                grab(&yuv, &mut frames);
            }
        }
        for yuv in decoder.flush_remaining().map_err(|e| err(path, e))? {
            grab(&yuv, &mut frames);
        }
        let fps = if ticks > 0 {
            timescale * samples as f64 / ticks as f64
        } else {
            0.0
        };
        Ok((
            VideoInfo {
                frames: samples,
                width,
                height,
                fps,
                metres_per_pixel: 0.0,
            },
            frames,
        ))
    }
}

/// Centroids (column, row) [px] of the bright blobs of a frame: pixels above `threshold`
/// grouped by 4-connectivity, weighted by their brightness above the threshold; blobs of fewer
/// than `min_pixels` pixels are left out. A minimal locator for tests, not a tracker.
pub fn blob_centroids(
    grey: &[u8],
    width: usize,
    threshold: u8,
    min_pixels: usize,
) -> Vec<(f64, f64)> {
    let height = grey.len() / width.max(1);
    let mut seen = vec![false; grey.len()];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in 0..grey.len() {
        if seen[start] || grey[start] <= threshold {
            continue;
        }
        let (mut sx, mut sy, mut sw, mut n) = (0.0, 0.0, 0.0, 0usize);
        stack.push(start);
        seen[start] = true;
        while let Some(p) = stack.pop() {
            let (i, j) = (p % width, p / width);
            let w = (grey[p] - threshold) as f64;
            sx += w * i as f64;
            sy += w * j as f64;
            sw += w;
            n += 1;
            let mut visit = |q: usize| {
                if !seen[q] && grey[q] > threshold {
                    seen[q] = true;
                    stack.push(q);
                }
            };
            if i > 0 {
                visit(p - 1);
            }
            if i + 1 < width {
                visit(p + 1);
            }
            if j > 0 {
                visit(p - width);
            }
            if j + 1 < height {
                visit(p + width);
            }
        }
        if n >= min_pixels && sw > 0.0 {
            out.push((sx / sw, sy / sw));
        }
    }
    out
}
