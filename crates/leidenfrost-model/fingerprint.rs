// The model's source fingerprint, shared by the build script (`include!`) and the crate's tests
// (`#[path]`): a SHA-256 over a declared list of sources, those the response maps run.

/// What a response map's numbers depend on, relative to the crate's root: the chain model, the
/// material (Hertz), the spectrum the chain's damping uses, the speed grid, and the manifest
/// (dependency versions). Left out: error messages and range checks (`src/error.rs`), bounce
/// sequences, studies, the experiments' analysis and progress bars, which no map runs; the track
/// statistics are another crate. A test checks that every module the listed files use is listed
/// or in [`FINGERPRINT_EXCLUDED`].
pub const FINGERPRINTED: &[&str] = &[
    "Cargo.toml",
    "src/analysis/spectrum.rs",
    "src/chain",
    "src/grid.rs",
    "src/material.rs",
];

/// Modules the listed files use that do not change a map's numbers: errors (messages and the
/// accepted ranges of inputs).
#[allow(dead_code)] // read by the tests only
pub const FINGERPRINT_EXCLUDED: &[&str] = &["src/error.rs"];

fn collect_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            collect_files(&path, out);
        } else {
            out.push(path);
        }
    }
}

/// The fingerprinted files under `root` (directories expanded), in path order.
pub fn fingerprinted_files(root: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut paths = Vec::new();
    for entry in FINGERPRINTED {
        let path = root.join(entry);
        if path.is_dir() {
            collect_files(&path, &mut paths);
        } else {
            paths.push(path);
        }
    }
    paths.sort();
    paths
}

/// SHA-256 (hex) over the fingerprinted files' relative paths and contents.
pub fn fingerprint(root: &std::path::Path) -> String {
    use sha2::{Digest, Sha256};
    let mut hash = Sha256::new();
    for path in fingerprinted_files(root) {
        let rel = path.strip_prefix(root).unwrap_or(&path);
        hash.update(rel.to_string_lossy().replace('\\', "/").as_bytes());
        hash.update([0]);
        hash.update(std::fs::read(&path).unwrap_or_default());
        hash.update([0]);
    }
    format!("{:x}", hash.finalize())
}
