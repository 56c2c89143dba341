//! An exclusive lock on a run directory, so two runs cannot write into the
//! same directory at once.
//!
//! The lock is an OS advisory lock (`flock` on Unix) on the empty file
//! `DIR/.lock`, held for as long as the [`DirLock`] lives. The OS releases
//! it when the process ends, however it ends (even by SIGKILL), so a killed
//! run never leaves a stale lock. The file itself stays: deleting it on
//! exit would let a third run lock a fresh file while a second still holds
//! the old one.
//!
//! Under the lock, temporary files (`.pedirl-*.tmp`) that a killed run left
//! behind are removed, in the run directory and its subdirectories (`best/`,
//! `baseline/`, `report/`, `report/figures/`): no other run can be writing
//! them.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

/// Name of the lock file inside a run directory.
pub const LOCK_FILE: &str = ".lock";

/// Errors of taking a directory lock.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process holds the lock.
    #[error(
        "{}: another run holds this directory (lock file {}); wait for it to finish or choose another --out",
        .dir.display(),
        .lock_file.display()
    )]
    Held {
        /// The run directory.
        dir: PathBuf,
        /// Its lock file.
        lock_file: PathBuf,
    },
    /// The lock file could not be created or locked.
    #[error("{}: cannot lock the run directory: {source}", .lock_file.display())]
    Io {
        /// The lock file.
        lock_file: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// A stale temporary file could not be removed.
    #[error("{}: cannot remove a temporary file left by an interrupted run: {source}", .file.display())]
    Cleanup {
        /// The temporary file.
        file: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
}

/// An exclusive lock on a run directory; released on drop.
#[derive(Debug)]
pub struct DirLock {
    // Held only for its lock; closing the file releases it.
    _file: File,
    dir: PathBuf,
}

impl DirLock {
    /// Takes the lock on `dir` (which must exist) without waiting: fails
    /// at once with [`LockError::Held`] when another run holds it.
    pub fn acquire(dir: &Path) -> Result<Self, LockError> {
        let lock_file = dir.join(LOCK_FILE);
        let io = |source| LockError::Io { lock_file: lock_file.clone(), source };
        // No truncate: the file is empty and another run may hold it.
        let file = OpenOptions::new().create(true).truncate(false).write(true).open(&lock_file).map_err(io)?;
        match file.try_lock() {
            Ok(()) => {
                let lock = Self { _file: file, dir: dir.to_path_buf() };
                lock.remove_stale_temp_files(dir)?;
                Ok(lock)
            }
            Err(TryLockError::WouldBlock) => Err(LockError::Held { dir: dir.to_path_buf(), lock_file }),
            Err(TryLockError::Error(e)) => Err(io(e)),
        }
    }

    /// Whether another process holds the lock on `dir` now (no lock file:
    /// no); takes nothing and creates nothing.
    pub fn is_held(dir: &Path) -> bool {
        let Ok(file) = File::open(dir.join(LOCK_FILE)) else { return false };
        matches!(file.try_lock(), Err(TryLockError::WouldBlock))
    }

    /// Removes temporary files ([`super::atomic::is_temp_name`], and the
    /// MCAP writer's older names, [`super::atomic::is_legacy_temp_name`])
    /// left by a killed run in `dir` (the locked directory or one inside it)
    /// and in its subdirectories down to [`CLEANUP_DEPTH`] levels (`best/`,
    /// `baseline/`, `report/`, `report/figures/`). Symbolic links are not
    /// followed: what they point to is not this directory's. Safe only
    /// under the lock: no other run can be writing there.
    pub fn remove_stale_temp_files(&self, dir: &Path) -> Result<(), LockError> {
        remove_temp_files_in(dir, CLEANUP_DEPTH)
    }

    /// The locked directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// Levels of subdirectories below a run directory that the lock cleans:
/// the deepest folder pedirl writes into is `report/figures/`.
pub const CLEANUP_DEPTH: usize = 2;

fn remove_temp_files_in(dir: &Path, depth: usize) -> Result<(), LockError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        // Nothing there yet, so nothing stale.
        return Ok(());
    };
    for entry in entries.flatten() {
        let Ok(file_type) = entry.file_type() else { continue };
        let path = entry.path();
        if file_type.is_dir() {
            if depth > 0 {
                remove_temp_files_in(&path, depth - 1)?;
            }
        } else if file_type.is_file()
            && entry
                .file_name()
                .to_str()
                .is_some_and(|n| super::atomic::is_temp_name(n) || super::atomic::is_legacy_temp_name(n))
        {
            std::fs::remove_file(&path).map_err(|source| LockError::Cleanup { file: path, source })?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_the_same_directory_is_refused_until_the_first_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let first = DirLock::acquire(dir.path()).unwrap();
        let err = DirLock::acquire(dir.path()).unwrap_err();
        assert!(matches!(err, LockError::Held { .. }), "{err}");
        assert!(err.to_string().contains("another run holds this directory"), "{err}");
        drop(first);
        let stale = dir.path().join(".pedirl-abc.tmp");
        std::fs::write(&stale, b"half").unwrap();
        DirLock::acquire(dir.path()).unwrap();
        assert!(!stale.exists(), "a killed run's temporary file is removed under the lock");
    }
}
