//! The HTML report: self-contained (no fetchable reference of any kind, no
//! URL at all), holding the plots as inline SVG, the statistics, the
//! parameters and the dropouts, and small for a long flight.

use analysis::*;
use replay::{Sink, Skip, SkipReason};
use testkit::frames as synthetic;

const RATE_HZ: f64 = 120.0;

fn run_info() -> RunInfo {
    RunInfo {
        title: "flower <test> & co".into(),
        estimator: "general".into(),
        params: vec![("cable length".into(), "1.00 m".into()), ("cable mass".into(), "0.050 kg".into())],
    }
}

/// A flight of `n` frames through a stats and a report sink, with dropouts.
fn fly(n: usize) -> (StatsSink, ReportSink) {
    let mut stats = StatsSink::new(Window::all());
    let mut report = ReportSink::default();
    let errors = synthetic::flight_errors(n, 9);
    let mut f = synthetic::template().unwrap();
    for (i, e) in errors.iter().enumerate() {
        synthetic::set(&mut f, i as u64, i as f64 / RATE_HZ, *e);
        if i % 10_000 == 5000 {
            // A dropout right after this frame, 1/240 s later.
            let skip = Skip { stamp_ns: f.sample.stamp_ns + 4_166_667, reason: SkipReason::NoBracketingB };
            assert!(stats.skipped(&skip).unwrap().is_continue());
            assert!(report.skipped(&skip).unwrap().is_continue());
        }
        assert!(stats.push(&f).unwrap().is_continue());
        assert!(report.push(&f).unwrap().is_continue());
    }
    (stats, report)
}

/// Every way an HTML page or its CSS can make the browser fetch something.
fn fetchable_references(html: &str) -> Vec<String> {
    let lower = html.to_ascii_lowercase();
    let patterns = ["src=", "href=", "url(", "@import", "<script", "<link", "<img", "<iframe", "<object", "<embed", "srcset", "xlink:", "<use", "<image"];
    patterns.iter().filter(|p| lower.contains(*p)).map(|p| p.to_string()).collect()
}

#[test]
fn report_is_self_contained_with_every_section() {
    let (stats, report) = fly(30_000);
    let html = report.render(&stats, &run_info()).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(fetchable_references(&html).is_empty(), "fetchable: {:?}", fetchable_references(&html));
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("//www."), "a URL is in the report");
    // 5 time plots, 6 histograms, 1 dropout timeline.
    assert_eq!(html.matches("<svg").count(), 12);
    assert_eq!(html.matches("</svg>").count(), 12);
    for id in ["plot-x", "plot-y", "plot-z", "plot-psi", "plot-s", "hist-x", "hist-psi", "hist-norm", "plot-dropouts", "stats-axes", "stats-norm"] {
        assert!(html.contains(&format!("id=\"{id}\"")), "missing {id}");
    }
    // Plots are drawn: lines (polylines) and histogram bars (rects) in the SVG.
    assert!(html.matches("<polyline").count() >= 16, "{} polylines", html.matches("<polyline").count());
    assert!(html.matches("<rect").count() > 100);
    // The statistics, the parameters (escaped), the dropouts.
    let r = stats.report(&run_info()).unwrap();
    assert!(html.contains(&format!("<td>{}</td>", terminal::format_value(r.errors.z.std))));
    assert!(html.contains(&format!("<td>{}</td>", terminal::format_value(r.errors.position_norm.rmse))));
    assert!(html.contains("<th>cable length</th><td>1.00 m</td>"));
    assert!(html.contains("flower &lt;test&gt; &amp; co") && !html.contains("<test>"));
    assert!(html.contains("<th>dropped samples</th><td>3</td>"), "dropouts table");
    assert!(html.contains("41.671"), "dropout time 5000/120 + 1/240 s listed");
    assert!(html.contains("estimated") && html.contains("desired") && html.contains("quadrotor A"));
}

#[test]
fn long_flight_report_stays_small() {
    // One hour at 120 Hz.
    let (stats, report) = fly(432_000);
    let html = report.render(&stats, &run_info()).unwrap();
    let points = |svg_id: &str| {
        let start = html.find(&format!("id=\"{svg_id}\"")).unwrap();
        let end = start + html[start..].find("</figure>").unwrap();
        html[start..end].matches("<polyline").map(|_| ()).count()
    };
    assert!(points("plot-x") >= 4);
    // Each polyline has at most DEFAULT_MAX_POINTS points.
    for poly in html.split("<polyline").skip(1) {
        let pts = poly.split("points=\"").nth(1).unwrap().split('"').next().unwrap();
        assert!(pts.split_whitespace().count() <= html::DEFAULT_MAX_POINTS, "{} points", pts.split_whitespace().count());
    }
    assert!(html.len() < 3_000_000, "report is {} bytes", html.len());
    println!("1-hour report: {} bytes", html.len());
}

#[test]
fn report_without_statistics_still_renders() {
    let stats = StatsSink::new(Window::all());
    let report = ReportSink::default();
    let html = report.render(&stats, &run_info()).unwrap();
    assert!(html.contains("No statistics: no samples"));
    assert!(html.contains("No frames to plot"));
    assert!(!html.contains("NaN"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.html");
    report.write_html(&path, &stats, &run_info()).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), html);
}

#[test]
fn the_predicted_sigma_is_plotted_beside_the_error_with_the_budget() {
    let (mut stats, mut report) = (StatsSink::new(Window::all()), ReportSink::default());
    let errors = synthetic::flight_errors(2400, 3);
    let mut f = synthetic::template().unwrap();
    for (i, e) in errors.iter().enumerate() {
        synthetic::set(&mut f, i as u64, i as f64 / RATE_HZ, *e);
        let s = 1e-3 * (1.0 + (i as f64 / 600.0).sin().abs());
        f.uncertainty = replay::LowestPointUncertainty {
            mocap_sigma: Some([catenary::Vec3::repeat(5e-4); 2]),
            mocap_sigma_measured: true,
            cable_length_sigma_m: 5e-3,
            covariance: Some(nalgebra::Matrix3::from_diagonal_element(s * s)),
        };
        f.sample.truth = Some(Box::new(replay::Truth { lowest_point: Some(f.estimate.lowest_point), ..Default::default() }));
        assert!(stats.push(&f).unwrap().is_continue());
        assert!(report.push(&f).unwrap().is_continue());
    }
    let html = report.render(&stats, &run_info()).unwrap();
    for id in ["plot-sigma-x", "plot-sigma-y", "plot-sigma-z", "stats-uncertainty"] {
        assert!(html.contains(&format!("id=\"{id}\"")), "missing {id}");
    }
    let start = html.find("id=\"plot-sigma-z\"").unwrap();
    let figure = &html[start..start + html[start..].find("</figure>").unwrap()];
    // Error, true − estimated, +σ and −σ.
    assert!(figure.matches("<polyline").count() >= 4, "{}", figure.matches("<polyline").count());
    assert!(html.contains("−σ_z predicted") && html.contains("true − estimated z"));
    let u = stats.report(&run_info()).unwrap().uncertainty.unwrap();
    assert!(html.contains(&format!("<td>{}</td>", terminal::format_value(u.z.unwrap().median_std))));
    assert!(html.contains("error budget") && html.contains("(measured)"));
    assert!(fetchable_references(&html).is_empty());
}
