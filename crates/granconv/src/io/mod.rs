//! Input and output: the config, the output folder and the files in it.

pub mod checkpoint;
pub mod config;
pub mod csv;
pub mod dump;
pub mod frame;
pub mod gsd;
pub mod npz;
pub mod output;
pub mod vti;

/// 300 disks on a sine plate (A = 0.1, f = 0.7): the snapshot writers'
/// tests of the plate position.
#[cfg(test)]
pub(crate) fn vibrating_test_sim() -> crate::engine::Simulation {
    let sets = ["walls.bottom=vibrating".to_string(), "walls.amplitude=0.1".into(), "walls.frequency=0.7".into()];
    let config = crate::Config::from_toml("[system]\nn = 300\n", "t", &sets).unwrap();
    crate::engine::Simulation::new(config.resolve().params).unwrap()
}
