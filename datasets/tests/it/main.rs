//! The one integration-test binary of this crate: every file here is a
//! module, so the suite is one link step (ripgrep's `tests/integration`).

mod log;
mod scenario;
mod sim;
