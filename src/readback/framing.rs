//! The frames of an `.rrd` file walked before the SDK's decoder reads it: how many of its bytes the decoder
//! may be given.
//!
//! The file is a stream header (12 bytes: `RRF2`, the version, the options), then messages, each a 16-byte
//! header (kind, length, little-endian u64s) and its payload; an `End` message with a payload is followed by
//! a 32-byte stream footer, and another stream may follow. The decoder sets aside a message's declared
//! length before it knows the bytes are there: a damaged length (a flipped byte, 2^63) would end the process
//! (`capacity overflow`) or claim the machine's memory. A file cut inside a message (a crash while writing)
//! is read up to that message, as the decoder reads it anyway; so is one whose damaged length runs past
//! its end.

use std::io::{Read, Seek, SeekFrom};

/// The stream header's size and magic bytes (Rerun 0.36's `StreamHeader`).
const STREAM_HEADER_BYTES: u64 = 12;
const FOURCC: [u8; 4] = *b"RRF2";
/// A message header's size, and the largest kind it has (`BlueprintActivationCommand`).
const MESSAGE_HEADER_BYTES: u64 = 16;
const LAST_KIND: u64 = 3;
/// The stream footer after an `End` message with a payload.
const STREAM_FOOTER_BYTES: u64 = 32;

/// How many bytes from the start of `file` (of `size` bytes) frame whole messages: everything, unless a
/// message declares more bytes than follow it; then up to that message's header.
pub fn framed_len(file: &mut (impl Read + Seek), size: u64) -> std::io::Result<u64> {
    let mut pos = 0u64;
    let mut at = |pos: u64, buf: &mut [u8]| -> std::io::Result<()> {
        file.seek(SeekFrom::Start(pos))?;
        file.read_exact(buf)
    };
    loop {
        // A stream header; anything else (trailing bytes, another format) is the decoder's to judge.
        if size - pos < STREAM_HEADER_BYTES {
            return Ok(size);
        }
        let mut header = [0u8; STREAM_HEADER_BYTES as usize];
        at(pos, &mut header)?;
        if header[..4] != FOURCC {
            return Ok(size);
        }
        pos += STREAM_HEADER_BYTES;
        loop {
            if size - pos < MESSAGE_HEADER_BYTES {
                return Ok(size);
            }
            let mut m = [0u8; MESSAGE_HEADER_BYTES as usize];
            at(pos, &mut m)?;
            let kind = u64::from_le_bytes(m[..8].try_into().expect("8 bytes"));
            let len = u64::from_le_bytes(m[8..].try_into().expect("8 bytes"));
            if kind > LAST_KIND {
                // The decoder takes this for the start of another stream.
                break;
            }
            if len > size - pos - MESSAGE_HEADER_BYTES {
                return Ok(pos);
            }
            pos += MESSAGE_HEADER_BYTES + len;
            if kind == 0 {
                if len > 0 {
                    pos = (pos + STREAM_FOOTER_BYTES).min(size);
                }
                break;
            }
        }
    }
}

/// Checks one chunk's Arrow IPC stream (its payload unpacked) before Arrow reads it: every frame's metadata
/// (a verified flatbuffer) and the body it declares within the payload. Arrow sets aside a declared body
/// before reading it, so a damaged body length would otherwise end the process.
pub fn check_arrow_msg(a: &re_protos::log_msg::v1alpha1::ArrowMsg) -> Result<(), String> {
    use re_protos::common::v1alpha1::Compression;
    use rerun::external::re_log_encoding::external::lz4_flex;
    let unpacked;
    let data: &[u8] = match a.compression() {
        Compression::Lz4 => {
            // The size was bounded with the file's (`readback::layout`) before any chunk was read.
            let mut out = vec![0u8; a.uncompressed_size as usize];
            let n = lz4_flex::block::decompress_into(&a.payload, &mut out)
                .map_err(|e| format!("its LZ4 block does not unpack: {e}"))?;
            out.truncate(n);
            unpacked = out;
            &unpacked
        }
        _ => &a.payload,
    };
    check_arrow_ipc(data)
}

/// Walks an Arrow IPC stream's frames: `[0xFFFFFFFF] [metadata length] [metadata] [body]` (the marker absent
/// in the format before Arrow 0.15), ending at a zero length or the end of the bytes.
pub fn check_arrow_ipc(data: &[u8]) -> Result<(), String> {
    let mut pos = 0usize;
    let word = |at: usize| -> Option<u32> {
        data.get(at..at + 4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
    };
    while let Some(first) = word(pos) {
        pos += 4;
        let len = if first == 0xFFFF_FFFF {
            let Some(l) = word(pos) else {
                return Err("an Arrow frame is cut after its marker".into());
            };
            pos += 4;
            l
        } else {
            first
        };
        if len == 0 {
            return Ok(());
        }
        let len = len as usize;
        let Some(meta) = data.get(pos..pos.saturating_add(len)) else {
            return Err(format!(
                "an Arrow frame declares {len} bytes of metadata where {} remain",
                data.len() - pos
            ));
        };
        let message = rerun::external::arrow::ipc::root_as_message(meta)
            .map_err(|e| format!("an Arrow frame's metadata is damaged: {e}"))?;
        pos += len;
        let body = message.bodyLength();
        let left = data.len() - pos;
        if body < 0 || body as u64 > left as u64 {
            return Err(format!(
                "an Arrow frame declares a body of {body} bytes where {left} remain"
            ));
        }
        pos += body as usize;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(kind: u64, payload: &[u8]) -> Vec<u8> {
        let mut v = kind.to_le_bytes().to_vec();
        v.extend((payload.len() as u64).to_le_bytes());
        v.extend(payload);
        v
    }

    #[test]
    fn a_length_past_the_end_stops_the_bytes_before_its_message() {
        let mut file = b"RRF2\0\0\x24\0\x01\x02\0\0".to_vec();
        file.extend(message(1, &[7; 40]));
        let whole_first = file.len() as u64;
        file.extend(message(2, &[9; 100]));
        let n = file.len() as u64;
        assert_eq!(framed_len(&mut std::io::Cursor::new(&file), n).unwrap(), n);
        // Cut inside the second message: up to its header.
        let cut = &file[..file.len() - 30];
        let m = cut.len() as u64;
        assert_eq!(
            framed_len(&mut std::io::Cursor::new(cut), m).unwrap(),
            whole_first
        );
        // Its length damaged to 2^63: the same.
        let mut bad = file.clone();
        bad[whole_first as usize + 15] ^= 0x80;
        assert_eq!(
            framed_len(&mut std::io::Cursor::new(&bad), n).unwrap(),
            whole_first
        );
        // An End with a payload, its footer, and a second stream: all of it.
        let mut two = file.clone();
        two.extend(message(0, &[1; 8]));
        two.extend([0u8; 32]);
        two.extend(b"RRF2\0\0\x24\0\x01\x02\0\0");
        let second = two.len() as u64;
        two.extend(message(2, &[3; 10]));
        two.extend(message(2, &[3; 10]));
        let len = two.len();
        two[len - 10 - 8 + 7] = 0x40;
        let t = two.len() as u64;
        assert_eq!(
            framed_len(&mut std::io::Cursor::new(&two), t).unwrap(),
            second + 26
        );
    }
}
