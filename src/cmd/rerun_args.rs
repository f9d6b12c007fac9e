//! The Rerun outputs any frame-producing command takes: `--rrd PATH`,
//! `--connect [URL]`, `--spawn`, `--rrd-rate HZ`. The sink watches the
//! process's Ctrl-C flag (`crate::interrupt`): on Ctrl-C it closes the
//! recording at once (the .rrd footer is written) and says stop.
//!
//! Wiring into a command (two lines plus the loop check):
//! ```ignore
//! #[command(flatten)]
//! pub rerun: crate::cmd::rerun_args::RerunArgs,
//! // in run():
//! let mut rerun = args.rerun.open_sink("flight.mcap")?;      // Option<RerunSink>
//! // hand `rerun` to the run like any Sink (an `Option<RerunSink>` is one).
//! ```

use std::path::PathBuf;

use crate::cmd::numbers;
use anyhow::Context as _;
use replay::rerun::{DEFAULT_BATCH_ROWS, DEFAULT_SCENE_BATCH_ROWS, LIVE_BATCH_ROWS, LIVE_SCENE_BATCH_ROWS, Outputs, RerunSink, SceneOptions, SpawnViewer};

/// Rerun viewer / .rrd output flags, for `#[command(flatten)]`.
#[derive(clap::Args, Debug, Clone, PartialEq)]
#[command(next_help_heading = "Rerun (3-D scene and time series)")]
pub struct RerunArgs {
    /// Write the scene and time series to this .rrd file (headless: no viewer, display or network).
    #[arg(long, value_name = "PATH")]
    pub rrd: Option<PathBuf>,
    /// Stream live to a running Rerun viewer (0.36.3) at URL [default: rerun+http://127.0.0.1:9876/proxy].
    #[arg(
        long,
        value_name = "URL",
        num_args = 0..=1,
        default_missing_value = replay::rerun::DEFAULT_CONNECT_URL,
        value_parser = parse_url,
        conflicts_with = "spawn"
    )]
    pub connect: Option<String>,
    /// Start a Rerun viewer (`rerun` on PATH) and stream to it.
    #[arg(long)]
    pub spawn: bool,
    /// Rate of the 3-D scene, Hz of flight time; time series keep every sample.
    #[arg(long, value_name = "HZ", default_value_t = replay::rerun::DEFAULT_RATE_HZ, value_parser = numbers::hz)]
    pub rrd_rate: f64,
}

impl Default for RerunArgs {
    fn default() -> Self {
        Self { rrd: None, connect: None, spawn: false, rrd_rate: replay::rerun::DEFAULT_RATE_HZ }
    }
}

impl RerunArgs {
    /// Whether any Rerun output was asked for.
    pub fn requested(&self) -> bool {
        self.outputs().any()
    }

    /// The outputs these flags ask for.
    pub fn outputs(&self) -> Outputs {
        Outputs { rrd: self.rrd.clone(), connect: self.connect.clone(), spawn: self.spawn.then(SpawnViewer::default) }
    }

    /// The scene options these flags ask for; `recording_name` is shown by the viewer.
    pub fn options(&self, recording_name: &str) -> SceneOptions {
        let outputs = self.outputs();
        SceneOptions {
            rate_hz: self.rrd_rate,
            series_batch_rows: if outputs.is_live() { LIVE_BATCH_ROWS } else { DEFAULT_BATCH_ROWS },
            scene_batch_rows: if outputs.is_live() { LIVE_SCENE_BATCH_ROWS } else { DEFAULT_SCENE_BATCH_ROWS },
            recording_name: Some(recording_name.to_owned()),
            ..SceneOptions::default()
        }
    }

    /// Open the Rerun sink if any output was asked for. It watches the
    /// process's Ctrl-C flag: on Ctrl-C it finishes the recording at once and
    /// says stop, and the run finishes the other sinks.
    /// A missing viewer is an error within seconds.
    pub fn open_sink(&self, recording_name: &str) -> anyhow::Result<Option<RerunSink>> {
        let outputs = self.outputs();
        if !outputs.any() {
            return Ok(None);
        }
        let sink = RerunSink::open(&outputs, self.options(recording_name)).context("rerun")?;
        Ok(Some(sink.with_interrupt(crate::interrupt::watch())))
    }
}

fn parse_url(url: &str) -> Result<String, String> {
    replay::rerun::parse_proxy_url(url).map(|_| url.to_owned()).map_err(|err| err.to_string())
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser, Debug)]
    struct Cmd {
        #[command(flatten)]
        rerun: RerunArgs,
        input: Option<String>,
    }

    fn parse(args: &[&str]) -> Result<RerunArgs, clap::Error> {
        Cmd::try_parse_from(std::iter::once("cmd").chain(args.iter().copied())).map(|c| c.rerun)
    }

    #[test]
    fn connect_without_value_uses_the_default_viewer_url() {
        let args = parse(&["--connect"]).unwrap();
        assert_eq!(args.connect.as_deref(), Some("rerun+http://127.0.0.1:9876/proxy"));
        assert_eq!(args.rrd_rate, 30.0);
        assert!(args.outputs().is_live());
        assert_eq!(args.options("f").series_batch_rows, LIVE_BATCH_ROWS);
    }

    #[test]
    fn connect_takes_a_proxy_url_and_refuses_others() {
        let args = parse(&["--connect", "rerun+http://127.0.0.1:4321/proxy"]).unwrap();
        assert_eq!(args.connect.as_deref(), Some("rerun+http://127.0.0.1:4321/proxy"));
        // A file name after --connect is not taken silently as a URL.
        assert!(parse(&["--connect", "flight.mcap"]).is_err());
        assert!(parse(&["--connect", "rerun+http://127.0.0.1:4321"]).is_err());
    }

    #[test]
    fn rrd_and_rate_parse_and_bad_rates_are_refused() {
        let args = parse(&["--rrd", "out.rrd", "--rrd-rate", "10"]).unwrap();
        assert_eq!(args.rrd, Some(PathBuf::from("out.rrd")));
        assert_eq!(args.rrd_rate, 10.0);
        assert!(!args.outputs().is_live());
        assert_eq!(args.options("f").series_batch_rows, DEFAULT_BATCH_ROWS);
        for bad in ["0", "-3", "nan", "inf", "fast"] {
            assert!(parse(&["--rrd-rate", bad]).is_err(), "{bad}");
        }
    }

    #[test]
    fn spawn_and_connect_exclude_each_other_and_nothing_means_no_sink() {
        assert!(parse(&["--spawn", "--connect"]).is_err());
        let none = parse(&[]).unwrap();
        assert!(!none.requested());
        assert!(none.open_sink("f").unwrap().is_none());
    }
}
