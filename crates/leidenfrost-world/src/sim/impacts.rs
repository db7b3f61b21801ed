//! Stages 3 to 5 of a world step: the sphere-plate contacts start (rim walls, spheres lost over
//! the edge, new contacts solved at their crossing), the live chains advance, and contacts own
//! the normal motion until they release the sphere with its kick.

use super::contact::{Contact, ContactState, Normal};
use super::{Body, Cause, DeathRow, ImpactRow, Level, Observer, TRACE_INTERVAL, WAKE_SPEED, World};
use leidenfrost_model::bounce::DEFAULT_REST_HEIGHT;
use leidenfrost_model::chain::{ImpactConfig, ImpactRun};
use leidenfrost_model::error::{Error, Result};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier3d::prelude::*;
use rayon::prelude::*;
use std::time::Instant;

impl World {
    /// Stage 3: rim walls, spheres lost over the edge, and new contacts: a sphere that crossed
    /// into the plate while approaching starts one at the crossing, solved inside the step.
    pub(super) fn start_contacts(&mut self, observer: &mut dyn Observer) -> Result<()> {
        let dt = self.dt;
        let a_grav = [0.0, 0.0, -self.g];
        for i in 0..self.bodies.len() {
            let r = self.radii[i];
            let b = &mut self.bodies[i];
            if !b.active() {
                continue;
            }
            let (c, v) = (&mut self.centres[i], &mut self.vels[i]);
            // Only a sphere that was inside the wall can hit it; one that flew over stays out.
            if self.plate.inside_wall(self.prev_centres[i], r) {
                self.plate
                    .rim_bounce(c, v, r, self.scene.contact.restitution);
            }
            if !self.plate.covers(*c) {
                b.resting = false;
                b.contact = None;
                if c[2] < -1.0 {
                    b.lost = true;
                    self.rapier.world.bodies[b.handle].set_enabled(false);
                    observer.death(&DeathRow {
                        t: self.t,
                        id: i,
                        cause: Cause::Lost,
                        impacts: b.impacts,
                        mass: b.mass,
                    })?;
                }
                continue;
            }
            if b.contact.is_some() || b.resting {
                continue;
            }
            let (gap, nrm) = self.plate.gap_and_normal(*c, r);
            if gap >= 0.0 {
                continue;
            }
            let (g0, vn0) = self.prev[i];
            let an = dot(a_grav, nrm);
            let tau = crossing_time(g0, vn0, an, dt);
            let v_cross = vn0 + an * tau;
            if v_cross >= 0.0 {
                // Pushed into the plate while moving away (a collision): put it back.
                *c = self.plate.place(*c, r, 0.0);
                b.dirty = true;
                continue;
            }
            let speed = -v_cross;
            let normal = match b.level {
                Level::Chain => {
                    let mut cfg =
                        ImpactConfig::from_speed(b.params, self.numerics, speed, self.plate.hot);
                    cfg.trace_interval = b.traced.then_some(TRACE_INTERVAL);
                    let started = Instant::now();
                    let run = ImpactRun::start(&cfg).map_err(|e| e.with_step_field("model.dt"))?;
                    self.chain_wall += started.elapsed().as_secs_f64();
                    Normal::Chain(Box::new(run))
                }
                Level::Map => {
                    let m = self
                        .map
                        .as_ref()
                        .ok_or_else(|| Error::Internal("map level without a map".into()))?;
                    if !m.covers(speed) {
                        self.map_extrapolated += 1;
                    }
                    let (release_speed, contact_time) = m.response(b.mass, speed);
                    Normal::Timed {
                        contact_time,
                        release_speed,
                    }
                }
                Level::Restitution => Normal::Timed {
                    contact_time: b.params.sphere.hertz_contact_time(speed),
                    release_speed: self.scene.model.restitution * speed,
                },
            };
            b.contact = Some(Contact {
                start: self.t - dt + tau,
                v_in: speed,
                step: self.steps,
                normal,
            });
            b.dirty = true;
        }
        Ok(())
    }

    /// Stage 4: live chains advance to the end of the step, in parallel; each is independent,
    /// so the result does not depend on the number of threads.
    pub(super) fn advance_chains(&mut self) -> Result<()> {
        let started = Instant::now();
        let result = self.advance_chains_inner();
        self.chain_wall += started.elapsed().as_secs_f64();
        result
    }

    fn advance_chains_inner(&mut self) -> Result<()> {
        let t = self.t;
        let advance = |b: &mut Body| b.contact.as_mut().and_then(|c| c.advance_to(t).err());
        let live = self
            .bodies
            .iter()
            .filter(|b| b.contact.as_ref().is_some_and(Contact::is_live))
            .count();
        // Waking the pool costs more than one contact's step: go parallel from two up.
        let failure = if live >= 2 {
            let bodies = &mut self.bodies;
            self.pool
                .install(|| {
                    bodies
                        .par_iter_mut()
                        .filter_map(advance)
                        .collect::<Vec<_>>()
                })
                .into_iter()
                .next()
        } else {
            self.bodies.iter_mut().find_map(advance)
        };
        match failure {
            Some(e) => Err(e.with_step_field("model.dt")),
            None => Ok(()),
        }
    }

    /// Stage 5: contacts own the normal motion; finished ones release the sphere with its
    /// kick; resting spheres stay pinned and slide against friction.
    pub(super) fn apply_contacts(&mut self, observer: &mut dyn Observer) -> Result<()> {
        let (dt, g, t) = (self.dt, self.g, self.t);
        let friction = self.scene.contact.friction;
        for i in 0..self.bodies.len() {
            let r = self.radii[i];
            let b = &mut self.bodies[i];
            if !b.active() {
                continue;
            }
            let c = self.centres[i];
            let (_, nrm) = self.plate.gap_and_normal(c, r);
            let v = self.vels[i];
            let vn = dot(v, nrm);
            let vt = [v[0] - vn * nrm[0], v[1] - vn * nrm[1], v[2] - vn * nrm[2]];
            if b.resting {
                if vn > WAKE_SPEED {
                    // Knocked off the plate by a collision: free again.
                    b.resting = false;
                    continue;
                }
                b.dirty = true;
                // Pinned to the plate along the normal; slides against Coulomb friction.
                let speed = dot(vt, vt).sqrt();
                let slowed = (speed - friction * g * dt).max(0.0);
                let vt_rest = if speed > 0.0 {
                    scale(vt, slowed / speed)
                } else {
                    vt
                };
                self.centres[i] = self.plate.place(c, r, 0.0);
                self.vels[i] = vt_rest;
                continue;
            }
            let Some(contact) = b.contact.as_ref() else {
                continue;
            };
            let state = contact.state(t);
            b.dirty = true;
            if !state.done {
                self.centres[i] = self.plate.place(c, r, state.offset);
                self.vels[i] = add(vt, scale(nrm, state.normal_speed));
                continue;
            }
            // Release: fly the rest of the step ballistically along the normal.
            self.release(i, &state, vt, nrm, observer)?;
        }
        Ok(())
    }
    /// Stage 5 for a contact that ended in this step (`state`): the sphere `i` leaves with its
    /// kick (normal `nrm`, tangential velocity `vt` [m/s]), its impact is reported, and it ages
    /// (mass boiled off, fracture) or comes to rest.
    fn release(
        &mut self,
        i: usize,
        state: &ContactState,
        vt: [f64; 3],
        nrm: [f64; 3],
        observer: &mut dyn Observer,
    ) -> Result<()> {
        let (g, t) = (self.g, self.t);
        let an = dot([0.0, 0.0, -g], nrm);
        let kicks = self.scene.kicks;
        let planar = self.scene.dimensions == 2;
        let c = self.centres[i];
        let r = self.radii[i];
        let b = &mut self.bodies[i];
        // Release: fly the rest of the step ballistically along the normal.
        let contact = b.contact.take().expect("checked above");
        let tau = (t - state.end).max(0.0);
        let gap = state.offset + state.normal_speed * tau + 0.5 * an * tau * tau;
        let vn_out = state.normal_speed + an * tau;
        let mut vt_out = scale(vt, kicks.retention);
        if self.plate.hot && kicks.fraction > 0.0 {
            let sigma = kicks.fraction * state.release_speed;
            let (e1, e2) = tangent_basis(nrm);
            let k1: f64 = StandardNormal.sample(&mut b.rng);
            let k2: f64 = StandardNormal.sample(&mut b.rng);
            let k2 = if planar { 0.0 } else { k2 };
            vt_out = add(vt_out, add(scale(e1, sigma * k1), scale(e2, sigma * k2)));
        }
        let (v_in, start) = (contact.v_in, contact.start);
        let started = Instant::now();
        let live = contact.is_live();
        let done = contact.finish(b.mass)?;
        if live {
            self.chain_wall += started.elapsed().as_secs_f64();
        }
        let row = ImpactRow {
            t: start,
            id: i,
            v_in,
            v_out: state.release_speed,
            energy_change: done.energy_change,
            contact_time: done.contact_time,
            mass: b.mass,
        };
        observer.impact(&row)?;
        if b.traced && !done.trace.is_empty() {
            observer.chain_trace(i, &done.trace)?;
        }
        self.impacts += 1;
        b.impacts += 1;
        self.bounce_height_sum += row.v_out * row.v_out / (2.0 * g);
        let Some(r) = self.age(i, c, r, observer)? else {
            return Ok(());
        };
        let b = &mut self.bodies[i];
        // At rest once the rebound is below 0.1 mm, unless the hot plate is pumping it up.
        let release = state.release_speed;
        let gaining = self.plate.hot && release >= v_in;
        if release * release / (2.0 * g) < DEFAULT_REST_HEIGHT && !gaining {
            b.resting = true;
            self.centres[i] = self.plate.place(c, r, 0.0);
            self.vels[i] = vt_out;
        } else {
            self.centres[i] = self.plate.place(c, r, gap.max(0.0));
            self.vels[i] = add(vt_out, scale(nrm, vn_out));
        }
        Ok(())
    }

    /// The ageing of sphere `i` (radius `r` [m], landed at `c` [m]) at the end of an impact: a
    /// hot impact boils off mass (the sphere shrinks, or leaves below its least mass), and it
    /// may fracture. The sphere's radius now, or None if it left or broke.
    fn age(
        &mut self,
        i: usize,
        c: [f64; 3],
        r: f64,
        observer: &mut dyn Observer,
    ) -> Result<Option<f64>> {
        let Some(ageing) = self.ageing else {
            return Ok(Some(r));
        };
        let t = self.t;
        let mut r = r;
        let b = &mut self.bodies[i];
        if self.plate.hot && ageing.mass_loss > 0.0 {
            b.hot_impacts += 1;
            // M - n dm, not repeated subtraction: exact to round-off after any n.
            let mass = self.sphere.mass - b.hot_impacts as f64 * ageing.mass_loss;
            if mass < ageing.min_mass_fraction * self.sphere.mass {
                b.death = Some(Cause::BoiledAway);
                self.rapier.world.bodies[b.handle].set_enabled(false);
                observer.death(&DeathRow {
                    t,
                    id: i,
                    cause: Cause::BoiledAway,
                    impacts: b.impacts,
                    mass,
                })?;
                return Ok(None);
            }
            b.mass = mass;
            b.params = self.params.with_mass(mass);
            r = b.params.sphere.radius();
            self.radii[i] = r;
            let collider = &mut self.rapier.world.colliders[b.collider];
            collider.set_shape(SharedShape::ball(r as f32));
            collider.set_mass(mass as f32);
        }
        if let Some(k) = ageing.fracture_mean_impacts
            && b.fracture_rng.random::<f64>() < 1.0 / k
        {
            // Broken, it lies where it landed and sticks (Supplementary Video 1,
            // part 2): a fixed obstacle from now on.
            b.death = Some(Cause::Fracture);
            let p = self.plate.place(c, r, 0.0);
            self.centres[i] = p;
            self.vels[i] = [0.0; 3];
            let body = &mut self.rapier.world.bodies[b.handle];
            body.set_translation(Vector::new(p[0] as f32, p[1] as f32, p[2] as f32), true);
            body.set_linvel(Vector::ZERO, true);
            body.set_body_type(RigidBodyType::Fixed, true);
            observer.death(&DeathRow {
                t,
                id: i,
                cause: Cause::Fracture,
                impacts: b.impacts,
                mass: b.mass,
            })?;
            return Ok(None);
        }
        Ok(Some(r))
    }
}

/// Time in [0, dt] at which g0 + vn0 s + an s^2 / 2 first reaches zero (gap g0 > 0 closing).
fn crossing_time(g0: f64, vn0: f64, an: f64, dt: f64) -> f64 {
    if g0.is_nan() || g0 <= 0.0 || g0.is_infinite() {
        return 0.0;
    }
    // Solve 0.5 an s^2 + vn0 s + g0 = 0 for the smallest positive root.
    let (a, b, c) = (0.5 * an, vn0, g0);
    let s = if a.abs() < 1e-300 {
        if b < 0.0 { -c / b } else { dt }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            dt
        } else {
            // Numerically stable roots.
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            let roots = [q / a, if q != 0.0 { c / q } else { f64::INFINITY }];
            roots
                .into_iter()
                .filter(|r| *r >= 0.0)
                .fold(f64::INFINITY, f64::min)
        }
    };
    s.clamp(0.0, dt)
}

pub(super) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: [f64; 3], k: f64) -> [f64; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// Two unit vectors spanning the plane normal to `n`; the first lies in the x-z plane.
fn tangent_basis(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let e1 = {
        let t = [n[2], 0.0, -n[0]];
        let l = (t[0] * t[0] + t[2] * t[2]).sqrt();
        if l > 1e-12 {
            scale(t, 1.0 / l)
        } else {
            [1.0, 0.0, 0.0]
        }
    };
    let e2 = [
        n[1] * e1[2] - n[2] * e1[1],
        n[2] * e1[0] - n[0] * e1[2],
        n[0] * e1[1] - n[1] * e1[0],
    ];
    (e1, e2)
}
