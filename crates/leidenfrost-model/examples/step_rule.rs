//! The step rule's accuracy over Fig. 4d's 40 heights (2 mm - 10 cm, hot and cold) against the
//! plain explicit dt = 1e-8 s reference, for one contact-area law and parameter set: the
//! measurement behind `numerics.rs`'s calibration per law and the README's table of parameter
//! sets.
//!
//! ```text
//! cargo run --release -p leidenfrost-model --example step_rule -- \
//!     [--contact-area plane_cut|printed] [--alpha PA_PER_S] [--kappa N] [--n N] \
//!     [--mass KG (the sphere aged to this mass, as the world ages it)] \
//!     [--accuracy A,B,...] [--dt S,...] [--policy fixed|adaptive] [--cache FILE] \
//!     [--reference-dt S (default 1e-8)]
//! ```
//!
//! Prints, per setting, the worst relative rebound error (hot or cold) and injection error
//! M g (H_hot - H_cold) over the 40 heights, where the worst injection error is, the steps of
//! the hot 3.5 cm impact and the mean steps per impact. `--cache` keeps the references (80
//! impacts, ~1 s each) in a file, reused while the parameters and the reference step are the
//! same: its first line names them, then one line per height, "H hot_rebound cold_rebound" [m].
//! `tests/model/printed_reference.txt` is such a file (the printed law's references, which the
//! model's tests compare the default numerics with):
//!
//! ```text
//! cargo run --release -p leidenfrost-model --example step_rule -- --contact-area printed \
//!     --cache crates/leidenfrost-model/tests/model/printed_reference.txt
//! ```

use leidenfrost_model::chain::{
    ChainParams, ImpactConfig, Numerics, StepPolicy, Stepper, plain_reference, run_impact,
};
use leidenfrost_model::material::ContactArea;
use leidenfrost_model::studies::{REFERENCE_DT, SweepPlan};
use rayon::prelude::*;

fn list(v: &str) -> Vec<f64> {
    v.split(',').map(|x| x.parse().expect("a number")).collect()
}

fn main() {
    let mut params = ChainParams::default();
    let (mut accuracies, mut dts) = (Vec::new(), Vec::new());
    let mut policy = StepPolicy::Fixed;
    let mut cache: Option<String> = None;
    let mut reference_dt = REFERENCE_DT;
    let args: Vec<String> = std::env::args().skip(1).collect();
    for pair in args.chunks(2) {
        let value = pair.get(1).expect("every flag takes a value");
        match pair[0].as_str() {
            "--contact-area" => params.contact_area = value.parse::<ContactArea>().unwrap(),
            "--alpha" => params.alpha = value.parse().unwrap(),
            "--kappa" => params.kappa = value.parse().unwrap(),
            "--n" => params.n = value.parse().unwrap(),
            "--mass" => params = params.with_mass(value.parse().unwrap()),
            "--accuracy" => accuracies = list(value),
            "--dt" => dts = list(value),
            "--policy" => policy = value.parse().unwrap(),
            "--cache" => cache = Some(value.clone()),
            "--reference-dt" => reference_dt = value.parse().unwrap(),
            other => panic!("unknown flag {other}"),
        }
    }
    if accuracies.is_empty() && dts.is_empty() {
        accuracies.push(Numerics::default().accuracy);
    }
    let heights = SweepPlan::default().heights().unwrap();
    let runs: Vec<(f64, bool)> = heights
        .iter()
        .flat_map(|&h| [(h, true), (h, false)])
        .collect();
    let config = |h: f64, hot: bool| ImpactConfig::from_height(params, Numerics::default(), h, hot);
    let reference = references(&params, &heights, reference_dt, cache.as_deref());
    println!("{params:?}");
    println!(
        "setting             worst_rebound  worst_injection (at H)  steps_3.5cm_hot  mean_steps"
    );
    let settings = accuracies
        .iter()
        .map(|&a| {
            (
                format!("{} accuracy {a:.1e}", policy.name()),
                Numerics {
                    policy,
                    accuracy: a,
                    ..Numerics::default()
                },
            )
        })
        .chain(dts.iter().map(|&dt| {
            (
                format!("dt {dt:.3e}"),
                Numerics::fixed(Stepper::Implicit, dt),
            )
        }));
    for (name, num) in settings {
        let got: Vec<(f64, u64)> = runs
            .par_iter()
            .map(|&(h, hot)| {
                let mut cfg = config(h, hot);
                cfg.numerics = num;
                let r = run_impact(&cfg).map(|i| i.result);
                r.map_or((f64::NAN, 0), |r| (r.rebound_height, r.steps))
            })
            .collect();
        let (mut reb, mut inj, mut at) = (0.0f64, 0.0f64, 0.0);
        for (k, &h) in heights.iter().enumerate() {
            let (hot, cold) = (got[2 * k].0, got[2 * k + 1].0);
            let (ref_hot, ref_cold) = (reference[2 * k], reference[2 * k + 1]);
            reb = reb
                .max((hot / ref_hot - 1.0).abs())
                .max((cold / ref_cold - 1.0).abs());
            let e = ((hot - cold) / (ref_hot - ref_cold) - 1.0).abs();
            if e > inj || e.is_nan() {
                (inj, at) = (e, h);
            }
        }
        let mut at_35 = config(0.035, true);
        at_35.numerics = num;
        let steps_35 = run_impact(&at_35).map_or(0, |i| i.result.steps);
        let mean = got.iter().map(|g| g.1 as f64).sum::<f64>() / got.len() as f64;
        println!(
            "{name:20} {reb:.3e}      {inj:.3e} ({:.2} cm)      {:8}       {mean:.0}",
            at * 100.0,
            steps_35
        );
    }
}

/// The plain references' (hot, cold) rebound heights [m] at `heights`, from `cache` if it holds
/// them for these parameters and step, else computed (and written to `cache`).
fn references(
    params: &ChainParams,
    heights: &[f64],
    reference_dt: f64,
    cache: Option<&str>,
) -> Vec<f64> {
    let config =
        |h: f64, hot: bool| ImpactConfig::from_height(*params, Numerics::default(), h, hot);
    let runs: Vec<(f64, bool)> = heights
        .iter()
        .flat_map(|&h| [(h, true), (h, false)])
        .collect();
    let key = format!("{params:?} reference dt {reference_dt:e}");
    // The cache: the key line, then one line per height, "height hot_rebound cold_rebound".
    let cached: Option<Vec<f64>> = cache.and_then(|path| {
        let text = std::fs::read_to_string(path).ok()?;
        let (k, rows) = text.split_once('\n')?;
        (k == key).then(|| {
            rows.lines()
                .flat_map(|l| l.split(' ').skip(1).map(|x| x.parse::<f64>().unwrap()))
                .collect()
        })
    });
    cached.unwrap_or_else(|| {
        let values: Vec<f64> = runs
            .par_iter()
            .map(|&(h, hot)| {
                plain_reference(&config(h, hot), reference_dt)
                    .unwrap()
                    .rebound_height
            })
            .collect();
        if let Some(path) = cache {
            let rows: Vec<String> = heights
                .iter()
                .zip(values.chunks(2))
                .map(|(h, v)| format!("{h:e} {:e} {:e}", v[0], v[1]))
                .collect();
            std::fs::write(path, format!("{key}\n{}\n", rows.join("\n"))).unwrap();
        }
        values
    })
}
