//! numpy's default bit generator, PCG64 (XSL-RR 128/64), and `Generator.random()`'s double, so that a draw
//! made natively consumes and yields exactly what `numpy.random.Generator(PCG64(seed))` would. The state
//! crosses the boundary as numpy's own `bit_generator.state` integers (`state`, `inc`), both ways.

use pyo3::prelude::*;

const MULT: u128 = (2549297995355413924u128 << 64) | 4865540595714422341u128;

/// PCG64 as numpy implements it (`pcg64.h`, `pcg64_random_r`): advance, then XSL-RR output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pcg64 {
    pub state: u128,
    pub inc: u128,
}

impl Pcg64 {
    pub fn new(state: u128, inc: u128) -> Self {
        Pcg64 { state, inc }
    }

    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_mul(MULT).wrapping_add(self.inc);
        let s = self.state;
        let rot = (s >> 122) as u32;
        let x = ((s >> 64) as u64) ^ (s as u64);
        x.rotate_right(rot)
    }

    /// `Generator.random()`: 53 random bits as a double in [0, 1).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9007199254740992.0)
    }
}

/// Draw `n` doubles from a PCG64 state; returns them and the state after (`state`, `inc` as numpy gives them).
#[pyfunction]
fn pcg64_random(state: u128, inc: u128, n: usize) -> (Vec<f64>, u128) {
    let mut g = Pcg64::new(state, inc);
    let v = (0..n).map(|_| g.next_f64()).collect();
    (v, g.state)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(pcg64_random, m)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// numpy 2: `np.random.PCG64(0).state` and the first `Generator.random()` of that seed.
    #[test]
    fn matches_numpy_seed_zero() {
        let mut g = Pcg64::new(
            35399562948360463058890781895381311971,
            87136372517582989555478159403783844777,
        );
        let x = g.next_f64();
        assert_eq!(x.to_bits(), 0.6369616873214543f64.to_bits());
    }
}
