//! `catbench play LOG --ros2`: publish a log's mocap poses on their ROS 2
//! topics at their recorded pace (the `live` crate), so a lab can test its
//! live set-up without flying.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Result, bail};
use clap::Args;
use live::play::PlayOptions;
use record::TopicMap;

use crate::cli::Global;
use crate::cmd::dds_args::{self, DdsArgs};
use crate::cmd::numbers;
use crate::cmd::pose_args::{PoseArgs, setpoint_topics};

#[derive(Args, Debug)]
#[command(mut_args(dds_args::ros2_help("Publish over ROS 2's DDS (the only output for now; no ROS installation needed)")))]
pub struct PlayArgs {
    /// The flight log (or bag) whose poses to publish.
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    #[command(flatten)]
    pub dds: DdsArgs,
    /// Where A's and B's poses are in the log (a foreign bag's topics or bodies).
    #[command(flatten)]
    pub poses: PoseArgs,
    /// The ROS 2 topic A's poses go out on [default: the log's, /cf_a/pose].
    #[arg(long, value_name = "TOPIC")]
    pub as_a: Option<String>,
    /// The ROS 2 topic B's poses go out on [default: /cf_b/pose].
    #[arg(long, value_name = "TOPIC")]
    pub as_b: Option<String>,
    /// Publish the log's setpoints of A (/cf_a/setpoint) on this topic too, as geometry_msgs/msg/PoseStamped
    /// (position and yaw): what a lab's planner publishes, for `record --setpoint-a`.
    #[arg(long, value_name = "TOPIC")]
    pub setpoint_a: Option<String>,
    /// Publish the log's setpoints of B (/cf_b/setpoint) on this topic (with --setpoint-a).
    #[arg(long, value_name = "TOPIC")]
    pub setpoint_b: Option<String>,
    /// Speed factor: 2 plays twice as fast as recorded.
    #[arg(long, value_name = "R", default_value_t = 1.0, value_parser = numbers::positive)]
    pub rate: f64,
    /// Start over at the end (stamps keep going forward), until Ctrl-C.
    #[arg(long = "loop")]
    pub looping: bool,
    /// Wait this long for a subscriber on each topic before publishing anyway, seconds.
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = numbers::positive)]
    pub wait: f64,
}

pub fn run(args: PlayArgs, global: &Global) -> Result<()> {
    let topic_a = args.as_a.clone().unwrap_or_else(|| record::topics::POSE_A.into());
    let topic_b = args.as_b.clone().unwrap_or_else(|| record::topics::POSE_B.into());
    let setpoint_topics = setpoint_topics(&args.setpoint_a, &args.setpoint_b)?;
    let mut all = vec![("--as-a", &topic_a), ("--as-b", &topic_b)];
    all.extend(["--setpoint-a", "--setpoint-b"].into_iter().zip(setpoint_topics.iter().flatten()));
    for (i, &(flag, topic)) in all.iter().enumerate() {
        live::names::check_topic(flag, topic).map_err(anyhow::Error::msg)?;
        if let Some((other, _)) = all[..i].iter().find(|(_, t)| *t == topic) {
            bail!("{other} and {flag} are both {topic}: give each its own topic");
        }
    }
    if !args.log.exists() {
        bail!("{}: no such file or folder", args.log.display());
    }
    let discovery = args.dds.discovery()?;
    let options = PlayOptions { topic_a, topic_b, setpoint_topics, rate: args.rate, looping: args.looping, wait: Duration::from_secs_f64(args.wait) };
    let map = args.poses.apply(TopicMap::default());
    let stop = crate::interrupt::watch();
    let bar = crate::progress::spinner(global, "publishing");
    let mut progress = |n: u64| bar.set_position(n);
    let input = record::FlightInput::Log(args.log.clone());
    let report = dds_args::join(&discovery).and_then(|dds| live::play::play(&dds, &input, map, &options, &stop, &mut progress));
    bar.finish_and_clear();
    let report = report?;
    if report.published == [0, 0] {
        bail!("{}: no poses of A or B to publish (choose them with --pose-a/--pose-b or --body-a/--body-b)", args.log.display());
    }
    if options.setpoint_topics.is_some() && report.setpoints == [0, 0] {
        tracing::warn!("{}: no setpoints of A or B (/cf_a/setpoint, /cf_b/setpoint) to publish", args.log.display());
    }
    if !global.quiet {
        let how = if report.interrupted { "interrupted" } else { "done" };
        println!(
            "published {} poses on {} and {} on {} ({} pass{}, {how})",
            report.published[0],
            options.topic_a,
            report.published[1],
            options.topic_b,
            report.passes,
            if report.passes == 1 { "" } else { "es" }
        );
        if let Some([a, b]) = &options.setpoint_topics {
            println!("published {} setpoints on {a} and {} on {b}", report.setpoints[0], report.setpoints[1]);
        }
    }
    Ok(())
}
