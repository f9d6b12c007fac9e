//! `catbench shape`: the catenary between two points.

use crate::cli::Global;

/// Arguments of `catbench shape`.
#[derive(clap::Args, Debug)]
pub struct ShapeArgs {
    /// End A, metres, as X,Y,Z.
    #[arg(long)]
    pub a: String,
}

pub fn run(_args: ShapeArgs, _global: &Global) -> anyhow::Result<()> {
    anyhow::bail!("shape: not built yet")
}
