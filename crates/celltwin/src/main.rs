//! The `celltwin` binary: the command line lives in the library (`src/lib.rs`), which the fuzz
//! targets call too.

fn main() -> std::process::ExitCode {
    celltwin::main()
}
