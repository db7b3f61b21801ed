//! The world's cost against a bare rapier world, for one crowd size per process (so the peak
//! memory it prints is this configuration's).
//!
//! `cargo run --release --example world_scaling -- N [--fidelity map|chain] [--duration S]
//! [--rrd] [--threads T]`
//!
//! The crowd is `crowd.toml`'s density (500 spheres on a square of half-side 0.6 m) at N spheres:
//! half-side 0.6 sqrt(N / 500) m, a 10 cm rim (above the bounces: the count stays), bottoms 1-4 cm
//! up. It prints one Markdown row: wall time (and process CPU time) per simulated second of the
//! bare rapier world (the same spheres, plate, rim and step, rapier resolving every contact), of
//! the world at the fidelity asked for (with the rerun recording if `--rrd`, written to the
//! system's temporary folder), their ratio, and the process's peak resident memory. The world
//! steps on `--threads` workers (default 1; 0: all cores), and so does the bare world's rapier
//! with the `rapier-parallel` feature.

use leidenfrost::output::recording::Recorder;
use leidenfrost::world::baseline::BareWorld;
use leidenfrost::world::scene::{Fidelity, parse_scene};
use leidenfrost::world::sim::{RunOptions, run};

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            })
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// CPU time of the whole process so far [s] (utime + stime of /proc/self/stat, at the kernel's
/// 100 Hz clock): on a shared machine it moves less with the neighbours' load than wall time.
fn process_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the command's closing parenthesis; utime and stime are 14 and 15.
            let rest = &s[s.rfind(')')? + 2..];
            let f: Vec<&str> = rest.split_whitespace().collect();
            Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

fn main() -> leidenfrost::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(500);
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args[i + 1].clone())
    };
    let fidelity: Fidelity =
        flag("--fidelity").map_or(Fidelity::Map, |f| f.parse().expect("fidelity"));
    let duration: f64 = flag("--duration").map_or(2.0, |d| d.parse().expect("seconds"));
    let record = args.iter().any(|a| a == "--rrd");
    let threads: usize = flag("--threads").map_or(1, |t| t.parse().expect("threads"));
    let half = 0.6 * (n as f64 / 500.0).sqrt();
    let text = format!(
        "duration = {duration}\nseed = 1\n[plate]\nradius = {half}\nrim_height = 0.1\n\
         [spawn]\ncount = {n}\nregion = [{lo}, {hi}, {lo}, {hi}]\ndrop_height = [0.01, 0.04]\n",
        lo = -half + 0.05,
        hi = half - 0.05
    );
    let mut scene = parse_scene(&text, "scaling")?;
    scene.fidelity = fidelity;

    let mut bare = BareWorld::new(&scene)?;
    bare.set_threads(threads)?;
    let cpu0 = process_cpu_seconds();
    let bare_wall = bare.run_for(duration);
    let bare_cpu = process_cpu_seconds() - cpu0;

    let opts = RunOptions {
        cache_dir: Some(std::env::temp_dir().join("leidenfrost-example-cache")),
        threads,
        ..Default::default()
    };
    // The map is built (or read) before the timing starts.
    if fidelity != Fidelity::Chain {
        let mut short = scene.clone();
        short.duration = scene.world_step;
        run(&short, &opts, &mut ())?;
    }
    let cpu1 = process_cpu_seconds();
    let summary = if record {
        let path = std::env::temp_dir().join(format!("leidenfrost-scaling-{n}.rrd"));
        let radii = vec![scene.sphere.radius(); n];
        let mut rec = Recorder::create(&path, &scene.plate, &radii, 0.42)?;
        let s = run(&scene, &opts, &mut rec)?;
        rec.finish()?;
        s
    } else {
        run(&scene, &opts, &mut ())?
    };
    let world_cpu = (process_cpu_seconds() - cpu1) / summary.duration;
    let world = summary.wall_seconds / summary.duration;
    let base = bare_wall / duration;
    let base_cpu = bare_cpu / duration;
    println!(
        "| {n} | {} | {} | {base:.4} | {world:.4} | {:.2} | {base_cpu:.3} | {world_cpu:.3} | {:.2} | \
         {:.2} | {:.0} |",
        fidelity.name(),
        if record { "yes" } else { "no" },
        world / base,
        world_cpu / base_cpu,
        1.0 / world,
        peak_rss_mb()
    );
    Ok(())
}
