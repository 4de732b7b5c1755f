//! Random closed states of a model for the onboard campaign and benchmark: every independent
//! state variable (attitude, joint and contact angles) within ±0.3 rad of its default, drawn
//! by the tests' seeded generator so that runs are repeatable, and the loops
//! closed (draws whose loops do not close are skipped).

use quasistatic::model::{Model, State};

/// The campaign's generator (its seed).
pub fn generator() -> quasistatic_testkit::Rng {
    quasistatic_testkit::Rng::new(0x9e37_79b9_7f4a_7c15)
}

/// `count` closed states: each independent variable its default plus `offset(k, step)` (rad),
/// `step` counting the draws from 1.
pub fn closed_states(
    model: &Model,
    count: usize,
    mut offset: impl FnMut(usize, usize) -> f64,
) -> Vec<State> {
    let dependent: Vec<usize> = model.closure().dependent().collect();
    let mut states = Vec::with_capacity(count);
    let mut step = 0usize;
    while states.len() < count {
        let mut s = model.default_state();
        step += 1;
        for k in 0..s.values.len() {
            if !dependent.contains(&k) {
                s.values[k] += offset(k, step);
            }
        }
        if model.close(&mut s).is_ok() {
            states.push(s);
        }
    }
    states
}
