//! The output crate's tests: rerun recordings checked by the rerun CLI, and the screech.

#[cfg(feature = "recording")]
mod common;
#[cfg(feature = "recording")]
mod recording;
mod screech;
