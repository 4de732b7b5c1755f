//! The onboard allocator allocates nothing at a step: counted by an instrumented global
//! allocator over steps at many Shrimp states, with every status the states reach (its crate
//! is `no_std` without `alloc`, so this guards the test harness's view of the same fact and
//! any future dependency).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{Rng, load};
use quasistatic::compile::{CompileSettings, compile};
use quasistatic_onboard::{Allocator, required_f64s};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

#[test]
fn an_onboard_step_and_estimate_allocate_nothing() {
    let pipeline = load("shrimp");
    let model = pipeline.model();
    let blob = compile(model, pipeline.plan(), &CompileSettings::default()).unwrap();
    let mut memory = vec![0.0; required_f64s(&blob).unwrap()];
    let mut allocator = Allocator::new(&blob, &mut memory).unwrap();
    let mut rng = Rng::new(25);
    let dependent: Vec<usize> = model.closure().dependent().collect();
    let mut states = Vec::new();
    while states.len() < 300 {
        let mut s = model.default_state();
        for k in 0..s.values.len() {
            if !dependent.contains(&k) {
                s.values[k] += rng.within(0.3);
            }
        }
        if model.close(&mut s).is_ok() {
            states.push(s.values);
        }
    }
    // Some states the allocator refuses, so that those paths are counted too.
    let mut open = states[0].clone();
    open[dependent[0]] += 0.1;
    states.push(open);
    states.push(vec![f64::NAN; states[0].len()]);
    let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
    let mut sensed = states[0].clone();
    let mut encoders = [0.0; 6];
    let region = Region::new(GLOBAL);
    let mut certified = 0;
    for (k, s) in states.iter().enumerate() {
        certified += usize::from(allocator.allocate(s, &mut torques, &mut normals).certified);
        // The odometry too, a sample per step (every wheel rolled a little).
        encoders.iter_mut().for_each(|e| *e = 0.01 * k as f64);
        allocator.estimate(&mut sensed, &encoders);
    }
    let stats = region.change();
    assert_eq!(
        (stats.allocations, stats.reallocations),
        (0, 0),
        "{stats:?}"
    );
    assert!(certified >= 290, "{certified}");
}
