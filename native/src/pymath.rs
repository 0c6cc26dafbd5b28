//! CPython 3.11's float functions where they are not the C library's: bit-identical results need the same
//! algorithm, not just the same formula. `math.hypot` is CPython's own correctly rounded `vector_norm`;
//! Python's `%` on floats takes the sign of the divisor. `math.sin`, `cos`, `atan2`, `sqrt` are the C
//! library's (Rust's `f64` methods call the same glibc functions at run time).

/// `math.hypot(x, y)` as CPython 3.11 computes it (Modules/mathmodule.c, `vector_norm` for two coordinates,
/// written out for two: the same operations in the same order, without the loop and the slice). The fused
/// multiply-adds of its exact products run as the CPU's instruction where it has one (checked once at run
/// time): an FMA is exactly rounded either way, so the result is the same bit for bit, at a fraction of the
/// cost of the out-of-line software call `f64::mul_add` is without the target feature (the planner's hottest
/// Rust function before: ~75 calls per 6 v 6 expansion).
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has the FMA instructions (checked just above)
            return unsafe { hypot_fma(x, y) };
        }
    }
    hypot_body(x, y)
}

/// [`hypot`] compiled with the FMA instructions enabled.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn hypot_fma(x: f64, y: f64) -> f64 {
    hypot_body(x, y)
}

#[inline(always)]
fn hypot_body(x: f64, y: f64) -> f64 {
    let ax = x.abs();
    let ay = y.abs();
    // math_hypot: an infinity wins over a NaN
    if ax.is_infinite() || ay.is_infinite() {
        return f64::INFINITY;
    }
    if ax.is_nan() || ay.is_nan() {
        return f64::NAN;
    }
    let max = ax.max(ay);
    if max == 0.0 {
        return max;
    }
    let max_e = frexp_exp(max);
    if max_e < -1023 {
        return vector_norm(&mut [ax, ay], max);
    }
    let scale = ldexp1(-max_e);
    let (hi1, lo1) = dl_mul(ax * scale, ax * scale);
    let (csum1, s1) = dl_fast_sum(1.0, hi1);
    let frac1 = 0.0 + lo1;
    let frac2 = 0.0 + s1;
    let (hi2, lo2) = dl_mul(ay * scale, ay * scale);
    let (csum2, s2) = dl_fast_sum(csum1, hi2);
    let frac1 = frac1 + lo2;
    let frac2 = frac2 + s2;
    let mut h = (csum2 - 1.0 + (frac1 + frac2)).sqrt();
    let (hi3, lo3) = dl_mul(-h, h);
    let (csum3, s3) = dl_fast_sum(csum2, hi3);
    let frac1 = frac1 + lo3;
    let frac2 = frac2 + s3;
    let r = csum3 - 1.0 + (frac1 + frac2);
    h += r / (2.0 * h);
    // h / 2^-max_e, as a product by 2^max_e where that is a normal double: both are the exact scaling
    // rounded once, so the same bits, and a product is several times quicker than a division
    if max_e <= 1023 {
        h * ldexp1(max_e)
    } else {
        h / scale
    }
}

/// The general `vector_norm` (n coordinates; a subnormal largest one divides by it), as CPython 3.11 has it.
fn vector_norm(vec: &mut [f64], max: f64) -> f64 {
    if max == 0.0 || vec.len() <= 1 {
        return max;
    }
    let max_e = frexp_exp(max);
    if max_e < -1023 {
        // 3.11: ldexp(1.0, -max_e) would overflow, so divide by max instead (Neumaier summation)
        let mut csum = 1.0f64;
        let mut frac = 0.0f64;
        for &v in vec.iter() {
            let mut x = v / max;
            x = x * x;
            let old = csum;
            csum += x;
            frac += (old - csum) + x;
        }
        return max * (csum - 1.0 + frac).sqrt();
    }
    let scale = ldexp1(-max_e);
    let mut csum = 1.0f64;
    let mut frac1 = 0.0f64;
    let mut frac2 = 0.0f64;
    for &v in vec.iter() {
        let x = v * scale;
        let (hi, lo) = dl_mul(x, x);
        let (s_hi, s_lo) = dl_fast_sum(csum, hi);
        csum = s_hi;
        frac1 += lo;
        frac2 += s_lo;
    }
    let mut h = (csum - 1.0 + (frac1 + frac2)).sqrt();
    let (hi, lo) = dl_mul(-h, h);
    let (s_hi, s_lo) = dl_fast_sum(csum, hi);
    csum = s_hi;
    frac1 += lo;
    frac2 += s_lo;
    let x = csum - 1.0 + (frac1 + frac2);
    h += x / (2.0 * h);
    h / scale
}

#[inline(always)]
fn dl_fast_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    (x, (a - x) + b)
}

#[inline(always)]
fn dl_mul(x: f64, y: f64) -> (f64, f64) {
    let z = x * y;
    (z, x.mul_add(y, -z))
}

/// The exponent `frexp` gives (x = m * 2^e, 0.5 <= m < 1), for finite non-zero x.
#[inline(always)]
fn frexp_exp(x: f64) -> i32 {
    let e = ((x.to_bits() >> 52) & 0x7ff) as i32;
    if e == 0 {
        // subnormal: normalise first (x * 2^54 is exact and normal)
        let y = x * f64::from_bits(0x4350000000000000);
        return ((y.to_bits() >> 52) & 0x7ff) as i32 - 1022 - 54;
    }
    e - 1022
}

/// 2^e exactly, as `ldexp(1.0, e)` (subnormal below 2^-1022: vector_norm's scale for the largest floats).
#[inline(always)]
fn ldexp1(e: i32) -> f64 {
    if (-1022..=1023).contains(&e) {
        f64::from_bits(((e + 1023) as u64) << 52)
    } else if (-1074..-1022).contains(&e) {
        f64::from_bits(1u64 << (e + 1074))
    } else if e < -1074 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// Python's `a % b` for floats (the result has the sign of `b`; `fmod` then a correction, as floatobject.c).
pub fn py_mod(a: f64, b: f64) -> f64 {
    let mut m = a % b; // C fmod
    if m != 0.0 {
        if (b < 0.0) != (m < 0.0) {
            m += b;
        }
    } else {
        m = 0.0f64.copysign(b);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hypot_special_values() {
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert_eq!(hypot(0.0, 0.0), 0.0);
        assert_eq!(hypot(-0.0, 2.0), 2.0);
        assert!(hypot(f64::NAN, 1.0).is_nan());
        assert_eq!(hypot(f64::NAN, f64::INFINITY), f64::INFINITY);
    }

    #[test]
    fn hypot_with_fma_instructions_matches_the_portable_path() {
        // the run-time FMA path against the body compiled without the target feature (software fma), bit
        // for bit, over seeded random pairs across magnitudes, signs, subnormals and near-equal coordinates
        let mut s = 0x9e3779b97f4a7c15u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut pairs = vec![(3.0, 4.0), (1e-310, 3e-310), (5e-324, 0.0), (1e300, 1e300), (f64::MAX, 1.0),
                             (0.1, 0.2), (-0.0, 1e-320), (1.0, 1.0 + f64::EPSILON)];
        for _ in 0..200_000 {
            let (a, b) = (next(), next());
            let x = f64::from_bits(a & 0x3ff0_ffff_ffff_ffff | (a >> 63) << 63) * 2f64.powi((b % 64) as i32 - 32);
            let y = x * (1.0 + (b >> 11) as f64 / (1u64 << 53) as f64) - if b & 1 == 0 { 0.0 } else { x * 0.5 };
            pairs.push((x, y));
            pairs.push((f64::from_bits(a >> 1), f64::from_bits(b >> 1)));
        }
        for (x, y) in pairs {
            assert_eq!(hypot(x, y).to_bits(), hypot_body(x, y).to_bits(), "hypot({x:e}, {y:e})");
        }
    }

    #[test]
    fn py_mod_sign_of_divisor() {
        assert_eq!(py_mod(-1.0, 3.0), 2.0);
        assert_eq!(py_mod(1.0, -3.0), -2.0);
        assert_eq!(py_mod(-0.0, 3.0).to_bits(), 0.0f64.to_bits());
    }
}
