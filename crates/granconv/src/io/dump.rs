//! Particle snapshots as LAMMPS dump text, which OVITO, VMD, MDAnalysis and
//! ASE read: one frame per snapshot, z = 0 in a thin periodic z box for
//! disks (z and v_z in the box [0, D) for spheres), the
//! disk number of the initial state as the id, the pair collision count as
//! the timestep.

use crate::engine::{Dim, ParticleKind, Simulation};
use crate::io::frame::Frame;
use crate::run::InitialState;
use std::io::Write;

/// One frame of a monodisperse simulation with every bit of the numbers
/// (Rust's shortest round-trip form).
pub fn write_frame<K: ParticleKind, D: Dim>(out: &mut impl Write, sim: &Simulation<K, D>) -> std::io::Result<()> {
    write(out, &Frame::of(sim, None), false)
}

/// One frame; `single`: the numbers in single precision (shorter files).
/// A mixture's frame has each disk's species as its type (1, 2, … in the
/// order of `[[species]]`), its radius and a `mass` column; rough disks
/// also `omegaz`, the angular velocity (OVITO: Angular Velocity.Z), rough
/// spheres `omegax omegay omegaz`.
pub fn write(out: &mut impl Write, frame: &Frame, single: bool) -> std::io::Result<()> {
    let x_bounds = if frame.periodic { "pp" } else { "ff" };
    let y_bounds = if frame.periodic_y { "pp" } else { "ff" };
    writeln!(out, "ITEM: TIMESTEP\n{}", frame.pair_collisions)?;
    writeln!(out, "ITEM: TIME\n{}", frame.time)?;
    if let Some(y) = frame.plate_position {
        // the plate's height y_p (OVITO and granconv's reader skip the section)
        writeln!(out, "ITEM: PLATE POSITION\n{y}")?;
    }
    writeln!(out, "ITEM: NUMBER OF ATOMS\n{}", frame.disks.len())?;
    match frame.depth {
        // disks: z = 0 in a thin periodic z box
        None => {
            writeln!(out, "ITEM: BOX BOUNDS {x_bounds} {y_bounds} pp\n0 {}\n0 {}\n-0.5 0.5", frame.width, frame.height)?
        }
        Some((d, periodic)) => {
            let z_bounds = if periodic { "pp" } else { "ff" };
            writeln!(
                out,
                "ITEM: BOX BOUNDS {x_bounds} {y_bounds} {z_bounds}\n0 {}\n0 {}\n0 {d}",
                frame.width, frame.height
            )?
        }
    }
    // each particle's z and v_z: the literal 0 for disks, the numbers in 3D
    let depth = |id: usize| -> (String, String) {
        match frame.depth_states.get(id) {
            None => ("0".into(), "0".into()),
            Some(&(z, vz)) if single => ((z as f32).to_string(), (vz as f32).to_string()),
            Some(&(z, vz)) => (z.to_string(), vz.to_string()),
        }
    };
    match &frame.grains {
        None => {
            writeln!(out, "ITEM: ATOMS id type x y z vx vy vz radius")?;
            for (id, s) in frame.disks.iter().enumerate() {
                let (z, vz) = depth(id);
                if single {
                    writeln!(
                        out,
                        "{} 1 {} {} {z} {} {} {vz} 0.5",
                        id + 1,
                        s.x as f32,
                        s.y as f32,
                        s.vx as f32,
                        s.vy as f32
                    )?;
                } else {
                    writeln!(out, "{} 1 {} {} {z} {} {} {vz} 0.5", id + 1, s.x, s.y, s.vx, s.vy)?;
                }
            }
        }
        Some(g) => {
            // a disk's spin about z; a sphere's 3-vector
            let three = frame.depth.is_some();
            let spin = match (&g.spin, three) {
                (None, _) => "",
                (Some(_), false) => " omegaz",
                (Some(_), true) => " omegax omegay omegaz",
            };
            writeln!(out, "ITEM: ATOMS id type x y z vx vy vz radius mass{spin}")?;
            for (id, s) in frame.disks.iter().enumerate() {
                let (ty, r, m) = (g.species[id] + 1, 0.5 * g.diameter[id], g.mass[id]);
                let (z, vz) = depth(id);
                if single {
                    write!(
                        out,
                        "{} {ty} {} {} {z} {} {} {vz} {} {}",
                        id + 1,
                        s.x as f32,
                        s.y as f32,
                        s.vx as f32,
                        s.vy as f32,
                        r as f32,
                        m as f32
                    )?;
                } else {
                    write!(out, "{} {ty} {} {} {z} {} {} {vz} {r} {m}", id + 1, s.x, s.y, s.vx, s.vy)?;
                }
                match &g.spin {
                    Some((w, _)) if three && single => {
                        writeln!(out, " {} {} {}", w[id][0] as f32, w[id][1] as f32, w[id][2] as f32)?
                    }
                    Some((w, _)) if three => writeln!(out, " {} {} {}", w[id][0], w[id][1], w[id][2])?,
                    Some((w, _)) if single => writeln!(out, " {}", w[id][2] as f32)?,
                    Some((w, _)) => writeln!(out, " {}", w[id][2])?,
                    None => writeln!(out)?,
                }
            }
        }
    }
    Ok(())
}

/// Positions and velocities read from a GSD file (`io::gsd::read_frame`) or a LAMMPS file, in the order of the
/// atoms' ids: a dump (granconv's own `snapshots.lammpstrj`, or any dump
/// with `x y` and `vx vy` columns; `frame` counts from 0, the last frame
/// when None) or a data file (`Atoms` with `id type x y z`, and
/// `Velocities` with `id vx vy vz`; no velocities: at rest): the x-y part
/// ([`read_initial`] has z and v_z too).
pub fn read_lammps(path: &std::path::Path, frame: Option<usize>) -> Result<Vec<crate::engine::DiskState>, String> {
    read_initial(path, frame).map(|s| s.disks)
}

/// Positions and velocities with z and v_z (zero where a dump has no `z`
/// or `vz` column), as [`read_lammps`] reads them: what a run starts from
/// (a 2D run refuses a state with z or v_z not zero).
pub fn read_initial(path: &std::path::Path, frame: Option<usize>) -> Result<InitialState, String> {
    if std::fs::read(path).is_ok_and(|b| b.len() >= 8 && b[..8] == 0x65DF_65DF_65DF_65DFu64.to_le_bytes()) {
        return crate::io::gsd::read_frame(path, frame);
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let bad = |line: usize, what: &str| format!("{}:{line}: {what}", path.display());
    if text.contains("ITEM: ATOMS") {
        read_dump(&text, frame).map_err(|(line, what)| bad(line, &what))
    } else {
        read_data(&text).map_err(|(line, what)| bad(line, &what))
    }
}

type ReadError = (usize, String);

/// The frame to read of a file with `count` frames: `frame`, or the last.
pub(crate) fn pick_frame(frame: Option<usize>, count: usize) -> Result<usize, String> {
    match frame {
        Some(f) if f < count => Ok(f),
        Some(f) => Err(format!("frame {f} asked for, the file has {count} frames (0 to {})", count.saturating_sub(1))),
        None if count > 0 => Ok(count - 1),
        None => Err("the file has no frame".into()),
    }
}

fn number(s: &str, line: usize) -> Result<f64, ReadError> {
    s.parse::<f64>().map_err(|_| (line, format!("`{s}` is not a number")))
}

/// One atom read: its id, x-y state, (z, v_z) and spin (zero when the
/// file has none).
type Row = (i64, crate::engine::DiskState, (f64, f64), [f64; 3]);

fn read_dump(text: &str, frame: Option<usize>) -> Result<InitialState, ReadError> {
    let lines: Vec<&str> = text.lines().collect();
    let starts: Vec<usize> =
        lines.iter().enumerate().filter(|(_, l)| l.starts_with("ITEM: TIMESTEP")).map(|(k, _)| k).collect();
    let pick = pick_frame(frame, starts.len()).map_err(|m| (1, m))?;
    let end = starts.get(pick + 1).copied().unwrap_or(lines.len());
    let mut k = starts[pick];
    let mut n = None;
    while k < end {
        let line = lines[k];
        if line.starts_with("ITEM: NUMBER OF ATOMS") {
            n = Some(
                lines
                    .get(k + 1)
                    .and_then(|l| l.trim().parse::<usize>().ok())
                    .ok_or((k + 2, "expected the number of atoms".to_string()))?,
            );
        }
        if let Some(columns) = line.strip_prefix("ITEM: ATOMS") {
            let names: Vec<&str> = columns.split_whitespace().collect();
            let col = |name: &str| names.iter().position(|c| *c == name).ok_or((k + 1, format!("no `{name}` column")));
            let (id, x, y, vx, vy) = (col("id")?, col("x")?, col("y")?, col("vx")?, col("vy")?);
            let (z, vz) = (col("z").ok(), col("vz").ok());
            // spins: `omegaz` alone (a disk's), or all three (a sphere's)
            let (wx, wy, wz) = (col("omegax").ok(), col("omegay").ok(), col("omegaz").ok());
            if (wx.is_some() || wy.is_some()) && (wx.is_none() || wy.is_none() || wz.is_none()) {
                return Err((k + 1, "a spin needs `omegax omegay omegaz` together (or `omegaz` alone)".into()));
            }
            // Some(scalar) when the atoms have spin columns
            let spins = wz.map(|_| wx.is_none());
            let n = n.ok_or((k + 1, "no `ITEM: NUMBER OF ATOMS` before the atoms".to_string()))?;
            let mut rows = Vec::with_capacity(n);
            for j in 0..n {
                let at = k + 1 + j;
                let fields: Vec<&str> = lines
                    .get(at)
                    .ok_or((at, format!("the frame ends after {j} of {n} atoms")))?
                    .split_whitespace()
                    .collect();
                let get = |c: usize| {
                    fields
                        .get(c)
                        .ok_or((at + 1, format!("expected {} columns", names.len())))
                        .and_then(|s| number(s, at + 1))
                };
                let or_zero = |c: Option<usize>| c.map(get).transpose().map(|v| v.unwrap_or(0.0));
                let depth = (or_zero(z)?, or_zero(vz)?);
                let spin = [or_zero(wx)?, or_zero(wy)?, or_zero(wz)?];
                rows.push((
                    get(id)? as i64,
                    crate::engine::DiskState { x: get(x)?, y: get(y)?, vx: get(vx)?, vy: get(vy)? },
                    depth,
                    spin,
                ));
            }
            return by_id(rows, k + 2, spins);
        }
        k += 1;
    }
    Err((starts[pick] + 1, "the frame has no `ITEM: ATOMS` section".into()))
}

fn read_data(text: &str) -> Result<InitialState, ReadError> {
    let lines: Vec<&str> = text.lines().collect();
    let n = lines
        .iter()
        .find_map(|l| {
            l.split_whitespace()
                .collect::<Vec<_>>()
                .as_slice()
                .first()
                .filter(|_| l.trim_end().ends_with(" atoms"))
                .and_then(|v| v.parse::<usize>().ok())
        })
        .ok_or((1, "not a LAMMPS dump (`ITEM: ATOMS`) or data file (`N atoms`)".to_string()))?;
    // the n numbered lines after a section's title (blank lines and comments skipped)
    let section = |title: &str| -> Option<Vec<(usize, Vec<&str>)>> {
        let at = lines.iter().position(|l| l.split('#').next().unwrap_or("").trim() == title)?;
        Some(
            lines[at + 1..]
                .iter()
                .enumerate()
                .map(|(j, l)| (at + 2 + j, l.split('#').next().unwrap_or("").split_whitespace().collect::<Vec<_>>()))
                .filter(|(_, f)| !f.is_empty())
                .take(n)
                .collect(),
        )
    };
    let atoms = section("Atoms").ok_or((1, "no `Atoms` section".to_string()))?;
    if atoms.len() < n {
        return Err((lines.len(), format!("`Atoms` has {} of {n} lines", atoms.len())));
    }
    let mut velocity = std::collections::HashMap::new();
    for (line, f) in section("Velocities").unwrap_or_default() {
        if f.len() < 3 {
            return Err((line, "expected `id vx vy vz`".into()));
        }
        let vz = f.get(3).map(|v| number(v, line)).transpose()?.unwrap_or(0.0);
        velocity.insert(number(f[0], line)? as i64, (number(f[1], line)?, number(f[2], line)?, vz));
    }
    let mut rows = Vec::with_capacity(n);
    for (line, f) in atoms {
        if f.len() < 4 {
            return Err((line, "expected `id type x y z` (atom style atomic)".into()));
        }
        let id = number(f[0], line)? as i64;
        let (vx, vy, vz) = velocity.get(&id).copied().unwrap_or((0.0, 0.0, 0.0));
        let z = f.get(4).map(|v| number(v, line)).transpose()?.unwrap_or(0.0);
        let state = crate::engine::DiskState { x: number(f[2], line)?, y: number(f[3], line)?, vx, vy };
        rows.push((id, state, (z, vz), [0.0; 3]));
    }
    by_id(rows, 1, None)
}

/// The rows in the order of their ids; `spins` is Some(scalar) when the
/// file gave spins (`omegaz` alone when scalar).
fn by_id(mut rows: Vec<Row>, line: usize, spins: Option<bool>) -> Result<InitialState, ReadError> {
    rows.sort_by_key(|r| r.0);
    if let Some(w) = rows.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err((line, format!("atom id {} appears twice", w[0].0)));
    }
    let spins = spins.map(|scalar| crate::run::GivenSpins { omega: rows.iter().map(|r| r.3).collect(), scalar });
    Ok(InitialState {
        depth: rows.iter().map(|r| r.2).collect(),
        disks: rows.into_iter().map(|r| r.1).collect(),
        spins,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vibrating_base_puts_the_plate_position_in_each_frame_and_frames_still_read_back() {
        let mut sim = crate::io::vibrating_test_sim();
        sim.run(crate::engine::Stop::PairCollisions(5_000), &mut ()).unwrap();
        let mut text = Vec::new();
        write_frame(&mut text, &sim).unwrap();
        let text = String::from_utf8(text).unwrap();
        let y = sim.params().bottom.displacement(sim.time());
        assert!(text.contains(&format!("ITEM: PLATE POSITION\n{y}\n")), "{}", &text[..200]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.lammpstrj");
        std::fs::write(&path, &text).unwrap();
        let back = read_lammps(&path, None).unwrap();
        assert_eq!(back[7].x.to_bits(), sim.disk_states()[7].x.to_bits());
    }

    #[test]
    fn a_snapshot_frame_reads_back_bit_for_bit() {
        let config = crate::Config::from_toml("[system]\nn = 300\n[walls]\nsides = \"periodic\"\n", "t", &[]).unwrap();
        let mut sim = Simulation::new(config.resolve().params).unwrap();
        sim.run(crate::engine::Stop::PairCollisions(20_000), &mut ()).unwrap();
        let mut text = Vec::new();
        write_frame(&mut text, &sim).unwrap();
        sim.run(crate::engine::Stop::PairCollisions(40_000), &mut ()).unwrap();
        write_frame(&mut text, &sim).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.lammpstrj");
        std::fs::write(&path, &text).unwrap();
        let last = read_lammps(&path, None).unwrap();
        let bits = |v: &[crate::engine::DiskState]| {
            v.iter().map(|s| [s.x, s.y, s.vx, s.vy].map(f64::to_bits)).collect::<Vec<_>>()
        };
        assert_eq!(bits(&last), bits(&sim.disk_states()));
        assert_eq!(read_lammps(&path, Some(1)).unwrap().len(), 300);
        let e = read_lammps(&path, Some(2)).unwrap_err();
        assert!(e.contains("frame 2 asked for, the file has 2 frames"), "{e}");
    }

    #[test]
    fn a_data_file_written_from_a_state_reads_back_bit_for_bit() {
        let config = crate::Config::from_toml("[system]\nn = 200\n", "t", &[]).unwrap();
        let mut sim = Simulation::new(config.resolve().params).unwrap();
        sim.run(crate::engine::Stop::PairCollisions(10_000), &mut ()).unwrap();
        let states = sim.disk_states();
        let p = sim.params();
        let mut text = format!(
            "granconv state\n\n{} atoms\n1 atom types\n\n0 {} xlo xhi\n0 {} ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # atomic\n\n",
            states.len(),
            p.width,
            p.height
        );
        // ids in reverse order: the reader sorts them
        for (k, s) in states.iter().enumerate().rev() {
            text.push_str(&format!("{} 1 {} {} 0\n", k + 1, s.x, s.y));
        }
        text.push_str("\nVelocities\n\n");
        for (k, s) in states.iter().enumerate() {
            text.push_str(&format!("{} {} {} 0\n", k + 1, s.vx, s.vy));
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("state.data");
        std::fs::write(&path, text).unwrap();
        let back = read_lammps(&path, None).unwrap();
        let bits = |v: &[crate::engine::DiskState]| {
            v.iter().map(|s| [s.x, s.y, s.vx, s.vy].map(f64::to_bits)).collect::<Vec<_>>()
        };
        assert_eq!(bits(&back), bits(&states));
    }

    #[test]
    fn single_precision_frames_hold_floats() {
        let config = crate::Config::from_toml("[system]\nn = 100\n", "t", &[]).unwrap();
        let sim = Simulation::new(config.resolve().params).unwrap();
        let mut text = Vec::new();
        write(&mut text, &Frame::of(&sim, None), true).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.lammpstrj");
        std::fs::write(&path, &text).unwrap();
        let single = read_lammps(&path, None).unwrap();
        for (s, t) in single.iter().zip(sim.disk_states()) {
            assert_eq!(s.x as f32, t.x as f32, "the single-precision value, read back exactly");
            assert_eq!(s.vy as f32, t.vy as f32);
            assert!((s.x - t.x).abs() < 1e-5);
        }
    }

    #[test]
    fn a_data_file_reads_atoms_and_velocities_by_id() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.data");
        let text = "LAMMPS data file\n\n3 atoms\n1 atom types\n\n0 10 xlo xhi\n0 10 ylo yhi\n\nAtoms # atomic\n\n2 1 3.0 4.0 0\n1 1 1.0 2.0 0\n3 1 5.0 6.0 0\n\nVelocities\n\n1 0.1 0.2 0\n3 0.5 0.6 0\n";
        std::fs::write(&path, text).unwrap();
        let s = read_lammps(&path, None).unwrap();
        assert_eq!([s[0].x, s[0].y, s[0].vx, s[0].vy], [1.0, 2.0, 0.1, 0.2]);
        assert_eq!([s[1].x, s[1].vx], [3.0, 0.0], "no velocity line: at rest");
        assert_eq!([s[2].y, s[2].vy], [6.0, 0.6]);
        std::fs::write(&path, text.replace("3 1 5.0", "1 1 5.0")).unwrap();
        assert!(read_lammps(&path, None).unwrap_err().contains("atom id 1 appears twice"));
        std::fs::write(&path, "just words\n").unwrap();
        assert!(read_lammps(&path, None).unwrap_err().contains("not a LAMMPS dump"));
    }
}
