//! `catbench import INPUT -o LOG` (or `import A_FILE B_FILE -o LOG`): a bag
//! of any container (rosbag2 MCAP or sqlite3, ROS 1; PoseStamped topics,
//! `/tf` bodies or NamedPoseArray names), a pair of trajectory files or an
//! OptiTrack Motive CSV export becomes a catbench log; the format is found
//! from the input itself.

use std::path::PathBuf;

use anyhow::Result;
use record::Params;

use crate::cli::Global;
use crate::cmd::pose_args::PoseArgs;
use crate::config::MassArgs;

/// Arguments of `catbench import`.
#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    /// A bag (rosbag2 folder, .mcap, .db3, ROS 1 .bag), a Motive CSV export, or two trajectory files (TUM or EuRoC, A then B).
    #[arg(required = true, num_args = 1..=2, value_name = "INPUT")]
    pub input: Vec<PathBuf>,
    /// The catbench log to write.
    #[arg(short, long, value_name = "LOG")]
    pub output: PathBuf,
    #[command(flatten)]
    pub poses: PoseArgs,
    #[command(flatten)]
    pub masses: MassArgs,
    /// Scenario name to store with the flight.
    #[arg(long)]
    pub scenario: Option<String>,
}

pub fn run(args: ImportArgs, _global: &Global) -> Result<()> {
    let m = &args.masses;
    for (name, v) in [("--cable-length", m.cable_length), ("--cable-mass", m.cable_mass), ("--quad-mass", m.quad_mass)] {
        if let Some(v) = v {
            anyhow::ensure!(v.is_finite() && v > 0.0, "{name}: {v} is not a positive number");
        }
    }
    let mut params = Params::new();
    params.cable_length = m.cable_length;
    params.cable_mass = m.cable_mass;
    params.quad_mass = m.quad_mass;
    params.scenario = args.scenario.clone();
    let sources = args.poses.sources();
    let mut flights = record::flights(&args.input)?;
    anyhow::ensure!(flights.flights.len() == 1 && flights.rejected.is_empty(), "import takes one flight: a bag or export, or two trajectory files (A then B)");
    let input = flights.flights.remove(0);
    let report = record::import(&input, &args.output, &sources, &params)?;
    if !report.damage.is_clean() {
        tracing::warn!("{}: {}", input.name(), report.damage.summary());
    }
    println!(
        "{}: {}; A ({}): {} poses, {} dropouts; B ({}): {} poses, {} dropouts; {} other messages",
        args.output.display(),
        report.format,
        report.source_a,
        report.poses_a,
        report.dropouts_a,
        report.source_b,
        report.poses_b,
        report.dropouts_b,
        report.other
    );
    Ok(())
}
