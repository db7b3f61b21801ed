//! Checkpoints: a run stopped, its state written to bytes and read back into a new world, goes on
//! bit for bit as the uninterrupted run (tracks, impacts, deaths and the summary's statistics), at
//! chain and map detail, ageing or not, in 3-D and 2-D, on 1 and 2 threads.

use leidenfrost_world::scene::{Scene, parse_scene};
use leidenfrost_world::sim::{
    Collector, Observer, RunOptions, RunSummary, Snapshot, World, run_collected,
};

fn scene(toml: &str) -> Scene {
    parse_scene(toml, "test").unwrap()
}

/// The summary's statistics (not its wall-clock times).
fn statistics(s: &RunSummary) -> String {
    let mut v = serde_json::to_value(s).unwrap();
    for k in [
        "wall_seconds",
        "realtime_factor",
        "chain_wall_seconds",
        "map_from_cache",
    ] {
        v.as_object_mut().unwrap().remove(k);
    }
    v.to_string()
}

/// Runs `sc` stopped at each of `stops` [s]: at each, the world's state goes to bytes, the world
/// is dropped and a new one is restored from the bytes (a new process would do the same).
fn run_resumed(sc: &Scene, opts: &RunOptions, stops: &[f64]) -> (Collector, RunSummary, usize) {
    let mut c = Collector::default();
    let mut live = 0;
    let mut world = World::new(sc, opts).unwrap();
    for &t in stops {
        world.run_until(t, &mut c, None).unwrap();
        let bytes = world.snapshot().unwrap().to_bytes().unwrap();
        drop(world);
        let snapshot = Snapshot::from_bytes(&bytes).unwrap();
        live += snapshot.live_chains();
        world = World::restore(sc, opts, snapshot).unwrap();
    }
    world.run_until(f64::INFINITY, &mut c, None).unwrap();
    let s = world.finish(&mut c as &mut dyn Observer, false).unwrap();
    (c, s, live)
}

/// Checks resumed against whole runs; the deaths of the whole run and the live chains replayed.
fn check(sc: &Scene, stops: &[f64], threads: &[usize]) -> (usize, usize) {
    let (mut deaths, mut live) = (0, 0);
    for &threads in threads {
        let opts = RunOptions {
            threads,
            ..RunOptions::default()
        };
        let whole = run_collected(sc, &opts).unwrap();
        let (c, s, replayed) = run_resumed(sc, &opts, stops);
        live += replayed;
        assert!(whole.impacts.len() > 3, "impacts happen");
        assert_eq!(
            c.tracks.len(),
            whole.tracks.len(),
            "{threads} threads: track rows"
        );
        // Bit for bit: the rows' f64 as bits.
        let bits = |r: &leidenfrost_world::sim::TrackRow| {
            [r.t, r.x, r.y, r.z, r.vx, r.vy, r.vz].map(f64::to_bits)
        };
        for (a, b) in c.tracks.iter().zip(&whole.tracks) {
            assert_eq!(
                (a.id, bits(a)),
                (b.id, bits(b)),
                "{threads} threads: {a:?} vs {b:?}"
            );
        }
        assert_eq!(c.impacts, whole.impacts, "{threads} threads: impacts");
        assert_eq!(c.deaths, whole.deaths, "{threads} threads: deaths");
        assert_eq!(
            statistics(&s),
            statistics(&whole.summary),
            "{threads} threads"
        );
        deaths = whole.deaths.len();
    }
    (deaths, live)
}

/// Three of Fig. 1a's spheres, every impact a live chain, stopped eight times, some of them in
/// the middle of a live chain's impact (replayed on restore).
#[test]
fn chain_detail_resumes_bit_for_bit() {
    let sc = scene(
        r#"
        duration = 1.2
        fidelity = "chain"
        [plate]
        radius = 0.15
        rim_height = 0.1
        [[spheres]]
        position = [0.0, 0.0, 0.03]
        [[spheres]]
        position = [0.07, 0.05, 0.02]
        [[spheres]]
        position = [-0.06, 0.07, 0.025]
        [output]
        trace_spheres = [0]
        "#,
    );
    let stops: Vec<f64> = (1..=8).map(|k| 0.1237 * k as f64).collect();
    let (_, live) = check(&sc, &stops, &[1, 2]);
    assert!(live > 0, "some stops fall inside a live chain's impact");
}

/// A crowd at map detail (collisions, warm-started contacts, the rim), stopped twice.
#[test]
fn a_crowd_at_map_detail_resumes_bit_for_bit() {
    let sc = scene(
        r#"
        duration = 1.5
        fidelity = "map"
        [plate]
        radius = 0.1
        rim_height = 0.1
        [spawn]
        count = 60
        region = [-0.09, 0.09, -0.09, 0.09]
        drop_height = [0.01, 0.04]
        speed = 0.3
        "#,
    );
    check(&sc, &[0.3, 0.9], &[1, 2]);
}

/// Ageing spheres (mass boiled off, fractures, deaths) on a 2-D dish, stopped three times.
#[test]
fn ageing_on_a_two_dimensional_dish_resumes_bit_for_bit() {
    let sc = scene(
        r#"
        duration = 3.0
        dimensions = 2
        fidelity = "restitution"
        [plate]
        shape = "dish"
        radius = 0.1
        radius_of_curvature = 0.5
        [model]
        restitution = 1.05
        [spawn]
        count = 12
        region = [-0.08, 0.08, 0.0, 0.0]
        drop_height = [0.01, 0.03]
        [ageing]
        mass_loss = 1e-5
        min_mass_fraction = 0.9
        fracture_mean_impacts = 40
        "#,
    );
    let (deaths, _) = check(&sc, &[0.5, 1.25, 2.0], &[1, 2]);
    assert!(deaths >= 2, "spheres boil away or break: {deaths}");
}
