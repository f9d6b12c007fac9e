//! One module per subcommand: its clap arguments and its `run`. The
//! `*_args` modules are flag groups that several subcommands share; no
//! subcommand's module uses another's.

pub mod closed_loop;
pub mod completions;
pub mod dds_args;
pub mod demo;
pub mod import;
pub mod info;
pub mod load_args;
pub mod numbers;
pub mod play;
pub mod pose_args;
pub mod record;
pub mod recover;
pub mod regress;
pub mod replay;
pub mod rerun_args;
pub mod shape;
pub mod simulate;
pub mod source_args;
