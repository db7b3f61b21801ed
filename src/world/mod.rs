//! The many-sphere world: scenes, the plate, the response map and the coupled simulation.

pub mod plate;
pub mod response;
pub mod scene;
pub mod sim;
