//! `f64` to text with exactly the bytes of `core::fmt`, faster: `{:.N}` ([`write_fixed`]),
//! `{:.Ne}` ([`write_sci`]) and `{}` ([`write_display`]).
//!
//! # Why
//! `timeseries.csv` of a 36-h run is 129 600 rows of eight numbers; with `format!` it cost as
//! much as a tenth of the mission's physics. Its bytes must not change (recordings and tables
//! are compared with `cmp`), so these functions print what `core::fmt` prints.
//!
//! # How
//! A finite `f64` is exactly `±m · 2^e` with integer `m < 2^53`. Its decimal rounding to a
//! fixed number of fractional digits is `round(m · 10^N · 2^e)`, and to `N + 1` significant
//! digits `round(m · 2^e / 10^(k − N))` with `k` the decimal exponent: integer arithmetic in
//! `u128`, exact, rounding the exact binary value half to even as `core::fmt` does (its
//! `format_exact`). Values whose products do not fit in 128 bits (magnitudes beyond ≈ 1e16 for
//! fixed notation, exponents beyond ±22 for scientific), NaN and the infinities are handed to
//! `core::fmt` itself. `{}` has a fast path for integers below 2⁵³ only (the shortest round-trip
//! digits of such a value are its integer digits); everything else goes to `core::fmt`.
//!
//! The test `tests/identical.rs` compares each function with `format!` on millions of values
//! (random bit patterns, ties such as `k/128`, subnormals, signed zeros, powers of ten and their
//! neighbours, values that round up to the next power of ten).

use std::fmt::Write;

/// The largest precision with a fast path (`10^17 · 2^53 < 2^110`).
pub const MAX_FAST_PRECISION: usize = 17;

/// `10^i` for `i` in `0..=38`.
const POW10: [u128; 39] = {
    let mut t = [1u128; 39];
    let mut i = 1;
    while i < 39 {
        t[i] = t[i - 1] * 10;
        i += 1;
    }
    t
};

/// `(negative, m, e)` with `|v| = m · 2^e` exactly, for a finite `v`.
fn decompose(v: f64) -> (bool, u64, i32) {
    let bits = v.to_bits();
    let negative = bits >> 63 != 0;
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    if biased == 0 {
        (negative, fraction, -1074)
    } else {
        (negative, fraction | (1 << 52), biased - 1075)
    }
}

/// `round(num / 2^shift)`, half to even.
fn shift_round(num: u128, shift: u32) -> u128 {
    if shift == 0 {
        return num;
    }
    if shift >= 128 {
        // Callers keep num < 2^127 ≤ 2^(shift − 1): below one half.
        return 0;
    }
    let q = num >> shift;
    let r = num & ((1u128 << shift) - 1);
    let half = 1u128 << (shift - 1);
    q + u128::from(r > half || (r == half && q & 1 == 1))
}

/// `round(m · 2^e / 10^d)`, half to even, or `None` when it does not fit the exact arithmetic.
fn scaled_round(m: u64, e: i32, d: i32) -> Option<u128> {
    let mut num = u128::from(m);
    if d < 0 {
        // m < 2^53 and 10^22 < 2^74: the product stays below 2^127.
        let p = usize::try_from(-d).ok().filter(|&p| p <= 22)?;
        num *= POW10[p];
    }
    if e > 0 {
        let e = e as u32;
        if num.leading_zeros() <= e {
            return None;
        }
        num <<= e;
    }
    if d <= 0 {
        return Some(if e < 0 {
            shift_round(num, e.unsigned_abs())
        } else {
            num
        });
    }
    let mut den = POW10[usize::try_from(d).ok().filter(|&d| d <= 38)?];
    if e < 0 {
        let shift = e.unsigned_abs();
        // Keep den < 2^127 so that the remainder comparison cannot overflow.
        if den.leading_zeros() <= shift + 1 {
            return None;
        }
        den <<= shift;
    }
    let q = num / den;
    let r = num % den;
    let rest = den - r;
    Some(q + u128::from(r > rest || (r == rest && q & 1 == 1)))
}

/// Appends the decimal digits of `n`, at least `min_digits` of them (zero-padded on the left),
/// with a `.` before the last `fraction_digits` when that is non-zero.
fn push_digits(out: &mut String, n: u128, min_digits: usize, fraction_digits: usize) {
    let mut buf = [0u8; 48];
    let mut at = buf.len();
    let mut written = 0;
    let mut push = |digit: u8, at: &mut usize, written: &mut usize| {
        *at -= 1;
        buf[*at] = b'0' + digit;
        *written += 1;
        if fraction_digits > 0 && *written == fraction_digits {
            *at -= 1;
            buf[*at] = b'.';
        }
    };
    if let Ok(mut small) = u64::try_from(n) {
        while small > 0 {
            push((small % 10) as u8, &mut at, &mut written);
            small /= 10;
        }
    } else {
        let mut big = n;
        while big > 0 {
            push((big % 10) as u8, &mut at, &mut written);
            big /= 10;
        }
    }
    while written < min_digits {
        push(0, &mut at, &mut written);
    }
    // Only ASCII digits and '.' were written.
    out.push_str(std::str::from_utf8(&buf[at..]).unwrap_or_default());
}

/// Appends `v` as `format!("{v:.precision$}")` would.
pub fn write_fixed(out: &mut String, v: f64, precision: usize) {
    if precision <= MAX_FAST_PRECISION && v.is_finite() {
        let (negative, m, e) = decompose(v);
        if let Some(n) = scaled_round(m, e, -(precision as i32)) {
            if negative {
                out.push('-');
            }
            push_digits(out, n, precision + 1, precision);
            return;
        }
    }
    // Beyond the fast path's range, or NaN and the infinities: core::fmt itself.
    let _ = write!(out, "{v:.precision$}");
}

/// Appends `v` as `format!("{v:.precision$e}")` would.
pub fn write_sci(out: &mut String, v: f64, precision: usize) {
    if precision <= MAX_FAST_PRECISION && v.is_finite() {
        let (negative, m, e) = decompose(v);
        if m == 0 {
            if negative {
                out.push('-');
            }
            push_digits(out, 0, precision + 1, precision);
            out.push_str("e0");
            return;
        }
        let lowest = POW10[precision];
        let beyond = POW10[precision + 1];
        // The decimal exponent k: 10^k ≤ |v| (rounded to precision + 1 digits) < 10^(k+1).
        // log10 may be off by one near powers of ten; the digit count corrects it.
        let mut k = v.abs().log10().floor() as i32;
        for _ in 0..4 {
            let Some(n) = scaled_round(m, e, k - precision as i32) else {
                break;
            };
            if n >= beyond {
                k += 1;
            } else if n < lowest {
                k -= 1;
            } else {
                // A too-high k can still give `lowest` by rounding up (9.999…e-8 on the 1e-7
                // grid): the value's own exponent is the lower one when its digits fit there.
                let Some(finer) = scaled_round(m, e, k - 1 - precision as i32) else {
                    break;
                };
                let (n, k) = if finer < beyond {
                    (finer, k - 1)
                } else {
                    (n, k)
                };
                if negative {
                    out.push('-');
                }
                push_digits(out, n, precision + 1, precision);
                out.push('e');
                let _ = write!(out, "{k}");
                return;
            }
        }
    }
    let _ = write!(out, "{v:.precision$e}");
}

/// Appends `v` as `format!("{v}")` would (shortest round-trip digits, no exponent).
pub fn write_display(out: &mut String, v: f64) {
    // An integer below 2^53: its shortest round-trip digits are its integer digits.
    const EXACT: f64 = 9_007_199_254_740_992.0;
    if v.abs() < EXACT && v.fract() == 0.0 {
        if v.is_sign_negative() {
            out.push('-');
        }
        push_digits(out, v.abs() as u128, 1, 0);
        return;
    }
    let _ = write!(out, "{v}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decompose_is_exact() {
        for v in [1.0, 0.1, -3.5, f64::MIN_POSITIVE, 5e-324, f64::MAX] {
            let (negative, m, e) = decompose(v);
            assert_eq!(negative, v < 0.0);
            // Rebuild by exact scaling (powi of 2 is exact in range).
            let back = m as f64 * 2f64.powi(e);
            assert_eq!(back, v.abs(), "{v:e}");
        }
    }

    #[test]
    fn rounding_is_half_to_even() {
        // 5/2 = 2.5 → 2, 7/2 = 3.5 → 4, 5/4 = 1.25 → 1.
        assert_eq!(shift_round(5, 1), 2);
        assert_eq!(shift_round(7, 1), 4);
        assert_eq!(shift_round(5, 2), 1);
        assert_eq!(scaled_round(25, 0, 1), Some(2));
        assert_eq!(scaled_round(35, 0, 1), Some(4));
        assert_eq!(scaled_round(36, 0, 1), Some(4));
    }
}
