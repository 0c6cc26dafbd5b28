//! numpy's `Generator` over PCG64 as the tactics draw from it: `random()` (doubles), `integers(n)` (Lemire's
//! bounded 32-bit draw, numpy's default for a range below 2^32) and `uniform(a, b)`, with the bit generator's
//! whole state (`state`, `inc`, and the buffered half-word `has_uint32`/`uinteger` that 32-bit draws keep), so a
//! stream drawn natively continues in numpy exactly where it left off, and back.

use crate::rng::Pcg64;

/// The state of `numpy.random.Generator(PCG64(...))` as `bit_generator.state` gives it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GenState {
    pub pcg: Pcg64,
    pub has_uint32: bool,
    pub uinteger: u32,
}

impl GenState {
    pub fn new(state: u128, inc: u128, has_uint32: bool, uinteger: u32) -> Self {
        GenState { pcg: Pcg64::new(state, inc), has_uint32, uinteger }
    }

    /// `Generator.random()`.
    #[inline]
    pub fn random(&mut self) -> f64 {
        self.pcg.next_f64()
    }

    /// numpy's `pcg64_next32`: the low half of a fresh 64-bit draw, keeping the high half for the next call.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        if self.has_uint32 {
            self.has_uint32 = false;
            return self.uinteger;
        }
        let next = self.pcg.next_u64();
        self.has_uint32 = true;
        self.uinteger = (next >> 32) as u32;
        (next & 0xffff_ffff) as u32
    }

    /// `Generator.integers(n)` for 1 <= n <= 2^32 (numpy's `random_bounded_uint64_fill` with Lemire's rejection,
    /// `use_masked=False`): a uniform integer in [0, n).
    pub fn integers(&mut self, n: u64) -> u64 {
        assert!(n >= 1 && n <= 1u64 << 32, "integers({n}) outside the 32-bit path");
        let rng = n - 1;
        if rng == 0 {
            return 0;
        }
        if rng == 0xffff_ffff {
            return self.next_u32() as u64;
        }
        let rng = rng as u32;
        let rng_excl = rng.wrapping_add(1);
        let mut m = (self.next_u32() as u64) * (rng_excl as u64);
        let mut leftover = (m & 0xffff_ffff) as u32;
        if leftover < rng_excl {
            let threshold = (u32::MAX - rng) % rng_excl;
            while leftover < threshold {
                m = (self.next_u32() as u64) * (rng_excl as u64);
                leftover = (m & 0xffff_ffff) as u32;
            }
        }
        m >> 32
    }

    /// `Generator.uniform(low, high)` for scalars: `low + (high - low) * random()` (numpy's `random_uniform`).
    #[inline]
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        let range = high - low;
        low + range * self.random()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// numpy 2: `Generator(PCG64(0))`: `integers(7)` five times -> [5, 4, 3, 2, 2]... checked from Python in
    /// tests/test_native_tactics.py over many seeds; here only that the buffer alternates halves.
    #[test]
    fn next_u32_uses_both_halves() {
        let mut g = GenState::new(1, 3, false, 0);
        let mut h = g;
        let lo = g.next_u32();
        let hi = g.next_u32();
        let w = h.pcg.next_u64();
        assert_eq!((lo as u64) | ((hi as u64) << 32), w);
        assert!(!g.has_uint32);
        h.has_uint32 = false;
        assert_eq!(g.pcg, h.pcg);
    }
}
