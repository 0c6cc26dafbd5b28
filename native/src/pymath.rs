//! CPython 3.11's float functions where they are not the C library's: bit-identical results need the same
//! algorithm, not just the same formula. `math.hypot` is CPython's own correctly rounded `vector_norm`;
//! Python's `%` on floats takes the sign of the divisor. `math.sin`, `cos`, `atan2`, `sqrt` are the C
//! library's (Rust's `f64` methods call the same glibc functions at run time).

/// `math.hypot(x, y)` as CPython 3.11 computes it (Modules/mathmodule.c, `vector_norm` for two coordinates,
/// written out for two: the same operations in the same order, without the loop and the slice).
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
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
    h / scale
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

#[inline]
fn dl_fast_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    (x, (a - x) + b)
}

#[inline]
fn dl_mul(x: f64, y: f64) -> (f64, f64) {
    let z = x * y;
    (z, x.mul_add(y, -z))
}

/// The exponent `frexp` gives (x = m * 2^e, 0.5 <= m < 1), for finite non-zero x.
fn frexp_exp(x: f64) -> i32 {
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i32;
    if e == 0 {
        // subnormal: normalise first
        let y = x * f64::from_bits(0x4350000000000000); // 2^54
        return frexp_exp(y) - 54;
    }
    e - 1022
}

/// 2^e exactly, as `ldexp(1.0, e)` (subnormal below 2^-1022: vector_norm's scale for the largest floats).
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
    fn py_mod_sign_of_divisor() {
        assert_eq!(py_mod(-1.0, 3.0), 2.0);
        assert_eq!(py_mod(1.0, -3.0), -2.0);
        assert_eq!(py_mod(-0.0, 3.0).to_bits(), 0.0f64.to_bits());
    }
}
