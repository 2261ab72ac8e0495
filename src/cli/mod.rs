//! One module per subcommand: argument parsing and the glue from files to the library.
//! Errors here are `anyhow` with context; the library below speaks `thiserror`.

pub mod check_config;
pub mod eval;
pub mod probe;
pub mod replay;
pub mod run;
pub mod score_motion;
pub mod synth;
pub mod train;
