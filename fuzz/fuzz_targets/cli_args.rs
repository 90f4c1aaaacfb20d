//! libFuzzer target: arbitrary bytes, split at NUL, as the arguments of `luz` through
//! `luz_fuzz::cli_args` (an `Err` is a usage error; a panic, abort or timeout is a finding).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = luz_fuzz::cli_args(data);
});
