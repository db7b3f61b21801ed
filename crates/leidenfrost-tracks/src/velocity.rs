//! Velocities as a video gives them, by finite differences between consecutive frames
//! (v = (r(f+1) - r(f)) / dt, only where both frames are present), their autocorrelation and the
//! speed distribution.
//!
//! VACF C(m) = <v(f) . v(f+m)>, averaged over every pair of velocities m frames apart in every
//! particle. For a persistent random walk with persistence time tau the finite-difference C(m)
//! is exactly exponential, e^{-m dt / tau}, from m = 1 on (C(0) is not on the exponential: the
//! difference averages the velocity over a frame), so tau is fitted from m >= 1. The Green-Kubo
//! coefficient of the same sampled velocities is D = (dt / 2) (C(0) / 2 + sum_{m >= 1} C(m)) in
//! two dimensions (the long-lag slope of the MSD over 4), the sum stopped where C first falls
//! to zero or below.

use crate::Tracks;
use crate::msd::{Correlator, reported_lags, slope};
use serde::Serialize;

/// The velocity autocorrelation.
#[derive(Debug, Clone, Serialize)]
pub struct Vacf {
    /// Lag times [s], from 0 (the same subset of lags as the MSD, and lag 0).
    pub lag_time: Vec<f64>,
    /// C(m) [m^2/s^2].
    pub vacf: Vec<f64>,
    /// C(m) / C(0) [-].
    pub normalized: Vec<f64>,
    /// Velocity pairs at each lag [-].
    pub pairs: Vec<u64>,
    /// Persistence time [s]: the decay time of an exponential fitted to C from lag 1 while C is
    /// above e^-2 C(1); from C(1)/C(0) alone if the decay is faster than two frames.
    pub persistence_time: Option<f64>,
    /// Green-Kubo diffusion coefficient [m^2/s].
    pub green_kubo_diffusion: f64,
}

/// The horizontal speed distribution of the finite-difference velocities.
#[derive(Debug, Clone, Serialize)]
pub struct Speeds {
    /// Velocities measured [-].
    pub count: usize,
    /// Mean speed [m/s].
    pub mean: f64,
    /// Median speed [m/s].
    pub median: f64,
    /// 95th percentile [m/s].
    pub p95: f64,
    /// Largest speed [m/s].
    pub max: f64,
    /// Bin edges of the histogram, from 0 to the largest speed [m/s].
    pub histogram_edges: Vec<f64>,
    /// Probability density in each bin [s/m].
    pub histogram_density: Vec<f64>,
    /// Every speed, sorted (for distances between distributions; not in the JSON).
    #[serde(skip)]
    pub sorted: Vec<f64>,
}

/// Each particle's finite-difference velocities on its frame grid: (mask, vx, vy), index f -
/// first frame, over span - 1 slots.
fn particle_velocities(
    frames: &[i64],
    x: &[f64],
    y: &[f64],
    fps: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let first = frames[0];
    let slots = (frames[frames.len() - 1] - first) as usize;
    let (mut u, mut vx, mut vy) = (vec![0.0; slots], vec![0.0; slots], vec![0.0; slots]);
    for k in 1..frames.len() {
        if frames[k] == frames[k - 1] + 1 {
            let s = (frames[k - 1] - first) as usize;
            u[s] = 1.0;
            vx[s] = (x[k] - x[k - 1]) * fps;
            vy[s] = (y[k] - y[k - 1]) * fps;
        }
    }
    (u, vx, vy)
}

/// The VACF of `data` at lags 0..=max_lag frames, reported at lag 0 and the MSD's lags.
pub fn vacf(data: &Tracks, max_lag: usize) -> Vacf {
    let dt = data.frame_interval;
    let fps = 1.0 / dt;
    let mut num = vec![0.0; max_lag + 1];
    let mut den = vec![0.0; max_lag + 1];
    for t in data.tracks.iter().filter(|t| t.frames.len() >= 2) {
        let (u, vx, vy) = particle_velocities(&t.frames, &t.x, &t.y, fps);
        if u.is_empty() {
            continue;
        }
        let mut c = Correlator::new(u.len());
        let (fu, fx, fy) = (c.spectrum(&u), c.spectrum(&vx), c.spectrum(&vy));
        let count = c.correlate(&fu, &fu);
        let xx = c.correlate(&fx, &fx);
        let yy = c.correlate(&fy, &fy);
        for m in 0..=max_lag.min(u.len() - 1) {
            num[m] += xx[m] + yy[m];
            den[m] += count[m].round();
        }
    }
    let all: Vec<(f64, f64, u64)> = (0..=max_lag)
        .map(|m| {
            let c = if den[m] > 0.0 {
                num[m] / den[m]
            } else {
                f64::NAN
            };
            (m as f64 * dt, c, den[m] as u64)
        })
        .collect();
    let c0 = all[0].1;
    // Green-Kubo, up to the first non-positive value.
    let mut sum = 0.5 * c0;
    for p in &all[1..] {
        if p.1.is_nan() || p.1 <= 0.0 {
            break;
        }
        sum += p.1;
    }
    let green_kubo_diffusion = 0.5 * dt * sum;
    let persistence_time = persistence(&all, dt);
    let reported: Vec<usize> = std::iter::once(0).chain(reported_lags(max_lag)).collect();
    Vacf {
        lag_time: reported.iter().map(|&m| all[m].0).collect(),
        vacf: reported.iter().map(|&m| all[m].1).collect(),
        normalized: reported.iter().map(|&m| all[m].1 / c0).collect(),
        pairs: reported.iter().map(|&m| all[m].2).collect(),
        persistence_time,
        green_kubo_diffusion,
    }
}

/// The decay time of C(m) from m = 1 on (see [`Vacf::persistence_time`]).
fn persistence(all: &[(f64, f64, u64)], dt: f64) -> Option<f64> {
    let c1 = all.get(1)?.1;
    let c0 = all[0].1;
    let floor = c1 * (-2.0f64).exp();
    let pts: Vec<(f64, f64)> = all[1..]
        .iter()
        .take_while(|p| p.1 > floor && p.1 > 0.0)
        .map(|p| (p.0, p.1.ln()))
        .collect();
    match slope(&pts) {
        Some(s) if pts.len() >= 3 && s < 0.0 => Some(-1.0 / s),
        _ => {
            let r = c1 / c0;
            (r > 0.0 && r < 1.0).then(|| -dt / r.ln())
        }
    }
}

/// The speed distribution of `data`'s finite-difference velocities, with `bins` bins.
pub fn speeds(data: &Tracks, bins: usize) -> Speeds {
    let fps = 1.0 / data.frame_interval;
    let mut v: Vec<f64> = Vec::new();
    for t in &data.tracks {
        for k in 1..t.frames.len() {
            if t.frames[k] == t.frames[k - 1] + 1 {
                let (dx, dy) = (t.x[k] - t.x[k - 1], t.y[k] - t.y[k - 1]);
                v.push((dx * dx + dy * dy).sqrt() * fps);
            }
        }
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let quantile = |q: f64| {
        if n == 0 {
            return f64::NAN;
        }
        let pos = q * (n - 1) as f64;
        let (i, w) = (pos.floor() as usize, pos.fract());
        if i + 1 < n {
            v[i] * (1.0 - w) + v[i + 1] * w
        } else {
            v[n - 1]
        }
    };
    let max = v.last().copied().unwrap_or(0.0);
    let width = if max > 0.0 { max / bins as f64 } else { 1.0 };
    let mut counts = vec![0usize; bins];
    for s in &v {
        counts[((s / width) as usize).min(bins - 1)] += 1;
    }
    Speeds {
        count: n,
        mean: if n > 0 {
            v.iter().sum::<f64>() / n as f64
        } else {
            f64::NAN
        },
        median: quantile(0.5),
        p95: quantile(0.95),
        max,
        histogram_edges: (0..=bins).map(|k| k as f64 * width).collect(),
        histogram_density: counts
            .iter()
            .map(|&c| c as f64 / (n.max(1) as f64 * width))
            .collect(),
        sorted: v,
    }
}

/// Two-sample Kolmogorov-Smirnov statistic of two sorted samples: the largest difference of
/// their empirical distribution functions; NaN if either is empty.
pub fn ks_statistic(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::NAN;
    }
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

#[cfg(test)]
// The expected values are trackpy's output, printed to 17 digits.
#[allow(clippy::excessive_precision)]
mod tests {
    use super::super::testing::*;
    use super::*;

    #[test]
    fn the_vacf_of_active_brownian_particles_is_exponential_with_their_persistence_time() {
        let (v0, tau, fps) = (0.2, 0.5, 50.0);
        let data = active_brownian(100, 5000, fps, v0, tau, 11);
        let c = vacf(&data, 100);
        let t = c.persistence_time.unwrap();
        assert!((t / tau - 1.0).abs() < 0.05, "persistence {t} s vs {tau} s");
        // C(m)/C(1) = exp(-(m - 1) dt / tau) from lag 1 to 2 tau.
        let c1 = c.vacf[1];
        for (lag, v) in c.lag_time.iter().zip(&c.vacf).skip(1) {
            if *lag <= 2.0 * tau {
                let want = (-(lag - 1.0 / fps) / tau).exp();
                assert!(
                    (v / c1 - want).abs() < 0.03,
                    "lag {lag}: {} vs {want}",
                    v / c1
                );
            }
        }
        // Green-Kubo against D = v0^2 tau / 2.
        let d = c.green_kubo_diffusion;
        assert!((d / (0.5 * v0 * v0 * tau) - 1.0).abs() < 0.1, "D_GK {d}");
        // The speeds: constant v0, seen through a frame's chord (slightly less).
        let s = speeds(&data, 20);
        assert!(s.max <= v0 * (1.0 + 1e-9) && s.mean > 0.97 * v0, "{s:?}");
        assert!(
            (s.histogram_density.iter().sum::<f64>() * s.histogram_edges[1] - 1.0).abs() < 1e-9
        );
    }

    #[test]
    fn ks_statistic_of_known_samples() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(ks_statistic(&a, &a), 0.0);
        assert_eq!(ks_statistic(&a, &[10.0, 11.0]), 1.0);
        assert!((ks_statistic(&a, &[2.5, 3.5]) - 0.5).abs() < 1e-12);
    }
}
