//! Shared helpers of the integration tests: loading shipped models and a seeded generator.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use quasistatic::Pipeline;

/// Loads `models/NAME.ron`.
pub fn load(name: &str) -> Pipeline {
    let path = format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    Pipeline::load(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A small xorshift generator: uniform in [0, 1).
pub struct XorShift(u64);

impl XorShift {
    pub fn new(seed: u64) -> Self {
        XorShift(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    pub fn next(&mut self) -> f64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        (x >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [-a, a].
    pub fn symmetric(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next() - 1.0)
    }

    pub fn below(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }

    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
}
