//! Writing to standard output the way command-line tools do: a reader that closes the pipe
//! early (`celltwin … | head`) ends the output quietly, not with a panic.

use std::io::Write as _;

/// Prints `text` to stdout; a closed pipe is not an error.
pub fn print(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}
