//! The AT decoder never panics.
#![no_main]

#[allow(dead_code)]
#[path = "../../src/link/at.rs"]
mod at;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    for cmd in at::decode_datagram(data).into_iter().flatten() {
        let text = cmd.1.encode(cmd.0);
        assert!(text.len() <= at::MAX_DATAGRAM || matches!(cmd.1, at::AtCommand::Config { .. } | at::AtCommand::ConfigIds { .. }));
    }
});
