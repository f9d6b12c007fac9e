//! cargo-fuzz target `reference_csv`: see `catbench_fuzz::entries::reference_csv`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    catbench_fuzz::entries::reference_csv(data);
});
