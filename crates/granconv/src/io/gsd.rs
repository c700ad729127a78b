//! Particle snapshots as GSD files (HOOMD-blue's format, read natively by
//! OVITO, freud, MDAnalysis and the `gsd` Python package), written by hand:
//! no maintained Rust crate writes GSD (the crate named `gsd` is
//! unrelated), and the file layer is small and documented (GSD 2.x: a
//! 256-byte header, data chunks, an index of 32-byte entries sorted by
//! frame then name id, a list of 0-terminated names in 64-byte segments).
//!
//! Each frame follows the HOOMD schema: `configuration/step` (pair
//! collisions), `configuration/dimensions` = 2, `configuration/box`
//! (W, L, 1, 0, 0, 0), `particles/N`, `particles/position` and
//! `particles/velocity` (float32, N × 3, z = 0, positions relative to the
//! box centre as HOOMD's are), `particles/diameter`, `particles/typeid`,
//! `particles/types`, and `log/time` (the simulation time, float64); with
//! a vibrating base also `log/plate_position` (the plate's height y_p,
//! float64, which OVITO shows as a global attribute). Rough particles add
//! `particles/moment_inertia` ((0, 0, I) a disk, (I, I, I) a sphere) and
//! their angular velocity as float64 log chunks:
//! `log/particles/angular_velocity_z` (N, disks) or
//! `log/particles/angular_velocity` (N × 3, spheres).
//! Particles are in the order of their initial numbers (ids).
//!
//! A frame is appended as its data chunks, then a new index and name list
//! after them, then the header is rewritten to point to those: a file cut
//! short between two frames still reads as the frames before.

use crate::engine::{Dim, DiskState, ParticleKind, Simulation};
use crate::io::frame::{Frame, Grains};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::Path;

const MAGIC: u64 = 0x65DF_65DF_65DF_65DF;
const GSD_VERSION: u32 = 0x0002_0001;
const HOOMD_SCHEMA_VERSION: u32 = 0x0002_0000;
const NAME_SEGMENT: usize = 64;

const TYPE_UINT8: u8 = 1;
const TYPE_UINT32: u8 = 3;
const TYPE_UINT64: u8 = 4;
const TYPE_INT8: u8 = 5;
const TYPE_FLOAT: u8 = 9;
const TYPE_DOUBLE: u8 = 10;

/// The chunk names, in the order of their ids.
const NAMES: [&str; 16] = [
    "configuration/step",
    "configuration/dimensions",
    "configuration/box",
    "particles/N",
    "particles/position",
    "particles/velocity",
    "particles/diameter",
    "particles/typeid",
    "particles/types",
    "particles/mass",
    "particles/moment_inertia",
    "log/time",
    "log/pair_collisions",
    "log/plate_position",
    "log/particles/angular_velocity_z",
    "log/particles/angular_velocity",
];

#[derive(Clone, Copy, Debug)]
struct Entry {
    frame: u64,
    n: u64,
    location: i64,
    m: u32,
    id: u16,
    kind: u8,
}

/// A GSD file being written, one frame at a time.
pub struct GsdWriter {
    file: std::fs::File,
    entries: Vec<Entry>,
    frames: u64,
}

impl GsdWriter {
    /// A new, empty GSD file.
    pub fn create(path: &Path) -> std::io::Result<GsdWriter> {
        let file = std::fs::File::create(path)?;
        let mut w = GsdWriter { file, entries: Vec::new(), frames: 0 };
        w.file.write_all(&[0u8; 256])?;
        w.commit()?;
        Ok(w)
    }

    /// An existing GSD file of granconv's, keeping its first `frames` frames
    /// (an interrupted run's frames before its checkpoint).
    pub fn reopen(path: &Path, frames: u64) -> std::io::Result<GsdWriter> {
        let mut file = std::fs::OpenOptions::new().read(true).write(true).open(path)?;
        let (entries, names) = read_index(&mut file).map_err(std::io::Error::other)?;
        // back to the ids of NAMES (the file numbers the names it lists)
        let entries: Vec<Entry> = entries
            .into_iter()
            .filter(|e| e.frame < frames)
            .map(|mut e| {
                let name = names.get(e.id as usize).map(String::as_str).unwrap_or("");
                e.id = NAMES.iter().position(|n| *n == name).unwrap_or(0) as u16;
                e
            })
            .collect();
        let frames = entries.iter().map(|e| e.frame + 1).max().unwrap_or(0);
        let mut w = GsdWriter { file, entries, frames };
        w.commit()?;
        Ok(w)
    }

    /// Appends the simulation's current state as a frame.
    pub fn frame<K: ParticleKind, D: Dim>(&mut self, sim: &Simulation<K, D>) -> std::io::Result<()> {
        self.write(&Frame::of(sim, None))
    }

    /// Appends a frame.
    pub fn write(&mut self, frame: &Frame) -> std::io::Result<()> {
        let n = frame.disks.len();
        let (cx, cy) = (0.5 * frame.width, 0.5 * frame.height);
        // HOOMD's box: Lz = 1 for disks (z = 0), the depth for spheres
        let (lz, dimensions) = frame.depth.map_or((1.0, 2u8), |(d, _)| (d, 3));
        let mut position = Vec::with_capacity(12 * n);
        let mut velocity = Vec::with_capacity(12 * n);
        for (k, s) in frame.disks.iter().enumerate() {
            let (z, vz) = frame.depth_states.get(k).map_or((0.0, 0.0), |&(z, vz)| ((z - 0.5 * lz) as f32, vz as f32));
            for v in [(s.x - cx) as f32, (s.y - cy) as f32, z] {
                position.extend_from_slice(&v.to_le_bytes());
            }
            for v in [s.vx as f32, s.vy as f32, vz] {
                velocity.extend_from_slice(&v.to_le_bytes());
            }
        }
        let floats = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let as_f32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
        let (diameters, typeid, mut types) = match &frame.grains {
            None if dimensions == 3 => (vec![1.0f32; n], vec![0u8; 4 * n], b"sphere".to_vec()),
            None => (vec![1.0f32; n], vec![0u8; 4 * n], b"disk".to_vec()),
            Some(g) => (
                as_f32(&g.diameter),
                g.species.iter().flat_map(|t| t.to_le_bytes()).collect(),
                // HOOMD's types: names 0-terminated, each padded to the longest
                Vec::new(),
            ),
        };
        let type_width = match &frame.grains {
            None => {
                types.push(0);
                types.len() as u32
            }
            Some(g) => {
                let width = g.names.iter().map(|s| s.len()).max().unwrap_or(0) + 1;
                for name in &g.names {
                    let mut field = name.as_bytes().to_vec();
                    field.resize(width, 0);
                    types.extend_from_slice(&field);
                }
                width as u32
            }
        };
        let type_rows = match &frame.grains {
            None => 1,
            Some(g) => g.names.len() as u64,
        };
        let step = frame.pair_collisions;
        let three = dimensions == 3;
        let mut chunks: Vec<(usize, u64, u32, u8, Vec<u8>)> = vec![
            (0, 1, 1, TYPE_UINT64, step.to_le_bytes().to_vec()),
            (1, 1, 1, TYPE_UINT8, vec![dimensions]),
            (2, 6, 1, TYPE_FLOAT, floats(&[frame.width as f32, frame.height as f32, lz as f32, 0.0, 0.0, 0.0])),
            (3, 1, 1, TYPE_UINT32, (n as u32).to_le_bytes().to_vec()),
            (4, n as u64, 3, TYPE_FLOAT, position),
            (5, n as u64, 3, TYPE_FLOAT, velocity),
            (6, n as u64, 1, TYPE_FLOAT, floats(&diameters)),
            (7, n as u64, 1, TYPE_UINT32, typeid),
            (8, type_rows, type_width, TYPE_INT8, types),
        ];
        if let Some(g) = &frame.grains {
            chunks.push((9, n as u64, 1, TYPE_FLOAT, floats(&as_f32(&g.mass))));
            if let Some((_, inertia)) = &g.spin {
                // principal moments: a disk turns about z alone, a sphere about every axis
                let moments: Vec<f32> = if three {
                    inertia.iter().flat_map(|&i| [i as f32; 3]).collect()
                } else {
                    inertia.iter().flat_map(|&i| [0.0, 0.0, i as f32]).collect()
                };
                chunks.push((10, n as u64, 3, TYPE_FLOAT, floats(&moments)));
            }
        }
        chunks.push((11, 1, 1, TYPE_DOUBLE, frame.time.to_le_bytes().to_vec()));
        chunks.push((12, 1, 1, TYPE_UINT64, step.to_le_bytes().to_vec()));
        if let Some(y) = frame.plate_position {
            chunks.push((13, 1, 1, TYPE_DOUBLE, y.to_le_bytes().to_vec()));
        }
        if let Some(Grains { spin: Some((w, _)), .. }) = &frame.grains {
            if three {
                // a sphere's ω, N × 3
                let bytes =
                    w.iter().flat_map(|v| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>()).collect();
                chunks.push((15, n as u64, 3, TYPE_DOUBLE, bytes));
            } else {
                chunks.push((14, n as u64, 1, TYPE_DOUBLE, w.iter().flat_map(|x| x[2].to_le_bytes()).collect()));
            }
        }
        let mut at = self.file.seek(SeekFrom::End(0))?;
        for (id, rows, columns, kind, bytes) in chunks {
            self.file.write_all(&bytes)?;
            self.entries.push(Entry {
                frame: self.frames,
                n: rows,
                location: at as i64,
                m: columns,
                id: id as u16,
                kind,
            });
            at += bytes.len() as u64;
        }
        self.frames += 1;
        self.commit()
    }

    /// Writes the index and the name list at the end and points the header to them.
    fn commit(&mut self) -> std::io::Result<()> {
        let index_location = self.file.seek(SeekFrom::End(0))?;
        // the file lists exactly the names with chunks (a name listed
        // without chunks is a log entry gsd.hoomd fails to read), in the
        // order of NAMES, and the entries refer to that list
        let mut used: Vec<u16> = self.entries.iter().map(|e| e.id).collect();
        used.sort_unstable();
        used.dedup();
        let rank = |id: u16| used.binary_search(&id).expect("an id in use") as u16;
        let mut index = Vec::with_capacity(32 * (self.entries.len() + 1));
        for e in &self.entries {
            index.extend_from_slice(&e.frame.to_le_bytes());
            index.extend_from_slice(&e.n.to_le_bytes());
            index.extend_from_slice(&e.location.to_le_bytes());
            index.extend_from_slice(&e.m.to_le_bytes());
            index.extend_from_slice(&rank(e.id).to_le_bytes());
            index.push(e.kind);
            index.push(0);
        }
        // one empty entry (location 0) ends the list
        index.extend_from_slice(&[0u8; 32]);
        let mut names = Vec::new();
        for &id in &used {
            names.extend_from_slice(NAMES[id as usize].as_bytes());
            names.push(0);
        }
        names.push(0);
        names.resize(names.len().div_ceil(NAME_SEGMENT) * NAME_SEGMENT, 0);
        let namelist_location = index_location + index.len() as u64;
        self.file.write_all(&index)?;
        self.file.write_all(&names)?;
        let mut header = Vec::with_capacity(256);
        header.extend_from_slice(&MAGIC.to_le_bytes());
        header.extend_from_slice(&index_location.to_le_bytes());
        header.extend_from_slice(&((self.entries.len() + 1) as u64).to_le_bytes());
        header.extend_from_slice(&namelist_location.to_le_bytes());
        header.extend_from_slice(&((names.len() / NAME_SEGMENT) as u64).to_le_bytes());
        header.extend_from_slice(&HOOMD_SCHEMA_VERSION.to_le_bytes());
        header.extend_from_slice(&GSD_VERSION.to_le_bytes());
        let mut text = |s: &str| {
            let mut field = [0u8; 64];
            field[..s.len()].copy_from_slice(s.as_bytes());
            header.extend_from_slice(&field);
        };
        text(&format!("granconv {}", env!("CARGO_PKG_VERSION")));
        text("hoomd");
        header.resize(256, 0);
        self.file.sync_data()?;
        self.file.seek(SeekFrom::Start(0))?;
        self.file.write_all(&header)?;
        self.file.sync_data()
    }
}

/// The index entries and the names of a GSD file.
fn read_index(file: &mut std::fs::File) -> Result<(Vec<Entry>, Vec<String>), String> {
    let mut header = [0u8; 256];
    file.seek(SeekFrom::Start(0)).map_err(|e| e.to_string())?;
    file.read_exact(&mut header).map_err(|_| "shorter than a GSD header".to_string())?;
    let u64_at = |k: usize| u64::from_le_bytes(header[k..k + 8].try_into().expect("8 bytes"));
    if u64_at(0) != MAGIC {
        return Err("not a GSD file".into());
    }
    let version = u32::from_le_bytes(header[44..48].try_into().expect("4 bytes"));
    if version >> 16 != 2 {
        return Err(format!("GSD file layer version {}.{}: granconv reads 2.x", version >> 16, version & 0xFFFF));
    }
    let (index_location, allocated, namelist_location, segments) = (u64_at(8), u64_at(16), u64_at(24), u64_at(32));
    let mut names_bytes = vec![0u8; segments as usize * NAME_SEGMENT];
    file.seek(SeekFrom::Start(namelist_location)).map_err(|e| e.to_string())?;
    file.read_exact(&mut names_bytes).map_err(|_| "the name list is cut short".to_string())?;
    let names: Vec<String> = names_bytes
        .split(|b| *b == 0)
        .take_while(|n| !n.is_empty())
        .map(|n| String::from_utf8_lossy(n).into_owned())
        .collect();
    let mut raw = vec![0u8; allocated as usize * 32];
    file.seek(SeekFrom::Start(index_location)).map_err(|e| e.to_string())?;
    file.read_exact(&mut raw).map_err(|_| "the index is cut short".to_string())?;
    let mut entries = Vec::new();
    for e in raw.chunks_exact(32) {
        let location = i64::from_le_bytes(e[16..24].try_into().expect("8 bytes"));
        if location == 0 {
            break;
        }
        entries.push(Entry {
            frame: u64::from_le_bytes(e[0..8].try_into().expect("8 bytes")),
            n: u64::from_le_bytes(e[8..16].try_into().expect("8 bytes")),
            location,
            m: u32::from_le_bytes(e[24..28].try_into().expect("4 bytes")),
            id: u16::from_le_bytes(e[28..30].try_into().expect("2 bytes")),
            kind: e[30],
        });
    }
    Ok((entries, names))
}

/// Positions and velocities of one frame of a GSD file (the last when
/// `frame` is None), in particle order; positions moved from HOOMD's
/// centred box to granconv's [0, W) × [0, L) (× [0, D) in 3D: z and v_z
/// in `depth`). Velocities default to zero.
pub fn read_frame(path: &Path, frame: Option<usize>) -> Result<crate::run::InitialState, String> {
    let fail = |m: String| format!("{}: {m}", path.display());
    let mut file = std::fs::File::open(path).map_err(|e| fail(e.to_string()))?;
    let (entries, names) = read_index(&mut file).map_err(fail)?;
    let frames = entries.iter().map(|e| e.frame + 1).max().unwrap_or(0) as usize;
    let pick = crate::io::dump::pick_frame(frame, frames).map_err(fail)? as u64;
    // a chunk of this frame, or of frame 0 (HOOMD's defaults)
    let mut chunk = |name: &str| -> Result<Option<(Entry, Vec<u8>)>, String> {
        let Some(id) = names.iter().position(|n| n == name) else { return Ok(None) };
        let e = entries
            .iter()
            .find(|e| e.id as usize == id && e.frame == pick)
            .or_else(|| entries.iter().find(|e| e.id as usize == id && e.frame == 0));
        let Some(e) = e.copied() else { return Ok(None) };
        let size = match e.kind {
            1 | 5 => 1,
            2 | 6 => 2,
            3 | 7 | 9 => 4,
            4 | 8 | 10 => 8,
            _ => 1,
        };
        let mut bytes = vec![0u8; (e.n * e.m as u64) as usize * size];
        file.seek(SeekFrom::Start(e.location as u64)).map_err(|x| x.to_string())?;
        file.read_exact(&mut bytes).map_err(|_| format!("`{name}` is cut short"))?;
        Ok(Some((e, bytes)))
    };
    let floats = |e: &Entry, b: &[u8]| -> Result<Vec<f64>, String> {
        match e.kind {
            TYPE_FLOAT => Ok(b.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().expect("4")) as f64).collect()),
            TYPE_DOUBLE => Ok(b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8"))).collect()),
            t => Err(format!("a chunk of type {t}, expected float or double")),
        }
    };
    let (pe, pb) = chunk("particles/position").map_err(fail)?.ok_or_else(|| fail("no particles/position".into()))?;
    let position = floats(&pe, &pb).map_err(fail)?;
    let (lx, ly, lz) = match chunk("configuration/box").map_err(fail)? {
        Some((e, b)) => {
            let v = floats(&e, &b).map_err(fail)?;
            (v[0], v[1], v[2])
        }
        None => return Err(fail("no configuration/box".into())),
    };
    let velocity = match chunk("particles/velocity").map_err(fail)? {
        Some((e, b)) => floats(&e, &b).map_err(fail)?,
        None => vec![0.0; position.len()],
    };
    if pe.m != 3 || velocity.len() != position.len() {
        return Err(fail("positions and velocities must be N × 3".into()));
    }
    // a 2D frame's z is 0 in HOOMD's box; a 3D one's is about the centre
    let three = match chunk("configuration/dimensions").map_err(fail)? {
        Some((_, b)) => b.first() == Some(&3),
        None => false,
    };
    let n = pe.n as usize;
    let disks = (0..n)
        .map(|k| DiskState {
            x: position[3 * k] + 0.5 * lx,
            y: position[3 * k + 1] + 0.5 * ly,
            vx: velocity[3 * k],
            vy: velocity[3 * k + 1],
        })
        .collect();
    let z0 = if three { 0.5 * lz } else { 0.0 };
    let depth = (0..n).map(|k| (position[3 * k + 2] + z0, velocity[3 * k + 2])).collect();
    // the spins as granconv logs them: N × 3 (spheres) or N (ω_z, disks)
    let vector = chunk("log/particles/angular_velocity").map_err(fail)?;
    let scalar = chunk("log/particles/angular_velocity_z").map_err(fail)?;
    let spins = match (vector, scalar) {
        (Some((e, b)), _) => {
            let w = floats(&e, &b).map_err(fail)?;
            if e.m != 3 || w.len() != 3 * n {
                return Err(fail("log/particles/angular_velocity must be N × 3".into()));
            }
            Some(crate::run::GivenSpins {
                omega: w.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
                scalar: false,
            })
        }
        (None, Some((e, b))) => {
            let w = floats(&e, &b).map_err(fail)?;
            if e.m != 1 || w.len() != n {
                return Err(fail("log/particles/angular_velocity_z must have N values".into()));
            }
            Some(crate::run::GivenSpins { omega: w.iter().map(|&c| [0.0, 0.0, c]).collect(), scalar: true })
        }
        (None, None) => None,
    };
    Ok(crate::run::InitialState { disks, depth, spins })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Stop;

    #[test]
    fn a_vibrating_base_writes_the_plate_position_in_each_frame() {
        let mut sim = crate::io::vibrating_test_sim();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.gsd");
        let mut w = GsdWriter::create(&path).unwrap();
        let mut expected = vec![];
        for k in 1..=2 {
            sim.run(Stop::PairCollisions(k * 5_000), &mut ()).unwrap();
            w.frame(&sim).unwrap();
            expected.push(sim.params().bottom.displacement(sim.time()));
        }
        drop(w);
        let mut file = std::fs::File::open(&path).unwrap();
        let (entries, names) = read_index(&mut file).unwrap();
        let id = names.iter().position(|n| n == "log/plate_position").unwrap();
        for (frame, y) in expected.iter().enumerate() {
            let e = entries.iter().find(|e| e.id as usize == id && e.frame == frame as u64).unwrap();
            let mut b = [0u8; 8];
            file.seek(SeekFrom::Start(e.location as u64)).unwrap();
            file.read_exact(&mut b).unwrap();
            assert_eq!(f64::from_le_bytes(b), *y);
            assert!(*y > 0.0 && *y <= 0.2);
        }
    }

    #[test]
    fn frames_read_back_in_single_precision_and_a_reopened_file_keeps_its_first_frames() {
        let config = crate::Config::from_toml("[system]\nn = 300\n[walls]\nsides = \"periodic\"\n", "t", &[]).unwrap();
        let mut sim = Simulation::new(config.resolve().params).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.gsd");
        let mut w = GsdWriter::create(&path).unwrap();
        let mut states = Vec::new();
        for k in 1..=3 {
            sim.run(Stop::PairCollisions(k * 10_000), &mut ()).unwrap();
            w.frame(&sim).unwrap();
            states.push(sim.disk_states());
        }
        drop(w);
        let close = |a: &[DiskState], b: &[DiskState]| {
            a.len() == b.len()
                && a.iter().zip(b).all(|(s, t)| {
                    (s.x - t.x).abs() < 1e-5
                        && (s.y - t.y).abs() < 1e-5
                        && (s.vx - t.vx).abs() < 1e-6
                        && (s.vy - t.vy).abs() < 1e-6
                })
        };
        for (k, s) in states.iter().enumerate() {
            assert!(close(&read_frame(&path, Some(k)).unwrap().disks, s), "frame {k}");
        }
        assert!(close(&read_frame(&path, None).unwrap().disks, &states[2]));
        assert!(read_frame(&path, Some(3)).unwrap_err().contains("frame 3 asked for, the file has 3 frames"));
        // an interrupted run keeps two frames and writes on
        let mut w = GsdWriter::reopen(&path, 2).unwrap();
        sim.run(Stop::PairCollisions(50_000), &mut ()).unwrap();
        w.frame(&sim).unwrap();
        drop(w);
        assert!(close(&read_frame(&path, Some(1)).unwrap().disks, &states[1]));
        assert!(close(&read_frame(&path, Some(2)).unwrap().disks, &sim.disk_states()));
        assert!(read_frame(&path, Some(3)).is_err());
        std::fs::write(dir.path().join("x.gsd"), b"not a gsd file at all, just some bytes").unwrap();
        assert!(read_frame(&dir.path().join("x.gsd"), None).unwrap_err().contains("GSD header"));
    }
}
