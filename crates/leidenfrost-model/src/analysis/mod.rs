//! The paper's analysis of what experiments measure, and the statistics of tracks filmed from
//! above.

pub mod experiment;
pub mod spectrum;
pub mod tracks;
