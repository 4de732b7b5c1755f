//! Benchmarks of the onboard allocator (`quasistatic-onboard`) per control step against the
//! desktop exact chain on the same states: `onboard/MODEL/STATE/{onboard,desktop_exact}`; and
//! the odometry's estimate per sample (`onboard/MODEL/STATE/estimate`), every wheel's encoder
//! 0.05 rad further at each sample, above the least travel, so that every sample estimates.

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use quasistatic::Pipeline;
use quasistatic::compile::{CompileSettings, compile};
use quasistatic::optimize::Chain;
use quasistatic_onboard::{Allocator, required_f64s};
use std::hint::black_box;

fn per_state(c: &mut Criterion) {
    for (name, state) in [
        ("shrimp", "slope10"),
        ("shrimp", "step_front"),
        ("three_wheels", "slope10"),
    ] {
        let p = Pipeline::load(format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR")))
            .expect("loads");
        let s = p.state(Some(state), &[]).expect("state");
        let blob = compile(p.model(), p.plan(), &CompileSettings::default()).expect("compiles");
        let mut memory = vec![0.0; required_f64s(&blob).expect("loads")];
        let mut allocator = Allocator::new(&blob, &mut memory).expect("loads");
        let (mut torques, mut normals) = (
            vec![0.0; allocator.sizes().motors],
            vec![0.0; allocator.sizes().wheels],
        );
        let mut group = c.benchmark_group(format!("onboard/{name}/{state}"));
        group.bench_function("onboard", |b| {
            b.iter(|| {
                black_box(allocator.allocate(black_box(&s.values), &mut torques, &mut normals))
            })
        });
        let mut sensed = s.values.clone();
        let mut encoders = vec![0.0; allocator.sizes().wheels];
        group.bench_function("estimate", |b| {
            b.iter(|| {
                encoders.iter_mut().for_each(|e| *e += 0.05);
                black_box(allocator.estimate(black_box(&mut sensed), &encoders))
            })
        });
        let exact = Chain::exact();
        group.bench_function("desktop_exact", |b| {
            b.iter(|| black_box(p.optimize(black_box(&s), &exact).expect("runs")))
        });
        group.finish();
    }
}

criterion_group!(benches, per_state);
criterion_main!(benches);
