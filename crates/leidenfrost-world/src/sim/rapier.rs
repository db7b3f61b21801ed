//! The rapier adapter: the world's rapier side (spheres only, gravity read with rapier's lag),
//! the spheres' bodies, shared with the bare baseline world, and the stages that move the
//! world's f64 state into and out of rapier.

use super::{Body, PARALLEL_CHUNK, Stage, World};
use crate::scene::Scene;
use leidenfrost_model::material::Sphere;
use rapier3d::prelude::*;
use rayon::prelude::*;

/// Rapier's side of the world.
pub(crate) struct Rapier {
    pub(crate) world: PhysicsWorld,
    /// How far rapier's stored vertical velocity lies above the true one, g dt / (2 k) for k
    /// solver substeps [m/s] (see the module docs).
    pub(crate) lag: f64,
}

impl World {
    /// Stage 6: the f64 state of the spheres the coupling changed back into rapier (the others
    /// are rapier's own, read exactly), their dominance, and continuous collision detection
    /// for the spheres fast enough to need it.
    pub(super) fn write_state(&mut self) {
        let planar = self.scene.dimensions == 2;
        let lag = self.rapier.lag;
        for (i, b) in self.bodies.iter_mut().enumerate() {
            if !b.active() {
                continue;
            }
            // A sphere held by the plate (in contact or resting) does not give way to a free
            // one: rapier treats it as infinitely heavy in their collision.
            let held = b.contact.is_some() || b.resting;
            let (c, v) = (self.centres[i], self.vels[i]);
            let quarter_radius = 0.25 * self.radii[i];
            let fast = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() * self.dt > quarter_radius;
            // Touch rapier's body only for a change: a free flight is rapier's own.
            if held == b.held && fast == b.ccd && !b.dirty {
                continue;
            }
            let body = &mut self.rapier.world.bodies[b.handle];
            if held != b.held {
                body.set_dominance_group(if held { 1 } else { 0 });
                b.held = held;
            }
            if fast != b.ccd {
                body.enable_ccd(fast);
                b.ccd = fast;
            }
            if !b.dirty {
                continue;
            }
            b.dirty = false;
            let y = if planar { 0.0 } else { c[1] };
            let vy = if planar { 0.0 } else { v[1] };
            body.set_translation(Vector::new(c[0] as f32, y as f32, c[2] as f32), true);
            body.set_linvel(
                Vector::new(v[0] as f32, vy as f32, (v[2] + lag) as f32),
                true,
            );
        }
    }

    /// Centres and velocities from rapier, its velocities less its lag (see the module docs).
    pub(super) fn read_state(&mut self) {
        let lag = self.rapier.lag;
        let rapier_bodies = &self.rapier.world.bodies;
        // Bodies by `&mut` only because a live chain is not `Sync`; each is only read.
        let one = |((b, c), v): ((&mut Body, &mut [f64; 3]), &mut [f64; 3])| {
            let body = &rapier_bodies[b.handle];
            let p = body.translation();
            *c = [p.x as f64, p.y as f64, p.z as f64];
            *v = if body.is_dynamic() {
                let u = body.linvel();
                [u.x as f64, u.y as f64, u.z as f64 - lag]
            } else {
                [0.0; 3]
            };
        };
        let parallel = self.parallel_stage(Stage::Read);
        let (bodies, centres, vels) = (&mut self.bodies, &mut self.centres, &mut self.vels);
        let pool = &self.pool;
        self.pool_choice[Stage::Read as usize].timed(parallel, || {
            if parallel {
                pool.install(|| {
                    bodies
                        .par_iter_mut()
                        .zip(centres.par_iter_mut())
                        .zip(vels.par_iter_mut())
                        .with_min_len(PARALLEL_CHUNK)
                        .for_each(one);
                });
            } else {
                bodies
                    .iter_mut()
                    .zip(centres.iter_mut())
                    .zip(vels.iter_mut())
                    .for_each(one);
            }
        });
    }
}

impl Rapier {
    /// A world of spheres only, with gravity `g` [m/s^2] along -z, without the plate
    /// (the coupling owns every sphere-plate contact), with rapier's tolerances at the scale of
    /// the spheres: its default length unit of a metre fattens every sphere's broad-phase box by
    /// 4 cm, which for 1.5 cm spheres makes ~10 candidate pairs per sphere instead of ~0.2.
    pub(crate) fn new(dt: f64, diameter: f64, g: f64) -> Rapier {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -g as f32);
        world.integration_parameters = rapier_parameters(dt, diameter);
        let substeps = world.integration_parameters.num_solver_iterations.max(1) as f64;
        Rapier {
            world,
            lag: g * dt / (2.0 * substeps),
        }
    }

    /// Adds a sphere with its centre at `centre` [m] moving at `velocity` [m/s].
    pub(crate) fn add_sphere(
        &mut self,
        centre: [f64; 3],
        velocity: [f64; 3],
        sphere: &Sphere,
        scene: &Scene,
    ) -> (RigidBodyHandle, ColliderHandle) {
        let locked = if scene.dimensions == 2 {
            LockedAxes::TRANSLATION_LOCKED_Y
        } else {
            LockedAxes::empty()
        };
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(
                centre[0] as f32,
                centre[1] as f32,
                centre[2] as f32,
            ))
            // Stored with rapier's lag (see the module docs).
            .linvel(Vector::new(
                velocity[0] as f32,
                velocity[1] as f32,
                (velocity[2] + self.lag) as f32,
            ))
            .locked_axes(locked)
            .can_sleep(false);
        let collider = ColliderBuilder::ball(sphere.radius() as f32)
            .mass(sphere.mass as f32)
            .restitution(scene.contact.restitution as f32)
            .friction(scene.contact.friction as f32);
        self.world.insert(body, collider)
    }
}

/// Rapier's parameters for spheres of `diameter` [m] stepped by `dt` [s] (shared with the bare
/// baseline world).
pub fn rapier_parameters(dt: f64, diameter: f64) -> IntegrationParameters {
    let mut p = IntegrationParameters {
        dt: dt as f32,
        ..IntegrationParameters::default()
    };
    // Tolerances at the spheres' scale (see `Rapier::new`), with the absolute speed cap kept
    // at rapier's 400 m/s of its default metre.
    p.length_unit = diameter as f32;
    p.normalized_max_linear_velocity = 400.0 / p.length_unit;
    // Reused contact points let small fast balls pass through each other.
    p.contact_recycling = false;
    p
}
#[cfg(test)]
mod tests {
    use super::*;

    /// A sphere in rapier's free flight, read as the world reads it, follows the exact parabola
    /// (to f32 round-off), which the world's impact speeds rely on.
    #[test]
    fn rapier_free_flight_read_with_the_lag_is_the_exact_parabola() {
        for (g, dt) in [(9.8, 1e-3), (1.62, 1e-3), (9.8, 2e-4)] {
            let mut r = Rapier::new(dt, 0.015, g);
            let (z0, v0) = (0.5, 1.2);
            let scene = Scene::default();
            let (h, _) = r.add_sphere([0.0, 0.0, z0], [0.3, 0.0, v0], &scene.sphere, &scene);
            let steps = 300;
            for _ in 0..steps {
                r.world.step();
            }
            let t = steps as f64 * dt;
            let b = &r.world.bodies[h];
            let z = b.translation().z as f64;
            let vz = b.linvel().z as f64 - r.lag;
            let (z_exact, vz_exact) = (z0 + v0 * t - 0.5 * g * t * t, v0 - g * t);
            // f32 positions over 1200 substeps: ~1e-5 m of round-off; a wrong lag (g dt/2) would be
            // 1e-4 m off.
            assert!(
                (z - z_exact).abs() < 1e-5,
                "g {g}, dt {dt}: z {z} vs {z_exact}"
            );
            assert!(
                (vz - vz_exact).abs() < 2e-5,
                "g {g}, dt {dt}: vz {vz} vs {vz_exact}"
            );
            assert!((b.translation().x as f64 - 0.3 * t).abs() < 1e-6);
        }
    }
}
