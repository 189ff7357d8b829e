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
        let r = crate::Recorder::in_memory("celltwin-test", "framing").expect("recorder");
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
