//! The output crate's tests: rerun recordings checked by the rerun CLI, and the screech.

// The rerun CLI finder the command line's tests use too.
#[cfg(feature = "recording")]
use leidenfrost_testkit as common;
#[cfg(feature = "recording")]
mod recording;
mod screech;
