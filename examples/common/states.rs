//! Random closed states of a model for the onboard campaign and benchmark: every independent
//! state variable (attitude, joint and contact angles) within ±0.3 rad of its default, drawn
//! by a small deterministic generator (xorshift) so that runs are repeatable, and the loops
//! closed (draws whose loops do not close are skipped).

use quasistatic::model::{Model, State};

/// A repeatable generator of uniform numbers in [-1, 1).
pub struct Uniform(u64);

impl Uniform {
    /// The generator with the campaign's seed.
    pub fn new() -> Uniform {
        Uniform(0x9e37_79b9_7f4a_7c15)
    }

    /// The next number.
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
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
