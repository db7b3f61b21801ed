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
pub struct CsvStream<T> {
    out: csv::Writer<Counted>,
    path: std::path::PathBuf,
    /// Rows written [-].
    pub rows: u64,
    row: std::marker::PhantomData<fn(&T)>,
}

impl<T> std::fmt::Debug for CsvStream<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvStream")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl<T: Columns> CsvStream<T> {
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
        s.out
            .write_record(T::COLUMNS)
            .map_err(|e| csv_error(path, e))?;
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
            out,
            path: path.to_path_buf(),
            rows,
            row: std::marker::PhantomData,
        }
    }

    /// The table as it stands, flushed and synced to its disk: rows, bytes and hash (kind
    /// `kind`), for a checkpoint. Only for a table made by [`CsvStream::create_marked`] or
    /// [`CsvStream::resume`].
    pub fn mark(&mut self, kind: &str) -> Result<crate::checkpoint::TableMark> {
        // Flushes the csv buffer, then `Counted` and its file buffer.
        self.out.flush().map_err(|e| Error::io(&self.path, e))?;
        let counted = self.out.get_ref();
        counted
            .inner
            .get_ref()
            .sync_data()
            .map_err(|e| Error::io(&self.path, e))?;
        let hash = counted
            .hash
            .clone()
            .ok_or_else(|| Error::Internal("a table marked without its hash".into()))?;
        use sha2::Digest;
        Ok(crate::checkpoint::TableMark {
            kind: kind.to_string(),
            rows: self.rows,
            bytes: counted.bytes,
            sha256: crate::hex(&hash.finalize()),
        })
    }

    /// Cuts the table back to `mark` (after a failed write: the rows after the last checkpoint
    /// go, the table is the checkpoint's again). Best effort.
    pub fn cut_to(&mut self, mark: &crate::checkpoint::TableMark) {
        let _ = self.out.flush();
        let counted = self.out.get_ref();
        let _ = counted.inner.get_ref().set_len(mark.bytes);
        let _ = counted.inner.get_ref().sync_data();
    }

    /// Appends one row.
    pub fn push(&mut self, row: &T) -> Result<()> {
        self.out
            .serialize(row)
            .map_err(|e| csv_error(&self.path, e))?;
        self.rows += 1;
        Ok(())
    }

    /// Flushes the table to its file.
    pub fn finish(&mut self) -> Result<()> {
        self.out.flush().map_err(|e| Error::io(&self.path, e))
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
}
