//! Input and output: the config, the output folder and the files in it.

pub mod config;
pub mod output;
