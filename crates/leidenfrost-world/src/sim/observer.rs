//! What a run reports as it goes: track samples, impacts and chain traces, to an [`Observer`].

use leidenfrost_model::Result;
use leidenfrost_tracks::{Track, Tracks};
use serde::{Deserialize, Serialize};

/// One row of the tracks table.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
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
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
pub struct ImpactRow {
    /// Time of first touch [s].
    pub t: f64,
    /// Sphere id.
    pub id: usize,
    /// Normal impact speed [m/s].
    pub v_in: f64,
    /// Normal release speed [m/s]: the speed a ballistic flight to the impact's rebound height
    /// leaves with.
    pub v_out: f64,
    /// Kinetic energy gained (+) or lost (-) in the normal motion [J].
    pub energy_change: f64,
    /// Contact time [s].
    pub contact_time: f64,
    /// Sphere mass [kg].
    pub mass: f64,
}

/// Why a sphere stopped bouncing.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// The empirical fracture hazard (`ageing.fracture_mean_impacts`): it lies where it broke.
    Fracture,
    /// It shrank below `ageing.min_mass_fraction` of its mass and left the plate.
    BoiledAway,
    /// It flew over the plate's edge and fell.
    Lost,
}

/// One row of the deaths table: a sphere stops bouncing.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct DeathRow {
    /// Time [s].
    pub t: f64,
    /// Sphere id.
    pub id: usize,
    /// Why.
    pub cause: Cause,
    /// Its sphere-plate impacts up to then [-].
    pub impacts: u64,
    /// Its mass then [kg].
    pub mass: f64,
}

/// Chain detail of a traced sphere: (t [s], gap [m], pressure [Pa]).
pub type ChainSample = (f64, f64, f64);

/// One world step as observers see it: the state at its start and at its end. Between the two
/// the spheres are taken to move linearly (the step is 1 ms or less), which is how the world's
/// own track samples and a camera's frames are placed at exact times inside a step.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// Time at the start of the step [s].
    pub t0: f64,
    /// Time at its end [s].
    pub t1: f64,
    /// Centres at the start [m], by sphere id.
    pub c0: &'a [[f64; 3]],
    /// Centres at the end [m].
    pub c1: &'a [[f64; 3]],
    /// Velocities at the start [m/s].
    pub v0: &'a [[f64; 3]],
    /// Velocities at the end [m/s].
    pub v1: &'a [[f64; 3]],
    /// Whether each sphere is still in play (not lost over the edge).
    pub in_play: &'a [bool],
}

impl Step<'_> {
    /// Sphere `id`'s centre [m] and velocity [m/s] at time `t` [s] in [t0, t1], interpolated.
    pub fn at(&self, id: usize, t: f64) -> ([f64; 3], [f64; 3]) {
        let w = if self.t1 > self.t0 {
            ((t - self.t0) / (self.t1 - self.t0)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let lerp = |a: [f64; 3], b: [f64; 3]| {
            [
                a[0] + w * (b[0] - a[0]),
                a[1] + w * (b[1] - a[1]),
                a[2] + w * (b[2] - a[2]),
            ]
        };
        (
            lerp(self.c0[id], self.c1[id]),
            lerp(self.v0[id], self.v1[id]),
        )
    }

    /// Every sphere still in play, with its centre [m] at time `t` [s].
    pub fn centres_at(&self, t: f64) -> impl Iterator<Item = (usize, [f64; 3])> + '_ {
        (0..self.c1.len())
            .filter(|&i| self.in_play[i])
            .map(move |i| (i, self.at(i, t).0))
    }
}

/// Receives what a run produces, as it produces it. Every method does nothing by default; an
/// error ends the run with that error.
pub trait Observer {
    /// Every world step (for observers that sample on their own clock, such as a camera).
    fn step(&mut self, _step: &Step<'_>) -> Result<()> {
        Ok(())
    }

    /// A track sample at time `t` [s], a whole multiple of the scene's track interval: one row
    /// per sphere still in play (lost ones left out).
    fn tracks(&mut self, _t: f64, _rows: &[TrackRow]) -> Result<()> {
        Ok(())
    }

    /// Every sphere's centre by id [m] at time `t` [s]: at each track sample and once more at
    /// the end of the run.
    fn positions(&mut self, _t: f64, _centres: &[[f64; 3]]) -> Result<()> {
        Ok(())
    }

    /// A completed impact.
    fn impact(&mut self, _row: &ImpactRow) -> Result<()> {
        Ok(())
    }

    /// A traced sphere's chain samples, at the end of each of its impacts.
    fn chain_trace(&mut self, _id: usize, _samples: &[ChainSample]) -> Result<()> {
        Ok(())
    }

    /// A sphere stopped bouncing (fracture, boiled away, lost over the edge).
    fn death(&mut self, _row: &DeathRow) -> Result<()> {
        Ok(())
    }

    /// Every sphere's radius by id [m] at time `t` [s], for spheres that shrink: at the first
    /// track sample of every simulated second of an ageing run.
    fn radii(&mut self, _t: f64, _radii: &[f64]) -> Result<()> {
        Ok(())
    }
}

/// Observes nothing.
impl Observer for () {}

/// Both observers, in turn.
impl<A: Observer, B: Observer> Observer for (A, B) {
    fn step(&mut self, step: &Step<'_>) -> Result<()> {
        self.0.step(step)?;
        self.1.step(step)
    }

    fn tracks(&mut self, t: f64, rows: &[TrackRow]) -> Result<()> {
        self.0.tracks(t, rows)?;
        self.1.tracks(t, rows)
    }

    fn positions(&mut self, t: f64, centres: &[[f64; 3]]) -> Result<()> {
        self.0.positions(t, centres)?;
        self.1.positions(t, centres)
    }

    fn impact(&mut self, row: &ImpactRow) -> Result<()> {
        self.0.impact(row)?;
        self.1.impact(row)
    }

    fn chain_trace(&mut self, id: usize, samples: &[ChainSample]) -> Result<()> {
        self.0.chain_trace(id, samples)?;
        self.1.chain_trace(id, samples)
    }

    fn death(&mut self, row: &DeathRow) -> Result<()> {
        self.0.death(row)?;
        self.1.death(row)
    }

    fn radii(&mut self, t: f64, radii: &[f64]) -> Result<()> {
        self.0.radii(t, radii)?;
        self.1.radii(t, radii)
    }
}

/// Every observer of the list, in order (as `Vec<&mut dyn Observer>` for outputs chosen at run
/// time).
impl<O: Observer> Observer for Vec<O> {
    fn step(&mut self, step: &Step<'_>) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.step(step))
    }

    fn tracks(&mut self, t: f64, rows: &[TrackRow]) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.tracks(t, rows))
    }

    fn positions(&mut self, t: f64, centres: &[[f64; 3]]) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.positions(t, centres))
    }

    fn impact(&mut self, row: &ImpactRow) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.impact(row))
    }

    fn chain_trace(&mut self, id: usize, samples: &[ChainSample]) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.chain_trace(id, samples))
    }

    fn death(&mut self, row: &DeathRow) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.death(row))
    }

    fn radii(&mut self, t: f64, radii: &[f64]) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.radii(t, radii))
    }
}

impl<O: Observer + ?Sized> Observer for &mut O {
    fn step(&mut self, step: &Step<'_>) -> Result<()> {
        (**self).step(step)
    }

    fn tracks(&mut self, t: f64, rows: &[TrackRow]) -> Result<()> {
        (**self).tracks(t, rows)
    }

    fn positions(&mut self, t: f64, centres: &[[f64; 3]]) -> Result<()> {
        (**self).positions(t, centres)
    }

    fn impact(&mut self, row: &ImpactRow) -> Result<()> {
        (**self).impact(row)
    }

    fn chain_trace(&mut self, id: usize, samples: &[ChainSample]) -> Result<()> {
        (**self).chain_trace(id, samples)
    }

    fn death(&mut self, row: &DeathRow) -> Result<()> {
        (**self).death(row)
    }

    fn radii(&mut self, t: f64, radii: &[f64]) -> Result<()> {
        (**self).radii(t, radii)
    }
}

/// Keeps every track row, impact and death in memory.
#[derive(Debug, Clone, Default)]
pub struct Collector {
    /// Track samples, in time order.
    pub tracks: Vec<TrackRow>,
    /// Impacts, in the order they ended.
    pub impacts: Vec<ImpactRow>,
    /// Deaths, in time order.
    pub deaths: Vec<DeathRow>,
}

impl Observer for Collector {
    fn tracks(&mut self, _t: f64, rows: &[TrackRow]) -> Result<()> {
        self.tracks.extend_from_slice(rows);
        Ok(())
    }

    fn impact(&mut self, row: &ImpactRow) -> Result<()> {
        self.impacts.push(*row);
        Ok(())
    }

    fn death(&mut self, row: &DeathRow) -> Result<()> {
        self.deaths.push(*row);
        Ok(())
    }
}

/// The instants a camera samples: `subframes` per frame, spread over `exposure` of the frame
/// interval and centred on the frame's time k / fps (one instant at k / fps without blur).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrameClock {
    /// Frames per second [1/s].
    pub fps: f64,
    /// Instants per frame [-].
    pub subframes: u32,
    /// Share of the frame interval the instants span [-].
    pub exposure: f64,
    next: u64,
}

impl FrameClock {
    /// A clock of `fps` frames per second with `subframes` instants over `exposure`.
    pub fn new(fps: f64, subframes: u32, exposure: f64) -> Self {
        FrameClock {
            fps,
            subframes: subframes.max(1),
            exposure: exposure.clamp(0.0, 1.0),
            next: 0,
        }
    }

    /// Time [s] of instant `q` (frame q / subframes, instant q % subframes), never before 0.
    fn time(&self, q: u64) -> f64 {
        let n = self.subframes as u64;
        let (k, j) = (q / n, q % n);
        let offset = if n > 1 {
            self.exposure * ((j as f64 + 0.5) / n as f64 - 0.5)
        } else {
            0.0
        };
        ((k as f64 + offset) / self.fps).max(0.0)
    }

    /// Calls `f(frame, instant, t)` for every instant not yet taken up to `t1` [s], in order.
    pub fn take(&mut self, t1: f64, mut f: impl FnMut(u64, u32, f64) -> Result<()>) -> Result<()> {
        let n = self.subframes as u64;
        loop {
            let t = self.time(self.next);
            if t > t1 + 1e-12 {
                return Ok(());
            }
            f(self.next / n, (self.next % n) as u32, t)?;
            self.next += 1;
        }
    }

    /// Whole frames taken so far.
    pub fn frames(&self) -> u64 {
        self.next / self.subframes as u64
    }
}

/// Collects every sphere's horizontal track at a camera's frames, in memory, for the track
/// statistics.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrackSampler {
    clock: FrameClock,
    tracks: Vec<Track>,
}

impl TrackSampler {
    /// Tracks at `fps` frames per second.
    pub fn new(fps: f64) -> Self {
        TrackSampler {
            clock: FrameClock::new(fps, 1, 0.0),
            tracks: Vec::new(),
        }
    }

    /// The tracks collected, spheres that were never sampled left out.
    pub fn into_tracks(self) -> Tracks {
        Tracks {
            frame_interval: 1.0 / self.clock.fps,
            tracks: self
                .tracks
                .into_iter()
                .filter(|t| !t.frames.is_empty())
                .collect(),
        }
    }
}

impl Observer for TrackSampler {
    fn step(&mut self, step: &Step<'_>) -> Result<()> {
        if self.tracks.len() < step.c1.len() {
            self.tracks = (0..step.c1.len())
                .map(|id| Track {
                    id: id as i64,
                    frames: Vec::new(),
                    x: Vec::new(),
                    y: Vec::new(),
                })
                .collect();
        }
        let tracks = &mut self.tracks;
        self.clock.take(step.t1, |frame, _, t| {
            for (id, c) in step.centres_at(t) {
                let tr = &mut tracks[id];
                tr.frames.push(frame as i64);
                tr.x.push(c[0]);
                tr.y.push(c[1]);
            }
            Ok(())
        })
    }
}
