//! Times g(r), S(k) and ψ₆ frame by frame on a tracks CSV (this project's format: t, id, x, y in
//! seconds and metres) in the square [-half, half]², and writes the pooled values for
//! `contrib/freud-compare.py` to set beside freud's.
//!
//! `cargo run --release -p leidenfrost-tracks --example freud_timing -- TRACKS.csv HALF DIAMETER
//! OUT_DIR [FRAMES [K_MAX]]`: per-frame medians (one thread) and the rayon throughput (all frames in
//! parallel) as JSON on stdout; `OUT_DIR/{gr,sk,psi6}.csv`.

use leidenfrost_tracks::pairs::{Region, pair_correlation};
use leidenfrost_tracks::read::{Units, read_tracks};
use leidenfrost_tracks::structure::{psi6, structure_factor_frame};
use rayon::prelude::*;
use std::io::Write;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 5 {
        eprintln!("usage: freud_timing TRACKS.csv HALF DIAMETER OUT_DIR [FRAMES [K_MAX]]");
        std::process::exit(2);
    }
    let half: f64 = args[2].parse().expect("HALF [m]");
    let d: f64 = args[3].parse().expect("DIAMETER [m]");
    let out = std::path::Path::new(&args[4]);
    let (data, _) = read_tracks(
        std::path::Path::new(&args[1]),
        &Units {
            metres_per_pixel: None,
            fps: None,
            origin_px: (0.0, 0.0),
        },
    )
    .expect("tracks");
    let mut frames = data.by_frame();
    if let Some(n) = args.get(5) {
        frames.truncate(n.parse().expect("FRAMES"));
    }
    let region = Region::Rect {
        x0: -half,
        x1: half,
        y0: -half,
        y1: half,
        wall: false,
    };
    let (cutoff, bin) = (5.0 * d, 0.1 * d);
    let k_max: f64 = args.get(6).map_or(4.0 * std::f64::consts::TAU / d, |k| {
        k.parse().expect("K_MAX [1/m]")
    });
    let k_bins = 80;
    let (mut t_gr, mut t_sk, mut t_psi) = (Vec::new(), Vec::new(), Vec::new());
    let mut sk = vec![(0.0, 0u64); k_bins];
    let mut psi_rows = Vec::new();
    let mut g_frames = Vec::new();
    for f in &frames {
        let t = Instant::now();
        let g = pair_correlation(std::slice::from_ref(f), &region, cutoff, bin);
        t_gr.push(t.elapsed().as_secs_f64());
        g_frames.push(g);
        let t = Instant::now();
        let s = structure_factor_frame(&f.points, &region, k_max, k_bins);
        t_sk.push(t.elapsed().as_secs_f64());
        for (a, b) in sk.iter_mut().zip(s) {
            a.0 += b.0;
            a.1 += b.1;
        }
        let t = Instant::now();
        let p = psi6(&f.points);
        t_psi.push(t.elapsed().as_secs_f64());
        psi_rows.push((f.frame, p));
    }
    // All frames in parallel (rayon), as `tracks` runs them.
    let t = Instant::now();
    frames.par_iter().for_each(|f| {
        let _ = pair_correlation(std::slice::from_ref(f), &region, cutoff, bin);
        let _ = structure_factor_frame(&f.points, &region, k_max, k_bins);
        let _ = psi6(&f.points);
    });
    let parallel = t.elapsed().as_secs_f64() / frames.len() as f64;
    std::fs::create_dir_all(out).expect("OUT_DIR");
    let mut w = std::fs::File::create(out.join("gr.csv")).unwrap();
    writeln!(w, "r,g").unwrap();
    let pooled = pair_correlation(&frames, &region, cutoff, bin);
    for (r, g) in pooled.r.iter().zip(&pooled.g) {
        writeln!(w, "{r},{g}").unwrap();
    }
    let mut w = std::fs::File::create(out.join("sk.csv")).unwrap();
    writeln!(w, "k,s,wavevectors").unwrap();
    let width = k_max / k_bins as f64;
    for (b, (s, n)) in sk.iter().enumerate() {
        let v = if *n > 0 { s / *n as f64 } else { f64::NAN };
        writeln!(w, "{},{v},{n}", (b as f64 + 0.5) * width).unwrap();
    }
    let mut w = std::io::BufWriter::new(std::fs::File::create(out.join("psi6.csv")).unwrap());
    writeln!(w, "frame,i,re,im").unwrap();
    for (f, p) in &psi_rows {
        for (i, q) in p.iter().enumerate() {
            writeln!(w, "{f},{i},{},{}", q.0, q.1).unwrap();
        }
    }
    let spheres = frames.iter().map(|f| f.points.len()).max().unwrap_or(0);
    println!(
        "{{\"frames\": {}, \"spheres\": {spheres}, \"seconds_per_frame\": {{\"rdf\": {}, \"sk\": {}, \"psi6\": {}}}, \"parallel_seconds_per_frame_all_three\": {parallel}, \"threads\": {}}}",
        frames.len(),
        median(t_gr),
        median(t_sk),
        median(t_psi),
        rayon::current_num_threads()
    );
}
