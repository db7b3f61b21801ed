//! The command line's progress bars (indicatif, on stderr when it is a terminal) and its
//! signals (SIGINT, SIGTERM, SIGHUP end a run early with complete outputs marked interrupted).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use leidenfrost::progress::{Progress, Reporter};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// Draws each piece of work as a bar; indicatif hides it when stderr is not a terminal.
struct Bars;

/// A bar on a terminal; elsewhere (a batch job's log) a line every [`LOG_EVERY`].
struct Bar {
    bar: ProgressBar,
    log: Option<Mutex<LineLog>>,
}

/// Interval of the progress lines when stderr is not a terminal.
const LOG_EVERY: Duration = Duration::from_secs(10);

struct LineLog {
    what: String,
    len: u64,
    start: Instant,
    last: Instant,
}

impl Bar {
    fn log(&self) {
        let Some(log) = &self.log else { return };
        let Ok(mut l) = log.lock() else { return };
        if l.last.elapsed() >= LOG_EVERY {
            l.last = Instant::now();
            super::say::err!(
                "{}: {}/{} after {:.0} s",
                l.what,
                self.bar.position(),
                l.len,
                l.start.elapsed().as_secs_f64()
            );
        }
    }
}

impl Progress for Bar {
    fn inc(&self, n: u64) {
        self.bar.inc(n);
        self.log();
    }

    fn set_position(&self, pos: u64) {
        self.bar.set_position(pos);
        self.log();
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Reporter for Bars {
    fn start(&self, len: u64, what: &str) -> Box<dyn Progress> {
        let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}") {
            pb.set_style(style.progress_chars("=> "));
        }
        pb.set_message(what.to_string());
        let log = (!std::io::stderr().is_terminal()).then(|| {
            Mutex::new(LineLog {
                what: what.to_string(),
                len,
                start: Instant::now(),
                last: Instant::now(),
            })
        });
        Box::new(Bar { bar: pb, log })
    }
}

/// Installs the bars as the library's progress reporter.
pub fn install() {
    leidenfrost::progress::install(Box::new(Bars));
}

/// The signal that interrupted the run (0: none), for the exit code.
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// Whether the command polls the interrupt flag (a run): then a first signal stops it cleanly.
static POLLED: AtomicBool = AtomicBool::new(false);

fn flag() -> &'static Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// Handles SIGINT, SIGTERM and SIGHUP for the whole process (call once, first thing). A command
/// that polls [`interrupt_flag`] stops cleanly at the first signal and completes its outputs,
/// marked interrupted; any other command, or a second signal, ends at once: every temporary
/// output is removed and the process exits with 128 + the signal (130, 143, 129). SIGPIPE gets
/// its default back, so writing to a closed pipe (`| head -1`) ends quietly (141), never a panic.
pub fn install_signals() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        // SAFETY: restoring a signal's default disposition at startup, before any thread.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return;
        };
        std::thread::spawn(move || {
            for sig in signals.forever() {
                let first = SIGNAL
                    .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
                    .is_ok();
                if first && POLLED.load(Ordering::SeqCst) {
                    flag().store(true, Ordering::SeqCst);
                    continue;
                }
                leidenfrost::output::files::remove_temporaries();
                std::process::exit(128 + sig);
            }
        });
    }
}

/// The flag a signal sets, so a run can stop cleanly and finish its outputs; a second signal
/// exits at once. Asking for it tells the signal handler that this command polls it.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    POLLED.store(true, Ordering::SeqCst);
    flag().clone()
}

/// The signal that interrupted this process, if one did.
pub fn interrupted_by() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}
