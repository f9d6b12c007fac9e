//! `catbench import INPUT -o LOG`: a ROS 2 bag (folder or .mcap: PoseStamped
//! topics, `/tf` child frames or NamedPoseArray bodies) or an OptiTrack
//! Motive CSV export becomes a catbench log; the format is found from the
//! input itself.

use std::path::PathBuf;

use anyhow::Result;
use record::Params;

use crate::cli::Global;
use crate::cmd::pose_args::PoseArgs;
use crate::config::MassArgs;

/// Arguments of `catbench import`.
#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    /// A rosbag2 folder, an MCAP bag, or a Motive CSV export.
    pub input: PathBuf,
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
    let report = record::import(&args.input, &args.output, &sources, &params)?;
    if !report.damage.is_clean() {
        tracing::warn!("{}: {}", args.input.display(), report.damage.summary());
    }
    println!(
        "{}: {:?}; A ({}): {} poses, {} dropouts; B ({}): {} poses, {} dropouts; {} other messages",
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
