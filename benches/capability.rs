//! Benchmarks of the capability analyses: the Shrimp's climbing envelope over 30 step heights
//! with the exact chain on all cores and on one (issue 24's target: two cores at least 1.6x
//! one), and a sweep of 100 designs (gradeability) on all cores.

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use quasistatic::Pipeline;
use quasistatic::capability::{ClimbSettings, Obstacle, gradeability};
use quasistatic::optimize::Chain;
use rayon::prelude::*;
use std::hint::black_box;

fn capability(c: &mut Criterion) {
    let path = format!("{}/models/shrimp.ron", env!("CARGO_MANIFEST_DIR"));
    let p = Pipeline::load(&path).expect("loads");
    let chains = [quasistatic::NamedChain::exact()];
    let settings = ClimbSettings {
        obstacle: Obstacle::Step,
        heights: (1..=30)
            .map(|k| 0.005 * k as f64)
            .collect::<Vec<_>>()
            .into(),
        mus: vec![0.8],
        spacing: None,
        refine: 0,
    };
    let mut group = c.benchmark_group("capability/shrimp");
    group.sample_size(10);
    group.bench_function("climb_30_heights_exact", |b| {
        b.iter(|| black_box(p.climb(&chains, &settings).expect("runs")))
    });
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    group.bench_function("climb_30_heights_exact_one_core", |b| {
        b.iter(|| one.install(|| black_box(p.climb(&chains, &settings).expect("runs"))))
    });
    let designs: Vec<Vec<(String, f64)>> = (0..10)
        .flat_map(|i| {
            (0..10).map(move |k| {
                vec![
                    ("max_trq".to_string(), 0.2 + 0.05 * i as f64),
                    ("m_body".to_string(), 2.0 + 0.1 * k as f64),
                ]
            })
        })
        .collect();
    let exact = Chain::exact();
    group.bench_function("sweep_100_designs_gradeability", |b| {
        b.iter(|| {
            let rows: Vec<_> = designs
                .par_iter()
                .map(|d| {
                    let q = Pipeline::load_with(&path, d).expect("loads");
                    gradeability(q.model(), q.plan(), &exact, &[0.8]).expect("runs")
                })
                .collect();
            black_box(rows)
        })
    });
    group.finish();
}

criterion_group!(benches, capability);
criterion_main!(benches);
