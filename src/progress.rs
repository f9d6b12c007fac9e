//! Progress of long work (indicatif), shared by the commands: one flight's
//! bar, and the run of a flight under it that stops on Ctrl-C.

use std::ops::ControlFlow;
use std::path::Path;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use replay::{Flight, RunSummary, Sink};

use crate::cli::Global;

/// The progress bar of one flight (hidden when quiet).
pub fn flight_bar(global: &Global, log: &Path) -> ProgressBar {
    if global.quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(0);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {percent:>3}% {pos}/{len} messages, {elapsed}") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(log.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default());
    bar
}

/// A bar over `len` items of `what` (flights, seeds), hidden when quiet.
pub fn count_bar(global: &Global, len: u64, template: &str) -> ProgressBar {
    let bar = if global.quiet { ProgressBar::hidden() } else { ProgressBar::new(len) };
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Replay `flight` into `sinks` under `bar`; Ctrl-C stops the reading, and
/// what was read is replayed and every sink finished.
pub fn run_flight<S: Sink + ?Sized>(flight: &mut Flight, sinks: &mut S, bar: &ProgressBar) -> Result<RunSummary> {
    let summary = flight.run(sinks, &mut watch(bar));
    bar.finish_and_clear();
    let summary = summary?;
    warn_if_stopped(&summary);
    Ok(summary)
}

/// The replay's progress callback: `bar` follows it, and Ctrl-C stops it.
pub fn watch(bar: &ProgressBar) -> impl FnMut(u64, Option<u64>) -> ControlFlow<()> + '_ {
    crate::interrupt::watch();
    move |done: u64, total: Option<u64>| {
        if let Some(t) = total {
            bar.set_length(t);
        }
        bar.set_position(done);
        if crate::interrupt::interrupted() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    }
}

/// Say if Ctrl-C stopped the run.
pub fn warn_if_stopped(summary: &RunSummary) {
    if summary.stop.is_some() {
        tracing::warn!("interrupted: replayed {} frames before Ctrl-C", summary.frames);
    }
}

/// A message-count spinner on stderr, hidden with --quiet.
pub fn spinner(global: &Global, what: &str) -> ProgressBar {
    if global.quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new_spinner();
    bar.set_style(ProgressStyle::with_template("{spinner} {msg} {pos} messages ({per_sec})").unwrap_or_else(|_| ProgressStyle::default_spinner()));
    bar.set_message(what.to_string());
    bar
}
