//! Fuzz entry points of catbench, shared by the cargo-fuzz targets
//! (`fuzz_targets/*.rs`) and by the bounded CI run in the root test
//! `tests/it/reliability_fuzz.rs`, which includes `entries.rs` directly.

#[path = "entries.rs"]
pub mod entries;
