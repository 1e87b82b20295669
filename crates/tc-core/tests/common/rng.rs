//! A deterministic generator (xorshift), so that a failing case is
//! reproducible from its seed.

pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407) | 1)
    }
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// Uniform in [0, 1).
    pub fn u(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [-1, 1).
    pub fn f(&mut self) -> f64 {
        self.u() * 2.0 - 1.0
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    /// Uniform integer in [lo, hi].
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.u() * (hi - lo + 1) as f64) as usize % (hi - lo + 1)
    }
    /// Log-uniform in [lo, hi].
    pub fn logu(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + self.u() * (hi.ln() - lo.ln())).exp()
    }
    /// 10^e with e uniform in [lo, hi].
    pub fn scale(&mut self, lo: i32, hi: i32) -> f64 {
        10f64.powf(lo as f64 + (self.f() * 0.5 + 0.5) * (hi - lo) as f64)
    }
}
