//! The hot plate's energy injection against the cold loss, and where they cross.

use serde::Serialize;

use super::RestitutionCurve;
use super::restitution::log_bins;

/// One bounce of a hot sequence and the energy it gained (Supplementary eq. 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InjectionPoint {
    /// Drop height of the bounce, `H_i` [m].
    pub drop_height: f64,
    /// Apex height after the bounce, `H_{i+1}` [m].
    pub next_height: f64,
    /// Energy injected by the hot plate, `M g (H_{i+1} - eps(H_i)^2 H_i)` [J].
    pub energy_injection: f64,
    /// Energy a cold bounce from the same height loses, `M g H_i (1 - eps(H_i)^2)` [J].
    pub energy_loss: f64,
}

/// The energy injected in each bounce of a hot sequence of consecutive apex heights
/// `hot_heights` [m] (Supplementary eq. 3), with the cold restitution `curve`, mass `mass` [kg]
/// and gravity `g` [m/s^2]. One point per consecutive pair (none for fewer than two heights).
pub fn energy_injection(
    hot_heights: &[f64],
    curve: &RestitutionCurve,
    mass: f64,
    g: f64,
) -> Vec<InjectionPoint> {
    let pairs: Vec<(f64, f64)> = hot_heights.windows(2).map(|w| (w[0], w[1])).collect();
    energy_injection_pairs(&pairs, curve, mass, g)
}

/// As [`energy_injection`], from pairs `(H_i, H_{i+1})` [m] (e.g. gathered from several hot
/// sequences).
pub fn energy_injection_pairs(
    pairs: &[(f64, f64)],
    curve: &RestitutionCurve,
    mass: f64,
    g: f64,
) -> Vec<InjectionPoint> {
    pairs
        .iter()
        .map(|&(h0, h1)| {
            let e = curve.eps(h0);
            InjectionPoint {
                drop_height: h0,
                next_height: h1,
                energy_injection: mass * g * (h1 - e * e * h0),
                energy_loss: mass * g * h0 * (1.0 - e * e),
            }
        })
        .collect()
}

/// The injected energy binned logarithmically in drop height, `bins_per_decade` bins per
/// decade (the same bins as [`RestitutionCurve`]): (geometric mean drop height [m], mean
/// injected energy [J]) for each non-empty bin, by increasing height.
///
/// Points with a non-positive or non-finite drop height or a non-finite energy are skipped;
/// empty for a non-positive or non-finite `bins_per_decade`.
pub fn binned_injection(points: &[InjectionPoint], bins_per_decade: f64) -> Vec<(f64, f64)> {
    log_bins(
        points.iter().map(|p| (p.drop_height, p.energy_injection)),
        bins_per_decade,
    )
    .into_iter()
    .map(|(h, e, _)| (h, e))
    .collect()
}

/// The lowest drop height [m] at which the injected energy falls below the cold loss: the
/// points are binned with [`binned_injection`], and in order of height the first pair of
/// consecutive bins at which `E_inj(H) - M g H (1 - eps(H)^2)` changes from positive to
/// non-positive is interpolated linearly in `H` to its zero. `mass` [kg], `g` [m/s^2].
///
/// `None` if there is no such change (e.g. injection exceeds loss everywhere, or never does).
pub fn intersection(
    points: &[InjectionPoint],
    curve: &RestitutionCurve,
    mass: f64,
    g: f64,
    bins_per_decade: f64,
) -> Option<f64> {
    let binned = binned_injection(points, bins_per_decade);
    let diff: Vec<(f64, f64)> = binned
        .iter()
        .map(|&(h, e)| (h, e - curve.energy_loss(h, mass, g)))
        .collect();
    diff.windows(2).find_map(|w| {
        let ((h0, d0), (h1, d1)) = (w[0], w[1]);
        (d0 > 0.0 && d1 <= 0.0).then(|| h0 + (h1 - h0) * d0 / (d0 - d1))
    })
}
