//! One sphere's bounce sequence: impacts of the chain model stitched by ballistic flights
//! (Supplementary Video 5, parts 2-4). The chain's internal vibration is forgotten in flight,
//! as in the paper: each impact starts from an unstrained chain at the previous rebound height.

use crate::chain::{ChainParams, Impact, ImpactConfig, ImpactResult, Numerics, run_impact};
use crate::error::{Error, Result, check_count, check_range};
use crate::material::impact_speed;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

/// When a sequence stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// After this many impacts.
    Bounces(usize),
    /// Once the next impact would start after this time [s] since release.
    Duration(f64),
}

/// Per-impact random variation of the vapour law (the paper: l* changes from impact to impact).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fluctuations {
    /// Relative standard deviation of l* per impact [-].
    pub trap_height_spread: f64,
    /// Relative standard deviation of alpha per impact [-].
    pub alpha_spread: f64,
    /// Seed of the generator: the same seed gives the same sequence.
    pub seed: u64,
}

/// How to run a bounce sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct BounceConfig {
    /// Chain parameters of the fresh sphere.
    pub params: ChainParams,
    /// Numerics of each impact.
    pub numerics: Numerics,
    /// Height of the sphere's bottom above the plate at release, from rest [m].
    pub drop_height: f64,
    /// Hot plate?
    pub hot: bool,
    /// When to stop.
    pub stop: Stop,
    /// Rebound height below which the sphere is taken to have come to rest [m].
    pub rest_height: f64,
    /// Optional per-impact fluctuations of l* and alpha.
    pub fluctuations: Option<Fluctuations>,
    /// Mass boiled off by each hot impact [kg] (the paper: 1.5e-7 kg), `None` for none.
    pub mass_loss: Option<f64>,
    /// Sampling interval of the centre-of-mass trajectory [s]; `None` records none.
    pub trajectory_interval: Option<f64>,
    /// Record each impact's gap at this sampling interval [s] (for sound); `None` for none.
    pub gap_interval: Option<f64>,
}

impl BounceConfig {
    /// The paper's sphere dropped from `drop_height` [m], 40 bounces, default numerics.
    pub fn new(drop_height: f64, hot: bool) -> Self {
        BounceConfig {
            params: ChainParams::default(),
            numerics: Numerics::default(),
            drop_height,
            hot,
            stop: Stop::Bounces(40),
            rest_height: DEFAULT_REST_HEIGHT,
            fluctuations: None,
            mass_loss: None,
            trajectory_interval: None,
            gap_interval: None,
        }
    }
}

/// Mass boiled off per hot impact [kg]: the paper's Fig. 2d (1.0 +- 0.2 mg/s, "about
/// 1.5 x 10^2 ug/impact").
pub const PAPER_MASS_LOSS: f64 = 1.5e-7;
/// [`PAPER_MASS_LOSS`] as the command line's default text.
pub const PAPER_MASS_LOSS_ARG: &str = "1.5e-7";

/// Default rebound height below which a sphere is at rest [m] (0.1 mm); the world uses it too.
pub const DEFAULT_REST_HEIGHT: f64 = 1e-4;

/// The paper's bounce experiments (Fig. 1d-f and Supplementary Video 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Experiment {
    /// Fig. 1d: cold plate, from 6 cm, until the sphere comes to rest (at most 300 bounces).
    Fig1d,
    /// Fig. 1e: hot plate, from 6 cm, 100 bounces.
    Fig1e,
    /// Fig. 1f: hot plate, from 2 mm, 100 bounces (the climb).
    Fig1f,
}

impl Experiment {
    /// All three, in the paper's order.
    pub const ALL: [Experiment; 3] = [Experiment::Fig1d, Experiment::Fig1e, Experiment::Fig1f];

    /// Every experiment's name, as on the command line.
    pub const NAMES: [&'static str; 3] = ["fig1d", "fig1e", "fig1f"];

    /// The name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::Fig1d => "fig1d",
            Experiment::Fig1e => "fig1e",
            Experiment::Fig1f => "fig1f",
        }
    }

    /// A label for figures.
    pub fn label(self) -> &'static str {
        match self {
            Experiment::Fig1d => "cold, 6 cm (Fig. 1d)",
            Experiment::Fig1e => "hot, 6 cm (Fig. 1e)",
            Experiment::Fig1f => "hot, 2 mm (Fig. 1f)",
        }
    }

    /// The experiment with the paper's sphere and the default numerics.
    pub fn config(self) -> BounceConfig {
        let (height, hot, bounces) = match self {
            Experiment::Fig1d => (0.06, false, 300),
            Experiment::Fig1e => (0.06, true, 100),
            Experiment::Fig1f => (0.002, true, 100),
        };
        BounceConfig {
            stop: Stop::Bounces(bounces),
            ..BounceConfig::new(height, hot)
        }
    }
}

impl std::str::FromStr for Experiment {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Experiment::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| format!("one of {:?}", Self::NAMES))
    }
}

/// One impact of a sequence (SI units).
#[derive(Debug, Clone, Serialize, Default)]
pub struct Bounce {
    /// Impact number, from 0.
    pub index: usize,
    /// Contact start since release [s].
    pub t_in: f64,
    /// Contact end [s].
    pub t_out: f64,
    /// Drop height of this impact [m].
    pub drop_height: f64,
    /// Impact speed [m/s].
    pub impact_speed: f64,
    /// Release speed, sqrt(2 g rebound) [m/s].
    pub release_speed: f64,
    /// Rebound height [m].
    pub rebound_height: f64,
    /// Energy gained (+) or lost (-) in the impact, M g (rebound - drop) [J].
    pub energy_change: f64,
    /// On a hot plate, the energy injected as the experiments define it (eq. 3):
    /// M g (rebound - cold rebound from the same height, same sphere) [J].
    pub energy_injection: Option<f64>,
    /// Contact time [s].
    pub contact_time: f64,
    /// Sphere mass during the impact [kg].
    pub mass: f64,
    /// Sphere diameter during the impact [m].
    pub diameter: f64,
    /// Trap height l* used [m].
    pub trap_height: f64,
    /// Build-up rate alpha used [Pa/s].
    pub alpha: f64,
    /// Gap cycles of the impact [-].
    pub gap_cycles: usize,
    /// Gap frequency of the impact [Hz].
    pub gap_frequency: Option<f64>,
}

/// One sample of the centre-of-mass trajectory.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct TrajectoryRow {
    /// Time since release [s].
    pub t: f64,
    /// Height of the sphere's bottom above the plate, i.e. centre height minus d/2; negative
    /// while the sphere is compressed in contact [m].
    pub height: f64,
}

/// A whole sequence.
#[derive(Debug, Clone, Serialize)]
pub struct Sequence {
    /// The impacts.
    pub bounces: Vec<Bounce>,
    /// Mean of the last ten rebound heights [m]; `None` if the sphere came to rest or made
    /// fewer than ten bounces.
    pub steady_height: Option<f64>,
    /// Whether the sphere came to rest.
    pub came_to_rest: bool,
    /// Mean and standard deviation of the energy change over the last half of the bounces [J].
    pub energy_change_mean: f64,
    /// Standard deviation of the energy change over the last half of the bounces [J].
    pub energy_change_std: f64,
    /// Mean energy injected per impact over the last half of the bounces (hot plate) [J].
    pub energy_injection_mean: Option<f64>,
    /// Its standard deviation: the bounce-to-bounce spread of Fig. 2b's inset [J].
    pub energy_injection_std: Option<f64>,
    /// Wall-clock time [s].
    pub wall_seconds: f64,
    /// Trajectory samples (empty unless asked for).
    #[serde(skip)]
    pub trajectory: Vec<TrajectoryRow>,
    /// Per impact: (t_in, gap samples) at `gap_interval` (empty unless asked for).
    #[serde(skip)]
    pub gaps: Vec<(f64, Vec<f64>)>,
}

fn truncated_normal(rng: &mut ChaCha8Rng, mean: f64, rel_sd: f64) -> f64 {
    if rel_sd <= 0.0 {
        return mean;
    }
    let dist = Normal::new(mean, rel_sd * mean).expect("finite spread");
    // Redraw the (rare) non-positive values: l* and alpha are positive.
    (0..64)
        .map(|_| dist.sample(rng))
        .find(|x| *x > 0.0)
        .unwrap_or(mean)
}

/// Refuses a configuration out of its ranges, before any impact runs.
fn check_config(cfg: &BounceConfig) -> Result<()> {
    cfg.params.validate_for_impact()?;
    cfg.numerics.validate()?;
    check_range("height", cfg.drop_height, 1e-7, 100.0)?;
    check_range("rest_height", cfg.rest_height, 0.0, 1.0)?;
    match cfg.stop {
        Stop::Bounces(n) => check_count("bounces", n as u64, 1, 10_000_000)?,
        Stop::Duration(d) => check_range("duration", d, 1e-3, 1e5)?,
    }
    if let Some(f) = &cfg.fluctuations {
        check_range("trap_height_spread", f.trap_height_spread, 0.0, 2.0)?;
        check_range("alpha_spread", f.alpha_spread, 0.0, 2.0)?;
    }
    if let Some(dm) = cfg.mass_loss {
        check_range("mass_loss", dm, 0.0, 0.1 * cfg.params.sphere.mass)?;
    }
    Ok(())
}

/// One impact of the sequence from `height`: the sphere as it is now (`mass`), with this
/// impact's vapour law drawn from the fluctuations; on a hot plate also the cold impact from the
/// same height, for the energy injection M g (H_hot - H_cold) (J).
fn impact_of(
    cfg: &BounceConfig,
    rng: &mut ChaCha8Rng,
    mass: f64,
    height: f64,
) -> Result<(ChainParams, Impact, Option<f64>)> {
    let base = cfg.params;
    let mut params = base.with_mass(mass);
    if let Some(f) = &cfg.fluctuations {
        params.trap_height = truncated_normal(rng, base.trap_height, f.trap_height_spread);
        params.alpha = truncated_normal(rng, base.alpha, f.alpha_spread);
    }
    let mut icfg = ImpactConfig::from_height(params, cfg.numerics, height, cfg.hot);
    icfg.trace_interval = match (cfg.trajectory_interval, cfg.gap_interval) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    let imp = run_impact(&icfg)?;
    let energy_injection = if cfg.hot {
        let mut cold = icfg.clone();
        cold.hot = false;
        cold.trace_interval = None;
        let cold_rebound = run_impact(&cold)?.result.rebound_height;
        Some(mass * base.gravity * (imp.result.rebound_height - cold_rebound))
    } else {
        None
    };
    Ok((params, imp, energy_injection))
}

impl Bounce {
    /// The `index`-th bounce: the impact `r` of the sphere `params` dropped from `height` (m),
    /// touching at `t_in` (s).
    fn of(
        index: usize,
        t_in: f64,
        height: f64,
        params: &ChainParams,
        r: &ImpactResult,
        energy_injection: Option<f64>,
    ) -> Self {
        let (g, mass) = (params.gravity, params.sphere.mass);
        Bounce {
            index,
            t_in,
            t_out: t_in + r.contact_time,
            drop_height: height,
            impact_speed: impact_speed(height, g),
            release_speed: impact_speed(r.rebound_height, g),
            rebound_height: r.rebound_height,
            energy_change: mass * g * (r.rebound_height - height),
            energy_injection,
            contact_time: r.contact_time,
            mass,
            diameter: params.sphere.diameter,
            trap_height: params.trap_height,
            alpha: params.alpha,
            gap_cycles: r.gap_cycles,
            gap_frequency: r.gap_frequency,
        }
    }
}

/// The trajectory's samples (bottom height, m) during the contact that started at `t_in` (s),
/// every `interval` (s) from `next_sample` on.
fn sample_contact(
    imp: &Impact,
    t_in: f64,
    radius: f64,
    interval: f64,
    trajectory: &mut Vec<TrajectoryRow>,
    next_sample: &mut f64,
) {
    let contact_time = imp.result.contact_time;
    for row in imp.trace.iter().filter(|row| row.t <= contact_time) {
        if t_in + row.t >= *next_sample {
            trajectory.push(TrajectoryRow {
                t: t_in + row.t,
                height: row.centre_height - radius,
            });
            *next_sample = t_in + row.t + interval;
        }
    }
}

/// Runs a bounce sequence.
#[allow(
    clippy::too_many_lines,
    reason = "one loop over the impacts: flight, impact, samples, ageing and the stop carry one state"
)]
pub fn run_sequence(cfg: &BounceConfig) -> Result<Sequence> {
    let start = std::time::Instant::now();
    check_config(cfg)?;
    let g = cfg.params.gravity;
    let base = cfg.params;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.fluctuations.map_or(0, |f| f.seed));
    let mut mass = base.sphere.mass;
    let mut height = cfg.drop_height;
    let mut t_release = 0.0; // time the sphere left the plate (or was released)
    let mut apex_from_release = false; // first drop starts at its apex
    let mut bounces: Vec<Bounce> = Vec::new();
    let mut trajectory = Vec::new();
    let mut gaps = Vec::new();
    let mut came_to_rest = false;
    let mut next_sample = 0.0;
    let pb = match cfg.stop {
        Stop::Bounces(n) => crate::progress::start(n as u64, "bounce: impacts"),
        Stop::Duration(d) => crate::progress::start((d * 1e3) as u64, "bounce: simulated ms"),
    };

    loop {
        // Flight: from the release (or the initial apex) down to the plate.
        let v_in = impact_speed(height, g);
        let rise = if apex_from_release { v_in / g } else { 0.0 };
        let t_in = t_release + rise + v_in / g;
        if let Stop::Duration(d) = cfg.stop
            && t_in > d
        {
            break;
        }
        if let Some(iv) = cfg.trajectory_interval {
            let flight = Flight {
                apex_time: t_release + rise,
                apex: height,
                g,
            };
            flight.sample(&mut trajectory, &mut next_sample, iv, t_in);
        }

        let (params, imp, energy_injection) = impact_of(cfg, &mut rng, mass, height)?;
        let r = &imp.result;
        let t_out = t_in + r.contact_time;
        let radius = params.sphere.radius();
        if let Some(iv) = cfg.trajectory_interval {
            sample_contact(&imp, t_in, radius, iv, &mut trajectory, &mut next_sample);
        }
        if let Some(iv) = cfg.gap_interval {
            let contact = imp.trace.iter().filter(|row| row.t <= r.contact_time);
            gaps.push((t_in, resample(contact.map(|row| (row.t, row.gap)), iv)));
        }
        bounces.push(Bounce::of(
            bounces.len(),
            t_in,
            height,
            &params,
            r,
            energy_injection,
        ));
        if cfg.hot
            && let Some(dm) = cfg.mass_loss
        {
            mass -= dm;
            if mass <= 0.1 * base.sphere.mass {
                return Err(Error::Simulation(format!(
                    "the sphere boiled away to {mass:.3e} kg after {} impacts",
                    bounces.len()
                )));
            }
        }
        match cfg.stop {
            Stop::Bounces(_) => pb.inc(1),
            Stop::Duration(_) => pb.set_position((t_out * 1e3) as u64),
        }
        height = r.rebound_height;
        t_release = t_out;
        apex_from_release = true;
        if r.rested || height < cfg.rest_height {
            came_to_rest = true;
            break;
        }
        if let Stop::Bounces(n) = cfg.stop
            && bounces.len() >= n
        {
            break;
        }
    }
    drop(pb);
    // The last flight, up to the next touch (or the end of the duration).
    if let (Some(iv), false) = (cfg.trajectory_interval, came_to_rest) {
        let v = impact_speed(height, g);
        let apex_time = t_release + v / g;
        let end = match cfg.stop {
            Stop::Duration(d) => d.min(apex_time + v / g),
            Stop::Bounces(_) => apex_time + v / g,
        };
        let flight = Flight {
            apex_time,
            apex: height,
            g,
        };
        flight.sample(&mut trajectory, &mut next_sample, iv, end);
    }

    Ok(summarise(
        bounces,
        came_to_rest,
        start.elapsed().as_secs_f64(),
        trajectory,
        gaps,
    ))
}

/// The sequence's statistics over its bounces: the steady height (mean rebound of the last 10
/// bounces unless it came to rest), the energy change and injection over the second half.
fn summarise(
    bounces: Vec<Bounce>,
    came_to_rest: bool,
    wall_seconds: f64,
    trajectory: Vec<TrajectoryRow>,
    gaps: Vec<(f64, Vec<f64>)>,
) -> Sequence {
    let steady_height = (!came_to_rest && bounces.len() >= 10).then(|| {
        bounces[bounces.len() - 10..]
            .iter()
            .map(|b| b.rebound_height)
            .sum::<f64>()
            / 10.0
    });
    let tail = &bounces[bounces.len() / 2..];
    let (mean, std) = mean_std(tail.iter().map(|b| b.energy_change));
    let injection: Vec<f64> = tail.iter().filter_map(|b| b.energy_injection).collect();
    let (inj_mean, inj_std) = mean_std(injection.iter().copied());
    Sequence {
        bounces,
        steady_height,
        came_to_rest,
        energy_change_mean: mean,
        energy_change_std: std,
        energy_injection_mean: (!injection.is_empty()).then_some(inj_mean),
        energy_injection_std: (!injection.is_empty()).then_some(inj_std),
        wall_seconds,
        trajectory,
        gaps,
    }
}

/// Resamples (t, x) pairs, t increasing, onto a uniform grid from 0 with step `interval` by
/// linear interpolation.
fn resample(points: impl Iterator<Item = (f64, f64)>, interval: f64) -> Vec<f64> {
    let pts: Vec<(f64, f64)> = points.collect();
    let Some(&(t_end, _)) = pts.last() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut k = 0;
    let mut t = 0.0;
    while t <= t_end {
        while k + 1 < pts.len() && pts[k + 1].0 < t {
            k += 1;
        }
        let (t0, x0) = pts[k];
        let (t1, x1) = pts[(k + 1).min(pts.len() - 1)];
        let w = if t1 > t0 {
            ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(x0 + w * (x1 - x0));
        t = out.len() as f64 * interval;
    }
    out
}

/// A ballistic flight of the sphere's bottom: apex height [m] at apex time [s].
struct Flight {
    apex_time: f64,
    apex: f64,
    g: f64,
}

impl Flight {
    /// Appends samples every `interval` [s] from `*next` until `end` [s], advancing `*next`.
    fn sample(&self, out: &mut Vec<TrajectoryRow>, next: &mut f64, interval: f64, end: f64) {
        while *next < end {
            let dt = *next - self.apex_time;
            out.push(TrajectoryRow {
                t: *next,
                height: self.apex - 0.5 * self.g * dt * dt,
            });
            *next += interval;
        }
    }
}

/// Mean and sample standard deviation (0 for fewer than two values).
fn mean_std(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = values.collect();
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_command_line_default_is_the_papers_mass_loss() {
        assert_eq!(
            super::PAPER_MASS_LOSS_ARG.parse::<f64>().unwrap(),
            super::PAPER_MASS_LOSS
        );
    }
}
