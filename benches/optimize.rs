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

/// The targets, measured in one run so that their ratios hold whatever the machine's
/// load: per Shrimp state the reduction (as `Pipeline::reduce` returns it, and into a kept
/// workspace as the chains run it), the exact chain (at most 3x the reduction) and the paper's
/// chain (at most 2x).
fn targets(c: &mut Criterion) {
    let p =
        Pipeline::load(format!("{}/models/shrimp.ron", env!("CARGO_MANIFEST_DIR"))).expect("loads");
    let exact = chain_of(vec![StageSpec::Exact(Default::default())]);
    let mut paper = Chain::paper();
    paper.settings.reference = false;
    for state in ["slope10", "step_front"] {
        let s = p.state(Some(state), &[]).expect("state");
        let mut group = c.benchmark_group(format!("targets/shrimp/{state}"));
        group.bench_function("reduction", |b| {
            b.iter(|| black_box(p.reduce(black_box(&s)).expect("reduces")))
        });
        // The same reduction into a kept workspace, as the chains run it (no allocation).
        let mut workspace = quasistatic::statics::ReductionWorkspace::default();
        group.bench_function("reduction_in_workspace", |b| {
            b.iter(|| {
                let reduced = p
                    .plan()
                    .reduce_in(p.model(), black_box(&s), &[], &mut workspace)
                    .expect("reduces");
                black_box(reduced.rows())
            })
        });
        group.bench_function("exact_chain", |b| {
            b.iter(|| black_box(p.optimize(black_box(&s), &exact).expect("runs")))
        });
        group.bench_function("paper_chain", |b| {
            b.iter(|| black_box(p.optimize(black_box(&s), &paper).expect("runs")))
        });
        group.finish();
    }
}

/// The exact stage with the friction-cone measure, where the level programs go to clarabel
/// (one solver per stage run, its data updated between the Dinkelbach steps): the rigid
/// Shrimp at step_front takes about nine cone programs.
fn cone(c: &mut Criterion) {
    let p = Pipeline::load(format!(
        "{}/models/shrimp_rigid.ron",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("loads");
    let s = p.state(Some("step_front"), &[]).expect("state");
    let mut exact = chain_of(vec![StageSpec::Exact(Default::default())]);
    exact.settings.measure = quasistatic::optimize::SlipMeasure::FrictionCone;
    let mut group = c.benchmark_group("cone/shrimp_rigid/step_front");
    group.sample_size(10);
    group.bench_function("exact", |b| {
        b.iter(|| black_box(p.optimize(black_box(&s), &exact).expect("runs")))
    });
    group.finish();
}

/// 1,000 Shrimp states, the exact chain, on a pool of one thread and of two (the target: at
/// least 1.7x on two cores).
fn batch_1000(c: &mut Criterion) {
    let p =
        Pipeline::load(format!("{}/models/shrimp.ron", env!("CARGO_MANIFEST_DIR"))).expect("loads");
    let states: Vec<_> = (0..1000)
        .map(|k| {
            let a = 0.3 * ((k as f64) * 0.37).sin();
            let b = 0.2 * ((k as f64) * 0.11).cos();
            p.state(
                None,
                &[
                    ("pitch", 0.1 * a),
                    ("delta_front", a),
                    ("delta_left_front", 0.5 * a + b),
                    ("delta_right_rear", b),
                ],
            )
            .expect("state")
        })
        .collect();
    let exact = chain_of(vec![StageSpec::Exact(Default::default())]);
    let mut group = c.benchmark_group("batch/shrimp_1000_states");
    group.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        let on = quasistatic::Parallelism::Pool(std::sync::Arc::new(pool));
        group.bench_function(format!("exact_chain_{threads}_threads"), |b| {
            b.iter(|| black_box(p.optimize_batch(black_box(&states), &exact, &on)))
        });
    }
    group.finish();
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
                    ("pitch", 0.1 * a),
                    ("delta_front", a),
                    ("delta_left_front", 0.5 * a),
                ],
            )
            .expect("state")
        })
        .collect();
    let mut paper = Chain::paper();
    paper.settings.reference = false;
    let mut group = c.benchmark_group("batch/shrimp_64_states");
    group.bench_function("paper_chain_parallel", |b| {
        b.iter(|| black_box(p.optimize_batch(black_box(&states), &paper, &Default::default())))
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
    targets = targets, per_model, cone, batch, batch_1000
}
criterion_main!(benches);
