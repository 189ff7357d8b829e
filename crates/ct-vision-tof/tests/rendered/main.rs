//! Tests on SR4000 frames rendered by ct-render from hand-built snapshots of the Meka cell.
//!
//! Each test prints its measured figures on lines starting with `ACCEPT` (see them with
//! `cargo test --release -p ct-vision-tof --test rendered -- --nocapture`).

mod depth;
mod fusion;
mod input;
mod marker;
mod scene;
