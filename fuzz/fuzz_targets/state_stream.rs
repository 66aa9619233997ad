//! Fuzzes celgl's state model and toon math with a stream of GL state calls decoded from the
//! input (see ../stream.rs, shared with tests/props.rs). Run from the repository root:
//! `cargo +nightly fuzz run state_stream`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[allow(dead_code)]
mod stream {
    include!("../stream.rs");
}

fuzz_target!(|data: &[u8]| {
    stream::run_stream(data);
});
