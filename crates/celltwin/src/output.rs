//! Writing to standard output the way command-line tools do: a reader that closes the pipe
//! early (`celltwin … | head`) ends the output quietly, not with a panic.

use std::io::Write as _;

/// Writes `args` to stdout; when the reader has closed the pipe, the command has nothing left
/// to say: it exits quietly with status 0 (the files it writes are written before it prints).
pub fn write_stdout(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush())
        && e.kind() == std::io::ErrorKind::BrokenPipe
    {
        std::process::exit(0);
    }
}

/// `print!` that ends the command quietly on a closed pipe instead of panicking.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => { $crate::output::write_stdout(format_args!($($arg)*)) };
}

/// `println!` that ends the command quietly on a closed pipe instead of panicking.
#[macro_export]
macro_rules! outln {
    () => { $crate::output::write_stdout(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::output::write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
}
