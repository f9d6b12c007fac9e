//! cargo-fuzz target `cdr_decode`: see `catbench_fuzz::entries::cdr_decode`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    catbench_fuzz::entries::cdr_decode(data);
});
