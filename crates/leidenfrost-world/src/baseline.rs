//! The yardstick of the world's cost: a bare rapier world with the same spheres, plate, rim and
//! time step, in which rapier itself resolves every contact with a coefficient of restitution
//! (elastic on the plate, so the spheres keep bouncing as on a hot plate; the scene's own
//! restitution between spheres). It has none of the coupling: no chain, no map, no kicks, no
//! outputs. `World` at a given detail against this world, on the same machine in the same run, is
//! the ratio that says what the coupling costs. Its rapier world and spheres are the world's own
//! ([`Rapier`]: gravity, tolerances, bodies, y locked in a 2-D scene), with the plate added.

use crate::plate::PlateShape;
use crate::scene::Scene;
use crate::sim::Rapier;
use leidenfrost_model::error::{Error, Result};
use rapier3d::prelude::*;

/// A bare rapier world for a scene.
pub struct BareWorld {
    rapier: Rapier,
    steps: u64,
    /// World time step [s].
    pub dt: f64,
}

impl BareWorld {
    /// The scene's spheres (placed as the scene places them, the world's bodies) on its plate,
    /// under rapier's own gravity, with the plate (a cuboid, or a triangle mesh of the dish) and,
    /// if the scene has a rim, four walls (flat plate) as fixed colliders.
    pub fn new(scene: &Scene) -> Result<BareWorld> {
        let mut rapier = Rapier::new(scene.world_step, scene.sphere.diameter, scene.gravity);
        let world = &mut rapier.world;
        let plate = &scene.plate;
        let half = plate.radius as f32;
        let wall = |c: ColliderBuilder| {
            c.restitution(1.0)
                .restitution_combine_rule(CoefficientCombineRule::Max)
        };
        match plate.shape {
            PlateShape::Flat => {
                world.insert_collider(
                    wall(ColliderBuilder::cuboid(half, half, 0.005))
                        .translation(Vector::new(0.0, 0.0, -0.005)),
                    None,
                );
                if plate.rim_height > 0.0 {
                    let h = plate.rim_height as f32;
                    for (x, y, hx, hy) in [
                        (half + 0.005, 0.0, 0.005, half),
                        (-half - 0.005, 0.0, 0.005, half),
                        (0.0, half + 0.005, half, 0.005),
                        (0.0, -half - 0.005, half, 0.005),
                    ] {
                        world.insert_collider(
                            wall(ColliderBuilder::cuboid(hx, hy, 0.5 * h))
                                .translation(Vector::new(x, y, 0.5 * h)),
                            None,
                        );
                    }
                }
            }
            PlateShape::Dish => {
                let k = 48usize;
                let mut vertices = Vec::with_capacity((k + 1) * (k + 1));
                for i in 0..=k {
                    for j in 0..=k {
                        let x = -plate.radius + 2.0 * plate.radius * i as f64 / k as f64;
                        let y = -plate.radius + 2.0 * plate.radius * j as f64 / k as f64;
                        let z = plate.surface_height(x, y);
                        vertices.push(Vector::new(x as f32, y as f32, z as f32));
                    }
                }
                let at = |i: usize, j: usize| (i * (k + 1) + j) as u32;
                let mut indices = Vec::with_capacity(2 * k * k);
                for i in 0..k {
                    for j in 0..k {
                        indices.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                        indices.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                    }
                }
                let mesh = ColliderBuilder::trimesh(vertices, indices)
                    .map_err(|e| Error::Internal(format!("the dish's mesh: {e:?}")))?;
                world.insert_collider(wall(mesh), None);
            }
        }
        let r = scene.sphere.radius();
        for s in scene.try_initial_spheres()? {
            let (x, y) = (s.position[0], s.position[1]);
            let centre = [x, y, plate.surface_height(x, y) + s.position[2] + r];
            rapier.add_sphere(centre, s.velocity, &scene.sphere, scene);
        }
        Ok(BareWorld {
            rapier,
            steps: 0,
            dt: scene.world_step,
        })
    }

    /// Runs rapier's step on `threads` workers (0: all cores; default: the calling thread's
    /// pool), as the world does (with `rapier-parallel`; without it rapier runs on the calling
    /// thread and this only checks the count).
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        let pool = crate::sim::thread_pool(threads)?;
        #[cfg(feature = "rapier-parallel")]
        self.rapier.world.set_thread_pool(Some(pool));
        #[cfg(not(feature = "rapier-parallel"))]
        drop(pool);
        Ok(())
    }

    /// One rapier step.
    pub fn step(&mut self) {
        self.rapier.world.step();
        self.steps += 1;
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// Runs for `duration` [s]; returns the wall time [s].
    pub fn run_for(&mut self, duration: f64) -> f64 {
        let start = std::time::Instant::now();
        let steps = (duration / self.dt).round().max(1.0) as u64;
        for _ in 0..steps {
            self.step();
        }
        start.elapsed().as_secs_f64()
    }

    /// The spheres' centres [m].
    pub fn centres(&self) -> Vec<[f64; 3]> {
        self.rapier
            .world
            .bodies
            .iter()
            .filter(|(_, b)| b.is_dynamic())
            .map(|(_, b)| {
                let p = b.translation();
                [p.x as f64, p.y as f64, p.z as f64]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-D scene's baseline is the world's side view: a sideways impulse leaves y where it was
    /// (rapier's y translation locked, as for the world's spheres); in 3-D the same impulse
    /// moves it.
    #[test]
    fn a_two_dimensional_scene_s_baseline_keeps_y_fixed() {
        for (dimensions, locked) in [(2, true), (3, false)] {
            // Two spheres over a flat plate, in the x-z plane.
            let text = format!(
                "duration = 0.1\ndimensions = {dimensions}\n[plate]\nshape = \"flat\"\n\
                 radius = 0.2\n[[spheres]]\nposition = [-0.05, 0.0, 0.02]\n\
                 [[spheres]]\nposition = [0.05, 0.0, 0.03]\n"
            );
            let scene = crate::scene::parse_scene(&text, "the test's scene").unwrap();
            let mut bare = BareWorld::new(&scene).unwrap();
            let before = bare.centres();
            assert_eq!(before.len(), 2);
            // A sideways impulse, as a collision gives: 0.5 m/s along y if y is free.
            let push = 0.5 * scene.sphere.mass as f32;
            for (_, b) in bare.rapier.world.bodies.iter_mut() {
                b.apply_impulse(Vector::new(0.0, push, 0.0), true);
            }
            bare.run_for(0.05);
            let after = bare.centres();
            for (a, b) in before.iter().zip(&after) {
                if locked {
                    assert_eq!(
                        a[1], b[1],
                        "{dimensions}-D: y moved from {} to {}",
                        a[1], b[1]
                    );
                } else {
                    // 0.5 m/s for 50 ms: 2.5 cm sideways (collisions aside).
                    assert!(
                        (b[1] - a[1]).abs() > 1e-3,
                        "{dimensions}-D: y stayed at {}",
                        a[1]
                    );
                }
            }
        }
    }
}
