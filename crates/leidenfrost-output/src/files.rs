//! Output files that appear whole or not at all.
//!
//! A command names the files it reads ([`Outputs::with_inputs`], [`Outputs::reads`]: files, and
//! directories whose files it reads) and all its outputs up front ([`Outputs::check`]): each
//! output must be a new or regular file in an existing directory, none of the files read (by
//! path or by identity: no link to one either), no two the same file, and creatable beside
//! its target under its temporary name (a parent that is a file, an unwritable directory or a
//! name over 255 bytes is refused before the work). Every output is then written to a
//! temporary file beside its target (`.name.<pid>-<n>.partial.ext`; a name over 190 bytes is
//! cut and hashed there, so any legal name works) and renamed into place only when the whole
//! command has succeeded ([`Outputs::commit`]); dropped without a commit (an error, a panic
//! unwinding), the temporary files are removed.

use leidenfrost_model::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Every temporary path handed out in this process, for [`remove_temporaries`].
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes every temporary file or directory of this process that is still there (outputs not
/// yet renamed into place): what a process ending on a signal calls before it exits.
pub fn remove_temporaries() {
    let paths = match TEMPORARIES.lock() {
        Ok(g) => g.clone(),
        Err(p) => p.into_inner().clone(),
    };
    paths.iter().for_each(|p| remove(p));
}

/// Longest file name (bytes) most filesystems accept (ext4, XFS, btrfs, tmpfs: 255).
const NAME_MAX: usize = 255;
/// Longest target name kept whole inside its temporary name; longer ones are cut and given a
/// hash of the whole name, so the temporary name stays within [`NAME_MAX`] for any legal name:
/// 1 + 190 + 1 + 10 (pid) + 1 + 20 (counter) + 8 (`.partial`) + 17 (extension) = 248 bytes.
const KEPT_NAME: usize = 190;
/// Longest extension (with its dot) repeated at the end of a temporary name.
const KEPT_EXTENSION: usize = 17;

/// The bytes of a file name (lossless on Unix).
fn name_bytes(name: &std::ffi::OsStr) -> Vec<u8> {
    name.as_encoded_bytes().to_vec()
}

/// A file name from bytes made of [`name_bytes`] pieces and ASCII.
fn name_from(bytes: Vec<u8>) -> std::ffi::OsString {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStringExt;
        std::ffi::OsString::from_vec(bytes)
    }
    #[cfg(not(unix))]
    {
        String::from_utf8_lossy(&bytes).into_owned().into()
    }
}

/// The part of a temporary name that stands for its target's name `name`: the name itself,
/// or for a name longer than [`KEPT_NAME`] bytes its first bytes, `~` and a hash (FNV-1a,
/// 16 hex digits) of the whole name. The same for every temporary of one target, so that
/// [`remove_stale_temporaries`] finds them.
fn temporary_key(name: &[u8]) -> Vec<u8> {
    if name.len() <= KEPT_NAME {
        return name.to_vec();
    }
    let hash = name.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    });
    let mut cut = KEPT_NAME - 17;
    // Not inside a UTF-8 sequence (continuation bytes are 0b10xxxxxx).
    while cut > 0 && name[cut] & 0xc0 == 0x80 {
        cut -= 1;
    }
    let mut key = name[..cut].to_vec();
    key.extend_from_slice(format!("~{hash:016x}").as_bytes());
    key
}

/// A temporary name beside `target`, unique within this process and marked as partial:
/// `run.rrd` becomes `.run.rrd.<pid>-<n>.partial.rrd` (the extension kept for tools that look
/// at it). For any legal name (up to 255 bytes) the temporary name is legal too: a name
/// longer than 190 bytes is cut and hashed ([`temporary_key`]), an extension longer than 16
/// bytes is not repeated.
pub(crate) fn temporary_path(target: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = target.file_name().map(name_bytes).unwrap_or_default();
    let ext = target
        .extension()
        .map(|e| {
            let mut x = b".".to_vec();
            x.extend(name_bytes(e));
            x
        })
        .filter(|e| e.len() <= KEPT_EXTENSION)
        .unwrap_or_default();
    let mut file = b".".to_vec();
    file.extend(temporary_key(&name));
    file.extend_from_slice(format!(".{}-{n}.partial", std::process::id()).as_bytes());
    file.extend(ext);
    debug_assert!(file.len() <= NAME_MAX || name.len() > NAME_MAX);
    let path = target.with_file_name(name_from(file));
    if let Ok(mut g) = TEMPORARIES.lock() {
        g.push(path.clone());
    }
    path
}

/// Whether `path` names a temporary file of [`temporary_path`].
pub fn is_temporary(path: &Path) -> bool {
    path.file_name()
        .map(|n| n.to_string_lossy())
        .is_some_and(|n| n.starts_with('.') && n.contains(".partial"))
}

/// The target a temporary path of this process stands for (or a file inside a temporary
/// directory: the same file inside its target), if it is one (for messages).
fn target_of(temporary: &str) -> Option<PathBuf> {
    let g = STAGED_TARGETS.lock().ok()?;
    g.iter().find_map(|(t, target)| {
        let t = t.to_string_lossy();
        let rest = temporary.strip_prefix(t.as_ref())?;
        match rest.strip_prefix('/') {
            _ if rest.is_empty() => Some(target.clone()),
            Some(inside) => Some(target.join(inside)),
            None => None,
        }
    })
}

/// Temporary paths handed out by [`Outputs::reserve`], with their targets.
static STAGED_TARGETS: Mutex<Vec<(PathBuf, PathBuf)>> = Mutex::new(Vec::new());

/// An error on an output's temporary file named by its target as well: `writing t.csv
/// (as .t.csv.123-0.partial.csv): No space left on device`. Other errors are returned as
/// they are.
pub fn name_outputs(e: Error) -> Error {
    match e {
        Error::Io { path, source } => match target_of(&path) {
            Some(t) => Error::Io {
                path: format!("{} (written as {path})", t.display()),
                source,
            },
            None => Error::Io { path, source },
        },
        Error::Output { path, message } => match target_of(&path) {
            Some(t) => Error::Output {
                path: format!("{} (written as {path})", t.display()),
                message,
            },
            None => Error::Output { path, message },
        },
        other => other,
    }
}

/// Removes what killed processes left beside `target`: its temporary names
/// (`.name.<pid>-<n>.partial...`) whose process is no longer running. Those of a live process
/// (another run writing the same target) are left alone. Linux only (`/proc`); elsewhere such
/// files are ignored, never mistaken for outputs.
fn remove_stale_temporaries(target: &Path) {
    let (Some(dir), Some(name)) = (target.parent(), target.file_name()) else {
        return;
    };
    if !Path::new("/proc/self").exists() {
        return;
    }
    // `.key.<pid>-<n>.partial.ext`, or a writer's own temporary of that (`..key.<pid>-...`).
    let mut prefix = temporary_key(&name_bytes(name));
    prefix.push(b'.');
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let file = name_bytes(&e.file_name());
        // One dot before the key, or two for a writer's own temporary of a temporary.
        let Some(rest) = [1, 2].into_iter().find_map(|dots| {
            (file.len() > dots && file[..dots].iter().all(|&b| b == b'.'))
                .then(|| file[dots..].strip_prefix(prefix.as_slice()))
                .flatten()
        }) else {
            continue;
        };
        let rest = String::from_utf8_lossy(rest);
        let pid = rest.split('-').next().and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid
            && rest.contains(".partial")
            && pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
        {
            let p = e.path();
            if p.is_dir() {
                let _ = std::fs::remove_dir_all(&p);
            } else {
                let _ = std::fs::remove_file(&p);
            }
        }
    }
}

/// Where response maps are cached by default: `$LEIDENFROST_CACHE`, else
/// `$XDG_CACHE_HOME/leidenfrost`, else `~/.cache/leidenfrost`, else a folder in the system's
/// temporary directory.
pub fn default_cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("LEIDENFROST_CACHE") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("leidenfrost");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".cache").join("leidenfrost");
    }
    std::env::temp_dir().join("leidenfrost-cache")
}

/// Removes what killed processes left beside `target` (made absolute first): its temporary
/// names whose process is no longer running, as [`Outputs::check`] does for its outputs.
pub fn remove_stale(target: &Path) {
    if let Ok(full) = canonical(target) {
        remove_stale_temporaries(&full);
    }
}

/// Checks a directory the command writes into as it goes, created if missing (a cache, an
/// ensemble's directory; `what` names it): it is a directory, or it does not exist yet and
/// the nearest existing one above it is a directory, so it can be created. Refusals are bad
/// input, found before the work rather than after.
pub fn check_directory(what: &str, dir: &Path) -> Result<()> {
    let refuse = |why: String| Error::invalid(what, dir.display(), &why);
    let mut p = dir;
    loop {
        match std::fs::metadata(p) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) if p == dir => return Err(refuse("a directory (this is a file)".into())),
            Ok(_) => {
                return Err(refuse(format!(
                    "a directory, or a new one in an existing directory ({} is a file)",
                    p.display()
                )));
            }
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(refuse(format!("a directory that can be used ({e})")));
            }
            Err(_) => {}
        }
        match p.parent() {
            Some(up) if !up.as_os_str().is_empty() => p = up,
            // A relative path: the working directory is above it.
            _ => return Ok(()),
        }
    }
}

/// One output: where it goes and where it is written first.
#[derive(Debug)]
struct Staged {
    target: PathBuf,
    temporary: PathBuf,
}

/// A command's outputs, checked up front, written aside and renamed together at the end.
#[derive(Debug, Default)]
pub struct Outputs {
    /// The files the command reads (none may be written).
    inputs: Vec<Input>,
    /// Targets accepted by [`Outputs::check`], canonical, with the flag or key naming each.
    checked: Vec<(PathBuf, String)>,
    staged: Vec<Staged>,
}

/// A file the command reads: its canonical path and, where it exists, its identity (device
/// and inode), so that a hard link to it is told apart from another file too.
#[derive(Debug)]
struct Input {
    path: PathBuf,
    identity: Option<(u64, u64)>,
}

/// Most files taken from the directories a command reads (a bound on the walk).
const MAX_INPUT_FILES: usize = 1_000_000;

/// The device and inode of an existing file.
fn identity(meta: &std::fs::Metadata) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        Some((meta.dev(), meta.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        None
    }
}

/// `path` made absolute and canonical as far as it exists: its parent canonicalised, then its
/// file name (the file itself may not exist yet).
fn canonical(path: &Path) -> std::io::Result<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Ok(p);
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::other("the path names no file"))?;
    let parent = parent.canonicalize()?;
    if !parent.is_dir() {
        return Err(std::io::Error::other(format!(
            "{} is not a directory",
            parent.display()
        )));
    }
    Ok(parent.join(name))
}

impl Outputs {
    /// Outputs of a command that reads no files.
    pub fn new() -> Self {
        Self::default()
    }

    /// Outputs of a command that reads `inputs` (none of which may be written): files, and
    /// directories, all of whose files (recursively) the command may read.
    pub fn with_inputs<'a>(inputs: impl IntoIterator<Item = &'a Path>) -> Self {
        let mut out = Outputs::new();
        for p in inputs {
            out.reads(p);
        }
        out
    }

    /// Adds an input: a file the command reads, or a directory every file inside which
    /// (recursively, not following links to directories) it may read. None may be written.
    pub fn reads(&mut self, path: &Path) -> &mut Self {
        let mut pending = vec![path.to_path_buf()];
        let mut taken = 0;
        while let Some(p) = pending.pop() {
            taken += 1;
            if taken > MAX_INPUT_FILES {
                break;
            }
            let Ok(full) = canonical(&p) else { continue };
            match std::fs::metadata(&full) {
                Ok(meta) if meta.is_dir() => {
                    // Links to directories are not followed: the walk stays inside `path`.
                    let top = p == path;
                    let linked = std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_symlink());
                    if (top || !linked)
                        && let Ok(entries) = std::fs::read_dir(&full)
                    {
                        pending.extend(entries.flatten().map(|e| e.path()));
                    }
                }
                meta => self.inputs.push(Input {
                    identity: meta.ok().as_ref().and_then(identity),
                    path: full,
                }),
            }
        }
        self
    }

    /// The input `full` (canonical) is, if any: the same path or the same file.
    fn input_at(&self, full: &Path) -> Option<&Input> {
        let id = std::fs::metadata(full).ok().as_ref().and_then(identity);
        self.inputs
            .iter()
            .find(|i| i.path == full || (id.is_some() && i.identity == id))
    }

    /// Checks each output (`what` names it, e.g. `--tracks` or `output.tracks`) before any work:
    /// its directory exists (and is a directory), it is not a directory or a device or other
    /// non-regular file, not one of the files the command reads (nor a link to one), not the
    /// same file as another output, and a file can be created beside it under its temporary
    /// name (the directory is writable, the name not too long). Refusals are bad input.
    pub fn check(&mut self, what: &str, target: &Path) -> Result<()> {
        let refuse = |why: &str| Error::invalid(what, target.display(), why);
        if target.file_name().is_none() {
            return Err(refuse("a file path"));
        }
        let full = canonical(target).map_err(|e| {
            refuse(&format!(
                "a file in an existing directory (the directory cannot be used: {e})"
            ))
        })?;
        if let Ok(meta) = std::fs::metadata(&full) {
            if meta.is_dir() {
                return Err(refuse("a file path, not a directory"));
            }
            if !meta.is_file() {
                return Err(refuse(
                    "a regular file or a new one (not a device, pipe or socket)",
                ));
            }
        }
        if let Some(input) = self.input_at(&full) {
            return Err(refuse(&format!(
                "a file that is not one of the command's inputs (it is the input {})",
                input.path.display()
            )));
        }
        if let Some((_, other)) = self.checked.iter().find(|(p, _)| *p == full) {
            return Err(refuse(&format!("a file other than {other}'s")));
        }
        remove_stale_temporaries(&full);
        probe(&full, false).map_err(|why| refuse(&why))?;
        self.checked.push((full, what.to_string()));
        Ok(())
    }

    /// Checks a directory output (`what` names it): its parent exists (and is a directory) and
    /// it does not, it is none of the files the command reads, and a directory can be made
    /// under its temporary name. What killed processes left beside it is removed, as for files.
    pub fn check_new_dir(&mut self, what: &str, target: &Path) -> Result<()> {
        let refuse = |why: &str| Error::invalid(what, target.display(), why);
        if target.exists() {
            return Err(refuse(
                "a new directory (this one exists; remove it or name another)",
            ));
        }
        let full = canonical(target).map_err(|e| {
            refuse(&format!(
                "a new directory in an existing one (the parent cannot be used: {e})"
            ))
        })?;
        if self.input_at(&full).is_some() || self.checked.iter().any(|(p, _)| *p == full) {
            return Err(refuse("a path no other input or output uses"));
        }
        remove_stale_temporaries(&full);
        probe(&full, true).map_err(|why| refuse(&why))?;
        self.checked.push((full, what.to_string()));
        Ok(())
    }

    /// A temporary path to write `target` to; renamed to `target` at [`Outputs::commit`].
    pub fn reserve(&mut self, target: &Path) -> PathBuf {
        let temporary = temporary_path(target);
        if let Ok(mut g) = STAGED_TARGETS.lock() {
            g.push((temporary.clone(), target.to_path_buf()));
        }
        self.staged.push(Staged {
            target: target.to_path_buf(),
            temporary: temporary.clone(),
        });
        temporary
    }

    /// Writes `target` through `write` into its temporary file.
    pub fn write(&mut self, target: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
        let temporary = self.reserve(target);
        write(&temporary)
    }

    /// Writes `rows` as a CSV table to `target`.
    pub fn csv<T: serde::Serialize + Default>(&mut self, target: &Path, rows: &[T]) -> Result<()> {
        self.write(target, |tmp| crate::table::write_csv(tmp, rows))
    }

    /// Renames the output `target` into place now (its temporary synced by the writer first) and
    /// leaves it out of [`Outputs::commit`] and of the removal on drop: a table that a
    /// checkpointed run goes on appending to at its target (the writer's open file follows the
    /// rename). Does nothing for a target not staged (already in place).
    pub fn settle(&mut self, target: &Path) -> Result<()> {
        let Some(k) = self.staged.iter().position(|s| s.target == target) else {
            return Ok(());
        };
        let s = self.staged.remove(k);
        if let Err(e) = std::fs::rename(&s.temporary, &s.target) {
            remove(&s.temporary);
            return Err(Error::io(&s.target, e));
        }
        crate::checkpoint::sync_directory(&s.target);
        Ok(())
    }

    /// Renames every output into place, in the order written. A file already at a target is
    /// replaced only here. If a rename fails, the temporaries not yet renamed are removed.
    pub fn commit(mut self) -> Result<()> {
        let staged = std::mem::take(&mut self.staged);
        for (k, s) in staged.iter().enumerate() {
            if let Err(e) = std::fs::rename(&s.temporary, &s.target) {
                staged[k..].iter().for_each(|s| remove(&s.temporary));
                return Err(Error::io(&s.target, e));
            }
        }
        Ok(())
    }
}

/// Removes a temporary file or directory, if it is there.
fn remove(temporary: &Path) {
    if temporary.is_dir() {
        let _ = std::fs::remove_dir_all(temporary);
    } else {
        let _ = std::fs::remove_file(temporary);
    }
}

/// Whether a file (or with `dir` a directory) can be made under a temporary name of `full`
/// (canonical): made and removed again at once. Else why not, as the accepted range.
fn probe(full: &Path, dir: bool) -> std::result::Result<(), String> {
    let len = full.file_name().map_or(0, |n| n.len());
    if len > NAME_MAX {
        return Err(format!(
            "a file name of at most {NAME_MAX} bytes (this one has {len})"
        ));
    }
    let tmp = temporary_path(full);
    let made = if dir {
        std::fs::create_dir(&tmp)
    } else {
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map(drop)
    };
    match made {
        Ok(()) => {
            remove(&tmp);
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
        Err(e) => Err(format!(
            "a path in a directory where this process can create files (creating {} failed: \
             {e})",
            tmp.display()
        )),
    }
}

impl Drop for Outputs {
    /// Removes the temporary files (or directories) of outputs never committed.
    fn drop(&mut self) {
        self.staged.iter().for_each(|s| remove(&s.temporary));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("leidenfrost-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn listing(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn outputs_appear_together_at_commit_and_not_at_all_without() {
        let d = dir("commit");
        let (a, b) = (d.join("a.csv"), d.join("b.csv"));
        let mut out = Outputs::new();
        out.check("--a", &a).unwrap();
        out.check("--b", &b).unwrap();
        out.csv(&a, &[(1, 2)]).unwrap();
        out.write(&b, |p| std::fs::write(p, "x").map_err(|e| Error::io(p, e)))
            .unwrap();
        assert!(!a.exists() && !b.exists(), "nothing before the commit");
        out.commit().unwrap();
        assert_eq!(listing(&d), ["a.csv", "b.csv"]);

        let c = d.join("c.csv");
        {
            let mut out = Outputs::new();
            out.csv(&c, &[(1, 2)]).unwrap();
            let failed = out.write(&d.join("d.csv"), |_| Err(Error::Internal("x".into())));
            assert!(failed.is_err());
        }
        assert_eq!(
            listing(&d),
            ["a.csv", "b.csv"],
            "no output, no temporary file"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn bad_targets_are_refused_naming_the_flag() {
        let d = dir("check");
        let input = d.join("scene.toml");
        std::fs::write(&input, "x").unwrap();
        let mut out = Outputs::with_inputs([input.as_path()]);
        let why = |r: Result<()>| r.unwrap_err().to_string();
        assert!(why(out.check("--tracks", &input)).contains("--tracks"));
        assert!(why(out.check("--plot", &d)).contains("not a directory"));
        assert!(
            why(out.check("--plot", &d.join("no/such/dir/p.png"))).contains("existing directory")
        );
        assert!(why(out.check("--audio", Path::new("/dev/null"))).contains("not a device"));
        out.check("--tracks", &d.join("t.csv")).unwrap();
        let twice = why(out.check("--impacts", &d.join(".").join("t.csv")));
        assert!(
            twice.contains("--impacts") && twice.contains("--tracks"),
            "{twice}"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn files_inside_input_directories_and_links_to_inputs_are_protected() {
        let d = dir("inputs");
        std::fs::create_dir_all(d.join("ens/members/00000")).unwrap();
        for f in [
            "ens/plan.json",
            "ens/members/00000/summary.json",
            "scene.toml",
        ] {
            std::fs::write(d.join(f), "x").unwrap();
        }
        std::fs::hard_link(d.join("scene.toml"), d.join("linked.toml")).unwrap();
        let mut out =
            Outputs::with_inputs([d.join("ens/members").as_path(), &d.join("scene.toml")]);
        out.reads(&d.join("ens/plan.json"));
        let why = |r: Result<()>| r.unwrap_err().to_string();
        for (flag, p) in [
            ("--out", "ens/members/00000/summary.json"),
            ("--out", "ens/plan.json"),
            ("--plot", "linked.toml"),
            (
                "--plot",
                "ens/members/00000/../../members/00000/summary.json",
            ),
        ] {
            let e = why(out.check(flag, &d.join(p)));
            assert!(e.contains(flag) && e.contains("is the input"), "{p}: {e}");
        }
        // Other files of the directory above are free.
        out.check("--out", &d.join("ens/merged.csv")).unwrap();
        assert_eq!(std::fs::read_to_string(d.join("scene.toml")).unwrap(), "x");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_parent_that_is_a_file_and_a_name_too_long_are_refused_before_the_work() {
        let d = dir("parent");
        std::fs::write(d.join("file"), "x").unwrap();
        let mut out = Outputs::new();
        let why = |r: Result<()>| r.unwrap_err().to_string();
        let e = why(out.check("--tracks", &d.join("file/t.csv")));
        assert!(
            e.contains("--tracks") && e.contains("not a directory"),
            "{e}"
        );
        let e = why(out.check_new_dir("--out", &d.join("file/frames")));
        assert!(e.contains("--out"), "{e}");
        let e = why(out.check("--plot", &d.join("x".repeat(256))));
        assert!(
            e.contains("--plot") && e.contains("at most 255 bytes"),
            "{e}"
        );
        // Every legal length works, with or without an extension, and leaves nothing behind.
        for n in [1, 100, 189, 190, 191, 200, 240, 250, 255] {
            for ext in ["", ".csv", ".averyveryverylongextension"] {
                let name = format!("{}{ext}", "é".repeat(n / 2) + &"y".repeat(n % 2));
                let name = &name[..name.len().min(255)];
                let target = d.join(name);
                let mut out = Outputs::new();
                out.check("--out", &target).unwrap();
                out.write(&target, |p| {
                    std::fs::write(p, "z").map_err(|e| Error::io(p, e))
                })
                .unwrap();
                out.commit().unwrap();
                assert_eq!(std::fs::read_to_string(&target).unwrap(), "z");
                std::fs::remove_file(&target).unwrap();
            }
        }
        assert_eq!(listing(&d), ["file"]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn stale_temporaries_of_long_names_are_removed() {
        let d = dir("stale-long");
        let target = d.join(format!("{}.csv", "n".repeat(240)));
        let own = temporary_path(&target);
        let name = own.file_name().unwrap().to_string_lossy().into_owned();
        assert!(name.len() <= 255 && name.starts_with('.') && is_temporary(&own));
        // The same name from a process that is gone (pid 999999 is beyond pid_max).
        let dead = name.replace(&format!(".{}-", std::process::id()), ".999999-");
        std::fs::write(d.join(&dead), "junk").unwrap();
        let other = d.join(format!(".{}.999999-0.partial.csv", "m".repeat(200)));
        std::fs::write(&other, "someone else's").unwrap();
        Outputs::new().check("--out", &target).unwrap();
        assert_eq!(listing(&d), [other.file_name().unwrap().to_string_lossy()]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn directories_to_create_are_checked() {
        let d = dir("dirs");
        std::fs::write(d.join("file"), "x").unwrap();
        assert!(check_directory("--cache-dir", &d).is_ok());
        assert!(check_directory("--cache-dir", &d.join("new/deeper")).is_ok());
        for p in [
            d.join("file"),
            d.join("file/sub"),
            d.join("file/sub/deeper"),
        ] {
            let e = check_directory("--cache-dir", &p).unwrap_err();
            assert!(
                e.is_bad_input() && e.to_string().contains("--cache-dir"),
                "{e}"
            );
        }
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_failed_write_names_its_output() {
        let mut out = Outputs::new();
        let target = Path::new("/nonexistent-dir-leidenfrost/t.csv");
        let e = out
            .write(target, |p| {
                std::fs::write(p, "x").map_err(|e| Error::io(p, e))
            })
            .unwrap_err();
        let named = name_outputs(e).to_string();
        assert!(
            named.starts_with("/nonexistent-dir-leidenfrost/t.csv (written as "),
            "{named}"
        );
    }

    #[test]
    fn temporary_names_are_unique_and_recognisable() {
        let p = Path::new("/x/run.rrd");
        let (a, b) = (temporary_path(p), temporary_path(p));
        assert_ne!(a, b);
        assert!(is_temporary(&a) && !is_temporary(p));
        assert_eq!(a.extension().unwrap(), "rrd");
    }
}
