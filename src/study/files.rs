//! The files of a study's run directory. IRL's own files (`model.json`,
//! `iterations.*`, `best/`) are [`crate::irl::run`]'s; these are the ones
//! the study adds.

use std::path::{Path, PathBuf};

use crate::irl::run::BEST_DIR;
use crate::irl::IrlFiles;
use crate::store::run_dir::{RunDir, RunFile};

/// `summary.json`: the [`StudySummary`](super::StudySummary).
pub const SUMMARY_FILE: RunFile = RunFile::new("summary.json");
/// `baseline/`: the baseline trained here and its comparison rollouts.
pub const BASELINE_DIR: RunFile = RunFile::new("baseline");
/// `rollouts.mcap` in `baseline/` and `best/`: the comparison rollouts.
pub const ROLLOUTS_FILE: RunFile = RunFile::new("rollouts.mcap");
/// `q.bin` of a trained baseline.
pub const BASELINE_Q_FILE: RunFile = RunFile::new("q.bin");
/// `report/`: the report.
pub const REPORT_DIR: RunFile = RunFile::new("report");
/// `replay.rrd`: the rerun recording.
pub const REPLAY_FILE: RunFile = RunFile::new("replay.rrd");

/// The files of a study's run directory.
#[derive(Debug, Clone)]
pub struct StudyFiles {
    /// The directory.
    pub dir: RunDir,
}

impl StudyFiles {
    /// The files of the study in `dir`.
    pub fn new(dir: &Path) -> Self {
        Self { dir: RunDir::new(dir) }
    }
    /// The IRL run's files (the same directory).
    pub fn irl(&self) -> IrlFiles {
        IrlFiles::new(self.dir.path())
    }
    /// `summary.json`.
    pub fn summary(&self) -> PathBuf {
        self.dir.file(SUMMARY_FILE)
    }
    /// `baseline/`.
    pub fn baseline_dir(&self) -> PathBuf {
        self.dir.file(BASELINE_DIR)
    }
    /// `baseline/rollouts.mcap`.
    pub fn baseline_rollouts(&self) -> PathBuf {
        self.dir.child(BASELINE_DIR).file(ROLLOUTS_FILE)
    }
    /// `best/rollouts.mcap`.
    pub fn irl_rollouts(&self) -> PathBuf {
        self.dir.child(BEST_DIR).file(ROLLOUTS_FILE)
    }
    /// `report/`.
    pub fn report_dir(&self) -> PathBuf {
        self.dir.file(REPORT_DIR)
    }
    /// `replay.rrd`.
    pub fn replay(&self) -> PathBuf {
        self.dir.file(REPLAY_FILE)
    }
}
