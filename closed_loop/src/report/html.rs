//! The closed loop's HTML report (`--report OUT.html`): self-contained, as
//! the replay's is (inline CSS and SVG, no script, no URL). It holds the
//! verdict, what was assumed, the per-axis table, the checks, every flight,
//! and per axis the three tracks overlaid — the recorded flight, the
//! baseline and the candidate (their first seed) — over the reference, and
//! their errors.
//!
//! [`TrackSink`] keeps min/max-decimated series of one flight (memory
//! O(points), not O(flight)).

use std::fmt::Write as _;
use std::path::Path;

use analysis::decimate::MinMaxDecimator;
use analysis::html::escape;
use analysis::plots::{LineKind, TimeSeries, time_plot};
use analysis::{AnalysisError, Axis};
use plotters::style::RGBColor;
use replay::{CONTINUE, Flow, Frame, Sink, SinkError};

use super::{ClosedLoopReport, table};

/// Points per plotted series.
pub const TRACK_POINTS: usize = 1000;

const RECORDED: RGBColor = RGBColor(31, 119, 180);
const BASELINE: RGBColor = RGBColor(44, 160, 44);
const CANDIDATE: RGBColor = RGBColor(255, 127, 14);
const DESIRED: RGBColor = RGBColor(214, 39, 40);

/// One flight's decimated series, per axis in [`Axis::ALL`] order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Track {
    /// The estimate (desired − error: ψ unwrapped as the reference is).
    pub estimated: Vec<Vec<(f64, f64)>>,
    pub desired: Vec<Vec<(f64, f64)>>,
    /// desired − estimated.
    pub error: Vec<Vec<(f64, f64)>>,
}

/// Collects a [`Track`].
#[derive(Debug, Clone)]
pub struct TrackSink {
    series: Vec<[MinMaxDecimator; 3]>,
}

impl Default for TrackSink {
    fn default() -> Self {
        TrackSink { series: Axis::ALL.iter().map(|_| std::array::from_fn(|_| MinMaxDecimator::new(TRACK_POINTS))).collect() }
    }
}

impl TrackSink {
    pub fn track(&self) -> Track {
        let pick = |k: usize| self.series.iter().map(|s| s[k].points()).collect();
        Track { estimated: pick(0), desired: pick(1), error: pick(2) }
    }
}

fn desired_of(frame: &Frame, axis: Axis) -> f64 {
    let d = &frame.desired;
    match axis {
        Axis::X => d.lowest_point.x,
        Axis::Y => d.lowest_point.y,
        Axis::Z => d.lowest_point.z,
        Axis::Psi => d.yaw,
        Axis::S => d.half_span,
    }
}

impl Sink for TrackSink {
    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        for (s, axis) in self.series.iter_mut().zip(Axis::ALL) {
            let (d, e) = (desired_of(frame, axis), axis.of(&frame.errors));
            s[0].push(frame.t, d - e);
            s[1].push(frame.t, d);
            s[2].push(frame.t, e);
        }
        Ok(CONTINUE)
    }
}

/// The three tracks the report overlays; any may be missing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Tracks<'a> {
    pub recorded: Option<&'a Track>,
    pub baseline: Option<&'a Track>,
    pub candidate: Option<&'a Track>,
}

/// The report as HTML text.
pub fn render(r: &ClosedLoopReport, tracks: Tracks) -> Result<String, AnalysisError> {
    let title = format!("catbench closed loop: {}", r.log);
    let mut html = String::with_capacity(1 << 20);
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n<style>{}</style>\n</head>\n<body>\n<h1>{t}</h1>\n",
        analysis::html::CSS,
        t = escape(&title)
    );
    let class = if r.passed { "caption" } else { "warning" };
    let _ = writeln!(html, "<p class=\"{class}\" id=\"verdict\">{}</p>", escape(&table::verdict(r)));
    html.push_str(&setup_section(r));
    html.push_str(&statistics_section(r));
    html.push_str(&flights_section(r));
    html.push_str(&plots_section(tracks)?);
    html.push_str("</body>\n</html>\n");
    Ok(html)
}

/// Render and write the report to `path`.
pub fn write(path: &Path, r: &ClosedLoopReport, tracks: Tracks) -> Result<(), AnalysisError> {
    let html = render(r, tracks)?;
    std::fs::write(path, html).map_err(|source| AnalysisError::Io { path: path.to_path_buf(), source })
}

fn list(items: &[String]) -> String {
    let mut out = String::from("<ul>\n");
    for i in items {
        let _ = writeln!(out, "<li>{}</li>", escape(i));
    }
    out.push_str("</ul>\n");
    out
}

fn setup_section(r: &ClosedLoopReport) -> String {
    let mut out = String::from("<h2>Set-up</h2>\n<table class=\"kv\">\n");
    let seeds: Vec<String> = r.seeds.iter().map(u64::to_string).collect();
    for (k, v) in [("seeds", seeds.join(", ")), ("baseline", r.baseline.setup.join("; ")), ("candidate (what differs)", table::candidate_changes(r).join("; "))]
    {
        let _ = writeln!(out, "<tr><th>{}</th><td>{}</td></tr>", escape(k), escape(&v));
    }
    out.push_str("</table>\n");
    if r.gap_indicative {
        out.push_str("<p class=\"warning\" id=\"assumed\">Not in the log, so the sim-to-real gap is only indicative:</p>\n");
        out.push_str(&list(&r.assumed.iter().map(|a| format!("{}: {}", a.what, a.value)).collect::<Vec<_>>()));
    }
    out
}

fn statistics_section(r: &ClosedLoopReport) -> String {
    let mut out = String::from(
        "<h2>Errors per axis</h2>\n<p>Errors are desired − estimated, as <code>replay</code> computes them; ± is the population σ over the seeds.</p>\n<table class=\"stats\" id=\"closed-loop-axes\">\n<tr><th></th>",
    );
    for a in Axis::ALL {
        let _ = write!(out, "<th>{} [{}]</th>", a.symbol(), a.unit());
    }
    out.push_str("</tr>\n");
    for (name, label) in table::shown() {
        for (l, cells) in table::rows(r, name, label) {
            let _ = write!(out, "<tr><th>{}</th>", escape(&l));
            for c in cells {
                let _ = write!(out, "<td>{}</td>", escape(&c));
            }
            out.push_str("</tr>\n");
        }
    }
    out.push_str("</table>\n");
    let _ = writeln!(out, "<h2>Checks</h2>\n<p>Tolerance {} % of the baseline, beyond the seed spread.</p>", r.tolerance * 100.0);
    let mut lines: Vec<String> = r.checks.iter().map(|c| c.describe()).collect();
    lines.extend(r.unflyable.iter().map(|u| format!("candidate cannot fly it: {u}")));
    out.push_str(&list(&lines));
    out
}

fn flights_section(r: &ClosedLoopReport) -> String {
    let mut out = String::from(
        "<h2>Flights</h2>\n<table class=\"stats\" id=\"flights\">\n<tr><th>arm</th><th>seed</th><th>samples</th><th>flown [s]</th><th>thrust saturations</th><th>taut steps</th><th>estimator failures</th><th>outcome</th></tr>\n",
    );
    for (arm, a) in [("baseline", &r.baseline), ("candidate", &r.candidate)] {
        for f in &a.runs {
            let outcome = match (&f.diverged_at_s, &f.stopped) {
                (Some(t), _) => format!("diverged at {t:.3} s"),
                (None, Some(why)) => why.clone(),
                (None, None) => "flown".into(),
            };
            let _ = writeln!(
                out,
                "<tr><th>{arm}</th><td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                f.seed,
                f.samples,
                f.flown_s,
                f.thrust_saturations,
                f.taut_steps,
                f.estimator_failures,
                escape(&outcome)
            );
        }
    }
    out.push_str("</table>\n");
    out
}

fn plots_section(tracks: Tracks) -> Result<String, AnalysisError> {
    let mut out = String::from("<h2>Tracks</h2>\n<p>The recorded flight, the baseline and the candidate (first seed) over the reference.</p>\n");
    let arms = [
        ("recorded", tracks.recorded, RECORDED, LineKind::Estimated),
        ("baseline", tracks.baseline, BASELINE, LineKind::Quadrotor),
        ("candidate", tracks.candidate, CANDIDATE, LineKind::Quadrotor),
    ];
    for (k, axis) in Axis::ALL.into_iter().enumerate() {
        let mut series = Vec::new();
        if let Some(d) = arms.iter().find_map(|a| a.1) {
            series.push(TimeSeries { label: "desired".into(), kind: LineKind::Desired, color: DESIRED, points: &d.desired[k] });
        }
        for (name, t, color, kind) in &arms {
            if let Some(t) = t {
                series.push(TimeSeries { label: (*name).into(), kind: *kind, color: *color, points: &t.estimated[k] });
            }
        }
        let unit = format!("{} [{}]", axis.symbol(), axis.unit());
        let svg = time_plot(&format!("{} of the lowest point", axis.symbol()), &unit, &series)?;
        let _ = writeln!(out, "<figure id=\"track-{}\">{svg}</figure>", axis.key());
        let errors: Vec<TimeSeries> = arms
            .iter()
            .filter_map(|(name, t, color, kind)| t.map(|t| TimeSeries { label: (*name).into(), kind: *kind, color: *color, points: &t.error[k] }))
            .collect();
        let svg = time_plot(&format!("error {}", axis.symbol()), &format!("e_{}", unit), &errors)?;
        let _ = writeln!(out, "<figure id=\"error-{}\">{svg}</figure>", axis.key());
    }
    Ok(out)
}
