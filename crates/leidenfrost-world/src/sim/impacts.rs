//! Stages 3 to 5 of a world step: the sphere-plate contacts start (rim walls, spheres lost over
//! the edge, new contacts solved at their crossing), the live chains advance, and contacts own
//! the normal motion until they release the sphere with its kick.

use super::contact::{Contact, ContactState, Normal};
use super::pool::Stage;
use super::{
    Body, Cause, DeathRow, ImpactRow, Level, Observer, PARALLEL_CHUNK, TRACE_INTERVAL, WAKE_SPEED,
    World,
};
use leidenfrost_model::bounce::DEFAULT_REST_HEIGHT;
use leidenfrost_model::chain::{ImpactConfig, ImpactRun};
use leidenfrost_model::error::{Error, Result};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier3d::prelude::*;
use rayon::prelude::*;
use std::time::Instant;

/// One sphere's index, bookkeeping, centre [m] and velocity [m/s], as the stages take them.
type SphereMut<'a> = (usize, ((&'a mut Body, &'a mut [f64; 3]), &'a mut [f64; 3]));

/// `one` for every sphere (its id, body, centre and velocity), on `pool` if `parallel`, else
/// here; what it returns, in sphere order either way.
fn per_sphere<T: Send>(
    parallel: bool,
    pool: &rayon::ThreadPool,
    (bodies, centres, vels): (&mut [Body], &mut [[f64; 3]], &mut [[f64; 3]]),
    one: impl Fn(SphereMut<'_>) -> Option<T> + Sync + Send,
) -> Vec<T> {
    if parallel {
        pool.install(|| {
            bodies
                .par_iter_mut()
                .zip(centres.par_iter_mut())
                .zip(vels.par_iter_mut())
                .enumerate()
                .with_min_len(PARALLEL_CHUNK)
                .filter_map(one)
                .collect()
        })
    } else {
        bodies
            .iter_mut()
            .zip(centres.iter_mut())
            .zip(vels.iter_mut())
            .enumerate()
            .filter_map(one)
            .collect()
    }
}

/// What stage 3 found for one sphere, for the world to apply in sphere order.
enum Started {
    /// It fell over the plate's edge.
    Lost,
    /// A contact began; whether the map extrapolated its response, whether it is a live chain.
    Contact { extrapolated: bool, live: bool },
    /// A live chain refused the impact.
    Failed(Error),
}

/// What stage 3 reads besides one sphere's own state.
struct StartInputs<'a> {
    plate: &'a crate::plate::Plate,
    rim_restitution: f64,
    restitution: f64,
    numerics: leidenfrost_model::chain::Numerics,
    map: Option<&'a crate::response::MapSet>,
    /// World time at the end of the step [s], the step [s], gravity [m/s^2].
    t: f64,
    dt: f64,
    g: f64,
    /// The world's step count (the step this contact starts in, for a checkpoint's replay).
    steps: u64,
}

impl StartInputs<'_> {
    /// Stage 3 for one sphere (`b`, centre `c` [m] and velocity `v` [m/s] after rapier's step,
    /// radius `r` [m]; centre `c0` [m] and (gap [m], normal speed [m/s]) `prev` at the step's
    /// start): rim wall, fall over the edge, or a new contact solved at its crossing.
    fn sphere(
        &self,
        b: &mut Body,
        c: &mut [f64; 3],
        v: &mut [f64; 3],
        r: f64,
        c0: [f64; 3],
        prev: (f64, f64),
    ) -> Option<Started> {
        if !b.active() {
            return None;
        }
        // Only a sphere that was inside the wall can hit it; one that flew over stays out.
        if self.plate.inside_wall(c0, r) {
            self.plate.rim_bounce(c, v, r, self.rim_restitution);
        }
        if !self.plate.covers(*c) {
            b.resting = false;
            b.contact = None;
            if c[2] < -1.0 {
                b.lost = true;
                return Some(Started::Lost);
            }
            return None;
        }
        if b.contact.is_some() || b.resting {
            return None;
        }
        let (gap, nrm) = self.plate.gap_and_normal(*c, r);
        if gap >= 0.0 {
            return None;
        }
        let (g0, vn0) = prev;
        let an = dot([0.0, 0.0, -self.g], nrm);
        let tau = crossing_time(g0, vn0, an, self.dt);
        let v_cross = vn0 + an * tau;
        if v_cross >= 0.0 {
            // Pushed into the plate while moving away (a collision): put it back.
            *c = self.plate.place(*c, r, 0.0);
            b.dirty = true;
            return None;
        }
        let speed = -v_cross;
        let mut extrapolated = false;
        let normal = match b.level {
            Level::Chain => {
                let mut cfg =
                    ImpactConfig::from_speed(b.params, self.numerics, speed, self.plate.hot);
                cfg.trace_interval = b.traced.then_some(TRACE_INTERVAL);
                match ImpactRun::start(&cfg) {
                    Ok(run) => Normal::Chain(Box::new(run)),
                    Err(e) => return Some(Started::Failed(e.with_step_field("model.dt"))),
                }
            }
            Level::Map => {
                let Some(m) = self.map else {
                    return Some(Started::Failed(Error::Internal(
                        "map level without a map".into(),
                    )));
                };
                extrapolated = !m.covers(speed);
                let (release_speed, contact_time) = m.response(b.mass, speed);
                Normal::Timed {
                    contact_time,
                    release_speed,
                }
            }
            Level::Restitution => Normal::Timed {
                contact_time: b.params.sphere.hertz_contact_time(speed),
                release_speed: self.restitution * speed,
            },
        };
        let live = matches!(normal, Normal::Chain(_));
        b.contact = Some(Contact {
            start: self.t - self.dt + tau,
            v_in: speed,
            step: self.steps,
            normal,
        });
        b.dirty = true;
        Some(Started::Contact { extrapolated, live })
    }
}

/// A contact that ended in this step, for the world to report and age in sphere order.
struct Released {
    /// The impact's row.
    row: ImpactRow,
    /// Its chain samples, if traced.
    trace: Vec<super::ChainSample>,
    /// Whether a live chain computed it.
    live: bool,
    /// Centre at the step's end, at the plate [m], and the plate's normal there.
    centre: [f64; 3],
    normal: [f64; 3],
    /// The flight after release to the step's end: gap [m] and normal speed [m/s] reached,
    /// tangential velocity with the kick [m/s].
    gap: f64,
    vn_out: f64,
    vt_out: [f64; 3],
}

/// What stage 5 reads besides one sphere's own state.
struct ApplyInputs<'a> {
    plate: &'a crate::plate::Plate,
    friction: f64,
    kicks: crate::scene::Kicks,
    planar: bool,
    /// World time at the end of the step [s], the step [s], gravity [m/s^2].
    t: f64,
    dt: f64,
    g: f64,
}

impl ApplyInputs<'_> {
    /// Stage 5 for sphere `i` (`b`, centre `c` [m], velocity `v` [m/s], radius `r` [m]): the
    /// contact's normal motion, or the resting slide; a contact that ended is released with its
    /// kick and returned for the world to report.
    fn sphere(
        &self,
        i: usize,
        b: &mut Body,
        c: &mut [f64; 3],
        v: &mut [f64; 3],
        r: f64,
    ) -> Option<Result<Released>> {
        if !b.active() {
            return None;
        }
        let (_, nrm) = self.plate.gap_and_normal(*c, r);
        let vn = dot(*v, nrm);
        let vt = [v[0] - vn * nrm[0], v[1] - vn * nrm[1], v[2] - vn * nrm[2]];
        if b.resting {
            if vn > WAKE_SPEED {
                // Knocked off the plate by a collision: free again.
                b.resting = false;
                return None;
            }
            b.dirty = true;
            // Pinned to the plate along the normal; slides against Coulomb friction.
            let speed = dot(vt, vt).sqrt();
            let slowed = (speed - self.friction * self.g * self.dt).max(0.0);
            let vt_rest = if speed > 0.0 {
                scale(vt, slowed / speed)
            } else {
                vt
            };
            *c = self.plate.place(*c, r, 0.0);
            *v = vt_rest;
            return None;
        }
        let state = b.contact.as_ref()?.state(self.t);
        b.dirty = true;
        if !state.done {
            *c = self.plate.place(*c, r, state.offset);
            *v = add(vt, scale(nrm, state.normal_speed));
            return None;
        }
        Some(self.release(i, b, *c, &state, vt, nrm))
    }

    /// The release of sphere `i` (at `c` [m]) whose contact ended in this step (`state`): it
    /// flies the rest of the step ballistically along the normal `nrm`, its tangential velocity
    /// `vt` [m/s] kept in part and kicked (hot plate).
    fn release(
        &self,
        i: usize,
        b: &mut Body,
        c: [f64; 3],
        state: &ContactState,
        vt: [f64; 3],
        nrm: [f64; 3],
    ) -> Result<Released> {
        let an = dot([0.0, 0.0, -self.g], nrm);
        let kicks = self.kicks;
        let contact = b.contact.take().expect("checked by the caller");
        let tau = (self.t - state.end).max(0.0);
        let gap = state.offset + state.normal_speed * tau + 0.5 * an * tau * tau;
        let vn_out = state.normal_speed + an * tau;
        let mut vt_out = scale(vt, kicks.retention);
        if self.plate.hot && kicks.fraction > 0.0 {
            let sigma = kicks.fraction * state.release_speed;
            let (e1, e2) = tangent_basis(nrm);
            let k1: f64 = StandardNormal.sample(&mut b.rng);
            let k2: f64 = StandardNormal.sample(&mut b.rng);
            let k2 = if self.planar { 0.0 } else { k2 };
            vt_out = add(vt_out, add(scale(e1, sigma * k1), scale(e2, sigma * k2)));
        }
        let (v_in, start) = (contact.v_in, contact.start);
        let live = contact.is_live();
        let done = contact.finish(b.mass)?;
        Ok(Released {
            row: ImpactRow {
                t: start,
                id: i,
                v_in,
                v_out: state.release_speed,
                energy_change: done.energy_change,
                contact_time: done.contact_time,
                mass: b.mass,
            },
            trace: done.trace,
            live,
            centre: c,
            normal: nrm,
            gap,
            vn_out,
            vt_out,
        })
    }
}

impl World {
    /// Whether the per-sphere stage `stage` goes to the pool: with more than one worker, enough
    /// spheres (`PoolChoice::new`'s eligibility), and the pool measured cheaper for it (the
    /// result is the same either way).
    pub(super) fn parallel_stage(&self, stage: Stage) -> bool {
        self.pool_choice[stage as usize].parallel()
    }

    /// Stage 3: rim walls, spheres lost over the edge, and new contacts: a sphere that crossed
    /// into the plate while approaching starts one at the crossing, solved inside the step.
    /// Each sphere on its own (in parallel for crowds), then what concerns the whole world
    /// (rapier, the observer, the counts) in sphere order.
    pub(super) fn start_contacts(&mut self, observer: &mut dyn Observer) -> Result<()> {
        let started = Instant::now();
        let parallel = self.parallel_stage(Stage::Start);
        let World {
            bodies,
            centres,
            vels,
            radii,
            prev_centres,
            prev,
            pool,
            pool_choice,
            ..
        } = self;
        let inputs = StartInputs {
            plate: &self.plate,
            rim_restitution: self.scene.contact.restitution,
            restitution: self.scene.model.restitution,
            numerics: self.numerics,
            map: self.map.as_ref(),
            t: self.t,
            dt: self.dt,
            g: self.g,
            steps: self.steps,
        };
        let one = |(i, ((b, c), v)): SphereMut<'_>| {
            inputs
                .sphere(b, c, v, radii[i], prev_centres[i], prev[i])
                .map(|e| (i, e))
        };
        let events: Vec<(usize, Started)> = pool_choice[Stage::Start as usize]
            .timed(parallel, || {
                per_sphere(parallel, pool, (bodies, centres, vels), one)
            });
        let mut any_live = false;
        for (i, event) in events {
            match event {
                Started::Lost => {
                    let b = &self.bodies[i];
                    self.rapier.world.bodies[b.handle].set_enabled(false);
                    observer.death(&DeathRow {
                        t: self.t,
                        id: i,
                        cause: Cause::Lost,
                        impacts: b.impacts,
                        mass: b.mass,
                    })?;
                }
                Started::Contact { extrapolated, live } => {
                    self.map_extrapolated += usize::from(extrapolated);
                    any_live |= live;
                }
                Started::Failed(e) => return Err(e),
            }
        }
        if any_live {
            self.chain_wall += started.elapsed().as_secs_f64();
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
        let advance = |(i, b): (usize, &mut Body)| {
            b.contact
                .as_mut()
                .and_then(|c| c.advance_to(t).err())
                .map(|e| (i, e))
        };
        let is_live = |b: &Body| b.contact.as_ref().is_some_and(Contact::is_live);
        let live = self.bodies.iter().filter(|b| is_live(b)).count();
        // Waking the pool costs more than one contact's step: go parallel from two up (and never
        // on one worker, where the hand-off to it would only add a wake-up per step), each live
        // chain a task of its own (they are few and their costs unequal, so a worker that took
        // a range of spheres would leave the other idle); the rest, cheap, stay here.
        let failure = if live >= 2 && self.pool.current_num_threads() > 1 {
            let (chains, rest): (Vec<_>, Vec<_>) = self
                .bodies
                .iter_mut()
                .enumerate()
                .partition(|(_, b)| is_live(b));
            let mut failed: Vec<(usize, Error)> = self.pool.install(|| {
                chains
                    .into_par_iter()
                    .with_max_len(1)
                    .filter_map(advance)
                    .collect()
            });
            failed.extend(rest.into_iter().filter_map(advance));
            failed.into_iter().min_by_key(|(i, _)| *i)
        } else {
            self.bodies.iter_mut().enumerate().find_map(advance)
        };
        match failure {
            Some((_, e)) => Err(e.with_step_field("model.dt")),
            None => Ok(()),
        }
    }

    /// Stage 5: contacts own the normal motion; finished ones release the sphere with its
    /// kick; resting spheres stay pinned and slide against friction. Each sphere on its own (in
    /// parallel for crowds), then the releases' reports and ageing in sphere order.
    pub(super) fn apply_contacts(&mut self, observer: &mut dyn Observer) -> Result<()> {
        let started = Instant::now();
        let parallel = self.parallel_stage(Stage::Apply);
        let World {
            bodies,
            centres,
            vels,
            radii,
            pool,
            pool_choice,
            ..
        } = self;
        let inputs = ApplyInputs {
            plate: &self.plate,
            friction: self.scene.contact.friction,
            kicks: self.scene.kicks,
            planar: self.scene.dimensions == 2,
            t: self.t,
            dt: self.dt,
            g: self.g,
        };
        let one =
            |(i, ((b, c), v)): SphereMut<'_>| inputs.sphere(i, b, c, v, radii[i]).map(|e| (i, e));
        let releases: Vec<(usize, Result<Released>)> = pool_choice[Stage::Apply as usize]
            .timed(parallel, || {
                per_sphere(parallel, pool, (bodies, centres, vels), one)
            });
        let any_live = releases
            .iter()
            .any(|(_, r)| r.as_ref().is_ok_and(|r| r.live));
        let result = releases
            .into_iter()
            .try_for_each(|(i, r)| self.release(i, r?, observer));
        if any_live {
            self.chain_wall += started.elapsed().as_secs_f64();
        }
        result
    }

    /// Stage 5 for a contact that ended in this step: the impact of sphere `i` is reported, and
    /// the sphere ages (mass boiled off, fracture) or comes to rest, or flies off with its kick.
    fn release(&mut self, i: usize, rel: Released, observer: &mut dyn Observer) -> Result<()> {
        let g = self.g;
        observer.impact(&rel.row)?;
        let b = &mut self.bodies[i];
        if b.traced && !rel.trace.is_empty() {
            observer.chain_trace(i, &rel.trace)?;
        }
        self.impacts += 1;
        b.impacts += 1;
        self.bounce_height_sum += rel.row.v_out * rel.row.v_out / (2.0 * g);
        let c = rel.centre;
        let Some(r) = self.age(i, c, self.radii[i], observer)? else {
            return Ok(());
        };
        let b = &mut self.bodies[i];
        // At rest once the rebound is below 0.1 mm, unless the hot plate is pumping it up.
        let (release, v_in) = (rel.row.v_out, rel.row.v_in);
        let gaining = self.plate.hot && release >= v_in;
        if release * release / (2.0 * g) < DEFAULT_REST_HEIGHT && !gaining {
            b.resting = true;
            self.centres[i] = self.plate.place(c, r, 0.0);
            self.vels[i] = rel.vt_out;
        } else {
            self.centres[i] = self.plate.place(c, r, rel.gap.max(0.0));
            self.vels[i] = add(rel.vt_out, scale(rel.normal, rel.vn_out));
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
