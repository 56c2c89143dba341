//! One run-directory type with typed file names. The layer that owns a
//! file declares its [`RunFile`] constant; code that reads or writes it
//! asks the [`RunDir`] for the path instead of joining strings.

use std::path::{Path, PathBuf};

/// The name of a file (or sub-directory) of a run directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RunFile(&'static str);

impl RunFile {
    /// A file named `name` (no separators).
    pub const fn new(name: &'static str) -> Self {
        Self(name)
    }

    /// The file name.
    pub const fn name(self) -> &'static str {
        self.0
    }
}

/// A run directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    root: PathBuf,
}

impl RunDir {
    /// The run directory at `root`.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.root
    }

    /// The path of `file` in it.
    pub fn file(&self, file: RunFile) -> PathBuf {
        self.root.join(file.0)
    }

    /// The sub-directory `dir` as a run directory of its own.
    pub fn child(&self, dir: RunFile) -> RunDir {
        RunDir { root: self.file(dir) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_and_children_join_under_the_root() {
        const SUMMARY: RunFile = RunFile::new("summary.json");
        const BEST: RunFile = RunFile::new("best");
        let dir = RunDir::new("runs/x");
        assert_eq!(dir.file(SUMMARY), Path::new("runs/x/summary.json"));
        assert_eq!(dir.child(BEST).file(SUMMARY), Path::new("runs/x/best/summary.json"));
        assert_eq!(SUMMARY.name(), "summary.json");
    }
}
