//! # leidenfrost-world
//!
//! The many-sphere world of the elastic Leidenfrost effect: scene files, the plate's geometry
//! (parry3d), the chain's response map, and the coupled rapier3d world in which every
//! sphere-plate impact is a per-contact subsystem driven by the chain model
//! (`leidenfrost-model`). SI units everywhere; z is up.
//!
//! - [`scene`]: the TOML scene files, validated with the file, line and key of every refusal.
//! - [`plate`]: the plate, flat or the paper's dish, and its geometry.
//! - [`response`]: the chain's response over impact speed, tabulated and cached on disk.
//! - [`sim`]: the [`sim::World`], stepped stage by stage, reporting to a [`sim::Observer`].
//! - [`calibrate`]: the lateral kicks fitted to the statistics of filmed tracks.
//! - [`cost`]: wall-time estimates of work, refused above an hour unless confirmed.
//! - [`ensemble`]: ensemble plans (a base scene and the keys to vary) expanded into members.
//! - [`baseline`]: a bare rapier world of the same scene, the yardstick of the world's cost.

#![warn(missing_docs)]

pub mod baseline;
pub mod calibrate;
pub mod cost;
pub mod ensemble;
pub mod plate;
pub mod response;
pub mod scene;
pub mod sim;
