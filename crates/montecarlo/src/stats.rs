//! Order statistics for the campaign tables.
//!
//! Percentiles use linear interpolation between order statistics, the definition `C = 1`
//! (Hyndman & Fan type 7, the default of NumPy's `percentile` and R's `quantile`): for sorted
//! `x₀ ≤ … ≤ x_{n−1}` and `p ∈ [0, 100]`, `h = (n − 1)·p/100` and
//! `P = x_⌊h⌋ + (h − ⌊h⌋)(x_⌊h⌋+1 − x_⌊h⌋)`. With 3σ percentiles (99.7) of a few hundred
//! runs the estimate rests on the last one or two order statistics: say so when reporting.

/// The `p`-th percentile (0–100) of `values` (type 7); `None` for an empty slice. NaNs sort last.
pub fn percentile(values: &[f64], p: f64) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    percentile_sorted(&v, p)
}

/// As [`percentile`] on an already sorted slice.
pub fn percentile_sorted(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * p.clamp(0.0, 100.0) / 100.0;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// Wilson score interval of a proportion `k/n` at `z` standard deviations (1.96 for 95 %):
/// Wilson (1927), as in Agresti & Coull (1998). `None` when `n = 0`.
pub fn wilson_interval(k: u64, n: u64, z: f64) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n_f)) / (1.0 + z2 / n_f);
    let half = z / (1.0 + z2 / n_f) * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

/// Counts of `values` in `bins` equal bins spanning `[min, max]` (the last bin closed); the
/// edges are returned with the counts. One bin when every value is equal.
pub fn histogram(values: &[f64], bins: usize) -> Option<(Vec<f64>, Vec<u64>)> {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if finite.is_empty() || bins == 0 {
        return None;
    }
    if hi == lo {
        return Some((vec![lo, hi], vec![finite.len() as u64]));
    }
    let width = (hi - lo) / bins as f64;
    let edges: Vec<f64> = (0..=bins).map(|i| lo + width * i as f64).collect();
    let mut counts = vec![0u64; bins];
    for v in finite {
        let i = (((v - lo) / width).floor() as usize).min(bins - 1);
        counts[i] += 1;
    }
    Some((edges, counts))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The list 15, 20, 35, 40, 50 worked by hand from the type-7 definition (40th: h = 1.6,
    /// 20 + 0.6·15 = 29, the `C = 1` example of Wikipedia's "Percentile" article; 5th: h = 0.2,
    /// 16; 95th: h = 3.8, 48), and the example of NumPy's `percentile` documentation,
    /// `np.percentile([[10, 7, 4], [3, 2, 1]], 50) == 3.5`.
    #[test]
    fn percentiles_match_the_definition_and_numpy() {
        let x = [50.0, 15.0, 40.0, 20.0, 35.0];
        for (p, expected) in [(5.0, 16.0), (30.0, 23.0), (40.0, 29.0), (95.0, 48.0)] {
            let got = percentile(&x, p).unwrap();
            assert!((got - expected).abs() < 1e-12, "p{p}: {got} vs {expected}");
        }
        assert_eq!(percentile(&x, 0.0), Some(15.0));
        assert_eq!(percentile(&x, 100.0), Some(50.0));
        assert_eq!(
            percentile(&[10.0, 7.0, 4.0, 3.0, 2.0, 1.0], 50.0),
            Some(3.5)
        );
        assert_eq!(percentile(&[7.0], 99.7), Some(7.0));
        assert_eq!(percentile(&[], 50.0), None);
    }

    /// Closed forms of the Wilson interval at the edges: for `k = 0` it is `[0, z²/(n + z²)]`
    /// and for `k = n` it is `[n/(n + z²), 1]`; and it always contains `k/n`.
    #[test]
    fn wilson_interval_matches_its_closed_forms() {
        let z: f64 = 1.959964;
        let (lo, hi) = wilson_interval(0, 10, z).unwrap();
        assert!(
            lo.abs() < 1e-12 && (hi - z * z / (10.0 + z * z)).abs() < 1e-12,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_interval(10, 10, z).unwrap();
        assert!((lo - 10.0 / (10.0 + z * z)).abs() < 1e-12 && (hi - 1.0).abs() < 1e-12);
        let (lo, hi) = wilson_interval(7, 20, z).unwrap();
        assert!(lo < 0.35 && 0.35 < hi);
        assert_eq!(wilson_interval(0, 0, z), None);
    }

    #[test]
    fn histogram_counts_every_value_once() {
        let v: Vec<f64> = (0..=100).map(f64::from).collect();
        let (edges, counts) = histogram(&v, 10).unwrap();
        assert_eq!(edges.len(), 11);
        assert_eq!(counts.iter().sum::<u64>(), 101);
        assert_eq!(counts[9], 11); // 90..=100, the closed last bin
        assert_eq!(histogram(&[3.0, 3.0], 10).unwrap().1, vec![2]);
    }
}
