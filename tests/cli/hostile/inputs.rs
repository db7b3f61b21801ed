//! Hostile inputs of issue 19, classes 2, 10 (tracks), 11 and 12: sizes derived from input
//! bounded before anything is allocated, tracks that are wrong refused, every refusal naming
//! its flag or its key, pair statistics linear in spheres per frame, and a property test over
//! hostile tracks CSVs (in the library, and through the command line).

use super::*;
use leidenfrost::error::Error;
use leidenfrost::tracks::pairs::{self, Frame, Region};
use leidenfrost::tracks::read::{Units, parse_tracks};
use leidenfrost::tracks::{Arena, StatsOptions, TrackStats};
use proptest::prelude::*;
use std::cell::Cell;

/// A small generator (SplitMix64) for the random frames and rows (the package has no `rand`).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed)
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    fn below(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next() % (hi - lo) as u64) as usize
    }

    fn chance(&mut self, p: f64) -> bool {
        self.uniform(0.0, 1.0) < p
    }
}

/// `tracks FILE --json` with trackpy's units (1 mm per pixel, 100 fps) and `extra` flags.
fn tracks(dir: &Path, file: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "tracks",
        file,
        "--metres-per-pixel",
        "1e-3",
        "--fps",
        "100",
        "--json",
    ];
    args.extend_from_slice(extra);
    run_in(dir, &args)
}

/// A small trackpy file: two particles over `frames` frames, plus `extra` rows.
fn trackpy(frames: usize, extra: &str) -> String {
    let mut s = String::from("frame,particle,x,y\n");
    for f in 0..frames {
        s += &format!("{f},0,{},{}\n", 10.0 + f as f64, 20.0);
        s += &format!("{f},1,{},{}\n", 40.0, 20.0 + 0.5 * f as f64);
    }
    s + extra
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Refused with exit 2, the message holding every one of `needles`.
fn refused_naming(o: &Output, needles: &[&str], what: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{what}: {e}");
    assert!(!e.contains("panicked"), "{what}: {e}");
    for n in needles {
        assert!(e.contains(n), "{what}: {e:?} lacks {n:?}");
    }
}

// Class 2: sizes derived from input are bounded before anything is allocated.

#[test]
fn frame_numbers_that_would_size_huge_arrays_are_refused_by_column_and_bound() {
    let d = fresh_dir("frames");
    let cases: [(&str, String, &[&str]); 4] = [
        (
            "t9e15.csv",
            trackpy(3, "9000000000000000,0,1,2\n"),
            &[
                "t9e15.csv line 8, column frame",
                "1000000 frames after the first",
            ],
        ),
        (
            "t1e6p1.csv",
            trackpy(3, "1000001,1,1,2\n"),
            &["column frame", "1000000"],
        ),
        (
            // A native file: times of 1e12 s at 0.01 s per frame.
            "native.csv",
            "t,id,x,y\n0,0,0,0\n0,1,1,1\n0.01,0,0.1,0\n0.01,1,1,1\n1e12,0,0,0\n".into(),
            &["native.csv line 6, column t", "1000000 frames"],
        ),
        (
            "tiny_step.csv",
            "t,id,x,y\n0,0,0,0\n1e-300,0,1,0\n0,1,1,1\n1e-300,1,2,2\n".into(),
            &["tiny_step.csv: column t", "1e-9 s to 1e9 s apart"],
        ),
    ];
    for (name, text, needles) in &cases {
        std::fs::write(d.join(name), text).unwrap();
        // Native files bin their times at their median step unless --fps says.
        let o = if name.starts_with("tiny") {
            run_in(&d, &["tracks", name])
        } else {
            tracks(&d, name, &[])
        };
        refused_naming(&o, needles, name);
    }
    // calibrate-kicks reads the same way: refused before any evaluation is run.
    let start = Instant::now();
    let o = run_in(
        &d,
        &[
            "calibrate-kicks",
            "--video-tracks",
            "t9e15.csv",
            "--metres-per-pixel",
            "1e-3",
            "--fps",
            "100",
        ],
    );
    refused_naming(&o, &["t9e15.csv line 8, column frame"], "calibrate-kicks");
    assert!(start.elapsed() < Duration::from_secs(10));
    // At the bound: a span of exactly a million frames is read and analysed.
    std::fs::write(
        d.join("edge.csv"),
        trackpy(3, "1000000,0,15,20\n1000000,1,40,25\n"),
    )
    .unwrap();
    let o = tracks(&d, "edge.csv", &["--max-lag", "5"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bins_lags_and_grids_are_bounded_before_they_are_built() {
    let d = fresh_dir("sizes");
    std::fs::write(d.join("t.csv"), trackpy(20, "")).unwrap();
    // --pair-bin at its former lower bound asked for 596 GB of bins.
    for (flags, needles) in [
        (
            vec!["--pair-bin", "1e-12"],
            vec!["--pair-bin", "[7.45e-7, 7.45e-2]"],
        ),
        (
            vec!["--pair-cutoff", "1", "--pair-bin", "9.9e-6"],
            vec!["--pair-bin", "1e-5"],
        ),
        (vec!["--max-lag", "0"], vec!["--max-lag", "[1, 1000000]"]),
        (
            vec!["--structure-frames", "0"],
            vec!["--structure-frames", "[1, 1000000]"],
        ),
    ] {
        refused_naming(
            &tracks(&d, "t.csv", &flags),
            &needles,
            &format!("{flags:?}"),
        );
    }
    // At the bound it runs: 1e5 bins; the structure of a single frame.
    let o = tracks(&d, "t.csv", &["--pair-cutoff", "1", "--pair-bin", "1e-5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = tracks(&d, "t.csv", &["--structure-frames", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Lags summed over particles: 60 particles spanning a million frames each, --max-lag a
    // million, would hold 6e7 MSD values.
    let mut text = String::from("frame,particle,x,y\n");
    for p in 0..60 {
        text += &format!("0,{p},{p},0\n1000000,{p},{p},1\n");
    }
    std::fs::write(d.join("wide.csv"), text).unwrap();
    let o = tracks(&d, "wide.csv", &["--max-lag", "1000000"]);
    refused_naming(&o, &["--max-lag = 1000000", "MSD values"], "lag budget");
    // calibrate-kappa: the grid's size is checked (and its work estimated) before it is built.
    let start = Instant::now();
    for (k, h) in [("10000", "10000"), ("1001", "1000")] {
        let o = run_in(&d, &["calibrate-kappa", "--kappas", k, "--heights", h]);
        refused_naming(&o, &["--kappas", "1000000 impacts"], k);
    }
    let o = run_in(
        &d,
        &["calibrate-kappa", "--kappas", "1000", "--heights", "1000"],
    );
    refused_naming(
        &o,
        &["--kappas x --heights", "estimated", "--yes"],
        "estimate",
    );
    assert!(start.elapsed() < Duration::from_secs(10));
    assert_eq!(listing(&d), ["t.csv", "wide.csv"]);
}

// Class 10: tracks accepted though wrong.

#[test]
fn repeated_columns_far_positions_and_an_empty_lag_range_are_refused() {
    let d = fresh_dir("wrong");
    let body = "0,0,1,2,5\n1,0,2,2,5\n0,1,5,5,5\n1,1,6,5,5\n";
    for (header, needles) in [
        (
            "frame,particle,x,y,x",
            &["column 5", "\"x\" is column 3 and 5"][..],
        ),
        ("frame,frame,particle,x,y", &["column 2", "\"frame\""][..]),
        ("frame,particle,x,y,mass", &[][..]),
        ("frame,particle,y,x,mass", &[][..]),
    ] {
        std::fs::write(d.join("h.csv"), format!("{header}\n{body}")).unwrap();
        let o = tracks(&d, "h.csv", &[]);
        if needles.is_empty() {
            // Unknown and reordered columns are fine.
            assert!(o.status.success(), "{header}: {}", stderr(&o));
        } else {
            refused_naming(&o, needles, header);
            assert!(
                stderr(&o).contains("h.csv line 1 (header)"),
                "{}",
                stderr(&o)
            );
        }
    }
    // Positions whose squares overflow gave null statistics: refused by line and column.
    for (text, needles) in [
        (
            "t,id,x,y\n0,0,0,0\n0,1,1,1\n0.01,0,1e308,0\n0.01,1,1,1\n",
            &["line 4, column x", "1e6 m"][..],
        ),
        (
            "frame,particle,x,y\n0,0,1,2\n1,0,1,-1e300\n0,1,5,5\n1,1,6,5\n",
            &["line 3, column y", "metres per pixel"][..],
        ),
    ] {
        std::fs::write(d.join("far.csv"), text).unwrap();
        refused_naming(&tracks(&d, "far.csv", &[]), needles, text);
    }
    // Within the bound, far positions give finite statistics (no nulls).
    std::fs::write(
        d.join("wide.csv"),
        "t,id,x,y\n0,0,-9e5,0\n0,1,9e5,1\n0.01,0,-8e5,0\n0.01,1,9e5,2\n0.02,0,-7e5,0\n0.02,1,9e5,3\n",
    )
    .unwrap();
    let o = tracks(&d, "wide.csv", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s = &v["datasets"][0]["stats"];
    for key in ["duration", "contact_rate"] {
        assert!(s[key].is_number(), "{key}: {s}");
    }
    for key in ["mean", "max", "median"] {
        assert!(s["speed"][key].is_number(), "speed.{key}: {s}");
    }
    assert!(s["msd"]["msd"][0].is_number(), "{s}");
    // --max-lag 0 is refused before any file is read (this one does not exist).
    for lag in ["0", "-3"] {
        let o = tracks(&d, "missing.csv", &["--max-lag", lag]);
        refused_naming(&o, &["--max-lag"], lag);
        assert!(!stderr(&o).contains("missing.csv"), "{}", stderr(&o));
    }
}

// Class 11: every message names its culprit.

#[test]
fn negative_numbers_reach_the_range_check_of_their_flag() {
    let d = fresh_dir("negative");
    std::fs::write(d.join("t.csv"), trackpy(5, "")).unwrap();
    let cases: [(&[&str], &str); 8] = [
        (
            &["render", FIG1A, "--out", "v", "--duration", "-1"],
            "--duration",
        ),
        (&["impact", "--height", "-1"], "--height"),
        (&["impact", "--kappa", "-0.5"], "--kappa"),
        (&["sweep", "--from", "-1e-3"], "--from"),
        (
            &[
                "tracks",
                "t.csv",
                "--metres-per-pixel",
                "1e-3",
                "--fps",
                "-100",
            ],
            "--fps",
        ),
        (&["tracks", "t.csv", "--diameter", "-0.015"], "--diameter"),
        (
            &[
                "calibrate-kicks",
                "--video-tracks",
                "t.csv",
                "--fraction-range",
                "-1,2",
            ],
            "--fraction-range",
        ),
        (&["converge", "--ns", "-11,21"], "--ns"),
    ];
    for (args, flag) in cases {
        let o = run_in(&d, args);
        refused_naming(&o, &[flag], &format!("{args:?}"));
        assert!(
            !stderr(&o).contains("unexpected argument"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    // A flag whose value is optional never takes the next flag for its value: `--mass-loss
    // --json` is the paper's mass loss, in JSON; a negative value, `--mass-loss=-1e-7`, is
    // refused by name.
    let o = run_in(&d, &["bounce", "--bounces", "2", "--mass-loss=-1e-7"]);
    refused_naming(&o, &["--mass-loss"], "--mass-loss=-1e-7");
    let o = run_in(&d, &["bounce", "--bounces", "2", "--mass-loss", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    let masses: Vec<f64> = v["bounces"]
        .as_array()
        .expect("bounces")
        .iter()
        .map(|b| b["mass"].as_f64().unwrap())
        .collect();
    assert_eq!(masses.len(), 2, "{v}");
    assert!((masses[0] - masses[1] - 1.5e-7).abs() < 1e-12, "{masses:?}");
    assert_eq!(listing(&d), ["t.csv"]);
}

#[test]
fn library_checks_are_named_as_the_commands_flags() {
    let d = fresh_dir("flags");
    std::fs::write(d.join("t.csv"), trackpy(5, "")).unwrap();
    let cases: [(&[&str], &str, &str); 7] = [
        (&["converge", "--ns", "0"], "invalid --ns = 0", "--n "),
        (&["converge", "--ns", "11,2"], "invalid --ns = 2", "--n "),
        (
            &["calibrate-kicks", "--video-tracks", "t.csv", "--grid", "1"],
            "invalid --grid = 1",
            "invalid grid",
        ),
        (
            &[
                "calibrate-kicks",
                "--video-tracks",
                "t.csv",
                "--repeats",
                "1000",
            ],
            "invalid --repeats",
            "invalid repeats",
        ),
        (
            &[
                "tracks",
                "t.csv",
                "--metres-per-pixel",
                "1e-3",
                "--fps",
                "100",
                "--pair-cutoff",
                "0.5",
                "--pair-bin",
                "1",
            ],
            "invalid --pair-bin = 1",
            "pair bin",
        ),
        (
            &["tracks", "t.csv", "--fps", "100"],
            "invalid --metres-per-pixel = (not given)",
            "metres per pixel =",
        ),
        (
            &["sweep", "--points", "1"],
            "invalid --points = 1",
            "invalid points",
        ),
    ];
    for (args, want, not) in cases {
        let o = run_in(&d, args);
        refused_naming(&o, &[want], &format!("{args:?}"));
        assert!(!stderr(&o).contains(not), "{args:?}: {}", stderr(&o));
    }
    // Flags are checked before any input file is read: these files do not exist.
    for flags in [
        vec!["--pair-cutoff", "0", "--fps", "100"],
        vec!["--pair-bin", "0"],
        vec!["--fps", "0"],
        vec!["--metres-per-pixel", "1e9", "--fps", "100"],
    ] {
        let mut args = vec!["tracks", "nope.csv"];
        args.extend_from_slice(&flags);
        let o = run_in(&d, &args);
        refused_naming(&o, &[flags[0]], &format!("{flags:?}"));
        assert!(
            !stderr(&o).contains("nope.csv"),
            "{flags:?}: {}",
            stderr(&o)
        );
    }
    let o = run_in(
        &d,
        &[
            "calibrate-kicks",
            "--video-tracks",
            "nope.csv",
            "--grid",
            "1000",
        ],
    );
    refused_naming(&o, &["--grid"], "kicks grid before the file");
    assert_eq!(listing(&d), ["t.csv"]);
}

#[test]
fn duplicate_keys_and_too_many_spheres_are_named_by_their_key() {
    let d = fresh_dir("scene-keys");
    let sphere = "[[spheres]]\nposition = [0, 0, 0.03]\n";
    let cases: [(&str, String, &[&str]); 4] = [
        (
            "dup_key.toml",
            format!("duration = 1\n[plate]\nradius = 0.1\nradius = 0.2\n{sphere}"),
            &["dup_key.toml line 4: plate.radius"],
        ),
        (
            "dup_top.toml",
            format!("duration = 1\nduration = 2\n{sphere}"),
            &["dup_top.toml line 2: duration"],
        ),
        (
            "dup_table.toml",
            format!("[plate]\nradius = 0.1\n[plate]\nhot = true\n{sphere}"),
            &["dup_table.toml line 3: plate"],
        ),
        (
            "many.toml",
            sphere.repeat(100_001),
            &[
                "many.toml line 1: spheres",
                "100001 [[spheres]] entries",
                "at most 100000",
            ],
        ),
    ];
    for (name, text, needles) in &cases {
        std::fs::write(d.join(name), text).unwrap();
        let o = run_in(&d, &["run", name, "--no-scene-outputs"]);
        refused_naming(&o, needles, name);
        assert!(
            !stderr(&o).contains("spawn.count"),
            "{name}: {}",
            stderr(&o)
        );
    }
    // With a spawn beside explicit spheres, the spawn's count is the culprit.
    std::fs::write(
        d.join("spawn.toml"),
        format!(
            "{sphere}{sphere}[spawn]\ncount = 99999\nregion = [-0.05, 0.05, -0.05, 0.05]\n\
             drop_height = [0.01, 0.03]\n"
        ),
    )
    .unwrap();
    let o = run_in(&d, &["run", "spawn.toml", "--no-scene-outputs"]);
    refused_naming(&o, &["spawn.count", "99999 (with 2 [[spheres]])"], "spawn");
}

// Class 12: pair statistics by cell lists, equal to the all-pairs definition.

/// g(r) by every ordered pair (the definition, quadratic in the points).
fn brute_pair_correlation(frames: &[Frame], region: &Region, cutoff: f64, bin: f64) -> Vec<f64> {
    let bins = (cutoff / bin).ceil().max(1.0) as usize;
    let (mut hist, mut norm) = (vec![0.0; bins], 0.0);
    let area = region.area();
    for f in frames {
        let n = f.points.len();
        if n < 2 {
            continue;
        }
        norm += (n - 1) as f64 / area * n as f64 * bin;
        for (i, a) in f.points.iter().enumerate() {
            for (j, b) in f.points.iter().enumerate() {
                let d = (b.0 - a.0).hypot(b.1 - a.1);
                if i != j && d < cutoff && d > 0.0 {
                    let k = ((d / bin) as usize).min(bins - 1);
                    hist[k] += 1.0 / region.arc_inside(a.0, a.1, d);
                }
            }
        }
    }
    hist.iter().map(|h| h / norm).collect()
}

/// Contacts by every pair (the definition).
fn brute_contact_rate(frames: &[Frame], diameter: f64, dt: f64) -> f64 {
    let close = |f: &Frame, a: usize, b: usize| -> Option<bool> {
        let i = f.ids.iter().position(|&x| x == a)?;
        let j = f.ids.iter().position(|&x| x == b)?;
        let d = (f.points[j].0 - f.points[i].0).hypot(f.points[j].1 - f.points[i].1);
        Some(d < diameter && d > 0.0)
    };
    let (mut events, mut time) = (0usize, 0.0);
    for w in frames.windows(2) {
        let (p, f) = (&w[0], &w[1]);
        if p.frame + 1 != f.frame {
            continue;
        }
        time += f.ids.iter().filter(|i| p.ids.contains(i)).count() as f64 * dt;
        for &a in &f.ids {
            for &b in &f.ids {
                if a < b && close(f, a, b) == Some(true) && close(p, a, b) == Some(false) {
                    events += 1;
                }
            }
        }
    }
    if time > 0.0 {
        2.0 * events as f64 / time
    } else {
        0.0
    }
}

#[test]
fn cell_list_pair_statistics_equal_the_all_pairs_definition() {
    let mut rng = Rng::new(19);
    let regions = [
        Region::Rect {
            x0: -0.1,
            x1: 0.1,
            y0: -0.05,
            y1: 0.1,
            wall: false,
        },
        Region::Rect {
            x0: -0.1,
            x1: 0.1,
            y0: -0.1,
            y1: 0.1,
            wall: true,
        },
        Region::Disc {
            radius: 0.1,
            wall: true,
        },
    ];
    for trial in 0..12 {
        let n = rng.below(2, 300);
        let region = regions[trial % 3];
        // Frames of a random subset of n particles, some clustered (many contacts), some
        // outside a disc (NaN arcs), consecutive and not.
        let frames: Vec<Frame> = (0..6)
            .map(|f| {
                let mut ids = Vec::new();
                let mut points = Vec::new();
                for id in 0..n {
                    if rng.chance(0.85) {
                        let s = if id % 4 == 0 { 0.01 } else { 0.1 };
                        ids.push(id);
                        points.push((rng.uniform(-s, s), rng.uniform(-s, s)));
                    }
                }
                Frame {
                    frame: if f == 4 { 9 } else { f },
                    ids,
                    points,
                }
            })
            .collect();
        let (cutoff, bin) = (rng.uniform(0.005, 0.08), 0.002);
        let fast = pairs::pair_correlation(&frames, &region, cutoff, bin);
        let brute = brute_pair_correlation(&frames, &region, cutoff, bin);
        assert_eq!(fast.g.len(), brute.len());
        for (k, (a, b)) in fast.g.iter().zip(&brute).enumerate() {
            let same = (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
            assert!(same, "trial {trial} {region:?} bin {k}: {a} vs {b}");
        }
        for diameter in [0.003, 0.015] {
            let fast = pairs::contact_rate(&frames, diameter, 0.01);
            let brute = brute_contact_rate(&frames, diameter, 0.01);
            assert_eq!(fast, brute, "trial {trial}: contacts at d = {diameter}");
        }
    }
}

#[test]
fn pair_statistics_of_many_spheres_per_frame_stay_linear() {
    // 100 000 spheres in two frames at the paper's packing: with all pairs this was minutes
    // (a measurement, not a timing test: the bound is generous).
    let mut rng = Rng::new(3);
    let d = 0.015;
    let side = (100_000.0f64 * d * d / 0.3).sqrt();
    let frames: Vec<Frame> = (0..2)
        .map(|f| Frame {
            frame: f,
            ids: (0..100_000).collect(),
            points: (0..100_000)
                .map(|_| (rng.uniform(0.0, side), rng.uniform(0.0, side)))
                .collect(),
        })
        .collect();
    let start = Instant::now();
    let region = Region::of(Arena::BoundingBox, &frames);
    let g = pairs::pair_correlation(&frames, &region, 5.0 * d, 0.1 * d);
    let rate = pairs::contact_rate(&frames, d, 0.01);
    assert!(
        g.g.iter().skip(12).all(|v| (v - 1.0).abs() < 0.05),
        "{:?}",
        g.g
    );
    assert!(rate > 0.0 && rate.is_finite());
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{:?}",
        start.elapsed()
    );
}

// The property: hostile tracks CSVs are refused naming the culprit or give finite statistics.

/// A hostile tracks file: its bytes and the units it is read with.
#[derive(Clone, Debug)]
struct CsvCase {
    bytes: Vec<u8>,
    mpp: Option<f64>,
    fps: Option<f64>,
    max_lag: Option<usize>,
}

/// Values a hostile row may hold anywhere: at and beyond the bounds of frames (0, 1000001
/// frames), of positions (1e6 m), of representable ids (9e15), non-finite, not numbers. (Spans
/// of up to a million frames are valid and take a second each: the unit tests cover them.)
const NUMBERS: &[&str] = &[
    "0",
    "1",
    "2.5",
    "-3",
    "1e-300",
    "1e4",
    "1000001",
    "9e15",
    "9.1e15",
    "1e16",
    "1e300",
    "1e308",
    "-1e308",
    "1.5",
    "NaN",
    "inf",
    "-inf",
    "abc",
    "",
    "\"7\"",
    "-0",
    "999999.5",
    "-1e6",
    "1.000001e6",
];

fn csv_case() -> impl Strategy<Value = CsvCase> {
    let native = any::<bool>();
    let ops = prop::collection::vec(0u8..8, 0..3);
    let particles = 2usize..6;
    let frames = 2usize..7;
    let hostile = prop::collection::vec((0usize..40, 0usize..4, 0usize..NUMBERS.len()), 0..4);
    let units = (
        prop::sample::select(vec![
            None,
            Some(1e-3),
            Some(1e-12),
            Some(1e3),
            Some(2e3),
            Some(0.0),
        ]),
        prop::sample::select(vec![
            None,
            Some(100.0),
            Some(1e-9),
            Some(1e9),
            Some(2e9),
            Some(-5.0),
        ]),
        prop::sample::select(vec![None, Some(1), Some(3), Some(100), Some(1_000_000)]),
    );
    let style = (any::<bool>(), any::<bool>(), any::<bool>(), 0u64..1000);
    (native, ops, particles, frames, hostile, units, style).prop_map(
        |(
            native,
            ops,
            particles,
            frames,
            hostile,
            (mpp, fps, max_lag),
            (crlf, bom, quote, seed),
        )| {
            let mut rng = Rng::new(seed);
            let (mut header, mut rows) = clean_table(native, particles, frames, &mut rng);
            let mut ragged = false;
            for op in ops {
                if header.len() < 2 {
                    break;
                }
                ragged |= mangle(op, &mut header, &mut rows, &mut rng);
            }
            if ragged && let Some(r) = rows.last_mut() {
                r.pop();
            }
            let count = rows.len().max(1);
            for (row, col, v) in hostile {
                if let Some(r) = rows.get_mut(row % count)
                    && !r.is_empty()
                {
                    let c = col % r.len();
                    r[c] = NUMBERS[v].to_string();
                }
            }
            CsvCase {
                bytes: csv_text(&header, &rows, crlf, bom, quote),
                mpp,
                fps,
                max_lag,
            }
        },
    )
}

/// A valid table of `particles` tracks over `frames` frames: native (seconds, metres, a z
/// column) or trackpy's (frames, pixels).
fn clean_table(
    native: bool,
    particles: usize,
    frames: usize,
    rng: &mut Rng,
) -> (Vec<String>, Vec<Vec<String>>) {
    let header: Vec<String> = if native {
        ["t", "id", "x", "y", "z"].map(String::from).to_vec()
    } else {
        ["frame", "particle", "x", "y"].map(String::from).to_vec()
    };
    let mut rows: Vec<Vec<String>> = Vec::new();
    for f in 0..frames {
        for p in 0..particles {
            let when = if native {
                format!("{}", f as f64 * 0.01)
            } else {
                f.to_string()
            };
            let mut r = vec![
                when,
                p.to_string(),
                format!("{:.3}", rng.uniform(0.0, 200.0)),
                format!("{:.3}", rng.uniform(0.0, 200.0)),
            ];
            if native {
                r[2] = format!("{:.5}", rng.uniform(-0.1, 0.1));
                r[3] = format!("{:.5}", rng.uniform(-0.1, 0.1));
                r.push("0".into());
            }
            rows.push(r);
        }
    }
    (header, rows)
}

/// Applies the mangling `op` to the table (a column dropped, repeated or swapped, one added in
/// front, rows shuffled, a huge id); true for a ragged row, made by the caller at the end.
fn mangle(op: u8, header: &mut Vec<String>, rows: &mut [Vec<String>], rng: &mut Rng) -> bool {
    let c = rng.below(0, header.len());
    match op {
        // Drop a column.
        0 => {
            header.remove(c);
            rows.iter_mut().for_each(|r| {
                r.remove(c);
            });
        }
        // Repeat a column.
        1 => {
            header.push(header[c].clone());
            rows.iter_mut().for_each(|r| r.push(r[c].clone()));
        }
        // Swap two columns.
        2 => {
            let e = rng.below(0, header.len());
            header.swap(c, e);
            rows.iter_mut().for_each(|r| r.swap(c, e));
        }
        // An unknown column, or pandas' unnamed index.
        3 | 4 => {
            header.insert(
                0,
                if op == 3 {
                    "mass".into()
                } else {
                    String::new()
                },
            );
            for (k, r) in rows.iter_mut().enumerate() {
                r.insert(0, k.to_string());
            }
        }
        // A ragged row (made at the end).
        5 => return true,
        // Rows shuffled.
        6 => {
            for i in (1..rows.len()).rev() {
                let j = rng.below(0, i + 1);
                rows.swap(i, j);
            }
        }
        // A huge particle id.
        _ => {
            if let Some(r) = rows.first_mut() {
                let k = header.iter().position(|h| h == "particle" || h == "id");
                if let Some(k) = k.filter(|&k| k < r.len()) {
                    r[k] = "9000000000000000".into();
                }
            }
        }
    }
    false
}

/// The table as CSV bytes, with CRLF line ends, a byte-order mark or every field quoted.
fn csv_text(
    header: &[String],
    rows: &[Vec<String>],
    crlf: bool,
    bom: bool,
    quote: bool,
) -> Vec<u8> {
    let end = if crlf { "\r\n" } else { "\n" };
    let field = |s: &String| {
        if quote && !s.starts_with('"') {
            format!("\"{s}\"")
        } else {
            s.clone()
        }
    };
    let mut text = String::new();
    if bom {
        text.push('\u{feff}');
    }
    text += &header.iter().map(field).collect::<Vec<_>>().join(",");
    text += end;
    for r in rows {
        text += &r.iter().map(field).collect::<Vec<_>>().join(",");
        text += end;
    }
    text.into_bytes()
}

/// Every number of `s` is finite, or NaN where the statistics document "no data".
fn finite_stats(s: &TrackStats) -> Result<(), String> {
    let all_finite = |name: &str, v: &[f64]| -> Result<(), String> {
        match v.iter().find(|x| !x.is_finite()) {
            Some(x) => Err(format!("{name} holds {x}")),
            None => Ok(()),
        }
    };
    let no_inf = |name: &str, v: &[f64]| -> Result<(), String> {
        match v.iter().find(|x| x.is_infinite()) {
            Some(x) => Err(format!("{name} holds {x}")),
            None => Ok(()),
        }
    };
    all_finite("scalars", &[s.frame_interval, s.duration, s.contact_rate])?;
    all_finite("msd.lag_time", &s.msd.lag_time)?;
    for ((m, p), e) in s.msd.msd.iter().zip(&s.msd.pairs).zip(&s.msd.std_error) {
        if !(m.is_finite() || (m.is_nan() && *p == 0)) {
            return Err(format!("msd {m} with {p} pairs"));
        }
        if e.is_infinite() {
            return Err(format!("msd std_error {e}"));
        }
    }
    for (c, p) in s.vacf.vacf.iter().zip(&s.vacf.pairs) {
        if !(c.is_finite() || (c.is_nan() && *p == 0)) {
            return Err(format!("vacf {c} with {p} pairs"));
        }
    }
    no_inf("vacf.normalized", &s.vacf.normalized)?;
    no_inf("vacf.green_kubo_diffusion", &[s.vacf.green_kubo_diffusion])?;
    if s.speed.count > 0 {
        all_finite(
            "speed",
            &[
                s.speed.mean,
                s.speed.median,
                s.speed.p95,
                s.speed.max,
                s.vacf.green_kubo_diffusion,
            ],
        )?;
    }
    all_finite("speed.histogram_edges", &s.speed.histogram_edges)?;
    all_finite("speed.histogram_density", &s.speed.histogram_density)?;
    all_finite("pair_correlation.r", &s.pair_correlation.r)?;
    no_inf("pair_correlation.g", &s.pair_correlation.g)?;
    let options = [
        s.msd.short_exponent,
        s.msd.long_exponent,
        s.msd.diffusion_coefficient,
        s.vacf.persistence_time,
        s.wall_fraction,
    ];
    all_finite(
        "fits",
        &options.iter().flatten().copied().collect::<Vec<_>>(),
    )
}

/// Keys a refusal may name instead of the file (flags' keys).
const FLAG_KEYS: &[&str] = &["metres_per_pixel", "fps", "max_lag", "origin_px"];

fn check_csv(c: &CsvCase) -> Result<Outcome, TestCaseError> {
    let units = Units {
        metres_per_pixel: c.mpp,
        fps: c.fps,
        origin_px: (0.0, 0.0),
    };
    let mut opts = StatsOptions::new(0.015, Arena::BoundingBox);
    opts.max_lag = c.max_lag;
    let text = String::from_utf8_lossy(&c.bytes).into_owned();
    let result = parse_tracks(&c.bytes, "hostile.csv", &units)
        .and_then(|(t, _)| t.stats(&opts, "hostile.csv"))
        .map_err(Error::from);
    match result {
        Err(e) => {
            prop_assert!(e.is_bad_input(), "not bad input: {e}\n{text}");
            let named = match &e {
                Error::InvalidKey { key, .. } => FLAG_KEYS.contains(&key.as_str()),
                other => other.to_string().contains("hostile.csv"),
            };
            prop_assert!(named, "names neither the file nor a flag: {e}\n{text}");
            Ok(Outcome::Refused)
        }
        Ok(s) => {
            if let Err(why) = finite_stats(&s) {
                return Err(TestCaseError::fail(format!("{why}\n{text}")));
            }
            Ok(Outcome::Ran)
        }
    }
}

/// What a case came to.
enum Outcome {
    Refused,
    Ran,
}

/// The same case through the command line: exit 0 with numbers where numbers are expected, or
/// exit 2 naming the file or a flag; never a signal or a panic; the input untouched and
/// nothing left beside it.
fn check_csv_cli(c: &CsvCase, dir: &Path) -> Result<(), TestCaseError> {
    let file = dir.join("hostile.csv");
    std::fs::write(&file, &c.bytes).unwrap();
    let mut args: Vec<String> = vec!["tracks".into(), "hostile.csv".into(), "--json".into()];
    if let Some(m) = c.mpp {
        args.extend(["--metres-per-pixel".into(), m.to_string()]);
    }
    if let Some(f) = c.fps {
        args.extend(["--fps".into(), f.to_string()]);
    }
    if let Some(l) = c.max_lag {
        args.extend(["--max-lag".into(), l.to_string()]);
    }
    let o = bin().current_dir(dir).args(&args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let text = String::from_utf8_lossy(&c.bytes);
    prop_assert!(
        o.status.signal().is_none(),
        "signal {:?}: {err}\n{text}",
        o.status
    );
    prop_assert!(!err.contains("panicked"), "{err}\n{text}");
    match o.status.code() {
        Some(0) => {
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            let s = &v["datasets"][0]["stats"];
            for k in [
                "particles",
                "frames",
                "rows",
                "frame_interval",
                "duration",
                "contact_rate",
            ] {
                prop_assert!(s[k].is_number(), "{k} is {}\n{text}", s[k]);
            }
            prop_assert!(s["speed"]["max"].is_number(), "speed.max\n{text}");
        }
        Some(2) => prop_assert!(
            err.contains("hostile.csv") || err.contains("--"),
            "names neither the file nor a flag: {err}\n{text}"
        ),
        other => prop_assert!(false, "exit {other:?}: {err}\n{text}"),
    }
    prop_assert_eq!(
        std::fs::read(&file).unwrap(),
        c.bytes.clone(),
        "input changed"
    );
    prop_assert_eq!(listing(dir), vec!["hostile.csv".to_string()]);
    Ok(())
}

fn csv_cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(3000)
}

#[test]
fn hostile_tracks_files_are_refused_by_name_or_give_finite_statistics() {
    // `PROPTEST_CASES` sets the number of cases (default 3000, about 2 s in the library); one
    // case in 40 also goes through the command line.
    let dir = fresh_dir("csv-props");
    let (ran, refused_, n) = (Cell::new(0usize), Cell::new(0usize), Cell::new(0usize));
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: csv_cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    });
    let result = runner.run(&csv_case(), |c| {
        n.set(n.get() + 1);
        let outcome = match std::panic::catch_unwind(|| check_csv(&c)) {
            Ok(r) => r?,
            Err(_) => {
                return Err(TestCaseError::fail(format!(
                    "panicked on\n{}",
                    String::from_utf8_lossy(&c.bytes)
                )));
            }
        };
        match outcome {
            Outcome::Ran => ran.set(ran.get() + 1),
            Outcome::Refused => refused_.set(refused_.get() + 1),
        }
        if n.get() % 40 == 0 {
            check_csv_cli(&c, &dir)?;
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (ran, refused_, n) = (ran.get(), refused_.get(), n.get());
    eprintln!("{ran} hostile tracks files gave statistics, {refused_} were refused");
    // Both halves of the property are exercised.
    assert!(
        ran * 20 >= n && refused_ * 20 >= n,
        "{ran} ran, {refused_} refused of {n}"
    );
}
