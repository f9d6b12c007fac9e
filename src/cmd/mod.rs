//! One module per subcommand: its clap arguments and its `run`.

pub mod shape;
pub mod completions;
pub mod demo;
pub mod load_args;
pub mod pose_args;
pub mod simulate;
pub mod rerun_args;
pub mod info;
pub mod recover;
pub mod import;
pub mod replay;
pub mod regress;
