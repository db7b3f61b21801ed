//! The paper's analysis of what experiments measure.

pub mod spectrum;
