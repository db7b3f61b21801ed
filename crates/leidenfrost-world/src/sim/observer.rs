//! What a run reports as it goes: track samples, impacts and chain traces, to an [`Observer`].

use leidenfrost_model::Result;
use serde::Serialize;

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

/// Chain detail of a traced sphere: (t [s], gap [m], pressure [Pa]).
pub type ChainSample = (f64, f64, f64);

/// Receives what a run produces, as it produces it. Every method does nothing by default; an
/// error ends the run with that error.
pub trait Observer {
    /// A track sample at time `t` [s]: one row per sphere still in play (lost ones left out).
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
}

/// Observes nothing.
impl Observer for () {}

/// Both observers, in turn.
impl<A: Observer, B: Observer> Observer for (A, B) {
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
}

impl<O: Observer + ?Sized> Observer for &mut O {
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
}

/// Keeps every track row and impact in memory.
#[derive(Debug, Clone, Default)]
pub struct Collector {
    /// Track samples, in time order.
    pub tracks: Vec<TrackRow>,
    /// Impacts, in the order they ended.
    pub impacts: Vec<ImpactRow>,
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
}
