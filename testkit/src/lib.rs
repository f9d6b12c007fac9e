//! Test-only generators, shared by the crates' tests and benchmarks as a
//! dev-dependency (`publish = false`), so that neither the generators nor
//! `rand` are in the normal dependencies of `replay` or `analysis`:
//!
//! - [`log`]: synthetic flight logs (a reference flown perfectly, seen by
//!   noisy mocap) written through record's `LogWriter`;
//! - [`collect`]: a sink that keeps every frame and skip, and whether it
//!   was finished;
//! - [`frames`]: synthetic replay frames with chosen errors, for the sinks.

pub mod collect;
pub mod frames;
pub mod log;
