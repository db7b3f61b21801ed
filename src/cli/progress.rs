//! The command line's progress bars (indicatif, on stderr when it is a terminal) and its
//! interrupt flag (Ctrl-C ends a run early with complete outputs).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use leidenfrost::progress::{Progress, Reporter};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Draws each piece of work as a bar; indicatif hides it when stderr is not a terminal.
struct Bars;

struct Bar(ProgressBar);

impl Progress for Bar {
    fn inc(&self, n: u64) {
        self.0.inc(n);
    }

    fn set_position(&self, pos: u64) {
        self.0.set_position(pos);
    }

    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl Reporter for Bars {
    fn start(&self, len: u64, what: &str) -> Box<dyn Progress> {
        let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}") {
            pb.set_style(style.progress_chars("=> "));
        }
        pb.set_message(what.to_string());
        Box::new(Bar(pb))
    }
}

/// Installs the bars as the library's progress reporter.
pub fn install() {
    leidenfrost::progress::install(Box::new(Bars));
}

/// A flag that Ctrl-C sets, so a run can stop cleanly and finish its outputs; a second Ctrl-C
/// exits at once (code 130). Installed once per process: later calls return the same flag.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = Arc::clone(&flag);
        // A failure means a handler exists already; the flag is then never set.
        let _ = ctrlc::set_handler(move || {
            if set.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
        flag
    })
    .clone()
}
