//! Benchmarks of the numeric reduction per state (the once-per-model plan is built outside the
//! timed loop): ThreeWheels, Shrimp, and generated rovers of 10, 100 and 1,000 parts; and the
//! printing of the equations of generated rovers.

#![allow(clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use quasistatic::Pipeline;
use std::hint::black_box;

fn shipped(c: &mut Criterion) {
    let mut group = c.benchmark_group("reduce");
    for (name, state) in [("three_wheels", "slope10"), ("shrimp", "slope10")] {
        let p = Pipeline::load(format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR")))
            .expect("shipped model loads");
        let s = p.state(Some(state), &[]).expect("state exists");
        group.bench_function(name, |b| {
            b.iter(|| black_box(p.reduce(black_box(&s)).expect("reduces")))
        });
    }
    group.finish();
}

fn generated(c: &mut Criterion) {
    let mut group = c.benchmark_group("reduce_generated");
    for modules in [3usize, 33, 333] {
        let model = quasistatic::families::bogie_train(modules).expect("generated model validates");
        let parts = model.parts().len();
        let p = Pipeline::new(model);
        let s = p
            .state(None, &[("pitch", 0.05), ("roll", 0.02)])
            .expect("state");
        group.bench_with_input(BenchmarkId::from_parameter(parts), &s, |b, s| {
            b.iter(|| black_box(p.reduce(black_box(s)).expect("reduces")))
        });
    }
    group.finish();
}

fn plan(c: &mut Criterion) {
    let model =
        quasistatic::model::load_file(format!("{}/models/shrimp.ron", env!("CARGO_MANIFEST_DIR")))
            .expect("loads");
    c.bench_function("plan/shrimp", |b| {
        b.iter(|| black_box(quasistatic::statics::ReductionPlan::new(black_box(&model))))
    });
}

/// Printing the equations of generated rovers of about 100 and 1,000 parts: the equations
/// (simplified, as compiled) built once, then the text with its legend and per-part views.
fn print(c: &mut Criterion) {
    use quasistatic::statics::{Equations, equations::Names};
    let mut group = c.benchmark_group("equations_print");
    group.sample_size(10);
    for modules in [33usize, 333] {
        let model = quasistatic::families::bogie_train(modules).expect("generated model validates");
        let parts = model.parts().len();
        let equations = Equations::new(&model);
        group.bench_with_input(BenchmarkId::new("text", parts), &equations, |b, e| {
            b.iter(|| black_box(e.to_text(Names::Short)))
        });
        group.bench_with_input(BenchmarkId::new("build_and_text", parts), &model, |b, m| {
            b.iter(|| black_box(Equations::new(black_box(m)).to_text(Names::Short)))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = shipped, generated, plan, print
}
criterion_main!(benches);
