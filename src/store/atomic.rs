//! Atomic file writes: write a temporary file beside the target and rename
//! it into place, so an interrupted run never leaves a half-written file.

use std::ffi::OsString;
use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};

use tempfile::NamedTempFile;

use super::output::resolve_output;

/// Name prefix of every temporary file pedirl creates (atomic writes and
/// the MCAP writer alike): `.pedirl-<target name>.<random>.tmp`, beside the
/// file it will replace. One rule, so [`is_temp_name`] recognises them all
/// and the run-directory lock can remove what a killed run left.
pub const TEMP_PREFIX: &str = ".pedirl-";
/// Name suffix of those temporary files.
pub const TEMP_SUFFIX: &str = ".tmp";

/// Test hook (only in builds with the `test-hooks` feature, which test
/// builds turn on), inert unless set: `PEDIRL_TEST_PAUSE_IN_WRITE=<file name>`
/// or `<file name>:<n>` stops the first (or n-th) atomic write of a file of
/// that name halfway (the name `*` stands for any file, so `*:<n>` stops the
/// n-th atomic write of the run, whatever it writes): the temporary file is cut to half its length and
/// synced, `pedirl: paused in the write of <path>` goes to stderr, and the
/// process sleeps until it is killed. `tests/interruption.rs` uses it to
/// SIGKILL a run in the middle of a checkpoint write.
pub const PAUSE_IN_WRITE_ENV: &str = "PEDIRL_TEST_PAUSE_IN_WRITE";

/// The marker [`PAUSE_IN_WRITE_ENV`] prints before it sleeps.
pub const PAUSED_MARKER: &str = "pedirl: paused in the write of";

/// True for the name of a temporary file of [`temp_file_beside`].
pub fn is_temp_name(name: &str) -> bool {
    name.starts_with(TEMP_PREFIX) && name.ends_with(TEMP_SUFFIX)
}

/// True for the temporary name the MCAP writer used before [`TEMP_PREFIX`]
/// was the one rule (`.<name>.mcap.<random>.tmp`), so the lock also removes
/// those left by a killed run of an older pedirl.
pub fn is_legacy_temp_name(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(TEMP_SUFFIX) && name.contains(".mcap.")
}

/// The file a write of `path` replaces ([`resolve_output`]: `path`, or the
/// target of its symbolic links) and a new temporary file beside it, in the
/// same directory so that the final rename is atomic. Refuses a `path` that
/// is a directory, device, FIFO or socket.
pub fn temp_file_beside(path: &Path) -> io::Result<(PathBuf, NamedTempFile)> {
    let target = resolve_output(path)?;
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut prefix = OsString::from(TEMP_PREFIX);
    prefix.push(target.file_name().unwrap_or_default());
    prefix.push(".");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(TEMP_SUFFIX);
    // Temporary files default to mode 0600; the output should get the usual
    // permissions (0666 less the umask) like any other created file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir)?;
    Ok((target, tmp))
}

/// Writes `path` by calling `write` on a temporary file in the same
/// directory, syncing it, and renaming it over `path` (through a symbolic
/// link: the link's target is replaced). On any error the temporary file
/// is removed and `path` is untouched; a `path` that is not a regular file
/// is refused ([`resolve_output`]).
pub fn write_atomically<F>(path: &Path, write: F) -> io::Result<()>
where
    F: FnOnce(&mut File) -> io::Result<()>,
{
    let (target, mut tmp) = temp_file_beside(path)?;
    write(tmp.as_file_mut())?;
    pause_if_requested(path, tmp.as_file())?;
    tmp.as_file().sync_all()?;
    tmp.persist(&target).map_err(|e| e.error)?;
    Ok(())
}

/// The [`PAUSE_IN_WRITE_ENV`] hook: returns at once unless this write of
/// `path` is the one it names.
#[cfg(feature = "test-hooks")]
pub(crate) fn pause_if_requested(path: &Path, tmp: &File) -> io::Result<()> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    static WRITES_OF_NAME: AtomicUsize = AtomicUsize::new(0);
    let Some(spec) = std::env::var_os(PAUSE_IN_WRITE_ENV) else {
        return Ok(());
    };
    let spec = spec.to_string_lossy();
    let (name, nth) = match spec.rsplit_once(':') {
        Some((name, n)) => (name, n.parse().unwrap_or(1)),
        None => (&*spec, 1),
    };
    let named = name == "*" || path.file_name().and_then(|n| n.to_str()) == Some(name);
    if !named || WRITES_OF_NAME.fetch_add(1, Ordering::SeqCst) + 1 != nth {
        return Ok(());
    }
    tmp.set_len(tmp.metadata()?.len() / 2)?;
    tmp.sync_all()?;
    eprintln!("{PAUSED_MARKER} {}", path.display());
    loop {
        std::thread::sleep(Duration::from_secs(3600));
    }
}

/// Without the `test-hooks` feature there is no hook.
#[cfg(not(feature = "test-hooks"))]
#[inline]
pub(crate) fn pause_if_requested(_path: &Path, _tmp: &File) -> io::Result<()> {
    Ok(())
}

/// [`write_atomically`] for a byte string.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomically(path, |f| io::Write::write_all(f, bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        let err = write_atomically(&target, |_| Err(io::Error::other("disk full")));
        assert!(err.is_err());
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn successful_write_replaces_the_target() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        write_bytes_atomically(&target, b"old").unwrap();
        write_bytes_atomically(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
    }
}
