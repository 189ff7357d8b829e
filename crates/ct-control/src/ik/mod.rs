//! Inverse kinematics: closed form for the KR16, damped least squares for any chain.

mod dls;
mod kr16;

pub use dls::{DlsConfig, DlsSolution, solve_dls};
pub use kr16::Kr16Ik;
