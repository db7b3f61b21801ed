//! Property test of the scene reader and the world on hostile scenes: scenes made of the schema's
//! keys with values at every documented bound, just beyond it, far beyond, NaN, infinite, of the
//! wrong type, and arrays of every length from 0 to 5. Each must be refused as bad input (exit 2)
//! with a message naming the file, a line and one of the keys written, or run to a finite result
//! — never panic. Runs are 20 ms of simulated time: at the chain level when the scene asks for
//! it and an impact is estimated under 50 ms (`world::cost::chain_impact`; a step of 1e-12 s or
//! kappa = 1e9 N is minutes per impact, which the command line announces or refuses), else at
//! restitution (map building is covered elsewhere: 200 chain impacts per case would be minutes).
//! `PROPTEST_CASES` sets the number of cases (default 5000, about 2 s).

use leidenfrost_world::scene::{Fidelity, parse_scene};
use leidenfrost_world::sim::{RunOptions, run_collected};
use proptest::prelude::*;

#[derive(Clone, Copy, Debug)]
enum Kind {
    /// A number in [lo, hi] (open at lo if `open`).
    Float {
        lo: f64,
        hi: f64,
        typical: f64,
    },
    /// An integer in [lo, hi].
    Int {
        lo: i64,
        hi: i64,
        typical: i64,
    },
    /// One of these strings.
    Enum(&'static [&'static str]),
    Bool,
}

/// (table, key, kind): the schema of docs/reference/scenes.md, outputs' paths left out (tests write no
/// files here).
const KEYS: &[(&str, &str, Kind)] = &[
    (
        "",
        "duration",
        Kind::Float {
            lo: 0.0,
            hi: 1e5,
            typical: 0.02,
        },
    ),
    (
        "",
        "world_step",
        Kind::Float {
            lo: 1e-6,
            hi: 1e-2,
            typical: 1e-3,
        },
    ),
    (
        "",
        "seed",
        Kind::Int {
            lo: 0,
            hi: i64::MAX,
            typical: 7,
        },
    ),
    (
        "",
        "dimensions",
        Kind::Int {
            lo: 2,
            hi: 3,
            typical: 3,
        },
    ),
    (
        "",
        "gravity",
        Kind::Float {
            lo: 0.0,
            hi: 1000.0,
            typical: 9.8,
        },
    ),
    (
        "",
        "fidelity",
        Kind::Enum(&["chain", "map", "restitution", "auto"]),
    ),
    ("plate", "shape", Kind::Enum(&["flat", "dish"])),
    (
        "plate",
        "radius_of_curvature",
        Kind::Float {
            lo: 0.05,
            hi: 1e3,
            typical: 0.819,
        },
    ),
    (
        "plate",
        "radius",
        Kind::Float {
            lo: 0.02,
            hi: 10.0,
            typical: 0.15,
        },
    ),
    (
        "plate",
        "rim_height",
        Kind::Float {
            lo: 0.0,
            hi: 1.0,
            typical: 0.1,
        },
    ),
    ("plate", "hot", Kind::Bool),
    (
        "sphere",
        "diameter",
        Kind::Float {
            lo: 1e-6,
            hi: 10.0,
            typical: 1.49e-2,
        },
    ),
    (
        "sphere",
        "mass",
        Kind::Float {
            lo: 1e-12,
            hi: 1e3,
            typical: 1.75e-3,
        },
    ),
    (
        "sphere",
        "youngs_modulus",
        Kind::Float {
            lo: 1.0,
            hi: 1e12,
            typical: 5e4,
        },
    ),
    (
        "sphere",
        "poisson_ratio",
        Kind::Float {
            lo: 0.0,
            hi: 0.5,
            typical: 0.5,
        },
    ),
    (
        "model",
        "n",
        Kind::Int {
            lo: 3,
            hi: 100_000,
            typical: 51,
        },
    ),
    (
        "model",
        "kappa",
        Kind::Float {
            lo: 1e-9,
            hi: 1e9,
            typical: 0.6,
        },
    ),
    (
        "model",
        "alpha",
        Kind::Float {
            lo: 0.0,
            hi: 1e13,
            typical: 1.5e8,
        },
    ),
    (
        "model",
        "tau",
        Kind::Float {
            lo: 1e-12,
            hi: 1e3,
            typical: 5e-5,
        },
    ),
    (
        "model",
        "trap_height",
        Kind::Float {
            lo: 1e-9,
            hi: 1e-2,
            typical: 5e-5,
        },
    ),
    (
        "model",
        "ks_factor",
        Kind::Float {
            lo: 1.0,
            hi: 1e10,
            typical: 1e5,
        },
    ),
    (
        "model",
        "beta_s",
        Kind::Float {
            lo: 0.0,
            hi: 1e7,
            typical: 500.0,
        },
    ),
    (
        "model",
        "contact_area",
        Kind::Enum(&["plane_cut", "printed"]),
    ),
    ("model", "stepper", Kind::Enum(&["implicit", "explicit"])),
    (
        "model",
        "dt",
        Kind::Float {
            lo: 1e-12,
            hi: 1e-3,
            typical: 1e-6,
        },
    ),
    (
        "model",
        "accuracy",
        Kind::Float {
            lo: 1e-3,
            hi: 1e6,
            typical: 10.0,
        },
    ),
    (
        "model",
        "restitution",
        Kind::Float {
            lo: 0.0,
            hi: 1.5,
            typical: 0.92,
        },
    ),
    (
        "model",
        "map_points",
        Kind::Int {
            lo: 4,
            hi: 10_000,
            typical: 200,
        },
    ),
    (
        "kicks",
        "fraction",
        Kind::Float {
            lo: 0.0,
            hi: 10.0,
            typical: 0.2,
        },
    ),
    (
        "kicks",
        "retention",
        Kind::Float {
            lo: 0.0,
            hi: 1.0,
            typical: 0.8,
        },
    ),
    (
        "contact",
        "restitution",
        Kind::Float {
            lo: 0.0,
            hi: 1.0,
            typical: 0.5,
        },
    ),
    (
        "contact",
        "friction",
        Kind::Float {
            lo: 0.0,
            hi: 10.0,
            typical: 0.3,
        },
    ),
    (
        "ageing",
        "mass_loss",
        Kind::Float {
            lo: 0.0,
            hi: 1.75e-5,
            typical: 1.5e-7,
        },
    ),
    (
        "ageing",
        "min_mass_fraction",
        Kind::Float {
            lo: 0.05,
            hi: 0.99,
            typical: 0.5,
        },
    ),
    (
        "ageing",
        "map_masses",
        Kind::Int {
            lo: 2,
            hi: 64,
            typical: 5,
        },
    ),
    (
        "ageing",
        "fracture_mean_impacts",
        Kind::Float {
            lo: 1.0,
            hi: 1e12,
            typical: 100.0,
        },
    ),
    (
        "output",
        "track_interval",
        Kind::Float {
            lo: 1e-5,
            hi: 1.0,
            typical: 1.0 / 120.0,
        },
    ),
];

/// A value of `kind` for variant `v` (0..10): typical, the bounds, just and far beyond them,
/// NaN, infinite, the wrong type, a fraction for an integer.
fn value(kind: Kind, v: usize) -> String {
    match kind {
        Kind::Float { lo, hi, typical } => {
            let x = match v {
                0 => typical,
                1 => lo,
                2 => hi,
                3 => lo - lo.abs().max(1e-300) * 1e-9,
                4 => hi * (1.0 + 1e-9),
                5 => -hi * 10.0,
                6 => return "nan".into(),
                7 => return "inf".into(),
                8 => return "\"fast\"".into(),
                _ => hi * 1e6,
            };
            format!("{x:e}")
        }
        Kind::Int { lo, hi, typical } => match v {
            0 => typical.to_string(),
            1 => lo.to_string(),
            2 => hi.to_string(),
            3 => (lo as i128 - 1).to_string(),
            4 => (hi as i128 + 1).to_string(),
            5 => "1.5".into(),
            6 => "\"three\"".into(),
            7 => "-9223372036854775808".into(),
            _ => typical.to_string(),
        },
        Kind::Enum(names) => match v {
            0..=3 => format!("\"{}\"", names[v % names.len()]),
            4 => "\"warp\"".into(),
            5 => "3".into(),
            _ => format!("\"{}\"", names[0]),
        },
        Kind::Bool => match v {
            0..=3 => "true".into(),
            4..=6 => "false".into(),
            _ => "\"yes\"".into(),
        },
    }
}

/// An array of `len` numbers drawn from `xs` (cycled).
fn array(len: usize, xs: &[f64]) -> String {
    let items: Vec<String> = (0..len)
        .map(|i| format!("{:e}", xs[i % xs.len()]))
        .collect();
    format!("[{}]", items.join(", "))
}

#[derive(Debug, Clone)]
struct Case {
    /// Chosen keys: (index into KEYS, value variant).
    keys: Vec<(usize, usize)>,
    /// Explicit spheres: (position length, position values, velocity length or none).
    spheres: Vec<(usize, [f64; 3], Option<usize>)>,
    /// A spawn table: (count, region length, drop height length, speed variant).
    spawn: Option<(i64, usize, usize, usize)>,
    /// Extra fixed arrays: map_speed_range's length and trace_spheres' ids.
    map_speed_range: Option<usize>,
    trace: Option<Vec<i64>>,
}

fn case() -> impl Strategy<Value = Case> {
    // Mostly values in range and arrays of the right length, so that many scenes are valid and
    // run; the rest hostile.
    let variant = || prop_oneof![17 => 0usize..3, 3 => 3usize..10];
    let length = |right: usize, most: usize| prop_oneof![9 => Just(right), 1 => 0usize..most];
    (
        prop::collection::vec((0..KEYS.len(), variant()), 0..6),
        prop::collection::vec(
            (
                length(3, 6),
                prop::array::uniform3(prop_oneof![
                    12 => Just(0.03),
                    2 => Just(0.0),
                    1 => Just(-0.05),
                    1 => Just(0.09),
                    1 => Just(150.0),
                    1 => Just(1e-9)
                ]),
                prop::option::of(length(3, 6)),
            ),
            1..3,
        ),
        prop::option::weighted(
            0.3,
            (
                prop_oneof![6 => Just(3i64), 1 => Just(0), 1 => Just(1), 1 => Just(100_001)],
                length(4, 6),
                length(2, 4),
                variant(),
            ),
        ),
        prop::option::weighted(0.3, length(2, 5)),
        prop::option::weighted(
            0.3,
            prop::collection::vec(prop_oneof![8 => 0i64..2, 2 => -1i64..6], 0..3),
        ),
    )
        .prop_map(|(keys, spheres, spawn, map_speed_range, trace)| Case {
            keys,
            spheres,
            spawn,
            map_speed_range,
            trace,
        })
}

impl Case {
    /// The scene text and the keys it writes (for the message check).
    fn text(&self) -> (String, Vec<String>) {
        let mut tables: Vec<(&str, Vec<String>)> = vec![
            ("", vec![]),
            ("plate", vec![]),
            ("sphere", vec![]),
            ("model", vec![]),
            ("kicks", vec![]),
            ("contact", vec![]),
            ("ageing", vec![]),
            ("output", vec![]),
        ];
        let mut written = vec!["spheres".to_string(), "spawn".to_string()];
        let mut seen = std::collections::HashSet::new();
        for &(k, v) in &self.keys {
            if !seen.insert(k) {
                continue; // a key twice is a TOML error of its own, tested elsewhere
            }
            let (table, key, kind) = KEYS[k];
            let lines = &mut tables.iter_mut().find(|(t, _)| *t == table).unwrap().1;
            lines.push(format!("{key} = {}", value(kind, v)));
            written.push(key.to_string());
            written.push(table.to_string());
        }
        if let Some(len) = self.map_speed_range {
            let lines = &mut tables.iter_mut().find(|(t, _)| *t == "model").unwrap().1;
            lines.push(format!(
                "map_speed_range = {}",
                array(len, &[0.05, 2.0, 3.0])
            ));
            written.push("map_speed_range".into());
        }
        if let Some(ids) = &self.trace {
            let lines = &mut tables.iter_mut().find(|(t, _)| *t == "output").unwrap().1;
            let ids: Vec<String> = ids.iter().map(|i| i.to_string()).collect();
            lines.push(format!("trace_spheres = [{}]", ids.join(", ")));
            written.push("trace_spheres".into());
        }
        let mut text = String::new();
        for (table, lines) in &tables {
            if lines.is_empty() {
                continue;
            }
            if !table.is_empty() {
                text += &format!("[{table}]\n");
            }
            for l in lines {
                text += l;
                text += "\n";
            }
        }
        for (i, (len, xyz, velocity)) in self.spheres.iter().enumerate() {
            // Spheres 4 cm apart in x, so that they overlap only where a value says so.
            let xyz = [xyz[0] + 0.04 * i as f64, xyz[1], xyz[2]];
            text += &format!("[[spheres]]\nposition = {}\n", array(*len, &xyz));
            if let Some(vl) = velocity {
                text += &format!("velocity = {}\n", array(*vl, &[0.1, -0.2, -3.0, 70.0]));
            }
            written.extend(["position".into(), "velocity".into()]);
        }
        if let Some((count, region, drop, speed)) = self.spawn {
            text += &format!(
                "[spawn]\ncount = {count}\nregion = {}\ndrop_height = {}\nspeed = {}\n",
                array(region, &[-0.1, 0.1, -0.1, 0.1, 9.0]),
                array(drop, &[0.01, 0.03, 7.0]),
                value(
                    Kind::Float {
                        lo: 0.0,
                        hi: 100.0,
                        typical: 0.1
                    },
                    speed
                )
            );
            written.extend(["count", "region", "drop_height", "speed"].map(String::from));
        }
        (text, written)
    }
}

/// Cases that parsed and ran, of all cases checked.
static RAN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
static CHECKED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn check(case: &Case) -> Result<(), TestCaseError> {
    CHECKED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let (text, written) = case.text();
    match parse_scene(&text, "bad.toml") {
        Err(e) => {
            let msg = e.to_string();
            if std::env::var_os("SCENE_PROPS_DEBUG").is_some() {
                eprintln!("refused: {msg}");
            }
            prop_assert!(e.is_bad_input(), "not bad input: {msg}\n{text}");
            prop_assert!(msg.contains("bad.toml"), "no file named: {msg}\n{text}");
            prop_assert!(
                written
                    .iter()
                    .filter(|k| !k.is_empty())
                    .any(|k| msg.contains(k.as_str())),
                "names none of the keys written ({written:?}): {msg}\n{text}"
            );
        }
        Ok(scene) => {
            // Live chains only where an impact is estimated under 50 ms: a step of 1e-12 s or
            // kappa = 1e9 N is minutes of work per impact (the command line announces or
            // refuses it), and the chain's extremes have tests of their own.
            let live = scene.fidelity == Fidelity::Chain
                && leidenfrost_world::cost::chain_impact(&scene) < 0.05;
            let opts = RunOptions {
                fidelity: Some(if live {
                    Fidelity::Chain
                } else {
                    Fidelity::Restitution
                }),
                duration: Some(scene.duration.min(0.02)),
                threads: 1,
                interrupt: None,
                cache_dir: None,
            };
            match run_collected(&scene, &opts) {
                Ok(out) => {
                    RAN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let s = out.summary;
                    prop_assert!(
                        s.mean_bounce_height.is_finite() && s.mean_horizontal_speed.is_finite(),
                        "non-finite summary {s:?}\n{text}"
                    );
                    for r in &out.tracks {
                        prop_assert!(
                            [r.x, r.y, r.z, r.vx, r.vy, r.vz]
                                .iter()
                                .all(|v| v.is_finite()),
                            "non-finite track {r:?}\n{text}"
                        );
                    }
                }
                Err(e) => {
                    let msg = e.to_string();
                    prop_assert!(
                        e.is_bad_input(),
                        "a valid scene failed at run time: {msg}\n{text}"
                    );
                    prop_assert!(
                        written
                            .iter()
                            .filter(|k| !k.is_empty())
                            .any(|k| msg.contains(k.as_str())),
                        "a run-time refusal names none of the keys: {msg}\n{text}"
                    );
                }
            }
        }
    }
    Ok(())
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(5000)
}

#[test]
fn hostile_scenes_are_refused_by_key_or_run_to_a_finite_result() {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    });
    let result = runner.run(&case(), |c| match std::panic::catch_unwind(|| check(&c)) {
        Ok(r) => r,
        Err(_) => Err(TestCaseError::fail(format!("panicked on\n{}", c.text().0))),
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (ran, checked) = (
        RAN.load(std::sync::atomic::Ordering::Relaxed),
        CHECKED.load(std::sync::atomic::Ordering::Relaxed),
    );
    eprintln!("{ran} of {checked} hostile scenes were valid and ran; the rest were refused");
    // Both halves of the property are exercised.
    assert!(
        ran * 10 >= checked && ran * 10 <= checked * 9,
        "{ran} of {checked} ran"
    );
}
