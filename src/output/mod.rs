//! Tables, figures, sound and rerun recordings.

pub mod audio;
pub mod plot;
pub mod recording;
pub mod table;
