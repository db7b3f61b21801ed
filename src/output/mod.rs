//! Tables and figures.

pub mod plot;
pub mod table;
