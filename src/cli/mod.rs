//! The subcommands: clap types, and argument -> library calls. Defaults come from the library
//! (the paper's parameters, the studies' presets); no physics lives here.

mod bounce;
mod ensemble;
mod generate;
mod parts;
pub mod progress;
mod resume;
mod run;
pub mod say;
mod shared;
mod single;
mod tracks;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::parser::ValueSource;
use clap::{ArgMatches, Args, CommandFactory, Parser, Subcommand};
use leidenfrost::chain::{ChainLaw, ChainParams, Numerics};
use leidenfrost::error::{Error, Result};
use leidenfrost::material::Sphere;

/// Simulator of the elastic Leidenfrost effect: hydrogel spheres bouncing on a hot plate
/// (Waitukaitis et al., Nature Physics 13, 1095 (2017)). SI units everywhere. Exit codes: 0
/// success, 1 a failure at run time, 2 bad input; a run stopped by a signal completes its
/// outputs and exits 128 + the signal (130 SIGINT, 143 SIGTERM, 129 SIGHUP); 141 when stdout
/// is a closed pipe.
#[derive(Parser)]
#[command(
    name = "leidenfrost",
    version,
    about,
    long_about = None,
    after_help = "Exit codes: 0 success; 1 a failure at run time; 2 bad input (nothing is run); \
                  130, 143, 129 a run stopped by SIGINT, SIGTERM, SIGHUP (its outputs complete); \
                  141 stdout closed."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Run a many-sphere scene (Fig. 1a): rapier world with the chain model per contact.
    Run(run::RunArgs),
    /// One impact of the chain model (Fig. 4c): gap oscillations, rebound, forces.
    Impact(single::ImpactArgs),
    /// Cold and hot impacts over drop heights (Fig. 4d): energy loss and injection curves.
    Sweep(single::SweepArgs),
    /// Calibrate kappa against Hertz's mean force (Supp. Fig. 5).
    CalibrateKappa(single::CalibrateArgs),
    /// Dependence on the number of masses N (Supp. Fig. 6).
    Converge(single::ConvergeArgs),
    /// Speed-accuracy trade of the steppers on one hot 3.5 cm impact.
    Tradeoff(single::TradeoffArgs),
    /// One sphere's bounce sequence (Fig. 1d-f, 2a-b): impacts joined by ballistic flights.
    Bounce(bounce::BounceArgs),
    /// The experiments' analysis of contact intervals (t_in, t_out): heights, restitution,
    /// energy injection (Supp. Text eqs. 2-3, Fig. 2c, Supp. Fig. 4).
    Analyze(bounce::AnalyzeArgs),
    /// Find the build-up rate alpha that puts the equilibrium at a measured steady height.
    CalibrateAlpha(single::CalibrateAlphaArgs),
    /// Statistics of horizontal tracks (trackpy's CSV or `run --tracks`): MSD, VACF, speeds,
    /// g(r), contacts, wall time; several files side by side.
    Tracks(tracks::TracksArgs),
    /// Render the top-down video a camera would film of a scene (MP4 or PNG frames), with its
    /// ground truth in trackpy's format.
    Render(tracks::RenderArgs),
    /// Fit the lateral kicks (kicks.fraction, kicks.retention) to filmed tracks.
    CalibrateKicks(tracks::CalibrateKicksArgs),
    /// Check a scene's response maps against the live chain where interpolation errs most:
    /// midway between tabulated speeds, and between tabulated masses for ageing spheres.
    MapError(run::MapErrorArgs),
    /// Run an ensemble plan's members (a base scene, the keys to vary, seeds), each into its
    /// own directory, whole or not at all; `--shard K/N` (or a Slurm array task) runs a share,
    /// and complete members are skipped, so a rerun resumes.
    Ensemble(ensemble::EnsembleArgs),
    /// Merge an ensemble directory: one row per member (parameters, run summary, track
    /// statistics) and per-parameter-point means and standard errors over seeds.
    Merge(ensemble::MergeArgs),
    /// Write the command-line reference (Markdown) or man pages, from these definitions.
    Generate(generate::GenerateArgs),
}

/// Runs the parsed command; `m` holds the subcommand's matches (to tell given flags from
/// defaults). This is the one boundary where a library parameter's key becomes the command's
/// flag (see [`name_flags`]).
pub fn dispatch(command: Command, m: &ArgMatches) -> Result<()> {
    let (name, aliases) = command.flag_aliases();
    let result = match command {
        Command::Run(a) => run::run(a, m),
        Command::Impact(a) => single::impact(a, m),
        Command::Sweep(a) => single::sweep(a, m),
        Command::CalibrateKappa(a) => single::calibrate_kappa(a, m),
        Command::Converge(a) => single::converge(a, m),
        Command::Tradeoff(a) => single::tradeoff(a, m),
        Command::Bounce(a) => bounce::bounce(a, m),
        Command::Analyze(a) => bounce::analyze(a, m),
        Command::CalibrateAlpha(a) => single::calibrate_alpha(a, m),
        Command::Tracks(a) => tracks::tracks(a),
        Command::Render(a) => tracks::render(a),
        Command::CalibrateKicks(a) => tracks::calibrate_kicks(a),
        Command::MapError(a) => run::map_error(a),
        Command::Ensemble(a) => ensemble::ensemble(a),
        Command::Merge(a) => ensemble::merge(a),
        Command::Generate(a) => generate::generate(a, self::command()),
    };
    // A failed write names the output, not only its temporary file; a library key is named
    // as the command's flag.
    result
        .map_err(leidenfrost::output::files::name_outputs)
        .map_err(|e| {
            let cmd = Cli::command();
            match cmd.find_subcommand(name) {
                Some(sub) => name_flags(e, sub, aliases),
                None => e,
            }
        })
}

impl Command {
    /// The subcommand's name, and the library keys it takes under another flag's name.
    fn flag_aliases(&self) -> (&'static str, &'static [(&'static str, &'static str)]) {
        match self {
            Command::Run(_) => ("run", &[]),
            Command::Impact(_) => ("impact", &[]),
            Command::Sweep(_) => ("sweep", &[]),
            Command::CalibrateKappa(_) => ("calibrate-kappa", &[]),
            // Each N of --ns is checked as the chain's `n` (--n itself is refused).
            Command::Converge(_) => ("converge", &[("n", "--ns")]),
            Command::Tradeoff(_) => ("tradeoff", &[]),
            Command::Bounce(_) => ("bounce", &[]),
            Command::Analyze(_) => ("analyze", &[]),
            Command::CalibrateAlpha(_) => ("calibrate-alpha", &[]),
            Command::Tracks(_) => ("tracks", &[]),
            Command::Render(_) => ("render", &[]),
            Command::CalibrateKicks(_) => ("calibrate-kicks", &[]),
            Command::MapError(_) => ("map-error", &[]),
            Command::Ensemble(_) => ("ensemble", &[]),
            Command::Merge(_) => ("merge", &[]),
            Command::Generate(_) => ("generate", &[]),
        }
    }
}

/// A library parameter's key ([`Error::InvalidKey`]) named as the flag `cmd` takes it by:
/// an alias of `aliases` (key, flag), else `--key` (`_` written `-`) if `cmd` has that flag;
/// a key that is no flag of the command (a scene's value, an internal check) keeps its name.
pub fn name_flags(e: Error, cmd: &clap::Command, aliases: &[(&str, &str)]) -> Error {
    e.named_key(|key| {
        if let Some((_, flag)) = aliases.iter().find(|(k, _)| *k == key) {
            return flag.to_string();
        }
        let long = key.replace('_', "-");
        if cmd
            .get_arguments()
            .any(|a| a.get_long() == Some(long.as_str()))
        {
            format!("--{long}")
        } else {
            key.to_string()
        }
    })
}

/// The command line as parsed: a numeric flag's value (or a list's, `--ns -1,2`) may start
/// with a hyphen, so `--duration -1` or `--from -1e-3` reaches its range check (and is refused
/// naming the flag) instead of being taken for a flag.
pub fn command() -> clap::Command {
    use clap::builder::ValueParser;
    use clap::value_parser;
    let numeric: Vec<_> = [
        ValueParser::from(value_parser!(f64)),
        ValueParser::from(value_parser!(usize)),
        ValueParser::from(value_parser!(u64)),
        ValueParser::from(value_parser!(u32)),
        ValueParser::from(value_parser!(i64)),
    ]
    .iter()
    .map(ValueParser::type_id)
    .collect();
    Cli::command().mut_subcommands(|s| {
        s.mut_args(|a| {
            let takes_numbers = a.get_value_delimiter().is_some()
                || numeric.contains(&a.get_value_parser().type_id());
            // A flag whose value is optional (`--mass-loss [KG]`) must not take the next flag
            // (`--mass-loss --json`) for its value: a negative value is written
            // `--mass-loss=-1e-7`.
            let value_optional = a.get_num_args().is_some_and(|r| r.min_values() == 0);
            if takes_numbers && !value_optional {
                a.allow_hyphen_values(true)
            } else {
                a
            }
        })
    })
}

/// A parser for a library enum from its names.
fn names<T>(names: &'static [&'static str]) -> impl TypedValueParser<Value = T>
where
    T: std::str::FromStr<Err = String> + Clone + Send + Sync + 'static,
{
    PossibleValuesParser::new(names).try_map(|s| s.parse::<T>())
}

/// The chain model's parameters (defaults: the paper's). Each flag is the parameter's name in
/// the library and in scene files: the chain's own ([`ChainLaw`], declared once in the model),
/// then gravity and the sphere.
#[derive(Args, Clone)]
pub struct ModelArgs {
    #[command(flatten)]
    pub chain: ChainLaw,
    /// Gravitational acceleration g [m/s^2].
    #[arg(long, default_value_t = ChainParams::default().gravity)]
    pub gravity: f64,
    /// Sphere diameter d [m].
    #[arg(long, default_value_t = Sphere::default().diameter)]
    pub diameter: f64,
    /// Sphere mass M [kg].
    #[arg(long, default_value_t = Sphere::default().mass)]
    pub mass: f64,
    /// Young's modulus Y [Pa] (enters Hertz's formulas only: the commands that compare with
    /// Hertz take it).
    #[arg(long, default_value_t = Sphere::default().youngs_modulus)]
    pub youngs_modulus: f64,
}

impl ModelArgs {
    /// The chain's parameters, validated.
    pub fn params(&self) -> Result<ChainParams> {
        let sphere = Sphere {
            diameter: self.diameter,
            mass: self.mass,
            youngs_modulus: self.youngs_modulus,
            ..Sphere::default()
        };
        let p = self.chain.params(&sphere, self.gravity);
        p.validate_for_impact()?;
        Ok(p)
    }
}

/// How the equations are stepped ([`Numerics`], declared once in the model).
#[derive(Args, Clone)]
pub struct NumericsArgs {
    #[command(flatten)]
    pub numerics: Numerics,
}

impl NumericsArgs {
    /// The numerics, validated.
    pub fn numerics(&self, m: &ArgMatches) -> Result<Numerics> {
        if self.numerics.dt.is_some() {
            refuse_given(
                m,
                &["accuracy", "policy"],
                "it chooses the steps, and --dt fixes the step",
            )?;
        }
        self.numerics.validate()?;
        Ok(self.numerics)
    }
}

/// Whether the flag with this id was given on the command line (not left at its default).
pub fn given(m: &ArgMatches, id: &str) -> bool {
    m.try_get_raw(id).ok().flatten().is_some()
        && m.value_source(id) == Some(ValueSource::CommandLine)
}

/// Refuses any of the flags `ids` that was given: the command would not use it, for `why`.
pub fn refuse_given(m: &ArgMatches, ids: &[&str], why: &str) -> Result<()> {
    match ids.iter().find(|id| given(m, id)) {
        Some(id) => Err(Error::invalid(
            &format!("--{}", id.replace('_', "-")),
            m.get_raw(id)
                .into_iter()
                .flatten()
                .map(|v| v.to_string_lossy().into_owned())
                .collect::<Vec<_>>()
                .join(","),
            &format!("not given: the command does not use it ({why})"),
        )),
        None => Ok(()),
    }
}

/// Prints `value` as one JSON object with `--json`, else the text; a failure to write stdout
/// is an error (exit 1).
pub fn print(json: bool, value: serde_json::Value, text: impl FnOnce() -> String) -> Result<()> {
    if json {
        say::out!("{value}")
    } else {
        say::out!("{}", text())
    }
}

/// Refuses `what` if its estimated wall time `seconds` is above the cost module's `REFUSE_ABOVE` and `yes` is
/// not set; prints the estimate when it is above `TELL_ABOVE`.
pub fn confirm(what: &str, seconds: f64, yes: bool) -> Result<()> {
    if seconds > leidenfrost::world::cost::REFUSE_ABOVE && !yes {
        return Err(Error::invalid(
            what,
            format!("an estimated {}", leidenfrost::world::cost::human(seconds)),
            &format!(
                "work estimated below {} (give --yes to run it anyway)",
                leidenfrost::world::cost::human(leidenfrost::world::cost::REFUSE_ABOVE)
            ),
        ));
    }
    if seconds > leidenfrost::world::cost::TELL_ABOVE {
        say::err!(
            "{what}: estimated {} of wall time",
            leidenfrost::world::cost::human(seconds)
        );
    }
    Ok(())
}
