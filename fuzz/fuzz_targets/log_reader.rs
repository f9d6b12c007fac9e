//! cargo-fuzz target `log_reader`: see `catbench_fuzz::entries::log_reader`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    catbench_fuzz::entries::log_reader(data);
});
