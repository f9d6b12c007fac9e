//! The one integration-test binary of this crate: every file here is a
//! module, so the suite is one link step (ripgrep's `tests/integration`).

mod covariance;
mod loaded;
mod mapping_control;
mod properties;
mod reference;
mod sampling;
mod tilt_limit;
