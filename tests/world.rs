//! The many-sphere world: agreement with `bounce`, rest on a cold plate, momentum in
//! collisions, no tunnelling, thread independence, the response map's cache.

use leidenfrost::bounce::{BounceConfig, Stop, run_sequence};
use leidenfrost::chain::ChainParams;
use leidenfrost::studies::Numerics;
use leidenfrost::world::response::ResponseMap;
use leidenfrost::world::scene::parse_scene;
use leidenfrost::world::sim::{RunOptions, RunOutput, run};

const G: f64 = 9.8;

fn run_text(toml: &str, threads: usize) -> RunOutput {
    let scene = parse_scene(toml, "test.toml").expect("scene parses");
    run(
        &scene,
        RunOptions {
            threads,
            ..Default::default()
        },
    )
    .expect("run succeeds")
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
        |a: &leidenfrost::world::sim::TrackRow, b: &leidenfrost::world::sim::TrackRow| a.vz + b.vz;
    assert!((pz(&a1, &b1) - (pz(&a0, &b0) - 2.0 * G * t_end)).abs() < 1e-4);
    // Energy does not grow (restitution 0.5).
    let ke = |a: &leidenfrost::world::sim::TrackRow| a.vx * a.vx + a.vy * a.vy;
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
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/fig1a.toml"))
        .unwrap()
        .replace("duration = 20.0", "duration = 2.0");
    let (one, two) = (run_text(&text, 1), run_text(&text, 2));
    assert!(one.impacts.len() > 20);
    assert_eq!(one.tracks, two.tracks);
    assert_eq!(one.impacts, two.impacts);
    let other_seed = run_text(&text.replace("seed = 1 ", "seed = 2 "), 2);
    assert_ne!(one.tracks, other_seed.tracks, "the seed changes the kicks");
}

#[test]
fn response_map_is_cached_and_rebuilt_when_a_parameter_changes() {
    let dir = std::env::temp_dir().join(format!("leidenfrost-map-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let p = ChainParams::default();
    let num = Numerics::default();
    let (m1, c1) = ResponseMap::cached(&dir, &p, true, &num, 6, [0.1, 1.5]).unwrap();
    let (m2, c2) = ResponseMap::cached(&dir, &p, true, &num, 6, [0.1, 1.5]).unwrap();
    assert!(!c1 && c2, "built, then read back");
    assert_eq!(m1, m2);
    let q = ChainParams {
        build_rate: 2e8,
        ..p
    };
    let (m3, c3) = ResponseMap::cached(&dir, &q, true, &num, 6, [0.1, 1.5]).unwrap();
    assert!(!c3 && m3.key != m1.key, "a changed alpha rebuilds");
    let (_, c4) = ResponseMap::cached(&dir, &p, false, &num, 6, [0.1, 1.5]).unwrap();
    assert!(!c4, "the cold plate has its own map");
    // The map reproduces the chain at its own points and interpolates between them.
    let pt = m1.points[3];
    let (v_out, t_c) = m1.response(pt.impact_speed);
    assert!(
        (v_out / pt.release_speed - 1.0).abs() < 1e-12 && (t_c - pt.contact_time).abs() < 1e-15
    );
    let _ = std::fs::remove_dir_all(&dir);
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
