//! The one integration-test binary of this crate: every file here is a
//! module, so the suite is one link step (ripgrep's `tests/integration`).

mod closed_loop;
mod closed_loop_replay;
mod log;
mod scenario;
mod sim;
