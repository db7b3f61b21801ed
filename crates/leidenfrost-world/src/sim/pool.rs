//! Whether a per-sphere stage goes to the thread pool, decided by timing it both ways.
//!
//! Handing a stage to the pool pays only when its work outweighs waking the workers, and that
//! depends on the machine, the load and the stage (at map detail a stage is a few microseconds
//! per thousand spheres; a virtual machine's wake-up costs tens of microseconds). So each stage
//! keeps the running cost of both ways and takes the cheaper, trying the other one now and then
//! in case the balance has moved. The choice changes only the wall time: either way computes
//! every sphere on its own and merges in sphere order, so the outputs are the same bit for bit.

use std::time::Instant;

/// A stage tries the way it is not using once in this many calls.
const PROBE_EVERY: u64 = 64;

/// Weight of a new timing in a way's running cost [-]: high, since the way not in use is timed
/// rarely and must follow a change of load quickly.
const NEW_WEIGHT: f64 = 0.3;

/// The per-sphere stages that may go to the pool.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Stage {
    /// Stage 3: rim walls, lost spheres, new contacts.
    Start = 0,
    /// Stage 5: contacts applied, releases.
    Apply = 1,
    /// The end of stage 6: every sphere's gap for the next step's crossings.
    Gaps = 2,
    /// The end of stage 2: centres and velocities read from rapier.
    Read = 3,
}

/// The running cost of one stage done serially and on the pool.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PoolChoice {
    /// Whether the pool may be used at all (more than one worker, enough spheres); if not, the
    /// stage stays serial and is not timed (a small scene's step is a few microseconds).
    eligible: bool,
    calls: u64,
    /// Running cost per call [s], serial and on the pool (`None`: not timed yet).
    cost: [Option<f64>; 2],
}

impl PoolChoice {
    /// A stage's choice, `eligible` if the pool may be used at all.
    pub(crate) fn new(eligible: bool) -> PoolChoice {
        PoolChoice {
            eligible,
            calls: 0,
            cost: [None, None],
        }
    }

    /// Whether the next call goes to the pool: never if not eligible; else each way once first
    /// (serially first), then the cheaper, and the other one every `PROBE_EVERY` calls.
    pub(crate) fn parallel(&self) -> bool {
        if !self.eligible {
            return false;
        }
        match self.cost {
            [None, _] => false,
            [Some(_), None] => true,
            [Some(serial), Some(pool)] => (pool < serial) != self.calls.is_multiple_of(PROBE_EVERY),
        }
    }

    /// Times `work`, done on the pool if `parallel`, and keeps its cost.
    pub(crate) fn timed<T>(&mut self, parallel: bool, work: impl FnOnce() -> T) -> T {
        if !self.eligible {
            return work();
        }
        let started = Instant::now();
        let out = work();
        self.record(parallel, started.elapsed().as_secs_f64());
        out
    }

    fn record(&mut self, parallel: bool, seconds: f64) {
        let way = &mut self.cost[usize::from(parallel)];
        *way = Some(way.map_or(seconds, |c| c + NEW_WEIGHT * (seconds - c)));
        self.calls += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tries_both_ways_then_keeps_the_cheaper_and_probes_the_other() {
        let mut c = PoolChoice::new(true);
        assert!(!c.parallel(), "serial first");
        c.record(false, 1e-5);
        assert!(c.parallel(), "then the pool");
        c.record(true, 4e-5);
        let picks: Vec<bool> = (0..2 * PROBE_EVERY)
            .map(|_| {
                let p = c.parallel();
                c.record(p, if p { 4e-5 } else { 1e-5 });
                p
            })
            .collect();
        let on_pool = picks.iter().filter(|&&p| p).count();
        assert_eq!(on_pool, 2, "the dearer way only as a probe: {picks:?}");
    }

    #[test]
    fn stays_serial_and_untimed_when_not_eligible() {
        let mut c = PoolChoice::new(false);
        for _ in 0..3 * PROBE_EVERY {
            assert!(!c.parallel());
            c.timed(false, || ());
        }
        assert_eq!((c.calls, c.cost), (0, [None, None]));
    }

    #[test]
    fn follows_a_change_of_cost() {
        let mut c = PoolChoice::new(true);
        c.record(false, 1e-5);
        c.record(true, 4e-5);
        // The pool becomes four times cheaper than serial: after a few probes it is chosen.
        let mut last = false;
        for _ in 0..10 * PROBE_EVERY {
            let p = c.parallel();
            c.record(p, if p { 0.25e-5 } else { 1e-5 });
            last = p;
        }
        assert!(last, "the pool, cheaper now, is chosen");
    }
}
