//! Benchmarks of the optimiser per state: each stage of the paper's chain, the paper's chain,
//! the certified optimum, on ThreeWheels and Shrimp, and the batch API over many states.

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use quasistatic::Pipeline;
use quasistatic::optimize::{Chain, StageSpec};
use std::hint::black_box;

fn chain_of(stages: Vec<StageSpec>) -> Chain {
    let mut chain = Chain::of(stages).expect("default stage settings are valid");
    chain.settings.reference = false;
    chain
}

fn per_model(c: &mut Criterion) {
    for (name, state) in [
        ("three_wheels", "step_front"),
        ("shrimp", "step_front"),
        ("three_wheels", "slope10"),
        ("shrimp", "slope10"),
    ] {
        let p = Pipeline::load(format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR")))
            .expect("loads");
        let s = p.state(Some(state), &[]).expect("state");
        let mut group = c.benchmark_group(format!("optimize/{name}/{state}"));
        let mut paper = Chain::paper();
        paper.settings.reference = false;
        group.bench_function("paper_chain", |b| {
            b.iter(|| black_box(p.optimize(black_box(&s), &paper).expect("runs")))
        });
        let exact = chain_of(vec![StageSpec::Exact(Default::default())]);
        group.bench_function("exact", |b| {
            b.iter(|| black_box(p.optimize(black_box(&s), &exact).expect("runs")))
        });
        let stages = [
            (
                "equal_torques",
                vec![StageSpec::EqualTorques(Default::default())],
            ),
            (
                "equal_torques+fixed_point",
                vec![
                    StageSpec::EqualTorques(Default::default()),
                    StageSpec::FixedPoint(Default::default()),
                ],
            ),
            ("simplex", vec![StageSpec::Simplex(Default::default())]),
            (
                "simplex+gradient",
                vec![
                    StageSpec::Simplex(Default::default()),
                    StageSpec::Gradient(Default::default()),
                ],
            ),
        ];
        for (label, st) in stages {
            let chain = chain_of(st);
            group.bench_function(label, |b| {
                b.iter(|| black_box(p.optimize(black_box(&s), &chain).expect("runs")))
            });
        }
        group.finish();
    }
}

fn batch(c: &mut Criterion) {
    let p =
        Pipeline::load(format!("{}/models/shrimp.ron", env!("CARGO_MANIFEST_DIR"))).expect("loads");
    let states: Vec<_> = (0..64)
        .map(|k| {
            let a = 0.3 * ((k as f64) * 0.37).sin();
            p.state(
                None,
                &[
                    &format!("pitch={}", 0.1 * a),
                    &format!("delta_front={a}"),
                    &format!("delta_left_front={}", 0.5 * a),
                ],
            )
            .expect("state")
        })
        .collect();
    let mut paper = Chain::paper();
    paper.settings.reference = false;
    let mut group = c.benchmark_group("batch/shrimp_64_states");
    group.bench_function("paper_chain_parallel", |b| {
        b.iter(|| black_box(p.optimize_batch(black_box(&states), &paper)))
    });
    group.bench_function("paper_chain_sequential", |b| {
        b.iter(|| {
            black_box(
                states
                    .iter()
                    .map(|s| p.optimize(s, &paper))
                    .collect::<Vec<_>>(),
            )
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1));
    targets = per_model, batch
}
criterion_main!(benches);
