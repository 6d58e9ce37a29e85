//! The AT decoder never panics, and whatever it accepts re-encodes to text that it reads back as the same
//! command with the same sequence number (the encoder's text is canonical).
#![no_main]

#[allow(dead_code)]
#[path = "../../src/link/at.rs"]
mod at;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    for (seq, cmd) in at::decode_datagram(data).into_iter().flatten() {
        let text = cmd.encode(seq);
        let again = at::decode_datagram(text.as_bytes());
        assert_eq!(again.len(), 1, "{text}");
        let (seq2, cmd2) = match &again[0] {
            Ok(c) => c.clone(),
            Err(e) => panic!("{text}: {e}"),
        };
        assert_eq!(seq2, seq);
        assert_eq!(cmd2.encode(seq), text);
    }
});
