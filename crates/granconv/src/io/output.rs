//! The output folder and atomic file writes: every file appears whole or not
//! at all (temporary file in the same folder, fsync, rename), and a folder
//! holding a user's files is never overwritten without `--force`.

use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("output folder {0} exists and is not empty: choose another --out, or add --force to overwrite it")]
    NotEmpty(PathBuf),
    #[error("{0} exists and is not a folder: choose another --out")]
    NotAFolder(PathBuf),
    #[error("cannot create the output folder {path}: {file} is a file, not a folder: choose another --out")]
    ThroughAFile { path: PathBuf, file: PathBuf },
    #[error("cannot create the output folder {path}: {source}")]
    Create { path: PathBuf, source: std::io::Error },
    #[error("cannot write {path}: {source}")]
    Write { path: PathBuf, source: std::io::Error },
}

impl OutputError {
    /// Whether the problem is the user's choice of folder (exit 2) rather
    /// than a failing disk (exit 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, OutputError::NotEmpty(_) | OutputError::NotAFolder(_) | OutputError::ThroughAFile { .. })
    }
}

/// An output folder being written. Unless [`OutputDir::keep`] is called, the
/// files written through it are removed when it is dropped (and the folder
/// too, if it was created for this run), so a failed run leaves nothing
/// half-written behind.
pub struct OutputDir {
    path: PathBuf,
    created: bool,
    written: Vec<PathBuf>,
    keep: bool,
}

impl OutputDir {
    /// Opens `dir` for a run: absent (then created) or an empty folder, or
    /// anything when `force`.
    pub fn open(dir: &Path, force: bool) -> Result<OutputDir, OutputError> {
        let created = !dir.exists();
        prepare_dir(dir, force)?;
        Ok(OutputDir { path: dir.to_path_buf(), created, written: Vec::new(), keep: false })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one file of the run atomically.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<(), OutputError> {
        let path = self.path.join(name);
        write_atomic(&path, bytes)?;
        self.written.push(path);
        Ok(())
    }

    /// A file written in the folder by other means, to remove on failure.
    pub fn track(&mut self, name: &str) {
        self.written.push(self.path.join(name));
    }

    /// The run succeeded: keep everything.
    pub fn keep(mut self) {
        self.keep = true;
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if self.keep {
            return;
        }
        for f in &self.written {
            let _ = std::fs::remove_file(f);
        }
        if self.created {
            let _ = std::fs::remove_dir(&self.path);
        }
    }
}

/// Makes sure `dir` can receive a run's files: absent (then created) or an
/// empty folder, or anything when `force`.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<(), OutputError> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(OutputError::NotAFolder(dir.to_path_buf()));
        }
        let empty = std::fs::read_dir(dir).map(|mut d| d.next().is_none()).unwrap_or(false);
        if !empty && !force {
            return Err(OutputError::NotEmpty(dir.to_path_buf()));
        }
    }
    if let Some(file) = dir.ancestors().skip(1).find(|a| a.is_file()) {
        return Err(OutputError::ThroughAFile { path: dir.to_path_buf(), file: file.to_path_buf() });
    }
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Create { path: dir.to_path_buf(), source })?;
    // a folder we cannot write into fails now, not after hours of simulation
    let probe = tempfile::NamedTempFile::new_in(dir)
        .map_err(|source| OutputError::Create { path: dir.to_path_buf(), source })?;
    drop(probe);
    Ok(())
}

/// The first free `runs/run-NNNN` under `base`.
pub fn next_run_dir(base: &Path) -> PathBuf {
    (1..).map(|k| base.join(format!("run-{k:04}"))).find(|p| !p.exists()).expect("some run number is free")
}

/// Gives a file the usual rw-r--r-- permissions.
pub fn set_readable(file: &std::fs::File) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        file.set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    #[cfg(not(unix))]
    let _ = file;
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic_with(path, |file| file.write_all(bytes))
}

/// Writes `path` atomically with `write`, which gets the new file (a
/// temporary one in the same folder, renamed over `path` once it is
/// written and synced; removed if `write` fails).
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let err = |source| OutputError::Write { path: path.to_path_buf(), source };
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(err)?;
    write(tmp.as_file_mut()).map_err(err)?;
    // temporary files are private (0600); results are for sharing
    set_readable(tmp.as_file()).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}
