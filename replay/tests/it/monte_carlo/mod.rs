//! Validation that cannot be tuned: the lowest point's predicted σ against
//! the simulator, whose noise is known.
//!
//! Each configuration flies 200 seeds of the closed-loop simulator
//! (`datasets::Simulator`, 120 Hz mocap, 0.5 mm of noise per axis, 8 ms
//! latency, 0.2 % dropouts). Every mocap sample the controller used goes
//! through the replay step (`replay::replay_step`) with the configured σ
//! given, with the true cable length (σ_ℓ = 0: the mocap part alone) and
//! with one off by δℓ ~ N(0, 5 mm), drawn afresh for each sample: one
//! sample's covariance does not depend on whether δℓ is shared between
//! samples, and a δℓ drawn once per flight would leave only 200 independent
//! draws of it. The estimate is compared with the simulator's true lowest
//! point at the same measurement time.
//!
//! Per mocap frame index k the empirical variance of (estimate − truth) over
//! the seeds (about its mean over the seeds, so a second-order bias is not
//! counted as noise) is pooled over the frames, and so is the predicted
//! variance (the mean over seeds of the covariance's diagonal); the ratio
//! of their square roots must lie within 10 % of 1 on each axis.
//!
//! The same samples feed the replay's noise meters (`replay::noise`): the
//! mean measured variance per axis must give the configured σ within 15 %.
//!
//! `cargo test --release -p replay --test replay_synthetic monte_carlo -- --nocapture`
//! prints the tables of docs/EXPERIMENTS.md.

use std::sync::Arc;

use catenary::{Catenary, Vec3};
use datasets::{Flower, Hover, Reference, Scenario, SimConfig, Simulator};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use replay::noise::{DEFAULT_WINDOW, NoiseMeter};
use replay::{Pose, Sample, StepParams, UncertaintyParams, Velocities, replay_step};

const SEEDS: u64 = 200;
const MOCAP_SIGMA_M: f64 = 0.0005;

/// One configuration: a reference flown for `duration_s`, the length off by σ_ℓ.
struct Config {
    name: &'static str,
    reference: Arc<dyn Reference>,
    duration_s: f64,
    length_sigma_m: f64,
}

/// Sums over the seeds at one mocap frame index, per axis.
#[derive(Clone, Copy, Default)]
struct AtIndex {
    n: u64,
    e: [f64; 3],
    e2: [f64; 3],
    predicted_var: [f64; 3],
    span_ratio: f64,
}

/// What one seed's flight gives: per frame index, (estimate − truth,
/// predicted variance, s/(ℓ/2)); and the meters' mean variance per axis of A and B.
struct Flight {
    samples: Vec<(u64, Vec3, Vec3, f64)>,
    measured_var: [f64; 6],
    measured_n: u64,
}

fn fly(config: &Config, seed: u64) -> Flight {
    let scenario = Scenario::from_reference(config.reference.clone(), config.duration_s);
    let mut sim_config = SimConfig::for_scenario(&scenario);
    sim_config.seed = seed;
    sim_config.mocap_noise_m = MOCAP_SIGMA_M;
    let cable = scenario.cable;
    let mut sim = Simulator::new(scenario, sim_config).expect("the scenario simulates");
    let mut length_rng = ChaCha8Rng::seed_from_u64(1_000_000 + seed);
    let length_error = Normal::new(0.0, config.length_sigma_m).unwrap();
    let uncertainty = UncertaintyParams { mocap_sigma_m: Some(MOCAP_SIGMA_M), cable_length_sigma_m: config.length_sigma_m };
    let mut meters = [NoiseMeter::new(DEFAULT_WINDOW, 50_000_000), NoiseMeter::new(DEFAULT_WINDOW, 50_000_000)];
    let mut flight = Flight { samples: Vec::new(), measured_var: [0.0; 6], measured_n: 0 };
    let (gains, estimator) = (sim.config().gains, sim.config().estimator);
    while sim.time() < config.duration_s {
        for tick in sim.step().expect("the flight stays finite") {
            let f = &tick.frame;
            let stamp_ns = (f.t * 1e9).round() as i64;
            for (m, p) in meters.iter_mut().zip(&f.position) {
                m.push(stamp_ns, p);
            }
            if let (Some(va), Some(vb)) = (meters[0].variance(), meters[1].variance()) {
                for (k, v) in va.iter().chain(vb.iter()).enumerate() {
                    flight.measured_var[k] += v;
                }
                flight.measured_n += 1;
            }
            let pose = |p: Vec3| Pose { position: p, orientation: nalgebra::UnitQuaternion::identity() };
            let sample = Sample { stamp_ns, pose_a: pose(f.position[0]), pose_b: pose(f.position[1]), ..Default::default() };
            let length = cable.length + length_error.sample(&mut length_rng);
            let step = StepParams { cable: Catenary { length, ..cable }, gains, estimator, uncertainty };
            let Ok(frame) = replay_step(sample, f.t, &step, tick.desired, &Velocities::default()) else { continue };
            let Some(std) = frame.uncertainty.std() else { continue };
            let span = 0.5 * (f.true_position[1] - f.true_position[0]).xy().norm();
            flight.samples.push((f.index, frame.estimate.lowest_point - tick.truth.lowest_point, std.component_mul(&std), span / (0.5 * cable.length)));
        }
    }
    flight
}

/// Empirical over predicted σ per axis, the s/(ℓ/2) range, samples, and the
/// measured σ per axis of A and B.
struct Outcome {
    ratio: [f64; 3],
    predicted_std: [f64; 3],
    span_ratio: (f64, f64),
    samples: u64,
    measured_std: [f64; 6],
}

fn run(config: &Config) -> Outcome {
    let flights: Vec<Flight> = (0..SEEDS).into_par_iter().map(|seed| fly(config, seed)).collect();
    let frames = flights.iter().flat_map(|f| &f.samples).map(|s| s.0).max().unwrap_or(0) as usize + 1;
    let mut at = vec![AtIndex::default(); frames];
    for (k, e, var, span) in flights.iter().flat_map(|f| &f.samples) {
        let a = &mut at[*k as usize];
        a.n += 1;
        a.span_ratio = *span;
        for i in 0..3 {
            a.e[i] += e[i];
            a.e2[i] += e[i] * e[i];
            a.predicted_var[i] += var[i];
        }
    }
    // Indices every seed reached (a dropout loses one seed's sample there; keep n ≥ 190).
    let used: Vec<&AtIndex> = at.iter().filter(|a| a.n >= SEEDS - 10).collect();
    let mut ratio = [0.0; 3];
    let mut predicted_std = [0.0; 3];
    for i in 0..3 {
        let empirical: f64 = used.iter().map(|a| a.e2[i] / a.n as f64 - (a.e[i] / a.n as f64).powi(2)).sum::<f64>() / used.len() as f64;
        let predicted: f64 = used.iter().map(|a| a.predicted_var[i] / a.n as f64).sum::<f64>() / used.len() as f64;
        ratio[i] = (empirical / predicted).sqrt();
        predicted_std[i] = predicted.sqrt();
    }
    let spans = used.iter().map(|a| a.span_ratio);
    let span_ratio = spans.clone().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| (lo.min(s), hi.max(s)));
    let n: u64 = flights.iter().map(|f| f.measured_n).sum();
    let measured_std = std::array::from_fn(|k| (flights.iter().map(|f| f.measured_var[k]).sum::<f64>() / n as f64).sqrt());
    Outcome { ratio, predicted_std, span_ratio, samples: used.iter().map(|a| a.n).sum(), measured_std }
}

fn configs() -> Vec<Config> {
    let hover = |s: f64| Arc::new(Hover { half_span: s, ..Hover::default() }) as Arc<dyn Reference>;
    let flower = |mean: f64, amplitude: f64| Arc::new(Flower { mean_half_span: mean, half_span_amplitude: amplitude, ..Flower::paper() }) as Arc<dyn Reference>;
    let period = std::f64::consts::TAU;
    let flights: [(&'static str, Arc<dyn Reference>, f64); 4] = [
        ("hover, s = 0.5 m (mid-span)", hover(0.5), 1.0),
        ("hover, s = 0.96 m (near taut)", hover(0.96), 1.0),
        ("flower (paper), s = 0.2–0.5 m", flower(0.35, 0.15), period),
        ("flower, s = 0.95–0.98 m (near taut)", flower(0.965, 0.015), period),
    ];
    let mut out = Vec::new();
    for length_sigma_m in [0.0, 0.005] {
        for (name, reference, duration_s) in &flights {
            out.push(Config { name, reference: reference.clone(), duration_s: *duration_s, length_sigma_m });
        }
    }
    out
}

#[test]
fn monte_carlo_predicted_sigma_matches_the_simulator_and_the_noise_is_measured() {
    println!("| configuration | σ_ℓ (mm) | s/(ℓ/2) | samples | predicted σ x, y, z (mm) | empirical / predicted x | y | z |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut measured_rows = Vec::new();
    let mut failures = Vec::new();
    for config in configs() {
        let o = run(&config);
        let mm = |v: f64| format!("{:.3}", 1e3 * v);
        println!(
            "| {} | {} | {:.3}–{:.3} | {} | {}, {}, {} | {:.3} | {:.3} | {:.3} |",
            config.name,
            1e3 * config.length_sigma_m,
            o.span_ratio.0,
            o.span_ratio.1,
            o.samples,
            mm(o.predicted_std[0]),
            mm(o.predicted_std[1]),
            mm(o.predicted_std[2]),
            o.ratio[0],
            o.ratio[1],
            o.ratio[2]
        );
        for (axis, r) in ["x", "y", "z"].iter().zip(o.ratio) {
            if (r - 1.0).abs() > 0.10 {
                failures.push(format!("{}: {axis}: empirical/predicted σ = {r:.3}", config.name));
            }
        }
        for (k, s) in o.measured_std.iter().enumerate() {
            if (s / MOCAP_SIGMA_M - 1.0).abs() > 0.15 {
                failures.push(format!("{}: measured σ[{k}] = {s:e} m", config.name));
            }
        }
        if config.length_sigma_m == 0.0 {
            measured_rows.push((config.name, o.measured_std));
        }
    }
    println!("\n| configuration | measured σ / configured σ: A x | A y | A z | B x | B y | B z |");
    println!("|---|---|---|---|---|---|---|");
    for (name, m) in measured_rows {
        let r: Vec<String> = m.iter().map(|s| format!("{:.4}", s / MOCAP_SIGMA_M)).collect();
        println!("| {name} | {} |", r.join(" | "));
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
