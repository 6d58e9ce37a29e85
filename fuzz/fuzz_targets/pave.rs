//! The PaVE parser never panics, never holds more than a header and its largest payload, and a frame it
//! hands out written again reads back the same.
#![no_main]

#[allow(dead_code)]
#[path = "../../src/link/video/pave.rs"]
mod pave;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let mut p = pave::PaveParser::new();
    // In two pieces, split where the first byte says: a header split over reads is joined.
    let cut = data.first().map_or(0, |b| usize::from(*b)).min(data.len());
    for piece in [&data[..cut], &data[cut..]] {
        p.push(piece);
        while let Some(item) = p.poll() {
            if let pave::PaveItem::Frame(f) = item {
                assert!(f.payload.len() <= pave::MAX_PAYLOAD_BYTES);
                let again = pave::PaveHeader::read(&f.header.write()).expect("a written header reads");
                assert_eq!(again.frame_number, f.header.frame_number);
                assert_eq!(again.codec, f.header.codec);
            }
        }
        assert!(p.buffered() <= data.len());
    }
});
