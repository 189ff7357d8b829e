//! `celltwin … | head` closes the pipe before the command has printed everything: the
//! command ends quietly (status 0, nothing on stderr), as command-line tools do, instead of
//! panicking with "failed printing to stdout".

use std::io::Read as _;
use std::process::{Command, Stdio};

/// Runs `args`, reads one byte of its output and closes the pipe; returns the exit status and
/// what it wrote to stderr.
fn closed_after_one_byte(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_celltwin")).args(args).env("CELLTWIN_NO_CACHE", "1").stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("celltwin starts");
    let mut stdout = child.stdout.take().expect("stdout piped");
    let mut byte = [0u8; 1];
    stdout.read_exact(&mut byte).expect("celltwin prints something");
    drop(stdout);
    let out = child.wait_with_output().expect("celltwin ends");
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_closed_pipe_ends_the_command_quietly() {
    // Outputs of 0.6 and 1.6 MB: far more than a pipe holds, so the writes after the close
    // fail (a shorter output could fit in the pipe's buffer and never see the close).
    for args in [&["world", "worlds/kr16_stereo.toml", "--json"][..], &["world", "worlds/bin_picking.toml", "--json"]] {
        let (code, stderr) = closed_after_one_byte(args);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(code, Some(0), "{args:?}: {stderr}");
    }
}
