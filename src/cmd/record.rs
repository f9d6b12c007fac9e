//! `catbench record --ros2`: join the lab's ROS 2 graph (DDS, no ROS
//! installation), record a real flight into the catbench log format and
//! estimate the cable live: the replay engine with the network as its
//! source (the `live` crate), the log, the Rerun scene and, with
//! `--publish`, the estimate sent back into ROS 2.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Result, bail};
use clap::Args;
use live::{Discovery, LiveOptions, LiveReport};
use record::params::{LiveRecording, LoggedLoad, ReplaySettings};
use record::{Params, TopicMap};
use replay::ReferenceSource;

use crate::cli::Global;
use crate::cmd::dds_args::{self, DdsArgs};
use crate::cmd::numbers;
use crate::cmd::pose_args::{PoseArgs, setpoint_topics};
use crate::cmd::rerun_args::RerunArgs;
use crate::cmd::source_args::SourceArgs;
use crate::config::FileConfig;

#[derive(Args, Debug)]
#[command(mut_args(dds_args::ros2_help("Record from a ROS 2 graph over DDS (the only source for now; no ROS installation needed)")))]
pub struct RecordArgs {
    #[command(flatten)]
    pub dds: DdsArgs,
    /// The flight log to write (.mcap).
    #[arg(short = 'o', long = "output", value_name = "FLIGHT.mcap")]
    pub output: PathBuf,
    #[command(flatten)]
    pub source: SourceArgs,
    /// The lab planner's setpoints of A (geometry_msgs/msg/PoseStamped), instead of a --reference: the
    /// errors are against the catenary hanging between A's and B's newest setpoints. Logged as /cf_a/setpoint.
    #[arg(long, value_name = "TOPIC")]
    pub setpoint_a: Option<String>,
    /// The lab planner's setpoints of B (with --setpoint-a). Logged as /cf_b/setpoint.
    #[arg(long, value_name = "TOPIC")]
    pub setpoint_b: Option<String>,
    /// Stop after this many seconds of recording [default: until Ctrl-C or SIGTERM].
    #[arg(long, value_name = "S", value_parser = numbers::seconds)]
    pub duration: Option<f64>,
    /// Give up when a pose topic has no publisher after this many seconds.
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = numbers::seconds)]
    pub wait: f64,
    /// Publish the live estimate into ROS 2: /catenary/lowest_point (geometry_msgs/msg/PointStamped),
    /// /catenary/state (catenary_msgs/msg/CatenaryState) and /catenary/marker (visualization_msgs/msg/Marker),
    /// stamped with the mocap stamp.
    #[arg(long)]
    pub publish: bool,
    /// Samples the hand-over queue from the network holds; past it, new samples are dropped and counted.
    #[arg(long, value_name = "N", default_value_t = live::inlet::DEFAULT_CAPACITY, value_parser = clap::value_parser!(usize))]
    pub queue: usize,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// The log's metadata: the resolved cable and gains, and where it came from.
fn params(config: &replay::ReplayConfig, args: &RecordArgs, discovery: &Discovery, reference: &str) -> Params {
    let mut p = Params::new();
    let step = &config.step;
    p.cable_length = Some(step.cable.length);
    p.cable_mass = Some(step.cable.mass);
    p.quad_mass = Some(step.gains.quad_mass);
    p.gains = Some(step.gains);
    let given = |v: &Option<String>| v.clone().unwrap_or_default();
    let live = LiveRecording {
        reference: reference.to_string(),
        ros_domain_id: discovery.domain.to_string(),
        pose_a_topic: given(&args.source.poses.pose_a),
        pose_b_topic: given(&args.source.poses.pose_b),
        body_a: given(&args.source.poses.body_a),
        body_b: given(&args.source.poses.body_b),
        setpoint_a_topic: given(&args.setpoint_a),
        setpoint_b_topic: given(&args.setpoint_b),
    };
    live.write(&mut p);
    replay_settings(config).write(&mut p);
    if let replay::LoadSetting::Known { load, .. } = config.load {
        LoggedLoad { mass_kg: Some(load.mass), hook: Some(load.hook), ..LoggedLoad::default() }.write(&mut p);
    }
    p
}

/// The settings a replay of the log reads back, so that it gives the live
/// frames with no flag repeated: the estimator and filter, the
/// association's gap and the uncertainty's σs (`replay::flight::resolve`
/// reads them, and the known load above).
fn replay_settings(config: &replay::ReplayConfig) -> ReplaySettings {
    let u = &config.step.uncertainty;
    ReplaySettings {
        estimator: Some(config.step.estimator),
        velocity_filter_hz: Some(config.velocity_cutoff_hz),
        epoch_ns: None,
        max_gap_s: Some(config.association.max_gap_ns as f64 / 1e9),
        mocap_sigma_m: u.mocap_sigma_m,
        cable_length_sigma_m: Some(u.cable_length_sigma_m),
    }
}

/// What the flags ask of the live side, checked.
fn live_options(args: &RecordArgs) -> Result<(LiveOptions, Discovery)> {
    let (pose_a, pose_b, bodies) = pose_sources(&args.source.poses)?;
    let discovery = args.dds.discovery()?;
    let options = LiveOptions {
        pose_a,
        pose_b,
        bodies,
        setpoints: setpoint_topics(&args.setpoint_a, &args.setpoint_b)?,
        wait: Duration::from_secs_f64(args.wait),
        duration: args.duration.map(Duration::from_secs_f64),
        publish: args.publish,
        queue_capacity: args.queue.max(1),
    };
    Ok((options, discovery))
}

/// A's and B's pose topics, or (`--body-a/--body-b`) the bodies of `/tf`
/// and `/poses` as the replay's topic map names them.
fn pose_sources(poses: &PoseArgs) -> Result<(String, String, Option<TopicMap>)> {
    if poses.body_a.is_some() || poses.body_b.is_some() {
        let (Some(a), Some(b)) = (&poses.body_a, &poses.body_b) else {
            bail!("--body-a/--body-b: give both quadrotors' bodies (a /tf child frame or a /poses name each)");
        };
        if a == b {
            bail!("--body-a and --body-b are both {a}: give each quadrotor its own body");
        }
        return Ok((String::new(), String::new(), Some(poses.apply(TopicMap::default()))));
    }
    let (Some(pose_a), Some(pose_b)) = (poses.pose_a.clone(), poses.pose_b.clone()) else {
        bail!(
            "--ros2 needs A's and B's poses: give --pose-a TOPIC --pose-b TOPIC (geometry_msgs/msg/PoseStamped) or --body-a NAME --body-b NAME (/tf, /poses)"
        );
    };
    for (flag, topic) in [("--pose-a", &pose_a), ("--pose-b", &pose_b)] {
        live::names::check_topic(flag, topic).map_err(anyhow::Error::msg)?;
    }
    if pose_a == pose_b {
        bail!("--pose-a and --pose-b are both {pose_a}: give each quadrotor its own topic");
    }
    Ok((pose_a, pose_b, None))
}

/// What the flight is meant to follow, for the metadata: a trajectory's
/// name, `planner` for the lab planner's setpoints, or `none` (said in one
/// line: there are no errors to compute).
fn reference_name(reference: &ReferenceSource, options: &LiveOptions) -> Result<String> {
    match (reference, &options.setpoints) {
        (ReferenceSource::Logged, Some(_)) => Ok("planner".into()),
        (ReferenceSource::Trajectory(_), Some(_)) => {
            bail!("--reference and --setpoint-a/--setpoint-b: give one of them (a trajectory, or the lab planner's setpoints)")
        }
        (ReferenceSource::Logged, None) => {
            tracing::warn!(
                "no --reference and no --setpoint-a/--setpoint-b: the flight follows nothing, so it is recorded and its cable estimated (and published with --publish), with no errors to compute"
            );
            Ok(live::unreferenced::NO_REFERENCE.into())
        }
        (r, None) => Ok(r.name()),
    }
}

pub fn run(args: RecordArgs, global: &Global) -> Result<()> {
    let (options, discovery) = live_options(&args)?;
    let (file, _) = FileConfig::discover(args.source.flight.config.as_deref())?;
    let overrides = args.source.overrides(&file)?;
    let reference = reference_name(&overrides.reference, &options)?;
    let config = replay::flight::resolve(&Params::default(), overrides, &args.output)?;
    let params = params(&config, &args, &discovery, &reference);
    let mut rerun = args.rerun.open_sink(&args.output.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "flight".into()))?;
    let stop = crate::interrupt::watch();
    let bar = crate::progress::spinner(global, "recording");
    tracing::info!("joining the ROS 2 graph: {}", discovery.describe());
    let mut progress = |done: u64, _| {
        bar.set_position(done);
        std::ops::ControlFlow::Continue(())
    };
    let report = dds_args::join(&discovery).and_then(|dds| live::record(&dds, &options, &args.output, &params, config, &mut rerun, stop, &mut progress));
    drop(rerun);
    bar.finish_and_clear();
    let report = report?;
    print_report(&report, &args, global);
    Ok(())
}

/// What was recorded, on stdout (unless --quiet).
fn print_report(r: &LiveReport, args: &RecordArgs, global: &Global) {
    if global.quiet {
        return;
    }
    println!("{}", r.describe(&args.output));
}
