//! Command-line definition, global flags, logging and the error → exit-code map.

use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::cmd;

/// Flags every subcommand takes.
#[derive(Args, Debug, Clone, Default)]
pub struct Global {
    /// No progress bars and no chatter: only results and errors.
    #[arg(long, short = 'q', global = true)]
    pub quiet: bool,
    /// More logging (-v info, -vv debug, -vvv trace), through `tracing` on stderr.
    #[arg(long, short = 'v', action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
}

#[derive(Parser, Debug)]
#[command(
    name = "catbench",
    version,
    about = "A workbench for catenary-robot flights: simulate, record, replay, analyse, visualise",
    after_help = "Example:\n  catbench demo                  # simulate, record, replay, report, export\n  catbench shape --a 0,-0.4,1 --b 0,0.4,1.2 --length 2 --mass 0.056",
    propagate_version = true
)]
pub struct Cli {
    #[command(flatten)]
    pub global: Global,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The whole job on the built-in demo flight: simulate, record, replay, report, export.
    #[command(after_help = "Examples:\n  catbench demo                       # writes ./catbench-demo/\n  catbench demo --out /tmp/demo --seed 7")]
    Demo(cmd::demo::DemoArgs),
    /// Fly a scenario in the closed-loop simulator and record the flight log (ground truth on /sim/…).
    #[command(
        after_help = "Examples:\n  catbench simulate --scenario flower -o flower.mcap\n  catbench simulate --scenario flower --cable chain --no-tension-compensation --seed 3 -o chain-off.mcap\n  catbench simulate --reference ref.csv --duration 30 --noise-mm 1 -o csv.mcap\n  catbench simulate --scenario line --realtime -o live.mcap   # paced like a live flight\n  catbench simulate --scenario umbrella -o umbrella.mcap --rrd umbrella.rrd   # with the Rerun scene\n  catbench simulate --scenario transport --load 0.05 --no-load-compensation -o transport-off.mcap"
    )]
    Simulate(cmd::simulate::SimulateArgs),
    /// The catenary between two points: parameter, lowest point, sag, end forces.
    Shape(cmd::shape::ShapeArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    #[command(after_help = "Example:\n  catbench completions bash > ~/.local/share/bash-completion/completions/catbench")]
    Completions(cmd::completions::CompletionsArgs),
    /// Rerun estimator and controller over logged mocap; per-axis errors (μ, σ …), reports.
    #[command(
        after_help = "Examples:\n  catbench replay flight.mcap --json stats.json --report report.html\n  catbench replay bag/ --pose-a /cf1/pose --pose-b /cf2/pose --reference ref.csv --cable-length 2\n  catbench replay a.mcap b.mcap c.mcap --summary summary.parquet"
    )]
    Replay(cmd::replay::ReplayArgs),
    /// Controller CI on a recorded flight: rerun and compare with the logged outputs, or with a baseline.
    #[command(
        after_help = "Examples:\n  catbench regress flight.mcap\n  catbench regress flight.mcap --gains new-gains.toml\n  catbench regress flight.mcap --baseline stats.json\n  catbench regress flight.mcap --closed-loop --gains new-gains.toml --seeds 5 --json cl.json --report cl.html\n  catbench regress flight.mcap --closed-loop --cable chain --load 0.02 --check z.rmse,z.mean\n\nWith --closed-loop, --load KG is the candidate's load (the recorded flight keeps the log's own)."
    )]
    Regress(cmd::regress::RegressArgs),
    /// A log's topics, counts, rates, duration, parameters, mocap dropouts and damage.
    #[command(
        after_help = "Examples:\n  catbench info flight.mcap\n  catbench info bag/ --pose-a /cf1/pose --pose-b /cf2/pose\n  catbench info bag/ --body-a cf1 --body-b cf2     # /tf child frames or NamedPoseArray names"
    )]
    Info(cmd::info::InfoArgs),
    /// Rewrite a truncated, unfinished or damaged log as a valid indexed file.
    #[command(after_help = "Example:\n  catbench recover crashed.mcap -o fixed.mcap    # prints how many messages were kept")]
    Recover(cmd::recover::RecoverArgs),
    /// Any container catbench reads (MCAP, rosbag2 MCAP or sqlite3, ROS 1, Motive CSV, a TUM or EuRoC pair) to a catbench log (format found from the input).
    #[command(
        after_help = "Examples:\n  catbench import bag/ -o flight.mcap --pose-a /cf1/pose --pose-b /cf2/pose --cable-length 2 --cable-mass 0.056\n  catbench import bag.mcap -o flight.mcap --body-a cf1 --body-b cf2   # /tf or NamedPoseArray\n  catbench import take.csv -o flight.mcap --body-a cfA --body-b cfB --cable-length 2"
    )]
    Import(cmd::import::ImportArgs),
    /// Record a live flight from ROS 2 over DDS (no ROS installation) and estimate the cable as it flies.
    #[command(
        after_help = "Examples:\n  catbench record --ros2 -o flight.mcap --pose-a /cf1/pose --pose-b /cf2/pose --reference flower --cable-length 2 --cable-mass 0.056\n  catbench record --ros2 -o flight.mcap --pose-a /cf1/pose --pose-b /cf2/pose --reference ref.csv --cable-length 2 --publish --spawn\n  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST catbench record --ros2 --domain 7 --duration 60 …   # this host only\n\nDiscovery follows ROS 2: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE (SUBNET, LOCALHOST, OFF), ROS_STATIC_PEERS."
    )]
    Record(cmd::record::RecordArgs),
    /// Publish a log's mocap poses on their ROS 2 topics at their recorded pace (test a live set-up without flying).
    #[command(
        after_help = "Examples:\n  catbench play flight.mcap --ros2                                   # /cf_a/pose and /cf_b/pose\n  catbench play flight.mcap --ros2 --as-a /cf1/pose --as-b /cf2/pose --rate 2 --loop"
    )]
    Play(cmd::play::PlayArgs),
}

/// A check that ran and failed (a regression, a tolerance): exit code 1.
/// Every other error is bad input or usage: exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct CheckFailed(pub String);

pub fn main() -> ExitCode {
    crate::interrupt::default_sigpipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    init_logging(&cli.global);
    // One Ctrl-C/SIGTERM handler for every command: long work stops and finishes its outputs.
    crate::interrupt::flag();
    let result = dispatch(cli.command, &cli.global);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("catbench: {}", one_line(&err));
            if err.downcast_ref::<CheckFailed>().is_some() { ExitCode::from(1) } else { ExitCode::from(2) }
        }
    }
}

/// Run one subcommand.
pub fn dispatch(command: Command, global: &Global) -> anyhow::Result<()> {
    match command {
        Command::Demo(args) => cmd::demo::run(args, global),
        Command::Simulate(args) => cmd::simulate::run(args, global),
        Command::Shape(args) => cmd::shape::run(args, global),
        Command::Completions(args) => cmd::completions::run(args),
        Command::Replay(args) => cmd::replay::run(args, global),
        Command::Regress(args) => cmd::regress::run(args, global),
        Command::Info(args) => cmd::info::run(args, global),
        Command::Recover(args) => cmd::recover::run(args, global),
        Command::Import(args) => cmd::import::run(args, global),
        Command::Record(args) => cmd::record::run(args, global),
        Command::Play(args) => cmd::play::run(args, global),
    }
}

/// The error and its causes on one line, outermost first: `outer: inner: …`.
/// Each layer says only its own part (an error that shows its cause does not
/// also return it as its `source`), so nothing is said twice.
pub fn one_line(err: &anyhow::Error) -> String {
    err.chain().map(|e| e.to_string()).collect::<Vec<_>>().join(": ").replace('\n', " ")
}

#[cfg(test)]
#[allow(clippy::items_after_test_module)] // init_logging below belongs with main above
mod tests {
    use super::one_line;

    #[test]
    fn one_line_joins_causes_outermost_first() {
        let e = anyhow::anyhow!("no space left").context("write failed").context("out.mcap");
        assert_eq!(one_line(&e), "out.mcap: write failed: no space left");
        assert_eq!(one_line(&anyhow::anyhow!("two\nlines")), "two lines");
    }

    /// The typed errors that carry a cause name it once: their text is their
    /// own part, the cause comes from `source`.
    #[test]
    fn typed_errors_say_their_cause_once() {
        let io = std::io::Error::new(std::io::ErrorKind::StorageFull, "no space left on device");
        let e = analysis::AnalysisError::Io { path: "t.parquet".into(), source: io };
        assert_eq!(one_line(&e.into()), "t.parquet: no space left on device");
        let json = serde_json::from_str::<serde_json::Value>("{").unwrap_err();
        let e = analysis::AnalysisError::Json { path: "b.json".into(), source: json };
        assert_eq!(one_line(&e.into()), "b.json: not a catbench stats JSON: EOF while parsing an object at line 1 column 1");
        let sink = replay::SinkError::context("out.mcap: write failed", std::io::Error::other("disk full"));
        assert_eq!(one_line(&anyhow::Error::new(sink)), "out.mcap: write failed: disk full");
    }
}

fn init_logging(global: &Global) {
    use tracing_subscriber::EnvFilter;
    let level = match (global.quiet, global.verbose) {
        (true, _) => "error",
        (false, 0) => "warn",
        (false, 1) => "info",
        (false, 2) => "debug",
        _ => "trace",
    };
    // RustDDS logs every discovery hiccup as a warning: its own lines only from -vvv on. Its
    // listeners, dropped at the end, report as errors that they cannot leave a multicast group
    // they joined on the loopback interface only (they leave "any interface"): not a fault.
    let dds = if global.verbose >= 3 { "" } else { ",rustdds=error,rustdds::network::udp_listener=off" };
    let filter = EnvFilter::try_from_env("CATBENCH_LOG").unwrap_or_else(|_| EnvFilter::new(format!("{level}{dds}")));
    // Colour only on a terminal, and never with NO_COLOR set (no-color.org).
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr()) && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(ansi).with_target(false).try_init();
}
