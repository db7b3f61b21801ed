//! The command line's tests, one binary of modules (the binary is built once, linked once):
//! contracts of each command, ensembles, tracks against video, and hostile input.

mod checkpoint;
mod commands;
mod common;
mod ensemble;
mod hardening;
mod support;
mod tracks;
