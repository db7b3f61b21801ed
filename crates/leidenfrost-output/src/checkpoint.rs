//! Checkpoint files of a run (`run --checkpoint`, `run --resume`): the world's state
//! ([`leidenfrost_world::sim::Snapshot`]) with what the outputs were when it was taken (each
//! table's rows, bytes and SHA-256; the recording's id and segments), versioned and checksummed,
//! written atomically.
//!
//! Layout: the magic line `LEIDENFROST-CHECKPOINT\n`, the format version (u32, little-endian),
//! the payload's length (u64) and its SHA-256 (32 bytes), then the payload: the length of the
//! description (u64), the description ([`Description`], CBOR) and the world's state (CBOR).
//! A file is written under a temporary name beside its target, synced, renamed over the target
//! and its directory synced: a checkpoint at its path is always a whole one, the last written.
//! A file that is truncated, corrupted (its checksum), of another format or another version of
//! the tool is refused by [`read`] with the reason, before any work.

use leidenfrost_model::error::{Error, Result};
use leidenfrost_world::sim::Identity;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::Path;

/// First bytes of every checkpoint file.
const MAGIC: &[u8] = b"LEIDENFROST-CHECKPOINT\n";
/// Version of the layout above.
const FORMAT: u32 = 1;
/// The tool's version a checkpoint is written by and must be resumed by.
pub const TOOL_VERSION: &str = env!("CARGO_PKG_VERSION");

/// One table as it stood at a checkpoint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TableMark {
    /// Which table: `tracks`, `impacts`, `deaths`.
    pub kind: String,
    /// Rows written (header not counted) [-].
    pub rows: u64,
    /// Bytes written, header included [B].
    pub bytes: u64,
    /// SHA-256 of those bytes, hex.
    pub sha256: String,
}

/// The recording as it stood at a checkpoint: its id, shared by every segment, and the segments
/// complete so far (paths as given).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordingMark {
    /// Rerun's recording id.
    pub id: String,
    /// Segments written and complete, in order.
    pub segments: Vec<String>,
}

/// What a checkpoint says of its run besides the world's state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Description {
    /// Version of the tool that wrote it.
    pub tool_version: String,
    /// The scene and the physics flags of the run.
    pub identity: Identity,
    /// Simulated time [s].
    pub t: f64,
    /// Whether the run had reached its duration.
    pub complete: bool,
    /// The tables, in the order tracks, impacts, deaths (those written).
    pub tables: Vec<TableMark>,
    /// The recording, if the run writes one.
    pub recording: Option<RecordingMark>,
    /// What the figures keep (the command line's own state, as JSON).
    pub figures: serde_json::Value,
}

/// A checkpoint read back.
pub struct Checkpoint {
    /// Its description.
    pub description: Description,
    /// The world's state (decoded by [`leidenfrost_world::sim::Snapshot::from_bytes`]).
    pub world: Vec<u8>,
}

/// Writes a checkpoint to `path` atomically (temporary file, fsync, rename, fsync of the
/// directory). Returns its size [B].
pub fn write(path: &Path, description: &Description, world: &[u8]) -> Result<u64> {
    let mut meta = Vec::new();
    ciborium::into_writer(description, &mut meta)
        .map_err(|e| Error::Internal(format!("the checkpoint does not serialise: {e}")))?;
    let mut payload = Vec::with_capacity(8 + meta.len() + world.len());
    payload.extend_from_slice(&(meta.len() as u64).to_le_bytes());
    payload.extend_from_slice(&meta);
    payload.extend_from_slice(world);
    let tmp = crate::files::temporary_path(path);
    let written = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(MAGIC)?;
        f.write_all(&FORMAT.to_le_bytes())?;
        f.write_all(&(payload.len() as u64).to_le_bytes())?;
        f.write_all(&Sha256::digest(&payload))?;
        f.write_all(&payload)?;
        f.sync_all()
    })();
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(crate::files::name_outputs(Error::io(path, e)));
    }
    sync_directory(path);
    Ok((MAGIC.len() + 4 + 8 + 32 + payload.len()) as u64)
}

/// Syncs the directory of `path`, so a rename in it survives a crash (best effort).
pub fn sync_directory(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// A checkpoint refused: `--resume FILE` with the reason.
fn refused(path: &Path, why: impl std::fmt::Display) -> Error {
    Error::invalid(
        "--resume",
        path.display(),
        &format!("a checkpoint this run can resume ({why})"),
    )
}

/// Reads the checkpoint at `path`, refusing (bad input, naming why) a file that is not one,
/// truncated, corrupted, of another format or written by another version of the tool.
pub fn read(path: &Path) -> Result<Checkpoint> {
    let bytes = std::fs::read(path).map_err(|e| Error::input(path, e))?;
    let head = MAGIC.len() + 4 + 8 + 32;
    if !bytes.starts_with(MAGIC) {
        return Err(refused(
            path,
            if MAGIC.starts_with(&bytes) {
                "it is truncated: it ends inside its header".to_string()
            } else {
                "it is not a leidenfrost checkpoint: it does not start with LEIDENFROST-CHECKPOINT"
                    .to_string()
            },
        ));
    }
    if bytes.len() < head {
        return Err(refused(path, "it is truncated: it ends inside its header"));
    }
    let format = u32::from_le_bytes(bytes[MAGIC.len()..MAGIC.len() + 4].try_into().unwrap());
    if format != FORMAT {
        return Err(refused(
            path,
            format!("it has format {format}; this build reads format {FORMAT}"),
        ));
    }
    let len = u64::from_le_bytes(bytes[MAGIC.len() + 4..MAGIC.len() + 12].try_into().unwrap());
    let payload = &bytes[head..];
    if (payload.len() as u64) < len {
        return Err(refused(
            path,
            format!(
                "it is truncated: {} bytes of its {} are there",
                bytes.len(),
                head as u64 + len
            ),
        ));
    }
    if payload.len() as u64 > len {
        return Err(refused(
            path,
            format!(
                "it has {} bytes after its end (corrupted)",
                payload.len() as u64 - len
            ),
        ));
    }
    if Sha256::digest(payload).as_slice() != &bytes[MAGIC.len() + 12..head] {
        return Err(refused(
            path,
            "it is corrupted: its contents do not match its SHA-256 checksum",
        ));
    }
    let meta_len = u64::from_le_bytes(
        payload
            .get(..8)
            .ok_or_else(|| refused(path, "its payload is empty"))?
            .try_into()
            .unwrap(),
    ) as usize;
    let meta = payload
        .get(8..8 + meta_len)
        .ok_or_else(|| refused(path, "its description runs past its end"))?;
    // The version first: a description of another version may not decode.
    let description: Description = ciborium::from_reader(meta).map_err(|e| {
        refused(
            path,
            format!("its description does not decode ({e}); another version of the tool?"),
        )
    })?;
    if description.tool_version != TOOL_VERSION {
        return Err(refused(
            path,
            format!(
                "it was written by leidenfrost {}; this is leidenfrost {TOOL_VERSION}, whose \
                 runs may differ: resume it with that version, or start again",
                description.tool_version
            ),
        ));
    }
    Ok(Checkpoint {
        description,
        world: payload[8 + meta_len..].to_vec(),
    })
}

/// Checks that the table at `path` begins with exactly the bytes `mark` was taken of (their
/// length and SHA-256) and cuts what follows them (rows a stopped run wrote after its last
/// checkpoint, which the resumed run writes again). Returns the file, positioned at its end, and
/// the hash of its bytes so far, to go on from. `what` names the table (its flag).
pub fn reopen_table(path: &Path, what: &str, mark: &TableMark) -> Result<(std::fs::File, Sha256)> {
    let stale = |why: String| {
        Error::invalid(
            what,
            path.display(),
            &format!(
                "the {} table the checkpoint was written with ({why}); give the table that run \
                 wrote, or start the run again",
                mark.kind
            ),
        )
    };
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .map_err(|e| stale(format!("it cannot be opened: {e}")))?;
    let len = f.metadata().map_err(|e| Error::input(path, e))?.len();
    if len < mark.bytes {
        return Err(stale(format!(
            "it has {len} bytes, fewer than the {} it had at the checkpoint",
            mark.bytes
        )));
    }
    let mut hash = Sha256::new();
    let mut left = mark.bytes;
    let mut buf = vec![0u8; 1 << 20];
    while left > 0 {
        let k = (buf.len() as u64).min(left) as usize;
        f.read_exact(&mut buf[..k])
            .map_err(|e| Error::input(path, e))?;
        hash.update(&buf[..k]);
        left -= k as u64;
    }
    let got = crate::hex(&hash.clone().finalize());
    if got != mark.sha256 {
        return Err(stale(format!(
            "its first {} bytes have SHA-256 {}, not the checkpoint's {}: it changed since",
            mark.bytes,
            &got[..16],
            &mark.sha256[..16.min(mark.sha256.len())]
        )));
    }
    if len > mark.bytes {
        f.set_len(mark.bytes).map_err(|e| Error::io(path, e))?;
    }
    f.seek(SeekFrom::Start(mark.bytes))
        .map_err(|e| Error::io(path, e))?;
    Ok((f, hash))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn description(version: &str) -> Description {
        Description {
            tool_version: version.to_string(),
            identity: Identity {
                scene: "0".repeat(64),
                fidelity: leidenfrost_world::scene::Fidelity::Map,
                spheres: 3,
            },
            t: 1.5,
            complete: false,
            tables: vec![TableMark {
                kind: "tracks".into(),
                rows: 2,
                bytes: 40,
                sha256: "ab".repeat(32),
            }],
            recording: None,
            figures: serde_json::Value::Null,
        }
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("leidenfrost-ck-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d.join("ck")
    }

    /// What is written reads back whole, its state bit for bit; no temporary file is left.
    #[test]
    fn a_checkpoint_reads_back_as_written() {
        let p = scratch("roundtrip");
        let state: Vec<u8> = (0..=255).collect();
        let size = write(&p, &description(TOOL_VERSION), &state).unwrap();
        assert_eq!(size, std::fs::metadata(&p).unwrap().len());
        let c = read(&p).unwrap();
        assert_eq!(c.world, state);
        assert_eq!(c.description.tables, description(TOOL_VERSION).tables);
        assert_eq!(c.description.t, 1.5);
        let names: Vec<_> = std::fs::read_dir(p.parent().unwrap()).unwrap().collect();
        assert_eq!(names.len(), 1, "only the checkpoint");
    }

    /// A checkpoint of another version of the tool is refused naming both versions.
    #[test]
    fn another_version_is_refused_naming_both() {
        let p = scratch("version");
        write(&p, &description("0.0.1"), b"state").unwrap();
        let e = read(&p).err().expect("refused").to_string();
        assert!(
            e.contains("leidenfrost 0.0.1") && e.contains(TOOL_VERSION),
            "{e}"
        );
        assert!(read(&p).err().unwrap().is_bad_input());
    }

    /// A table whose first bytes are the mark's is cut to them and reopened at their end; one
    /// that changed is refused.
    #[test]
    fn tables_are_checked_against_their_mark_and_cut_back() {
        let p = scratch("table");
        let kept = b"t,id\n0.0,1\n";
        let mark = TableMark {
            kind: "tracks".into(),
            rows: 1,
            bytes: kept.len() as u64,
            sha256: crate::hex(&Sha256::digest(kept)),
        };
        let mut longer = kept.to_vec();
        longer.extend_from_slice(b"0.1,1\n0.2,");
        std::fs::write(&p, &longer).unwrap();
        let (mut f, _) = reopen_table(&p, "--tracks", &mark).unwrap();
        f.write_all(b"next\n").unwrap();
        drop(f);
        assert_eq!(std::fs::read(&p).unwrap(), b"t,id\n0.0,1\nnext\n");
        std::fs::write(&p, b"t,id\n0.0,2\n").unwrap();
        let e = reopen_table(&p, "--tracks", &mark)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("changed since"), "{e}");
    }
}
