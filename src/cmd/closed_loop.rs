//! `catbench regress LOG --closed-loop`: fly the recorded flight again in the
//! simulator, as it was (baseline) and with `--gains`, `--cable`, `--load`
//! (candidate), over `--seeds N` mocap-noise seeds; report the recorded
//! flight, both arms, the sim-to-real gap and the change per axis; exit 1
//! when the candidate is worse on a checked statistic or cannot fly it.
//!
//! The flags and the dispatch only: the flight's re-creation, the flights
//! (through the replay engine), the statistics, verdict and reports are the
//! `closed-loop` crate's.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use analysis::Window;
use anyhow::{Context, Result, bail};
use catenary::{Gains, Hook, Load};
use clap::Args;
use closed_loop::checks::{self, Check};
use closed_loop::html::Tracks;
use closed_loop::{Assumption, CableChange, Changes, ClosedLoopReport, FlightPlan, Recorded, RecordingSinks, Setup};
use replay::{Flight, LoadChoice, ReferenceSource};

use crate::cli::{CheckFailed, Global};
use crate::cmd::load_args;
use crate::cmd::regress::{RegressArgs, one_flight};
use crate::cmd::source_args::reference_source;
use crate::config::{FileConfig, GainsConfig};
use crate::progress;

/// The flags of `regress --closed-loop` (besides `--gains`, `--load`, `--tolerance`).
#[derive(Args, Debug, Clone, Default)]
pub struct ClosedLoopArgs {
    /// Fly the flight again in the simulator: the baseline with the log's set-up, the candidate
    /// with --gains, --cable and --load (the candidate's load in kg); compare over --seeds.
    #[arg(long)]
    pub closed_loop: bool,
    /// The candidate's cable: rope, steel, chain or flower (the paper's), or a mass per metre (kg/m).
    #[arg(long, value_name = "KIND|KG_PER_M", allow_negative_numbers = true)]
    pub cable: Option<String>,
    /// Mocap-noise seeds each arm flies, the log's own seed first [default: 5].
    #[arg(long, value_name = "N")]
    pub seeds: Option<u64>,
    /// Statistics the verdict checks [default: z.rmse,s.rmse].
    #[arg(long, value_name = "AXIS.STAT,…")]
    pub check: Option<String>,
    /// Write the closed loop's JSON (`-`: stdout, and the table goes to stderr).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write an HTML report overlaying the recorded, baseline and candidate tracks.
    #[arg(long, value_name = "FILE.html")]
    pub report: Option<PathBuf>,
}

/// Seeds per arm by default.
pub const DEFAULT_SEEDS: u64 = 5;

impl ClosedLoopArgs {
    /// Refuse the closed loop's flags without `--closed-loop`.
    pub fn refuse_without(&self) -> Result<()> {
        let given = [
            ("--cable", self.cable.is_some()),
            ("--seeds", self.seeds.is_some()),
            ("--check", self.check.is_some()),
            ("--json", self.json.is_some()),
            ("--report", self.report.is_some()),
        ];
        if let Some((flag, _)) = given.iter().find(|(_, set)| *set) {
            bail!("{flag} needs --closed-loop");
        }
        Ok(())
    }
}

/// The command line, checked before anything is read.
struct Options {
    seeds: u64,
    tolerance: f64,
    checks: Vec<Check>,
    cable: Option<CableChange>,
    load_kg: Option<f64>,
    gains: Option<GainsConfig>,
}

impl Options {
    fn new(args: &RegressArgs) -> Result<Options> {
        let c = &args.closed;
        if args.baseline.is_some() {
            bail!("--baseline: not with --closed-loop (its baseline is the log's own set-up, flown again)");
        }
        let seeds = c.seeds.unwrap_or(DEFAULT_SEEDS);
        if seeds == 0 {
            bail!("--seeds 0: fly at least one seed");
        }
        let checks = checks::parse_checks(c.check.as_deref().unwrap_or(checks::DEFAULT_CHECKS))?;
        let cable = c.cable.as_deref().map(|s| s.parse::<CableChange>().with_context(|| format!("--cable {s}"))).transpose()?;
        let load_kg = match args.source.load.as_deref() {
            None => None,
            Some("auto") => bail!("--load auto: not with --closed-loop; give the candidate's load in kg"),
            Some(text) => match text.trim().parse::<f64>() {
                Ok(kg) => Some(load_args::check_mass("--load", kg)?),
                Err(_) => bail!("--load {text}: expected the candidate's load in kilograms"),
            },
        };
        let gains = args.gains.as_deref().map(gains_file).transpose()?;
        Ok(Options { seeds, tolerance: args.tolerance.unwrap_or(checks::DEFAULT_TOLERANCE), checks, cable, load_kg, gains })
    }

    /// The candidate's changes to `baseline`.
    fn changes(&self, baseline: &FlightPlan, file: Option<&Path>) -> Result<Changes> {
        let gains = match (&self.gains, file) {
            (Some(g), Some(path)) => Some(candidate_gains(baseline.config.gains, g).with_context(|| format!("{}: [gains]", path.display()))?),
            _ => None,
        };
        let changes = Changes { gains, cable: self.cable, load_kg: self.load_kg };
        if let Some(kg) = self.load_kg {
            let cable = match self.cable {
                Some(c) => c.catenary(baseline.scenario.cable.length)?,
                None => baseline.scenario.cable,
            };
            load_args::check_liftable(&Load { mass: kg, hook: Hook::Sliding }, &gains.unwrap_or(baseline.config.gains), &cable)?;
        }
        Ok(changes)
    }
}

/// The `[gains]` table of a candidate's gains file (required).
fn gains_file(path: &Path) -> Result<GainsConfig> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.message().replace('\n', " ")))?;
    if !table.contains_key("gains") {
        bail!("{}: no [gains] table (the candidate's gains, as in catbench.toml: [gains] kp = …, kv = …)", path.display());
    }
    Ok(FileConfig::parse(&text, path)?.gains)
}

/// `base` with the file's gains laid over it, checked as every replay's
/// gains are (`replay::flight::check_gains`).
fn candidate_gains(base: Gains, g: &GainsConfig) -> Result<Gains> {
    let mut out = base;
    g.overrides().apply(&mut out);
    replay::flight::check_gains(&out).map_err(anyhow::Error::msg)?;
    Ok(out)
}

/// The cable, masses and gains that came from no layer (log, file, flags).
fn defaulted(flight: &Flight, file: &FileConfig, args: &RegressArgs) -> Vec<Assumption> {
    let (meta, flags, g) = (&flight.meta, &args.source.flight, &flight.config.step.gains);
    let mut out = Vec::new();
    let mut note = |what: &str, value: String| out.push(Assumption { what: what.into(), value });
    if meta.cable_mass.is_none() && flags.masses.cable_mass.is_none() && file.cable.mass.is_none() {
        note("cable mass", "0 kg (default: no cable force; give --cable-mass KG)".into());
    }
    if meta.quad_mass.is_none() && flags.masses.quad_mass.is_none() && file.masses.quad.is_none() {
        note("quadrotor mass", format!("{} kg (default)", g.quad_mass));
    }
    if meta.gains.is_none() {
        let v = |v: catenary::Vec3| format!("[{}]", v.iter().map(|x| format!("{}", (x * 1e9).round() / 1e9)).collect::<Vec<_>>().join(", "));
        note("gains", format!("K_p {} N/m, K_v {} N·s/m (the paper's defaults, with any the configuration gives)", v(g.kp), v(g.kv)));
    }
    out
}

/// The trajectory `--reference` names, if it is not the log's own.
fn trajectory(name: &str) -> Result<Option<Arc<dyn datasets::Reference>>> {
    Ok(match reference_source(name)? {
        ReferenceSource::Logged => None,
        ReferenceSource::Trajectory(r) => Some(Arc::from(r)),
    })
}

/// The recording replayed: its statistics, its recording and its track.
fn replay_recording(flight: &mut Flight, args: &RegressArgs, trajectory: Option<Arc<dyn datasets::Reference>>, global: &Global) -> Result<Recorded> {
    let log = args.log[0].as_path();
    let mut sinks = RecordingSinks::new(args.source.stats_sink(Window::all())?, trajectory.is_none(), args.closed.report.is_some());
    let summary = progress::run_flight(flight, &mut sinks.sinks(), &progress::flight_bar(global, log))?;
    if summary.stop.is_some() {
        bail!("{}: interrupted before the recording was read: nothing flown", log.display());
    }
    sinks.finish(flight, &log.display().to_string(), trajectory, &summary).with_context(|| log.display().to_string())
}

pub fn run(args: &RegressArgs, global: &Global) -> Result<()> {
    let opts = Options::new(args)?;
    let (file, _) = FileConfig::discover(args.source.flight.config.as_deref())?;
    let input = one_flight(&args.log)?;
    let log = input.path().to_path_buf();
    // --load is the candidate's: the recording replays with the log's own load.
    let mut overrides = args.source.overrides(&file)?;
    overrides.load = LoadChoice::FromLog;
    let mut flight = Flight::open(&input, overrides)?;
    let trajectory = trajectory(&args.source.reference)?;
    let Recorded { stats: recorded, recording, track } = replay_recording(&mut flight, args, trajectory, global)?;
    let (baseline, assumed) = FlightPlan::baseline(&recording).with_context(|| log.display().to_string())?;
    let candidate = baseline.with_changes(&opts.changes(&baseline, args.gains.as_deref())?)?;
    let seeds = closed_loop::seeds(&baseline, opts.seeds);
    tracing::info!("{}: flying {:.2} s again, seeds {seeds:?}; baseline: {}", log.display(), baseline.duration_s, baseline.describe().join("; "));
    for a in &assumed {
        tracing::info!("{}: not in the log: {}: {}", log.display(), a.what, a.value);
    }
    let flights = 2 * opts.seeds;
    let bar = progress::count_bar(global, flights * (baseline.duration_s * 1e3) as u64, "{msg} [{bar:30}] {percent:>3}% simulated, {elapsed}");
    bar.set_message(format!("closed loop: {flights} flights"));
    let keep = track.is_some();
    let (b_runs, c_runs) = closed_loop::fly_arms(&baseline, &candidate, &flight.config, &seeds, keep, &|ms| bar.inc(ms))?;
    bar.finish_and_clear();
    let mut all_assumed = defaulted(&flight, &file, args);
    all_assumed.extend(assumed);
    let setup = Setup {
        log: log.display().to_string(),
        assumed: all_assumed,
        baseline: baseline.describe(),
        candidate: candidate.describe(),
        checks: opts.checks,
        tolerance: opts.tolerance,
    };
    let report = ClosedLoopReport::new(setup, recorded, &b_runs, &c_runs);
    output(&report, args, global, Tracks { recorded: track.as_ref(), baseline: b_runs[0].track.as_ref(), candidate: c_runs[0].track.as_ref() })?;
    if report.passed {
        return Ok(());
    }
    Err(CheckFailed(format!("{}: {}", log.display(), closed_loop::table::verdict(&report))).into())
}

/// The table, the JSON and the HTML report.
fn output(report: &ClosedLoopReport, args: &RegressArgs, global: &Global, tracks: Tracks) -> Result<()> {
    let c = &args.closed;
    let to_stdout = c.json.as_deref() == Some(Path::new("-"));
    if !global.quiet {
        let text = closed_loop::table::render(report);
        if to_stdout { eprint!("{text}") } else { print!("{text}") }
    }
    match c.json.as_deref() {
        Some(p) if p == Path::new("-") => println!("{}", report.to_json()),
        Some(p) => report.write(p)?,
        None => {}
    }
    if let Some(p) = c.report.as_deref() {
        closed_loop::html::write(p, report, tracks)?;
    }
    Ok(())
}
