//! What the command line's test modules share: the binary, its outcomes, scratch directories
//! and the bundled scenes.

use std::panic::Location;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The bundled scenes the tests run.
pub const FIG1A: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/fig1a.toml");
pub const CROWD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/crowd.toml");
pub const LIFETIME: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/lifetime.toml");

/// The binary, outside any Slurm array (the CI's own Slurm run must not leak into the tests).
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_leidenfrost"));
    c.env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT");
    c
}

/// The binary with `args`, its response maps cached in a directory of this test process (never
/// the user's cache).
pub fn run(args: &[&str]) -> Output {
    bin()
        .args(args)
        .env("LEIDENFROST_CACHE", temp_file("cache"))
        .output()
        .expect("the binary runs")
}

/// The binary with `args` in the working directory `dir`.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Runs `args`, which must succeed; its stdout.
pub fn ok_stdout(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs `args`, which must succeed and print one JSON object on stdout.
pub fn ok_json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&ok_stdout(args)).expect("one JSON object on stdout")
}

/// The stderr of `o`, which must be a refusal: exit 2, no panic.
fn refusal(o: &Output, args: &[&str]) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// Runs `args`, which must be refused with exit 2 (no panic); its stderr.
pub fn refused(args: &[&str]) -> String {
    refusal(&run(args), args)
}

/// Runs `args` in `dir`, which must be refused with exit 2 (no panic); its stderr.
pub fn refused_in(dir: &Path, args: &[&str]) -> String {
    refusal(&run_in(dir, args), args)
}

/// A path `name` in this test process's scratch directory (shared by its tests).
pub fn temp_file(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("leidenfrost-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// An empty directory of its own for `name`, named after the calling module's file too, so two
/// modules' tests running at once never share one.
#[track_caller]
pub fn fresh_dir(name: &str) -> PathBuf {
    let module = Path::new(Location::caller().file())
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let d = std::env::temp_dir().join(format!(
        "leidenfrost-{module}-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The names in `d`, sorted.
pub fn listing(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `p` as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}
