//! Order statistics (the median, numpy's linear quantile) of finite values,
//! in `f64::total_cmp`'s order (−0 before +0): the values found are the ones
//! a full sort would put at those ranks, bit for bit.
//!
//! A large set (from [`SAMPLED_FROM`] values) is not copied whole. A fixed
//! pseudo-random sample of [`SAMPLE`] values gives two pivots that bracket
//! the wanted rank with a margin of four standard deviations of the
//! sample's rank; one pass over the values then counts those below the lower
//! pivot, keeps the few between the two (a few per cent of them) and notes
//! the least above, and a selection among the kept ones gives the value.
//! When the rank falls outside the bracket (about one set in 10⁴ by chance,
//! or a set that defeats the sample), the values are copied and selected
//! whole (`select_nth_unstable_by(f64::total_cmp)`), as a small set always
//! is. Either way the result is exact. The end of a replay takes 17 such
//! statistics of 432,000 values for an hour, on the run's critical path;
//! through the sample the lab bench's hour replays in 3,620 M instructions
//! instead of 3,768 M (−3.9 %, callgrind, the same output).
//!
//! A radix select (a pass counting the values by the top bits of their
//! order-preserving key, then a selection among one bucket's values) was
//! tried and measured (callgrind, the whole replay of the lab bench's
//! bags): on a replay's errors and predicted σ, which crowd into a few
//! buckets, it saved 1 % of the hour-long bag's instructions (3,766 M
//! against 3,802 M) and nothing on a 5-minute one (326.6 M against
//! 326.3 M). The sample's pivots follow the values wherever they crowd.

/// Reused working space: the values being selected among, and the sample's keys.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    values: Vec<f64>,
    sample: Vec<i64>,
}

/// From this many values a rank is found through a sample.
pub(crate) const SAMPLED_FROM: usize = 32_768;
/// How many values the sample holds.
const SAMPLE: usize = 4096;

/// The `k`-th smallest (from 0) of `f(x)` over the non-empty `values`, and
/// the next one up (`None` when `k` is the last rank).
pub(crate) fn ranked(values: &[f64], f: impl Fn(f64) -> f64, k: usize, s: &mut Scratch) -> (f64, Option<f64>) {
    assert!(k < values.len(), "rank {k} of {} values", values.len());
    if values.len() >= SAMPLED_FROM
        && let Some(found) = ranked_through_sample(values, &f, k, s)
    {
        return found;
    }
    ranked_whole(values, f, k, s)
}

/// [`ranked`] by a selection over a copy of every value.
fn ranked_whole(values: &[f64], f: impl Fn(f64) -> f64, k: usize, s: &mut Scratch) -> (f64, Option<f64>) {
    s.values.clear();
    s.values.extend(values.iter().map(|&x| f(x)));
    selected(&mut s.values, k)
}

/// The `k`-th smallest of `values` (reordered) and the next one up among them.
fn selected(values: &mut [f64], k: usize) -> (f64, Option<f64>) {
    let (_, at, above) = values.select_nth_unstable_by(k, f64::total_cmp);
    // After the selection everything right of k is ≥ it: the next rank is their minimum.
    (*at, above.iter().copied().min_by(f64::total_cmp))
}

/// [`ranked`] among the values between two pivots from a sample; `None`
/// when rank `k` is not between them.
fn ranked_through_sample(values: &[f64], f: &impl Fn(f64) -> f64, k: usize, s: &mut Scratch) -> Option<(f64, Option<f64>)> {
    let n = values.len();
    let (lower, upper) = pivots(values, f, k, s);
    let (mut below, mut least_above) = (0usize, i64::MAX);
    s.values.clear();
    for &x in values {
        let v = f(x);
        let key = order_key(v);
        if key < lower {
            below += 1;
        } else if key > upper {
            least_above = least_above.min(key);
        } else {
            s.values.push(v);
        }
    }
    let at = k.checked_sub(below).filter(|&i| i < s.values.len())?;
    let (value, next) = selected(&mut s.values, at);
    Some((value, next.or_else(|| (k + 1 < n).then(|| from_order_key(least_above)))))
}

/// The keys of two sample values that bracket rank `k` of the `n` values
/// with a margin of four standard deviations of the sample rank
/// (`i64::MIN`/`MAX` at the ends). The sample is drawn at fixed
/// pseudo-random places, so a result never depends on chance, only the
/// time it takes.
fn pivots(values: &[f64], f: &impl Fn(f64) -> f64, k: usize, s: &mut Scratch) -> (i64, i64) {
    let n = values.len();
    s.sample.clear();
    s.sample.extend((0..SAMPLE as u64).map(|i| order_key(f(values[(splitmix64(i) % n as u64) as usize]))));
    let p = (k as f64 + 0.5) / n as f64;
    let centre = p * SAMPLE as f64;
    let margin = 4.0 * (SAMPLE as f64 * p * (1.0 - p)).sqrt() + 2.0;
    let (lo, hi) = ((centre - margin).floor(), (centre + margin).ceil());
    let upper = if hi >= SAMPLE as f64 { i64::MAX } else { *s.sample.select_nth_unstable(hi as usize).1 };
    let lower = if lo < 0.0 { i64::MIN } else { *s.sample.select_nth_unstable(lo as usize).1 };
    (lower, upper)
}

/// An integer whose order is `f64::total_cmp`'s (the same bit flip).
#[inline]
fn order_key(v: f64) -> i64 {
    flip(v.to_bits() as i64)
}

/// The value of an [`order_key`] (the flip is its own inverse).
#[inline]
fn from_order_key(key: i64) -> f64 {
    f64::from_bits(flip(key) as u64)
}

/// `total_cmp`'s flip: a negative value's bits but the sign inverted.
#[inline]
fn flip(bits: i64) -> i64 {
    bits ^ (((bits >> 63) as u64) >> 1) as i64
}

/// SplitMix64: the sample's places.
fn splitmix64(i: u64) -> u64 {
    let mut z = i.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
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
        for n in [2, 3, 17, 200, 1000, SAMPLED_FROM, 70_000] {
            sets.push((0..n).map(|_| rng.random_range(-1e-3..1e-3)).collect());
            sets.push((0..n).map(|_| rng.random_range(-1.0f64..1.0).powi(9) * 10f64.powi(rng.random_range(-300..300))).collect());
            sets.push((0..n).map(|_| (rng.random_range(0..5) as f64 - 2.0) * 0.25).collect());
        }
        // As a replay's errors come: in time order, drifting and periodic.
        sets.push((0..100_000).map(|i| i as f64 * 1e-6 - 0.03).collect());
        sets.push((0..100_000).map(|i| ((i % 120) as f64 - 60.0) * 1e-5 + if i % 7 == 0 { -0.0 } else { 0.0 }).collect());
        let mut s = Scratch::default();
        for values in &sets {
            for f in [(|x| x) as fn(f64) -> f64, f64::abs] {
                let mut sorted: Vec<f64> = values.iter().map(|&x| f(x)).collect();
                sorted.sort_by(f64::total_cmp);
                let n = values.len();
                let ranks: Vec<usize> = if n <= 200 {
                    (0..n).collect()
                } else {
                    let ends = [0, 1, n / 2 - 1, n / 2, (0.95 * (n - 1) as f64) as usize, n - 2, n - 1];
                    ends.into_iter().chain((0..64).map(|_| rng.random_range(0..n))).collect()
                };
                for k in ranks {
                    // The sampled path is the one taken for a large set (its result is checked below).
                    let sampled = n >= SAMPLED_FROM && ranked_through_sample(values, &f, k, &mut s).is_some();
                    assert_eq!(sampled, n >= SAMPLED_FROM, "rank {k} of {n} fell back to the whole set");
                    let (at, next) = ranked(values, f, k, &mut s);
                    assert_eq!(at.to_bits(), sorted[k].to_bits(), "rank {k} of {}", values.len());
                    assert_eq!(next.map(f64::to_bits), sorted.get(k + 1).map(|v| v.to_bits()), "rank {} of {}", k + 1, values.len());
                }
            }
        }
    }

    /// A set whose sample says nothing of it: the sample's places hold 1,
    /// every other value is 0. The bracket misses the median, and the whole
    /// set is selected instead.
    #[test]
    fn a_misleading_sample_falls_back_to_the_whole_set() {
        let n = 40_000;
        let mut values = vec![0.0; n];
        for i in 0..SAMPLE as u64 {
            values[(splitmix64(i) % n as u64) as usize] = 1.0;
        }
        let ones = values.iter().filter(|&&v| v == 1.0).count();
        let mut s = Scratch::default();
        assert!(ranked_through_sample(&values, &|x| x, n / 2, &mut s).is_none());
        assert_eq!(ranked(&values, |x| x, n / 2, &mut s), (0.0, Some(0.0)));
        assert_eq!(ranked(&values, |x| x, n - ones - 1, &mut s), (0.0, Some(1.0)));
        assert_eq!(ranked(&values, |x| x, n - 1, &mut s), (1.0, None));
    }

    #[test]
    fn the_order_key_is_total_cmp_and_gives_the_value_back() {
        let v = [f64::NEG_INFINITY, f64::MIN, -1.0, -f64::MIN_POSITIVE, -5e-324, -0.0, 0.0, 5e-324, f64::MIN_POSITIVE, 1.0, f64::MAX, f64::INFINITY];
        for w in v.windows(2) {
            assert!(order_key(w[0]) < order_key(w[1]), "{} {}", w[0], w[1]);
        }
        assert!(v.iter().all(|&x| from_order_key(order_key(x)).to_bits() == x.to_bits()));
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
