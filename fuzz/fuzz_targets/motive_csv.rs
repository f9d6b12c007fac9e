//! cargo-fuzz target `motive_csv`: see `catbench_fuzz::entries::motive_csv`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    catbench_fuzz::entries::motive_csv(data);
});
