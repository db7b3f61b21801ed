//! Times every statistic of `tracks` on a large synthetic dataset held in memory: N spheres of
//! diameter 1.49 cm random-walking (Gaussian steps of `STEP` m per frame, reflected at the walls)
//! on a square plate of half-side `HALF` m for T frames at 120 fps, with the defaults of
//! `StatsOptions` (200 structure frames). Reading a CSV of that size is not included.
//!
//! `cargo run --release -p leidenfrost-tracks --example large_dataset -- N T [HALF [STEP]]`
//! prints one JSON object: the sizes, the wall time of `Tracks::stats` and the statistics' frames.

use leidenfrost_tracks::{Arena, StatsOptions, Track, Tracks};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, Uniform};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: large_dataset N T [HALF [STEP]]");
        std::process::exit(2);
    }
    let n: usize = args[1].parse().expect("N spheres");
    let t: usize = args[2].parse().expect("T frames");
    let half: f64 = args.get(3).map_or(1.0, |s| s.parse().expect("HALF [m]"));
    let step: f64 = args.get(4).map_or(2e-3, |s| s.parse().expect("STEP [m]"));
    let diameter = 1.49e-2;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let start = Uniform::new(-half, half).unwrap();
    let kick = Normal::new(0.0, step).unwrap();
    let reflect = |v: f64| {
        if v > half {
            2.0 * half - v
        } else if v < -half {
            -2.0 * half - v
        } else {
            v
        }
    };
    let made = Instant::now();
    let tracks: Vec<Track> = (0..n)
        .map(|id| {
            let (mut x, mut y) = (start.sample(&mut rng), start.sample(&mut rng));
            let mut track = Track {
                id: id as i64,
                frames: Vec::with_capacity(t),
                x: Vec::with_capacity(t),
                y: Vec::with_capacity(t),
            };
            for f in 0..t {
                track.frames.push(f as i64);
                track.x.push(x);
                track.y.push(y);
                x = reflect(x + kick.sample(&mut rng));
                y = reflect(y + kick.sample(&mut rng));
            }
            track
        })
        .collect();
    let data = Tracks {
        frame_interval: 1.0 / 120.0,
        tracks,
    };
    let made = made.elapsed().as_secs_f64();
    let opts = StatsOptions::new(diameter, Arena::Square { half, wall: true });
    let timed = Instant::now();
    let stats = data.stats(&opts, "synthetic").expect("statistics");
    let wall = timed.elapsed().as_secs_f64();
    println!(
        "{{\"spheres\": {n}, \"frames\": {t}, \"rows\": {}, \"generate_seconds\": {made:.1}, \
         \"stats_seconds\": {wall:.1}, \"threads\": {}, \"structure_frames\": {}, \
         \"msd_diffusion\": {:?}}}",
        n * t,
        rayon::current_num_threads(),
        stats.structure.frames,
        stats.msd.diffusion_coefficient
    );
}
