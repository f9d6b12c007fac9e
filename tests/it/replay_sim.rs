//! Replays of flights flown by the closed-loop simulator (datasets): the
//! estimate against the simulator's ground truth on `/sim/…`, and
//! `catbench regress` on the logged controller outputs and on a baseline.

use crate::cli_support;
use cli_support::{catbench, run, text};
use std::ops::ControlFlow;
use std::path::Path;

use datasets::{LogOptions, Scenario, SimConfig, simulate_to_log};
use replay::{CONTINUE, Flow, Frame, LogSource, Sink, SinkError};

fn simulate(path: &Path, seconds: f64, config: impl FnOnce(&mut SimConfig)) {
    let scenario = Scenario::builtin("flower").unwrap();
    let mut c = SimConfig::for_scenario(&scenario);
    config(&mut c);
    simulate_to_log(scenario, c, path, LogOptions::new(seconds), |_| {}).unwrap();
}

/// Estimated − true lowest point of every frame.
#[derive(Default)]
struct TruthErrors(Vec<catenary::Vec3>);

impl Sink for TruthErrors {
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        let truth = f.sample.truth.as_ref().and_then(|t| t.lowest_point).expect("the simulator logs the true lowest point");
        self.0.push(f.estimate.lowest_point - truth);
        Ok(CONTINUE)
    }
}

fn replay_against_truth(path: &Path) -> Vec<catenary::Vec3> {
    let mut source = LogSource::open(path, record::TopicMap::default()).unwrap();
    let meta = source.params().unwrap();
    let cfg = replay::ReplayConfig {
        step: replay::StepParams {
            cable: meta.cable().unwrap(),
            gains: meta.gains.unwrap(),
            estimator: catenary::EstimatorKind::General,
            uncertainty: Default::default(),
        },
        association: replay::AssociationConfig::default(),
        reference: replay::ReferenceSource::Logged,
        t0_ns: None,
        velocity_cutoff_hz: replay::velocity::DEFAULT_CUTOFF_HZ,
        load: Default::default(),
    };
    let mut sink = TruthErrors::default();
    replay::run(&mut source, &cfg, &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap();
    sink.0
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (n, s) = v.fold((0usize, 0.0), |(n, s), x| (n + 1, s + x * x));
    (s / n as f64).sqrt()
}

#[test]
fn on_a_noiseless_simulated_flight_the_estimate_is_the_true_lowest_point() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ideal.mcap");
    simulate(&path, 10.0, |c| *c = c.clone().ideal());
    let d = replay_against_truth(&path);
    assert!(d.len() > 1000);
    let worst = d.iter().map(|v| v.norm()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "worst |estimate − truth| = {worst} m");
}

#[test]
fn on_a_simulated_flight_the_estimate_is_within_the_mocap_noise_of_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flower.mcap");
    let sigma = 5e-4;
    simulate(&path, 30.0, |c| c.mocap_noise_m = sigma);
    let d = replay_against_truth(&path);
    let rms_xy = rms(d.iter().flat_map(|v| [v.x, v.y]));
    let rms_z = rms(d.iter().map(|v| v.z));
    // x, y: the mean of the two noisy ends, σ/√2 per axis.
    assert!(rms_xy > 0.5 * sigma && rms_xy < sigma, "rms xy {rms_xy} m, σ = {sigma} m");
    // z: the mean height's noise and the sag's sensitivity to the span.
    assert!(rms_z > 0.3 * sigma && rms_z < 4.0 * sigma, "rms z {rms_z} m, σ = {sigma} m");
}

#[test]
fn regress_passes_on_the_unchanged_controller_and_fails_when_the_gains_change() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flower.mcap");
    let out = run(catbench().args(["simulate", "--scenario", "flower", "--duration", "10", "-q", "-o"]).arg(&log));
    assert!(out.status.success(), "{}", text(&out.stderr));

    let out = run(catbench().arg("regress").arg(&log).args(["--tolerance", "1e-7"]));
    assert!(out.status.success(), "{}{}", text(&out.stdout), text(&out.stderr));
    let table = text(&out.stdout);
    assert!(table.contains("A force_desired.x") && table.contains("B attitude_desired"), "{table}");
    assert!(table.contains("samples compared, 0 without logged outputs"), "{table}");

    let gains = dir.path().join("gains.toml");
    std::fs::write(&gains, "[gains]\nkv = 0.7\n").unwrap();
    let out = run(catbench().arg("regress").arg(&log).arg("--gains").arg(&gains));
    assert_eq!(out.status.code(), Some(1), "{}{}", text(&out.stdout), text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("first divergence at stamp") && err.contains("force_desired"), "{err}");

    // Switching the cable compensation off shows in that output first.
    let off = dir.path().join("off.toml");
    std::fs::write(&off, "[gains]\ntension_compensation = false\n").unwrap();
    let out = run(catbench().arg("regress").arg(&log).arg("--gains").arg(&off));
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("first divergence at stamp 1700000000000000000 ns"), "{}", text(&out.stderr));
}

#[test]
fn regress_against_a_baseline_fails_when_the_flight_tracks_worse() {
    let dir = tempfile::tempdir().unwrap();
    let fly = |name: &str, extra: &[&str]| {
        let p = dir.path().join(name);
        let out = run(catbench()
            .args(["simulate", "--scenario", "flower", "--cable", "chain", "--duration", "15", "--seed", "4", "-q"])
            .args(extra)
            .arg("-o")
            .arg(&p));
        assert!(out.status.success(), "{}", text(&out.stderr));
        p
    };
    let on = fly("on.mcap", &[]);
    let off = fly("off.mcap", &["--no-tension-compensation"]);
    let base = dir.path().join("base.json");
    let out = run(catbench().arg("replay").arg(&on).arg("-q").arg("--json").arg(&base));
    assert!(out.status.success(), "{}", text(&out.stderr));

    let out = run(catbench().arg("regress").arg(&on).arg("--baseline").arg(&base));
    assert!(out.status.success(), "{}{}", text(&out.stdout), text(&out.stderr));

    // Without the compensation the chain drags the lowest point down.
    let out = run(catbench().arg("regress").arg(&off).arg("--baseline").arg(&base));
    assert_eq!(out.status.code(), Some(1), "{}{}", text(&out.stdout), text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("worse than the baseline") && err.contains("z.rmse") && err.contains("z.mean_abs"), "{err}");
    assert!(text(&out.stdout).contains("z.rmse"), "{}", text(&out.stdout));
}

#[test]
fn a_simulated_hover_gets_its_noise_measured_and_its_estimate_errors_predicted() {
    // 0.5 mm of mocap noise (metadata `mocap_noise_m`), the true cable length:
    // with --cable-length-sigma 0 the measured noise alone must predict the
    // σ of true − estimated that `estimate_errors` finds.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("hover.mcap");
    let out = run(catbench().args(["simulate", "--scenario", "hover", "--duration", "20", "-q", "-o"]).arg(&log));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stats = dir.path().join("s.json");
    let out = run(catbench().arg("replay").arg(&log).args(["-q", "--cable-length-sigma", "0", "--json"]).arg(&stats));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let (u, e) = (&j["uncertainty"], &j["estimate_errors"]);
    assert_eq!(e["samples"], j["samples"], "every frame holds the truth");
    let measured = u["mocap_sigma_m"].as_f64().unwrap();
    assert!((measured / 5e-4 - 1.0).abs() < 0.15, "measured mocap σ {measured} m vs 0.5 mm");
    for axis in ["x", "y", "z"] {
        let (predicted, actual) = (u[axis]["median_std"].as_f64().unwrap(), e[axis]["std"].as_f64().unwrap());
        assert!((actual / predicted - 1.0).abs() < 0.1, "{axis}: σ of true − estimated {actual} vs predicted {predicted}");
    }
}
