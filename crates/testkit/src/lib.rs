//! The tests' one random number generator: a seeded xorshift, so that every run of every
//! crate's tests draws the same cases. A dev-dependency only; nothing in a library uses it.
//!
//! ```
//! let mut a = quasistatic_testkit::Rng::new(7);
//! let mut b = quasistatic_testkit::Rng::new(7);
//! assert_eq!(a.next_u64(), b.next_u64());
//! let x = a.uniform(-2.0, 3.0);
//! assert!((-2.0..3.0).contains(&x));
//! assert!(a.below(5) < 5);
//! ```

/// xorshift64 (Marsaglia's 13/7/17 triple): fast, deterministic, and good enough to draw test
/// cases; not for statistics.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator seeded with `seed` (a zero seed, which xorshift cannot leave, is replaced
    /// by a fixed non-zero one).
    pub fn new(seed: u64) -> Rng {
        Rng(if seed == 0 {
            0x9e37_79b9_7f4a_7c15
        } else {
            seed
        })
    }

    /// A generator seeded with `seed` spread over the bits (multiplied by the golden ratio's
    /// 64-bit constant, made odd), so that small consecutive seeds start far apart.
    pub fn mixed(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    /// Uniform in `[0, 1)`, with 53 random bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[a, b)`.
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    /// Uniform in `[-1, 1)`.
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }

    /// Uniform in `0..n` (`n > 0`; the modulo bias is negligible for test cases).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }

    /// Uniform in `[-a, a)`.
    pub fn within(&mut self, a: f64) -> f64 {
        a * self.symmetric()
    }

    /// An index uniform in `0..n` from [`Rng::unit`] (`n > 0`).
    pub fn index(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n.saturating_sub(1))
    }

    /// `v` in a random order (Fisher-Yates).
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.index(i + 1);
            v.swap(i, j);
        }
    }
}
