//! The closed-loop simulator against independent truths: the estimator on
//! exact setpoints, force balance in hover, the paper's cable and payload
//! claims, the mocap model's statistics, and the cable model's balance.

use std::sync::Arc;

use catenary::{EstimatorKind, G, Vec3, estimate, map_setpoint};
use datasets::sim::cable::{CableModel, payload_forces};
use datasets::{CableKind, ControlTick, Hover, Scenario, SimConfig, Simulator, builtin};

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

#[test]
fn estimator_returns_the_scenario_on_exact_setpoints() {
    for name in datasets::BUILTIN_NAMES {
        let reference = builtin(name).unwrap();
        let cable = CableKind::Flower.catenary();
        let mut worst = 0.0f64;
        for k in 0..400 {
            let t = k as f64 * 0.137;
            let sp = reference.setpoint(t);
            let (a, b) = map_setpoint(&cable, &sp).unwrap();
            let e = estimate(EstimatorKind::General, &cable, &a.position, &b.position).unwrap();
            worst = worst.max((e.lowest_point - sp.lowest_point).norm()).max(wrap(e.yaw - sp.yaw).abs()).max((e.half_span - sp.half_span).abs());
        }
        assert!(worst < 1e-9, "{name}: worst error {worst}");
    }
}

fn run(scenario: Scenario, config: SimConfig, until: f64, mut each: impl FnMut(&Simulator, &ControlTick)) -> Simulator {
    let mut sim = Simulator::new(scenario, config).unwrap();
    let mut ticks = Vec::new();
    while sim.time() < until {
        ticks.clear();
        ticks.extend_from_slice(sim.step().unwrap());
        for t in &ticks {
            each(&sim, t);
        }
    }
    sim
}

fn hover_scenario(kind: CableKind) -> Scenario {
    Scenario::from_reference(Arc::new(Hover::default()), 10.0).with_cable(kind)
}

#[test]
fn hover_thrust_carries_both_quadrotors_and_the_cable() {
    for kind in [CableKind::Flower, CableKind::Chain] {
        let scenario = hover_scenario(kind);
        let config = SimConfig::for_scenario(&scenario).ideal();
        let sim = run(scenario.clone(), config, 8.0, |_, _| {});
        let total: Vec3 = (0..2).map(|i| sim.bodies()[i].attitude.column(2) * sim.thrust()[i]).sum();
        let weight = (2.0 * scenario.quad_mass_kg + scenario.cable.mass) * G;
        println!("{:?}: total thrust {total:?} N, weight {weight} N", kind);
        assert!((total.z - weight).abs() < 1e-6 * weight, "{kind:?}: vertical {} vs {weight}", total.z);
        assert!(total.xy().norm() < 1e-6, "{kind:?}: horizontal {:?}", total.xy());
        // Each quadrotor tilts outwards to hold the cable's horizontal pull.
        let tilt = sim.bodies()[0].attitude.column(2).xy().norm();
        assert!(tilt > 0.0);
    }
}

/// Mean and population σ of the lowest point's z error (desired − estimated).
fn z_error(kind: CableKind, compensation: bool, seconds: f64) -> (f64, f64) {
    let scenario = Scenario::builtin("flower").unwrap().with_cable(kind);
    let mut config = SimConfig::for_scenario(&scenario);
    config.gains.tension_compensation = compensation;
    let mut errs = Vec::new();
    run(scenario, config, seconds, |_, tick| {
        if let Some(e) = &tick.estimate
            && tick.frame.t >= 5.0
        {
            errs.push(tick.desired.lowest_point.z - e.lowest_point.z);
        }
    });
    let n = errs.len() as f64;
    let mu = errs.iter().sum::<f64>() / n;
    let sigma = (errs.iter().map(|e| (e - mu).powi(2)).sum::<f64>() / n).sqrt();
    (mu, sigma)
}

#[test]
fn chain_without_tension_compensation_sags() {
    let (mu_on, s_on) = z_error(CableKind::Chain, true, 25.0);
    let (mu_off, s_off) = z_error(CableKind::Chain, false, 25.0);
    println!("chain, flower, t ≥ 5 s: z error with compensation μ = {mu_on:.4} m σ = {s_on:.4} m; without μ = {mu_off:.4} m σ = {s_off:.4} m");
    // Without compensation the cable's weight pulls the robot down: a
    // positive (desired above estimated) error far above the compensated one.
    assert!(mu_off > 0.05, "uncompensated z error {mu_off}");
    assert!(mu_off.abs() > 5.0 * mu_on.abs() + 0.02, "on {mu_on} vs off {mu_off}");
}

#[test]
fn hooked_umbrella_grows_the_tracking_error() {
    let with = Scenario::builtin("umbrella").unwrap();
    let Some(datasets::Payload { pickup: datasets::Pickup::AtTime { time_s: hook }, .. }) = with.payload else { panic!("umbrella hooks at a time") };
    let mut without = with.clone();
    without.payload = None;
    let err = |s: Scenario| {
        let config = SimConfig::for_scenario(&s);
        let mut out: Vec<(f64, f64)> = Vec::new();
        run(s, config, hook + 8.0, |_, tick| {
            if let Some(e) = &tick.estimate {
                out.push((tick.frame.t, (tick.desired.lowest_point - e.lowest_point).norm()));
            }
        });
        out
    };
    let (a, b) = (err(with), err(without));
    assert_eq!(a.len(), b.len());
    let rms = |v: &[(f64, f64)], lo: f64, hi: f64| {
        let sel: Vec<f64> = v.iter().filter(|(t, _)| *t >= lo && *t < hi).map(|(_, e)| e * e).collect();
        (sel.iter().sum::<f64>() / sel.len() as f64).sqrt()
    };
    // Identical until the hook (same seed, same noise), then the load tells.
    let before: Vec<_> = a.iter().zip(&b).filter(|(x, _)| x.0 < hook).collect();
    assert!(before.iter().all(|(x, y)| x == y), "runs differ before the hook");
    let (pre, post, post_free) = (rms(&a, hook - 5.0, hook), rms(&a, hook + 2.0, hook + 8.0), rms(&b, hook + 2.0, hook + 8.0));
    println!("umbrella: RMS lowest-point error {pre:.4} m before the hook, {post:.4} m after (without the load {post_free:.4} m)");
    assert!(post > 2.0 * post_free, "hooked {post} vs free {post_free}");
    assert!(post > 2.0 * pre, "after {post} vs before {pre}");
}

#[test]
fn mocap_noise_latency_and_dropouts_follow_the_config() {
    let scenario = Scenario::builtin("flower").unwrap();
    let mut config = SimConfig::for_scenario(&scenario);
    config.mocap_noise_m = 0.002;
    config.mocap_latency_s = 0.01;
    config.dropout_probability = 0.05;
    config.seed = 7;
    let mut noise = Vec::new();
    let mut last_index = None;
    let mut gaps = 0u64;
    let sim = run(scenario, config, 30.0, |sim, tick| {
        let f = &tick.frame;
        assert!((f.arrival - f.t - 0.01).abs() < 1e-12);
        // Applied when the physics step at or just after arrival starts.
        let applied = sim.time() - 1.0 / 500.0; // the step that used it started one step ago
        assert!(applied >= f.arrival - 1e-9 && applied - f.arrival < 1.0 / 500.0, "arrival {} applied {applied}", f.arrival);
        assert!((f.t - f.index as f64 / 120.0).abs() <= 0.5e-9 + 1e-15, "measured on the ns grid");
        if let Some(prev) = last_index {
            gaps += f.index - prev - 1;
        }
        last_index = Some(f.index);
        for i in 0..2 {
            noise.extend((f.position[i] - f.true_position[i]).iter().copied());
        }
    });
    let c = sim.counters();
    let n = noise.len() as f64;
    let sigma = (noise.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    assert!((sigma - 0.002).abs() < 0.00005, "noise σ {sigma}");
    assert_eq!(gaps, c.dropouts);
    let rate = c.dropouts as f64 / c.mocap_frames as f64;
    assert!((rate - 0.05).abs() < 0.01, "dropout rate {rate}");
    // Frames still in flight at the end: those measured in the last 10 ms.
    let in_flight = c.mocap_frames - c.ticks - c.dropouts;
    assert!((1..=2).contains(&in_flight), "{c:?}");
}

#[test]
fn cable_model_balances_weight_and_payload() {
    let cable = CableKind::Steel.catenary();
    let model = CableModel { cable, taut_margin: 1e-3, taut_stiffness: 500.0 };
    let (a, b) = (Vec3::new(0.1, -0.4, 1.0), Vec3::new(-0.1, 0.35, 1.15));
    let unloaded = model.forces(&a, &b, 0.0);
    for payload in [0.0, 0.03] {
        let f = model.forces(&a, &b, payload);
        let sum = f.on_a + f.on_b;
        let weight = (cable.mass + payload) * G;
        assert!((sum - Vec3::new(0.0, 0.0, -weight)).norm() < 1e-9 * weight, "payload {payload}: {sum:?}");
        assert!(!f.taut && !f.degenerate);
        assert_eq!(f.hook.is_some(), payload > 0.0);
    }
    // The exact loaded cable: the hook is its lowest point (sliding), below
    // the unloaded one, and the arcs' pulls on it hold the load.
    let f = model.forces(&a, &b, 0.03);
    let loaded = f.loaded.as_ref().unwrap();
    assert_eq!(f.hook, Some(loaded.hook));
    assert_eq!(f.lowest_point, loaded.hook);
    assert!(f.lowest_point.z < unloaded.lowest_point.z - 0.01, "{:?} vs {:?}", f.lowest_point, unloaded.lowest_point);
    let pull = loaded.arcs[0].force_b + loaded.arcs[1].force_a;
    assert!((pull - Vec3::new(0.0, 0.0, 0.03 * G)).norm() < 1e-9, "{pull:?}");
    // The fallback lever rule: a load under one end's vertical is carried by that end alone.
    let (fa, fb) = payload_forces(&Vec3::new(0.0, 0.0, 0.0), &Vec3::new(0.0, 0.0, 1.0), &Vec3::new(0.0, 1.0, 1.0), 1.0, true);
    assert!((fa - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-12 && fb.norm() < 1e-12);
    // Symmetric geometry: equal shares.
    let (fa, fb) = payload_forces(&Vec3::zeros(), &Vec3::new(0.0, -1.0, 1.0), &Vec3::new(0.0, 1.0, 1.0), 1.0, true);
    assert!((fa.z + 0.5).abs() < 1e-12 && (fb.z + 0.5).abs() < 1e-12 && (fa.y + fb.y).abs() < 1e-12);
    // Taut: finite, pulls the ends together harder the further apart they are.
    let pull = |d: f64| model.forces(&Vec3::zeros(), &Vec3::new(0.0, d, 0.0), 0.0);
    let (f1, f2) = (pull(2.0), pull(2.05));
    assert!(f1.taut && f2.taut);
    assert!(f1.on_a.y > 0.0 && f2.on_a.y > f1.on_a.y + 0.9 * 500.0 * 0.05, "{:?} {:?}", f1.on_a, f2.on_a);
    assert!(f2.on_a.iter().all(|v| v.is_finite()));
}

/// What a transport flight did, tick by tick: (t, carried kg, true cable
/// forces' vertical sum N, z error of the true lowest point m).
fn transport(known: bool) -> (Simulator, Vec<(f64, f64, f64, f64)>) {
    let mut scenario = Scenario::builtin("transport").unwrap();
    scenario.payload.as_mut().unwrap().known_to_controller = known;
    let config = SimConfig::for_scenario(&scenario);
    let duration = scenario.duration_s;
    let mut out = Vec::new();
    let sim = run(scenario, config, duration, |_, tick| {
        let f = &tick.truth;
        out.push((tick.frame.t, f.carried_kg, f.on_a.z + f.on_b.z, tick.desired.lowest_point.z - f.lowest_point.z));
    });
    (sim, out)
}

#[test]
fn transport_lifts_carries_and_sets_down_the_object() {
    use datasets::sim::load::Phase;
    let (m, cable) = (datasets::scenario::TRANSPORT_LOAD_KG, CableKind::Flower.catenary());
    let (sim, ticks) = transport(true);
    let load = sim.load().unwrap();
    let (hooked, released) = (load.hooked_at.unwrap(), load.released_at.unwrap());
    println!("transport: hooked at {hooked:.3} s, released at {released:.3} s, ends {:?}", load.phase());
    // Hooked on the way up from under the first hook (the rise runs 13–18 s),
    // set down on the way down to the second (29–34 s), slid out of it.
    assert!((13.0..18.0).contains(&hooked) && (29.0..34.0).contains(&released), "{hooked} {released}");
    assert_eq!(load.phase(), Phase::Waiting { stand: 1 });
    // Force balance of the true cable: its weight and the part of the load it carries.
    for &(t, carried, fz, _) in &ticks {
        assert!((0.0..=m).contains(&carried), "{t}: {carried}");
        assert!((fz + (cable.mass + carried) * G).abs() < 1e-9, "{t}: {fz} vs {carried} kg");
    }
    // The weight goes over gradually: partly carried for a while, then all of it.
    let partial = ticks.iter().filter(|x| x.1 > 0.0 && x.1 < m).count();
    let full = ticks.iter().filter(|x| x.1 == m).count();
    println!("transport: {partial} ticks ({:.2} s) partly carried, {full} fully", partial as f64 / 120.0);
    assert!(partial > 5 && full > 120 * 10, "partial {partial}, full {full}");
}

#[test]
fn transport_needs_the_load_in_the_model() {
    // RMS of the true lowest point's z error while the object hangs, with
    // and without the load in the controller's model.
    let rms = |known: bool| {
        let (_, ticks) = transport(known);
        let m = datasets::scenario::TRANSPORT_LOAD_KG;
        let e: Vec<f64> = ticks.iter().filter(|x| x.1 == m).map(|x| x.3 * x.3).collect();
        (e.iter().sum::<f64>() / e.len() as f64).sqrt()
    };
    let (with, without) = (rms(true), rms(false));
    let partial = |known: bool| transport(known).1.iter().filter(|x| x.1 > 0.0 && x.1 < datasets::scenario::TRANSPORT_LOAD_KG).count() as f64 / 120.0;
    println!("transport: partly carried {:.2} s with the load modelled, {:.2} s without (lift and set-down together)", partial(true), partial(false));
    println!("transport, carried: z RMS error {with:.4} m with the load modelled, {without:.4} m without");
    assert!(without > 0.1 && with < 0.2 * without, "with {with} without {without}");
}

/// The catenary of parameter `a` through `p` and `q` (q further along the
/// horizontal direction from p): the signed arc lengths σ from its vertex
/// at p and at q. With x = (u − u0)/a, `z_q − z_p = a (cosh x_q − cosh x_p)
/// = 2a sinh(m) sinh(Δu/2a)`, m the mean of x_p and x_q, and σ = a sinh x.
fn arc_through(a: f64, p: &Vec3, q: &Vec3) -> (f64, f64) {
    let half = 0.5 * (q - p).xy().norm() / a;
    let m = ((q.z - p.z) / (2.0 * a * half.sinh())).asinh();
    (a * (m - half).sinh(), a * (m + half).sinh())
}

/// Once the umbrella hangs on its sliding hook, the simulator's cable is
/// the loaded catenary, checked against the cable's statics and nothing of
/// the solver: the horizontal tension H = w a is read off the force on A,
/// and the arcs of parameter a through A and the hook and through the hook
/// and B (`arc_through`) must be the cable — ℓ long together, meeting the
/// hook at one angle (a sliding hook), their pulls there (w a (−e_u − z′₁
/// e3) and w a (e_u + z′₂ e3), z′ = σ/a) holding the load's weight w λ, and
/// pulling A and B along their ends' tangents; A and B carry cable and
/// load, and the hook, horizontally on the segment AB, is the lowest point,
/// well below the unloaded cable's. (The worst misses are ~1e-14.)
#[test]
fn umbrella_truth_is_the_exact_loaded_cable() {
    let scenario = Scenario::builtin("umbrella").unwrap();
    assert!((scenario.duration_s - 49.7).abs() < 0.05, "{}", scenario.duration_s);
    let (cable, config) = (scenario.cable, SimConfig::for_scenario(&scenario));
    let m = datasets::scenario::UMBRELLA_LOAD_KG;
    let (w, lambda) = (cable.weight_per_length(), cable.length * m / cable.mass);
    let mut checked = 0;
    run(scenario, config, 37.0, |_, tick| {
        let (a, b) = (tick.frame.true_position[0], tick.frame.true_position[1]);
        let f = &tick.truth;
        if !tick.payload_hooked {
            assert!(f.hook.is_none() && f.loaded.is_none());
            return;
        }
        let t = tick.frame.t;
        assert!(!f.taut && !f.degenerate, "{t}: {f:?}");
        let net = f.on_a + f.on_b + (cable.mass + m) * G * Vec3::z();
        assert!(net.norm() < 1e-12, "{t}: the end forces miss the weight of cable and load by {net:?}");
        let hook = f.hook.expect("hooked");
        let e_u = Vec3::new(b.x - a.x, b.y - a.y, 0.0).normalize();
        let off_line = (hook - a).xy().perp(&e_u.xy()).abs();
        assert!(off_line < 1e-12 && (hook - a).xy().dot(&e_u.xy()) > 0.0 && (b - hook).xy().dot(&e_u.xy()) > 0.0, "{t}: hook {hook:?}");
        let ca = f.on_a.xy().norm() / w;
        let ((sa, s1), (s2, sb)) = (arc_through(ca, &a, &hook), arc_through(ca, &hook, &b));
        let (length, angles, held) = ((s1 - sa) + (sb - s2), s1 + s2, s2 - s1);
        assert!((length - cable.length).abs() < 1e-12, "{t}: the arcs are {length} m long");
        assert!(angles.abs() < 1e-12 && (held - lambda).abs() < 1e-12, "{t}: σ at the hook {s1} and {s2}, holding {held} of λ = {lambda}");
        let (ends_a, ends_b) = (w * (ca * e_u + sa * Vec3::z()), -w * (ca * e_u + sb * Vec3::z()));
        assert!((f.on_a - ends_a).norm() < 1e-12 && (f.on_b - ends_b).norm() < 1e-12, "{t}: {:?} {:?} vs {ends_a:?} {ends_b:?}", f.on_a, f.on_b);
        assert_eq!(f.lowest_point, hook);
        let unloaded = cable.between(&a, &b).unwrap();
        assert!(hook.z < unloaded.lowest_point.z - 0.02, "{hook:?}");
        checked += 1;
    });
    assert!(checked > 100, "{checked}");
}

#[test]
fn taut_cable_is_counted_not_fatal() {
    // A CSV reference at s = 0.9999 m: the quadrotors start within the taut
    // margin of the 2 m cable, so the clamped model takes over.
    let csv = "t,x,y,z,yaw,s\n0,0,0,0.4,0,0.9999\n4,0,0,0.4,0,0.9999\n";
    let reference = datasets::CsvReference::from_reader(csv.as_bytes(), "taut.csv").unwrap();
    let scenario = Scenario::from_reference(Arc::new(reference), 5.0);
    let config = SimConfig::for_scenario(&scenario);
    let sim = run(scenario, config, 5.0, |_, _| {});
    let c = sim.counters();
    println!("taut run: {c:?}");
    assert!(c.taut_steps > 0, "{c:?}");
    assert!(sim.bodies().iter().all(|b| b.position.iter().all(|v| v.is_finite())));
}

#[test]
fn near_taut_the_commanded_tilt_stays_bounded() {
    // Widening to s = 0.9999 m: near taut, the estimated cable force on the
    // noisy ends spikes and f_d points down for a few frames. The command
    // stays within the tilt bound, and is level at zero thrust then (the
    // paper's z_d = f_d/|f_d| would turn the quadrotor over at full thrust).
    let csv = "t,x,y,z,yaw,s\n0,0,0,0.4,0,0.9\n2,0,0,0.4,0,0.9999\n4,0,0,0.4,0,0.9999\n";
    let reference = datasets::CsvReference::from_reader(csv.as_bytes(), "taut.csv").unwrap();
    let scenario = Scenario::from_reference(Arc::new(reference), 5.0);
    let config = SimConfig::for_scenario(&scenario);
    let max_tilt = config.gains.max_tilt;
    let mut downward = 0;
    run(scenario, config, 5.0, |_, tick| {
        for c in &tick.control {
            let axis = c.attitude_desired * Vec3::z();
            assert!(axis.z.clamp(-1.0, 1.0).acos() <= max_tilt + 1e-12, "t {}: axis {axis:?}", tick.frame.t);
            if c.force_desired.z <= 0.0 {
                downward += 1;
                assert!(c.thrust == 0.0 && (axis - Vec3::z()).norm() < 1e-15, "t {}: {c:?}", tick.frame.t);
            }
        }
    });
    assert!(downward > 0, "f_d never pointed down: the case is not exercised");
}

#[test]
fn holding_the_cable_force_over_a_step_matches_every_stage() {
    let scenario = Scenario::builtin("flower").unwrap().with_cable(CableKind::Chain);
    let fly = |per_stage: bool| {
        let mut config = SimConfig::for_scenario(&scenario).ideal();
        config.cable_force_per_stage = per_stage;
        let mut out = Vec::new();
        run(scenario.clone(), config, 20.0, |_, tick| out.push(tick.frame.true_position));
        out
    };
    let (held, every) = (fly(false), fly(true));
    assert_eq!(held.len(), every.len());
    let worst = held.iter().zip(&every).map(|(a, b)| (a[0] - b[0]).norm().max((a[1] - b[1]).norm())).fold(0.0, f64::max);
    println!("chain flower, 20 s: largest position difference held vs every stage {worst:.2e} m");
    assert!(worst < 1e-4, "{worst}");
    assert!(worst > 0.0, "the option changed nothing");
}

#[test]
fn bad_settings_are_typed_errors_naming_the_setting() {
    let scenario = Scenario::builtin("flower").unwrap();
    let base = SimConfig::for_scenario(&scenario);
    let cases: Vec<(&str, SimConfig)> = vec![
        ("physics_hz", SimConfig { physics_hz: f64::NAN, ..base.clone() }),
        ("mocap_hz", SimConfig { mocap_hz: 1000.0, ..base.clone() }),
        ("mocap_noise_m", SimConfig { mocap_noise_m: -1.0, ..base.clone() }),
        ("dropout_probability", SimConfig { dropout_probability: 1.0, ..base.clone() }),
        ("mocap_latency_s", SimConfig { mocap_latency_s: f64::INFINITY, ..base.clone() }),
    ];
    for (field, config) in cases {
        let err = Simulator::new(scenario.clone(), config).err().expect("rejected");
        assert!(matches!(err, datasets::SimError::Config { field: f, .. } if f == field), "{field}: {err}");
        assert!(err.to_string().contains(field));
    }
    let dir = tempfile::tempdir().unwrap();
    let err = datasets::simulate_to_log(scenario, base, &dir.path().join("x.mcap"), datasets::LogOptions::new(-1.0), |_| {}).unwrap_err();
    assert!(err.to_string().contains("duration"), "{err}");
}
