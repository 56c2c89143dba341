//! Reading back the files of a finished IRL run directory (for reports and
//! comparisons), with errors that name the file and line.

use std::io::{BufRead, BufReader};
use std::path::Path;

use serde::de::DeserializeOwned;

use super::model::{IrlModel, LearnedReward};
use super::records::IterationRecord;
use super::run::{io_at, IrlFiles, IrlRunError};

impl IrlFiles {
    /// `best/reward.json`.
    pub fn best_reward(&self) -> std::path::PathBuf {
        self.dir.child(super::run::BEST_DIR).file(super::run::REWARD_FILE)
    }

    /// Reads `model.json`.
    pub fn load_model(&self) -> Result<IrlModel, IrlRunError> {
        read_json(&self.model())
    }

    /// Reads `best/reward.json`.
    pub fn load_best_reward(&self) -> Result<LearnedReward, IrlRunError> {
        LearnedReward::load(&self.best_reward())
    }

    /// Reads every record of `iterations.jsonl`; fails on an empty file.
    pub fn load_records(&self) -> Result<Vec<IterationRecord>, IrlRunError> {
        let path = self.iterations_jsonl();
        let records = read_json_lines(&path, "an iteration record")?;
        if records.is_empty() {
            return Err(IrlRunError::Parse {
                file: path.display().to_string(),
                line: None,
                message: "no iterations recorded".into(),
            });
        }
        Ok(records)
    }
}

/// Reads a JSON-lines file of `what` (each non-empty line one value); a
/// line that does not parse is named with its number.
pub(crate) fn read_json_lines<T: DeserializeOwned>(path: &Path, what: &str) -> Result<Vec<T>, IrlRunError> {
    let file = std::fs::File::open(path).map_err(io_at(path))?;
    let mut values = Vec::new();
    for (i, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(io_at(path))?;
        if line.trim().is_empty() {
            continue;
        }
        let value = serde_json::from_str(&line).map_err(|e| IrlRunError::Parse {
            file: path.display().to_string(),
            line: Some(i + 1),
            message: format!("not {what}: {e}"),
        })?;
        values.push(value);
    }
    Ok(values)
}

/// Reads and parses one JSON file.
fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T, IrlRunError> {
    let text = std::fs::read_to_string(path).map_err(io_at(path))?;
    serde_json::from_str(&text).map_err(|e| IrlRunError::Parse {
        file: path.display().to_string(),
        // serde_json's message gives the line and column.
        line: None,
        message: e.to_string(),
    })
}
