//! Bench: export a 10-minute flight (72,000 frames at 120 Hz) to .rrd with
//! the 3-D scene at 30 Hz, as `catbench replay --rrd` does. Prints the median
//! wall time of a few runs (push of every frame through finish, footer
//! written) and the file size. Target: ≤ 3 s.
//!
//! Run: `cargo bench --release -p replay --features rerun --bench rerun_export`
//! (`RERUN_BENCH_RUNS=N` sets the number of runs, default 5).

#[path = "../tests/it/rerun_support/mod.rs"]
mod rerun_support;

use std::time::Instant;

use replay::Sink;
use replay::rerun::{Outputs, RerunSink, SceneOptions};

const FRAMES: u64 = 72_000;
const SAMPLE_RATE_HZ: f64 = 120.0;

fn export(frames: &[replay::Frame], path: &std::path::Path, rate_hz: f64) -> (f64, u64, replay::rerun::SinkStats) {
    let start = Instant::now();
    let outputs = Outputs { rrd: Some(path.to_owned()), ..Outputs::default() };
    let mut sink = RerunSink::open(&outputs, SceneOptions { rate_hz, ..SceneOptions::default() }).expect("open the .rrd");
    for frame in frames {
        assert!(sink.push(frame).expect("push").is_continue());
    }
    sink.finish(&replay::RunSummary::default()).expect("finish");
    let seconds = start.elapsed().as_secs_f64();
    (seconds, std::fs::metadata(path).expect("the .rrd exists").len(), sink.stats())
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() {
    // `cargo bench` passes `--bench`; a filter that is not ours skips the run.
    if std::env::args().skip(1).any(|a| !a.starts_with('-') && !"rerun_export".contains(a.as_str())) {
        return;
    }
    let runs: usize = std::env::var("RERUN_BENCH_RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(5).max(1);
    let built = Instant::now();
    let frames = rerun_support::flight(FRAMES, SAMPLE_RATE_HZ, true);
    println!("rerun_export: built {FRAMES} synthetic frames in {:.2} s (not timed below)", built.elapsed().as_secs_f64());
    let dir = tempfile::tempdir().expect("temp dir");
    for rate_hz in [30.0, 1e-3] {
        let mut times = Vec::new();
        let mut last = None;
        for run in 0..runs {
            let path = dir.path().join(format!("flight-{run}.rrd"));
            let (seconds, bytes, stats) = export(&frames, &path, rate_hz);
            std::fs::remove_file(&path).ok();
            times.push(seconds);
            last = Some((bytes, stats));
        }
        let (bytes, stats) = last.expect("one run");
        let label = if rate_hz >= 1.0 { format!("scene at {rate_hz} Hz") } else { "time series only".to_owned() };
        println!(
            "rerun_export: 10-min flight, {label}: median {:.3} s over {runs} runs (min {:.3}, max {:.3}); \
             {:.1} MB .rrd; {} scene frames, {} series rows in {} batches",
            median(times.clone()),
            times.iter().copied().fold(f64::INFINITY, f64::min),
            times.iter().copied().fold(0.0, f64::max),
            bytes as f64 / 1e6,
            stats.scene_frames,
            stats.series_rows,
            stats.series_batches,
        );
    }
}
