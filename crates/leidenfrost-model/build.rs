//! Fingerprints the sources the response maps run (`fingerprint.rs`: a SHA-256 over a declared
//! list of files), so that caches of model results can tell one build's model code from
//! another's, and an edit of anything else (errors, analysis, the tracks crate) keeps the cache.

use std::path::Path;

include!("fingerprint.rs");

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    println!(
        "cargo:rustc-env=LEIDENFROST_MODEL_FINGERPRINT={}",
        fingerprint(root)
    );
    println!("cargo:rerun-if-changed=fingerprint.rs");
    for entry in FINGERPRINTED {
        println!("cargo:rerun-if-changed={entry}");
    }
}
