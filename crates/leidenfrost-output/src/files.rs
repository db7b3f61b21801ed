//! Output files that appear whole or not at all.
//!
//! A command names all its outputs up front ([`Outputs::check`]): each must be a new or regular
//! file in an existing directory, none of the command's inputs, and no two the same file. Every
//! output is then written to a temporary file beside its target (`.name.<pid>-<n>.partial.ext`)
//! and renamed into place only when the whole command has succeeded ([`Outputs::commit`]);
//! dropped without a commit (an error, a panic unwinding), the temporary files are removed.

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
    for p in paths {
        if p.is_dir() {
            let _ = std::fs::remove_dir_all(&p);
        } else {
            let _ = std::fs::remove_file(&p);
        }
    }
}

/// A temporary name beside `target`, unique within this process and marked as partial:
/// `run.rrd` becomes `.run.rrd.<pid>-<n>.partial.rrd` (the extension kept for tools that look
/// at it).
pub fn temporary_path(target: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = target
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let path = target.with_file_name(format!(".{name}.{}-{n}.partial{ext}", std::process::id()));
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
    // `.name.<pid>-<n>.partial.ext`, or a writer's own temporary of that (`..name.<pid>-...`).
    let prefix = format!("{}.", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = file
            .strip_prefix('.')
            .and_then(|f| f.trim_start_matches('.').strip_prefix(&prefix))
        else {
            continue;
        };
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

/// One output: where it goes and where it is written first.
#[derive(Debug)]
struct Staged {
    target: PathBuf,
    temporary: PathBuf,
}

/// A command's outputs, checked up front, written aside and renamed together at the end.
#[derive(Debug, Default)]
pub struct Outputs {
    /// The command's inputs, canonical.
    inputs: Vec<PathBuf>,
    /// Targets accepted by [`Outputs::check`], canonical, with the flag or key naming each.
    checked: Vec<(PathBuf, String)>,
    staged: Vec<Staged>,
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
    Ok(parent.canonicalize()?.join(name))
}

impl Outputs {
    /// Outputs of a command that reads no files.
    pub fn new() -> Self {
        Self::default()
    }

    /// Outputs of a command that reads `inputs` (none of which may be written).
    pub fn with_inputs<'a>(inputs: impl IntoIterator<Item = &'a Path>) -> Self {
        Outputs {
            inputs: inputs
                .into_iter()
                .filter_map(|p| canonical(p).ok())
                .collect(),
            checked: Vec::new(),
            staged: Vec::new(),
        }
    }

    /// Checks each output (`what` names it, e.g. `--tracks` or `output.tracks`) before any work:
    /// its directory exists, it is not a directory or a device or other non-regular file, not
    /// one of the inputs, and not the same file as another output. Refusals are bad input.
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
        if self.inputs.contains(&full) {
            return Err(refuse("a file that is not one of the command's inputs"));
        }
        if let Some((_, other)) = self.checked.iter().find(|(p, _)| *p == full) {
            return Err(refuse(&format!("a file other than {other}'s")));
        }
        remove_stale_temporaries(&full);
        self.checked.push((full, what.to_string()));
        Ok(())
    }

    /// Checks a directory output (`what` names it): its parent exists and it does not. What
    /// killed processes left beside it is removed, as for files.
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
        if self.inputs.contains(&full) || self.checked.iter().any(|(p, _)| *p == full) {
            return Err(refuse("a path no other input or output uses"));
        }
        remove_stale_temporaries(&full);
        self.checked.push((full, what.to_string()));
        Ok(())
    }

    /// A temporary path to write `target` to; renamed to `target` at [`Outputs::commit`].
    pub fn reserve(&mut self, target: &Path) -> PathBuf {
        let temporary = temporary_path(target);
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

    /// Renames every output into place, in the order written. A file already at a target is
    /// replaced only here.
    pub fn commit(mut self) -> Result<()> {
        for s in std::mem::take(&mut self.staged) {
            if let Err(e) = std::fs::rename(&s.temporary, &s.target) {
                let _ = std::fs::remove_file(&s.temporary);
                return Err(Error::io(&s.target, e));
            }
        }
        Ok(())
    }
}

impl Drop for Outputs {
    /// Removes the temporary files (or directories) of outputs never committed.
    fn drop(&mut self) {
        for s in &self.staged {
            if s.temporary.is_dir() {
                let _ = std::fs::remove_dir_all(&s.temporary);
            } else {
                let _ = std::fs::remove_file(&s.temporary);
            }
        }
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
    fn temporary_names_are_unique_and_recognisable() {
        let p = Path::new("/x/run.rrd");
        let (a, b) = (temporary_path(p), temporary_path(p));
        assert_ne!(a, b);
        assert!(is_temporary(&a) && !is_temporary(p));
        assert_eq!(a.extension().unwrap(), "rrd");
    }
}
