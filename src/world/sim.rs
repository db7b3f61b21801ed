//! The many-sphere world: rapier moves the spheres and resolves sphere-sphere collisions; each
//! sphere-plate impact is a per-contact subsystem that owns the sphere's normal motion.
//!
//! Gravity is applied by the world as half kicks around each rapier step (rapier runs without
//! gravity), which makes free flights exact parabolas: velocity Verlet instead of rapier's
//! symplectic Euler, whose position lags by g dt t / 2 and would bias impact speeds by ~1 %.

use super::plate::PlateGeometry;
use super::response::{ResponseMap, cache_dir};
use super::scene::{Fidelity, Scene};
use crate::chain::{ChainParams, ImpactRun};
use crate::error::{Error, Result};
use crate::studies::Numerics;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier3d::prelude::*;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Rebound height below which a sphere has come to rest on the plate [m].
pub const REST_HEIGHT: f64 = 1e-4;

/// Outward normal speed that lifts a resting sphere off the plate (a collision) [m/s].
const WAKE_SPEED: f64 = 1e-3;

/// Sampling interval of chain traces of recorded spheres [s].
const TRACE_INTERVAL: f64 = 2e-5;

/// Normal-response model of one sphere's impacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// The live chain model.
    Chain,
    /// The chain's response map.
    Map,
    /// A constant coefficient of restitution.
    Restitution,
}

/// One row of the tracks table.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct TrackRow {
    /// Time [s].
    pub t: f64,
    /// Sphere id.
    pub id: usize,
    /// Centre position [m].
    pub x: f64,
    /// Centre position [m].
    pub y: f64,
    /// Centre position [m] (height; the plate's surface is z = 0 at its centre).
    pub z: f64,
    /// Velocity [m/s].
    pub vx: f64,
    /// Velocity [m/s].
    pub vy: f64,
    /// Velocity [m/s].
    pub vz: f64,
}

/// One row of the impacts table.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct ImpactRow {
    /// Time of first touch [s].
    pub t: f64,
    /// Sphere id.
    pub id: usize,
    /// Normal impact speed [m/s].
    pub v_in: f64,
    /// Normal release speed, sqrt(2 g rebound height) [m/s].
    pub v_out: f64,
    /// Kinetic energy gained (+) or lost (-) in the normal motion [J].
    pub energy_change: f64,
    /// Contact time [s].
    pub contact_time: f64,
    /// Sphere mass [kg].
    pub mass: f64,
}

/// Chain detail of a recorded sphere: (t [s], gap [m], pressure [Pa]).
pub type ChainSample = (f64, f64, f64);

/// Summary of a run.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Number of spheres.
    pub spheres: usize,
    /// Simulated time [s].
    pub duration: f64,
    /// Sphere-plate impacts completed.
    pub impacts: usize,
    /// Mean rebound height over the impacts, v_out^2 / 2g [m].
    pub mean_bounce_height: f64,
    /// Mean horizontal speed over the track samples [m/s].
    pub mean_horizontal_speed: f64,
    /// Largest horizontal speed in the track samples [m/s].
    pub max_horizontal_speed: f64,
    /// Fidelity asked for.
    pub fidelity: Fidelity,
    /// Spheres at each level: chain, map, restitution.
    pub levels: [usize; 3],
    /// Whether the response map came from the disk cache (None if no map was needed).
    pub map_from_cache: Option<bool>,
    /// Map impacts outside the tabulated speed range (extrapolated at the end point's
    /// restitution and contact time; widen `model.map_speed_range` if not 0).
    pub map_extrapolated: usize,
    /// Spheres at rest at the end.
    pub resting: usize,
    /// Spheres that left the plate over its edge and fell.
    pub lost: usize,
    /// Whether the run was interrupted before its duration.
    pub interrupted: bool,
    /// World steps taken.
    pub steps: u64,
    /// Wall-clock time [s].
    pub wall_seconds: f64,
    /// Simulated time over wall time [-].
    pub realtime_factor: f64,
}

enum Model {
    Chain(Box<ImpactRun>),
    Timed {
        contact_time: f64,
        release_speed: f64,
    },
}

struct Contact {
    /// World time of first touch [s].
    start: f64,
    /// Normal impact speed [m/s].
    v_in: f64,
    model: Model,
}

struct Sphere {
    handle: RigidBodyHandle,
    level: Level,
    rng: ChaCha8Rng,
    contact: Option<Contact>,
    resting: bool,
    lost: bool,
    traced: bool,
}

/// Called at every track sample with (t [s], sphere centres [m]).
pub type FrameHook = Box<dyn FnMut(f64, &[[f64; 3]]) -> Result<()>>;
/// Called at every completed impact.
pub type ImpactHook = Box<dyn FnMut(&ImpactRow) -> Result<()>>;
/// Called with a recorded sphere's id and chain samples at the end of each of its impacts.
pub type ChainTraceHook = Box<dyn FnMut(usize, &[ChainSample]) -> Result<()>>;

/// What a run asks for besides the scene.
#[derive(Default)]
pub struct RunOptions {
    /// Overrides the scene's fidelity.
    pub fidelity: Option<Fidelity>,
    /// Overrides the scene's duration [s].
    pub duration: Option<f64>,
    /// Worker threads for the contacts (0: all cores); the results do not depend on it.
    pub threads: usize,
    /// Set to stop the run early (Ctrl-C); the outputs are completed.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Called at every track sample with (t, centres) — for the recorder and progress.
    pub on_frame: Option<FrameHook>,
    /// Called at every completed impact.
    pub on_impact: Option<ImpactHook>,
    /// Called with each recorded sphere's chain samples at the end of each of its impacts.
    pub on_chain_trace: Option<ChainTraceHook>,
}

/// Everything a run produced.
pub struct RunOutput {
    /// The summary.
    pub summary: RunSummary,
    /// Track samples.
    pub tracks: Vec<TrackRow>,
    /// Impacts.
    pub impacts: Vec<ImpactRow>,
}

/// The level each sphere gets for a fidelity: `auto` is the response map (the chain's own
/// response at a fraction of its cost), with the live chain for spheres whose gap and pressure
/// the scene records.
pub fn levels(fidelity: Fidelity, n: usize, traced: &[usize]) -> Vec<Level> {
    (0..n)
        .map(|i| match fidelity {
            Fidelity::Chain => Level::Chain,
            Fidelity::Map => Level::Map,
            Fidelity::Restitution => Level::Restitution,
            Fidelity::Auto if traced.contains(&i) => Level::Chain,
            Fidelity::Auto => Level::Map,
        })
        .collect()
}

/// Runs a scene.
pub fn run(scene: &Scene, mut opts: RunOptions) -> Result<RunOutput> {
    let wall = Instant::now();
    let fidelity = opts.fidelity.unwrap_or(scene.fidelity);
    let duration = opts.duration.unwrap_or(scene.duration);
    crate::error::check_range("duration", duration, 1e-6, 1e5)?;
    let plate = PlateGeometry::new(&scene.plate);
    let sphere = scene.sphere;
    let r = sphere.radius();
    let mass = sphere.mass;
    let params: ChainParams = scene.model.chain_params(&sphere);
    params.validate()?;
    let g = params.gravity;
    let num = Numerics {
        stepper: scene.model.stepper,
        dt: scene.model.dt,
        accuracy: scene.model.accuracy,
    };
    let dt = scene.world_step;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| Error::invalid("threads", opts.threads, &e.to_string()))?;
    let specs = scene.initial_spheres();
    let n = specs.len();
    let traced = &scene.output.trace_spheres;
    let lv = levels(fidelity, n, traced);
    let mut map_from_cache = None;
    let map = if lv.contains(&Level::Map) {
        let (m, cached) = ResponseMap::cached(
            &cache_dir(),
            &params,
            plate.hot,
            &num,
            scene.model.map_points,
            scene.model.map_speed_range,
        )?;
        map_from_cache = Some(cached);
        Some(m)
    } else {
        None
    };

    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = dt as f32;
    // Reused contact points let small fast balls pass through each other.
    world.integration_parameters.contact_recycling = false;
    let locked = if scene.dimensions == 2 {
        LockedAxes::TRANSLATION_LOCKED_Y
    } else {
        LockedAxes::empty()
    };
    // The plate is a fixed collider in a group the spheres do not collide with: rapier never
    // forms a sphere-plate pair, the coupling owns those.
    const SPHERES: Group = Group::GROUP_1;
    const PLATE: Group = Group::GROUP_2;
    let plate_groups = InteractionGroups::new(PLATE, Group::NONE, InteractionTestMode::And);
    let sphere_groups = InteractionGroups::new(SPHERES, SPHERES, InteractionTestMode::And);
    world.insert_collider(plate_collider(&plate)?.collision_groups(plate_groups), None);
    let mut spheres: Vec<Sphere> = Vec::with_capacity(n);
    for (id, s) in specs.iter().enumerate() {
        let (x, y) = (s.position[0], s.position[1]);
        let z = plate.surface_height(x, y) + s.position[2] + r;
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(x as f32, y as f32, z as f32))
            .linvel(Vector::new(
                s.velocity[0] as f32,
                s.velocity[1] as f32,
                s.velocity[2] as f32,
            ))
            .locked_axes(locked)
            .ccd_enabled(true)
            .can_sleep(false);
        let collider = ColliderBuilder::ball(r as f32)
            .mass(mass as f32)
            .restitution(scene.contact.restitution as f32)
            .friction(scene.contact.friction as f32)
            .collision_groups(sphere_groups);
        let (handle, _) = world.insert(body, collider);
        let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
        rng.set_stream(id as u64);
        spheres.push(Sphere {
            handle,
            level: lv[id],
            rng,
            contact: None,
            resting: false,
            lost: false,
            traced: traced.contains(&id),
        });
    }

    let mut tracks = Vec::new();
    let mut impacts: Vec<ImpactRow> = Vec::new();
    let mut t = 0.0f64;
    let mut steps: u64 = 0;
    let mut next_track = 0.0f64;
    let mut interrupted = false;
    let mut map_extrapolated = 0usize;
    let mut hspeed_sum = 0.0;
    let mut hspeed_max: f64 = 0.0;
    let mut hspeed_count = 0usize;
    let total_steps = (duration / dt).round().max(1.0) as u64;
    let pb = crate::progress::bar(total_steps, "run: world steps");
    let mut centres = vec![[0.0f64; 3]; n];
    let mut vels = vec![[0.0f64; 3]; n];
    let mut prev = vec![(f64::INFINITY, 0.0f64); n]; // (gap, normal velocity) at last step end
    let mut prev_centres = vec![[0.0f64; 3]; n];
    read_state(&world, &spheres, &mut centres, &mut vels);
    for i in 0..n {
        let (gap, nrm) = plate.gap_and_normal(centres[i], r);
        prev[i] = (gap, dot(vels[i], nrm));
    }
    let a_grav = [0.0, 0.0, -g];

    while steps < total_steps {
        if let Some(flag) = &opts.interrupt
            && flag.load(Ordering::Relaxed)
        {
            interrupted = true;
            break;
        }
        // Samples at the start of the step.
        if t + 1e-12 >= next_track {
            for (i, s) in spheres.iter().enumerate() {
                if s.lost {
                    continue;
                }
                let (c, v) = (centres[i], vels[i]);
                tracks.push(TrackRow {
                    t,
                    id: i,
                    x: c[0],
                    y: c[1],
                    z: c[2],
                    vx: v[0],
                    vy: v[1],
                    vz: v[2],
                });
                let hs = (v[0] * v[0] + v[1] * v[1]).sqrt();
                hspeed_sum += hs;
                hspeed_max = hspeed_max.max(hs);
                hspeed_count += 1;
            }
            if let Some(f) = opts.on_frame.as_mut() {
                f(t, &centres)?;
            }
            next_track += scene.output.track_interval;
        }

        prev_centres.copy_from_slice(&centres);
        // Half kick of gravity, rapier's drift and collisions, half kick.
        kick(&mut world, &spheres, 0.5 * dt, a_grav);
        world.step();
        kick(&mut world, &spheres, 0.5 * dt, a_grav);
        t = (steps + 1) as f64 * dt;
        steps += 1;
        pb.inc(1);
        read_state(&world, &spheres, &mut centres, &mut vels);

        // Rim walls, losses, new contacts.
        for (i, s) in spheres.iter_mut().enumerate() {
            if s.lost {
                continue;
            }
            let (c, v) = (&mut centres[i], &mut vels[i]);
            // Only a sphere that was inside the wall can hit it; one that flew over stays out.
            if plate.inside_wall(prev_centres[i], r) {
                plate.rim_bounce(c, v, r, scene.contact.restitution);
            }
            if !plate.covers(*c) {
                s.resting = false;
                s.contact = None;
                if c[2] < -1.0 {
                    s.lost = true;
                    world.bodies[s.handle].set_enabled(false);
                }
                continue;
            }
            if s.contact.is_some() || s.resting {
                continue;
            }
            let (gap, nrm) = plate.gap_and_normal(*c, r);
            if gap < 0.0 {
                let (g0, vn0) = prev[i];
                let an = dot(a_grav, nrm);
                let tau = crossing_time(g0, vn0, an, dt);
                let v_cross = vn0 + an * tau;
                if v_cross < 0.0 {
                    let speed = -v_cross;
                    let start = t - dt + tau;
                    let model = match s.level {
                        Level::Chain => {
                            let mut cfg =
                                num.impact_config(&params, speed * speed / (2.0 * g), plate.hot);
                            cfg.trace_interval = s.traced.then_some(TRACE_INTERVAL);
                            Model::Chain(Box::new(ImpactRun::start(&cfg)?))
                        }
                        Level::Map => {
                            let m = map.as_ref().expect("built when needed");
                            if !m.covers(speed) {
                                map_extrapolated += 1;
                            }
                            let (release_speed, contact_time) = m.response(speed);
                            Model::Timed {
                                contact_time,
                                release_speed,
                            }
                        }
                        Level::Restitution => Model::Timed {
                            contact_time: sphere.hertz_contact_time(speed * speed / (2.0 * g)),
                            release_speed: scene.model.restitution * speed,
                        },
                    };
                    s.contact = Some(Contact {
                        start,
                        v_in: speed,
                        model,
                    });
                } else {
                    // Pushed into the plate while moving away (a collision): put it back.
                    *c = plate.place(*c, r, 0.0);
                }
            }
        }

        // Advance live chains in parallel; each is independent, so the result does not
        // depend on the number of threads.
        let advance = |s: &mut Sphere| match s.contact.as_mut() {
            Some(Contact {
                start,
                model: Model::Chain(run),
                ..
            }) => run.advance_to(t - *start).err(),
            _ => None,
        };
        let live = spheres
            .iter()
            .filter(|s| {
                matches!(
                    s.contact,
                    Some(Contact {
                        model: Model::Chain(_),
                        ..
                    })
                )
            })
            .count();
        // Waking the pool costs more than one contact's step: go parallel from two up.
        let failures: Vec<Error> = if live >= 2 {
            pool.install(|| spheres.par_iter_mut().filter_map(advance).collect())
        } else {
            spheres.iter_mut().filter_map(advance).collect()
        };
        if let Some(e) = failures.into_iter().next() {
            return Err(e);
        }

        // Contacts own the normal motion; finished ones release.
        for (i, s) in spheres.iter_mut().enumerate() {
            if s.lost {
                continue;
            }
            let c = centres[i];
            let (_, nrm) = plate.gap_and_normal(c, r);
            let an = dot(a_grav, nrm);
            let v = vels[i];
            let vn = dot(v, nrm);
            let vt = [v[0] - vn * nrm[0], v[1] - vn * nrm[1], v[2] - vn * nrm[2]];
            if s.resting {
                if vn > WAKE_SPEED {
                    // Knocked off the plate by a collision: free again.
                    s.resting = false;
                    continue;
                }
                // Pinned to the plate along the normal; slides against Coulomb friction.
                let speed = dot(vt, vt).sqrt();
                let slowed = (speed - scene.contact.friction * g * dt).max(0.0);
                let vt_rest = if speed > 0.0 {
                    scale(vt, slowed / speed)
                } else {
                    vt
                };
                centres[i] = plate.place(c, r, 0.0);
                vels[i] = vt_rest;
                continue;
            }
            let Some(contact) = s.contact.as_ref() else {
                continue;
            };
            let (done, offset, normal_speed, t_end, release) = match &contact.model {
                Model::Chain(run) => {
                    let rebound =
                        run.centre_offset() + run.centre_velocity().max(0.0).powi(2) / (2.0 * g);
                    (
                        run.is_done(),
                        run.centre_offset(),
                        run.centre_velocity(),
                        contact.start + run.time(),
                        (2.0 * g * rebound.max(0.0)).sqrt(),
                    )
                }
                Model::Timed {
                    contact_time,
                    release_speed,
                } => {
                    let done = t - contact.start >= *contact_time;
                    (
                        done,
                        0.0,
                        if done { *release_speed } else { 0.0 },
                        contact.start + contact_time,
                        *release_speed,
                    )
                }
            };
            if !done {
                centres[i] = plate.place(c, r, offset);
                vels[i] = add(vt, scale(nrm, normal_speed));
                continue;
            }
            // Release: fly the rest of the step ballistically along the normal.
            let contact = s.contact.take().expect("checked above");
            let tau = (t - t_end).max(0.0);
            let gap = offset + normal_speed * tau + 0.5 * an * tau * tau;
            let vn_out = normal_speed + an * tau;
            let mut vt_out = scale(vt, scene.kicks.retention);
            if plate.hot && scene.kicks.fraction > 0.0 {
                let sigma = scene.kicks.fraction * release;
                let (e1, e2) = tangent_basis(nrm);
                let k1: f64 = StandardNormal.sample(&mut s.rng);
                let k2: f64 = StandardNormal.sample(&mut s.rng);
                let k2 = if scene.dimensions == 2 { 0.0 } else { k2 };
                vt_out = add(vt_out, add(scale(e1, sigma * k1), scale(e2, sigma * k2)));
            }
            let (contact_time, energy_change, chain_trace) = match contact.model {
                Model::Chain(run) => {
                    let imp = run.finish()?;
                    let res = imp.result;
                    let trace: Vec<ChainSample> = imp
                        .trace
                        .iter()
                        .map(|row| (contact.start + row.t, row.gap, row.pressure))
                        .collect();
                    (res.contact_time, res.energy_change, trace)
                }
                Model::Timed {
                    contact_time,
                    release_speed,
                } => (
                    contact_time,
                    0.5 * mass * (release_speed.powi(2) - contact.v_in.powi(2)),
                    Vec::new(),
                ),
            };
            let row = ImpactRow {
                t: contact.start,
                id: i,
                v_in: contact.v_in,
                v_out: release,
                energy_change,
                contact_time,
                mass,
            };
            if let Some(f) = opts.on_impact.as_mut() {
                f(&row)?;
            }
            if s.traced
                && !chain_trace.is_empty()
                && let Some(f) = opts.on_chain_trace.as_mut()
            {
                f(i, &chain_trace)?;
            }
            impacts.push(row);
            // At rest once the rebound is below 0.1 mm, unless the hot plate is pumping it up.
            let gaining = plate.hot && release >= contact.v_in;
            if release * release / (2.0 * g) < REST_HEIGHT && !gaining {
                s.resting = true;
                centres[i] = plate.place(c, r, 0.0);
                vels[i] = vt_out;
            } else {
                centres[i] = plate.place(c, r, gap.max(0.0));
                vels[i] = add(vt_out, scale(nrm, vn_out));
            }
        }
        write_state(&mut world, &spheres, &centres, &vels, scene.dimensions == 2);
        for i in 0..n {
            let (gap, nrm) = plate.gap_and_normal(centres[i], r);
            prev[i] = (gap, dot(vels[i], nrm));
        }
    }
    pb.finish_and_clear();
    // The final sample.
    if let Some(f) = opts.on_frame.as_mut() {
        f(t, &centres)?;
    }

    let wall_seconds = wall.elapsed().as_secs_f64();
    let mean_bounce_height = if impacts.is_empty() {
        0.0
    } else {
        impacts
            .iter()
            .map(|i| i.v_out * i.v_out / (2.0 * g))
            .sum::<f64>()
            / impacts.len() as f64
    };
    let count = |l: Level| lv.iter().filter(|x| **x == l).count();
    Ok(RunOutput {
        summary: RunSummary {
            spheres: n,
            duration: t,
            impacts: impacts.len(),
            mean_bounce_height,
            mean_horizontal_speed: if hspeed_count > 0 {
                hspeed_sum / hspeed_count as f64
            } else {
                0.0
            },
            max_horizontal_speed: hspeed_max,
            fidelity,
            levels: [
                count(Level::Chain),
                count(Level::Map),
                count(Level::Restitution),
            ],
            map_from_cache,
            map_extrapolated,
            resting: spheres.iter().filter(|s| s.resting && !s.lost).count(),
            lost: spheres.iter().filter(|s| s.lost).count(),
            interrupted,
            steps,
            wall_seconds,
            realtime_factor: t / wall_seconds.max(1e-12),
        },
        tracks,
        impacts,
    })
}

/// The plate as a rapier collider: a 1 cm thick cuboid under a flat plate, a triangle mesh of
/// the spherical cap for a dish.
fn plate_collider(plate: &PlateGeometry) -> Result<ColliderBuilder> {
    let half = plate.radius as f32;
    match plate.curvature_radius {
        None => {
            Ok(ColliderBuilder::cuboid(half, half, 0.005)
                .translation(Vector::new(0.0, 0.0, -0.005)))
        }
        Some(_) => {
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
            ColliderBuilder::trimesh(vertices, indices)
                .map_err(|e| Error::Simulation(format!("the dish mesh: {e:?}")))
        }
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

fn kick(world: &mut PhysicsWorld, spheres: &[Sphere], h: f64, a: [f64; 3]) {
    for s in spheres {
        if s.lost {
            continue;
        }
        let b = &mut world.bodies[s.handle];
        let v = b.linvel();
        b.set_linvel(
            Vector::new(
                v.x + (a[0] * h) as f32,
                v.y + (a[1] * h) as f32,
                v.z + (a[2] * h) as f32,
            ),
            true,
        );
    }
}

fn read_state(world: &PhysicsWorld, spheres: &[Sphere], c: &mut [[f64; 3]], v: &mut [[f64; 3]]) {
    for (i, s) in spheres.iter().enumerate() {
        let b = &world.bodies[s.handle];
        let p = b.translation();
        let u = b.linvel();
        c[i] = [p.x as f64, p.y as f64, p.z as f64];
        v[i] = [u.x as f64, u.y as f64, u.z as f64];
    }
}

fn write_state(
    world: &mut PhysicsWorld,
    spheres: &[Sphere],
    c: &[[f64; 3]],
    v: &[[f64; 3]],
    planar: bool,
) {
    for (i, s) in spheres.iter().enumerate() {
        let b = &mut world.bodies[s.handle];
        // A sphere held by the plate (in contact or resting) does not give way to a free one:
        // rapier treats it as infinitely heavy in their collision.
        b.set_dominance_group(if s.contact.is_some() || s.resting {
            1
        } else {
            0
        });
        let y = if planar { 0.0 } else { c[i][1] };
        let vy = if planar { 0.0 } else { v[i][1] };
        b.set_translation(Vector::new(c[i][0] as f32, y as f32, c[i][2] as f32), true);
        b.set_linvel(Vector::new(v[i][0] as f32, vy as f32, v[i][2] as f32), true);
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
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
