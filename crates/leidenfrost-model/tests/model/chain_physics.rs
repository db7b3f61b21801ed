//! The chain model's physics: conservation, limits, the paper's single-impact numbers.

use leidenfrost_model::chain::{
    Chain, ChainParams, DEFAULT_ACCURACY, ImpactConfig, ImpactRun, Numerics, StepPolicy, Stepper,
    run_impact,
};
use leidenfrost_model::error::Error;
use leidenfrost_model::material::impact_speed;

fn impact(h: f64, hot: bool) -> leidenfrost_model::chain::ImpactResult {
    run_impact(&ImpactConfig::new(h, hot))
        .expect("impact runs")
        .result
}

#[test]
fn rigid_free_flight_keeps_momentum_and_energy_to_round_off() {
    // No plate: an unstrained chain thrown upwards follows the parabola exactly under
    // kick-drift-kick; over 100 contact times (0.7 s) momentum is p0 - M g t and energy is kept.
    for stepper in [Stepper::Explicit, Stepper::Implicit] {
        let p = ChainParams::default();
        let mut c = Chain::new(p, stepper, true, false, 0.01, 3.0).unwrap();
        let (p0, e0) = (c.momentum(), c.total_energy());
        let dt = 1e-5;
        let steps = 70_000;
        for _ in 0..steps {
            c.step(dt).unwrap();
        }
        let t = c.time();
        let expected = p0 - p.sphere.mass * p.gravity * t;
        // Round-off: a few ulps per step, accumulated over the steps.
        let tol = steps as f64 * 4.0 * f64::EPSILON;
        let dp = (c.momentum() - expected).abs() / p0.abs();
        let de = (c.total_energy() - e0).abs() / e0;
        assert!(dp < tol, "{stepper:?}: momentum error {dp:e} vs {tol:e}");
        assert!(de < tol, "{stepper:?}: energy error {de:e} vs {tol:e}");
        assert_eq!(c.pressure(), 0.0, "no plate, no vapour");
    }
}

#[test]
fn vibrating_free_flight_keeps_momentum_to_round_off_and_energy_bounded() {
    // No gravity, no plate, a large internal vibration: internal forces cancel pairwise, so
    // momentum is exact; the symplectic scheme keeps energy within O(dt^2) with no drift.
    let p = ChainParams {
        gravity: 0.0,
        ..ChainParams::default()
    };
    let mut c = Chain::new(p, Stepper::Explicit, false, false, 0.0, 0.5).unwrap();
    for (i, v) in c.velocities_mut().iter_mut().enumerate() {
        *v += 0.3 * (i as f64 * 0.37).sin();
    }
    let (p0, e0) = (c.momentum(), c.total_energy());
    let dt = 2e-7;
    let mut worst: f64 = 0.0;
    for _ in 0..50_000 {
        c.step(dt).unwrap();
        worst = worst.max((c.total_energy() / e0 - 1.0).abs());
    }
    assert!(
        (c.momentum() - p0).abs() < 1e-13,
        "momentum drift {}",
        c.momentum() - p0
    );
    assert!(worst < 1e-5, "energy error {worst}");
}

#[test]
fn without_vapour_every_impact_loses_energy() {
    for h in [1e-5, 1e-4, 1e-3, 0.01, 0.035, 0.1, 0.3, 1.0] {
        let cold = impact(h, false);
        let mut cfg = ImpactConfig::new(h, true);
        cfg.params.alpha = 0.0;
        let alpha0 = run_impact(&cfg).unwrap().result;
        for r in [&cold, &alpha0] {
            assert!(
                r.energy_change < 0.0,
                "H = {h}: energy change {}",
                r.energy_change
            );
            assert!(r.rebound_height < h);
        }
        let same = (alpha0.rebound_height / cold.rebound_height - 1.0).abs();
        assert!(same < 1e-9, "alpha = 0 is the cold plate: {same:e}");
    }
}

#[test]
fn hot_plate_injects_energy_at_three_and_a_half_centimetres() {
    let (cold, hot) = (impact(0.035, false), impact(0.035, true));
    let p = ChainParams::default();
    let injection = p.sphere.mass * p.gravity * (hot.rebound_height - cold.rebound_height);
    // Paper: ~1e2 uJ (~6 mm of added bounce height) at the steady bounce.
    assert!(injection > 50e-6, "injection {injection} J");
    assert!(hot.energy_change > cold.energy_change);
}

#[test]
fn hot_plate_drives_net_gain_below_a_few_centimetres() {
    // The climb of Fig. 1f: from low drops the sphere rebounds higher than it fell.
    for h in [0.002, 0.01] {
        let hot = impact(h, true);
        assert!(hot.energy_change > 0.0, "H = {h}: {}", hot.energy_change);
        assert!(hot.rebound_height > h);
    }
}

#[test]
fn hot_gap_oscillates_at_paper_frequency_and_height() {
    let hot = impact(0.035, true);
    let f = hot.gap_frequency.expect("the gap oscillates");
    assert!((2000.0..=3000.0).contains(&f), "gap frequency {f} Hz");
    assert!(
        (50e-6..=200e-6).contains(&hot.max_gap),
        "max gap {} m",
        hot.max_gap
    );
    assert!(hot.gap_cycles >= 5, "gap cycles {}", hot.gap_cycles);
    let cold = impact(0.035, false);
    assert_eq!(cold.gap_cycles, 0, "no vapour, no work cycles");
}

#[test]
fn cold_mean_force_follows_hertz_at_kappa_0_6() {
    let sphere = ChainParams::default().sphere;
    for h in [0.02, 0.035, 0.05, 0.07, 0.1] {
        let r = impact(h, false);
        let hertz = sphere.hertz_mean_force(impact_speed(h, ChainParams::default().gravity));
        let rel = r.mean_force / hertz - 1.0;
        assert!(
            rel.abs() < 0.15,
            "H = {h}: chain {} N, Hertz {hertz} N",
            r.mean_force
        );
    }
}

#[test]
fn energy_loss_converges_in_n() {
    let loss = |n: usize| {
        let mut cfg = ImpactConfig::new(0.035, false);
        cfg.params.n = n;
        let r = run_impact(&cfg).unwrap().result;
        0.035 - r.rebound_height
    };
    let (l101, l201) = (loss(101), loss(201));
    let change = (l201 / l101 - 1.0).abs();
    assert!(
        change < 0.05,
        "loss changes by {change} from N = 101 to 201"
    );
}

#[test]
fn steppers_agree_on_rebound_height() {
    for hot in [false, true] {
        let mut cfg = ImpactConfig::new(0.035, hot);
        let implicit = run_impact(&cfg).unwrap().result;
        cfg.numerics.stepper = Stepper::Explicit;
        let explicit = run_impact(&cfg).unwrap().result;
        let rel = (implicit.rebound_height / explicit.rebound_height - 1.0).abs();
        assert!(rel < 0.02, "hot = {hot}: {rel}");
        assert!(
            implicit.dt > 10.0 * explicit.dt,
            "the implicit step is set by the chain"
        );
    }
}

#[test]
fn over_large_explicit_step_is_refused() {
    let mut cfg = ImpactConfig::new(0.035, true);
    cfg.numerics.stepper = Stepper::Explicit;
    let limit = cfg.params.explicit_stability_limit(1.0);
    cfg.numerics.dt = Some(1.01 * limit);
    match run_impact(&cfg) {
        Err(Error::UnstableStep { dt, limit: l, .. }) => assert!(dt > l),
        other => panic!("expected a refusal, got {other:?}"),
    }
    cfg.numerics.dt = Some(0.9 * limit);
    assert!(run_impact(&cfg).is_ok(), "just below the limit runs");
}

#[test]
fn implicit_step_too_large_for_the_compressed_chain_is_refused() {
    let mut cfg = ImpactConfig::new(0.035, true);
    cfg.numerics.dt = Some(0.99 * cfg.params.chain_stability_limit(1.0));
    match run_impact(&cfg) {
        Err(Error::UnstableStep { context, .. }) => assert!(context.contains("compressed")),
        other => panic!("expected a refusal once the chain stiffens, got {other:?}"),
    }
}

/// What an extreme case must end with.
#[derive(Debug, Clone, Copy)]
enum Expect {
    /// A finite result.
    Result,
    /// A refusal of the parameter named so.
    Invalid(&'static str),
    /// A refusal of the time step as unstable.
    Unstable,
}

fn check_extreme(label: &str, cfg: &ImpactConfig, expect: Expect) {
    match (run_impact(cfg), expect) {
        (Ok(imp), Expect::Result) => {
            let r = imp.result;
            for (name, x) in [
                ("rebound", r.rebound_height),
                ("contact", r.contact_time),
                ("impulse", r.impulse),
                ("mean force", r.mean_force),
                ("peak", r.peak_force),
                ("gap", r.max_gap),
                ("energy", r.energy_change),
            ] {
                assert!(x.is_finite(), "{label}: {name} = {x}");
            }
            assert!(
                r.rebound_height >= 0.0,
                "{label}: rebound {}",
                r.rebound_height
            );
        }
        (
            Err(Error::InvalidKey {
                key: field, value, ..
            }),
            Expect::Invalid(name),
        ) => {
            assert_eq!(field, name, "{label}: refused {field} = {value}");
            assert!(!value.contains("NaN"), "{label}: {value}");
        }
        (Err(e @ Error::UnstableStep { .. }), Expect::Unstable) => {
            assert!(e.to_string().contains("stability limit"), "{label}: {e}");
        }
        (got, want) => panic!("{label}: expected {want:?}, got {got:?}"),
    }
}

#[test]
fn extremes_end_with_a_result_or_the_named_error() {
    // Tiny and huge drops, N from 3 to 2001, a build-up 70x the paper's, an escape 5e4x faster:
    // every one of these runs to a finite result under either step policy (the adaptive one
    // takes back steps that fold the chain; the fixed one halves its automatic step where the
    // chain stiffens: up to 5 times here).
    for (h, policy) in [
        (1e-5, StepPolicy::Adaptive),
        (1.0, StepPolicy::Adaptive),
        (1e-5, StepPolicy::Fixed),
        (1.0, StepPolicy::Fixed),
    ] {
        let mut cases = vec![(h, 3, 1.5e8, 5e-5), (h, 2001, 1.5e8, 5e-5)];
        cases.push((h, 201, 1e10, 5e-5));
        cases.push((h, 201, 1.5e8, 1e-9));
        cases.push((h, 201, 1e10, 1e-9));
        for (h, n, alpha, tau) in cases {
            // N = 2001 at 1 m needs ~5e5 steps; keep it but only hot (the stiffer case).
            for hot in [false, true] {
                if n == 2001 && h == 1.0 && !hot {
                    continue;
                }
                let mut cfg = ImpactConfig::new(h, hot);
                cfg.numerics.policy = policy;
                cfg.params.n = n;
                cfg.params.alpha = alpha;
                cfg.params.tau = tau;
                let label = format!(
                    "{policy:?}: H = {h} m, N = {n}, alpha = {alpha}, tau = {tau}, hot {hot}"
                );
                check_extreme(&label, &cfg, Expect::Result);
            }
        }
    }
    // Beyond the ranges: each refused naming its parameter.
    let mut cfg = ImpactConfig::new(0.035, true);
    cfg.params.n = 2;
    check_extreme("N = 2", &cfg, Expect::Invalid("n"));
    cfg.params.n = 100_001;
    check_extreme("N = 100001", &cfg, Expect::Invalid("n"));
    let cfg = ImpactConfig::new(200.0, true);
    check_extreme("a 200 m drop", &cfg, Expect::Invalid("impact_speed"));
    let mut cfg = ImpactConfig::new(0.035, true);
    cfg.params.tau = 0.0;
    check_extreme("tau = 0", &cfg, Expect::Invalid("tau"));
    // Fixed explicit steps against the unstrained chain's stability limit: beyond it refused at
    // once; exactly at it accepted, then refused once the compressed chain's limit drops below
    // it; at 0.9 of it a result.
    let mut cfg = ImpactConfig::new(0.035, true);
    cfg.numerics.stepper = Stepper::Explicit;
    let limit = cfg.params.explicit_stability_limit(1.0);
    cfg.numerics.dt = Some(limit * (1.0 + 1e-9));
    check_extreme("explicit dt beyond the limit", &cfg, Expect::Unstable);
    cfg.numerics.dt = Some(limit);
    check_extreme("explicit dt at the limit", &cfg, Expect::Unstable);
    cfg.numerics.dt = Some(0.9 * limit);
    check_extreme("explicit dt at 0.9 of the limit", &cfg, Expect::Result);
}

#[test]
fn invalid_parameters_are_refused_with_their_name() {
    let mut cfg = ImpactConfig::new(0.035, true);
    cfg.params.n = 2;
    let e = run_impact(&cfg).unwrap_err().to_string();
    assert!(e.contains("n = 2"), "{e}");
    let mut cfg = ImpactConfig::new(-1.0, true);
    assert!(run_impact(&cfg).unwrap_err().to_string().contains("height"));
    cfg.drop_height = f64::NAN;
    assert!(run_impact(&cfg).is_err());
}

/// Drop heights of Fig. 4d's sweep (40 from 2 mm to 10 cm) at these indices: the ends, 1 cm,
/// 3.3 cm, and 5.48 cm, where a late near-miss of the ringing bottom (0.3 um) makes the hot
/// rebound the most sensitive to the time step of all 40.
fn sweep_heights(indices: &[usize]) -> Vec<f64> {
    let all = leidenfrost_model::studies::SweepPlan::default()
        .heights()
        .unwrap();
    indices.iter().map(|&i| all[i]).collect()
}

/// Hot and cold rebound heights of a converged run: fixed implicit steps of 1e-7 s (within
/// 1e-5 of the explicit dt = 1e-8 s reference on these heights).
fn converged(h: f64) -> (f64, f64) {
    let run = |hot| {
        let mut cfg = ImpactConfig::new(h, hot);
        cfg.numerics = Numerics::fixed(Stepper::Implicit, 1e-7);
        run_impact(&cfg).unwrap().result.rebound_height
    };
    (run(true), run(false))
}

#[test]
fn default_numerics_meet_the_bar_and_their_accuracy_target_against_converged_runs() {
    // The bar: rebound within 1 % and injection within 2 % of converged, at every
    // height; and the accuracy target's meaning: the rebound error stays below --accuracy
    // (here for both policies and three targets).
    let heights = sweep_heights(&[0, 16, 29, 33, 39]);
    let reference: Vec<(f64, f64)> = heights.iter().map(|&h| converged(h)).collect();
    for policy in [StepPolicy::Adaptive, StepPolicy::Fixed] {
        for accuracy in [1e-3, DEFAULT_ACCURACY, 1e-2] {
            let num = Numerics {
                policy,
                accuracy,
                ..Numerics::default()
            };
            for (&h, &(ref_hot, ref_cold)) in heights.iter().zip(&reference) {
                let run = |hot| {
                    let mut cfg = ImpactConfig::new(h, hot);
                    cfg.numerics = num;
                    run_impact(&cfg).unwrap().result.rebound_height
                };
                let (hot, cold) = (run(true), run(false));
                let reb = (hot / ref_hot - 1.0)
                    .abs()
                    .max((cold / ref_cold - 1.0).abs());
                let inj = ((hot - cold) / (ref_hot - ref_cold) - 1.0).abs();
                let label = format!("{policy:?}, accuracy {accuracy:e}, H = {h:.4} m");
                assert!(reb <= accuracy, "{label}: rebound error {reb:.3e}");
                if accuracy == DEFAULT_ACCURACY {
                    assert!(reb < 0.01 && inj < 0.02, "{label}: {reb:.3e}, {inj:.3e}");
                }
            }
        }
    }
}

#[test]
fn an_ended_impact_never_touches_again_before_its_apex() {
    // The end test's promise, checked by flying the chain on from where the impact ended to
    // the apex of its flight: the bottom stays above the plate the whole way.
    for h in sweep_heights(&[0, 10, 20, 29, 33, 39]) {
        for hot in [false, true] {
            let mut run = ImpactRun::start(&ImpactConfig::new(h, hot)).unwrap();
            run.advance_to(f64::INFINITY).unwrap();
            let mut chain = run.chain().clone();
            let mut lowest = f64::INFINITY;
            while chain.centre_velocity() > 0.0 {
                chain.step(0.2 * chain.stability_limit()).unwrap();
                assert!(
                    chain.last_events.is_empty(),
                    "H = {h}, hot {hot}: touched again"
                );
                lowest = lowest.min(chain.gap());
            }
            assert!(lowest > 0.0, "H = {h}, hot {hot}: lowest gap {lowest}");
        }
    }
}

#[test]
fn adaptive_steps_are_large_in_flight() {
    // One trace row per step: the steps are the times between rows. After the last lift-off
    // the chain flies free and the steps are a share of the stability limit, several times
    // the error-controlled steps of the contact.
    let mut cfg = ImpactConfig::new(0.035, true);
    cfg.numerics.policy = StepPolicy::Adaptive;
    cfg.trace_interval = Some(1e-12);
    let imp = run_impact(&cfg).unwrap();
    let r = &imp.result;
    assert_eq!(r.policy, StepPolicy::Adaptive);
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let steps = |keep: &dyn Fn(f64) -> bool| {
        median(
            imp.trace
                .windows(2)
                .filter(|w| keep(w[1].t))
                .map(|w| w[1].t - w[0].t)
                .collect(),
        )
    };
    let contact = steps(&|t| t < r.contact_time);
    let flight = steps(&|t| t > r.contact_time + 1e-4);
    assert!(
        flight > 3.0 * contact,
        "flight {flight:e} s vs contact {contact:e} s"
    );
    assert!(
        r.dt_min < 0.5 * r.dt && r.dt_max > 3.0 * r.dt,
        "{} {} {}",
        r.dt_min,
        r.dt,
        r.dt_max
    );
}

#[test]
fn a_step_taken_back_leaves_the_chain_as_it_was() {
    let p = ChainParams::default();
    let mut c = Chain::new(p, Stepper::Implicit, true, true, 0.0, -0.8).unwrap();
    for _ in 0..300 {
        c.step(1e-6).unwrap();
    }
    let (y, v, t, pressure) = (c.heights().to_vec(), c.velocities(), c.time(), c.pressure());
    c.checkpoint();
    for _ in 0..5 {
        c.step(2e-6).unwrap();
    }
    c.rollback();
    c.release();
    assert_eq!(c.heights(), &y[..]);
    assert_eq!(c.velocities(), v);
    assert_eq!((c.time(), c.pressure()), (t, pressure));
    // And stepping on from there gives what stepping from the original would.
    let mut fresh = c.clone();
    c.step(1e-6).unwrap();
    fresh.step(1e-6).unwrap();
    assert_eq!(c.heights(), fresh.heights());
}

#[test]
fn explicit_adaptive_steps_stay_within_the_stability_limit() {
    // The adaptive policy never asks the explicit stepper for a step beyond its limit: the
    // impact runs to a result, with every step at most half the unstrained chain's limit.
    let mut cfg = ImpactConfig::new(0.035, true);
    cfg.numerics.stepper = Stepper::Explicit;
    let r = run_impact(&cfg).unwrap().result;
    let limit = cfg.params.explicit_stability_limit(1.0);
    assert!(
        r.dt_max <= 0.5 * limit * (1.0 + 1e-12),
        "{} vs {limit}",
        r.dt_max
    );
    assert!(r.rebound_height.is_finite() && r.rebound_height > 0.0);
}

#[test]
fn the_level_of_detail_in_n_is_the_smallest_measured_within_the_target() {
    let params = ChainParams::default();
    let heights = sweep_heights(&[0, 20, 39]);
    for accuracy in [0.05, DEFAULT_ACCURACY] {
        let num = Numerics {
            accuracy,
            ..Numerics::default()
        };
        let choice = leidenfrost_model::studies::smallest_n(&params, &num, &heights).unwrap();
        assert_eq!(choice.reference_n, 201);
        // Every candidate below the chosen one misses the target, the chosen one meets it.
        for c in &choice.candidates {
            if c.n < choice.n {
                assert!(c.worst_rebound_error > accuracy, "N = {}: {c:?}", c.n);
            }
            if c.n == choice.n {
                assert!(c.worst_rebound_error <= accuracy, "N = {}: {c:?}", c.n);
            }
        }
        // And the chosen N does what was measured: its rebound is within the target of N = 201.
        for &h in &heights {
            let rebound = |n| {
                let mut cfg = ImpactConfig::new(h, true);
                cfg.params.n = n;
                cfg.numerics = num;
                run_impact(&cfg).unwrap().result.rebound_height
            };
            let e = (rebound(choice.n) / rebound(201) - 1.0).abs();
            assert!(
                e <= accuracy,
                "accuracy {accuracy}: N = {} at {h}: {e}",
                choice.n
            );
        }
    }
}

#[test]
fn corrected_forces_remove_the_phase_drift_of_the_ringing() {
    // A free, gently ringing chain (no plate, linear regime). The plain scheme (the explicit
    // stepper, no plate: kick-drift-kick) runs every mode slightly fast, by (omega h)^2 / 24,
    // so its error grows with time (~4x from 4 000 to 16 000 steps) and falls as h^2. The
    // implicit stepper's corrected tensions (Takahashi-Imada) remove that drift to fourth
    // order: what is left is a bounded O(h^2) offset that does not grow, far below the plain
    // scheme's error.
    let p = ChainParams {
        n: 21,
        gravity: 0.0,
        ..ChainParams::default()
    };
    let start = |stepper| {
        let mut c = Chain::new(p, stepper, false, false, 0.01, 0.0).unwrap();
        for (i, v) in c.velocities_mut().iter_mut().enumerate() {
            *v = 4e-3 * ((i as f64 * 0.9).sin() + 0.5 * (i as f64 * 2.3).cos());
        }
        c
    };
    let h = 0.1 * p.chain_stability_limit(1.0);
    // Heights after 4 000 and 16 000 steps of h, at the step dt.
    let run = |stepper, dt: f64| {
        let mut c = start(stepper);
        let per = (h / dt).round() as usize;
        let mut out = Vec::new();
        for (k, steps) in [4000usize, 16_000].into_iter().enumerate() {
            let from = if k == 0 { 0 } else { 4000 };
            for _ in 0..(steps - from) * per {
                c.step(dt).unwrap();
            }
            out.push(c.heights().to_vec());
        }
        out
    };
    let exact = run(Stepper::Implicit, h / 16.0);
    let errors = |stepper, dt| {
        let got = run(stepper, dt);
        let worst = |k: usize| {
            got[k]
                .iter()
                .zip(&exact[k])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        (worst(0), worst(1))
    };
    let (plain, plain_late) = errors(Stepper::Explicit, h);
    let (plain_half, _) = errors(Stepper::Explicit, h / 2.0);
    let (corrected, corrected_late) = errors(Stepper::Implicit, h);
    let growth_plain = plain_late / plain;
    let growth_corrected = corrected_late / corrected;
    assert!(
        (3.0..5.5).contains(&(plain / plain_half)),
        "plain scheme: error {plain:e} at h, {plain_half:e} at h/2"
    );
    assert!(
        growth_plain > 2.0,
        "plain scheme: error grows {growth_plain}x over 4x the time"
    );
    assert!(
        growth_corrected < 1.5,
        "corrected: error grows {growth_corrected}x over 4x the time ({corrected:e} -> {corrected_late:e})"
    );
    assert!(
        corrected_late < 0.01 * plain_late,
        "corrected {corrected_late:e} vs plain {plain_late:e} after 16 000 steps"
    );
}

#[test]
fn tradeoff_lists_a_step_unstable_at_a_further_height_as_refused() {
    // 7e-6 s is within the stability limit of the gently compressed chain of a 2 mm drop but
    // beyond that of a 10 cm one: the setting is listed as refused, naming the further height's
    // failure, and the run goes on with the others.
    use leidenfrost_model::studies::{self, TradeoffPlan, TradeoffSetting};
    let plan = TradeoffPlan {
        height: 0.002,
        settings: vec![
            TradeoffSetting::fixed(Stepper::Implicit, 201, 7e-6),
            TradeoffSetting::fixed(Stepper::Implicit, 201, 1e-6),
        ],
        repeats: 1,
        error_heights: vec![0.1],
    };
    let (rows, refused) = studies::tradeoff(&ChainParams::default(), &plan).unwrap();
    assert_eq!(refused.len(), 1, "{refused:?}");
    assert_eq!(refused[0].dt, Some(7e-6));
    assert!(
        refused[0].reason.contains("further heights"),
        "{}",
        refused[0].reason
    );
    // The reference row and the stable setting, whose worst error covers the further height.
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1].dt, 1e-6);
    assert!(
        rows[1]
            .worst_rebound_error
            .is_some_and(|e| e.is_finite() && e < 0.01)
    );
}

#[test]
fn finishing_without_the_gap_s_spectrum_changes_nothing_else() {
    // The world's finish: the same impact, the same numbers bit for bit, no frequency.
    let cfg = ImpactConfig::new(0.035, true);
    let full = ImpactRun::start(&cfg).unwrap().finish().unwrap();
    let light = ImpactRun::start(&cfg)
        .unwrap()
        .finish_without_gap_frequency()
        .unwrap();
    let f = full
        .result
        .gap_frequency
        .expect("the hot impact's gap rings");
    assert!((1.0e3..5.0e3).contains(&f), "gap frequency {f} Hz");
    assert_eq!(light.result.gap_frequency, None);
    let mut light_result = light.result;
    light_result.gap_frequency = full.result.gap_frequency;
    light_result.wall_seconds = full.result.wall_seconds;
    assert_eq!(format!("{light_result:?}"), format!("{:?}", full.result));
    assert_eq!(light.gap_during_contact, full.gap_during_contact);
}
