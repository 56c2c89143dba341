//! Where a user-named output file may be written: the one check every
//! writer of a user path goes through ([`super::atomic::write_atomically`],
//! the MCAP [`super::mcap::TrajectoryWriter`], and the command line before
//! it starts work).
//!
//! pedirl writes a file by renaming a temporary file over it. That is safe
//! for a regular file, and wrong for anything else:
//!
//! - a device, FIFO or socket would be replaced by a regular file (as root,
//!   `--out /dev/null` would replace `/dev/null` itself): refused;
//! - a directory cannot be replaced: refused;
//! - a symbolic link would itself be replaced, leaving its target as it
//!   was: pedirl writes **through** the link instead (the target is
//!   replaced, the link kept), as `>` in a shell does;
//! - an input of the same command (`import A --out A`, or a hard link or
//!   symlink to it) would be lost once the output is renamed over it:
//!   refused by [`check_not_input`].

use std::io;
use std::path::{Path, PathBuf};

/// Symbolic links followed when resolving an output path before giving up
/// (Linux's own limit, `MAXSYMLINKS`, is 40): a longer chain is a loop.
pub const MAX_SYMLINK_DEPTH: usize = 40;

/// Errors of choosing where to write.
#[derive(Debug, thiserror::Error)]
pub enum OutputPathError {
    /// The output exists and is not a regular file.
    #[error(
        "{}: refusing to write there: it is {kind}, not a regular file (pedirl replaces its output files; \
         give a file path)",
        .path.display()
    )]
    NotRegular {
        /// The output path as given.
        path: PathBuf,
        /// What it is, e.g. "a character device".
        kind: &'static str,
    },
    /// The output is one of the command's inputs.
    #[error(
        "{}: refusing to write there: it is the same file as the input {} (writing would destroy it); \
         choose another output path",
        .path.display(),
        .input.display()
    )]
    SameAsInput {
        /// The output path as given.
        path: PathBuf,
        /// The input it coincides with.
        input: PathBuf,
    },
    /// A chain of symbolic links too long to follow (a loop).
    #[error(
        "{}: refusing to write there: more than {MAX_SYMLINK_DEPTH} symbolic links to follow (a loop?)",
        .path.display()
    )]
    SymlinkLoop {
        /// The output path as given.
        path: PathBuf,
    },
    /// The output path could not be inspected.
    #[error("{}: cannot inspect the output path: {source}", .path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// Cause.
        #[source]
        source: io::Error,
    },
}

impl From<OutputPathError> for io::Error {
    /// For writers whose callers take an `io::Error` (and name the path
    /// themselves): the message is kept.
    fn from(err: OutputPathError) -> Self {
        let kind = match &err {
            OutputPathError::Io { source, .. } => source.kind(),
            OutputPathError::NotRegular { .. } | OutputPathError::SameAsInput { .. } => io::ErrorKind::InvalidInput,
            OutputPathError::SymlinkLoop { .. } => io::ErrorKind::InvalidInput,
        };
        io::Error::new(kind, err)
    }
}

/// The file a write of `path` must replace: `path` itself, or the final
/// target of the symbolic links it names (which need not exist yet).
/// Fails when that file exists and is not a regular file.
pub fn resolve_output(path: &Path) -> Result<PathBuf, OutputPathError> {
    let mut current = path.to_path_buf();
    for _ in 0..=MAX_SYMLINK_DEPTH {
        let meta = match std::fs::symlink_metadata(&current) {
            Ok(meta) => meta,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(current),
            Err(source) => return Err(OutputPathError::Io { path: path.to_path_buf(), source }),
        };
        let file_type = meta.file_type();
        if file_type.is_symlink() {
            let target = std::fs::read_link(&current)
                .map_err(|source| OutputPathError::Io { path: path.to_path_buf(), source })?;
            // A relative link is relative to the directory holding it.
            current = match current.parent() {
                Some(dir) if target.is_relative() => dir.join(target),
                _ => target,
            };
            continue;
        }
        if file_type.is_file() {
            return Ok(current);
        }
        return Err(OutputPathError::NotRegular { path: path.to_path_buf(), kind: describe(&file_type) });
    }
    Err(OutputPathError::SymlinkLoop { path: path.to_path_buf() })
}

/// Refuses `output` when it is the same file as one of `inputs` (same
/// path, or the same file through a symbolic or hard link), or is not
/// writable by [`resolve_output`]'s rule. Inputs that do not exist are
/// skipped (the command reports them itself).
pub fn check_not_input(output: &Path, inputs: &[&Path]) -> Result<(), OutputPathError> {
    let resolved = resolve_output(output)?;
    let Ok(out_meta) = std::fs::metadata(&resolved) else {
        // A new file cannot be an existing input.
        return Ok(());
    };
    for input in inputs {
        if let Ok(in_meta) = std::fs::metadata(input) {
            if same_file(&out_meta, &in_meta, &resolved, input) {
                return Err(OutputPathError::SameAsInput { path: output.to_path_buf(), input: input.to_path_buf() });
            }
        }
    }
    Ok(())
}

#[cfg(unix)]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata, _: &Path, _: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_file(_: &std::fs::Metadata, _: &std::fs::Metadata, a: &Path, b: &Path) -> bool {
    matches!((std::fs::canonicalize(a), std::fs::canonicalize(b)), (Ok(a), Ok(b)) if a == b)
}

/// What a non-regular file is, for the message.
fn describe(file_type: &std::fs::FileType) -> &'static str {
    if file_type.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_char_device() {
            return "a character device";
        }
        if file_type.is_block_device() {
            return "a block device";
        }
        if file_type.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if file_type.is_socket() {
            return "a socket";
        }
    }
    "a special file"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_missing_and_linked_outputs_resolve_and_special_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.mcap");
        assert_eq!(resolve_output(&file).unwrap(), file, "a new file");
        std::fs::write(&file, b"x").unwrap();
        assert_eq!(resolve_output(&file).unwrap(), file, "an existing file");
        let err = resolve_output(dir.path()).unwrap_err();
        assert!(matches!(err, OutputPathError::NotRegular { kind: "a directory", .. }), "{err}");
        #[cfg(unix)]
        {
            let link = dir.path().join("link.mcap");
            std::os::unix::fs::symlink("a.mcap", &link).unwrap();
            assert_eq!(resolve_output(&link).unwrap(), dir.path().join("a.mcap"));
            let err = resolve_output(Path::new("/dev/null")).unwrap_err();
            assert!(err.to_string().contains("/dev/null") && err.to_string().contains("character device"), "{err}");
            let looped = dir.path().join("loop");
            std::os::unix::fs::symlink("loop", &looped).unwrap();
            assert!(matches!(resolve_output(&looped), Err(OutputPathError::SymlinkLoop { .. })));
        }
    }
}
