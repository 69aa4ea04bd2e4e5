//! Every function prints the bytes of `core::fmt`, on values chosen to break a formatter:
//! random bit patterns over the whole range, random values of the magnitudes a time series
//! holds, exact ties (`k/2^j`), subnormals, signed zeros, NaN and infinities, powers of ten and
//! their neighbours, and values just below a rounding to the next power of ten.

use adcs_numfmt::{write_display, write_fixed, write_sci};

/// SplitMix64: a reproducible stream of 64-bit patterns without a dependency.
struct Bits(u64);

impl Bits {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Hand-picked values and the neighbours (one ulp each side) of each.
fn special_values() -> Vec<f64> {
    let mut base = vec![
        0.0,
        -0.0,
        f64::NAN,
        -f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MIN_POSITIVE,
        f64::MIN_POSITIVE / 3.0,
        5e-324,
        -5e-324,
        f64::MAX,
        f64::MIN,
        f64::EPSILON,
        1e-7,
        -1e-7,
        5e-7,
        1e21,
        1e22,
        1e23,
        9_007_199_254_740_992.0,
        9_007_199_254_740_993.0,
        0.5,
        1.5,
        2.5,
        -2.5,
        0.125,
        0.0078125,
        0.9999995,
        9.9999995,
        99.9999995,
        999_999.5,
        9_999_999.5,
        0.1,
        0.2,
        0.3,
        1.0 / 3.0,
        2.0 / 3.0,
        180.0,
        -180.0,
        359.9999995,
        86_400.0,
        129_600.0,
        std::f64::consts::PI,
        std::f64::consts::E,
    ];
    for p in -30..=30 {
        base.push(10f64.powi(p));
        base.push(-(10f64.powi(p)));
        // Values that round up to the next power of ten at 6 and 7 digits.
        base.push(10f64.powi(p) * 0.99999995);
        base.push(10f64.powi(p) * 0.999_999_95);
        base.push(10f64.powi(p) * 9.9999995);
    }
    // Exact binary ties of the sixth decimal and of coarser ones: k / 2^j.
    for j in 1..=24 {
        for k in [1u64, 3, 5, 7, 9, 11, 13, 15, 125, 1_000_001, 7_777_777] {
            base.push(k as f64 / (1u64 << j) as f64);
            base.push(-(k as f64) / (1u64 << j) as f64);
        }
    }
    let mut out = Vec::with_capacity(base.len() * 3);
    for v in base {
        out.push(v);
        if v.is_finite() {
            out.push(f64::from_bits(v.to_bits().wrapping_add(1)));
            if v.to_bits() & !(1u64 << 63) != 0 {
                out.push(f64::from_bits(v.to_bits() - 1));
            }
        }
    }
    out
}

/// Random values: every bit pattern (all magnitudes, subnormals, NaN payloads), and values
/// of the time series' own magnitudes (angles, rates, small errors) with random signs.
fn random_values(n: usize) -> Vec<f64> {
    let mut bits = Bits(0x5eed_1234_abcd_0001);
    let mut out = Vec::with_capacity(2 * n);
    for _ in 0..n {
        out.push(f64::from_bits(bits.next()));
        let magnitude = 10f64.powf(-12.0 + 17.0 * bits.unit());
        let sign = if bits.next() & 1 == 0 { 1.0 } else { -1.0 };
        out.push(sign * magnitude * bits.unit());
    }
    out
}

fn check(values: &[f64], precisions: &[usize]) {
    let mut ours = String::new();
    for &v in values {
        for &p in precisions {
            ours.clear();
            write_fixed(&mut ours, v, p);
            assert_eq!(
                ours,
                format!("{v:.p$}"),
                "fixed {p}: {v:e} ({:#x})",
                v.to_bits()
            );
            ours.clear();
            write_sci(&mut ours, v, p);
            assert_eq!(
                ours,
                format!("{v:.p$e}"),
                "sci {p}: {v:e} ({:#x})",
                v.to_bits()
            );
        }
        ours.clear();
        write_display(&mut ours, v);
        assert_eq!(ours, format!("{v}"), "display: {v:e} ({:#x})", v.to_bits());
    }
}

#[test]
fn special_values_print_as_core_fmt_prints_them() {
    check(&special_values(), &(0..=20).collect::<Vec<_>>());
}

#[test]
fn random_values_print_as_core_fmt_prints_them_at_the_csv_precision() {
    check(&random_values(400_000), &[6]);
}

#[test]
fn random_values_print_as_core_fmt_prints_them_at_every_precision() {
    check(&random_values(20_000), &(0..=19).collect::<Vec<_>>());
}

/// The time column: whole and fractional seconds of a long run.
#[test]
fn times_of_a_run_print_as_core_fmt_prints_them() {
    let mut times: Vec<f64> = (0..200_000).map(|k| k as f64).collect();
    times.extend((0..200_000).map(|k| k as f64 * 0.1));
    times.extend((0..20_000).map(|k| k as f64 * 0.05 + 1e9));
    check(&times, &[]);
}

/// Appending keeps what was there (the CSV is built in one string).
#[test]
fn writes_append() {
    let mut s = String::from("x,");
    write_fixed(&mut s, 1.5, 6);
    s.push(',');
    write_sci(&mut s, -0.000123456789, 6);
    s.push(',');
    write_display(&mut s, 10.0);
    assert_eq!(s, "x,1.500000,-1.234568e-4,10");
}
