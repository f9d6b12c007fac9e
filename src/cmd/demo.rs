//! `catbench demo`: the README's first command. Simulates the built-in
//! default flight (`flower` with the plastic chain), records it, replays it,
//! and writes the statistics, the HTML report and the Rerun recording.
//!
//! The demo runs the very subcommands a user would type, and prints each
//! command line first, so it doubles as a tour of the CLI.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Parser;

use crate::cli::{Cli, Global, dispatch};

/// Arguments of `catbench demo`.
#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// Folder for flight.mcap, stats.json, report.html and flight.rrd.
    #[arg(long, value_name = "DIR", default_value = "catbench-demo")]
    pub out: PathBuf,
    /// Simulated seconds (default: the scenario's own duration).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Seed of the simulated mocap noise and dropouts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// The files the demo writes, in `out`.
const FLIGHT: &str = "flight.mcap";
const STATS: &str = "stats.json";
const REPORT: &str = "report.html";
const RRD: &str = "flight.rrd";

pub fn run(args: DemoArgs, global: &Global) -> Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("{}: cannot create the demo folder", args.out.display()))?;
    let out = |name: &str| args.out.join(name).display().to_string();
    let mut simulate = vec!["simulate", "--scenario", "flower", "--cable", "chain"].into_iter().map(String::from).collect::<Vec<_>>();
    if let Some(d) = args.duration {
        simulate.extend(["--duration".into(), d.to_string()]);
    }
    simulate.extend(["--seed".into(), args.seed.to_string(), "-o".into(), out(FLIGHT)]);
    let replay = vec!["replay".into(), out(FLIGHT), "--json".into(), out(STATS), "--report".into(), out(REPORT), "--rrd".into(), out(RRD)];
    for step in [simulate, replay] {
        run_step(&step, global)?;
    }
    if !global.quiet {
        print_files(&args.out);
    }
    Ok(())
}

/// Parse and run one subcommand line, echoing it unless `--quiet`.
fn run_step(argv: &[String], global: &Global) -> Result<()> {
    if !global.quiet {
        println!("$ catbench {}", argv.join(" "));
    }
    let cli = Cli::try_parse_from(std::iter::once("catbench".to_string()).chain(argv.iter().cloned()))
        .map_err(|e| anyhow::anyhow!("demo: internal command line rejected: {e}"))?;
    dispatch(cli.command, global)
}

fn print_files(dir: &Path) {
    let show = |name: &str| dir.join(name).display().to_string();
    println!();
    println!("Files written:");
    println!("  {:<40} the flight log   (catbench info {0}; Foxglove; rerun {0})", show(FLIGHT));
    println!("  {:<40} the statistics   (per-axis μ, σ, RMSE, … as JSON)", show(STATS));
    println!("  {:<40} the report       (open it in a browser: xdg-open {0})", show(REPORT));
    println!("  {:<40} the 3-D scene    (rerun {0}; pip install rerun-sdk==0.36.3)", show(RRD));
}
