//! Fuzzes the whole pipeline with model files: the input bytes, as UTF-8 text, are loaded as a
//! model and, when they load, run through the mobility analysis (for models of at most 40
//! parts), the reduction and the paper's chain at the default state. No stage may panic, and a
//! `solved` result must be one: finite numbers, torques within the motor limits,
//! `N_i >= n_min`, the full per-part equilibrium with the internal forces recovered, a passed
//! verification. An `infeasible` result must say by how much.
//!
//! `tests/mutation.rs` is the bounded, deterministic version that CI runs.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quasistatic::Pipeline;
use quasistatic::optimize::{Chain, ChainStatus};

// The re-checks of a solved report, shared with the integration tests.
#[path = "../../tests/common/mod.rs"]
mod common;

/// Models with more parts than this skip the (dense) mobility analysis.
const MOBILITY_MAX_PARTS: usize = 40;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(model) = quasistatic::model::load_str(text, "fuzz.ron") else {
        return;
    };
    let p = Pipeline::new(model);
    let state = p.model().default_state();
    if p.model().parts().len() <= MOBILITY_MAX_PARTS {
        let _ = p.mobility(&state);
    }
    if p.reduce(&state).is_err() {
        return;
    }
    let chain = Chain::paper();
    let Ok(report) = p.optimize(&state, &chain) else {
        return;
    };
    match report.status {
        ChainStatus::Solved => {
            let defects = common::solved_defects(
                &p,
                &state,
                &report,
                p.plan().motor_limits(),
                chain.settings.n_min,
            );
            assert!(
                defects.is_empty(),
                "solved at the default state, but: {defects:#?}"
            );
        }
        ChainStatus::Infeasible => {
            let least = report.infeasibility.as_ref().map(|i| i.least_violation);
            assert!(
                least.is_some_and(|v| v > 0.0),
                "infeasible without a positive least violation: {least:?}"
            );
        }
        _ => {}
    }
});
