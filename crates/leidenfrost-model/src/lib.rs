//! # leidenfrost-model
//!
//! The physics of the *elastic Leidenfrost effect* (Waitukaitis et al., Nature Physics 13,
//! 1095 (2017)): one sphere's impacts and the paper's studies and analysis. It knows nothing of
//! rigid-body worlds, command lines or output formats.
//!
//! - [`material`]: the sphere, Hertz's theory (Supplementary eqs. 1, 4, 5), the contact-area laws.
//! - [`chain`]: the reduced chain model of one impact (Fig. 4, Supplementary eqs. 6-7).
//! - [`bounce`]: one sphere's bounce sequence, impacts stitched by ballistic flights (Fig. 1d-f).
//! - [`studies`]: the single-impact studies (Fig. 4d, Supp. Figs. 5-6), alpha calibration and
//!   the steppers' speed-accuracy trade, with the paper's designs as presets.
//! - [`analysis`]: spectra and the experiments' analysis of contact intervals (eqs. 2-3).
//!
//! SI units everywhere.

#![warn(missing_docs)]

pub mod analysis;
pub mod bounce;
pub mod chain;
pub mod error;
pub mod grid;
pub mod material;
pub mod progress;
pub mod studies;

pub use error::{Error, Result};

/// This crate's version (`Cargo.toml`).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// SHA-256 of this crate's sources at build time: two builds with the same fingerprint run the
/// same model code. Results cached across runs (the world's response maps) are keyed by it.
pub const SOURCE_FINGERPRINT: &str = env!("LEIDENFROST_MODEL_FINGERPRINT");
