//! Long calls: the work runs on a thread of its own with the GIL released, while the calling
//! thread wakes every [`POLL`] to report progress and to let Python's signal handlers run
//! (Ctrl-C, a notebook's interrupt), which raise `KeyboardInterrupt`.

use leidenfrost::error::Error;
use leidenfrost::progress::{Progress, Reporter};
use pyo3::exceptions::{
    PyFileNotFoundError, PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError,
};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{RecvTimeoutError, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How often the waiting thread takes the GIL: well within the second a user waits for
/// Ctrl-C to act, and rare enough to cost nothing.
const POLL: Duration = Duration::from_millis(100);

/// One piece of work the library reports ([`leidenfrost::progress`]).
struct Piece {
    /// Its number, in the order the pieces started.
    id: u64,
    what: String,
    len: u64,
    pos: AtomicU64,
    done: AtomicBool,
}

/// The pieces of work in progress, newest last.
static PIECES: Mutex<Vec<Arc<Piece>>> = Mutex::new(Vec::new());

/// The next piece's number.
static NEXT: AtomicU64 = AtomicU64::new(0);

struct Slot(Arc<Piece>);

impl Progress for Slot {
    fn inc(&self, n: u64) {
        self.0.pos.fetch_add(n, Ordering::Relaxed);
    }

    fn set_position(&self, pos: u64) {
        self.0.pos.store(pos, Ordering::Relaxed);
    }

    fn finish(&self) {
        self.0.done.store(true, Ordering::Relaxed);
    }
}

/// Keeps the library's progress where the waiting thread reads it.
struct Pieces;

impl Reporter for Pieces {
    fn start(&self, len: u64, what: &str) -> Box<dyn Progress> {
        let piece = Arc::new(Piece {
            id: NEXT.fetch_add(1, Ordering::Relaxed),
            what: what.to_string(),
            len,
            pos: AtomicU64::new(0),
            done: AtomicBool::new(false),
        });
        if let Ok(mut p) = PIECES.lock() {
            p.retain(|p| !p.done.load(Ordering::Relaxed));
            p.push(piece.clone());
        }
        Box::new(Slot(piece))
    }
}

/// Installs the reporter (once per process).
pub fn install() {
    leidenfrost::progress::install(Box::new(Pieces));
}

/// The oldest unfinished piece of work (the outermost, when pieces run inside others or side
/// by side): (what, done, of, its number).
fn current() -> Option<(String, u64, u64, u64)> {
    let p = PIECES.lock().ok()?;
    p.iter()
        .find(|p| !p.done.load(Ordering::Relaxed))
        .map(|p| (p.what.clone(), p.pos.load(Ordering::Relaxed), p.len, p.id))
}

/// Runs `work` without the GIL. `progress(what, done, of, piece)` is called from the calling thread
/// while it runs. On a signal's exception (KeyboardInterrupt), `stop` is set and the work
/// waited for, so that it removes what it had begun to write; work without a stop flag is left
/// to finish on its own thread (it writes nothing) and the exception raised at once.
pub fn blocking<T: Send + 'static>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    stop: Option<Arc<AtomicBool>>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = channel();
    std::thread::Builder::new()
        .name("leidenfrost".into())
        .spawn(move || {
            let _ = tx.send(work());
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a thread: {e}")))?;
    let mut shown: Option<(String, u64, u64, u64)> = None;
    let mut rx = rx;
    loop {
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(value) => return Ok(value),
            Err(RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "internal error (please report it): the computation panicked",
                ));
            }
            Err(RecvTimeoutError::Timeout) => {}
        }
        let reported = match (progress, current()) {
            (Some(cb), Some(now)) if shown.as_ref() != Some(&now) => {
                let r = cb.call1((now.0.clone(), now.1, now.2, now.3)).map(|_| ());
                shown = Some(now);
                r
            }
            _ => Ok(()),
        };
        if let Err(e) = reported.and_then(|()| py.check_signals()) {
            if let Some(flag) = &stop {
                flag.store(true, Ordering::SeqCst);
                let _ = py.detach(move || rx.recv());
            }
            return Err(e);
        }
    }
}

/// The library's error as Python's: bad input a [`scene_error`] (a `ValueError`), except a file
/// that cannot be read (an `OSError`, `FileNotFoundError` if absent); an interruption
/// `KeyboardInterrupt`; a failed write an `OSError`; the rest a `RuntimeError`.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::Interrupted(_) => PyKeyboardInterrupt::new_err(message),
        Error::Input { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message)
        }
        Error::Io { .. } | Error::Output { .. } | Error::Input { .. } => {
            PyOSError::new_err(message)
        }
        e if e.is_bad_input() => scene_error(py, message),
        _ => PyRuntimeError::new_err(message),
    }
}

/// `leidenfrost.SceneError(message)` (a `ValueError`), or a plain `ValueError` if the pure
/// Python package is not there (the extension imported on its own).
pub fn scene_error(py: Python<'_>, message: String) -> PyErr {
    match py
        .import("leidenfrost._errors")
        .and_then(|m| m.getattr("SceneError"))
    {
        Ok(cls) => match cls.call1((message.clone(),)) {
            Ok(instance) => PyErr::from_value(instance),
            Err(_) => PyValueError::new_err(message),
        },
        Err(_) => PyValueError::new_err(message),
    }
}
