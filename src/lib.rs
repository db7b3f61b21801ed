//! # leidenfrost
//!
//! A simulator of the *elastic Leidenfrost effect* (Waitukaitis et al., Nature Physics 13,
//! 1095 (2017)): water-saturated hydrogel spheres that bounce for minutes on a plate at 215 C.
//! This package is the `leidenfrost` command line and a facade over the workspace's crates,
//! whose dependencies run one way, tracks <- model <- world <- output:
//!
//! - [`tracks`] (`leidenfrost-tracks`): statistics of tracks filmed from above or simulated
//!   (MSD, VACF, g(r), S(k), hexatic order, F_s(k, t), clusters, number fluctuations).
//! - [`leidenfrost_model`] (re-exported here at the top level): the sphere and Hertz's theory
//!   ([`material`]), the paper's chain model of one impact ([`chain`]), bounce sequences
//!   ([`bounce`]), the single-impact studies ([`studies`]) and the experiments' analysis
//!   ([`analysis`]).
//! - [`world`] (`leidenfrost-world`): scenes, the plate, the response map, the rapier world.
//! - [`output`] (`leidenfrost-output`): tables, figures, sound, rerun recordings.
//!
//! SI units everywhere.

#![warn(missing_docs)]

pub use leidenfrost_model::*;
pub use leidenfrost_output as output;
pub use leidenfrost_tracks as tracks;
pub use leidenfrost_world as world;
