//! Issue 19, classes 1, 4, 7 and 9, and the full filesystem: inputs never overwritten (files
//! read inside directories included), output paths checked before the work (a parent that is
//! a file, names of 245-255 bytes, a cache directory that is a file), the recording flushed
//! and checked before it is renamed, render whole or absent on a signal, and every output kind
//! on a full filesystem: exit 1, the file named, nothing under a final name, no temporary left.

use super::*;

/// One sphere at restitution detail: no response map, quick.
const ONE: &str = "duration = 0.5\nfidelity = \"restitution\"\n[[spheres]]\nposition = [0, 0, 0.03]\n[[spheres]]\nposition = [0.03, 0.02, 0.02]\n";

/// Fifty spheres at restitution detail: outputs of some size, still quick.
const CROWD: &str = "duration = 1.0\nfidelity = \"restitution\"\n[spawn]\ncount = 50\nregion = [-0.05, 0.05, -0.05, 0.05]\ndrop_height = [0.01, 0.03]\n";

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs and asserts exit 2 naming `flag`, returning stderr.
fn refused_naming(dir: &Path, args: &[&str], flag: &str) -> String {
    let e = refused_in(dir, args);
    assert!(e.contains(flag), "{args:?} should name {flag}: {e}");
    e
}

/// A tracks file of `run` (native format).
fn tracks_file(d: &Path) -> PathBuf {
    let scene = write(d, "one.toml", ONE);
    let o = run_in(
        d,
        &["run", s(&scene), "--no-scene-outputs", "--tracks", "t.csv"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    d.join("t.csv")
}

/// A small ensemble directory `merge` accepts: plan.json and one complete member, run by
/// `ensemble` itself (fig1a at restitution detail for 0.05 s), so it is complete by the same
/// definition `merge` checks.
fn ensemble_dir(d: &Path) -> PathBuf {
    let plan = write(
        d,
        "tiny-plan.toml",
        &format!("scene = \"{FIG1A}\"\n[set]\nduration = 0.05\nfidelity = \"restitution\"\n"),
    );
    let e = d.join("ens");
    let o = run_in(d, &["ensemble", s(&plan), "--out", s(&e)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    e
}

/// Every file under `d` with its contents, for "nothing changed".
fn contents(d: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v = Vec::new();
    let mut todo = vec![d.to_path_buf()];
    while let Some(p) = todo.pop() {
        for e in std::fs::read_dir(&p).unwrap().flatten() {
            let path = e.path();
            if path.is_dir() {
                todo.push(path);
            } else {
                v.push((path.clone(), std::fs::read(&path).unwrap()));
            }
        }
    }
    v.sort();
    v
}

// ---- Class 1: every file a command reads is protected like an input given by name.

#[test]
fn files_a_command_reads_are_never_outputs() {
    let d = fresh_dir("reads");
    let tracks = tracks_file(&d);
    let scene = d.join("one.toml");
    std::fs::hard_link(&scene, d.join("same.toml")).unwrap();
    std::os::unix::fs::symlink(&scene, d.join("link.toml")).unwrap();
    let ens = ensemble_dir(&d);
    let before = contents(&d);
    // tracks --scene S: S is read, so it is no --plot; nor a hard or symbolic link to it.
    for plot in ["one.toml", "same.toml", "link.toml", "./sub/../one.toml"] {
        std::fs::create_dir_all(d.join("sub")).unwrap();
        let args = ["tracks", s(&tracks), "--scene", "one.toml", "--plot", plot];
        let e = refused_naming(&d, &args, "--plot");
        assert!(e.contains("input"), "{e}");
    }
    // merge DIR reads DIR/plan.json and every member's files.
    for target in [
        "ens/plan.json",
        "ens/members/00000/summary.json",
        "ens/members/00000/member.json",
        "ens/members/00000/tracks.csv",
    ] {
        refused_naming(&d, &["merge", s(&ens), "--out", target], "--out");
    }
    std::fs::remove_dir_all(d.join("sub")).unwrap();
    assert_eq!(contents(&d), before, "nothing overwritten");
    // The same merge with a free --out works: the refusals above were not about the directory.
    let o = run_in(&d, &["merge", s(&ens), "--out", "m.csv"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(d.join("m.csv").exists() && d.join("m_points.csv").exists());
}

#[test]
fn ensemble_and_sweep_never_write_over_their_plan_scene_or_parts() {
    let d = fresh_dir("reads-plan");
    let dir = d.join("out");
    std::fs::create_dir(&dir).unwrap();
    // A plan named plan.json inside --out (ensemble writes DIR/plan.json).
    write(&dir, "base.toml", ONE);
    write(&dir, "plan.json", "scene = \"base.toml\"\nreplicates = 1\n");
    // A plan whose base scene is DIR/plan.json.
    let other = d.join("other");
    std::fs::create_dir(&other).unwrap();
    write(&other, "plan.json", ONE);
    write(
        &other,
        "plan.toml",
        "scene = \"plan.json\"\nreplicates = 1\n",
    );
    let before = contents(&d);
    refused_naming(&d, &["ensemble", "out/plan.json", "--out", "out"], "--out");
    refused_naming(
        &d,
        &["ensemble", "other/plan.toml", "--out", "other"],
        "--out",
    );
    // sweep --parts P reads P's part files: none is --out or --plot.
    let parts = d.join("parts");
    std::fs::create_dir(&parts).unwrap();
    write(&parts, "sweep.part-0-of-1.json", "{}");
    let before_parts = contents(&parts);
    for (flag, target) in [
        ("--out", "parts/sweep.part-0-of-1.json"),
        ("--plot", "parts/sweep.part-0-of-1.json"),
    ] {
        refused_naming(&d, &["sweep", "--parts", "parts", flag, target], flag);
    }
    assert_eq!(contents(&parts), before_parts);
    std::fs::remove_dir_all(&parts).unwrap();
    assert_eq!(contents(&d), before, "no plan, scene or part overwritten");
}

// ---- Class 9: output checks made before the work.

#[test]
fn outputs_under_a_file_and_cache_directories_that_are_files_are_refused_before_the_work() {
    let d = fresh_dir("under-file");
    let scene = write(&d, "one.toml", ONE);
    // Long enough that a check after the work would show in the wall time.
    let long = write(
        &d,
        "long.toml",
        "duration = 30\nfidelity = \"restitution\"\n[spawn]\ncount = 20\nregion = [-0.05, 0.05, -0.05, 0.05]\ndrop_height = [0.01, 0.03]\n",
    );
    write(&d, "file", "x");
    let t0 = Instant::now();
    for (flag, args) in [
        ("--tracks", vec!["run", s(&long), "--tracks", "file/t.csv"]),
        ("--rrd", vec!["run", s(&long), "--rrd", "file/deeper/r.rrd"]),
        ("--out", vec!["render", s(&long), "--out", "file/frames"]),
        (
            "--truth",
            vec!["render", s(&long), "--out", "v", "--truth", "file/t.csv"],
        ),
        ("--audio", vec!["bounce", "--audio", "file/a.wav"]),
        ("--cache-dir", vec!["run", s(&long), "--cache-dir", "file"]),
        (
            "--cache-dir",
            vec!["run", s(&long), "--cache-dir", "file/sub"],
        ),
        (
            "--cache-dir",
            vec!["render", s(&scene), "--out", "v2", "--cache-dir", "file"],
        ),
        (
            "--cache-dir",
            vec!["map-error", s(&scene), "--cache-dir", "file/x"],
        ),
        ("--out", vec!["ensemble", "plan.toml", "--out", "file"]),
    ] {
        if flag == "--out" && args[0] == "ensemble" {
            write(&d, "plan.toml", "scene = \"one.toml\"\nreplicates = 1\n");
        }
        let e = refused_naming(&d, &args, flag);
        assert!(!e.contains(".partial"), "the flag, not a temporary: {e}");
    }
    assert!(
        t0.elapsed() < Duration::from_secs(30),
        "refused before the work: {:?}",
        t0.elapsed()
    );
    let _ = std::fs::remove_file(d.join("plan.toml"));
    assert_eq!(listing(&d), ["file", "long.toml", "one.toml"]);
}

#[test]
fn names_of_up_to_255_bytes_work_and_longer_ones_are_refused() {
    let d = fresh_dir("long-names");
    let scene = write(&d, "one.toml", ONE);
    for len in [200, 245, 250, 254, 255] {
        let tracks = format!("{}.csv", "t".repeat(len - 4));
        let rrd = format!("{}.rrd", "r".repeat(len - 4));
        let plot = format!("{}.png", "é".repeat((len - 4) / 2) + &"p".repeat(len % 2));
        assert!(tracks.len() == len && rrd.len() == len && plot.len() == len);
        let o = run_in(
            &d,
            &[
                "run",
                s(&scene),
                "--no-scene-outputs",
                "--tracks",
                &tracks,
                "--rrd",
                &rrd,
                "--plot",
                &plot,
            ],
        );
        assert!(
            o.status.success(),
            "{len}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let mut want = vec![tracks, rrd, plot, "one.toml".to_string()];
        want.sort();
        assert_eq!(listing(&d), want, "{len}: whole outputs, no temporaries");
        for f in &want[..] {
            if f != "one.toml" {
                std::fs::remove_file(d.join(f)).unwrap();
            }
        }
    }
    // A frames directory and a video of 255 bytes.
    let frames = "f".repeat(255);
    let o = run_in(
        &d,
        &["render", s(&scene), "--duration", "0.05", "--out", &frames],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(d.join(&frames).join("video.json").exists());
    std::fs::remove_dir_all(d.join(&frames)).unwrap();
    // 256 bytes is no legal name: refused before the work, naming the flag.
    let e = refused_naming(
        &d,
        &["run", s(&scene), "--tracks", &"t".repeat(256)],
        "--tracks",
    );
    assert!(e.contains("255 bytes"), "{e}");
    assert_eq!(listing(&d), ["one.toml"]);
}

// ---- Class 7: render whole or absent on a signal.

/// Starts `render` of a long scene into `out` (with `--truth`), waits until frames are being
/// written, sends `signal`; returns the exit status and the directory's listing.
fn signalled_render(name: &str, out: &str, signal: i32) -> (std::process::ExitStatus, Vec<String>) {
    let d = fresh_dir(name);
    let scene = write(
        &d,
        "long.toml",
        "duration = 60\nfidelity = \"restitution\"\n[spawn]\ncount = 20\nregion = [-0.05, 0.05, -0.05, 0.05]\ndrop_height = [0.01, 0.03]\n",
    );
    let mut child = bin()
        .current_dir(&d)
        .args([
            "render",
            s(&scene),
            "--out",
            out,
            "--truth",
            "truth.csv",
            "--pixel-noise",
            "5",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    // Under way once its temporary video has grown (frames written).
    loop {
        let grown = std::fs::read_dir(&d).unwrap().flatten().any(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            let p = e.path();
            n.starts_with(&format!(".{out}."))
                && if p.is_dir() {
                    std::fs::read_dir(&p).unwrap().count() > 5
                } else {
                    e.metadata().is_ok_and(|m| m.len() > 200_000)
                }
        });
        if grown {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the render ended too soon"
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the render never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    unsafe {
        libc::kill(child.id() as i32, signal);
    }
    let status = child.wait().unwrap();
    (status, listing(&d))
}

#[test]
fn render_stopped_by_a_signal_leaves_no_video_cut_short() {
    for (name, out, signal, code) in [
        ("render-png-term", "frames", libc::SIGTERM, 143),
        ("render-png-int", "frames", libc::SIGINT, 130),
        ("render-mp4-term", "v.mp4", libc::SIGTERM, 143),
        ("render-mp4-hup", "v.mp4", libc::SIGHUP, 129),
    ] {
        let (status, files) = signalled_render(name, out, signal);
        assert_eq!(status.code(), Some(code), "{name}");
        assert_eq!(
            files,
            ["long.toml"],
            "{name}: nothing cut short, no temporary"
        );
    }
}

// ---- Class 4 and the full filesystem.

/// A tmpfs of `size` mounted at a new directory, unmounted (and removed) when dropped, even
/// when the test fails. `None` (with a message) where mounting is impossible: not root, no
/// mount command, no tmpfs.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(name: &str, size: &str) -> Option<Tmpfs> {
        if unsafe { libc::geteuid() } != 0 {
            eprintln!("skipped: mounting a tmpfs needs root");
            return None;
        }
        let d = fresh_dir(name);
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&d)
            .output();
        match o {
            Ok(o) if o.status.success() => Some(Tmpfs(d)),
            Ok(o) => {
                eprintln!(
                    "skipped: cannot mount a tmpfs: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
                let _ = std::fs::remove_dir(&d);
                None
            }
            Err(e) => {
                eprintln!("skipped: cannot run mount: {e}");
                let _ = std::fs::remove_dir(&d);
                None
            }
        }
    }

    /// Fills the filesystem to leave about `free` bytes.
    fn leave_free(&self, free: u64) {
        let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
        let c = std::ffi::CString::new(self.0.to_str().unwrap()).unwrap();
        assert_eq!(unsafe { libc::statvfs(c.as_ptr(), &mut st) }, 0);
        let avail = st.f_bavail as u64 * st.f_frsize as u64;
        let fill = avail.saturating_sub(free);
        std::fs::write(self.0.join("filler"), vec![0u8; fill as usize]).unwrap();
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir(&self.0);
    }
}

/// Runs in `dir` (outputs go to `fs`), asserts exit 1 naming `file`, and that `fs` holds no
/// final name and no temporary (only `keep`).
fn fails_on_full(dir: &Path, fs: &Tmpfs, args: &[&str], file: &str, keep: &[&str]) {
    let o = run_in(dir, args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains(file), "{args:?} should name {file}: {err}");
    assert!(
        err.contains("No space left on device") || err.contains("os error 28"),
        "{err}"
    );
    let left: Vec<String> = listing(&fs.0)
        .into_iter()
        .filter(|f| !keep.contains(&f.as_str()))
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
}

#[test]
fn every_output_kind_on_a_full_filesystem_fails_cleanly() {
    let Some(fs) = Tmpfs::mount("full", "64k") else {
        return;
    };
    let d = fresh_dir("full-inputs");
    let crowd = write(&d, "crowd.toml", CROWD);
    let one = write(&d, "one.toml", ONE);
    let at = |f: &str| fs.0.join(f).to_str().unwrap().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "run".into(),
                s(&crowd).into(),
                "--tracks".into(),
                at("t.csv"),
            ],
            "t.csv",
        ),
        (
            vec!["run".into(), s(&crowd).into(), "--rrd".into(), at("r.rrd")],
            "r.rrd",
        ),
        (
            vec!["run".into(), s(&crowd).into(), "--plot".into(), at("p.png")],
            "p.png",
        ),
        (
            vec!["bounce".into(), "--audio".into(), at("a.wav")],
            "a.wav",
        ),
        (
            vec![
                "render".into(),
                s(&one).into(),
                "--pixel-noise".into(),
                "20".into(),
                "--duration".into(),
                "0.2".into(),
                "--out".into(),
                at("v.mp4"),
            ],
            "v.mp4",
        ),
        (
            vec![
                "render".into(),
                s(&one).into(),
                "--pixel-noise".into(),
                "20".into(),
                "--duration".into(),
                "0.2".into(),
                "--out".into(),
                at("frames"),
            ],
            "frames",
        ),
        (
            vec![
                "sweep".into(),
                "--n".into(),
                "21".into(),
                "--points".into(),
                "16".into(),
                "--shard".into(),
                "0/1".into(),
                "--parts".into(),
                fs.0.to_str().unwrap().into(),
            ],
            "sweep.part-0-of-1.json",
        ),
    ];
    for (args, file) in cases {
        // Nearly full: a few kB free, so that writing starts and fails on the way.
        let _ = std::fs::remove_file(fs.0.join("filler"));
        fs.leave_free(12 << 10);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_on_full(&d, &fs, &args, file, &["filler"]);
    }
}

#[test]
fn a_recording_cut_short_by_a_full_disk_is_an_error_not_a_file() {
    let d = fresh_dir("full-rrd-inputs");
    let crowd = write(&d, "crowd.toml", CROWD);
    // The whole recording's size, on a roomy disk.
    let o = run_in(&d, &["run", s(&crowd), "--rrd", "whole.rrd"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = std::fs::metadata(d.join("whole.rrd")).unwrap().len();
    assert!(whole > 64 << 10, "a recording of some size: {whole}");
    let Some(fs) = Tmpfs::mount("full-rrd", &format!("{}k", 2 * (whole >> 10) + 256)) else {
        return;
    };
    let target = fs.0.join("r.rrd");
    // Room for a tenth, for half, and for all but the last few kB (the footer's).
    for free in [whole / 10, whole / 2, whole.saturating_sub(4 << 10)] {
        let _ = std::fs::remove_file(fs.0.join("filler"));
        fs.leave_free(free);
        fails_on_full(
            &d,
            &fs,
            &["run", s(&crowd), "--rrd", s(&target)],
            "r.rrd",
            &["filler"],
        );
    }
    // With room enough, the same run writes a recording rerun accepts.
    let _ = std::fs::remove_file(fs.0.join("filler"));
    let o = run_in(&d, &["run", s(&crowd), "--rrd", s(&target)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let verify = Command::new(common::rerun_cli())
        .args(["rrd", "verify"])
        .arg(&target)
        .output()
        .unwrap();
    assert!(
        verify.status.success(),
        "{}",
        String::from_utf8_lossy(&verify.stderr)
    );
    assert_eq!(listing(&fs.0), ["r.rrd"]);
}

#[cfg(feature = "recording")]
#[test]
fn the_recorder_reports_a_full_disk_and_leaves_nothing() {
    use leidenfrost::output::files::Outputs;
    use leidenfrost::output::recording::Recorder;
    let Some(fs) = Tmpfs::mount("full-recorder", "256k") else {
        return;
    };
    let plate = leidenfrost::world::plate::Plate::default();
    let radii = vec![0.005; 200];
    let centres: Vec<[f64; 3]> = (0..200).map(|i| [i as f64 * 1e-3, 0.0, 0.01]).collect();
    // Library use (renamed by finish) and an output of `Outputs` (renamed at the commit).
    for staged in [false, true] {
        let path = fs.0.join("r.rrd");
        let mut out = Outputs::new();
        let mut rec = if staged {
            Recorder::staged(&mut out, &path, &plate, &radii, 0.42).unwrap()
        } else {
            Recorder::create(&path, &plate, &radii, 0.42).unwrap()
        };
        let mut failed = None;
        for k in 0..20_000 {
            if let Err(e) = rec.frame(k as f64 / 120.0, &centres) {
                failed = Some(e);
                break;
            }
        }
        let e = match failed {
            Some(e) => {
                drop(rec);
                e
            }
            None => rec.finish().unwrap_err(),
        };
        assert!(e.to_string().contains("r.rrd"), "{e}");
        drop(out);
        assert!(
            listing(&fs.0).is_empty(),
            "staged {staged}: {:?}",
            listing(&fs.0)
        );
    }
}
