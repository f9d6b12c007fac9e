//! A recorded flight flown again: the plan re-created from a simulated log's
//! metadata flies the same flight, tick for tick; a foreign recording is
//! flown from its first sample with what it lacks stated; the candidate's
//! changes are the ones asked for.

use std::sync::Arc;

use catenary::{CatenarySetpoint, EstimatorKind, Vec3};
use closed_loop::{CableChange, Changes, FlightPlan, MeasuredMocap, RecordedReference, Recording, start_from};
use datasets::{CableKind, Pickup, Scenario, SimConfig, Simulator, Start};

/// A simulated flight's recording as the replay would see it (no logged
/// reference needed: the scenario is built in).
fn recording_of(scenario: &Scenario, config: &SimConfig, duration_s: f64) -> Recording {
    let meta = datasets::log::params(scenario, config, duration_s);
    Recording {
        meta,
        cable: scenario.cable,
        gains: config.gains,
        estimator: config.estimator,
        velocity_filter_hz: config.velocity_filter_hz,
        reference: RecordedReference::Logged(Vec::new()),
        mocap: MeasuredMocap::default(),
        first: None,
        last_t_s: duration_s,
        t0_ns: config.epoch_ns,
    }
}

/// Every tick's measured positions and commanded thrusts.
fn fly(mut sim: Simulator, until: f64) -> Vec<([Vec3; 2], [f64; 2])> {
    let mut out = Vec::new();
    while sim.time() < until {
        for tick in sim.step().unwrap() {
            out.push((tick.frame.position, tick.control.map(|c| c.thrust)));
        }
    }
    out
}

#[test]
fn a_simulated_log_is_recreated_from_its_metadata_and_flies_the_same_flight() {
    let scenario = Scenario::builtin("flower").unwrap().with_cable(CableKind::Chain);
    let mut config = SimConfig::for_scenario(&scenario);
    config.seed = 7;
    config.mocap_noise_m = 0.0011;
    config.dropout_probability = 0.01;
    config.gains.tension_compensation = false;
    let rec = recording_of(&scenario, &config, 3.0);
    let (plan, assumed) = FlightPlan::baseline(&rec).unwrap();
    assert!(assumed.is_empty(), "a simulated log holds everything: {assumed:?}");
    assert_eq!(plan.config, config, "the simulator's configuration, from the metadata");
    assert_eq!((plan.scenario.cable, plan.scenario.quad_mass_kg, plan.duration_s), (scenario.cable, scenario.quad_mass_kg, 3.0));
    assert!(plan.start.is_none());
    let original = fly(Simulator::new(scenario, config).unwrap(), 3.0);
    let again = fly(plan.simulator(7).unwrap(), 3.0);
    assert!(original.len() > 300);
    assert_eq!(original, again, "the same seed flies the same flight, bit for bit");
    assert_ne!(original, fly(plan.simulator(8).unwrap(), 3.0), "another seed, other noise");
}

#[test]
fn a_loaded_log_keeps_its_load_and_whether_the_controller_knew_it() {
    let mut scenario = Scenario::builtin("transport").unwrap().with_load_mass(0.02).unwrap();
    scenario.payload.as_mut().unwrap().known_to_controller = false;
    let config = SimConfig::for_scenario(&scenario);
    let (plan, _) = FlightPlan::baseline(&recording_of(&scenario, &config, 5.0)).unwrap();
    let p = plan.scenario.payload.unwrap();
    assert_eq!((p.mass_kg, p.known_to_controller), (0.02, false));
    assert!(matches!(p.pickup, Pickup::Stands(_)), "the scenario's own stands: {:?}", p.pickup);
}

fn hover_knots(n: usize, dt: f64) -> Vec<(f64, CatenarySetpoint)> {
    let sp = |t: f64| CatenarySetpoint { lowest_point: Vec3::new(0.1 * t, 0.0, 0.5), velocity: Vec3::new(0.1, 0.0, 0.0), half_span: 0.4, ..Default::default() };
    (0..n).map(|k| (2.0 + k as f64 * dt, sp(k as f64 * dt))).collect()
}

#[test]
fn a_foreign_recording_flies_from_its_first_sample_and_says_what_it_assumed() {
    let start = Start { position: [Vec3::new(0.0, -0.4, 1.3), Vec3::new(0.0, 0.4, 1.3)], velocity: [Vec3::new(0.1, 0.0, 0.0); 2] };
    let rec = Recording {
        meta: record::Params::default(),
        cable: CableKind::Rope.catenary(),
        gains: catenary::Gains::paper_defaults(),
        estimator: EstimatorKind::General,
        velocity_filter_hz: 15.0,
        reference: RecordedReference::Logged(hover_knots(500, 0.01)),
        mocap: MeasuredMocap { rate_hz: Some(100.0), noise_m: Some(0.0003), noise_measured: true, dropout_probability: Some(0.004) },
        first: Some((2.0, start)),
        last_t_s: 6.99,
        t0_ns: 1_000_000_000_000,
    };
    let (plan, assumed) = FlightPlan::baseline(&rec).unwrap();
    let what: Vec<&str> = assumed.iter().map(|a| a.what.as_str()).collect();
    for w in ["reference", "start", "mocap rate", "mocap noise", "mocap latency", "mocap dropouts"] {
        assert!(what.contains(&w), "{w} missing from {assumed:?}");
    }
    let noise = assumed.iter().find(|a| a.what == "mocap noise").unwrap();
    assert!(noise.value.contains("0.3 mm") && noise.value.contains("measured"), "{noise:?}");
    assert_eq!((plan.config.mocap_hz, plan.config.mocap_noise_m, plan.config.dropout_probability), (100.0, 0.0003, 0.004));
    assert_eq!(plan.config.mocap_latency_s, closed_loop::DEFAULT_MOCAP_LATENCY_S);
    // t = 0 of the simulator is the first sample, 2 s into the flight.
    assert_eq!(plan.epoch_ns(), 1_000_000_000_000 + 2_000_000_000);
    assert!((plan.scenario.reference.setpoint(1.0).lowest_point.x - 0.1).abs() < 1e-12);
    assert_eq!(plan.start, Some(start));
    // The flight covers the recording up to its last sample's arrival.
    assert!(plan.duration_s > 4.99 && plan.duration_s < 5.02, "{}", plan.duration_s);
    let sim = plan.simulator(0).unwrap();
    assert_eq!(sim.bodies()[0].position, start.position[0]);
    assert_eq!(sim.bodies()[1].velocity, start.velocity[1]);
}

#[test]
fn the_start_velocity_is_the_mean_over_the_window() {
    let s = start_from([Vec3::zeros(), Vec3::x()], [Vec3::new(0.0, 0.0, 0.1), Vec3::x()], 0.1);
    assert!((s.velocity[0] - Vec3::new(0.0, 0.0, 1.0)).norm() < 1e-12 && s.velocity[1] == Vec3::zeros());
    assert_eq!(start_from([Vec3::zeros(); 2], [Vec3::x(); 2], 0.0).velocity, [Vec3::zeros(); 2]);
}

#[test]
fn cables_parse_by_name_or_mass_per_metre() {
    let chain: CableChange = "chain".parse().unwrap();
    // The paper's 2 m chain weighs 56.39 g.
    assert!((chain.catenary(2.0).unwrap().mass - 0.05639).abs() < 1e-15);
    assert!((chain.catenary(1.0).unwrap().mass - 0.028195).abs() < 1e-15);
    assert_eq!("0.03".parse::<CableChange>().unwrap(), CableChange::PerMetre(0.03));
    let e = "silk".parse::<CableChange>().unwrap_err().to_string();
    assert!(e.contains("silk") && e.contains("rope") && e.contains("kg/m"), "{e}");
    assert!("-0.1".parse::<CableChange>().unwrap_err().to_string().contains("-0.1"));
}

#[test]
fn the_candidate_changes_gains_cable_and_load_and_nothing_else() {
    let scenario = Scenario::from_reference(Arc::new(datasets::Hover::default()), 4.0);
    let config = SimConfig::for_scenario(&scenario);
    let (base, _) = FlightPlan::baseline(&recording_of(&scenario, &config, 4.0)).unwrap();
    let mut gains = base.config.gains;
    gains.kp *= 0.3;
    let cand = base.with_changes(&Changes { gains: Some(gains), cable: Some(CableChange::Kind(CableKind::Steel)), load_kg: Some(0.01) }).unwrap();
    assert_eq!(cand.config.gains.kp, base.config.gains.kp * 0.3);
    assert_eq!(cand.scenario.cable.mass, CableKind::Steel.mass_kg());
    let p = cand.scenario.payload.unwrap();
    assert_eq!((p.mass_kg, p.known_to_controller, p.pickup), (0.01, false, Pickup::AtTime { time_s: 0.0 }));
    assert_eq!((cand.config.seed, cand.config.mocap_noise_m, cand.duration_s), (base.config.seed, base.config.mocap_noise_m, base.duration_s));
    assert!(base.with_changes(&Changes { load_kg: Some(-0.1), ..Changes::default() }).is_err());
    assert_eq!(base.with_changes(&Changes::default()).unwrap().config, base.config);
}
