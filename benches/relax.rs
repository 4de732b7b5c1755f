//! Benchmark of the isostatic design assistant: the suggestions for the rigid Shrimp
//! (hyperstatism 21), each re-analysed at random states.

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use quasistatic::mobility::relax::{RelaxSettings, suggest};
use std::hint::black_box;

fn relax(c: &mut Criterion) {
    let model = quasistatic::model::load_file(format!(
        "{}/models/shrimp_rigid.ron",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("loads");
    let state = model.default_state();
    let mut group = c.benchmark_group("relax/shrimp_rigid");
    group.sample_size(10);
    group.bench_function("three_suggestions", |b| {
        b.iter(|| black_box(suggest(&model, &state, &RelaxSettings::default()).expect("runs")))
    });
    group.finish();
}

criterion_group!(benches, relax);
criterion_main!(benches);
