//! The plain reference: the paper's explicit scheme (Supplementary eqs. 6-7, the penalty
//! applied as written) at one fixed step, as a straight loop over flat arrays.
//!
//! It is the yardstick of the speed-accuracy figures: the same discrete scheme as
//! [`Stepper::Explicit`](super::Stepper::Explicit) at a fixed step (kick-drift-kick with the
//! two half-kicks of consecutive steps applied together, the switches located inside the step,
//! the vapour pressure integrated exactly), without what the general stepper carries for the
//! other policies: no per-step stability bisection (the step is checked against the stability
//! limit of the unstrained chain before the run and against that of the most compressed spring
//! reached after it), no buffer sets to take steps back, no error estimate, no corrected
//! forces, no traces or spectra. Only the one division per spring and the O(1) work on the
//! bottom mass are left. Its trajectory is the explicit stepper's to rounding (the sums run in
//! another order); a test checks the two agree.

use super::{ChainParams, ImpactConfig, MAX_IMPACT_SPEED, model::max_bottom_offset};
use crate::error::{Error, Result, check_range};
use serde::Serialize;

/// What the plain reference measures of one impact (SI units; the same definitions as
/// [`ImpactResult`](super::ImpactResult)'s fields of the same names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReferenceImpact {
    /// Rebound height [m]: centre-of-mass rise above its height at touch, plus V^2/2g at the end.
    pub rebound_height: f64,
    /// From first touch to the end of the step in which the bottom mass last left the plate [s].
    pub contact_time: f64,
    /// Impulse delivered to the plate (penalty and vapour) [N s].
    pub impulse: f64,
    /// Highest gap between first touch and the last touch [m].
    pub max_gap: f64,
    /// Gap cycles within contact: the gap opened past l* and closed again [-].
    pub gap_cycles: usize,
    /// Internal vibration energy at the end [J].
    pub internal_energy: f64,
    /// Whether the chain was still on the plate after `max_duration` (rebound height 0).
    pub rested: bool,
    /// Steps taken [-].
    pub steps: u64,
    /// Simulated time [s].
    pub duration: f64,
    /// Smallest spring stretch reached [-].
    pub lambda_min: f64,
}

/// Steps between checks of the end, as [`ImpactRun`](super::ImpactRun)'s.
const END_CHECK_EVERY: u64 = 8;
/// Factor on the internal energy for the bottom's reach, as [`ImpactRun`](super::ImpactRun)'s.
const ENERGY_MARGIN: f64 = 1.1;
/// Most switches handled inside one step, as the stepper's.
const MAX_EVENTS_PER_STEP: usize = 8;
/// Lanes of the sum of the heights (so that the loop vectorises).
const LANES: usize = 4;

/// Runs one impact of `cfg` (its parameters, speed, plate and longest duration; its numerics
/// are not used) with the paper's explicit scheme at the fixed step `dt` [s].
pub fn plain_reference(cfg: &ImpactConfig, dt: f64) -> Result<ReferenceImpact> {
    let p = cfg.params;
    p.validate_for_impact()?;
    check_range("dt", dt, super::DT_RANGE[0], super::DT_RANGE[1])?;
    check_range("impact_speed", cfg.impact_speed, 0.0, MAX_IMPACT_SPEED)?;
    check_range("max_duration", cfg.max_duration, 1e-6, 1e3)?;
    let unstable = |lambda: f64, context: String| {
        let limit = p.explicit_stability_limit(lambda);
        (dt > limit).then(|| Error::UnstableStep {
            field: crate::error::STEP_KEY.into(),
            dt,
            limit,
            stepper: "explicit".into(),
            context,
        })
    };
    if let Some(e) = unstable(1.0, " of the unstrained chain".into()) {
        return Err(e);
    }
    let mut sim = Plain::new(&p, cfg.hot, cfg.impact_speed);
    let result = sim.run(cfg, dt)?;
    match unstable(
        result.lambda_min,
        format!(
            " at the most compressed spring reached (stretch {:.3})",
            result.lambda_min
        ),
    ) {
        Some(e) => Err(e),
        None => Ok(result),
    }
}

/// Stage of the vapour cycle.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    Escape,
    Build,
}

/// A switch inside a step.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Switch {
    Touch,
    Leave,
    TrapOpen,
}

/// The state: heights `y`, velocities `w` (mass 0 exact, the others lagging by the pending
/// half-kick `pending`), tensions `t` padded with zeros (force on mass i: t[i+1] - t[i]).
struct Plain {
    p: ChainParams,
    hot: bool,
    m: f64,
    ks: f64,
    inv_delta: f64,
    y: Vec<f64>,
    w: Vec<f64>,
    t: Vec<f64>,
    time: f64,
    pressure: f64,
    stage: Stage,
    in_contact: bool,
    pending: f64,
    sum_y: f64,
    area: f64,
    lambda_min: f64,
}

/// The tension pass over heights `y` into the padded tensions `t`: the sum of the heights and
/// the smallest stretch. Compiled for AVX2 too and picked at run time, as the stepper's passes
/// are (the same operations in the same order: the same numbers), so that the yardstick uses
/// the machine as the default does.
fn spring_pass(y: &[f64], t: &mut [f64], kappa: f64, inv_delta: f64) -> (f64, f64) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { spring_pass_avx2(y, t, kappa, inv_delta) };
    }
    spring_pass_body(y, t, kappa, inv_delta)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn spring_pass_avx2(y: &[f64], t: &mut [f64], kappa: f64, inv_delta: f64) -> (f64, f64) {
    spring_pass_body(y, t, kappa, inv_delta)
}

#[inline(always)]
fn spring_pass_body(y: &[f64], t: &mut [f64], kappa: f64, inv_delta: f64) -> (f64, f64) {
    let n = y.len();
    let mut sums = [0.0f64; LANES];
    let mut lmin = [f64::INFINITY; LANES];
    let mut spring = |l: usize, lo: f64, hi: f64, t: &mut f64| {
        let lambda = (hi - lo) * inv_delta;
        let inv = 1.0 / lambda;
        *t = kappa * (lambda - inv * inv);
        sums[l] += hi;
        lmin[l] = if lambda < lmin[l] { lambda } else { lmin[l] };
    };
    let (lo, hi) = (&y[..n - 1], &y[1..]);
    let mut lo_c = lo.chunks_exact(LANES);
    let mut hi_c = hi.chunks_exact(LANES);
    let mut t_c = t[1..n].chunks_exact_mut(LANES);
    for ((lo, hi), t) in (&mut lo_c).zip(&mut hi_c).zip(&mut t_c) {
        for l in 0..LANES {
            spring(l, lo[l], hi[l], &mut t[l]);
        }
    }
    let rest = lo_c.remainder().iter().zip(hi_c.remainder());
    for (l, ((lo, hi), t)) in rest.zip(t_c.into_remainder()).enumerate() {
        spring(l, *lo, *hi, t);
    }
    let lambda = lmin[0].min(lmin[1]).min(lmin[2].min(lmin[3]));
    (y[0] + (sums[0] + sums[1]) + (sums[2] + sums[3]), lambda)
}

/// Kick and drift of masses 1..N-1 (`w`, `y` from mass 1, `t` the padded tensions from
/// spring 0): w += c (t[i+1] - t[i]) - g_kick, y += h w. AVX2 as [`spring_pass`].
fn kick_drift_pass(w: &mut [f64], y: &mut [f64], t: &[f64], k: [f64; 3]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { kick_drift_pass_avx2(w, y, t, k) };
    }
    kick_drift_pass_body(w, y, t, k)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn kick_drift_pass_avx2(w: &mut [f64], y: &mut [f64], t: &[f64], k: [f64; 3]) {
    kick_drift_pass_body(w, y, t, k)
}

#[inline(always)]
fn kick_drift_pass_body(w: &mut [f64], y: &mut [f64], t: &[f64], [c, g_kick, h]: [f64; 3]) {
    let n = w.len();
    let (y, tl, tr) = (&mut y[..n], &t[..n], &t[1..=n]);
    for (((w, y), tl), tr) in w.iter_mut().zip(y.iter_mut()).zip(tl).zip(tr) {
        *w += c * (tr - tl) - g_kick;
        *y += h * *w;
    }
}

impl Plain {
    fn new(p: &ChainParams, hot: bool, speed: f64) -> Plain {
        let n = p.n;
        let delta = p.rest_length();
        let mut s = Plain {
            p: *p,
            hot,
            m: p.point_mass(),
            ks: p.surface_stiffness(),
            inv_delta: 1.0 / delta,
            y: (0..n).map(|i| i as f64 * delta).collect(),
            w: vec![-speed; n],
            t: vec![0.0; n + 1],
            time: 0.0,
            pressure: 0.0,
            stage: Stage::Build,
            in_contact: true,
            pending: 0.0,
            sum_y: 0.0,
            area: 0.0,
            lambda_min: f64::INFINITY,
        };
        s.sum_y = s.tensions();
        s.area = p.contact_area_at(s.sum_y / n as f64);
        s
    }

    /// Every spring's tension at the current heights; returns the sum of the heights and
    /// keeps the smallest stretch reached.
    fn tensions(&mut self) -> f64 {
        let (sum_y, lambda) = spring_pass(&self.y, &mut self.t, self.p.kappa, self.inv_delta);
        self.lambda_min = self.lambda_min.min(lambda);
        sum_y
    }

    /// Pressure impulse per area [Pa s] over `h` from `p0` and the pressure at its end.
    fn pressure_integral(&self, p0: f64, h: f64) -> (f64, f64) {
        if !self.hot {
            return (0.0, 0.0);
        }
        match self.stage {
            Stage::Build => (p0 * h + 0.5 * self.p.alpha * h * h, p0 + self.p.alpha * h),
            Stage::Escape => {
                let tau = self.p.tau;
                let decay = -(-h / tau).exp_m1();
                (p0 * tau * decay, p0 * (1.0 - decay))
            }
        }
    }

    /// The plate's penalty on the bottom mass at `y0` moving at `v0` [N] (eq. 6's f_s).
    fn penalty(&self, y0: f64, v0: f64) -> f64 {
        if self.in_contact && y0 < 0.0 {
            -self.ks * y0 - self.p.beta_s * v0
        } else {
            0.0
        }
    }

    /// Height of the bottom mass after a sub-step `h` [m].
    fn predict_bottom(&self, h: f64) -> f64 {
        let (j1, _) = self.pressure_integral(self.pressure, 0.5 * h);
        let (y0, v0) = (self.y[0], self.w[0]);
        let force = self.t[1] + self.penalty(y0, v0);
        let v_half = v0 + 0.5 * h * (force / self.m - self.p.gravity) + j1 * self.area / self.m;
        y0 + h * v_half
    }

    /// Sub-step in (0, h] that ends on `level`, by false position with the Illinois correction.
    fn crossing(&self, h: f64, level: f64) -> f64 {
        let f = |s: f64| self.predict_bottom(s) - level;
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

    /// The earliest switch within a sub-step `h`, with the sub-step to it.
    fn next_switch(&self, h: f64) -> Option<(Switch, f64)> {
        let y0 = self.y[0];
        let y_end = self.predict_bottom(h);
        let mut best: Option<(Switch, f64)> = None;
        let mut consider = |sw: Switch, level: f64, rising: bool| {
            let (crossed, already) = if rising {
                (y_end >= level, y0 >= level)
            } else {
                (y_end <= level, y0 <= level)
            };
            if crossed {
                let at = if already {
                    0.0
                } else {
                    self.crossing(h, level)
                };
                if best.is_none_or(|(_, t)| at < t) {
                    best = Some((sw, at));
                }
            }
        };
        if self.in_contact {
            consider(Switch::Leave, 0.0, true);
        } else {
            consider(Switch::Touch, 0.0, false);
        }
        if self.hot && self.stage == Stage::Build {
            consider(Switch::TrapOpen, self.p.trap_height, true);
        }
        best
    }

    /// One kick-drift-kick sub-step `h` with no switch inside; returns the plate's impulse.
    fn substep(&mut self, h: f64) -> Result<f64> {
        let (m, g) = (self.m, self.p.gravity);
        let half = 0.5 * h;
        let area_start = self.area;
        let (j1, p_mid) = self.pressure_integral(self.pressure, half);
        let (y0, v0, f0) = (self.y[0], self.w[0], self.t[1]);
        let pen = self.penalty(y0, v0);
        let mut impulse = j1 * area_start + pen * half;
        let mut v = v0 + (half / m * f0 - half * g);
        v += (half * pen + j1 * area_start) / m;
        let y0_new = y0 + h * v;
        // Masses 1..N-1: the pending half-kick and this step's first together, then the drift.
        let lag = self.pending + half;
        let (c, g_kick) = (lag / m, lag * g);
        let n = self.y.len();
        kick_drift_pass(
            &mut self.w[1..],
            &mut self.y[1..],
            &self.t[1..=n],
            [c, g_kick, h],
        );
        self.y[0] = y0_new;
        self.w[0] = v;
        let sum_y = self.tensions();
        if !(self.lambda_min > 0.0 && sum_y.is_finite()) {
            return Err(Error::Simulation(format!(
                "the chain folded through itself at t = {:.6e} s; the time step is too large \
                 for this impact",
                self.time
            )));
        }
        let (j2, p_end) = self.pressure_integral(p_mid, half);
        let area_end = self.p.contact_area_at(sum_y / n as f64);
        self.time += h;
        self.sum_y = sum_y;
        self.area = area_end;
        self.pending = half;
        self.pressure = p_end;
        // Second kick of the bottom mass.
        let pen = self.penalty(y0_new, v);
        impulse += pen * half + j2 * area_end;
        let mut v2 = v + (half / m * self.t[1] - half * g);
        v2 += (half * pen + j2 * area_end) / m;
        self.w[0] = v2;
        Ok(impulse)
    }

    fn apply(&mut self, sw: Switch) {
        match sw {
            Switch::Touch => {
                self.in_contact = true;
                self.stage = Stage::Build;
            }
            Switch::Leave => self.in_contact = false,
            Switch::TrapOpen => self.stage = Stage::Escape,
        }
    }

    /// One step `dt`, split at every switch inside it; the switches go to `switches`.
    fn step(&mut self, dt: f64, switches: &mut Vec<Switch>) -> Result<f64> {
        switches.clear();
        let mut impulse = 0.0;
        let mut remaining = dt;
        for _ in 0..MAX_EVENTS_PER_STEP {
            match self.next_switch(remaining) {
                Some((sw, at)) if at < remaining => {
                    if at > 0.0 {
                        impulse += self.substep(at)?;
                    }
                    self.apply(sw);
                    switches.push(sw);
                    remaining -= at;
                }
                Some((sw, _)) => {
                    impulse += self.substep(remaining)?;
                    self.apply(sw);
                    switches.push(sw);
                    return Ok(impulse);
                }
                None => return Ok(impulse + self.substep(remaining)?),
            }
        }
        Ok(impulse + self.substep(remaining)?)
    }

    /// Sum of the velocities and of their squares [m/s, m^2/s^2], the pending half-kick applied.
    fn velocity_sums(&self) -> (f64, f64) {
        let (c, g) = (self.pending / self.m, self.pending * self.p.gravity);
        let (mut sum, mut sum_sq) = (self.w[0], self.w[0] * self.w[0]);
        let n = self.w.len();
        for (w, t) in self.w[1..].iter().zip(self.t[1..=n].windows(2)) {
            let v = w + c * (t[1] - t[0]) - g;
            sum += v;
            sum_sq += v * v;
        }
        (sum, sum_sq)
    }

    /// Internal energy (motion relative to the centre plus the springs') [J].
    fn internal_energy(&self) -> f64 {
        let n = self.y.len() as f64;
        let (sum, sum_sq) = self.velocity_sums();
        let kinetic = (0.5 * self.m * (sum_sq - sum * sum / n)).max(0.0);
        let kd = self.p.kappa / self.inv_delta;
        let elastic: f64 = self
            .y
            .windows(2)
            .map(|w| {
                let l = (w[1] - w[0]) * self.inv_delta;
                kd * (0.5 * l * l + 1.0 / l - 1.5)
            })
            .sum();
        kinetic + elastic
    }

    fn run(&mut self, cfg: &ImpactConfig, dt: f64) -> Result<ReferenceImpact> {
        let p = self.p;
        let n = self.y.len();
        let (radius, delta) = (p.sphere.radius(), p.rest_length());
        let centre0 = self.sum_y / n as f64;
        let max_steps = (cfg.max_duration / dt).ceil() as u64;
        let mut switches = Vec::with_capacity(MAX_EVENTS_PER_STEP);
        let (mut steps, mut impulse) = (0u64, 0.0);
        let mut last_leave = None;
        let (mut max_gap, mut excursion, mut cycles, mut opened) = (0.0f64, 0.0f64, 0, false);
        let mut reach = (f64::NEG_INFINITY, f64::INFINITY);
        let mut rested = false;
        loop {
            if steps >= max_steps || self.time >= cfg.max_duration {
                if self.in_contact || self.y[0] <= 0.0 {
                    rested = true;
                    break;
                }
                return Err(Error::Simulation(format!(
                    "the impact at {} m/s did not end within {} s of simulated time",
                    cfg.impact_speed, cfg.max_duration
                )));
            }
            impulse += self.step(dt, &mut switches)?;
            steps += 1;
            for &sw in &switches {
                match sw {
                    Switch::Touch => {
                        max_gap = max_gap.max(excursion);
                        excursion = 0.0;
                        if opened {
                            cycles += 1;
                            opened = false;
                        }
                    }
                    Switch::Leave => last_leave = Some(self.time),
                    Switch::TrapOpen => opened = true,
                }
            }
            excursion = excursion.max(self.y[0]);
            let centre = self.sum_y / n as f64;
            let free = !self.in_contact && self.y[0] > 0.0 && centre > radius;
            if steps.is_multiple_of(END_CHECK_EVERY) && free {
                // The end of `ImpactRun::cannot_touch_before_apex`: rising, and the bottom can
                // no longer reach the plate before the apex.
                let vc = self.velocity_sums().0 / n as f64;
                if vc <= 0.0 {
                    break;
                }
                let e = self.internal_energy();
                if e > reach.0 {
                    let cap = ENERGY_MARGIN * e;
                    reach = (cap, delta * max_bottom_offset(n, cap / (p.kappa * delta)));
                }
                if centre - radius > reach.1 {
                    break;
                }
            }
        }
        let vc = self.velocity_sums().0 / n as f64;
        let up = vc.max(0.0);
        let rebound_height = if rested {
            0.0
        } else {
            self.sum_y / n as f64 - centre0 + up * up / (2.0 * p.gravity)
        };
        if !rebound_height.is_finite() || !impulse.is_finite() {
            return Err(Error::Simulation(
                "the impact produced a non-finite result".into(),
            ));
        }
        Ok(ReferenceImpact {
            rebound_height,
            contact_time: if rested {
                self.time
            } else {
                last_leave.unwrap_or(self.time)
            },
            impulse,
            max_gap,
            gap_cycles: cycles,
            internal_energy: self.internal_energy(),
            rested,
            steps,
            duration: self.time,
            lambda_min: self.lambda_min,
        })
    }
}
