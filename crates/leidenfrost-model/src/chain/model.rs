//! State and time stepping of the chain.
//!
//! Both steppers are kick-drift-kick (velocity Verlet): symplectic, second order, and exact for
//! free flight under gravity. They differ only in the surface penalty on the bottom mass:
//! `Explicit` applies it in the kicks as written (its step is bounded by k_s and beta_s);
//! `Implicit` folds it into the drift as a backward-Euler solve (its step is bounded by the
//! chain's springs only). The vapour pressure is integrated exactly over every sub-step, and the
//! moments the bottom mass crosses y = 0 and y = l* are located inside the step by solving for
//! the sub-step that ends exactly on the threshold.
//!
//! **Layout of the state** (structure of arrays, one buffer set per copy of the state):
//! heights `y`, velocities `w` and the spring tensions padded with a zero at both ends,
//! `tp[0] = 0, tp[j+1] = t_j, tp[N] = 0`, so that the spring force on mass i is
//! `tp[i+1] - tp[i]` for every i with no special ends. The second half-kick of a step and the
//! first half-kick of the next use the same forces, so they are applied together: the
//! velocities of masses 1..N-1 in `w` lag their true values by a pending half-kick of length
//! `pending` with the forces at the current positions (applied on demand by
//! [`Chain::velocities`] and the energy sums). A step is then two passes over the chain, one
//! kick-and-drift and one tension pass, that the compiler vectorises; everything the plate
//! and the vapour do happens on the bottom mass alone, whose velocity is kept exact, in O(1)
//! code outside those passes.
//!
//! Three buffer sets let a step be tried and taken back: a step writes into a set that is
//! neither the current nor the one kept by [`Chain::checkpoint`], so [`Chain::rollback`] only
//! switches back (the adaptive step policy rejects steps this way, at no copying cost).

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

/// Lanes of the partial sums in the passes over the chain (fixed, so that the rounding of a
/// sum does not depend on the vector width the compiler picks).
const LANES: usize = 4;

/// One copy of the per-mass state.
#[derive(Debug, Clone)]
struct Buffers {
    /// Heights of the masses, bottom first [m].
    y: Vec<f64>,
    /// Velocities [m/s]: exact for mass 0, lagging by the pending half-kick for the others.
    w: Vec<f64>,
    /// Spring tensions padded with zeros: tp[j+1] is spring j's (between masses j and j+1) [N].
    tp: Vec<f64>,
}

/// The scalar part of the state.
#[derive(Debug, Clone, Copy)]
struct Scalars {
    time: f64,
    pressure: f64,
    phase: Phase,
    in_contact: bool,
    /// Length [s] of the half-kick not yet applied to masses 1..N-1.
    pending: f64,
    lambda_min: f64,
    sum_y: f64,
}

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
    bufs: [Buffers; 3],
    /// The buffer set holding the current state.
    cur: usize,
    /// A kept earlier state: its buffer set and scalars.
    kept: Option<(usize, Scalars)>,
    s: Scalars,
    /// sqrt(sum_j w_j^2) of `bottom_reach`, fixed by N.
    reach_weight: f64,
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
        let buf = Buffers {
            y,
            w: vec![velocity; n],
            tp: vec![0.0; n + 1],
        };
        let mut chain = Chain {
            params,
            stepper,
            hot,
            surface,
            m: params.point_mass(),
            delta,
            ks: params.surface_stiffness(),
            bufs: [buf.clone(), buf.clone(), buf],
            cur: 0,
            kept: None,
            s: Scalars {
                time: 0.0,
                pressure: 0.0,
                phase: if touching {
                    Phase::Build
                } else {
                    Phase::Escape
                },
                in_contact: touching,
                pending: 0.0,
                lambda_min: 1.0,
                sum_y: 0.0,
            },
            reach_weight: {
                let nf = n as f64;
                (0..n - 1)
                    .map(|j| ((nf - 1.0 - j as f64) / nf).powi(2))
                    .sum::<f64>()
                    .sqrt()
            },
            last_plate_impulse: 0.0,
            last_events: Vec::new(),
        };
        let b = &mut chain.bufs[0];
        let lambda_min = update_tensions(&b.y, &mut b.tp, params.kappa, 1.0 / delta);
        let mut lanes = [0.0f64; LANES];
        for (k, yk) in b.y[1..].iter().enumerate() {
            lanes[k % LANES] += yk;
        }
        chain.s.sum_y = b.y[0] + (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        chain.s.lambda_min = lambda_min;
        chain.bufs[1] = chain.bufs[0].clone();
        chain.bufs[2] = chain.bufs[0].clone();
        chain.check_folding()?;
        Ok(chain)
    }

    fn buf(&self) -> &Buffers {
        &self.bufs[self.cur]
    }

    /// Heights of the masses, bottom first [m].
    pub fn heights(&self) -> &[f64] {
        &self.buf().y
    }

    /// Velocities of the masses, bottom first [m/s].
    pub fn velocities(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.velocity(i)).collect()
    }

    /// The velocities to change in place [m/s] (the pending half-kick is applied first).
    pub fn velocities_mut(&mut self) -> &mut [f64] {
        self.sync_velocities();
        let cur = self.cur;
        &mut self.bufs[cur].w
    }

    /// Applies the pending half-kick to masses 1..N-1.
    fn sync_velocities(&mut self) {
        let (c, g) = (
            self.s.pending / self.m,
            self.s.pending * self.params.gravity,
        );
        let cur = self.cur;
        let b = &mut self.bufs[cur];
        let n = b.w.len();
        for (w, t) in b.w[1..].iter_mut().zip(b.tp[1..=n].windows(2)) {
            *w += c * (t[1] - t[0]) - g;
        }
        self.s.pending = 0.0;
    }

    /// Velocity of mass `i` [m/s].
    fn velocity(&self, i: usize) -> f64 {
        let b = self.buf();
        if i == 0 {
            return b.w[0];
        }
        let p = self.s.pending;
        b.w[i] + p / self.m * (b.tp[i + 1] - b.tp[i]) - p * self.params.gravity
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
        self.buf().y.len()
    }

    /// Never true: a chain has at least three masses.
    pub fn is_empty(&self) -> bool {
        self.buf().y.is_empty()
    }

    /// Time since the first touch [s].
    pub fn time(&self) -> f64 {
        self.s.time
    }

    /// Vapour overpressure [Pa].
    pub fn pressure(&self) -> f64 {
        self.s.pressure
    }

    /// Stage of the vapour cycle.
    pub fn phase(&self) -> Phase {
        self.s.phase
    }

    /// Whether the penalty acts on the bottom mass.
    pub fn in_contact(&self) -> bool {
        self.s.in_contact
    }

    /// Whether the vapour law is on.
    pub fn is_hot(&self) -> bool {
        self.hot
    }

    /// Smallest spring stretch at the current positions [-].
    pub fn lambda_min(&self) -> f64 {
        self.s.lambda_min
    }

    /// Height of the bottom mass, i.e. the gap when positive [m].
    pub fn gap(&self) -> f64 {
        self.buf().y[0]
    }

    /// Velocity of the bottom mass [m/s].
    pub fn bottom_velocity(&self) -> f64 {
        self.buf().w[0]
    }

    /// Force [N] on the bottom mass from the spring above it, gravity, and the vapour at the
    /// current pressure (not the plate's penalty).
    pub fn bottom_force(&self) -> f64 {
        let pressure = if self.hot {
            self.s.pressure * self.contact_area()
        } else {
            0.0
        };
        self.buf().tp[1] - self.m * self.params.gravity + pressure
    }

    /// Centre-of-mass height [m].
    pub fn centre_height(&self) -> f64 {
        self.s.sum_y / self.len() as f64
    }

    /// Centre-of-mass velocity [m/s].
    pub fn centre_velocity(&self) -> f64 {
        self.velocity_sum() / self.len() as f64
    }

    /// Sum of the velocities [m/s], the pending half-kick included.
    fn velocity_sum(&self) -> f64 {
        let b = self.buf();
        let n = b.w.len();
        let p = self.s.pending;
        // The pending kick adds p/m times the sum of the spring forces on masses 1..N-1,
        // which telescopes to -t_0 = -tp[1], and -p g for each.
        let lagging: f64 = b.w[1..].iter().sum();
        b.w[0] + lagging - p / self.m * b.tp[1] - p * self.params.gravity * (n - 1) as f64
    }

    /// Total momentum [kg m/s].
    pub fn momentum(&self) -> f64 {
        self.m * self.velocities().iter().sum::<f64>()
    }

    /// Area [m^2] over which the vapour pushes, by the parameters' contact-area law at the
    /// centre of mass.
    pub fn contact_area(&self) -> f64 {
        self.params.contact_area_at(self.centre_height())
    }

    /// Stored elastic energy of the springs [J]: W(lambda) = kappa delta (lambda^2/2 + 1/lambda - 3/2).
    pub fn elastic_energy(&self) -> f64 {
        let kd = self.params.kappa * self.delta;
        self.buf()
            .y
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
        let v = self.velocities();
        let vc = v.iter().sum::<f64>() / v.len() as f64;
        let kinetic: f64 = v.iter().map(|v| 0.5 * self.m * (v - vc) * (v - vc)).sum();
        kinetic + self.elastic_energy()
    }

    /// Total mechanical energy [J]: kinetic, gravitational (height above y = 0), elastic and
    /// the penalty spring's.
    pub fn total_energy(&self) -> f64 {
        let g = self.params.gravity;
        let kinetic: f64 = self.velocities().iter().map(|v| 0.5 * self.m * v * v).sum();
        let y = &self.buf().y;
        let potential: f64 = y.iter().map(|y| self.m * g * y).sum();
        let penalty = if self.surface && y[0] < 0.0 {
            0.5 * self.ks * y[0] * y[0]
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
                self.params.explicit_stability_limit(self.s.lambda_min)
            }
            _ => self.params.chain_stability_limit(self.s.lambda_min),
        }
    }

    fn check_folding(&self) -> Result<()> {
        let lambda_min = self.s.lambda_min;
        if !(lambda_min > 0.0 && lambda_min.is_finite() && self.s.sum_y.is_finite()) {
            return Err(Error::Simulation(format!(
                "the chain folded through itself at t = {:.6e} s (smallest stretch {lambda_min:.3e}); \
                 the time step is too large for this impact",
                self.s.time
            )));
        }
        Ok(())
    }

    /// Keeps the current state, to come back to with [`Chain::rollback`].
    pub fn checkpoint(&mut self) {
        self.kept = Some((self.cur, self.s));
    }

    /// Returns to the state kept by [`Chain::checkpoint`] (which stays kept); does nothing
    /// without one.
    pub fn rollback(&mut self) {
        if let Some((cur, s)) = self.kept {
            self.cur = cur;
            self.s = s;
        }
    }

    /// Forgets the kept state.
    pub fn release(&mut self) {
        self.kept = None;
    }

    /// Pressure impulse per area [Pa s] over the next `h` seconds starting from `p0`, and the
    /// pressure at the end, in the current phase.
    fn pressure_integral(&self, p0: f64, h: f64) -> (f64, f64) {
        if !self.hot {
            return (0.0, 0.0);
        }
        match self.s.phase {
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
        if self.surface && self.s.in_contact && self.stepper == Stepper::Explicit && y0 < 0.0 {
            -self.ks * y0 - self.params.beta_s * v0
        } else {
            0.0
        }
    }

    /// Height of the bottom mass after a sub-step of length `h` from the current state, in O(1).
    fn predict_bottom(&self, h: f64, area: f64) -> f64 {
        let (j1, _) = self.pressure_integral(self.s.pressure, 0.5 * h);
        let b = self.buf();
        let (y0, v0) = (b.y[0], b.w[0]);
        let force = b.tp[1] + self.explicit_penalty(y0, v0);
        let v_half = v0 + 0.5 * h * (force / self.m - self.params.gravity) + j1 * area / self.m;
        let v_drift = self.implicit_drift_velocity(h, y0, v_half);
        y0 + h * v_drift
    }

    /// Velocity the bottom mass drifts with over `h`: with the implicit stepper in contact, the
    /// backward-Euler solution of m (v' - v) = h (-k_s (y0 + h v') - beta_s v').
    fn implicit_drift_velocity(&self, h: f64, y0: f64, v_half: f64) -> f64 {
        if self.surface && self.s.in_contact && self.stepper == Stepper::Implicit {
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
        let y0 = self.gap();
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
        if self.s.in_contact {
            consider(Event::Leave, 0.0, true);
        } else {
            consider(Event::Touch, 0.0, false);
        }
        if self.hot && self.s.phase == Phase::Build {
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

    /// A buffer set that holds neither the current nor the kept state.
    fn scratch(&self) -> usize {
        let kept = self.kept.map(|(k, _)| k);
        (0..3)
            .find(|&i| i != self.cur && Some(i) != kept)
            .expect("three buffer sets, at most two in use")
    }

    /// One kick-drift-kick sub-step of length `h` with no switch inside, into a scratch
    /// buffer set that becomes the current one. Returns the impulse on the plate [N s].
    fn substep(&mut self, h: f64) -> Result<f64> {
        let m = self.m;
        let g = self.params.gravity;
        let half = 0.5 * h;
        let area_start = self.contact_area();
        let (j1, p_mid) = self.pressure_integral(self.s.pressure, half);
        let mut plate_impulse = j1 * area_start;

        // The bottom mass: first kick, with the penalty if explicit and the vapour's impulse.
        let (y0, v0, f0) = {
            let b = self.buf();
            (b.y[0], b.w[0], b.tp[1])
        };
        let pen = self.explicit_penalty(y0, v0);
        plate_impulse += pen * half;
        let (kick_per_force, kick_gravity) = (half / m, half * g);
        let mut v = v0 + (kick_per_force * f0 - kick_gravity);
        v += (half * pen + j1 * area_start) / m;
        // Drift; the implicit penalty acts here.
        let v_drift = self.implicit_drift_velocity(h, y0, v);
        plate_impulse += m * (v_drift - v);

        // Masses 1..N-1: the pending half-kick and this step's first one together, and the
        // drift; then every spring's tension at the new positions.
        let lag = self.s.pending + half;
        let dst = self.scratch();
        let [a, b, c] = &mut self.bufs;
        let (src, out) = match (self.cur, dst) {
            (0, 1) => (&*a, b),
            (0, 2) => (&*a, c),
            (1, 0) => (&*b, a),
            (1, 2) => (&*b, c),
            (2, 0) => (&*c, a),
            (2, 1) => (&*c, b),
            _ => unreachable!("distinct buffer sets"),
        };
        let y0_new = y0 + h * v_drift;
        let lanes = kick_and_drift(src, out, lag / m, lag * g, h);
        out.w[0] = v_drift;
        out.y[0] = y0_new;
        let lambda_min = update_tensions(&out.y, &mut out.tp, self.params.kappa, 1.0 / self.delta);
        let sum_y = y0_new + (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        self.cur = dst;
        self.s.time += h;
        self.s.sum_y = sum_y;
        self.s.lambda_min = lambda_min;
        self.s.pending = half;
        self.check_folding()?;

        // Second kick of the bottom mass.
        let area_end = self.contact_area();
        let (j2, p_end) = self.pressure_integral(p_mid, half);
        self.s.pressure = p_end;
        let pen = self.explicit_penalty(y0_new, v_drift);
        plate_impulse += pen * half + j2 * area_end;
        let f0 = self.bufs[dst].tp[1];
        let mut v = v_drift + (kick_per_force * f0 - kick_gravity);
        v += (half * pen + j2 * area_end) / m;
        self.bufs[dst].w[0] = v;
        Ok(plate_impulse)
    }

    fn apply(&mut self, event: Event) {
        match event {
            Event::Touch => {
                self.s.in_contact = true;
                self.s.phase = Phase::Build;
            }
            Event::Leave => self.s.in_contact = false,
            Event::TrapOpen => self.s.phase = Phase::Escape,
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
                    self.s.time, self.s.lambda_min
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
                    self.last_events.push((event, self.s.time));
                    remaining -= at;
                }
                Some((event, _)) => {
                    self.last_plate_impulse += self.substep(remaining)?;
                    self.apply(event);
                    self.last_events.push((event, self.s.time));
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

/// Kick and drift of masses 1..N-1 from `src` into `out`: w += c (tp[i+1] - tp[i]) - g_kick,
/// y += h w. Returns the sums of their new heights in `LANES` fixed lanes (mass 1 + k in lane
/// k mod `LANES`).
fn kick_and_drift(src: &Buffers, out: &mut Buffers, c: f64, g_kick: f64, h: f64) -> [f64; LANES] {
    let n = src.y.len();
    kick_and_drift_slices(
        &src.w[1..n],
        &src.y[1..n],
        &src.tp[1..=n],
        &mut out.w[1..n],
        &mut out.y[1..n],
        [c, g_kick, h],
    )
}

/// [`kick_and_drift`] on slices (as arguments, so the compiler knows they do not overlap):
/// `tp` is one longer than the others.
#[inline(never)]
fn kick_and_drift_slices(
    w: &[f64],
    y: &[f64],
    tp: &[f64],
    wo: &mut [f64],
    yo: &mut [f64],
    [c, g_kick, h]: [f64; 3],
) -> [f64; LANES] {
    let n = w.len();
    let (y, wo, yo) = (&y[..n], &mut wo[..n], &mut yo[..n]);
    let mut sum = [0.0f64; LANES];
    let one = |w: f64, y: f64, tl: f64, tr: f64| {
        let wn = w + (c * (tr - tl) - g_kick);
        (wn, y + h * wn)
    };
    let (tl, tr) = (&tp[..n], &tp[1..=n]);
    let mut w_it = w.chunks_exact(LANES);
    let mut y_it = y.chunks_exact(LANES);
    let mut tl_it = tl.chunks_exact(LANES);
    let mut tr_it = tr.chunks_exact(LANES);
    let mut wo_it = wo.chunks_exact_mut(LANES);
    let mut yo_it = yo.chunks_exact_mut(LANES);
    for (((((w, y), tl), tr), wo), yo) in (&mut w_it)
        .zip(&mut y_it)
        .zip(&mut tl_it)
        .zip(&mut tr_it)
        .zip(&mut wo_it)
        .zip(&mut yo_it)
    {
        for l in 0..LANES {
            let (wn, yn) = one(w[l], y[l], tl[l], tr[l]);
            wo[l] = wn;
            yo[l] = yn;
            sum[l] += yn;
        }
    }
    let rest = w_it
        .remainder()
        .iter()
        .zip(y_it.remainder())
        .zip(tl_it.remainder())
        .zip(tr_it.remainder())
        .zip(wo_it.into_remainder())
        .zip(yo_it.into_remainder());
    for (l, (((((w, y), tl), tr), wo), yo)) in rest.enumerate() {
        let (wn, yn) = one(*w, *y, *tl, *tr);
        *wo = wn;
        *yo = yn;
        sum[l] += yn;
    }
    sum
}

/// Tensions of every spring at heights `y` into `tp` (padded: tp[0] = tp[N] = 0); returns
/// the smallest stretch.
#[inline(never)]
fn update_tensions(y: &[f64], tp: &mut [f64], kappa: f64, inv_delta: f64) -> f64 {
    let n = y.len();
    let mut lmin = [f64::INFINITY; LANES];
    let tension = |lo: f64, hi: f64| {
        let lambda = (hi - lo) * inv_delta;
        let inv = 1.0 / lambda;
        (lambda, kappa * (lambda - inv * inv))
    };
    let (lo, hi) = (&y[..n - 1], &y[1..n]);
    let t = &mut tp[1..n];
    let mut lo_it = lo.chunks_exact(LANES);
    let mut hi_it = hi.chunks_exact(LANES);
    let mut t_it = t.chunks_exact_mut(LANES);
    for ((lo, hi), t) in (&mut lo_it).zip(&mut hi_it).zip(&mut t_it) {
        for l in 0..LANES {
            let (lambda, tension) = tension(lo[l], hi[l]);
            t[l] = tension;
            lmin[l] = if lambda < lmin[l] { lambda } else { lmin[l] };
        }
    }
    let rest = lo_it
        .remainder()
        .iter()
        .zip(hi_it.remainder())
        .zip(t_it.into_remainder());
    for (l, ((lo, hi), t)) in rest.enumerate() {
        let (lambda, tension) = tension(*lo, *hi);
        *t = tension;
        lmin[l] = if lambda < lmin[l] { lambda } else { lmin[l] };
    }
    tp[0] = 0.0;
    tp[n] = 0.0;
    lmin[0].min(lmin[1]).min(lmin[2].min(lmin[3]))
}
