//! The output crate's tests: rerun recordings checked by the rerun CLI, and the screech.

// The rerun CLI finder the command line's tests use: one file for both.
#[cfg(feature = "recording")]
#[path = "../../../../tests/cli/common.rs"]
mod common;
#[cfg(feature = "recording")]
mod recording;
mod screech;
