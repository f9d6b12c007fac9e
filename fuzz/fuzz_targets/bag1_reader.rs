//! cargo-fuzz target `bag1_reader`: see `catbench_fuzz::entries::bag1_reader`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    catbench_fuzz::entries::bag1_reader(data);
});
