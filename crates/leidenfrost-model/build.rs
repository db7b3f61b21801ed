//! Fingerprints the sources the response maps run (`fingerprint.rs`: a SHA-256 over a declared
//! list of files), so that caches of model results can tell one build's model code from
//! another's, and an edit of anything else (errors, analysis, the tracks crate) keeps the cache.

use std::path::Path;

include!("fingerprint.rs");

fn main() {
    // At run time, not `env!`: cargo reuses one compiled build script for clones of the crate at
    // other paths sharing a target directory, and `env!` would fingerprint the first clone's files.
    let dir = std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let root = Path::new(&dir);
    println!(
        "cargo:rustc-env=LEIDENFROST_MODEL_FINGERPRINT={}",
        fingerprint(root)
    );
    println!("cargo:rerun-if-changed=fingerprint.rs");
    for entry in FINGERPRINTED {
        println!("cargo:rerun-if-changed={entry}");
    }
}
