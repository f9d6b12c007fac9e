//! The one integration-test binary of this crate: every file here is a
//! module, so the suite is one link step (ripgrep's `tests/integration`).

mod monte_carlo;
mod rerun_support;

mod replay_batches;
mod replay_run;
mod replay_synthetic;
mod rerun_live;
mod rerun_scene;
