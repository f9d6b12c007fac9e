//! Simulated seconds per wall-clock second: the `flower` scenario at 500 Hz
//! physics (RK4; the catenary force held over each step by default, or
//! evaluated at every stage), 120 Hz mocap, estimator and
//! controller on every sample; alone and recorded to MCAP.
//!
//! Throughput is reported in elements = simulated milliseconds, so
//! "K elem/s" reads as "× real time". Run:
//! `cargo bench -p datasets --bench simulate`

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use datasets::{LogOptions, Scenario, SimConfig, Simulator, simulate_to_log};

const SIM_SECONDS: f64 = 10.0;

fn flower(per_stage: bool) -> (Scenario, SimConfig) {
    let scenario = Scenario::builtin("flower").unwrap();
    let mut config = SimConfig::for_scenario(&scenario);
    config.cable_force_per_stage = per_stage;
    (scenario, config)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("flower_500hz");
    g.sample_size(20);
    g.throughput(Throughput::Elements((SIM_SECONDS * 1000.0) as u64));
    g.bench_function("simulator_10s", |b| {
        b.iter(|| {
            let (scenario, config) = flower(false);
            let mut sim = Simulator::new(scenario, config).unwrap();
            while sim.time() < SIM_SECONDS {
                black_box(sim.step().unwrap());
            }
        })
    });
    g.bench_function("simulator_10s_cable_every_stage", |b| {
        b.iter(|| {
            let (scenario, config) = flower(true);
            let mut sim = Simulator::new(scenario, config).unwrap();
            while sim.time() < SIM_SECONDS {
                black_box(sim.step().unwrap());
            }
        })
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.mcap");
    g.bench_function("simulate_to_log_10s", |b| {
        b.iter(|| {
            let (scenario, config) = flower(false);
            simulate_to_log(scenario, config, &path, LogOptions::new(SIM_SECONDS), |_| {}).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
