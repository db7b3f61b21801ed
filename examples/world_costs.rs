//! The world's cost and the fidelity levels' differences, measured by the tool's own timing.
//!
//! `cargo run --release --example world_costs` prints, as Markdown tables:
//! - wall time per simulated second against sphere count (10, 100, 1000) for `map` and `chain`;
//! - `fig1a.toml` (20 s) at each fidelity: mean bounce height and horizontal speed against
//!   `chain`, and the real-time factor;
//! - `crowd.toml` at `map`: the real-time factor.

use leidenfrost::world::scene::{Fidelity, load_scene, parse_scene};
use leidenfrost::world::sim::{RunOptions, RunSummary, run};

/// Runs `scene` at `fidelity` with the response maps cached in the system's temporary folder.
fn measure(
    scene: &leidenfrost::world::scene::Scene,
    fidelity: Option<Fidelity>,
) -> leidenfrost::Result<RunSummary> {
    let opts = RunOptions {
        fidelity,
        cache_dir: Some(std::env::temp_dir().join("leidenfrost-example-cache")),
        ..Default::default()
    };
    run(scene, &opts, &mut ())
}

fn main() -> leidenfrost::Result<()> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
    let args: Vec<String> = std::env::args().collect();
    let sim_seconds: f64 = args.get(1).map_or(1.0, |s| s.parse().expect("seconds"));

    println!(
        "| spheres | fidelity | simulated [s] | wall [s] | wall per simulated second [s] | impacts |"
    );
    println!("|---|---|---|---|---|---|");
    for n in [10usize, 100, 1000] {
        // A square plate with ~5 cm of room per sphere, walled in.
        let half = 0.025 * (n as f64).sqrt() + 0.03;
        let text = format!(
            "duration = {sim_seconds}\nseed = 1\n[plate]\nradius = {half}\nrim_height = 0.1\n\
             [spawn]\ncount = {n}\nregion = [{lo}, {hi}, {lo}, {hi}]\ndrop_height = [0.01, 0.04]\n",
            lo = -half + 0.01,
            hi = half - 0.01
        );
        let scene = parse_scene(&text, "scaling")?;
        for fidelity in [Fidelity::Map, Fidelity::Chain] {
            let s = measure(&scene, Some(fidelity))?;
            println!(
                "| {n} | {} | {:.1} | {:.2} | {:.3} | {} |",
                fidelity.name(),
                s.duration,
                s.wall_seconds,
                s.wall_seconds / s.duration,
                s.impacts
            );
        }
    }

    // Levels of detail on fig1a.toml: one 20 s run is a handful of chaotic trajectories, so the
    // statistics are averaged over four seeds (the kicks' random streams).
    let mut fig1a = load_scene(std::path::Path::new(&format!("{dir}/fig1a.toml")))?;
    let seeds = [1u64, 2, 3, 4];
    println!();
    println!(
        "fig1a.toml, {} s, mean over seeds {seeds:?} (spread: half the range over the seeds):",
        fig1a.duration
    );
    println!();
    println!(
        "| fidelity | mean bounce height [m] | vs chain | mean horizontal speed [m/s] | vs chain | impacts per run | real-time factor |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut reference = None;
    for fidelity in [
        Fidelity::Chain,
        Fidelity::Map,
        Fidelity::Restitution,
        Fidelity::Auto,
    ] {
        let mut runs = Vec::new();
        for &seed in &seeds {
            fig1a.seed = seed;
            runs.push(measure(&fig1a, Some(fidelity))?);
        }
        let stat = |f: &dyn Fn(&RunSummary) -> f64| {
            let v: Vec<f64> = runs.iter().map(f).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(*x), b.max(*x))
                });
            (mean, 0.5 * (hi - lo))
        };
        let (h, dh) = stat(&|s| s.mean_bounce_height);
        let (v, dv) = stat(&|s| s.mean_horizontal_speed);
        let (n, _) = stat(&|s| s.impacts as f64);
        let (rt, _) = stat(&|s| s.realtime_factor);
        let (h0, v0) = *reference.get_or_insert((h, v));
        println!(
            "| {} | {h:.4} +- {dh:.4} | {:+.1} % | {v:.3} +- {dv:.3} | {:+.1} % | {n:.0} | {rt:.1} |",
            fidelity.name(),
            100.0 * (h / h0 - 1.0),
            100.0 * (v / v0 - 1.0),
        );
    }

    let crowd = load_scene(std::path::Path::new(&format!("{dir}/crowd.toml")))?;
    let s = measure(&crowd, None)?;
    println!();
    println!(
        "crowd.toml: {} spheres at {} for {:.1} s: {:.2} s wall, real-time factor {:.2}, {} impacts, mean bounce height {:.4} m, mean horizontal speed {:.3} m/s",
        s.spheres,
        s.fidelity.name(),
        s.duration,
        s.wall_seconds,
        s.realtime_factor,
        s.impacts,
        s.mean_bounce_height,
        s.mean_horizontal_speed
    );
    Ok(())
}
