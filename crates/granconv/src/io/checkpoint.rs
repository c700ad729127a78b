//! Checkpoints: the full state of a run (disks, random generator, counters,
//! measurements so far, config) in one file, written atomically.
//!
//! Layout: the 8-byte magic `GRANCKPT`, the format version (u32 LE), the
//! payload length (u64 LE), its CRC-32 (u32 LE), then the payload (postcard,
//! which stores every float bit for bit). A file from another format version,
//! a truncated or a corrupted one is refused with a message, never half-read.

use crate::run::RunState;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::Path;

const MAGIC: &[u8; 8] = b"GRANCKPT";
/// Bump when RunState changes shape (3: the engine's ground state holds its
/// per-disk arrays as one set, granconv-engine 0.1; 4: the set holds the
/// spins of rough disks; 5: the roll series keeps J(x) of every block; 6:
/// 3D runs, the saved engine names its dimension and the samplers hold the
/// depth's sums; 7: a sphere's record holds its z momentum in fixed point).
pub const FORMAT_VERSION: u32 = 7;
const HEADER: usize = 8 + 4 + 8 + 4;

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot read the checkpoint {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("{0} is not a granconv checkpoint")]
    NotACheckpoint(String),
    #[error(
        "{path} has checkpoint format {found}, this granconv ({version}) reads format {FORMAT_VERSION}: resume it with the granconv that wrote it"
    )]
    Version { path: String, found: u32, version: &'static str },
    #[error(
        "{path} is truncated ({found} of {expected} bytes): it was not written whole; use an earlier copy or start again"
    )]
    Truncated { path: String, found: usize, expected: usize },
    #[error("{0} is corrupted (checksum mismatch)")]
    Corrupted(String),
    #[error("{path} cannot be decoded: {message}")]
    Decode { path: String, message: String },
}

/// Writes the checkpoint to `out`: the header with a blank length and
/// checksum, the payload streamed through the checksum (so the state is
/// not held a second time in memory, as its encoding: about 80 bytes a
/// disk), then the length and checksum written into the header.
pub fn write_to<W: Write + Seek>(state: &RunState<'_>, mut out: W) -> std::io::Result<()> {
    let mut header = [0u8; HEADER];
    header[..8].copy_from_slice(MAGIC);
    header[8..12].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.write_all(&header)?;
    // buffered above the checksum, so that it hashes whole blocks
    let sum = Checksummed { inner: &mut out, hasher: crc32fast::Hasher::new(), length: 0 };
    let payload = postcard::to_io(state, BufWriter::with_capacity(1 << 16, sum)).map_err(std::io::Error::other)?;
    let sum = payload.into_inner().map_err(|e| e.into_error())?;
    let (length, crc) = (sum.length, sum.hasher.finalize());
    out.seek(SeekFrom::Start(12))?;
    out.write_all(&length.to_le_bytes())?;
    out.write_all(&crc.to_le_bytes())?;
    out.flush()
}

/// A writer that passes bytes on, counting them and hashing them.
struct Checksummed<W> {
    inner: W,
    hasher: crc32fast::Hasher,
    length: u64,
}

impl<W: Write> Write for Checksummed<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        self.length += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// The checkpoint file's bytes (what [`write_to`] writes).
pub fn encode(state: &RunState<'_>) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    write_to(state, &mut out).expect("writing to memory cannot fail");
    out.into_inner()
}

pub fn decode(bytes: &[u8], path: &str) -> Result<RunState<'static>, CheckpointError> {
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        return Err(CheckpointError::NotACheckpoint(path.into()));
    }
    if bytes.len() < HEADER {
        return Err(CheckpointError::Truncated { path: path.into(), found: bytes.len(), expected: HEADER });
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(CheckpointError::Version { path: path.into(), found: version, version: env!("CARGO_PKG_VERSION") });
    }
    let length = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes")) as usize;
    let crc = u32::from_le_bytes(bytes[20..24].try_into().expect("4 bytes"));
    let payload = &bytes[HEADER..];
    if payload.len() < length {
        return Err(CheckpointError::Truncated { path: path.into(), found: bytes.len(), expected: HEADER + length });
    }
    if payload.len() > length || crc32fast::hash(payload) != crc {
        return Err(CheckpointError::Corrupted(path.into()));
    }
    postcard::from_bytes(payload).map_err(|e| CheckpointError::Decode { path: path.into(), message: e.to_string() })
}

pub fn read(path: &Path) -> Result<RunState<'static>, CheckpointError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Read { path: name.clone(), source })?;
    decode(&bytes, &name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::config::Config;

    fn state() -> RunState<'static> {
        let config = Config::from_toml("", "", &["system.n=500".into(), "run.cycles=1".into()]).unwrap();
        let sim = crate::engine::Simulation::new(config.resolve().params).unwrap();
        RunState {
            config,
            engine: crate::run::SavedEngine::Monodisperse(std::borrow::Cow::Owned(sim.state())),
            sampler: None,
            next_cycle: 3,
            cpu_seconds: 1.5,
            wall_seconds: 2.0,
            reference_rate: Some(0.25),
        }
    }

    #[test]
    fn round_trips_and_refuses_damaged_files() {
        let s = state();
        let bytes = encode(&s);
        let back = decode(&bytes, "c").unwrap();
        assert_eq!(encode(&back), bytes, "bit-for-bit round trip");
        assert!(matches!(decode(&bytes[..bytes.len() - 7], "c"), Err(CheckpointError::Truncated { .. })));
        assert!(matches!(decode(&bytes[..10], "c"), Err(CheckpointError::Truncated { .. })));
        let mut flipped = bytes.clone();
        let last = flipped.len() - 3;
        flipped[last] ^= 0x40;
        assert!(matches!(decode(&flipped, "c"), Err(CheckpointError::Corrupted(_))));
        let mut other = bytes.clone();
        other[8] = 99;
        assert!(matches!(decode(&other, "c"), Err(CheckpointError::Version { found: 99, .. })));
        assert!(matches!(decode(b"hello world, not a checkpoint", "c"), Err(CheckpointError::NotACheckpoint(_))));
    }
}
