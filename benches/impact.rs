//! One hot 3.5 cm impact: default settings against the explicit dt = 1e-8 s reference.
//!
//! `cargo bench --bench impact` (the ratio of the two medians is the speed-up of the defaults).

use criterion::{Criterion, criterion_group, criterion_main};
use leidenfrost::chain::{ImpactConfig, Stepper, run_impact};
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

criterion_group!(benches, hot_impact);
criterion_main!(benches);
