//! The per-contact subsystem: one sphere-plate impact, which owns the sphere's normal motion
//! from first touch to release.

use super::ChainSample;
use leidenfrost_model::Result;
use leidenfrost_model::chain::ImpactRun;

/// How the normal response of a contact is computed.
pub(super) enum Normal {
    /// The live chain model.
    Chain(Box<ImpactRun>),
    /// A response known up front (the map, or a constant restitution): the sphere rests on the
    /// plate for `contact_time` [s], then leaves at `release_speed` [m/s].
    Timed {
        contact_time: f64,
        release_speed: f64,
    },
}

/// A contact in progress.
pub(super) struct Contact {
    /// World time of first touch [s].
    pub start: f64,
    /// Normal impact speed [m/s].
    pub v_in: f64,
    /// World step in which it started (a checkpoint replays a live chain from it).
    pub step: u64,
    pub normal: Normal,
}

/// Where a contact stands at a world time.
pub(super) struct ContactState {
    /// Whether the sphere has left for good.
    pub done: bool,
    /// Centre's offset along the normal from its place at first touch [m].
    pub offset: f64,
    /// Centre's velocity along the normal [m/s].
    pub normal_speed: f64,
    /// World time the contact ends (or reached) [s].
    pub end: f64,
    /// Speed of the ballistic flight to the rebound height [m/s].
    pub release_speed: f64,
}

/// What a finished contact reports.
pub(super) struct Finished {
    /// Contact time [s].
    pub contact_time: f64,
    /// Kinetic energy gained in the normal motion [J].
    pub energy_change: f64,
    /// Chain samples (t [s], gap [m], pressure [Pa]) if traced, in world time.
    pub trace: Vec<ChainSample>,
}

impl Contact {
    /// Whether a live chain computes it.
    pub(crate) fn is_live(&self) -> bool {
        matches!(self.normal, Normal::Chain(_))
    }

    /// Advances a live chain to world time `t` [s].
    pub fn advance_to(&mut self, t: f64) -> Result<()> {
        match &mut self.normal {
            Normal::Chain(run) => run.advance_to(t - self.start).map(|_| ()),
            Normal::Timed { .. } => Ok(()),
        }
    }

    /// The contact's state at world time `t` [s] (the chain's, as far as it was advanced).
    pub fn state(&self, t: f64) -> ContactState {
        match &self.normal {
            Normal::Chain(run) => ContactState {
                done: run.is_done(),
                offset: run.centre_offset(),
                normal_speed: run.centre_velocity(),
                end: self.start + run.time(),
                release_speed: run.rebound_speed(),
            },
            Normal::Timed {
                contact_time,
                release_speed,
            } => {
                let done = t - self.start >= *contact_time;
                ContactState {
                    done,
                    offset: 0.0,
                    normal_speed: if done { *release_speed } else { 0.0 },
                    end: self.start + contact_time,
                    release_speed: *release_speed,
                }
            }
        }
    }

    /// The finished contact's report, for a sphere of `mass` [kg].
    pub fn finish(self, mass: f64) -> Result<Finished> {
        match self.normal {
            Normal::Chain(run) => {
                let imp = run.finish_without_gap_frequency()?;
                let trace = imp
                    .trace
                    .iter()
                    .map(|row| (self.start + row.t, row.gap, row.pressure))
                    .collect();
                Ok(Finished {
                    contact_time: imp.result.contact_time,
                    energy_change: imp.result.energy_change,
                    trace,
                })
            }
            Normal::Timed {
                contact_time,
                release_speed,
            } => Ok(Finished {
                contact_time,
                energy_change: 0.5 * mass * (release_speed.powi(2) - self.v_in.powi(2)),
                trace: Vec::new(),
            }),
        }
    }
}
