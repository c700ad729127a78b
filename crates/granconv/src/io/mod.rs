//! Input and output: the config, the output folder and the files in it.

pub mod checkpoint;
pub mod config;
pub mod csv;
pub mod dump;
pub mod gsd;
pub mod npz;
pub mod output;
pub mod vti;
