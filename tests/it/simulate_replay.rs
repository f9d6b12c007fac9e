//! A simulated flight replayed by the replay engine: the per-axis μ and σ
//! that `catbench replay --json` computes from the log equal the ones the
//! simulator's own online estimator produced, sample for sample, and
//! `catbench regress` reproduces the logged controller outputs to 1e-10.

use std::process::Command;

use datasets::{Scenario, SimConfig, Simulator};

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

#[test]
fn replay_of_a_simulated_flight_gives_the_simulators_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("line.mcap");
    let json = dir.path().join("stats.json");
    let bin = env!("CARGO_BIN_EXE_catbench");
    let out = Command::new(bin).args(["simulate", "--scenario", "line", "--duration", "15", "--seed", "2", "-q", "-o"]).arg(&log).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = Command::new(bin).arg("replay").arg(&log).arg("--json").arg(&json).arg("-q").env_remove("RERUN").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();

    // The same flight in the library: errors desired − estimated per sample.
    let scenario = Scenario::builtin("line").unwrap();
    let mut config = SimConfig::for_scenario(&scenario);
    config.seed = 2;
    let mut sim = Simulator::new(scenario, config).unwrap();
    let mut errors: Vec<[f64; 5]> = Vec::new();
    while sim.time() < 15.0 {
        for tick in sim.step().unwrap() {
            let (d, e) = (&tick.desired, tick.estimate.as_ref().unwrap());
            let p = d.lowest_point - e.lowest_point;
            errors.push([p.x, p.y, p.z, wrap(d.yaw - e.yaw), d.half_span - e.half_span]);
        }
    }
    assert_eq!(j["samples"].as_u64().unwrap(), errors.len() as u64);
    let n = errors.len() as f64;
    for (k, axis) in ["x", "y", "z", "psi", "s"].iter().enumerate() {
        let mu = errors.iter().map(|e| e[k]).sum::<f64>() / n;
        let sigma = (errors.iter().map(|e| (e[k] - mu).powi(2)).sum::<f64>() / n).sqrt();
        let (jm, js) = (j["errors"][axis]["mean"].as_f64().unwrap(), j["errors"][axis]["std"].as_f64().unwrap());
        println!("{axis}: simulator μ {mu:.6e} σ {sigma:.6e}; replay μ {jm:.6e} σ {js:.6e}");
        assert!((mu - jm).abs() < 1e-9 && (sigma - js).abs() < 1e-9, "{axis}: μ {mu} vs {jm}, σ {sigma} vs {js}");
    }

    // The simulator measures on the log's nanosecond grid, so the re-run
    // controller agrees with the logged one to rounding (≈ 1e-13 N).
    let out = Command::new(bin).arg("regress").arg(&log).args(["--tolerance", "1e-10"]).env_remove("RERUN").output().unwrap();
    assert!(out.status.success(), "regress: {}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
}

fn simulate(bin: &str, args: &[&str], log: &std::path::Path) {
    let out = Command::new(bin).arg("simulate").args(args).args(["-q", "-o"]).arg(log).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

fn replay_json(bin: &str, log: &std::path::Path, extra: &[&str]) -> serde_json::Value {
    let out = Command::new(bin).arg("replay").arg(log).args(extra).args(["--json", "-", "-q"]).env_remove("RERUN").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn the_transported_object_is_found_from_the_quadrotors_alone() {
    let dir = tempfile::tempdir().unwrap();
    let (log, report) = (dir.path().join("transport.mcap"), dir.path().join("report.html"));
    let bin = env!("CARGO_BIN_EXE_catbench");
    simulate(bin, &["--scenario", "transport", "--seed", "3"], &log);
    let meta = record::FlightReader::open(&log).unwrap().params().unwrap();
    let truth = |k: &str| meta.extra[k].parse::<f64>().unwrap();
    let (mass, hook, release) = (truth("load_mass"), truth("hook_time"), truth("release_time"));
    let report_arg = report.to_str().unwrap();
    let j = replay_json(bin, &log, &["--load", "auto", "--report", report_arg]);
    let load = &j["load"];
    let got = |k: &str| load[k].as_f64().unwrap_or_else(|| panic!("{k} in {load}"));
    println!("transport (seed 3): {load}; truth {mass} kg, hooked {hook} s, released {release} s");
    assert_eq!(load["source"], "auto");
    assert!((got("mass_kg") - mass).abs() < 0.1 * mass, "{load}");
    assert!(got("mass_std_kg") < 0.1 * mass, "{load}");
    assert!((got("hooked_at_s") - hook).abs() < 0.5, "{load}");
    assert!((got("released_at_s") - release).abs() < 0.5, "{load}");
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(html.contains("id=\"plot-load\""), "the report plots the mass over time");
    // By default the log's own load hangs between its hook and release times.
    let known = replay_json(bin, &log, &[]);
    assert_eq!(known["load"]["source"], "known");
    assert_eq!(known["load"]["mass_kg"].as_f64(), Some(mass));
    assert!((known["load"]["hooked_at_s"].as_f64().unwrap() - hook).abs() < 1.0 / 120.0 + 1e-9, "{}", known["load"]);
}

#[test]
fn the_umbrella_load_is_found_and_the_unloaded_controller_still_regresses_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("umbrella.mcap");
    let bin = env!("CARGO_BIN_EXE_catbench");
    simulate(bin, &["--scenario", "umbrella", "--duration", "42"], &log);
    let j = replay_json(bin, &log, &["--load", "auto"]);
    let m = j["load"]["mass_kg"].as_f64().unwrap();
    println!("umbrella, 42 s: {}", j["load"]);
    assert!((m - 0.03).abs() < 0.15 * 0.03, "{}", j["load"]);
    // The umbrella's controller never modelled the load: the re-run one
    // (loaded estimator, unloaded cable term) gives the logged outputs.
    let out = Command::new(bin).arg("regress").arg(&log).args(["--tolerance", "1e-10"]).env_remove("RERUN").output().unwrap();
    assert!(out.status.success(), "regress: {}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
}
