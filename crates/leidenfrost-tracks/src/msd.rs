//! Mean-squared displacement, as trackpy's `imsd` and `emsd` compute it.
//!
//! Per particle, at lag m frames, the time average over every pair of frames (f, f + m) both
//! present: msd_i(m) = sum |r(f+m) - r(f)|^2 / P_i(m), NaN where P_i(m) = 0 (trackpy's `_msd_gaps`,
//! which its FFT path equals on gap-free tracks). It is computed here for all lags at once from
//! correlations of the presence mask w, w x, w y and w |r|^2 (FFT), exact with gaps.
//!
//! The ensemble average weights each particle by the effective number of independent
//! measurements N_i(m) of Qian, Sheetz and Elson (1991, eq. B4), scaled by the share of frames
//! present, zeroed where msd_i is NaN and rescaled to keep the particle's total (trackpy's
//! `_msd_N` and `emsd`): emsd(m) = sum_i N_i(m) msd_i(m) / sum_i N_i(m), over the particles whose
//! span reaches m.

use crate::Tracks;
use rustfft::{FftPlanner, num_complex::Complex};
use serde::Serialize;

/// The ensemble MSD and its regimes.
#[derive(Debug, Clone, Serialize)]
pub struct Msd {
    /// Lag times [s] (a log-spaced subset of the lags computed: every lag up to 20 frames, then
    /// about 20 per decade).
    pub lag_time: Vec<f64>,
    /// Ensemble MSD [m^2].
    pub msd: Vec<f64>,
    /// Displacement pairs at each lag, all particles together [-].
    pub pairs: Vec<u64>,
    /// Standard error of the ensemble MSD: the weighted spread of the particles' MSDs over the
    /// square root of the effective number of particles [m^2].
    pub std_error: Vec<f64>,
    /// Longest lag computed [frames].
    pub max_lag: usize,
    /// Power-law exponent of the MSD over the shortest decade of lags (2: ballistic) [-].
    pub short_exponent: Option<f64>,
    /// The lag times of that fit [s].
    pub short_range: [f64; 2],
    /// Power-law exponent over the longest decade of lags (1: diffusive) [-].
    pub long_exponent: Option<f64>,
    /// The lag times of that fit [s].
    pub long_range: [f64; 2],
    /// Effective diffusion coefficient, the slope of MSD against lag time over the longest
    /// decade over 4 (two dimensions) [m^2/s].
    pub diffusion_coefficient: Option<f64>,
}

/// One particle's MSD at lags 1..=max_lag (index m - 1): values and pair counts.
pub struct ParticleMsd {
    /// msd_i(m) [m^2], NaN where no pair exists.
    pub msd: Vec<f64>,
    /// P_i(m) [-].
    pub pairs: Vec<u64>,
    /// Frames from first to last [-].
    pub span: usize,
    /// Frames present [-].
    pub present: usize,
}

/// Correlations c(m) = sum_i a_i b_{i+m} for m = 0..len-1 of several pairs of real sequences of
/// one length, by FFT.
pub(crate) struct Correlator {
    len: usize,
    n: usize,
    planner: FftPlanner<f64>,
}

impl Correlator {
    pub(crate) fn new(len: usize) -> Self {
        Correlator {
            len,
            n: (2 * len).next_power_of_two(),
            planner: FftPlanner::new(),
        }
    }

    /// The spectrum of `a`, zero-padded.
    pub(crate) fn spectrum(&mut self, a: &[f64]) -> Vec<Complex<f64>> {
        let mut buf: Vec<Complex<f64>> = a.iter().map(|&x| Complex::new(x, 0.0)).collect();
        buf.resize(self.n, Complex::new(0.0, 0.0));
        self.planner.plan_fft_forward(self.n).process(&mut buf);
        buf
    }

    /// sum_i a_i b_{i+m}, m = 0..len-1, from the spectra of a and b.
    pub(crate) fn correlate(&mut self, fa: &[Complex<f64>], fb: &[Complex<f64>]) -> Vec<f64> {
        let mut buf: Vec<Complex<f64>> = fa.iter().zip(fb).map(|(a, b)| a.conj() * b).collect();
        self.planner.plan_fft_inverse(self.n).process(&mut buf);
        let scale = 1.0 / self.n as f64;
        buf[..self.len].iter().map(|c| c.re * scale).collect()
    }
}

/// The particle's MSD at lags 1..=max_lag, for frames `frames` (increasing) and positions.
pub fn particle(frames: &[i64], x: &[f64], y: &[f64], max_lag: usize) -> ParticleMsd {
    let first = frames[0];
    let span = (frames[frames.len() - 1] - first + 1) as usize;
    // Positions about their mean: the MSD does not depend on the origin, round-off does.
    let n = frames.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let mut w = vec![0.0; span];
    let mut wx = vec![0.0; span];
    let mut wy = vec![0.0; span];
    let mut wr2 = vec![0.0; span];
    for ((&f, &xi), &yi) in frames.iter().zip(x).zip(y) {
        let k = (f - first) as usize;
        let (dx, dy) = (xi - mx, yi - my);
        w[k] = 1.0;
        wx[k] = dx;
        wy[k] = dy;
        wr2[k] = dx * dx + dy * dy;
    }
    let mut c = Correlator::new(span);
    let (fw, fx, fy, fr) = (
        c.spectrum(&w),
        c.spectrum(&wx),
        c.spectrum(&wy),
        c.spectrum(&wr2),
    );
    let count = c.correlate(&fw, &fw);
    let w_r2 = c.correlate(&fw, &fr);
    let r2_w = c.correlate(&fr, &fw);
    let xx = c.correlate(&fx, &fx);
    let yy = c.correlate(&fy, &fy);
    let lags = max_lag.min(span.saturating_sub(1));
    let mut msd = Vec::with_capacity(lags);
    let mut pairs = Vec::with_capacity(lags);
    for m in 1..=lags {
        let p = count[m].round().max(0.0) as u64;
        pairs.push(p);
        msd.push(if p == 0 {
            f64::NAN
        } else {
            ((w_r2[m] + r2_w[m] - 2.0 * (xx[m] + yy[m])) / p as f64).max(0.0)
        });
    }
    ParticleMsd {
        msd,
        pairs,
        span,
        present: frames.len(),
    }
}

/// trackpy's `_msd_N`: effective independent measurements of the MSD at lag `t` of a track of
/// `n` positions (Qian, Sheetz and Elson 1991, eq. B4).
pub fn effective_measurements(n: f64, t: f64) -> f64 {
    if t > n / 2.0 {
        1.0 / (1.0
            + ((n - t).powi(3) + 5.0 * t - 4.0 * (n - t).powi(2) * t - n) / (6.0 * (n - t) * t * t))
    } else {
        6.0 * (n - t).powi(2) * t / (2.0 * n - t + 4.0 * n * t * t - 5.0 * t.powi(3))
    }
}

/// The particle's weights N_i(m), m = 1..=len: trackpy's, with gaps.
pub fn weights(p: &ParticleMsd) -> Vec<f64> {
    let span = p.span as f64;
    let share = p.present as f64 / span;
    let mut n: Vec<f64> = (1..=p.msd.len())
        .map(|m| effective_measurements(span, m as f64) * share)
        .collect();
    let total: f64 = n.iter().sum();
    let mut dropped = false;
    for (w, m) in n.iter_mut().zip(&p.msd) {
        if m.is_nan() {
            *w = 0.0;
            dropped = true;
        }
    }
    let kept: f64 = n.iter().sum();
    if dropped && kept > 0.0 {
        n.iter_mut().for_each(|w| *w *= total / kept);
    }
    n
}

/// Each particle's MSD, by the dataset's track order.
pub fn per_particle(data: &Tracks, max_lag: usize) -> Vec<ParticleMsd> {
    data.tracks
        .iter()
        .filter(|t| t.frames.len() >= 2)
        .map(|t| particle(&t.frames, &t.x, &t.y, max_lag))
        .collect()
}

/// The lags (frames) reported: every lag up to 20, then about 20 per decade, up to `max`.
pub fn reported_lags(max: usize) -> Vec<usize> {
    let mut out: Vec<usize> = (1..=max.min(20)).collect();
    let mut k = 0.0f64;
    loop {
        let lag = (20.0 * 10f64.powf(k / 20.0)).round() as usize;
        if lag > max {
            break;
        }
        if lag > *out.last().unwrap_or(&0) {
            out.push(lag);
        }
        k += 1.0;
    }
    if max > 0 && out.last() != Some(&max) {
        out.push(max);
    }
    out
}

/// The ensemble MSD of `data` at lags 1..=max_lag, its fits, reported at [`reported_lags`].
pub fn ensemble(data: &Tracks, max_lag: usize) -> Msd {
    let parts = per_particle(data, max_lag);
    let weights: Vec<Vec<f64>> = parts.iter().map(weights).collect();
    let lags = parts.iter().map(|p| p.msd.len()).max().unwrap_or(0);
    let dt = data.frame_interval;
    let mut all = Vec::with_capacity(lags);
    for m in 1..=lags {
        let (mut num, mut den, mut den2, mut pairs) = (0.0, 0.0, 0.0, 0u64);
        for (p, w) in parts.iter().zip(&weights) {
            if m > p.msd.len() {
                continue;
            }
            let (v, wi) = (p.msd[m - 1], w[m - 1]);
            pairs += p.pairs[m - 1];
            if wi > 0.0 && v.is_finite() {
                num += wi * v;
                den += wi;
                den2 += wi * wi;
            }
        }
        let mean = if den > 0.0 { num / den } else { f64::NAN };
        let mut var = 0.0;
        for (p, w) in parts.iter().zip(&weights) {
            if m <= p.msd.len() && w[m - 1] > 0.0 && p.msd[m - 1].is_finite() {
                var += w[m - 1] * (p.msd[m - 1] - mean).powi(2);
            }
        }
        let n_eff = if den2 > 0.0 { den * den / den2 } else { 0.0 };
        let se = if den > 0.0 && n_eff > 1.0 {
            (var / den / (n_eff - 1.0)).sqrt()
        } else {
            f64::NAN
        };
        all.push((m as f64 * dt, mean, pairs, se));
    }
    let fit = |from: usize, to: usize| -> (Option<f64>, [f64; 2]) {
        let pts: Vec<(f64, f64)> = all[from.saturating_sub(1)..to.min(all.len())]
            .iter()
            .filter(|p| p.1 > 0.0 && p.1.is_finite())
            .map(|p| (p.0.ln(), p.1.ln()))
            .collect();
        let range = [from as f64 * dt, to.min(all.len()) as f64 * dt];
        (slope(&pts), range)
    };
    let short_to = 10.min(lags);
    let (short_exponent, short_range) = fit(1, short_to);
    let long_from = (lags / 10).max(1);
    let (long_exponent, long_range) = fit(long_from, lags);
    let linear: Vec<(f64, f64)> = all[long_from.saturating_sub(1)..]
        .iter()
        .filter(|p| p.1.is_finite())
        .map(|p| (p.0, p.1))
        .collect();
    let reported: Vec<&(f64, f64, u64, f64)> = reported_lags(lags)
        .into_iter()
        .map(|m| &all[m - 1])
        .collect();
    Msd {
        lag_time: reported.iter().map(|p| p.0).collect(),
        msd: reported.iter().map(|p| p.1).collect(),
        pairs: reported.iter().map(|p| p.2).collect(),
        std_error: reported.iter().map(|p| p.3).collect(),
        max_lag: lags,
        short_exponent,
        short_range,
        long_exponent,
        long_range,
        diffusion_coefficient: slope(&linear).map(|s| s / 4.0),
    }
}

/// Least-squares slope of y against x; `None` for fewer than two distinct x.
pub(crate) fn slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mx) * (p.1 - my), b + (p.0 - mx).powi(2))
    });
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
// The expected values are trackpy's output, printed to 17 digits.
#[allow(clippy::excessive_precision)]
mod tests {
    use super::super::testing::*;
    use super::super::{Track, Tracks};
    use super::*;

    /// trackpy's fixture A (two particles, the second missing frame 3; pixels, mpp = 1,
    /// fps = 10), as (frame, particle, x, y).
    const FIXTURE_A: [(i64, i64, f64, f64); 13] = [
        (0, 0, 0.0, 0.0),
        (0, 1, 10.0, 5.0),
        (1, 0, 1.0, 0.5),
        (1, 1, 11.0, 4.0),
        (2, 0, 3.0, 0.5),
        (2, 1, 11.5, 4.5),
        (3, 0, 6.0, 1.0),
        (4, 0, 10.0, 2.0),
        (4, 1, 13.0, 3.0),
        (5, 0, 15.0, 2.0),
        (5, 1, 14.0, 2.5),
        (6, 0, 21.0, 3.0),
        (6, 1, 16.0, 2.0),
    ];

    /// Fixture B: A and a third particle at frames 0, 1, 5, 6.
    fn fixture(extra: &[(i64, i64, f64, f64)]) -> Tracks {
        let mut tracks: Vec<Track> = Vec::new();
        for &(f, p, x, y) in FIXTURE_A.iter().chain(extra) {
            match tracks.iter_mut().find(|t| t.id == p) {
                Some(t) => {
                    t.frames.push(f);
                    t.x.push(x);
                    t.y.push(y);
                }
                None => tracks.push(Track {
                    id: p,
                    frames: vec![f],
                    x: vec![x],
                    y: vec![y],
                }),
            }
        }
        Tracks {
            frame_interval: 0.1,
            tracks,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1.0)
    }

    #[test]
    fn imsd_and_emsd_match_trackpy_on_its_fixtures() {
        // trackpy 0.7: tp.imsd(t, 1, 10, 5) and tp.emsd(t, 1, 10, 5).
        let a = fixture(&[]);
        let parts = per_particle(&a, 5);
        let imsd = [
            [
                15.58333333333333215,
                57.95,
                123.875,
                210.83333333333331439,
                317.625,
            ],
            [
                2.0,
                5.66666666666666696,
                7.625,
                16.91666666666666785,
                25.625,
            ],
        ];
        for (p, want) in parts.iter().zip(imsd) {
            for (got, w) in p.msd.iter().zip(want) {
                assert!(close(*got, w), "{got} vs {w}");
            }
        }
        let n1 = [
            5.14285714285714324,
            3.06122448979591866,
            1.92857142857142860,
        ];
        for (got, w) in weights(&parts[1]).iter().zip(n1) {
            assert!(close(*got, w), "N: {got} vs {w}");
        }
        let e = ensemble(&a, 5);
        let want = [
            9.31410256410256565,
            33.81923076923077076,
            70.22115384615385381,
            121.33333333333332860,
            182.85576923076925482,
        ];
        assert_eq!(e.msd.len(), 5);
        for ((got, w), t) in e.msd.iter().zip(want).zip(&e.lag_time) {
            assert!(close(*got, w), "emsd {got} vs {w}");
            assert!(t > &0.0);
        }
        // Fixture B: the third particle has no pairs at lags 2 and 3; its weights move.
        let b = fixture(&[
            (0, 2, 30.0, 30.0),
            (1, 2, 31.0, 30.0),
            (5, 2, 33.0, 32.0),
            (6, 2, 34.0, 31.0),
        ]);
        let parts = per_particle(&b, 5);
        assert!(parts[2].msd[1].is_nan() && parts[2].msd[2].is_nan());
        assert!(close(parts[2].msd[0], 1.5) && close(parts[2].msd[3], 8.0));
        let e = ensemble(&b, 5);
        let want = [
            6.66945018524125288,
            33.81923076923077076,
            70.22115384615383959,
            82.97611097216189080,
            124.86108090793810277,
        ];
        for (got, w) in e.msd.iter().zip(want) {
            assert!(close(*got, w), "emsd B {got} vs {w}");
        }
        assert_eq!(e.pairs[0], 6 + 4 + 2, "pairs at lag 1");
    }

    #[test]
    fn the_msd_of_active_brownian_particles_is_the_closed_form() {
        // v0 = 0.2 m/s, tau = 0.5 s, 50 fps, 200 particles of 150 tau each.
        let (v0, tau, fps) = (0.2, 0.5, 50.0);
        let data = active_brownian(200, 3750, fps, v0, tau, 7);
        let e = ensemble(&data, 250); // up to 10 tau
        for (t, m) in e.lag_time.iter().zip(&e.msd) {
            if *t >= 0.1 * tau && *t <= 10.0 * tau {
                let want = abp_msd(v0, tau, *t);
                assert!((m / want - 1.0).abs() < 0.05, "t = {t}: {m} vs {want}");
            }
        }
        // The fitted exponents are the closed form's over the same lags: ballistic (2) over
        // the first ten frames (0.04 tau), ~1.3 over the last decade (1 to 10 tau), on the way
        // to diffusive.
        let closed_slope = |from: usize, to: usize| {
            let pts: Vec<(f64, f64)> = (from..=to)
                .map(|m| {
                    let t = m as f64 / fps;
                    (t.ln(), abp_msd(v0, tau, t).ln())
                })
                .collect();
            slope(&pts).unwrap()
        };
        let short = e.short_exponent.unwrap();
        assert!(
            (short - closed_slope(1, 10)).abs() < 0.02,
            "short exponent {short}"
        );
        assert!(short > 1.9, "ballistic: {short}");
        let long = e.long_exponent.unwrap();
        assert!(
            (long - closed_slope(25, 250)).abs() < 0.05,
            "long exponent {long}"
        );
        // D from the slope over the last decade: v0^2 tau / 2 at long times, less the closed
        // form's own curvature there.
        let d = e.diffusion_coefficient.unwrap();
        let closed_d = (abp_msd(v0, tau, 5.0) - abp_msd(v0, tau, 0.5)) / (4.0 * 4.5);
        assert!((d / closed_d - 1.0).abs() < 0.05, "D {d} vs {closed_d}");
    }

    #[test]
    fn gaps_do_not_bias_the_msd() {
        let full = active_brownian(50, 2000, 50.0, 0.2, 0.5, 3);
        let mut gappy = full.clone();
        // Drop every 7th frame of every particle and a block of 100 frames from every third.
        for (k, t) in gappy.tracks.iter_mut().enumerate() {
            let keep: Vec<bool> = t
                .frames
                .iter()
                .map(|&f| f % 7 != 3 && !(k % 3 == 0 && (500..600).contains(&f)))
                .collect();
            let pick = |v: &Vec<f64>| v.iter().zip(&keep).filter(|p| *p.1).map(|p| *p.0).collect();
            t.x = pick(&t.x);
            t.y = pick(&t.y);
            t.frames = t
                .frames
                .iter()
                .zip(&keep)
                .filter(|p| *p.1)
                .map(|p| *p.0)
                .collect();
        }
        let (a, b) = (ensemble(&full, 200), ensemble(&gappy, 200));
        for (x, y) in a.msd.iter().zip(&b.msd) {
            assert!((y / x - 1.0).abs() < 0.05, "{y} vs {x}");
        }
        assert!(b.pairs[0] < a.pairs[0], "fewer pairs with gaps");
    }
}
