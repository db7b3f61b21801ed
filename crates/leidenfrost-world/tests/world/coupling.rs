//! The many-sphere world: agreement with `bounce`, rest on a cold plate, momentum in
//! collisions, no tunnelling, thread independence, the response map's cache.

use leidenfrost_model::bounce::{BounceConfig, Stop, run_sequence};
use leidenfrost_model::chain::{ChainParams, Numerics};
use leidenfrost_world::response::{MapSource, MapSpec, ResponseMap};
use leidenfrost_world::scene::{Scene, load_scene, parse_scene};
use leidenfrost_world::sim::{RunOptions, RunOutput, run_collected};
use std::path::PathBuf;

const G: f64 = 9.8;

fn run_scene(scene: &Scene, threads: usize) -> RunOutput {
    run_collected(
        scene,
        &RunOptions {
            threads,
            ..Default::default()
        },
    )
    .expect("run succeeds")
}

fn run_text(toml: &str, threads: usize) -> RunOutput {
    run_scene(
        &parse_scene(toml, "test.toml").expect("scene parses"),
        threads,
    )
}

/// A fresh, empty directory for test `name`.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("leidenfrost-world-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn single_sphere_at_chain_detail_reproduces_bounce() {
    let out = run_text(
        r#"
duration = 1.5
fidelity = "chain"
[plate]
radius = 0.15
hot = true
[kicks]
fraction = 0.0
[[spheres]]
position = [0.0, 0.0, 0.03]
"#,
        1,
    );
    let mut cfg = BounceConfig::new(0.03, true);
    cfg.stop = Stop::Bounces(out.impacts.len());
    let seq = run_sequence(&cfg).unwrap();
    assert!(out.impacts.len() >= 6, "{} impacts", out.impacts.len());
    for (w, b) in out.impacts.iter().zip(&seq.bounces) {
        let world_h = w.v_out * w.v_out / (2.0 * G);
        let rel = world_h / b.rebound_height - 1.0;
        assert!(
            rel.abs() < 0.01,
            "bounce {}: world {world_h} m, bounce {} m",
            b.index,
            b.rebound_height
        );
        assert!(
            (w.t / b.t_in - 1.0).abs() < 0.01,
            "impact times {} vs {}",
            w.t,
            b.t_in
        );
    }
}

#[test]
fn on_a_cold_plate_every_sphere_comes_to_rest() {
    let out = run_text(
        r#"
duration = 4.0
fidelity = "chain"
[plate]
radius = 0.15
rim_height = 0.1
hot = false
[[spheres]]
position = [0.0, 0.0, 0.03]
[[spheres]]
position = [0.05, 0.05, 0.02]
[[spheres]]
position = [-0.06, 0.03, 0.04]
"#,
        2,
    );
    assert_eq!(out.summary.resting, 3, "{:?}", out.summary);
    for id in 0..3 {
        let last = out.tracks.iter().rev().find(|r| r.id == id).unwrap();
        assert_eq!((last.vx, last.vy, last.vz), (0.0, 0.0, 0.0));
    }
    assert!(
        out.impacts.iter().all(|i| i.v_out < i.v_in),
        "cold impacts lose energy"
    );
}

#[test]
fn head_on_collision_conserves_momentum() {
    // Two spheres high above the plate, moving towards each other at 1 m/s.
    let out = run_text(
        r#"
duration = 0.06
world_step = 1e-4
fidelity = "restitution"
[plate]
radius = 0.3
[output]
track_interval = 1e-4
[[spheres]]
position = [-0.02, 0.0, 0.5]
velocity = [1.0, 0.0, 0.0]
[[spheres]]
position = [0.02, 0.0, 0.5]
velocity = [-1.0, 0.0, 0.0]
"#,
        1,
    );
    let at = |t: f64, id: usize| {
        *out.tracks
            .iter()
            .find(|r| r.id == id && r.t >= t - 1e-9)
            .unwrap()
    };
    let t_end = out.tracks.last().unwrap().t;
    let (a0, b0) = (at(0.0, 0), at(0.0, 1));
    let (a1, b1) = (at(t_end, 0), at(t_end, 1));
    assert!(
        a1.vx < 0.0 && b1.vx > 0.0,
        "they bounced apart: {} {}",
        a1.vx,
        b1.vx
    );
    let (px0, px1) = (a0.vx + b0.vx, a1.vx + b1.vx);
    assert!(
        (px1 - px0).abs() < 1e-5,
        "x momentum per mass {px0} -> {px1}"
    );
    let (py0, py1) = (a0.vy + b0.vy, a1.vy + b1.vy);
    assert!((py1 - py0).abs() < 1e-5);
    // Vertical momentum changes only by gravity.
    let pz =
        |a: &leidenfrost_world::sim::TrackRow, b: &leidenfrost_world::sim::TrackRow| a.vz + b.vz;
    assert!((pz(&a1, &b1) - (pz(&a0, &b0) - 2.0 * G * t_end)).abs() < 1e-4);
    // Energy does not grow (restitution 0.5).
    let ke = |a: &leidenfrost_world::sim::TrackRow| a.vx * a.vx + a.vy * a.vy;
    assert!(ke(&a1) + ke(&b1) < ke(&a0) + ke(&b0));
}

#[test]
fn nothing_passes_through_the_plate_or_the_rim_at_one_metre_per_second() {
    let out = run_text(
        r#"
duration = 1.0
fidelity = "chain"
[plate]
radius = 0.1
rim_height = 0.2
hot = true
[kicks]
fraction = 0.0
[[spheres]]
position = [0.0, 0.0, 0.01]
velocity = [0.0, 0.0, -1.0]
[[spheres]]
position = [0.05, 0.05, 0.002]
velocity = [1.0, 0.0, 0.0]
[[spheres]]
position = [-0.05, -0.05, 0.02]
velocity = [0.0, -1.0, -1.0]
"#,
        2,
    );
    let r = ChainParams::default().sphere.radius();
    for row in &out.tracks {
        assert!(
            row.z > 0.0,
            "sphere {} below the plate at t = {}: z = {}",
            row.id,
            row.t,
            row.z
        );
        assert!(
            row.x.abs() <= 0.1 - r + 1e-6 && row.y.abs() <= 0.1 - r + 1e-6,
            "{row:?}"
        );
    }
    assert_eq!(out.summary.lost, 0);
    assert!(out.impacts.iter().any(|i| i.id == 0 && i.v_in > 1.0));
}

#[test]
fn tracks_are_identical_on_one_and_two_threads() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/fig1a.toml");
    let mut scene = load_scene(std::path::Path::new(path)).unwrap();
    scene.duration = 2.0;
    let (one, two) = (run_scene(&scene, 1), run_scene(&scene, 2));
    assert!(one.impacts.len() > 20);
    assert_eq!(one.tracks, two.tracks);
    assert_eq!(one.impacts, two.impacts);
    scene.seed = 2;
    let other_seed = run_scene(&scene, 2);
    assert_ne!(one.tracks, other_seed.tracks, "the seed changes the kicks");
}

fn small_map(params: ChainParams, hot: bool) -> MapSpec {
    MapSpec {
        params,
        hot,
        numerics: Numerics::default(),
        points: 6,
        speed_range: [0.1, 1.5],
    }
}

#[test]
fn response_map_is_cached_and_rebuilt_when_a_parameter_changes() {
    let dir = temp_dir("map");
    let p = ChainParams::default();
    let spec = small_map(p, true);
    let (m1, s1) = ResponseMap::cached(&dir, &spec).unwrap();
    let (m2, s2) = ResponseMap::cached(&dir, &spec).unwrap();
    assert_eq!(
        (s1, s2),
        (MapSource::Built, MapSource::Cache),
        "built, then read back"
    );
    assert_eq!(m1, m2);
    let q = ChainParams { alpha: 2e8, ..p };
    let (m3, s3) = ResponseMap::cached(&dir, &small_map(q, true)).unwrap();
    assert!(
        s3 == MapSource::Built && m3.key != m1.key,
        "a changed alpha rebuilds"
    );
    let (_, s4) = ResponseMap::cached(&dir, &small_map(p, false)).unwrap();
    assert_eq!(s4, MapSource::Built, "the cold plate has its own map");
    // The map reproduces the chain at its own points and interpolates between them.
    let pt = m1.points[3];
    let (v_out, t_c) = m1.response(pt.impact_speed);
    assert!(
        (v_out / pt.release_speed - 1.0).abs() < 1e-12 && (t_c - pt.contact_time).abs() < 1e-15
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_map_cached_by_another_build_is_not_reused() {
    let spec = small_map(ChainParams::default(), true);
    let key = spec.key();
    assert_eq!(
        key,
        spec.key_for(
            leidenfrost_model::VERSION,
            leidenfrost_model::SOURCE_FINGERPRINT
        )
    );
    assert_eq!(
        leidenfrost_model::SOURCE_FINGERPRINT.len(),
        64,
        "a SHA-256 of the model's sources"
    );
    // Another version or other model sources give another key, so another file.
    let other_version = spec.key_for("0.0.1", leidenfrost_model::SOURCE_FINGERPRINT);
    let other_code = spec.key_for(leidenfrost_model::VERSION, &"0".repeat(64));
    assert!(key != other_version && key != other_code && other_version != other_code);
    // A file left at this build's path by another build (its key inside) is rebuilt.
    let dir = temp_dir("map-foreign");
    let (map, _) = ResponseMap::cached(&dir, &spec).unwrap();
    let path = spec.cache_file(&dir);
    let foreign = ResponseMap {
        key: other_code,
        ..map.clone()
    };
    std::fs::write(&path, serde_json::to_vec(&foreign).unwrap()).unwrap();
    let (again, source) = ResponseMap::cached(&dir, &spec).unwrap();
    assert!(
        matches!(&source, MapSource::Rebuilt(why) if why.contains("another map's key")),
        "{source:?}"
    );
    assert_eq!(again, map);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_truncated_or_emptied_cache_file_is_rebuilt_with_a_warning() {
    let dir = temp_dir("map-truncated");
    let spec = small_map(ChainParams::default(), true);
    let (map, _) = ResponseMap::cached(&dir, &spec).unwrap();
    let path = spec.cache_file(&dir);
    let whole = std::fs::read(&path).unwrap();
    std::fs::write(&path, &whole[..whole.len() / 2]).unwrap();
    let (again, source) = ResponseMap::cached(&dir, &spec).unwrap();
    assert!(
        matches!(&source, MapSource::Rebuilt(why) if why.contains("is not a map file")),
        "{source:?}"
    );
    assert_eq!(again, map);
    assert_eq!(
        std::fs::read(&path).unwrap(),
        whole,
        "the rebuilt file is whole again"
    );
    // The right key and no points, or an absurd value: rebuilt too, never used.
    for bad in [
        ResponseMap {
            points: Vec::new(),
            ..map.clone()
        },
        ResponseMap {
            points: map
                .points
                .iter()
                .map(|p| leidenfrost_world::response::MapPoint {
                    release_speed: 1e308,
                    ..*p
                })
                .collect(),
            ..map.clone()
        },
    ] {
        std::fs::write(&path, serde_json::to_vec(&bad).unwrap()).unwrap();
        let (again, source) = ResponseMap::cached(&dir, &spec).unwrap();
        assert!(matches!(source, MapSource::Rebuilt(_)), "{source:?}");
        assert_eq!(again, map);
    }
    // No temporary file is left beside it.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn on_the_moon_touch_down_and_rebound_follow_free_flight_in_its_gravity() {
    let g_moon: f64 = 1.62;
    let h0: f64 = 0.03;
    let out = run_text(
        &format!(
            r#"
duration = 3.0
gravity = {g_moon}
fidelity = "chain"
[plate]
radius = 0.15
hot = true
[kicks]
fraction = 0.0
[[spheres]]
position = [0.0, 0.0, {h0}]
"#
        ),
        1,
    );
    let imp = &out.impacts;
    assert!(imp.len() >= 4, "{} impacts", imp.len());
    // Touch-down after a drop from h0: sqrt(2 g h0) in the Moon's gravity (f32 positions).
    let v0 = (2.0 * g_moon * h0).sqrt();
    assert!(
        (imp[0].v_in / v0 - 1.0).abs() < 1e-3,
        "{} vs {v0}",
        imp[0].v_in
    );
    for w in imp.windows(2) {
        // The next touch-down comes at the release speed, after a flight of 2 v / g.
        assert!(
            (w[1].v_in / w[0].v_out - 1.0).abs() < 1e-3,
            "touch-down {} after release {}",
            w[1].v_in,
            w[0].v_out
        );
        let flight = w[1].t - (w[0].t + w[0].contact_time);
        let expected = 2.0 * w[0].v_out / g_moon;
        assert!(
            (flight / expected - 1.0).abs() < 5e-3,
            "flight {flight} s vs {expected} s"
        );
    }
    // The same sphere's bounce sequence in the same gravity rebounds alike.
    let mut cfg = BounceConfig::new(h0, true);
    cfg.params.gravity = g_moon;
    cfg.stop = Stop::Bounces(imp.len());
    let seq = run_sequence(&cfg).unwrap();
    for (w, b) in imp.iter().zip(&seq.bounces) {
        let world_h = w.v_out * w.v_out / (2.0 * g_moon);
        assert!(
            (world_h / b.rebound_height - 1.0).abs() < 0.01,
            "world {world_h} m vs bounce {} m",
            b.rebound_height
        );
    }
}

#[test]
fn zero_gravity_is_refused_with_a_clear_message() {
    let e = parse_scene(
        "gravity = 0.0\n[[spheres]]\nposition = [0.0, 0.0, 0.01]\n",
        "zero.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("zero.toml line 1: gravity") && e.contains("fall back"),
        "{e}"
    );
    let mut cfg = leidenfrost_model::chain::ImpactConfig::new(0.035, true);
    cfg.params.gravity = 0.0;
    let e = leidenfrost_model::chain::run_impact(&cfg)
        .unwrap_err()
        .to_string();
    assert!(e.contains("gravity") && e.contains("(0, 1000]"), "{e}");
}

#[test]
fn a_resting_sphere_slides_against_friction_and_stops() {
    let out = run_text(
        r#"
duration = 1.0
fidelity = "chain"
[plate]
radius = 0.2
hot = false
[contact]
friction = 0.3
[[spheres]]
position = [0.0, 0.0, 0.0]
velocity = [0.3, 0.0, 0.0]
"#,
        1,
    );
    let last = out.tracks.last().unwrap();
    assert_eq!(out.summary.resting, 1);
    assert_eq!((last.vx, last.vz), (0.0, 0.0), "stopped");
    // Friction mu g = 2.94 m/s^2 stops 0.3 m/s within 15 mm (less after the impacts' losses).
    assert!(last.x > 0.005 && last.x < 0.016, "slid {} m", last.x);
}

#[test]
fn a_sphere_dropped_on_a_resting_one_does_not_sink_into_it() {
    let d = ChainParams::default().sphere.diameter;
    let out = run_text(
        &format!(
            r#"
duration = 0.6
fidelity = "map"
[plate]
radius = 0.2
hot = false
[[spheres]]
position = [0.0, 0.0, 0.0]
[[spheres]]
position = [0.002, 0.0, {}]
"#,
            d + 0.01
        ),
        1,
    );
    let mut closest = f64::INFINITY;
    for pair in out.tracks.chunks(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let dist = ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt();
        closest = closest.min(dist);
    }
    assert!(
        closest > 0.95 * d,
        "centres came within {closest} m (diameter {d} m)"
    );
}

#[test]
fn a_sphere_that_flies_over_the_rim_is_lost() {
    let out = run_text(
        r#"
duration = 2.0
fidelity = "restitution"
[plate]
radius = 0.05
rim_height = 0.005
[[spheres]]
position = [0.0, 0.0, 0.02]
velocity = [0.5, 0.0, 1.0]
"#,
        1,
    );
    assert_eq!(out.summary.lost, 1, "{:?}", out.summary);
}
