//! The screech (Fig. 3c): a sound track synthesised from the gap motion during impacts.
//!
//! The sound is taken proportional to the gap height under the sphere (the pumping of the
//! vapour pocket), with each impact's mean removed and 1 ms fades at its ends so the contact
//! edges do not click; flights are silent. Mono, 16-bit PCM.

use leidenfrost_model::error::{Error, Result};
use std::path::Path;

/// Sampling rate of the sound track [Hz].
pub const SAMPLE_RATE: u32 = 44_100;

/// Builds the track: `gaps` holds, per impact, its start time [s] and its gap [m] sampled at
/// `SAMPLE_RATE`; `duration` [s] is the length of the track. Returns samples in [-1, 1].
pub fn screech_track(gaps: &[(f64, Vec<f64>)], duration: f64) -> Vec<f64> {
    let rate = SAMPLE_RATE as f64;
    let len = (duration.max(0.0) * rate).ceil() as usize;
    let mut track = vec![0.0; len];
    let fade = (1e-3 * rate) as usize;
    for (t_in, gap) in gaps {
        if gap.is_empty() {
            continue;
        }
        let mean = gap.iter().sum::<f64>() / gap.len() as f64;
        let start = (t_in * rate).round() as usize;
        let n = gap.len();
        for (k, g) in gap.iter().enumerate() {
            let edge = k.min(n - 1 - k);
            let w = if edge < fade {
                0.5 - 0.5 * (std::f64::consts::PI * edge as f64 / fade as f64).cos()
            } else {
                1.0
            };
            if let Some(s) = track.get_mut(start + k) {
                *s += w * (g - mean);
            }
        }
    }
    let peak = track.iter().fold(0.0f64, |m, s| m.max(s.abs()));
    if peak > 0.0 {
        track.iter_mut().for_each(|s| *s *= 0.8 / peak);
    }
    track
}

/// Writes the screech of [`screech_track`] as a WAV file.
pub fn write_screech(path: &Path, gaps: &[(f64, Vec<f64>)], duration: f64) -> Result<()> {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: SAMPLE_RATE,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let err = |e: hound::Error| Error::io(path, std::io::Error::other(e.to_string()));
    let mut w = hound::WavWriter::create(path, spec).map_err(err)?;
    for s in screech_track(gaps, duration) {
        w.write_sample((s * i16::MAX as f64).round() as i16)
            .map_err(err)?;
    }
    w.finalize().map_err(err)
}
