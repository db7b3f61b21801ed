//! Checkpoints of a run: the whole state of a [`World`] between two steps ([`World::snapshot`]),
//! and a world restored from one ([`World::restore`]) that goes on bit for bit as the
//! uninterrupted run would have.
//!
//! The state is rapier's whole world (bodies, colliders, islands, broad and narrow phase with the
//! contact impulses the solver warm-starts from, integration parameters), every sphere's
//! bookkeeping (mass and chain of an ageing sphere, impacts, death, both generators' positions,
//! its contact), the f64 centres and velocities and the sums of the summary. A live chain is not
//! stored: it is replayed from its first touch (its configuration is known from the sphere and
//! its impact speed) through the same world steps, which the chain's determinism makes the same
//! chain to the bit, at the cost of one impact's steps. What is derived from the scene (the
//! plate, the response map, the thread pool) is rebuilt from it; the scene and the flags that
//! change the physics are checked against the checkpoint's first.

use super::contact::{Contact, Normal};
use super::{Body, Cause, Level, RunOptions, TRACE_INTERVAL, World};
use crate::scene::{Fidelity, Scene};
use leidenfrost_model::chain::{ChainParams, ImpactConfig, ImpactRun};
use leidenfrost_model::error::{Error, Result};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::time::{Duration, Instant};

/// Version of the snapshot's layout; a snapshot of another is refused.
const LAYOUT: u32 = 1;

/// A generator's position: seed, stream and word position (the stream's whole state).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct RngState {
    seed: [u8; 32],
    stream: u64,
    /// Word position, high and low 64 bits.
    word: (u64, u64),
}

impl RngState {
    fn of(rng: &ChaCha8Rng) -> RngState {
        let w = rng.get_word_pos();
        RngState {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word: ((w >> 64) as u64, w as u64),
        }
    }

    fn rng(&self) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(((self.word.0 as u128) << 64) | self.word.1 as u128);
        rng
    }
}

/// A contact in progress: a timed one whole, a live chain by what replays it.
#[derive(Debug, Clone, Serialize, Deserialize)]
enum ContactSnapshot {
    /// A live chain that started at world time `start` [s] in world step `step` at `v_in` [m/s].
    Chain { start: f64, v_in: f64, step: u64 },
    /// A response known up front.
    Timed {
        start: f64,
        v_in: f64,
        step: u64,
        contact_time: f64,
        release_speed: f64,
    },
}

/// One sphere's bookkeeping beside its rapier body.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct BodySnapshot {
    handle: RigidBodyHandle,
    collider: ColliderHandle,
    mass: f64,
    params: ChainParams,
    impacts: u64,
    hot_impacts: u64,
    death: Option<Cause>,
    fracture_rng: RngState,
    ccd: bool,
    held: bool,
    dirty: bool,
    level: Level,
    rng: RngState,
    contact: Option<ContactSnapshot>,
    resting: bool,
    lost: bool,
    traced: bool,
}

/// What a checkpoint must match to be resumed: the scene (all but its duration and output
/// paths) and the flags that change the physics.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Identity {
    /// SHA-256 of the scene as parsed (duration and output paths left out), hex.
    pub scene: String,
    /// Fidelity the run uses.
    pub fidelity: Fidelity,
    /// Number of spheres.
    pub spheres: usize,
}

impl Identity {
    /// The identity of a run of `scene` with `opts`.
    pub fn of(scene: &Scene, opts: &RunOptions) -> Result<Identity> {
        let mut physics = scene.clone();
        physics.duration = 0.0;
        let o = &mut physics.output;
        (
            o.tracks,
            o.impacts,
            o.rrd,
            o.plot,
            o.deaths,
            o.survival_plot,
        ) = (None, None, None, None, None, None);
        let json = serde_json::to_vec(&physics)
            .map_err(|e| Error::Internal(format!("the scene does not serialise: {e}")))?;
        Ok(Identity {
            scene: hex(&Sha256::digest(&json)),
            fidelity: opts.fidelity.unwrap_or(scene.fidelity),
            spheres: scene.sphere_count(),
        })
    }
}

/// Lower-case hexadecimal of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The whole state of a run between two world steps, as written ([`World::snapshot`]: rapier's
/// world borrowed) and as read ([`Snapshot`]: owned).
#[derive(Serialize, Deserialize)]
pub struct SnapshotOf<R> {
    layout: u32,
    /// What the run resumed from it must be.
    pub identity: Identity,
    /// Simulated time [s].
    pub t: f64,
    /// World steps taken.
    pub steps: u64,
    /// Wall-clock time of the run so far [s].
    pub wall_seconds: f64,
    rapier: R,
    bodies: Vec<BodySnapshot>,
    radii: Vec<f64>,
    next_radii: f64,
    centres: Vec<[f64; 3]>,
    vels: Vec<[f64; 3]>,
    prev: Vec<(f64, f64)>,
    prev_centres: Vec<[f64; 3]>,
    prev_vels: Vec<[f64; 3]>,
    in_play: Vec<bool>,
    sample_centres: Vec<[f64; 3]>,
    next_track: u64,
    impacts: usize,
    bounce_height_sum: f64,
    map_extrapolated: usize,
    hspeed_sum: f64,
    hspeed_max: f64,
    hspeed_count: usize,
    chain_wall: f64,
}

/// A run's state read back.
pub type Snapshot = SnapshotOf<PhysicsWorld>;

/// Why a snapshot cannot be resumed by a run, in words (the front end names the file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SnapshotError(pub String);

impl<R: Serialize> SnapshotOf<R> {
    /// The snapshot as bytes (CBOR: f32 and f64 kept bit for bit).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        ciborium::into_writer(self, &mut out)
            .map_err(|e| Error::Internal(format!("the run's state does not serialise: {e}")))?;
        Ok(out)
    }
}

impl Snapshot {
    /// A snapshot from [`Snapshot::to_bytes`]'s bytes.
    pub fn from_bytes(bytes: &[u8]) -> std::result::Result<Snapshot, SnapshotError> {
        let s: Snapshot = ciborium::from_reader(bytes)
            .map_err(|e| SnapshotError(format!("its state does not decode ({e})")))?;
        if s.layout != LAYOUT {
            return Err(SnapshotError(format!(
                "its state has layout {} (this build reads {LAYOUT})",
                s.layout
            )));
        }
        Ok(s)
    }

    /// Spheres in a live chain impact then (replayed on restore) [-].
    pub fn live_chains(&self) -> usize {
        self.bodies
            .iter()
            .filter(|b| matches!(b.contact, Some(ContactSnapshot::Chain { .. })))
            .count()
    }

    /// Every sphere's radius then [m], by id.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }

    /// Why a run of `identity` cannot resume this snapshot, if it cannot.
    pub fn mismatch(&self, identity: &Identity) -> Option<SnapshotError> {
        let (a, b) = (&self.identity, identity);
        if a.scene != b.scene {
            return Some(SnapshotError(format!(
                "it was written for another scene (or the scene file changed since): its scene \
                 digest is {}, this scene's {} (only duration and output paths may change)",
                &a.scene[..16],
                &b.scene[..16]
            )));
        }
        if a.fidelity != b.fidelity {
            return Some(SnapshotError(format!(
                "it was written by a run at fidelity {:?}; this run asks for {:?} (--fidelity \
                 changes the physics)",
                a.fidelity, b.fidelity
            )));
        }
        if a.spheres != b.spheres {
            return Some(SnapshotError(format!(
                "it holds {} spheres; this scene has {}",
                a.spheres, b.spheres
            )));
        }
        None
    }
}

impl World {
    /// The whole state of the run now (between two steps), to resume it with [`World::restore`].
    pub fn snapshot(&self) -> Result<SnapshotOf<&PhysicsWorld>> {
        let opts = RunOptions {
            fidelity: Some(self.fidelity),
            ..RunOptions::default()
        };
        let bodies = self
            .bodies
            .iter()
            .map(|b| BodySnapshot {
                handle: b.handle,
                collider: b.collider,
                mass: b.mass,
                params: b.params,
                impacts: b.impacts,
                hot_impacts: b.hot_impacts,
                death: b.death,
                fracture_rng: RngState::of(&b.fracture_rng),
                ccd: b.ccd,
                held: b.held,
                dirty: b.dirty,
                level: b.level,
                rng: RngState::of(&b.rng),
                contact: b.contact.as_ref().map(|c| match &c.normal {
                    Normal::Chain(_) => ContactSnapshot::Chain {
                        start: c.start,
                        v_in: c.v_in,
                        step: c.step,
                    },
                    Normal::Timed {
                        contact_time,
                        release_speed,
                    } => ContactSnapshot::Timed {
                        start: c.start,
                        v_in: c.v_in,
                        step: c.step,
                        contact_time: *contact_time,
                        release_speed: *release_speed,
                    },
                }),
                resting: b.resting,
                lost: b.lost,
                traced: b.traced,
            })
            .collect();
        Ok(SnapshotOf {
            layout: LAYOUT,
            identity: Identity::of(&self.scene, &opts)?,
            t: self.t,
            steps: self.steps,
            wall_seconds: self.wall.elapsed().as_secs_f64(),
            rapier: &self.rapier.world,
            bodies,
            radii: self.radii.clone(),
            next_radii: self.next_radii,
            centres: self.centres.clone(),
            vels: self.vels.clone(),
            prev: self.prev.clone(),
            prev_centres: self.prev_centres.clone(),
            prev_vels: self.prev_vels.clone(),
            in_play: self.in_play.clone(),
            sample_centres: self.sample_centres.clone(),
            next_track: self.next_track,
            impacts: self.impacts,
            bounce_height_sum: self.bounce_height_sum,
            map_extrapolated: self.map_extrapolated,
            hspeed_sum: self.hspeed_sum,
            hspeed_max: self.hspeed_max,
            hspeed_count: self.hspeed_count,
            chain_wall: self.chain_wall,
        })
    }

    /// The run of `scene` with `opts` as it stood at `snapshot`: the scene and the options that
    /// change the physics must be the snapshot's ([`Snapshot::mismatch`], bad input), the
    /// duration at least its time. Live chains are replayed from their first touch.
    pub fn restore(scene: &Scene, opts: &RunOptions, snapshot: Snapshot) -> Result<World> {
        let refuse = |why: &str| Error::invalid("checkpoint", "the checkpoint given", why);
        if let Some(SnapshotError(why)) = snapshot.mismatch(&Identity::of(scene, opts)?) {
            return Err(refuse(&format!("a checkpoint of this run ({why})")));
        }
        let mut world = World::new(scene, opts)?;
        if snapshot.steps > world.total_steps {
            return Err(Error::invalid(
                "duration",
                world.total_steps as f64 * world.dt,
                &format!(
                    "at least the checkpoint's time, {} s (a run resumes forwards)",
                    snapshot.t
                ),
            ));
        }
        let n = world.bodies.len();
        let sized = [
            snapshot.bodies.len(),
            snapshot.radii.len(),
            snapshot.centres.len(),
            snapshot.vels.len(),
            snapshot.prev.len(),
            snapshot.prev_centres.len(),
            snapshot.prev_vels.len(),
            snapshot.in_play.len(),
            snapshot.sample_centres.len(),
        ];
        if sized.iter().any(|&k| k != n) || snapshot.rapier.bodies.len() != n {
            return Err(refuse(&format!(
                "a checkpoint whose state has one entry per sphere ({n}); it does not"
            )));
        }
        let mut rapier = snapshot.rapier;
        // What rapier does not store: its pipelines are workspace, rebuilt each step.
        rapier.integration_parameters = world.rapier.world.integration_parameters;
        rapier.gravity = world.rapier.world.gravity;
        world.rapier.world = rapier;
        let mut contacts = Vec::new();
        for (k, (b, s)) in world.bodies.iter_mut().zip(snapshot.bodies).enumerate() {
            if world.rapier.world.bodies.get(s.handle).is_none()
                || world.rapier.world.colliders.get(s.collider).is_none()
            {
                return Err(refuse(&format!(
                    "a checkpoint whose sphere {k} has its rapier body and collider"
                )));
            }
            *b = Body {
                handle: s.handle,
                collider: s.collider,
                mass: s.mass,
                params: s.params,
                impacts: s.impacts,
                hot_impacts: s.hot_impacts,
                death: s.death,
                fracture_rng: s.fracture_rng.rng(),
                ccd: s.ccd,
                held: s.held,
                dirty: s.dirty,
                level: s.level,
                rng: s.rng.rng(),
                contact: None,
                resting: s.resting,
                lost: s.lost,
                traced: s.traced,
            };
            if let Some(c) = s.contact {
                contacts.push((k, c));
            }
        }
        for (k, c) in contacts {
            let contact = world_contact(c, &world.bodies[k], &world, snapshot.steps)?;
            world.bodies[k].contact = Some(contact);
        }
        world.radii = snapshot.radii;
        world.next_radii = snapshot.next_radii;
        world.centres = snapshot.centres;
        world.vels = snapshot.vels;
        world.prev = snapshot.prev;
        world.prev_centres = snapshot.prev_centres;
        world.prev_vels = snapshot.prev_vels;
        world.in_play = snapshot.in_play;
        world.sample_centres = snapshot.sample_centres;
        world.t = snapshot.t;
        world.steps = snapshot.steps;
        world.next_track = snapshot.next_track;
        world.impacts = snapshot.impacts;
        world.bounce_height_sum = snapshot.bounce_height_sum;
        world.map_extrapolated = snapshot.map_extrapolated;
        world.hspeed_sum = snapshot.hspeed_sum;
        world.hspeed_max = snapshot.hspeed_max;
        world.hspeed_count = snapshot.hspeed_count;
        world.chain_wall = snapshot.chain_wall;
        world.wall = Instant::now()
            .checked_sub(Duration::from_secs_f64(snapshot.wall_seconds.max(0.0)))
            .unwrap_or_else(Instant::now);
        world.progress.set_position(world.steps);
        Ok(world)
    }
}

/// A contact of sphere `b` restored in `world` at world step `steps`: a timed one as it was, a
/// live chain replayed from its first touch through the same advances as the run made (stage 4).
fn world_contact(c: ContactSnapshot, b: &Body, world: &World, steps: u64) -> Result<Contact> {
    Ok(match c {
        ContactSnapshot::Timed {
            start,
            v_in,
            step,
            contact_time,
            release_speed,
        } => Contact {
            start,
            v_in,
            step,
            normal: Normal::Timed {
                contact_time,
                release_speed,
            },
        },
        ContactSnapshot::Chain { start, v_in, step } => {
            let mut cfg = ImpactConfig::from_speed(b.params, world.numerics, v_in, world.plate.hot);
            cfg.trace_interval = b.traced.then_some(TRACE_INTERVAL);
            let run = ImpactRun::start(&cfg).map_err(|e| e.with_step_field("model.dt"))?;
            let mut c = Contact {
                start,
                v_in,
                step,
                normal: Normal::Chain(Box::new(run)),
            };
            for j in step..=steps {
                c.advance_to(j as f64 * world.dt)
                    .map_err(|e| e.with_step_field("model.dt"))?;
            }
            c
        }
    })
}

impl World {
    /// Steps until the run's end, a stop (`interrupt` set, checked before each step) or the
    /// first step that ends at or after `until` [s], whichever is first. Whether it stopped on
    /// `interrupt`.
    pub fn run_until(
        &mut self,
        until: f64,
        observer: &mut dyn super::Observer,
        interrupt: Option<&std::sync::atomic::AtomicBool>,
    ) -> Result<bool> {
        while !self.is_finished() && self.t < until {
            if interrupt.is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
                return Ok(true);
            }
            self.step(observer)?;
        }
        Ok(false)
    }

    /// Every sphere's radius now [m], by id.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }

    /// The next checkpoint time after now for checkpoints every `every` [s] of simulated time:
    /// the next whole multiple of it.
    pub fn next_checkpoint(&self, every: f64) -> f64 {
        ((self.t / every).floor() + 1.0) * every
    }
}
