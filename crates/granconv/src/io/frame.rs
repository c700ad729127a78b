//! One snapshot of every disk, in the order of their initial numbers (ids),
//! as the snapshot writers ([`crate::io::dump`], [`crate::io::gsd`]) take
//! it: the writers need not know the engine's particle kind.

use crate::boundary::{HorizontalWall, SideWalls};
use crate::engine::{Dim, DiskState, ParticleKind, Simulation};

/// The disks' sizes, masses, species and spins (mixtures and rough disks).
#[derive(Clone, Debug, PartialEq)]
pub struct Grains {
    /// Species names; `species[k]` indexes them.
    pub names: Vec<String>,
    pub species: Vec<u32>,
    pub diameter: Vec<f64>,
    pub mass: Vec<f64>,
    /// Angular velocity ω as a 3-vector (a disk's is (0, 0, ω)) and moment
    /// of inertia I (rough particles only).
    pub spin: Option<(Vec<[f64; 3]>, Vec<f64>)>,
}

/// A snapshot.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub time: f64,
    pub pair_collisions: u64,
    pub width: f64,
    pub height: f64,
    pub periodic: bool,
    /// Whether y is periodic (no bottom or top wall).
    pub periodic_y: bool,
    /// The vibrating plate's height, when the base vibrates.
    pub plate_position: Option<f64>,
    /// Disk k is id k.
    pub disks: Vec<DiskState>,
    /// 3D: the box's depth D and whether z is periodic (None in 2D).
    pub depth: Option<(f64, bool)>,
    /// 3D: each sphere's (z, v_z), z in [0, D) (empty in 2D).
    pub depth_states: Vec<(f64, f64)>,
    /// None: one species of unit smooth disks.
    pub grains: Option<Grains>,
}

impl Frame {
    /// The simulation now; `names`: the species' names for a kind with
    /// per-disk data (None for the monodisperse kind).
    pub fn of<K: ParticleKind, D: Dim>(sim: &Simulation<K, D>, names: Option<&[String]>) -> Frame {
        let p = sim.params();
        let t = sim.time();
        let mut order: Vec<(u32, usize)> = (0..sim.n()).map(|i| (sim.disk_id(i), i)).collect();
        order.sort_unstable();
        let grains = names.map(|names| {
            let kind = sim.kind();
            Grains {
                names: names.to_vec(),
                species: order.iter().map(|&(_, i)| kind.species(i) as u32).collect(),
                diameter: order.iter().map(|&(_, i)| 2.0 * kind.radius(i)).collect(),
                mass: order.iter().map(|&(_, i)| kind.mass(i)).collect(),
                spin: kind.roughness().map(|_| {
                    (
                        order.iter().map(|&(_, i)| sim.spin_vector(i)).collect(),
                        order.iter().map(|&(_, i)| sim.moment_of_inertia(i)).collect(),
                    )
                }),
            }
        });
        Frame {
            time: t,
            pair_collisions: sim.counters().pair_collisions,
            width: p.width,
            height: p.height,
            periodic: p.sides == SideWalls::Periodic,
            periodic_y: p.periodic_y,
            plate_position: match p.bottom {
                HorizontalWall::Vibrating(plate) => Some(plate.position(t)),
                _ => None,
            },
            disks: order.iter().map(|&(_, i)| sim.state_at(i, t)).collect(),
            depth: p.depth.map(|d| (d.length, d.walls == SideWalls::Periodic)),
            depth_states: if D::THREE { order.iter().map(|&(_, i)| sim.depth_at(i, t)).collect() } else { Vec::new() },
            grains,
        }
    }
}
