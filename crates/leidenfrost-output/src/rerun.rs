//! The part of the `rerun` crate's API that the recording uses, assembled from rerun's own SDK
//! crates of the same version. The `rerun` facade also builds its server client (OAuth, HTTP and
//! TLS, with aws-lc's and ring's C and assembly builds), which a file sink never uses: depending
//! on `re_sdk` instead leaves out 51 crates, about an eighth of a cold build's compile time
//! (docs/dev/build-times.md). The paths below are the facade's, so code reads as rerun's
//! documentation and examples do.

pub use re_sdk::log::TimeColumn;
pub use re_sdk::*;
pub use re_sdk_types::archetypes::*;
pub use re_sdk_types::components::{Color, FillMode, Radius, TextLogLevel};
pub use re_sdk_types::{components, datatypes};

/// rerun's crates used directly (the decoder and the chunk store serve [`super::recording::inspect`]).
pub mod external {
    pub use re_sdk::external::*;
    pub use {re_chunk_store, re_sdk_types, uuid};
}
