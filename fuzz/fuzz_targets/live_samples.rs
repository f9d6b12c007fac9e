//! cargo-fuzz target `live_samples`: see `catbench_fuzz::entries::live_samples`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = catbench_fuzz::entries::live_samples(data);
});
