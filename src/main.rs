//! `leidenfrost`: the command line. Parses, calls the library, prints.

use clap::{Args, Parser, Subcommand};
use leidenfrost::chain::{ChainParams, DEFAULT_ACCURACY, Stepper, run_impact};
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
    /// Run a many-sphere scene (Fig. 1a): rapier world with the chain model per contact.
    Run(RunArgs),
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
    /// One sphere's bounce sequence (Fig. 1d-f, 2a-b): impacts joined by ballistic flights.
    Bounce(BounceArgs),
    /// The experiments' analysis of contact intervals (t_in, t_out): heights, restitution,
    /// energy injection (Supp. Text eqs. 2-3, Fig. 2c, Supp. Fig. 4).
    Analyze(AnalyzeArgs),
    /// Find the build-up rate alpha that puts the equilibrium at a measured steady height.
    CalibrateAlpha(CalibrateAlphaArgs),
}

/// The chain model's parameters (defaults: the paper's).
#[derive(Args, Clone)]
struct ModelArgs {
    /// Number of masses N in the chain [-].
    #[arg(long = "n", default_value_t = ChainParams::default().masses)]
    masses: usize,
    /// Neo-Hookean spring constant kappa [N].
    #[arg(long, default_value_t = ChainParams::default().kappa)]
    kappa: f64,
    /// Pressure build-up rate alpha [Pa/s].
    #[arg(long, default_value_t = ChainParams::default().build_rate)]
    alpha: f64,
    /// Pressure escape time tau [s].
    #[arg(long, default_value_t = ChainParams::default().escape_time)]
    tau: f64,
    /// Trap height l* [m].
    #[arg(long, default_value_t = ChainParams::default().trap_height)]
    trap_height: f64,
    /// Surface stiffness k_s as a multiple of kappa/delta [-].
    #[arg(long, default_value_t = ChainParams::default().surface_stiffness_factor)]
    ks_factor: f64,
    /// Surface damping beta_s [N s/m].
    #[arg(long, default_value_t = ChainParams::default().surface_damping)]
    beta_s: f64,
    /// Sphere diameter d [m].
    #[arg(long, default_value_t = ChainParams::default().sphere.diameter)]
    diameter: f64,
    /// Sphere mass M [kg].
    #[arg(long, default_value_t = ChainParams::default().sphere.mass)]
    mass: f64,
    /// Young's modulus Y [Pa] (enters Hertz's formulas only).
    #[arg(long, default_value_t = ChainParams::default().sphere.youngs_modulus)]
    youngs_modulus: f64,
}

impl ModelArgs {
    fn params(&self) -> Result<ChainParams> {
        // The scene's [model] table names the same parameters: one mapping to ChainParams.
        let model = leidenfrost::world::scene::Model {
            n: self.masses,
            kappa: self.kappa,
            alpha: self.alpha,
            tau: self.tau,
            trap_height: self.trap_height,
            ks_factor: self.ks_factor,
            beta_s: self.beta_s,
            ..Default::default()
        };
        let sphere = leidenfrost::material::Sphere {
            diameter: self.diameter,
            mass: self.mass,
            youngs_modulus: self.youngs_modulus,
            ..Default::default()
        };
        let p = model.chain_params(&sphere);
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
struct RunArgs {
    /// Scene file (TOML; see scenes/README.md for the schema).
    scene: PathBuf,
    /// Simulated time [s] (overrides the scene's `duration`).
    #[arg(long)]
    duration: Option<f64>,
    /// Normal-response model: `chain` (live chain model), `map` (the chain's response
    /// tabulated over impact speed, cached on disk), `restitution` (constant coefficient),
    /// `auto` (map, with the live chain for spheres whose gap is recorded). Overrides the scene.
    #[arg(long, value_enum)]
    fidelity: Option<leidenfrost::world::scene::Fidelity>,
    /// Write a rerun recording of the whole run (.rrd).
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// Write the tracks (t, id, x, y, z, vx, vy, vz) as CSV.
    #[arg(long)]
    tracks: Option<PathBuf>,
    /// Write the impacts (t, id, v_in, v_out, energy_change, contact_time, mass) as CSV.
    #[arg(long)]
    impacts: Option<PathBuf>,
    /// Draw the top-down tracks of the last 0.42 s (Fig. 1a) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Worker threads for the contacts (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Ignore the output paths written in the scene file.
    #[arg(long)]
    no_scene_outputs: bool,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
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
    /// Draw Supp. Fig. 3c-d (peak force and contact time vs drop height beside Hertz's eqs. 4
    /// and 5) to this PNG.
    #[arg(long)]
    hertz_plot: Option<PathBuf>,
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

/// The paper's bounce experiments (Fig. 1d-f).
#[derive(Clone, Copy, clap::ValueEnum)]
enum Experiment {
    /// Fig. 1d: cold plate, from 6 cm, until the sphere comes to rest (at most 300 bounces).
    Fig1d,
    /// Fig. 1e: hot plate, from 6 cm, 100 bounces.
    Fig1e,
    /// Fig. 1f: hot plate, from 2 mm, 100 bounces (the climb).
    Fig1f,
}

#[derive(Args)]
struct BounceArgs {
    /// Run one of the paper's experiments: sets --height, --hot/--cold and --bounces.
    #[arg(long, value_enum, conflicts_with_all = ["height", "hot", "cold", "bounces", "duration"])]
    experiment: Option<Experiment>,
    /// Release height of the sphere's bottom above the plate, from rest [m].
    #[arg(long, default_value_t = 0.06)]
    height: f64,
    /// Hot plate (the default).
    #[arg(long, conflicts_with = "cold")]
    hot: bool,
    /// Cold plate.
    #[arg(long)]
    cold: bool,
    /// Stop after this many impacts (default 40 unless --duration is given).
    #[arg(long, conflicts_with = "duration")]
    bounces: Option<usize>,
    /// Stop once the next impact would start after this time since release [s].
    #[arg(long)]
    duration: Option<f64>,
    /// Rebound height below which the sphere has come to rest [m].
    #[arg(long, default_value_t = leidenfrost::bounce::DEFAULT_REST_HEIGHT)]
    rest_height: f64,
    /// Vary l* and alpha randomly from impact to impact (normal, truncated at zero).
    #[arg(long)]
    fluctuations: bool,
    /// Relative standard deviation of l* per impact, with --fluctuations [-].
    #[arg(long, default_value_t = 0.2)]
    trap_height_spread: f64,
    /// Relative standard deviation of alpha per impact, with --fluctuations [-].
    #[arg(long, default_value_t = 0.2)]
    alpha_spread: f64,
    /// Seed of the fluctuations.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Boil off this mass per hot impact [kg]; the flag alone means the paper's 1.5e-7 kg.
    /// Diameter follows at constant density, kappa as d^2 (constant sound speed).
    #[arg(long, num_args = 0..=1, default_missing_value = "1.5e-7")]
    mass_loss: Option<f64>,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Write the bounces as CSV (columns t_in, t_out, ... feed `analyze` directly).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the trajectory (t, height of the sphere's bottom) as CSV.
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// Sampling interval of the trajectory [s].
    #[arg(long, default_value_t = 1e-3)]
    trajectory_interval: f64,
    /// Draw rebound height vs bounce number (Fig. 1d-f) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Draw the sphere's mass against time (Fig. 2d) to this PNG (with --mass-loss).
    #[arg(long)]
    mass_plot: Option<PathBuf>,
    /// Write a 44.1 kHz WAV of the screech synthesised from the gap motion (silence in flight).
    #[arg(long)]
    audio: Option<PathBuf>,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct AnalyzeArgs {
    /// Contact intervals to analyse: CSV with columns t_in, t_out [s], sorted, not overlapping.
    /// Several files (one sequence each, e.g. an ensemble of drops) may follow the flag.
    #[arg(long, num_args = 1.., required = true)]
    contacts: Vec<PathBuf>,
    /// Contact intervals of cold sequences, for the restitution curve eps(H); with them, the
    /// --contacts files are taken as hot and their energy injection computed (eq. 3).
    #[arg(long, num_args = 1..)]
    cold_reference: Vec<PathBuf>,
    /// Sphere mass M [kg], for energies.
    #[arg(long, default_value_t = 1.75e-3)]
    mass: f64,
    /// Logarithmic bins per decade of drop height for eps(H) and the binned injection.
    #[arg(long, default_value_t = 8.0)]
    bins_per_decade: f64,
    /// Write the trajectory from eq. 2 (t, height) as CSV.
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// Sampling interval of the trajectory [s].
    #[arg(long, default_value_t = 1e-3)]
    trajectory_interval: f64,
    /// Draw Fig. 2c (loss and injection vs drop height, their intersection) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct CalibrateAlphaArgs {
    /// Measured steady bounce height to reproduce [m] (the paper's experiments: 0.035).
    #[arg(long, default_value_t = 0.035)]
    steady_height: f64,
    /// Heights within this distance of the target count as the same answer [m].
    #[arg(long, default_value_t = 1e-3)]
    tolerance: f64,
    /// Smallest alpha searched [Pa/s].
    #[arg(long, default_value_t = 1e7)]
    alpha_from: f64,
    /// Largest alpha searched [Pa/s].
    #[arg(long, default_value_t = 1e10)]
    alpha_to: f64,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    /// Print one JSON object (SI units) instead of text.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    leidenfrost::progress::enable();
    let outcome = match cli.command {
        Command::Run(a) => run_scene(a),
        Command::Impact(a) => impact(a),
        Command::Sweep(a) => sweep(a),
        Command::CalibrateKappa(a) => calibrate(a),
        Command::Converge(a) => converge(a),
        Command::Tradeoff(a) => tradeoff(a),
        Command::Bounce(a) => bounce(a),
        Command::Analyze(a) => analyze(a),
        Command::CalibrateAlpha(a) => calibrate_alpha(a),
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
    let mut cfg = a
        .numerics
        .numerics()
        .impact_config(&a.model.params()?, a.height, !a.cold);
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
    if let Some(path) = &a.hertz_plot {
        let col = |f: fn(&studies::SweepPoint) -> f64| points.iter().map(f).collect::<Vec<f64>>();
        write_atomic(path, |tmp| {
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

fn bounce(a: BounceArgs) -> Result<()> {
    use leidenfrost::bounce::{BounceConfig, Fluctuations, Stop, run_sequence};
    let (height, hot, stop) = match a.experiment {
        Some(Experiment::Fig1d) => (0.06, false, Stop::Bounces(300)),
        Some(Experiment::Fig1e) => (0.06, true, Stop::Bounces(100)),
        Some(Experiment::Fig1f) => (0.002, true, Stop::Bounces(100)),
        None => (
            a.height,
            !a.cold,
            match (a.bounces, a.duration) {
                (_, Some(d)) => Stop::Duration(d),
                (Some(n), None) => Stop::Bounces(n),
                (None, None) => Stop::Bounces(40),
            },
        ),
    };
    let mut cfg = BounceConfig::new(height, hot);
    cfg.params = a.model.params()?;
    cfg.numerics = a.numerics.numerics();
    cfg.stop = stop;
    cfg.rest_height = a.rest_height;
    cfg.fluctuations = a.fluctuations.then_some(Fluctuations {
        trap_height_spread: a.trap_height_spread,
        build_rate_spread: a.alpha_spread,
        seed: a.seed,
    });
    cfg.mass_loss = a.mass_loss;
    if a.trajectory.is_some() {
        leidenfrost::error::check_range("trajectory_interval", a.trajectory_interval, 1e-7, 1.0)?;
        cfg.trajectory_interval = Some(a.trajectory_interval);
    }
    if a.audio.is_some() {
        cfg.gap_interval = Some(1.0 / leidenfrost::output::audio::SAMPLE_RATE as f64);
    }
    let seq = run_sequence(&cfg)?;
    if let Some(path) = &a.out {
        write_csv(path, &seq.bounces)?;
    }
    if let Some(path) = &a.trajectory {
        write_csv(path, &seq.trajectory)?;
    }
    if let Some(path) = &a.plot {
        let label = format!(
            "{}, {:.1} cm",
            if cfg.hot { "hot" } else { "cold" },
            cfg.drop_height * 100.0
        );
        let heights: Vec<f64> = std::iter::once(cfg.drop_height)
            .chain(seq.bounces.iter().map(|b| b.rebound_height))
            .collect();
        write_atomic(path, |tmp| {
            plot::bounce_heights(tmp, &[(label.as_str(), heights.clone())], "bounce heights")
        })?;
    }
    if let Some(path) = &a.mass_plot {
        let (t, m): (Vec<f64>, Vec<f64>) = seq.bounces.iter().map(|b| (b.t_in, b.mass)).unzip();
        write_atomic(path, |tmp| plot::mass_loss(tmp, &t, &m))?;
    }
    if let Some(path) = &a.audio {
        let total = seq.bounces.last().map_or(0.0, |b| b.t_out);
        write_atomic(path, |tmp| {
            leidenfrost::output::audio::write_screech(tmp, &seq.gaps, total)
        })?;
    }
    let value = serde_json::to_value(&seq).expect("sequence serialises");
    print(a.json, value, || {
        let mut s = String::from("n  t_in_s  drop_m  rebound_m  energy_uJ  contact_ms  mass_g\n");
        for b in &seq.bounces {
            s += &format!(
                "{}  {:.4}  {:.5}  {:.5}  {:+.1}  {:.2}  {:.4}\n",
                b.index,
                b.t_in,
                b.drop_height,
                b.rebound_height,
                b.energy_change * 1e6,
                b.contact_time * 1e3,
                b.mass * 1e3
            );
        }
        s + &match (seq.came_to_rest, seq.steady_height) {
            (true, _) => "the sphere came to rest".to_string(),
            (false, Some(h)) => format!("steady height {h:.4} m (mean of the last ten)"),
            (false, None) => "fewer than ten bounces: no steady height".to_string(),
        }
    });
    Ok(())
}

fn analyze(a: AnalyzeArgs) -> Result<()> {
    use leidenfrost::analysis::experiment as ex;
    let g = leidenfrost::material::G;
    leidenfrost::error::check_range("mass", a.mass, 1e-9, 1e3)?;
    leidenfrost::error::check_range("bins_per_decade", a.bins_per_decade, 0.5, 100.0)?;
    let sequences: Vec<Vec<ex::Contact>> = a
        .contacts
        .iter()
        .map(|p| ex::read_contacts(p))
        .collect::<Result<_>>()?;
    let flights: Vec<Vec<ex::Flight>> = sequences.iter().map(|c| ex::flights(c, g)).collect();
    let heights: Vec<Vec<f64>> = flights
        .iter()
        .map(|f| f.iter().map(|f| f.height).collect())
        .collect();
    let n_contacts: usize = sequences.iter().map(Vec::len).sum();
    if let Some(path) = &a.trajectory {
        leidenfrost::error::check_range("trajectory_interval", a.trajectory_interval, 1e-7, 1.0)?;
        if sequences.len() > 1 {
            return Err(Error::invalid(
                "trajectory",
                format!("{} contact files", sequences.len()),
                "one contact file",
            ));
        }
        let rows: Vec<leidenfrost::bounce::TrajectoryRow> =
            ex::trajectory(&sequences[0], g, a.trajectory_interval)
                .into_iter()
                .map(|(t, height)| leidenfrost::bounce::TrajectoryRow { t, height })
                .collect();
        write_csv(path, &rows)?;
    }
    let mut value = json!({ "contacts": n_contacts, "flights": flights });
    let mut summary = format!(
        "{} contacts in {} file(s); rebound heights [m]: {:.4?}",
        n_contacts,
        sequences.len(),
        heights
    );
    if !a.cold_reference.is_empty() {
        let cold: Vec<Vec<f64>> = a
            .cold_reference
            .iter()
            .map(|p| Ok(ex::flight_heights(&ex::read_contacts(p)?, g)))
            .collect::<Result<_>>()?;
        let cold_refs: Vec<&[f64]> = cold.iter().map(Vec::as_slice).collect();
        let curve = ex::RestitutionCurve::from_sequences(&cold_refs, a.bins_per_decade)?;
        let points: Vec<ex::InjectionPoint> = heights
            .iter()
            .flat_map(|h| ex::energy_injection(h, &curve, a.mass, g))
            .collect();
        let binned = ex::binned_injection(&points, a.bins_per_decade);
        let cross = ex::intersection(&points, &curve, a.mass, g, a.bins_per_decade);
        if let Some(path) = &a.plot {
            let (lo, hi) = points
                .iter()
                .map(|p| p.drop_height)
                .chain(curve.heights.iter().copied())
                .fold((f64::INFINITY, 0.0f64), |(lo, hi), h| {
                    (lo.min(h), hi.max(h))
                });
            let loss: Vec<(f64, f64)> = studies::log_space(lo, hi.max(lo * 1.01), 40)?
                .into_iter()
                .map(|h| (h, a.mass * g * h * (1.0 - curve.eps(h).powi(2))))
                .collect();
            let inj: Vec<(f64, f64)> = points
                .iter()
                .map(|p| (p.drop_height, p.energy_injection))
                .collect();
            write_atomic(path, |tmp| plot::fig2c(tmp, &loss, &inj, &binned, cross))?;
        }
        summary += &format!(
            "\nrestitution curve: H [m] {:.4?}\n                   eps   {:.4?}\nbinned injection [(m, uJ)]: {:.3?}\nintersection of injection and loss: {}",
            curve.heights,
            curve.eps,
            binned
                .iter()
                .map(|(h, e)| (*h, e * 1e6))
                .collect::<Vec<_>>(),
            cross.map_or("none".into(), |h| format!("{h:.4} m"))
        );
        value["restitution"] = serde_json::to_value(&curve).expect("serialises");
        value["injection"] = serde_json::to_value(&points).expect("serialises");
        value["binned_injection"] = json!(binned);
        value["intersection_height"] = json!(cross);
    } else if a.plot.is_some() {
        return Err(Error::invalid(
            "plot",
            "given without --cold-reference",
            "Fig. 2c needs a cold reference for the loss curve",
        ));
    }
    print(a.json, value, || summary);
    Ok(())
}

fn calibrate_alpha(a: CalibrateAlphaArgs) -> Result<()> {
    let params = a.model.params()?;
    let cal = studies::calibrate_alpha(
        &params,
        &a.numerics.numerics(),
        a.steady_height,
        a.tolerance,
        (a.alpha_from, a.alpha_to),
    )?;
    let value = serde_json::to_value(&cal).expect("serialises");
    print(a.json, value, || {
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
    });
    Ok(())
}

/// Trail shown behind each sphere in the recording and the tracks figure [s] (Fig. 1a).
const TRAIL_SECONDS: f64 = 0.42;

fn run_scene(a: RunArgs) -> Result<()> {
    use leidenfrost::output::recording::{PlateView, Recorder, install_interrupt_flag};
    use leidenfrost::world::{scene, sim};
    use std::cell::RefCell;
    use std::rc::Rc;
    let sc = scene::load_scene(&a.scene)?;
    let from_scene = |p: &Option<String>| {
        if a.no_scene_outputs {
            None
        } else {
            p.as_ref().map(PathBuf::from)
        }
    };
    let rrd = a.rrd.clone().or_else(|| from_scene(&sc.output.rrd));
    let tracks_path = a.tracks.clone().or_else(|| from_scene(&sc.output.tracks));
    let impacts_path = a.impacts.clone().or_else(|| from_scene(&sc.output.impacts));
    let plot_path = a.plot.clone().or_else(|| from_scene(&sc.output.plot));
    let threads = a.threads.unwrap_or(0);
    leidenfrost::error::check_range("threads", threads as f64, 0.0, 1024.0)?;
    let n = sc.initial_spheres().len();
    let recorder = match &rrd {
        Some(path) => {
            let view = PlateView {
                dish_radius_of_curvature: match sc.plate.shape {
                    scene::PlateShape::Flat => None,
                    scene::PlateShape::Dish => Some(sc.plate.radius_of_curvature),
                },
                radius: sc.plate.radius,
                rim_height: sc.plate.rim_height,
                hot: sc.plate.hot,
            };
            let radii = vec![sc.sphere.radius(); n];
            Some(Rc::new(RefCell::new(Recorder::create(
                path,
                &view,
                &radii,
                TRAIL_SECONDS,
            )?)))
        }
        None => None,
    };
    let mut opts = sim::RunOptions {
        fidelity: a.fidelity,
        duration: a.duration,
        interrupt: Some(install_interrupt_flag()),
        threads,
        ..Default::default()
    };
    if let Some(rec) = &recorder {
        let (r1, r2, r3) = (rec.clone(), rec.clone(), rec.clone());
        opts.on_frame = Some(Box::new(move |t, c| r1.borrow_mut().frame(t, c)));
        opts.on_impact = Some(Box::new(move |row| {
            r2.borrow_mut().impact(row.t, row.id, row.energy_change)
        }));
        opts.on_chain_trace = Some(Box::new(move |id, s| r3.borrow_mut().chain_trace(id, s)));
    }
    let out = sim::run(&sc, opts);
    // Close the recording whatever happened, so it is complete up to where the run got.
    let closed = recorder.map(|rec| {
        Rc::try_unwrap(rec)
            .map_err(|_| Error::Simulation("recorder still shared".into()))
            .and_then(|r| r.into_inner().finish())
    });
    let out = out?;
    if let Some(c) = closed {
        c?;
    }
    if let Some(path) = &tracks_path {
        write_csv(path, &out.tracks)?;
    }
    if let Some(path) = &impacts_path {
        write_csv(path, &out.impacts)?;
    }
    if let Some(path) = &plot_path {
        let t_end = out.summary.duration;
        let mut per: Vec<(usize, Vec<(f64, f64)>)> = (0..n).map(|i| (i, Vec::new())).collect();
        for row in out.tracks.iter().filter(|r| r.t >= t_end - TRAIL_SECONDS) {
            per[row.id].1.push((row.x, row.y));
        }
        let dish = matches!(sc.plate.shape, scene::PlateShape::Dish);
        let title = format!("tracks of the last {TRAIL_SECONDS} s (t = {t_end:.2} s)");
        write_atomic(path, |tmp| {
            plot::tracks(tmp, &per, sc.plate.radius, dish, &title)
        })?;
    }
    let s = &out.summary;
    print(
        a.json,
        serde_json::to_value(s).expect("summary serialises"),
        || {
            format!(
                "{} spheres, {:.3} s simulated{} in {:.2} s wall ({:.2}x real time), fidelity {:?} \
             (chain/map/restitution spheres: {:?})\n{} impacts, mean bounce height {:.4} m, \
             horizontal speed mean {:.3} m/s, max {:.3} m/s; {} at rest, {} lost",
                s.spheres,
                s.duration,
                if s.interrupted { " (interrupted)" } else { "" },
                s.wall_seconds,
                s.realtime_factor,
                s.fidelity,
                s.levels,
                s.impacts,
                s.mean_bounce_height,
                s.mean_horizontal_speed,
                s.max_horizontal_speed,
                s.resting,
                s.lost
            )
        },
    );
    Ok(())
}
