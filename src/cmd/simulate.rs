//! `catbench simulate`: fly a scenario (built-in or CSV reference) in the
//! closed-loop simulator and record the flight log with ground truth.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use datasets::{CableKind, CsvReference, LogOptions, Scenario, SimConfig};
use indicatif::{ProgressBar, ProgressStyle};

use crate::cli::Global;
use crate::cmd::load_args;
use crate::cmd::rerun_args::RerunArgs;
use crate::progress;

/// Arguments of `catbench simulate`.
#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Built-in scenario: flower (Exp. 1.1), line (Exp. 2), umbrella (Exp. 3), transport (Exp. 4) or hover.
    #[arg(long, conflicts_with = "reference", required_unless_present = "reference")]
    pub scenario: Option<String>,
    /// Reference trajectory CSV with the header `t,x,y,z,yaw,s` (s, m, rad; s = half-span).
    #[arg(long, value_name = "FILE.csv")]
    pub reference: Option<PathBuf>,
    /// Simulated seconds (default: the scenario's own duration).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Seed of the mocap noise and dropouts; the same seed gives the same log.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Cable of the paper (2 m): flower 7.6 g, rope 6.23 g, steel 14.17 g, chain 56.39 g.
    #[arg(long, value_name = "KIND")]
    pub cable: Option<String>,
    /// Switch off the cable-tension term of the controller (Exp. 1.2).
    #[arg(long)]
    pub no_tension_compensation: bool,
    /// The load's mass, kg, for the scenarios with one (umbrella: 0.03, unknown to the
    /// controller; transport: the object, 0.03, known to it).
    #[arg(long, value_name = "KG", allow_negative_numbers = true)]
    pub load: Option<f64>,
    /// The controller ignores the load (transport): its estimate, mapping and cable
    /// term use the unloaded cable.
    #[arg(long)]
    pub no_load_compensation: bool,
    /// Mocap position noise, standard deviation per axis, millimetres.
    #[arg(long, value_name = "X", default_value_t = 0.5, allow_negative_numbers = true)]
    pub noise_mm: f64,
    /// Physics rate, Hz (fixed-step RK4).
    #[arg(long, value_name = "HZ", default_value_t = 500.0)]
    pub physics_hz: f64,
    /// Pace to the wall clock and flush every 100 ms like a live flight;
    /// prints `flushed N` to stderr whenever the recorder's flushed count grows.
    #[arg(long)]
    pub realtime: bool,
    /// The flight log to write (.mcap).
    #[arg(short = 'o', long = "output", value_name = "FLIGHT.mcap")]
    pub output: PathBuf,
    /// The flight as a Rerun scene too (with the true cable): replayed from the log just written.
    #[command(flatten)]
    pub rerun: RerunArgs,
}

fn scenario_of(args: &SimulateArgs) -> Result<Scenario> {
    let mut scenario = match (&args.scenario, &args.reference) {
        (Some(name), None) => Scenario::builtin(name)?,
        (None, Some(path)) => {
            let reference = CsvReference::from_path(path)?;
            Scenario::from_reference(Arc::new(reference), 30.0)
        }
        _ => bail!("give exactly one of --scenario and --reference"),
    };
    if let Some(kind) = &args.cable {
        scenario = scenario.with_cable(kind.parse::<CableKind>().context("--cable")?);
    }
    if let Some(kg) = args.load {
        let kg = load_args::check_mass("--load", kg)?;
        if scenario.payload.is_none() {
            bail!("--load {kg}: scenario `{}` has no load (umbrella and transport have)", scenario.name);
        }
        scenario = scenario.with_load_mass(kg)?;
    }
    if args.no_load_compensation {
        match scenario.payload.as_mut() {
            Some(p) => p.known_to_controller = false,
            None => bail!("--no-load-compensation: scenario `{}` has no load (umbrella and transport have)", scenario.name),
        }
    }
    Ok(scenario)
}

pub fn run(args: SimulateArgs, global: &Global) -> Result<()> {
    let scenario = scenario_of(&args)?;
    if !(args.noise_mm.is_finite() && args.noise_mm >= 0.0) {
        bail!("--noise-mm {}: must be a non-negative number of millimetres", args.noise_mm);
    }
    let duration = args.duration.unwrap_or(scenario.duration_s);
    if !(duration.is_finite() && duration > 0.0) {
        bail!("--duration {duration}: must be a positive number of seconds");
    }
    let mut config = SimConfig::for_scenario(&scenario);
    config.seed = args.seed;
    config.mocap_noise_m = args.noise_mm * 1e-3;
    config.physics_hz = args.physics_hz;
    config.gains.tension_compensation = !args.no_tension_compensation;
    if let Some(p) = scenario.payload {
        let load = catenary::Load { mass: p.mass_kg, hook: catenary::Hook::Sliding };
        load_args::check_liftable(&load, &config.gains, &scenario.cable)?;
    }
    let options = LogOptions { realtime: args.realtime, ..LogOptions::new(duration) };
    let bar = if global.quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new((duration * 1000.0).round() as u64);
        if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {percent:>3}% simulated, {elapsed}") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(format!("simulate {}", scenario.name));
        bar
    };
    let mut last_flushed = 0u64;
    let realtime = args.realtime;
    let summary = datasets::simulate_to_log(scenario, config, &args.output, options, |p| {
        bar.set_position((p.t * 1000.0).round() as u64);
        if realtime && p.flushed != last_flushed {
            last_flushed = p.flushed;
            // Above the progress bar (or straight to stderr when hidden).
            bar.suspend(|| {
                let mut err = std::io::stderr().lock();
                let _ = writeln!(err, "flushed {}", p.flushed);
                let _ = err.flush();
            });
        }
    })?;
    bar.finish_and_clear();
    let c = summary.counters;
    if !global.quiet {
        println!(
            "{}: {:.1} s simulated, {} messages ({} dropped), {} mocap frames ({} dropouts), {} taut steps, {} estimator failures, {} thrust saturations",
            args.output.display(),
            summary.duration_s,
            summary.record.written,
            summary.record.dropped,
            c.mocap_frames,
            c.dropouts,
            c.taut_steps,
            c.estimator_failures,
            c.thrust_saturations
        );
    }
    if realtime {
        eprintln!("flushed {}", summary.record.written);
    }
    if args.rerun.requested() {
        scene(&args, global)?;
    }
    Ok(())
}

/// Replay the log just written into the Rerun sink alone, with the replay's
/// defaults (the log's own reference, parameters and estimator).
fn scene(args: &SimulateArgs, global: &Global) -> Result<()> {
    let name = args.output.display().to_string();
    let mut flight = replay::Flight::open(&record::FlightInput::Log(args.output.clone()), replay::Overrides::default())?;
    let Some(mut sink) = args.rerun.open_sink(&name)? else { return Ok(()) };
    progress::run_flight(&mut flight, &mut sink, &progress::flight_bar(global, &args.output))?;
    Ok(())
}
