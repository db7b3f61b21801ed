//! Test support shared by the workspace's tests: the rerun CLI that checks recordings.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The rerun CLI: `LEIDENFROST_RERUN` if set, else `rerun` on PATH, else the one that
/// `.ci/install-rerun-cli` installs (once) into `~/.cache/leidenfrost-rerun` from the
/// rerun-sdk wheel. Panics with the reason if none can be had.
#[must_use]
pub fn rerun_cli() -> PathBuf {
    static CLI: OnceLock<PathBuf> = OnceLock::new();
    CLI.get_or_init(|| {
        if let Some(cli) = std::env::var_os("LEIDENFROST_RERUN").filter(|v| !v.is_empty()) {
            let cli = PathBuf::from(cli);
            assert!(
                cli.is_file(),
                "LEIDENFROST_RERUN={} is not a file",
                cli.display()
            );
            return cli;
        }
        if Command::new("rerun")
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
        {
            return PathBuf::from("rerun");
        }
        // The workspace's script, found upward from this crate.
        let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .ancestors()
            .map(|d| d.join(".ci/install-rerun-cli"))
            .find(|p| p.is_file())
            .expect("the workspace's .ci/install-rerun-cli");
        let script = script.display().to_string();
        let out = Command::new("bash")
            .arg(&script)
            .output()
            .unwrap_or_else(|e| panic!("cannot run {script}: {e}"));
        assert!(
            out.status.success(),
            "{script} could not install the rerun CLI (python3 -m pip, rerun-sdk==0.36.3): {}",
            String::from_utf8_lossy(&out.stderr)
        );
        PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())
    })
    .clone()
}

/// Runs `rerun rrd verify` on `path` and fails with its output unless it accepts the file.
pub fn verify(path: &Path) {
    let cli = rerun_cli();
    let out = Command::new(&cli)
        .args(["rrd", "verify"])
        .arg(path)
        .env("CI", "true")
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "running {} failed: {e}; `bash .ci/install-rerun-cli` installs it",
                cli.display()
            )
        });
    assert!(
        out.status.success(),
        "`{} rrd verify {}` rejected the recording ({}):\n{}\n{}",
        cli.display(),
        path.display(),
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
