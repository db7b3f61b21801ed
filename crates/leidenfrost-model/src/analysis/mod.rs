//! The paper's analysis of what experiments measure (the statistics of tracks filmed from above
//! are the `leidenfrost-tracks` crate).

pub mod experiment;
pub mod spectrum;
