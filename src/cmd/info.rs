//! `catbench info LOG`: topics (schema, count, rate), duration, flight
//! parameters, mocap dropouts of A and B, and any damage.

use std::path::PathBuf;

use anyhow::Result;
use record::{Dropouts, Stream, TopicMap};

use crate::cli::Global;
use crate::cmd::pose_args::PoseArgs;

/// Arguments of `catbench info`.
#[derive(clap::Args, Debug)]
pub struct InfoArgs {
    /// A catbench log, a ROS 2 bag (.mcap) or a rosbag2 folder.
    pub log: PathBuf,
    #[command(flatten)]
    pub poses: PoseArgs,
    /// Print one JSON object (topics, format, counts, parameters, dropouts, damage) instead of the text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: InfoArgs, global: &Global) -> Result<()> {
    let map = args.poses.apply(TopicMap::default());
    let bar = crate::progress::spinner(global, "reading");
    let info = record::info(&args.log, &map, &mut |n| bar.set_position(n))?;
    bar.finish_and_clear();
    if args.json {
        println!("{}", info.to_json(&args.log));
        return Ok(());
    }
    println!("{}", args.log.display());
    println!("  format: {}", info.format);
    if info.files.len() > 1 {
        println!("  files: {}", info.files.len());
    }
    if let Some(profile) = &info.profile {
        println!("  profile: {profile}");
    }
    println!("  messages: {}   duration: {:.3} s", info.messages, info.duration_s);
    println!("  topics:");
    let width = info.topics.iter().map(|t| t.topic.len()).max().unwrap_or(0);
    for t in &info.topics {
        println!("    {:width$}  {:>9}  {:>9.2} Hz  {}", t.topic, t.count, t.rate_hz(), t.schema);
    }
    if info.params.is_empty() {
        println!("  parameters: (no catbench metadata record)");
    } else {
        println!("  parameters:");
        for (k, v) in &info.params {
            println!("    {k} = {v}");
        }
    }
    for name in &info.other_metadata {
        println!("  metadata record: {name}");
    }
    println!("  mocap:");
    print_dropouts("A", info.pose_a.as_ref(), map.body_a.as_deref().or(map.topic_of(Stream::PoseA)));
    print_dropouts("B", info.pose_b.as_ref(), map.body_b.as_deref().or(map.topic_of(Stream::PoseB)));
    if info.tf_unresolved > 0 {
        println!("    {} /tf body poses could not be expressed in the common frame", info.tf_unresolved);
    }
    println!("  time order: {}", info.time_order.summary());
    println!("  damage: {}", info.damage.summary());
    if let Some(n) = info.damage.expected_messages
        && n != info.messages
    {
        println!("  summary says {n} messages; {} were readable", info.messages);
    }
    Ok(())
}

fn print_dropouts(which: &str, d: Option<&Dropouts>, topic: Option<&str>) {
    let Some(d) = d else {
        println!("    {which}: no poses (looked for {})", topic.unwrap_or("?"));
        return;
    };
    println!(
        "    {which}: {} poses from {}, period {:.3} ms; {} gaps > 1.5× period ({} frames missing, longest {:.3} s); {} non-finite; {} out of order; {} duplicated",
        d.poses,
        d.source,
        d.median_period_s * 1e3,
        d.gaps,
        d.missing_frames,
        d.longest_gap_s,
        d.non_finite,
        d.out_of_order,
        d.duplicated
    );
}
