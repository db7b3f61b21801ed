//! The command line's tests, one binary of modules (the binary is built once, linked once):
//! contracts of each command, ensembles, tracks against video, and hostile input.

mod checkpoint;
mod commands;
mod docs;
// The rerun CLI that checks recordings, shared with the output crate's tests.
use leidenfrost_testkit as common;
mod ensemble;
mod guide;
mod hardening;
mod numbers;
mod reference;
mod support;
mod tracks;
