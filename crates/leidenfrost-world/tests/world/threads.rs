//! Thread independence: the bundled scenes' tracks, impacts and deaths are the same bytes on 1,
//! 2 and 4 worker threads (1 runs every per-sphere stage in turn on the calling thread, more
//! share the spheres and rapier's step between the workers).

use leidenfrost_world::scene::{Fidelity, Scene, load_scene};
use leidenfrost_world::sim::{RunOptions, RunOutput, run_collected};
use std::path::{Path, PathBuf};

fn bundled(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    load_scene(&path).expect("bundled scene loads")
}

/// The response maps' cache shared by the runs of one test (built once, read by the others).
fn cache(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("leidenfrost-threads-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run(scene: &Scene, threads: usize, cache: &Path) -> RunOutput {
    run_collected(
        scene,
        &RunOptions {
            threads,
            cache_dir: Some(cache.to_path_buf()),
            ..Default::default()
        },
    )
    .expect("run succeeds")
}

/// Every output a run's tables are written from, as text that tells apart any two f64 (Debug
/// prints the shortest representation that reads back to the same bits, and -0 apart from 0).
fn outputs(out: &RunOutput) -> [String; 3] {
    [
        format!("{:?}", out.tracks),
        format!("{:?}", out.impacts),
        format!("{:?}", out.deaths),
    ]
}

/// Runs `scene` on 1, 2 and 4 threads; the outputs must be identical. Returns the 1-thread run.
fn identical_on_1_2_4_threads(name: &str, scene: &Scene) -> RunOutput {
    let dir = cache(name);
    let one = run(scene, 1, &dir);
    let reference = outputs(&one);
    for threads in [2, 4] {
        let other = run(scene, threads, &dir);
        let got = outputs(&other);
        for (table, (a, b)) in ["tracks", "impacts", "deaths"]
            .iter()
            .zip(reference.iter().zip(&got))
        {
            assert!(
                a == b,
                "{name}: the {table} on {threads} threads differ from those on 1"
            );
        }
        assert_eq!(one.summary.steps, other.summary.steps);
        assert_eq!(
            one.summary.mean_bounce_height.to_bits(),
            other.summary.mean_bounce_height.to_bits()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    one
}

#[test]
fn fig1a_at_chain_detail_is_identical_on_1_2_and_4_threads() {
    let mut scene = bundled("fig1a.toml");
    scene.duration = 2.0;
    let one = identical_on_1_2_4_threads("fig1a", &scene);
    assert!(one.impacts.len() > 20, "{} impacts", one.impacts.len());
    assert!(one.summary.chain_wall_seconds > 0.0, "live chains ran");
}

#[test]
fn the_crowd_at_map_detail_is_identical_on_1_2_and_4_threads() {
    // 500 spheres: the per-sphere stages may go to the pool (each stage tries it first, then
    // whenever it probes: see `sim::pool`), and rapier's step has collisions.
    let mut scene = bundled("crowd.toml");
    scene.duration = 1.0;
    let one = identical_on_1_2_4_threads("crowd", &scene);
    assert_eq!(one.summary.spheres, 500);
    assert!(one.impacts.len() > 1000, "{} impacts", one.impacts.len());
}

#[test]
fn lifetime_s_ageing_spheres_are_identical_on_1_2_and_4_threads() {
    // The bundled scene: 30 spheres, mass boiled off, fractures.
    let mut scene = bundled("lifetime.toml");
    scene.duration = 30.0;
    let one = identical_on_1_2_4_threads("lifetime", &scene);
    assert!(!one.deaths.is_empty(), "some spheres fractured");
    // Its crowd of 300 with a 300-fold mass loss and a 20-fold hazard, so that spheres shrink,
    // boil away and fracture in a few seconds inside the pool's per-sphere stages.
    scene.spawn.as_mut().expect("lifetime.toml spawns").count = 300;
    scene.duration = 5.0;
    let ageing = scene.ageing.as_mut().expect("lifetime.toml ages");
    ageing.mass_loss *= 300.0;
    ageing.fracture_mean_impacts = Some(50.0);
    let crowd = identical_on_1_2_4_threads("lifetime-crowd", &scene);
    let boiled = crowd.summary.boiled_away;
    assert!(
        boiled > 0 && crowd.summary.fractured > 0,
        "{boiled} boiled away, {} fractured",
        crowd.summary.fractured
    );
}

#[test]
fn a_crowd_at_chain_detail_is_identical_on_1_2_and_4_threads() {
    // Many live chains at once: on more than one thread they advance on the workers, each a
    // task of its own; on one, every chain advances in turn on the calling thread.
    let mut scene = bundled("crowd.toml");
    scene.fidelity = Fidelity::Chain;
    scene.spawn.as_mut().expect("crowd.toml spawns").count = 40;
    scene.duration = 0.4;
    let one = identical_on_1_2_4_threads("crowd-chain", &scene);
    // Most contacts that overlapped in time (each chain is live at least while in contact).
    let mut ends: Vec<(f64, i32)> = one
        .impacts
        .iter()
        .flat_map(|r| [(r.t, 1), (r.t + r.contact_time, -1)])
        .collect();
    ends.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let most = ends
        .iter()
        .scan(0, |live, &(_, d)| {
            *live += d;
            Some(*live)
        })
        .max()
        .unwrap_or(0);
    assert!(most >= 3, "at most {most} contacts at once");
    assert!(one.summary.chain_wall_seconds > 0.0, "live chains ran");
}
