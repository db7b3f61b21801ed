//! # leidenfrost-output
//!
//! What the elastic Leidenfrost simulator writes: CSV tables, PNG figures of the paper's
//! figures (plotters, with a bundled font), the screech as WAV, and rerun recordings of whole
//! runs; all through [`files::Outputs`], so that an output appears whole or not at all.

#![warn(missing_docs)]

pub mod audio;
pub mod camera;
pub mod checkpoint;
pub mod files;
pub mod palette;
pub mod plot;
#[cfg(feature = "recording")]
pub mod recording;
#[cfg(not(feature = "recording"))]
#[path = "recording_absent.rs"]
pub mod recording;
#[cfg(feature = "recording")]
mod rerun;
pub mod table;
pub mod video;

/// Lower-case hexadecimal of `bytes`.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
