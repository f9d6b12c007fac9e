//! One table of statistics: each statistic of an error axis and of the
//! lowest point's error norm is one row of [`statistics!`] below — its
//! key (the stats JSON's name), its label in the terminal and HTML tables,
//! and whether the brief table shows it — and one line of its computation
//! in [`axis_stats`] or [`norm_stats`] (the compiler asks for it). The
//! JSON, the tables, the `--summary` columns, the closed loop's values and
//! `--check`'s names all come from the rows ([`AxisStats::TABLE`],
//! [`NormStats::TABLE`], [`ErrorStats::entries`]); nothing counts places.
//! The definitions are in [`crate::stats`]'s module doc.

use serde::{Deserialize, Serialize};

use crate::order::{self, Scratch};
use crate::stats::{Axis, pairwise_sums};

/// One statistic of a struct of them: its JSON key, its table label,
/// whether the brief table shows it, and how it is read and written.
#[derive(Clone, Copy)]
pub struct Statistic<T> {
    pub key: &'static str,
    pub label: &'static str,
    pub brief: bool,
    pub get: fn(&T) -> f64,
    set: fn(&mut T, f64),
}

/// A struct of statistics (all f64, serialised in row order) and its table.
macro_rules! statistics {
    ($(#[doc = $sdoc:literal])* $S:ident { $($(#[doc = $doc:literal])* $field:ident => $label:literal $(, $brief:ident)?;)* }) => {
        $(#[doc = $sdoc])*
        #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
        pub struct $S {
            $($(#[doc = $doc])* pub $field: f64,)*
        }

        impl $S {
            /// Every statistic of this struct, in JSON order.
            pub const TABLE: &'static [Statistic<$S>] = &[$(Statistic {
                key: stringify!($field),
                label: $label,
                brief: statistics!(@brief $($brief)?),
                get: |s| s.$field,
                set: |s, v| s.$field = v,
            },)*];
        }
    };
    (@brief brief) => { true };
    (@brief) => { false };
}

statistics! {
    /// Statistics of one signed error axis (metres, or radians for ψ).
    AxisStats {
        mean => "μ", brief;
        std => "σ", brief;
        mean_abs => "mean |e|";
        rmse => "RMSE";
        median => "median";
        max_abs => "max |e|";
        p95_abs => "p95 |e|";
    }
}

statistics! {
    /// Statistics of the 3-D lowest-point error norm, metres (evo APE's set).
    NormStats {
        rmse => "rmse";
        mean => "mean";
        median => "median";
        std => "std";
        min => "min";
        max => "max";
        /// Sum of squared norms, m².
        sse => "sse [m²]";
    }
}

/// The `errors` object of the stats JSON.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ErrorStats {
    pub x: AxisStats,
    pub y: AxisStats,
    pub z: AxisStats,
    pub psi: AxisStats,
    pub s: AxisStats,
    pub position_norm: NormStats,
}

impl ErrorStats {
    /// The statistics of one axis, to fill.
    fn axis_mut(&mut self, axis: Axis) -> &mut AxisStats {
        match axis {
            Axis::X => &mut self.x,
            Axis::Y => &mut self.y,
            Axis::Z => &mut self.z,
            Axis::Psi => &mut self.psi,
            Axis::S => &mut self.s,
        }
    }

    /// The statistics of one axis.
    pub fn axis(&self, axis: Axis) -> &AxisStats {
        match axis {
            Axis::X => &self.x,
            Axis::Y => &self.y,
            Axis::Z => &self.z,
            Axis::Psi => &self.psi,
            Axis::S => &self.s,
        }
    }

    /// The statistic named as in [`ErrorStats::entries`] (`z.rmse` …).
    pub fn get(&self, name: &str) -> Option<f64> {
        self.entries().into_iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    /// The names of [`ErrorStats::entries`], `x.mean` to `position_norm.sse`.
    pub fn names() -> impl Iterator<Item = String> {
        let axes = Axis::ALL.into_iter().flat_map(|axis| AxisStats::TABLE.iter().map(move |s| format!("{}.{}", axis.key(), s.key)));
        axes.chain(NormStats::TABLE.iter().map(|s| format!("position_norm.{}", s.key)))
    }

    /// Every statistic as (`"x.mean"`-style name, value), in JSON order.
    pub fn entries(&self) -> Vec<(String, f64)> {
        Self::names().zip(self.values()).collect()
    }

    /// Every statistic's value, in [`ErrorStats::entries`] order.
    pub fn values(&self) -> Vec<f64> {
        let axes = Axis::ALL.into_iter().flat_map(|axis| AxisStats::TABLE.iter().map(move |s| (s.get)(self.axis(axis))));
        axes.chain(NormStats::TABLE.iter().map(|s| (s.get)(&self.position_norm))).collect()
    }

    /// The inverse of [`ErrorStats::values`]; `None` unless `values` holds
    /// exactly one value per statistic.
    pub fn from_values(values: &[f64]) -> Option<ErrorStats> {
        if values.len() != Self::names().count() {
            return None;
        }
        let mut e = ErrorStats::default();
        let mut v = values.iter().copied();
        for axis in Axis::ALL {
            let a = e.axis_mut(axis);
            AxisStats::TABLE.iter().for_each(|s| (s.set)(a, v.next().unwrap_or_default()));
        }
        NormStats::TABLE.iter().for_each(|s| (s.set)(&mut e.position_norm, v.next().unwrap_or_default()));
        Some(e)
    }
}

/// The moments and extremes of non-empty finite values, over the borrowed
/// slice: pairwise sums of x, |x| and x², then the corrected two-pass
/// variance about the mean (Chan, Golub & LeVeque 1983): with d = x − x̄,
/// σ² = (Σd² − (Σd)²/n) / n.
#[derive(Debug, Clone, Copy)]
struct Moments {
    mean: f64,
    std: f64,
    mean_abs: f64,
    mean_sq: f64,
    sum_sq: f64,
    min: f64,
    max: f64,
    max_abs: f64,
}

fn moments(values: &[f64]) -> Moments {
    let n = values.len() as f64;
    // Two passes over the values (the deviations need the mean), not five.
    let [sum, sum_sq, sum_abs] = pairwise_sums(values, &|x| [x, x * x, x.abs()]);
    let mean = sum / n;
    let [dev, dev_sq] = pairwise_sums(values, &|x| [x - mean, (x - mean) * (x - mean)]);
    let variance = ((dev_sq - dev * dev / n) / n).max(0.0);
    let (min, max) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    Moments { mean, std: variance.sqrt(), mean_abs: sum_abs / n, mean_sq: sum_sq / n, sum_sq, min, max, max_abs: max.abs().max(min.abs()) }
}

/// Statistics of a non-empty slice of finite signed errors; `scratch` is
/// reused for the order statistics ([`crate::order`]).
pub(crate) fn axis_stats(values: &[f64], scratch: &mut Scratch) -> AxisStats {
    let m = moments(values);
    let median = order::median(values, |x| x, scratch);
    let p95_abs = order::quantile_linear(values, f64::abs, 0.95, scratch);
    AxisStats { mean: m.mean, std: m.std, mean_abs: m.mean_abs, rmse: m.mean_sq.sqrt(), median, max_abs: m.max_abs, p95_abs }
}

/// Statistics of a non-empty slice of finite norms.
pub(crate) fn norm_stats(values: &[f64], scratch: &mut Scratch) -> NormStats {
    let m = moments(values);
    let median = order::median(values, |x| x, scratch);
    NormStats { rmse: m.mean_sq.sqrt(), mean: m.mean, median, std: m.std, min: m.min, max: m.max, sse: m.sum_sq }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The JSON paths and values serde writes, read back by serde_json
    /// (sorted: its map keeps no order), and each group's keys in the order
    /// they stand in the JSON text: the independent account of the table.
    fn json_entries(e: &ErrorStats) -> (Vec<(String, f64)>, Vec<String>) {
        let text = serde_json::to_string(e).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let (mut sorted, mut placed) = (Vec::new(), Vec::new());
        for (group, stats) in v.as_object().unwrap() {
            let start = text.find(&format!("\"{group}\":{{")).unwrap();
            let end = start + text[start..].find('}').unwrap();
            for (name, x) in stats.as_object().unwrap() {
                let at = start + text[start..end].find(&format!("\"{name}\":")).unwrap();
                placed.push((at, format!("{group}.{name}")));
                sorted.push((format!("{group}.{name}"), x.as_f64().unwrap()));
            }
        }
        placed.sort();
        (sorted, placed.into_iter().map(|(_, n)| n).collect())
    }

    #[test]
    fn the_table_lists_what_the_json_holds_in_its_order_and_reads_it_back() {
        let names: Vec<String> = ErrorStats::names().collect();
        let values: Vec<f64> = (0..names.len()).map(|k| k as f64 * 0.5 + 1.0).collect();
        let e = ErrorStats::from_values(&values).unwrap();
        let (mut sorted, in_text) = json_entries(&e);
        let mut entries = e.entries();
        assert_eq!(entries.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>(), in_text, "the JSON's order");
        entries.sort_by(|a, b| a.0.cmp(&b.0));
        sorted.sort_by(|a, b| a.0.cmp(&b.0));
        assert_eq!(entries, sorted, "the JSON's names and values");
        assert_eq!(e.values(), values);
        assert_eq!(e.get("z.rmse"), Some(e.z.rmse));
        assert_eq!(e.get("position_norm.sse"), Some(e.position_norm.sse));
        assert!(ErrorStats::from_values(&values[1..]).is_none(), "one value short is refused");
    }
}
