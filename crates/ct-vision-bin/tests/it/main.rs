//! Integration tests of the bin-picking perception front half on images rendered by
//! `ct-render` with the bin cell's DFD sensor. Each test prints its measured figures on
//! lines starting with `ACCEPT` (`cargo test --release -p ct-vision-bin --test it --
//! --nocapture`).

mod common;
mod dfd_accuracy;
mod dfd_calibration;
mod scene;
