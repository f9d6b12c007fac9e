//! The paper's experiments in simulation: per-axis mean and population σ of
//! the errors (desired − estimated, the general estimator on the noisy
//! mocap the controller sees) for every scenario and cable, printed as the
//! Markdown table of `docs/EXPERIMENTS.md`.
//!
//! With a load (umbrella, transport) the errors are those of the loaded
//! estimator given the load's mass between the log's `hook_time` and
//! `release_time`, as `catbench replay` does by default from the metadata.
//!
//! Run: `cargo run --release -p datasets --example experiments`

use catenary::{Gains, Hook, Load, Vec3, estimate, estimate_loaded};
use datasets::{CableKind, Scenario, SimConfig, Simulator};

/// Errors x, y, z (m), ψ (rad), s (m) of every sample.
type Errors = Vec<[f64; 5]>;

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// The authors' MATLAB gains (k₁ = 15, k₂ = 5/10 for 0.3 kg) scaled to the
/// 132 g quadrotor so that the loops keep their natural frequency and
/// damping (gains ∝ mass).
fn authors_scaled() -> Gains {
    let (ours, theirs) = (Gains::paper_defaults(), Gains::authors_matlab());
    let k = ours.quad_mass / theirs.quad_mass;
    Gains { kp: theirs.kp * k, kv: theirs.kv * k, ..ours }
}

/// The authors' MATLAB position gains as they are, on the 132 g quadrotor.
fn authors_raw() -> Gains {
    let theirs = Gains::authors_matlab();
    Gains { kp: theirs.kp, kv: theirs.kv, ..Gains::paper_defaults() }
}

/// One row: the scenario, cable compensation on/off, the gains.
struct Run {
    label: &'static str,
    scenario: Scenario,
    compensation: bool,
    gains: Option<Gains>,
}

fn fly(run: Run) -> Result<(Errors, datasets::SimCounters), datasets::SimError> {
    let scenario = run.scenario;
    let mut config = SimConfig::for_scenario(&scenario);
    if let Some(g) = run.gains {
        config.gains = g;
    }
    config.gains.tension_compensation = run.compensation;
    let duration = scenario.duration_s;
    let times = datasets::load_times(&scenario, &config, duration)?;
    let load_kg = scenario.payload.map_or(0.0, |p| p.mass_kg);
    let hung = |t: f64| times.hooked_at.is_some_and(|h| t >= h) && times.released_at.is_none_or(|r| t < r);
    let cable = scenario.cable;
    let mut sim = Simulator::new(scenario, config)?;
    let mut errors = Vec::new();
    while sim.time() < duration {
        for tick in sim.step()? {
            let (a, b) = (tick.frame.position[0], tick.frame.position[1]);
            let est = if hung(tick.frame.t) {
                estimate_loaded(catenary::EstimatorKind::General, &cable, &Load { mass: load_kg, hook: Hook::Sliding }, &a, &b).map(|(e, _)| e)
            } else {
                estimate(catenary::EstimatorKind::General, &cable, &a, &b)
            };
            if let Ok(e) = est {
                let d = &tick.desired;
                let p: Vec3 = d.lowest_point - e.lowest_point;
                errors.push([p.x, p.y, p.z, wrap(d.yaw - e.yaw), d.half_span - e.half_span]);
            }
        }
    }
    Ok((errors, sim.counters()))
}

/// (mean, population σ, mean |e|) per axis.
fn stats(errors: &Errors) -> [(f64, f64, f64); 5] {
    let n = errors.len() as f64;
    std::array::from_fn(|k| {
        let mu = errors.iter().map(|e| e[k]).sum::<f64>() / n;
        let var = errors.iter().map(|e| (e[k] - mu).powi(2)).sum::<f64>() / n;
        let abs = errors.iter().map(|e| e[k].abs()).sum::<f64>() / n;
        (mu, var.sqrt(), abs)
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let flower = |kind| Scenario::builtin("flower").map(|s| s.with_cable(kind));
    let transport = |known: bool| {
        Scenario::builtin("transport").map(|mut s| {
            if let Some(p) = s.payload.as_mut() {
                p.known_to_controller = known;
            }
            s
        })
    };
    let run = |label, scenario, compensation, gains| Run { label, scenario, compensation, gains };
    let runs: Vec<Run> = vec![
        run("Exp 1.1 flower (7.6 g)", Scenario::builtin("flower")?, true, None),
        run("Exp 1.2 flower, rope", flower(CableKind::Rope)?, true, None),
        run("Exp 1.2 flower, rope, no compensation", flower(CableKind::Rope)?, false, None),
        run("Exp 1.2 flower, steel", flower(CableKind::Steel)?, true, None),
        run("Exp 1.2 flower, steel, no compensation", flower(CableKind::Steel)?, false, None),
        run("Exp 1.2 flower, chain", flower(CableKind::Chain)?, true, None),
        run("Exp 1.2 flower, chain, no compensation", flower(CableKind::Chain)?, false, None),
        run("Exp 1.2 flower, chain, no compensation, authors' gains scaled to 132 g", flower(CableKind::Chain)?, false, Some(authors_scaled())),
        run("Exp 1.2 flower, chain, no compensation, authors' gains as they are", flower(CableKind::Chain)?, false, Some(authors_raw())),
        run("Exp 2 line", Scenario::builtin("line")?, true, None),
        run("Exp 3 umbrella (hooked 30 g, unknown to the controller)", Scenario::builtin("umbrella")?, true, None),
        run("Exp 4 transport (30 g, in the model)", transport(true)?, true, None),
        run("Exp 4 transport, load not in the model", transport(false)?, true, None),
        run("Exp 4 transport, load not in the model, authors' gains scaled to 132 g", transport(false)?, true, Some(authors_scaled())),
    ];
    println!("| run | samples | μx | μy | μz | μψ | μs | σx | σy | σz | σψ | σs |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut abs_rows = Vec::new();
    for r in runs {
        let label = r.label;
        let (errors, counters) = fly(r)?;
        let s = stats(&errors);
        let f = |v: f64| format!("{v:.2e}");
        println!(
            "| {label} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            errors.len(),
            f(s[0].0),
            f(s[1].0),
            f(s[2].0),
            f(s[3].0),
            f(s[4].0),
            f(s[0].1),
            f(s[1].1),
            f(s[2].1),
            f(s[3].1),
            f(s[4].1)
        );
        abs_rows.push(format!(
            "| {label} | {} | {} | {} | {} | {} | taut steps {}, estimator failures {}, saturations {} |",
            f(s[0].2),
            f(s[1].2),
            f(s[2].2),
            f(s[3].2),
            f(s[4].2),
            counters.taut_steps,
            counters.estimator_failures,
            counters.thrust_saturations
        ));
    }
    println!("\n| run | mean abs x | y | z | ψ | s | events |");
    println!("|---|---|---|---|---|---|---|");
    for r in abs_rows {
        println!("{r}");
    }
    Ok(())
}
