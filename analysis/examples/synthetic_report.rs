//! Writes the analysis outputs of a synthetic flight (no log needed), to look
//! at them: `cargo run --release -p analysis --example synthetic_report -- DIR [SECONDS]`
//! writes DIR/report.html, DIR/stats.json, DIR/samples.parquet and prints the tables.

use analysis::*;
use replay::{Sink, Skip, SkipReason};
use testkit::frames as synthetic;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().ok_or("usage: synthetic_report DIR [SECONDS]")?);
    let seconds: f64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(120.0);
    std::fs::create_dir_all(&dir)?;
    let n = (seconds * 120.0) as usize;
    let mut stats = StatsSink::new(Window::all());
    let mut table = TableSink::create(&dir.join("samples.parquet"))?;
    let mut report = ReportSink::default();
    let mut frame = synthetic::template()?;
    for (i, e) in synthetic::flight_errors(n, 1).into_iter().enumerate() {
        synthetic::set(&mut frame, i as u64, i as f64 / 120.0, e);
        if i % 3001 == 1000 {
            let skip = Skip { stamp_ns: frame.sample.stamp_ns + 4_000_000, reason: SkipReason::NoBracketingB };
            let _ = (&mut stats, &mut report).skipped(&skip)?;
        }
        let _ = (&mut stats, &mut table, &mut report).push(&frame)?;
    }
    table.finish(&replay::RunSummary::default())?;
    let run = RunInfo {
        title: "synthetic flight".into(),
        estimator: "general".into(),
        params: vec![("cable length".into(), "1.00 m".into()), ("cable mass".into(), "0.050 kg".into()), ("rate".into(), "120 Hz".into())],
    };
    let r = stats.report(&run)?;
    r.write(&dir.join("stats.json"))?;
    report.write_html(&dir.join("report.html"), &stats, &run)?;
    println!("{}", render_tables(&r, TableStyle::Terminal, TableDetail::Paper));
    println!("{}", render_tables(&r, TableStyle::Markdown, TableDetail::Full));
    Ok(())
}
