//! One hot 3.5 cm impact: default settings against the explicit dt = 1e-8 s references.
//!
//! `cargo bench --bench impact` (the ratio of two medians of one run is the speed-up of the
//! defaults). `plain_reference_dt1e-8` is the yardstick of the README's figures: the paper's
//! explicit scheme as a straight loop (`chain::plain_reference`); `reference_explicit_dt1e-8`
//! is the general explicit stepper at the same step (the same trajectory, slower: it bisects
//! its stability limit as the compression changes).

use criterion::{Criterion, criterion_group, criterion_main};
use leidenfrost::chain::{Chain, ChainParams, ImpactConfig, Stepper, plain_reference, run_impact};
use leidenfrost::material::ContactArea;
use leidenfrost::studies::REFERENCE_DT;
use std::hint::black_box;

fn hot_impact(c: &mut Criterion) {
    for (group_name, law) in [
        ("hot_impact_3.5cm", ContactArea::PlaneCut),
        ("hot_impact_3.5cm_printed", ContactArea::Printed),
    ] {
        let mut group = c.benchmark_group(group_name);
        group.sample_size(10);
        let mut default = ImpactConfig::new(0.035, true);
        default.params.contact_area = law;
        group.bench_function("default", |b| {
            b.iter(|| {
                run_impact(black_box(&default))
                    .unwrap()
                    .result
                    .rebound_height
            })
        });
        group.bench_function("plain_reference_dt1e-8", |b| {
            b.iter(|| {
                plain_reference(black_box(&default), REFERENCE_DT)
                    .unwrap()
                    .rebound_height
            })
        });
        if law == ContactArea::PlaneCut {
            let mut reference = default.clone();
            reference.numerics.stepper = Stepper::Explicit;
            reference.numerics.dt = Some(REFERENCE_DT);
            group.bench_function("reference_explicit_dt1e-8", |b| {
                b.iter(|| {
                    run_impact(black_box(&reference))
                        .unwrap()
                        .result
                        .rebound_height
                })
            });
        }
        group.finish();
    }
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
