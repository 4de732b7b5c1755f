//! Benchmarks of what a design sweep and rolling resistance cost against the optimisations
//! they run (issue 24's targets, as ratios measured in one run):
//! - `designs/shrimp`: 100 designs of the Shrimp (motor limit and body mass), two states each,
//!   with the exact chain, on one thread: through `Pipeline::sweep` (each design sharing the
//!   model's structure), against the same 200 optimisations on pipelines built beforehand,
//!   and against the designs validated and planned in full (what a sweep did before).
//! - `rolling/rocker_bogie`: the exact chain at two states, with the model's rolling
//!   resistance and with it removed from the same model.

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use quasistatic::capability::sweep::{Design, Metric};
use quasistatic::optimize::Chain;
use quasistatic::{Parallelism, Pipeline};
use std::hint::black_box;

const STATES: [&str; 2] = ["slope10", "step_front"];

fn model_path(name: &str) -> String {
    format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"))
}

/// The exact chain at the named states of `p`, as a sweep row computes them.
fn optimise_states(p: &Pipeline, states: &[&str], chain: &Chain) {
    for name in states {
        let state = p.state(Some(name), &[]).expect("a state");
        black_box(p.optimize(&state, chain).expect("runs"));
    }
}

fn designs(c: &mut Criterion) {
    let path = model_path("shrimp");
    let base = Pipeline::load(&path).expect("loads");
    let text = std::fs::read_to_string(&path).expect("reads");
    let designs: Vec<Design> = (0..10)
        .flat_map(|i| {
            (0..10).map(move |k| {
                vec![
                    ("max_trq".to_string(), 0.4 + 0.05 * i as f64),
                    ("m_body".to_string(), 2.0 + 0.1 * k as f64),
                ]
            })
        })
        .collect();
    let chain = Chain::exact();
    let metric = Metric::Optimize {
        states: STATES.iter().map(|s| Some(s.to_string())).collect(),
        chain: chain.clone(),
    };
    let mut group = c.benchmark_group("designs/shrimp");
    group.sample_size(20);
    group.bench_function("sweep_100_designs_2_states_one_core", |b| {
        b.iter(|| {
            black_box(
                base.sweep(&designs, &metric, &[], &Parallelism::Sequential)
                    .expect("runs"),
            )
        })
    });
    let built: Vec<Pipeline> = designs
        .iter()
        .map(|d| base.with_parameters(d).expect("a design"))
        .collect();
    group.bench_function("the_same_200_optimisations_one_core", |b| {
        b.iter(|| {
            for p in &built {
                optimise_states(p, &STATES, &chain);
            }
        })
    });
    group.bench_function("100_designs_validated_in_full_2_states", |b| {
        b.iter(|| {
            for d in &designs {
                let model = quasistatic::model::load_str_with(&text, &path, d).expect("loads");
                optimise_states(&Pipeline::new(model), &STATES, &chain);
            }
        })
    });
    group.finish();
}

fn rolling(c: &mut Criterion) {
    let with = Pipeline::load(model_path("rocker_bogie")).expect("loads");
    let mut spec = with.model().spec().clone();
    for contact in &mut spec.contacts {
        contact.rolling = None;
    }
    let without = Pipeline::new(quasistatic::model::from_spec(&spec).expect("valid"));
    let chain = Chain::exact();
    let mut group = c.benchmark_group("rolling/rocker_bogie");
    for state in ["slope10", "step_left_front"] {
        for (name, p) in [("rolling", &with), ("no_rolling", &without)] {
            let s = p.state(Some(state), &[]).expect("a state");
            group.bench_function(format!("exact_{state}_{name}"), |b| {
                b.iter(|| black_box(p.optimize(&s, &chain).expect("runs")))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, designs, rolling);
criterion_main!(benches);
