//! `catbench recover BROKEN -o FIXED`: rewrite a truncated, unfinished or
//! damaged log as a valid indexed file; print what was kept and lost.

use std::path::PathBuf;

use anyhow::{Result, bail};

use crate::cli::Global;

/// Arguments of `catbench recover`.
#[derive(clap::Args, Debug)]
pub struct RecoverArgs {
    /// The broken log (file or rosbag2 folder).
    pub broken: PathBuf,
    /// Where to write the recovered log (must differ from the input).
    #[arg(short, long, value_name = "FIXED")]
    pub output: PathBuf,
}

pub fn run(args: RecoverArgs, global: &Global) -> Result<()> {
    if args.output == args.broken || std::fs::canonicalize(&args.output).ok() == std::fs::canonicalize(&args.broken).ok() && args.output.exists() {
        bail!("{}: the output must not be the input", args.output.display());
    }
    let bar = crate::progress::spinner(global, "recovering");
    let report = record::recover::recover_with(&args.broken, &args.output, &mut |n| bar.set_position(n))?;
    bar.finish_and_clear();
    if !report.damage.is_clean() {
        tracing::warn!("{}: {}", args.broken.display(), report.damage.summary());
    }
    println!("{}: {}", args.output.display(), report.summary());
    println!("kept {}", report.kept);
    Ok(())
}
