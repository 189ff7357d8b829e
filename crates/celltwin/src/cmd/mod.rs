//! One module per subcommand.

pub mod experiment;
pub mod run;
pub mod vision;
pub mod world;
