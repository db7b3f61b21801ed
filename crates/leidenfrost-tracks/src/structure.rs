//! Structure of the spheres' positions frame by frame, and the correlation of their velocities:
//! the static structure factor S(k), the bond-orientational order ψ₆ (per sphere, its global
//! mean and its correlation g₆(r)), the cluster-size distribution at a contact distance, the
//! number fluctuations ΔN against ⟨N⟩ over sub-boxes, the spatial velocity correlation C_vv(r)
//! and the polar order. Each frame is computed alone (in parallel); the results are pooled over
//! up to `frames` frames evenly spaced through the dataset (static quantities: frames close in
//! time are not independent anyway).
//!
//! Conventions:
//! - S(k) = |Σ_j e^{-i k·r_j} - N F(k)|² / N, with F(k) = (1/A) ∫_region e^{-i k·r} the
//!   transform of a uniform density over the region (the finite box's own peak at k = 0 and its
//!   side lobes subtracted: an ideal gas gives 1 - |F|² ≈ 1 at every k). The wavevectors are the
//!   reciprocal lattice of the region's bounding rectangle, k = 2π (n / L_x, m / L_y) (for a
//!   rectangle F vanishes there exactly), half of them (S(-k) = S(k)), pooled in bins of |k| of
//!   equal width from 0 to `k_max`; when the lattice up to `k_max` is larger than
//!   [`MAX_WAVEVECTORS`], every s-th vector along each axis (the bins then average a regular
//!   subset, as freud averages a random one). This is freud's `StaticStructureFactorDirect` for a periodic
//!   box; for an open region it is the fluctuation part of the same sum.
//! - ψ₆ of sphere j: (1/6) Σ e^{6iθ_jl} over its six nearest neighbours l, at any distance
//!   (freud's `Hexatic` with `num_neighbors = 6`); the global order is |(1/N) Σ_j ψ₆_j| per frame
//!   (1 on a perfect lattice, ~N^-1/2 without order); g₆(r) = Re <ψ₆_j ψ₆_l*> over pairs in each
//!   bin of distance (the g(r) bins), per pair (freud's `CorrelationFunction`).
//! - Clusters: spheres joined when their centres are closer than the contact distance
//!   (transitively); the size distribution counts clusters of each size, singletons included.
//! - ΔN: the region's largest inscribed axis-aligned square (the rectangle itself) cut into q × q
//!   boxes for q = 2, 3, 4, 6, 8, 12, ... while a box is at least a diameter wide; ⟨N⟩ and ΔN are
//!   the mean and standard deviation of the count over boxes and frames. The exponent is the
//!   least-squares slope of ln ΔN against ln ⟨N⟩ over boxes of at most 1/16 of the square (where
//!   the fixed total biases a Poisson slope by less than 0.03) holding ⟨N⟩ >= 1; 1/2 for a
//!   Poisson gas, more for giant number fluctuations.
//! - C_vv(r) = <v_i · v_j>_pairs at r / <|v|²>, velocities by finite differences to the next
//!   frame (spheres present in both), pairs in the g(r) bins; polar order |Σ v_i / |v_i|| / N per
//!   frame, averaged over frames.

use crate::pairs::{Frame, Region, near_pairs};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// Options of the structure statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StructureOptions {
    /// Sphere diameter [m] (the smallest sub-box for ΔN).
    pub diameter: f64,
    /// Largest |k| of S(k) [1/m].
    pub k_max: f64,
    /// Bins of |k| [-].
    pub k_bins: usize,
    /// Largest distance of g₆(r) and C_vv(r) [m] (g(r)'s cutoff).
    pub cutoff: f64,
    /// Their bin width [m] (g(r)'s).
    pub bin: f64,
    /// Centres closer than this are in one cluster [m].
    pub cluster_distance: f64,
    /// Most frames used [-].
    pub frames: usize,
}

/// S(k), radially binned.
#[derive(Debug, Clone, Serialize)]
pub struct StructureFactor {
    /// Bin centres of |k| [1/m].
    pub k: Vec<f64>,
    /// S(k) [-]; NaN in bins holding no wavevector of the lattice.
    pub s: Vec<f64>,
    /// Wavevectors in each bin (per frame) [-].
    pub wavevectors: Vec<u64>,
}

/// Bond-orientational order.
#[derive(Debug, Clone, Serialize)]
pub struct Hexatic {
    /// |(1/N) Σ ψ₆_j|, averaged over frames [-].
    pub global: f64,
    /// <|ψ₆_j|> over spheres and frames [-].
    pub local_mean: f64,
    /// Bin centres of g₆ [m].
    pub r: Vec<f64>,
    /// g₆(r) [-]; NaN in bins without pairs.
    pub g6: Vec<f64>,
}

/// Cluster sizes.
#[derive(Debug, Clone, Serialize)]
pub struct Clusters {
    /// The contact distance [m].
    pub distance: f64,
    /// Sizes 1, 2, ... to the largest seen [-].
    pub size: Vec<usize>,
    /// Share of clusters of each size [-] (sums to 1).
    pub fraction: Vec<f64>,
    /// Mean size of the cluster a sphere is in, Σ s² n(s) / Σ s n(s) [-] (1: no clusters).
    pub mean_size: f64,
    /// Largest cluster's share of the spheres, averaged over frames [-].
    pub largest_fraction: f64,
}

/// Number fluctuations over sub-boxes.
#[derive(Debug, Clone, Serialize)]
pub struct NumberFluctuations {
    /// Side of the boxes [m].
    pub box_side: Vec<f64>,
    /// ⟨N⟩ [-].
    pub mean: Vec<f64>,
    /// ΔN [-].
    pub std: Vec<f64>,
    /// Slope of ln ΔN against ln ⟨N⟩ [-] (1/2 for a Poisson gas); `None` with fewer than two
    /// boxes in the fitted range.
    pub exponent: Option<f64>,
}

/// Velocity correlations in space.
#[derive(Debug, Clone, Serialize)]
pub struct VelocityCorrelation {
    /// Bin centres [m].
    pub r: Vec<f64>,
    /// C_vv(r) [-] (1: every sphere moving alike; 0: independent); NaN without pairs.
    pub cvv: Vec<f64>,
    /// Polar order |Σ v̂| / N, averaged over frames [-].
    pub polar_order: f64,
}

/// Every structure statistic.
#[derive(Debug, Clone, Serialize)]
pub struct Structure {
    /// Frames used [-].
    pub frames: usize,
    /// S(k).
    pub structure_factor: StructureFactor,
    /// ψ₆ and g₆(r).
    pub hexatic: Hexatic,
    /// Cluster sizes.
    pub clusters: Clusters,
    /// ΔN against ⟨N⟩.
    pub number_fluctuations: NumberFluctuations,
    /// C_vv(r) and polar order.
    pub velocity: VelocityCorrelation,
}

/// Most wavevectors of S(k) per frame (the rectangle of lattice vectors summed over) [-].
pub const MAX_WAVEVECTORS: usize = 25_000;

/// J₁(x) (Numerical Recipes' rational approximations, absolute error below 1e-7).
pub fn bessel_j1(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 8.0 {
        let y = x * x;
        let a = x
            * (72362614232.0
                + y * (-7895059235.0
                    + y * (242396853.1
                        + y * (-2972611.439 + y * (15704.48260 + y * (-30.16036606))))));
        let b = 144725228442.0
            + y * (2300535178.0 + y * (18583304.74 + y * (99447.43394 + y * (376.9991397 + y))));
        a / b
    } else {
        let z = 8.0 / ax;
        let y = z * z;
        let xx = ax - 0.75 * PI;
        let a = 1.0
            + y * (0.183105e-2
                + y * (-0.3516396496e-4 + y * (0.2457520174e-5 + y * (-0.240337019e-6))));
        let b = 0.04687499995
            + y * (-0.2002690873e-3
                + y * (0.8449199096e-5 + y * (-0.88228987e-6 + y * 0.105787412e-6)));
        let r = (std::f64::consts::FRAC_2_PI / ax).sqrt() * (xx.cos() * a - z * xx.sin() * b);
        if x < 0.0 { -r } else { r }
    }
}

/// The region's bounding rectangle (x0, y0, Lx, Ly) [m].
fn bounds(region: &Region) -> (f64, f64, f64, f64) {
    match *region {
        Region::Rect { x0, x1, y0, y1, .. } => (x0, y0, x1 - x0, y1 - y0),
        Region::Disc { radius, .. } => (-radius, -radius, 2.0 * radius, 2.0 * radius),
    }
}

/// F(k) of the region (the mean of e^{-i k·r} over a uniform density in it), (re, im).
fn region_transform(region: &Region, kx: f64, ky: f64) -> (f64, f64) {
    let sinc = |u: f64| if u.abs() < 1e-12 { 1.0 } else { u.sin() / u };
    let (amp, cx, cy) = match *region {
        Region::Rect { x0, x1, y0, y1, .. } => (
            sinc(0.5 * kx * (x1 - x0)) * sinc(0.5 * ky * (y1 - y0)),
            0.5 * (x0 + x1),
            0.5 * (y0 + y1),
        ),
        Region::Disc { radius, .. } => {
            let u = kx.hypot(ky) * radius;
            (
                if u < 1e-12 {
                    1.0
                } else {
                    2.0 * bessel_j1(u) / u
                },
                0.0,
                0.0,
            )
        }
    };
    let phase = -(kx * cx + ky * cy);
    (amp * phase.cos(), amp * phase.sin())
}

/// One frame's S(k) per bin of |k| (width `k_max / bins` from 0): (Σ S over the bin's
/// wavevectors, wavevectors), as the module says.
pub fn structure_factor_frame(
    pts: &[(f64, f64)],
    region: &Region,
    k_max: f64,
    bins: usize,
) -> Vec<(f64, u64)> {
    let (_, _, lx, ly) = bounds(region);
    let (mut dkx, mut dky) = (2.0 * PI / lx, 2.0 * PI / ly);
    let (mut mx, mut my) = ((k_max / dkx).floor() as i64, (k_max / dky).floor() as i64);
    // Every s-th lattice vector along each axis, s the smallest that keeps the rectangle of
    // them under MAX_WAVEVECTORS (still lattice vectors: F stays 0 on a rectangle's).
    let lattice = |a: i64, b: i64| ((2 * a + 1) * (b + 1)) as f64;
    let s = (lattice(mx, my) / MAX_WAVEVECTORS as f64)
        .sqrt()
        .ceil()
        .max(1.0);
    if s > 1.0 {
        dkx *= s;
        dky *= s;
        mx = (k_max / dkx).floor() as i64;
        my = (k_max / dky).floor() as i64;
    }
    let width = k_max / bins as f64;
    let n = pts.len();
    let mut out = vec![(0.0, 0u64); bins];
    if n == 0 || mx < 0 || my < 0 {
        return out;
    }
    let nx = (2 * mx + 1) as usize;
    let ny = (my + 1) as usize;
    // ρ(k) = Σ_j e^{-i k·r_j} over the half lattice m >= 0, by products of per-axis phases
    // (each built by recurrence from one exponential), row by row in m.
    let mut rho = vec![(0.0f64, 0.0f64); nx * ny];
    let mut ex = vec![(0.0f64, 0.0f64); nx];
    let mut ey = vec![(0.0f64, 0.0f64); ny];
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    for &(x, y) in pts {
        let step_x = ((-dkx * x).cos(), (-dkx * x).sin());
        let step_y = ((-dky * y).cos(), (-dky * y).sin());
        ex[mx as usize] = (1.0, 0.0);
        for i in 1..=mx as usize {
            ex[mx as usize + i] = mul(ex[mx as usize + i - 1], step_x);
            let p = ex[mx as usize + i];
            ex[mx as usize - i] = (p.0, -p.1);
        }
        ey[0] = (1.0, 0.0);
        for j in 1..ny {
            ey[j] = mul(ey[j - 1], step_y);
        }
        for (j, &b) in ey.iter().enumerate() {
            let row = &mut rho[j * nx..(j + 1) * nx];
            for (r, &a) in row.iter_mut().zip(&ex) {
                r.0 += a.0 * b.0 - a.1 * b.1;
                r.1 += a.0 * b.1 + a.1 * b.0;
            }
        }
    }
    for j in 0..ny {
        for i in 0..nx {
            let (nn, mm) = (i as i64 - mx, j as i64);
            if mm == 0 && nn <= 0 {
                continue; // k = 0 and the mirror half of the m = 0 row
            }
            let (kx, ky) = (nn as f64 * dkx, mm as f64 * dky);
            let k = kx.hypot(ky);
            if k >= k_max {
                continue;
            }
            let f = region_transform(region, kx, ky);
            let r = rho[j * nx + i];
            let (re, im) = (r.0 - n as f64 * f.0, r.1 - n as f64 * f.1);
            let b = ((k / width) as usize).min(bins - 1);
            out[b].0 += (re * re + im * im) / n as f64;
            out[b].1 += 1;
        }
    }
    out
}

/// A dense cell grid over the points' bounding box, for nearest-neighbour searches.
struct Grid {
    x0: f64,
    y0: f64,
    cell: f64,
    nx: i64,
    ny: i64,
    cells: Vec<Vec<usize>>,
}

impl Grid {
    fn new(pts: &[(f64, f64)], cell: f64) -> Grid {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        let nx = (((x1 - x0) / cell).floor() as i64 + 1).clamp(1, 1 << 15);
        let ny = (((y1 - y0) / cell).floor() as i64 + 1).clamp(1, 1 << 15);
        let mut cells = vec![Vec::new(); (nx * ny) as usize];
        let mut g = Grid {
            x0,
            y0,
            cell,
            nx,
            ny,
            cells: Vec::new(),
        };
        for (i, &p) in pts.iter().enumerate() {
            let (cx, cy) = g.key(p);
            cells[(cy * nx + cx) as usize].push(i);
        }
        g.cells = cells;
        g
    }

    fn key(&self, (x, y): (f64, f64)) -> (i64, i64) {
        (
            (((x - self.x0) / self.cell).floor() as i64).clamp(0, self.nx - 1),
            (((y - self.y0) / self.cell).floor() as i64).clamp(0, self.ny - 1),
        )
    }

    /// The `k` nearest other points of point `i` (index, squared distance), nearest first.
    fn nearest(&self, pts: &[(f64, f64)], i: usize, k: usize) -> Vec<(usize, f64)> {
        let p = pts[i];
        let (cx, cy) = self.key(p);
        let mut found: Vec<(usize, f64)> = Vec::new();
        let mut ring = 0i64;
        loop {
            // The cells at Chebyshev distance `ring` from the point's.
            for dy in -ring..=ring {
                for dx in -ring..=ring {
                    if dx.abs() != ring && dy.abs() != ring {
                        continue;
                    }
                    let (x, y) = (cx + dx, cy + dy);
                    if x < 0 || y < 0 || x >= self.nx || y >= self.ny {
                        continue;
                    }
                    for &j in &self.cells[(y * self.nx + x) as usize] {
                        if j != i {
                            let d2 = (pts[j].0 - p.0).powi(2) + (pts[j].1 - p.1).powi(2);
                            found.push((j, d2));
                        }
                    }
                }
            }
            // Points beyond this ring of cells are at least `ring` cells away.
            if found.len() >= k {
                found.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                let reach = ring as f64 * self.cell;
                if found[k - 1].1 <= reach * reach {
                    found.truncate(k);
                    return found;
                }
            }
            if ring > self.nx.max(self.ny) {
                found.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                found.truncate(k);
                return found;
            }
            ring += 1;
        }
    }
}

/// ψ₆ of every point (re, im), from its six nearest neighbours.
pub fn psi6(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if pts.len() < 7 {
        return vec![(f64::NAN, f64::NAN); pts.len()];
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let n = pts.len() as f64;
    // About two points per cell (on a line of points, two per cell along it).
    let cell = (2.0 * (x1 - x0) * (y1 - y0) / n)
        .sqrt()
        .max(2.0 * (x1 - x0).max(y1 - y0) / n)
        .max(1e-12);
    let grid = Grid::new(pts, cell);
    (0..pts.len())
        .map(|i| {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, _) in grid.nearest(pts, i, 6) {
                let th = 6.0 * (pts[j].1 - pts[i].1).atan2(pts[j].0 - pts[i].0);
                re += th.cos();
                im += th.sin();
            }
            (re / 6.0, im / 6.0)
        })
        .collect()
}

/// Cluster sizes of `pts` joined below `distance` [m] (union-find), one size per cluster.
pub fn cluster_sizes(pts: &[(f64, f64)], distance: f64) -> Vec<usize> {
    let n = pts.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    near_pairs(pts, distance, |i, j, _| {
        if i < j {
            let (a, b) = (root(&mut parent, i), root(&mut parent, j));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    });
    let mut size = vec![0usize; n];
    for i in 0..n {
        let r = root(&mut parent, i);
        size[r] += 1;
    }
    size.into_iter().filter(|&s| s > 0).collect()
}

/// The number of boxes per side used for ΔN: 2, 3, 4, 6, 8, 12, 16, ... while a box is at
/// least `diameter` wide.
fn box_counts(side: f64, diameter: f64) -> Vec<usize> {
    let mut out = Vec::new();
    let mut q = 2usize;
    while side / q as f64 >= diameter && q <= 4096 {
        out.push(q);
        q = if q.is_power_of_two() {
            q + q / 2
        } else {
            q / 3 * 4
        };
    }
    out
}

/// The square sub-boxes' square: (x0, y0, side).
fn counting_square(region: &Region) -> (f64, f64, f64) {
    match *region {
        Region::Rect { x0, x1, y0, y1, .. } => {
            let side = (x1 - x0).min(y1 - y0);
            (
                0.5 * (x0 + x1) - 0.5 * side,
                0.5 * (y0 + y1) - 0.5 * side,
                side,
            )
        }
        Region::Disc { radius, .. } => {
            let side = radius * std::f64::consts::SQRT_2;
            (-0.5 * side, -0.5 * side, side)
        }
    }
}

/// Per frame: counts per box for each q (sums of N and N², boxes).
fn count_boxes(pts: &[(f64, f64)], square: (f64, f64, f64), qs: &[usize]) -> Vec<(f64, f64, u64)> {
    let (x0, y0, side) = square;
    qs.iter()
        .map(|&q| {
            let mut c = vec![0u32; q * q];
            let w = side / q as f64;
            for &(x, y) in pts {
                let (u, v) = ((x - x0) / w, (y - y0) / w);
                if u >= 0.0 && v >= 0.0 && u < q as f64 && v < q as f64 {
                    c[v as usize * q + u as usize] += 1;
                }
            }
            let s: f64 = c.iter().map(|&n| n as f64).sum();
            let s2: f64 = c.iter().map(|&n| (n as f64).powi(2)).sum();
            (s, s2, (q * q) as u64)
        })
        .collect()
}

/// ΔN against ⟨N⟩ pooled from per-frame sums, with the exponent fitted as the module says.
pub fn number_fluctuations(
    sums: &[(f64, f64, u64)],
    qs: &[usize],
    side: f64,
) -> NumberFluctuations {
    let mut out = NumberFluctuations {
        box_side: Vec::new(),
        mean: Vec::new(),
        std: Vec::new(),
        exponent: None,
    };
    let mut fit = Vec::new();
    for (&(s, s2, boxes), &q) in sums.iter().zip(qs) {
        if boxes == 0 {
            continue;
        }
        let mean = s / boxes as f64;
        let var = (s2 / boxes as f64 - mean * mean).max(0.0);
        out.box_side.push(side / q as f64);
        out.mean.push(mean);
        out.std.push(var.sqrt());
        if q >= 4 && mean >= 1.0 && var > 0.0 {
            fit.push((mean.ln(), 0.5 * var.ln()));
        }
    }
    out.exponent = crate::msd::slope(&fit);
    out
}

/// One frame's velocities: positions and velocities of the spheres present in it and the next.
pub struct FrameVelocities {
    /// Positions [m].
    pub points: Vec<(f64, f64)>,
    /// Velocities [m/s].
    pub velocities: Vec<(f64, f64)>,
}

/// The velocities of frame `a` from it to frame `b` (the next frame), by track index.
pub fn frame_velocities(
    a: &Frame,
    b: &Frame,
    frame_interval: f64,
    slot: &mut Vec<usize>,
) -> FrameVelocities {
    let max = a
        .ids
        .iter()
        .chain(&b.ids)
        .copied()
        .max()
        .map_or(0, |m| m + 1);
    if slot.len() < max {
        slot.resize(max, usize::MAX);
    }
    for (k, &i) in b.ids.iter().enumerate() {
        slot[i] = k;
    }
    let mut out = FrameVelocities {
        points: Vec::new(),
        velocities: Vec::new(),
    };
    for (k, &i) in a.ids.iter().enumerate() {
        let s = slot[i];
        if s != usize::MAX {
            let (p, q) = (a.points[k], b.points[s]);
            out.points.push(p);
            out.velocities
                .push(((q.0 - p.0) / frame_interval, (q.1 - p.1) / frame_interval));
        }
    }
    for &i in &b.ids {
        slot[i] = usize::MAX;
    }
    out
}

/// Per-frame sums, added over frames.
#[derive(Clone)]
struct Sums {
    frames: usize,
    sk: Vec<(f64, u64)>,
    psi_global: f64,
    psi_local: (f64, u64),
    g6: Vec<(f64, u64)>,
    clusters: Vec<u64>,
    largest: f64,
    boxes: Vec<(f64, f64, u64)>,
    cvv: Vec<(f64, u64)>,
    v2: (f64, u64),
    polar: (f64, u64),
}

impl Sums {
    fn zero(k_bins: usize, r_bins: usize, qs: usize) -> Sums {
        Sums {
            frames: 0,
            sk: vec![(0.0, 0); k_bins],
            psi_global: 0.0,
            psi_local: (0.0, 0),
            g6: vec![(0.0, 0); r_bins],
            clusters: Vec::new(),
            largest: 0.0,
            boxes: vec![(0.0, 0.0, 0); qs],
            cvv: vec![(0.0, 0); r_bins],
            v2: (0.0, 0),
            polar: (0.0, 0),
        }
    }

    fn add(mut self, o: Sums) -> Sums {
        let pair = |a: &mut Vec<(f64, u64)>, b: Vec<(f64, u64)>| {
            for (x, y) in a.iter_mut().zip(b) {
                x.0 += y.0;
                x.1 += y.1;
            }
        };
        self.frames += o.frames;
        pair(&mut self.sk, o.sk);
        self.psi_global += o.psi_global;
        self.psi_local.0 += o.psi_local.0;
        self.psi_local.1 += o.psi_local.1;
        pair(&mut self.g6, o.g6);
        if self.clusters.len() < o.clusters.len() {
            self.clusters.resize(o.clusters.len(), 0);
        }
        for (a, b) in self.clusters.iter_mut().zip(o.clusters) {
            *a += b;
        }
        self.largest += o.largest;
        for (a, b) in self.boxes.iter_mut().zip(o.boxes) {
            a.0 += b.0;
            a.1 += b.1;
            a.2 += b.2;
        }
        pair(&mut self.cvv, o.cvv);
        self.v2.0 += o.v2.0;
        self.v2.1 += o.v2.1;
        self.polar.0 += o.polar.0;
        self.polar.1 += o.polar.1;
        self
    }
}

impl Sums {
    /// Adds a frame's bond order ψ₆ (global and local) and its correlation g₆ over pairs
    /// within the cutoff.
    fn add_hexatic(&mut self, pts: &[(f64, f64)], o: &StructureOptions, r_bins: usize) {
        let psi = psi6(pts);
        let (mut gre, mut gim, mut loc, mut m) = (0.0, 0.0, 0.0, 0u64);
        for p in &psi {
            if p.0.is_finite() {
                gre += p.0;
                gim += p.1;
                loc += p.0.hypot(p.1);
                m += 1;
            }
        }
        if m > 0 {
            self.psi_global = gre.hypot(gim) / m as f64;
            self.psi_local = (loc, m);
            near_pairs(pts, o.cutoff, |i, j, d| {
                if i < j && psi[i].0.is_finite() && psi[j].0.is_finite() {
                    let b = ((d / o.bin) as usize).min(r_bins - 1);
                    self.g6[b].0 += psi[i].0 * psi[j].0 + psi[i].1 * psi[j].1;
                    self.g6[b].1 += 1;
                }
            });
        }
    }

    /// Adds a frame's cluster sizes (neighbours within `distance` [m]) and its largest
    /// cluster's share of the spheres.
    fn add_clusters(&mut self, pts: &[(f64, f64)], distance: f64) {
        let sizes = cluster_sizes(pts, distance);
        let big = sizes.iter().copied().max().unwrap_or(0);
        self.clusters = vec![0; big];
        for c in sizes {
            self.clusters[c - 1] += 1;
        }
        self.largest = big as f64 / pts.len() as f64;
    }

    /// Adds a frame's mean squared speed, polar order and velocity correlation C_vv over pairs
    /// within the cutoff.
    fn add_velocities(&mut self, fv: &FrameVelocities, o: &StructureOptions, r_bins: usize) {
        let v = &fv.velocities;
        if v.is_empty() {
            return;
        }
        let (mut px, mut py, mut moving) = (0.0, 0.0, 0u64);
        for &(vx, vy) in v {
            let sp = vx.hypot(vy);
            self.v2.0 += vx * vx + vy * vy;
            self.v2.1 += 1;
            if sp > 0.0 {
                px += vx / sp;
                py += vy / sp;
                moving += 1;
            }
        }
        if moving > 0 {
            self.polar = (px.hypot(py) / moving as f64, 1);
        }
        near_pairs(&fv.points, o.cutoff, |i, j, d| {
            if i < j {
                let b = ((d / o.bin) as usize).min(r_bins - 1);
                self.cvv[b].0 += v[i].0 * v[j].0 + v[i].1 * v[j].1;
                self.cvv[b].1 += 1;
            }
        });
    }
}

/// The cluster-size distribution from the summed counts (`counts[s - 1]` clusters of `s`
/// spheres), with `largest_fraction` already averaged over frames.
fn clusters(counts: &[u64], distance: f64, largest_fraction: f64) -> Clusters {
    let clusters_total: u64 = counts.iter().sum();
    let spheres: f64 = counts
        .iter()
        .enumerate()
        .map(|(s, &n)| (s + 1) as f64 * n as f64)
        .sum();
    let spheres2: f64 = counts
        .iter()
        .enumerate()
        .map(|(s, &n)| ((s + 1) as f64).powi(2) * n as f64)
        .sum();
    Clusters {
        distance,
        size: (1..=counts.len()).collect(),
        fraction: counts
            .iter()
            .map(|&n| {
                if clusters_total > 0 {
                    n as f64 / clusters_total as f64
                } else {
                    f64::NAN
                }
            })
            .collect(),
        mean_size: if spheres > 0.0 {
            spheres2 / spheres
        } else {
            f64::NAN
        },
        largest_fraction,
    }
}

/// The frames used: up to `most`, evenly spaced, each with the next frame when it follows
/// directly (for velocities).
fn chosen(frames: &[Frame], most: usize) -> Vec<usize> {
    let n = frames.len();
    if n == 0 || most == 0 {
        return Vec::new();
    }
    let most = most.min(n);
    let mut out: Vec<usize> = (0..most).map(|k| k * n / most).collect();
    out.dedup();
    out
}

/// Every structure statistic of `frames` in `region`.
pub fn structure(
    frames: &[Frame],
    region: &Region,
    frame_interval: f64,
    o: &StructureOptions,
) -> Structure {
    let k_bins = o.k_bins.max(1);
    let r_bins = (o.cutoff / o.bin).ceil().max(1.0) as usize;
    let square = counting_square(region);
    let qs = box_counts(square.2, o.diameter);
    let picks = chosen(frames, o.frames);
    let sums = picks
        .par_iter()
        .map(|&f| {
            let frame = &frames[f];
            let pts = &frame.points;
            let mut s = Sums::zero(k_bins, r_bins, qs.len());
            if pts.len() < 2 {
                return s;
            }
            s.frames = 1;
            s.sk = structure_factor_frame(pts, region, o.k_max, k_bins);
            s.add_hexatic(pts, o, r_bins);
            s.add_clusters(pts, o.cluster_distance);
            s.boxes = count_boxes(pts, square, &qs);
            if let Some(next) = frames.get(f + 1).filter(|n| n.frame == frame.frame + 1) {
                let fv = frame_velocities(frame, next, frame_interval, &mut Vec::new());
                s.add_velocities(&fv, o, r_bins);
            }
            s
        })
        // Summed in frame order, not by rayon's reduction tree (whose shape follows the work
        // stealing): the same numbers on any number of threads.
        .collect::<Vec<Sums>>()
        .into_iter()
        .fold(Sums::zero(k_bins, r_bins, qs.len()), Sums::add);
    let ratio = |(a, n): (f64, u64)| if n > 0 { a / n as f64 } else { f64::NAN };
    let per_frame = |a: f64| {
        if sums.frames > 0 {
            a / sums.frames as f64
        } else {
            f64::NAN
        }
    };
    let width = o.k_max / k_bins as f64;
    let r: Vec<f64> = (0..r_bins).map(|k| (k as f64 + 0.5) * o.bin).collect();
    let v2 = ratio(sums.v2);
    Structure {
        frames: sums.frames,
        structure_factor: StructureFactor {
            k: (0..k_bins).map(|b| (b as f64 + 0.5) * width).collect(),
            s: sums.sk.iter().map(|&p| ratio(p)).collect(),
            wavevectors: sums
                .sk
                .iter()
                .map(|p| p.1 / sums.frames.max(1) as u64)
                .collect(),
        },
        hexatic: Hexatic {
            global: per_frame(sums.psi_global),
            local_mean: ratio(sums.psi_local),
            r: r.clone(),
            g6: sums.g6.iter().map(|&p| ratio(p)).collect(),
        },
        clusters: clusters(&sums.clusters, o.cluster_distance, per_frame(sums.largest)),
        number_fluctuations: number_fluctuations(&sums.boxes, &qs, square.2),
        velocity: VelocityCorrelation {
            r,
            cvv: sums.cvv.iter().map(|&p| ratio(p) / v2).collect(),
            polar_order: ratio(sums.polar),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal, Poisson, Uniform};

    fn frame(k: i64, points: Vec<(f64, f64)>) -> Frame {
        Frame {
            frame: k,
            ids: (0..points.len()).collect(),
            points,
        }
    }

    fn uniform_points(rng: &mut ChaCha8Rng, n: usize, half: f64) -> Vec<(f64, f64)> {
        let u = Uniform::new(-half, half).unwrap();
        (0..n).map(|_| (u.sample(rng), u.sample(rng))).collect()
    }

    fn unit_square() -> Region {
        Region::Rect {
            x0: -0.5,
            x1: 0.5,
            y0: -0.5,
            y1: 0.5,
            wall: false,
        }
    }

    fn options(diameter: f64) -> StructureOptions {
        StructureOptions {
            diameter,
            k_max: 4.0 * std::f64::consts::TAU / diameter,
            k_bins: 40,
            cutoff: 5.0 * diameter,
            bin: 0.5 * diameter,
            cluster_distance: 1.1 * diameter,
            frames: 1000,
        }
    }

    #[test]
    fn the_structure_is_the_same_on_any_number_of_threads() {
        // Frames are summed in their order, so S(k), psi_6 and C_vv do not depend on how rayon
        // splits the work.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let frames: Vec<Frame> = (0..24)
            .map(|k| frame(k, uniform_points(&mut rng, 300, 0.5)))
            .collect();
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let s = pool.install(|| structure(&frames, &unit_square(), 0.01, &options(0.02)));
            serde_json::to_string(&s).unwrap()
        };
        let one = on(1);
        for threads in [2, 3, 8] {
            assert!(on(threads) == one, "{threads} threads differ from one");
        }
    }

    #[test]
    fn bessel_j1_matches_its_series() {
        let series = |x: f64| {
            let (mut term, mut sum) = (x / 2.0, x / 2.0);
            for m in 1..80 {
                term *= -(x * x / 4.0) / (m as f64 * (m + 1) as f64);
                sum += term;
            }
            sum
        };
        for x in [0.1, 1.0, 3.8317, 7.9, 8.1, 12.0, 20.0] {
            assert!((bessel_j1(x) - series(x)).abs() < 2e-7, "{x}");
            assert!((bessel_j1(-x) + series(x)).abs() < 2e-7, "{x}");
        }
    }

    #[test]
    fn an_ideal_gas_has_s_of_k_one_in_a_square_and_in_a_disc() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let d = 0.02;
        let frames: Vec<Frame> = (0..40)
            .map(|k| frame(k, uniform_points(&mut rng, 1000, 0.5)))
            .collect();
        let s = structure(&frames, &unit_square(), 0.01, &options(d));
        let sk = &s.structure_factor;
        for ((k, v), w) in sk.k.iter().zip(&sk.s).zip(&sk.wavevectors) {
            if *w == 0 {
                assert!(v.is_nan());
                continue;
            }
            // Each S(k) of an ideal gas is exponential with mean 1 and variance 1: the bin's
            // mean over w wavevectors and 40 frames has standard error 1 / sqrt(40 w); 5 sigma.
            let tol = 5.0 / (40.0 * *w as f64).sqrt();
            assert!((v - 1.0).abs() < tol, "k {k}: S {v} (tol {tol})");
        }
        // A disc: points uniform inside radius 0.5; S -> 1 - |F(k)|², F = 2 J₁(kR) / (kR).
        let disc = Region::Disc {
            radius: 0.5,
            wall: false,
        };
        let frames: Vec<Frame> = (0..40)
            .map(|k| {
                let mut pts = Vec::new();
                while pts.len() < 1000 {
                    let p = uniform_points(&mut rng, 1, 0.5)[0];
                    if p.0.hypot(p.1) < 0.5 {
                        pts.push(p);
                    }
                }
                frame(k, pts)
            })
            .collect();
        let s = structure(&frames, &disc, 0.01, &options(d));
        let sk = &s.structure_factor;
        for ((k, v), w) in sk.k.iter().zip(&sk.s).zip(&sk.wavevectors) {
            if *w == 0 || *k < 1.0 {
                continue;
            }
            let f = 2.0 * bessel_j1(0.5 * k) / (0.5 * k);
            let tol = 5.0 / (40.0 * *w as f64).sqrt() + f * f;
            assert!((v - 1.0).abs() < tol, "disc k {k}: S {v} (tol {tol})");
        }
    }

    #[test]
    fn a_square_lattice_has_bragg_peaks_at_its_reciprocal_vectors_only() {
        // 20 × 20 sites of spacing a filling the unit square: Bragg peaks S = N at the reciprocal
        // vectors (two per |k| in the half lattice below 1.5 · 2π / a), 0 at every other
        // lattice vector.
        let n = 20;
        let a = 1.0 / n as f64;
        let pts: Vec<(f64, f64)> = (0..n * n)
            .map(|i| {
                (
                    -0.5 + (i % n) as f64 * a + 0.5 * a,
                    -0.5 + (i / n) as f64 * a + 0.5 * a,
                )
            })
            .collect();
        let k_peak = std::f64::consts::TAU / a;
        let bins = 60;
        let k_max = 1.5 * k_peak;
        let sums = structure_factor_frame(&pts, &unit_square(), k_max, bins);
        let width = k_max / bins as f64;
        // The reciprocal vectors (1, 0), (0, 1) at 2π / a and (1, 1), (-1, 1) at √2 · 2π / a.
        let peak_bins = [
            (k_peak / width) as usize,
            (2f64.sqrt() * k_peak / width) as usize,
        ];
        for (b, (s, _)) in sums.iter().enumerate() {
            if peak_bins.contains(&b) {
                assert!(
                    (s - 2.0 * (n * n) as f64).abs() < 1e-6 * (n * n) as f64,
                    "peak {s}"
                );
            } else {
                assert!(s.abs() < 1e-6, "bin {b}: {s}");
            }
        }
    }

    /// A triangular lattice of spacing `a`, one axis along x, `rows` × `cols` sites.
    fn hexagonal(rows: usize, cols: usize, a: f64) -> Vec<(f64, f64)> {
        let h = a * 3f64.sqrt() / 2.0;
        (0..rows)
            .flat_map(|r| {
                (0..cols).map(move |c| ((c as f64 + 0.5 * (r % 2) as f64) * a, r as f64 * h))
            })
            .collect()
    }

    #[test]
    fn psi6_is_one_inside_a_hexagonal_lattice_and_falls_as_n_to_the_minus_half_in_a_gas() {
        let a = 0.01;
        let pts = hexagonal(30, 30, a);
        let psi = psi6(&pts);
        let (x1, y1) = (29.5 * a, 29.0 * a * 3f64.sqrt() / 2.0);
        let mut interior = 0;
        for (p, q) in pts.iter().zip(&psi) {
            if p.0 > 2.0 * a && p.1 > 2.0 * a && x1 - p.0 > 2.0 * a && y1 - p.1 > 2.0 * a {
                interior += 1;
                assert!((q.0 - 1.0).abs() < 1e-9 && q.1.abs() < 1e-9, "{p:?}: {q:?}");
            }
        }
        assert!(interior > 500);
        // Ideal gases of 100 and 1600 points: the global order times sqrt(N) is the same. Its
        // frame-to-frame spread is Rayleigh's (relative 0.52), over 200 frames: 3.7 % per mean,
        // 5.2 % for the ratio; five sigma.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let scaled = |n: usize, rng: &mut ChaCha8Rng| {
            let frames: Vec<Frame> = (0..200)
                .map(|k| frame(k, uniform_points(rng, n, 0.5)))
                .collect();
            let s = structure(&frames, &unit_square(), 0.01, &options(0.001));
            s.hexatic.global * (n as f64).sqrt()
        };
        let (small, large) = (scaled(100, &mut rng), scaled(1600, &mut rng));
        assert!((small / large - 1.0).abs() < 0.26, "{small} {large}");
    }

    #[test]
    fn velocity_correlation_is_one_for_a_rigid_translation_and_zero_for_independent_velocities() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let d = 0.02;
        let pts = uniform_points(&mut rng, 2000, 0.5);
        let dt = 0.01;
        let moved: Vec<(f64, f64)> = pts.iter().map(|p| (p.0 + 0.003, p.1 - 0.001)).collect();
        let frames = vec![frame(0, pts.clone()), frame(1, moved)];
        let s = structure(&frames, &unit_square(), dt, &options(d));
        for c in s.velocity.cvv.iter().filter(|c| !c.is_nan()) {
            assert!((c - 1.0).abs() < 1e-9, "{c}");
        }
        assert!((s.velocity.polar_order - 1.0).abs() < 1e-12);
        // Independent Gaussian velocities: each pair's v_i·v_j / <v²> has standard deviation
        // 1/√2 (and pairs are uncorrelated): 5 / sqrt(2 n) for a bin of n pairs, plus the
        // error of <v²> itself (negligible at 2000 velocities).
        let step = Normal::new(0.0, 0.001).unwrap();
        let mut frames = Vec::new();
        for k in 0..20 {
            let pts = uniform_points(&mut rng, 2000, 0.5);
            let next: Vec<(f64, f64)> = pts
                .iter()
                .map(|p| (p.0 + step.sample(&mut rng), p.1 + step.sample(&mut rng)))
                .collect();
            frames.push(frame(3 * k, pts));
            frames.push(frame(3 * k + 1, next));
        }
        let mut o = options(d);
        o.frames = frames.len();
        let s = structure(&frames, &unit_square(), dt, &o);
        // Pairs per bin: density × ring area × N / 2 × frames used (every other frame).
        for (r, c) in s.velocity.r.iter().zip(&s.velocity.cvv) {
            let pairs = 2000.0 * 2000.0 / 2.0 * 2.0 * std::f64::consts::PI * r * o.bin * 20.0;
            let tol = 5.0 / (2.0 * pairs).sqrt() * 1.2;
            assert!(c.abs() < tol, "r {r}: C_vv {c} (tol {tol})");
        }
    }

    #[test]
    fn number_fluctuations_of_a_poisson_gas_grow_as_the_square_root() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let count = Poisson::new(2000.0).unwrap();
        let frames: Vec<Frame> = (0..100)
            .map(|k| {
                let n: f64 = count.sample(&mut rng);
                frame(k, uniform_points(&mut rng, n as usize, 0.5))
            })
            .collect();
        let s = structure(&frames, &unit_square(), 0.01, &options(0.01));
        let nf = &s.number_fluctuations;
        // Each ΔN from at least 1600 box-frames has a relative error below 1/sqrt(2 × 1600) =
        // 1.8 %; over a range of ln <N> of 4, the slope's error is below 0.01; five sigma.
        let e = nf.exponent.unwrap();
        assert!((e - 0.5).abs() < 0.05, "{nf:?}");
        for (m, sd) in nf.mean.iter().zip(&nf.std) {
            assert!((sd / m.sqrt() - 1.0).abs() < 0.1, "{nf:?}");
        }
    }

    #[test]
    fn clusters_of_a_hand_built_configuration() {
        let d = 1.0;
        let pts = vec![
            // A chain of three (0.9 apart) and a pair (1.05 apart, inside 1.1 d).
            (0.0, 0.0),
            (0.9, 0.0),
            (1.8, 0.0),
            (10.0, 0.0),
            (11.05, 0.0),
            // Two alone (1.2 apart: outside).
            (20.0, 0.0),
            (21.2, 0.0),
        ];
        let mut sizes = cluster_sizes(&pts, 1.1 * d);
        sizes.sort_unstable();
        assert_eq!(sizes, vec![1, 1, 2, 3]);
        let region = Region::Rect {
            x0: -1.0,
            x1: 22.0,
            y0: -1.0,
            y1: 1.0,
            wall: false,
        };
        let s = structure(&[frame(0, pts)], &region, 0.01, &options(d));
        let c = &s.clusters;
        assert_eq!(c.size, vec![1, 2, 3]);
        assert_eq!(c.fraction, vec![0.5, 0.25, 0.25]);
        assert!((c.mean_size - 15.0 / 7.0).abs() < 1e-12);
        assert!((c.largest_fraction - 3.0 / 7.0).abs() < 1e-12);
    }
}
