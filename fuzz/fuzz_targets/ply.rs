//! libFuzzer target: arbitrary bytes through `luz_fuzz::ply` (an `Err` is a rejected input;
//! a panic, abort, timeout or out-of-memory is a finding).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = luz_fuzz::ply(data);
});
