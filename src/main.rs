//! `catbench`: the command-line workbench for catenary-robot flights.
//!
//! This binary stays thin: it parses the command line (clap), sets up logging
//! and progress, and wires the library crates together. Each subcommand lives
//! in `src/cmd/<name>.rs` with its clap `Args` and a `run` function.

mod cli;
mod cmd;
mod config;
mod interrupt;
mod progress;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::main()
}
