//! The one integration-test binary of this crate: every file here is a
//! module, so the suite is one link step (ripgrep's `tests/integration`).

mod common;
#[path = "../../../tests/it/support/python.rs"]
mod python_support;
#[path = "common/ros1.rs"]
mod ros1_bags;

mod clients;
mod damage;
mod kill;
mod queue;
mod roundtrip;
mod write_errors;
