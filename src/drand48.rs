//! A bit-exact replacement for the C library's `drand48()` / `srand48()`.
//!
//! Ebert's chapter fills its noise lattice (WRITE_NOISE.C) and the offset table of
//! `make_tables` with `drand48()`. Reproducing those tables exactly means reproducing
//! the generator exactly: the 48-bit linear congruential generator
//! `X(n+1) = (a·X(n) + c) mod 2^48` with `a = 0x5DEECE66D` and `c = 0xB`, whose
//! output is `X / 2^48` as a double in `[0, 1)`.

/// The multiplier `a` of the drand48 recurrence.
pub(crate) const MULTIPLIER: u64 = 0x5_DEEC_E66D;
/// The increment `c` of the drand48 recurrence.
pub(crate) const INCREMENT: u64 = 0xB;
/// The state that the System V / POSIX specification gives the generator before any
/// `srand48` call (`X0 = 0x1234ABCD330E`), as on the SGI and BSD systems of the chapter's
/// time. glibc departs from it and starts from state 0; we follow the specification, so
/// that the lattice is the one the book's machines produced.
pub(crate) const UNSEEDED_STATE: u64 = 0x1234_ABCD_330E;
/// The low 16 bits that `srand48(s)` puts below the seed: the state becomes `(s << 16) | 0x330E`.
pub(crate) const SEED_LOW_BITS: u64 = 0x330E;
const MASK_48: u64 = (1 << 48) - 1;

/// The drand48 generator: 48 bits of state, one double per call.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Drand48 {
    state: u64,
}

impl Default for Drand48 {
    /// The generator as a C program finds it before any call to `srand48`.
    fn default() -> Self {
        Self {
            state: UNSEEDED_STATE,
        }
    }
}

impl Drand48 {
    /// The generator after `srand48(seed)`: only the low 32 bits of the seed are used,
    /// as in glibc, where `srand48` takes a `long` and keeps its low 32 bits.
    pub fn seeded(seed: i64) -> Self {
        let low32 = (seed as u64) & 0xFFFF_FFFF;
        Self {
            state: (low32 << 16) | SEED_LOW_BITS,
        }
    }

    /// The next value of `drand48()`, uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        self.state = self.state.wrapping_mul(MULTIPLIER).wrapping_add(INCREMENT) & MASK_48;
        self.state as f64 / (1u64 << 48) as f64
    }

    /// The raw 48-bit state, e.g. to check it against another implementation.
    pub fn state(&self) -> u64 {
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first three `drand48()` values from the specification's initial state
    /// (what BSD libc and the SGI libc print without `srand48`; glibc starts from 0).
    #[test]
    fn unseeded_matches_specification() {
        let mut r = Drand48::default();
        let want = [0.396464773760275, 0.840485369411425, 0.353336097245244];
        for w in want {
            let v = r.next_f64();
            assert!((v - w).abs() < 1e-15, "{v} vs {w}");
        }
    }

    /// glibc after `srand48(42)`: 0.744525000061007, 0.342701478718908, 0.111085282444161.
    #[test]
    fn seeded_matches_glibc() {
        let mut r = Drand48::seeded(42);
        let want = [0.744525000061007, 0.342701478718908, 0.111085282444161];
        for w in want {
            let v = r.next_f64();
            assert!((v - w).abs() < 1e-15, "{v} vs {w}");
        }
    }

    /// glibc keeps the low 32 bits of the `long` seed: checked with glibc 2.36.
    #[test]
    fn seed_uses_low_32_bits_like_glibc() {
        let v = Drand48::seeded(-7).next_f64();
        assert!((v - 0.075211875447170).abs() < 1e-15, "{v}");
        let v = Drand48::seeded(0x12_3456_7890).next_f64();
        assert!((v - 0.162568579501571).abs() < 1e-15, "{v}");
    }

    #[test]
    fn values_stay_in_unit_interval() {
        let mut r = Drand48::seeded(-7);
        for _ in 0..100_000 {
            let v = r.next_f64();
            assert!((0.0..1.0).contains(&v));
        }
    }
}
