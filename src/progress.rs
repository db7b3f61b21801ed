//! Progress bars for long work, on stderr, only once a front end enables them and only when
//! stderr is a terminal (indicatif hides them otherwise). Library users see none by default.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::atomic::{AtomicBool, Ordering};

static ENABLED: AtomicBool = AtomicBool::new(false);

/// Lets [`bar`] draw (the CLI calls this).
pub fn enable() {
    ENABLED.store(true, Ordering::Relaxed);
}

/// A bar for `len` steps of `what`; hidden unless enabled and stderr is a terminal.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    if !ENABLED.load(Ordering::Relaxed) {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}
