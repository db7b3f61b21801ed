//! # leidenfrost-model
//!
//! The physics of the *elastic Leidenfrost effect* (Waitukaitis et al., Nature Physics 13,
//! 1095 (2017)): one sphere's impacts and the paper's studies and analysis. It knows nothing of
//! rigid-body worlds, command lines or output formats.
//!
//! - [`material`]: the sphere, Hertz's theory (Supplementary eqs. 1, 4, 5), the contact-area laws.
//! - [`chain`]: the reduced chain model of one impact (Fig. 4, Supplementary eqs. 6-7).
//! - [`bounce`]: one sphere's bounce sequence, impacts stitched by ballistic flights (Fig. 1d-f).
//! - [`studies`]: the single-impact studies (Fig. 4d, Supp. Figs. 5-6), alpha calibration and
//!   the steppers' speed-accuracy trade, with the paper's designs as presets.
//! - [`analysis`]: spectra and the experiments' analysis of contact intervals (eqs. 2-3).
//!
//! SI units everywhere.

#![warn(missing_docs)]

pub mod analysis;
pub mod bounce;
pub mod chain;
pub mod error;
pub mod grid;
pub mod material;
pub mod progress;
pub mod studies;

pub use error::{Error, Result};

/// This crate's version (`Cargo.toml`).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// SHA-256 of the sources the response maps run (the chain, the material, the spectrum, the
/// speed grid and the manifest; `fingerprint.rs` lists them) at build time: two builds with the
/// same fingerprint compute the same maps. Results cached across runs (the world's response
/// maps) are keyed by it; an edit of an error message, of analysis no map runs or of the
/// `leidenfrost-tracks` crate leaves it unchanged.
pub const SOURCE_FINGERPRINT: &str = env!("LEIDENFROST_MODEL_FINGERPRINT");

#[cfg(test)]
#[path = "../fingerprint.rs"]
mod fingerprint;

#[cfg(test)]
mod fingerprint_tests {
    use super::fingerprint::*;
    use std::path::{Path, PathBuf};

    fn root() -> &'static Path {
        Path::new(env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn the_built_fingerprint_is_the_one_over_the_declared_files() {
        assert_eq!(super::SOURCE_FINGERPRINT, fingerprint(root()));
    }

    /// The modules (`src/x.rs` or `src/x/...`) that `crate::x::...` paths in `text` name.
    fn used_modules(text: &str) -> Vec<String> {
        let mut out = Vec::new();
        for (i, _) in text.match_indices("crate::") {
            let rest = &text[i + "crate::".len()..];
            let path: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            let parts: Vec<&str> = path.split("::").filter(|p| !p.is_empty()).collect();
            // The longest prefix that is a file or directory under src/.
            let mut best = None;
            for n in 1..=parts.len() {
                let stem = format!("src/{}", parts[..n].join("/"));
                if root().join(format!("{stem}.rs")).is_file() {
                    best = Some(format!("{stem}.rs"));
                } else if root().join(&stem).is_dir() {
                    best = Some(stem);
                } else {
                    break;
                }
            }
            out.extend(best);
        }
        out
    }

    #[test]
    fn the_declared_files_hold_the_chain_and_what_it_uses_and_not_the_tracks() {
        let files = fingerprinted_files(root());
        let rel: Vec<String> = files
            .iter()
            .map(|p| {
                p.strip_prefix(root())
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/")
            })
            .collect();
        assert!(files.iter().all(|p| p.starts_with(root())), "{files:?}");
        for f in ["src/chain/mod.rs", "src/chain/impact.rs", "src/material.rs"] {
            assert!(rel.iter().any(|r| r == f), "{f} missing from {rel:?}");
        }
        assert!(
            rel.iter().all(|r| !r.contains("tracks")
                && r != "src/error.rs"
                && !r.starts_with("src/studies")),
            "{rel:?}"
        );
        // Closed under use: every module a listed file names is listed or declared excluded.
        for (path, r) in files.iter().zip(&rel) {
            let text = std::fs::read_to_string(path).unwrap();
            for m in used_modules(&text) {
                let covered = FINGERPRINTED.iter().chain(FINGERPRINT_EXCLUDED).any(|e| {
                    m == *e || m.starts_with(&format!("{e}/")) || e.starts_with(&format!("{m}/"))
                });
                assert!(covered, "{r} uses {m}, neither fingerprinted nor excluded");
            }
        }
    }

    fn copy_tree(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap().flatten() {
            let target = to.join(e.file_name());
            if e.path().is_dir() {
                copy_tree(&e.path(), &target);
            } else {
                std::fs::copy(e.path(), target).unwrap();
            }
        }
    }

    #[test]
    fn an_edit_outside_the_maps_keeps_the_key_and_an_edit_of_the_chain_changes_it() {
        let tmp: PathBuf =
            std::env::temp_dir().join(format!("lf-fingerprint-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        copy_tree(&root().join("src"), &tmp.join("src"));
        std::fs::copy(root().join("Cargo.toml"), tmp.join("Cargo.toml")).unwrap();
        let before = fingerprint(&tmp);
        assert_eq!(before, super::SOURCE_FINGERPRINT);
        let append = |rel: &str, text: &str| {
            let p = tmp.join(rel);
            let mut s = std::fs::read_to_string(&p).unwrap();
            s.push_str(text);
            std::fs::write(&p, s).unwrap();
        };
        // An error message and the experiments' analysis (the tracks crate is not under this
        // root at all: the files are all under it, checked above).
        append("src/error.rs", "\n// another message\n");
        append("src/analysis/experiment.rs", "\n// another analysis\n");
        assert_eq!(fingerprint(&tmp), before);
        append("src/chain/impact.rs", "\n// a change of the chain\n");
        assert_ne!(fingerprint(&tmp), before);
        let _ = std::fs::remove_dir_all(&tmp);
    }
}
