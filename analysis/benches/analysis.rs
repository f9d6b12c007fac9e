//! Throughput of the analysis sinks over 864,000 synthetic frames (twice a
//! 1-hour 120 Hz flight's 432,000 samples): the statistics accumulator with
//! its summary, the Parquet and CSV tables, and the HTML report. `frames_only`
//! is the cost of making the frames, to subtract.
//!
//! `cargo bench -p analysis --bench analysis`

use std::hint::black_box;
use std::time::Duration;

use analysis::{ReportSink, RunInfo, StatsSink, TableSink, Window};
use criterion::{Criterion, criterion_group, criterion_main};
use replay::{Errors, Sink};
use testkit::frames as synthetic;

const FRAMES: usize = 864_000;

fn drive(errors: &[Errors], mut each: impl FnMut(&replay::Frame)) {
    let mut f = synthetic::template().expect("synthetic template");
    for (i, e) in errors.iter().enumerate() {
        synthetic::set(&mut f, i as u64, i as f64 / 120.0, *e);
        each(&f);
    }
}

fn run_info() -> RunInfo {
    RunInfo { title: "bench".into(), estimator: "general".into(), params: vec![("cable length".into(), "1 m".into())] }
}

fn benches(c: &mut Criterion) {
    let errors = synthetic::flight_errors(FRAMES, 1);
    let dir = tempfile::tempdir().expect("tempdir");
    let mut g = c.benchmark_group("analysis_864k_frames");
    g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));

    g.bench_function("frames_only", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            drive(&errors, |f| sum += f.errors.x);
            black_box(sum)
        })
    });
    g.bench_function("stats_push_and_report", |b| {
        b.iter(|| {
            let mut s = StatsSink::new(Window::all());
            drive(&errors, |f| assert!(s.push(f).expect("push").is_continue()));
            black_box(s.report(&run_info()).expect("report"))
        })
    });
    let mut filled = StatsSink::new(Window::all());
    drive(&errors, |f| assert!(filled.push(f).expect("push").is_continue()));
    g.bench_function("stats_report_only", |b| b.iter(|| black_box(filled.report(&run_info()).expect("report"))));
    g.bench_function("table_parquet", |b| {
        b.iter(|| {
            let mut t = TableSink::create(&dir.path().join("samples.parquet")).expect("create");
            drive(&errors, |f| assert!(t.push(f).expect("push").is_continue()));
            t.finish(&replay::RunSummary::default()).expect("finish");
            black_box(t.rows())
        })
    });
    g.bench_function("table_csv", |b| {
        b.iter(|| {
            let mut t = TableSink::create(&dir.path().join("samples.csv")).expect("create");
            drive(&errors, |f| assert!(t.push(f).expect("push").is_continue()));
            t.finish(&replay::RunSummary::default()).expect("finish");
            black_box(t.rows())
        })
    });
    g.bench_function("report_push_and_render", |b| {
        b.iter(|| {
            let mut r = ReportSink::default();
            drive(&errors, |f| assert!(r.push(f).expect("push").is_continue()));
            black_box(r.render(&filled, &run_info()).expect("render").len())
        })
    });
    g.finish();
}

criterion_group!(analysis_benches, benches);
criterion_main!(analysis_benches);
