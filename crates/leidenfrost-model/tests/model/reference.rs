//! The plain reference (the paper's explicit scheme as a straight loop) against the explicit
//! stepper at the same fixed step, and its refusals.

use leidenfrost_model::chain::{
    ChainParams, ImpactConfig, Numerics, Stepper, plain_reference, run_impact,
};
use leidenfrost_model::error::Error;
use leidenfrost_model::material::ContactArea;
use leidenfrost_model::studies::REFERENCE_DT;

#[test]
fn plain_reference_follows_the_explicit_stepper_to_rounding() {
    // The same discrete scheme with the sums in another order: the same gap cycles, and every
    // number within what rounding does to the impact, measured as the plain reference's own
    // change when the impact speed moves by 2 ulp (the dynamics amplify rounding: ~1e-9 at
    // plane_cut, ~1e-4 for the printed law's near-miss at 3.5 cm), with a factor 20 of room.
    // A change of the scheme (a step of 2e-8 s instead of 1e-8 s moves the rebound by ~1e-6
    // at 3.5 cm) is far outside it.
    let cases = [
        (0.035, true, ContactArea::PlaneCut),
        (0.035, false, ContactArea::PlaneCut),
        (0.035, true, ContactArea::Printed),
        (0.002, true, ContactArea::PlaneCut),
    ];
    for (h, hot, law) in cases {
        let mut cfg = ImpactConfig::new(h, hot);
        cfg.params.contact_area = law;
        let plain = plain_reference(&cfg, REFERENCE_DT).unwrap();
        let mut nudged = cfg.clone();
        nudged.impact_speed *= 1.0 + 2.0 * f64::EPSILON;
        let nudged = plain_reference(&nudged, REFERENCE_DT).unwrap();
        cfg.numerics = Numerics::fixed(Stepper::Explicit, REFERENCE_DT);
        let general = run_impact(&cfg).unwrap().result;
        let label = format!("H = {h} m, hot {hot}, {law:?}");
        let numbers = |r: &leidenfrost_model::chain::ReferenceImpact| {
            [
                r.rebound_height,
                r.contact_time,
                r.impulse,
                r.internal_energy,
                r.max_gap,
            ]
        };
        let general_numbers = [
            general.rebound_height,
            general.contact_time,
            general.impulse,
            general.internal_energy,
            general.max_gap,
        ];
        let relative = |a: f64, b: f64| if a == b { 0.0 } else { (a / b - 1.0).abs() };
        // One scale of rounding per impact: the largest relative change of any number.
        let rounding = numbers(&plain)
            .iter()
            .zip(numbers(&nudged))
            .map(|(&a, b)| relative(b, a))
            .fold(0.0, f64::max);
        let what = [
            "rebound",
            "contact time",
            "impulse",
            "internal energy",
            "max gap",
        ];
        for ((a, b), what) in numbers(&plain).iter().zip(general_numbers).zip(what) {
            let diff = relative(*a, b);
            assert!(
                diff <= 20.0 * rounding + 1e-12,
                "{label}: {what} {a:e} (plain) vs {b:e} (stepper): {diff:.2e}, rounding {rounding:.2e}"
            );
        }
        assert_eq!(plain.gap_cycles, general.gap_cycles, "{label}");
        assert!(!plain.rested && plain.rebound_height > 0.0, "{label}");
    }
}

#[test]
fn plain_reference_refuses_an_unstable_step_and_bad_inputs() {
    let cfg = ImpactConfig::new(0.035, true);
    // Beyond the penalty's limit at rest (~7e-8 s): refused before the run.
    match plain_reference(&cfg, 2e-7) {
        Err(Error::UnstableStep { dt, limit, .. }) => assert!(dt > limit, "{dt} {limit}"),
        other => panic!("{other:?}"),
    }
    assert!(plain_reference(&cfg, f64::NAN).is_err());
    assert!(plain_reference(&cfg, 0.0).is_err());
    let mut bad = cfg.clone();
    bad.impact_speed = f64::INFINITY;
    assert!(plain_reference(&bad, REFERENCE_DT).is_err());
    let mut bad = cfg;
    bad.params.n = 2;
    assert!(plain_reference(&bad, REFERENCE_DT).is_err());
}

/// The `printed` law's plain references at Fig. 4d's 40 heights, as the `step_rule` example
/// writes them (its first line names the parameters and the step; then "H hot cold" [m]).
const PRINTED_REFERENCE: &str = include_str!("printed_reference.txt");

/// The same for the `plane_cut` law with alpha = 6e8 Pa/s, four times the paper's (`step_rule
/// --alpha 6e8 --cache ...`; for it dt = 1e-8 s agrees with 5e-9 s to 1.4e-4).
const ALPHA_6E8_REFERENCE: &str = include_str!("alpha6e8_reference.txt");

/// Checks that the stored `reference` table is that of `params` and of this build (the
/// parameters and the step are the ones named, the heights are `sweep`'s, and the lowest
/// height recomputed agrees: cold to rounding, hot within what rounding does to it), then that
/// the default numerics meet it at every height, hot and cold: the rebound within the accuracy
/// target, the injection within the 2 %. Returns the worst (rebound, injection) errors.
fn default_numerics_meet_the_target(params: ChainParams, reference: &str) -> (f64, f64) {
    use leidenfrost_model::chain::DEFAULT_ACCURACY;
    use leidenfrost_model::studies::SweepPlan;
    let (key, rows) = reference.split_once('\n').unwrap();
    let stale = "stale: rerun the command in examples/step_rule.rs's header";
    let dt: f64 = key.rsplit(' ').next().unwrap().parse().unwrap();
    assert!(dt <= REFERENCE_DT, "{stale}: {dt}");
    assert_eq!(key, format!("{params:?} reference dt {dt:e}"), "{stale}");
    let table: Vec<[f64; 3]> = rows
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split(' ').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let heights = SweepPlan::default().heights().unwrap();
    assert_eq!(table.len(), heights.len(), "{stale}");
    for (row, h) in table.iter().zip(&heights) {
        assert!(
            (row[0] / h - 1.0).abs() < 1e-12,
            "{stale}: {} vs {h}",
            row[0]
        );
    }
    let config = |h: f64, hot: bool| ImpactConfig::from_height(params, Numerics::default(), h, hot);
    for (hot, column, tolerance) in [(false, 2, 1e-9), (true, 1, 1e-6)] {
        let again = plain_reference(&config(heights[0], hot), dt).unwrap();
        let stored = table[0][column];
        assert!(
            (again.rebound_height / stored - 1.0).abs() < tolerance,
            "{stale}: {} vs {stored} (hot {hot})",
            again.rebound_height
        );
    }
    use rayon::prelude::*;
    let got: Vec<(f64, f64)> = heights
        .par_iter()
        .map(|&h| {
            let run = |hot| run_impact(&config(h, hot)).unwrap().result.rebound_height;
            (run(true), run(false))
        })
        .collect();
    let (mut worst_rebound, mut worst_injection) = (0.0f64, 0.0f64);
    for (&(hot, cold), row) in got.iter().zip(&table) {
        let rebound = (hot / row[1] - 1.0).abs().max((cold / row[2] - 1.0).abs());
        let injection = ((hot - cold) / (row[1] - row[2]) - 1.0).abs();
        assert!(
            rebound <= DEFAULT_ACCURACY && injection <= 0.02,
            "H = {} m: rebound error {rebound:.3e}, injection error {injection:.3e}",
            row[0]
        );
        worst_rebound = worst_rebound.max(rebound);
        worst_injection = worst_injection.max(injection);
    }
    (worst_rebound, worst_injection)
}

#[test]
fn printed_law_default_numerics_meet_the_accuracy_target_over_fig4d() {
    // Its step: 5e-9 s, finer than the usual 1e-8 s, which for this law is itself off by
    // 1.2e-3 at one height (numerics.rs, `PRINTED_STEP_SHARE`).
    let params = ChainParams {
        contact_area: ContactArea::Printed,
        ..ChainParams::default()
    };
    let (rebound, injection) = default_numerics_meet_the_target(params, PRINTED_REFERENCE);
    eprintln!("printed law, worst errors: rebound {rebound:.3e}, injection {injection:.3e}");
}

#[test]
fn four_times_the_paper_s_alpha_meets_the_accuracy_target_over_fig4d() {
    // With the step calibrated at the paper's alpha only, this erred by 4.2e-2 on the rebound
    // (numerics.rs, `ALPHA_STEP_EXPONENT`).
    let params = ChainParams {
        alpha: 6e8,
        ..ChainParams::default()
    };
    let (rebound, injection) = default_numerics_meet_the_target(params, ALPHA_6E8_REFERENCE);
    eprintln!("alpha = 6e8 Pa/s, worst errors: rebound {rebound:.3e}, injection {injection:.3e}");
}
