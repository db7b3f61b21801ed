//! State and time stepping of the chain.
//!
//! Both steppers are kick-drift-kick (velocity Verlet): symplectic, second order, and exact for
//! free flight under gravity. They differ only in the surface penalty on the bottom mass:
//! `Explicit` applies it in the kicks as written (its step is bounded by k_s and beta_s);
//! `Implicit` folds it into the drift as a backward-Euler solve (its step is bounded by the
//! chain's springs only), and its kicks use the springs' tensions corrected by Takahashi and
//! Imada's modified potential (see `modify_tensions`), which makes the phase of the chain's
//! vibrations fourth order in the step at the cost of one more pass: the errors that decide an
//! impact are those phases (the bottom's late near-misses of the plate). `Explicit` stays the
//! paper's scheme as written. The vapour pressure is integrated exactly over every sub-step, and the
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

mod kernels;

use super::{ChainParams, Stepper};
use crate::error::{Error, Result};
use kernels::{kick_and_drift, modify_tensions, update_tensions};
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
    /// Contact area at the current centre of mass [m^2].
    area: f64,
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
    /// The last half-step h [s] of the vapour's escape and its 1 - e^{-h/tau}.
    decay_memo: std::cell::Cell<(f64, f64)>,
    /// The last smallest stretch asked about and its stability limit [s].
    limit_memo: std::cell::Cell<(f64, f64)>,
    /// Scratch of the implicit stepper's modified forces: the springs' tensions at the new
    /// heights before the correction, padded like `tp` [N], and their tangent stiffnesses [N/m].
    raw: Vec<f64>,
    stiffness: Vec<f64>,
    /// Impulse the chain delivered to the plate in the last call to `step` [N s].
    pub last_plate_impulse: f64,
    /// Events located in the last call to `step`, with their times [s].
    pub last_events: Vec<(Event, f64)>,
    /// Estimate of the local error of the heights in the last call to `step` [m] (see
    /// [`Chain::step`]).
    pub last_error: f64,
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
                area: 0.0,
            },
            decay_memo: std::cell::Cell::new((f64::NAN, 0.0)),
            limit_memo: std::cell::Cell::new((f64::NAN, 0.0)),
            raw: vec![0.0; n + 1],
            stiffness: vec![0.0; n + 1],
            last_plate_impulse: 0.0,
            last_events: Vec::new(),
            last_error: 0.0,
        };
        let b = &mut chain.bufs[0];
        let zeros = vec![0.0; n + 1];
        let pass = update_tensions::<false>(
            &b.y,
            &zeros,
            &mut b.tp,
            &mut chain.stiffness,
            params.kappa,
            1.0 / delta,
        );
        chain.s.sum_y = pass.sum_y(b.y[0]);
        chain.s.area = params.contact_area_at(chain.s.sum_y / n as f64);
        chain.s.lambda_min = pass.lambda_min;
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
    pub(crate) fn in_contact(&self) -> bool {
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

    /// Whether the chain flies free: off the plate, above it, and its centre above d/2, where
    /// no vapour pushes (the contact area of either law is zero there).
    pub(crate) fn in_free_flight(&self) -> bool {
        !self.s.in_contact && self.gap() > 0.0 && self.centre_height() > self.params.sphere.radius()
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
        self.s.area
    }

    /// Stored elastic energy of the springs [J]: W(lambda) = kappa delta (lambda^2/2 + 1/lambda - 3/2).
    pub(crate) fn elastic_energy(&self) -> f64 {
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
    pub(crate) fn internal_energy(&self) -> f64 {
        // sum m (v - vc)^2 / 2 = (sum m v^2 - M vc^2) / 2, in one pass without a copy.
        let b = self.buf();
        let n = b.w.len();
        let (c, g) = (
            self.s.pending / self.m,
            self.s.pending * self.params.gravity,
        );
        let (mut sum, mut sum_sq) = (b.w[0], b.w[0] * b.w[0]);
        for (w, t) in b.w[1..].iter().zip(b.tp[1..=n].windows(2)) {
            let v = w + c * (t[1] - t[0]) - g;
            sum += v;
            sum_sq += v * v;
        }
        let kinetic = 0.5 * self.m * (sum_sq - sum * sum / n as f64);
        kinetic.max(0.0) + self.elastic_energy()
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
    /// the centre of mass, with internal energy `e_int` [m]: [`max_bottom_offset`] for this
    /// chain.
    pub(crate) fn bottom_reach(&self, e_int: f64) -> f64 {
        self.delta * max_bottom_offset(self.len(), e_int / (self.params.kappa * self.delta))
    }

    /// Stability limit [s] for the current compression.
    pub fn stability_limit(&self) -> f64 {
        let lambda = self.s.lambda_min;
        let (memo_lambda, memo_limit) = self.limit_memo.get();
        if lambda == memo_lambda {
            return memo_limit;
        }
        let limit = match self.stepper {
            Stepper::Explicit if self.surface => self.params.explicit_stability_limit(lambda),
            _ => self.params.chain_stability_limit(lambda),
        };
        self.limit_memo.set((lambda, limit));
        limit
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
                // 1 - e^{-h/tau}, accurate for small h/tau; the last one is kept, since a
                // step asks for the same half-step several times.
                let (h_memo, d_memo) = self.decay_memo.get();
                let decay = if h == h_memo {
                    d_memo
                } else {
                    let d = -(-h / tau).exp_m1();
                    self.decay_memo.set((h, d));
                    d
                };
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
        self.drift_bottom(h, y0, v_half).0
    }

    /// Height and velocity of the bottom mass after drifting `h` from `y0` at `v` with the
    /// implicit stepper's penalty (if it applies).
    fn drift_bottom(&self, h: f64, y0: f64, v: f64) -> (f64, f64) {
        let vd = self.implicit_drift_velocity(h, y0, v);
        (y0 + h * vd, vd)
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

    /// Sub-step length in (0, h] after which the bottom mass sits exactly on `level` (to
    /// 1e-15 h, at or just past it). The bracket [0, h] is narrowed by false position with the
    /// Illinois correction (a few evaluations for the smooth predicted path), falling back to
    /// halving when a secant point lands outside it.
    fn solve_crossing(&self, h: f64, area: f64, level: f64) -> f64 {
        let f = |s: f64| self.predict_bottom(s, area) - level;
        let (mut lo, mut hi) = (0.0, h);
        let (mut f_lo, mut f_hi) = (f(lo), f(hi));
        let lo_positive = f_lo > 0.0;
        let mut last_side = 0i8;
        for _ in 0..200 {
            if hi - lo <= 1e-15 * h {
                break;
            }
            let secant = hi - f_hi * (hi - lo) / (f_hi - f_lo);
            let mid = if secant > lo && secant < hi {
                secant
            } else {
                0.5 * (lo + hi)
            };
            let f_mid = f(mid);
            if f_mid != 0.0 && (f_mid > 0.0) == lo_positive {
                (lo, f_lo) = (mid, f_mid);
                if last_side == -1 {
                    f_hi *= 0.5;
                }
                last_side = -1;
            } else {
                (hi, f_hi) = (mid, f_mid);
                if f_mid == 0.0 {
                    break;
                }
                if last_side == 1 {
                    f_lo *= 0.5;
                }
                last_side = 1;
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
    /// (One function of ~110 lines on purpose: its stages, bottom kick, passes over the chain,
    /// second kick and error estimate, share the impulse sums, the pressure integrals and the
    /// split borrow of the buffer sets; it is the step's hot path, read top to bottom.)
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
        let vapour_start = if self.hot {
            self.s.pressure * area_start
        } else {
            0.0
        };
        let a_start = (f0 + vapour_start) / m;
        let (kick_per_force, kick_gravity) = (half / m, half * g);
        let mut v = v0 + (kick_per_force * f0 - kick_gravity);
        v += (half * pen + j1 * area_start) / m;
        // Drift; the implicit penalty acts here.
        let (y0_new, v_drift) = self.drift_bottom(h, y0, v);
        plate_impulse += m * (v_drift - v);

        // Masses 1..N-1: the pending half-kick and this step's first one together, and the
        // drift; then every spring's tension at the new positions.
        let lag = self.s.pending + half;
        let n_masses = self.len() as f64;
        let (j2, p_end) = self.pressure_integral(p_mid, half);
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
        kick_and_drift(src, out, lag / m, lag * g, h);
        out.w[0] = v_drift;
        out.y[0] = y0_new;
        let modified = self.stepper == Stepper::Implicit;
        let pass = if modified {
            update_tensions::<true>(
                &out.y,
                &src.tp,
                &mut self.raw,
                &mut self.stiffness,
                self.params.kappa,
                1.0 / self.delta,
            )
        } else {
            update_tensions::<false>(
                &out.y,
                &src.tp,
                &mut out.tp,
                &mut self.stiffness,
                self.params.kappa,
                1.0 / self.delta,
            )
        };
        let (sum_y, lambda_min) = (pass.sum_y(y0_new), pass.lambda_min);
        let area_end = self.params.contact_area_at(sum_y / n_masses);
        let max_change = pass.max_change;
        if modified {
            // The force below the bottom mass, as a tension: in contact the plate holds it
            // (no acceleration), off the plate the vapour pushes it.
            self.raw[0] = if self.surface && self.s.in_contact {
                self.raw[1] - m * g
            } else if self.hot {
                -p_end * area_end
            } else {
                0.0
            };
            modify_tensions(&self.raw, &self.stiffness, &mut out.tp, h * h / (12.0 * m));
        }
        self.cur = dst;
        self.s.time += h;
        self.s.sum_y = sum_y;
        self.s.area = area_end;
        self.s.lambda_min = lambda_min;
        self.s.pending = half;
        self.check_folding()?;

        // Second kick of the bottom mass.
        self.s.pressure = p_end;
        let pen = self.explicit_penalty(y0_new, v_drift);
        plate_impulse += pen * half + j2 * area_end;
        let f0 = self.bufs[dst].tp[1];
        let mut v = v_drift + (kick_per_force * f0 - kick_gravity);
        v += (half * pen + j2 * area_end) / m;
        self.bufs[dst].w[0] = v;
        // Local error of the heights: kick-drift-kick errs by h^3 |da/dt| / 6 in position,
        // estimated from the change of the accelerations over the step (a spring's tension
        // change moves both its masses' accelerations by at most that over m; the bottom
        // mass also feels the vapour).
        let vapour_end = if self.hot { p_end * area_end } else { 0.0 };
        let a_end = (f0 + vapour_end) / m;
        let jerk_h = (2.0 * max_change / m).max((a_end - a_start).abs());
        self.last_error += h * h * jerk_h / 6.0;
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
        self.last_error = 0.0;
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

/// Largest offset, in rest lengths, of the bottom mass of an `n`-mass chain below its place in
/// the unstrained chain relative to the centre of mass, over every shape whose elastic energy is
/// at most `e` (in units of kappa delta) [-].
///
/// With stretches lambda_j = 1 + s_j of the springs j = 0..n-2, the bottom sits
/// sum_j w_j (1 + s_j) rest lengths below the centre, w_j = (n-1-j)/n, so the offset is
/// u = sum_j w_j s_j, and the energy is sum_j phi(s_j) with
/// phi(s) = W(1+s)/(kappa delta) = (1+s)^2/2 + 1/(1+s) - 3/2, convex. The largest u under
/// sum phi <= e has every s_j >= 0 (a compression only lowers u) and, by the Lagrange
/// condition, phi'(s_j) = lambda_j - lambda_j^-2 = w_j / mu with one mu > 0 for which the
/// energy is exactly e. The energy is decreasing in mu, so mu is found by a safeguarded Newton
/// iteration in log mu and taken on the side of at least e (a larger offset): the answer is an
/// upper bound. It is below the Cauchy-Schwarz bound from phi(s) >= s^2 / 2,
/// sqrt(2 e sum w_j^2), by a factor up to sqrt(3) (phi ~ 3 s^2 / 2 for small strains).
pub(crate) fn max_bottom_offset(n: usize, e: f64) -> f64 {
    if e.is_nan() || e <= 0.0 || n < 2 {
        return 0.0;
    }
    let nf = n as f64;
    let weights = (0..n - 1).map(|j| (nf - 1.0 - j as f64) / nf);
    // Stretch with lambda - lambda^-2 = c (c > 0), by Newton from 1 + c/3, below the root
    // (the slope 1 + 2 lambda^-3 is at most 3): the function is concave and increasing, so
    // Newton from below climbs to the root without overshooting it.
    let stretch = |c: f64| {
        let mut l = 1.0 + c / 3.0;
        for _ in 0..60 {
            let f = l - 1.0 / (l * l) - c;
            let step = f / (1.0 + 2.0 / (l * l * l));
            l -= step;
            if step.abs() <= 1e-15 * l {
                break;
            }
        }
        l
    };
    // Energy, offset and d(energy)/d(ln mu) at mu.
    let eval = |mu: f64| {
        let (mut energy, mut offset, mut slope) = (0.0, 0.0, 0.0);
        for w in weights.clone() {
            let c = w / mu;
            let l = stretch(c);
            energy += 0.5 * l * l + 1.0 / l - 1.5;
            offset += w * (l - 1.0);
            // d phi / d ln mu = phi'(l) dl/dc dc/d ln mu = c * (-c) / (1 + 2 l^-3).
            slope -= c * c / (1.0 + 2.0 / (l * l * l));
        }
        (energy, offset, slope)
    };
    // Small-strain guess: phi ~ 3 s^2 / 2, s_j = w_j / (3 mu).
    let sum_w2: f64 = weights.clone().map(|w| w * w).sum();
    let mut ln_mu = (sum_w2 / (6.0 * e)).sqrt().ln();
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY); // energy >= e at lo, < e at hi
    let mut best: Option<f64> = None;
    for _ in 0..200 {
        let (energy, offset, slope) = eval(ln_mu.exp());
        if energy >= e {
            lo = ln_mu;
            best = Some(offset);
            if energy <= e * (1.0 + 1e-9) {
                break;
            }
        } else {
            hi = ln_mu;
        }
        let newton = ln_mu - (energy - e) / slope;
        ln_mu = if newton > lo && newton < hi && newton.is_finite() {
            newton
        } else if lo.is_finite() && hi.is_finite() {
            0.5 * (lo + hi)
        } else if lo.is_finite() {
            lo + 1.0
        } else {
            hi - 1.0
        };
    }
    // The Cauchy-Schwarz bound, should the iteration not have bracketed the root.
    best.unwrap_or_else(|| (2.0 * e * sum_w2).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn phi(s: f64) -> f64 {
        let l = 1.0 + s;
        0.5 * l * l + 1.0 / l - 1.5
    }

    #[test]
    fn bottom_offset_bound_is_sharp_for_small_strains_and_below_cauchy_schwarz() {
        let n = 201usize;
        let nf = n as f64;
        let sum_w2: f64 = (0..n - 1)
            .map(|j| ((nf - 1.0 - j as f64) / nf).powi(2))
            .sum();
        for e in [1e-12, 1e-6, 1e-3, 1.0, 1e2, 1e4] {
            let u = max_bottom_offset(n, e);
            let cs = (2.0 * e * sum_w2).sqrt();
            assert!(u > 0.0 && u < cs, "e = {e}: {u} vs Cauchy-Schwarz {cs}");
            if e <= 1e-6 {
                // phi ~ 3 s^2 / 2: the bound is Cauchy-Schwarz's over sqrt(3).
                let small = (2.0 * e * sum_w2 / 3.0).sqrt();
                assert!((u / small - 1.0).abs() < 1e-3, "e = {e}: {u} vs {small}");
            }
        }
    }

    #[test]
    fn no_shape_within_the_energy_reaches_beyond_the_bound() {
        // Random stretch patterns scaled to the energy budget, and the optimiser's own shape
        // perturbed: none puts the bottom farther down than the bound.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for &n in &[3usize, 11, 201] {
            let nf = n as f64;
            let w: Vec<f64> = (0..n - 1).map(|j| (nf - 1.0 - j as f64) / nf).collect();
            for e in [1e-4, 0.1, 10.0] {
                let bound = max_bottom_offset(n, e);
                let mut best: f64 = 0.0;
                for _ in 0..2000 {
                    let dir: Vec<f64> = w
                        .iter()
                        .map(|wj| wj.powf(rng.random_range(0.5..2.0)) * rng.random_range(-0.2..1.0))
                        .collect();
                    // Scale the pattern until its energy is e (bisection on the scale).
                    let energy = |k: f64| dir.iter().map(|d| phi((k * d).max(-0.99))).sum::<f64>();
                    let (mut lo, mut hi) = (0.0, 1.0);
                    while energy(hi) < e {
                        hi *= 2.0;
                    }
                    for _ in 0..80 {
                        let mid = 0.5 * (lo + hi);
                        if energy(mid) < e {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    let u: f64 = dir
                        .iter()
                        .zip(&w)
                        .map(|(d, wj)| wj * (lo * d).max(-0.99))
                        .sum();
                    best = best.max(u);
                }
                assert!(
                    best <= bound,
                    "N = {n}, e = {e}: shape reaches {best} > {bound}"
                );
                assert!(best > 0.5 * bound, "N = {n}, e = {e}: {best} vs {bound}");
            }
        }
    }
}
