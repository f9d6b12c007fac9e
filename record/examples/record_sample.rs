//! Writes a small sample log with every topic: `cargo run --release -p record --example record_sample -- OUT.mcap [STEPS]`.

#[path = "../tests/it/common/mod.rs"]
mod common;

fn main() {
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "sample.mcap".into());
    let steps = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let stats = common::record_flight(std::path::Path::new(&out), steps);
    println!("{out}: {} messages, {} bytes", stats.written, stats.bytes);
}
