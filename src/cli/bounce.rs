//! Bounce sequences and the experiments' analysis: bounce, analyze.

use super::shared::{JsonFlag, YesFlag};
use super::{ModelArgs, NumericsArgs, names, print, refuse_given};
use clap::{ArgMatches, Args};
use leidenfrost::analysis::experiment::{self as ex, DEFAULT_BINS_PER_DECADE};
use leidenfrost::bounce::{
    BounceConfig, DEFAULT_REST_HEIGHT, Experiment, Fluctuations, Sequence, Stop, TrajectoryRow,
    run_sequence,
};
use leidenfrost::error::{Error, Result, check_range};
use leidenfrost::material::{STANDARD_GRAVITY, Sphere};
use leidenfrost::output::files::Outputs;
use leidenfrost::output::{audio, plot};
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct BounceArgs {
    /// Run one of the paper's experiments: sets --height, --hot/--cold and --bounces.
    /// fig1d: cold, from 6 cm, until the sphere comes to rest (at most 300 bounces); fig1e:
    /// hot, from 6 cm, 100 bounces; fig1f: hot, from 2 mm, 100 bounces (the climb).
    #[arg(long, value_parser = names::<Experiment>(&Experiment::NAMES),
          conflicts_with_all = ["height", "hot", "cold", "bounces", "duration"])]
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
    #[arg(long, default_value_t = DEFAULT_REST_HEIGHT)]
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
    /// Seed of the fluctuations, with --fluctuations.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Boil off this mass per hot impact [kg]; the flag alone means the paper's 1.5e-7 kg.
    /// Diameter follows at constant density, kappa as d^2 (constant sound speed).
    #[arg(long, num_args = 0..=1, default_missing_value = leidenfrost::bounce::PAPER_MASS_LOSS_ARG)]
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
    /// Sampling interval of the trajectory [s], with --trajectory.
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
    #[command(flatten)]
    yes: YesFlag,
    #[command(flatten)]
    json: JsonFlag,
}

pub fn bounce(a: BounceArgs, m: &ArgMatches) -> Result<()> {
    check_bounce_flags(&a, m)?;
    let mut out = Outputs::new();
    for (flag, p) in [
        ("--out", &a.out),
        ("--trajectory", &a.trajectory),
        ("--plot", &a.plot),
        ("--mass-plot", &a.mass_plot),
        ("--audio", &a.audio),
    ] {
        if let Some(p) = p {
            out.check(flag, p)?;
        }
    }
    let cfg = bounce_config(&a, m)?;
    // Impacts run one after the other; a flight at the steady height is ~0.16 s.
    let impacts = match cfg.stop {
        Stop::Bounces(n) => n as f64,
        Stop::Duration(d) => d.max(0.0) * 16.0,
    };
    // Each at about the steady height's speed (1 m/s bounds the hot plate's), one core.
    super::confirm(
        "--bounces/--duration",
        impacts * leidenfrost::world::cost::impact(&cfg.params, &cfg.numerics, 1.0),
        a.yes.yes,
    )?;
    let seq = run_sequence(&cfg)?;
    write_bounce_files(&a, &cfg, &seq, &mut out)?;
    out.commit()?;
    let value = serde_json::to_value(&seq).expect("sequence serialises");
    print(a.json.json, value, || bounce_table(&seq))?;
    Ok(())
}

/// Refuses flags that would do nothing with the others given.
fn check_bounce_flags(a: &BounceArgs, m: &ArgMatches) -> Result<()> {
    refuse_given(
        m,
        &["youngs_modulus"],
        "Young's modulus enters Hertz's formulas only, which a bounce sequence does not use",
    )?;
    if !a.fluctuations {
        refuse_given(
            m,
            &["trap_height_spread", "alpha_spread", "seed"],
            "they set the fluctuations, which --fluctuations turns on",
        )?;
    }
    if a.trajectory.is_none() {
        refuse_given(
            m,
            &["trajectory_interval"],
            "there is no --trajectory to sample",
        )?;
    }
    if let (Some(p), None) = (&a.mass_plot, a.mass_loss) {
        return Err(Error::invalid(
            "--mass-plot",
            p.display(),
            "given with --mass-loss (without it the mass never changes)",
        ));
    }
    Ok(())
}

/// The sequence's configuration: an experiment's, or the flags' drop and stop, with the
/// flags' model, numerics, fluctuations and samplings.
fn bounce_config(a: &BounceArgs, m: &ArgMatches) -> Result<BounceConfig> {
    let mut cfg = match a.experiment {
        Some(e) => e.config(),
        None => BounceConfig {
            stop: match (a.bounces, a.duration) {
                (_, Some(d)) => Stop::Duration(d),
                (Some(n), None) => Stop::Bounces(n),
                (None, None) => Stop::Bounces(40),
            },
            ..BounceConfig::new(a.height, !a.cold)
        },
    };
    cfg.params = a.model.params()?;
    cfg.numerics = a.numerics.numerics(m)?;
    cfg.rest_height = a.rest_height;
    cfg.fluctuations = a.fluctuations.then_some(Fluctuations {
        trap_height_spread: a.trap_height_spread,
        alpha_spread: a.alpha_spread,
        seed: a.seed,
    });
    cfg.mass_loss = a.mass_loss;
    if a.trajectory.is_some() {
        check_range("--trajectory-interval", a.trajectory_interval, 1e-7, 1.0)?;
        cfg.trajectory_interval = Some(a.trajectory_interval);
    }
    if a.audio.is_some() {
        cfg.gap_interval = Some(1.0 / audio::SAMPLE_RATE as f64);
    }
    Ok(cfg)
}

/// Writes the tables, plots and sound asked for (into `out`, committed by the caller).
fn write_bounce_files(
    a: &BounceArgs,
    cfg: &BounceConfig,
    seq: &Sequence,
    out: &mut Outputs,
) -> Result<()> {
    if let Some(path) = &a.out {
        out.csv(path, &seq.bounces)?;
    }
    if let Some(path) = &a.trajectory {
        out.csv(path, &seq.trajectory)?;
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
        out.write(path, |tmp| {
            plot::bounce_heights(tmp, &[(label.as_str(), heights.clone())], "bounce heights")
        })?;
    }
    if let Some(path) = &a.mass_plot {
        let (t, mass): (Vec<f64>, Vec<f64>) = seq.bounces.iter().map(|b| (b.t_in, b.mass)).unzip();
        out.write(path, |tmp| plot::mass_loss(tmp, &t, &mass))?;
    }
    if let Some(path) = &a.audio {
        let total = seq.bounces.last().map_or(0.0, |b| b.t_out);
        out.write(path, |tmp| audio::write_screech(tmp, &seq.gaps, total))?;
    }
    Ok(())
}

/// The text output: one line per bounce, then how the sequence ended.
fn bounce_table(seq: &Sequence) -> String {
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
}

/// Most rows `analyze --trajectory` writes (about 300 MB of CSV).
const MAX_TRAJECTORY_ROWS: f64 = 1e7;

#[derive(Args)]
pub struct AnalyzeArgs {
    /// Contact intervals to analyse: CSV with columns t_in, t_out [s], sorted, not overlapping.
    /// Several files (one sequence each, e.g. an ensemble of drops) may follow the flag.
    #[arg(long, num_args = 1.., required = true)]
    contacts: Vec<PathBuf>,
    /// Contact intervals of cold sequences, for the restitution curve eps(H); with them, the
    /// --contacts files are taken as hot and their energy injection computed (eq. 3).
    #[arg(long, num_args = 1..)]
    cold_reference: Vec<PathBuf>,
    /// Sphere mass M [kg], for energies (with --cold-reference).
    #[arg(long, default_value_t = Sphere::default().mass)]
    mass: f64,
    /// Gravitational acceleration g [m/s^2] of eq. 2's flights.
    #[arg(long, default_value_t = STANDARD_GRAVITY)]
    gravity: f64,
    /// Logarithmic bins per decade of drop height for eps(H) and the binned injection (with
    /// --cold-reference).
    #[arg(long, default_value_t = DEFAULT_BINS_PER_DECADE)]
    bins_per_decade: f64,
    /// Write the trajectory from eq. 2 (t, height) as CSV.
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// Sampling interval of the trajectory [s], with --trajectory.
    #[arg(long, default_value_t = 1e-3)]
    trajectory_interval: f64,
    /// Draw Fig. 2c (loss and injection vs drop height, their intersection) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    #[command(flatten)]
    json: JsonFlag,
}

pub fn analyze(a: AnalyzeArgs, m: &ArgMatches) -> Result<()> {
    check_analyze_flags(&a, m)?;
    let mut out = Outputs::with_inputs(
        a.contacts
            .iter()
            .chain(&a.cold_reference)
            .map(PathBuf::as_path),
    );
    if let Some(p) = &a.trajectory {
        out.check("--trajectory", p)?;
    }
    if let Some(p) = &a.plot {
        out.check("--plot", p)?;
    }
    let g = a.gravity;
    leidenfrost::chain::check_gravity(g)?;
    check_range("--mass", a.mass, 1e-9, 1e3)?;
    check_range("--bins-per-decade", a.bins_per_decade, 0.5, 100.0)?;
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
        write_trajectory(&a, &sequences, path, &mut out)?;
    }
    let mut value = json!({ "contacts": n_contacts, "flights": flights });
    let mut summary = format!(
        "{} contacts in {} file(s); rebound heights [m]: {:.4?}",
        n_contacts,
        sequences.len(),
        heights
    );
    if !a.cold_reference.is_empty() {
        summary += &against_cold_reference(&a, &heights, &mut value, &mut out)?;
    }
    out.commit()?;
    print(a.json.json, value, || summary)?;
    Ok(())
}

/// Refuses flags that would do nothing with the others given.
fn check_analyze_flags(a: &AnalyzeArgs, m: &ArgMatches) -> Result<()> {
    if a.cold_reference.is_empty() {
        refuse_given(
            m,
            &["mass", "bins_per_decade"],
            "they enter the restitution curve and the energies, which need --cold-reference",
        )?;
        if let Some(p) = &a.plot {
            return Err(Error::invalid(
                "--plot",
                p.display(),
                "given with --cold-reference (Fig. 2c needs a cold reference for the loss curve)",
            ));
        }
    }
    if a.trajectory.is_none() {
        refuse_given(
            m,
            &["trajectory_interval"],
            "there is no --trajectory to sample",
        )?;
    }
    Ok(())
}

/// Writes the trajectory of eq. 2 between the contacts of the one contact file to `path`.
fn write_trajectory(
    a: &AnalyzeArgs,
    sequences: &[Vec<ex::Contact>],
    path: &Path,
    out: &mut Outputs,
) -> Result<()> {
    let g = a.gravity;
    check_range("--trajectory-interval", a.trajectory_interval, 1e-7, 1.0)?;
    if sequences.len() > 1 {
        return Err(Error::invalid(
            "--trajectory",
            format!("{} contact files", sequences.len()),
            "one contact file",
        ));
    }
    let contacts = &sequences[0];
    let span = contacts[contacts.len() - 1].t_out - contacts[0].t_in;
    if span / a.trajectory_interval > MAX_TRAJECTORY_ROWS {
        return Err(Error::invalid(
            "--trajectory-interval",
            a.trajectory_interval,
            &format!(
                "at least {:e} s: the contacts span {span:e} s, and a trajectory is at most \
                 {MAX_TRAJECTORY_ROWS:e} rows",
                span / MAX_TRAJECTORY_ROWS
            ),
        ));
    }
    let rows: Vec<TrajectoryRow> = ex::trajectory(&sequences[0], g, a.trajectory_interval)
        .into_iter()
        .map(|(t, height)| TrajectoryRow { t, height })
        .collect();
    out.csv(path, &rows)?;
    Ok(())
}

/// The hot sequences (rebound `heights` [m]) against the cold reference: the restitution
/// curve, the energy injection, binned, and where it meets the loss; added to `value`, drawn
/// to --plot, and returned as the text summary's lines.
fn against_cold_reference(
    a: &AnalyzeArgs,
    heights: &[Vec<f64>],
    value: &mut serde_json::Value,
    out: &mut Outputs,
) -> Result<String> {
    let g = a.gravity;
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
        let loss = curve.loss_curve(lo, hi, 40, a.mass, g)?;
        let inj: Vec<(f64, f64)> = points
            .iter()
            .map(|p| (p.drop_height, p.energy_injection))
            .collect();
        out.write(path, |tmp| plot::fig2c(tmp, &loss, &inj, &binned, cross))?;
    }
    let summary = format!(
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
    Ok(summary)
}
