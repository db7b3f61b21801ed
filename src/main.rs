//! `leidenfrost`: the command line. Parses, calls the library, prints.

use clap::{Args, Parser, Subcommand};
use leidenfrost::chain::{ChainParams, DEFAULT_ACCURACY, ImpactConfig, Stepper, run_impact};
use leidenfrost::error::{Error, Result};
use leidenfrost::output::table::{write_atomic, write_csv};
use leidenfrost::studies::{self, Numerics};
use leidenfrost::{analysis::spectrum, output::plot};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

/// Simulator of the elastic Leidenfrost effect: hydrogel spheres bouncing on a hot plate
/// (Waitukaitis et al., Nature Physics 13, 1095 (2017)). SI units everywhere.
#[derive(Parser)]
#[command(name = "leidenfrost", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// One impact of the chain model (Fig. 4c): gap oscillations, rebound, forces.
    Impact(ImpactArgs),
    /// Cold and hot impacts over drop heights (Fig. 4d): energy loss and injection curves.
    Sweep(SweepArgs),
    /// Calibrate kappa against Hertz's mean force (Supp. Fig. 5).
    CalibrateKappa(CalibrateArgs),
    /// Dependence on the number of masses N (Supp. Fig. 6).
    Converge(ConvergeArgs),
    /// Speed-accuracy trade of the steppers on one hot 3.5 cm impact.
    Tradeoff(TradeoffArgs),
}

/// The chain model's parameters (defaults: the paper's).
#[derive(Args, Clone)]
struct ModelArgs {
    /// Number of masses N in the chain [-].
    #[arg(long = "n", default_value_t = 201)]
    masses: usize,
    /// Neo-Hookean spring constant kappa [N].
    #[arg(long, default_value_t = 0.6)]
    kappa: f64,
    /// Pressure build-up rate alpha [Pa/s].
    #[arg(long, default_value_t = 1.5e8)]
    alpha: f64,
    /// Pressure escape time tau [s].
    #[arg(long, default_value_t = 5e-5)]
    tau: f64,
    /// Trap height l* [m].
    #[arg(long, default_value_t = 50e-6)]
    trap_height: f64,
    /// Surface stiffness k_s as a multiple of kappa/delta [-].
    #[arg(long, default_value_t = 1e5)]
    ks_factor: f64,
    /// Surface damping beta_s [N s/m].
    #[arg(long, default_value_t = 500.0)]
    beta_s: f64,
    /// Sphere diameter d [m].
    #[arg(long, default_value_t = 1.49e-2)]
    diameter: f64,
    /// Sphere mass M [kg].
    #[arg(long, default_value_t = 1.75e-3)]
    mass: f64,
    /// Young's modulus Y [Pa] (enters Hertz's formulas only).
    #[arg(long, default_value_t = 5.0e4)]
    youngs_modulus: f64,
}

impl ModelArgs {
    fn params(&self) -> Result<ChainParams> {
        let d = ChainParams::default();
        let p = ChainParams {
            sphere: leidenfrost::material::Sphere {
                diameter: self.diameter,
                mass: self.mass,
                youngs_modulus: self.youngs_modulus,
                ..d.sphere
            },
            masses: self.masses,
            kappa: self.kappa,
            surface_stiffness_factor: self.ks_factor,
            surface_damping: self.beta_s,
            trap_height: self.trap_height,
            build_rate: self.alpha,
            escape_time: self.tau,
            ..d
        };
        p.validate()?;
        Ok(p)
    }
}

/// How the equations are stepped.
#[derive(Args, Clone)]
struct NumericsArgs {
    /// Time stepper: `implicit` (surface penalty solved implicitly; step set by the chain) or
    /// `explicit` (the paper's scheme; step bounded by the stiff surface, ~7e-8 s).
    #[arg(long, value_enum, default_value_t = Stepper::Implicit)]
    stepper: Stepper,
    /// Fixed time step [s]. Left out: the stepper's stability limit and --accuracy choose it.
    /// A step beyond the stability limit is refused (exit 2).
    #[arg(long)]
    dt: Option<f64>,
    /// Accuracy target for the automatic step: steps per bond transit time delta/c [-].
    #[arg(long, default_value_t = DEFAULT_ACCURACY)]
    accuracy: f64,
}

impl NumericsArgs {
    fn numerics(&self) -> Numerics {
        Numerics {
            stepper: self.stepper,
            dt: self.dt,
            accuracy: self.accuracy,
        }
    }
}

#[derive(Args)]
struct ImpactArgs {
    /// Drop height H [m]: the chain touches the plate at sqrt(2 g H).
    #[arg(long, default_value_t = 0.035)]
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
    /// Write a trace (t, gap, pressure, area, centre height and velocity, plate force) as CSV.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Sampling interval of the trace [s].
    #[arg(long, default_value_t = 2e-6)]
    trace_interval: f64,
    /// Draw Fig. 4c (gap vs time during contact, power spectrum inset) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct SweepArgs {
    /// Lowest drop height [m].
    #[arg(long, default_value_t = 0.002)]
    from: f64,
    /// Highest drop height [m].
    #[arg(long, default_value_t = 0.1)]
    to: f64,
    /// Number of drop heights, log-spaced.
    #[arg(long, default_value_t = 40)]
    points: usize,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Write the curves as CSV.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw Fig. 4d to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct CalibrateArgs {
    /// Smallest kappa tried [N].
    #[arg(long, default_value_t = 0.2)]
    kappa_from: f64,
    /// Largest kappa tried [N].
    #[arg(long, default_value_t = 1.6)]
    kappa_to: f64,
    /// Number of kappas tried (evenly spaced).
    #[arg(long, default_value_t = 15)]
    kappas: usize,
    /// Number of drop heights from 0.4 mm to 20 cm (log-spaced).
    #[arg(long, default_value_t = 12)]
    heights: usize,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Draw Supp. Fig. 5b-c to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ConvergeArgs {
    /// Drop height [m].
    #[arg(long, default_value_t = 0.035)]
    height: f64,
    /// Numbers of masses to compare.
    #[arg(long, value_delimiter = ',', default_value = "11,21,51,101,201,401")]
    ns: Vec<usize>,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Draw Supp. Fig. 6c-d to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct TradeoffArgs {
    /// Drop height [m].
    #[arg(long, default_value_t = 0.035)]
    height: f64,
    #[command(flatten)]
    model: ModelArgs,
    /// Draw relative error vs wall time to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the rows as CSV.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Impact(a) => impact(a),
        Command::Sweep(a) => sweep(a),
        Command::CalibrateKappa(a) => calibrate(a),
        Command::Converge(a) => converge(a),
        Command::Tradeoff(a) => tradeoff(a),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn print(json: bool, value: serde_json::Value, text: impl FnOnce() -> String) {
    if json {
        println!("{value}");
    } else {
        println!("{}", text());
    }
}

fn impact(a: ImpactArgs) -> Result<()> {
    let mut cfg = ImpactConfig::new(a.height, !a.cold);
    cfg.params = a.model.params()?;
    let num = a.numerics.numerics();
    cfg.stepper = num.stepper;
    cfg.dt = num.dt;
    cfg.accuracy = num.accuracy;
    let wants_trace = a.trace.is_some() || a.plot.is_some();
    if wants_trace {
        leidenfrost::error::check_range("trace_interval", a.trace_interval, 1e-9, 1.0)?;
        cfg.trace_interval = Some(a.trace_interval);
    }
    let imp = run_impact(&cfg)?;
    if let Some(path) = &a.trace {
        write_csv(path, &imp.trace)?;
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
            cfg.params.masses
        );
        write_atomic(path, |tmp| plot::fig4c(tmp, &t, &gap, &f, &p, &title))?;
    }
    let r = &imp.result;
    print(
        a.json,
        serde_json::to_value(r).expect("result serialises"),
        || {
            format!(
                "{} impact from H = {:.4} m (N = {}, {} stepper, dt = {:.3e} s, {} steps, {:.3} s wall)\n\
             rebound height  {:.5} m   energy change {:+.3e} J\n\
             contact time    {:.3e} s  impulse {:.4e} N s  mean force {:.4} N  peak force {:.4} N\n\
             max gap         {:.1} um  gap cycles {}  gap frequency {}",
                if r.hot { "hot" } else { "cold" },
                r.drop_height,
                r.n,
                r.stepper,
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
        },
    );
    Ok(())
}

fn sweep(a: SweepArgs) -> Result<()> {
    let params = a.model.params()?;
    let heights = studies::log_space(a.from, a.to, a.points)?;
    let points = studies::sweep(&params, &a.numerics.numerics(), &heights)?;
    let eq = studies::equilibrium_height(&points);
    let crossings = studies::crossings(&points);
    if let Some(path) = &a.out {
        write_csv(path, &points)?;
    }
    if let Some(path) = &a.plot {
        write_atomic(path, |tmp| plot::fig4d(tmp, &points, eq))?;
    }
    let value = json!({ "points": points, "equilibrium_height": eq, "crossings": crossings });
    print(a.json, value, || {
        let mut s =
            String::from("drop_height_m  rebound_cold_m  rebound_hot_m  loss_uJ  injection_uJ\n");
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
    });
    Ok(())
}

fn calibrate(a: CalibrateArgs) -> Result<()> {
    let params = a.model.params()?;
    if a.kappas < 2 || !(a.kappa_from > 0.0 && a.kappa_to > a.kappa_from) {
        return Err(Error::invalid(
            "kappa-from/kappa-to/kappas",
            format!("{}..{} x{}", a.kappa_from, a.kappa_to, a.kappas),
            "0 < kappa-from < kappa-to, kappas >= 2",
        ));
    }
    let kappas: Vec<f64> = (0..a.kappas)
        .map(|i| a.kappa_from + (a.kappa_to - a.kappa_from) * i as f64 / (a.kappas - 1) as f64)
        .collect();
    let heights = studies::log_space(4e-4, 0.2, a.heights)?;
    let points = studies::calibrate_kappa(&params, &a.numerics.numerics(), &kappas, &heights)?;
    let best = studies::best_kappa(&points);
    let hertz: Vec<f64> = heights
        .iter()
        .map(|&h| params.sphere.hertz_mean_force(h))
        .collect();
    if let Some(path) = &a.plot {
        write_atomic(path, |tmp| {
            plot::supp_fig5(tmp, &points, &heights, &hertz, best)
        })?;
    }
    let value = json!({
        "best_kappa": best,
        "heights": heights,
        "hertz_mean_force": hertz,
        "curve": points,
    });
    print(a.json, value, || {
        let mut s = String::from("kappa_N  residual_N2  max_rel_error\n");
        for p in &points {
            s += &format!(
                "{:.3}  {:.4e}  {:.3}\n",
                p.kappa, p.residual, p.max_relative_error
            );
        }
        s + &format!("best kappa {best:.3?} N")
    });
    Ok(())
}

fn converge(a: ConvergeArgs) -> Result<()> {
    let params = a.model.params()?;
    let points = studies::converge(&params, &a.numerics.numerics(), &a.ns, a.height)?;
    if let Some(path) = &a.plot {
        write_atomic(path, |tmp| plot::supp_fig6(tmp, &points))?;
    }
    let value = json!({ "drop_height": a.height, "points": points });
    print(a.json, value, || {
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
    });
    Ok(())
}

fn tradeoff(a: TradeoffArgs) -> Result<()> {
    let params = a.model.params()?;
    let mut settings = vec![(Stepper::Implicit, 201, None)];
    for dt in [2e-8, 3e-8, 5e-8] {
        settings.push((Stepper::Explicit, 201, Some(dt)));
    }
    for dt in [1e-7, 3e-7, 1e-6, 3e-6, 1e-5] {
        settings.push((Stepper::Implicit, 201, Some(dt)));
    }
    for n in [51, 101, 401] {
        settings.push((Stepper::Implicit, n, None));
    }
    let (rows, refused) = studies::tradeoff(&params, a.height, &settings)?;
    if let Some(path) = &a.out {
        write_csv(path, &rows)?;
    }
    if let Some(path) = &a.plot {
        write_atomic(path, |tmp| plot::tradeoff(tmp, &rows))?;
    }
    let default = rows.iter().find(|r| r.automatic && r.n == 201);
    let value = json!({
        "drop_height": a.height,
        "reference": { "stepper": "explicit", "dt": studies::REFERENCE_DT, "n": 201 },
        "rows": rows,
        "default_speedup": default.map(|r| r.speedup),
        "default_rebound_error": default.map(|r| r.rebound_error),
        "refused": refused,
    });
    print(a.json, value, || {
        let mut s = String::from(
            "stepper   N    dt_s      wall_s    steps     rebound_err  injection_err  speedup\n",
        );
        for r in &rows {
            s += &format!(
                "{:9} {:4} {:.2e}  {:.3e} {:9} {:.2e}     {:.2e}       {:.1}{}\n",
                r.stepper,
                r.n,
                r.dt,
                r.wall_seconds,
                r.steps,
                r.rebound_error,
                r.injection_error,
                r.speedup,
                if r.automatic { "  (automatic dt)" } else { "" }
            );
        }
        for r in &refused {
            s += &format!(
                "{:9} {:4} {:.2e}  refused: {}\n",
                r.stepper,
                r.n,
                r.dt.unwrap_or(f64::NAN),
                r.reason
            );
        }
        s
    });
    Ok(())
}
