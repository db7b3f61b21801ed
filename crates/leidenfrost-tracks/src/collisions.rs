//! Per-sphere collision statistics: the time between a sphere's sphere-sphere contacts and the
//! free path it travels between them.
//!
//! A contact starts when two spheres' centres come closer than a diameter in a frame after being
//! farther apart in the previous one (both present in both: the contact rate's rule). For each
//! sphere, the intervals between its consecutive contact starts are the free times, and the
//! lengths of its track between them (the sum of its frame-to-frame displacements) the free
//! paths; an interval is kept only if the sphere is present in every frame of it (a gap could
//! hide a contact).

use crate::pairs::{Frame, near_pairs};
use crate::{Track, Tracks};
use rayon::prelude::*;
use serde::Serialize;

/// Free times and free paths.
#[derive(Debug, Clone, Serialize)]
pub struct Collisions {
    /// Intervals measured [-].
    pub intervals: usize,
    /// Mean time between a sphere's contacts [s]; NaN without intervals.
    pub mean_free_time: f64,
    /// Median of it [s].
    pub median_free_time: f64,
    /// Mean free path [m].
    pub mean_free_path: f64,
    /// Median free path [m].
    pub median_free_path: f64,
    /// Bin edges of the free-time histogram, 0 to the 99th percentile [s] (21 edges).
    pub time_edges: Vec<f64>,
    /// Density of free times [1/s].
    pub time_density: Vec<f64>,
}

/// Contact starts: (frame, sphere index), for both spheres of each contact.
pub fn contact_starts(frames: &[Frame], diameter: f64) -> Vec<(i64, usize)> {
    let particles = frames
        .iter()
        .flat_map(|f| f.ids.iter().copied())
        .max()
        .map_or(0, |m| m + 1);
    let mut events: Vec<(i64, usize)> = frames
        .par_windows(2)
        .filter(|w| w[0].frame + 1 == w[1].frame)
        .map(|w| {
            let (p, frame) = (&w[0], &w[1]);
            let mut slot = vec![usize::MAX; particles];
            for (k, &i) in p.ids.iter().enumerate() {
                slot[i] = k;
            }
            let mut out = Vec::new();
            near_pairs(&frame.points, diameter, |i, j, _| {
                let (a, b) = (frame.ids[i], frame.ids[j]);
                if a < b && slot[a] != usize::MAX && slot[b] != usize::MAX {
                    let (pa, pb) = (p.points[slot[a]], p.points[slot[b]]);
                    let d = (pb.0 - pa.0).hypot(pb.1 - pa.1);
                    if !(d < diameter && d > 0.0) {
                        out.push((frame.frame, a));
                        out.push((frame.frame, b));
                    }
                }
            });
            out
        })
        .flatten()
        .collect();
    events.sort_unstable_by_key(|e| (e.1, e.0));
    events
}

/// Value at quantile `q` of sorted `v` (nearest rank); NaN if empty.
fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)]
}

/// The free times and paths of `data`, contacts closer than `diameter` [m].
pub fn collisions(data: &Tracks, frames: &[Frame], diameter: f64) -> Collisions {
    let events = contact_starts(frames, diameter);
    let dt = data.frame_interval;
    let (mut times, mut paths) = (Vec::new(), Vec::new());
    for w in events.windows(2) {
        let ((f0, a), (f1, b)) = (w[0], w[1]);
        if a != b || f1 <= f0 {
            continue;
        }
        if let Some(len) = path_length(&data.tracks[a], f0, f1) {
            times.push((f1 - f0) as f64 * dt);
            paths.push(len);
        }
    }
    let mean = |v: &[f64]| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let (mt, mp) = (mean(&times), mean(&paths));
    times.sort_by(f64::total_cmp);
    paths.sort_by(f64::total_cmp);
    let bins = 20;
    let top = quantile(&times, 0.99);
    let (edges, density) = if top.is_finite() && top > 0.0 {
        let w = top / bins as f64;
        let mut h = vec![0.0; bins];
        for &t in &times {
            let k = (t / w) as usize;
            if k < bins {
                h[k] += 1.0;
            }
        }
        let n = times.len() as f64;
        (
            (0..=bins).map(|k| k as f64 * w).collect(),
            h.iter().map(|c| c / (n * w)).collect(),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    Collisions {
        intervals: times.len(),
        mean_free_time: mt,
        median_free_time: quantile(&times, 0.5),
        mean_free_path: mp,
        median_free_path: quantile(&paths, 0.5),
        time_edges: edges,
        time_density: density,
    }
}

/// The length of `track` from frame `f0` to `f1` [m]; `None` unless present in every frame.
fn path_length(track: &Track, f0: i64, f1: i64) -> Option<f64> {
    let i0 = track.frames.binary_search(&f0).ok()?;
    let i1 = track.frames.binary_search(&f1).ok()?;
    if (i1 - i0) as i64 != f1 - f0 {
        return None;
    }
    Some(
        (i0..i1)
            .map(|k| (track.x[k + 1] - track.x[k]).hypot(track.y[k + 1] - track.y[k]))
            .sum(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two spheres moving back and forth along x, touching every `period` frames.
    #[test]
    fn free_times_and_paths_of_a_hand_built_oscillation() {
        let period = 10;
        let frames = 101;
        // Sphere 0 at x = 0; sphere 1 oscillates between 0.5 and 3.0 (diameter 1), moving
        // 0.5 per frame: at 0.5 (contact) in frames 0, 10, 20, ...
        let x1 = |f: i64| {
            let p = f % period;
            0.5 + 0.5 * (if p <= 5 { p } else { period - p }) as f64
        };
        let t0 = Track {
            id: 0,
            frames: (0..frames).collect(),
            x: vec![0.0; frames as usize],
            y: vec![0.0; frames as usize],
        };
        let t1 = Track {
            id: 1,
            frames: (0..frames).collect(),
            x: (0..frames).map(x1).collect(),
            y: vec![0.0; frames as usize],
        };
        let data = Tracks {
            frame_interval: 0.01,
            tracks: vec![t0, t1],
        };
        let c = collisions(&data, &data.by_frame(), 1.0);
        // Contacts start at frames 10, 20, ..., 100 (frame 0 has no previous frame): 9 intervals
        // per sphere.
        assert_eq!(c.intervals, 18);
        assert!((c.mean_free_time - 0.1).abs() < 1e-12, "{c:?}");
        // Sphere 0 never moves, sphere 1 travels 2 × 2.5 per period.
        assert!((c.mean_free_path - 2.5).abs() < 1e-12, "{c:?}");
        assert!((c.median_free_time - 0.1).abs() < 1e-12);
    }
}
