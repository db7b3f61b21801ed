//! The paper's analysis of what experiments measure.

pub mod experiment;
pub mod spectrum;
