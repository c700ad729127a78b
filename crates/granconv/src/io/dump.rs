//! Particle snapshots as LAMMPS dump text, which OVITO, VMD, MDAnalysis and
//! ASE read: one frame per snapshot, z = 0 in a thin periodic z box, the
//! disk number of the initial state as the id, the pair collision count as
//! the timestep.

use crate::boundary::SideWalls;
use crate::engine::Simulation;
use std::io::Write;

pub fn write_frame(out: &mut impl Write, sim: &Simulation) -> std::io::Result<()> {
    let p = sim.params();
    let x_bounds = if p.sides == SideWalls::Periodic { "pp" } else { "ff" };
    writeln!(out, "ITEM: TIMESTEP\n{}", sim.counters().pair_collisions)?;
    writeln!(out, "ITEM: TIME\n{}", sim.time())?;
    writeln!(out, "ITEM: NUMBER OF ATOMS\n{}", sim.n())?;
    writeln!(out, "ITEM: BOX BOUNDS {x_bounds} ff pp\n0 {}\n0 {}\n-0.5 0.5", p.width, p.height)?;
    writeln!(out, "ITEM: ATOMS id type x y z vx vy vz radius")?;
    let mut rows: Vec<(u32, usize)> = (0..sim.n()).map(|i| (sim.disk_id(i), i)).collect();
    rows.sort_unstable();
    for (id, i) in rows {
        let s = sim.state_at(i, sim.time());
        writeln!(out, "{} 1 {} {} 0 {} {} 0 0.5", id + 1, s.x, s.y, s.vx, s.vy)?;
    }
    Ok(())
}
