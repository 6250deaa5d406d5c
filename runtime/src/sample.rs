//! Deterministic pseudo-random samples (xorshift64) for benchmarks: the same states in
//! every run, made before timing.

/// A xorshift64 stream of uniform values in [lo, hi).
pub struct XorShift {
    state: u64,
    lo: f64,
    hi: f64,
}

impl XorShift {
    pub fn new(seed: u64, lo: f64, hi: f64) -> Self {
        XorShift { state: seed, lo, hi }
    }

    pub fn next_value(&mut self) -> f64 {
        let x = &mut self.state;
        *x ^= *x << 13;
        *x ^= *x >> 7;
        *x ^= *x << 17;
        self.lo + (self.hi - self.lo) * ((*x >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// An array of the next `N` values.
    pub fn array<const N: usize>(&mut self) -> [f64; N] {
        std::array::from_fn(|_| self.next_value())
    }
}
