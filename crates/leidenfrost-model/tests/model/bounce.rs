//! Bounce sequences, the experiments' analysis on simulated data, and the optional physics
//! (fluctuations, mass loss, alpha calibration).

use leidenfrost_model::analysis::experiment as ex;
use leidenfrost_model::bounce::{BounceConfig, Fluctuations, Sequence, Stop, run_sequence};
use leidenfrost_model::chain::ChainParams;
use leidenfrost_model::chain::Numerics;
use leidenfrost_model::grid::log_space;
use leidenfrost_model::studies::{self, AlphaPlan};

const G: f64 = leidenfrost_model::material::STANDARD_GRAVITY;

fn sequence(h: f64, hot: bool, bounces: usize) -> Sequence {
    let mut cfg = BounceConfig::new(h, hot);
    cfg.stop = Stop::Bounces(bounces);
    run_sequence(&cfg).expect("sequence runs")
}

fn contacts(seq: &Sequence) -> Vec<ex::Contact> {
    seq.bounces
        .iter()
        .map(|b| ex::Contact {
            t_in: b.t_in,
            t_out: b.t_out,
        })
        .collect()
}

#[test]
fn cold_sequence_from_six_centimetres_comes_to_rest() {
    let seq = sequence(0.06, false, 300);
    assert!(seq.came_to_rest, "{} bounces", seq.bounces.len());
    assert!(seq.steady_height.is_none());
    for w in seq.bounces.windows(2) {
        assert!(
            w[1].rebound_height < w[0].rebound_height,
            "every cold bounce is lower"
        );
    }
}

#[test]
fn hot_sequences_from_six_centimetres_and_two_millimetres_reach_the_sweep_equilibrium() {
    let high = sequence(0.06, true, 100);
    let low = sequence(0.002, true, 100);
    let (h1, h2) = (high.steady_height.unwrap(), low.steady_height.unwrap());
    assert!(
        low.bounces[10].rebound_height > 0.002,
        "the low drop climbs"
    );
    assert!((h1 / h2 - 1.0).abs() < 0.03, "steady heights {h1} and {h2}");
    let heights = log_space(0.01, 0.08, 16).unwrap();
    let points = studies::sweep(&ChainParams::default(), &Numerics::default(), &heights).unwrap();
    let eq = studies::equilibrium_height(&points).expect("one crossing");
    for h in [h1, h2] {
        assert!(
            (h / eq - 1.0).abs() < 0.10,
            "steady {h} vs sweep equilibrium {eq}"
        );
    }
}

#[test]
fn analysis_of_exported_contacts_recovers_the_sweeps_injection() {
    // Contact intervals only, as from load cells: heights from eq. 2, eps(H) from the cold
    // sequence, injection from eq. 3, against the chain's direct hot-minus-cold rebound.
    let cold = sequence(0.06, false, 300);
    let hot = sequence(0.002, true, 45);
    let cold_h = ex::flight_heights(&contacts(&cold), G);
    let hot_h = ex::flight_heights(&contacts(&hot), G);
    for (a, b) in hot_h.iter().zip(&hot.bounces) {
        assert!(
            (a / b.rebound_height - 1.0).abs() < 1e-9,
            "eq. 2 recovers each height"
        );
    }
    let curve = ex::RestitutionCurve::from_heights(&cold_h, 20.0).unwrap();
    let mass = ChainParams::default().sphere.mass;
    let points = ex::energy_injection(&hot_h, &curve, mass, G);
    let probe: Vec<&ex::InjectionPoint> = points.iter().step_by(8).collect();
    let heights: Vec<f64> = probe.iter().map(|p| p.drop_height).collect();
    let direct = studies::sweep(&ChainParams::default(), &Numerics::default(), &heights).unwrap();
    for (p, d) in probe.iter().zip(&direct) {
        let rel = p.energy_injection / d.energy_injection - 1.0;
        assert!(
            rel.abs() < 0.05,
            "H = {}: analysed {} J, direct {} J",
            p.drop_height,
            p.energy_injection,
            d.energy_injection
        );
    }
}

#[test]
fn fluctuations_are_seeded_reproducible_and_spread_the_injection() {
    let run = |seed: u64| {
        let mut cfg = BounceConfig::new(0.035, true);
        cfg.stop = Stop::Bounces(30);
        cfg.fluctuations = Some(Fluctuations {
            trap_height_spread: 0.2,
            alpha_spread: 0.2,
            seed,
        });
        run_sequence(&cfg).unwrap()
    };
    let (a, b, c) = (run(7), run(7), run(8));
    let heights = |s: &Sequence| {
        s.bounces
            .iter()
            .map(|b| b.rebound_height)
            .collect::<Vec<_>>()
    };
    assert_eq!(heights(&a), heights(&b), "same seed, same sequence");
    assert_ne!(heights(&a), heights(&c), "another seed, another sequence");
    let steady = sequence(0.035, true, 30);
    let (spread, calm) = (
        a.energy_injection_std.unwrap(),
        steady.energy_injection_std.unwrap(),
    );
    assert!(
        spread > 5.0 * calm.max(1e-9),
        "injection spread {spread} J vs {calm} J"
    );
    assert!(a.energy_injection_mean.unwrap() > 0.0);
    let ls: Vec<f64> = a.bounces.iter().map(|b| b.trap_height).collect();
    assert!(ls.iter().all(|l| *l > 0.0) && ls.windows(2).any(|w| w[0] != w[1]));
}

#[test]
fn mass_loss_shrinks_the_sphere_at_constant_density() {
    let mut cfg = BounceConfig::new(0.035, true);
    cfg.stop = Stop::Bounces(20);
    cfg.mass_loss = Some(1.5e-7);
    let seq = run_sequence(&cfg).unwrap();
    let (first, last) = (&seq.bounces[0], seq.bounces.last().unwrap());
    let lost = first.mass - last.mass;
    assert!((lost - 19.0 * 1.5e-7).abs() < 1e-15, "lost {lost} kg");
    let density = |b: &leidenfrost_model::bounce::Bounce| b.mass / b.diameter.powi(3);
    assert!((density(last) / density(first) - 1.0).abs() < 1e-12);
    assert!(last.diameter < first.diameter);
    let cold = {
        let mut c = cfg.clone();
        c.hot = false;
        run_sequence(&c).unwrap()
    };
    assert_eq!(
        cold.bounces.last().unwrap().mass,
        first.mass,
        "no boiling on a cold plate"
    );
}

#[test]
fn calibrated_alpha_puts_the_equilibrium_at_the_measured_height() {
    let plan = AlphaPlan::default();
    assert_eq!((plan.steady_height, plan.tolerance), (0.035, 1e-3));
    let cal =
        studies::calibrate_alpha(&ChainParams::default(), &Numerics::default(), &plan).unwrap();
    let eq = cal
        .equilibrium_height
        .expect("a crossing with the calibrated alpha");
    assert!(
        cal.within_tolerance && (eq - 0.035).abs() < 1e-3,
        "equilibrium {eq} m"
    );
    // An independent check on a finer sweep of its own.
    let p = ChainParams {
        alpha: cal.best_alpha,
        ..ChainParams::default()
    };
    let hs = log_space(0.025, 0.045, 41).unwrap();
    let check =
        studies::equilibrium_height(&studies::sweep(&p, &Numerics::default(), &hs).unwrap());
    assert!(
        (check.unwrap() - 0.035).abs() < 1.5e-3,
        "check sweep {check:?}"
    );
    assert!(cal.alpha_range[0] <= cal.best_alpha && cal.best_alpha <= cal.alpha_range[1]);
    // The paper's 1.5e8 puts it at 3.3 cm, below 3.5 cm: a larger alpha is needed.
    assert!(cal.best_alpha > 1.5e8);
}
