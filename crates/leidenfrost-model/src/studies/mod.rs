//! The paper's single-impact studies: Fig. 4d (sweep), Supp. Fig. 5 (kappa calibration),
//! Supp. Fig. 6 (N-convergence), and the steppers' speed-accuracy trade.

pub mod parts;
mod presets;

pub use presets::{
    AlphaPlan, ConvergePlan, KappaPlan, MAX_KAPPA_IMPACTS, PAPER_HEIGHT, SweepPlan, TradeoffPlan,
    TradeoffSetting,
};

use crate::chain::{
    ChainParams, ImpactConfig, ImpactResult, Numerics, PAPER_MASSES, Stepper, plain_reference,
    run_impact,
};
use crate::error::{Error, Result};
use crate::grid::log_space;
use crate::material::impact_speed;
use rayon::prelude::*;
use serde::Serialize;

/// Runs one drop of the chain `params` from `height` [m] with `num`.
pub fn impact(
    params: &ChainParams,
    num: &Numerics,
    height: f64,
    hot: bool,
) -> Result<ImpactResult> {
    Ok(run_impact(&ImpactConfig::from_height(*params, *num, height, hot))?.result)
}

/// Runs independent impacts (parameters, drop height, hot?) in parallel, reporting progress as
/// `what`; results in the order given.
/// A study's impacts: (parameters, drop height [m], hot plate), in the study's order.
pub type ImpactRuns = Vec<(ChainParams, f64, bool)>;

/// Runs every impact of `runs` in parallel, results in the order of `runs`.
pub fn run_impacts(
    what: &str,
    num: &Numerics,
    runs: &[(ChainParams, f64, bool)],
) -> Result<Vec<ImpactResult>> {
    run_all(what, num, runs)
}

/// Runs the impacts of `runs` that are `shard`'s (index mod N = K), each with its index.
pub fn run_shard(
    what: &str,
    num: &Numerics,
    runs: &[(ChainParams, f64, bool)],
    shard: crate::grid::Shard,
) -> Result<Vec<(usize, ImpactResult)>> {
    let mine: Vec<usize> = (0..runs.len()).filter(|&i| shard.holds(i)).collect();
    let picked: Vec<(ChainParams, f64, bool)> = mine.iter().map(|&i| runs[i]).collect();
    Ok(mine.into_iter().zip(run_all(what, num, &picked)?).collect())
}

fn run_all(
    what: &str,
    num: &Numerics,
    runs: &[(ChainParams, f64, bool)],
) -> Result<Vec<ImpactResult>> {
    let pb = crate::progress::start(runs.len() as u64, what);
    runs.par_iter()
        .map(|(p, h, hot)| {
            let r = impact(p, num, *h, *hot);
            pb.inc(1);
            r
        })
        .collect::<Result<_>>()
}

/// One drop height of Fig. 4d.
#[derive(Debug, Clone, Serialize, Default)]
pub struct SweepPoint {
    /// Drop height H [m].
    pub drop_height: f64,
    /// Rebound height on the cold plate [m].
    pub rebound_cold: f64,
    /// Rebound height on the hot plate [m].
    pub rebound_hot: f64,
    /// Kinetic energy lost on the cold plate, M g (H - H_cold) [J].
    pub energy_loss: f64,
    /// Energy injected, eq. 3: M g (H_hot - eps(H)^2 H) with eps(H)^2 H = H_cold [J].
    pub energy_injection: f64,
    /// Cold and hot contact times [s].
    pub contact_time_cold: f64,
    /// Hot contact time [s].
    pub contact_time_hot: f64,
    /// Cold and hot peak plate force (low-passed) [N].
    pub peak_force_cold: f64,
    /// Hot peak plate force (low-passed) [N].
    pub peak_force_hot: f64,
    /// Hot gap cycles [-].
    pub gap_cycles_hot: usize,
    /// Hertz's peak force, eq. 4 [N].
    pub hertz_peak_force: f64,
    /// Hertz's contact time, eq. 5 [s].
    pub hertz_contact_time: f64,
}

/// Fig. 4d: cold and hot impacts over `heights`, in parallel.
pub fn sweep(params: &ChainParams, num: &Numerics, heights: &[f64]) -> Result<Vec<SweepPoint>> {
    let results = run_all("sweep: impacts", num, &sweep_runs(params, heights))?;
    Ok(sweep_points(params, &results))
}

/// The impacts of [`sweep`]: cold then hot at each height.
pub fn sweep_runs(params: &ChainParams, heights: &[f64]) -> ImpactRuns {
    heights
        .iter()
        .flat_map(|&h| [(*params, h, false), (*params, h, true)])
        .collect()
}

/// [`sweep`]'s points from the results of [`sweep_runs`], in order.
pub fn sweep_points(params: &ChainParams, results: &[ImpactResult]) -> Vec<SweepPoint> {
    let mg = params.sphere.mass * params.gravity;
    results
        .chunks(2)
        .map(|pair| {
            let (cold, hot) = (&pair[0], &pair[1]);
            SweepPoint {
                drop_height: cold.drop_height,
                rebound_cold: cold.rebound_height,
                rebound_hot: hot.rebound_height,
                energy_loss: mg * (cold.drop_height - cold.rebound_height),
                energy_injection: mg * (hot.rebound_height - cold.rebound_height),
                contact_time_cold: cold.contact_time,
                contact_time_hot: hot.contact_time,
                peak_force_cold: cold.peak_force,
                peak_force_hot: hot.peak_force,
                gap_cycles_hot: hot.gap_cycles,
                hertz_peak_force: params
                    .sphere
                    .hertz_peak_force(impact_speed(cold.drop_height, params.gravity)),
                hertz_contact_time: params
                    .sphere
                    .hertz_contact_time(impact_speed(cold.drop_height, params.gravity)),
            }
        })
        .collect()
}

/// Lowest drop height [m] where the injection curve falls below the loss curve, linearly
/// interpolated between sweep points; `None` if it never does in range.
pub fn equilibrium_height(points: &[SweepPoint]) -> Option<f64> {
    let excess = |p: &SweepPoint| p.energy_injection - p.energy_loss;
    points.windows(2).find_map(|w| {
        let (a, b) = (excess(&w[0]), excess(&w[1]));
        (a > 0.0 && b <= 0.0).then(|| {
            let s = a / (a - b);
            w[0].drop_height + s * (w[1].drop_height - w[0].drop_height)
        })
    })
}

/// Every height [m] where the injection curve crosses the loss curve, in either direction.
pub fn crossings(points: &[SweepPoint]) -> Vec<f64> {
    let excess = |p: &SweepPoint| p.energy_injection - p.energy_loss;
    points
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (excess(&w[0]), excess(&w[1]));
            ((a > 0.0) != (b > 0.0)).then(|| {
                let s = a / (a - b);
                w[0].drop_height + s * (w[1].drop_height - w[0].drop_height)
            })
        })
        .collect()
}

/// One kappa of Supp. Fig. 5c.
#[derive(Debug, Clone, Serialize)]
pub struct KappaPoint {
    /// Spring constant kappa [N].
    pub kappa: f64,
    /// Sum over heights of (F_av,chain - F_av,Hertz)^2 [N^2].
    pub residual: f64,
    /// Largest |F_chain / F_Hertz - 1| over the heights [-].
    pub max_relative_error: f64,
    /// Chain mean forces at each height [N].
    pub mean_forces: Vec<f64>,
    /// Chain contact times at each height [s].
    pub contact_times: Vec<f64>,
}

/// Supp. Fig. 5: cold mean force against Hertz's over `heights` for each of `kappas`.
pub fn calibrate_kappa(
    params: &ChainParams,
    num: &Numerics,
    kappas: &[f64],
    heights: &[f64],
) -> Result<Vec<KappaPoint>> {
    let runs = kappa_runs(params, kappas, heights);
    let results = run_all("calibrate-kappa: impacts", num, &runs)?;
    Ok(kappa_points(params, kappas, heights, &results))
}

/// The impacts of [`calibrate_kappa`]: cold, every height for each kappa.
pub fn kappa_runs(params: &ChainParams, kappas: &[f64], heights: &[f64]) -> ImpactRuns {
    kappas
        .iter()
        .flat_map(|&kappa| {
            let p = ChainParams { kappa, ..*params };
            heights.iter().map(move |&h| (p, h, false))
        })
        .collect()
}

/// [`calibrate_kappa`]'s points from the results of [`kappa_runs`], in order.
pub fn kappa_points(
    params: &ChainParams,
    kappas: &[f64],
    heights: &[f64],
    results: &[ImpactResult],
) -> Vec<KappaPoint> {
    kappas
        .iter()
        .zip(results.chunks(heights.len()))
        .map(|(&kappa, rs)| {
            let mut residual = 0.0;
            let mut max_rel: f64 = 0.0;
            for r in rs {
                let hertz = params
                    .sphere
                    .hertz_mean_force(impact_speed(r.drop_height, params.gravity));
                residual += (r.mean_force - hertz).powi(2);
                max_rel = max_rel.max((r.mean_force / hertz - 1.0).abs());
            }
            KappaPoint {
                kappa,
                residual,
                max_relative_error: max_rel,
                mean_forces: rs.iter().map(|r| r.mean_force).collect(),
                contact_times: rs.iter().map(|r| r.contact_time).collect(),
            }
        })
        .collect()
}

/// The kappa of least residual, refined by a parabola through it and its neighbours [N].
pub fn best_kappa(points: &[KappaPoint]) -> Option<f64> {
    let (i, _) = points
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.residual.total_cmp(&b.1.residual))?;
    if i == 0 || i + 1 == points.len() {
        return Some(points[i].kappa);
    }
    let (x0, x1, x2) = (points[i - 1].kappa, points[i].kappa, points[i + 1].kappa);
    let (y0, y1, y2) = (
        points[i - 1].residual,
        points[i].residual,
        points[i + 1].residual,
    );
    let denom = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denom;
    if a > 0.0 {
        Some((-b / (2.0 * a)).clamp(x0, x2))
    } else {
        Some(x1)
    }
}

/// One N of Supp. Fig. 6c-d.
#[derive(Debug, Clone, Serialize)]
pub struct ConvergePoint {
    /// Number of masses N.
    pub n: usize,
    /// Energy lost on the cold plate [J].
    pub energy_loss: f64,
    /// Energy injected on the hot plate [J].
    pub energy_injection: f64,
    /// Hot gap frequency [Hz].
    pub gap_frequency: Option<f64>,
    /// Hot maximum gap [m].
    pub max_gap: f64,
    /// Hot rebound height [m].
    pub rebound_hot: f64,
    /// Cold rebound height [m].
    pub rebound_cold: f64,
}

/// Supp. Fig. 6: loss, injection, gap frequency and maximum gap at the plan's height for each N.
pub fn converge(
    params: &ChainParams,
    num: &Numerics,
    plan: &ConvergePlan,
) -> Result<Vec<ConvergePoint>> {
    let height = plan.height;
    // Every N is checked before any impact runs (a refusal names `n`).
    for &n in &plan.ns {
        ChainParams { n, ..*params }.validate_for_impact()?;
    }
    let runs: Vec<(ChainParams, f64, bool)> = plan
        .ns
        .iter()
        .flat_map(|&n| {
            let p = ChainParams { n, ..*params };
            [(p, height, false), (p, height, true)]
        })
        .collect();
    let results = run_all("converge: impacts", num, &runs)?;
    let mg = params.sphere.mass * params.gravity;
    Ok(results
        .chunks(2)
        .map(|pair| {
            let (cold, hot) = (&pair[0], &pair[1]);
            ConvergePoint {
                n: cold.n,
                energy_loss: mg * (height - cold.rebound_height),
                energy_injection: mg * (hot.rebound_height - cold.rebound_height),
                gap_frequency: hot.gap_frequency,
                max_gap: hot.max_gap,
                rebound_hot: hot.rebound_height,
                rebound_cold: cold.rebound_height,
            }
        })
        .collect())
}

/// One setting of the speed-accuracy trade.
#[derive(Debug, Clone, Serialize, Default)]
pub struct TradeoffRow {
    /// Stepper name.
    pub stepper: &'static str,
    /// Step policy name (`fixed` for a given step).
    pub policy: &'static str,
    /// Number of masses N.
    pub n: usize,
    /// Time step [s]: the fixed one, or the adaptive policy's mean.
    pub dt: f64,
    /// Shortest and longest step of the hot impact [s].
    pub dt_min: f64,
    /// Longest step of the hot impact [s].
    pub dt_max: f64,
    /// The accuracy target the steps were chosen for [-] (`None` for a given step).
    pub accuracy: Option<f64>,
    /// Whether these are the default numerics and N.
    pub default: bool,
    /// Wall time of the hot impact [s] (median over the plan's repeats for cheap settings).
    pub wall_seconds: f64,
    /// Outer steps of the hot impact.
    pub steps: u64,
    /// Steps of the hot impact taken back by the adaptive policy.
    pub rejected_steps: u64,
    /// Hot rebound height [m].
    pub rebound_height: f64,
    /// Relative error of the hot rebound height against the reference [-].
    pub rebound_error: f64,
    /// Energy injected (hot minus cold rebound, times M g) [J].
    pub energy_injection: f64,
    /// Relative error of the energy injection against the reference [-].
    pub injection_error: f64,
    /// Reference wall time over this row's wall time [-].
    pub speedup: f64,
    /// Largest relative error of the rebound height, hot or cold, over the plan's height and
    /// its `error_heights` [-] (`None` without error heights).
    pub worst_rebound_error: Option<f64>,
    /// Largest relative error of the energy injection over the plan's height and its
    /// `error_heights` [-] (`None` without error heights).
    pub worst_injection_error: Option<f64>,
    /// Drop height of the worst injection error [m].
    pub worst_at: Option<f64>,
    /// Whether no other row is both faster and more accurate in the rebound and the
    /// injection (the speed-accuracy frontier, on the worst errors if measured at several
    /// heights; the reference is on it by definition).
    pub frontier: bool,
}

/// The reference of the trade: the paper's explicit scheme at dt = 1e-8 s, N = 201, run by
/// [`plain_reference`] (the explicit stepper's trajectory to rounding, without its per-step
/// stability bisection).
pub const REFERENCE_DT: f64 = 1e-8;

/// One drop of the trade's reference: the rebound height [m], the steps and the wall time [s].
fn reference_drop(params: &ChainParams, height: f64, hot: bool) -> Result<(f64, u64, f64)> {
    let cfg = ImpactConfig::from_height(*params, Numerics::default(), height, hot);
    let start = std::time::Instant::now();
    let r = plain_reference(&cfg, REFERENCE_DT)?;
    Ok((r.rebound_height, r.steps, start.elapsed().as_secs_f64()))
}

impl TradeoffSetting {
    /// The trade's reference: the explicit stepper at [`REFERENCE_DT`] with the paper's N.
    pub fn reference() -> Self {
        TradeoffSetting::fixed(Stepper::Explicit, PAPER_MASSES, REFERENCE_DT)
    }
}

/// A setting of the trade that the stepper refused, with the reason.
#[derive(Debug, Clone, Serialize)]
pub struct RefusedSetting {
    /// Stepper name.
    pub stepper: &'static str,
    /// Number of masses N.
    pub n: usize,
    /// Time step asked for [s].
    pub dt: Option<f64>,
    /// Why it was refused.
    pub reason: String,
}

impl RefusedSetting {
    fn new(setting: &TradeoffSetting, reason: String) -> Self {
        RefusedSetting {
            stepper: setting.stepper.name(),
            n: setting.n,
            dt: setting.numerics.dt,
            reason,
        }
    }
}

/// The speed-accuracy trade of one hot impact at the plan's height: each setting against the
/// reference (the plain explicit scheme, dt = 1e-8 s, N = 201), rebound height of the hot impact and
/// energy injection (hot minus cold). Runs one after another so wall times are comparable;
/// the wall time of a setting is the median over `plan.repeats` runs of its hot impact when
/// one run takes under 0.1 s. The first row is the reference itself; settings whose step the
/// stepper refuses as unstable (at the plan's height or any further one) are listed apart.
/// Each row says whether it is on the speed-accuracy frontier.
pub fn tradeoff(
    params: &ChainParams,
    plan: &TradeoffPlan,
) -> Result<(Vec<TradeoffRow>, Vec<RefusedSetting>)> {
    let height = plan.height;
    let mut refused = Vec::new();
    let mut rows: Vec<TradeoffRow> = Vec::new();
    let mg = params.sphere.mass * params.gravity;
    let pb = crate::progress::start(plan.settings.len() as u64 + 1, "tradeoff: settings");
    let (reference_row, extra_ref) = reference_row(params, plan)?;
    let (ref_hot, ref_injection) = (reference_row.rebound_height, reference_row.energy_injection);
    let ref_wall = reference_row.wall_seconds;
    pb.inc(1);
    rows.push(reference_row);
    for setting in &plan.settings {
        pb.inc(1);
        let p = ChainParams {
            n: setting.n,
            ..*params
        };
        let num = setting.numerics;
        let (hot, cold) = match (
            impact(&p, &num, height, true),
            impact(&p, &num, height, false),
        ) {
            (Ok(h), Ok(c)) => (h, c),
            (Err(e @ Error::UnstableStep { .. }), _) | (_, Err(e @ Error::UnstableStep { .. })) => {
                refused.push(RefusedSetting::new(setting, e.to_string()));
                continue;
            }
            (Err(e), _) | (_, Err(e)) => return Err(e),
        };
        let mut walls = vec![hot.wall_seconds];
        if hot.wall_seconds < 0.1 {
            for _ in 1..plan.repeats.max(1) {
                walls.push(impact(&p, &num, height, true)?.wall_seconds);
            }
        }
        walls.sort_by(f64::total_cmp);
        let wall = walls[walls.len() / 2];
        let injection = mg * (hot.rebound_height - cold.rebound_height);
        let rebound_error = (hot.rebound_height / ref_hot - 1.0).abs();
        let injection_error = (injection / ref_injection - 1.0).abs();
        let worst = if plan.error_heights.is_empty() {
            None
        } else {
            let runs: ImpactRuns = plan
                .error_heights
                .iter()
                .flat_map(|&h| [(p, h, true), (p, h, false)])
                .collect();
            let got = match run_all("tradeoff: heights", &num, &runs) {
                Ok(got) => got,
                // A step stable at the plan's height may not be at every further one.
                Err(e @ Error::UnstableStep { .. }) => {
                    let reason = format!("at one of the further heights: {e}");
                    refused.push(RefusedSetting::new(setting, reason));
                    continue;
                }
                Err(e) => return Err(e),
            };
            Some(worst_errors(
                (rebound_error, injection_error, height),
                &got,
                &extra_ref,
            ))
        };
        rows.push(TradeoffRow {
            stepper: setting.stepper.name(),
            policy: num.effective_policy().name(),
            n: setting.n,
            dt: hot.dt,
            dt_min: hot.dt_min,
            dt_max: hot.dt_max,
            accuracy: num.dt.is_none().then_some(num.accuracy),
            default: num == Numerics::default() && setting.n == ChainParams::default().n,
            wall_seconds: wall,
            steps: hot.steps,
            rejected_steps: hot.rejected_steps,
            rebound_height: hot.rebound_height,
            rebound_error,
            energy_injection: injection,
            injection_error,
            speedup: ref_wall / wall,
            worst_rebound_error: worst.map(|w| w.0),
            worst_injection_error: worst.map(|w| w.1),
            worst_at: worst.map(|w| w.2),
            frontier: false,
        });
    }
    mark_frontier(&mut rows);
    Ok((rows, refused))
}

/// The trade's reference row at the plan's height (the wall time a median over the plan's
/// repeats when under 0.1 s), and its (hot, cold) rebound heights [m] at the further heights.
fn reference_row(params: &ChainParams, plan: &TradeoffPlan) -> Result<(TradeoffRow, Vec<f64>)> {
    let reference = TradeoffSetting::reference();
    let height = plan.height;
    let mg = params.sphere.mass * params.gravity;
    // The reference at the plan's height, then at the further heights ((hot, cold) rebounds).
    let reference_params = ChainParams {
        n: reference.n,
        ..*params
    };
    let (ref_hot, ref_steps, mut ref_wall) = reference_drop(&reference_params, height, true)?;
    let (ref_cold, _, _) = reference_drop(&reference_params, height, false)?;
    if ref_wall < 0.1 {
        let mut walls = vec![ref_wall];
        for _ in 1..plan.repeats.max(1) {
            walls.push(reference_drop(&reference_params, height, true)?.2);
        }
        walls.sort_by(f64::total_cmp);
        ref_wall = walls[walls.len() / 2];
    }
    let ref_injection = mg * (ref_hot - ref_cold);
    let refs = crate::progress::start(2 * plan.error_heights.len() as u64, "tradeoff: references");
    let extra_ref: Vec<f64> = plan
        .error_heights
        .par_iter()
        .flat_map_iter(|&h| [(h, true), (h, false)])
        .map(|(h, hot)| {
            let r = reference_drop(&reference_params, h, hot).map(|r| r.0);
            refs.inc(1);
            r
        })
        .collect::<Result<_>>()?;
    let row = TradeoffRow {
        stepper: reference.stepper.name(),
        policy: reference.numerics.effective_policy().name(),
        n: reference.n,
        dt: REFERENCE_DT,
        dt_min: REFERENCE_DT,
        dt_max: REFERENCE_DT,
        accuracy: None,
        default: false,
        wall_seconds: ref_wall,
        steps: ref_steps,
        rejected_steps: 0,
        rebound_height: ref_hot,
        rebound_error: 0.0,
        energy_injection: ref_injection,
        injection_error: 0.0,
        speedup: 1.0,
        worst_rebound_error: (!plan.error_heights.is_empty()).then_some(0.0),
        worst_injection_error: (!plan.error_heights.is_empty()).then_some(0.0),
        worst_at: (!plan.error_heights.is_empty()).then_some(height),
        frontier: false,
    };
    Ok((row, extra_ref))
}

/// The worst errors over further heights, starting from those at the plan's height:
/// (worst rebound error, worst injection error, the height of the worst injection error (m)).
/// `got` holds (hot, cold) pairs at the heights whose reference rebound heights [m] are the
/// (hot, cold) pairs of `reference`.
fn worst_errors(
    mut worst: (f64, f64, f64),
    got: &[ImpactResult],
    reference: &[f64],
) -> (f64, f64, f64) {
    for (r, q) in got.chunks(2).zip(reference.chunks(2)) {
        let (h, c) = (&r[0], &r[1]);
        let reb = (h.rebound_height / q[0] - 1.0)
            .abs()
            .max((c.rebound_height / q[1] - 1.0).abs());
        let inj = ((h.rebound_height - c.rebound_height) / (q[0] - q[1]) - 1.0).abs();
        worst.0 = worst.0.max(reb);
        if inj > worst.1 {
            (worst.1, worst.2) = (inj, h.drop_height);
        }
    }
    worst
}

/// Marks the rows that no other row beats in wall time and both errors at once (the worst
/// errors where measured).
fn mark_frontier(rows: &mut [TradeoffRow]) {
    let errors = |r: &TradeoffRow| {
        (
            r.worst_rebound_error.unwrap_or(r.rebound_error),
            r.worst_injection_error.unwrap_or(r.injection_error),
        )
    };
    let dominated = |r: &TradeoffRow, o: &TradeoffRow| {
        let ((rr, ri), (or, oi)) = (errors(r), errors(o));
        o.wall_seconds <= r.wall_seconds
            && or <= rr
            && oi <= ri
            && (o.wall_seconds < r.wall_seconds || or < rr || oi < ri)
    };
    let flags: Vec<bool> = rows
        .iter()
        .map(|r| !rows.iter().any(|o| dominated(r, o)))
        .collect();
    for (r, f) in rows.iter_mut().zip(flags) {
        r.frontier = f;
    }
}

/// N tried, from the coarsest, by [`smallest_n`] (those below the chain's own N).
pub(crate) const N_CANDIDATES: [usize; 7] = [11, 21, 51, 101, 151, 175, 191];

/// One N measured by [`smallest_n`].
#[derive(Debug, Clone, Serialize)]
pub struct NCandidate {
    /// Number of masses N.
    pub n: usize,
    /// Largest relative difference of its rebound height, hot or cold, from the chain's own N
    /// over the heights [-].
    pub worst_rebound_error: f64,
    /// Drop height of that difference [m].
    pub at: f64,
    /// Outer steps of all its impacts together [-].
    pub steps: u64,
}

/// The level of detail [`smallest_n`] chose.
#[derive(Debug, Clone, Serialize)]
pub struct NChoice {
    /// The N chosen: the smallest candidate within the accuracy target, or the chain's own.
    pub n: usize,
    /// The chain's own N, the reference.
    pub reference_n: usize,
    /// The accuracy target [-].
    pub accuracy: f64,
    /// Drop heights measured at [m].
    pub heights: Vec<f64>,
    /// Every candidate below the reference, coarsest first.
    pub candidates: Vec<NCandidate>,
    /// Outer steps of the reference's impacts together [-].
    pub reference_steps: u64,
}

/// `--n-auto`'s level of detail: with `auto`, the parameters at the smallest N that meets the
/// accuracy target over 8 heights of Fig. 4d's range ([`smallest_n`]) and that measurement;
/// else `params` as given.
pub fn level_of_detail(
    params: ChainParams,
    num: &Numerics,
    auto: bool,
) -> Result<(ChainParams, Option<NChoice>)> {
    if !auto {
        return Ok((params, None));
    }
    let heights = SweepPlan {
        points: 8,
        ..SweepPlan::default()
    }
    .heights()?;
    let choice = smallest_n(&params, num, &heights)?;
    Ok((
        ChainParams {
            n: choice.n,
            ..params
        },
        Some(choice),
    ))
}

/// The level of detail in N for an accuracy target: the smallest N of [`N_CANDIDATES`] whose
/// rebound heights, hot and cold, at every one of `heights` differ from those of the chain's
/// own N (both with the numerics `num`) by at most `num.accuracy`, relatively; the chain's own
/// N if none does. Measured, not assumed: every candidate below the chain's N is run at every
/// height, in parallel. The chain model's N is a model parameter as much as a discretisation
/// (the paper's results start becoming independent of it beyond N ~ 50, Supp. Fig. 6, but the
/// rebound heights still move by a few per cent between N = 101 and 201), so the difference is
/// taken from the chain as given, not from a converged limit.
pub fn smallest_n(params: &ChainParams, num: &Numerics, heights: &[f64]) -> Result<NChoice> {
    params.validate_for_impact()?;
    num.validate()?;
    if heights.is_empty() {
        return Err(Error::key("heights", "[]", "at least one drop height"));
    }
    let below: Vec<usize> = N_CANDIDATES
        .iter()
        .copied()
        .filter(|&n| n < params.n)
        .collect();
    let mut runs: ImpactRuns = Vec::new();
    for n in std::iter::once(params.n).chain(below.iter().copied()) {
        let p = ChainParams { n, ..*params };
        for &h in heights {
            runs.push((p, h, true));
            runs.push((p, h, false));
        }
    }
    let results = run_all("level of detail: impacts", num, &runs)?;
    let per_n = 2 * heights.len();
    let (reference, rest) = results.split_at(per_n);
    let steps = |rs: &[ImpactResult]| rs.iter().map(|r| r.steps).sum::<u64>();
    let candidates: Vec<NCandidate> = below
        .iter()
        .zip(rest.chunks(per_n))
        .map(|(&n, rs)| {
            let (mut worst, mut at) = (0.0f64, heights[0]);
            for (r, q) in rs.iter().zip(reference) {
                let e = if q.rebound_height > 0.0 {
                    (r.rebound_height / q.rebound_height - 1.0).abs()
                } else {
                    f64::INFINITY
                };
                if e > worst {
                    (worst, at) = (e, r.drop_height);
                }
            }
            NCandidate {
                n,
                worst_rebound_error: worst,
                at,
                steps: steps(rs),
            }
        })
        .collect();
    let n = candidates
        .iter()
        .find(|c| c.worst_rebound_error <= num.accuracy)
        .map_or(params.n, |c| c.n);
    Ok(NChoice {
        n,
        reference_n: params.n,
        accuracy: num.accuracy,
        heights: heights.to_vec(),
        candidates,
        reference_steps: steps(reference),
    })
}

/// Result of [`calibrate_alpha`].
#[derive(Debug, Clone, Serialize)]
pub struct AlphaCalibration {
    /// Target steady bounce height [m].
    pub steady_height: f64,
    /// Tolerance on the height [m].
    pub tolerance: f64,
    /// Build-up rate at the centre (in log) of `alpha_range` [Pa/s].
    pub best_alpha: f64,
    /// Equilibrium height with `best_alpha` [m].
    pub equilibrium_height: Option<f64>,
    /// Whether `equilibrium_height` is within `tolerance` of the target.
    pub within_tolerance: bool,
    /// Range of alpha whose equilibrium lies within the tolerance of the target [Pa/s].
    pub alpha_range: [f64; 2],
    /// Gap cycles of the hot impact from the target height with `best_alpha`.
    pub gap_cycles: usize,
    /// Drop heights of the local sweep each alpha is judged on [m].
    pub heights: Vec<f64>,
}

/// Equilibrium height [m] for build-up rate `alpha` over `heights`: the first height where the
/// hot rebound falls below the drop height (injection below loss, since
/// M g (H_hot - H_cold) - M g (H - H_cold) = M g (H_hot - H)), interpolated.
fn equilibrium_for_alpha(
    params: &ChainParams,
    num: &Numerics,
    heights: &[f64],
    alpha: f64,
) -> Result<Option<f64>> {
    let p = ChainParams { alpha, ..*params };
    let runs: Vec<(ChainParams, f64, bool)> = heights.iter().map(|&h| (p, h, true)).collect();
    let surplus: Vec<f64> = run_all("calibrate-alpha: impacts", num, &runs)?
        .iter()
        .map(|r| r.rebound_height - r.drop_height)
        .collect();
    Ok((0..heights.len() - 1).find_map(|i| {
        let (a, b) = (surplus[i], surplus[i + 1]);
        (a > 0.0 && b <= 0.0).then(|| heights[i] + a / (a - b) * (heights[i + 1] - heights[i]))
    }))
}

/// Finds the build-up rate alpha [Pa/s] within the plan's bracket that puts the equilibrium
/// bounce height at its `steady_height` [m], judged on a local sweep of 31 drop heights from 2/3 to 3/2
/// of the target. The equilibrium grows with alpha but in steps (the hot response jumps as the
/// gap cycles rearrange), so bisection finds the range of alphas whose equilibrium lies within
/// `tolerance` of the target, and the answer is the range's geometric centre, checked.
pub fn calibrate_alpha(
    params: &ChainParams,
    num: &Numerics,
    plan: &AlphaPlan,
) -> Result<AlphaCalibration> {
    let (steady_height, tolerance) = (plan.steady_height, plan.tolerance);
    let bracket = (plan.alpha_from, plan.alpha_to);
    crate::error::check_range("steady_height", steady_height, 1e-3, 1.0)?;
    crate::error::check_range("tolerance", tolerance, 1e-6, 0.2 * steady_height)?;
    let (lo, hi) = bracket;
    if !(lo > 0.0 && hi > lo && hi <= 1e13) {
        return Err(Error::invalid(
            "alpha_from/alpha_to",
            format!("{lo}..{hi}"),
            "0 < alpha_from < alpha_to <= 1e13 [Pa/s]",
        ));
    }
    let heights = log_space(steady_height / 1.5, steady_height * 1.5, 31)?;
    let (h_min, h_max) = (heights[0], heights[heights.len() - 1]);
    // Equilibrium as a number: below the range if none crossed because all lose, above if all gain.
    let eq = |alpha: f64| -> Result<f64> {
        Ok(match equilibrium_for_alpha(params, num, &heights, alpha)? {
            Some(h) => h,
            None => {
                let p = ChainParams { alpha, ..*params };
                if impact(&p, num, h_min, true)?.rebound_height > h_min {
                    f64::INFINITY
                } else {
                    0.0
                }
            }
        })
    };
    // Bisection in log alpha for eq(alpha) crossing `level`; returns the final bracket.
    let bisect = |level: f64| -> Result<((f64, f64), (f64, f64))> {
        let (mut a, mut b) = (lo, hi);
        let (mut ea, mut eb) = (eq(a)?, eq(b)?);
        if ea > level || eb < level {
            return Err(Error::invalid(
                "alpha_from/alpha_to",
                format!("{lo:e}..{hi:e}"),
                &format!(
                    "a bracket whose equilibrium heights ({ea:.4} m, {eb:.4} m) enclose {level:.4} m \
                     (searched over {h_min:.4}-{h_max:.4} m)"
                ),
            ));
        }
        while (b / a).ln() > 2e-3 {
            let m = (a * b).sqrt();
            let em = eq(m)?;
            if em < level {
                (a, ea) = (m, em);
            } else {
                (b, eb) = (m, em);
            }
        }
        Ok(((a, ea), (b, eb)))
    };
    // The range first; the answer is its centre (in log alpha), away from the jumps at its ends
    // where the equilibrium depends on the sweep's grid.
    let range_lo = bisect(steady_height - tolerance)?.1.0;
    let range_hi = bisect(steady_height + tolerance)?.0.0;
    let best = (range_lo * range_hi).sqrt();
    let best_eq = eq(best)?;
    let p = ChainParams {
        alpha: best,
        ..*params
    };
    Ok(AlphaCalibration {
        steady_height,
        tolerance,
        best_alpha: best,
        equilibrium_height: best_eq.is_finite().then_some(best_eq).filter(|h| *h > 0.0),
        within_tolerance: (best_eq - steady_height).abs() <= tolerance,
        alpha_range: [range_lo, range_hi],
        gap_cycles: impact(&p, num, steady_height, true)?.gap_cycles,
        heights,
    })
}
