//! CSV tables.

use leidenfrost_model::error::{Error, Result};
use leidenfrost_world::sim::Observer;
use serde::Serialize;
use std::path::Path;

/// Writes `rows` as CSV to `path`, with a header from their field names. Whole-or-nothing
/// outputs go through [`crate::files::Outputs::csv`], which calls this on a temporary file.
pub fn write_csv<T: Serialize + Default>(path: &Path, rows: &[T]) -> Result<()> {
    if rows.is_empty() {
        // The header alone: the csv crate writes it with a first row only, so take the first
        // line of a default row's table.
        let mut probe = csv::Writer::from_writer(Vec::new());
        probe
            .serialize(T::default())
            .map_err(|e| csv_error(path, e))?;
        let bytes = probe
            .into_inner()
            .map_err(|e| Error::io(path, e.into_error()))?;
        let end = bytes
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| i + 1);
        return std::fs::write(path, &bytes[..end]).map_err(|e| Error::io(path, e));
    }
    let mut w = csv::Writer::from_path(path).map_err(|e| csv_error(path, e))?;
    for r in rows {
        w.serialize(r).map_err(|e| csv_error(path, e))?;
    }
    w.flush().map_err(|e| Error::io(path, e))
}

fn csv_error(path: &Path, e: csv::Error) -> Error {
    Error::io(path, std::io::Error::other(e.to_string()))
}

/// A row type whose column names are known without a row, so that a table with no rows still
/// has its header.
pub trait Columns: Serialize {
    /// The column names, in the order the rows serialise.
    const COLUMNS: &'static [&'static str];
}

impl Columns for leidenfrost_world::sim::TrackRow {
    const COLUMNS: &'static [&'static str] = &["t", "id", "x", "y", "z", "vx", "vy", "vz"];
}

impl Columns for leidenfrost_world::sim::ImpactRow {
    const COLUMNS: &'static [&'static str] = &[
        "t",
        "id",
        "v_in",
        "v_out",
        "energy_change",
        "contact_time",
        "mass",
    ];
}

impl Columns for leidenfrost_world::sim::DeathRow {
    const COLUMNS: &'static [&'static str] = &["t", "id", "cause", "impacts", "mass"];
}

/// A file writer that counts the bytes written and, for checkpoints, hashes them.
struct Counted {
    inner: std::io::BufWriter<std::fs::File>,
    hash: Option<sha2::Sha256>,
    bytes: u64,
}

impl std::io::Write for Counted {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let k = self.inner.write(buf)?;
        if let Some(h) = self.hash.as_mut() {
            sha2::Digest::update(h, &buf[..k]);
        }
        self.bytes += k as u64;
        Ok(k)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// A CSV table written row by row as a run produces it (nothing kept in memory), header first.
/// Write it to a temporary path from [`crate::files::Outputs::reserve`], so that the table
/// appears at its target only when the run ends.
///
/// [`CsvStream::in_background`] moves the formatting and writing to a thread of its own (a
/// crowd's tracks at 120 Hz are ~10 % of a run's work at map detail): rows go to it in batches
/// through a bounded queue, in order, so the file is the same bytes; a write that fails there
/// is reported by the next call here (a push soon after, or the next mark or finish).
pub struct CsvStream<T> {
    path: std::path::PathBuf,
    /// Rows written, or queued for the writing thread [-].
    pub rows: u64,
    way: Way<T>,
}

/// The table's CSV writer.
type Writer = csv::Writer<Counted>;

/// Where a table's rows are formatted and written.
enum Way<T> {
    /// The writer (boxed: it holds its buffers inline, ~0.5 kB).
    Here(Box<Writer>),
    Away(Away<T>),
}

/// Work for a table's writing thread.
enum Job<T> {
    Rows(Vec<T>),
    Call(Box<dyn FnOnce(&mut Writer) + Send>),
}

/// The calling side of a table written on its own thread.
struct Away<T> {
    /// Rows not yet handed over.
    pending: Vec<T>,
    queue: Option<std::sync::mpsc::SyncSender<Job<T>>>,
    thread: Option<std::thread::JoinHandle<()>>,
    /// The first failed write, for the next call to report; `failed` says there is one.
    failure: std::sync::Arc<std::sync::Mutex<Option<Error>>>,
    failed: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

/// Rows handed to the writing thread at once.
const BATCH_ROWS: usize = 2048;
/// Batches queued for the writing thread before a push waits for it (bounds the memory).
const QUEUED_BATCHES: usize = 16;

impl<T> std::fmt::Debug for CsvStream<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvStream")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .field("background", &matches!(self.way, Way::Away(_)))
            .finish_non_exhaustive()
    }
}

impl<T: Columns + Clone + Send + 'static> CsvStream<T> {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path) -> Result<CsvStream<T>> {
        Self::create_with(path, None)
    }

    /// As [`CsvStream::create`], keeping the SHA-256 of what it writes for checkpoints
    /// ([`CsvStream::mark`]).
    pub fn create_marked(path: &Path) -> Result<CsvStream<T>> {
        Self::create_with(path, Some(sha2::Sha256::default()))
    }

    fn create_with(path: &Path, hash: Option<sha2::Sha256>) -> Result<CsvStream<T>> {
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let mut s = Self::writer(path, file, hash, 0, 0);
        if let Way::Here(w) = &mut s.way {
            w.write_record(T::COLUMNS).map_err(|e| csv_error(path, e))?;
        }
        Ok(s)
    }

    /// The table at `path` continued where a checkpoint left it (`mark`): its bytes checked and
    /// what follows them cut ([`crate::checkpoint::reopen_table`]); `what` names it.
    pub fn resume(path: &Path, what: &str, mark: &crate::checkpoint::TableMark) -> Result<Self> {
        let (file, hash) = crate::checkpoint::reopen_table(path, what, mark)?;
        Ok(Self::writer(path, file, Some(hash), mark.bytes, mark.rows))
    }

    fn writer(
        path: &Path,
        file: std::fs::File,
        hash: Option<sha2::Sha256>,
        bytes: u64,
        rows: u64,
    ) -> CsvStream<T> {
        let out = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Counted {
                inner: std::io::BufWriter::new(file),
                hash,
                bytes,
            });
        CsvStream {
            path: path.to_path_buf(),
            rows,
            way: Way::Here(Box::new(out)),
        }
    }

    /// The same table, formatted and written from now on by a thread of its own.
    pub fn in_background(self) -> Result<CsvStream<T>> {
        let CsvStream { path, rows, way } = self;
        let Way::Here(mut out) = way else {
            return Ok(CsvStream { path, rows, way });
        };
        let (queue, jobs) = std::sync::mpsc::sync_channel::<Job<T>>(QUEUED_BATCHES);
        let failure = std::sync::Arc::new(std::sync::Mutex::new(None));
        let failed = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let (fail_to, flag, at) = (failure.clone(), failed.clone(), path.clone());
        let thread = std::thread::Builder::new()
            .name("leidenfrost-table".into())
            .spawn(move || {
                for job in jobs {
                    match job {
                        Job::Rows(rows) if !flag.load(std::sync::atomic::Ordering::Acquire) => {
                            if let Err(e) = rows.iter().try_for_each(|r| out.serialize(r)) {
                                *fail_to.lock().unwrap_or_else(|p| p.into_inner()) =
                                    Some(csv_error(&at, e));
                                flag.store(true, std::sync::atomic::Ordering::Release);
                            }
                        }
                        Job::Rows(_) => {}
                        Job::Call(call) => call(&mut out),
                    }
                }
            })
            .map_err(|e| {
                Error::Internal(format!("the table's writing thread did not start: {e}"))
            })?;
        Ok(CsvStream {
            path,
            rows,
            way: Way::Away(Away {
                pending: Vec::with_capacity(BATCH_ROWS),
                queue: Some(queue),
                thread: Some(thread),
                failure,
                failed,
            }),
        })
    }

    /// Runs `call` on the writer, here or on the writing thread after every row pushed before
    /// it (and reports a failed write first).
    fn on_writer<R: Send + 'static>(
        &mut self,
        call: impl FnOnce(&mut Writer) -> R + Send + 'static,
    ) -> Result<R> {
        match &mut self.way {
            Way::Here(out) => Ok(call(out)),
            Way::Away(away) => {
                away.hand_over(&self.path)?;
                let (reply, answer) = std::sync::mpsc::sync_channel(1);
                away.send(
                    Job::Call(Box::new(move |out| {
                        let _ = reply.send(call(out));
                    })),
                    &self.path,
                )?;
                let r = answer.recv().map_err(|_| away.gone(&self.path));
                away.check()?;
                r
            }
        }
    }

    /// The table as it stands, flushed and synced to its disk: rows, bytes and hash (kind
    /// `kind`), for a checkpoint. Only for a table made by [`CsvStream::create_marked`] or
    /// [`CsvStream::resume`].
    pub fn mark(&mut self, kind: &str) -> Result<crate::checkpoint::TableMark> {
        let (path, rows, kind) = (self.path.clone(), self.rows, kind.to_string());
        self.on_writer(move |out| {
            // Flushes the csv buffer, then `Counted` and its file buffer.
            out.flush().map_err(|e| Error::io(&path, e))?;
            let counted = out.get_ref();
            counted
                .inner
                .get_ref()
                .sync_data()
                .map_err(|e| Error::io(&path, e))?;
            let hash = counted
                .hash
                .clone()
                .ok_or_else(|| Error::Internal("a table marked without its hash".into()))?;
            use sha2::Digest;
            Ok(crate::checkpoint::TableMark {
                kind,
                rows,
                bytes: counted.bytes,
                sha256: crate::hex(&hash.finalize()),
            })
        })?
    }

    /// Cuts the table back to `mark` (after a failed write: the rows after the last checkpoint
    /// go, the table is the checkpoint's again). Best effort.
    pub fn cut_to(&mut self, mark: &crate::checkpoint::TableMark) {
        let bytes = mark.bytes;
        let cut = move |out: &mut Writer| {
            let _ = out.flush();
            let counted = out.get_ref();
            let _ = counted.inner.get_ref().set_len(bytes);
            let _ = counted.inner.get_ref().sync_data();
        };
        if let Way::Away(away) = &mut self.way {
            // What was not written yet goes anyway, and a failed write is why we are here:
            // the thread writes again, with no failure left to report.
            away.pending.clear();
            *away.failure.lock().unwrap_or_else(|p| p.into_inner()) = None;
            away.failed
                .store(false, std::sync::atomic::Ordering::Release);
        }
        let _ = self.on_writer(cut);
    }

    /// Appends one row.
    pub fn push(&mut self, row: &T) -> Result<()> {
        match &mut self.way {
            Way::Here(out) => out.serialize(row).map_err(|e| csv_error(&self.path, e))?,
            Way::Away(away) => {
                away.check()?;
                away.pending.push(row.clone());
                if away.pending.len() >= BATCH_ROWS {
                    away.hand_over(&self.path)?;
                }
            }
        }
        self.rows += 1;
        Ok(())
    }

    /// Flushes the table to its file.
    pub fn finish(&mut self) -> Result<()> {
        let path = self.path.clone();
        self.on_writer(move |out| out.flush().map_err(|e| Error::io(&path, e)))?
    }
}

impl<T> Away<T> {
    /// The first failed write, if any (taken: reported once).
    fn check(&mut self) -> Result<()> {
        if self.failed.load(std::sync::atomic::Ordering::Acquire)
            && let Some(e) = self
                .failure
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .take()
        {
            return Err(e);
        }
        Ok(())
    }

    fn send(&mut self, job: Job<T>, path: &Path) -> Result<()> {
        match &self.queue {
            Some(q) => q.send(job).map_err(|_| self.gone(path)),
            None => Err(self.gone(path)),
        }
    }

    /// Hands the pending rows to the writing thread.
    fn hand_over(&mut self, path: &Path) -> Result<()> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let rows = std::mem::replace(&mut self.pending, Vec::with_capacity(BATCH_ROWS));
        self.send(Job::Rows(rows), path)
    }

    fn gone(&self, path: &Path) -> Error {
        Error::Internal(format!(
            "the writing thread of {} stopped (it panicked)",
            path.display()
        ))
    }
}

impl<T> Drop for Away<T> {
    /// Hands over what is left and waits for the thread to write it (the writer flushes as it
    /// drops, as a table written here does).
    fn drop(&mut self) {
        if !self.pending.is_empty()
            && let Some(q) = &self.queue
        {
            let _ = q.send(Job::Rows(std::mem::take(&mut self.pending)));
        }
        self.queue = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The tracks table as a world observer.
impl Observer for CsvStream<leidenfrost_world::sim::TrackRow> {
    fn tracks(&mut self, _t: f64, rows: &[leidenfrost_world::sim::TrackRow]) -> Result<()> {
        rows.iter().try_for_each(|r| self.push(r))
    }
}

/// The deaths table as a world observer.
impl Observer for CsvStream<leidenfrost_world::sim::DeathRow> {
    fn death(&mut self, row: &leidenfrost_world::sim::DeathRow) -> Result<()> {
        self.push(row)
    }
}

/// The impacts table as a world observer.
impl Observer for CsvStream<leidenfrost_world::sim::ImpactRow> {
    fn impact(&mut self, row: &leidenfrost_world::sim::ImpactRow) -> Result<()> {
        self.push(row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use leidenfrost_world::sim::{ImpactRow, TrackRow};

    /// The header serde writes for one row.
    fn serde_header<T: Serialize>(row: &T) -> Vec<String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(row).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        text.lines()
            .next()
            .unwrap()
            .split(',')
            .map(String::from)
            .collect()
    }

    fn check_columns<T: Columns>(row: &T) {
        assert_eq!(serde_header(row), T::COLUMNS);
    }

    #[test]
    fn columns_are_the_serialised_field_names() {
        check_columns(&TrackRow {
            t: 0.0,
            id: 0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
            vx: 0.0,
            vy: 0.0,
            vz: 0.0,
        });
        check_columns(&ImpactRow {
            t: 0.0,
            id: 0,
            v_in: 0.0,
            v_out: 0.0,
            energy_change: 0.0,
            contact_time: 0.0,
            mass: 0.0,
        });
        check_columns(&leidenfrost_world::sim::DeathRow {
            t: 0.0,
            id: 0,
            cause: leidenfrost_world::sim::Cause::BoiledAway,
            impacts: 0,
            mass: 0.0,
        });
    }

    #[test]
    fn a_streamed_table_reads_back_and_an_empty_one_has_its_header() {
        let dir =
            std::env::temp_dir().join(format!("leidenfrost-csvstream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (full, empty) = (dir.join("full.csv"), dir.join("empty.csv"));
        let rows: Vec<ImpactRow> = (0..3)
            .map(|i| ImpactRow {
                t: 0.1 * i as f64,
                id: i,
                v_in: 0.5,
                v_out: 0.6,
                energy_change: 1e-6,
                contact_time: 6e-3,
                mass: 3e-4,
            })
            .collect();
        let mut s = CsvStream::<ImpactRow>::create(&full).unwrap();
        rows.iter().for_each(|r| s.push(r).unwrap());
        s.finish().unwrap();
        let mut whole = dir.join("whole.csv");
        write_csv(&whole, &rows).unwrap();
        assert_eq!(
            std::fs::read_to_string(&full).unwrap(),
            std::fs::read_to_string(&whole).unwrap(),
            "streamed and whole tables agree"
        );
        CsvStream::<TrackRow>::create(&empty)
            .unwrap()
            .finish()
            .unwrap();
        assert_eq!(
            std::fs::read_to_string(&empty).unwrap(),
            "t,id,x,y,z,vx,vy,vz\n"
        );
        // A whole table with no rows has its header too (the same as the streamed one's).
        let none = dir.join("none.csv");
        write_csv::<ImpactRow>(&none, &[]).unwrap();
        let header = std::fs::read_to_string(&full).unwrap();
        assert_eq!(
            std::fs::read_to_string(&none).unwrap(),
            header.lines().next().unwrap().to_string() + "\n"
        );
        whole.pop();
        std::fs::remove_dir_all(&whole).ok();
    }

    fn impact_rows(n: usize) -> Vec<ImpactRow> {
        (0..n)
            .map(|i| ImpactRow {
                t: 1e-3 * i as f64,
                id: i % 97,
                v_in: 0.5 + 1e-4 * i as f64,
                v_out: 0.6,
                energy_change: -1e-6 * (i as f64).sqrt(),
                contact_time: 6e-3,
                mass: 3e-4,
            })
            .collect()
    }

    #[test]
    fn a_table_written_in_the_background_is_the_same_bytes_with_the_same_marks() {
        let dir = std::env::temp_dir().join(format!("leidenfrost-bg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rows = impact_rows(3 * BATCH_ROWS + 17);
        let mut marks = Vec::new();
        for background in [false, true] {
            let path = dir.join(format!("impacts-{background}.csv"));
            let mut s = CsvStream::<ImpactRow>::create_marked(&path).unwrap();
            if background {
                s = s.in_background().unwrap();
            }
            let mut these = Vec::new();
            for (i, r) in rows.iter().enumerate() {
                s.push(r).unwrap();
                if i % 2500 == 7 {
                    these.push(s.mark("impacts").unwrap());
                }
            }
            these.push(s.mark("impacts").unwrap());
            s.finish().unwrap();
            let whole = std::fs::read(&path).unwrap();
            // Cut back to the second mark (after a failed write): the table is the mark's.
            s.cut_to(&these[1]);
            drop(s);
            let cut = std::fs::read(&path).unwrap();
            assert_eq!(cut.len() as u64, these[1].bytes);
            assert_eq!(cut[..], whole[..cut.len()]);
            marks.push((these, whole));
        }
        let (here, away) = (&marks[0], &marks[1]);
        assert_eq!(here.0.len(), 4);
        for (a, b) in here.0.iter().zip(&away.0) {
            assert_eq!((a.rows, a.bytes, &a.sha256), (b.rows, b.bytes, &b.sha256));
        }
        assert_eq!(here.1, away.1, "the same bytes");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_failed_write_in_the_background_is_reported() {
        // /dev/full refuses every write (ENOSPC): the table must say so, by a push or by its
        // finish, never end as if written.
        let full = Path::new("/dev/full");
        assert!(
            full.exists() || !cfg!(target_os = "linux"),
            "Linux has /dev/full"
        );
        if !full.exists() {
            return;
        }
        let mut s = CsvStream::<ImpactRow>::create(full)
            .unwrap()
            .in_background()
            .unwrap();
        let rows = impact_rows(4 * BATCH_ROWS);
        let pushed = rows.iter().try_for_each(|r| s.push(r));
        let err = pushed
            .and_then(|()| s.finish())
            .expect_err("the write fails");
        let text = err.to_string();
        assert!(text.contains("/dev/full"), "{text}");
        // Reported once; the table stays usable as a value and drops without hanging.
        drop(s);
    }
}
