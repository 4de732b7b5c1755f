//! Benchmarks of placement and traversal: one Shrimp placement on a step, and a 1,000-position
//! Shrimp traversal over a step with the exact chain, on one core and on all cores.

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use quasistatic::Pipeline;
use quasistatic::optimize::Chain;
use quasistatic::placement::{LiftCache, Rover, Station, Traversal, place};
use quasistatic::terrain::Terrain;
use std::hint::black_box;

fn traverse(c: &mut Criterion) {
    let p =
        Pipeline::load(format!("{}/models/shrimp.ron", env!("CARGO_MANIFEST_DIR"))).expect("loads");
    let model = p.model();
    let rover = Rover::new(model).expect("placeable");
    let step =
        Terrain::parse_arg("step:at=0.5,height=0.05", std::path::Path::new(".")).expect("terrain");
    let mut group = c.benchmark_group("traverse/shrimp/step_5cm");
    let at = Station {
        x: 0.23,
        ..Default::default()
    };
    group.bench_function("place_cold", |b| {
        b.iter(|| black_box(place(model, &rover, &step, black_box(at), None).expect("placed")))
    });
    let chains = vec![quasistatic::NamedChain::new("exact", Chain::exact())];
    let lifts = LiftCache::new();
    let t = Traversal::new(
        model,
        p.plan(),
        &rover,
        &step,
        &chains,
        &lifts,
        Default::default(),
    );
    let stations: Vec<Station> = (0..1000)
        .map(|i| Station {
            x: 0.001 * i as f64,
            ..Default::default()
        })
        .collect();
    group.sample_size(10);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    group.bench_function("1000_positions_exact_one_core", |b| {
        b.iter(|| one.install(|| black_box(t.run(&stations, &|| {}).expect("runs"))))
    });
    group.bench_function("1000_positions_exact_all_cores", |b| {
        b.iter(|| black_box(t.run(&stations, &|| {}).expect("runs")))
    });
    group.finish();
}

criterion_group!(benches, traverse);
criterion_main!(benches);
