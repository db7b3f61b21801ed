//! The yardstick of the world's cost: a bare rapier world with the same spheres, plate, rim and
//! time step, in which rapier itself resolves every contact with a coefficient of restitution
//! (elastic on the plate, so the spheres keep bouncing as on a hot plate; the scene's own
//! restitution between spheres). It has none of the coupling: no chain, no map, no kicks, no
//! outputs. `World` at a given detail against this world, on the same machine in the same run, is
//! the ratio that says what the coupling costs.

use crate::plate::PlateShape;
use crate::scene::Scene;
use leidenfrost_model::error::{Error, Result};
use rapier3d::prelude::*;

/// A bare rapier world for a scene.
pub struct BareWorld {
    world: PhysicsWorld,
    steps: u64,
    /// World time step [s].
    pub dt: f64,
}

impl BareWorld {
    /// The scene's spheres (placed as the scene places them) on its plate, under rapier's own
    /// gravity, with the plate (a cuboid, or a triangle mesh of the dish) and, if the scene has
    /// a rim, four walls (flat plate) as fixed colliders.
    pub fn new(scene: &Scene) -> Result<BareWorld> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -scene.gravity as f32);
        world.integration_parameters =
            crate::sim::rapier_parameters(scene.world_step, scene.sphere.diameter);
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
            let z = plate.surface_height(x, y) + s.position[2] + r;
            let body = RigidBodyBuilder::dynamic()
                .translation(Vector::new(x as f32, y as f32, z as f32))
                .linvel(Vector::new(
                    s.velocity[0] as f32,
                    s.velocity[1] as f32,
                    s.velocity[2] as f32,
                ))
                .can_sleep(false);
            let collider = ColliderBuilder::ball(r as f32)
                .mass(scene.sphere.mass as f32)
                .restitution(scene.contact.restitution as f32)
                .friction(scene.contact.friction as f32);
            world.insert(body, collider);
        }
        Ok(BareWorld {
            world,
            steps: 0,
            dt: scene.world_step,
        })
    }

    /// One rapier step.
    pub fn step(&mut self) {
        self.world.step();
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
        self.world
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
