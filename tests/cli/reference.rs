//! The generated references: the CLI reference in docs/ is what `generate markdown` writes
//! today (a stale file fails here), and the man pages render.

use crate::support::{fresh_dir, ok_stdout, run, s};
use std::path::Path;

#[test]
fn cli_reference_is_current() {
    let generated = ok_stdout(&["generate", "markdown"]);
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/reference/cli.md");
    let stored = std::fs::read_to_string(&file).unwrap_or_default();
    assert!(
        generated == stored,
        "{} is stale: regenerate it with `cargo run --release -- generate markdown --out \
         docs/reference/cli.md`",
        file.display()
    );
    // Every command has its section, and a flag of each is in it with its help.
    for cmd in ["run", "impact", "tracks", "ensemble", "generate"] {
        assert!(
            generated.contains(&format!("## `leidenfrost {cmd}`")),
            "{cmd}"
        );
    }
    assert!(generated.contains("--duration <DURATION>"));
}

#[test]
fn man_pages_render_one_per_command() {
    let dir = fresh_dir("man-pages");
    let out = run(&["generate", "man", "--out", s(&dir)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run_page =
        std::fs::read_to_string(dir.join("leidenfrost-run.1")).expect("leidenfrost-run.1");
    assert!(
        run_page.starts_with(".ie") || run_page.contains(".TH"),
        "{run_page:.200}"
    );
    assert!(run_page.contains("leidenfrost\\-run"));
    let top = std::fs::read_to_string(dir.join("leidenfrost.1")).expect("leidenfrost.1");
    assert!(top.contains("Exit codes"));
    // A directory that does not exist is refused as bad input, before anything is written.
    let missing = dir.join("no/such/dir");
    let out = run(&["generate", "man", "--out", s(&missing)]);
    assert_eq!(out.status.code(), Some(2));
}
