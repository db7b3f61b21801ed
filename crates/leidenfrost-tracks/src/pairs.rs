//! Statistics of pairs and of the region: g(r), contacts, the time near a wall.
//!
//! g(r) is trackpy's `pair_correlation_2d` applied frame by frame and pooled over frames: each
//! ordered pair (i, j) at distance d < cutoff adds 1 / arc(d, r_i) to its bin, where arc is the
//! length of the circle of radius d about r_i that lies inside the region (2 pi d away from its
//! edges: the edge correction), and the bins are divided by density (n - 1)/area, the number of
//! reference particles n and the bin width, summed over frames. The region is a rectangle
//! (trackpy's box: the data's bounding box, or a flat plate's square) or a disc (the dish).

use crate::Arena;
use serde::Serialize;
use std::f64::consts::PI;

/// The particles present in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The frame [-].
    pub frame: i64,
    /// Each particle's index in the dataset's tracks.
    pub ids: Vec<usize>,
    /// Their positions (x, y) [m].
    pub points: Vec<(f64, f64)>,
}

/// The region the centres move in, resolved against the data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Region {
    /// x in [x0, x1], y in [y0, y1] [m], walled if `wall`.
    Rect {
        /// Bounds [m].
        x0: f64,
        /// Bounds [m].
        x1: f64,
        /// Bounds [m].
        y0: f64,
        /// Bounds [m].
        y1: f64,
        /// Whether a wall bounds it.
        wall: bool,
    },
    /// The disc of `radius` [m] about the origin, walled if `wall`.
    Disc {
        /// Radius [m].
        radius: f64,
        /// Whether a wall bounds it.
        wall: bool,
    },
}

impl Region {
    /// The region of `arena` for these frames (the bounding box of every position for
    /// [`Arena::BoundingBox`]).
    pub fn of(arena: Arena, frames: &[Frame]) -> Region {
        match arena {
            Arena::BoundingBox => {
                let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
                for frame in frames {
                    for &(x, y) in &frame.points {
                        x0 = x0.min(x);
                        x1 = x1.max(x);
                        y0 = y0.min(y);
                        y1 = y1.max(y);
                    }
                }
                Region::Rect {
                    x0,
                    x1,
                    y0,
                    y1,
                    wall: false,
                }
            }
            Arena::Square { half, wall } => Region::Rect {
                x0: -half,
                x1: half,
                y0: -half,
                y1: half,
                wall,
            },
            Arena::Disc { radius, wall } => Region::Disc { radius, wall },
        }
    }

    /// Area [m^2].
    pub fn area(&self) -> f64 {
        match *self {
            Region::Rect { x0, x1, y0, y1, .. } => (x1 - x0) * (y1 - y0),
            Region::Disc { radius, .. } => PI * radius * radius,
        }
    }

    /// Length [m] of the circle of radius `d` about (x, y) inside the region; NaN when almost
    /// none of it is (trackpy: below 1e-5 d).
    pub fn arc_inside(&self, x: f64, y: f64, d: f64) -> f64 {
        let arc = match *self {
            Region::Rect { x0, x1, y0, y1, .. } => {
                // trackpy's arclen_2d_bounded: subtract the arcs beyond each wall, add back
                // the corners counted twice.
                let h = [x - x0, x1 - x, y - y0, y1 - y];
                let mut arc = 2.0 * PI * d;
                for &hk in &h {
                    if hk < d {
                        arc -= 2.0 * d * (hk / d).clamp(-1.0, 1.0).acos();
                    }
                }
                for (a, b) in [(0, 2), (0, 3), (1, 2), (1, 3)] {
                    let (h1, h2) = (h[a], h[b]);
                    if h1 * h1 + h2 * h2 < d * d {
                        arc += d
                            * ((h2 / d).clamp(-1.0, 1.0).acos() - (h1 / d).clamp(-1.0, 1.0).asin());
                    }
                }
                arc
            }
            Region::Disc { radius, .. } => {
                let rho = x.hypot(y);
                if rho + d <= radius {
                    2.0 * PI * d
                } else if rho <= 0.0 || d >= rho + radius {
                    0.0
                } else {
                    // On the circle p = c + d (cos phi, sin phi), phi from the direction of c,
                    // |p| <= R where cos phi <= (R^2 - rho^2 - d^2) / (2 rho d).
                    let k = (radius * radius - rho * rho - d * d) / (2.0 * rho * d);
                    2.0 * d * (PI - k.clamp(-1.0, 1.0).acos())
                }
            }
        };
        if arc < 1e-5 * d { f64::NAN } else { arc }
    }

    /// Whether the circle of radius `r` about (x, y) lies inside the region (every arc of a
    /// smaller radius is then whole: [`Region::arc_inside`] gives 2 pi d).
    pub fn holds_circle(&self, x: f64, y: f64, r: f64) -> bool {
        match *self {
            Region::Rect { x0, x1, y0, y1, .. } => {
                x - x0 >= r && x1 - x >= r && y - y0 >= r && y1 - y >= r
            }
            Region::Disc { radius, .. } => x.hypot(y) + r <= radius,
        }
    }

    /// Distance [m] from (x, y) to the nearest wall, if the region has one.
    pub fn wall_distance(&self, x: f64, y: f64) -> Option<f64> {
        match *self {
            Region::Rect {
                x0,
                x1,
                y0,
                y1,
                wall: true,
            } => Some((x - x0).min(x1 - x).min(y - y0).min(y1 - y)),
            Region::Disc { radius, wall: true } => Some(radius - x.hypot(y)),
            _ => None,
        }
    }
}

/// g(r), pooled over frames.
#[derive(Debug, Clone, Serialize)]
pub struct PairCorrelation {
    /// Bin centres [m].
    pub r: Vec<f64>,
    /// g at each bin [-] (1 for an uncorrelated gas); NaN where the edge correction left
    /// nothing to normalise by.
    pub g: Vec<f64>,
    /// Frames used [-].
    pub frames: usize,
}

/// A cell list: the points sorted by the square cell of side `cell` they fall in (by cell,
/// then by index), each cell a range of that order. Building it is a sort; finding a point's
/// neighbours is a look-up of nine cells, so the pairs closer than `cell` are found in time
/// linear in the points (at a given density), not quadratic.
struct CellList {
    cell: f64,
    /// The occupied cells, increasing, and where each one's points start in `order`.
    keys: Vec<(i64, i64)>,
    starts: Vec<usize>,
    /// Point indices, by cell and index.
    order: Vec<usize>,
}

impl CellList {
    fn key(cell: f64, (x, y): (f64, f64)) -> (i64, i64) {
        ((x / cell).floor() as i64, (y / cell).floor() as i64)
    }

    fn new(pts: &[(f64, f64)], cell: f64) -> Self {
        let mut keyed: Vec<((i64, i64), usize)> = pts
            .iter()
            .enumerate()
            .map(|(i, &p)| (Self::key(cell, p), i))
            .collect();
        keyed.sort_unstable();
        let mut keys = Vec::new();
        let mut starts = Vec::new();
        for (n, (k, _)) in keyed.iter().enumerate() {
            if keys.last() != Some(k) {
                keys.push(*k);
                starts.push(n);
            }
        }
        starts.push(keyed.len());
        CellList {
            cell,
            keys,
            starts,
            order: keyed.into_iter().map(|(_, i)| i).collect(),
        }
    }

    /// The indices of the points in cell `k`, increasing.
    fn members(&self, k: (i64, i64)) -> &[usize] {
        match self.keys.binary_search(&k) {
            Ok(c) => &self.order[self.starts[c]..self.starts[c + 1]],
            Err(_) => &[],
        }
    }
}

/// Calls `f(i, j, d)` for every ordered pair i != j closer than `cutoff` [m] (and apart), i
/// increasing, then by the neighbour cells (x offset, then y offset from -1 to 1) and j.
pub(crate) fn near_pairs(pts: &[(f64, f64)], cutoff: f64, mut f: impl FnMut(usize, usize, f64)) {
    let grid = CellList::new(pts, cutoff);
    // A pair farther than the cutoff by more than round-off needs no hypot.
    let reach = cutoff * cutoff * (1.0 + 1e-12);
    for (i, &(x, y)) in pts.iter().enumerate() {
        let (cx, cy) = CellList::key(grid.cell, (x, y));
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &j in grid.members((cx + dx, cy + dy)) {
                    if j == i {
                        continue;
                    }
                    let (ex, ey) = (pts[j].0 - x, pts[j].1 - y);
                    if ex * ex + ey * ey > reach {
                        continue;
                    }
                    let d = ex.hypot(ey);
                    if d < cutoff && d > 0.0 {
                        f(i, j, d);
                    }
                }
            }
        }
    }
}

/// g(r) of `frames` in `region`, bins of `bin` [m] up to `cutoff` [m].
pub fn pair_correlation(
    frames: &[Frame],
    region: &Region,
    cutoff: f64,
    bin: f64,
) -> PairCorrelation {
    let bins = (cutoff / bin).ceil().max(1.0) as usize;
    let mut hist = vec![0.0; bins];
    let mut norm = 0.0;
    let mut used = 0;
    let area = region.area();
    for frame in frames {
        let pts = &frame.points;
        let n = pts.len();
        if n < 2 || area.is_nan() || area <= 0.0 {
            continue;
        }
        used += 1;
        let density = (n - 1) as f64 / area;
        norm += density * n as f64 * bin;
        // Points whose circle of radius `cutoff` lies inside the region have every arc whole
        // (2 pi d, as `arc_inside` gives it), found without its trigonometry.
        let inside: Vec<bool> = pts
            .iter()
            .map(|&(x, y)| region.holds_circle(x, y, cutoff))
            .collect();
        near_pairs(pts, cutoff, |i, _, d| {
            let k = ((d / bin) as usize).min(bins - 1);
            let arc = if inside[i] {
                2.0 * PI * d
            } else {
                region.arc_inside(pts[i].0, pts[i].1, d)
            };
            hist[k] += 1.0 / arc;
        });
    }
    PairCorrelation {
        r: (0..bins).map(|k| (k as f64 + 0.5) * bin).collect(),
        g: hist.iter().map(|h| h / norm).collect(),
        frames: used,
    }
}

/// Contacts per sphere per second [1/s]: pairs whose centres come closer than `diameter` [m]
/// in a frame after being farther apart in the previous frame (both present in both), counted
/// for each of the two spheres, over the sphere-time observed in consecutive frames.
///
/// The close pairs of a frame come from its cell list; whether such a pair was apart in the
/// previous frame is the distance there (the same test), so nothing is stored per pair.
pub fn contact_rate(frames: &[Frame], diameter: f64, frame_interval: f64) -> f64 {
    let particles = frames
        .iter()
        .flat_map(|f| f.ids.iter().copied())
        .max()
        .map_or(0, |m| m + 1);
    // Where each particle is in the previous frame (usize::MAX: absent).
    let mut slot = vec![usize::MAX; particles];
    let close = |a: (f64, f64), b: (f64, f64)| {
        let d = (b.0 - a.0).hypot(b.1 - a.1);
        d < diameter && d > 0.0
    };
    let mut events = 0usize;
    let mut sphere_time = 0.0;
    let mut prev: Option<&Frame> = None;
    for frame in frames {
        if let Some(p) = prev
            && p.frame + 1 == frame.frame
        {
            let present = frame.ids.iter().filter(|&&i| slot[i] != usize::MAX).count();
            sphere_time += present as f64 * frame_interval;
            near_pairs(&frame.points, diameter, |i, j, _| {
                let (a, b) = (frame.ids[i], frame.ids[j]);
                if a < b
                    && slot[a] != usize::MAX
                    && slot[b] != usize::MAX
                    && !close(p.points[slot[a]], p.points[slot[b]])
                {
                    events += 1;
                }
            });
        }
        if let Some(p) = prev {
            for &i in &p.ids {
                slot[i] = usize::MAX;
            }
        }
        for (k, &i) in frame.ids.iter().enumerate() {
            slot[i] = k;
        }
        prev = Some(frame);
    }
    if sphere_time > 0.0 {
        2.0 * events as f64 / sphere_time
    } else {
        0.0
    }
}

/// The share of sphere-frames whose edge is within one diameter of a wall (centre within 1.5
/// diameters of it); `None` if the region has no wall.
pub fn wall_fraction(frames: &[Frame], region: &Region, diameter: f64) -> Option<f64> {
    region.wall_distance(0.0, 0.0)?;
    let (mut near, mut all) = (0usize, 0usize);
    for frame in frames {
        for &(x, y) in &frame.points {
            all += 1;
            if region
                .wall_distance(x, y)
                .is_some_and(|w| w < 1.5 * diameter)
            {
                near += 1;
            }
        }
    }
    Some(if all > 0 {
        near as f64 / all as f64
    } else {
        0.0
    })
}

#[cfg(test)]
// The expected values are trackpy's output, printed to 17 digits.
#[allow(clippy::excessive_precision)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Uniform};

    fn frame(f: i64, points: Vec<(f64, f64)>) -> Frame {
        Frame {
            frame: f,
            ids: (0..points.len()).collect(),
            points,
        }
    }

    fn lattice() -> Vec<Frame> {
        let pts = (0..5)
            .flat_map(|x| (0..5).map(move |y| (x as f64, y as f64)))
            .collect();
        vec![frame(0, pts)]
    }

    #[test]
    fn pair_correlation_matches_trackpy_on_a_lattice() {
        // trackpy 0.7, pair_correlation_2d of the 5x5 unit lattice, cutoff 2.5, dr 0.5.
        let frames = lattice();
        let bbox = Region::of(Arena::BoundingBox, &frames);
        let g = pair_correlation(&frames, &bbox, 2.5, 0.5);
        let want = [0.0, 0.0, 1.980635266637738, 0.0, 1.6768501883264308];
        for (a, b) in g.g.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
        let wider = Region::Rect {
            x0: -0.5,
            x1: 4.5,
            y0: -0.5,
            y1: 4.5,
            wall: false,
        };
        let g = pair_correlation(&frames, &wider, 2.5, 0.5);
        let want = [0.0, 0.0, 2.2546632477295603, 0.0, 1.8795110144565506];
        for (a, b) in g.g.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn an_uncorrelated_gas_has_g_of_one_in_a_box_and_in_a_disc() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for region in [
            Region::Rect {
                x0: -1.0,
                x1: 1.0,
                y0: -1.0,
                y1: 1.0,
                wall: true,
            },
            Region::Disc {
                radius: 1.0,
                wall: true,
            },
        ] {
            let u = Uniform::new(-1.0f64, 1.0).unwrap();
            let frames: Vec<Frame> = (0..300)
                .map(|f| {
                    let mut pts = Vec::new();
                    while pts.len() < 200 {
                        let p = (u.sample(&mut rng), u.sample(&mut rng));
                        if matches!(region, Region::Rect { .. }) || p.0.hypot(p.1) <= 1.0 {
                            pts.push(p);
                        }
                    }
                    frame(f, pts)
                })
                .collect();
            let g = pair_correlation(&frames, &region, 0.5, 0.05);
            for (r, v) in g.r.iter().zip(&g.g).skip(2) {
                assert!((v - 1.0).abs() < 0.05, "{region:?}: g({r}) = {v}");
            }
        }
    }

    #[test]
    fn disc_arcs_are_whole_inside_and_half_on_the_rim() {
        let disc = Region::Disc {
            radius: 1.0,
            wall: true,
        };
        assert!((disc.arc_inside(0.0, 0.0, 0.5) - PI).abs() < 1e-12);
        // On the rim, a small circle is half inside.
        let arc = disc.arc_inside(1.0, 0.0, 1e-3);
        assert!((arc / (PI * 1e-3) - 1.0).abs() < 1e-3, "{arc}");
        assert_eq!(disc.wall_distance(0.5, 0.0), Some(0.5));
    }

    #[test]
    fn contacts_and_wall_time_of_a_scripted_pair() {
        // Two spheres approach, touch for 3 frames, part, touch again: 2 contacts each.
        let d = 0.015;
        let gaps = [0.05, 0.03, 0.01, 0.01, 0.01, 0.03, 0.05, 0.01, 0.05];
        let frames: Vec<Frame> = gaps
            .iter()
            .enumerate()
            .map(|(f, g)| frame(f as i64, vec![(0.0, 0.0), (*g, 0.0)]))
            .collect();
        let rate = contact_rate(&frames, d, 0.01);
        // 2 contacts x 2 spheres over 2 spheres x 8 intervals x 0.01 s.
        assert!((rate - 4.0 / 0.16).abs() < 1e-9, "{rate}");
        let square = Region::Rect {
            x0: -0.1,
            x1: 0.1,
            y0: -0.1,
            y1: 0.1,
            wall: true,
        };
        let near = vec![
            frame(0, vec![(0.0, 0.0), (0.09, 0.0)]),
            frame(1, vec![(0.0, 0.0), (0.0, 0.07)]),
        ];
        assert_eq!(wall_fraction(&near, &square, d), Some(0.25));
        let open = Region::of(Arena::BoundingBox, &near);
        assert_eq!(wall_fraction(&near, &open, d), None);
    }
}
