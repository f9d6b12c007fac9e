//! The one integration-test binary of this crate: every file here is a
//! module, so the suite is one link step (ripgrep's `tests/integration`).

#[path = "support/cli.rs"]
mod cli_support;
#[path = "../../fuzz/src/entries.rs"]
mod entries;
mod reliability;
#[path = "../../replay/tests/it/rerun_support/mod.rs"]
mod rerun_support;
// `support/python.rs`, compiled once (the Rerun helpers include it too).
use rerun_support::python_support;

mod architecture;
mod interrupt_cli;
mod library_cli;
mod live_dds;
mod live_dds_bodies;
mod live_dds_peers;
mod live_dds_setpoints;
mod marker_python;
mod record_import;
mod regress_closed_loop;
mod reliability_bad_samples;
mod reliability_damage;
mod reliability_fuzz;
mod reliability_kill;
mod reliability_motive;
mod reliability_write_errors;
mod replay_cli;
mod replay_python;
mod replay_sim;
mod replay_stamps;
mod report_chromium;
mod report_dropouts;
mod rerun_cli;
mod shape_cli;
mod simulate_cli;
mod simulate_replay;
mod simulate_rerun;
mod time_order;
