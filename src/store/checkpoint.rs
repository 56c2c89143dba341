//! Checkpoints of long runs: a JSON state plus the binary model it refers
//! to (any [`Snapshot`], in practice the Q-function), written so that a
//! kill at any moment leaves a consistent pair.
//!
//! Order of writes: the model goes to `checkpoint-q-<step>.bin`, then
//! `checkpoint.json` (which names the step) is replaced atomically, then
//! older Q files are removed. A reader takes the step from the JSON and
//! loads exactly that Q file, which is always complete.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::atomic::write_bytes_atomically;

/// A model too large for the JSON state that saves itself to a file of its
/// own and reads itself back, refusing a damaged file with an error that
/// names it.
pub trait Snapshot: Sized {
    /// Why saving or loading failed.
    type Error: std::error::Error + Send + Sync + 'static;
    /// Writes the model to `path` (atomically).
    fn save_snapshot(&self, path: &Path) -> Result<(), Self::Error>;
    /// Reads a model written by [`Self::save_snapshot`].
    fn load_snapshot(path: &Path) -> Result<Self, Self::Error>;
}

/// Errors of checkpoint files.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// I/O failure on a checkpoint file.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The model file cannot be written or is damaged.
    #[error(transparent)]
    Snapshot(Box<dyn std::error::Error + Send + Sync>),
    /// The state file cannot be used.
    #[error("cannot resume from {file}: {reason}")]
    Refused {
        /// The checkpoint file.
        file: String,
        /// Why.
        reason: String,
    },
}

#[derive(Serialize, Deserialize)]
struct Envelope<T> {
    version: u32,
    kind: String,
    scenario_fingerprint: u64,
    step: u64,
    state: T,
}

/// The checkpoint files of one run directory.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    dir: PathBuf,
    kind: &'static str,
    version: u32,
}

impl Checkpoint {
    /// Checkpoints of kind `kind` (e.g. "train", "irl") and format
    /// `version` in `dir`.
    pub fn new(dir: &Path, kind: &'static str, version: u32) -> Self {
        Self { dir: dir.to_path_buf(), kind, version }
    }

    /// The state file.
    pub fn state_path(&self) -> PathBuf {
        self.dir.join("checkpoint.json")
    }

    /// The Q file of `step`.
    pub fn q_path(&self, step: u64) -> PathBuf {
        self.dir.join(format!("checkpoint-q-{step}.bin"))
    }

    /// Saves `state` and `model` as the checkpoint after `step`.
    pub fn save<T: Serialize, S: Snapshot>(
        &self,
        step: u64,
        scenario_fingerprint: u64,
        state: &T,
        model: &S,
    ) -> Result<(), CheckpointError> {
        let q_path = self.q_path(step);
        model.save_snapshot(&q_path).map_err(|e| CheckpointError::Snapshot(Box::new(e)))?;
        let envelope =
            Envelope { version: self.version, kind: self.kind.to_string(), scenario_fingerprint, step, state };
        let json = serde_json::to_vec(&envelope).map_err(|e| self.io(&self.state_path(), std::io::Error::other(e)))?;
        write_bytes_atomically(&self.state_path(), &json).map_err(|e| self.io(&self.state_path(), e))?;
        for old in self.q_files() {
            if old != q_path {
                std::fs::remove_file(&old).map_err(|e| self.io(&old, e))?;
            }
        }
        Ok(())
    }

    /// Loads the checkpoint: (step, state, model). Refuses another kind,
    /// version or scenario with the reason.
    pub fn load<T: DeserializeOwned, S: Snapshot>(
        &self,
        scenario_fingerprint: u64,
    ) -> Result<(u64, T, S), CheckpointError> {
        let path = self.state_path();
        let bytes = std::fs::read(&path).map_err(|e| CheckpointError::Refused {
            file: path.display().to_string(),
            reason: format!("{e} (was the run started with checkpoints?)"),
        })?;
        let (step, state) = self.parse_state(&bytes, scenario_fingerprint)?;
        let model = S::load_snapshot(&self.q_path(step)).map_err(|e| CheckpointError::Snapshot(Box::new(e)))?;
        Ok((step, state, model))
    }

    /// Parses the bytes of a state file: (step, state). Refuses another
    /// kind, version or scenario, and anything that is not a complete
    /// checkpoint, naming the state file.
    pub fn parse_state<T: DeserializeOwned>(
        &self,
        bytes: &[u8],
        scenario_fingerprint: u64,
    ) -> Result<(u64, T), CheckpointError> {
        let file = self.state_path().display().to_string();
        let refuse = |reason: String| CheckpointError::Refused { file: file.clone(), reason };
        let head: Envelope<serde_json::Value> =
            serde_json::from_slice(bytes).map_err(|e| refuse(format!("not a valid checkpoint: {e}")))?;
        if head.kind != self.kind {
            return Err(refuse(format!("it is a `{}` checkpoint, not a `{}` one", head.kind, self.kind)));
        }
        if head.version != self.version {
            return Err(refuse(format!(
                "checkpoint format version {} is not supported (this build writes {})",
                head.version, self.version
            )));
        }
        if head.scenario_fingerprint != scenario_fingerprint {
            return Err(refuse("it belongs to another scenario".into()));
        }
        let state: T =
            serde_json::from_value(head.state).map_err(|e| refuse(format!("not a valid checkpoint: {e}")))?;
        Ok((head.step, state))
    }

    /// Removes the checkpoint files (a finished run needs none): the state
    /// first, so that a kill in between never leaves a state naming a
    /// removed Q file.
    pub fn remove(&self) -> Result<(), CheckpointError> {
        let mut files = vec![self.state_path()];
        files.extend(self.q_files());
        for f in files {
            if f.exists() {
                std::fs::remove_file(&f).map_err(|e| self.io(&f, e))?;
            }
        }
        Ok(())
    }

    fn q_files(&self) -> Vec<PathBuf> {
        std::fs::read_dir(&self.dir)
            .map(|entries| {
                entries
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| {
                        p.file_name()
                            .and_then(|n| n.to_str())
                            .is_some_and(|n| n.starts_with("checkpoint-q-") && n.ends_with(".bin"))
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    fn io(&self, file: &Path, source: std::io::Error) -> CheckpointError {
        CheckpointError::Io { file: file.display().to_string(), source }
    }
}
