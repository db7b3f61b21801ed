//! Calibrating the lateral kicks on a video: the kick model's parameters (`kicks.fraction`,
//! `kicks.retention`) that make a scene's simulated tracks move as the filmed ones do.
//!
//! The kick model is the one part of the world that is not the paper's. Its two parameters act
//! on different statistics: at each release the tangential velocity keeps the share `retention`
//! and gains a normal kick of `fraction` times the release speed, so the steady speed scales as
//! fraction / sqrt(1 - retention^2) while the velocity's memory between bounces, hence the
//! persistence and the crossover of the MSD, is set by the retention. The fit therefore matches
//! the speed distribution (Kolmogorov-Smirnov distance), the MSD (root-mean-square difference
//! of ln MSD over the common lags) and the normalised VACF (its root-mean-square difference,
//! which sees the persistence more sharply than the MSD does) together:
//! objective = KS + ln-MSD RMS + VACF RMS.
//!
//! Each evaluation runs the scene with one seed (common random numbers, so the objective is
//! smooth in the parameters), samples the tracks at the video's frame rate, and compares their
//! statistics with the video's. A grid over the parameter ranges finds the basin and a
//! Nelder-Mead search refines it, with the main seed and again with each further seed; the
//! answer is the mean of these fits and its uncertainty their standard deviation.

use crate::scene::{Kicks, Scene};
use crate::sim::{RunOptions, TrackSampler, run};
use leidenfrost_model::error::{Error, Result, check_count, check_range};
use leidenfrost_tracks::{StatsDistance, StatsOptions, TrackStats};
use serde::Serialize;

/// How to search.
#[derive(Debug, Clone, PartialEq)]
pub struct KickSearch {
    /// Range of `kicks.fraction` searched [-].
    pub fraction_range: [f64; 2],
    /// Range of `kicks.retention` searched [-].
    pub retention_range: [f64; 2],
    /// Grid points per parameter [-].
    pub grid: usize,
    /// Nelder-Mead iterations after the grid [-].
    pub iterations: usize,
    /// Simulated time of each evaluation [s].
    pub duration: f64,
    /// Seed of the main fit; `repeats` more fits use the seeds after it.
    pub seed: u64,
    /// Fits with further seeds, for the mean and its spread [-].
    pub repeats: usize,
    /// Frames per second the simulated tracks are sampled at (the video's).
    pub fps: f64,
}

impl Default for KickSearch {
    fn default() -> Self {
        KickSearch {
            fraction_range: [0.02, 1.0],
            retention_range: [0.0, 0.97],
            grid: 7,
            iterations: 40,
            duration: 60.0,
            seed: 1,
            repeats: 3,
            fps: 125.0,
        }
    }
}

impl KickSearch {
    /// Evaluations (runs of the scene) the search makes, about: the grid's, each fit's three
    /// starting vertices and one and a half per Nelder-Mead iteration (one to four each; the
    /// search stops early once the simplex has shrunk), and the answer's.
    pub fn evaluations(&self) -> usize {
        let per_fit = 3 + (3 * self.iterations).div_ceil(2);
        self.grid * self.grid + (self.repeats + 1) * per_fit + 1
    }
}

/// One evaluation of the objective.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Evaluation {
    /// `kicks.fraction` [-].
    pub fraction: f64,
    /// `kicks.retention` [-].
    pub retention: f64,
    /// KS distance of the speeds plus RMS difference of ln MSD [-].
    pub objective: f64,
}

/// The result of [`calibrate_kicks`].
#[derive(Debug, Clone, Serialize)]
pub struct KickFit {
    /// `kicks.fraction`: the mean of the fits with each seed [-].
    pub fraction: f64,
    /// `kicks.retention`: the mean of the fits [-].
    pub retention: f64,
    /// Standard deviation of the fraction over the fits [-].
    pub fraction_std: f64,
    /// Standard deviation of the retention over the fits [-].
    pub retention_std: f64,
    /// Each seed's best values, (fraction, retention), the main seed first.
    pub fits: Vec<[f64; 2]>,
    /// Objective at the answer, with the main seed [-].
    pub objective: f64,
    /// Every statistic's distance from the video at the answer, with the main seed.
    pub distance: StatsDistance,
    /// Evaluations made (each a run of the scene) [-].
    pub evaluations: usize,
    /// The grid's evaluations.
    pub grid: Vec<Evaluation>,
}

impl KickSearch {
    /// Checks the search's ranges and counts, each named by its key (`fraction_range`,
    /// `retention_range`, `grid`, `iterations`, `repeats`, `duration`); the frame rate, taken
    /// from the video, is checked by [`calibrate_kicks`].
    pub fn validate(&self) -> Result<()> {
        let [f0, f1] = self.fraction_range;
        let [r0, r1] = self.retention_range;
        check_range("fraction_range", f0, 0.0, 10.0)?;
        check_range("fraction_range", f1, f0, 10.0)?;
        check_range("retention_range", r0, 0.0, 1.0)?;
        check_range("retention_range", r1, r0, 1.0)?;
        check_count("grid", self.grid as u64, 2, 100)?;
        check_count("iterations", self.iterations as u64, 0, 10_000)?;
        check_count("repeats", self.repeats as u64, 0, 100)?;
        check_range("duration", self.duration, 0.1, 1e5)?;
        Ok(())
    }
}

/// The statistics of `scene` run for `duration` [s] with `kicks` and `seed`, sampled at `fps`.
pub fn simulated_stats(
    scene: &Scene,
    opts: &RunOptions,
    stats: &StatsOptions,
    kicks: Kicks,
    seed: u64,
    duration: f64,
    fps: f64,
) -> Result<TrackStats> {
    let mut sc = scene.clone();
    sc.kicks = kicks;
    sc.seed = seed;
    sc.duration = duration;
    let mut sampler = TrackSampler::new(fps);
    let opts = RunOptions {
        duration: None,
        ..opts.clone()
    };
    run(&sc, &opts, &mut sampler)?;
    Ok(sampler.into_tracks().stats(stats, "the simulated tracks")?)
}

/// Fits the kicks of `scene` to the `video` statistics (see the module's documentation).
pub fn calibrate_kicks(
    scene: &Scene,
    video: &TrackStats,
    search: &KickSearch,
    opts: &RunOptions,
    stats: &StatsOptions,
) -> Result<KickFit> {
    let [f0, f1] = search.fraction_range;
    let [r0, r1] = search.retention_range;
    search.validate()?;
    check_range("fps", search.fps, 1e-3, 1e5)?;
    if !scene.plate.hot {
        return Err(Error::invalid(
            "scene plate.hot",
            false,
            "a hot plate: only a hot plate kicks",
        ));
    }
    let mut evaluations = 0usize;
    let mut objective = |f: f64, r: f64, seed: u64| -> Result<(f64, StatsDistance)> {
        let f = f.clamp(f0, f1);
        let r = r.clamp(r0, r1);
        let kicks = Kicks {
            fraction: f,
            retention: r,
        };
        let s = simulated_stats(scene, opts, stats, kicks, seed, search.duration, search.fps)?;
        evaluations += 1;
        let d = video.distance(&s);
        let j = d.speed_ks + d.msd_log_rms + d.vacf_rms;
        Ok((if j.is_finite() { j } else { f64::MAX }, d))
    };
    let n = search.grid;
    let at = |lo: f64, hi: f64, k: usize| lo + (hi - lo) * k as f64 / (n - 1) as f64;
    let mut grid = Vec::with_capacity(n * n);
    for i in 0..n {
        for k in 0..n {
            let (f, r) = (at(f0, f1, i), at(r0, r1, k));
            let (j, _) = objective(f, r, search.seed)?;
            grid.push(Evaluation {
                fraction: f,
                retention: r,
                objective: j,
            });
        }
    }
    let best = *grid
        .iter()
        .min_by(|a, b| a.objective.total_cmp(&b.objective))
        .expect("a grid of at least 4 points");
    let step = [(f1 - f0) / (n - 1) as f64, (r1 - r0) / (n - 1) as f64];
    let refine = |seed: u64,
                  objective: &mut dyn FnMut(f64, f64, u64) -> Result<(f64, StatsDistance)>|
     -> Result<[f64; 3]> {
        nelder_mead(
            [best.fraction, best.retention],
            [0.5 * step[0], 0.5 * step[1]],
            search.iterations,
            |p| Ok(objective(p[0], p[1], seed)?.0),
        )
    };
    let mut fits = Vec::new();
    for k in 0..=search.repeats {
        let [f, r, _] = refine(search.seed + k as u64, &mut objective)?;
        fits.push([f.clamp(f0, f1), r.clamp(r0, r1)]);
    }
    let mean = |i: usize| fits.iter().map(|p| p[i]).sum::<f64>() / fits.len() as f64;
    let std = |i: usize| {
        if fits.len() < 2 {
            return f64::NAN;
        }
        let m = mean(i);
        (fits.iter().map(|p| (p[i] - m).powi(2)).sum::<f64>() / (fits.len() - 1) as f64).sqrt()
    };
    let (fraction, retention) = (mean(0), mean(1));
    let (objective_value, distance) = objective(fraction, retention, search.seed)?;
    Ok(KickFit {
        fraction,
        retention,
        fraction_std: std(0),
        retention_std: std(1),
        fits,
        objective: objective_value,
        distance,
        evaluations,
        grid,
    })
}

/// Nelder-Mead minimisation in two dimensions from `start` with initial steps `step`, for at
/// most `iterations` iterations; returns (x, y, f) of the best vertex.
fn nelder_mead(
    start: [f64; 2],
    step: [f64; 2],
    iterations: usize,
    mut f: impl FnMut([f64; 2]) -> Result<f64>,
) -> Result<[f64; 3]> {
    let mut simplex: Vec<([f64; 2], f64)> = Vec::with_capacity(3);
    for p in [
        start,
        [start[0] + step[0], start[1]],
        [start[0], start[1] + step[1]],
    ] {
        let v = f(p)?;
        simplex.push((p, v));
    }
    let lerp =
        |a: [f64; 2], b: [f64; 2], t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    for _ in 0..iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (best, worst) = (simplex[0], simplex[2]);
        let centre = lerp(simplex[0].0, simplex[1].0, 0.5);
        let reflect = lerp(worst.0, centre, 2.0);
        let fr = f(reflect)?;
        if fr < best.1 {
            let expand = lerp(worst.0, centre, 3.0);
            let fe = f(expand)?;
            simplex[2] = if fe < fr { (expand, fe) } else { (reflect, fr) };
        } else if fr < simplex[1].1 {
            simplex[2] = (reflect, fr);
        } else {
            let contract = lerp(worst.0, centre, 0.5);
            let fc = f(contract)?;
            if fc < worst.1 {
                simplex[2] = (contract, fc);
            } else {
                for vertex in simplex.iter_mut().skip(1) {
                    let p = lerp(best.0, vertex.0, 0.5);
                    *vertex = (p, f(p)?);
                }
            }
        }
        let size = (simplex[1].0[0] - simplex[0].0[0])
            .abs()
            .max((simplex[2].0[0] - simplex[0].0[0]).abs())
            / step[0].abs().max(1e-300)
            + (simplex[1].0[1] - simplex[0].0[1])
                .abs()
                .max((simplex[2].0[1] - simplex[0].0[1]).abs())
                / step[1].abs().max(1e-300);
        if size < 1e-3 {
            break;
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    Ok([simplex[0].0[0], simplex[0].0[1], simplex[0].1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_the_minimum_of_a_quadratic() {
        let [x, y, v] = nelder_mead([0.0, 0.0], [0.5, 0.5], 200, |p| {
            Ok((p[0] - 0.3).powi(2) + 3.0 * (p[1] + 0.7).powi(2) + 1.0)
        })
        .unwrap();
        assert!((x - 0.3).abs() < 1e-3 && (y + 0.7).abs() < 1e-3 && (v - 1.0).abs() < 1e-6);
    }
}
