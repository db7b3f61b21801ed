//! The passes over the chain, the hot loops of a step: kick-and-drift, the tensions and the
//! implicit stepper's modified tensions. Each is written once as a body the compiler vectorises
//! and compiled twice, for the baseline and for AVX2 (picked at run time); both give the same
//! numbers bit for bit (the same operations in the same order, no fused multiply-adds), and the
//! sums are kept in `LANES` fixed lanes so that their rounding does not depend on the vector
//! width.

use super::{Buffers, LANES};

/// Kick and drift of masses 1..N-1 from `src` into `out`: w += c (tp[i+1] - tp[i]) - g_kick,
/// y += h w.
pub(super) fn kick_and_drift(src: &Buffers, out: &mut Buffers, c: f64, g_kick: f64, h: f64) {
    let n = src.y.len();
    kick_and_drift_slices(
        &src.w[1..n],
        &src.y[1..n],
        &src.tp[1..=n],
        &mut out.w[1..n],
        &mut out.y[1..n],
        [c, g_kick, h],
    )
}

/// [`kick_and_drift`] on slices (as arguments, so the compiler knows they do not overlap):
/// `tp` is one longer than the others.
fn kick_and_drift_slices(
    w: &[f64],
    y: &[f64],
    tp: &[f64],
    wo: &mut [f64],
    yo: &mut [f64],
    k: [f64; 3],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { kick_and_drift_avx2(w, y, tp, wo, yo, k) };
    }
    kick_and_drift_body(w, y, tp, wo, yo, k)
}

/// [`kick_and_drift_body`] compiled for AVX2 (wider vectors, the same operations in the same
/// order, no fused multiply-adds: bit for bit the same numbers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn kick_and_drift_avx2(
    w: &[f64],
    y: &[f64],
    tp: &[f64],
    wo: &mut [f64],
    yo: &mut [f64],
    k: [f64; 3],
) {
    kick_and_drift_body(w, y, tp, wo, yo, k)
}

#[inline(always)]
fn kick_and_drift_body(
    w: &[f64],
    y: &[f64],
    tp: &[f64],
    wo: &mut [f64],
    yo: &mut [f64],
    [c, g_kick, h]: [f64; 3],
) {
    let n = w.len();
    let (y, wo, yo) = (&y[..n], &mut wo[..n], &mut yo[..n]);
    let (tl, tr) = (&tp[..n], &tp[1..=n]);
    for ((((w, y), (tl, tr)), wo), yo) in w
        .iter()
        .zip(y)
        .zip(tl.iter().zip(tr))
        .zip(wo.iter_mut())
        .zip(yo.iter_mut())
    {
        let wn = w + (c * (tr - tl) - g_kick);
        *wo = wn;
        *yo = y + h * wn;
    }
}

/// What the tension pass finds besides the tensions.
#[derive(Debug, Clone, Copy)]
pub(super) struct TensionPass {
    /// Smallest stretch [-].
    pub(super) lambda_min: f64,
    /// Largest change of a tension from the old ones [N].
    pub(super) max_change: f64,
    /// Sums of the heights of masses 1..N-1, mass 1 + k in lane k mod `LANES` [m].
    pub(super) sums: [f64; LANES],
}

impl TensionPass {
    /// Sum of all heights, with the bottom's `y0` [m] (fixed order of the additions).
    pub(super) fn sum_y(&self, y0: f64) -> f64 {
        y0 + (self.sums[0] + self.sums[1]) + (self.sums[2] + self.sums[3])
    }
}

/// Tensions of every spring at heights `y` into `tp` (padded: tp[0] = tp[N] = 0), with the
/// smallest stretch, the largest change from the tensions `old` and the heights' sums; with
/// `STIFF`, also each spring's tangent stiffness into `stiffness` (padded like `tp`; untouched
/// otherwise).
pub(super) fn update_tensions<const STIFF: bool>(
    y: &[f64],
    old: &[f64],
    tp: &mut [f64],
    stiffness: &mut [f64],
    kappa: f64,
    inv_delta: f64,
) -> TensionPass {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { update_tensions_avx2::<STIFF>(y, old, tp, stiffness, kappa, inv_delta) };
    }
    update_tensions_body::<STIFF>(y, old, tp, stiffness, kappa, inv_delta)
}

/// [`update_tensions_body`] compiled for AVX2 (bit for bit the same numbers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn update_tensions_avx2<const STIFF: bool>(
    y: &[f64],
    old: &[f64],
    tp: &mut [f64],
    stiffness: &mut [f64],
    kappa: f64,
    inv_delta: f64,
) -> TensionPass {
    update_tensions_body::<STIFF>(y, old, tp, stiffness, kappa, inv_delta)
}

#[inline(always)]
fn update_tensions_body<const STIFF: bool>(
    y: &[f64],
    old: &[f64],
    tp: &mut [f64],
    stiffness: &mut [f64],
    kappa: f64,
    inv_delta: f64,
) -> TensionPass {
    let n = y.len();
    let kd = kappa * inv_delta;
    let mut lmin = [f64::INFINITY; LANES];
    let mut dmax = [0.0f64; LANES];
    let mut sums = [0.0f64; LANES];
    // The rest of a spring's work once its reciprocal stretch `inv` is known.
    let mut finish = |l: usize, lambda: f64, inv: f64, hi: f64, old: f64, k: &mut f64| {
        let inv2 = inv * inv;
        let tension = kappa * (lambda - inv2);
        if STIFF {
            *k = kd * (1.0 + 2.0 * inv2 * inv);
        }
        lmin[l] = if lambda < lmin[l] { lambda } else { lmin[l] };
        let d = (tension - old).abs();
        dmax[l] = if d > dmax[l] { d } else { dmax[l] };
        sums[l] += hi;
        tension
    };
    let (lo, hi) = (&y[..n - 1], &y[1..n]);
    let old = &old[1..n];
    let t = &mut tp[1..n];
    // Two chunks of LANES springs at a time share one division (the slowest operation here):
    // with p = a b, 1/a = b / p and 1/b = a / p, within 2 ulp.
    const PAIR: usize = 2 * LANES;
    let mut lo_it = lo.chunks_exact(PAIR);
    let mut hi_it = hi.chunks_exact(PAIR);
    let mut old_it = old.chunks_exact(PAIR);
    let mut t_it = t.chunks_exact_mut(PAIR);
    let mut k_it = stiffness[1..n].chunks_exact_mut(PAIR);
    for ((((lo, hi), old), t), k) in (&mut lo_it)
        .zip(&mut hi_it)
        .zip(&mut old_it)
        .zip(&mut t_it)
        .zip(&mut k_it)
    {
        let mut a = [0.0f64; LANES];
        let mut b = [0.0f64; LANES];
        let mut q = [0.0f64; LANES];
        for l in 0..LANES {
            a[l] = (hi[l] - lo[l]) * inv_delta;
            b[l] = (hi[l + LANES] - lo[l + LANES]) * inv_delta;
            q[l] = 1.0 / (a[l] * b[l]);
        }
        for l in 0..LANES {
            t[l] = finish(l, a[l], q[l] * b[l], hi[l], old[l], &mut k[l]);
        }
        for l in 0..LANES {
            t[l + LANES] = finish(
                l,
                b[l],
                q[l] * a[l],
                hi[l + LANES],
                old[l + LANES],
                &mut k[l + LANES],
            );
        }
    }
    let rest = lo_it
        .remainder()
        .iter()
        .zip(hi_it.remainder())
        .zip(old_it.remainder())
        .zip(t_it.into_remainder())
        .zip(k_it.into_remainder());
    for (l, ((((lo, hi), old), t), k)) in rest.enumerate() {
        let lambda = (hi - lo) * inv_delta;
        *t = finish(l % LANES, lambda, 1.0 / lambda, *hi, *old, k);
    }
    tp[0] = 0.0;
    tp[n] = 0.0;
    TensionPass {
        lambda_min: lmin[0].min(lmin[1]).min(lmin[2].min(lmin[3])),
        max_change: dmax[0].max(dmax[1]).max(dmax[2].max(dmax[3])),
        sums,
    }
}

/// The implicit stepper's modified forces (Takahashi and Imada's modified potential
/// V - h^2/24 sum |grad_i V|^2 / m, which makes kick-drift-kick fourth order in the phase of
/// the chain's vibrations): each spring's tension t_j corrected by c2 k_j m (a_{j+1} - a_j),
/// c2 = h^2 / (12 m), k_j the spring's tangent stiffness and a the masses' accelerations, whose
/// differences are second differences of the tensions. `raw` holds the uncorrected tensions
/// padded like `tp`, with raw[0] the force below the bottom mass written as a tension; the
/// corrected ones go into `tp`.
pub(super) fn modify_tensions(raw: &[f64], stiffness: &[f64], tp: &mut [f64], c2: f64) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { modify_tensions_avx2(raw, stiffness, tp, c2) };
    }
    modify_tensions_body(raw, stiffness, tp, c2)
}

/// [`modify_tensions_body`] compiled for AVX2 (bit for bit the same numbers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn modify_tensions_avx2(raw: &[f64], stiffness: &[f64], tp: &mut [f64], c2: f64) {
    modify_tensions_body(raw, stiffness, tp, c2)
}

#[inline(always)]
fn modify_tensions_body(raw: &[f64], stiffness: &[f64], tp: &mut [f64], c2: f64) {
    let n = tp.len() - 1;
    let springs = n - 1;
    let below = &raw[..springs];
    let here = &raw[1..=springs];
    let above = &raw[2..springs + 2];
    let k = &stiffness[1..=springs];
    let t = &mut tp[1..=springs];
    for (((t, c), (a, b)), k) in t.iter_mut().zip(here).zip(above.iter().zip(below)).zip(k) {
        *t = c + c2 * k * ((a - c) - (c - b));
    }
    tp[0] = 0.0;
    tp[n] = 0.0;
}
