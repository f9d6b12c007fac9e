//! The one Ctrl-C / SIGTERM / SIGHUP handler of every command, installed by
//! `cli::main` before any command runs. A command whose long work can stop
//! cleanly says so with [`watch`]; then the first signal sets the flag (the
//! replay loop stops reading, replays what it read and finishes every sink:
//! a table, an .rrd, an MCAP are complete files) and a second one exits at
//! once with code 130. Without `watch`, the first signal exits with 130, as
//! an unhandled SIGINT would.
//!
//! Invariant: a signal the parent ignores stays ignored, each on its own
//! (SIGHUP under `nohup`, SIGINT for a job a script started with `&`), and
//! the others are still handled: `nohup catbench replay … &` then `kill`
//! finishes the outputs. (ctrlc, used before, refused all three when one was
//! ignored, so such a job died on SIGTERM with its files unfinished.)

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};

static INTERRUPT: OnceLock<Arc<AtomicBool>> = OnceLock::new();
/// Set by [`watch`]: the running command checks the flag.
static WATCHED: AtomicBool = AtomicBool::new(false);

/// The signals that stop a command: Ctrl-C, `kill`, a closed terminal.
const STOP_SIGNALS: [libc::c_int; 3] = [SIGINT, SIGTERM, SIGHUP];

/// The process-wide flag; the first call installs the handler.
pub fn flag() -> Arc<AtomicBool> {
    INTERRUPT
        .get_or_init(|| {
            let flag = Arc::new(AtomicBool::new(false));
            install(flag.clone());
            flag
        })
        .clone()
}

/// Handle every stop signal the parent does not ignore, on a thread of
/// its own (signal-hook's self-pipe: nothing runs in the signal handler).
fn install(flag: Arc<AtomicBool>) {
    let handled: Vec<libc::c_int> = STOP_SIGNALS.into_iter().filter(|&s| !ignored(s)).collect();
    let signals = match signal_hook::iterator::Signals::new(&handled) {
        Ok(signals) => signals,
        Err(err) => return tracing::debug!("no Ctrl-C handler: {err}"),
    };
    let spawned = std::thread::Builder::new().name("signals".into()).spawn(move || {
        let mut signals = signals;
        for _ in signals.forever() {
            on_signal(&flag);
        }
    });
    if let Err(err) = spawned {
        tracing::debug!("no Ctrl-C handler thread: {err}");
    }
}

fn on_signal(flag: &AtomicBool) {
    if !WATCHED.load(Ordering::SeqCst) {
        std::process::exit(130);
    }
    if flag.swap(true, Ordering::SeqCst) {
        eprintln!("catbench: interrupted twice: exiting without finishing the outputs");
        std::process::exit(130);
    }
    eprintln!("catbench: interrupted: finishing the outputs (Ctrl-C again to quit at once)");
}

/// Whether `signal`'s disposition is "ignore" (inherited from the parent).
fn ignored(signal: libc::c_int) -> bool {
    // SAFETY: sigaction with a null new action only reads the current one
    // into `old`, a zeroed plain C struct.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Let a closed stdout end the process quietly (`catbench info LOG | head`),
/// as it ends `cat` or `grep`: the Rust runtime ignores SIGPIPE, so a
/// `println!` into a closed pipe would panic instead. Sockets are not
/// affected: std (and tokio through it) send with MSG_NOSIGNAL.
pub fn default_sigpipe() {
    // SAFETY: signal(2) with SIG_DFL, before any thread of ours is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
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
