//! The paper's experiments in simulation: per-axis mean and population σ of
//! the errors (desired − estimated, the general estimator on the noisy
//! mocap the controller sees) for every scenario and cable, printed as the
//! Markdown table of `docs/EXPERIMENTS.md`.
//!
//! Run: `cargo run --release -p datasets --example experiments`

use datasets::{CableKind, Scenario, SimConfig, Simulator};

/// Errors x, y, z (m), ψ (rad), s (m) of every sample.
type Errors = Vec<[f64; 5]>;

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

fn fly(scenario: Scenario, compensation: bool) -> Result<(Errors, datasets::SimCounters), datasets::SimError> {
    let mut config = SimConfig::for_scenario(&scenario);
    config.gains.tension_compensation = compensation;
    let duration = scenario.duration_s;
    let mut sim = Simulator::new(scenario, config)?;
    let mut errors = Vec::new();
    while sim.time() < duration {
        for tick in sim.step()? {
            if let Some(e) = &tick.estimate {
                let d = &tick.desired;
                let p = d.lowest_point - e.lowest_point;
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
    let runs: Vec<(&str, Scenario, bool)> = vec![
        ("Exp 1.1 flower (7.6 g)", Scenario::builtin("flower")?, true),
        ("Exp 1.2 flower, rope", Scenario::builtin("flower")?.with_cable(CableKind::Rope), true),
        ("Exp 1.2 flower, steel", Scenario::builtin("flower")?.with_cable(CableKind::Steel), true),
        ("Exp 1.2 flower, chain", Scenario::builtin("flower")?.with_cable(CableKind::Chain), true),
        ("Exp 1.2 flower, chain, no compensation", Scenario::builtin("flower")?.with_cable(CableKind::Chain), false),
        ("Exp 2 line", Scenario::builtin("line")?, true),
        ("Exp 3 umbrella (hooked 30 g)", Scenario::builtin("umbrella")?, true),
    ];
    println!("| run | samples | μx | μy | μz | μψ | μs | σx | σy | σz | σψ | σs |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut abs_rows = Vec::new();
    for (label, scenario, comp) in runs {
        let (errors, counters) = fly(scenario, comp)?;
        let s = stats(&errors);
        let f = |v: f64| format!("{v:.2e}");
        println!(
            "| {label} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            errors.len(),
            f(s[0].0), f(s[1].0), f(s[2].0), f(s[3].0), f(s[4].0),
            f(s[0].1), f(s[1].1), f(s[2].1), f(s[3].1), f(s[4].1)
        );
        abs_rows.push(format!(
            "| {label} | {} | {} | {} | {} | {} | taut steps {}, estimator failures {}, saturations {} |",
            f(s[0].2), f(s[1].2), f(s[2].2), f(s[3].2), f(s[4].2),
            counters.taut_steps, counters.estimator_failures, counters.thrust_saturations
        ));
    }
    println!("\n| run | mean abs x | y | z | ψ | s | events |");
    println!("|---|---|---|---|---|---|---|");
    for r in abs_rows {
        println!("{r}");
    }
    Ok(())
}
