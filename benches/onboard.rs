//! Benchmarks of the onboard allocator (`quasistatic-onboard`) per control step against the
//! desktop exact chain on the same states: `onboard/MODEL/STATE/{onboard,desktop_exact}` (and
//! `onboard_cold` for the rocker-bogie, whose rolling resistance a cold step linearises from
//! none); and
//! the odometry's estimate per sample (`onboard/MODEL/STATE/estimate`), every wheel's encoder
//! 0.05 rad further at each sample, above the least travel, so that every sample estimates;
//! and the worst steps found (`onboard/shrimp/{most_pivots,most_lps}_of_20000/cold`): of
//! 20,000 random closed Shrimp states (the campaign's), the ones whose cold step (no start from
//! a last answer) makes the most simplex pivots and solves the most LPs, timed cold.

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use quasistatic::Pipeline;
use quasistatic::compile::{CompileSettings, compile};
use quasistatic::optimize::Chain;
use quasistatic_onboard::{Allocator, Report, required_f64s};
use std::hint::black_box;

#[path = "../examples/common/states.rs"]
mod states;

/// The compiled rover and the memory its allocator needs.
fn compiled(p: &Pipeline) -> (Vec<u8>, Vec<f64>) {
    let blob = compile(p.model(), p.plan(), &CompileSettings::default()).expect("compiles");
    let memory = vec![0.0; required_f64s(&blob).expect("loads")];
    (blob, memory)
}

/// The torque and normal-force arrays of a step.
fn outputs(a: &Allocator) -> (Vec<f64>, Vec<f64>) {
    (vec![0.0; a.sizes().motors], vec![0.0; a.sizes().wheels])
}

fn per_state(c: &mut Criterion) {
    for (name, state) in [
        ("shrimp", "slope10"),
        ("shrimp", "step_front"),
        ("three_wheels", "slope10"),
        ("rocker_bogie", "slope10"),
    ] {
        let p = Pipeline::load(format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR")))
            .expect("loads");
        let s = p.state(Some(state), &[]).expect("state");
        let (blob, mut memory) = compiled(&p);
        let mut allocator = Allocator::new(&blob, &mut memory).expect("loads");
        let (mut torques, mut normals) = outputs(&allocator);
        let mut group = c.benchmark_group(format!("onboard/{name}/{state}"));
        group.bench_function("onboard", |b| {
            b.iter(|| {
                black_box(allocator.allocate(black_box(&s.values), &mut torques, &mut normals))
            })
        });
        if allocator.sizes().rolling > 0 {
            // With rolling resistance a cold step linearises from none (a warm one from the
            // last answer's normal forces, once here).
            group.bench_function("onboard_cold", |b| {
                b.iter(|| {
                    allocator.cold_start();
                    black_box(allocator.allocate(black_box(&s.values), &mut torques, &mut normals))
                })
            });
        }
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

fn worst_step(c: &mut Criterion) {
    let p =
        Pipeline::load(format!("{}/models/shrimp.ron", env!("CARGO_MANIFEST_DIR"))).expect("loads");
    let (blob, mut memory) = compiled(&p);
    let mut allocator = Allocator::new(&blob, &mut memory).expect("loads");
    let (mut torques, mut normals) = outputs(&allocator);
    let mut uniform = states::generator();
    let candidates = states::closed_states(p.model(), 20_000, |_, _| 0.3 * uniform.symmetric());
    // The steps' work beyond the fixed tape and reduction: their LPs and pivots (timing each
    // candidate would pick the one the host preempted).
    let reports: Vec<_> = candidates
        .iter()
        .map(|s| {
            allocator.cold_start();
            allocator.allocate(&s.values, &mut torques, &mut normals)
        })
        .collect();
    for (what, key) in [
        (
            "most_pivots",
            (|r: &Report| (r.pivots, r.lps)) as fn(&Report) -> (u32, u32),
        ),
        ("most_lps", |r: &Report| (r.lps, r.pivots)),
    ] {
        let k = (0..reports.len())
            .max_by_key(|&k| key(&reports[k]))
            .expect("states");
        let (state, r) = (&candidates[k], reports[k]);
        eprintln!(
            "{what} of 20000: {} pivots, {} LPs, {:?}",
            r.pivots, r.lps, r.status
        );
        c.bench_function(&format!("onboard/shrimp/{what}_of_20000/cold"), |b| {
            b.iter(|| {
                allocator.cold_start();
                black_box(allocator.allocate(black_box(&state.values), &mut torques, &mut normals))
            })
        });
    }
}

criterion_group!(benches, per_state, worst_step);
criterion_main!(benches);
