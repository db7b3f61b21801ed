//! The cold plate's restitution curve, binned logarithmically in the drop height.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::grid::log_space;

/// One logarithmic bin of values keyed by height.
struct Bin {
    /// Sum of `ln H`.
    log_sum: f64,
    /// Sum of the values.
    value_sum: f64,
    /// Number of entries.
    count: usize,
}

/// Bins `(H [m], value)` points logarithmically in `H` (bins anchored to decades, `b` per
/// decade) and returns, for each non-empty bin in order of height, (geometric mean of `H`,
/// mean value, count). Points with non-positive or non-finite `H` or non-finite values are
/// skipped; nothing is returned for a non-positive or non-finite `bins_per_decade`.
pub(super) fn log_bins(
    points: impl IntoIterator<Item = (f64, f64)>,
    bins_per_decade: f64,
) -> Vec<(f64, f64, usize)> {
    if !(bins_per_decade.is_finite() && bins_per_decade > 0.0) {
        return Vec::new();
    }
    let mut bins: std::collections::BTreeMap<i64, Bin> = std::collections::BTreeMap::new();
    for (h, v) in points {
        if !(h.is_finite() && h > 0.0 && v.is_finite()) {
            continue;
        }
        let key = (h.log10() * bins_per_decade).floor() as i64;
        let bin = bins.entry(key).or_insert(Bin {
            log_sum: 0.0,
            value_sum: 0.0,
            count: 0,
        });
        bin.log_sum += h.ln();
        bin.value_sum += v;
        bin.count += 1;
    }
    bins.values()
        .map(|b| {
            let n = b.count as f64;
            ((b.log_sum / n).exp(), b.value_sum / n, b.count)
        })
        .collect()
}

/// Interpolates `ys` over `xs` (sorted, increasing, non-empty) at `x`, linearly in `ln x`, with
/// constant extrapolation outside `[xs[0], xs[last]]`.
fn interpolate_log(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if x.is_nan() || xs.is_empty() {
        return f64::NAN;
    }
    let last = xs.len() - 1;
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[last] {
        return ys[last];
    }
    // First index with xs[k] > x; 1 <= k <= last.
    let k = xs.partition_point(|&xk| xk <= x);
    let (x0, x1) = (xs[k - 1].ln(), xs[k].ln());
    let s = (x.ln() - x0) / (x1 - x0);
    ys[k - 1] + s * (ys[k] - ys[k - 1])
}

/// The coefficient of restitution as a function of drop height, `eps(H)`, measured on a cold
/// plate (Supp. Fig. 4): `eps_i = sqrt(H_{i+1} / H_i)` binned logarithmically in `H_i`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RestitutionCurve {
    /// Geometric mean of the drop heights `H_i` in each non-empty bin, increasing [m].
    pub heights: Vec<f64>,
    /// Mean coefficient of restitution `eps_i = sqrt(H_{i+1} / H_i)` in each bin
    /// [dimensionless].
    pub eps: Vec<f64>,
    /// Number of bounces (pairs `(H_i, H_{i+1})`) in each bin.
    pub counts: Vec<usize>,
}

impl RestitutionCurve {
    /// The curve from one sequence of consecutive apex heights `H_1, H_2, ...` [m] (e.g.
    /// [`flight_heights`]), with `bins_per_decade` logarithmic bins per decade of height.
    ///
    /// Errors for fewer than two heights, a non-positive or non-finite height, or a
    /// non-positive or non-finite `bins_per_decade`.
    pub fn from_heights(heights: &[f64], bins_per_decade: f64) -> Result<Self> {
        Self::from_sequences(&[heights], bins_per_decade)
    }

    /// The curve from several sequences of consecutive apex heights [m] (e.g. several cold
    /// drops); pairs are formed within each sequence only.
    ///
    /// Errors as [`RestitutionCurve::from_heights`], for fewer than two heights in all.
    pub fn from_sequences(sequences: &[&[f64]], bins_per_decade: f64) -> Result<Self> {
        let pairs: Vec<(f64, f64)> = sequences
            .iter()
            .flat_map(|s| s.windows(2).map(|w| (w[0], w[1])))
            .collect();
        Self::from_pairs(&pairs, bins_per_decade)
    }

    /// The curve from pairs `(H_i, H_{i+1})` of a drop height and the next apex height [m].
    ///
    /// Errors for no pairs, a non-positive or non-finite height, or a non-positive or
    /// non-finite `bins_per_decade`.
    pub(crate) fn from_pairs(pairs: &[(f64, f64)], bins_per_decade: f64) -> Result<Self> {
        if !(bins_per_decade.is_finite() && bins_per_decade > 0.0) {
            return Err(Error::invalid(
                "bins per decade",
                bins_per_decade,
                "a positive finite number",
            ));
        }
        if pairs.is_empty() {
            return Err(Error::invalid(
                "restitution heights",
                "no pair of consecutive heights",
                "at least two consecutive apex heights (one bounce)",
            ));
        }
        for (i, &(h0, h1)) in pairs.iter().enumerate() {
            for (h, which) in [(h0, "drop height"), (h1, "next height")] {
                if !(h.is_finite() && h > 0.0) {
                    return Err(Error::invalid(
                        &format!("restitution {which} of bounce {}", i + 1),
                        h,
                        "a positive finite height in metres",
                    ));
                }
            }
        }
        let bins = log_bins(
            pairs.iter().map(|&(h0, h1)| (h0, (h1 / h0).sqrt())),
            bins_per_decade,
        );
        Ok(RestitutionCurve {
            heights: bins.iter().map(|b| b.0).collect(),
            eps: bins.iter().map(|b| b.1).collect(),
            counts: bins.iter().map(|b| b.2).collect(),
        })
    }

    /// The coefficient of restitution at drop height `h` [m]: linear in `log h` between the
    /// binned points, constant outside their range (also for `h <= 0`); NaN for NaN `h`.
    pub fn eps(&self, h: f64) -> f64 {
        interpolate_log(&self.heights, &self.eps, h)
    }

    /// The energy a cold bounce from drop height `h` [m] loses, `M g h (1 - eps(h)^2)` [J], for
    /// a sphere of mass `mass` [kg] under gravity `g` [m/s^2].
    pub fn energy_loss(&self, h: f64, mass: f64, g: f64) -> f64 {
        let e = self.eps(h);
        mass * g * h * (1.0 - e * e)
    }

    /// The loss curve of Fig. 2c: (H [m], [`RestitutionCurve::energy_loss`] [J]) at `points`
    /// heights log-spaced from `from` to `to` [m] (a single point if `to <= from`).
    pub fn loss_curve(
        &self,
        from: f64,
        to: f64,
        points: usize,
        mass: f64,
        g: f64,
    ) -> Result<Vec<(f64, f64)>> {
        Ok(log_space(from, to.max(from * 1.01), points)?
            .into_iter()
            .map(|h| (h, self.energy_loss(h, mass, g)))
            .collect())
    }
}
