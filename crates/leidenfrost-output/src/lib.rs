//! # leidenfrost-output
//!
//! What the elastic Leidenfrost simulator writes: CSV tables, PNG figures of the paper's
//! figures (plotters, with a bundled font), the screech as WAV, and rerun recordings of whole
//! runs; all through [`files::Outputs`], so that an output appears whole or not at all.

#![warn(missing_docs)]

pub mod audio;
pub mod camera;
pub mod files;
pub mod plot;
pub mod recording;
pub mod table;
pub mod video;
