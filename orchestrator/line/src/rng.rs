//! A small, versioned pseudo-random generator (SplitMix64), so a seed gives the same record on every
//! platform and with every dependency version (the bytes of a record are part of its reproducibility).

/// SplitMix64 (Steele, Lea, Flood 2014): 64-bit state, passes BigCrush, trivially seekable by key.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// A stream keyed by a seed and a list of labels (channel, segment, …): independent streams for
    /// independent parts of the record, each reproducible without generating the others.
    pub fn keyed(seed: u64, keys: &[u64]) -> Rng {
        let mut r = Rng { state: seed ^ 0x5851_F42D_4C95_7F2D };
        for &k in keys {
            r.state = r.next_u64() ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
        r.next_u64();
        r
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    /// Exponential with the given mean (Poisson-process spacing).
    pub fn exponential(&mut self, mean: f64) -> f64 {
        -mean * (1.0 - self.uniform()).ln()
    }

    /// Log-uniform in [a, b] (a, b > 0): equal probability per decade.
    pub fn log_uniform(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.uniform()).exp()
    }
}
