//! Benchmarks of the once-per-model stages over generated rovers of growing size: the rank
//! analysis (`mobility`) at 10, 100 and 1,000 parts, and model load (parse and validation),
//! equations and reduction plan at 1,000 and 10,000 parts. Each should grow about linearly.

#![allow(clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use quasistatic::families::{bogie_train, wheeled_chain};
use quasistatic::mobility::{MobilitySettings, analyse};
use quasistatic::statics::ReductionPlan;
use std::hint::black_box;
use std::time::Duration;

fn mobility(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling/mobility");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(2));
    for modules in [3usize, 33, 333] {
        for (family, model) in [
            ("bogie_train", bogie_train(modules).expect("builds")),
            ("wheeled_chain", wheeled_chain(modules).expect("builds")),
        ] {
            let state = model.default_state();
            let parts = model.parts().len();
            group.bench_with_input(BenchmarkId::new(family, parts), &model, |b, m| {
                b.iter(|| {
                    black_box(analyse(m, &state, &MobilitySettings::default()).expect("runs"))
                })
            });
        }
    }
    group.finish();
}

fn load_and_plan(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling/load_equations_plan");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    for modules in [333usize, 3333] {
        let text = bogie_train(modules)
            .expect("builds")
            .spec()
            .to_ron()
            .expect("writes");
        let parts = 1 + 3 * modules;
        group.bench_with_input(BenchmarkId::new("bogie_train", parts), &text, |b, t| {
            b.iter(|| {
                let model = quasistatic::model::load_str(t, "generated.ron").expect("loads");
                black_box(ReductionPlan::new(&model))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, mobility, load_and_plan);
criterion_main!(benches);
