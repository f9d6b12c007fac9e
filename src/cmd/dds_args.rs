//! `--ros2` and `--domain`: the flags of `record` and `play` that choose
//! ROS 2's DDS and its domain, turned into the `live` crate's DDS
//! transport ([`live::Dds`], its [`Discovery`] options from the flags and
//! ROS 2's own variables).

use anyhow::Result;
use clap::Args;
use live::{Dds, Discovery, LiveError};

/// The DDS flags `record` and `play` share (each says what `--ros2` does for it).
#[derive(Args, Debug, Clone)]
pub struct DdsArgs {
    /// Over ROS 2's DDS (the only transport for now; no ROS installation needed).
    #[arg(long, required = true)]
    pub ros2: bool,
    /// DDS domain [default: ROS_DOMAIN_ID, else 0].
    #[arg(long, value_name = "N")]
    pub domain: Option<u16>,
}

impl DdsArgs {
    /// Where to join: `--domain` over `ROS_DOMAIN_ID`, and ROS 2's discovery variables, checked.
    pub fn discovery(&self) -> Result<Discovery> {
        Ok(Discovery::from_env(self.domain)?)
    }
}

/// For a command's `#[command(mut_args(...))]`: its own help of `--ros2`
/// (what it does over DDS), every other flag as it is, in its place.
pub fn ros2_help(help: &'static str) -> impl FnMut(clap::Arg) -> clap::Arg {
    move |a| if a.get_id() == "ros2" { a.help(help) } else { a }
}

/// Join the graph `discovery` names.
pub fn join(discovery: &Discovery) -> Result<Dds, LiveError> {
    Ok(Dds::join(discovery)?)
}

#[cfg(test)]
mod tests {
    use clap::{CommandFactory, Parser};

    use crate::cli::{Cli, Command};

    /// One flag group in both commands: the same flags, each command's own help of `--ros2`, `--ros2` still required.
    #[test]
    fn record_and_play_take_the_same_dds_flags() {
        let record = Cli::try_parse_from(["catbench", "record", "--ros2", "--domain", "7", "-o", "f.mcap"]).unwrap();
        let play = Cli::try_parse_from(["catbench", "play", "f.mcap", "--ros2", "--domain", "7"]).unwrap();
        match (record.command, play.command) {
            (Command::Record(r), Command::Play(p)) => assert_eq!((r.dds.ros2, r.dds.domain, p.dds.ros2, p.dds.domain), (true, Some(7), true, Some(7))),
            other => panic!("{other:?}"),
        }
        let help = |name: &str| {
            let mut cli = Cli::command();
            let sub = cli.find_subcommand_mut(name).unwrap();
            sub.get_arguments().find(|a| a.get_id() == "ros2").and_then(|a| a.get_help()).map(|h| h.to_string()).unwrap()
        };
        assert!(help("record").starts_with("Record from a ROS 2 graph over DDS"), "{}", help("record"));
        assert!(help("play").starts_with("Publish over ROS 2's DDS"), "{}", help("play"));
        assert!(Cli::try_parse_from(["catbench", "play", "f.mcap", "--domain", "7"]).is_err(), "--ros2 is required");
    }
}
