//! Deterministic random numbers for the simulation: SplitMix64 streams keyed by (seed, agent,
//! purpose), so that an agent's draws depend on neither the thread count nor the other agents.
//!
//! Written here rather than taken from `rand`: the project needs a handful of draws with a
//! value-stable, documented sequence (saved scenarios must rerun bit for bit across versions),
//! and SplitMix64 is a dozen lines.

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, fast, well-mixed 64-bit generator, enough
/// for placing slots and spreading initial states. Not for cryptography.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator started at `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// An independent stream for (`seed`, `id`, `purpose`): the three are mixed through the
    /// generator's finaliser so that nearby ids give unrelated streams.
    pub fn stream(seed: u64, id: u64, purpose: u64) -> Self {
        let mut g = Self::new(seed);
        let a = g.next_u64() ^ id.wrapping_mul(0xD1B5_4A32_D192_ED03);
        let mut g = Self::new(a);
        let b = g.next_u64() ^ purpose.wrapping_mul(0x8CB9_2BA7_2F3D_8DD7);
        Self::new(Self::new(b).next_u64())
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform draw in [0, 1) with 53 random bits.
    pub fn next_unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform draw in [−1, 1).
    pub fn next_symmetric(&mut self) -> f64 {
        2.0 * self.next_unit() - 1.0
    }
}

/// Stream purpose: start spread of follower k (generated formations).
pub const STREAM_START: u64 = 1;
/// Stream purpose: slot of follower k in the `random` pattern.
pub const STREAM_SLOT: u64 = 2;
/// Stream purpose: the Dryden turbulence noise of agent k (fixed-wing plant).
pub const STREAM_TURBULENCE: u64 = 3;

impl SplitMix64 {
    /// A standard normal draw (Box–Muller, the cosine branch; two uniforms per draw).
    pub fn next_gaussian(&mut self) -> f64 {
        let u1 = 1.0 - self.next_unit(); // in (0, 1], so ln is finite
        let u2 = self.next_unit();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 200 000 draws: mean 0 and variance 1 to within 1 %, symmetric tails.
    #[test]
    fn gaussian_draws_have_unit_variance() {
        let mut g = SplitMix64::stream(7, 3, 11);
        let n = 200_000;
        let (mut sum, mut sq, mut beyond) = (0.0, 0.0, 0usize);
        for _ in 0..n {
            let x = g.next_gaussian();
            assert!(x.is_finite());
            sum += x;
            sq += x * x;
            if x.abs() > 1.959_964 {
                beyond += 1;
            }
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
        // P(|x| > 1.96) = 5 %.
        let tail = beyond as f64 / n as f64;
        assert!((tail - 0.05).abs() < 0.003, "{tail}");
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(SplitMix64::stream(1, 2, 3), |g, _| Some(g.next_u64()))
            .collect();
        let b: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(SplitMix64::stream(1, 2, 3), |g, _| Some(g.next_u64()))
            .collect();
        let c: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(SplitMix64::stream(1, 3, 3), |g, _| Some(g.next_u64()))
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
