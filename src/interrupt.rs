//! The one Ctrl-C / SIGTERM handler of every command, installed by
//! `cli::main` before any command runs. A command whose long work can stop
//! cleanly says so with [`watch`]; then the first signal sets the flag (the
//! replay loop stops reading, replays what it read and finishes every sink:
//! a table, an .rrd, an MCAP are complete files) and a second one exits at
//! once with code 130. Without `watch`, the first signal exits with 130, as
//! an unhandled SIGINT would.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

static INTERRUPT: OnceLock<Arc<AtomicBool>> = OnceLock::new();
/// Set by [`watch`]: the running command checks the flag.
static WATCHED: AtomicBool = AtomicBool::new(false);

/// The process-wide flag; the first call installs the handler.
pub fn flag() -> Arc<AtomicBool> {
    INTERRUPT
        .get_or_init(|| {
            let flag = Arc::new(AtomicBool::new(false));
            let handler_flag = flag.clone();
            let installed = ctrlc::try_set_handler(move || {
                if !WATCHED.load(Ordering::SeqCst) {
                    std::process::exit(130);
                }
                if handler_flag.swap(true, Ordering::SeqCst) {
                    eprintln!("catbench: interrupted twice: exiting without finishing the outputs");
                    std::process::exit(130);
                }
                eprintln!("catbench: interrupted: finishing the outputs (Ctrl-C again to quit at once)");
            });
            // Refused when the parent ignores SIGINT (a job started with `&` or
            // `nohup`): then nobody can interrupt us, and there is nothing to say.
            if let Err(err) = installed {
                tracing::debug!("no Ctrl-C handler: {err}");
            }
            flag
        })
        .clone()
}

/// Whether Ctrl-C (or SIGTERM) arrived.
pub fn interrupted() -> bool {
    INTERRUPT.get().is_some_and(|flag| flag.load(Ordering::Relaxed))
}

/// The running command checks [`interrupted`] and finishes its outputs on
/// the first signal; returns the flag (for a sink that watches it itself).
pub fn watch() -> Arc<AtomicBool> {
    WATCHED.store(true, Ordering::SeqCst);
    flag()
}
