//! State and time stepping of the chain.
//!
//! Both steppers are kick-drift-kick (velocity Verlet): symplectic, second order, and exact for
//! free flight under gravity. They differ only in the surface penalty on the bottom mass:
//! `Explicit` applies it in the kicks as written (its step is bounded by k_s and beta_s);
//! `Implicit` folds it into the drift as a backward-Euler solve (its step is bounded by the
//! chain's springs only). The vapour pressure is integrated exactly over every sub-step, and the
//! moments the bottom mass crosses y = 0 and y = l* are located inside the step by solving for
//! the sub-step that ends exactly on the threshold.

use super::{ChainParams, Stepper};
use crate::error::{Error, Result};
use serde::Serialize;

/// Stage of the vapour cycle (Supplementary eq. 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// dP/dt = -P/tau: the gap is open, vapour escapes.
    Escape,
    /// dP/dt = alpha: vapour is trapped, pressure builds up.
    Build,
}

/// A switch located inside a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// The bottom mass reached y = 0 from above: penalty on, build-up starts.
    Touch,
    /// The bottom mass rose past y = 0: penalty off.
    Leave,
    /// The bottom mass rose past l* during build-up: escape starts.
    TrapOpen,
}

/// Most switches handled inside one step; further crossings wait for the step's end.
const MAX_EVENTS_PER_STEP: usize = 8;

/// The chain's state and its derived constants.
#[derive(Debug, Clone)]
pub struct Chain {
    params: ChainParams,
    stepper: Stepper,
    /// Whether the vapour law is on (hot plate).
    hot: bool,
    /// Whether the plate exists at all (off for free-flight checks).
    surface: bool,
    m: f64,
    delta: f64,
    ks: f64,
    /// Heights of the masses, bottom first [m].
    y: Vec<f64>,
    /// Velocities of the masses [m/s].
    pub v: Vec<f64>,
    /// Spring forces on each mass at the current positions [N] (no gravity, penalty, vapour).
    spring_force: Vec<f64>,
    /// Tension of each spring at the current positions [N] (scratch for the forces).
    tension: Vec<f64>,
    /// Smallest spring stretch at the current positions [-].
    lambda_min: f64,
    /// Sum of the heights at the last force evaluation [m] (the centre of mass, times N).
    sum_y: f64,
    /// sqrt(sum_j w_j^2) of `bottom_reach`, fixed by N.
    reach_weight: f64,
    /// Time since the first touch [s].
    pub time: f64,
    /// Vapour overpressure [Pa].
    pub pressure: f64,
    /// Stage of the vapour cycle.
    pub phase: Phase,
    /// Whether the penalty acts on the bottom mass.
    pub in_contact: bool,
    /// Impulse the chain delivered to the plate in the last call to `step` [N s].
    pub last_plate_impulse: f64,
    /// Events located in the last call to `step`, with their times [s].
    pub last_events: Vec<(Event, f64)>,
}

impl Chain {
    /// An uncompressed chain with its bottom mass at height `bottom` [m], every mass moving at
    /// `velocity` [m/s]. If `bottom <= 0` and the plate exists, it starts touching (build-up).
    pub fn new(
        params: ChainParams,
        stepper: Stepper,
        hot: bool,
        surface: bool,
        bottom: f64,
        velocity: f64,
    ) -> Result<Chain> {
        params.validate()?;
        let n = params.n;
        let delta = params.rest_length();
        let y: Vec<f64> = (0..n).map(|i| bottom + i as f64 * delta).collect();
        let touching = surface && bottom <= 0.0;
        let mut chain = Chain {
            params,
            stepper,
            hot,
            surface,
            m: params.point_mass(),
            delta,
            ks: params.surface_stiffness(),
            y,
            v: vec![velocity; n],
            spring_force: vec![0.0; n],
            tension: vec![0.0; n - 1],
            lambda_min: 1.0,
            sum_y: 0.0,
            reach_weight: {
                let nf = n as f64;
                (0..n - 1)
                    .map(|j| ((nf - 1.0 - j as f64) / nf).powi(2))
                    .sum::<f64>()
                    .sqrt()
            },
            time: 0.0,
            pressure: 0.0,
            phase: if touching {
                Phase::Build
            } else {
                Phase::Escape
            },
            in_contact: touching,
            last_plate_impulse: 0.0,
            last_events: Vec::new(),
        };
        chain.update_spring_forces()?;
        Ok(chain)
    }

    /// Heights of the masses, bottom first [m].
    pub fn heights(&self) -> &[f64] {
        &self.y
    }

    /// The parameters.
    pub fn params(&self) -> &ChainParams {
        &self.params
    }

    /// The stepper.
    pub fn stepper(&self) -> Stepper {
        self.stepper
    }

    /// Number of masses.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// Never true: a chain has at least three masses.
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// Smallest spring stretch at the current positions [-].
    pub fn lambda_min(&self) -> f64 {
        self.lambda_min
    }

    /// Height of the bottom mass, i.e. the gap when positive [m].
    pub fn gap(&self) -> f64 {
        self.y[0]
    }

    /// Centre-of-mass height [m].
    pub fn centre_height(&self) -> f64 {
        self.sum_y / self.y.len() as f64
    }

    /// Centre-of-mass velocity [m/s].
    pub fn centre_velocity(&self) -> f64 {
        self.v.iter().sum::<f64>() / self.v.len() as f64
    }

    /// Total momentum [kg m/s].
    pub fn momentum(&self) -> f64 {
        self.m * self.v.iter().sum::<f64>()
    }

    /// Area [m^2] over which the vapour pushes, by the parameters' contact-area law at the
    /// centre of mass.
    pub fn contact_area(&self) -> f64 {
        self.params.contact_area_at(self.centre_height())
    }

    /// Stored elastic energy of the springs [J]: W(lambda) = kappa delta (lambda^2/2 + 1/lambda - 3/2).
    pub fn elastic_energy(&self) -> f64 {
        let kd = self.params.kappa * self.delta;
        self.y
            .windows(2)
            .map(|w| {
                let l = (w[1] - w[0]) / self.delta;
                kd * (0.5 * l * l + 1.0 / l - 1.5)
            })
            .sum()
    }

    /// Energy in motion relative to the centre of mass plus elastic energy [J]: the internal
    /// vibration, conserved in flight.
    pub fn internal_energy(&self) -> f64 {
        let vc = self.centre_velocity();
        let kinetic: f64 = self
            .v
            .iter()
            .map(|v| 0.5 * self.m * (v - vc) * (v - vc))
            .sum();
        kinetic + self.elastic_energy()
    }

    /// Total mechanical energy [J]: kinetic, gravitational (height above y = 0), elastic and
    /// the penalty spring's.
    pub fn total_energy(&self) -> f64 {
        let g = self.params.gravity;
        let kinetic: f64 = self.v.iter().map(|v| 0.5 * self.m * v * v).sum();
        let potential: f64 = self.y.iter().map(|y| self.m * g * y).sum();
        let penalty = if self.surface && self.y[0] < 0.0 {
            0.5 * self.ks * self.y[0] * self.y[0]
        } else {
            0.0
        };
        kinetic + potential + self.elastic_energy() + penalty
    }

    /// Farthest the bottom mass can reach below its place in an unstrained chain, relative to
    /// the centre of mass, with internal energy `e_int` [m]. Since W(lambda) >= kappa delta
    /// (lambda - 1)^2 / 2 for every lambda > 0 and the bottom's offset is
    /// delta sum_j w_j (lambda_j - 1) with w_j = (N-1-j)/N, Cauchy-Schwarz bounds it by
    /// delta sqrt(sum w_j^2) sqrt(2 e_int / (kappa delta)).
    pub fn bottom_reach(&self, e_int: f64) -> f64 {
        self.delta
            * self.reach_weight
            * (2.0 * e_int.max(0.0) / (self.params.kappa * self.delta)).sqrt()
    }

    /// Stability limit [s] for the current compression.
    pub fn stability_limit(&self) -> f64 {
        match self.stepper {
            Stepper::Explicit if self.surface => {
                self.params.explicit_stability_limit(self.lambda_min)
            }
            _ => self.params.chain_stability_limit(self.lambda_min),
        }
    }

    fn update_spring_forces(&mut self) -> Result<()> {
        self.drift_and_update_forces(0.0)
    }

    /// Moves every mass by `h` times its velocity and evaluates the spring forces at the new
    /// positions. Spring i pulls mass i up and mass i+1 down by its tension, so mass i feels
    /// t_i - t_{i-1}. Written as independent passes without loop-carried dependencies so the
    /// compiler vectorises them (the division above all): this is most of an impact's cost.
    fn drift_and_update_forces(&mut self, h: f64) -> Result<()> {
        let kappa = self.params.kappa;
        let inv_delta = 1.0 / self.delta;
        for (y, v) in self.y.iter_mut().zip(&self.v) {
            *y += h * v;
        }
        for (t, w) in self.tension.iter_mut().zip(self.y.windows(2)) {
            let l = (w[1] - w[0]) * inv_delta;
            let inv = 1.0 / l;
            *t = kappa * (l - inv * inv);
        }
        let n = self.y.len();
        self.spring_force[0] = self.tension[0];
        for (f, t) in self.spring_force[1..n - 1]
            .iter_mut()
            .zip(self.tension.windows(2))
        {
            *f = t[1] - t[0];
        }
        self.spring_force[n - 1] = -self.tension[n - 2];
        // Four accumulators break the add and min latency chains.
        let (mut sum, mut gap_min) = ([0.0f64; 4], [f64::INFINITY; 4]);
        for (k, w) in self.y.windows(2).enumerate() {
            let lane = k & 3;
            sum[lane] += w[1];
            gap_min[lane] = gap_min[lane].min(w[1] - w[0]);
        }
        self.sum_y = self.y[0] + (sum[0] + sum[1]) + (sum[2] + sum[3]);
        let lambda_min = gap_min[0].min(gap_min[1]).min(gap_min[2].min(gap_min[3])) * inv_delta;
        self.lambda_min = lambda_min;
        if lambda_min.is_nan()
            || lambda_min <= 0.0
            || lambda_min.is_infinite()
            || !self.sum_y.is_finite()
        {
            return Err(Error::Simulation(format!(
                "the chain folded through itself at t = {:.6e} s (smallest stretch {lambda_min:.3e}); \
                 the time step is too large for this impact",
                self.time
            )));
        }
        Ok(())
    }

    /// Pressure impulse per area [Pa s] over the next `h` seconds starting from `p0`, and the
    /// pressure at the end, in the current phase.
    fn pressure_integral(&self, p0: f64, h: f64) -> (f64, f64) {
        if !self.hot {
            return (0.0, 0.0);
        }
        match self.phase {
            Phase::Build => {
                let a = self.params.alpha;
                (p0 * h + 0.5 * a * h * h, p0 + a * h)
            }
            Phase::Escape => {
                let tau = self.params.tau;
                let decay = -(-h / tau).exp_m1(); // 1 - e^{-h/tau}, accurate for small h/tau
                (p0 * tau * decay, p0 * (1.0 - decay))
            }
        }
    }

    /// Penalty force on the bottom mass at height `y0` moving at `v0`, if the explicit stepper
    /// applies it and the contact is on [N].
    fn explicit_penalty(&self, y0: f64, v0: f64) -> f64 {
        if self.surface && self.in_contact && self.stepper == Stepper::Explicit && y0 < 0.0 {
            -self.ks * y0 - self.params.beta_s * v0
        } else {
            0.0
        }
    }

    /// Height of the bottom mass after a sub-step of length `h` from the current state, in O(1).
    fn predict_bottom(&self, h: f64, area: f64) -> f64 {
        let (j1, _) = self.pressure_integral(self.pressure, 0.5 * h);
        let (y0, v0) = (self.y[0], self.v[0]);
        let force = self.spring_force[0] + self.explicit_penalty(y0, v0);
        let v_half = v0 + 0.5 * h * (force / self.m - self.params.gravity) + j1 * area / self.m;
        let v_drift = self.implicit_drift_velocity(h, y0, v_half);
        y0 + h * v_drift
    }

    /// Velocity the bottom mass drifts with over `h`: with the implicit stepper in contact, the
    /// backward-Euler solution of m (v' - v) = h (-k_s (y0 + h v') - beta_s v').
    fn implicit_drift_velocity(&self, h: f64, y0: f64, v_half: f64) -> f64 {
        if self.surface && self.in_contact && self.stepper == Stepper::Implicit {
            (self.m * v_half - h * self.ks * y0)
                / (self.m + h * self.params.beta_s + h * h * self.ks)
        } else {
            v_half
        }
    }

    /// Earliest event within a sub-step of length `h`, as (event, sub-step length to it).
    fn next_event(&self, h: f64, area: f64) -> Option<(Event, f64)> {
        if !self.surface {
            return None;
        }
        let y0 = self.y[0];
        let y_end = self.predict_bottom(h, area);
        let lstar = self.params.trap_height;
        let mut best: Option<(Event, f64)> = None;
        let mut consider = |ev: Event, level: f64, rising: bool| {
            let crossed = if rising {
                y_end >= level
            } else {
                y_end <= level
            };
            if !crossed {
                return;
            }
            let already = if rising { y0 >= level } else { y0 <= level };
            let at = if already {
                0.0
            } else {
                self.solve_crossing(h, area, level)
            };
            if best.is_none_or(|(_, t)| at < t) {
                best = Some((ev, at));
            }
        };
        if self.in_contact {
            consider(Event::Leave, 0.0, true);
        } else {
            consider(Event::Touch, 0.0, false);
        }
        if self.hot && self.phase == Phase::Build {
            consider(Event::TrapOpen, lstar, true);
        }
        best
    }

    /// Sub-step length in (0, h] after which the bottom mass sits exactly on `level`.
    fn solve_crossing(&self, h: f64, area: f64, level: f64) -> f64 {
        let f = |s: f64| self.predict_bottom(s, area) - level;
        let (mut lo, mut hi) = (0.0, h);
        let f_lo = f(lo);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if (f(mid) > 0.0) == (f_lo > 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }

    /// One kick-drift-kick sub-step of length `h` with no switch inside. Returns the impulse
    /// on the plate [N s].
    fn substep(&mut self, h: f64) -> Result<f64> {
        let m = self.m;
        let g = self.params.gravity;
        let half = 0.5 * h;
        let area_start = self.contact_area();
        let (j1, p_mid) = self.pressure_integral(self.pressure, half);
        let mut plate_impulse = j1 * area_start;

        // First kick.
        let pen = self.explicit_penalty(self.y[0], self.v[0]);
        plate_impulse += pen * half;
        // Multiplications only: this loop and the force loop are the whole cost of an impact.
        let (kick_per_force, kick_gravity) = (half / m, half * g);
        for (v, f) in self.v.iter_mut().zip(&self.spring_force) {
            *v += kick_per_force * f - kick_gravity;
        }
        self.v[0] += (half * pen + j1 * area_start) / m;

        // Drift; the implicit penalty acts here.
        let v_half = self.v[0];
        let v_drift = self.implicit_drift_velocity(h, self.y[0], v_half);
        plate_impulse += m * (v_drift - v_half);
        self.v[0] = v_drift;
        self.time += h;
        self.drift_and_update_forces(h)?;

        // Second kick.
        let area_end = self.contact_area();
        let (j2, p_end) = self.pressure_integral(p_mid, half);
        self.pressure = p_end;
        let pen = self.explicit_penalty(self.y[0], self.v[0]);
        plate_impulse += pen * half + j2 * area_end;
        for (v, f) in self.v.iter_mut().zip(&self.spring_force) {
            *v += kick_per_force * f - kick_gravity;
        }
        self.v[0] += (half * pen + j2 * area_end) / m;
        Ok(plate_impulse)
    }

    fn apply(&mut self, event: Event) {
        match event {
            Event::Touch => {
                self.in_contact = true;
                self.phase = Phase::Build;
            }
            Event::Leave => self.in_contact = false,
            Event::TrapOpen => self.phase = Phase::Escape,
        }
    }

    /// Advances by `dt` [s], splitting the step at every switch inside it. Fails if `dt` is
    /// beyond the stability limit at the current compression, or if the chain folds.
    pub fn step(&mut self, dt: f64) -> Result<()> {
        let limit = self.stability_limit();
        if dt > limit {
            return Err(Error::UnstableStep {
                dt,
                limit,
                field: "dt".into(),
                stepper: self.stepper.name().into(),
                context: format!(
                    " at t = {:.4e} s, where the chain is compressed to stretch {:.3}",
                    self.time, self.lambda_min
                ),
            });
        }
        self.last_events.clear();
        self.last_plate_impulse = 0.0;
        let mut remaining = dt;
        for _ in 0..MAX_EVENTS_PER_STEP {
            let area = self.contact_area();
            match self.next_event(remaining, area) {
                Some((event, at)) if at < remaining => {
                    if at > 0.0 {
                        self.last_plate_impulse += self.substep(at)?;
                    }
                    self.apply(event);
                    self.last_events.push((event, self.time));
                    remaining -= at;
                }
                Some((event, _)) => {
                    self.last_plate_impulse += self.substep(remaining)?;
                    self.apply(event);
                    self.last_events.push((event, self.time));
                    return Ok(());
                }
                None => {
                    self.last_plate_impulse += self.substep(remaining)?;
                    return Ok(());
                }
            }
        }
        self.last_plate_impulse += self.substep(remaining)?;
        Ok(())
    }
}
