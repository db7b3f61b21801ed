//! The spawned spheres' placement: rejection sampling from the scene's seed, without overlap.

use super::locate::Locator;
use super::{MAX_PLACEMENT_TRIES, Scene, SphereSpec};
use leidenfrost_model::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

impl Scene {
    /// Places the spawned spheres after the explicit ones.
    pub(super) fn place(&self, loc: &Locator) -> Result<Vec<SphereSpec>> {
        let r = self.sphere.radius();
        let mut out = self.spheres.clone();
        let Some(spawn) = self.spawn else {
            return Ok(out);
        };
        let mut grid = Grid::new(self.sphere.diameter);
        for (k, s) in self.spheres.iter().enumerate() {
            grid.insert(k, s.centre(&self.plate, r));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let [x_min, x_max, y_min, y_max] = spawn.region;
        let [h_min, h_max] = spawn.drop_height;
        let planar = self.dimensions == 2;
        for placed in 0..spawn.count {
            let mut spot = None;
            for _ in 0..MAX_PLACEMENT_TRIES {
                let x = rng.random_range(x_min..=x_max);
                let y = if planar {
                    0.0
                } else {
                    rng.random_range(y_min..=y_max)
                };
                let z = rng.random_range(h_min..=h_max);
                let spec = SphereSpec {
                    position: [x, y, z],
                    velocity: [0.0; 3],
                };
                let c = spec.centre(&self.plate, r);
                if self.plate.holds(x, y, r) && grid.overlapping(c).is_none() {
                    spot = Some((spec, c));
                    break;
                }
            }
            let Some((mut spec, c)) = spot else {
                return Err(Error::invalid(
                    &loc.field("spawn.count"),
                    spawn.count,
                    &format!(
                        "at most {placed} spheres (besides the {} explicit ones) could be placed \
                         without overlap in spawn.region and spawn.drop_height: sphere {} found no \
                         room in {MAX_PLACEMENT_TRIES} tries; widen the region or the drop heights, \
                         or spawn fewer",
                        self.spheres.len(),
                        placed + 1
                    ),
                ));
            };
            if planar {
                spec.velocity[0] = rng.random_range(-spawn.speed..=spawn.speed);
            } else {
                let angle = rng.random_range(0.0..std::f64::consts::TAU);
                let speed = rng.random_range(0.0..=spawn.speed);
                spec.velocity[0] = speed * angle.cos();
                spec.velocity[1] = speed * angle.sin();
            }
            grid.insert(out.len(), c);
            out.push(spec);
        }
        Ok(out)
    }
}

/// Uniform grid of sphere centres for overlap queries (cell = one diameter).
pub(super) struct Grid {
    diameter: f64,
    cells: HashMap<[i64; 3], Vec<(usize, [f64; 3])>>,
}

impl Grid {
    pub(super) fn new(diameter: f64) -> Self {
        Grid {
            diameter,
            cells: HashMap::new(),
        }
    }

    fn cell(&self, c: [f64; 3]) -> [i64; 3] {
        c.map(|v| (v / self.diameter).floor() as i64)
    }

    pub(super) fn insert(&mut self, id: usize, c: [f64; 3]) {
        self.cells.entry(self.cell(c)).or_default().push((id, c));
    }

    /// The lowest id among spheres whose centre is closer than a diameter to `c`, with the
    /// distance [m].
    pub(super) fn overlapping(&self, c: [f64; 3]) -> Option<(usize, f64)> {
        let [i, j, k] = self.cell(c);
        let mut found: Option<(usize, f64)> = None;
        for di in -1..=1 {
            for dj in -1..=1 {
                for dk in -1..=1 {
                    let Some(list) = self.cells.get(&[i + di, j + dj, k + dk]) else {
                        continue;
                    };
                    for &(id, o) in list {
                        let d =
                            ((c[0] - o[0]).powi(2) + (c[1] - o[1]).powi(2) + (c[2] - o[2]).powi(2))
                                .sqrt();
                        if d < self.diameter && found.is_none_or(|(f, _)| id < f) {
                            found = Some((id, d));
                        }
                    }
                }
            }
        }
        found
    }
}
