//! A walk over an `.rrd` file's framing before Rerun's decoder reads it: every message header
//! claims a payload length, and the decoder allocates that length before it reads a byte of
//! it, so a corrupt or hostile header (found by `fuzz/`: 7·10¹⁸ bytes) aborts the process on
//! allocation. The walk follows the decoder's states (stream header, message headers and
//! payloads, the footer after an end-of-stream message, a further stream) with seeks only,
//! and refuses a payload longer than what is left of the file; it reports nothing else
//! (whatever else is wrong, the decoder says).

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use re_log_encoding::{Decodable, MessageHeader, MessageKind, StreamFooter, StreamHeader};

/// Where the walk is: what the next bytes should be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Expect {
    Stream,
    Message,
    Footer,
}

/// Checks that no message header in the file at `path` claims more bytes than the file has
/// after it. `Err` names the byte offset of the header and both lengths.
pub fn check_payload_lengths(path: &Path) -> Result<(), String> {
    let mut file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let size = file.metadata().map_err(|e| e.to_string())?.len();
    let mut reader = std::io::BufReader::new(&mut file);
    walk(&mut reader, size)
}

fn walk(reader: &mut (impl Read + Seek), size: u64) -> Result<(), String> {
    let (mut pos, mut expect) = (0u64, Expect::Stream);
    let mut buf = [0u8; 32];
    loop {
        match expect {
            Expect::Stream => {
                let n = StreamHeader::ENCODED_SIZE_BYTES;
                if !take(reader, size, pos, &mut buf[..n])? {
                    return Ok(());
                }
                if StreamHeader::from_rrd_bytes(&buf[..n]).and_then(|h| h.to_version_and_options()).is_err() {
                    // Not a stream: the decoder refuses the file (at its start) or stops at
                    // trailing bytes (after a stream).
                    return Ok(());
                }
                pos += n as u64;
                expect = Expect::Message;
            }
            Expect::Message => {
                let n = MessageHeader::ENCODED_SIZE_BYTES;
                if !take(reader, size, pos, &mut buf[..n])? {
                    return Ok(());
                }
                let Ok(header) = MessageHeader::from_rrd_bytes(&buf[..n]) else {
                    // The decoder takes this for the start of a concatenated stream.
                    expect = Expect::Stream;
                    continue;
                };
                let left = size - pos - n as u64;
                if header.len > left {
                    return Err(format!(
                        "the message header at byte {pos} claims a payload of {} bytes, and only {left} bytes follow it (corrupt or cut short)",
                        header.len
                    ));
                }
                if header.kind == MessageKind::ArrowMsg {
                    // Bounded by the file's size, checked above.
                    let mut payload = vec![0u8; header.len as usize];
                    reader.seek(SeekFrom::Start(pos + n as u64)).map_err(|e| e.to_string())?;
                    reader.read_exact(&mut payload).map_err(|e| e.to_string())?;
                    check_arrow_msg(&payload).map_err(|m| format!("the message at byte {pos}: {m}"))?;
                }
                pos += n as u64 + header.len;
                if header.kind == MessageKind::End {
                    expect = Expect::Footer;
                }
            }
            Expect::Footer => {
                let n = StreamFooter::ENCODED_SIZE_BYTES;
                if take(reader, size, pos, &mut buf[..n])? && StreamFooter::from_rrd_bytes(&buf[..n]).is_ok() {
                    pos += n as u64;
                }
                expect = Expect::Stream;
            }
        }
    }
}

/// Checks one `ArrowMsg` payload (protobuf: compression = field 2, uncompressed size = 3,
/// Arrow IPC bytes = 5) the way it will be decoded: an LZ4 block cannot expand more than 255
/// times, and no Arrow IPC message in it may declare more metadata or body bytes than follow
/// it (arrow-ipc allocates the declared body before reading it; found by `fuzz/`: 8.4·10¹⁸
/// bytes). A payload that does not parse is left to the decoder to refuse.
fn check_arrow_msg(message: &[u8]) -> Result<(), String> {
    const LZ4: u64 = 2;
    let Some((compression, uncompressed_size, payload)) = arrow_msg_fields(message) else { return Ok(()) };
    if compression != LZ4 {
        return walk_ipc(payload);
    }
    let most = (payload.len() as u64).saturating_mul(255).saturating_add(255);
    if uncompressed_size > most {
        return Err(format!("an Arrow chunk declares {uncompressed_size} bytes uncompressed from {} LZ4 bytes (LZ4 expands at most 255 times)", payload.len()));
    }
    let mut data = vec![0u8; uncompressed_size as usize];
    match re_log_encoding::external::lz4_flex::block::decompress_into(payload, &mut data) {
        Ok(_) => walk_ipc(&data),
        Err(_) => Ok(()),
    }
}

/// The compression, uncompressed size and payload fields of a protobuf `ArrowMsg`, or `None`
/// when it does not parse.
fn arrow_msg_fields(b: &[u8]) -> Option<(u64, u64, &[u8])> {
    fn varint(b: &[u8], i: &mut usize) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let byte = *b.get(*i)?;
            *i += 1;
            v |= u64::from(byte & 0x7f) << shift;
            if byte & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }
    let (mut compression, mut size, mut payload, mut i) = (0u64, 0u64, &b[..0], 0usize);
    while i < b.len() {
        let key = varint(b, &mut i)?;
        match key & 7 {
            0 => {
                let v = varint(b, &mut i)?;
                match key >> 3 {
                    2 => compression = v,
                    3 => size = v,
                    _ => {}
                }
            }
            1 => i = i.checked_add(8)?,
            2 => {
                let n = usize::try_from(varint(b, &mut i)?).ok()?;
                let end = i.checked_add(n)?;
                let field = b.get(i..end)?;
                if key >> 3 == 5 {
                    payload = field;
                }
                i = end;
            }
            5 => i = i.checked_add(4)?,
            _ => return None,
        }
    }
    (i == b.len()).then_some((compression, size, payload))
}

/// Walks an Arrow IPC stream's messages (continuation marker, metadata length, flatbuffer
/// metadata, body) and refuses a declared length longer than what follows.
fn walk_ipc(d: &[u8]) -> Result<(), String> {
    let word = |i: usize| d.get(i..i.checked_add(4)?).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]));
    let mut i = 0usize;
    loop {
        let Some(mut w) = word(i) else { return Ok(()) };
        i += 4;
        if w == u32::MAX {
            let Some(next) = word(i) else { return Ok(()) };
            w = next;
            i += 4;
        }
        if w == 0 {
            return Ok(());
        }
        let (meta_len, left) = (w as usize, d.len() - i);
        if meta_len > left {
            return Err(format!("an Arrow IPC message declares {meta_len} bytes of metadata, and only {left} bytes follow"));
        }
        let meta = &d[i..i + meta_len];
        i += meta_len;
        let Ok(message) = re_log_types::external::arrow::ipc::root_as_message(meta) else { return Ok(()) };
        let (body, left) = (message.bodyLength(), d.len() - i);
        if body < 0 || body as u64 > left as u64 {
            return Err(format!("an Arrow IPC message declares a body of {body} bytes, and only {left} bytes follow it"));
        }
        i += body as usize;
    }
}

/// Reads `buf.len()` bytes at `at` into `buf`; `false` when the file has fewer left.
fn take(reader: &mut (impl Read + Seek), size: u64, at: u64, buf: &mut [u8]) -> Result<bool, String> {
    if size.saturating_sub(at) < buf.len() as u64 {
        return Ok(false);
    }
    reader.seek(SeekFrom::Start(at)).map_err(|e| e.to_string())?;
    reader.read_exact(buf).map_err(|e| e.to_string())?;
    Ok(true)
}

/// Runs one step of Rerun's decoding (`f`), turning a panic inside it into an error: the
/// decoder and the Arrow IPC reader beneath it assert on some corrupt payloads (found by
/// `fuzz/`: an Arrow buffer sliced past its end) instead of returning an error.
/// The panic hook is silenced for the step (the panic's message goes into the error instead
/// of onto stderr) and put back after it.
pub(crate) fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(hook);
    result.map_err(|payload| {
        let what = payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned()).unwrap_or_else(|| "no message".to_string());
        format!("Rerun's decoder failed on it ({what})")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recording() -> Vec<u8> {
        let mut r = crate::Recorder::in_memory("celltwin-test", "framing").expect("recorder");
        r.set_time(0.0);
        r.log_scalar("score", 1.0).expect("log");
        r.log_text("log", "hello").expect("log");
        let storage = r.finish().expect("finish").expect("memory");
        crate::rrd_bytes(&[storage]).expect("bytes")
    }

    #[test]
    fn a_recording_of_ours_walks_clean_alone_and_concatenated() {
        let one = recording();
        assert_eq!(walk(&mut std::io::Cursor::new(&one), one.len() as u64), Ok(()));
        let two = [one.clone(), one].concat();
        assert_eq!(walk(&mut std::io::Cursor::new(&two), two.len() as u64), Ok(()));
    }

    #[test]
    fn an_arrow_chunk_lz4_cannot_have_made_or_one_that_does_not_parse() {
        // An ArrowMsg (field 2 = LZ4, field 3 = 2^35 - 1 bytes, field 5 = one byte).
        let lz4 = [0x10, 2, 0x18, 0xff, 0xff, 0xff, 0xff, 0x7f, 0x2a, 1, 0];
        assert!(check_arrow_msg(&lz4).expect_err("impossible size").contains("at most 255 times"));
        // Not protobuf: left to the decoder.
        assert_eq!(check_arrow_msg(&[0xff]), Ok(()));
        // An IPC stream whose first message declares more metadata than follows.
        let mut ipc = u32::MAX.to_le_bytes().to_vec();
        ipc.extend(1000u32.to_le_bytes());
        assert!(walk_ipc(&ipc).expect_err("metadata").contains("1000 bytes of metadata"));
        assert_eq!(walk_ipc(&[0xff, 0xff, 0xff, 0xff, 0, 0, 0, 0]), Ok(()), "end of stream");
    }

    #[test]
    fn a_panic_in_a_decoding_step_is_an_error_with_its_message() {
        assert_eq!(guarded(|| 7), Ok(7));
        let e = guarded(|| -> u8 { panic!("offset 9 past the end") }).expect_err("panicked");
        assert!(e.contains("offset 9 past the end"), "{e}");
        assert_eq!(guarded(|| 8), Ok(8), "the hook is back and steps go on");
    }

    #[test]
    fn a_header_claiming_more_than_the_file_holds_is_refused_with_its_offset() {
        let mut bytes = recording();
        // The first message header follows the 12-byte stream header: its length field is
        // its second u64.
        let at = StreamHeader::ENCODED_SIZE_BYTES + 8;
        bytes[at..at + 8].copy_from_slice(&7_306_087_035_213_712_205u64.to_le_bytes());
        let e = walk(&mut std::io::Cursor::new(&bytes), bytes.len() as u64).expect_err("huge payload");
        assert!(e.contains("at byte 12") && e.contains("7306087035213712205"), "{e}");
        // Cut short: a payload that runs past the end.
        let good = recording();
        let cut = &good[..good.len() / 2];
        let e = walk(&mut std::io::Cursor::new(cut), cut.len() as u64);
        assert!(e.is_err(), "a file cut in the middle of a message: {e:?}");
    }
}
