//! The per-state path allocates nothing after the first state: the reduction, the solution
//! space and the torque problem built in a [`Workspace`], counted by an instrumented global
//! allocator (this test binary's own), over random states of every shipped model. The
//! binary has this one test: the counter sees all threads.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_optimize::{ChainSettings, Workspace};
use quasistatic_statics::{ReductionPlan, ReductionWorkspace, SolutionScratch, SolutionSpace};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn states(model: &quasistatic_model::Model, n: usize) -> Vec<quasistatic_model::State> {
    // Deterministic states around the default: contact angles and attitude varied.
    let mut out = Vec::new();
    for k in 0..n {
        let mut state = model.default_state();
        let dependent: Vec<usize> = model.closure().dependent().collect();
        for (i, var) in model.state_variables().iter().enumerate() {
            if !dependent.contains(&i) {
                let x = 0.15 * ((k * 7 + i * 3) as f64 * 0.61).sin();
                model.set(&mut state, &var.name, x).unwrap();
            }
        }
        if model.close(&mut state).is_ok() {
            out.push(state);
        }
    }
    out
}

// The counter is global: it counts every thread's allocations, so this binary holds this one
// test and nothing runs beside it (a second test here made it fail at random).
#[test]
fn the_per_state_path_allocates_nothing_after_the_first_state() {
    for name in ["three_wheels", "shrimp", "rocker_bogie", "shrimp_rigid"] {
        let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
        let model = quasistatic_model::load_file(&path).unwrap();
        let plan = ReductionPlan::new(&model);
        let states = states(&model, 20);
        assert!(states.len() >= 10, "{name}: too few states");
        let settings = ChainSettings::default();
        let rolling = vec![0.0; plan.rolling_inputs()];
        let unknowns = &plan.equations().unknowns()[..plan.interest()];
        let mut reduction = ReductionWorkspace::default();
        let mut space = SolutionSpace::default();
        let mut scratch = SolutionScratch::default();
        let mut workspace = Workspace::new();
        // The first state grows the buffers.
        let first = &states[0];
        plan.reduce_in(&model, first, &rolling, &mut reduction)
            .unwrap()
            .solution_space_into(unknowns, &mut space, &mut scratch)
            .unwrap();
        workspace
            .problem_at(&model, &plan, first, &rolling, &settings)
            .unwrap();
        let mut dims = 0;
        let region = Region::new(GLOBAL);
        for state in &states[1..] {
            let reduced = plan
                .reduce_in(&model, state, &rolling, &mut reduction)
                .unwrap();
            reduced
                .solution_space_into(unknowns, &mut space, &mut scratch)
                .unwrap();
            if let Ok(problem) = workspace.problem_at(&model, &plan, state, &rolling, &settings) {
                dims += problem.dim() + problem.constraints().len();
            }
        }
        let stats = region.change();
        assert_eq!(
            (stats.allocations, stats.reallocations),
            (0, 0),
            "{name}: {stats:?} over {} states",
            states.len() - 1
        );
        assert!(dims > 0);
        // The counter counts: a problem built the allocating way does allocate.
        let region = Region::new(GLOBAL);
        let problem =
            quasistatic_optimize::problem_at(&model, &plan, &states[1], &rolling, &settings)
                .unwrap();
        assert!(region.change().allocations > 0);
        drop(problem);
    }
}
