//! Axis ticks and their labels, chosen from the range as matplotlib does
//! (`MaxNLocator` with steps 1, 2, 2.5, 5 × 10^k and `ScalarFormatter`): a
//! nearly flat series gets ticks a few units of its last digits apart,
//! labelled relative to an offset and a power of ten ("−1.0 … 1.0",
//! ×1e-5 +0.45), not "0.45 0.45 0.45".
//!
//! Labels use an ASCII minus; everything else follows matplotlib 3.11, whose
//! output for the same ranges the unit tests hold.

use catenary::Compact;

/// The mantissas of the nice steps, × 10^k (matplotlib's default `steps`,
/// 10 being the next decade's 1).
const STEPS: [f64; 4] = [1.0, 2.0, 2.5, 5.0];
/// An offset is used only when it saves at least this many digits
/// (matplotlib's `axes.formatter.offset_threshold`).
const OFFSET_THRESHOLD: i32 = 4;
/// Scientific notation when the largest tick's power of ten is at most the
/// first or at least the second (matplotlib's `axes.formatter.limits`).
const POWER_LIMITS: (i32, i32) = (-5, 6);

/// The ticks of one axis and how they are labelled:
/// `value = label × 10^exponent + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Tick positions in data units, ascending, inside the axis range.
    pub values: Vec<f64>,
    /// Subtracted from every value before labelling (0: none).
    pub offset: f64,
    /// The power of ten the labels are in (0: none).
    pub exponent: i32,
    /// Digits after the decimal point of every label.
    pub decimals: usize,
}

impl Ticks {
    /// At most `max_ticks` (≥ 2) ticks on [lo, hi], on the smallest nice step
    /// not below `(hi − lo)/(max_ticks − 1)`.
    pub fn new(lo: f64, hi: f64, max_ticks: usize) -> Ticks {
        Self::choose(lo, hi, max_ticks, false)
    }

    /// As [`Ticks::new`] with whole-number steps when the range holds at
    /// least two whole numbers (counts).
    pub fn integer(lo: f64, hi: f64, max_ticks: usize) -> Ticks {
        Self::choose(lo, hi, max_ticks, true)
    }

    fn choose(lo: f64, hi: f64, max_ticks: usize, integer: bool) -> Ticks {
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            let values = if lo.is_finite() { vec![lo] } else { Vec::new() };
            return Ticks { values, offset: 0.0, exponent: 0, decimals: 0 };
        }
        let values = locate(lo, hi, max_ticks.max(2), integer);
        let offset = offset_of(&values);
        let exponent = exponent_of(&values, offset, lo, hi);
        let decimals = decimals_of(&values, offset, exponent);
        Ticks { values, offset, exponent, decimals }
    }

    /// The label of the tick at `value`.
    pub fn label(&self, value: f64) -> String {
        let mut x = (value - self.offset) / 10f64.powi(self.exponent);
        if x.abs() < 1e-8 {
            x = 0.0;
        }
        format!("{x:.*}", self.decimals)
    }

    /// What the labels leave out, to append to the axis description:
    /// `×1e-5 +0.45`, `+1000000`, `×1e7`; empty when nothing is.
    pub fn offset_text(&self) -> String {
        let scale = if self.exponent != 0 { format!("×1e{}", self.exponent) } else { String::new() };
        let offset = if self.offset > 0.0 {
            format!("+{}", Compact(self.offset))
        } else if self.offset < 0.0 {
            format!("-{}", Compact(-self.offset))
        } else {
            String::new()
        };
        [scale, offset].into_iter().filter(|s| !s.is_empty()).collect::<Vec<_>>().join(" ")
    }

    /// `desc` with the offset text in parentheses when there is one.
    pub fn describe(&self, desc: &str) -> String {
        match self.offset_text() {
            t if t.is_empty() => desc.to_string(),
            t => format!("{desc}  ({t})"),
        }
    }
}

/// A nice step `mantissa × 10^power`, kept as integers so that ticks are the
/// doubles nearest their decimal values.
#[derive(Debug, Clone, Copy)]
struct Step {
    /// The mantissa × 10 (10, 20, 25 or 50), so that 2.5 is whole.
    tenths: i64,
    power: i32,
}

impl Step {
    fn value(self) -> f64 {
        scaled(self.tenths as f64, self.power - 1)
    }

    /// The tick `n` steps from zero.
    fn tick(self, n: f64) -> f64 {
        scaled(n * self.tenths as f64, self.power - 1)
    }
}

/// `x × 10^p`, dividing for p < 0 so that a decimal is rounded once.
fn scaled(x: f64, p: i32) -> f64 {
    if p >= 0 { x * 10f64.powi(p) } else { x / 10f64.powi(-p) }
}

/// The nice steps from the decade below `raw`'s upward, ascending.
fn candidates(raw: f64, integer: bool) -> Vec<Step> {
    let power = raw.log10().floor() as i32;
    let mut steps: Vec<Step> = (power - 1..=power + 1)
        .flat_map(|p| STEPS.iter().map(move |m| Step { tenths: (m * 10.0) as i64, power: p }))
        .filter(|s| !integer || s.value() < 1.0 || s.value().fract() == 0.0)
        .collect();
    steps.push(Step { tenths: 10, power: power + 2 });
    steps
}

/// matplotlib's `MaxNLocator`: the smallest candidate step not below
/// `(hi − lo)/intervals`, or a smaller one if that leaves fewer than two
/// ticks inside; the ticks are the step's multiples in [lo, hi] (1e-10 of a
/// step of slack at either end).
fn locate(lo: f64, hi: f64, max_ticks: usize, integer: bool) -> Vec<f64> {
    let raw = (hi - lo) / (max_ticks - 1) as f64;
    let steps = candidates(raw, integer);
    let first = steps.iter().position(|s| s.value() >= raw * (1.0 - 1e-12)).unwrap_or(steps.len() - 1);
    let whole_numbers = integer && hi.floor() - lo.ceil() >= 1.0;
    let mut ticks = Vec::new();
    for step in steps[..=first].iter().rev() {
        let step = if whole_numbers && step.value() < 1.0 { Step { tenths: 10, power: 0 } } else { *step };
        ticks = multiples(step, lo, hi);
        if ticks.len() >= 2 {
            break;
        }
    }
    ticks
}

/// The multiples of `step` in [lo, hi], with 1e-10 of a step of slack.
fn multiples(step: Step, lo: f64, hi: f64) -> Vec<f64> {
    let s = step.value();
    let first = (lo / s - 1e-10).ceil();
    let last = (hi / s + 1e-10).floor();
    // NaN or too many: no ticks.
    if (last - first).is_nan() || last - first >= 1e4 {
        return Vec::new();
    }
    let mut n = first;
    let mut out = Vec::new();
    while n <= last {
        out.push(step.tick(n) + 0.0);
        n += 1.0;
    }
    out
}

/// matplotlib's `ScalarFormatter` offset: the leading digits every tick
/// shares, when they are at least [`OFFSET_THRESHOLD`] digits (and the ticks
/// do not straddle zero).
fn offset_of(ticks: &[f64]) -> f64 {
    let (Some(&lmin), Some(&lmax)) = (ticks.first(), ticks.last()) else { return 0.0 };
    if lmin == lmax || (lmin <= 0.0 && 0.0 <= lmax) {
        return 0.0;
    }
    let (abs_min, abs_max) = if lmin.abs() < lmax.abs() { (lmin.abs(), lmax.abs()) } else { (lmax.abs(), lmin.abs()) };
    let sign = lmin.signum();
    let top = abs_max.log10().ceil() as i32;
    let digit = |x: f64, p: i32| (x / 10f64.powi(p)).floor();
    // The smallest power of ten at which both agree, then (if they agree to
    // within 1 % of it) where they are more than one unit apart.
    let mut oom = 1 + (top - 400..=top).rev().find(|&p| digit(abs_min, p) != digit(abs_max, p)).unwrap_or(top);
    if (abs_max - abs_min) / 10f64.powi(oom) <= 1e-2 {
        oom = 1 + (top - 400..=top).rev().find(|&p| digit(abs_max, p) - digit(abs_min, p) > 1.0).unwrap_or(top);
    }
    let lead = digit(abs_max, oom);
    if lead >= 10f64.powi(OFFSET_THRESHOLD - 1) { sign * lead * 10f64.powi(oom) } else { 0.0 }
}

/// matplotlib's order of magnitude: the power of ten of the largest tick
/// (of the range, with an offset) when outside [`POWER_LIMITS`], else 0.
fn exponent_of(ticks: &[f64], offset: f64, lo: f64, hi: f64) -> i32 {
    let largest = if offset != 0.0 { hi - lo } else { ticks.iter().fold(0.0f64, |m, t| m.max(t.abs())) };
    if largest == 0.0 {
        return 0;
    }
    let oom = largest.log10().floor() as i32;
    if oom <= POWER_LIMITS.0 || oom >= POWER_LIMITS.1 { oom } else { 0 }
}

/// matplotlib's `_set_format`: the fewest decimals that keep every label at
/// its tick, starting from 3 significant digits of the ticks' spread.
fn decimals_of(ticks: &[f64], offset: f64, exponent: i32) -> usize {
    let scaled: Vec<f64> = ticks.iter().map(|t| (t - offset) / 10f64.powi(exponent)).collect();
    let (lo, hi) = scaled.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let mut range = hi - lo;
    if range.is_nan() || range <= 0.0 {
        range = scaled.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    }
    if range.is_nan() || range <= 0.0 {
        range = 1.0;
    }
    let range_oom = range.log10().floor() as i32;
    let threshold = 1e-3 * 10f64.powi(range_oom);
    let mut decimals = (3 - range_oom).max(0);
    while decimals >= 0 && scaled.iter().all(|x| (x - round_half_even(*x, decimals)).abs() < threshold) {
        decimals -= 1;
    }
    (decimals + 1) as usize
}

/// `x` rounded to `decimals` places, ties to even (numpy's `round`).
fn round_half_even(x: f64, decimals: i32) -> f64 {
    let k = 10f64.powi(decimals);
    (x * k).round_ties_even() / k
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (lo, hi, max ticks) → (ticks, labels, offset text): matplotlib 3.11.2's
    /// `MaxNLocator(nbins = max − 1, steps = [1, 2, 2.5, 5, 10])` and
    /// `ScalarFormatter()` on an axis with that view interval (its offset text
    /// is written here as `offset_text` writes it: "1e−5+4.5e−1" is
    /// "×1e-5 +0.45").
    #[allow(clippy::type_complexity)]
    const MATPLOTLIB: [((f64, f64, usize), &[f64], &[&str], &str); 14] = [
        ((0.44999, 0.45001, 8), &[0.44999, 0.449995, 0.45, 0.450005, 0.45001], &["-1.0", "-0.5", "0.0", "0.5", "1.0"], "×1e-5 +0.45"),
        ((0.0, 1.0, 8), &[0.0, 0.2, 0.4, 0.6, 0.8, 1.0], &["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"], ""),
        ((0.0, 10.0, 8), &[0.0, 2.0, 4.0, 6.0, 8.0, 10.0], &["0", "2", "4", "6", "8", "10"], ""),
        ((-0.0123, 0.0456, 6), &[0.0, 0.02, 0.04], &["0.00", "0.02", "0.04"], ""),
        ((1e6, 1e6 + 1.0, 8), &[1e6, 1000000.2, 1000000.4, 1000000.6, 1000000.8, 1000001.0], &["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"], "+1000000"),
        ((12345.0, 12346.0, 6), &[12345.0, 12345.2, 12345.4, 12345.6, 12345.8, 12346.0], &["5.0", "5.2", "5.4", "5.6", "5.8", "6.0"], "+12340"),
        ((0.0, 3e-6, 6), &[0.0, 1e-6, 2e-6, 3e-6], &["0", "1", "2", "3"], "×1e-6"),
        ((0.0, 2.5e7, 6), &[0.0, 5e6, 1e7, 1.5e7, 2e7, 2.5e7], &["0.0", "0.5", "1.0", "1.5", "2.0", "2.5"], "×1e7"),
        ((-3.2, 7.9, 10), &[-2.0, 0.0, 2.0, 4.0, 6.0], &["-2", "0", "2", "4", "6"], ""),
        ((99.99, 100.01, 8), &[99.99, 99.995, 100.0, 100.005, 100.01], &["-0.010", "-0.005", "0.000", "0.005", "0.010"], "+100"),
        ((0.4, 0.5, 8), &[0.4, 0.42, 0.44, 0.46, 0.48, 0.5], &["0.40", "0.42", "0.44", "0.46", "0.48", "0.50"], ""),
        ((0.0, 63.0, 10), &[0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0], &["0", "10", "20", "30", "40", "50", "60"], ""),
        (
            (1.0, 1.0 + 1e-9, 8),
            &[1.0, 1.0000000002, 1.0000000004, 1.0000000006, 1.0000000008, 1.000000001],
            &["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"],
            "×1e-9 +1",
        ),
        ((-1e-3, 1e-3, 6), &[-0.001, -0.0005, 0.0, 0.0005, 0.001], &["-0.0010", "-0.0005", "0.0000", "0.0005", "0.0010"], ""),
    ];

    #[test]
    fn ticks_and_labels_match_matplotlib() {
        for ((lo, hi, n), values, labels, offset) in MATPLOTLIB {
            let t = Ticks::new(lo, hi, n);
            assert_eq!(t.values, values, "[{lo}, {hi}] × {n}");
            let got: Vec<String> = t.values.iter().map(|v| t.label(*v)).collect();
            assert_eq!(got, labels, "[{lo}, {hi}] × {n}");
            assert_eq!(t.offset_text(), offset, "[{lo}, {hi}] × {n}");
        }
    }

    #[test]
    fn integer_ticks_match_matplotlib() {
        // MaxNLocator(…, integer=True), as above.
        type Case<'a> = ((f64, f64, usize), &'a [f64], &'a [&'a str]);
        let cases: [Case; 4] = [
            ((0.0, 3.3, 10), &[0.0, 1.0, 2.0, 3.0], &["0", "1", "2", "3"]),
            ((0.0, 1.1, 3), &[0.0, 1.0], &["0", "1"]),
            ((0.0, 1100.0, 10), &[0.0, 200.0, 400.0, 600.0, 800.0, 1000.0], &["0", "200", "400", "600", "800", "1000"]),
            ((0.0, 0.5, 4), &[0.0, 0.2, 0.4], &["0.0", "0.2", "0.4"]),
        ];
        for ((lo, hi, n), values, labels) in cases {
            let t = Ticks::integer(lo, hi, n);
            assert_eq!(t.values, values, "[{lo}, {hi}] × {n}");
            assert_eq!(t.values.iter().map(|v| t.label(*v)).collect::<Vec<_>>(), labels);
        }
    }

    /// Over many ranges, offsets and widths: at most `max` ticks, at least
    /// two, evenly spaced inside the range, and labels that tell every tick
    /// apart and read back (× 10^exponent + offset) to the tick within half
    /// a unit of the last decimal.
    #[test]
    fn labels_are_distinct_and_read_back_to_their_ticks() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20_000 {
            let centre = (uniform() - 0.5) * 10f64.powf(uniform() * 16.0 - 8.0);
            let width = 10f64.powf(uniform() * 14.0 - 10.0) * centre.abs().max(1e-3);
            let (lo, hi) = (centre - width * uniform(), centre + width * uniform() + 1e-300);
            if hi.is_nan() || lo.is_nan() || hi <= lo || (hi - lo) < 1e-12 * lo.abs().max(hi.abs()) {
                continue;
            }
            let max = 3 + (uniform() * 10.0) as usize;
            let t = Ticks::new(lo, hi, max);
            let v = &t.values;
            assert!(v.len() >= 2, "[{lo:e}, {hi:e}] × {max}: {v:?}");
            let step = v[1] - v[0];
            // More than `max` only when the step above (hi − lo)/(max − 1)
            // left fewer than two ticks and a smaller one was taken.
            assert!(v.len() <= max || step < (hi - lo) / (max - 1) as f64, "[{lo:e}, {hi:e}] × {max}: {v:?}");
            // Slack: a billionth of a step, and the rounding of values near |x|.
            let slack = |x: f64| 1e-9 * step + 8.0 * f64::EPSILON * x.abs();
            assert!(v.iter().all(|x| *x >= lo - slack(*x) && *x <= hi + slack(*x)), "[{lo:e}, {hi:e}]: {v:?}");
            assert!(v.windows(2).all(|w| ((w[1] - w[0]) - step).abs() <= slack(w[1])), "[{lo:e}, {hi:e}]: {v:?}");
            let labels: Vec<String> = v.iter().map(|x| t.label(*x)).collect();
            assert!(labels.windows(2).all(|w| w[0] != w[1]), "[{lo:e}, {hi:e}]: {labels:?}");
            let unit = 10f64.powi(t.exponent) * 10f64.powi(-(t.decimals as i32));
            for (x, l) in v.iter().zip(&labels) {
                let back = l.parse::<f64>().unwrap() * 10f64.powi(t.exponent) + t.offset;
                assert!((back - x).abs() <= 0.5 * unit + slack(*x), "[{lo:e}, {hi:e}]: {l} ({}) for {x}", t.offset_text());
            }
        }
    }

    #[test]
    fn an_empty_or_degenerate_range_has_no_more_than_one_tick() {
        assert_eq!(Ticks::new(1.0, 1.0, 8).values, vec![1.0]);
        assert!(Ticks::new(f64::NAN, 1.0, 8).values.is_empty());
        assert_eq!(Ticks::new(2.0, 1.0, 8).values, vec![2.0]);
    }
}
