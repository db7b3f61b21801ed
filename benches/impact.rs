//! One hot 3.5 cm impact: default settings against the explicit dt = 1e-8 s reference.
//!
//! `cargo bench --bench impact` (the ratio of the two medians is the speed-up of the defaults).

use criterion::{Criterion, criterion_group, criterion_main};
use leidenfrost::chain::{Chain, ChainParams, ImpactConfig, Stepper, run_impact};
use std::hint::black_box;

fn hot_impact(c: &mut Criterion) {
    let mut group = c.benchmark_group("hot_impact_3.5cm");
    group.sample_size(10);
    let default = ImpactConfig::new(0.035, true);
    group.bench_function("default", |b| {
        b.iter(|| {
            run_impact(black_box(&default))
                .unwrap()
                .result
                .rebound_height
        })
    });
    let mut reference = ImpactConfig::new(0.035, true);
    reference.numerics.stepper = Stepper::Explicit;
    reference.numerics.dt = Some(1e-8);
    group.bench_function("reference_explicit_dt1e-8", |b| {
        b.iter(|| {
            run_impact(black_box(&reference))
                .unwrap()
                .result
                .rebound_height
        })
    });
    group.finish();
}

/// The step alone: 1000 steps of 1 us of a free, ringing N = 201 chain (no plate), so the
/// cost per mass and step is the median over 201 000.
fn chain_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain_step");
    let p = ChainParams::default();
    let mut chain = Chain::new(p, Stepper::Implicit, false, false, 0.01, 0.0).unwrap();
    for (i, v) in chain.velocities_mut().iter_mut().enumerate() {
        *v = 0.3 * (i as f64 * 0.37).sin();
    }
    group.bench_function("free_n201_1000_steps", |b| {
        b.iter(|| {
            for _ in 0..1000 {
                chain.step(black_box(1e-6)).unwrap();
            }
            chain.gap()
        })
    });
    group.finish();
}

criterion_group!(benches, hot_impact, chain_step);
criterion_main!(benches);
