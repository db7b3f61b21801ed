//! The world crate's tests: scene files, the coupled rapier world, ageing spheres, and the
//! property test of hostile scenes. No rerun, no plotters in this binary.

mod ageing;
mod checkpoint;
mod coupling;
mod scene;
mod scene_props;
mod threads;
