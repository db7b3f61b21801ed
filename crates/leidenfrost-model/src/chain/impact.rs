//! One impact: from first touch at the impact speed until the chain has left the plate for good.

use super::{Chain, ChainParams, Event, Numerics, StepPolicy, Stepper};
use crate::analysis::spectrum;
use crate::error::{Error, Result, check_range};
use crate::material::impact_speed;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// How to run one impact.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpactConfig {
    /// Model parameters (their gravity is the impact's).
    pub params: ChainParams,
    /// Stepper, time step and accuracy target.
    pub numerics: Numerics,
    /// Speed at first touch [m/s], downwards positive: the chain touches the plate at it.
    pub impact_speed: f64,
    /// The drop height this impact stands for [m], reported in the result: given, or
    /// V^2 / 2g for an impact given by its speed. The physics uses only `impact_speed`.
    pub drop_height: f64,
    /// Hot plate (vapour law on) or cold (no vapour).
    pub hot: bool,
    /// Longest simulated time [s] before a chain still on the plate is declared at rest.
    pub max_duration: f64,
    /// Sampling interval of the optional trace [s]; `None` records no trace.
    pub trace_interval: Option<f64>,
}

/// Default longest simulated time of one impact [s].
pub const DEFAULT_MAX_DURATION: f64 = 0.5;

impl ImpactConfig {
    /// An impact of the chain `params` dropped from `drop_height` [m]: it touches the plate at
    /// sqrt(2 g H) with the parameters' gravity.
    pub fn from_height(
        params: ChainParams,
        numerics: Numerics,
        drop_height: f64,
        hot: bool,
    ) -> Self {
        ImpactConfig {
            params,
            numerics,
            impact_speed: impact_speed(drop_height, params.gravity),
            drop_height,
            hot,
            max_duration: DEFAULT_MAX_DURATION,
            trace_interval: None,
        }
    }

    /// An impact of the chain `params` touching the plate at `speed` [m/s] (downwards positive).
    pub fn from_speed(params: ChainParams, numerics: Numerics, speed: f64, hot: bool) -> Self {
        ImpactConfig {
            params,
            numerics,
            impact_speed: speed,
            drop_height: speed * speed / (2.0 * params.gravity),
            hot,
            max_duration: DEFAULT_MAX_DURATION,
            trace_interval: None,
        }
    }

    /// The paper's parameters and the default numerics, dropped from `drop_height` [m].
    pub fn new(drop_height: f64, hot: bool) -> Self {
        Self::from_height(
            ChainParams::default(),
            Numerics::default(),
            drop_height,
            hot,
        )
    }
}

/// Safety factor on the stability limit for an automatic step.
const STABILITY_SAFETY: f64 = 0.5;

/// Interval at which the gap is sampled for its spectrum [s] (Nyquist 100 kHz).
const SPECTRUM_INTERVAL: f64 = 5e-6;

/// Width of the moving average that stands for the experiments' < 1 kHz low-pass filter [s].
const LOWPASS_WINDOW: f64 = 5e-4;

/// One sample of an impact's trace (SI units).
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct TraceRow {
    /// Time since first touch [s].
    pub t: f64,
    /// Height of the bottom mass [m] (the gap when positive).
    pub gap: f64,
    /// Vapour overpressure [Pa].
    pub pressure: f64,
    /// Area the vapour pushes on [m^2].
    pub area: f64,
    /// Centre-of-mass height [m].
    pub centre_height: f64,
    /// Centre-of-mass velocity [m/s].
    pub centre_velocity: f64,
    /// Force on the plate, averaged over the last step [N].
    pub plate_force: f64,
}

/// What one impact measured (SI units).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ImpactResult {
    /// Drop height H [m] the impact stands for.
    pub drop_height: f64,
    /// Rebound height [m]: centre-of-mass rise above its height at touch, plus V^2/2g at the end.
    pub rebound_height: f64,
    /// Impact speed [m/s]: sqrt(2 g H) for a drop from H.
    pub impact_speed: f64,
    /// Centre-of-mass speed at the end, upwards [m/s].
    pub release_speed: f64,
    /// From first touch to the last time the bottom mass left the plate [s].
    pub contact_time: f64,
    /// Impulse delivered to the plate (penalty and vapour) [N s].
    pub impulse: f64,
    /// Impulse over contact time [N].
    pub mean_force: f64,
    /// Peak plate force after a 0.5 ms moving average, the experiments' < 1 kHz low-pass [N].
    pub peak_force: f64,
    /// Peak plate force averaged over one step, unfiltered (dominated by touch-down spikes) [N].
    pub peak_force_raw: f64,
    /// Highest gap between first touch and last lift-off [m].
    pub max_gap: f64,
    /// Gap cycles within contact: the gap opened past l* and closed again (complete work
    /// cycles of Fig. 4a) [-].
    pub gap_cycles: usize,
    /// Times the bottom mass rose past l* during build-up [-].
    pub trap_openings: usize,
    /// Dominant frequency of the gap's power spectrum during contact [Hz]; null if no gap opened.
    pub gap_frequency: Option<f64>,
    /// M g (rebound height - drop height) [J]: positive on gain.
    pub energy_change: f64,
    /// Internal vibration energy carried away [J].
    pub internal_energy: f64,
    /// Whether the chain was still on the plate after `max_duration` (rebound height 0).
    pub rested: bool,
    /// Simulated time [s].
    pub duration: f64,
    /// Outer time steps taken [-] (accepted ones, with the adaptive policy).
    pub steps: u64,
    /// Time step [s]: the fixed one, or the mean of the adaptive policy's (duration / steps).
    pub dt: f64,
    /// Shortest step taken [s].
    pub dt_min: f64,
    /// Longest step taken [s].
    pub dt_max: f64,
    /// Steps the adaptive policy took back and retried shorter [-].
    pub rejected_steps: u64,
    /// Times an automatic step was halved after the chain stiffened beyond its limit [-].
    pub dt_halvings: u32,
    /// Stepper (its name in the JSON).
    pub stepper: Stepper,
    /// Step policy (its name in the JSON).
    pub policy: StepPolicy,
    /// Number of masses.
    pub n: usize,
    /// Hot plate?
    pub hot: bool,
    /// Wall-clock time of the run [s].
    pub wall_seconds: f64,
}

/// An impact's result with its optional traces.
#[derive(Debug, Clone)]
pub struct Impact {
    /// The numbers.
    pub result: ImpactResult,
    /// Samples at `trace_interval` (empty if none was asked for).
    pub trace: Vec<TraceRow>,
    /// The gap sampled every 5 us between first touch and last lift-off [m].
    pub gap_during_contact: Vec<f64>,
    /// Sampling interval of `gap_during_contact` [s].
    pub gap_interval: f64,
}

/// Automatic fixed time step [s] for an impact at `speed` [m/s]: the smaller of a safe fraction
/// of the stability limit at the compression estimated from the shock strain V/c, and the step
/// that meets the accuracy target ([`Numerics::fixed_step_in_transits`] bond transit times).
pub fn auto_dt(params: &ChainParams, num: &Numerics, speed: f64) -> f64 {
    let lambda_est = (1.0 - 1.5 * speed / params.sound_speed()).max(0.3);
    let stab = match num.stepper {
        Stepper::Explicit => params.explicit_stability_limit(lambda_est),
        Stepper::Implicit => params.chain_stability_limit(lambda_est),
    };
    let transits = num.fixed_step_in_transits(params.contact_area, params.alpha);
    (STABILITY_SAFETY * stab).min(params.bond_transit_time() * transits)
}

/// Runs one impact. A given `dt` beyond the stability limit is refused; an automatic one is
/// halved and the impact rerun if the chain stiffens beyond it.
pub fn run_impact(cfg: &ImpactConfig) -> Result<Impact> {
    let mut run = ImpactRun::start(cfg)?;
    run.advance_to(f64::INFINITY)?;
    run.finish()
}

/// An impact that can be advanced piece by piece (the world's per-contact subsystem).
#[derive(Debug, Clone)]
pub struct ImpactRun {
    cfg: ImpactConfig,
    automatic: bool,
    dt: f64,
    dt_halvings: u32,
    start: Instant,
    chain: Chain,
    centre0: f64,
    max_steps: u64,
    steps: u64,
    impulse: f64,
    peak_raw: f64,
    last_leave: Option<f64>,
    gap_cycles: usize,
    opened_since_touch: bool,
    trap_openings: usize,
    max_gap: f64,
    excursion_max: f64,
    force_bins: Vec<f64>,
    gap_samples: Vec<f64>,
    sample_dt: f64,
    trace: Vec<TraceRow>,
    next_trace: f64,
    prev: (f64, f64),
    rested: bool,
    done: bool,
    /// An internal energy [J] and the bottom's largest reach below the centre with it [m].
    reach_cache: (f64, f64),
    /// Next step of the adaptive policy [s].
    next_h: f64,
    /// Steps taken back by the adaptive policy.
    rejected: u64,
    /// Shortest and longest step taken [s].
    h_range: (f64, f64),
    /// Shortest step the adaptive policy tries [s].
    h_floor: f64,
}

/// Steps between checks of the end criterion (an O(N) energy sum); the rebound height is
/// measured from energy, so a later end changes nothing but the run's length.
const END_CHECK_EVERY: u64 = 8;

/// Factor on the internal energy at an end check for the bottom's reach: covers the time
/// stepping's fluctuation of the energy in flight (see `cannot_touch_before_apex`). Measured
/// over the 40 heights of Fig. 4d, hot and cold, both policies: between the end checks of one
/// impact the internal energy varies by at most 3.5 %, late touches included.
const ENERGY_MARGIN: f64 = 1.1;

/// Share of the stability limit at the current compression an adaptive step may take.
const ADAPTIVE_STABILITY_SHARE: f64 = 0.5;

/// Share of the stability limit taken as the step while the chain is off the plate, its
/// centre above d/2 (no vapour force): in free flight the rebound height is exact whatever the
/// step, and the step only has to follow the bottom's ringing well enough to find a late touch
/// (measured: the closest approach of a near miss moves by < 0.2 um against fine steps).
const FLIGHT_STABILITY_SHARE: f64 = 0.2;

/// Share of the stability limit the automatic fixed step grows to while the chain is off the
/// plate with its centre above d/2 (free flight, as `FLIGHT_STABILITY_SHARE`): the rebound height
/// is exact there whatever the step, and the corrected forces keep the ringing's phase.
/// Measured over the 40 heights of Fig. 4d: the worst errors do not move (2.45e-3 / 1.69e-2 with
/// or without it, 0.2 and 0.35 alike) and a hot 3.5 cm impact takes 5 800 steps at 0.35 instead
/// of 7 152 (6 448 at 0.2); at 0.5 a chain folded in flight. 0.3 keeps a margin to that. (The
/// `printed` contact-area law has near-misses in flight that such steps turn into touches: its
/// steps do not grow, `numerics::PRINTED_STEP_SHARE`.)
const FIXED_FLIGHT_STABILITY_SHARE: f64 = 0.3;

/// Growth and shrink limits of the adaptive step per step.
const ADAPTIVE_GROWTH: [f64; 2] = [0.2, 2.0];

/// Most steps taken back in a row before the adaptive policy gives up.
const MAX_REJECTIONS: u32 = 60;

/// Most halvings of an automatic step.
const MAX_HALVINGS: u32 = 11;

/// Fastest impact the chain model takes [m/s] (a drop of 128 m at the paper's gravity); the
/// paper's are below 1 m/s.
pub const MAX_IMPACT_SPEED: f64 = 50.0;

impl ImpactRun {
    /// Validates the configuration and sets up the chain touching the plate.
    pub fn start(cfg: &ImpactConfig) -> Result<ImpactRun> {
        cfg.params.validate_for_impact()?;
        cfg.numerics.validate()?;
        check_range("impact_speed", cfg.impact_speed, 0.0, MAX_IMPACT_SPEED)?;
        if !(cfg.drop_height.is_finite() && cfg.drop_height >= 0.0) {
            return Err(Error::key(
                "drop_height",
                cfg.drop_height,
                "a finite height >= 0 [m]",
            ));
        }
        check_range("max_duration", cfg.max_duration, 1e-6, 1e3)?;
        let num = &cfg.numerics;
        if num.effective_policy() == StepPolicy::Adaptive {
            // The first step: a tenth of a bond transit, or the stability limit's safe share
            // if shorter; the error control sets the rest.
            let dt = (0.1 * cfg.params.bond_transit_time())
                .min(ADAPTIVE_STABILITY_SHARE * cfg.params.chain_stability_limit(1.0));
            return Self::with_dt(cfg, dt, false, 0, Instant::now());
        }
        match num.dt {
            Some(dt) => {
                let limit = match num.stepper {
                    Stepper::Explicit => cfg.params.explicit_stability_limit(1.0),
                    Stepper::Implicit => cfg.params.chain_stability_limit(1.0),
                };
                if dt > limit {
                    return Err(Error::UnstableStep {
                        field: crate::error::STEP_KEY.into(),
                        dt,
                        limit,
                        stepper: num.stepper.name().into(),
                        context: " of the unstrained chain".into(),
                    });
                }
                Self::with_dt(cfg, dt, false, 0, Instant::now())
            }
            None => {
                let dt = auto_dt(&cfg.params, num, cfg.impact_speed);
                Self::with_dt(cfg, dt, true, 0, Instant::now())
            }
        }
    }

    fn with_dt(
        cfg: &ImpactConfig,
        dt: f64,
        automatic: bool,
        dt_halvings: u32,
        start: Instant,
    ) -> Result<ImpactRun> {
        let chain = Chain::new(
            cfg.params,
            cfg.numerics.stepper,
            cfg.hot,
            true,
            0.0,
            -cfg.impact_speed,
        )?;
        Ok(ImpactRun {
            cfg: cfg.clone(),
            automatic,
            dt,
            dt_halvings,
            start,
            centre0: chain.centre_height(),
            prev: (chain.time(), chain.gap()),
            chain,
            max_steps: match cfg.numerics.effective_policy() {
                StepPolicy::Fixed => (cfg.max_duration / dt).ceil() as u64,
                StepPolicy::Adaptive => u64::MAX,
            },
            steps: 0,
            impulse: 0.0,
            peak_raw: 0.0,
            last_leave: None,
            gap_cycles: 0,
            opened_since_touch: false,
            trap_openings: 0,
            max_gap: 0.0,
            excursion_max: 0.0,
            force_bins: Vec::new(),
            gap_samples: vec![0.0],
            sample_dt: match cfg.numerics.effective_policy() {
                StepPolicy::Fixed => SPECTRUM_INTERVAL.max(dt),
                StepPolicy::Adaptive => SPECTRUM_INTERVAL,
            },
            trace: Vec::new(),
            next_trace: 0.0,
            rested: false,
            done: false,
            reach_cache: (f64::NEG_INFINITY, f64::INFINITY),
            next_h: dt,
            rejected: 0,
            h_range: (f64::INFINITY, 0.0),
            h_floor: 1e-6 * cfg.params.bond_transit_time(),
        })
    }

    /// Time since first touch [s].
    pub fn time(&self) -> f64 {
        self.chain.time()
    }

    /// Outer time steps taken so far [-] (accepted ones, with the adaptive policy).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Whether the chain has left the plate for good (or come to rest on it).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// Centre-of-mass rise above its height at first touch [m] (negative while compressed).
    pub fn centre_offset(&self) -> f64 {
        self.chain.centre_height() - self.centre0
    }

    /// Centre-of-mass velocity [m/s], upwards positive.
    pub fn centre_velocity(&self) -> f64 {
        self.chain.centre_velocity()
    }

    /// The chain (gap, pressure, ...).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Height [m] the centre of mass rises above its height at first touch, from where it is
    /// now and its upward speed (V^2 / 2g in the parameters' gravity); 0 once it came to rest.
    pub fn rebound_height(&self) -> f64 {
        if self.rested {
            return 0.0;
        }
        let up = self.centre_velocity().max(0.0);
        self.centre_offset() + up * up / (2.0 * self.cfg.params.gravity)
    }

    /// Upward speed [m/s] of the centre of mass as it passes its height at first touch: what a
    /// ballistic flight that reaches [`ImpactRun::rebound_height`] leaves the plate with.
    pub fn rebound_speed(&self) -> f64 {
        (2.0 * self.cfg.params.gravity * self.rebound_height().max(0.0)).sqrt()
    }

    /// Steps until `time` [s] since first touch or the end of the impact, whichever is first.
    /// Returns whether the impact has ended. An automatic step that turns out too large is
    /// halved and the impact replayed from its start up to where it was.
    pub fn advance_to(&mut self, time: f64) -> Result<bool> {
        match self.advance_inner(time) {
            Err(Error::UnstableStep { .. }) | Err(Error::Simulation(_))
                if self.automatic && self.dt_halvings < MAX_HALVINGS =>
            {
                let reached = self.chain.time();
                *self = Self::with_dt(
                    &self.cfg,
                    0.5 * self.dt,
                    true,
                    self.dt_halvings + 1,
                    self.start,
                )?;
                self.advance_to(reached)?;
                self.advance_to(time)
            }
            other => other,
        }
    }

    fn advance_inner(&mut self, time: f64) -> Result<bool> {
        let p = self.cfg.params;
        let radius = p.sphere.radius();
        let inv_bin = 5.0 / LOWPASS_WINDOW;
        while !self.done && self.chain.time() < time {
            if self.steps >= self.max_steps || self.chain.time() >= self.cfg.max_duration {
                if self.chain.in_contact() || self.chain.gap() <= 0.0 {
                    self.rested = true;
                    self.done = true;
                    break;
                }
                return Err(Error::Simulation(format!(
                    "the impact at {} m/s did not end within {} s of simulated time",
                    self.cfg.impact_speed, self.cfg.max_duration
                )));
            }
            let dt = match self.cfg.numerics.effective_policy() {
                StepPolicy::Fixed => {
                    let chain = &self.chain;
                    let grows = super::numerics::flight_steps_grow(self.cfg.params.contact_area);
                    let h = if self.automatic && grows && chain.in_free_flight() {
                        // Halved with the step, should the chain have folded.
                        let share =
                            FIXED_FLIGHT_STABILITY_SHARE * 0.5f64.powi(self.dt_halvings as i32);
                        self.dt.max(share * chain.stability_limit())
                    } else {
                        self.dt
                    };
                    self.chain.step(h)?;
                    h
                }
                StepPolicy::Adaptive => self.adaptive_step()?,
            };
            self.h_range = (self.h_range.0.min(dt), self.h_range.1.max(dt));
            let chain = &mut self.chain;
            self.steps += 1;
            let t = chain.time();
            let j = chain.last_plate_impulse;
            self.impulse += j;
            self.peak_raw = self.peak_raw.max(j / dt);
            // `as` rounds toward zero and takes negatives to 0: the floor for a step's middle.
            let b = ((t - 0.5 * dt) * inv_bin) as usize;
            if self.force_bins.len() <= b {
                self.force_bins.resize(b + 1, 0.0);
            }
            self.force_bins[b] += j;

            for &(ev, _) in &chain.last_events {
                match ev {
                    Event::Touch => {
                        self.max_gap = self.max_gap.max(self.excursion_max);
                        self.excursion_max = 0.0;
                        if self.opened_since_touch {
                            self.gap_cycles += 1;
                            self.opened_since_touch = false;
                        }
                    }
                    Event::Leave => self.last_leave = Some(t),
                    Event::TrapOpen => {
                        self.trap_openings += 1;
                        self.opened_since_touch = true;
                    }
                }
            }
            let gap = chain.gap();
            self.excursion_max = self.excursion_max.max(gap);

            // Uniform samples of the gap, linearly interpolated between step ends.
            let sample_dt = self.sample_dt;
            while (self.gap_samples.len() as f64) * sample_dt <= t {
                let ts = self.gap_samples.len() as f64 * sample_dt;
                let (t0, g0) = self.prev;
                let w = if t > t0 { (ts - t0) / (t - t0) } else { 1.0 };
                self.gap_samples.push(g0 + w * (gap - g0));
            }
            self.prev = (t, gap);

            if let Some(iv) = self.cfg.trace_interval
                && t >= self.next_trace
            {
                self.trace.push(TraceRow {
                    t,
                    gap,
                    pressure: chain.pressure(),
                    area: chain.contact_area(),
                    centre_height: chain.centre_height(),
                    centre_velocity: chain.centre_velocity(),
                    plate_force: j / dt,
                });
                self.next_trace = t + iv;
            }

            // End: off the plate, rising, and the bottom can no longer reach the plate before
            // the apex (see `cannot_touch_before_apex`).
            if self.steps.is_multiple_of(END_CHECK_EVERY) && chain.in_free_flight() {
                let rise = chain.centre_height() - radius;
                if chain.centre_velocity() <= 0.0 || self.cannot_touch_before_apex(rise) {
                    // At the apex whatever comes next is the next impact.
                    self.done = true;
                }
            }
        }
        Ok(self.done)
    }

    /// One step of the adaptive policy; returns its length [s].
    ///
    /// In free flight ([`Chain::in_free_flight`]), where no vapour pushes, the step is
    /// `FLIGHT_STABILITY_SHARE` of the stability limit. Otherwise the step is tried with the
    /// length the controller proposes (at most `ADAPTIVE_STABILITY_SHARE` of the stability
    /// limit) and its error estimate e ([`Chain::last_error`]) compared with the tolerance
    /// per unit time: with r = e / (tol h), a step with r > 1 is taken back and retried
    /// shorter, and the next step is h 0.9 r^(-1/2) (the estimate grows as h^2 per unit time),
    /// within `ADAPTIVE_GROWTH`. A step that folds the chain is taken back and retried at a
    /// quarter.
    fn adaptive_step(&mut self) -> Result<f64> {
        let tol = self.cfg.numerics.adaptive_tolerance();
        let h_floor = self.h_floor;
        let mut rejections = 0u32;
        loop {
            let chain = &mut self.chain;
            let limit = chain.stability_limit();
            let free = chain.in_free_flight();
            let h = if free {
                FLIGHT_STABILITY_SHARE * limit
            } else {
                self.next_h.min(ADAPTIVE_STABILITY_SHARE * limit)
            };
            chain.checkpoint();
            let ratio = match chain.step(h) {
                Ok(()) => chain.last_error / (tol * h),
                Err(Error::Simulation(_)) | Err(Error::UnstableStep { .. })
                    if h > h_floor && rejections < MAX_REJECTIONS =>
                {
                    chain.rollback();
                    chain.release();
                    self.next_h = 0.25 * h;
                    self.rejected += 1;
                    rejections += 1;
                    continue;
                }
                Err(e) => return Err(e),
            };
            let factor = if ratio > 0.0 {
                0.9 / ratio.sqrt()
            } else {
                ADAPTIVE_GROWTH[1]
            };
            if !free && ratio > 1.0 && h > h_floor {
                if rejections >= MAX_REJECTIONS {
                    return Err(Error::Simulation(format!(
                        "the adaptive step could not meet its tolerance at t = {:.6e} s \
                         (step {h:.3e} s, error {ratio:.3e} times the tolerance)",
                        chain.time()
                    )));
                }
                chain.rollback();
                chain.release();
                self.next_h = h * factor.clamp(ADAPTIVE_GROWTH[0], 0.9);
                self.rejected += 1;
                rejections += 1;
                continue;
            }
            chain.release();
            if !free {
                self.next_h = h * factor.clamp(ADAPTIVE_GROWTH[0], ADAPTIVE_GROWTH[1]);
            }
            return Ok(h);
        }
    }

    /// Whether the bottom mass, now off the plate with the centre of mass `rise` [m] above
    /// d/2 and rising, cannot reach the plate before the apex of the flight.
    ///
    /// Proof. From now to the apex the centre rises (it moves on the parabola of free fall:
    /// the springs' forces cancel in the sum, and the vapour pushes only while the centre is
    /// below d/2, where the contact area of either law is zero), so it stays at least `rise`
    /// above d/2. The bottom mass sits d/2 + u below the centre, where u is the offset of
    /// [`super::model::max_bottom_offset`], a function of the springs' stretches alone. Uniform
    /// gravity does not act on the internal motion, so while the bottom is off the plate the
    /// internal energy E (motion relative to the centre plus the springs' energy) is
    /// conserved, and the elastic energy never exceeds it. Hence u <= U(E), the largest offset
    /// of any shape with elastic energy E, and the bottom stays above the plate while
    /// rise > U(E). The time stepping conserves E only approximately, so the bound is taken at
    /// `ENERGY_MARGIN` times the current E; U grows with E, so the bound computed for a larger
    /// energy is kept and reused while E stays below it.
    fn cannot_touch_before_apex(&mut self, rise: f64) -> bool {
        let e = self.chain.internal_energy();
        if e > self.reach_cache.0 {
            let cap = ENERGY_MARGIN * e;
            self.reach_cache = (cap, self.chain.bottom_reach(cap));
        }
        rise > self.reach_cache.1
    }

    /// The impact's result and traces; runs it to its end first if needed.
    pub fn finish(self) -> Result<Impact> {
        self.finish_with(true)
    }

    /// [`ImpactRun::finish`] without the gap's spectrum (`gap_frequency` is `None`): the
    /// world, which reports no frequency, finishes thousands of impacts a second, and the
    /// spectrum's FFT would be a sixth of its time at chain detail.
    pub fn finish_without_gap_frequency(self) -> Result<Impact> {
        self.finish_with(false)
    }

    fn finish_with(mut self, spectrum: bool) -> Result<Impact> {
        self.advance_to(f64::INFINITY)?;
        let cfg = &self.cfg;
        let p = &cfg.params;
        let g = p.gravity;
        let dt = self.dt;
        let rebound_height = self.rebound_height();
        let chain = &self.chain;
        let vc = chain.centre_velocity();
        let rested = self.rested;
        let contact_time = if rested {
            chain.time()
        } else {
            self.last_leave.unwrap_or(chain.time())
        };
        let dt = match cfg.numerics.effective_policy() {
            StepPolicy::Fixed => dt,
            StepPolicy::Adaptive => chain.time() / self.steps.max(1) as f64,
        };
        let sample_dt = self.sample_dt;
        let mut gap_samples = self.gap_samples;
        let n_contact = ((contact_time / sample_dt).floor() as usize + 1).min(gap_samples.len());
        gap_samples.truncate(n_contact);
        let gap_frequency = if spectrum && self.max_gap > 0.0 {
            spectrum::dominant_frequency(&gap_samples, sample_dt, 1.0 / contact_time.max(dt))
        } else {
            None
        };
        let bin = LOWPASS_WINDOW / 5.0;
        let per_window = 5usize;
        let peak_force = self
            .force_bins
            .windows(per_window.min(self.force_bins.len()).max(1))
            .map(|w| w.iter().sum::<f64>() / (w.len() as f64 * bin))
            .fold(0.0, f64::max);
        let mass = p.sphere.mass;
        let result = ImpactResult {
            drop_height: cfg.drop_height,
            rebound_height,
            impact_speed: cfg.impact_speed,
            release_speed: vc,
            contact_time,
            impulse: self.impulse,
            mean_force: if contact_time > 0.0 {
                self.impulse / contact_time
            } else {
                0.0
            },
            peak_force,
            peak_force_raw: self.peak_raw,
            max_gap: self.max_gap,
            gap_cycles: self.gap_cycles,
            trap_openings: self.trap_openings,
            gap_frequency,
            energy_change: mass * g * (rebound_height - cfg.drop_height),
            internal_energy: chain.internal_energy(),
            rested,
            duration: chain.time(),
            steps: self.steps,
            dt,
            dt_min: self.h_range.0.min(self.h_range.1),
            dt_max: self.h_range.1,
            rejected_steps: self.rejected,
            dt_halvings: self.dt_halvings,
            stepper: cfg.numerics.stepper,
            policy: cfg.numerics.effective_policy(),
            n: p.n,
            hot: cfg.hot,
            wall_seconds: self.start.elapsed().as_secs_f64(),
        };
        if !result.rebound_height.is_finite() || !result.impulse.is_finite() {
            return Err(Error::Simulation(
                "the impact produced a non-finite result".into(),
            ));
        }
        Ok(Impact {
            result,
            trace: self.trace,
            gap_during_contact: gap_samples,
            gap_interval: sample_dt,
        })
    }
}
