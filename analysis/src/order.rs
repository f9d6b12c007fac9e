//! Order statistics (the median, numpy's linear quantile) of finite values:
//! `f(x)` of every value copied into one reused scratch buffer, then one
//! O(n) selection (`select_nth_unstable_by(f64::total_cmp)`), so the order
//! is `total_cmp`'s (−0 before +0) and the values found are the ones a full
//! sort would put at those ranks, bit for bit.
//!
//! A radix select (a pass counting the values by the top bits of their
//! order-preserving key, then a selection among one bucket's values) was
//! tried and measured (callgrind, the whole replay of the lab bench's
//! bags): on a replay's errors and predicted σ, which crowd into a few
//! buckets, it saved 1 % of the hour-long bag's instructions (3,766 M
//! against 3,802 M) and nothing on a 5-minute one (326.6 M against
//! 326.3 M), so the simpler selection stays.

/// Reused working space: the values being selected among.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    values: Vec<f64>,
}

/// The `k`-th smallest (from 0) of `f(x)` over the non-empty `values`, and
/// the next one up (`None` when `k` is the last rank).
pub(crate) fn ranked(values: &[f64], f: impl Fn(f64) -> f64, k: usize, s: &mut Scratch) -> (f64, Option<f64>) {
    assert!(k < values.len(), "rank {k} of {} values", values.len());
    s.values.clear();
    s.values.extend(values.iter().map(|&x| f(x)));
    let (_, at, above) = s.values.select_nth_unstable_by(k, f64::total_cmp);
    // After the selection everything right of k is ≥ it: the next rank is their minimum.
    (*at, above.iter().copied().min_by(f64::total_cmp))
}

/// The median of `f(x)` over non-empty finite values: the middle value, or
/// for an even count the mean of the two middle values.
pub(crate) fn median(values: &[f64], f: impl Fn(f64) -> f64, s: &mut Scratch) -> f64 {
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        return ranked(values, f, n / 2, s).0;
    }
    let (lower, upper) = ranked(values, f, n / 2 - 1, s);
    0.5 * (lower + upper.expect("an even count has an upper middle"))
}

/// The `q` quantile (0 ≤ q ≤ 1) of `f(x)` over non-empty finite values by
/// numpy's linear interpolation: h = q (n − 1),
/// v⌊h⌋ + (h − ⌊h⌋)(v⌊h⌋₊₁ − v⌊h⌋) over the sorted values.
pub(crate) fn quantile_linear(values: &[f64], f: impl Fn(f64) -> f64, q: f64, s: &mut Scratch) -> f64 {
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = q.clamp(0.0, 1.0) * (n - 1) as f64;
    let k = (h.floor() as usize).min(n - 1);
    let frac = h - k as f64;
    match ranked(values, f, k, s) {
        (lower, Some(upper)) if frac != 0.0 => lower + frac * (upper - lower),
        (lower, _) => lower,
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// Every rank of awkward sets (signed zeros, repeats, huge spreads, |x|)
    /// against a full sort by `total_cmp`, bit for bit.
    #[test]
    fn every_rank_is_the_sorted_value() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut sets: Vec<Vec<f64>> = vec![
            vec![0.0],
            vec![-0.0, 0.0, -0.0, 0.0],
            vec![1.0; 37],
            vec![f64::MAX, f64::MIN, f64::MIN_POSITIVE, -f64::MIN_POSITIVE, 5e-324, -5e-324, 0.0, -0.0],
        ];
        for n in [2, 3, 17, 200, 1000, 70_000] {
            sets.push((0..n).map(|_| rng.random_range(-1e-3..1e-3)).collect());
            sets.push((0..n).map(|_| rng.random_range(-1.0f64..1.0).powi(9) * 10f64.powi(rng.random_range(-300..300))).collect());
            sets.push((0..n).map(|_| (rng.random_range(0..5) as f64 - 2.0) * 0.25).collect());
        }
        let mut s = Scratch::default();
        for values in &sets {
            for f in [(|x| x) as fn(f64) -> f64, f64::abs] {
                let mut sorted: Vec<f64> = values.iter().map(|&x| f(x)).collect();
                sorted.sort_by(f64::total_cmp);
                let ranks: Vec<usize> =
                    if values.len() <= 200 { (0..values.len()).collect() } else { (0..64).map(|_| rng.random_range(0..values.len())).collect() };
                for k in ranks {
                    let (at, next) = ranked(values, f, k, &mut s);
                    assert_eq!(at.to_bits(), sorted[k].to_bits(), "rank {k} of {}", values.len());
                    assert_eq!(next.map(f64::to_bits), sorted.get(k + 1).map(|v| v.to_bits()), "rank {} of {}", k + 1, values.len());
                }
            }
        }
    }

    #[test]
    fn median_and_quantile_follow_numpy() {
        let mut s = Scratch::default();
        // numpy.median([3, 1, 2, 10]) = 2.5; numpy.quantile([1, 2, 3, 4, 5], 0.95) = 4.8.
        assert_eq!(median(&[3.0, 1.0, 2.0, 10.0], |x| x, &mut s), 2.5);
        assert_eq!(median(&[3.0, -1.0, 2.0], f64::abs, &mut s), 2.0);
        assert!((quantile_linear(&[5.0, 1.0, 4.0, 2.0, 3.0], |x| x, 0.95, &mut s) - 4.8).abs() < 1e-15);
        assert_eq!(quantile_linear(&[7.0], |x| x, 0.95, &mut s), 7.0);
        assert!(median(&[], |x| x, &mut s).is_nan());
    }
}
