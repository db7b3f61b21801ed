//! Tables, figures and sound.

pub mod audio;
pub mod plot;
pub mod table;
