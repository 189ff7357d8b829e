//! One module per subcommand.

pub mod bench;
pub mod compare;
pub mod experiment;
pub mod export;
pub mod inspect;
pub mod pipeline;
pub mod merge;
pub mod render;
pub mod run;
pub mod vision;
pub mod world;
