//! # leidenfrost
//!
//! A simulator of the *elastic Leidenfrost effect* (Waitukaitis et al., Nature Physics 13,
//! 1095 (2017)): water-saturated hydrogel spheres that bounce for minutes on a plate at 215 C.
//!
//! - [`material`]: the sphere and Hertz's theory of its impact (Supplementary eqs. 1, 4, 5).
//! - [`chain`]: the paper's reduced chain model of one impact (Fig. 4, Supplementary eqs. 6-7).
//! - [`bounce`]: one sphere's bounce sequence, impacts stitched by ballistic flights.
//! - [`studies`]: the paper's single-impact studies (Fig. 4d, Supp. Figs. 5-6) and the
//!   speed-accuracy trade of the steppers.
//! - [`analysis`]: spectra and the experiments' analysis.
//! - [`output`]: CSV tables and PNG figures.
//!
//! SI units everywhere.

pub mod analysis;
pub mod bounce;
pub mod chain;
pub mod error;
pub mod material;
pub mod output;
pub mod progress;
pub mod studies;
pub mod world;

pub use error::{Error, Result};
