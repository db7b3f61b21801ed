//! The many-sphere world: rapier moves the spheres and resolves sphere-sphere collisions; each
//! sphere-plate impact is a per-contact subsystem that owns the sphere's normal motion.
//!
//! [`World`] holds a run's state and advances it one world step at a time, stage by stage
//! ([`World::step`]); [`run`] drives it to the end and reports to an [`Observer`].
//!
//! Gravity is rapier's, with its velocities read as lagging ones: rapier integrates in k
//! substeps (v += g dt/k, then x += v dt/k), so a step moves x by v dt + g dt^2 (k+1)/(2k). Taking
//! the true velocity as rapier's less g dt/(2k) (and storing one written back as the true one
//! plus g dt/(2k)) makes that v dt + g dt^2/2 with v at the step's start and the new velocity
//! v + g dt: free flights are exact parabolas (velocity Verlet; test). Read as it is, rapier's
//! velocity lags the position by ~g dt t / 2 and biased impact speeds by ~1 %. A sphere in free
//! flight is never touched by the coupling (no user changes for rapier to process), which
//! matters for crowds.

mod checkpoint;
mod contact;
mod impacts;
mod observer;
mod pool;
mod rapier;

use pool::Stage;

pub use checkpoint::{Identity, Snapshot, SnapshotError, SnapshotOf};
pub use observer::{
    Cause, ChainSample, Collector, DeathRow, FrameClock, ImpactRow, Observer, Step, TrackRow,
    TrackSampler,
};
pub(crate) use rapier::Rapier;
pub use rapier::rapier_parameters;

use crate::plate::Plate;
use crate::response::{MapSet, MapSource};
use crate::scene::{Ageing, Fidelity, Scene};
use contact::Contact;
use impacts::dot;
use leidenfrost_model::chain::{ChainParams, Numerics};
use leidenfrost_model::error::{Error, Result, check_count};
use leidenfrost_model::material::Sphere;
use leidenfrost_model::progress;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Outward normal speed that lifts a resting sphere off the plate (a collision) [m/s].
const WAKE_SPEED: f64 = 1e-3;

/// Sampling interval of chain traces of recorded spheres [s].
const TRACE_INTERVAL: f64 = 2e-5;

/// Fewest spheres for which a per-sphere stage may go to the pool (below, waking it costs more
/// than the work); from there each stage times both ways and takes the cheaper
/// ([`pool::PoolChoice`]).
const PARALLEL_SPHERES: usize = 64;

/// Fewest spheres a worker takes at once.
const PARALLEL_CHUNK: usize = 32;

/// Most worker threads a run may ask for.
pub(crate) const MAX_THREADS: u64 = 1024;

/// Refuses more worker threads than [`MAX_THREADS`] (0: all cores), named `threads`.
pub fn check_threads(threads: usize) -> Result<()> {
    check_count("threads", threads as u64, 0, MAX_THREADS)
}

/// A pool of `threads` workers (0: all cores).
pub(crate) fn thread_pool(threads: usize) -> Result<Arc<rayon::ThreadPool>> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map(Arc::new)
        .map_err(|e| Error::Internal(format!("the thread pool could not start: {e}")))
}

/// Normal-response model of one sphere's impacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// The live chain model.
    Chain,
    /// The chain's response map.
    Map,
    /// A constant coefficient of restitution.
    Restitution,
}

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
    /// Where the response map came from, with the reason of a rebuild (not in the JSON).
    #[serde(skip)]
    pub map_source: Option<MapSource>,
    /// Map impacts outside the tabulated speed range (extrapolated at the end point's
    /// restitution and contact time; widen `model.map_speed_range` if not 0).
    pub map_extrapolated: usize,
    /// Spheres at rest at the end.
    pub resting: usize,
    /// Spheres that left the plate over its edge and fell.
    pub lost: usize,
    /// Spheres that fractured (`ageing.fracture_mean_impacts`).
    pub fractured: usize,
    /// Spheres that shrank below `ageing.min_mass_fraction` of their mass and left.
    pub boiled_away: usize,
    /// Whether the run was interrupted before its duration.
    pub interrupted: bool,
    /// World steps taken.
    pub steps: u64,
    /// Wall-clock time [s].
    pub wall_seconds: f64,
    /// Simulated time over wall time [-].
    pub realtime_factor: f64,
    /// Wall-clock time spent in live chain impacts [s]: advancing them (stage 4), and starting
    /// and finishing them (stages 3 and 5, counted whole in a step that starts or finishes one);
    /// all threads together counted once.
    pub chain_wall_seconds: f64,
}

/// What a run asks for besides the scene.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Overrides the scene's fidelity.
    pub fidelity: Option<Fidelity>,
    /// Overrides the scene's duration [s].
    pub duration: Option<f64>,
    /// Worker threads for the per-sphere stages and rapier's step (0: all cores); the results
    /// do not depend on it.
    pub threads: usize,
    /// Set to stop the run early; the outputs are completed. Set during the response map's
    /// build, it stops the build and the run fails with [`Error::Interrupted`] (no step taken).
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Directory of the response maps' disk cache; `None` builds maps in memory only.
    pub cache_dir: Option<PathBuf>,
}

/// Before a run with live chains: one chain impact at the fastest the scene's starts allow
/// (sqrt(|v|^2 + 2 g z), at least 1 m/s, the hot plate's own bounces), so that a chain that folds
/// or steps unstably is refused before the run, naming the model's keys, and not at an impact
/// minutes in.
fn check_chain_takes(
    scene: &Scene,
    specs: &[crate::scene::SphereSpec],
    params: leidenfrost_model::chain::ChainParams,
    numerics: leidenfrost_model::chain::Numerics,
    stop: Option<&AtomicBool>,
) -> Result<()> {
    let g = scene.gravity;
    let fastest = specs
        .iter()
        .map(|s| s.reach(g))
        .fold(1.0f64, f64::max)
        .min(leidenfrost_model::chain::MAX_IMPACT_SPEED);
    let cfg = leidenfrost_model::chain::ImpactConfig::from_speed(
        params,
        numerics,
        fastest,
        scene.plate.hot,
    );
    match crate::response::stoppable_impact(&cfg, stop, "the check of the chain before the run") {
        Ok(_) => Ok(()),
        // A step the scene gave: the stepper's own message, naming model.dt.
        Err(e @ Error::UnstableStep { .. }) if numerics.dt.is_some() => {
            Err(e.with_step_field("model.dt"))
        }
        Err(e @ (Error::Simulation(_) | Error::UnstableStep { .. })) => Err(Error::invalid(
            "[model] and [sphere]",
            format!(
                "sphere.mass = {} kg, sphere.diameter = {} m, model.kappa = {} N, model.n = {}, \
                 model.stepper = {}, model.dt = {}",
                params.sphere.mass,
                params.sphere.diameter,
                params.kappa,
                params.n,
                numerics.stepper.name(),
                numerics
                    .dt
                    .map_or("automatic".into(), |d| format!("{d:e} s"))
            ),
            &format!(
                "a chain that takes this scene's fastest impact, {fastest:.3} m/s (it failed: {e}); \
                 a stiffer model.kappa, a lighter sphere, another model.n or a smaller model.dt"
            ),
        )),
        Err(e) => Err(e),
    }
}

/// Everything a run produced, kept in memory ([`run_collected`]).
pub struct RunOutput {
    /// The summary.
    pub summary: RunSummary,
    /// Track samples.
    pub tracks: Vec<TrackRow>,
    /// Impacts.
    pub impacts: Vec<ImpactRow>,
    /// Deaths.
    pub deaths: Vec<DeathRow>,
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

/// One sphere's bookkeeping beside its rapier body.
struct Body {
    handle: RigidBodyHandle,
    collider: ColliderHandle,
    /// Mass [kg] and chain now (they change only when ageing).
    mass: f64,
    params: ChainParams,
    /// Sphere-plate impacts so far, and those on a hot plate (each boils off mass) [-].
    impacts: u64,
    hot_impacts: u64,
    /// Why it stopped bouncing, if it did (not for a sphere resting on a cold plate).
    death: Option<Cause>,
    /// Its own generator for the fracture hazard (stream n + id): kicks draw the same numbers
    /// with and without it.
    fracture_rng: ChaCha8Rng,
    /// Whether rapier's continuous collision detection is on for it (only while it moves a
    /// quarter radius or more per step).
    ccd: bool,
    /// Whether rapier treats it as held by the plate (dominance group 1).
    held: bool,
    /// Whether the coupling changed its state this step (to be written back to rapier).
    dirty: bool,
    level: Level,
    /// Its own generator for the kicks (scene seed, stream = id): thread-count independent.
    rng: ChaCha8Rng,
    contact: Option<Contact>,
    resting: bool,
    lost: bool,
    traced: bool,
}

impl Body {
    /// Still moving under the world's rules: neither lost, nor fractured, nor boiled away.
    fn active(&self) -> bool {
        !self.lost && self.death.is_none()
    }

    /// Still on the plate (a fractured sphere stays where it broke).
    fn in_play(&self) -> bool {
        !self.lost && self.death != Some(Cause::BoiledAway)
    }
}

/// A run in progress.
pub struct World {
    scene: Scene,
    fidelity: Fidelity,
    plate: Plate,
    sphere: Sphere,
    params: ChainParams,
    numerics: Numerics,
    /// World time step [s].
    dt: f64,
    /// Gravity [m/s^2], the scene's, shared by the flights and the chains.
    g: f64,
    /// The worker threads, shared with rapier's step with `rapier-parallel` (rebuildable: not
    /// part of the state).
    pool: Arc<rayon::ThreadPool>,
    rapier: Rapier,
    bodies: Vec<Body>,
    levels: Vec<Level>,
    map: Option<MapSet>,
    map_source: Option<MapSource>,
    /// Ageing, if on.
    ageing: Option<Ageing>,
    /// Every sphere's radius [m], by id.
    radii: Vec<f64>,
    /// Next whole second at which the radii go to the observers (ageing runs) [s].
    next_radii: f64,
    /// Centres [m] and velocities [m/s] in f64, by sphere id.
    centres: Vec<[f64; 3]>,
    vels: Vec<[f64; 3]>,
    /// (gap [m], normal velocity [m/s]) at the end of the last step.
    prev: Vec<(f64, f64)>,
    /// Centres and velocities at the start of the current step.
    prev_centres: Vec<[f64; 3]>,
    prev_vels: Vec<[f64; 3]>,
    /// Whether each sphere is still in play (not lost).
    in_play: Vec<bool>,
    rows: Vec<TrackRow>,
    /// Every sphere's centre at the last track sample [m].
    sample_centres: Vec<[f64; 3]>,
    t: f64,
    steps: u64,
    total_steps: u64,
    /// Index of the next track sample, at `next_track * output.track_interval`.
    next_track: u64,
    impacts: usize,
    bounce_height_sum: f64,
    map_extrapolated: usize,
    hspeed_sum: f64,
    hspeed_max: f64,
    hspeed_count: usize,
    progress: progress::Bar,
    wall: Instant,
    /// Wall-clock time spent in live chains so far [s].
    chain_wall: f64,
    /// Whether each per-sphere stage ([`Stage`]) goes to the pool, from its timings (not part
    /// of the state: either way gives the same numbers).
    pool_choice: [pool::PoolChoice; 4],
}

/// Runs `scene` to its end (or until interrupted), reporting to `observer`.
pub fn run(scene: &Scene, opts: &RunOptions, observer: &mut dyn Observer) -> Result<RunSummary> {
    let mut world = World::new(scene, opts)?;
    let mut interrupted = false;
    while !world.is_finished() {
        if opts
            .interrupt
            .as_ref()
            .is_some_and(|flag| flag.load(Ordering::Relaxed))
        {
            interrupted = true;
            break;
        }
        world.step(observer)?;
    }
    world.finish(observer, interrupted)
}

/// Runs `scene` keeping every track row and impact in memory.
pub fn run_collected(scene: &Scene, opts: &RunOptions) -> Result<RunOutput> {
    let mut collector = Collector::default();
    let summary = run(scene, opts, &mut collector)?;
    Ok(RunOutput {
        summary,
        tracks: collector.tracks,
        impacts: collector.impacts,
        deaths: collector.deaths,
    })
}

/// The bodies of `specs` added to `rapier`, each resting its start height above the plate's
/// surface, with random streams of its own (`id` for the fluctuations, `n + id` for fracture).
fn place_spheres(
    rapier: &mut Rapier,
    scene: &Scene,
    specs: &[crate::scene::SphereSpec],
    params: ChainParams,
    levels: &[Level],
) -> Vec<Body> {
    let (plate, sphere, n) = (scene.plate, scene.sphere, specs.len());
    let r = sphere.radius();
    let traced = &scene.output.trace_spheres;
    let mut bodies = Vec::with_capacity(n);
    for (id, s) in specs.iter().enumerate() {
        let (x, y) = (s.position[0], s.position[1]);
        let centre = [x, y, plate.surface_height(x, y) + s.position[2] + r];
        let (handle, collider) = rapier.add_sphere(centre, s.velocity, &sphere, scene);
        let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
        rng.set_stream(id as u64);
        let mut fracture_rng = ChaCha8Rng::seed_from_u64(scene.seed);
        fracture_rng.set_stream((n + id) as u64);
        bodies.push(Body {
            handle,
            collider,
            mass: sphere.mass,
            params,
            impacts: 0,
            hot_impacts: 0,
            death: None,
            fracture_rng,
            ccd: false,
            held: false,
            dirty: false,
            level: levels[id],
            rng,
            contact: None,
            resting: false,
            lost: false,
            traced: traced.contains(&id),
        });
    }
    bodies
}

impl World {
    /// Sets up a run: validates the options, builds (or reads) the response map if a level
    /// needs it, and places the spheres in a rapier world.
    pub fn new(scene: &Scene, opts: &RunOptions) -> Result<World> {
        let wall = Instant::now();
        let fidelity = opts.fidelity.unwrap_or(scene.fidelity);
        let duration = opts.duration.unwrap_or(scene.duration);
        crate::scene::check_duration(duration)?;
        check_threads(opts.threads)?;
        let plate = scene.plate;
        let sphere = scene.sphere;
        let g = scene.gravity;
        leidenfrost_model::chain::check_gravity(g)?;
        let params = scene.model.chain_params(&sphere, g);
        params.validate_for_impact()?;
        let numerics = scene.model.numerics();
        let dt = scene.world_step;
        let pool = thread_pool(opts.threads)?;
        let specs = scene.try_initial_spheres()?;
        let n = specs.len();
        let traced = &scene.output.trace_spheres;
        let levels = levels(fidelity, n, traced);
        if levels.contains(&Level::Chain) {
            check_chain_takes(scene, &specs, params, numerics, opts.interrupt.as_deref())?;
        }
        let (map, map_source) = if levels.contains(&Level::Map) {
            // A signal stops the build too (`Error::Interrupted`: no run, nothing to keep).
            let (map, source) = MapSet::load_until(
                opts.cache_dir.as_deref(),
                &scene.map_spec(),
                &scene.map_masses(),
                opts.interrupt.as_deref(),
            )?;
            (Some(map), Some(source))
        } else {
            (None, None)
        };

        let mut rapier = Rapier::new(dt, sphere.diameter, g);
        #[cfg(feature = "rapier-parallel")]
        rapier.world.set_thread_pool(Some(Arc::clone(&pool)));
        let r = sphere.radius();
        let bodies = place_spheres(&mut rapier, scene, &specs, params, &levels);
        let total_steps = (duration / dt).round().max(1.0) as u64;
        let pool_eligible = pool.current_num_threads() > 1 && bodies.len() >= PARALLEL_SPHERES;
        let mut world = World {
            scene: scene.clone(),
            fidelity,
            plate,
            sphere,
            params,
            numerics,
            dt,
            g,
            pool,
            rapier,
            bodies,
            levels,
            map,
            map_source,
            ageing: scene.ageing,
            radii: vec![r; n],
            next_radii: 1.0,
            centres: vec![[0.0; 3]; n],
            vels: vec![[0.0; 3]; n],
            prev: vec![(f64::INFINITY, 0.0); n],
            prev_centres: vec![[0.0; 3]; n],
            prev_vels: vec![[0.0; 3]; n],
            in_play: vec![true; n],
            rows: Vec::with_capacity(n),
            sample_centres: vec![[0.0; 3]; n],
            t: 0.0,
            steps: 0,
            total_steps,
            next_track: 0,
            impacts: 0,
            bounce_height_sum: 0.0,
            map_extrapolated: 0,
            hspeed_sum: 0.0,
            hspeed_max: 0.0,
            hspeed_count: 0,
            progress: progress::start(total_steps, "run: world steps"),
            wall,
            chain_wall: 0.0,
            pool_choice: [pool::PoolChoice::new(pool_eligible); 4],
        };
        world.read_state();
        world.remember_gaps();
        Ok(world)
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Whether the run has reached its duration.
    pub fn is_finished(&self) -> bool {
        self.steps >= self.total_steps
    }

    /// Where the response map came from, if the run needs one.
    pub fn map_source(&self) -> Option<&MapSource> {
        self.map_source.as_ref()
    }

    /// One world step, stage by stage: move the bodies (rapier and gravity), start contacts,
    /// advance the live chains, apply the contacts, write the state back, observe.
    pub fn step(&mut self, observer: &mut dyn Observer) -> Result<()> {
        if self.steps == 0 {
            // The first track sample is the initial state.
            self.prev_centres.copy_from_slice(&self.centres);
            self.prev_vels.copy_from_slice(&self.vels);
            self.sample(observer, 0.0, 0.0)?;
        }
        self.move_bodies();
        self.start_contacts(observer)?;
        self.advance_chains()?;
        self.apply_contacts(observer)?;
        self.write_state();
        self.remember_gaps();
        self.observe(observer)
    }

    /// Stage 7: the step to the observers, and the track samples that fall inside it, at exact
    /// multiples of the track interval, interpolated between the step's start and end.
    fn observe(&mut self, observer: &mut dyn Observer) -> Result<()> {
        for (flag, b) in self.in_play.iter_mut().zip(&self.bodies) {
            *flag = b.in_play();
        }
        let t0 = self.t - self.dt;
        observer.step(&Step {
            t0,
            t1: self.t,
            c0: &self.prev_centres,
            c1: &self.centres,
            v0: &self.prev_vels,
            v1: &self.vels,
            in_play: &self.in_play,
        })?;
        let interval = self.scene.output.track_interval;
        loop {
            let ts = self.next_track as f64 * interval;
            if ts > self.t + 1e-12 {
                return Ok(());
            }
            self.sample(observer, t0, ts)?;
        }
    }

    /// A track sample at `ts` [s] in the step that started at `t0` [s].
    fn sample(&mut self, observer: &mut dyn Observer, t0: f64, ts: f64) -> Result<()> {
        let step = Step {
            t0,
            t1: self.t,
            c0: &self.prev_centres,
            c1: &self.centres,
            v0: &self.prev_vels,
            v1: &self.vels,
            in_play: &self.in_play,
        };
        self.rows.clear();
        for i in 0..self.bodies.len() {
            let (c, v) = step.at(i, ts);
            self.sample_centres[i] = c;
            if !self.in_play[i] {
                continue;
            }
            self.rows.push(TrackRow {
                t: ts,
                id: i,
                x: c[0],
                y: c[1],
                z: c[2],
                vx: v[0],
                vy: v[1],
                vz: v[2],
            });
            let hs = (v[0] * v[0] + v[1] * v[1]).sqrt();
            self.hspeed_sum += hs;
            self.hspeed_max = self.hspeed_max.max(hs);
            self.hspeed_count += 1;
        }
        observer.tracks(ts, &self.rows)?;
        observer.positions(ts, &self.sample_centres)?;
        if self.ageing.is_some() && ts >= self.next_radii - 1e-12 {
            observer.radii(ts, &self.radii)?;
            self.next_radii = ts.floor() + 1.0;
        }
        self.next_track += 1;
        Ok(())
    }

    /// Stage 2: rapier's step: gravity, drift and sphere-sphere collisions.
    fn move_bodies(&mut self) {
        self.prev_centres.copy_from_slice(&self.centres);
        self.prev_vels.copy_from_slice(&self.vels);
        self.rapier.world.step();
        self.steps += 1;
        self.t = self.steps as f64 * self.dt;
        self.progress.inc(1);
        self.read_state();
    }

    /// Every sphere's (gap [m], normal velocity [m/s]) at the end of the step, for the next
    /// step's crossings.
    fn remember_gaps(&mut self) {
        let plate = &self.plate;
        let (centres, vels, radii) = (&self.centres, &self.vels, &self.radii);
        let one = |(i, p): (usize, &mut (f64, f64))| {
            let (gap, nrm) = plate.gap_and_normal(centres[i], radii[i]);
            *p = (gap, dot(vels[i], nrm));
        };
        let parallel = self.parallel_stage(Stage::Gaps);
        let (prev, pool) = (&mut self.prev, &self.pool);
        self.pool_choice[Stage::Gaps as usize].timed(parallel, || {
            if parallel {
                pool.install(|| {
                    prev.par_iter_mut()
                        .enumerate()
                        .with_min_len(PARALLEL_CHUNK)
                        .for_each(one);
                });
            } else {
                prev.iter_mut().enumerate().for_each(one);
            }
        });
    }

    /// Ends the run: the final positions to `observer`, and the summary.
    pub fn finish(self, observer: &mut dyn Observer, interrupted: bool) -> Result<RunSummary> {
        observer.positions(self.t, &self.centres)?;
        let wall_seconds = self.wall.elapsed().as_secs_f64();
        let count = |l: Level| self.levels.iter().filter(|x| **x == l).count();
        Ok(RunSummary {
            spheres: self.bodies.len(),
            duration: self.t,
            impacts: self.impacts,
            mean_bounce_height: if self.impacts == 0 {
                0.0
            } else {
                self.bounce_height_sum / self.impacts as f64
            },
            mean_horizontal_speed: if self.hspeed_count > 0 {
                self.hspeed_sum / self.hspeed_count as f64
            } else {
                0.0
            },
            max_horizontal_speed: self.hspeed_max,
            fidelity: self.fidelity,
            levels: [
                count(Level::Chain),
                count(Level::Map),
                count(Level::Restitution),
            ],
            map_from_cache: self.map_source.as_ref().map(|s| *s == MapSource::Cache),
            map_source: self.map_source.clone(),
            map_extrapolated: self.map_extrapolated,
            resting: self
                .bodies
                .iter()
                .filter(|b| b.resting && b.active())
                .count(),
            lost: self.bodies.iter().filter(|b| b.lost).count(),
            fractured: self
                .bodies
                .iter()
                .filter(|b| b.death == Some(Cause::Fracture))
                .count(),
            boiled_away: self
                .bodies
                .iter()
                .filter(|b| b.death == Some(Cause::BoiledAway))
                .count(),
            interrupted,
            steps: self.steps,
            wall_seconds,
            realtime_factor: self.t / wall_seconds.max(1e-12),
            chain_wall_seconds: self.chain_wall,
        })
    }
}
