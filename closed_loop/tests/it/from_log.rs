//! The closed loop through the replay engine: a flight flown again from a recorded log's
//! metadata gives the recorded frames back, frame for frame (the recorder
//! and the log reader are the independent path); the probe measures the
//! mocap the simulator was told to make; a diverging candidate is an outcome.

use std::ops::ControlFlow;
use std::path::Path;

use catenary::Vec3;
use closed_loop::{FlightPlan, FlightProbe, flight_config, fly};
use datasets::{LogOptions, Scenario, SimConfig};
use replay::{Flight, Overrides, ReplayConfig};
use testkit::collect::Collect;

/// Simulate `config` into `path` and replay the log into a collector and a
/// probe as `catbench replay` and `catbench simulate` do: `replay::Flight`
/// with no overrides, whose configuration is the CLI's defaults under the
/// log's metadata.
fn record_and_replay(
    scenario: Scenario,
    config: SimConfig,
    seconds: f64,
    path: &Path,
) -> (record::Params, ReplayConfig, Collect, FlightProbe, replay::RunSummary) {
    datasets::simulate_to_log(scenario, config, path, LogOptions::new(seconds), |_| {}).unwrap();
    let mut flight = Flight::open(&record::FlightInput::Log(path.to_path_buf()), Overrides::default()).unwrap();
    let (mut frames, mut probe) = (Collect::default(), FlightProbe::new(true));
    let summary = flight.run(&mut (&mut frames, &mut probe), &mut |_, _| ControlFlow::Continue(())).unwrap();
    (flight.meta, flight.config, frames, probe, summary)
}

#[test]
fn a_flight_flown_again_from_its_log_gives_the_recorded_frames() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario::builtin("line").unwrap();
    let mut config = SimConfig::for_scenario(&scenario);
    config.seed = 4;
    let (meta, cfg, recorded, probe, summary) = record_and_replay(scenario, config, 6.0, &dir.path().join("line.mcap"));
    let (plan, _) = FlightPlan::baseline(&probe.recording(&meta, &cfg, None, &summary)).unwrap();
    let mut again = Collect::default();
    let (outcome, _) = fly(&plan, 4, &flight_config(&cfg, &plan), &mut again, &mut |_| {}).unwrap();
    assert!(!outcome.failed() && (outcome.flown_s - 6.0).abs() < 0.01, "{outcome:?}");
    assert!(recorded.frames.len() > 700 && again.finished);
    assert_eq!(again.frames.len(), recorded.frames.len());
    assert_eq!(again.skips, recorded.skips, "the same dropouts");
    for (a, r) in again.frames.iter().zip(&recorded.frames) {
        assert_eq!((a.sample.stamp_ns, a.t), (r.sample.stamp_ns, r.t));
        assert_eq!(a.errors, r.errors, "at {} s", r.t);
        assert_eq!(a.sample.pose_b.position, r.sample.pose_b.position);
    }
}

#[test]
fn the_probe_measures_the_mocap_the_simulator_made() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario::builtin("flower").unwrap();
    let mut config = SimConfig::for_scenario(&scenario);
    (config.mocap_hz, config.mocap_noise_m, config.dropout_probability) = (100.0, 0.001, 0.02);
    let (meta, cfg, recorded, probe, summary) = record_and_replay(scenario.clone(), config, 20.0, &dir.path().join("flower.mcap"));
    let m = probe.mocap();
    println!("{m:?}");
    assert!((m.rate_hz.unwrap() - 100.0).abs() < 1e-6);
    assert!(m.noise_measured && (m.noise_m.unwrap() - 0.001).abs() < 0.15e-3, "{m:?}");
    // 2 % of 2,001 frames: a binomial count, σ ≈ 6 frames.
    let p = m.dropout_probability.unwrap();
    assert!((p - 0.02).abs() < 0.008, "{p}");
    let (t, start) = probe.first().unwrap();
    assert_eq!(t, recorded.frames[0].t);
    // Where the simulator started: on the reference's mapped positions, at its velocities.
    let (a, _) = catenary::map_setpoint(&scenario.cable, &scenario.reference.setpoint(t)).unwrap();
    assert!((start.position[0] - a.position).norm() < 5e-3, "{:?} vs {:?}", start.position[0], a.position);
    assert!((start.velocity[0] - a.velocity).norm() < 0.05, "{:?} vs {:?}", start.velocity[0], a.velocity);
    // With the metadata's mocap keys removed it is a lab's flight: measured values fill in.
    let mut lab = meta.clone();
    lab.extra.retain(|k, _| !k.starts_with("mocap") && k != "source" && k != "dropout_probability");
    let (plan, assumed) = FlightPlan::baseline(&probe.recording(&lab, &cfg, None, &summary)).unwrap();
    assert_eq!((plan.config.mocap_hz, plan.config.mocap_noise_m), (m.rate_hz.unwrap(), m.noise_m.unwrap()));
    assert!(assumed.iter().any(|a| a.what == "mocap noise" && a.value.contains("measured")), "{assumed:?}");
    assert_eq!(plan.start.map(|s| s.position), Some(start.position));
}

#[test]
fn a_diverging_candidate_is_an_outcome_not_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario::builtin("hover").unwrap();
    let (meta, cfg, _, probe, summary) = record_and_replay(scenario.clone(), SimConfig::for_scenario(&scenario), 2.0, &dir.path().join("hover.mcap"));
    let (plan, _) = FlightPlan::baseline(&probe.recording(&meta, &cfg, None, &summary)).unwrap();
    // An attitude loop far too stiff for a 500 Hz integrator, with thrust to spare.
    let mut gains = plan.config.gains;
    (gains.kr, gains.komega, gains.max_thrust) = (Vec3::repeat(50.0), Vec3::repeat(5.0), 1e3);
    let wild = plan.with_changes(&closed_loop::Changes { gains: Some(gains), ..Default::default() }).unwrap();
    let mut frames = Collect::default();
    let (outcome, _) = fly(&wild, 0, &flight_config(&cfg, &wild), &mut frames, &mut |_| {}).unwrap();
    println!("{outcome:?}, {} frames", frames.frames.len());
    let t = outcome.diverged_at_s.expect("the flight diverges");
    assert!(t < 2.0 && outcome.failed() && (outcome.flown_s - t).abs() < 1e-9);
    assert!(frames.finished, "the frames before the divergence are replayed and finished");
}
