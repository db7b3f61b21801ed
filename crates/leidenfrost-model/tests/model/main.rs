//! The model crate's tests: the chain's physics against Hertz and the paper, bounce sequences and
//! the experiments' analysis on simulated data. No rapier, no rerun, no plotters in this binary.

mod bounce;
mod chain_physics;
mod hertz;
mod reference;
