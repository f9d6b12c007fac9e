//! The post-flight report (`--report report.html`): one self-contained HTML
//! file that needs no network — inline CSS, inline SVG plots (plotters), no
//! script, no font, image or style sheet loaded from anywhere, no URL.
//!
//! [`ReportSink`] keeps min/max-decimated series of what it plots (memory
//! O(points), not O(flight)); the histograms and the statistics come from the
//! [`StatsSink`] that ran beside it, so they cover the same window.

use std::fmt::Write as _;
use std::path::Path;

use plotters::style::RGBColor;
use replay::{CONTINUE, Flow, Frame, Sink, SinkError, Skip, SkipReason};

use crate::decimate::MinMaxDecimator;
use crate::plots::{LineKind, TimeSeries, histogram_plot, time_plot, timeline_plot};
use crate::terminal::format_value;
use crate::{AnalysisError, Axis, RunInfo, StatsReport, StatsSink};
use replay::MocapGaps;

/// Points per plotted series by default (≤ 2 per bucket, see [`MinMaxDecimator`]).
pub const DEFAULT_MAX_POINTS: usize = 2000;

const ESTIMATED: RGBColor = RGBColor(31, 119, 180);
const DESIRED: RGBColor = RGBColor(214, 39, 40);
const QUAD_A: RGBColor = RGBColor(44, 160, 44);
const QUAD_B: RGBColor = RGBColor(255, 127, 14);
const TRUTH: RGBColor = RGBColor(120, 120, 120);

/// Decimated series of one quantity.
#[derive(Debug, Clone)]
struct Quantity {
    estimated: MinMaxDecimator,
    desired: MinMaxDecimator,
    /// Quadrotor A's and B's positions on this axis (x, y, z only).
    quads: Option<[MinMaxDecimator; 2]>,
}

/// Decimated series of one lowest-point axis for the uncertainty plots.
#[derive(Debug, Clone)]
struct TrustSeries {
    /// Tracking error, desired − estimated.
    error: MinMaxDecimator,
    /// True − estimated (simulated flights).
    estimate_error: MinMaxDecimator,
    /// Predicted σ.
    std: MinMaxDecimator,
}

/// Collects what the HTML report plots; render it with [`ReportSink::render`].
#[derive(Debug, Clone)]
pub struct ReportSink {
    quantities: Vec<Quantity>,
    t_range: Option<(f64, f64)>,
    frames: u64,
    /// Flight times of frames with a non-finite error (first [`MAX_TIMES`]).
    non_finite_times_s: Vec<f64>,
    non_finite: u64,
    /// Stamps (ns) of the skipped samples of A (first [`MAX_TIMES`]).
    dropout_stamps_ns: Vec<i64>,
    /// The stamp at t = 0, from the first frame (stamp − t).
    t0_ns: Option<i64>,
    /// Frames the mocap never delivered, from gaps in A's stamps.
    mocap: MocapGaps,
    /// Error and predicted σ of the lowest point's x, y, z.
    trust: Vec<TrustSeries>,
    /// The load (`replay --load`): the force-balance estimate and the mass
    /// hung on the cable, kg.
    load: Option<[MinMaxDecimator; 2]>,
    max_points: usize,
}

/// How many event times the report keeps.
pub const MAX_TIMES: usize = 100_000;

impl Default for ReportSink {
    fn default() -> Self {
        Self::new(DEFAULT_MAX_POINTS)
    }
}

impl ReportSink {
    /// A report sink plotting at most `max_points` points per series.
    pub fn new(max_points: usize) -> Self {
        let d = || MinMaxDecimator::new(max_points);
        let quantities =
            Axis::ALL.iter().map(|a| Quantity { estimated: d(), desired: d(), quads: matches!(a, Axis::X | Axis::Y | Axis::Z).then(|| [d(), d()]) }).collect();
        let trust = (0..3).map(|_| TrustSeries { error: d(), estimate_error: d(), std: d() }).collect();
        ReportSink {
            quantities,
            t_range: None,
            frames: 0,
            non_finite_times_s: Vec::new(),
            non_finite: 0,
            dropout_stamps_ns: Vec::new(),
            t0_ns: None,
            mocap: MocapGaps::default(),
            trust,
            load: None,
            max_points,
        }
    }

    /// Frames pushed.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The report as HTML text. The statistics and histograms come from
    /// `stats`; `run` gives the title, parameters, counts and dropout times.
    pub fn render(&self, stats: &StatsSink, run: &RunInfo) -> Result<String, AnalysisError> {
        let report = stats.report(run);
        let mut html = String::with_capacity(1 << 20);
        let title = if run.title.is_empty() { "catbench flight report".to_string() } else { format!("catbench flight report: {}", run.title) };
        let _ = write!(
            html,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
            escape(&title),
            CSS,
            escape(&title)
        );
        match &report {
            Ok(r) => {
                let _ = writeln!(html, "<p class=\"caption\">{}</p>", escape(&crate::terminal::caption(r)));
            }
            Err(e) => {
                let _ = writeln!(html, "<p class=\"warning\">No statistics: {}</p>", escape(&e.to_string()));
            }
        }
        html.push_str(&parameters_section(run, stats));
        if let Ok(r) = &report {
            html.push_str(&statistics_section(r));
        }
        html.push_str(&self.plots_section()?);
        if let Ok(r) = &report {
            html.push_str(&self.uncertainty_section(r)?);
        }
        html.push_str(&self.load_section()?);
        if report.is_ok() {
            html.push_str(&histograms_section(stats)?);
        }
        html.push_str(&self.dropouts_section(stats)?);
        html.push_str("</body>\n</html>\n");
        Ok(html)
    }

    /// Flight times of the dropped samples of A, seconds (relative to the
    /// first dropout when no frame arrived).
    pub fn dropout_times_s(&self) -> Vec<f64> {
        self.flight_times_s(&self.dropout_stamps_ns)
    }

    /// Flight times at which the mocap resumed after a gap, seconds.
    pub fn mocap_gap_times_s(&self) -> Vec<f64> {
        self.flight_times_s(&self.mocap.gap_stamps_ns())
    }

    fn flight_times_s(&self, stamps_ns: &[i64]) -> Vec<f64> {
        let t0 = self.t0_ns.or(self.dropout_stamps_ns.first().copied()).unwrap_or(0);
        stamps_ns.iter().map(|s| (s - t0) as f64 * 1e-9).collect()
    }

    /// Render and write the report to `path`.
    pub fn write_html(&self, path: &Path, stats: &StatsSink, run: &RunInfo) -> Result<(), AnalysisError> {
        let html = self.render(stats, run)?;
        std::fs::write(path, &html).map_err(|source| AnalysisError::Io { path: path.to_path_buf(), source })?;
        tracing::debug!(path = %path.display(), bytes = html.len(), frames = self.frames, "wrote the HTML report");
        Ok(())
    }

    fn plots_section(&self) -> Result<String, AnalysisError> {
        let mut out = String::from("<h2>Tracking</h2>\n<p>Estimated solid, desired dashed; thin lines are the quadrotors' mocap positions.</p>\n");
        if self.frames == 0 {
            out.push_str("<p class=\"warning\">No frames to plot.</p>\n");
            return Ok(out);
        }
        for (axis, q) in Axis::ALL.iter().zip(&self.quantities) {
            let est = q.estimated.points();
            let des = q.desired.points();
            let quads = q.quads.as_ref().map(|[a, b]| (a.points(), b.points()));
            // Drawn in this order, so the dashed reference stays on top.
            let mut series = Vec::with_capacity(4);
            if let Some((a, b)) = &quads {
                series.push(TimeSeries { label: format!("quadrotor A {}", axis.symbol()), kind: LineKind::Quadrotor, color: QUAD_A, points: a });
                series.push(TimeSeries { label: format!("quadrotor B {}", axis.symbol()), kind: LineKind::Quadrotor, color: QUAD_B, points: b });
            }
            series.push(TimeSeries { label: format!("{} estimated", axis.symbol()), kind: LineKind::Estimated, color: ESTIMATED, points: &est });
            series.push(TimeSeries { label: format!("{} desired", axis.symbol()), kind: LineKind::Desired, color: DESIRED, points: &des });
            let title = match axis {
                Axis::Psi => "yaw ψ".to_string(),
                Axis::S => "half-span s".to_string(),
                other => format!("lowest point {}", other.symbol()),
            };
            let svg = time_plot(&title, &format!("{} [{}]", axis.symbol(), axis.unit()), &series)?;
            let _ = writeln!(out, "<figure class=\"plot\" id=\"plot-{}\">{svg}</figure>", axis.key());
        }
        Ok(out)
    }

    /// The estimate's predicted σ over time beside its error, per axis, and the error budget.
    fn uncertainty_section(&self, r: &StatsReport) -> Result<String, AnalysisError> {
        let (Some(caption), Some(u)) = (crate::terminal::uncertainty_caption(r), r.uncertainty.as_ref()) else { return Ok(String::new()) };
        let mut out = format!("<h2>Estimate uncertainty</h2>\n<p class=\"caption\">{}</p>\n", escape(&caption));
        if u.samples == 0 {
            out.push_str("<p>No sample had a covariance.</p>\n");
            return Ok(out);
        }
        out.push_str("<table class=\"stats\" id=\"stats-uncertainty\">\n<tr><th></th><th>x [m]</th><th>y [m]</th><th>z [m]</th></tr>\n");
        let cell = |v: Option<f64>| v.map_or_else(|| "-".to_string(), format_value);
        for (label, get) in crate::terminal::UNCERTAINTY_ROWS {
            let _ = write!(out, "<tr><th>{}</th>", escape(label));
            for k in 0..3 {
                let _ = write!(out, "<td>{}</td>", cell(u.axis(k).and_then(get)));
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</table>\n<p>Tracking error (desired − estimated) solid, ±predicted σ of the estimate dashed; grey: true − estimated where the log holds the truth.</p>\n");
        for (axis, s) in [Axis::X, Axis::Y, Axis::Z].iter().zip(&self.trust) {
            let (error, truth, std) = (s.error.points(), s.estimate_error.points(), s.std.points());
            let minus: Vec<(f64, f64)> = std.iter().map(|&(t, v)| (t, -v)).collect();
            let sym = axis.symbol();
            let mut series = vec![TimeSeries { label: format!("e_{sym}"), kind: LineKind::Estimated, color: ESTIMATED, points: &error }];
            if !truth.is_empty() {
                series.push(TimeSeries { label: format!("true − estimated {sym}"), kind: LineKind::Quadrotor, color: TRUTH, points: &truth });
            }
            series.push(TimeSeries { label: format!("+σ_{sym} predicted"), kind: LineKind::Desired, color: DESIRED, points: &std });
            series.push(TimeSeries { label: format!("−σ_{sym} predicted"), kind: LineKind::Desired, color: DESIRED, points: &minus });
            let svg = time_plot(&format!("lowest point {sym}: error and predicted σ"), &format!("{sym} [m]"), &series)?;
            let _ = writeln!(out, "<figure class=\"plot\" id=\"plot-sigma-{}\">{svg}</figure>", axis.key());
        }
        Ok(out)
    }

    /// The load's mass over time, when the replay had a load.
    fn load_section(&self) -> Result<String, AnalysisError> {
        let Some([estimate, hung]) = &self.load else { return Ok(String::new()) };
        let (est, hung) = (estimate.points(), hung.points());
        let mut out = String::from(
            "<h2>Load</h2>\n<p>The load's mass: the force-balance estimate (<code>--load auto</code>) solid, the mass the estimator hung on the cable dashed.</p>\n",
        );
        let mut series = Vec::with_capacity(2);
        if !est.is_empty() {
            series.push(TimeSeries { label: "estimated from the force balance".into(), kind: LineKind::Estimated, color: ESTIMATED, points: &est });
        }
        series.push(TimeSeries { label: "hung on the cable".into(), kind: LineKind::Desired, color: DESIRED, points: &hung });
        let svg = time_plot("load mass", "m [kg]", &series)?;
        let _ = writeln!(out, "<figure class=\"plot\" id=\"plot-load\">{svg}</figure>");
        Ok(out)
    }

    fn dropouts_section(&self, stats: &StatsSink) -> Result<String, AnalysisError> {
        let c = stats.counts();
        let mut out = String::from("<h2>Dropouts</h2>\n<table class=\"kv\">\n");
        let mut rows: Vec<(String, u64)> = vec![
            ("mocap gaps in A's stamps (> 1.5 periods)".into(), self.mocap.gaps()),
            ("mocap frames missing in them".into(), self.mocap.missing_frames()),
            ("dropped samples".into(), c.dropped),
            ("flagged (span ≥ cable length)".into(), c.flagged),
            ("non-finite errors".into(), c.non_finite),
            ("outside the window".into(), c.outside_window),
        ];
        rows.extend(stats.skip_counts().nonzero().map(|(r, n)| (format!("skipped: {}", r.name()), n)));
        for (k, v) in rows {
            let _ = writeln!(out, "<tr><th>{}</th><td>{v}</td></tr>", escape(&k));
        }
        out.push_str("</table>\n");
        let mut times: Vec<f64> = self
            .dropout_times_s()
            .into_iter()
            .chain(self.mocap_gap_times_s())
            .chain(self.non_finite_times_s.iter().copied())
            .filter(|t| t.is_finite())
            .collect();
        times.sort_by(f64::total_cmp);
        if times.is_empty() {
            out.push_str("<p>No dropouts.</p>\n");
            return Ok(out);
        }
        let (t0, t1) = self.t_range.unwrap_or((times[0], times[times.len() - 1]));
        let svg = timeline_plot("dropouts over time", &times, t0.min(times[0]), t1.max(times[times.len() - 1]))?;
        let _ = writeln!(out, "<figure class=\"plot\" id=\"plot-dropouts\">{svg}</figure>");
        let shown: Vec<String> = times.iter().take(200).map(|t| format!("{t:.3}")).collect();
        let more = if times.len() > 200 { format!(" … and {} more", times.len() - 200) } else { String::new() };
        let _ = writeln!(out, "<p class=\"times\">Times [s]: {}{more}</p>", shown.join(", "));
        Ok(out)
    }
}

impl Sink for ReportSink {
    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        let t = frame.t;
        self.frames += 1;
        self.mocap.observe(frame.sample.stamp_ns);
        if self.t0_ns.is_none() && t.is_finite() {
            self.t0_ns = Some(frame.sample.stamp_ns - (t * 1e9).round() as i64);
        }
        if t.is_finite() {
            self.t_range = Some(self.t_range.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        }
        let e = &frame.estimate;
        let d = &frame.desired;
        // ψ is plotted on the desired yaw's (unwrapped) branch: desired − the
        // wrapped error, so a yaw that crosses ±π draws no false jump.
        let yaw = if frame.errors.psi.is_finite() { d.yaw - frame.errors.psi } else { e.yaw };
        let est = [e.lowest_point.x, e.lowest_point.y, e.lowest_point.z, yaw, e.half_span];
        let des = [d.lowest_point.x, d.lowest_point.y, d.lowest_point.z, d.yaw, d.half_span];
        let (pa, pb) = (&frame.sample.pose_a.position, &frame.sample.pose_b.position);
        for (i, q) in self.quantities.iter_mut().enumerate() {
            q.estimated.push(t, est[i]);
            q.desired.push(t, des[i]);
            if let Some([a, b]) = q.quads.as_mut() {
                a.push(t, pa[i]);
                b.push(t, pb[i]);
            }
        }
        self.push_trust(frame);
        if let Some(l) = &frame.load {
            let n = self.max_points;
            let [estimate, hung] = self.load.get_or_insert_with(|| [MinMaxDecimator::new(n), MinMaxDecimator::new(n)]);
            if let Some(m) = l.estimate_kg {
                estimate.push(t, m);
            }
            hung.push(t, l.mass_kg);
        }
        let errs = &frame.errors;
        if ![errs.x, errs.y, errs.z, errs.psi, errs.s].iter().all(|v| v.is_finite()) {
            self.non_finite += 1;
            if self.non_finite_times_s.len() < MAX_TIMES {
                self.non_finite_times_s.push(t);
            }
        }
        Ok(CONTINUE)
    }

    fn skipped(&mut self, skip: &Skip) -> Result<Flow, SinkError> {
        // A sample that arrived but was dropped is no mocap gap; a stamp out of
        // A's timeline is no arrival on it.
        let on_timeline = !matches!(skip.reason, SkipReason::OutOfOrderA | SkipReason::DuplicateA | SkipReason::StampJumpA);
        if skip.reason.drops_sample() && on_timeline {
            self.mocap.observe(skip.stamp_ns);
        }
        if skip.reason.drops_sample() && self.dropout_stamps_ns.len() < MAX_TIMES {
            self.dropout_stamps_ns.push(skip.stamp_ns);
        }
        Ok(CONTINUE)
    }
}

impl ReportSink {
    fn push_trust(&mut self, frame: &Frame) {
        let t = frame.t;
        let e = &frame.errors;
        let std = frame.uncertainty.std();
        let truth = frame.sample.truth.as_ref().and_then(|truth| truth.lowest_point).map(|p| p - frame.estimate.lowest_point);
        for (k, s) in self.trust.iter_mut().enumerate() {
            s.error.push(t, [e.x, e.y, e.z][k]);
            if let Some(sd) = std {
                s.std.push(t, sd[k]);
            }
            if let Some(d) = truth {
                s.estimate_error.push(t, d[k]);
            }
        }
    }
}

fn parameters_section(run: &RunInfo, stats: &StatsSink) -> String {
    let mut out = String::from("<h2>Flight parameters</h2>\n<table class=\"kv\">\n");
    let w = stats.window();
    let window = if w.is_all() {
        "whole flight".to_string()
    } else {
        format!("{} to {}", w.from_s.map_or("start".into(), |v| format!("{v} s")), w.to_s.map_or("end".into(), |v| format!("{v} s")))
    };
    let mut rows = vec![("estimator".to_string(), run.estimator.clone()), ("statistics window".to_string(), window)];
    rows.extend(run.params.iter().cloned());
    for (k, v) in rows {
        let _ = writeln!(out, "<tr><th>{}</th><td>{}</td></tr>", escape(&k), escape(&v));
    }
    out.push_str("</table>\n");
    out
}

fn statistics_section(r: &StatsReport) -> String {
    let mut out = String::from(
        "<h2>Error statistics</h2>\n<p>Errors are desired − estimated; σ is the population standard deviation; p95 interpolates linearly.</p>\n<table class=\"stats\" id=\"stats-axes\">\n<tr><th></th>",
    );
    for a in Axis::ALL {
        let _ = write!(out, "<th>{} [{}]</th>", a.symbol(), a.unit());
    }
    out.push_str("</tr>\n");
    for stat in crate::AxisStats::TABLE {
        let _ = write!(out, "<tr><th>{}</th>", escape(stat.label));
        for a in Axis::ALL {
            let _ = write!(out, "<td>{}</td>", format_value((stat.get)(r.errors.axis(a))));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
    let n = &r.errors.position_norm;
    out.push_str("<table class=\"stats\" id=\"stats-norm\">\n<tr><th>‖e‖ [m]</th>");
    for stat in crate::NormStats::TABLE {
        let _ = write!(out, "<th>{}</th>", escape(stat.label));
    }
    out.push_str("</tr>\n<tr><th>lowest point</th>");
    for stat in crate::NormStats::TABLE {
        let _ = write!(out, "<td>{}</td>", format_value((stat.get)(n)));
    }
    out.push_str("</tr>\n</table>\n");
    out
}

fn histograms_section(stats: &StatsSink) -> Result<String, AnalysisError> {
    let mut out = String::from("<h2>Error histograms</h2>\n<div class=\"grid\">\n");
    for a in Axis::ALL {
        let svg = histogram_plot(&format!("error {}", a.symbol()), &format!("e_{} [{}]", a.symbol(), a.unit()), stats.values(a), ESTIMATED)?;
        let _ = writeln!(out, "<figure class=\"hist\" id=\"hist-{}\">{svg}</figure>", a.key());
    }
    let svg = histogram_plot("lowest-point error norm", "‖e‖ [m]", stats.norms(), DESIRED)?;
    let _ = writeln!(out, "<figure class=\"hist\" id=\"hist-norm\">{svg}</figure>");
    out.push_str("</div>\n");
    Ok(out)
}

/// Escape text for HTML element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The reports' stylesheet (the closed loop's report shares it).
pub const CSS: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1000px;color:#222}\
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:.6em 0}th,td{border:1px solid #ccc;padding:.25em .6em}\
table.stats td{text-align:right;font-family:monospace}table.kv th{text-align:left;font-weight:normal;background:#f6f6f6}\
figure{margin:.6em 0}.grid{display:flex;flex-wrap:wrap;gap:.5em}.caption{color:#555}\
.warning{color:#a00}.times{font-family:monospace;font-size:.85em;word-break:break-word}";
