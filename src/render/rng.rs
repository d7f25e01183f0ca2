//! Per-ray random numbers: a SplitMix64 stream seeded from the image seed, the pixel and
//! the sample, so images do not depend on the number of threads.

/// A small, fast generator (SplitMix64).
pub struct Rng(u64);

impl Rng {
    /// The stream of pixel `(x, y)`, sample `s`, under `seed`.
    pub fn for_sample(seed: u64, x: u32, y: u32, s: u32) -> Self {
        let mut r = Rng(seed
            ^ ((x as u64) << 40 ^ (y as u64) << 16 ^ s as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        r.next_u64();
        r
    }

    /// A stream of its own, from this one's state and `salt`, leaving this one as it is
    /// (numbers drawn from it do not move this stream's).
    pub fn split(&self, salt: u64) -> Rng {
        let mut r = Rng(self.0 ^ salt.wrapping_mul(0xD1B5_4A32_D192_ED03));
        r.next_u64();
        r
    }

    /// The next 64 bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in [0, 1).
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_and_reproducible() {
        let mut a = Rng::for_sample(1, 2, 3, 4);
        let mut b = Rng::for_sample(1, 2, 3, 4);
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let v = a.next_f32();
            assert_eq!(v, b.next_f32());
            assert!((0.0..1.0).contains(&v));
            sum += v as f64;
        }
        assert!((sum / 10_000.0 - 0.5).abs() < 0.02);
        assert_ne!(
            Rng::for_sample(1, 2, 3, 5).next_u64(),
            Rng::for_sample(1, 2, 3, 4).next_u64()
        );
    }
}
