//! Single-impact commands: impact, sweep, calibrate-kappa, converge, tradeoff, calibrate-alpha.

use super::parts::ShardArgs;
use super::shared::{JsonFlag, YesFlag};
use super::{ModelArgs, NumericsArgs, print, refuse_given};
use clap::{ArgMatches, Args};
use leidenfrost::analysis::spectrum;
use leidenfrost::chain::{ImpactConfig, PAPER_MASSES, run_impact};
use leidenfrost::error::{Result, check_range};
use leidenfrost::material::impact_speed;
use leidenfrost::output::files::Outputs;
use leidenfrost::output::plot;
use leidenfrost::studies::{
    self, AlphaPlan, ConvergePlan, KappaPlan, PAPER_HEIGHT, REFERENCE_DT, SweepPlan, TradeoffPlan,
};
use serde_json::json;
use std::path::PathBuf;

/// Why the chain-only commands do not take Young's modulus.
const NO_HERTZ: &str =
    "Young's modulus enters Hertz's formulas only, which this command does not use";

#[derive(Args)]
pub struct ImpactArgs {
    /// Drop height H [m], in [0, 100]: the chain touches the plate at sqrt(2 g H).
    #[arg(long, default_value_t = PAPER_HEIGHT)]
    height: f64,
    /// Hot plate (215 C): the vapour law is on. The default.
    #[arg(long, conflicts_with = "cold")]
    hot: bool,
    /// Cold plate (25 C): no vapour.
    #[arg(long)]
    cold: bool,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Level of detail: run with the smallest N whose rebound heights over Fig. 4d's range
    /// (8 heights, hot and cold) stay within --accuracy of those of --n, measured first.
    #[arg(long)]
    n_auto: bool,
    /// Write a trace (t, gap, pressure, area, centre height and velocity, plate force) as CSV.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Sampling interval of the trace and the figure [s] (with --trace or --plot).
    #[arg(long, default_value_t = 2e-6)]
    trace_interval: f64,
    /// Draw Fig. 4c (gap vs time during contact, power spectrum inset) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

/// The level-of-detail measurement of --n-auto: 8 heights, hot and cold, at --n and below [s]
/// (bounded by twice the impacts at --n: N halves from one candidate to the next).
fn n_auto_cost(
    params: &leidenfrost::chain::ChainParams,
    num: &leidenfrost::chain::Numerics,
) -> Result<f64> {
    let heights = SweepPlan {
        points: 8,
        ..SweepPlan::default()
    }
    .heights()?;
    Ok(2.0 * leidenfrost::world::cost::impact_runs(&studies::sweep_runs(params, &heights), num))
}

/// Why a shard writes nothing but its part.
const SHARD_ONLY: &str = "a shard writes only its part file; give the outputs to the run that merges the parts with --parts";

pub fn impact(a: ImpactArgs, m: &ArgMatches) -> Result<()> {
    refuse_given(m, &["youngs_modulus"], NO_HERTZ)?;
    let wants_trace = a.trace.is_some() || a.plot.is_some();
    if !wants_trace {
        refuse_given(
            m,
            &["trace_interval"],
            "there is no --trace or --plot to sample",
        )?;
    }
    let mut out = Outputs::new();
    if let Some(p) = &a.trace {
        out.check("--trace", p)?;
    }
    if let Some(p) = &a.plot {
        out.check("--plot", p)?;
    }
    check_range("--height", a.height, 0.0, 100.0)?;
    let params = a.model.params()?;
    let num = a.numerics.numerics(m)?;
    super::confirm(
        "the impact (--n masses, steps of --dt or the automatic step)",
        leidenfrost::world::cost::impact_runs(&[(params, a.height, !a.cold)], &num)
            * leidenfrost::world::cost::cores()
            + if a.n_auto {
                n_auto_cost(&params, &num)?
            } else {
                0.0
            },
        a.yes.yes,
    )?;
    let (params, n_choice) = studies::level_of_detail(params, &num, a.n_auto)?;
    let mut cfg = ImpactConfig::from_height(params, num, a.height, !a.cold);
    if wants_trace {
        check_range("--trace-interval", a.trace_interval, 1e-9, 1.0)?;
        cfg.trace_interval = Some(a.trace_interval);
    }
    let imp = run_impact(&cfg)?;
    if let Some(path) = &a.trace {
        out.csv(path, &imp.trace)?;
    }
    if let Some(path) = &a.plot {
        let (t, gap): (Vec<f64>, Vec<f64>) = imp
            .trace
            .iter()
            .filter(|r| r.t <= imp.result.contact_time)
            .map(|r| (r.t, r.gap))
            .unzip();
        let (f, p) = spectrum::power_spectrum(&imp.gap_during_contact, imp.gap_interval);
        let title = format!(
            "{} impact from {:.1} cm, N = {}",
            if cfg.hot { "hot" } else { "cold" },
            cfg.drop_height * 100.0,
            cfg.params.n
        );
        out.write(path, |tmp| plot::fig4c(tmp, &t, &gap, &f, &p, &title))?;
    }
    out.commit()?;
    let r = &imp.result;
    let mut value = serde_json::to_value(r).expect("result serialises");
    if let (Some(choice), serde_json::Value::Object(o)) = (&n_choice, &mut value) {
        o.insert("n_choice".into(), json!(choice));
    }
    print(a.json.json, value, || {
        n_choice.as_ref().map_or(String::new(), describe_n_choice)
            + &format!(
                "{} impact from H = {:.4} m (N = {}, {} stepper, {} steps of mean {:.3e} s: {}, {:.3} s wall)\n\
             rebound height  {:.5} m   energy change {:+.3e} J\n\
             contact time    {:.3e} s  impulse {:.4e} N s  mean force {:.4} N  peak force {:.4} N\n\
             max gap         {:.1} um  gap cycles {}  gap frequency {}",
                if r.hot { "hot" } else { "cold" },
                r.drop_height,
                r.n,
                r.stepper.name(),
                r.policy.name(),
                r.dt,
                r.steps,
                r.wall_seconds,
                r.rebound_height,
                r.energy_change,
                r.contact_time,
                r.impulse,
                r.mean_force,
                r.peak_force,
                r.max_gap * 1e6,
                r.gap_cycles,
                r.gap_frequency
                    .map(|f| format!("{:.0} Hz", f))
                    .unwrap_or_else(|| "none (no gap opened)".into()),
            )
    })?;
    Ok(())
}

/// The level-of-detail measurement in words.
fn describe_n_choice(c: &studies::NChoice) -> String {
    let mut s = format!(
        "level of detail: N = {} (rebound within {:.1e} of N = {} over {} heights):",
        c.n,
        c.accuracy,
        c.reference_n,
        c.heights.len()
    );
    for k in &c.candidates {
        s += &format!(" N {} {:.2e};", k.n, k.worst_rebound_error);
    }
    s + "\n"
}

#[derive(Args)]
pub struct SweepArgs {
    /// Lowest drop height [m].
    #[arg(long, default_value_t = SweepPlan::default().from)]
    from: f64,
    /// Highest drop height [m].
    #[arg(long, default_value_t = SweepPlan::default().to)]
    to: f64,
    /// Number of drop heights, log-spaced.
    #[arg(long, default_value_t = SweepPlan::default().points)]
    points: usize,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Level of detail: run with the smallest N whose rebound heights over Fig. 4d's range
    /// (8 heights, hot and cold) stay within --accuracy of those of --n, measured first.
    #[arg(long)]
    n_auto: bool,
    /// Write the curves as CSV.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw Fig. 4d to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Draw Supp. Fig. 3c-d (peak force and contact time vs drop height beside Hertz's eqs. 4
    /// and 5) to this PNG.
    #[arg(long)]
    hertz_plot: Option<PathBuf>,
    #[command(flatten)]
    shard: ShardArgs,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

pub fn sweep(a: SweepArgs, m: &ArgMatches) -> Result<()> {
    if a.shard.is_shard() {
        refuse_given(m, &["out", "plot", "hertz_plot", "json"], SHARD_ONLY)?;
    }
    let parts = a.shard.inputs("sweep");
    let mut out = Outputs::with_inputs(parts.iter().map(PathBuf::as_path));
    for (flag, p) in [
        ("--out", &a.out),
        ("--plot", &a.plot),
        ("--hertz-plot", &a.hertz_plot),
    ] {
        if let Some(p) = p {
            out.check(flag, p)?;
        }
    }
    let params = a.model.params()?;
    let num = a.numerics.numerics(m)?;
    let plan = SweepPlan {
        from: a.from,
        to: a.to,
        points: a.points,
    };
    let heights = plan.heights()?;
    // Before any work, at --n (--n-auto's choice is no larger).
    super::confirm(
        "--points (at --n masses)",
        leidenfrost::world::cost::impact_runs(&studies::sweep_runs(&params, &heights), &num)
            / a.shard.share() as f64
            + if a.n_auto {
                n_auto_cost(&params, &num)?
            } else {
                0.0
            },
        a.yes.yes,
    )?;
    let (params, n_choice) = studies::level_of_detail(params, &num, a.n_auto)?;
    let runs = studies::sweep_runs(&params, &heights);
    let Some(results) = a.shard.execute("sweep", &num, &runs)? else {
        return Ok(());
    };
    let points = studies::sweep_points(&params, &results);
    let eq = studies::equilibrium_height(&points);
    let crossings = studies::crossings(&points);
    if let Some(path) = &a.out {
        out.csv(path, &points)?;
    }
    if let Some(path) = &a.plot {
        out.write(path, |tmp| plot::fig4d(tmp, &points, eq))?;
    }
    if let Some(path) = &a.hertz_plot {
        let col = |f: fn(&studies::SweepPoint) -> f64| points.iter().map(f).collect::<Vec<f64>>();
        out.write(path, |tmp| {
            plot::supp_fig3(
                tmp,
                &col(|p| p.drop_height),
                &col(|p| p.peak_force_cold),
                &col(|p| p.peak_force_hot),
                &col(|p| p.contact_time_cold),
                &col(|p| p.contact_time_hot),
                &col(|p| p.hertz_peak_force),
                &col(|p| p.hertz_contact_time),
            )
        })?;
    }
    out.commit()?;
    let value = json!({
        "points": points,
        "equilibrium_height": eq,
        "crossings": crossings,
        "n": params.n,
        "n_choice": n_choice,
    });
    print(a.json.json, value, || {
        let mut s = n_choice.as_ref().map_or(String::new(), describe_n_choice);
        s += "drop_height_m  rebound_cold_m  rebound_hot_m  loss_uJ  injection_uJ\n";
        for p in &points {
            s += &format!(
                "{:.5}  {:.5}  {:.5}  {:8.2}  {:8.2}\n",
                p.drop_height,
                p.rebound_cold,
                p.rebound_hot,
                p.energy_loss * 1e6,
                p.energy_injection * 1e6
            );
        }
        s += &match eq {
            Some(h) => format!("equilibrium height {h:.4} m"),
            None => "no equilibrium height in range".into(),
        };
        s + &format!("\ncrossings of injection and loss [m]: {crossings:.4?}")
    })?;
    Ok(())
}

#[derive(Args)]
pub struct CalibrateArgs {
    /// Smallest kappa tried [N].
    #[arg(long, default_value_t = KappaPlan::default().kappa_from)]
    kappa_from: f64,
    /// Largest kappa tried [N].
    #[arg(long, default_value_t = KappaPlan::default().kappa_to)]
    kappa_to: f64,
    /// Number of kappas tried (evenly spaced).
    #[arg(long, default_value_t = KappaPlan::default().kappas)]
    kappas: usize,
    /// Number of drop heights from 0.4 mm to 20 cm (log-spaced).
    #[arg(long, default_value_t = KappaPlan::default().heights)]
    heights: usize,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Draw Supp. Fig. 5b-c to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    #[command(flatten)]
    shard: ShardArgs,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

pub fn calibrate_kappa(a: CalibrateArgs, m: &ArgMatches) -> Result<()> {
    refuse_given(
        m,
        &["kappa"],
        "it tries the kappas of --kappa-from, --kappa-to and --kappas",
    )?;
    if a.shard.is_shard() {
        refuse_given(m, &["plot", "json"], SHARD_ONLY)?;
    }
    let parts = a.shard.inputs("calibrate-kappa");
    let mut out = Outputs::with_inputs(parts.iter().map(PathBuf::as_path));
    if let Some(p) = &a.plot {
        out.check("--plot", p)?;
    }
    let params = a.model.params()?;
    let num = a.numerics.numerics(m)?;
    let plan = KappaPlan {
        kappa_from: a.kappa_from,
        kappa_to: a.kappa_to,
        kappas: a.kappas,
        heights: a.heights,
        ..KappaPlan::default()
    };
    // The work is bounded and estimated from the counts before any grid is built.
    let impacts = plan.impacts()?;
    super::confirm(
        "--kappas x --heights",
        leidenfrost::world::cost::impacts(impacts / a.shard.share()),
        a.yes.yes,
    )?;
    let kappas = plan.kappa_grid()?;
    let heights = plan.height_grid()?;
    let runs = studies::kappa_runs(&params, &kappas, &heights);
    let Some(results) = a.shard.execute("calibrate-kappa", &num, &runs)? else {
        return Ok(());
    };
    let points = studies::kappa_points(&params, &kappas, &heights, &results);
    let best = studies::best_kappa(&points);
    let hertz: Vec<f64> = heights
        .iter()
        .map(|&h| {
            params
                .sphere
                .hertz_mean_force(impact_speed(h, params.gravity))
        })
        .collect();
    if let Some(path) = &a.plot {
        out.write(path, |tmp| {
            plot::supp_fig5(tmp, &points, &heights, &hertz, best)
        })?;
    }
    out.commit()?;
    let value = json!({
        "best_kappa": best,
        "heights": heights,
        "hertz_mean_force": hertz,
        "curve": points,
    });
    print(a.json.json, value, || {
        let mut s = String::from("kappa_N  residual_N2  max_rel_error\n");
        for p in &points {
            s += &format!(
                "{:.3}  {:.4e}  {:.3}\n",
                p.kappa, p.residual, p.max_relative_error
            );
        }
        s + &format!("best kappa {best:.3?} N")
    })?;
    Ok(())
}

#[derive(Args)]
pub struct ConvergeArgs {
    /// Drop height [m].
    #[arg(long, default_value_t = ConvergePlan::default().height)]
    height: f64,
    /// Numbers of masses to compare.
    #[arg(long, value_delimiter = ',', default_values_t = ConvergePlan::default().ns)]
    ns: Vec<usize>,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Draw Supp. Fig. 6c-d to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

pub fn converge(a: ConvergeArgs, m: &ArgMatches) -> Result<()> {
    refuse_given(m, &["n"], "it compares the numbers of masses of --ns")?;
    refuse_given(m, &["youngs_modulus"], NO_HERTZ)?;
    let mut out = Outputs::new();
    if let Some(p) = &a.plot {
        out.check("--plot", p)?;
    }
    check_range("--height", a.height, 0.0, 100.0)?;
    let params = a.model.params()?;
    let num = a.numerics.numerics(m)?;
    let plan = ConvergePlan {
        height: a.height,
        ns: a.ns.clone(),
    };
    // Before any work: a cold and a hot impact at each N (an N out of range is refused by the
    // study; it costs nothing here).
    let runs: Vec<_> = plan
        .ns
        .iter()
        .filter(|&&n| {
            (leidenfrost::chain::MASSES_RANGE[0]..=leidenfrost::chain::MASSES_RANGE[1])
                .contains(&(n as u64))
        })
        .flat_map(|&n| {
            let p = leidenfrost::chain::ChainParams { n, ..params };
            [(p, a.height, false), (p, a.height, true)]
        })
        .collect();
    super::confirm(
        "--ns",
        leidenfrost::world::cost::impact_runs(&runs, &num),
        a.yes.yes,
    )?;
    let points = studies::converge(&params, &num, &plan)?;
    if let Some(path) = &a.plot {
        out.write(path, |tmp| plot::supp_fig6(tmp, &points))?;
    }
    out.commit()?;
    let value = json!({ "drop_height": a.height, "points": points });
    print(a.json.json, value, || {
        let mut s = String::from("N  loss_uJ  injection_uJ  gap_frequency_Hz  max_gap_um\n");
        for p in &points {
            s += &format!(
                "{}  {:.2}  {:.2}  {}  {:.1}\n",
                p.n,
                p.energy_loss * 1e6,
                p.energy_injection * 1e6,
                p.gap_frequency
                    .map(|f| format!("{f:.0}"))
                    .unwrap_or("-".into()),
                p.max_gap * 1e6
            );
        }
        s
    })?;
    Ok(())
}

#[derive(Args)]
pub struct TradeoffArgs {
    /// Drop height [m].
    #[arg(long, default_value_t = TradeoffPlan::default().height)]
    height: f64,
    #[command(flatten)]
    model: ModelArgs,
    /// Further drop heights [m], comma-separated, at which each setting's errors are also
    /// measured (against the reference at each; the worst is reported and drawn), e.g. the
    /// Fig. 4d range; the wall time stays that of --height.
    #[arg(long, value_delimiter = ',')]
    error_heights: Vec<f64>,
    /// Fig. 4d's heights (`sweep`'s 40 from 2 mm to 10 cm) as --error-heights.
    #[arg(long, conflicts_with = "error_heights")]
    sweep_heights: bool,
    /// Draw relative error vs wall time to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the rows as CSV.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

pub fn tradeoff(a: TradeoffArgs, m: &ArgMatches) -> Result<()> {
    refuse_given(
        m,
        &["n"],
        &format!(
            "its plan sets N: {PAPER_MASSES} for the reference and the steps, 51, 101, 151 and 401 \
             beside"
        ),
    )?;
    refuse_given(m, &["youngs_modulus"], NO_HERTZ)?;
    let mut out = Outputs::new();
    if let Some(p) = &a.out {
        out.check("--out", p)?;
    }
    if let Some(p) = &a.plot {
        out.check("--plot", p)?;
    }
    check_range("--height", a.height, 0.0, 100.0)?;
    let params = a.model.params()?;
    for &h in &a.error_heights {
        check_range("--error-heights", h, 0.0, 100.0)?;
    }
    let error_heights = if a.sweep_heights {
        SweepPlan::default().heights()?
    } else {
        a.error_heights.clone()
    };
    let plan = TradeoffPlan {
        height: a.height,
        error_heights,
        ..TradeoffPlan::default()
    };
    super::confirm(
        "--error-heights/--sweep-heights",
        tradeoff_seconds(&params, &plan),
        a.yes.yes,
    )?;
    let (rows, refused) = studies::tradeoff(&params, &plan)?;
    if let Some(path) = &a.out {
        out.csv(path, &rows)?;
    }
    if let Some(path) = &a.plot {
        out.write(path, |tmp| plot::tradeoff(tmp, &rows))?;
    }
    out.commit()?;
    let default = rows.iter().find(|r| r.default);
    let value = json!({
        "drop_height": a.height,
        "reference": { "stepper": "explicit", "policy": "fixed", "dt": REFERENCE_DT, "n": PAPER_MASSES },
        "rows": rows,
        "default_speedup": default.map(|r| r.speedup),
        "default_rebound_error": default.map(|r| r.rebound_error),
        "default_injection_error": default.map(|r| r.injection_error),
        "default_worst_rebound_error": default.and_then(|r| r.worst_rebound_error),
        "default_worst_injection_error": default.and_then(|r| r.worst_injection_error),
        "refused": refused,
    });
    print(a.json.json, value, || tradeoff_table(&rows, &refused))?;
    Ok(())
}

/// The estimated wall time of a trade-off plan [s]: the reference and each setting, a hot and
/// a cold impact at its height (the hot one up to `repeats` times), and a hot and a cold one at
/// each further height, one core each.
fn tradeoff_seconds(params: &leidenfrost::chain::ChainParams, plan: &TradeoffPlan) -> f64 {
    use leidenfrost::world::cost;
    let speed = |h: f64| leidenfrost::material::impact_speed(h, params.gravity);
    let reference = studies::TradeoffSetting::reference();
    std::iter::once(&reference)
        .chain(&plan.settings)
        .map(|s| {
            let p = leidenfrost::chain::ChainParams { n: s.n, ..*params };
            (1 + plan.repeats.max(1)) as f64 * cost::impact(&p, &s.numerics, speed(plan.height))
                + plan
                    .error_heights
                    .iter()
                    .map(|&h| 2.0 * cost::impact(&p, &s.numerics, speed(h)))
                    .sum::<f64>()
                    / cost::cores()
        })
        .sum()
}

/// The text output: one line per setting, then the refused ones.
fn tradeoff_table(rows: &[studies::TradeoffRow], refused: &[studies::RefusedSetting]) -> String {
    let mut s = String::from(
        "stepper  policy    N    target   dt_s (min-max)              wall_s    steps    \
         rebound_err  injection_err  speedup\n",
    );
    for r in rows {
        s += &format!(
            "{:8} {:8} {:4} {:8} {:.2e} ({:.1e}-{:.1e})  {:.3e} {:8} {:.2e}     {:.2e}       \
             {:<7.1}{}{}{}\n",
            r.stepper,
            r.policy,
            r.n,
            r.accuracy.map_or("-".into(), |a| format!("{a:.1e}")),
            r.dt,
            r.dt_min,
            r.dt_max,
            r.wall_seconds,
            r.steps,
            r.rebound_error,
            r.injection_error,
            r.speedup,
            match (r.worst_rebound_error, r.worst_injection_error) {
                (Some(reb), Some(inj)) => format!(" worst {reb:.2e} {inj:.2e}"),
                _ => String::new(),
            },
            if r.frontier { " frontier" } else { "" },
            if r.default { " (default)" } else { "" }
        );
    }
    for r in refused {
        s += &format!(
            "{:9} {:4} {:.2e}  refused: {}\n",
            r.stepper,
            r.n,
            r.dt.unwrap_or(f64::NAN),
            r.reason
        );
    }
    s
}

#[derive(Args)]
pub struct CalibrateAlphaArgs {
    /// Measured steady bounce height to reproduce [m] (the paper's experiments: 0.035).
    #[arg(long, default_value_t = AlphaPlan::default().steady_height)]
    steady_height: f64,
    /// Heights within this distance of the target count as the same answer [m].
    #[arg(long, default_value_t = AlphaPlan::default().tolerance)]
    tolerance: f64,
    /// Smallest alpha searched [Pa/s].
    #[arg(long, default_value_t = AlphaPlan::default().alpha_from)]
    alpha_from: f64,
    /// Largest alpha searched [Pa/s].
    #[arg(long, default_value_t = AlphaPlan::default().alpha_to)]
    alpha_to: f64,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

pub fn calibrate_alpha(a: CalibrateAlphaArgs, m: &ArgMatches) -> Result<()> {
    refuse_given(
        m,
        &["alpha"],
        "it searches alpha between --alpha-from and --alpha-to",
    )?;
    refuse_given(m, &["youngs_modulus"], NO_HERTZ)?;
    let params = a.model.params()?;
    let num = a.numerics.numerics(m)?;
    let plan = AlphaPlan {
        steady_height: a.steady_height,
        tolerance: a.tolerance,
        alpha_from: a.alpha_from,
        alpha_to: a.alpha_to,
    };
    // Two bisections in log alpha down to 2e-3 (their ends, then halvings) and the answer, each a
    // sweep of 31 hot impacts around the steady height.
    let ratio = (a.alpha_to / a.alpha_from).ln();
    if ratio.is_finite() && ratio > 0.0 {
        let halvings = (ratio / 2e-3).log2().ceil().max(0.0);
        let sweeps = 2.0 * (2.0 + halvings) + 1.0;
        let runs = [(params, a.steady_height.clamp(1e-3, 1.0), true); 31];
        super::confirm(
            "--alpha-from/--alpha-to (at --n masses)",
            sweeps * leidenfrost::world::cost::impact_runs(&runs, &num),
            a.yes.yes,
        )?;
    }
    let cal = studies::calibrate_alpha(&params, &num, &plan)?;
    let value = serde_json::to_value(&cal).expect("serialises");
    print(a.json.json, value, || {
        format!(
            "alpha = {:.4e} Pa/s puts the equilibrium at {:.4} m (target {:.4} m{}); \
             alphas from {:.4e} to {:.4e} Pa/s give it within {:.1} mm; the paper uses 1.5e8 Pa/s",
            cal.best_alpha,
            cal.equilibrium_height.unwrap_or(f64::NAN),
            cal.steady_height,
            if cal.within_tolerance {
                ""
            } else {
                ", NOT within tolerance: the response jumps here"
            },
            cal.alpha_range[0],
            cal.alpha_range[1],
            cal.tolerance * 1e3
        )
    })?;
    Ok(())
}
