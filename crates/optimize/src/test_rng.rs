//! The tests' random numbers: a seeded xorshift, so that every run draws the same cases.

/// xorshift, uniform in [-1, 1).
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    /// The next number.
    pub(crate) fn next(&mut self) -> f64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        2.0 * ((x >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
}
