//! The navdata parser never panics, and whatever it accepts re-encodes to a packet it accepts again with the
//! same content.
#![no_main]

#[allow(dead_code)]
#[path = "../../src/link/navdata.rs"]
mod navdata;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(nd) = navdata::parse(data) {
        let again = navdata::parse(&navdata::encode(&nd)).expect("a re-encoded packet parses");
        assert_eq!(again.sequence, nd.sequence);
        assert_eq!(again.state, nd.state);
        assert_eq!(again.unknown, nd.unknown);
    }
});
