//! Statistics of the displacements Δr = r(f + m) - r(f) of each particle over m frames, and of
//! its finite-difference velocities: the self-intermediate scattering function F_s(k, t), the
//! non-Gaussian parameter α₂(t), the self van Hove distribution G_s(r, t), and the distribution
//! of each velocity component with its kurtosis.
//!
//! Conventions: pairs of frames (f, f + m) at which a particle is present count once each (no
//! trackpy weights: these are moments of the pooled displacements), with time origins f every
//! max(1, m / 10) frames (windows overlapping by more than nine tenths add little that is
//! independent, and the cost stays near linear in frames); lags are the MSD's reported lags. F_s(k, t) = <(cos(k Δx) + cos(k Δy)) / 2>, the scattering vector along x and along y
//! averaged: for isotropic motion this is <J₀(k |Δr|)>, the 2-D isotropic average, and equals
//! exp(-k² <Δr²> / 4) for Gaussian displacements. α₂ = <Δr⁴> / (2 <Δr²>²) - 1 in two
//! dimensions (0 for Gaussian displacements). G_s is the density of |Δr| [1/m] (it integrates
//! to 1 over r), 40 bins from 0 to 4 root-mean-square displacements.

use crate::Tracks;
use crate::msd::reported_lags;
use rayon::prelude::*;
use serde::Serialize;

/// F_s(k, t) at each wavenumber, and the relaxation times.
#[derive(Debug, Clone, Serialize)]
pub struct SelfScattering {
    /// Wavenumbers k [1/m].
    pub wavenumbers: Vec<f64>,
    /// Lag times [s].
    pub lag_time: Vec<f64>,
    /// F_s(k, t) [-], one row per wavenumber, one value per lag.
    pub fs: Vec<Vec<f64>>,
    /// Relaxation time [s] per wavenumber: where F_s first falls to 1/e (interpolated in ln F_s
    /// between lags); `None` if it stays above within the lags.
    pub relaxation_time: Vec<Option<f64>>,
}

/// The non-Gaussian parameter α₂(t).
#[derive(Debug, Clone, Serialize)]
pub struct NonGaussian {
    /// Lag times [s].
    pub lag_time: Vec<f64>,
    /// α₂ [-] (0 for Gaussian displacements).
    pub alpha2: Vec<f64>,
    /// Displacements pooled at each lag [-].
    pub displacements: Vec<u64>,
}

/// The self van Hove distribution at a few lags.
#[derive(Debug, Clone, Serialize)]
pub struct VanHove {
    /// Lag times [s].
    pub lag_time: Vec<f64>,
    /// Bin edges of |Δr| per lag [m] (41 edges, 0 to 4 RMS displacements).
    pub r_edges: Vec<Vec<f64>>,
    /// Density of |Δr| per lag [1/m].
    pub density: Vec<Vec<f64>>,
}

/// Every displacement statistic.
#[derive(Debug, Clone, Serialize)]
pub struct Displacements {
    /// F_s(k, t).
    pub self_scattering: SelfScattering,
    /// α₂(t).
    pub non_gaussian: NonGaussian,
    /// G_s(r, t).
    pub van_hove: VanHove,
}

/// Each velocity component's distribution.
#[derive(Debug, Clone, Serialize)]
pub struct VelocityComponents {
    /// Velocities measured (each gives one v_x and one v_y) [-].
    pub count: usize,
    /// Bin edges, symmetric about 0, to the largest |component| [m/s] (`bins` + 1 edges).
    pub edges: Vec<f64>,
    /// Density of v_x [s/m].
    pub density_x: Vec<f64>,
    /// Density of v_y [s/m].
    pub density_y: Vec<f64>,
    /// Variance of v_x and v_y about their means [m²/s²].
    pub variance: [f64; 2],
    /// Kurtosis <(v - <v>)⁴> / var² of v_x and v_y [-] (3 for a Maxwellian).
    pub kurtosis: [f64; 2],
}

/// One particle's positions on its own frame grid (NaN where absent), from its first frame.
fn dense(frames: &[i64], x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let first = frames[0];
    let span = (frames[frames.len() - 1] - first + 1) as usize;
    let mut out = vec![(f64::NAN, f64::NAN); span];
    for ((f, &px), &py) in frames.iter().zip(x).zip(y) {
        out[(f - first) as usize] = (px, py);
    }
    out
}

/// Sums at one lag: count, Σ Δr², Σ Δr⁴, Σ per k of (cos kΔx + cos kΔy)/2.
#[derive(Clone)]
struct Moments {
    n: u64,
    r2: f64,
    r4: f64,
    fs: Vec<f64>,
}

impl Moments {
    fn zero(k: usize) -> Self {
        Moments {
            n: 0,
            r2: 0.0,
            r4: 0.0,
            fs: vec![0.0; k],
        }
    }
    fn add(mut self, o: Moments) -> Moments {
        self.n += o.n;
        self.r2 += o.r2;
        self.r4 += o.r4;
        for (a, b) in self.fs.iter_mut().zip(o.fs) {
            *a += b;
        }
        self
    }
}

/// Calls `f(dx, dy)` for the displacements of `pos` over `lag` frames, from origins every
/// max(1, lag / 10) frames.
fn each_displacement(pos: &[(f64, f64)], lag: usize, mut f: impl FnMut(f64, f64)) {
    if lag >= pos.len() {
        return;
    }
    let stride = (lag / 10).max(1);
    for (a, b) in pos.iter().zip(&pos[lag..]).step_by(stride) {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        if dx.is_finite() && dy.is_finite() {
            f(dx, dy);
        }
    }
}

/// The displacement statistics of `data` at the MSD's reported lags up to `max_lag` frames, F_s
/// at `wavenumbers` [1/m], G_s at `van_hove_lags` [frames] (those beyond `max_lag` left out).
pub fn displacements(
    data: &Tracks,
    max_lag: usize,
    wavenumbers: &[f64],
    van_hove_lags: &[usize],
) -> Displacements {
    let dt = data.frame_interval;
    let tracks: Vec<Vec<(f64, f64)>> = data
        .tracks
        .iter()
        .filter(|t| !t.frames.is_empty())
        .map(|t| dense(&t.frames, &t.x, &t.y))
        .collect();
    let lags = reported_lags(max_lag);
    let moments = displacement_moments(&tracks, &lags, wavenumbers);
    let lag_time: Vec<f64> = lags.iter().map(|&m| m as f64 * dt).collect();
    let fs: Vec<Vec<f64>> = (0..wavenumbers.len())
        .map(|k| {
            moments
                .iter()
                .map(|m| {
                    if m.n > 0 {
                        m.fs[k] / m.n as f64
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        })
        .collect();
    let relaxation_time = fs.iter().map(|row| relaxation(&lag_time, row)).collect();
    let alpha2 = moments
        .iter()
        .map(|m| {
            if m.n > 0 && m.r2 > 0.0 {
                let (r2, r4) = (m.r2 / m.n as f64, m.r4 / m.n as f64);
                r4 / (2.0 * r2 * r2) - 1.0
            } else {
                f64::NAN
            }
        })
        .collect();
    Displacements {
        self_scattering: SelfScattering {
            wavenumbers: wavenumbers.to_vec(),
            lag_time: lag_time.clone(),
            fs,
            relaxation_time,
        },
        non_gaussian: NonGaussian {
            lag_time,
            alpha2,
            displacements: moments.iter().map(|m| m.n).collect(),
        },
        van_hove: van_hove(&tracks, max_lag, van_hove_lags, dt),
    }
}

/// The moments of the displacements of the dense `tracks` at each of `lags` [frames]: their
/// count, Σr², Σr⁴ and Σ cos-averages at each of `wavenumbers` [1/m].
fn displacement_moments(
    tracks: &[Vec<(f64, f64)>],
    lags: &[usize],
    wavenumbers: &[f64],
) -> Vec<Moments> {
    let nk = wavenumbers.len();
    lags.par_iter()
        .map(|&lag| {
            tracks
                .iter()
                .map(|pos| {
                    let mut m = Moments::zero(nk);
                    each_displacement(pos, lag, |dx, dy| {
                        let r2 = dx * dx + dy * dy;
                        m.n += 1;
                        m.r2 += r2;
                        m.r4 += r2 * r2;
                        for (s, k) in m.fs.iter_mut().zip(wavenumbers) {
                            *s += 0.5 * ((k * dx).cos() + (k * dy).cos());
                        }
                    });
                    m
                })
                .fold(Moments::zero(nk), Moments::add)
        })
        .collect()
}

/// G_s of the dense `tracks` at `van_hove_lags` [frames] in 1..=`max_lag` (frame interval `dt`
/// [s]), each binned to 4 RMS displacements; lags without displacement are left out.
fn van_hove(
    tracks: &[Vec<(f64, f64)>],
    max_lag: usize,
    van_hove_lags: &[usize],
    dt: f64,
) -> VanHove {
    let mut vh_lags: Vec<usize> = van_hove_lags
        .iter()
        .copied()
        .filter(|&l| l >= 1 && l <= max_lag)
        .collect();
    vh_lags.sort_unstable();
    vh_lags.dedup();
    let bins = 40;
    let mut van_hove = VanHove {
        lag_time: Vec::new(),
        r_edges: Vec::new(),
        density: Vec::new(),
    };
    for &lag in &vh_lags {
        let (mut n, mut r2) = (0u64, 0.0);
        for pos in tracks {
            each_displacement(pos, lag, |dx, dy| {
                n += 1;
                r2 += dx * dx + dy * dy;
            });
        }
        if n == 0 || r2 <= 0.0 {
            continue;
        }
        let top = 4.0 * (r2 / n as f64).sqrt();
        let width = top / bins as f64;
        let hist = tracks
            .par_iter()
            .map(|pos| {
                let mut h = vec![0u64; bins];
                each_displacement(pos, lag, |dx, dy| {
                    let k = (dx.hypot(dy) / width) as usize;
                    if k < bins {
                        h[k] += 1;
                    }
                });
                h
            })
            .reduce(
                || vec![0u64; bins],
                |mut a, b| {
                    for (x, y) in a.iter_mut().zip(b) {
                        *x += y;
                    }
                    a
                },
            );
        van_hove.lag_time.push(lag as f64 * dt);
        van_hove
            .r_edges
            .push((0..=bins).map(|k| k as f64 * width).collect());
        van_hove.density.push(
            hist.iter()
                .map(|&h| h as f64 / (n as f64 * width))
                .collect(),
        );
    }
    van_hove
}

/// Where `f` first falls to 1/e, interpolated linearly in ln f between the lags around it.
fn relaxation(t: &[f64], f: &[f64]) -> Option<f64> {
    let target = -1.0;
    let mut prev: Option<(f64, f64)> = None;
    for (&ti, &fi) in t.iter().zip(f) {
        if !fi.is_finite() {
            continue;
        }
        if fi <= (-1.0f64).exp() {
            return Some(match prev {
                Some((t0, f0)) if fi > 0.0 => {
                    let (l0, l1) = (f0.ln(), fi.ln());
                    t0 + (ti - t0) * (target - l0) / (l1 - l0)
                }
                Some((t0, f0)) => {
                    // F_s crossed to 0 or below: interpolate f itself.
                    let e = (-1.0f64).exp();
                    t0 + (ti - t0) * (f0 - e) / (f0 - fi)
                }
                None => ti,
            });
        }
        prev = Some((ti, fi));
    }
    None
}

/// Each velocity component's distribution in `bins` bins, from finite differences between
/// consecutive frames present.
pub fn velocity_components(data: &Tracks, bins: usize) -> VelocityComponents {
    let fps = 1.0 / data.frame_interval;
    let mut v: Vec<(f64, f64)> = Vec::new();
    for t in &data.tracks {
        for k in 1..t.frames.len() {
            if t.frames[k] == t.frames[k - 1] + 1 {
                v.push(((t.x[k] - t.x[k - 1]) * fps, (t.y[k] - t.y[k - 1]) * fps));
            }
        }
    }
    let n = v.len();
    let moments = |c: &dyn Fn(&(f64, f64)) -> f64| -> (f64, f64) {
        if n == 0 {
            return (f64::NAN, f64::NAN);
        }
        let mean = v.iter().map(c).sum::<f64>() / n as f64;
        let (m2, m4) = v.iter().fold((0.0, 0.0), |(a, b), p| {
            let d = c(p) - mean;
            (a + d * d, b + d.powi(4))
        });
        let var = m2 / n as f64;
        (
            var,
            if var > 0.0 {
                m4 / n as f64 / (var * var)
            } else {
                f64::NAN
            },
        )
    };
    let (vx, kx) = moments(&|p| p.0);
    let (vy, ky) = moments(&|p| p.1);
    let top = v
        .iter()
        .map(|p| p.0.abs().max(p.1.abs()))
        .fold(0.0, f64::max);
    let bins = bins.max(1);
    let width = if top > 0.0 {
        2.0 * top / bins as f64
    } else {
        1.0
    };
    let (mut hx, mut hy) = (vec![0.0; bins], vec![0.0; bins]);
    let bin = |c: f64| (((c + top) / width) as usize).min(bins - 1);
    for p in &v {
        hx[bin(p.0)] += 1.0;
        hy[bin(p.1)] += 1.0;
    }
    let norm = if n > 0 { 1.0 / (n as f64 * width) } else { 0.0 };
    VelocityComponents {
        count: n,
        edges: (0..=bins).map(|k| -top + k as f64 * width).collect(),
        density_x: hx.iter().map(|h| h * norm).collect(),
        density_y: hy.iter().map(|h| h * norm).collect(),
        variance: [vx, vy],
        kurtosis: [kx, ky],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;
    use crate::{Track, Tracks};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// Brownian particles of diffusion coefficient `d` [m²/s]: Gaussian steps of variance 2 D dt
    /// per component.
    pub fn brownian(particles: usize, frames: usize, dt: f64, d: f64, seed: u64) -> Tracks {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let step = Normal::new(0.0, (2.0 * d * dt).sqrt()).unwrap();
        Tracks {
            frame_interval: dt,
            tracks: (0..particles)
                .map(|p| {
                    let (mut x, mut y) = (0.0, 0.0);
                    let mut t = Track {
                        id: p as i64,
                        frames: vec![],
                        x: vec![],
                        y: vec![],
                    };
                    for f in 0..frames {
                        t.frames.push(f as i64);
                        t.x.push(x);
                        t.y.push(y);
                        x += step.sample(&mut rng);
                        y += step.sample(&mut rng);
                    }
                    t
                })
                .collect(),
        }
    }

    /// J₀ by its power series (converges for the arguments used here, x < 10).
    fn bessel_j0(x: f64) -> f64 {
        let (mut term, mut sum) = (1.0, 1.0);
        for m in 1..60 {
            term *= -(x * x / 4.0) / (m as f64 * m as f64);
            sum += term;
        }
        sum
    }

    #[test]
    fn brownian_tracks_have_exponential_fs_and_zero_alpha2() {
        let (d, dt) = (1e-4, 0.01);
        let data = brownian(200, 2000, dt, d, 7);
        let k = 2.0 * std::f64::consts::PI / 0.015;
        let s = displacements(&data, 100, &[k], &[1, 10]);
        let fs = &s.self_scattering;
        for (j, &t) in fs.lag_time.iter().enumerate() {
            let want = (-k * k * d * t).exp();
            // Sampling error of a mean of cosines: sqrt(var / n_eff), var <= 1/2, with n_eff the
            // independent windows, 200 particles × 20 s / t; five sigma.
            let n_eff = 200.0 * 20.0 / t;
            let tol = 5.0 * (0.5 / n_eff).sqrt();
            assert!(
                (fs.fs[0][j] - want).abs() < tol,
                "t {t}: F_s {} against {want} (tol {tol})",
                fs.fs[0][j]
            );
            // α₂'s sampling error ~ sqrt(var(r⁴)/n_eff) / (2<r²>²): about sqrt(20 / n_eff) for a
            // 2-D Gaussian; five sigma.
            let tol2 = 5.0 * (20.0 / n_eff).sqrt();
            assert!(
                s.non_gaussian.alpha2[j].abs() < tol2,
                "t {t}: alpha2 {} (tol {tol2})",
                s.non_gaussian.alpha2[j]
            );
        }
        let tau = fs.relaxation_time[0].expect("F_s decays within 100 frames");
        let want = 1.0 / (k * k * d);
        assert!((tau - want).abs() < 0.05 * want, "{tau} against {want}");
        // G_s at lag m: the Rayleigh density r / (2 D t) exp(-r² / (4 D t)) of |Δr|.
        for (l, lag) in s.van_hove.lag_time.iter().enumerate() {
            let e = &s.van_hove.r_edges[l];
            let mut cdf_err: f64 = 0.0;
            let mut acc = 0.0;
            for (b, p) in s.van_hove.density[l].iter().enumerate() {
                acc += p * (e[b + 1] - e[b]);
                let want = 1.0 - (-e[b + 1] * e[b + 1] / (4.0 * d * lag)).exp();
                cdf_err = cdf_err.max((acc - want).abs());
            }
            // Kolmogorov's bound on the largest CDF error, for the effective sample size.
            let n_eff = 200.0 * 2000.0 * dt / lag;
            assert!(cdf_err < 2.0 / n_eff.sqrt(), "lag {lag}: {cdf_err}");
        }
    }

    #[test]
    fn active_brownian_fs_is_ballistic_early_and_diffusive_late() {
        // v0 = 0.1 m/s, persistence 1 s at 50 fps; F_s at a large wavenumber (the ballistic
        // regime) and a small one (the diffusive regime). The MSD's closed form for the same
        // generator is tested in `msd`.
        let (v0, tau, dt) = (0.1, 1.0, 0.02);
        let data = active_brownian(100, 3000, 1.0 / dt, v0, tau, 11);
        let (k_big, k_small) = (
            2.0 * std::f64::consts::PI / 0.005,
            2.0 * std::f64::consts::PI / 2.0,
        );
        let s = displacements(&data, 1000, &[k_big, k_small], &[]);
        let fs = &s.self_scattering;
        let (t1, got) = (fs.lag_time[0], fs.fs[0][0]);
        // One frame: a straight run at speed v0 in a random direction, <cos(k v0 t cos θ)> =
        // J₀(k v0 t); the path's bending shortens |Δr| by a relative ~ t / tau, which moves J₀ by
        // at most |J₀'| k v0 t (t / tau) (|J₀'| <= 0.582). Sampling: 300 000 cosines, 5 sigma.
        let want = bessel_j0(k_big * v0 * t1);
        let tol = 0.582 * k_big * v0 * t1 * (t1 / tau) + 5.0 * (0.5f64 / 3e5).sqrt();
        assert!(
            (got - want).abs() < tol,
            "t {t1}: {got} vs {want} (tol {tol})"
        );
        for (j, &t) in fs.lag_time.iter().enumerate() {
            if t < 10.0 * tau {
                continue;
            }
            // Diffusive: the cumulant expansion of <J₀(k r)> to second order, with the closed
            // form MSD and the measured α₂ (k v0 tau = 0.31: the next term is of order
            // (k v0 tau)^6). Sampling: 100 particles × (60 s / t) independent windows, 5 sigma.
            let m = abp_msd(v0, tau, t);
            let a2 = s.non_gaussian.alpha2[j];
            let want = (-k_small * k_small * m / 4.0 + k_small.powi(4) * m * m * a2 / 32.0).exp();
            let tol = 5.0 * (0.5 / (100.0 * 60.0 / t)).sqrt() + 0.005;
            let got = fs.fs[1][j];
            assert!(
                (got - want).abs() < tol,
                "t {t}: {got} vs {want} (tol {tol})"
            );
        }
    }

    #[test]
    fn velocity_components_of_gaussian_steps_are_maxwellian() {
        let data = brownian(100, 1000, 0.01, 1e-4, 3);
        let v = velocity_components(&data, 40);
        let sigma2 = 2.0 * 1e-4 / 0.01;
        let n = v.count as f64;
        for c in 0..2 {
            // Sampling errors: var sqrt(2/n), kurtosis sqrt(24/n); five sigma.
            assert!((v.variance[c] - sigma2).abs() < 5.0 * sigma2 * (2.0 / n).sqrt());
            assert!(
                (v.kurtosis[c] - 3.0).abs() < 5.0 * (24.0 / n).sqrt(),
                "{:?}",
                v.kurtosis
            );
        }
        let width = v.edges[1] - v.edges[0];
        let total: f64 = v.density_x.iter().sum::<f64>() * width;
        assert!((total - 1.0).abs() < 1e-9);
    }

    #[test]
    fn relaxation_interpolates_in_log() {
        let t = [1.0, 2.0, 3.0];
        let f = [(-0.5f64).exp(), (-0.9f64).exp(), (-1.3f64).exp()];
        let tau = relaxation(&t, &f).unwrap();
        assert!((tau - 2.25).abs() < 1e-12, "{tau}");
        assert_eq!(relaxation(&t, &[1.0, 0.9, 0.8]), None);
    }
}
