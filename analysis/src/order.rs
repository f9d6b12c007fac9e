//! Order statistics (the median, numpy's linear quantile) of finite values,
//! found without sorting or reordering them: one radix pass counts the
//! values by the top bits of their order-preserving key, which names the
//! bucket holding the wanted rank, and only that bucket's values are
//! gathered and selected (`select_nth_unstable_by(f64::total_cmp)`). The
//! order is `f64::total_cmp`'s (−0 before +0), so the values found are the
//! ones a full sort would put at those ranks, bit for bit.
//!
//! Why: the selections over every stored value were a twentieth of a
//! replay's instructions, all at its end; a radix pass costs a few
//! instructions per value and needs no copy of the values.

/// Reused working space: the bucket counts and the gathered bucket.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    counts: Vec<u32>,
    bucket: Vec<f64>,
}

/// The key that orders as `f64::total_cmp` does: negative values have all
/// their bits flipped, others only the sign.
fn key(x: f64) -> u64 {
    let bits = x.to_bits();
    if bits >> 63 == 1 { !bits } else { bits | 1 << 63 }
}

/// The value of a key (the inverse of [`key`]).
fn from_key(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k ^ 1 << 63 } else { !k })
}

/// Bits of the key that name a bucket: 8 to 16 values per bucket on
/// average (fewer buckets cost more to gather, more cost more to clear), at
/// most 2¹⁶ buckets (256 KB of counts, reused).
fn bucket_bits(n: usize) -> u32 {
    (usize::BITS - n.leading_zeros()).saturating_sub(3).clamp(4, 16)
}

/// The `k`-th smallest (from 0) of `f(x)` over the non-empty `values`, and
/// the next one up (`None` when `k` is the last rank).
pub(crate) fn ranked(values: &[f64], f: impl Fn(f64) -> f64, k: usize, s: &mut Scratch) -> (f64, Option<f64>) {
    assert!(k < values.len(), "rank {k} of {} values", values.len());
    let shift = 64 - bucket_bits(values.len());
    s.counts.clear();
    s.counts.resize(1 << (64 - shift), 0);
    for &x in values {
        s.counts[(key(f(x)) >> shift) as usize] += 1;
    }
    let (mut below, mut b) = (0usize, 0usize);
    while below + s.counts[b] as usize <= k {
        below += s.counts[b] as usize;
        b += 1;
    }
    // The bucket's values, and the smallest key above the bucket (for the next rank).
    s.bucket.clear();
    let mut above_min = u64::MAX;
    for &x in values {
        let y = f(x);
        let kb = key(y);
        let yb = (kb >> shift) as usize;
        if yb == b {
            s.bucket.push(y);
        } else if yb > b && kb < above_min {
            above_min = kb;
        }
    }
    let (_, at, rest) = s.bucket.select_nth_unstable_by(k - below, f64::total_cmp);
    let at = *at;
    let next = match rest.iter().copied().min_by(f64::total_cmp) {
        Some(v) => Some(v),
        None => (above_min != u64::MAX).then(|| from_key(above_min)),
    };
    (at, next)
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

    /// Every rank of awkward sets (signed zeros, repeats, one bucket, huge
    /// spreads, |x|) against a full sort by `total_cmp`, bit for bit.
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
