//! Benchmarks of the wheel-terrain contact: one traversal of 1,000 wheel positions along x over
//! each kind of terrain, upright and tilted (the caller evaluates about 100 contacts per
//! placement for 6 wheels).

#![allow(clippy::expect_used)]

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use quasistatic_terrain::{Terrain, Wheel};

/// Positions of a traversal.
const POSITIONS: usize = 1000;

fn traversal(c: &mut Criterion) {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/terrain");
    let here = Path::new(".");
    let terrains = [
        ("flat", Terrain::flat()),
        (
            "step",
            Terrain::parse_arg("step:at=0.5,height=0.1", here).expect("parses"),
        ),
        (
            "one_side_step",
            Terrain::load_file(models.join("one_side_step.ron")).expect("loads"),
        ),
        (
            "stairs_100",
            Terrain::parse_arg("stairs:at=0.6,rise=0.01,run=0.03,count=100", here).expect("parses"),
        ),
        (
            "profile",
            Terrain::load_file(models.join("profile.ron")).expect("loads"),
        ),
        (
            "sine",
            Terrain::load_file(models.join("bumps.ron")).expect("loads"),
        ),
        (
            "height_map",
            Terrain::load_file(models.join("mound.ron")).expect("loads"),
        ),
    ];
    let r = 0.1;
    for (tilt_name, axle) in [("upright", [0.0, 1.0, 0.0]), ("tilted", [0.02, 0.995, 0.1])] {
        let mut group = c.benchmark_group(format!("contact/{tilt_name}"));
        for (name, terrain) in &terrains {
            let wheels: Vec<Wheel> = (0..POSITIONS)
                .map(|k| {
                    let x = 0.3 + 3.2 * k as f64 / POSITIONS as f64;
                    let z = terrain.height(x, 0.2).expect("on the terrain") + r + 0.01;
                    Wheel::new([x, 0.2, z], axle, r)
                })
                .collect();
            group.bench_function(format!("{name}/{POSITIONS}_positions"), |b| {
                b.iter(|| {
                    for w in &wheels {
                        black_box(terrain.contact(black_box(w)).expect("contact"));
                    }
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, traversal);
criterion_main!(benches);
