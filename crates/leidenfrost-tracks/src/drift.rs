//! Drift, as trackpy's `compute_drift` (smoothing 0) computes it, and its subtraction.
//!
//! The drift at frame f is the cumulative sum, from the first frame, of the mean displacement
//! between frames f - 1 and f of the particles present in both. A frame with no such particle
//! adds nothing (trackpy leaves it out of its table). Subtracting, every position loses the
//! drift of its frame; frames after a step without pairs keep the drift reached before it
//! (trackpy's `subtract_drift` subtracts 0 at frames missing from its table, a jump back).

use crate::Tracks;
use std::collections::BTreeMap;

/// The drift (x, y) [m] at each frame that has one, relative to the first frame.
pub fn compute(data: &Tracks) -> BTreeMap<i64, (f64, f64)> {
    // Mean step into each frame over the particles present in it and the frame before.
    let mut steps: BTreeMap<i64, (f64, f64, usize)> = BTreeMap::new();
    for t in &data.tracks {
        for k in 1..t.frames.len() {
            if t.frames[k] == t.frames[k - 1] + 1 {
                let e = steps.entry(t.frames[k]).or_insert((0.0, 0.0, 0));
                e.0 += t.x[k] - t.x[k - 1];
                e.1 += t.y[k] - t.y[k - 1];
                e.2 += 1;
            }
        }
    }
    let (mut cx, mut cy) = (0.0, 0.0);
    steps
        .into_iter()
        .map(|(f, (sx, sy, n))| {
            cx += sx / n as f64;
            cy += sy / n as f64;
            (f, (cx, cy))
        })
        .collect()
}

/// `data` with the drift subtracted: each position minus the drift of its frame, or of the
/// latest frame before it that has one (0 before the first).
pub fn subtract(data: &Tracks, drift: &BTreeMap<i64, (f64, f64)>) -> Tracks {
    let at = |f: i64| {
        drift
            .range(..=f)
            .next_back()
            .map_or((0.0, 0.0), |(_, d)| *d)
    };
    let mut out = data.clone();
    for t in &mut out.tracks {
        for k in 0..t.frames.len() {
            let (dx, dy) = at(t.frames[k]);
            t.x[k] -= dx;
            t.y[k] -= dy;
        }
    }
    out
}

#[cfg(test)]
// The expected values are trackpy's output, printed to 17 digits.
#[allow(clippy::excessive_precision)]
mod tests {
    use super::super::testing::*;
    use super::super::{Arena, StatsOptions, Track};
    use super::*;

    #[test]
    fn drift_matches_trackpy_on_its_fixture() {
        // trackpy's fixture A: compute_drift gives, for frames 1..6, x and y:
        let a = Tracks {
            frame_interval: 0.1,
            tracks: vec![
                Track {
                    id: 0,
                    frames: (0..7).collect(),
                    x: vec![0.0, 1.0, 3.0, 6.0, 10.0, 15.0, 21.0],
                    y: vec![0.0, 0.5, 0.5, 1.0, 2.0, 2.0, 3.0],
                },
                Track {
                    id: 1,
                    frames: vec![0, 1, 2, 4, 5, 6],
                    x: vec![10.0, 11.0, 11.5, 13.0, 14.0, 16.0],
                    y: vec![5.0, 4.0, 4.5, 3.0, 2.5, 2.0],
                },
            ],
        };
        let d = compute(&a);
        let want = [
            (1, 1.0, -0.25),
            (2, 2.25, 0.0),
            (3, 5.25, 0.5),
            (4, 9.25, 1.5),
            (5, 12.25, 1.25),
            (6, 16.25, 1.5),
        ];
        assert_eq!(d.len(), 6);
        for (f, x, y) in want {
            let (gx, gy) = d[&f];
            assert!(
                (gx - x).abs() < 1e-12 && (gy - y).abs() < 1e-12,
                "frame {f}"
            );
        }
        let s = subtract(&a, &d);
        // trackpy's subtract_drift: particle 1 at frame 6 is at (-0.25, 0.5).
        assert!((s.tracks[1].x[5] + 0.25).abs() < 1e-12 && (s.tracks[1].y[5] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_drift_added_to_active_particles_is_taken_out_again() {
        let data = active_brownian(100, 1500, 50.0, 0.2, 0.5, 21);
        let mut drifting = data.clone();
        let u = (0.05, -0.03); // m/s
        for t in &mut drifting.tracks {
            for k in 0..t.frames.len() {
                let time = t.frames[k] as f64 / 50.0;
                t.x[k] += u.0 * time;
                t.y[k] += u.1 * time;
            }
        }
        let mut opts = StatsOptions::new(0.015, Arena::BoundingBox);
        opts.max_lag = Some(200);
        let clean = data.stats(&opts, "clean").unwrap();
        let raw = drifting.stats(&opts, "drifting").unwrap();
        opts.subtract_drift = true;
        let fixed = drifting.stats(&opts, "drift subtracted").unwrap();
        let last = clean.msd.msd.len() - 1;
        // The drift adds (u t)^2 to the MSD; subtracted, the MSD is the clean one within the
        // sample's own mean motion (1/N of it).
        assert!(raw.msd.msd[last] > 1.3 * clean.msd.msd[last]);
        for (a, b) in fixed.msd.msd.iter().zip(&clean.msd.msd) {
            assert!((a / b - 1.0).abs() < 0.05, "{a} vs {b}");
        }
    }
}
