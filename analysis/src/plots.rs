//! The report's plots, drawn by plotters into SVG strings: a quantity against
//! time (estimated solid, desired dashed, quadrotor positions thin), an error
//! histogram, and a dropout timeline. The SVG's `xmlns` attribute is removed:
//! inline SVG in HTML5 needs none, and the report then holds no URL at all.
//! Axis ticks and labels come from [`ticks`] (matplotlib's choice), not from
//! plotters.

pub mod ticks;

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::AnalysisError;
pub use ticks::Ticks;

/// Tick labels on the time axis and on a value axis, at most.
const TIME_TICKS: usize = 10;
const VALUE_TICKS: usize = 8;

/// Plot size in pixels.
pub const TIME_PLOT_SIZE: (u32, u32) = (960, 300);
pub const HISTOGRAM_SIZE: (u32, u32) = (460, 260);
pub const TIMELINE_SIZE: (u32, u32) = (960, 160);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineKind {
    /// The estimate: solid, thick.
    Estimated,
    /// The reference: dashed.
    Desired,
    /// A quadrotor's position: solid, thin.
    Quadrotor,
}

/// One series of a time plot.
pub struct TimeSeries<'a> {
    pub label: String,
    pub kind: LineKind,
    pub color: RGBColor,
    pub points: &'a [(f64, f64)],
}

fn plot_err(plot: &str) -> impl Fn(String) -> AnalysisError + '_ {
    move |message| AnalysisError::Plot { plot: plot.to_string(), message }
}

/// A padded [lo, hi] range around finite values; a unit-wide range when empty.
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 { 0.05 * span } else { 0.5 * lo.abs().max(1e-3) };
    (lo - pad, hi + pad)
}

/// An f64 axis whose key points are given: the ticks (bold mesh and labels)
/// and, for the light mesh, the ticks of five times as many. Labels come from
/// the mesh's label formatter ([`Ticks::label`]).
struct Ticked {
    inner: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() { self.light.clone() } else { self.bold.clone() }
    }

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
}

/// The axis [lo, hi] with `ticks` and the light mesh of `5 × max_ticks`.
fn ticked(lo: f64, hi: f64, ticks: &Ticks, max_ticks: usize) -> Ticked {
    Ticked { inner: (lo..hi).into(), bold: ticks.values.clone(), light: Ticks::new(lo, hi, 5 * max_ticks).values }
}

/// Drop the SVG namespace URI (not a fetched resource, but no URL is simpler).
fn inline_svg(svg: String) -> String {
    svg.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1)
}

fn with_svg(size: (u32, u32), plot: &str, draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>) -> Result<String, AnalysisError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string()).map_err(plot_err(plot))?;
        draw(&root).map_err(plot_err(plot))?;
        root.present().map_err(|e| e.to_string()).map_err(plot_err(plot))?;
    }
    Ok(inline_svg(svg))
}

/// `quantity` (e.g. `x [m]`) against flight time, one line per series.
pub fn time_plot(title: &str, y_label: &str, series: &[TimeSeries]) -> Result<String, AnalysisError> {
    let (t0, t1) = padded_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = padded_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let (x_ticks, y_ticks) = (Ticks::new(t0, t1, TIME_TICKS), Ticks::new(y0, y1, VALUE_TICKS));
    with_svg(TIME_PLOT_SIZE, title, |root| {
        let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(ticked(t0, t1, &x_ticks, TIME_TICKS), ticked(y0, y1, &y_ticks, VALUE_TICKS))
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x_ticks.describe("t [s]"))
            .y_desc(y_ticks.describe(y_label))
            .x_label_formatter(&|v| x_ticks.label(*v))
            .y_label_formatter(&|v| y_ticks.label(*v))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e)?;
        for s in series {
            let pts = s.points.iter().copied();
            let color = s.color;
            let legend = move |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2));
            match s.kind {
                LineKind::Estimated => chart.draw_series(LineSeries::new(pts, color.stroke_width(2))).map_err(e)?.label(&s.label).legend(legend),
                LineKind::Quadrotor => chart.draw_series(LineSeries::new(pts, color.stroke_width(1))).map_err(e)?.label(&s.label).legend(legend),
                LineKind::Desired => chart.draw_series(DashedLineSeries::new(pts, 7, 5, color.stroke_width(2))).map_err(e)?.label(&s.label).legend(legend),
            };
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(e)
    })
}

/// Bin `values` into `bins` equal bins over their range: (lower edge, upper edge, count).
pub fn histogram_bins(values: &[f64], bins: usize) -> Vec<(f64, f64, u64)> {
    let (lo, hi) = values.iter().filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    if lo > hi {
        return Vec::new();
    }
    let (lo, hi) = if hi > lo { (lo, hi) } else { (lo - 0.5 * lo.abs().max(1e-6), hi + 0.5 * hi.abs().max(1e-6)) };
    histogram_bins_over(values, lo, hi, bins)
}

/// Bin the finite `values` in [lo, hi] (lo < hi) into `bins` equal bins.
pub fn histogram_bins_over(values: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<(f64, f64, u64)> {
    // Written so that NaN bounds fail too.
    if bins == 0 || hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return Vec::new();
    }
    let width = (hi - lo) / bins as f64;
    let per_width = bins as f64 / (hi - lo);
    let mut counts = vec![0u64; bins];
    for &v in values {
        // NaN fails both comparisons, so non-finite values outside are skipped too.
        if v >= lo && v <= hi {
            counts[(((v - lo) * per_width) as usize).min(bins - 1)] += 1;
        }
    }
    counts.into_iter().enumerate().map(|(i, c)| (lo + i as f64 * width, lo + (i + 1) as f64 * width, c)).collect()
}

/// A histogram of errors, `x_label` naming the axis and unit.
pub fn histogram_plot(title: &str, x_label: &str, values: &[f64], color: RGBColor) -> Result<String, AnalysisError> {
    let bins = histogram_bins(values, 40);
    let x_range = match (bins.first(), bins.last()) {
        (Some(a), Some(b)) => (a.0, b.1),
        _ => (0.0, 1.0),
    };
    let bars =
        Bars { size: HISTOGRAM_SIZE, title, x_range, x_desc: x_label, y_desc: "samples", labels: (6, 10), headroom: 1.08, style: color.mix(0.75).filled() };
    bar_plot(&bars, &bins)
}

/// Counts of events (dropouts) over flight time, as bars on [t0, t1].
pub fn timeline_plot(title: &str, times_s: &[f64], t0: f64, t1: f64) -> Result<String, AnalysisError> {
    let (t0, t1) = if t1 > t0 { (t0, t1) } else { padded_range([t0, t1].into_iter()) };
    let clipped: Vec<f64> = times_s.iter().copied().filter(|t| t.is_finite()).map(|t| t.clamp(t0, t1)).collect();
    let bins = histogram_bins_over(&clipped, t0, t1, 200);
    let bars =
        Bars { size: TIMELINE_SIZE, title, x_range: (t0, t1), x_desc: "t [s]", y_desc: "count", labels: (10, 3), headroom: 1.1, style: RED.mix(0.8).filled() };
    bar_plot(&bars, &bins)
}

/// How a bar chart of `(from, to, count)` bins is drawn.
struct Bars<'a> {
    size: (u32, u32),
    title: &'a str,
    x_range: (f64, f64),
    x_desc: &'a str,
    y_desc: &'a str,
    /// Most tick labels on x and on y.
    labels: (usize, usize),
    /// Top of the y axis as a multiple of the tallest bar.
    headroom: f64,
    style: ShapeStyle,
}

/// Bins as bars; empty bins are not drawn.
fn bar_plot(bars: &Bars, bins: &[(f64, f64, u64)]) -> Result<String, AnalysisError> {
    let top = bins.iter().map(|b| b.2).max().unwrap_or(1).max(1) as f64 * bars.headroom;
    let (x0, x1) = bars.x_range;
    let (x_ticks, y_ticks) = (Ticks::new(x0, x1, bars.labels.0), Ticks::integer(0.0, top, bars.labels.1));
    with_svg(bars.size, bars.title, |root| {
        let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
        let mut chart = ChartBuilder::on(root)
            .caption(bars.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(56)
            .build_cartesian_2d(ticked(x0, x1, &x_ticks, bars.labels.0), ticked(0.0, top, &y_ticks, bars.labels.1))
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x_ticks.describe(bars.x_desc))
            .y_desc(y_ticks.describe(bars.y_desc))
            .x_label_formatter(&|v| x_ticks.label(*v))
            .y_label_formatter(&|v| y_ticks.label(*v))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e)?;
        chart.draw_series(bins.iter().filter(|b| b.2 > 0).map(|&(a, b, c)| Rectangle::new([(a, 0.0), (b, c as f64)], bars.style))).map_err(e)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contents of every `<text>` element of an SVG.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text").skip(1).filter_map(|t| Some(t.split_once('>')?.1.split_once("</text>")?.0.trim().to_string())).collect()
    }

    #[test]
    fn a_nearly_flat_series_gets_distinct_labels_and_an_offset() {
        // 0.45 ± 10 µm over 10 s (padded by 5 %): matplotlib labels it
        // −1.0 … 1.0 in units of 1e-5 about 0.45 (see ticks::tests).
        let points: Vec<(f64, f64)> = (0..=1000).map(|k| (0.01 * k as f64, 0.45 + 1e-5 * (0.01 * k as f64 * std::f64::consts::FRAC_PI_2).sin())).collect();
        let series = [TimeSeries { label: "z".into(), kind: LineKind::Estimated, color: BLUE, points: &points }];
        let svg = time_plot("lowest point z", "z [m]", &series).unwrap();
        let texts = texts(&svg);
        for label in ["-1.0", "-0.5", "0.0", "0.5", "1.0"] {
            assert_eq!(texts.iter().filter(|t| *t == label).count(), 1, "{label} in {texts:?}");
        }
        assert!(texts.iter().any(|t| t == "z [m]  (×1e-5 +0.45)"), "{texts:?}");
        assert!(!texts.iter().any(|t| t.starts_with("0.4")), "{texts:?}");
        // The time axis, padded to [−0.5, 10.5] s: steps of 2 (steps of 1 would be 11 ticks, over 10).
        for label in ["0", "2", "4", "6", "8", "10"] {
            assert!(texts.iter().any(|t| t == label), "{label} in {texts:?}");
        }
    }
}
